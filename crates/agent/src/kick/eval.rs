//! `spark-agent eval-kick`: the paper's quality of a trained kick, the unweighted mean over all
//! cells of a task grid of the mean reward of K repetitions per cell, with the deterministic
//! policy, in parallel; a per-cell CSV and a heatmap PNG (the paper's figure 3).

use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use ppo::learner::LearnerState;
use trainer::{Task, TaskGrid, UniformSource};

use super::env::{KickCounters, KickEnv, KickOutcome};
use super::in_process::InProcessTransport;
use super::policy::KickPolicy;
use super::settings::KickSettings;

/// One cell's result.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CellResult {
    /// The cell's task.
    pub task: Task,
    /// Mean reward over the repetitions.
    pub mean_reward: f64,
    /// Mean distance of the ball's rest position from the desired one (m).
    pub mean_miss: f64,
    /// Mean distance the ball went (m).
    pub mean_kick: f64,
    /// Share of repetitions in which the robot fell.
    pub fall_rate: f64,
}

/// A whole evaluation.
#[derive(Clone, Debug, PartialEq)]
pub struct EvalReport {
    /// Every cell, in the grid's order.
    pub cells: Vec<CellResult>,
    /// Repetitions per cell.
    pub reps: u32,
    /// Simulated cycles.
    pub cycles: u64,
    /// Wall time (s).
    pub wall_seconds: f64,
}

impl EvalReport {
    /// The paper's quality: the unweighted mean of the cells' mean rewards.
    pub fn quality(&self) -> f64 {
        self.cells.iter().map(|c| c.mean_reward).sum::<f64>() / self.cells.len().max(1) as f64
    }

    /// The last line `eval-kick` prints.
    pub fn quality_line(&self) -> String {
        format!(
            "quality={:.2} cells={} reps={}",
            self.quality(),
            self.cells.len(),
            self.reps
        )
    }

    /// The per-cell CSV.
    pub fn csv(&self) -> String {
        let mut s = String::from(
            "cell,distance,direction_deg,rel_x,rel_y,mean_reward,mean_miss,mean_kick,fall_rate\n",
        );
        for c in &self.cells {
            let t = c.task;
            let _ = writeln!(
                s,
                "{},{},{},{},{},{:.3},{:.3},{:.3},{:.3}",
                t.cell,
                t.distance,
                t.direction_deg,
                t.rel_x,
                t.rel_y,
                c.mean_reward,
                c.mean_miss,
                c.mean_kick,
                c.fall_rate
            );
        }
        s
    }
}

/// What to evaluate and how.
#[derive(Clone, Debug)]
pub struct EvalOptions {
    /// The grid.
    pub grid: TaskGrid,
    /// Repetitions per cell.
    pub reps: u32,
    /// Worker threads.
    pub threads: usize,
    /// Seed of the game noise (episode `(cell, rep)` always gets the same seed).
    pub seed: u64,
    /// Episode settings (those of the training run).
    pub settings: KickSettings,
    /// Show a progress bar.
    pub progress: bool,
}

/// The seed of episode `rep` of `cell`: independent of the thread that runs it.
fn episode_seed(seed: u64, cell: usize, rep: u32) -> u64 {
    let mut z = seed ^ ((cell as u64) << 32) ^ u64::from(rep);
    // splitmix64's finaliser, so that neighbouring cells get unrelated streams.
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Runs every (cell, repetition) episode with the policy of `state`.
pub fn eval_kick(state: &LearnerState, options: &EvalOptions) -> anyhow::Result<EvalReport> {
    let cells = options.grid.cells();
    let reps = options.reps.max(1);
    let jobs = cells * reps as usize;
    let next = Arc::new(AtomicUsize::new(0));
    let counters = Arc::new(KickCounters::default());
    let bar = if options.progress {
        ProgressBar::new(jobs as u64)
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} episodes  {per_sec}  eta {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let started = std::time::Instant::now();
    let threads = options.threads.max(1).min(jobs.max(1));
    let results: Vec<anyhow::Result<Vec<(usize, KickOutcome)>>> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let next = next.clone();
                let counters = counters.clone();
                let bar = bar.clone();
                scope.spawn(move || -> anyhow::Result<Vec<(usize, KickOutcome)>> {
                    let mut policy = KickPolicy::from_state(state)?;
                    let transport =
                        InProcessTransport::new(&options.settings, options.seed ^ t as u64)
                            .context("setting up the in-process simulation")?;
                    let mut env = KickEnv::new(
                        options.settings.clone(),
                        Box::new(transport),
                        Box::new(UniformSource::new(options.grid.clone(), 0)),
                        counters,
                    );
                    let mut out = Vec::new();
                    loop {
                        let job = next.fetch_add(1, Ordering::Relaxed);
                        if job >= jobs {
                            break;
                        }
                        let (cell, rep) = (job / reps as usize, (job % reps as usize) as u32);
                        let task = options.grid.task(cell);
                        let outcome =
                            env.run_episode(task, episode_seed(options.seed, cell, rep), |obs| {
                                policy.act(obs)
                            })?;
                        out.push((cell, outcome));
                        bar.inc(1);
                    }
                    Ok(out)
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err(anyhow::anyhow!("an evaluation thread panicked")))
            })
            .collect()
    });
    bar.finish_and_clear();
    let mut sums = vec![(0.0, 0.0, 0.0, 0.0, 0u32); cells];
    for outcome in results {
        for (cell, o) in outcome? {
            let s = &mut sums[cell];
            s.0 += o.reward;
            s.1 += o.miss;
            s.2 += o.rest[0].hypot(o.rest[1]);
            s.3 += f64::from(u8::from(o.fell));
            s.4 += 1;
        }
    }
    let cells = sums
        .iter()
        .enumerate()
        .map(|(cell, s)| {
            let n = f64::from(s.4.max(1));
            CellResult {
                task: options.grid.task(cell),
                mean_reward: s.0 / n,
                mean_miss: s.1 / n,
                mean_kick: s.2 / n,
                fall_rate: s.3 / n,
            }
        })
        .collect();
    Ok(EvalReport {
        cells,
        reps,
        cycles: counters.cycles.load(Ordering::Relaxed),
        wall_seconds: started.elapsed().as_secs_f64(),
    })
}

