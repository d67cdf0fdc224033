//! Measures PPO training throughput on CartPole-v1 (acting plus updates) and the split between acting and
//! learning. `cargo run --release -p ppo --example speed`
//!
//! Besides wall-clock steps per second it prints steps per CPU-second of the whole process (all threads),
//! which shows what the code costs when the machine is shared with other work.

use clap::Parser;
use ppo::envs::cartpole_v1;
use ppo::{Ppo, PpoConfig, Preset};
use std::time::Instant;

/// Train CartPole-v1 with the ppo2 preset for a fixed number of iterations and report steps per second.
#[derive(Parser)]
struct Cli {
    /// Parallel environments.
    #[arg(long, default_value_t = 8)]
    n_envs: usize,
    /// Environment worker threads (0: one per core).
    #[arg(long, default_value_t = 0)]
    env_threads: usize,
    /// Iterations to time (each is n_envs x 128 steps plus its update).
    #[arg(long, default_value_t = 60)]
    iterations: u64,
    /// Threads for candle's matrix products (sets RAYON_NUM_THREADS unless it is already set).
    #[arg(long, default_value_t = 1)]
    compute_threads: usize,
    /// Seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    if let Some(code) = ppo::threads::rerun_with_compute_threads(cli.compute_threads)? {
        std::process::exit(code);
    }
    let config = PpoConfig {
        n_envs: cli.n_envs,
        env_threads: cli.env_threads,
        compute_threads: cli.compute_threads,
        seed: cli.seed,
        anneal_lr: true,
        total_timesteps: u64::MAX / 2,
        ..PpoConfig::preset(Preset::Ppo2)
    };
    let batch = config.batch_size() as u64;
    let mut ppo = Ppo::new(config, (0..cli.n_envs).map(|_| cartpole_v1()).collect())?;
    // One warm-up iteration (allocations, thread start-up) outside the timing.
    ppo.iterate()?;
    let (mut acting, mut learning) = (0.0, 0.0);
    let cpu_before = process_cpu_seconds();
    let started = Instant::now();
    for _ in 0..cli.iterations {
        let s = ppo.iterate()?;
        acting += s.acting_seconds;
        learning += s.learning_seconds;
    }
    let wall = started.elapsed().as_secs_f64();
    let cpu = process_cpu_seconds()
        .zip(cpu_before)
        .map(|(after, before)| after - before);
    let steps = (cli.iterations * batch) as f64;
    println!(
        "cartpole n_envs={} compute_threads={} steps={} steps_per_second={:.0} acting_share={:.1}% learning_share={:.1}% acting_steps_per_second={:.0} learning_steps_per_second={:.0} steps_per_cpu_second={:.0} load_average={} mean_return={:.1}",
        cli.n_envs,
        std::env::var(ppo::threads::THREADS_VAR).unwrap_or_default(),
        steps,
        steps / wall,
        100.0 * acting / wall,
        100.0 * learning / wall,
        steps / acting,
        steps / learning,
        cpu.map_or(f64::NAN, |c| steps / c),
        std::fs::read_to_string("/proc/loadavg")
            .unwrap_or_default()
            .split(' ')
            .next()
            .unwrap_or("?"),
        ppo.mean_recent_return().unwrap_or(f64::NAN)
    );
    Ok(())
}

/// CPU time (user + system) of the whole process so far, from /proc/self/stat (Linux; None elsewhere).
fn process_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15 (1-based).
    let after = stat.rsplit_once(')')?.1;
    let fields: Vec<&str> = after.split_whitespace().collect();
    let ticks: f64 = fields.get(11)?.parse::<f64>().ok()? + fields.get(12)?.parse::<f64>().ok()?;
    // The kernel reports clock ticks, 100 per second on Linux.
    Some(ticks / 100.0)
}
