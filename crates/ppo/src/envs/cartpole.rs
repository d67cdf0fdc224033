//! CartPole-v1 as Gymnasium defines it (classic_control/cartpole.py): Euler integration with a 0.02 s step,
//! termination when the pole leans past 12 degrees or the cart leaves [-2.4, 2.4], reward 1 per step
//! (including the step that terminates), a 500-step time limit supplied by [`cartpole_v1`].

use crate::env::{Action, ActionSpace, Env, EnvRng, StepOutcome, TimeLimit};
use rand::Rng;

/// Episode length limit of CartPole-v1.
pub const CARTPOLE_MAX_STEPS: u32 = 500;

const GRAVITY: f64 = 9.8;
const MASS_CART: f64 = 1.0;
const MASS_POLE: f64 = 0.1;
const TOTAL_MASS: f64 = MASS_CART + MASS_POLE;
/// Half the pole's length, as in Gymnasium.
const HALF_LENGTH: f64 = 0.5;
const POLE_MASS_LENGTH: f64 = MASS_POLE * HALF_LENGTH;
const FORCE_MAG: f64 = 10.0;
const TAU: f64 = 0.02;
const THETA_THRESHOLD: f64 = 12.0 * 2.0 * std::f64::consts::PI / 360.0;
const X_THRESHOLD: f64 = 2.4;
const RESET_RANGE: f64 = 0.05;

/// The cart-pole balancing task without a time limit (state `[x, x_dot, theta, theta_dot]`).
#[derive(Debug, Clone, Default)]
pub struct CartPole {
    state: [f64; 4],
}

/// CartPole-v1: [`CartPole`] cut at 500 steps.
pub fn cartpole_v1() -> TimeLimit<CartPole> {
    TimeLimit::new(CartPole::default(), CARTPOLE_MAX_STEPS)
}

impl CartPole {
    /// The physical state `[x, x_dot, theta, theta_dot]`.
    pub fn state(&self) -> [f64; 4] {
        self.state
    }

    /// Sets the physical state (for tests and replays).
    pub fn set_state(&mut self, state: [f64; 4]) {
        self.state = state;
    }

    fn write_obs(&self, obs: &mut [f32]) {
        for (o, s) in obs.iter_mut().zip(self.state) {
            *o = s as f32;
        }
    }
}

impl Env for CartPole {
    fn observation_size(&self) -> usize {
        4
    }

    fn action_space(&self) -> ActionSpace {
        ActionSpace::Discrete(2)
    }

    fn reset(&mut self, rng: &mut EnvRng, obs: &mut [f32]) {
        for s in &mut self.state {
            *s = rng.random_range(-RESET_RANGE..RESET_RANGE);
        }
        self.write_obs(obs);
    }

    /// Action 1 pushes right; any other action (0, or a continuous value) pushes left.
    fn step(&mut self, action: Action<'_>, _rng: &mut EnvRng, obs: &mut [f32]) -> StepOutcome {
        let push_right = matches!(action, Action::Discrete(1));
        let force = if push_right { FORCE_MAG } else { -FORCE_MAG };
        let [x, x_dot, theta, theta_dot] = self.state;
        let (sin, cos) = theta.sin_cos();
        let temp = (force + POLE_MASS_LENGTH * theta_dot * theta_dot * sin) / TOTAL_MASS;
        let theta_acc = (GRAVITY * sin - cos * temp)
            / (HALF_LENGTH * (4.0 / 3.0 - MASS_POLE * cos * cos / TOTAL_MASS));
        let x_acc = temp - POLE_MASS_LENGTH * theta_acc * cos / TOTAL_MASS;
        // Gymnasium's "euler" integrator: positions advance with the old velocities.
        self.state = [
            x + TAU * x_dot,
            x_dot + TAU * x_acc,
            theta + TAU * theta_dot,
            theta_dot + TAU * theta_acc,
        ];
        self.write_obs(obs);
        let [x, _, theta, _] = self.state;
        let terminated = !(-X_THRESHOLD..=X_THRESHOLD).contains(&x)
            || !(-THETA_THRESHOLD..=THETA_THRESHOLD).contains(&theta);
        StepOutcome {
            reward: 1.0,
            terminated,
            truncated: false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn one_step_matches_hand_computed_euler_update() {
        let mut env = CartPole::default();
        env.set_state([0.0, 0.0, 0.1, 0.0]);
        let mut rng = EnvRng::seed_from_u64(0);
        let mut obs = [0.0f32; 4];
        let out = env.step(Action::Discrete(1), &mut rng, &mut obs);
        // temp = 10/1.1; theta_acc = (9.8 sin0.1 - cos0.1 * temp) / (0.5 (4/3 - 0.1 cos^2 0.1 / 1.1))
        let temp = 10.0 / 1.1;
        let theta_acc = (9.8 * 0.1f64.sin() - 0.1f64.cos() * temp)
            / (0.5 * (4.0 / 3.0 - 0.1 * 0.1f64.cos().powi(2) / 1.1));
        let x_acc = temp - 0.05 * theta_acc * 0.1f64.cos() / 1.1;
        let s = env.state();
        assert!((s[0] - 0.0).abs() < 1e-15);
        assert!((s[1] - 0.02 * x_acc).abs() < 1e-12);
        assert!((s[2] - 0.1).abs() < 1e-15);
        assert!((s[3] - 0.02 * theta_acc).abs() < 1e-12);
        assert_eq!(out.reward, 1.0);
        assert!(!out.terminated);
    }

    #[test]
    fn leaving_the_track_terminates_and_time_limit_truncates() {
        let mut rng = EnvRng::seed_from_u64(1);
        let mut obs = [0.0f32; 4];
        let mut env = CartPole::default();
        env.set_state([2.39, 1.0, 0.0, 0.0]);
        assert!(env.step(Action::Discrete(1), &mut rng, &mut obs).terminated);

        let mut limited = TimeLimit::new(CartPole::default(), 3);
        limited.reset(&mut rng, &mut obs);
        assert!(obs.iter().all(|o| o.abs() <= 0.05));
        let mut outcomes = Vec::new();
        for i in 0..3 {
            outcomes.push(limited.step(Action::Discrete(i % 2), &mut rng, &mut obs));
        }
        assert!(!outcomes[1].truncated);
        assert!(outcomes[2].truncated && !outcomes[2].terminated);
    }
}
