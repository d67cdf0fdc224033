//! The real server on free ports with raw TCP clients: a normal agent session, trainer commands on
//! the monitor port, and `(killsim)`.

mod common;

use std::time::Duration;

use common::{Client, TestServer, joint_angle, play_mode, predicate_names};

const TIMEOUT: Duration = Duration::from_secs(10);

#[test]
fn a_normal_agent_session_gets_percepts_with_the_right_predicates() {
    let server = TestServer::start_sync(Duration::from_secs(5));
    let mut agent = Client::connect(server.agents, TIMEOUT);
    let first_two = agent.start_robot(4, 1, "Test", -3.0);
    let mut messages = first_two;
    for _ in 0..12 {
        messages.push(agent.expect());
        agent.send(b"(syn)(he1 0.5)");
    }
    // Every message opens with time and GS and has the inertial sensors and joints of a type 4.
    for (k, message) in messages.iter().enumerate() {
        let names = predicate_names(message);
        assert_eq!(&names[..2], ["time", "GS"], "message {}", k + 1);
        assert!(names.contains(&"GYR".to_string()) && names.contains(&"ACC".to_string()));
        let joints = names.iter().filter(|n| *n == "HJ").count();
        assert_eq!(joints, 24, "type 4 has 24 hinge joints (message {})", k + 1);
    }
    // Exactly one message, the first after init took effect, carries the number and side.
    let with_unum: Vec<usize> = messages
        .iter()
        .enumerate()
        .filter(|(_, m)| {
            let text = String::from_utf8_lossy(m);
            text.contains("(unum 1)") && text.contains("(team left)")
        })
        .map(|(k, _)| k + 1)
        .collect();
    assert_eq!(with_unum.len(), 1, "messages with unum: {with_unum:?}");
    assert!(with_unum[0] <= 4, "unum first in message {}", with_unum[0]);
    // See comes in every third message, starting with the first.
    let sees: Vec<bool> = messages
        .iter()
        .map(|m| predicate_names(m).contains(&"See".to_string()))
        .collect();
    for (k, see) in sees.iter().enumerate() {
        assert_eq!(*see, k % 3 == 0, "See in message {}", k + 1);
    }
    // The head turns: he1 at 0.5 rad/s from the reply to message 3 on.
    let last = joint_angle(messages.last().unwrap(), "hj1").unwrap();
    assert!(last > 2.0, "hj1 {last}");
    let stats = server.stop();
    assert!(stats.cycles >= 14);
}

#[test]
fn trainer_commands_on_the_monitor_port_reach_the_game_and_killsim_stops_it() {
    let server = TestServer::start_sync(Duration::from_secs(5));
    let mut agent = Client::connect(server.agents, TIMEOUT);
    agent.start_robot(0, 1, "Test", -3.0);
    let mut monitor = Client::connect(server.monitors, Duration::from_millis(50));
    let mut modes = Vec::new();
    for k in 3..40 {
        let message = agent.expect();
        modes.push(play_mode(&message).unwrap_or_default());
        if k == 10 {
            monitor.send(b"(playMode PlayOn)");
            // Unknown and malformed trainer commands are ignored.
            monitor.send(b"(playmode PlayOn)(foo))((");
        }
        agent.send(b"(syn)");
    }
    assert_eq!(modes[0], "BeforeKickOff");
    assert_eq!(modes.last().unwrap(), "PlayOn", "{modes:?}");
    monitor.send(b"(killsim)");
    let stats = server
        .wait_stopped(Duration::from_secs(10))
        .expect("the server stops after (killsim)");
    assert!(stats.cycles >= 38);
    assert!(agent.closed_within(Duration::from_secs(5)));
}
