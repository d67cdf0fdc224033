//! Sleeping: ODE's auto-disable of bodies that stayed idle (waking is `BodyState::wake`).

use super::Stepper;
use crate::Vec3;
use crate::model::Model;
use crate::state::State;

impl Stepper {
    /// Count idle steps of the awake bodies attached to something and put those idle long enough
    /// to sleep (their velocities zeroed).
    pub(super) fn auto_disable(&mut self, model: &Model, state: &mut State, h: f64) {
        let Some(ad) = model.params.auto_disable else {
            return;
        };
        let lin2 = ad.linear_threshold * ad.linear_threshold;
        let ang2 = ad.angular_threshold * ad.angular_threshold;
        // ODE never freezes a body in mid-air: only bodies attached to a joint or touching something
        // this step are considered.
        let mut attached = std::mem::take(&mut self.attached);
        attached.clear();
        attached.resize(state.bodies.len(), false);
        for j in &model.joints {
            if j.body_a != usize::MAX {
                attached[j.body_a] = true;
                if let Some(b) = j.body_b {
                    attached[b] = true;
                }
            }
        }
        for &(a, b) in &self.contact_bodies {
            for body in [a, b].into_iter().flatten() {
                attached[body] = true;
            }
        }
        for (b, &attached) in state.bodies.iter_mut().zip(attached.iter()) {
            if !b.enabled || !attached {
                continue;
            }
            let idle = b.lin_vel.norm_squared() <= lin2 && b.ang_vel.norm_squared() <= ang2;
            if idle {
                b.idle_steps += 1;
                b.idle_time += h;
            } else {
                b.idle_steps = 0;
                b.idle_time = 0.0;
            }
            if b.idle_steps >= ad.idle_steps && b.idle_time >= ad.idle_time {
                b.enabled = false;
                b.lin_vel = Vec3::zeros();
                b.ang_vel = Vec3::zeros();
            }
        }
        self.attached = attached;
    }
}
