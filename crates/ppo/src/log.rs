//! The per-run CSV log: one row per iteration.

use crate::learner::IterationStats;
use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::Path;

/// Column names, in order.
pub const CSV_COLUMNS: [&str; 17] = [
    "global_step",
    "iteration",
    "episodes",
    "mean_return",
    "mean_length",
    "policy_loss",
    "value_loss",
    "entropy",
    "approx_kl",
    "clip_fraction",
    "explained_variance",
    "learning_rate",
    "grad_norm",
    "steps_per_second",
    "acting_seconds",
    "learning_seconds",
    "wall_seconds",
];

/// A CSV file receiving one row per iteration.
pub struct CsvLog {
    out: BufWriter<File>,
}

impl CsvLog {
    /// Opens `path` for a run: creates it with a header, or, when `append` is set and the file exists (a
    /// resumed run), adds rows after the existing ones.
    pub fn open(path: &Path, append: bool) -> std::io::Result<Self> {
        let existing = append && path.exists();
        let file = if existing {
            OpenOptions::new().append(true).open(path)?
        } else {
            File::create(path)?
        };
        let mut out = BufWriter::new(file);
        if !existing {
            writeln!(out, "{}", CSV_COLUMNS.join(","))?;
            out.flush()?;
        }
        Ok(Self { out })
    }

    /// Appends one row (an empty field where there is no value yet) and flushes it.
    pub fn write(
        &mut self,
        s: &IterationStats,
        batch: usize,
        wall_seconds: f64,
    ) -> std::io::Result<()> {
        let opt = |v: Option<f64>| v.map_or(String::new(), |x| x.to_string());
        let c = s.counters;
        writeln!(
            self.out,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            c.global_step,
            c.iteration,
            c.episodes,
            opt(s.mean_return),
            opt(s.mean_length),
            s.policy_loss,
            s.value_loss,
            s.entropy,
            s.approx_kl,
            s.clip_fraction,
            s.explained_variance,
            s.learning_rate,
            s.grad_norm,
            s.steps_per_second(batch),
            s.acting_seconds,
            s.learning_seconds,
            wall_seconds
        )?;
        self.out.flush()
    }
}
