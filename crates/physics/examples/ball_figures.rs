//! Prints the ball figures that the conformance README measured on the original server: the early
//! speed loss and the stopping distance of a roll from 2 and 5 m/s, and the bounce peaks of a drop from
//! 1 m; with `../shared` present, the RMS error against the recorded ball trajectories.
//! `cargo run --release -p physics --example ball_figures`

use physics::{BodyDesc, GeomDesc, MassProps, Shape, SurfaceParams, Vec3, World, WorldParams, na};

const R: f64 = 0.042;

fn world_with_ball(pos: Vec3, vel: Vec3) -> (World, physics::BodyId) {
    let mut world = World::new(WorldParams::default());
    let mut ground = GeomDesc::static_geom(Shape::Plane {
        normal: Vec3::z(),
        d: 0.0,
    });
    ground.surface = SurfaceParams::rcss_ground();
    world.add_geom(ground);
    let mut desc = BodyDesc::new(
        na::Isometry3::translation(pos.x, pos.y, pos.z),
        MassProps::sphere(0.026, R),
    );
    desc.linear_drag = 0.01;
    desc.angular_drag = 0.00005;
    let ball = world.add_body(desc);
    let mut g = GeomDesc::attached(ball, Shape::Sphere { radius: R });
    g.surface = SurfaceParams::rcss_ball();
    world.add_geom(g);
    world.set_body_velocity(ball, vel, Vec3::zeros());
    (world, ball)
}

fn roll(v0: f64) {
    // Let the ball settle into the ground first, as it does before the trainer command.
    let (mut world, ball) = world_with_ball(Vec3::new(0.0, 0.0, R), Vec3::zeros());
    for _ in 0..50 {
        world.step(0.02).expect("finite");
    }
    let z_rest = world.body_pose(ball).translation.z;
    world.set_body_pose(ball, na::Isometry3::translation(0.0, 0.0, R));
    world.set_body_velocity(ball, Vec3::new(v0, 0.0, 0.0), Vec3::zeros());
    let mut speeds = Vec::new();
    let mut t_stop = f64::NAN;
    let mut x_004 = 0.0;
    for i in 0..1000 {
        world.step(0.02).expect("finite");
        if i == 1 {
            x_004 = world.body_pose(ball).translation.x;
        }
        speeds.push(world.body_linvel(ball).x);
        if t_stop.is_nan() && !world.body_enabled(ball) {
            t_stop = (i + 1) as f64 * 0.02;
        }
    }
    let x = world.body_pose(ball).translation.x;
    let z = world.body_pose(ball).translation.z;
    // Decay rate from 1 s to 3 s.
    let rate = (speeds[49] / speeds[149]).ln() / 2.0;
    println!(
        "roll v0={v0}: mean speed over the first 0.04 s {:.4} (loss {:.1}%; original {} = 28%), v(0.04)={:.4}, decay rate {:.4}/s (original 1.062), stops at x={:.4} m (original {}), at rest t={:.2} s, sinks {:.2} mm (original 1.7), settled-before sink {:.2} mm",
        x_004 / 0.04,
        100.0 * (1.0 - x_004 / 0.04 / v0),
        if v0 == 2.0 { "1.436" } else { "3.590" },
        speeds[1],
        rate,
        x,
        if v0 == 2.0 { "1.354" } else { "3.385" },
        t_stop,
        (R - z) * 1000.0,
        (R - z_rest) * 1000.0
    );
}

fn drop() {
    let (mut world, ball) = world_with_ball(Vec3::new(0.0, 0.0, 1.0), Vec3::zeros());
    let mut peaks = Vec::new();
    let mut prev_v = 0.0;
    let mut t_rest = f64::NAN;
    for i in 0..300 {
        world.step(0.02).expect("finite");
        let v = world.body_linvel(ball).z;
        if prev_v > 0.0 && v <= 0.0 {
            peaks.push(world.body_pose(ball).translation.z - R);
        }
        prev_v = v;
        if t_rest.is_nan() && !world.body_enabled(ball) {
            t_rest = (i + 1) as f64 * 0.02;
        }
    }
    let z = world.body_pose(ball).translation.z;
    let show: Vec<String> = peaks
        .iter()
        .take(5)
        .map(|p| format!("{:.4}", p + R))
        .collect();
    println!(
        "drop 1 m: bounce peaks (centre z) {} (original 0.387 0.188 0.0995 0.0645), at rest t={:.2} s (original 1.84), sinks {:.2} mm (original 5.3)",
        show.join(" "),
        t_rest,
        (R - z) * 1000.0
    );
}

/// The original's trajectory `(t, x, z)` from the conformance data, if `../shared` is present.
fn transcript(name: &str) -> Option<Vec<(f64, f64, f64)>> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/conformance/rcssserver3d-0.7.3/data")
        .join(name);
    let text = std::fs::read_to_string(path).ok()?;
    Some(
        text.lines()
            .skip(1)
            .filter_map(|l| {
                let f: Vec<f64> = l.split(',').filter_map(|x| x.parse().ok()).collect();
                (f.len() == 4).then(|| (f[0], f[1], f[3]))
            })
            .collect(),
    )
}

/// Replay a transcript's ball set-up (placed at its first sample's successor) and report the RMS
/// position error over all later samples (two steps per sample).
fn compare(name: &str, start: Vec3, vel: Vec3) {
    let Some(rows) = transcript(name) else {
        println!("{name}: ../shared not found, comparison skipped");
        return;
    };
    let (mut world, ball) = world_with_ball(Vec3::new(0.0, 0.0, R), Vec3::zeros());
    for _ in 0..50 {
        world.step(0.02).expect("finite");
    }
    world.set_body_pose(ball, na::Isometry3::translation(start.x, start.y, start.z));
    world.set_body_velocity(ball, vel, Vec3::zeros());
    let (mut sx, mut sz, mut worst, mut worst_early) = (0.0, 0.0, 0.0f64, 0.0f64);
    for (t, x_ref, z_ref) in rows.iter().skip(1).copied() {
        world.step(0.02).expect("finite");
        world.step(0.02).expect("finite");
        let p = world.body_pose(ball).translation;
        let (ex, ez) = (p.x - x_ref, p.z - z_ref);
        sx += ex * ex;
        sz += ez * ez;
        worst = worst.max(ex.abs().max(ez.abs()));
        if t < 1.8 {
            worst_early = worst_early.max(ex.abs().max(ez.abs()));
        }
    }
    let n = (rows.len() - 1) as f64;
    println!(
        "{name}: {} samples, RMS error x {:.4} m, z {:.4} m, worst {:.4} m (before t=1.8 s: {:.4} m)",
        rows.len() - 1,
        (sx / n).sqrt(),
        (sz / n).sqrt(),
        worst,
        worst_early
    );
}

fn main() {
    roll(2.0);
    roll(5.0);
    drop();
    compare(
        "A1_v2_ball.csv",
        Vec3::new(0.0, 0.0, R),
        Vec3::new(2.0, 0.0, 0.0),
    );
    compare(
        "A1_drop1m_ball.csv",
        Vec3::new(0.0, 0.0, 1.0),
        Vec3::zeros(),
    );
}
