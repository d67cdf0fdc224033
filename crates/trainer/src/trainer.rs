//! The trainer: one object that hands out tasks and learns from the rewards reported for them, whatever the
//! strategy. The TCP server and the in-process handle both drive it.
//!
//! The order of one trainer step:
//! 1. A runner asks ([`Trainer::next_task`]). The trainer counts the task; every `random_every`-th task
//!    (the 100th, 200th, ...) is a uniform pick (paper III.G), the others are the strategy's pick.
//! 2. The runner reports the student's reward ([`Trainer::report`]). The trainer reward (eqs. 2-4) is computed
//!    with the number of episodes reported *before* this one, the cell's observation (eq. 1) is updated, and
//!    the strategy learns from it.
//!
//! Each runner has at most one task outstanding; asking again before reporting, or reporting a task it does
//! not hold, is an [`TrainerError::OutOfOrder`] error that changes nothing.

use crate::checkpoint::{FORMAT_VERSION, RngState, TrainerState};
use crate::grid::{Task, TaskGrid};
use crate::observation::CellTable;
use crate::reward::RewardKind;
use crate::strategy::alp::{Alp, AlpConfig};

use crate::strategy::ddrl::{BorderCounts, Ddrl, DdrlConfig, LearnerError, PolicyLearner};
use crate::strategy::sample_uniform;
use crate::strategy::scl::{self, SclConfig};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The paper's rule: every 100th task is drawn at random.
pub const PAPER_RANDOM_EVERY: u64 = 100;

/// Which strategy picks the cells, with its parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum StrategyConfig {
    /// Uniform picks (the baseline).
    Random,
    /// Statistic curriculum learning.
    Scl(SclConfig),
    /// Absolute learning progress.
    Alp(AlpConfig),
    /// Double deep RL (needs a learner: [`Trainer::with_learner`]).
    Ddrl(DdrlConfig),
}

impl StrategyConfig {
    /// A strategy with default parameters by its command-line name: `random`, `scl`, `alp`, `ddrl`.
    pub fn from_name(name: &str) -> Option<StrategyConfig> {
        match name {
            "random" => Some(StrategyConfig::Random),
            "scl" => Some(StrategyConfig::Scl(SclConfig::default())),
            "alp" => Some(StrategyConfig::Alp(AlpConfig::default())),
            "ddrl" => Some(StrategyConfig::Ddrl(DdrlConfig::default())),
            _ => None,
        }
    }

    /// The command-line name.
    pub fn name(&self) -> &'static str {
        match self {
            StrategyConfig::Random => "random",
            StrategyConfig::Scl(_) => "scl",
            StrategyConfig::Alp(_) => "alp",
            StrategyConfig::Ddrl(_) => "ddrl",
        }
    }
}

/// Everything that defines a trainer run besides its grid.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrainerConfig {
    /// The strategy.
    pub strategy: StrategyConfig,
    /// The trainer reward.
    pub reward: RewardKind,
    /// Episodes the run plans (Dynamic's switch is a fraction of it).
    pub planned_episodes: u64,
    /// Every this-many-th task is uniform (0: never).
    pub random_every: u64,
    /// How many of a cell's last rewards its observation averages (eq. 1's `n`).
    pub observation_window: usize,
    /// The observation of a cell never trained.
    pub initial_observation: f64,
    /// The seed of the trainer's random stream.
    pub seed: u64,
}

impl TrainerConfig {
    /// A configuration with the paper's rules (random every 100th, observation of the last reward, untrained
    /// cells at 0).
    pub fn new(
        strategy: StrategyConfig,
        reward: RewardKind,
        planned_episodes: u64,
        seed: u64,
    ) -> Self {
        TrainerConfig {
            strategy,
            reward,
            planned_episodes,
            random_every: PAPER_RANDOM_EVERY,
            observation_window: 1,
            initial_observation: 0.0,
            seed,
        }
    }

