//! The paper's episode reward (section III):
//! `reward = 100 * (d0 - d) / d0 - 25 * (1 - s / 88)`.

/// The weight of the distance term (the paper's a1).
pub const DISTANCE_WEIGHT: f64 = 100.0;
/// The weight of the fall penalty (the paper's a2).
pub const FALL_WEIGHT: f64 = 25.0;

/// The reward of one kick: `desired` is d0 (m), `miss` is d, the distance of the ball's rest
/// position from the desired one (m), `survived` is s, the cycles the robot stayed up out of
/// `episode_cycles` (88).
pub fn kick_reward(desired: f64, miss: f64, survived: u32, episode_cycles: u32) -> f64 {
    let s = f64::from(survived.min(episode_cycles)) / f64::from(episode_cycles.max(1));
    DISTANCE_WEIGHT * (desired - miss) / desired - FALL_WEIGHT * (1.0 - s)
}

/// Where the task wants the ball (robot frame at the episode's start: x forward, y left), relative
/// to where the ball started.
pub fn target(distance: f64, direction_deg: f64) -> [f64; 2] {
    let (s, c) = direction_deg.to_radians().sin_cos();
    [distance * c, distance * s]
}

/// d: how far the ball's rest position (relative to its start, robot frame) is from the target.
pub fn miss(rest: [f64; 2], distance: f64, direction_deg: f64) -> f64 {
    let [tx, ty] = target(distance, direction_deg);
    (rest[0] - tx).hypot(rest[1] - ty)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_reward_against_hand_computed_values() {
        // A perfect kick, standing all along: 100.
        assert_eq!(kick_reward(8.0, 0.0, 88, 88), 100.0);
        // The ball did not move (d = d0), standing: 0.
        assert_eq!(kick_reward(8.0, 8.0, 88, 88), 0.0);
        // 2 m short of 8 m, fell after 44 cycles: 100 * 6/8 - 25 * 0.5 = 62.5.
        assert!((kick_reward(8.0, 2.0, 44, 88) - 62.5).abs() < 1e-12);
        // Fell at once (s = 0) without touching the ball: -25.
        assert_eq!(kick_reward(5.0, 5.0, 0, 88), -25.0);
        // Kicked 3 m backwards for a 2 m target: d = 5, 100 * (2 - 5)/2 = -150.
        assert_eq!(
            kick_reward(2.0, miss([-3.0, 0.0], 2.0, 0.0), 88, 88),
            -150.0
        );
    }

    #[test]
    fn the_target_turns_left_for_positive_directions() {
        let [x, y] = target(10.0, 90.0);
        assert!(x.abs() < 1e-12 && (y - 10.0).abs() < 1e-12);
        assert!((miss([0.0, 0.0], 3.0, -45.0) - 3.0).abs() < 1e-12);
        assert!(miss(target(7.0, 35.0), 7.0, 35.0) < 1e-12);
    }
}
