//! The scene model against the monitor streams recorded from rcssserver3d 0.7.3
//! (`../shared/conformance/`): every message applies, and the ball's and the torso's positions
//! after each message match the recorder's own reading of the stream (`data/*.csv`: game time,
//! ball and torso from the monitor). Skips when `../shared` is absent (fails with `CI=true`).

use std::collections::BTreeMap;

use sparkrl_tests::{Direction, RCSSSERVER3D_0_7_3, shared_dir, transcript};
use viewer::scene::{MessageKind, Scene};
use viewer::snapshot::{Snapshot, Team};

/// What the viewer read after each monitor message: game time to the ball and the first robot's
/// torso (the last message with that time wins, as in the recorder's tables).
type Readings = BTreeMap<i64, ([f64; 3], Option<[f64; 3]>)>;

fn millis(t: f64) -> i64 {
    (t * 1000.0).round() as i64
}

/// Applies every server-to-monitor message of `name`; returns the readings, or `None` to skip.
fn play(name: &str) -> Option<(Readings, u64)> {
    let lines = transcript(name)?;
    let mut scene = Scene::new();
    let mut readings = Readings::new();
    let mut full_states = 0;
    for line in lines
        .iter()
        .filter(|l| l.conn == "MON" && l.dir == Direction::ServerToClient)
    {
        let kind = scene
            .apply(&line.payload)
            .unwrap_or_else(|e| panic!("{name} message {}: {e}", line.cycle));
        full_states += u64::from(kind == MessageKind::FullState);
        let snap = Snapshot::of(&scene);
        let ball = snap.ball.expect("every message has the ball").pos;
        let torso = snap.robots.first().map(|r| r.torso);
        readings.insert(millis(scene.game.time), (ball, torso));
    }
    assert!(full_states >= 1, "{name}: no full state");
    Some((readings, full_states))
}

/// Rows of a recorder table: the time column and the number columns after it.
fn table(file: &str) -> Option<Vec<Vec<f64>>> {
    let path = shared_dir()?
        .join(RCSSSERVER3D_0_7_3)
        .join("data")
        .join(file);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{file}: {e}"));
    Some(
        text.lines()
            .skip(1)
            .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
            .collect(),
    )
}

fn assert_close(what: &str, t: f64, got: [f64; 3], want: &[f64]) {
    for axis in 0..3 {
        assert!(
            (got[axis] - want[axis]).abs() < 1e-6,
            "{what} at t = {t}: viewer {got:?}, recorder {want:?}"
        );
    }
}

#[test]
fn ball_positions_match_the_recorded_trajectories() {
    for (name, csv) in [
        ("A1_v2_monitor", "A1_v2_ball.csv"),
        ("A1_drop1m_monitor", "A1_drop1m_ball.csv"),
    ] {
        let Some((readings, _)) = play(name) else {
            return;
        };
        let rows = table(csv).unwrap();
        assert!(rows.len() > 200, "{csv}: {} rows", rows.len());
        for row in &rows {
            let (ball, _) = readings
                .get(&millis(row[0]))
                .unwrap_or_else(|| panic!("{name}: no message at t = {}", row[0]));
            assert_close(name, row[0], *ball, &row[1..4]);
        }
    }
}

#[test]
fn ball_and_torso_match_the_recorded_kick() {
    let Some((readings, _)) = play("A4_kick3_seed42_monitor") else {
        return;
    };
    let rows = table("A4_kick3_seed42_ball_torso.csv").unwrap();
    assert!(rows.len() > 200);
    // The torso moves a lot (the robot falls): its position checks the whole chain of
    // transforms, not only a top-level node.
    let mut fallen = false;
    for row in &rows {
        let (ball, torso) = readings
            .get(&millis(row[0]))
            .unwrap_or_else(|| panic!("no message at t = {}", row[0]));
        assert_close("ball", row[0], *ball, &row[1..4]);
        assert_close("torso", row[0], torso.expect("a robot"), &row[4..7]);
        fallen |= row[6] < 0.2;
    }
    assert!(fallen, "the recorded robot falls");
}

#[test]
fn every_recorded_monitor_stream_applies_and_finds_the_robots() {
    for name in [
        "f_monitor_monitor",
        "A1_v2_monitor",
        "A4_kick3_seed42_monitor",
    ] {
        let Some(lines) = transcript(name) else {
            return;
        };
        let mut scene = Scene::new();
        let mut seen_robot = false;
        for line in lines
            .iter()
            .filter(|l| l.conn == "MON" && l.dir == Direction::ServerToClient)
        {
            scene
                .apply(&line.payload)
                .unwrap_or_else(|e| panic!("{name} message {}: {e}", line.cycle));
            let snap = Snapshot::of(&scene);
            for robot in &snap.robots {
                if robot.team != Team::None {
                    seen_robot = true;
                    assert!(robot.unum.is_some(), "{name}: a robot without its number");
                    assert!(
                        robot.parts.len() >= 10,
                        "{name}: {} parts",
                        robot.parts.len()
                    );
                }
            }
        }
        assert!(seen_robot, "{name}: no robot with a team");
        assert!(!scene.game.play_modes.is_empty());
    }
}

#[test]
fn damaged_recorded_messages_are_refused_whole_and_never_panic() {
    let Some(lines) = transcript("A4_kick3_seed42_monitor") else {
        return;
    };
    let messages: Vec<&[u8]> = lines
        .iter()
        .filter(|l| l.conn == "MON" && l.dir == Direction::ServerToClient)
        .map(|l| l.payload.as_slice())
        .collect();
    // A fixed xorshift: the same damage on every run.
    let mut state = 0x9e37_79b9_7f4a_7c15_u64;
    let mut next = move |n: usize| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state % n as u64) as usize
    };
    let mut scene = Scene::new();
    let mut refused = 0;
    for message in &messages {
        for _ in 0..4 {
            let mut damaged = message.to_vec();
            let at = next(damaged.len());
            match next(4) {
                0 => damaged.truncate(at),
                1 => damaged[at] = b"()x 9\0"[next(6)],
                2 => damaged.insert(at, b')'),
                _ => damaged
                    .drain(at..(at + next(64)).min(damaged.len()))
                    .for_each(drop),
            }
            let before = scene.nodes().to_vec();
            let time = scene.game.time;
            if scene.apply(&damaged).is_err() {
                refused += 1;
                assert_eq!(
                    scene.nodes(),
                    &before[..],
                    "a refused message changed the tree"
                );
                assert_eq!(scene.game.time, time);
            }
            Snapshot::of(&scene);
        }
        // The undamaged message keeps the scene going.
        scene.apply(message).unwrap();
    }
    assert!(
        refused > messages.len(),
        "only {refused} of the damaged messages were refused"
    );
}
