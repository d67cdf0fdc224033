//! Prints one fast-motion or joint scenario message by message, ours beside the original's: the worst
//! joint error, ACC, GYR and each FRP's vertical force. A diagnostic for finding where a replay parts.
//!
//! `cargo run --release -p fidelity --example trace -- P4_type4_chirp_toes [--from 20] [--to 300]`
//!
//! A recording of one's own (the conformance text format, connection `A1`) with `--file PATH`; `--ball X,Y`
//! puts a ball at rest there from the first replayed cycle (a game's ball at kick-off).
//!
//! `--digits N` prints our own readings instead of the table, one message a line (`k`, a tab, then `GYR`,
//! `ACC`, every `HJ` and the `FRP`s in the original's s-expression syntax), each number the `f32` our
//! perceptors send, with N significant digits: beside an original instrumented to print more than two
//! decimals, this shows how far the replays agree below the recordings' print (docs/fidelity-hiprec.md).

use anyhow::Context;
use clap::Parser;
use fidelity::harness::{BallPlacement, OriginalPlacement, Replay, ReplayOptions, SimPercept};
use fidelity::scenarios::recordings_dir;
use fidelity::transcript::Transcript;
use physics::Vec3;
use soccer::SimConfig;

/// Trace a replay against its recording.
#[derive(Parser)]
struct Args {
    /// Transcript name (without `.txt`) in the shared recordings.
    #[arg(required_unless_present = "file", default_value = "")]
    name: String,
    /// A transcript file to replay instead of a shared recording.
    #[arg(long)]
    file: Option<std::path::PathBuf>,
    /// A ball at rest at X,Y (m) from the first replayed cycle.
    #[arg(long, value_delimiter = ',')]
    ball: Option<Vec<f64>>,
    /// First message to print.
    #[arg(long, default_value_t = 0)]
    from: u32,
    /// Last message to print.
    #[arg(long, default_value_t = 300)]
    to: u32,
    /// Also print these joints (perceptor names, comma separated).
    #[arg(long, default_value = "")]
    joints: String,
    /// Print each FRP's full force and centre, not only the vertical force.
    #[arg(long)]
    full_frp: bool,
    /// Print our readings with this many significant digits instead of the table (see above).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=17))]
    digits: Option<u32>,
    /// Place the robot as the original placed it in the fast-motion recordings P1-P5 (spawn, init, beam
    /// with the seed-42 beam noise, all in single precision), as the fidelity scenarios do for them.
    #[arg(long)]
    original_placement: bool,
}

/// `v` as the `f32` a perceptor sends, with `digits` significant digits (scientific notation).
fn sig(v: f64, digits: u32) -> String {
    let precision = digits.saturating_sub(1) as usize;
    format!("{:.*e}", precision, v as f32)
}

/// Three values as [`sig`] numbers separated by spaces.
fn sig3(v: [f64; 3], digits: u32) -> String {
    v.map(|x| sig(x, digits)).join(" ")
}

/// One message of our readings in the original's syntax, every number with `digits` significant digits.
fn dump(model: &nao::RobotModel, sim: &SimPercept, digits: u32) -> String {
    let mut line = format!(
        "{}\t(GYR (n torso) (rt {}))(ACC (n torso) (a {}))",
        sim.index,
        sig3([sim.gyr.x, sim.gyr.y, sim.gyr.z], digits),
        sig3([sim.acc.x, sim.acc.y, sim.acc.z], digits)
    );
    for (joint, angle) in model.joints().iter().zip(&sim.joints) {
        line.push_str(&format!(
            "(HJ (n {}) (ax {}))",
            joint.perceptor,
            sig(*angle, digits)
        ));
    }
    for (m, frp) in model.frps().iter().zip(&sim.frps) {
        if let Some(v) = frp {
            line.push_str(&format!(
                "(FRP (n {}) (c {}) (f {}))",
                m.name,
                sig3([v.centre.x, v.centre.y, v.centre.z], digits),
                sig3([v.force.x, v.force.y, v.force.z], digits)
            ));
        }
    }
    line
}

/// One FRP reading: the vertical force, or centre and force in full.
fn show(full: bool, centre: [f64; 3], force: [f64; 3]) -> String {
    if full {
        format!(
            "c({:.3},{:.3},{:.3})f({:.1},{:.1},{:.1})",
            centre[0], centre[1], centre[2], force[0], force[1], force[2]
        )
    } else {
        format!("{:.1}", force[2])
    }
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let path = match &args.file {
        Some(file) => file.clone(),
        None => recordings_dir()
            .context("no ../shared recordings")?
            .join(format!("{}.txt", args.name)),
    };
    let t = Transcript::read(&path, "A1")?;
    let mut options = ReplayOptions::default();
    if args.original_placement {
        options.original_placement = Some(OriginalPlacement::seed42_first_left_agent());
    }
    if let Some(b) = &args.ball {
        let first = Replay::new(&t, &options)?.next_message();
        options.ball = Some(BallPlacement {
            message: first,
            position: Vec3::new(b[0], b[1], SimConfig::default().ball_radius),
            velocity: Vec3::zeros(),
        });
    }
    let mut replay = Replay::new(&t, &options)?;
    let ours = replay.run_until(args.to)?;
    let model = replay.robot.model();
    if let Some(digits) = args.digits {
        for sim in ours.iter().filter(|p| p.index >= args.from) {
            println!("{}", dump(model, sim, digits));
        }
        return Ok(());
    }
    let extra: Vec<&str> = args.joints.split(',').filter(|s| !s.is_empty()).collect();
    for sim in ours.iter().filter(|p| p.index >= args.from) {
        let Some(r) = t.percept(sim.index) else {
            continue;
        };
        let mut worst = ("", 0.0f64);
        let mut cols = String::new();
        for (j, joint) in model.joints().iter().enumerate() {
            if let Some(a) = r.joint(&joint.perceptor) {
                let e = sim.joints[j] - a;
                if e.abs() > worst.1.abs() {
                    worst = (&joint.perceptor, e);
                }
                if extra.contains(&joint.perceptor.as_str()) {
                    cols.push_str(&format!(
                        " {}={:.2}/{:.2}",
                        joint.perceptor, sim.joints[j], a
                    ));
                }
            }
        }
        let acc = r.acc.unwrap_or_default();
        let gyr = r.gyr.unwrap_or_default();
        let mut frp = String::new();
        for (f, m) in model.frps().iter().enumerate() {
            let full = args.full_frp;
            let o = sim.frps[f]
                .map(|v| {
                    show(
                        full,
                        [v.centre.x, v.centre.y, v.centre.z],
                        [v.force.x, v.force.y, v.force.z],
                    )
                })
                .unwrap_or("-".into());
            let x = r
                .frp(&m.name)
                .map(|v| show(full, v.centre, v.force))
                .unwrap_or("-".into());
            frp.push_str(&format!(" {}={o}/{x}", m.name));
        }
        println!(
            "{:3} {}={:+.2} acc {:6.2} {:6.2} {:6.2} / {:6.2} {:6.2} {:6.2} gyr {:7.1} {:7.1} {:7.1} / {:7.1} {:7.1} {:7.1}{frp}{cols}",
            sim.index,
            worst.0,
            worst.1,
            sim.acc.x,
            sim.acc.y,
            sim.acc.z,
            acc[0],
            acc[1],
            acc[2],
            sim.gyr.x,
            sim.gyr.y,
            sim.gyr.z,
            gyr[0],
            gyr[1],
            gyr[2]
        );
    }
    Ok(())
}
