//! The experiment grid: {random, scl x 3 rewards, ddrl x 3 rewards, alp} x seeds, as independent runs.
//!
//! An experiment directory holds `experiment.toml` (the plan) and one run directory per index,
//! `runs/<index>-<label>-s<seed>`. Run `i` is configuration `i / seeds` with seed `1 + i % seeds`, so a
//! scheduler's array index (Slurm's `SLURM_ARRAY_TASK_ID`, Kubernetes' `JOB_COMPLETION_INDEX`) names one run
//! and `spark-trainer run --experiment DIR --index I` executes it. Locally, `spark-trainer experiment` starts
//! those same commands as child processes, as many at once as asked (default: the number of cores).

use crate::grid::TaskGrid;
use crate::reward::RewardKind;
use crate::run::{RunSpec, StudentSpec};
use crate::strategy::alp::AlpConfig;
use crate::strategy::ddrl::DdrlConfig;
use crate::strategy::scl::SclConfig;
use crate::trainer::{StrategyConfig, TrainerConfig};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The configurations of Table I plus ALP, in table order.
pub fn table_configs() -> Vec<(String, StrategyConfig, RewardKind)> {
    let rewards = ["friendly", "adversarial", "dynamic"];
    let mut configs = vec![(
        "random".to_string(),
        StrategyConfig::Random,
        RewardKind::Friendly,
    )];
    for reward in rewards {
        configs.push((
            format!("scl-{reward}"),
            StrategyConfig::Scl(SclConfig::default()),
            RewardKind::from_name(reward).expect("a known reward"),
        ));
    }
    for reward in rewards {
        configs.push((
            format!("ddrl-{reward}"),
            StrategyConfig::Ddrl(DdrlConfig::default()),
            RewardKind::from_name(reward).expect("a known reward"),
        ));
    }
    // ALP ranks cells by progress, not by reward: the reward kind does not enter it.
    configs.push((
        "alp".to_string(),
        StrategyConfig::Alp(AlpConfig::default()),
        RewardKind::Friendly,
    ));
    configs
}

/// An experiment's plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// The budget's name (`small`, `paper`, or `custom`).
    pub budget_name: String,
    /// Episodes per run.
    pub episodes: u64,
    /// Seeds per configuration.
    pub seeds: u64,
    /// The configuration labels in the plan (a subset of [`table_configs`], in its order).
    pub labels: Vec<String>,
    /// The grid.
    pub grid: TaskGrid,
    /// The student.
    pub student: StudentSpec,
    /// DDRL's tasks per decision (set it to the student's number of environments).
    #[serde(default = "one")]
    pub ddrl_share: u32,
}

fn one() -> u32 {
    1
}

/// A plan that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// File trouble.
    #[error("{0}")]
    Io(String),
    /// An index past the plan's runs.
    #[error("run index {index} out of range: the plan has {runs} runs (0..{runs})")]
    Index {
        /// The index asked for.
        index: usize,
        /// The number of runs.
        runs: usize,
    },
    /// A label that is not a configuration.
    #[error("unknown configuration {0:?}")]
    Label(String),
}

impl Plan {
    /// Number of runs.
    pub fn runs(&self) -> usize {
        self.labels.len() * self.seeds as usize
    }

    /// The spec of run `index`.
    pub fn spec(&self, index: usize) -> Result<RunSpec, PlanError> {
        if index >= self.runs() {
            return Err(PlanError::Index {
                index,
                runs: self.runs(),
            });
        }
        let label = &self.labels[index / self.seeds as usize];
        let seed = 1 + (index as u64 % self.seeds);
        let (_, mut strategy, reward) = table_configs()
            .into_iter()
            .find(|(l, _, _)| l == label)
            .ok_or_else(|| PlanError::Label(label.clone()))?;
        if let StrategyConfig::Ddrl(c) = &mut strategy {
            c.share = self.ddrl_share.max(1);
        }
        Ok(RunSpec {
            label: label.clone(),
            trainer: TrainerConfig::new(strategy, reward, self.episodes, seed),
            grid: self.grid.clone(),
            student: self.student.clone(),
            checkpoint_every: (self.episodes / 10).max(1),
        })
    }

    /// The directory of run `index` under the experiment directory `root`.
    pub fn run_dir(&self, root: &Path, index: usize) -> Result<PathBuf, PlanError> {
        let spec = self.spec(index)?;
        Ok(root
            .join("runs")
            .join(format!("{index:03}-{}-s{}", spec.label, spec.trainer.seed)))
    }

    /// Reads `experiment.toml` from `root`.
    pub fn load(root: &Path) -> Result<Plan, PlanError> {
        let path = root.join("experiment.toml");
        let text = std::fs::read_to_string(&path)
            .map_err(|e| PlanError::Io(format!("{}: {e}", path.display())))?;
        toml::from_str(&text).map_err(|e| PlanError::Io(format!("{}: {e}", path.display())))
    }

    /// Writes `experiment.toml` into `root` (refusing to replace a different plan).
    pub fn save(&self, root: &Path) -> Result<(), PlanError> {
        std::fs::create_dir_all(root)
            .map_err(|e| PlanError::Io(format!("{}: {e}", root.display())))?;
        if let Ok(existing) = Plan::load(root) {
            if &existing == self {
                return Ok(());
            }
            return Err(PlanError::Io(format!(
                "{} holds another plan; use another directory",
                root.display()
            )));
        }
        let text = toml::to_string(self).map_err(|e| PlanError::Io(e.to_string()))?;
        crate::checkpoint::write_atomically(&root.join("experiment.toml"), text.as_bytes())
            .map_err(|e| PlanError::Io(e.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synthetic::SyntheticConfig;

    #[test]
    fn indices_name_each_config_and_seed_once() {
        let plan = Plan {
            budget_name: "custom".into(),
            episodes: 100,
            seeds: 5,
            labels: table_configs().into_iter().map(|c| c.0).collect(),
            grid: TaskGrid::distance_direction(),
            student: StudentSpec::Synthetic(SyntheticConfig::default()),
            ddrl_share: 4,
        };
        assert_eq!(plan.runs(), 40);
        assert!(matches!(
            plan.spec(20).unwrap().trainer.strategy,
            StrategyConfig::Ddrl(DdrlConfig { share: 4, .. })
        ));
        let mut seen = std::collections::BTreeSet::new();
        for i in 0..40 {
            let spec = plan.spec(i).unwrap();
            assert!(seen.insert((spec.label.clone(), spec.trainer.seed)));
        }
        assert_eq!(plan.spec(0).unwrap().label, "random");
        assert_eq!(plan.spec(5).unwrap().label, "scl-friendly");
        assert_eq!(plan.spec(39).unwrap().label, "alp");
        assert_eq!(plan.spec(39).unwrap().trainer.seed, 5);
        assert!(matches!(plan.spec(40), Err(PlanError::Index { .. })));
    }
}
