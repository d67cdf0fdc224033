//! `(beam X Y ANGLE)`: place the robot on its own half before kick-off.

use physics::Vec3;
use rand::Rng;
use sexp::List;

use super::{Effect, EffectorContext, Rejected};
use crate::config::SimConfig;
use crate::simulation::SimState;
use protocol::Side;

/// `(beam X Y ANGLE)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Beam([f64; 3]);

impl Effect<'_> for Beam {
    /// An argument that is there but is not a number reads as 0, as on the original
    /// (`e_malformed`: `(beam x y z)` beams to the centre, like `(he1 abc)` acts as `(he1 0)`);
    /// fewer than three arguments cancel the beam.
    fn parse(list: &List<'_, '_>) -> Result<Self, Rejected> {
        let value = |i| list.atom_arg(i).map(|a| a.as_f32().unwrap_or(0.0) as f64);
        match (value(0), value(1), value(2)) {
            (Some(x), Some(y), Some(angle)) => Ok(Beam([x, y, angle])),
            _ => Err(Rejected::Error(
                "beam needs three values (x y angle); ignored".into(),
            )),
        }
    }

    /// Queues the beam for the next pre-physics phase.
    fn apply(self, ctx: &mut EffectorContext<'_>) {
        ctx.agent.deferred.beam = Some(self.0);
    }
}

/// Pre-physics: only in BeforeKickOff and after a goal; noise, clamping, the right team's mirror,
/// then the robot upright at the torso height with all velocities zero.
pub(crate) fn realise(state: &mut SimState, config: &SimConfig, index: usize, args: [f64; 3]) {
    let id = state.agents[index].id;
    if !state.game.play_mode.allows_beam() {
        tracing::debug!(
            agent = id.0,
            mode = state.game.play_mode.name(),
            "beam ignored in this play mode"
        );
        return;
    }
    let Some(side) = state.agents[index].side else {
        if state.agents[index].log_limit.allow() {
            tracing::warn!(agent = id.0, "beam before a successful init ignored");
        }
        return;
    };
    let noise = [
        state.rng.random_range(-1.0..=1.0),
        state.rng.random_range(-1.0..=1.0),
        state.rng.random_range(-1.0..=1.0),
    ];
    let Some((x, y, yaw)) = beam_pose(config, side, args, noise) else {
        if state.agents[index].log_limit.allow() {
            tracing::warn!(agent = id.0, "beam to a non-finite position cancelled");
        }
        return;
    };
    if let Some(body) = state.agents[index].body.as_ref() {
        body.robot
            .move_upright(&mut state.world, Vec3::new(x, y, config.agent_radius), yaw);
    }
}

/// Where a beam puts the torso centre (x, y) and the robot's world yaw (rad), given the noise draws
/// `noise` (each in [-1, 1]). `None` when x or y is not finite.
///
/// The original clamps to the own half (unless StartAnyFieldPosition), mirrors the position for the
/// right team, and turns the robot by the angle (degrees, counter-clockwise from the attack
/// direction) plus -90 (left) or +90 (right) degrees, the robot's forward axis being its y.
pub fn beam_pose(
    config: &SimConfig,
    side: Side,
    [x, y, angle]: [f64; 3],
    noise: [f64; 3],
) -> Option<(f64, f64, f64)> {
    if !x.is_finite() || !y.is_finite() {
        return None;
    }
    let mut x = x + config.beam_noise_xy * noise[0];
    let mut y = y + config.beam_noise_xy * noise[1];
    let angle = if angle.is_finite() { angle } else { 0.0 } + config.beam_noise_angle * noise[2];
    if !config.start_any_field_position {
        x = x.clamp(-config.field_length / 2.0, 0.0);
        y = y.clamp(-config.field_width / 2.0, config.field_width / 2.0);
    }
    let (x, y, turn) = match side {
        Side::Left => (x, y, -90.0),
        Side::Right => (-x, -y, 90.0),
    };
    Some((x, y, (angle + turn).to_radians()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn beams_are_clamped_mirrored_and_turned() {
        let c = SimConfig::default();
        let (x, y, yaw) = beam_pose(&c, Side::Left, [-3.0, 0.0, 0.0], [0.0; 3]).unwrap();
        assert_eq!((x, y), (-3.0, 0.0));
        assert!((yaw + std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        let (x, y, _) = beam_pose(&c, Side::Left, [5.0, 30.0, 0.0], [0.0; 3]).unwrap();
        assert_eq!((x, y), (0.0, 10.0));
        let (x, y, yaw) = beam_pose(&c, Side::Right, [-2.0, 1.0, 90.0], [0.0; 3]).unwrap();
        assert_eq!((x, y), (2.0, -1.0));
        assert!((yaw - std::f64::consts::PI).abs() < 1e-12);
        let (x, _, yaw) = beam_pose(&c, Side::Left, [-3.0, 0.0, 0.0], [1.0, 0.0, -1.0]).unwrap();
        assert!((x + 2.95).abs() < 1e-12);
        assert!((yaw - (-100.0f64).to_radians()).abs() < 1e-12);
        assert_eq!(
            beam_pose(&c, Side::Left, [f64::NAN, 0.0, 0.0], [0.0; 3]),
            None
        );
    }
}
