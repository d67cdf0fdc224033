//! Double deep reinforcement learning (paper section III): the trainer is itself a reinforcement learner.
//! Its observation is the grid of eq. 1 (one number per cell), its action a point in `[-1, 1]^2` that names
//! a cell, its reward the trainer reward of the episode it chose.
//!
//! The learner sits behind [`PolicyLearner`], a strict ask/tell interface: `ask` returns an action for an
//! observation, `tell` ends that one-step episode with its reward, and only then may the next `ask` come.
//! The paper's trainer step hands one task to all `n` runner threads and rewards it with the mean of their
//! `n` student rewards (eqs. 1-3). Here a *decision* (one ask) stays open until `share` of its tasks
//! (`DdrlConfig::share`, default 1) have been reported, and every task asked for while it is open gets its
//! cell; then the learner is told the mean trainer reward of those `share` reports and the next ask makes a
//! new decision. Runners never wait (a runner waiting for another's report could deadlock a student that
//! steps its environments in lockstep). Reports of a decision's tasks that arrive after it closed still
//! update eq. 1 but are not told to the learner; a decision whose open tasks were all abandoned without
//! any report is told as truncated.
//!
//! The mapping from an action to a cell cuts `[-1, 1]` into `len` equal intervals per axis; the point 1 itself
//! belongs to the last interval. PPO's Gaussian samples are clipped to the box, so a sample beyond a bound
//! lands exactly on it: such a *border hit* is counted per axis and per decision, the problem the paper
//! reports in V.C.

use serde::{Deserialize, Serialize};

/// A learner failed.
#[derive(Debug, thiserror::Error)]
#[error("DDRL learner: {0}")]
pub struct LearnerError(pub String);

/// The reinforcement learner DDRL drives (PPO in the paper, preset `ppo2`).
pub trait PolicyLearner: Send {
    /// An action (length 2, not yet clipped) for `observation`.
    fn ask(&mut self, observation: &[f32]) -> Result<Vec<f32>, LearnerError>;
    /// Ends the one-step episode of the last `ask`: `Some(reward)`, or `None` when no task of it was
    /// rewarded (truncated); `next_observation` is the observation after it.
    fn tell(&mut self, reward: Option<f64>, next_observation: &[f32]) -> Result<(), LearnerError>;
    /// Writes the learner's whole state (network, optimiser, normalisers, counters) to `path` atomically.
    /// Called only between a `tell` and the next `ask`.
    fn save(&self, path: &std::path::Path) -> Result<(), LearnerError>;
}

/// The cell an action names, and whether each coordinate sat on a border (at or beyond -1 or 1).
pub fn action_to_cell(action: &[f32], rows: usize, columns: usize) -> (usize, [bool; 2]) {
    let (row, row_border) = axis_index(action.first().copied().unwrap_or(0.0), rows);
    let (column, column_border) = axis_index(action.get(1).copied().unwrap_or(0.0), columns);
    (row * columns + column, [row_border, column_border])
}

/// One coordinate's interval index among `len` and whether it is on a border.
fn axis_index(value: f32, len: usize) -> (usize, bool) {
    // A NaN from a diverged network is treated as the centre, not a border.
    let value = if value.is_nan() { 0.0 } else { value };
    let clipped = value.clamp(-1.0, 1.0);
    let border = clipped <= -1.0 || clipped >= 1.0;
    let index = (((f64::from(clipped) + 1.0) / 2.0) * len as f64).floor() as usize;
    (index.min(len - 1), border)
}

/// DDRL's parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DdrlConfig {
    /// The observation handed to the learner is eq. 1 divided by this (student rewards are ~0..100).
    pub observation_scale: f64,
    /// The learner's reward is the trainer reward divided by this.
    pub reward_scale: f64,
    /// Tasks per decision (the paper's `n` threads per trainer step; at least 1).
    pub share: u32,
}

impl Default for DdrlConfig {
    fn default() -> Self {
        DdrlConfig {
            observation_scale: 100.0,
            reward_scale: 100.0,
            share: 1,
        }
    }
}

