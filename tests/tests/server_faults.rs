//! Hostile and broken clients against the real server (sync mode): the malformed inputs of the
//! conformance scenarios `e_malformed` and `e2_noprefix`, huge length prefixes, disconnects inside
//! a frame, many clients at once, and silent agents. In every case the faulty connection alone
//! suffers; the others go on.

mod common;

use std::sync::{Arc, Barrier};
use std::time::{Duration, Instant};

use common::{Client, NoMessage, TestServer, joint_angle, scene};
use sparkrl_tests::{Direction, transcript};

const TIMEOUT: Duration = Duration::from_secs(10);
const STALL: Duration = Duration::from_millis(500);

/// A well-behaved agent that answers `(syn)` on its own thread; returns how many messages it got
/// after its start-up (init and beam).
fn bystander(addr: std::net::SocketAddr, messages: u64) -> std::thread::JoinHandle<u64> {
    std::thread::spawn(move || {
        let mut agent = Client::connect(addr, TIMEOUT);
        agent.start_robot(0, 5, "Bystanders", -6.0);
        let before = agent.received;
        for _ in 0..messages {
            if agent.recv().is_err() {
                break;
            }
            agent.send(b"(syn)");
        }
        agent.received - before
    })
}

/// Sends a transcript payload: raw when it carries its own prefixes, framed otherwise.
fn send_recorded(client: &mut Client, payload: &[u8]) {
    match payload.first() {
        Some(&b) if !(0x20..0x7f).contains(&b) => client.send_raw(payload),
        _ => client.send(payload),
    }
}

#[test]
fn the_malformed_inputs_of_e_malformed_close_only_the_hostile_connections() {
    let Some(lines) = transcript("e_malformed") else {
        return;
    };
    let server = TestServer::start_sync(STALL);
    let others = bystander(server.agents, 300);
    for conn in ["A1", "A2", "A3"] {
        let sends: Vec<_> = lines
            .iter()
            .filter(|l| l.conn == conn && l.dir == Direction::ClientToServer)
            .collect();
        let mut agent = Client::connect(server.agents, Duration::from_secs(2));
        let mut hj1 = Vec::new();
        let mut sent = 0;
        let mut closed = false;
        // Replay: the reply to message k is sent after message k arrived.
        for line in &sends {
            while agent.received < u64::from(line.cycle) {
                match agent.recv() {
                    Ok(message) => hj1.push(joint_angle(&message, "hj1").unwrap_or(f32::NAN)),
                    Err(NoMessage::Closed) => {
                        closed = true;
                        break;
                    }
                    Err(e) => panic!("{conn}: no message {} ({e:?})", agent.received + 1),
                }
            }
            if closed {
                break;
            }
            send_recorded(&mut agent, &line.payload);
            sent += 1;
        }
        // Every connection ends with a bad length prefix: the server closes it at once (the
        // original stalled that client forever, and crashed on 0xffffffff).
        assert!(
            closed || agent.closed_within(Duration::from_secs(3)),
            "{conn}: the server did not close the connection after {sent} sends"
        );
        if conn == "A1" {
            // Everything up to the short prefix was served, and the two frames of one write
            // were both realised: (he1 0.25) after reply 45 turns the head until (he1 abc) at 50.
            assert!(hj1.len() >= 65, "A1 got {} messages", hj1.len());
            assert!(hj1[43].abs() < 0.05, "hj1 before 45: {}", hj1[43]);
            assert!(hj1[50] > 0.5, "hj1 after (he1 0.25): {}", hj1[50]);
        }
    }
    // The bystander was served throughout, and a newcomer still gets a robot.
    let mut late = Client::connect(server.agents, TIMEOUT);
    late.send(scene(4).as_bytes());
    late.expect();
    assert_eq!(others.join().unwrap(), 300);
    drop(late);
    server.stop();
}

#[test]
fn an_unprefixed_scene_of_e2_noprefix_does_not_stall_the_second_agent() {
    let Some(lines) = transcript("e2_noprefix") else {
        return;
    };
    let unprefixed = &lines
        .iter()
        .find(|l| l.conn == "A1" && l.dir == Direction::ClientToServer)
        .unwrap()
        .payload;
    let server = TestServer::start_sync(Duration::from_secs(5));
    let mut a1 = Client::connect(server.agents, TIMEOUT);
    a1.send_raw(unprefixed);
    // "(sce" reads as a length of 0x28736365 bytes: over the maximum, so A1 is closed ...
    assert!(a1.closed_within(Duration::from_secs(3)));
    // ... and A2 plays normally (the original gave it nothing, ever).
    let start = Instant::now();
    let mut a2 = Client::connect(server.agents, TIMEOUT);
    a2.start_robot(4, 2, "Test", -3.0);
    for _ in 0..20 {
        a2.expect();
        a2.send(b"(syn)");
    }
    assert!(start.elapsed() < Duration::from_secs(5));
    server.stop();
}

