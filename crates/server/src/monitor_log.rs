//! `--monitor-log FILE`: records the monitor stream as rcssserver3d's monitor logger does, one
//! monitor message per line (a full state first, updates after), for `spark-viewer --log FILE`.
//!
//! The recorder is an ordinary monitor client of this server on a thread of its own, so the
//! simulation loop does not know it exists: it costs what one more monitor costs, and a slow disk
//! only makes the server drop the recorder's messages (and send it a full state again), as for
//! any slow monitor.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::net::{SocketAddr, TcpStream};
use std::path::Path;

use anyhow::Context;
use sexp::FrameReader;

/// Creates `path` and starts recording the monitor stream of the server at `monitor_addr` (an
/// unspecified address means this machine) on a new thread, which ends when the server closes
/// the connection.
pub fn start(
    monitor_addr: SocketAddr,
    path: &Path,
    max_frame: usize,
) -> anyhow::Result<std::thread::JoinHandle<()>> {
    let file = File::create(path)
        .with_context(|| format!("creating the monitor log {}", path.display()))?;
    let mut addr = monitor_addr;
    if addr.ip().is_unspecified() {
        addr.set_ip(std::net::Ipv4Addr::LOCALHOST.into());
    }
    let name = path.display().to_string();
    std::thread::Builder::new()
        .name("monitor-log".into())
        .spawn(move || match record(addr, file, max_frame) {
            Ok(messages) => tracing::info!(messages, log = %name, "monitor log closed"),
            Err(e) => tracing::warn!(log = %name, "monitor log stopped: {e:#}"),
        })
        .context("starting the monitor log thread")
}

/// Copies every monitor message to `file` until the server closes the connection.
fn record(addr: SocketAddr, file: File, max_frame: usize) -> anyhow::Result<u64> {
    let stream = TcpStream::connect(addr).with_context(|| format!("connecting to {addr}"))?;
    let mut reader = FrameReader::with_max_frame(stream, max_frame);
    let mut out = BufWriter::new(file);
    let mut messages = 0;
    while let Some(frame) = reader.read_frame()? {
        // Monitor messages hold no newline; should one ever, it must not split the line.
        for (i, piece) in frame.split(|&b| b == b'\n').enumerate() {
            if i > 0 {
                out.write_all(b" ")?;
            }
            out.write_all(piece)?;
        }
        out.write_all(b"\n")?;
        // Flushed per message, so a log of a server that was killed is whole up to its end.
        out.flush()?;
        messages += 1;
    }
    Ok(messages)
}
