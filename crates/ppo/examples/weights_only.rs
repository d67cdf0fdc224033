//! Rewrites a checkpoint without Adam's moments (a third of the size), for shipping a trained policy:
//! `cargo run --release -p ppo --example weights_only -- IN.ckpt OUT.ckpt`. The result acts exactly as the
//! input; training on from it restarts the optimiser's averages.

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [input, output] = args.as_slice() else {
        anyhow::bail!("usage: weights_only IN.ckpt OUT.ckpt");
    };
    let state = ppo::checkpoint::load(std::path::Path::new(input))?;
    ppo::checkpoint::save_weights_only(&state, std::path::Path::new(output))?;
    let size = |p: &str| std::fs::metadata(p).map(|m| m.len()).unwrap_or(0);
    println!(
        "{input} ({} bytes) -> {output} ({} bytes, weights only)",
        size(input),
        size(output)
    );
    Ok(())
}