#[test]
fn a_length_of_0xffffffff_closes_that_connection_and_nothing_else() {
    let server = TestServer::start_sync(STALL);
    let others = bystander(server.agents, 100);
    let mut hostile = Client::connect(server.agents, TIMEOUT);
    hostile.start_robot(0, 2, "Hostile", -2.0);
    hostile.expect();
    hostile.send_raw(b"\xff\xff\xff\xff(syn)xyz");
    assert!(hostile.closed_within(Duration::from_secs(3)));
    assert_eq!(others.join().unwrap(), 100);
    server.stop();
}

#[test]
fn disconnecting_or_hanging_inside_a_frame_leaves_the_others_alone() {
    let server = TestServer::start_sync(STALL);
    let others = bystander(server.agents, 150);
    // One agent closes inside a frame ...
    let mut quitter = Client::connect(server.agents, TIMEOUT);
    quitter.start_robot(0, 2, "Faulty", -2.0);
    quitter.expect();
    quitter.send_raw(b"\0\0\0\x64(syn)(he1");
    drop(quitter);
    // ... another sends half a frame and hangs there, connection open.
    let mut hanger = Client::connect(server.agents, TIMEOUT);
    hanger.start_robot(0, 3, "Faulty", -4.0);
    for _ in 0..10 {
        hanger.expect();
        hanger.send(b"(syn)");
    }
    hanger.send_raw(b"\0\0\0\x10(sy");
    let start = Instant::now();
    assert_eq!(others.join().unwrap(), 150);
    // The hanger costs the others one stall timeout, not one per cycle.
    assert!(
        start.elapsed() < STALL * 4 + Duration::from_secs(5),
        "{:?}",
        start.elapsed()
    );
    let stats = server.stop();
    assert!(stats.stalls >= 1, "{stats:?}");
    drop(hanger);
}

#[test]
fn many_agents_connecting_and_leaving_in_the_same_cycle() {
    let server = TestServer::start_sync(Duration::from_secs(5));
    const N: usize = 24;
    let start = Arc::new(Barrier::new(N));
    let leave = Arc::new(Barrier::new(N));
    let threads: Vec<_> = (0..N)
        .map(|i| {
            let (start, leave) = (start.clone(), leave.clone());
            let addr = server.agents;
            std::thread::spawn(move || {
                start.wait();
                let mut agent = Client::connect(addr, TIMEOUT);
                agent.send(scene(0).as_bytes());
                for _ in 0..8 {
                    agent.expect();
                    agent.send(b"(syn)");
                }
                leave.wait();
                if i % 2 == 0 {
                    return agent.received; // half of them leave together
                }
                for _ in 0..8 {
                    agent.expect();
                    agent.send(b"(syn)");
                }
                agent.received
            })
        })
        .collect();
    let received: Vec<u64> = threads.into_iter().map(|t| t.join().unwrap()).collect();
    for (i, n) in received.iter().enumerate() {
        assert_eq!(*n, if i % 2 == 0 { 8 } else { 16 }, "agent {i}");
    }
    server.stop();
}

#[test]
fn a_silent_agent_stalls_the_others_only_for_the_stall_timeout() {
    let server = TestServer::start_sync(STALL);
    let mut silent = Client::connect(server.agents, TIMEOUT);
    silent.start_robot(0, 2, "Silent", -2.0);
    for _ in 0..6 {
        silent.expect();
        silent.send(b"(syn)");
    }
    // Now it stops answering (and reading). The good agent is waited on normally ...
    let start = Instant::now();
    let mut good = Client::connect(server.agents, TIMEOUT);
    good.start_robot(0, 3, "Good", -4.0);
    for _ in 0..60 {
        good.expect();
        good.send(b"(syn)");
    }
    let elapsed = start.elapsed();
    // ... one stall timeout (once the silent agent's free cycles are over), then full speed.
    assert!(
        elapsed >= STALL,
        "never waited for the silent agent: {elapsed:?}"
    );
    assert!(
        elapsed < STALL * 3 + Duration::from_secs(3),
        "stalled too long: {elapsed:?}"
    );
    // (Rejoining when it speaks again is covered by the loop's unit tests.)
    let stats = server.stop();
    assert!(stats.stalls >= 1, "{stats:?}");
}
