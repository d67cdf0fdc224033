//! A training loop around [`Ppo`]: progress bar, CSV log, periodic atomic checkpoints and an optional
//! early stop once the running mean return reaches a target.

use crate::checkpoint::{self, CheckpointError};
use crate::learner::{Counters, Ppo, PpoError, RECENT_EPISODES};
use crate::log::CsvLog;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;
use std::time::Instant;

/// Failures of a training run.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The learner failed.
    #[error(transparent)]
    Ppo(#[from] PpoError),
    /// The CSV log could not be written.
    #[error("cannot write the CSV log: {0}")]
    Log(#[from] std::io::Error),
    /// A checkpoint could not be written.
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
}

/// How to run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Write one CSV row per iteration here (appending when the run was resumed).
    pub csv: Option<PathBuf>,
    /// Save a checkpoint here every `checkpoint_every` iterations and at the end.
    pub checkpoint: Option<PathBuf>,
    /// Iterations between checkpoints (0: only at the end).
    pub checkpoint_every: u64,
    /// Show a progress bar on stderr.
    pub progress: bool,
    /// Stop as soon as the mean return of the last 100 episodes reaches this value.
    pub target_return: Option<f64>,
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    /// Counters at the end.
    pub counters: Counters,
    /// Mean return of the last 100 episodes at the end.
    pub mean_return: Option<f64>,
    /// The global step at which the target was reached, if it was.
    pub reached_target_at: Option<u64>,
    /// Total time spent acting.
    pub acting_seconds: f64,
    /// Total time spent learning.
    pub learning_seconds: f64,
    /// Wall time of the run.
    pub wall_seconds: f64,
}

/// Trains until the budget is spent or the target is reached.
pub fn train(ppo: &mut Ppo, options: &RunOptions) -> Result<RunSummary, RunError> {
    let batch = ppo.config().batch_size();
    let total = ppo.config().total_timesteps;
    let resumed = ppo.counters().global_step > 0;
    let mut log = options
        .csv
        .as_ref()
        .map(|p| CsvLog::open(p, resumed))
        .transpose()?;
    let bar = if options.progress {
        ProgressBar::new(total)
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} steps  {per_sec}  eta {eta}  {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_position(ppo.counters().global_step);
    let started = Instant::now();
    let mut summary = RunSummary {
        counters: ppo.counters(),
        mean_return: ppo.mean_recent_return(),
        reached_target_at: None,
        acting_seconds: 0.0,
        learning_seconds: 0.0,
        wall_seconds: 0.0,
    };
    while !ppo.finished() {
        let stats = ppo.iterate()?;
        summary.acting_seconds += stats.acting_seconds;
        summary.learning_seconds += stats.learning_seconds;
        summary.counters = stats.counters;
        summary.mean_return = stats.mean_return;
        if let Some(log) = &mut log {
            log.write(&stats, batch, started.elapsed().as_secs_f64())?;
        }
        bar.set_position(stats.counters.global_step);
        if let Some(mean) = stats.mean_return {
            bar.set_message(format!("mean return {mean:.1}"));
        }
        tracing::debug!(step = stats.counters.global_step, mean_return = ?stats.mean_return, kl = stats.approx_kl, "iteration");
        let every = options.checkpoint_every;
        if let Some(path) = &options.checkpoint
            && every > 0
            && stats.counters.iteration.is_multiple_of(every)
        {
            checkpoint::save(&ppo.state(), path)?;
        }
        let full_window = ppo.recent_episode_count() >= RECENT_EPISODES;
        if let (Some(target), Some(mean)) = (options.target_return, stats.mean_return)
            && full_window
            && mean >= target
        {
            summary.reached_target_at = Some(stats.counters.global_step);
            break;
        }
    }
    if let Some(path) = &options.checkpoint {
        checkpoint::save(&ppo.state(), path)?;
    }
    bar.finish_and_clear();
    summary.wall_seconds = started.elapsed().as_secs_f64();
    Ok(summary)
}
