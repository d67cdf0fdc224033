//! `(ball [(pos x y z)] [(vel vx vy vz)])` and `(dropBall)`.

use physics::Vec3;
use sexp::List;

use super::numbers;
use crate::simulation::{self, SimState};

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

/// Drops the ball where it is, as the referee does after a set piece that nobody takes: out of
/// the penalty areas, both teams cleared from it, then PlayOn.
pub fn drop_ball(state: &mut SimState) {
    let situation = simulation::situation(state, None);
    let mut orders = Vec::new();
    state
        .referee
        .drop_ball(&mut state.game, &situation, &mut orders);
    simulation::apply_orders(state, &orders);
}