    /// Checks the numbers.
    pub fn validate(&self) -> Result<(), TrainerError> {
        let bad = |what: &str| Err(TrainerError::Config(what.into()));
        match self.strategy {
            StrategyConfig::Scl(c) if !(c.temperature.is_finite() && c.temperature > 0.0) => {
                return bad("SCL temperature must be positive");
            }
            StrategyConfig::Alp(c) if !(0.0..=1.0).contains(&c.uniform_share) || c.window == 0 => {
                return bad("ALP uniform share must be in [0, 1] and its window at least 1");
            }
            StrategyConfig::Ddrl(c)
                if !(c.observation_scale > 0.0
                    && c.reward_scale > 0.0
                    && c.observation_scale.is_finite()
                    && c.reward_scale.is_finite()) =>
            {
                return bad("DDRL scales must be positive");
            }
            _ => {}
        }
        if let RewardKind::Dynamic { switch_fraction } = self.reward
            && !(0.0..=1.0).contains(&switch_fraction)
        {
            return bad("Dynamic switch fraction must be in [0, 1]");
        }
        if self.observation_window == 0 || !self.initial_observation.is_finite() {
            return bad("observation window must be at least 1 and the initial observation finite");
        }
        Ok(())
    }
}

/// What went wrong in a trainer call. None of them changes the trainer's state.
#[derive(Debug, thiserror::Error)]
pub enum TrainerError {
    /// The configuration is unusable.
    #[error("trainer configuration: {0}")]
    Config(String),
    /// A message came in an order the protocol does not allow.
    #[error("out of order: {0}")]
    OutOfOrder(String),
    /// A value is unusable (a reward that is not finite).
    #[error("bad value: {0}")]
    BadValue(String),
    /// No runner with this id is connected.
    #[error("unknown runner {0}")]
    UnknownRunner(u64),
    /// A checkpoint could not be written or read.
    #[error("{0}")]
    Checkpoint(String),
    /// DDRL's learner failed.
    #[error(transparent)]
    Learner(#[from] LearnerError),
}

/// A runner's identity within one trainer.
pub type RunnerId = u64;

/// A task handed out: its id (for the report) and the task.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Issued {
    /// The task's serial number (1 for the first task of the run).
    pub id: u64,
    /// The task.
    pub task: Task,
}

/// What the trainer made of one report.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reported {
    /// The cell reported.
    pub cell: usize,
    /// The trainer reward of the episode (eqs. 2-4).
    pub trainer_reward: f64,
    /// Episodes reported so far, this one included.
    pub episodes: u64,
}

#[derive(Debug, Clone, Copy)]
struct Pending {
    id: u64,
    cell: usize,
    /// The DDRL decision the task belongs to (not for an every-100th pick).
    decision: Option<u64>,
}

enum StrategyState {
    Random,
    Scl(SclConfig),
    Alp(Alp),
    Ddrl(Ddrl),
}

/// Run-wide counters.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct TrainerCounters {
    /// Tasks handed out.
    pub issued: u64,
    /// Episodes reported.
    pub reported: u64,
    /// Tasks picked uniformly by the every-100th rule.
    pub random_picks: u64,
    /// Tasks whose runner went away before reporting.
    pub abandoned: u64,
}

/// The curriculum trainer.
pub struct Trainer {
    grid: TaskGrid,
    config: TrainerConfig,
    rng: ChaCha8Rng,
    table: CellTable,
    strategy: StrategyState,
    counters: TrainerCounters,
    next_runner: RunnerId,
    pending: BTreeMap<RunnerId, Option<Pending>>,
}

impl std::fmt::Debug for Trainer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Trainer")
            .field("grid", &self.grid.name)
            .field("config", &self.config)
            .field("counters", &self.counters)
            .finish_non_exhaustive()
    }
}

impl Trainer {
    /// A trainer for any strategy but DDRL.
    pub fn new(grid: TaskGrid, config: TrainerConfig) -> Result<Trainer, TrainerError> {
        if matches!(config.strategy, StrategyConfig::Ddrl(_)) {
            return Err(TrainerError::Config(
                "the ddrl strategy needs a learner (Trainer::with_learner)".into(),
            ));
        }
        Self::build(grid, config, None)
    }

