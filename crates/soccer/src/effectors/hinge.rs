//! `(he1 V)`, `(rle3 V)`, ...: a joint's target velocity in rad/s (clamped to the joint's maximum
//! speed, ignored while the joint is at or beyond a stop; persists until changed).

use sexp::List;

use super::EffectorContext;

/// Sets the motor of the joint called `name`; `false` if the robot has no such effector. A
/// missing or non-numeric value acts as 0, as `(he1 abc)` does on the original.
pub fn realise(ctx: &mut EffectorContext<'_>, name: &str, list: &List<'_, '_>) -> bool {
    let Some(body) = ctx.agent.body.as_mut() else {
        return false;
    };
    if body.robot.model().joint_by_effector(name).is_none() {
        return false;
    }
    let velocity = list.atom_arg(0).and_then(|a| a.as_f32()).unwrap_or(0.0);
    body.robot
        .command_effector(ctx.world, name, velocity as f64);
    true
}
