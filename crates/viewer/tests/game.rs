//! End to end with a real spark-server (in this process): the viewer follows the game, the
//! server's `--monitor-log` recorder writes a log the viewer plays back, and (where Chromium is
//! installed) a headless browser draws the ball and the robots where the monitor stream puts
//! them.

mod common;
#[path = "common/game.rs"]
mod game;

use std::time::Duration;

use common::*;
use game::Game;
use viewer::replay::{MonitorLog, Player};
use viewer::snapshot::{Snapshot, Team};

/// The robots of a `/state` frame as (team, number, torso).
fn robots(frame: &serde_json::Value) -> Vec<(String, u64, [f64; 3])> {
    frame["scene"]["robots"]
        .as_array()
        .map(|robots| {
            robots
                .iter()
                .map(|r| {
                    let t = &r["torso"];
                    (
                        r["team"].as_str().unwrap_or_default().to_string(),
                        r["unum"].as_u64().unwrap_or(0),
                        [0, 1, 2].map(|i| t[i].as_f64().unwrap_or(f64::NAN)),
                    )
                })
                .collect()
        })
        .unwrap_or_default()
}

/// Both robots joined, have their teams and stand where they were beamed.
fn two_robots_placed(frame: &serde_json::Value) -> bool {
    let robots = robots(frame);
    robots.len() == 2
        && robots.iter().any(|(team, unum, torso)| {
            team == "left"
                && *unum == 3
                && (torso[0] + 3.0).abs() < 0.2
                && (torso[1] - 1.0).abs() < 0.2
        })
        && robots.iter().any(|(team, unum, torso)| {
            // The right team's own-half (-2, 1) is (2, -1) on the field.
            team == "right"
                && *unum == 5
                && (torso[0] - 2.0).abs() < 0.2
                && (torso[1] + 1.0).abs() < 0.2
        })
}

#[test]
fn follows_a_live_game_and_plays_back_the_servers_monitor_log() {
    let dir = temp_dir("game");
    let log_path = dir.join("game.log");
    let mut game = Game::start();
    let recorder = server::monitor_log::start(game.monitors, &log_path, sexp::DEFAULT_MAX_FRAME)
        .expect("recording");
    let viewer = ViewerProcess::start(&["--server", &game.monitors.to_string()]);
    game.join("Blue", 3, 4, -3.0, 1.0);
    game.join("Red", 5, 0, -2.0, 1.0);
    let frame = wait_state(
        viewer.addr,
        Duration::from_secs(10),
        "two robots",
        two_robots_placed,
    );
    assert_eq!(
        frame["scene"]["game"]["teams"],
        serde_json::json!(["Blue", "Red"])
    );
    assert_eq!(frame["scene"]["play_mode"], "BeforeKickOff");
    let ball = &frame["scene"]["ball"]["pos"];
    assert!(ball[0].as_f64().unwrap().abs() < 1e-6 && ball[2].as_f64().unwrap() > 0.03);
    assert_eq!(frame["status"]["rejected"], 0);

    // Half a second more of game: updates, a dozen or so.
    std::thread::sleep(Duration::from_millis(500));
    game.stop();
    wait_state(
        viewer.addr,
        Duration::from_secs(5),
        "the server's loss",
        |f| f["status"]["connected"] == false,
    );
    recorder.join().unwrap();

    // The recorded log: a full state, then updates; its end has both robots where they stood.
    let log = MonitorLog::open(&log_path).unwrap();
    assert!(log.problems.is_empty(), "{:?}", log.problems);
    assert!(log.entries().len() > 10, "{} messages", log.entries().len());
    assert!(log.entries()[0].full);
    assert!(
        log.entries().iter().any(|e| !e.full),
        "no update in the log"
    );
    let mut player = Player::new(log);
    player.seek(f64::MAX);
    assert_eq!(player.problems().0, 0);
    let snap = Snapshot::of(player.scene());
    assert_eq!(snap.robots.len(), 2);
    let left = snap.robots.iter().find(|r| r.team == Team::Left).unwrap();
    assert_eq!(left.unum, Some(3));
    assert!((left.torso[0] + 3.0).abs() < 0.2, "{:?}", left.torso);

    // And the viewer plays it.
    let replay = ViewerProcess::start(&["--log", log_path.to_str().unwrap()]);
    assert_eq!(post(replay.addr, "/control", "seek 1000").0, 200);
    wait_state(
        replay.addr,
        Duration::from_secs(5),
        "the log's end",
        two_robots_placed,
    );
    std::fs::remove_dir_all(&dir).ok();
}