    /// A trainer whose DDRL strategy drives `learner` (for other strategies the learner is unused).
    pub fn with_learner(
        grid: TaskGrid,
        config: TrainerConfig,
        learner: Box<dyn PolicyLearner>,
    ) -> Result<Trainer, TrainerError> {
        Self::build(grid, config, Some(learner))
    }

    fn build(
        grid: TaskGrid,
        config: TrainerConfig,
        learner: Option<Box<dyn PolicyLearner>>,
    ) -> Result<Trainer, TrainerError> {
        config.validate()?;
        grid.validate()
            .map_err(|e| TrainerError::Config(e.to_string()))?;
        let cells = grid.cells();
        let strategy = match (config.strategy, learner) {
            (StrategyConfig::Random, _) => StrategyState::Random,
            (StrategyConfig::Scl(c), _) => StrategyState::Scl(c),
            (StrategyConfig::Alp(c), _) => StrategyState::Alp(Alp::new(cells, c)),
            (StrategyConfig::Ddrl(c), Some(learner)) => StrategyState::Ddrl(Ddrl::new(c, learner)),
            (StrategyConfig::Ddrl(_), None) => {
                return Err(TrainerError::Config(
                    "the ddrl strategy needs a learner".into(),
                ));
            }
        };
        Ok(Trainer {
            table: CellTable::new(cells, config.observation_window, config.initial_observation),
            rng: ChaCha8Rng::seed_from_u64(config.seed),
            grid,
            config,
            strategy,
            counters: TrainerCounters::default(),
            next_runner: 0,
            pending: BTreeMap::new(),
        })
    }

    /// The grid.
    pub fn grid(&self) -> &TaskGrid {
        &self.grid
    }

    /// The configuration.
    pub fn config(&self) -> &TrainerConfig {
        &self.config
    }

    /// The counters.
    pub fn counters(&self) -> TrainerCounters {
        self.counters
    }

    /// The per-cell table (observations, picks, reports).
    pub fn table(&self) -> &CellTable {
        &self.table
    }

    /// DDRL's border statistics, if the strategy is DDRL.
    pub fn border_counts(&self) -> Option<BorderCounts> {
        match &self.strategy {
            StrategyState::Ddrl(d) => Some(d.borders),
            _ => None,
        }
    }

    /// The current probability of each cell being picked, for the strategies that have one in closed form
    /// (random, SCL, ALP; not counting the every-100th rule).
    pub fn probabilities(&self) -> Option<Vec<f64>> {
        let cells = self.grid.cells();
        match &self.strategy {
            StrategyState::Random => Some(vec![1.0 / cells as f64; cells]),
            StrategyState::Scl(c) => Some(scl::probabilities(&self.scl_rewards(), c.temperature)),
            StrategyState::Alp(a) => Some(a.probabilities()),
            StrategyState::Ddrl(_) => None,
        }
    }

    /// SCL's per-cell trainer rewards: the current reward function applied to each observation.
    fn scl_rewards(&self) -> Vec<f64> {
        let sign = self
            .config
            .reward
            .sign(self.counters.reported, self.config.planned_episodes);
        self.table
            .observations()
            .into_iter()
            .map(|o| sign * o)
            .collect()
    }

    /// DDRL's learner, if the strategy is DDRL.
    pub fn learner(&self) -> Option<&dyn PolicyLearner> {
        match &self.strategy {
            StrategyState::Ddrl(d) => Some(d.learner()),
            _ => None,
        }
    }

    /// The task `runner` holds, as (id, cell), if any.
    pub fn outstanding(&self, runner: RunnerId) -> Option<(u64, usize)> {
        self.pending
            .get(&runner)
            .copied()
            .flatten()
            .map(|p| (p.id, p.cell))
    }

    /// The state to checkpoint (outstanding tasks are not part of it; DDRL's learner saves itself).
    pub fn state(&self) -> TrainerState {
        TrainerState {
            format: FORMAT_VERSION,
            config: self.config,
            grid: self.grid.clone(),
            counters: self.counters,
            next_runner: self.next_runner,
            rng: RngState::capture(&self.rng),
            table: self.table.clone(),
            alp: match &self.strategy {
                StrategyState::Alp(a) => Some(a.clone()),
                _ => None,
            },
            borders: self.border_counts(),
        }
    }

