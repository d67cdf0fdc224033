//! `(beam X Y ANGLE)`: place the robot on its own half before kick-off.

use sexp::List;

use super::EffectorContext;
use crate::config::SimConfig;
use crate::play_mode::Side;

/// Queues the beam for the next pre-physics phase. An argument that is there but is not a number
/// reads as 0, as on the original (`e_malformed`: `(beam x y z)` beams to the centre, like
/// `(he1 abc)` acts as `(he1 0)`); fewer than three arguments cancel the beam.
pub fn realise(ctx: &mut EffectorContext<'_>, list: &List<'_, '_>) {
    let values: Vec<Option<f32>> = (0..3)
        .map(|i| list.atom_arg(i).map(|a| a.as_f32().unwrap_or(0.0)))
        .collect();
    match values[..] {
        [Some(x), Some(y), Some(angle)] => {
            ctx.agent.deferred.beam = Some([x as f64, y as f64, angle as f64]);
        }
        _ => tracing::error!(
            agent = ctx.agent.id.0,
            "beam needs three values (x y angle); ignored"
        ),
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