/// How often DDRL's actions hit the border of the action box.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct BorderCounts {
    /// Actions taken.
    pub actions: u64,
    /// Actions with the row coordinate on a border.
    pub row: u64,
    /// Actions with the column coordinate on a border.
    pub column: u64,
    /// Actions with either coordinate on a border.
    pub any: u64,
}

impl BorderCounts {
    /// Counts one action's border flags.
    pub fn add(&mut self, border: [bool; 2]) {
        self.actions += 1;
        self.row += u64::from(border[0]);
        self.column += u64::from(border[1]);
        self.any += u64::from(border[0] || border[1]);
    }

    /// Share of actions with either coordinate on a border (0 before any action).
    pub fn any_share(&self) -> f64 {
        if self.actions == 0 {
            0.0
        } else {
            self.any as f64 / self.actions as f64
        }
    }
}

/// The decision being trained.
#[derive(Debug, Clone, Copy)]
struct Decision {
    id: u64,
    cell: usize,
    outstanding: u32,
    reward_sum: f64,
    rewarded: u32,
}

/// DDRL: a learner, its open decision and its counters.
pub struct Ddrl {
    /// Parameters.
    pub config: DdrlConfig,
    learner: Box<dyn PolicyLearner>,
    open: Option<Decision>,
    decisions: u64,
    /// Border statistics (one count per decision).
    pub borders: BorderCounts,
}

impl std::fmt::Debug for Ddrl {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Ddrl")
            .field("config", &self.config)
            .field("open", &self.open)
            .field("borders", &self.borders)
            .finish_non_exhaustive()
    }
}

impl Ddrl {
    /// DDRL over `learner`.
    pub fn new(config: DdrlConfig, learner: Box<dyn PolicyLearner>) -> Ddrl {
        Ddrl {
            config,
            learner,
            open: None,
            decisions: 0,
            borders: BorderCounts::default(),
        }
    }

    fn scaled(&self, observation: &[f64]) -> Vec<f32> {
        observation
            .iter()
            .map(|o| (o / self.config.observation_scale) as f32)
            .collect()
    }

    /// The cell of the next task and its decision's id, given the observation (eq. 1 per cell): the open
    /// decision's, or a new decision's if none is open.
    pub fn pick(
        &mut self,
        observation: &[f64],
        rows: usize,
        columns: usize,
    ) -> Result<(usize, u64), LearnerError> {
        if let Some(open) = &mut self.open {
            open.outstanding += 1;
            return Ok((open.cell, open.id));
        }
        let action = self.learner.ask(&self.scaled(observation))?;
        let (cell, border) = action_to_cell(&action, rows, columns);
        self.borders.add(border);
        self.decisions += 1;
        let id = self.decisions;
        self.open = Some(Decision {
            id,
            cell,
            outstanding: 1,
            reward_sum: 0.0,
            rewarded: 0,
        });
        Ok((cell, id))
    }

    /// A task of decision `decision` ended: `Some(trainer reward)`, or `None` if its runner went away.
    /// `observation` is eq. 1 after it. Returns whether a decision closed (the learner was told).
    pub fn finish(
        &mut self,
        decision: u64,
        trainer_reward: Option<f64>,
        observation: &[f64],
    ) -> Result<bool, LearnerError> {
        let share = self.config.share.max(1);
        let Some(open) = self.open.as_mut().filter(|o| o.id == decision) else {
            // A late task of a decision already told.
            return Ok(false);
        };
        open.outstanding = open.outstanding.saturating_sub(1);
        if let Some(r) = trainer_reward {
            open.reward_sum += r;
            open.rewarded += 1;
        }
        let reward = if open.rewarded >= share {
            Some(open.reward_sum / f64::from(open.rewarded) / self.config.reward_scale)
        } else if open.outstanding == 0 && open.rewarded == 0 {
            None
        } else {
            return Ok(false);
        };
        self.open = None;
        let next = self.scaled(observation);
        self.learner.tell(reward, &next)?;
        Ok(true)
    }

