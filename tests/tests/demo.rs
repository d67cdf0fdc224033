//! The demo end to end (what `scripts/demo` runs): the real server on free ports, the demo's
//! watcher and kicker as its clients, the kicker also a trainer on the monitor port. The kick must
//! reach the ball.

mod common;

use std::time::Duration;

use agent::demo::{self, DemoOptions, KICKER_BEAM, Role};
use common::TestServer;

#[test]
fn the_demo_kicker_kicks_the_ball_the_watcher_sees_it_move() {
    let server = TestServer::start_sync(Duration::from_secs(5));
    let options = |role, team: &str, robot_type, beam, messages| DemoOptions {
        host: server.agents.ip().to_string(),
        port: server.agents.port(),
        monitor_port: server.monitors.port(),
        team: team.to_string(),
        unum: 1,
        robot_type,
        role,
        beam,
        messages,
    };
    let watcher = options(Role::Watcher, "Watchers", 0, [-3.0, 0.0, 0.0], 300);
    let kicker = options(Role::Kicker, "Kickers", 4, KICKER_BEAM, 400);
    let watching = std::thread::spawn(move || demo::run(&watcher));
    let kicker = demo::run(&kicker).expect("the kicker's session");
    let watcher = watching
        .join()
        .expect("watcher thread")
        .expect("the watcher's session");
    assert_eq!(kicker.trainer_commands, 2, "PlayOn and the ball placement");
    let (placed, localised) = kicker.ball_placed.expect("the kicker placed the ball");
    assert!(
        localised,
        "the kicker localised itself before placing the ball"
    );
    // The right-team kicker stands near (0.2, 0): the ball goes just in front of it.
    assert!(
        placed[0].abs() < 0.15 && placed[1].abs() < 0.2,
        "{placed:?}"
    );
    assert_eq!(watcher.play_mode, "PlayOn");
    let before = watcher
        .ball_before
        .expect("the watcher saw the placed ball");
    assert!(
        (before[0] - placed[0]).abs() < 0.1 && (before[1] - placed[1]).abs() < 0.1,
        "seen at {before:?}, placed at {placed:?}"
    );
    // An untouched ball stays put; the kick has moved it 0.25-2.9 m in every run so far.
    let moved = watcher
        .ball_displacement()
        .expect("the watcher saw the ball at the end");
    println!("the kick moved the ball {moved:.2} m");
    assert!(moved > 0.1, "the kick missed: the ball moved {moved:.2} m");
    assert!(!watcher.fell, "the watcher only stands");
    server.stop();
}
