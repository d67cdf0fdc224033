//! Replays one agent connection of a recorded game (the conformance text format, connection `A1`)
//! through our whole `soccer::Simulation`, open loop: every client frame is pushed before the second
//! step after the message it replied to (a reply to message k acts in the step of k + 2, as on both
//! servers), a trainer `(playMode PlayOn)` before the step of the first message that
//! shows PlayOn, and our percept is compared with the recorded one. Recorded on our own server with
//! the same seed and configuration, the replay reproduces the game step for step, which makes a
//! real agent's game (a fall, a get-up) available in process for a closer look.
//!
//! `cargo run --release -p fidelity --example game_replay -- FILE [--seed 42] [--beam-noise 0]
//! [--beam-noise-angle DEG] [--from K] [--to K] [--joints raj1,raj2] [--probe raj1] [--ball-contacts]`
//!
//! A recording made with the server's default beam noise replays with `--beam-noise 0.05
//! --beam-noise-angle 10`. `--ball-contacts` prints, after every step from `--from` on, each contact
//! of the ball with a part of the robot (which part, the force on the ball, the ball's speed).

use anyhow::Context;
use clap::Parser;
use fidelity::transcript::Transcript;
use soccer::{SimConfig, Simulation};
use sparkrl_tests::{Direction, read_transcript};

/// Replay a recorded game's agent through the simulation.
#[derive(Parser)]
struct Args {
    /// The transcript file.
    file: std::path::PathBuf,
    /// The simulation's seed.
    #[arg(long, default_value_t = 42)]
    seed: u64,
    /// Beam noise (xy in m and angle in degrees, both set to this value; the default is none).
    #[arg(long, default_value_t = 0.0)]
    beam_noise: f64,
    /// Beam noise of the angle alone (degrees), when it differs from `--beam-noise`.
    #[arg(long)]
    beam_noise_angle: Option<f64>,
    /// Print every contact of the ball with the robot after each step.
    #[arg(long)]
    ball_contacts: bool,
    /// First message to print.
    #[arg(long, default_value_t = 0)]
    from: u32,
    /// Last message to replay.
    #[arg(long, default_value_t = u32::MAX)]
    to: u32,
    /// The trainer's PlayOn goes in this many steps before the first recorded PlayOn message is made
    /// (1: just before the step that makes it, as our server's recordings need).
    #[arg(long, default_value_t = 1)]
    play_on_lead: u32,
    /// Print this joint's motor command, its angle to full precision and its rate, and every contact
    /// of the robot's parts, after each step (perceptor name).
    #[arg(long)]
    probe: Option<String>,
    /// Joints to print beside the recording (perceptor names, comma separated).
    #[arg(long, default_value = "")]
    joints: String,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let lines = read_transcript(&args.file).context("reading the transcript")?;
    let recorded = Transcript::from_lines(&lines, "A1");
    let play_on = recorded
        .percepts
        .iter()
        .find(|p| p.play_mode.as_deref() == Some("PlayOn"))
        .map(|p| p.index);
    let config = SimConfig {
        seed: args.seed,
        beam_noise_xy: args.beam_noise,
        beam_noise_angle: args.beam_noise_angle.unwrap_or(args.beam_noise),
        ..SimConfig::default()
    };
    let mut sim = Simulation::new(config);
    let monitor = sim.connect_monitor();
    let agent = sim.connect_agent();
    let frames: Vec<(u32, Vec<u8>)> = lines
        .iter()
        .filter(|l| l.conn == "A1" && l.dir == Direction::ClientToServer)
        .map(|l| (l.cycle, l.payload.clone()))
        .collect();
    let extra: Vec<&str> = args.joints.split(',').filter(|s| !s.is_empty()).collect();
    let mut next = 0;
    let mut received = 0u32;
    let mut worst = 0.0f64;
    let mut idle = 0;
    let mut last_angle = f64::NAN;
    // rcssserver3d's and our server's order: the percepts of a step go out, the next step runs while
    // the agent thinks, its reply is realised before the step after (a reply to message k acts in the
    // step of message k + 2).
    let last = recorded.percepts.last().map_or(0, |p| p.index).min(args.to);
    while received < last && idle < 1000 {
        while next < frames.len() && (frames[next].0 == 0 || frames[next].0 < received) {
            sim.push_agent_message(agent, &frames[next].1);
            next += 1;
        }
        if play_on == Some(received + args.play_on_lead) {
            sim.push_monitor_message(monitor, b"(playMode PlayOn)");
        }
        sim.step();
        sim.release_percepts();
        let Some(text) = sim.percept(agent).map(<[u8]>::to_vec) else {
            idle += 1;
            continue;
        };
        idle = 0;
        received += 1;
        let ours = Transcript::from_lines(
            &[sparkrl_tests::Line {
                cycle: received,
                dir: Direction::ServerToClient,
                conn: "A1".into(),
                t_wall: 0.0,
                len: text.len() as i64,
                payload: text.to_vec(),
                note: None,
            }],
            "A1",
        );
        let (Some(o), Some(r)) = (ours.percepts.first(), recorded.percept(received)) else {
            continue;
        };
        let mut max = ("", 0.0f64);
        for (name, a) in &r.joints {
            if let Some(b) = o.joint(name)
                && (b - a).abs() > max.1.abs()
            {
                max = (name, b - a);
            }
        }
        worst = worst.max(max.1.abs());
        if received >= args.from {
            let cols: String = extra
                .iter()
                .map(|j| {
                    format!(
                        " {j}={:.2}/{:.2}",
                        o.joint(j).unwrap_or(f64::NAN),
                        r.joint(j).unwrap_or(f64::NAN)
                    )
                })
                .collect();
            let g = |p: &fidelity::Percept| p.gyr.unwrap_or_default();
            if let Some(name) = &args.probe {
                probe(&sim, agent, name, &mut last_angle);
            }
            if args.ball_contacts {
                ball_contacts(&sim, agent, received);
            }
            println!(
                "{received:4} {}={:+.2} gyr {:7.1} {:7.1} {:7.1} / {:7.1} {:7.1} {:7.1}{cols}",
                max.0,
                max.1,
                g(o)[0],
                g(o)[1],
                g(o)[2],
                g(r)[0],
                g(r)[1],
                g(r)[2]
            );
        }
    }
    println!("messages {received}, worst joint difference {worst:.3} deg");
    Ok(())
}