    /// Whether no decision is open (the learner may be saved).
    pub fn idle(&self) -> bool {
        self.open.is_none()
    }

    /// The learner, to checkpoint it.
    pub fn learner(&self) -> &dyn PolicyLearner {
        self.learner.as_ref()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn actions_map_to_cells_with_the_borders_in_the_end_cells() {
        // 18 rows x 14 columns, the paper's grid.
        assert_eq!(action_to_cell(&[-1.0, -1.0], 18, 14), (0, [true, true]));
        assert_eq!(action_to_cell(&[1.0, 1.0], 18, 14), (251, [true, true]));
        // Beyond the box: clipped onto the border.
        assert_eq!(action_to_cell(&[-7.0, 3.5], 18, 14), (13, [true, true]));
        assert_eq!(
            action_to_cell(&[2.0, -0.999], 18, 14),
            (17 * 14, [true, false])
        );
        // Just inside the borders: the end cells, not a border hit.
        assert_eq!(action_to_cell(&[-0.99, 0.99], 18, 14), (13, [false, false]));
        // The centre of an even axis is the first cell of its upper half; interval edges go up.
        assert_eq!(
            action_to_cell(&[0.0, 0.0], 18, 14),
            (9 * 14 + 7, [false, false])
        );
        // -1 + 2/14 is the start of column 1.
        let edge = -1.0 + 2.0 / 14.0 + 1e-6;
        assert_eq!(action_to_cell(&[-1.0, edge], 18, 14).0, 1);
        // NaN: the centre, no border.
        assert_eq!(
            action_to_cell(&[f32::NAN, f32::NAN], 3, 3),
            (4, [false, false])
        );
        // One-cell axis.
        assert_eq!(action_to_cell(&[1.0, 0.3], 1, 1), (0, [true, false]));
    }

    #[test]
    fn every_cell_is_reachable_and_intervals_are_equal() {
        let (rows, columns) = (18usize, 14usize);
        let mut hits = vec![0u32; rows * columns];
        let steps = 1800;
        for i in 0..steps {
            for j in 0..1400 {
                let a = -1.0 + 2.0 * (i as f32 + 0.5) / steps as f32;
                let b = -1.0 + 2.0 * (j as f32 + 0.5) / 1400.0;
                hits[action_to_cell(&[a, b], rows, columns).0] += 1;
            }
        }
        assert!(hits.iter().all(|h| *h == 100 * 100), "{hits:?}");
    }

    #[test]
    fn border_counts() {
        let mut counts = BorderCounts::default();
        counts.add([true, false]);
        counts.add([true, true]);
        counts.add([false, false]);
        counts.add([false, true]);
        assert_eq!(
            counts,
            BorderCounts {
                actions: 4,
                row: 2,
                column: 2,
                any: 3
            }
        );
        assert_eq!(counts.any_share(), 0.75);
    }
}

#[cfg(test)]
mod decision_tests {
    use super::*;
    use crate::grid::TaskGrid;
    use crate::reward::RewardKind;
    use crate::trainer::{StrategyConfig, Trainer, TrainerConfig};
    use std::sync::{Arc, Mutex};

    /// What a scripted learner was told: (reward, next observation's first entry).
    type Log = Arc<Mutex<Vec<(Option<f64>, f32)>>>;

    /// A learner that plays a fixed list of actions in turn and logs every tell; it checks the strict
    /// ask/tell alternation the PPO learner requires.
    struct Scripted {
        actions: Vec<[f32; 2]>,
        next: usize,
        asked: bool,
        log: Log,
    }

    impl PolicyLearner for Scripted {
        fn ask(&mut self, observation: &[f32]) -> Result<Vec<f32>, LearnerError> {
            assert!(!self.asked, "ask twice without a tell");
            assert_eq!(observation.len(), 252);
            self.asked = true;
            let a = self.actions[self.next % self.actions.len()];
            self.next += 1;
            Ok(a.to_vec())
        }

