//! What every browser tab is sent: the viewer's status and the latest scene, as one JSON text,
//! kept in a [`Latest`] slot so that a slow tab never holds up the monitor connection.

use std::sync::Arc;

use serde::Serialize;
use tungstenite::Utf8Bytes;

use crate::latest::Latest;
use crate::scene::Scene;
use crate::snapshot::Snapshot;

/// Playback state of a recorded log.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LogStatus {
    /// Playback position in seconds from the start of the log.
    pub position: f64,
    /// The log's length in seconds.
    pub duration: f64,
    /// Playing (or paused).
    pub playing: bool,
    /// Playback speed (1 = real time).
    pub speed: f64,
}

/// What the viewer says about its source.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Status {
    /// `live` or `log`.
    pub mode: &'static str,
    /// The server address or the log file.
    pub source: String,
    /// Live: connected to the server. Log: the log was read.
    pub connected: bool,
    /// A message for the page (why it is not connected, a problem with the stream), or empty.
    pub message: String,
    /// Monitor messages applied so far.
    pub messages: u64,
    /// Monitor messages that could not be applied.
    pub rejected: u64,
    /// Log playback, in log mode.
    pub log: Option<LogStatus>,
}

impl Status {
    /// A status for `mode` and `source`, not yet connected.
    pub fn new(mode: &'static str, source: String) -> Status {
        Status {
            mode,
            source,
            connected: false,
            message: String::new(),
            messages: 0,
            rejected: 0,
            log: None,
        }
    }
}

#[derive(Serialize)]
struct Frame<'a> {
    status: &'a Status,
    scene: Option<Snapshot>,
}

/// The latest frame as JSON text, for the WebSocket writers.
pub type FrameSlot = Arc<Latest<Utf8Bytes>>;

/// A new, empty frame slot.
pub fn frame_slot() -> FrameSlot {
    Arc::new(Latest::new(Utf8Bytes::from_static("{}")))
}

/// The frame for `status` and `scene` (no scene before the first full state) as JSON.
pub fn frame_json(status: &Status, scene: &Scene) -> String {
    let frame = Frame {
        status,
        scene: scene.has_tree().then(|| Snapshot::of(scene)),
    };
    // Serialising plain numbers and strings cannot fail; non-finite numbers become null.
    serde_json::to_string(&frame).unwrap_or_else(|_| "{}".to_string())
}

/// Publishes the frame for `status` and `scene`.
pub fn publish(slot: &FrameSlot, status: &Status, scene: &Scene) {
    slot.publish(Utf8Bytes::from(frame_json(status, scene)));
}
