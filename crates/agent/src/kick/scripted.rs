//! A scripted kick squeezed into the kick window: shift the weight onto the left leg (hip and
//! ankle roll), swing the right leg back, then forward. The residual mode adds the policy's
//! action to it (the "residual on a scripted kick").

use super::percept::LEG_JOINTS;

/// Leg indices (in [`crate::vocab::RobotType::leg_joints`] order) of the joints the script moves.
const LLE2: usize = 1;
const LLE6: usize = 5;
const RLE2: usize = 8;
const RLE3: usize = 9;
const RLE4: usize = 10;
const RLE5: usize = 11;
const RLE6: usize = 12;

/// The scripted joint speeds (rad/s) at cycle `k` of a kick of `kick_cycles` cycles: the A4
/// scenario's kick (demo.rs) with its phases scaled to the window (a third each: weight shift,
/// swing back, swing through).
pub fn scripted_kick(k: u32, kick_cycles: u32) -> [f32; LEG_JOINTS] {
    let mut v = [0.0f32; LEG_JOINTS];
    let n = kick_cycles.max(3);
    let third = n / 3;
    // The demo's phases last 20, 9 and 6 cycles; the same joint travel in `third` cycles each.
    let speed = |demo_speed: f32, demo_cycles: f32| demo_speed * demo_cycles / third as f32;
    if k < third {
        let roll = speed(std::f32::consts::FRAC_PI_6, 20.0);
        v[LLE2] = -roll;
        v[RLE2] = -roll;
        v[LLE6] = roll;
        v[RLE6] = roll;
    } else if k < 2 * third {
        v[RLE3] = speed(-2.0, 9.0);
        v[RLE4] = speed(-6.0, 9.0);
        v[RLE5] = speed(2.0, 9.0);
    } else if k < 3 * third {
        v[RLE3] = speed(6.0, 6.0);
        v[RLE4] = speed(6.0, 6.0);
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_script_has_three_phases_in_the_window() {
        let v0 = scripted_kick(0, 18);
        assert!(v0[LLE2] < 0.0 && v0[LLE6] > 0.0 && v0[RLE3] == 0.0);
        let v6 = scripted_kick(6, 18);
        assert!(v6[RLE3] < 0.0 && v6[RLE4] < 0.0 && v6[LLE2] == 0.0);
        let v12 = scripted_kick(12, 18);
        assert!(v12[RLE3] > 0.0 && v12[RLE4] > 0.0);
        assert_eq!(scripted_kick(18, 18), [0.0; LEG_JOINTS]);
        // The weight shift turns the hips as far as the demo's (0.5236 rad/s for 20 cycles).
        let travel: f32 = (0..18).map(|k| scripted_kick(k, 18)[LLE2]).sum();
        assert!((travel + std::f32::consts::FRAC_PI_6 * 20.0).abs() < 1e-3);
    }
}