        fn tell(&mut self, reward: Option<f64>, next: &[f32]) -> Result<(), LearnerError> {
            assert!(self.asked, "tell without an ask");
            self.asked = false;
            self.log.lock().unwrap().push((reward, next[0]));
            Ok(())
        }

        fn save(&self, _: &std::path::Path) -> Result<(), LearnerError> {
            Ok(())
        }
    }

    fn ddrl_trainer(share: u32, actions: Vec<[f32; 2]>) -> (Trainer, Log) {
        let log = Log::default();
        let learner = Scripted {
            actions,
            next: 0,
            asked: false,
            log: log.clone(),
        };
        let strategy = StrategyConfig::Ddrl(DdrlConfig {
            share,
            ..DdrlConfig::default()
        });
        let mut config = TrainerConfig::new(strategy, RewardKind::Adversarial, 1000, 1);
        config.random_every = 0;
        let trainer =
            Trainer::with_learner(TaskGrid::distance_direction(), config, Box::new(learner))
                .unwrap();
        (trainer, log)
    }

    #[test]
    fn one_runner_one_decision_per_task_with_borders_counted() {
        // Actions: a corner beyond the box, the centre, a row border only.
        let (mut t, log) = ddrl_trainer(1, vec![[-3.0, 5.0], [0.0, 0.0], [1.0, 0.2]]);
        let r = t.connect();
        let mut cells = Vec::new();
        for reward in [50.0, 20.0, 80.0] {
            let i = t.next_task(r).unwrap();
            assert!(!t.checkpointable(), "a decision is open");
            cells.push(i.task.cell);
            t.report(r, i.id, reward).unwrap();
            assert!(t.checkpointable());
        }
        assert_eq!(cells, vec![13, 9 * 14 + 7, 17 * 14 + 8]);
        // Adversarial trainer reward / 100; cell 0 was never trained, so it still observes 0.
        let told: Vec<Option<f64>> = log.lock().unwrap().iter().map(|e| e.0).collect();
        assert_eq!(told, vec![Some(-0.5), Some(-0.2), Some(-0.8)]);
        let b = t.border_counts().unwrap();
        assert_eq!((b.actions, b.row, b.column, b.any), (3, 2, 1, 2));
    }

    #[test]
    fn a_decision_serves_every_ask_until_share_reports_and_tells_their_mean() {
        let (mut t, log) = ddrl_trainer(2, vec![[0.5, 0.5], [-0.5, -0.5], [0.9, -0.9]]);
        let (a, b, c) = (t.connect(), t.connect(), t.connect());
        let ia = t.next_task(a).unwrap();
        let ib = t.next_task(b).unwrap();
        assert_eq!(ia.task.cell, ib.task.cell, "both tasks of one decision");
        t.report(a, ia.id, 40.0).unwrap();
        // Still open (one report of two): a's next ask joins it, without waiting.
        let ia = t.next_task(a).unwrap();
        assert_eq!(ia.task.cell, ib.task.cell);
        assert!(log.lock().unwrap().is_empty());
        t.report(b, ib.id, 60.0).unwrap();
        assert_eq!(
            log.lock().unwrap()[0].0,
            Some(-0.5),
            "the mean of 40 and 60, adversarial, / 100"
        );
        // The next ask is a new decision; a's late report of the old one is recorded but not told.
        let ic = t.next_task(c).unwrap();
        assert_ne!(ic.task.cell, ia.task.cell);
        t.report(a, ia.id, 99.0).unwrap();
        assert_eq!(t.table().observation(ia.task.cell), 99.0);
        assert_eq!(log.lock().unwrap().len(), 1);
        // c leaves holding the new decision's only task: told as truncated.
        t.disconnect(c);
        assert_eq!(log.lock().unwrap()[1].0, None);
        assert_eq!(t.border_counts().unwrap().actions, 2);
        assert!(t.checkpointable());
    }
}
