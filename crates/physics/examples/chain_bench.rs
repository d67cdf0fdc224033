//! Engine speed on NAO-like robots (22 bodies, 21 hinges, feet on the ground) plus a ball.
//! `cargo run --release -p physics --example chain_bench -- [robots] [steps] [chirp] [tree|ldl]`
//! prints `chain_bench robots=N steps=M chirp=B us_per_robot_step=X ...` where X is CPU time of the
//! stepping thread per robot and step (wall time printed beside it).

#[path = "../tests/common/nao_like.rs"]
mod nao_like;

use physics::{BodyDesc, GeomDesc, MassProps, Shape, SurfaceParams, Vec3, World, WorldParams, na};
use std::time::Instant;

/// CPU time of this thread in seconds (Linux `/proc/thread-self/schedstat`), robust against other
/// processes sharing the cores; `None` elsewhere.
fn cpu_seconds() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = text.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let robots: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(1);
    let steps: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(2000);
    let flag = |name: &str| args.iter().skip(3).any(|s| s == name);
    let chirp = flag("chirp");
    let defaults = WorldParams::default();
    // `tree` / `ldl` pick the island solver (default: the library's).
    let tree_solver = if flag("tree") {
        true
    } else if flag("ldl") {
        false
    } else {
        defaults.tree_solver
    };
    let mut world = World::new(WorldParams {
        auto_disable: None,
        tree_solver,
        ..defaults
    });
    let mut ground = GeomDesc::static_geom(Shape::Plane {
        normal: Vec3::z(),
        d: 0.0,
    });
    ground.surface = SurfaceParams::rcss_ground();
    world.add_geom(ground);
    let mut bots = Vec::new();
    for i in 0..robots {
        let x = (i % 4) as f64 * 2.0 - 3.0;
        let y = (i / 4) as f64 * 2.0 - 2.0;
        bots.push(nao_like::build(
            &mut world,
            Vec3::new(x, y, nao_like::STANDING_TORSO_Z + 0.002),
            i as u32 + 1,
        ));
    }
    let mut ball = BodyDesc::new(
        na::Isometry3::translation(0.0, 0.0, 0.042),
        MassProps::sphere(0.026, 0.042),
    );
    ball.linear_drag = 0.01;
    ball.angular_drag = 0.00005;
    let ball = world.add_body(ball);
    let mut g = GeomDesc::attached(ball, Shape::Sphere { radius: 0.042 });
    g.surface = SurfaceParams::rcss_ball();
    world.add_geom(g);
    // Warm up (landing) outside the timing.
    for _ in 0..25 {
        world.step(0.02).expect("finite");
    }
    let mut factorizations = 0usize;
    let mut islands = 0usize;
    let mut worst_step = 0usize;
    let start = Instant::now();
    let cpu_start = cpu_seconds();
    for s in 0..steps {
        if chirp {
            let t = s as f64 * 0.02;
            for (r, bot) in bots.iter().enumerate() {
                for (k, &j) in bot.joints.iter().enumerate() {
                    let f = 0.2 + 0.05 * k as f64;
                    let v =
                        0.8 * (2.0 * std::f64::consts::PI * f * t * (1.0 + 0.1 * r as f64)).sin();
                    world.set_hinge_velocity(j, v);
                }
            }
        }
        world.step(0.02).expect("finite");
        factorizations += world.stats().factorizations;
        worst_step = worst_step.max(world.stats().factorizations);
        islands += world.stats().islands;
    }
    let wall = start.elapsed().as_secs_f64();
    let cpu = match (cpu_start, cpu_seconds()) {
        (Some(a), Some(b)) => b - a,
        _ => wall,
    };
    let us = cpu * 1e6 / (steps * robots) as f64;
    let us_wall = wall * 1e6 / (steps * robots) as f64;
    let torso_z = world.body_pose(bots[0].bodies[0]).translation.z;
    // FNV-1a over every body's pose bits: equal hashes mean bit-identical runs.
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for i in 0..world.body_count() {
        let p = world.body_pose(physics::BodyId::from_index(i));
        for x in p.translation.vector.iter().chain(p.rotation.coords.iter()) {
            hash = (hash ^ x.to_bits()).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    println!(
        "chain_bench robots={robots} steps={steps} chirp={chirp} tree_solver={tree_solver} us_per_robot_step={us:.2} wall_us_per_robot_step={us_wall:.2} factorizations_per_island={:.2} most_in_one_step={worst_step} torso0_z={torso_z:.4} state_hash={hash:016x}",
        factorizations as f64 / islands.max(1) as f64
    );
}