    /// A trainer continuing from `state` (with `learner`, restored by the caller, for DDRL).
    pub fn restore(
        state: TrainerState,
        learner: Option<Box<dyn PolicyLearner>>,
    ) -> Result<Trainer, TrainerError> {
        let mut trainer = Self::build(state.grid, state.config, learner)?;
        if state.table.cells() != trainer.grid.cells() {
            return Err(TrainerError::Config(
                "checkpoint table does not fit its grid".into(),
            ));
        }
        trainer.rng = state
            .rng
            .restore()
            .ok_or_else(|| TrainerError::Config("checkpoint random state is invalid".into()))?;
        trainer.table = state.table;
        trainer.counters = state.counters;
        trainer.next_runner = state.next_runner;
        match (&mut trainer.strategy, state.alp, state.borders) {
            (StrategyState::Alp(a), Some(saved), _) => *a = saved,
            (StrategyState::Ddrl(d), _, Some(borders)) => d.borders = borders,
            (StrategyState::Alp(_), None, _) | (StrategyState::Ddrl(_), _, None) => {
                return Err(TrainerError::Config(
                    "checkpoint lacks the strategy's state".into(),
                ));
            }
            _ => {}
        }
        Ok(trainer)
    }

    /// Whether the state can be checkpointed now: always, except while DDRL has a decision open (its
    /// learner is between an ask and a tell).
    pub fn checkpointable(&self) -> bool {
        match &self.strategy {
            StrategyState::Ddrl(d) => d.idle(),
            _ => true,
        }
    }

    /// Saves the state to `path` atomically (and DDRL's learner beside it). Fails while
    /// [`Trainer::checkpointable`] is false.
    pub fn save(&self, path: &std::path::Path) -> Result<(), TrainerError> {
        if !self.checkpointable() {
            return Err(TrainerError::Checkpoint(
                "DDRL has a decision open; checkpoint after its tasks are reported".into(),
            ));
        }
        if let StrategyState::Ddrl(d) = &self.strategy {
            d.learner().save(&TrainerState::learner_path(path))?;
        }
        self.state()
            .save(path)
            .map_err(|e| TrainerError::Checkpoint(e.to_string()))
    }

    /// A new runner.
    pub fn connect(&mut self) -> RunnerId {
        let id = self.next_runner;
        self.next_runner += 1;
        self.pending.insert(id, None);
        id
    }

    /// A runner leaves; a task it still held is abandoned (nothing it reported is lost).
    pub fn disconnect(&mut self, runner: RunnerId) {
        if let Some(Some(pending)) = self.pending.remove(&runner) {
            self.counters.abandoned += 1;
            if let (Some(decision), StrategyState::Ddrl(d)) = (pending.decision, &mut self.strategy)
            {
                let observation = self.table.observations();
                if let Err(e) = d.finish(decision, None, &observation) {
                    tracing::error!("DDRL learner after an abandoned task: {e}");
                }
            }
        }
    }

