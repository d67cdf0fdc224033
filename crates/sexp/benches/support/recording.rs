//! The recorded messages the `parse` benchmark and the `parse_speed` and `cursor_profile`
//! examples run on: the server-to-agent payloads of a transcript in `../shared`.

#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// The transcript used unless another is named: `a_type4_idle` in `../shared`.
pub fn default_transcript() -> PathBuf {
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/conformance/rcssserver3d-0.7.3/a_type4_idle.txt"
    ))
}

/// The server-to-agent payloads of the transcript at `path`, in order.
pub fn server_messages(path: &Path) -> Result<Vec<Vec<u8>>, sparkrl_tests::TranscriptError> {
    Ok(sparkrl_tests::read_transcript(path)?
        .into_iter()
        .filter(|l| l.dir == sparkrl_tests::Direction::ServerToClient)
        .map(|l| l.payload)
        .collect())
}

/// As [`server_messages`], for an example: a message and exit code 2 when it cannot be read.
pub fn server_messages_or_exit(path: &Path) -> Vec<Vec<u8>> {
    server_messages(path).unwrap_or_else(|e| {
        eprintln!("cannot read the transcript: {e}");
        std::process::exit(2);
    })
}

/// The message closest to 1.5 kB (the size the typed-decode figure is quoted for).
pub fn near_1500_bytes(messages: &[Vec<u8>]) -> Option<&Vec<u8>> {
    messages.iter().min_by_key(|m| m.len().abs_diff(1500))
}