/// The heatmap: one square per cell, rows and columns as the grid's axes, colour the cell's mean
/// reward from -25 (blue) through 0 (white) to 100 (red), the value written in it.
pub fn write_heatmap(report: &EvalReport, grid: &TaskGrid, path: &Path) -> anyhow::Result<()> {
    use plotters::prelude::*;
    let (rows, columns) = (grid.rows.values.len(), grid.columns.values.len());
    let cell_px = 44u32;
    let (left, top, right, bottom) = (80u32, 50u32, 20u32, 60u32);
    let size = (
        left + right + cell_px * columns as u32,
        top + bottom + cell_px * rows as u32,
    );
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE)?;
    let colour = |r: f64| {
        let lerp = |a: f64, b: f64, t: f64| (a + (b - a) * t.clamp(0.0, 1.0)) as u8;
        if r >= 0.0 {
            let t = r / 100.0;
            RGBColor(255, lerp(255.0, 40.0, t), lerp(255.0, 40.0, t))
        } else {
            let t = -r / 25.0;
            RGBColor(lerp(255.0, 40.0, t), lerp(255.0, 80.0, t), 255)
        }
    };
    for c in &report.cells {
        let (row, column) = grid.coordinates(c.task.cell);
        let x = (left + cell_px * column as u32) as i32;
        let y = (top + cell_px * row as u32) as i32;
        let rect = [(x, y), (x + cell_px as i32 - 1, y + cell_px as i32 - 1)];
        root.draw(&Rectangle::new(rect, colour(c.mean_reward).filled()))?;
    }
    // Text needs a system font; a machine without one still gets the colours.
    let labels = || -> anyhow::Result<()> {
        let font = ("sans-serif", 13).into_font();
        for c in &report.cells {
            let (row, column) = grid.coordinates(c.task.cell);
            let x = (left + cell_px * column as u32 + 6) as i32;
            let y = (top + cell_px * row as u32 + cell_px / 2 - 6) as i32;
            root.draw_text(
                &format!("{:.0}", c.mean_reward),
                &font.color(&BLACK),
                (x, y),
            )?;
        }
        for (k, v) in grid.columns.values.iter().enumerate() {
            let x = (left + cell_px * k as u32 + 8) as i32;
            let y = (top + cell_px * rows as u32 + 6) as i32;
            root.draw_text(&format!("{v}"), &font.color(&BLACK), (x, y))?;
        }
        for (k, v) in grid.rows.values.iter().enumerate() {
            let y = (top + cell_px * k as u32 + cell_px / 2 - 6) as i32;
            root.draw_text(&format!("{v}"), &font.color(&BLACK), (10, y))?;
        }
        let title = format!(
            "{}: rows {:?}, columns {:?}; {}",
            grid.name,
            grid.rows.param,
            grid.columns.param,
            report.quality_line()
        );
        root.draw_text(
            &title,
            &("sans-serif", 16).into_font().color(&BLACK),
            (10, 15),
        )?;
        Ok(())
    };
    if let Err(error) = labels() {
        tracing::warn!("heatmap without labels: {error}");
    }
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn episode_seeds_differ_across_cells_and_repetitions() {
        let a = episode_seed(1, 0, 0);
        assert_ne!(a, episode_seed(1, 0, 1));
        assert_ne!(a, episode_seed(1, 1, 0));
        assert_ne!(a, episode_seed(2, 0, 0));
        assert_eq!(a, episode_seed(1, 0, 0));
    }
}
