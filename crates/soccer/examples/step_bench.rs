//! Physics cost per robot and step: N type-0 NAOs and a ball on one field, stepped M times by 0.02 s.
//!
//! `cargo run --release -p soccer --example step_bench -- --robots N --steps M [--chirp]`
//!
//! Prints `step_bench robots=N steps=M us_per_robot_step=X`, where X is the stepping thread's CPU time per
//! robot and step (Linux `/proc/thread-self/schedstat`; wall time where that is unavailable), so that other
//! work on a shared machine disturbs it less; the wall time goes to stderr. With `--with-one` it first runs
//! the same configuration with one robot and also prints the ratio of the two per-step costs (both from this
//! run).

use clap::Parser;
use nao::{BEAM_HEIGHT, Robot, robot_model, upright};
use physics::{CollisionGroup, Iso3, Vec3, World, WorldParams};
use soccer::SimConfig;
use soccer::ball::Ball;
use soccer::field::add_ground;
use std::time::Instant;

/// Benchmark the physics with several NAOs on one field.
#[derive(Parser)]
struct Args {
    /// Number of type-0 robots.
    #[arg(long, default_value_t = 1)]
    robots: usize,
    /// Number of 0.02 s steps to time.
    #[arg(long, default_value_t = 1000)]
    steps: usize,
    /// Drive every joint with a chirp of velocity commands instead of standing still.
    #[arg(long)]
    chirp: bool,
    /// Turn ODE-style auto-disable off (the original keeps it on, so resting robots cost almost nothing).
    #[arg(long)]
    no_auto_disable: bool,
    /// Also run one robot first and print the cost ratio N robots / 1 robot.
    #[arg(long)]
    with_one: bool,
    /// Run each configuration this many times and report the fastest (the machine is shared).
    #[arg(long, default_value_t = 1)]
    repeat: usize,
    /// Use the physics' general block LDL^T for every island instead of the default tree solver (to
    /// compare the two; docs/physics.md).
    #[arg(long)]
    general_solver: bool,
    /// Also print a digest of the final state (every body's pose and velocities, bit for bit), so that a
    /// change meant to keep the arithmetic can be checked to give the same trajectory.
    #[arg(long)]
    digest: bool,
}

/// FNV-1a over the bits of every robot body's and the ball's position, orientation and velocities.
fn state_digest(world: &World, team: &[Robot], ball: &Ball) -> u64 {
    let bodies = team.iter().flat_map(|r| r.bodies().iter().copied());
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for body in bodies.chain(std::iter::once(ball.body)) {
        let pose = world.body_pose(body);
        let q = pose.rotation.coords;
        let values = pose.translation.vector.iter().chain(q.iter());
        let velocities = world.body_linvel(body);
        let spins = world.body_angvel(body);
        for v in values.chain(velocities.iter()).chain(spins.iter()) {
            for byte in v.to_bits().to_le_bytes() {
                hash = (hash ^ u64::from(byte)).wrapping_mul(0x0100_0000_01b3);
            }
        }
    }
    hash
}

/// The chirp's velocity command (rad/s) for joint `j` of robot `r` at time `t`: a sine whose frequency sweeps
/// from 0.2 to 2 Hz over 20 s, with a phase per joint and robot.
fn chirp(t: f64, r: usize, j: usize) -> f64 {
    let sweep = 0.2 + 1.8 * (t % 20.0) / 20.0;
    let phase = 0.7 * j as f64 + 1.3 * r as f64;
    1.5 * (std::f64::consts::TAU * sweep * t + phase).sin()
}

/// CPU time of this thread in seconds, if the system reports it.
fn thread_cpu_seconds() -> Option<f64> {
    // The kernel brings a running thread's CPU time up to date only at a scheduler tick or a
    // context switch, so a plain read can be a tick (4 ms here: 4 us per robot step of a
    // 1000-step one-robot run) stale; a yield updates it first.
    std::thread::yield_now();
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let nanos: f64 = text.split_whitespace().next()?.parse().ok()?;
    Some(nanos * 1e-9)
}

