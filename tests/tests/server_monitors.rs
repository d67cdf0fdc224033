//! Monitors over TCP: a monitor that stops reading never slows the simulation or the other
//! monitors (its messages are dropped instead), and when it reads again its stream is still
//! right: after a gap it gets a full state, since updates are only diffs.

mod common;

use std::net::TcpStream;
use std::time::Duration;

use common::{Client, TestServer};
use sexp::{FrameReader, FrameWriter};

const TIMEOUT: Duration = Duration::from_secs(10);

/// The `(time T)` of a monitor message and whether it is a full state.
fn time_and_kind(message: &[u8]) -> (f64, bool) {
    let text = String::from_utf8_lossy(message);
    let at = text
        .find("(time ")
        .expect("every monitor message has (time T)")
        + 6;
    let end = at + text[at..].find(')').expect("closing )");
    let time = text[at..end].parse().expect("a number");
    (time, text.contains("(RSG 0 1)"))
}

/// Reads a monitor's messages in a thread of its own until the server closes it.
fn reader(stream: TcpStream) -> std::thread::JoinHandle<Vec<(f64, bool)>> {
    std::thread::spawn(move || {
        let mut frames = FrameReader::new(stream);
        let mut seen = Vec::new();
        while let Ok(Some(message)) = frames.read_frame() {
            seen.push(time_and_kind(message));
        }
        seen
    })
}

#[test]
fn a_monitor_that_stops_reading_slows_nobody_and_gets_a_full_state_after_its_gap() {
    let server = TestServer::start_sync(Duration::from_secs(2));
    // The good monitor: read in a thread; its writer sends the trainer commands.
    let good = TcpStream::connect(server.monitors).unwrap();
    let mut trainer = FrameWriter::new(good.try_clone().unwrap());
    let good_reader = reader(good);
    // The slow monitor connects and reads nothing for now.
    let slow = TcpStream::connect(server.monitors).unwrap();
    let mut agent = Client::connect(server.agents, TIMEOUT);
    agent.start_robot(0, 2, "Solo", -3.0);
    trainer.write_frame(b"(playMode PlayOn)").unwrap();
    // Full states every monitor step fill the slow monitor's socket buffers quickly ...
    for _ in 0..1200 {
        agent.expect();
        agent.send(b"(syn)");
        trainer.write_frame(b"(reqfullstate)").unwrap();
    }
    // ... then plain updates.
    for _ in 0..600 {
        agent.expect();
        agent.send(b"(syn)");
    }
    // The slow monitor reads again while the game goes on: what it gets must make sense.
    let slow_reader = reader(slow);
    for _ in 0..300 {
        agent.expect();
        agent.send(b"(syn)");
    }
    drop(trainer);
    let stats = server.stop();
    let good_seen = good_reader.join().unwrap();
    let slow_seen = slow_reader.join().unwrap();

    assert_eq!(stats.stalls, 0, "the agent was never waited for: {stats:?}");
    assert!(
        stats.dropped_messages > 0,
        "the slow monitor's buffers never filled: {stats:?}"
    );
    // The good monitor got every monitor step (0.04 s apart once play is on).
    let steps: Vec<f64> = good_seen.windows(2).map(|w| w[1].0 - w[0].0).collect();
    let gaps = steps.iter().filter(|d| **d > 0.04 + 1e-3).count();
    assert_eq!(gaps, 0, "the good monitor missed messages");
    assert!(good_seen.len() > 900, "{} messages", good_seen.len());
    // The slow one missed some, and after each gap its next message is a full state.
    let mut gaps = 0;
    for w in slow_seen.windows(2) {
        if w[1].0 - w[0].0 > 0.04 + 1e-3 {
            gaps += 1;
            assert!(w[1].1, "an update after a gap at t = {}", w[1].0);
        }
    }
    assert!(gaps >= 1, "the slow monitor never missed a message");
}