    /// The next task for `runner`.
    pub fn next_task(&mut self, runner: RunnerId) -> Result<Issued, TrainerError> {
        match self.pending.get(&runner) {
            None => return Err(TrainerError::UnknownRunner(runner)),
            Some(Some(p)) => {
                return Err(TrainerError::OutOfOrder(format!(
                    "task {} is still outstanding: report it before asking again",
                    p.id
                )));
            }
            Some(None) => {}
        }
        let id = self.counters.issued + 1;
        let cells = self.grid.cells();
        let random_turn =
            self.config.random_every > 0 && id.is_multiple_of(self.config.random_every);
        let (cell, decision) = if random_turn {
            (sample_uniform(cells, &mut self.rng), None)
        } else {
            match &mut self.strategy {
                StrategyState::Random => (sample_uniform(cells, &mut self.rng), None),
                StrategyState::Scl(c) => {
                    let config = *c;
                    let rewards = self.scl_rewards();
                    (scl::pick(&rewards, &config, &mut self.rng), None)
                }
                StrategyState::Alp(a) => (a.pick(&mut self.rng), None),
                StrategyState::Ddrl(d) => {
                    let observation = self.table.observations();
                    let rows = self.grid.rows.values.len();
                    let columns = self.grid.columns.values.len();
                    let (cell, decision) = d.pick(&observation, rows, columns)?;
                    (cell, Some(decision))
                }
            }
        };
        self.counters.issued = id;
        if random_turn {
            self.counters.random_picks += 1;
        }
        self.table.record_pick(cell);
        self.pending
            .insert(runner, Some(Pending { id, cell, decision }));
        Ok(Issued {
            id,
            task: self.grid.task(cell),
        })
    }

