//! The trainer's state on disk: written atomically (a temporary file beside the target, flushed to disk,
//! then renamed over it), so a run killed at any moment leaves either the previous checkpoint or the new
//! one, never a torn file. DDRL's learner writes its own file beside it (`<file>.learner`).
//!
//! Format: TOML of [`TrainerState`], whose first field is the format version.

use crate::grid::TaskGrid;
use crate::observation::CellTable;
use crate::strategy::alp::Alp;
use crate::strategy::ddrl::BorderCounts;
use crate::trainer::{TrainerConfig, TrainerCounters};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The checkpoint format version.
pub const FORMAT_VERSION: u32 = 1;

/// A checkpoint could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// File-system failure.
    #[error("trainer checkpoint {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The file is not a trainer checkpoint this version reads, or does not fit the run.
    #[error("trainer checkpoint {path}: {reason}")]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}

/// The random stream's exact position.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RngState {
    /// The 32-byte seed, hex.
    pub seed: String,
    /// The stream number.
    pub stream: u64,
    /// The position in the stream, in 32-bit words (decimal: it may exceed 64 bits).
    pub word_pos: String,
}

impl RngState {
    /// The state of `rng`.
    pub fn capture(rng: &ChaCha8Rng) -> RngState {
        RngState {
            seed: rng.get_seed().iter().map(|b| format!("{b:02x}")).collect(),
            stream: rng.get_stream(),
            word_pos: rng.get_word_pos().to_string(),
        }
    }

    /// The generator at this state, or `None` if the text is not a valid state.
    pub fn restore(&self) -> Option<ChaCha8Rng> {
        use rand::SeedableRng;
        if self.seed.len() != 64 || !self.seed.is_ascii() {
            return None;
        }
        let mut seed = [0u8; 32];
        for (i, byte) in seed.iter_mut().enumerate() {
            *byte = u8::from_str_radix(&self.seed[2 * i..2 * i + 2], 16).ok()?;
        }
        let mut rng = ChaCha8Rng::from_seed(seed);
        rng.set_stream(self.stream);
        rng.set_word_pos(self.word_pos.parse().ok()?);
        Some(rng)
    }
}

/// Everything a trainer needs to continue a run, except DDRL's network.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainerState {
    /// [`FORMAT_VERSION`].
    pub format: u32,
    /// The run's configuration.
    pub config: TrainerConfig,
    /// The run's grid.
    pub grid: TaskGrid,
    /// Counters.
    pub counters: TrainerCounters,
    /// The next runner id to hand out.
    pub next_runner: u64,
    /// The random stream.
    pub rng: RngState,
    /// Per-cell observations and counts.
    pub table: CellTable,
    /// ALP's memory (ALP runs only).
    pub alp: Option<Alp>,
    /// DDRL's border counts (DDRL runs only).
    pub borders: Option<BorderCounts>,
}

/// Writes `bytes` to `path` atomically.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), CheckpointError> {
    let io = |source| CheckpointError::Io {
        path: path.to_owned(),
        source,
    };
    let mut temporary = path.as_os_str().to_owned();
    temporary.push(".tmp");
    let temporary = PathBuf::from(temporary);
    {
        let mut file = std::fs::File::create(&temporary).map_err(io)?;
        file.write_all(bytes).map_err(io)?;
        file.sync_all().map_err(io)?;
    }
    std::fs::rename(&temporary, path).map_err(io)?;
    // The rename itself is durable once the directory is synced (best effort: not every platform can).
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty())
        && let Ok(dir) = std::fs::File::open(dir)
    {
        let _ = dir.sync_all();
    }
    Ok(())
}

impl TrainerState {
    /// Saves the state to `path` atomically.
    pub fn save(&self, path: &Path) -> Result<(), CheckpointError> {
        let text = toml::to_string(self).map_err(|e| CheckpointError::Format {
            path: path.to_owned(),
            reason: e.to_string(),
        })?;
        write_atomically(path, text.as_bytes())
    }

    /// Reads a state from `path`.
    pub fn load(path: &Path) -> Result<TrainerState, CheckpointError> {
        let text = std::fs::read_to_string(path).map_err(|source| CheckpointError::Io {
            path: path.to_owned(),
            source,
        })?;
        let format = |reason: String| CheckpointError::Format {
            path: path.to_owned(),
            reason,
        };
        let state: TrainerState = toml::from_str(&text).map_err(|e| format(e.to_string()))?;
        if state.format != FORMAT_VERSION {
            return Err(format(format!(
                "format version {} (this build reads {FORMAT_VERSION})",
                state.format
            )));
        }
        if state.table.cells() != state.grid.cells() || state.rng.restore().is_none() {
            return Err(format(
                "the cell table or random state does not fit the grid".into(),
            ));
        }
        Ok(state)
    }

    /// The learner file that goes with a trainer checkpoint at `path`.
    pub fn learner_path(path: &Path) -> PathBuf {
        let mut name = path.as_os_str().to_owned();
        name.push(".learner");
        PathBuf::from(name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn the_random_stream_resumes_where_it_was() {
        let mut rng = ChaCha8Rng::seed_from_u64(42);
        for _ in 0..1001 {
            rng.random::<u32>();
        }
        let state = RngState::capture(&rng);
        let mut copy = state.restore().unwrap();
        for _ in 0..100 {
            assert_eq!(rng.random::<u64>(), copy.random::<u64>());
        }
        let mut bad = state.clone();
        bad.seed.truncate(10);
        assert!(bad.restore().is_none());
        bad = state;
        bad.word_pos = "x".into();
        assert!(bad.restore().is_none());
    }
}
