//! The cursor's typed decode of the 1.5 kB percept, repeated: a steady workload for callgrind,
//! whose instruction counts do not depend on the machine's load.
//!
//! ```text
//! cargo build --release -p sexp --example cursor_profile
//! valgrind --tool=callgrind --toggle-collect='*decode_cursor*' \
//!     target/release/examples/cursor_profile [REPS] [TRANSCRIPT.txt]
//! ```
//! Instructions per decode = the collected total / REPS (default 10000).

#[path = "../benches/support/percept_decoder.rs"]
mod percept_decoder;
#[path = "../benches/support/recording.rs"]
mod recording;

fn main() {
    let mut args = std::env::args().skip(1);
    let reps: usize = args.next().and_then(|r| r.parse().ok()).unwrap_or(10_000);
    let path = args
        .next()
        .map(std::path::PathBuf::from)
        .unwrap_or_else(recording::default_transcript);
    let messages = recording::server_messages_or_exit(&path);
    let Some(sample) = recording::near_1500_bytes(&messages) else {
        eprintln!("no server message in {}", path.display());
        std::process::exit(2);
    };
    let mut percept = percept_decoder::Percept::default();
    let mut checksum = 0.0f64;
    for _ in 0..reps {
        percept_decoder::decode_cursor(std::hint::black_box(sample), &mut percept);
        checksum += percept
            .lines
            .iter()
            .flatten()
            .map(|&v| v as f64)
            .sum::<f64>();
    }
    println!(
        "cursor_profile bytes={} reps={reps} joints={} lines={} checksum={checksum:.2}",
        sample.len(),
        percept.joints.len(),
        percept.lines.len()
    );
}
