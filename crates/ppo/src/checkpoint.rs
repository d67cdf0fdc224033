//! Checkpoints: one file holding the configuration, counters, RNG state, normaliser statistics, the
//! network weights and Adam's moments, written atomically (temporary file, then rename).
//!
//! Layout: the magic line `SPARKRL-PPO-CHECKPOINT 1\n`, an 8-byte little-endian length, that many bytes of
//! TOML (everything but the large vectors), then three little-endian f32 vectors of the lengths the TOML
//! states: parameters, Adam first moments, Adam second moments. A *weights-only* checkpoint
//! ([`save_weights_only`], header `weights_only = true`) stores the parameters alone, a third of the size, for a
//! trained policy that is shipped to be run or evaluated; loaded, its Adam moments are zero, so training on from
//! it restarts the optimiser's averages.

use crate::config::PpoConfig;
use crate::learner::{Counters, LearnerState, RngState};
use crate::normalize::{ObsNormalizer, RewardScaler};
use crate::optim::Adam;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

const MAGIC: &[u8] = b"SPARKRL-PPO-CHECKPOINT 1\n";

/// Why a checkpoint could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// File-system failure.
    #[error("checkpoint I/O error on {path}: {source}")]
    Io {
        /// The file involved.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The file is not a checkpoint of this format or is truncated or inconsistent.
    #[error("{path} is not a valid PPO checkpoint: {reason}")]
    Format {
        /// The file involved.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}

#[derive(Serialize, Deserialize)]
struct Header {
    counters: Counters,
    rng: RngState,
    adam_step: u64,
    adam_beta1: f64,
    adam_beta2: f64,
    adam_eps: f64,
    param_count: u64,
    recent_returns: Vec<f64>,
    recent_lengths: Vec<f64>,
    obs_norm: Option<ObsNormalizer>,
    reward_scaler: Option<RewardScaler>,
    config: PpoConfig,
    /// An ask/tell learner's rollout in progress (absent in older files and for learners over
    /// environments).
    #[serde(default)]
    pending: Option<crate::learner::PendingRollout>,
    /// Only the parameters follow the header (no Adam moments).
    #[serde(default)]
    weights_only: bool,
}

/// Writes `state` to `path` atomically: readers see either the old file or the complete new one.
pub fn save(state: &LearnerState, path: &Path) -> Result<(), CheckpointError> {
    write(state, path, false)
}

/// Writes `state` without Adam's moments (see the module documentation), atomically.
pub fn save_weights_only(state: &LearnerState, path: &Path) -> Result<(), CheckpointError> {
    write(state, path, true)
}

fn write(state: &LearnerState, path: &Path, weights_only: bool) -> Result<(), CheckpointError> {
    let format_err = |reason: String| CheckpointError::Format {
        path: path.to_path_buf(),
        reason,
    };
    let header = Header {
        counters: state.counters,
        rng: state.rng.clone(),
        adam_step: state.adam.step,
        adam_beta1: state.adam.beta1,
        adam_beta2: state.adam.beta2,
        adam_eps: state.adam.eps,
        param_count: state.params.len() as u64,
        recent_returns: state.recent_returns.clone(),
        recent_lengths: state.recent_lengths.clone(),
        obs_norm: state.obs_norm.clone(),
        reward_scaler: state.reward_scaler.clone(),
        config: state.config.clone(),
        pending: state.pending.clone(),
        weights_only,
    };
    let text =
        toml::to_string(&header).map_err(|e| format_err(format!("cannot encode header: {e}")))?;
    let mut bytes = Vec::with_capacity(MAGIC.len() + 8 + text.len() + 12 * state.params.len());
    bytes.extend_from_slice(MAGIC);
    bytes.extend_from_slice(&(text.len() as u64).to_le_bytes());
    bytes.extend_from_slice(text.as_bytes());
    let vectors: &[&Vec<f32>] = if weights_only {
        &[&state.params]
    } else {
        &[&state.params, &state.adam.m, &state.adam.v]
    };
    for vector in vectors {
        for x in vector.iter() {
            bytes.extend_from_slice(&x.to_le_bytes());
        }
    }
    let io_err = |source| CheckpointError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut tmp_name = path.as_os_str().to_owned();
    tmp_name.push(".tmp");
    let tmp = PathBuf::from(tmp_name);
    {
        let mut file = std::fs::File::create(&tmp).map_err(io_err)?;
        file.write_all(&bytes).map_err(io_err)?;
        file.sync_all().map_err(io_err)?;
    }
    std::fs::rename(&tmp, path).map_err(io_err)
}

/// Reads a checkpoint written by [`save`].
pub fn load(path: &Path) -> Result<LearnerState, CheckpointError> {
    let bytes = std::fs::read(path).map_err(|source| CheckpointError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    decode(&bytes).map_err(|reason| CheckpointError::Format {
        path: path.to_path_buf(),
        reason,
    })
}

fn decode(bytes: &[u8]) -> Result<LearnerState, String> {
    let rest = bytes.strip_prefix(MAGIC).ok_or("missing magic line")?;
    let (len_bytes, rest) = rest.split_at_checked(8).ok_or("truncated header length")?;
    let header_len = u64::from_le_bytes(len_bytes.try_into().map_err(|_| "bad header length")?);
    let header_len = usize::try_from(header_len).map_err(|_| "header length too large")?;
    let (text, rest) = rest
        .split_at_checked(header_len)
        .ok_or("truncated header")?;
    let text = std::str::from_utf8(text).map_err(|_| "header is not UTF-8")?;
    let header: Header = toml::from_str(text).map_err(|e| format!("bad header: {e}"))?;
    let n = usize::try_from(header.param_count).map_err(|_| "parameter count too large")?;
    let per_param = if header.weights_only { 4 } else { 12 };
    let expected = n
        .checked_mul(per_param)
        .ok_or("parameter count too large")?;
    if rest.len() != expected {
        return Err(format!(
            "expected {expected} bytes of parameters and moments, found {}",
            rest.len()
        ));
    }
    let floats: Vec<f32> = rest
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    let params = floats[..n].to_vec();
    let (m, v) = if header.weights_only {
        (vec![0.0; n], vec![0.0; n])
    } else {
        (floats[n..2 * n].to_vec(), floats[2 * n..].to_vec())
    };
    if header.recent_returns.len() != header.recent_lengths.len() {
        return Err("recent returns and lengths differ in length".into());
    }
    header.rng.restore().ok_or("malformed RNG state")?;
    Ok(LearnerState {
        config: header.config,
        counters: header.counters,
        rng: header.rng,
        obs_norm: header.obs_norm,
        reward_scaler: header.reward_scaler,
        recent_returns: header.recent_returns,
        recent_lengths: header.recent_lengths,
        params,
        adam: Adam {
            m,
            v,
            step: header.adam_step,
            beta1: header.adam_beta1,
            beta2: header.adam_beta2,
            eps: header.adam_eps,
        },
        pending: header.pending,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn garbage_and_truncated_files_are_errors() {
        assert!(decode(b"hello").is_err());
        let mut b = MAGIC.to_vec();
        b.extend_from_slice(&u64::MAX.to_le_bytes());
        assert!(decode(&b).is_err());
        let mut b = MAGIC.to_vec();
        b.extend_from_slice(&3u64.to_le_bytes());
        b.extend_from_slice(b"x=1");
        assert!(decode(&b).is_err());
    }
}
