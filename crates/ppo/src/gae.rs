//! Generalised advantage estimation over a rollout of `n_steps x n_envs` transitions.
//!
//! Terminations and truncations are told apart: after a termination nothing is bootstrapped; after a
//! truncation the value of the episode's last observation is. Either way the advantage recursion stops at
//! the episode boundary.

/// One rollout's per-transition data, laid out step-major (`index = t * n_envs + env`).
#[derive(Debug, Clone, Copy)]
pub struct GaeInput<'a> {
    /// Number of parallel environments.
    pub n_envs: usize,
    /// Reward of each transition (already scaled, if reward scaling is on).
    pub rewards: &'a [f32],
    /// Value estimate of the observation each transition started from.
    pub values: &'a [f32],
    /// Value estimate of the observation each transition led to: the next step's observation inside an
    /// episode, the episode's final observation after a truncation (ignored after a termination), and the
    /// bootstrap observation after the last step of the rollout.
    pub next_values: &'a [f32],
    /// The transition ended its episode in a terminal state.
    pub terminated: &'a [bool],
    /// The transition ended its episode (terminated or truncated).
    pub done: &'a [bool],
}

/// Computes `(advantages, returns)` with `returns = advantages + values`.
pub fn compute_gae(input: &GaeInput<'_>, gamma: f32, lambda: f32) -> (Vec<f32>, Vec<f32>) {
    let len = input.rewards.len();
    let n_envs = input.n_envs.max(1);
    let mut advantages = vec![0.0f32; len];
    let mut running = vec![0.0f32; n_envs];
    for i in (0..len).rev() {
        let env = i % n_envs;
        let not_terminal = if input.terminated[i] { 0.0 } else { 1.0 };
        let continues = if input.done[i] { 0.0 } else { 1.0 };
        let delta =
            input.rewards[i] + gamma * input.next_values[i] * not_terminal - input.values[i];
        running[env] = delta + gamma * lambda * continues * running[env];
        advantages[i] = running[env];
    }
    let returns = advantages
        .iter()
        .zip(input.values)
        .map(|(a, v)| a + v)
        .collect();
    (advantages, returns)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f32, b: f32) -> bool {
        (a - b).abs() < 1e-5
    }

    /// One environment, four steps: step 1 terminates, step 3 is truncated (final obs value 5), then the
    /// rollout ends.
    #[test]
    fn advantages_match_hand_computation_with_termination_and_truncation() {
        let (g, l) = (0.9f32, 0.5f32);
        let rewards = [1.0, 2.0, 3.0, 4.0];
        let values = [0.5, 1.0, 1.5, 2.0];
        // next value of step 0 is V(s1)=1.0; of step 1 irrelevant (terminated); of step 2 V(s3)=2.0;
        // of step 3 the truncated episode's final observation, value 5.0.
        let next_values = [1.0, 99.0, 2.0, 5.0];
        let terminated = [false, true, false, false];
        let done = [false, true, false, true];
        let (adv, ret) = compute_gae(
            &GaeInput {
                n_envs: 1,
                rewards: &rewards,
                values: &values,
                next_values: &next_values,
                terminated: &terminated,
                done: &done,
            },
            g,
            l,
        );
        let d3 = 4.0 + g * 5.0 - 2.0;
        let a3 = d3;
        let d2 = 3.0 + g * 2.0 - 1.5;
        let a2 = d2 + g * l * a3;
        let d1 = 2.0 - 1.0;
        let a1 = d1;
        let d0 = 1.0 + g * 1.0 - 0.5;
        let a0 = d0 + g * l * a1;
        for (got, want) in adv.iter().zip([a0, a1, a2, a3]) {
            assert!(close(*got, want), "{got} vs {want}");
        }
        for i in 0..4 {
            assert!(close(ret[i], adv[i] + values[i]));
        }
    }

    /// Two interleaved environments must not leak advantages into each other; the rollout end bootstraps.
    #[test]
    fn environments_are_independent_and_rollout_end_bootstraps() {
        let (g, l) = (0.99f32, 0.95f32);
        // layout: t0e0, t0e1, t1e0, t1e1
        let rewards = [1.0, 0.0, 1.0, 10.0];
        let values = [0.0, 0.0, 0.0, 0.0];
        let next_values = [0.0, 0.0, 2.0, 3.0];
        let terminated = [false, false, false, true];
        let done = [false, false, false, true];
        let (adv, _) = compute_gae(
            &GaeInput {
                n_envs: 2,
                rewards: &rewards,
                values: &values,
                next_values: &next_values,
                terminated: &terminated,
                done: &done,
            },
            g,
            l,
        );
        let e0_t1 = 1.0 + g * 2.0;
        let e0_t0 = 1.0 + g * l * e0_t1;
        let e1_t1 = 10.0;
        let e1_t0 = g * l * e1_t1;
        assert!(close(adv[2], e0_t1));
        assert!(close(adv[0], e0_t0));
        assert!(close(adv[3], e1_t1));
        assert!(close(adv[1], e1_t0));
    }

    /// With lambda = 1 and no values, returns are plain discounted sums of rewards.
    #[test]
    fn lambda_one_gives_discounted_returns() {
        let rewards = [1.0, 1.0, 1.0];
        let zeros = [0.0; 3];
        let terminated = [false, false, true];
        let (_, ret) = compute_gae(
            &GaeInput {
                n_envs: 1,
                rewards: &rewards,
                values: &zeros,
                next_values: &zeros,
                terminated: &terminated,
                done: &terminated,
            },
            0.5,
            1.0,
        );
        assert!(close(ret[0], 1.75) && close(ret[1], 1.5) && close(ret[2], 1.0));
    }
}
