//! `(ball [(pos x y z)] [(vel vx vy vz)])` and `(dropBall)`.

use physics::Vec3;
use sexp::List;

use super::numbers;
use crate::SimConfig;
use crate::play_mode::PlayMode;
use crate::simulation::SimState;

/// Sets the ball's position and/or velocity (spin zeroed) and wakes it up.
pub fn ball(state: &mut SimState, list: &List<'_, '_>) {
    let pos = numbers::<3>(list.child("pos"));
    let vel = numbers::<3>(list.child("vel"));
    if pos.is_none() && vel.is_none() {
        tracing::warn!("ball command without a valid (pos x y z) or (vel vx vy vz) ignored");
        return;
    }
    let world = &mut state.world;
    let body = state.ball.body;
    if let Some([x, y, z]) = pos {
        world.set_body_pose(body, physics::Iso3::translation(x, y, z));
    }
    let velocity = vel
        .map(|[x, y, z]| Vec3::new(x, y, z))
        .unwrap_or_else(|| world.body_linvel(body));
    world.set_body_velocity(body, velocity, Vec3::zeros());
    world.enable_body(body);
}

/// Drops the ball where it is: clamped into the field, out of the penalty areas' goal-side part,
/// then PlayOn.
pub fn drop_ball(state: &mut SimState, config: &SimConfig) {
    let body = state.ball.body;
    let mut p = state.world.body_pose(body).translation.vector;
    let hl = config.field_length / 2.0;
    let hw = config.field_width / 2.0;
    p.y = p.y.clamp(-hw, hw);
    p.x = p.x.clamp(-hl, hl);
    // Inside a penalty area: the ball goes to the area's front corner on its side.
    let (px, pw) = (
        hl - config.penalty_length,
        (config.penalty_width + config.goal_width) / 2.0,
    );
    if p.x.abs() > px && p.y.abs() < pw {
        p.x = px * p.x.signum();
        p.y = pw * if p.y < 0.0 { -1.0 } else { 1.0 };
    }
    p.z = config.ball_radius;
    state
        .world
        .set_body_pose(body, physics::Iso3::translation(p.x, p.y, p.z));
    state
        .world
        .set_body_velocity(body, Vec3::zeros(), Vec3::zeros());
    state.game.set_play_mode(PlayMode::PlayOn);
}