/// Runs [`run_once`] `--repeat` times, prints the result line with the fastest run and returns it.
fn run(args: &Args, robots: usize) -> anyhow::Result<f64> {
    let mut best = f64::INFINITY;
    for _ in 0..args.repeat.max(1) {
        best = best.min(run_once(args, robots)?);
    }
    println!(
        "step_bench robots={robots} steps={} us_per_robot_step={best:.2}",
        args.steps
    );
    Ok(best)
}

/// Builds the field, steps it and returns the microseconds per robot and step.
fn run_once(args: &Args, robots: usize) -> anyhow::Result<f64> {
    let mut params = WorldParams::default();
    if args.no_auto_disable {
        params.auto_disable = None;
    }
    if args.general_solver {
        params.tree_solver = false;
    }
    let mut world = World::new(params);
    add_ground(&mut world);
    let model = robot_model(0)?;
    let mut team: Vec<Robot> = (0..robots)
        .map(|i| {
            // Two rows across the own half, 1.5 m apart, facing +x like a beam with angle 0.
            let (x, y) = (
                -13.0 + 2.0 * (i / 2) as f64,
                if i % 2 == 0 { -1.5 } else { 1.5 },
            );
            let pose = Iso3::from_parts(
                Vec3::new(x, y, BEAM_HEIGHT).into(),
                upright(-std::f64::consts::FRAC_PI_2),
            );
            Robot::build(&mut world, model, pose, CollisionGroup(i as u32 + 1))
        })
        .collect();
    let config = SimConfig::default();
    let ball = Ball::add(&mut world, &config, Vec3::new(0.0, 0.0, config.ball_radius));
    ball.place(
        &mut world,
        Vec3::new(0.0, 0.0, config.ball_radius),
        Vec3::new(1.0, 0.3, 0.0),
    );
    let gravity = world.params().gravity;
    let started = Instant::now();
    let cpu_started = thread_cpu_seconds();
    let (mut island_steps, mut iterations) = (0usize, 0usize);
    for step in 0..args.steps {
        let t = step as f64 * 0.02;
        for (r, robot) in team.iter_mut().enumerate() {
            robot.update_accelerometer(&world, 0.02, gravity);
            if args.chirp {
                for j in 0..robot.joints().len() {
                    robot.command_joint_velocity(&mut world, j, chirp(t, r, j));
                }
            }
        }
        world.step(0.02)?;
        let stats = world.stats();
        island_steps += stats.islands;
        iterations += stats.factorizations;
        for robot in team.iter_mut() {
            robot.update_force_sensors(&world, &[ball.geom]);
        }
    }
    let wall = started.elapsed().as_secs_f64();
    let elapsed = match (cpu_started, thread_cpu_seconds()) {
        (Some(a), Some(b)) => b - a,
        _ => wall,
    };
    let awake: usize = team
        .iter()
        .map(|r| {
            r.bodies()
                .iter()
                .filter(|&&b| world.body_enabled(b))
                .count()
        })
        .sum();
    let fallen = team
        .iter()
        .filter(|r| r.torso_pose(&world).translation.z < 0.25)
        .count();
    if args.digest {
        println!(
            "step_bench robots={robots} state_digest={:016x}",
            state_digest(&world, &team, &ball)
        );
    }
    let per_step = 1e6 / (args.steps as f64 * robots as f64);
    eprintln!(
        "(robots={robots}: cpu {:.2} us, wall {:.2} us per robot step; {awake} robot bodies awake at the end, {fallen} robots fallen; {:.2} active-set iterations per island step)",
        elapsed * per_step,
        wall * per_step,
        iterations as f64 / island_steps.max(1) as f64
    );
    Ok(elapsed * 1e6 / (args.steps as f64 * robots as f64))
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    anyhow::ensure!(
        args.robots >= 1 && args.steps >= 1,
        "--robots and --steps must be at least 1"
    );
    let one = if args.with_one && args.robots != 1 {
        Some(run(&args, 1)?)
    } else {
        None
    };
    let many = run(&args, args.robots)?;
    if let Some(one) = one {
        let ratio = many * args.robots as f64 / one;
        println!(
            "step_bench ratio robots={}/1 step_cost_ratio={ratio:.2}",
            args.robots
        );
    }
    Ok(())
}