/// One line about joint `name` of the agent's robot and its parts' contacts after the last step.
fn probe(sim: &Simulation, agent: soccer::AgentId, name: &str, last_angle: &mut f64) {
    let Some(robot) = sim.robot(agent) else {
        return;
    };
    let world = sim.world();
    let model = robot.model();
    let Some(index) = model.joints().iter().position(|j| j.perceptor == name) else {
        return;
    };
    let joint = robot.joints()[index];
    let angle = world.hinge_angle(joint).to_degrees();
    let step_deg = 0.02_f64.to_degrees();
    let mut line = format!(
        "  probe {name}: cmd {:+.4} deg/step, angle {angle:.4}, moved {:+.4}, rate {:+.4} deg/step;",
        world.hinge_velocity(joint) * step_deg,
        angle - *last_angle,
        world.hinge_rate(joint) * step_deg,
    );
    *last_angle = angle;
    for (b, part) in model.bodies().iter().enumerate() {
        let Some(g) = robot.geoms()[b] else {
            continue;
        };
        let contacts: Vec<_> = world.geom_contacts(g).collect();
        if contacts.is_empty() {
            continue;
        }
        let fz: f64 = contacts.iter().map(|c| c.force.z).sum();
        let ft: f64 = contacts
            .iter()
            .map(|c| (c.force.x * c.force.x + c.force.y * c.force.y).sqrt())
            .sum();
        line.push_str(&format!(
            " {}:{} fz {fz:.2} ft {ft:.2}",
            part.name,
            contacts.len()
        ));
    }
    println!("{line}");
}

/// One line per robot part that touches the ball after the last step: the force on the ball and
/// the ball's position and speed.
fn ball_contacts(sim: &Simulation, agent: soccer::AgentId, message: u32) {
    let (Some(robot), ball) = (sim.robot(agent), sim.state().ball) else {
        return;
    };
    let world = sim.world();
    let model = robot.model();
    for (b, part) in model.bodies().iter().enumerate() {
        let Some(g) = robot.geoms()[b] else {
            continue;
        };
        let (force, n) = world
            .geom_contacts(g)
            .filter(|c| c.other == ball.geom)
            .fold((physics::Vec3::zeros(), 0), |(f, n), c| {
                (f - c.force, n + 1)
            });
        if n == 0 {
            continue;
        }
        let p = ball.position(world);
        let v = ball.velocity(world);
        println!(
            "  ball {message}: {} x{n} force on ball {:+.2} {:+.2} {:+.2} N; ball at {:.4} {:.4} {:.4}, speed {:.3} m/s",
            part.name,
            force.x,
            force.y,
            force.z,
            p.x,
            p.y,
            p.z,
            v.norm()
        );
    }
}
