//! Pendulum-v1 as Gymnasium defines it (classic_control/pendulum.py): g = 10, m = l = 1, dt = 0.05, torque
//! clipped to [-2, 2], angular speed clipped to [-8, 8], cost `angle^2 + 0.1 thdot^2 + 0.001 u^2`, never
//! terminates, 200-step time limit supplied by [`pendulum_v1`].

use crate::env::{Action, ActionSpace, Env, EnvRng, StepOutcome, TimeLimit};
use rand::Rng;
use std::f64::consts::PI;

/// Episode length limit of Pendulum-v1.
pub const PENDULUM_MAX_STEPS: u32 = 200;

const MAX_SPEED: f64 = 8.0;
const MAX_TORQUE: f64 = 2.0;
const DT: f64 = 0.05;
const GRAVITY: f64 = 10.0;
const MASS: f64 = 1.0;
const LENGTH: f64 = 1.0;

/// The inverted-pendulum swing-up task without a time limit (state `[theta, theta_dot]`, upright at 0).
#[derive(Debug, Clone, Default)]
pub struct Pendulum {
    state: [f64; 2],
}

/// Pendulum-v1: [`Pendulum`] cut at 200 steps.
pub fn pendulum_v1() -> TimeLimit<Pendulum> {
    TimeLimit::new(Pendulum::default(), PENDULUM_MAX_STEPS)
}

/// Wraps an angle into [-pi, pi) the way Gymnasium's `angle_normalize` does (Python's floor modulo).
fn angle_normalize(x: f64) -> f64 {
    (x + PI).rem_euclid(2.0 * PI) - PI
}

impl Pendulum {
    /// The physical state `[theta, theta_dot]`.
    pub fn state(&self) -> [f64; 2] {
        self.state
    }

    /// Sets the physical state (for tests and replays).
    pub fn set_state(&mut self, state: [f64; 2]) {
        self.state = state;
    }

    fn write_obs(&self, obs: &mut [f32]) {
        let [theta, theta_dot] = self.state;
        obs[0] = theta.cos() as f32;
        obs[1] = theta.sin() as f32;
        obs[2] = theta_dot as f32;
    }
}

impl Env for Pendulum {
    fn observation_size(&self) -> usize {
        3
    }

    fn action_space(&self) -> ActionSpace {
        ActionSpace::Box {
            low: vec![-MAX_TORQUE as f32],
            high: vec![MAX_TORQUE as f32],
        }
    }

    fn reset(&mut self, rng: &mut EnvRng, obs: &mut [f32]) {
        self.state = [rng.random_range(-PI..PI), rng.random_range(-1.0..1.0)];
        self.write_obs(obs);
    }

    /// A discrete action is read as that many newton-metres; a missing or NaN torque is treated as 0.
    fn step(&mut self, action: Action<'_>, _rng: &mut EnvRng, obs: &mut [f32]) -> StepOutcome {
        let raw = match action {
            Action::Continuous(a) => a.first().copied().map_or(0.0, f64::from),
            Action::Discrete(i) => i as f64,
        };
        let torque = if raw.is_nan() {
            0.0
        } else {
            raw.clamp(-MAX_TORQUE, MAX_TORQUE)
        };
        let [theta, theta_dot] = self.state;
        let cost =
            angle_normalize(theta).powi(2) + 0.1 * theta_dot * theta_dot + 0.001 * torque * torque;
        let new_theta_dot = (theta_dot
            + (3.0 * GRAVITY / (2.0 * LENGTH) * theta.sin()
                + 3.0 / (MASS * LENGTH * LENGTH) * torque)
                * DT)
            .clamp(-MAX_SPEED, MAX_SPEED);
        let new_theta = theta + new_theta_dot * DT;
        self.state = [new_theta, new_theta_dot];
        self.write_obs(obs);
        StepOutcome {
            reward: -cost,
            terminated: false,
            truncated: false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn angle_normalize_matches_python_floor_modulo() {
        assert!((angle_normalize(3.0 * PI / 2.0) - (-PI / 2.0)).abs() < 1e-12);
        assert!((angle_normalize(-3.0 * PI / 2.0) - (PI / 2.0)).abs() < 1e-12);
        assert!((angle_normalize(0.5) - 0.5).abs() < 1e-15);
    }

    #[test]
    fn one_step_matches_hand_computed_dynamics_and_cost() {
        let mut env = Pendulum::default();
        env.set_state([1.0, 0.5]);
        let mut rng = EnvRng::seed_from_u64(0);
        let mut obs = [0.0f32; 3];
        let out = env.step(Action::Continuous(&[5.0]), &mut rng, &mut obs);
        let cost = 1.0 + 0.1 * 0.25 + 0.001 * 4.0;
        assert!((out.reward + cost).abs() < 1e-12);
        let new_dot = 0.5 + (15.0 * 1.0f64.sin() + 3.0 * 2.0) * 0.05;
        let s = env.state();
        assert!((s[1] - new_dot).abs() < 1e-12);
        assert!((s[0] - (1.0 + new_dot * 0.05)).abs() < 1e-12);
        assert!((f64::from(obs[0]) - s[0].cos()).abs() < 1e-6);
        assert!(!out.done());
    }

    #[test]
    fn speed_is_clipped() {
        let mut env = Pendulum::default();
        env.set_state([PI / 2.0, 7.9]);
        let mut rng = EnvRng::seed_from_u64(0);
        let mut obs = [0.0f32; 3];
        env.step(Action::Continuous(&[2.0]), &mut rng, &mut obs);
        assert_eq!(env.state()[1], MAX_SPEED);
    }
}
