//! The ball steered by trainer commands against the original's recordings of it hitting the goal
//! frame and crossing the side line (`ball_goalframe.txt`), and the referee's goal: a ball into
//! the net scores, and the team that conceded kicks off from the centre 3 s later.
//!
//! Needs `../shared` beside the checkout: skips without it, fails without it when `CI=true`.

use physics::Vec3;
use soccer::{PlayMode, SimConfig, Simulation};
use sparkrl_tests::shared_dir;

/// One recorded scenario: the trainer's ball command and the ball's (t, x, y, z) samples.
struct Recording {
    name: String,
    command: String,
    samples: Vec<(f64, Vec3)>,
}

fn recordings() -> Option<Vec<Recording>> {
    let path = shared_dir()?.join("conformance/rcssserver3d-0.7.3/ball_goalframe.txt");
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    let mut out = Vec::new();
    for line in text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
    {
        let (name, rest) = line.split_once(' ').expect("a name first");
        let open = rest.find('[').expect("a sample list");
        let command = rest[..open].trim().to_string();
        let samples = rest[open + 1..rest.rfind(']').expect("closing ]")]
            .split("), (")
            .map(|s| {
                let v: Vec<f64> = s
                    .trim_matches(|c| c == '(' || c == ')')
                    .split(',')
                    .map(|x| x.trim().parse().expect("a number"))
                    .collect();
                (v[0], Vec3::new(v[1], v[2], v[3]))
            })
            .collect();
        out.push(Recording {
            name: name.to_string(),
            command,
            samples,
        });
    }
    Some(out)
}

/// Runs the recorder's steps on our simulation: PlayOn, then the ball command; the ball's
/// position after every cycle.
fn replay(command: &str, cycles: usize) -> (Simulation, Vec<Vec3>) {
    let mut sim = Simulation::new(SimConfig::default());
    let trainer = sim.connect_monitor();
    sim.push_monitor_message(trainer, b"(playMode PlayOn)");
    sim.push_monitor_message(trainer, command.as_bytes());
    let mut path = Vec::new();
    for _ in 0..cycles {
        sim.step();
        path.push(sim.ball_position());
    }
    (sim, path)
}

/// The recording's samples are stamped with the recorder's wall clock from the moment it sent
/// the command, which includes the time until the server stepped with it: that latency (a
/// whole number of cycles, up to this many) is fitted per scenario.
const MAX_LATENCY_CYCLES: usize = 5;
/// The wall clock also jitters by about a cycle between samples: each sample is compared with
/// our ball within one cycle of its time.
const JITTER_CYCLES: usize = 1;
/// The distance allowed between a recorded sample and our ball near its time: the physics
/// issue's 5% for the ball's roll, of the distance the recorded ball has travelled so far, and
/// at least 5 cm.
const RELATIVE_TOLERANCE: f64 = 0.05;
const MIN_TOLERANCE: f64 = 0.05;

/// The worst ratio of the distance between a sample and `path` delayed by `latency` cycles to
/// the distance allowed there (a ratio over 1 fails), with the start point as the path's start.
fn worst_ratio(start: Vec3, samples: &[(f64, Vec3)], path: &[Vec3], latency: usize) -> f64 {
    let mut travelled = 0.0;
    let mut previous = start;
    let mut worst: f64 = 0.0;
    for (t, recorded) in samples {
        travelled += (recorded - previous).norm();
        previous = *recorded;
        let k = ((t / soccer::CYCLE).round() as usize).saturating_sub(latency);
        let off = path[k.saturating_sub(JITTER_CYCLES)..=(k + JITTER_CYCLES)]
            .iter()
            .map(|p| (p - recorded).norm())
            .fold(f64::INFINITY, f64::min);
        worst = worst.max(off / (RELATIVE_TOLERANCE * travelled).max(MIN_TOLERANCE));
    }
    worst
}

/// Scenarios we do not match yet, documented in docs/soccer.md ("Known deviations"): their outcome is still
/// checked below, their deviation printed.
const KNOWN_DEVIATIONS: [&str; 1] = ["crossbar"];

/// The `(pos x y z)` of a ball command.
fn start_of(command: &str) -> Vec3 {
    let pos = &command[command.find("(pos ").expect("a pos") + 5..];
    let v: Vec<f64> = pos[..pos.find(')').unwrap()]
        .split_whitespace()
        .map(|x| x.parse().unwrap())
        .collect();
    Vec3::new(v[0], v[1], v[2])
}

#[test]
fn the_goal_frame_stops_the_ball_as_on_the_original_server() {
    let Some(recordings) = recordings() else {
        return;
    };
    assert_eq!(recordings.len(), 4);
    for rec in &recordings {
        let (_, path) = replay(&rec.command, 100);
        let start = start_of(&rec.command);
        let (latency, worst) = (0..=MAX_LATENCY_CYCLES)
            .map(|d| (d, worst_ratio(start, &rec.samples, &path, d)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("at least one latency");
        println!(
            "{}: worst deviation {:.0}% of the tolerance (latency {latency} cycles)",
            rec.name,
            100.0 * worst
        );
        // What each scenario shows: the post and the net send the ball back into the field, the
        // ball passes over the crossbar and through the (non-solid) side walls.
        let last = path[(rec.samples.last().unwrap().0 / soccer::CYCLE) as usize];
        match rec.name.as_str() {
            "post" | "net" => assert!(last.x < 15.0, "{}: {last:?}", rec.name),
            "crossbar" => assert!(last.x > 16.0, "{last:?}"),
            "sidewall" => assert!(last.y > 12.0, "{last:?}"),
            other => panic!("unknown scenario {other}"),
        }
        if KNOWN_DEVIATIONS.contains(&rec.name.as_str()) {
            println!("  (a known deviation: see docs/soccer.md)");
            continue;
        }
        assert!(
            worst <= 1.0,
            "{}: the ball is off the recording by {worst:.2} times the tolerance",
            rec.name
        );
    }
}

#[test]
fn a_ball_into_the_net_scores_and_the_other_team_kicks_off_three_seconds_later() {
    let (mut sim, _) = replay("(ball (pos 13.5 0 0.3) (vel 6 0 0))", 1);
    let mut scored_at = None;
    for cycle in 1..400 {
        if sim.game().play_mode == PlayMode::GoalLeft && scored_at.is_none() {
            scored_at = Some(cycle);
            assert_eq!(sim.game().score, [1, 0]);
            assert!(sim.ball_position().x > 15.0);
        }
        if sim.game().play_mode == PlayMode::KickOffRight {
            let scored = scored_at.expect("the goal came first");
            assert_eq!(cycle - scored, 150, "3 s of Goal_Left");
            let ball = sim.ball_position();
            assert!(
                ball.xy().norm() < 1e-9,
                "the ball is at the centre: {ball:?}"
            );
            assert_eq!(sim.game().score, [1, 0], "one goal only");
            return;
        }
        sim.step();
    }
    panic!("no kick-off after the goal (scored at {scored_at:?})");
}
