//! The trainer's rewards (paper eqs. 2-4): what a finished episode is worth to the trainer.
//!
//! All three start from the student's reward for the episode (with `n` runners, the paper averages the `n`
//! rewards of one trainer step; here every report is one trainer step, so the mean is over that one report).

use serde::{Deserialize, Serialize};

/// Which trainer reward function a run uses.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RewardKind {
    /// Eq. 2: the student's reward (prefer cells the student already does well).
    Friendly,
    /// Eq. 3: the student's reward negated (prefer the student's weak cells).
    Adversarial,
    /// Eq. 4: Friendly while fewer than `switch_fraction` of the planned episodes are done, then Adversarial.
    Dynamic {
        /// `b1` as a fraction of the planned episodes (the paper's 75%: 0.75).
        switch_fraction: f64,
    },
}

/// The paper's Dynamic switch point: 75% of the planned episodes.
pub const PAPER_SWITCH_FRACTION: f64 = 0.75;

impl RewardKind {
    /// A reward kind by its command-line name: `friendly`, `adversarial` or `dynamic` (switching at 75%).
    pub fn from_name(name: &str) -> Option<RewardKind> {
        match name {
            "friendly" => Some(RewardKind::Friendly),
            "adversarial" => Some(RewardKind::Adversarial),
            "dynamic" => Some(RewardKind::Dynamic {
                switch_fraction: PAPER_SWITCH_FRACTION,
            }),
            _ => None,
        }
    }

    /// The command-line name.
    pub fn name(&self) -> &'static str {
        match self {
            RewardKind::Friendly => "friendly",
            RewardKind::Adversarial => "adversarial",
            RewardKind::Dynamic { .. } => "dynamic",
        }
    }

    /// The sign the trainer reward gives the student's reward after `episodes_done` of `planned` episodes:
    /// +1 (friendly) or -1 (adversarial).
    pub fn sign(&self, episodes_done: u64, planned: u64) -> f64 {
        match *self {
            RewardKind::Friendly => 1.0,
            RewardKind::Adversarial => -1.0,
            RewardKind::Dynamic { switch_fraction } => {
                if (episodes_done as f64) < switch_fraction * planned as f64 {
                    1.0
                } else {
                    -1.0
                }
            }
        }
    }

    /// The trainer reward for a student reward `student` (the mean over the runners of one trainer step),
    /// when `episodes_done` episodes of `planned` were finished before this one.
    pub fn trainer_reward(&self, student: f64, episodes_done: u64, planned: u64) -> f64 {
        self.sign(episodes_done, planned) * student
    }
}

/// Eq. 2 and 3 over the `n` rewards of one trainer step: their mean, signed.
pub fn mean_signed(rewards: &[f64], sign: f64) -> f64 {
    if rewards.is_empty() {
        return 0.0;
    }
    sign * rewards.iter().sum::<f64>() / rewards.len() as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn friendly_is_the_mean_student_reward_and_adversarial_its_negative() {
        assert_eq!(mean_signed(&[80.0, 60.0, 70.0], 1.0), 70.0);
        assert_eq!(mean_signed(&[80.0, 60.0, 70.0], -1.0), -70.0);
        assert_eq!(RewardKind::Friendly.trainer_reward(42.5, 10, 100), 42.5);
        assert_eq!(RewardKind::Adversarial.trainer_reward(42.5, 10, 100), -42.5);
        assert_eq!(RewardKind::Adversarial.trainer_reward(-3.0, 0, 100), 3.0);
    }

    #[test]
    fn dynamic_switches_from_friendly_to_adversarial_at_75_percent() {
        let dynamic = RewardKind::from_name("dynamic").unwrap();
        // b1 = 0.75 * 1000 = 750: episode 749 (749 done before it) is friendly, 750 adversarial.
        assert_eq!(dynamic.trainer_reward(10.0, 0, 1000), 10.0);
        assert_eq!(dynamic.trainer_reward(10.0, 749, 1000), 10.0);
        assert_eq!(dynamic.trainer_reward(10.0, 750, 1000), -10.0);
        assert_eq!(dynamic.trainer_reward(10.0, 5000, 1000), -10.0);
        let early = RewardKind::Dynamic {
            switch_fraction: 0.1,
        };
        assert_eq!(early.sign(9, 100), 1.0);
        assert_eq!(early.sign(10, 100), -1.0);
    }

    #[test]
    fn names_round_trip() {
        for name in ["friendly", "adversarial", "dynamic"] {
            assert_eq!(RewardKind::from_name(name).unwrap().name(), name);
        }
        assert!(RewardKind::from_name("kind").is_none());
    }
}
