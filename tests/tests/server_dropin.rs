//! What tools written for rcssserver3d rely on (issue 15): a monitor connection that is only
//! used to send trainer commands and never read is kept, however long, with its messages
//! dropped, one log episode of it, and its commands still obeyed.

mod common;

use std::time::Duration;

use common::{Client, TestServer, connect_trainer, play_mode, sync_config_without_stall_timeout};

const TIMEOUT: Duration = Duration::from_secs(10);

#[test]
fn a_monitor_that_never_reads_is_kept_through_10000_cycles_and_its_commands_still_work() {
    let server = TestServer::start(sync_config_without_stall_timeout());
    // The trainer: it writes commands and never reads a byte.
    let (trainer_socket, mut trainer) = connect_trainer(server.monitors);
    let mut agent = Client::connect(server.agents, TIMEOUT);
    agent.start_robot(0, 1, "Solo", -3.0);
    const CYCLES: u32 = 10_000;
    for cycle in 0..CYCLES {
        let message = agent.expect();
        if cycle % 2 == 0 {
            // Full states (tens of kilobytes each) fill the trainer's socket buffers quickly.
            trainer.write_frame(b"(reqfullstate)").unwrap();
        }
        if cycle + 2 == CYCLES {
            assert_eq!(play_mode(&message).as_deref(), Some("BeforeKickOff"));
            // After 10 000 cycles of not reading, its command is still obeyed.
            trainer.write_frame(b"(playMode PlayOn)").unwrap();
        }
        agent.send(b"(syn)");
    }
    // The command is realised by the step the agent's next (syn) triggers, and shows in the
    // message after the next (the original's latency): it must not wait in the trainer's
    // socket behind the agent.
    let mut seen = None;
    for _ in 0..3 {
        let message = agent.expect();
        seen = play_mode(&message);
        if seen.as_deref() == Some("PlayOn") {
            break;
        }
        agent.send(b"(syn)");
    }
    assert_eq!(seen.as_deref(), Some("PlayOn"), "the trainer's command");
    drop(trainer);
    let stats = server.stop();
    // A monitor message every second cycle: most of them were dropped (its buffers hold a few
    // hundred), in one episode, and the connection was never closed for it.
    assert!(
        stats.dropped_messages > u64::from(CYCLES) / 2 - 1000,
        "{stats:?}"
    );
    assert_eq!(stats.drop_episodes, 1, "one episode of dropping: {stats:?}");
    assert_eq!(stats.stalls, 0, "{stats:?}");
    drop(trainer_socket);
}

#[test]
fn a_trainer_command_sent_before_an_agents_syn_is_realised_by_that_step() {
    // FCPCodebase's gyms beam through the monitor port and then sync the agent: the command
    // must be taken before the step that the (syn) releases, every time.
    let server = TestServer::start(sync_config_without_stall_timeout());
    let (trainer_socket, mut trainer) = connect_trainer(server.monitors);
    let mut agent = Client::connect(server.agents, TIMEOUT);
    agent.start_robot(0, 1, "Solo", -3.0);
    // Each cycle a different mode, then the (syn): the modes the messages report must be the
    // commands' sequence shifted by one fixed latency, with no command a step late.
    let modes = ["PlayOn", "BeforeKickOff"];
    let mut reported = Vec::new();
    const CYCLES: usize = 400;
    for cycle in 0..CYCLES + 4 {
        let message = agent.expect();
        reported.push(play_mode(&message).unwrap_or_default());
        if cycle < CYCLES {
            let command = format!("(playMode {})", modes[cycle % 2]);
            trainer.write_frame(command.as_bytes()).unwrap();
        }
        agent.send(b"(syn)");
    }
    let latency = (1..4)
        .find(|&d| reported[d] == modes[0] && reported[d + 1] == modes[1])
        .expect("the first commands show");
    for cycle in 0..CYCLES {
        assert_eq!(
            reported[cycle + latency],
            modes[cycle % 2],
            "the command of cycle {cycle} was late: {:?}",
            &reported[cycle..cycle + latency + 2]
        );
    }
    drop(trainer_socket);
    server.stop();
}
