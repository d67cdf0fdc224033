//! Reader and writer speed on real percepts.
//!
//! `cargo bench -p sexp --bench parse` reads the server-to-agent messages of `a_type4_idle` from
//! `../shared` (a synthetic percept written by our own writer stands in when it is absent) and
//! measures:
//! - `tree_only/a_type4_idle`: building the tree of every message (throughput in bytes/s);
//! - `typed_decode/nao_percept_1.5kB[_cursor]`: a full typed decode of one NAO percept with `See`,
//!   from the tree and with the cursor;
//! - `write/nao_percept`: writing a percept of the same shape with the two-decimal writer.

// criterion_group! generates an undocumented public function.
#![allow(missing_docs)]

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use sexp::{Document, Node, Writer};

#[path = "support/percept_decoder.rs"]
mod percept_decoder;
#[path = "support/recording.rs"]
mod recording;
use percept_decoder::{Percept, decode, decode_cursor};
use std::hint::black_box;

/// The recorded server-to-agent messages, or one synthetic percept when `../shared` is absent.
fn percepts() -> Vec<Vec<u8>> {
    recording::server_messages(&recording::default_transcript()).unwrap_or_else(|e| {
        eprintln!("{e}: using a synthetic percept instead");
        vec![synthetic_percept()]
    })
}

fn synthetic_percept() -> Vec<u8> {
    let mut w = Writer::new();
    write_percept(&mut w, 1.0);
    w.into_inner()
}

/// A type-4 percept with See: 24 joints, 8 flags and posts, the ball and 8 lines.
fn write_percept(w: &mut Writer, t: f32) {
    w.open("time").child("now").fixed2(t).close().close();
    w.open("GS")
        .child("sl")
        .int(0)
        .close()
        .child("sr")
        .int(0)
        .close();
    w.child("t")
        .fixed2(0.0)
        .close()
        .child("pm")
        .atom("BeforeKickOff")
        .close()
        .close();
    w.open("GYR").child("n").atom("torso").close().child("rt");
    w.fixed2(0.01).fixed2(-0.0).fixed2(0.0).close().close();
    w.open("ACC").child("n").atom("torso").close().child("a");
    w.fixed2(0.0).fixed2(-0.001).fixed2(9.81).close().close();
    w.open("See");
    for name in ["F1L", "F2L", "F1R", "F2R", "G1L", "G2L", "G1R", "G2R", "B"] {
        w.child(name)
            .child("pol")
            .fixed2(12.34)
            .fixed2(-56.78)
            .fixed2(-9.1)
            .close()
            .close();
    }
    for _ in 0..8 {
        w.child("L")
            .child("pol")
            .fixed2(3.4)
            .fixed2(-12.15)
            .fixed2(-28.83)
            .close();
        w.child("pol")
            .fixed2(3.4)
            .fixed2(12.04)
            .fixed2(-29.22)
            .close()
            .close();
    }
    w.close();
    for joint in [
        "hj1", "hj2", "raj1", "raj2", "raj3", "raj4", "laj1", "laj2", "laj3", "laj4", "rlj1",
        "rlj2", "rlj3", "rlj4", "rlj5", "rlj6", "rlj7", "llj1", "llj2", "llj3", "llj4", "llj5",
        "llj6", "llj7",
    ] {
        w.open("HJ")
            .child("n")
            .atom(joint)
            .close()
            .child("ax")
            .fixed2(-0.001)
            .close()
            .close();
    }
}

fn benches(c: &mut Criterion) {
    let messages = percepts();
    let total: usize = messages.iter().map(Vec::len).sum();

    let mut group = c.benchmark_group("tree_only");
    group.throughput(Throughput::Bytes(total as u64));
    group.bench_function("a_type4_idle", |b| {
        let mut buffer: Vec<Node> = Vec::new();
        b.iter(|| {
            let mut lists = 0usize;
            for message in &messages {
                let parsed = Document::parse_with(message, std::mem::take(&mut buffer));
                lists += parsed.doc.lists().count();
                buffer = parsed.doc.into_buffer();
            }
            black_box(lists)
        })
    });
    group.finish();

    // The message closest to 1.5 kB (a percept with See).
    let sample = recording::near_1500_bytes(&messages).expect("at least one message");
    let mut group = c.benchmark_group("typed_decode");
    group.throughput(Throughput::Bytes(sample.len() as u64));
    group.bench_function("nao_percept_1.5kB", |b| {
        let mut buffer: Vec<Node> = Vec::new();
        let mut percept = Percept::default();
        b.iter(|| {
            let parsed = Document::parse_with(black_box(sample), std::mem::take(&mut buffer));
            decode(&parsed.doc, &mut percept);
            let checksum = percept.joints.len() + percept.seen.len() + percept.lines.len();
            black_box((percept.time, percept.acc, checksum));
            buffer = parsed.doc.into_buffer();
        })
    });
    group.bench_function("nao_percept_1.5kB_cursor", |b| {
        let mut percept = Percept::default();
        b.iter(|| {
            decode_cursor(black_box(sample), &mut percept);
            let checksum = percept.joints.len() + percept.seen.len() + percept.lines.len();
            black_box((percept.time, percept.acc, checksum));
        })
    });
    group.finish();

    // All decoders read the same values.
    let parsed = sexp::parse(sample);
    let (mut from_tree, mut from_cursor) = (Percept::default(), Percept::default());
    decode(&parsed.doc, &mut from_tree);
    decode_cursor(sample, &mut from_cursor);
    assert_eq!(format!("{from_tree:?}"), format!("{from_cursor:?}"));
    eprintln!(
        "typed decode sample: {} bytes, {} joints, {} objects, {} lines",
        sample.len(),
        from_tree.joints.len(),
        from_tree.seen.len(),
        from_tree.lines.len()
    );

    let mut group = c.benchmark_group("write");
    let mut w = Writer::with_capacity(4096);
    write_percept(&mut w, 1.0);
    group.throughput(Throughput::Bytes(w.len() as u64));
    group.bench_function("nao_percept", |b| {
        b.iter(|| {
            w.clear();
            write_percept(&mut w, black_box(12.34));
            black_box(w.len())
        })
    });
    group.finish();
}

criterion_group!(parse_benches, benches);
criterion_main!(parse_benches);
