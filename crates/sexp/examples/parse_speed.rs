//! Best-of-N reader speed on a transcript's server messages: robust to a busy machine.
//!
//! Prints the tree-only throughput over every server message, and for the message closest to
//! 1.5 kB the time of the tree alone, of the tree plus a typed decode, and of the typed decode
//! with the cursor.
//!
//! `cargo run --release -p sexp --example parse_speed [-- PATH_TO_TRANSCRIPT.txt]`

use std::time::Instant;

#[path = "../benches/support/percept_decoder.rs"]
mod percept_decoder;

/// Repetitions; the best one is reported, which filters out time lost to other processes.
const REPS: usize = 2000;

fn main() {
    let path = std::env::args().nth(1).unwrap_or_else(|| {
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../../shared/conformance/rcssserver3d-0.7.3/a_type4_idle.txt"
        )
        .to_string()
    });
    let lines = match sparkrl_tests::read_transcript(std::path::Path::new(&path)) {
        Ok(lines) => lines,
        Err(e) => {
            eprintln!("cannot read the transcript: {e}");
            std::process::exit(2);
        }
    };
    let messages: Vec<Vec<u8>> = lines
        .into_iter()
        .filter(|l| l.dir == sparkrl_tests::Direction::ServerToClient)
        .map(|l| l.payload)
        .collect();
    let bytes: usize = messages.iter().map(Vec::len).sum();
    let mut buffer = Vec::new();
    let mut best = f64::INFINITY;
    let mut lists = 0usize;
    for _ in 0..REPS {
        let start = Instant::now();
        for m in &messages {
            let parsed = sexp::Document::parse_with(m, std::mem::take(&mut buffer));
            lists += parsed.doc.lists().count();
            buffer = parsed.doc.into_buffer();
        }
        best = best.min(start.elapsed().as_secs_f64());
    }
    let sample = messages
        .iter()
        .min_by_key(|m| m.len().abs_diff(1500))
        .expect("at least one message");
    let mut percept = percept_decoder::Percept::default();
    // The two decoders must agree on every message before their speed means anything.
    for m in &messages {
        let parsed = sexp::parse(m);
        let (mut a, mut c) = Default::default();
        percept_decoder::decode(&parsed.doc, &mut a);
        percept_decoder::decode_cursor(m, &mut c);
        let key = |p: &percept_decoder::Percept<'_>| {
            format!(
                "{:?}{:?}{:?}{:?}{:?}{:?}",
                p.time, p.acc, p.gyr, p.joints, p.seen, p.lines
            )
        };
        assert_eq!(key(&a), key(&c), "tree and cursor disagree");
    }

    let mut best_tree = f64::INFINITY;
    let mut best_parse = f64::INFINITY;
    let mut best_cursor = f64::INFINITY;
    for _ in 0..REPS {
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
        lists / REPS
    );
}
