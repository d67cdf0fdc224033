//! The live source: one monitor connection to a SimSpark-compatible server (spark-server or
//! rcssserver3d), reconnecting whenever the server goes away.
//!
//! One thread reads the frames and keeps the [`Scene`]; another turns it into a frame for the
//! slot at most every [`PUBLISH_EVERY`], so neither the browser tabs nor the JSON slow the
//! reading down. A message that cannot be applied is logged (at most once every few seconds)
//! and answered with `(reqfullstate)`, since the updates after it are diffs the viewer can no
//! longer trust.

use std::net::{TcpStream, ToSocketAddrs};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use sexp::{FrameReader, FrameWriter};
use tungstenite::Utf8Bytes;

use crate::feed::{FrameSlot, Status, frame_json};
use crate::scene::{MessageKind, Scene};

/// How the live source connects.
#[derive(Clone, Debug)]
pub struct LiveOptions {
    /// The monitor port's address, `host:port`.
    pub server: String,
    /// Largest accepted monitor message in bytes.
    pub max_frame: usize,
    /// Pause between connection attempts.
    pub retry: Duration,
}

/// A log line at most every few seconds, with the count of those left out.
pub struct RateLimited {
    every: Duration,
    last: Option<Instant>,
    suppressed: u64,
}

impl RateLimited {
    /// At most one line every `every`.
    pub fn new(every: Duration) -> RateLimited {
        RateLimited {
            every,
            last: None,
            suppressed: 0,
        }
    }

    /// Calls `log` with the number of suppressed lines before this one, if a line is due.
    pub fn log(&mut self, log: impl FnOnce(u64)) {
        let now = Instant::now();
        if self
            .last
            .is_none_or(|t| now.duration_since(t) >= self.every)
        {
            log(self.suppressed);
            self.suppressed = 0;
            self.last = Some(now);
        } else {
            self.suppressed += 1;
        }
    }
}

/// Frames go to the tabs at most this often. A sync-mode server may send hundreds of monitor
/// messages a second, far more than a screen shows; turning each into JSON would cost the
/// viewer a core that the server could use.
pub const PUBLISH_EVERY: Duration = Duration::from_millis(15);

/// What the reading thread keeps and the publishing thread sends.
struct Live {
    status: Status,
    scene: Scene,
    /// Changed since the last frame was published.
    dirty: bool,
}

/// Locks the shared state (a panic elsewhere cannot poison it for good: it is plain data).
fn lock(live: &Mutex<Live>) -> std::sync::MutexGuard<'_, Live> {
    live.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Runs the live source forever: connect, read, publish; on loss, say so and reconnect.
pub fn run(options: &LiveOptions, slot: &FrameSlot) {
    let live = Arc::new(Mutex::new(Live {
        status: Status::new("live", options.server.clone()),
        scene: Scene::new(),
        dirty: true,
    }));
    {
        let live = Arc::clone(&live);
        let slot = Arc::clone(slot);
        let spawned = std::thread::Builder::new()
            .name("publisher".into())
            .spawn(move || publish_loop(&live, &slot));
        if let Err(e) = spawned {
            tracing::error!("cannot start the publishing thread: {e}");
            return;
        }
    }
    let mut connect_log = RateLimited::new(Duration::from_secs(30));
    loop {
        match connect(&options.server) {
            Ok(stream) => {
                tracing::info!(server = %options.server, "connected to the monitor port");
                {
                    let mut l = lock(&live);
                    l.status.connected = true;
                    l.status.message.clear();
                    l.scene = Scene::new();
                    l.dirty = true;
                }
                let reason = read_stream(stream, options, &live);
                tracing::warn!(server = %options.server, "monitor connection lost: {reason}");
                let mut l = lock(&live);
                l.status.connected = false;
                l.status.message = format!(
                    "the server at {} went away ({reason}); reconnecting",
                    options.server
                );
                // The last scene stays on the page, marked as not live.
                l.dirty = true;
            }
            Err(e) => {
                connect_log.log(|_| {
                    tracing::warn!(server = %options.server, "cannot reach the server: {e}; retrying")
                });
                let mut l = lock(&live);
                l.status.connected = false;
                l.status.message = format!(
                    "cannot reach the server at {} ({e}); retrying every {:.1} s",
                    options.server,
                    options.retry.as_secs_f64()
                );
                l.dirty = true;
            }
        }
        std::thread::sleep(options.retry);
    }
}

/// Publishes the state whenever it changed, at most every [`PUBLISH_EVERY`].
fn publish_loop(live: &Mutex<Live>, slot: &FrameSlot) {
    loop {
        std::thread::sleep(PUBLISH_EVERY);
        let frame = {
            let mut l = lock(live);
            if !l.dirty {
                continue;
            }
            l.dirty = false;
            frame_json(&l.status, &l.scene)
        };
        slot.publish(Utf8Bytes::from(frame));
    }
}

fn connect(server: &str) -> std::io::Result<TcpStream> {
    let mut last = std::io::Error::new(std::io::ErrorKind::NotFound, "no address");
    for addr in server.to_socket_addrs()? {
        match TcpStream::connect_timeout(&addr, Duration::from_secs(2)) {
            Ok(stream) => {
                stream.set_nodelay(true).ok();
                return Ok(stream);
            }
            Err(e) => last = e,
        }
    }
    Err(last)
}

/// Reads monitor messages until the connection ends; returns why it ended.
fn read_stream(stream: TcpStream, options: &LiveOptions, live: &Mutex<Live>) -> String {
    let mut requests = match stream.try_clone() {
        Ok(s) => Some(FrameWriter::new(s)),
        Err(e) => {
            tracing::warn!("cannot write to the monitor port ({e}): no full state requests");
            None
        }
    };
    let mut reader = FrameReader::with_max_frame(stream, options.max_frame);
    let mut bad_message_log = RateLimited::new(Duration::from_secs(5));
    loop {
        let frame = match reader.read_frame() {
            Ok(Some(frame)) => frame,
            Ok(None) => return "the server closed the connection".to_string(),
            Err(e) => return e.to_string(),
        };
        let mut l = lock(live);
        let l = &mut *l;
        l.dirty = true;
        match l.scene.apply(frame) {
            Ok(kind) => {
                l.status.messages += 1;
                // A full state after a rejected message puts the scene right again.
                if kind == MessageKind::FullState {
                    l.status.message.clear();
                }
            }
            Err(e) => {
                l.status.rejected += 1;
                l.status.message = format!("a monitor message was rejected: {e}");
                bad_message_log.log(|suppressed| {
                    tracing::warn!(
                        suppressed,
                        "monitor message rejected: {e}; asking for a full state"
                    )
                });
                if let Some(writer) = requests.as_mut()
                    && writer.write_frame(b"(reqfullstate)").is_err()
                {
                    requests = None;
                }
            }
        }
    }
}
