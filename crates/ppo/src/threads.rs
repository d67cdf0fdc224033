//! Choosing candle's CPU thread count from a binary.
//!
//! candle decides how many threads a matrix product may use from the `RAYON_NUM_THREADS` environment
//! variable (default: every core), read at each product; the figures in docs/benchmarks.md compare the
//! settings. Changing the environment of a running process is not thread-safe, so a binary that wants a
//! specific count re-runs itself with the variable set, before it starts any thread.

use std::process::Command;

/// The environment variable candle (and rayon) read.
pub const THREADS_VAR: &str = "RAYON_NUM_THREADS";

/// Ensures this process runs with `RAYON_NUM_THREADS=threads`. If it already does (or the variable is set
/// to anything, which is taken as the user's explicit choice), returns `Ok(None)` and the caller goes on.
/// Otherwise runs the current executable again with the same arguments and the variable set, waits for it,
/// and returns `Ok(Some(exit_code))` for the caller to exit with. Call it first thing in `main`.
pub fn rerun_with_compute_threads(threads: usize) -> std::io::Result<Option<i32>> {
    if std::env::var_os(THREADS_VAR).is_some() {
        return Ok(None);
    }
    let exe = std::env::current_exe()?;
    let status = Command::new(exe)
        .args(std::env::args_os().skip(1))
        .env(THREADS_VAR, threads.max(1).to_string())
        .status()?;
    Ok(Some(status.code().unwrap_or(1)))
}
