//! Prints the ball figures that the conformance README measured on the original server: the early
//! speed loss and the stopping distance of a roll from 2 and 5 m/s, and the bounce peaks of a drop from
//! 1 m. `cargo run --release -p physics --example ball_figures`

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
    for i in 0..1000 {
        world.step(0.02).expect("finite");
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
        "roll v0={v0}: v(0.02)={:.4} v(0.04)={:.4} (loss {:.1}%; original 28%), decay rate {:.4}/s (original 1.062), stops at x={:.4} m (original {}), at rest t={:.2} s, sinks {:.2} mm (original 1.7), settled-before sink {:.2} mm",
        speeds[0],
        speeds[1],
        100.0 * (1.0 - speeds[1] / v0),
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

fn main() {
    roll(2.0);
    roll(5.0);
    drop();
}
