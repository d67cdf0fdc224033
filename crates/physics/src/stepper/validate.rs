//! Validation: what changed since the last step is checked before it, what the step moved after it.

use crate::joint::JointKind;
use crate::model::Model;
use crate::state::State;
use crate::{PhysicsError, Vec3};

/// Check what changed since the last step: the bodies created or changed from outside (a step
/// leaves every body it moved checked, and a body it did not move unchanged) and, after a
/// non-finite motor command, the motor velocities.
pub(super) fn before_step(model: &Model, state: &mut State) -> Result<(), PhysicsError> {
    // One pass: check each touched body and clear its flag (after an error the world is
    // poisoned, so flags left set do not matter).
    let mut bad = None;
    for (i, (b, m)) in state.bodies.iter_mut().zip(&model.bodies).enumerate() {
        if !b.touched {
            continue;
        }
        let finite = if b.enabled {
            b.is_finite()
        } else {
            b.forces_finite()
        };
        if !(m.mass > 0.0 && m.mass.is_finite() && m.inertia_valid && finite) {
            bad = Some(i);
            break;
        }
        b.touched = false;
    }
    if let Some(i) = bad {
        let m = &model.bodies[i];
        state.poisoned = true;
        return Err(if !(m.mass > 0.0 && m.mass.is_finite()) {
            PhysicsError::InvalidBody(format!(
                "body {i} has mass {} (must be positive and finite)",
                m.mass
            ))
        } else if !m.inertia_valid {
            PhysicsError::InvalidBody(format!(
                "body {i} has an inertia that is not symmetric positive definite: {:?}",
                m.inertia
            ))
        } else {
            PhysicsError::NonFinite(format!("body {i} state before the step"))
        });
    }
    if !state.check_motor_velocities {
        return Ok(());
    }
    for (i, j) in model.joints.iter().enumerate() {
        if let JointKind::Hinge(_) = &j.kind
            && !state.motor_velocities[i].is_finite()
        {
            return Err(state.poison(format!("joint {i} motor velocity")));
        }
    }
    state.check_motor_velocities = false;
    Ok(())
}

/// After the islands were stepped: clear the force accumulators, bring the moved geoms and hinge
/// angles up to date, advance the clock, and report the first stepped body that came out
/// non-finite.
pub(super) fn after_step(model: &Model, state: &mut State, h: f64) -> Result<(), PhysicsError> {
    // One pass: clear the force accumulators and find the first stepped body that came out
    // non-finite (sleeping bodies were not stepped, and were checked before the step).
    let mut bad = None;
    for (i, b) in state.bodies.iter_mut().enumerate() {
        b.force = Vec3::zeros();
        b.torque = Vec3::zeros();
        if bad.is_none() && b.enabled && !b.is_finite() {
            bad = Some(i);
        }
    }
    // Only the stepped (awake) bodies moved; static geoms and sleeping bodies keep their poses.
    for gi in 0..model.geoms.len() {
        let moved = model.geoms[gi]
            .body
            .is_some_and(|b| state.bodies[b.index()].enabled);
        if moved {
            state.update_geom_pose(model, gi);
        }
    }
    refresh_moving_hinge_angles(model, state);
    state.time += h;
    match bad {
        Some(i) => Err(state.poison(format!("body {i} after the step"))),
        None => Ok(()),
    }
}

/// Refresh the angles of hinges with an awake body (sleeping bodies did not move this step). Fixed
/// joints and hinges that never act keep their angle of 0.
fn refresh_moving_hinge_angles(model: &Model, state: &mut State) {
    let bodies = &state.bodies;
    for (ji, j) in model.joints.iter().enumerate() {
        let JointKind::Hinge(h) = &j.kind else {
            continue;
        };
        let Some(a) = bodies.get(j.body_a) else {
            continue;
        };
        let b = j.body_b.and_then(|b| bodies.get(b));
        if a.enabled || b.is_some_and(|b| b.enabled) {
            state.hinge_angles[ji] = h.angle(a, b);
        }
    }
}