    /// The student's reward for the task `task_id` that `runner` holds.
    pub fn report(
        &mut self,
        runner: RunnerId,
        task_id: u64,
        reward: f64,
    ) -> Result<Reported, TrainerError> {
        let pending = match self.pending.get(&runner) {
            None => return Err(TrainerError::UnknownRunner(runner)),
            Some(None) => {
                return Err(TrainerError::OutOfOrder(format!(
                    "report of task {task_id} but no task is outstanding"
                )));
            }
            Some(Some(p)) if p.id != task_id => {
                return Err(TrainerError::OutOfOrder(format!(
                    "report of task {task_id} but the outstanding task is {}",
                    p.id
                )));
            }
            Some(Some(p)) => *p,
        };
        if !reward.is_finite() {
            return Err(TrainerError::BadValue(format!(
                "reward {reward} is not finite"
            )));
        }
        let trainer_reward = self.config.reward.trainer_reward(
            reward,
            self.counters.reported,
            self.config.planned_episodes,
        );
        self.table.record_report(pending.cell, reward);
        match (&mut self.strategy, pending.decision) {
            (StrategyState::Ddrl(d), Some(decision)) => {
                let observation = self.table.observations();
                if let Err(e) = d.finish(decision, Some(trainer_reward), &observation) {
                    // The report itself is recorded; only the learner's step failed.
                    tracing::error!("DDRL learner: {e}");
                }
            }
            (StrategyState::Alp(a), _) => a.record(pending.cell, reward),
            _ => {}
        }
        self.counters.reported += 1;
        self.pending.insert(runner, None);
        Ok(Reported {
            cell: pending.cell,
            trainer_reward,
            episodes: self.counters.reported,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reward::RewardKind;

    fn trainer(strategy: &str, reward: RewardKind, seed: u64) -> Trainer {
        let config = TrainerConfig::new(
            StrategyConfig::from_name(strategy).unwrap(),
            reward,
            1000,
            seed,
        );
        Trainer::new(TaskGrid::distance_direction(), config).unwrap()
    }

    #[test]
    fn every_100th_task_is_random_and_counted() {
        // SCL with a tiny temperature after one great cell would pick only that cell; the 100th, 200th and
        // 300th tasks are uniform picks and (almost surely) elsewhere.
        let mut config = TrainerConfig::new(
            StrategyConfig::Scl(SclConfig { temperature: 1e-3 }),
            RewardKind::Friendly,
            1000,
            5,
        );
        config.initial_observation = 0.0;
        let mut t = Trainer::new(TaskGrid::distance_direction(), config).unwrap();
        let r = t.connect();
        let first = t.next_task(r).unwrap();
        t.report(r, first.id, 100.0).unwrap();
        let favourite = first.task.cell;
        let mut off_favourite = Vec::new();
        for _ in 1..300 {
            let issued = t.next_task(r).unwrap();
            if issued.task.cell != favourite {
                off_favourite.push(issued.id);
            }
            // The favourite keeps its high observation; other cells report 0.
            let reward = if issued.task.cell == favourite {
                100.0
            } else {
                0.0
            };
            t.report(r, issued.id, reward).unwrap();
        }
        assert_eq!(off_favourite, vec![100, 200, 300]);
        assert_eq!(t.counters().random_picks, 3);
        assert_eq!(t.counters().issued, 300);
    }

    #[test]
    fn random_every_zero_disables_the_rule() {
        let mut config = TrainerConfig::new(StrategyConfig::Random, RewardKind::Friendly, 10, 1);
        config.random_every = 0;
        let mut t = Trainer::new(TaskGrid::distance_direction(), config).unwrap();
        let r = t.connect();
        for _ in 0..250 {
            let i = t.next_task(r).unwrap();
            t.report(r, i.id, 1.0).unwrap();
        }
        assert_eq!(t.counters().random_picks, 0);
    }

    #[test]
    fn the_same_seed_gives_the_same_tasks() {
        let run = |seed| {
            let mut t = trainer("scl", RewardKind::Adversarial, seed);
            let r = t.connect();
            (0..500)
                .map(|k| {
                    let i = t.next_task(r).unwrap();
                    t.report(r, i.id, (i.task.cell % 7) as f64 * 10.0 + k as f64 * 0.01)
                        .unwrap();
                    i.task.cell
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(run(11), run(11));
        assert_ne!(run(11), run(12));
    }

    #[test]
    fn out_of_order_calls_are_errors_that_change_nothing() {
        let mut t = trainer("random", RewardKind::Friendly, 1);
        let r = t.connect();
        assert!(matches!(
            t.report(r, 1, 5.0),
            Err(TrainerError::OutOfOrder(_))
        ));
        let issued = t.next_task(r).unwrap();
        assert!(matches!(t.next_task(r), Err(TrainerError::OutOfOrder(_))));
        assert!(matches!(
            t.report(r, issued.id + 1, 5.0),
            Err(TrainerError::OutOfOrder(_))
        ));
        assert!(matches!(
            t.report(r, issued.id, f64::NAN),
            Err(TrainerError::BadValue(_))
        ));
        assert!(matches!(
            t.next_task(99),
            Err(TrainerError::UnknownRunner(99))
        ));
        assert_eq!(t.counters().issued, 1);
        assert_eq!(t.counters().reported, 0);
        t.report(r, issued.id, 5.0).unwrap();
        assert_eq!(t.table().observation(issued.task.cell), 5.0);
        assert_eq!(t.counters().reported, 1);
    }

    #[test]
    fn a_runner_leaving_abandons_only_its_open_task() {
        let mut t = trainer("random", RewardKind::Friendly, 1);
        let a = t.connect();
        let b = t.connect();
        let ia = t.next_task(a).unwrap();
        t.report(a, ia.id, 50.0).unwrap();
        let _ = t.next_task(a).unwrap();
        let ib = t.next_task(b).unwrap();
        t.disconnect(a);
        t.report(b, ib.id, 20.0).unwrap();
        assert_eq!(t.counters().abandoned, 1);
        assert_eq!(t.counters().reported, 2);
        assert_eq!(t.table().observation(ia.task.cell), 50.0);
        assert!(matches!(
            t.next_task(a),
            Err(TrainerError::UnknownRunner(_))
        ));
    }

    #[test]
    fn dynamic_scl_turns_adversarial_at_the_switch() {
        // Two cells of a 1x2 grid: cell 0 observes 80, cell 1 observes 20.
        let mut grid = TaskGrid::distance_direction();
        grid.rows.values.truncate(1);
        grid.columns.values.truncate(2);
        let reward = RewardKind::Dynamic {
            switch_fraction: 0.75,
        };
        let mut config =
            TrainerConfig::new(StrategyConfig::from_name("scl").unwrap(), reward, 4, 1);
        config.random_every = 0;
        let mut t = Trainer::new(grid, config).unwrap();
        let r = t.connect();
        let mut seen = [false; 2];
        let e6 = 6.0f64.exp();
        let mut checked = 0;
        for _ in 0..40 {
            let i = t.next_task(r).unwrap();
            seen[i.task.cell] = true;
            let student = if i.task.cell == 0 { 80.0 } else { 20.0 };
            let reported = t.report(r, i.id, student).unwrap();
            // Trainer rewards are friendly while fewer than 3 episodes were done before, adversarial after.
            let expected_sign = if reported.episodes <= 3 { 1.0 } else { -1.0 };
            assert_eq!(reported.trainer_reward, expected_sign * student);
            if seen[0] && seen[1] {
                // exp(+-60/10): the good cell before the switch, the weak one after.
                let p = t.probabilities().unwrap();
                let favoured = if reported.episodes < 3 { 0 } else { 1 };
                assert!((p[favoured] - e6 / (1.0 + e6)).abs() < 1e-12, "{p:?}");
                checked += 1;
            }
        }
        assert!(checked > 30);
    }

    #[test]
    fn ddrl_needs_a_learner_and_bad_configs_are_refused() {
        let config = TrainerConfig::new(
            StrategyConfig::from_name("ddrl").unwrap(),
            RewardKind::Friendly,
            10,
            1,
        );
        assert!(Trainer::new(TaskGrid::distance_direction(), config).is_err());
        let config = TrainerConfig::new(
            StrategyConfig::Scl(SclConfig { temperature: 0.0 }),
            RewardKind::Friendly,
            10,
            1,
        );
        assert!(Trainer::new(TaskGrid::distance_direction(), config).is_err());
    }
}

#[cfg(test)]
mod resume_tests {
    use super::*;
    use crate::reward::RewardKind;

    /// Drives `trainer` for `episodes` episodes with a student whose reward depends on the cell and the
    /// episode count, and returns the cells picked.
    fn drive(trainer: &mut Trainer, runner: RunnerId, episodes: u64) -> Vec<usize> {
        (0..episodes)
            .map(|_| {
                let issued = trainer.next_task(runner).unwrap();
                let k = trainer.counters().reported as f64;
                let reward = (issued.task.cell % 11) as f64 * 7.0 + k * 0.01;
                trainer.report(runner, issued.id, reward).unwrap();
                issued.task.cell
            })
            .collect()
    }

    #[test]
    fn a_resumed_run_continues_exactly_as_an_uninterrupted_one() {
        let dir = std::env::temp_dir().join(format!("trainer-resume-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for strategy in ["random", "scl", "alp"] {
            let config = TrainerConfig::new(
                StrategyConfig::from_name(strategy).unwrap(),
                RewardKind::Dynamic {
                    switch_fraction: 0.5,
                },
                600,
                21,
            );
            let grid = TaskGrid::distance_direction();
            let mut whole = Trainer::new(grid.clone(), config).unwrap();
            let r = whole.connect();
            let uninterrupted = drive(&mut whole, r, 600);

            let mut first = Trainer::new(grid, config).unwrap();
            let r = first.connect();
            let mut cells = drive(&mut first, r, 250);
            let path = dir.join(format!("{strategy}.toml"));
            first.save(&path).unwrap();
            drop(first); // the "kill"
            let state = crate::checkpoint::TrainerState::load(&path).unwrap();
            let mut resumed = Trainer::restore(state, None).unwrap();
            let r = resumed.connect();
            cells.extend(drive(&mut resumed, r, 350));
            assert_eq!(cells, uninterrupted, "{strategy}");
            assert_eq!(resumed.table(), whole.table(), "{strategy}");
            assert_eq!(resumed.counters(), whole.counters(), "{strategy}");
        }
        // A torn or foreign file is a clear error, not a panic.
        let bad = dir.join("bad.toml");
        std::fs::write(&bad, "format = 1\nconfig = 3\n").unwrap();
        let error = crate::checkpoint::TrainerState::load(&bad).unwrap_err();
        assert!(error.to_string().contains("bad.toml"), "{error}");
        std::fs::write(&bad, "format = 99\n").unwrap();
        assert!(crate::checkpoint::TrainerState::load(&bad).is_err());
        assert!(crate::checkpoint::TrainerState::load(&dir.join("missing.toml")).is_err());
        // No temporary file is left behind by a save.
        assert!(!dir.join("scl.toml.tmp").exists());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
