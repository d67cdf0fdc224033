//! Best-of-N reader speed on a transcript's server messages: robust to a busy machine.
//!
//! Prints the tree-only throughput over every server message, and for the message closest to
//! 1.5 kB the time of the tree alone, of the tree plus a typed decode, and of the typed decode
//! with the cursor.
//!
//! `cargo run --release -p sexp --example parse_speed [-- PATH_TO_TRANSCRIPT.txt]`
//!
//! `PARSE_SPEED_REPS=N` sets the number of repetitions (for a run under callgrind).

use std::time::Instant;

#[path = "../benches/support/percept_decoder.rs"]
mod percept_decoder;
#[path = "../benches/support/recording.rs"]
mod recording;

/// Repetitions; the best one is reported, which filters out time lost to other processes.
const DEFAULT_REPS: usize = 2000;

/// Decodes every server message of `messages` and of every transcript beside `path` with both
/// decoders and panics unless they read the same values; returns the number of messages.
fn check_decoders_agree(path: &std::path::Path, messages: &[Vec<u8>]) -> usize {
    let mut all: Vec<Vec<u8>> = messages.to_vec();
    let beside = path.parent().and_then(|dir| std::fs::read_dir(dir).ok());
    for entry in beside.into_iter().flatten().flatten() {
        let file = entry.path();
        let is_transcript = file.extension().is_some_and(|e| e == "txt")
            && file.file_stem().is_some_and(|s| s != "ball_goalframe");
        if !is_transcript || file == path {
            continue;
        }
        all.extend(recording::server_messages(&file).unwrap_or_default());
    }
    let (mut players, mut heard) = (0, 0);
    for m in &all {
        let parsed = sexp::parse(m);
        let (mut a, mut c) = Default::default();
        percept_decoder::decode(&parsed.doc, &mut a);
        percept_decoder::decode_cursor(m, &mut c);
        let (a, c): (percept_decoder::Percept<'_>, percept_decoder::Percept<'_>) = (a, c);
        assert_eq!(
            format!("{a:?}"),
            format!("{c:?}"),
            "tree and cursor disagree on {}",
            String::from_utf8_lossy(m)
        );
        players += c.players.len();
        heard += c.hear.len();
    }
    assert!(
        all.len() == messages.len() || (players > 0 && heard > 0),
        "the recordings beside the transcript should show players and hear messages"
    );
    all.len()
}

fn main() {
    let path = std::env::args()
        .nth(1)
        .map(std::path::PathBuf::from)
        .unwrap_or_else(recording::default_transcript);
    let messages = recording::server_messages_or_exit(&path);
    let bytes: usize = messages.iter().map(Vec::len).sum();
    let mut buffer = Vec::new();
    let reps = std::env::var("PARSE_SPEED_REPS")
        .ok()
        .and_then(|r| r.parse().ok())
        .unwrap_or(DEFAULT_REPS);
    let mut best = f64::INFINITY;
    let mut lists = 0usize;
    for _ in 0..reps {
        let start = Instant::now();
        for m in &messages {
            let parsed = sexp::Document::parse_with(m, std::mem::take(&mut buffer));
            lists += parsed.doc.lists().count();
            buffer = parsed.doc.into_buffer();
        }
        best = best.min(start.elapsed().as_secs_f64());
    }
    let sample = recording::near_1500_bytes(&messages).expect("at least one message");
    let mut percept = percept_decoder::Percept::default();
    // The two decoders must agree on every value of every server message recorded beside this
    // transcript (players, `hear` and `FRP` appear in other recordings) before their speed means
    // anything.
    let checked = check_decoders_agree(&path, &messages);
    println!("decoders_agree messages={checked}");

    let mut best_tree = f64::INFINITY;
    let mut best_parse = f64::INFINITY;
    let mut best_cursor = f64::INFINITY;
    for _ in 0..reps {
        let start = Instant::now();
        for _ in 0..10 {
            let parsed = sexp::Document::parse_with(
                std::hint::black_box(sample),
                std::mem::take(&mut buffer),
            );
            buffer = parsed.doc.into_buffer();
        }
        best_parse = best_parse.min(start.elapsed().as_secs_f64() / 10.0);
        let start = Instant::now();
        for _ in 0..10 {
            let parsed = sexp::Document::parse_with(sample, std::mem::take(&mut buffer));
            percept_decoder::decode(&parsed.doc, &mut percept);
            buffer = parsed.doc.into_buffer();
        }
        best_tree = best_tree.min(start.elapsed().as_secs_f64() / 10.0);

        let start = Instant::now();
        for _ in 0..10 {
            percept_decoder::decode_cursor(std::hint::black_box(sample), &mut percept);
        }
        best_cursor = best_cursor.min(start.elapsed().as_secs_f64() / 10.0);
    }
    println!(
        "typed_decode bytes={} joints={} best_us_parse_only={:.2} best_us_tree={:.2} best_us_cursor={:.2}",
        sample.len(),
        percept.joints.len(),
        best_parse * 1e6,
        best_tree * 1e6,
        best_cursor * 1e6
    );
    println!(
        "parse_speed messages={} bytes={} best_mb_per_s={:.0} (lists {})",
        messages.len(),
        bytes,
        bytes as f64 / best / 1e6,
        lists / reps
    );
}
