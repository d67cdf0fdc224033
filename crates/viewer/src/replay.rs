//! The recorded source: a monitor log, as rcssserver3d's monitor logger writes it (and
//! `spark-server --monitor-log`): one monitor message per line, a full state (`RSG`) first and
//! again from time to time, updates (`RDS`) between.
//!
//! The log is read once into memory and indexed by line. Playback runs on a clock of its own:
//! each message lasts the log's step (the usual gap between the `(time T)` of consecutive
//! messages, 0.04 s for a monitor stream), since game time stands still before kick-off and a
//! log may hold a restart. Seeking goes back to the last full state before the target and applies
//! the updates from there.

use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

use thiserror::Error;

use crate::feed::{FrameSlot, LogStatus, Status, publish};
use crate::scene::Scene;

/// Why a log cannot be played.
#[derive(Debug, Error)]
pub enum LogError {
    /// The file could not be read.
    #[error("cannot read the log {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// No line of the file is a full state, so there is no scene to start from.
    #[error(
        "{path} holds no full state (RSG) line: not a monitor log (one monitor message per line)"
    )]
    NoFullState {
        /// The file.
        path: PathBuf,
    },
}

/// One message of the log.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Entry {
    /// Byte range of the line, without its newline.
    pub start: usize,
    /// End of the line.
    pub end: usize,
    /// Its `(time T)`, if it has one.
    pub time: Option<f64>,
    /// A full state.
    pub full: bool,
}

/// A monitor log read into memory.
pub struct MonitorLog {
    data: Vec<u8>,
    entries: Vec<Entry>,
    /// Seconds of playback per message.
    pub step: f64,
    /// What was wrong with the file (lines left out), for the page and the log.
    pub problems: Vec<String>,
}

/// The default step of a monitor stream (one message every two 0.02 s cycles).
pub const DEFAULT_STEP: f64 = 0.04;

impl MonitorLog {
    /// Reads and indexes the log at `path`.
    pub fn open(path: &Path) -> Result<MonitorLog, LogError> {
        let data = std::fs::read(path).map_err(|source| LogError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let log = MonitorLog::from_bytes(data);
        if !log.entries.iter().any(|e| e.full) {
            return Err(LogError::NoFullState {
                path: path.to_path_buf(),
            });
        }
        Ok(log)
    }

    /// Indexes the lines of `data`.
    pub fn from_bytes(data: Vec<u8>) -> MonitorLog {
        let mut entries = Vec::new();
        let mut problems = Vec::new();
        let mut start = 0;
        let mut number = 0;
        while start < data.len() {
            number += 1;
            let end = data[start..]
                .iter()
                .position(|&b| b == b'\n')
                .map_or(data.len(), |p| start + p);
            let line = &data[start..end];
            let cut_off = end == data.len();
            let next = end + 1;
            if line.iter().all(u8::is_ascii_whitespace) {
                start = next;
                continue;
            }
            let full = find(line, b"(RSG ").is_some();
            if !full && find(line, b"(RDS ").is_none() {
                problems.push(format!(
                    "line {number}: not a monitor message (no RSG or RDS header); left out"
                ));
            } else if cut_off && sexp::parse(line).error.is_some() {
                problems.push(format!(
                    "line {number}: the log ends inside this message (the file is cut off); left out"
                ));
            } else {
                entries.push(Entry {
                    start,
                    end,
                    time: time_of(line),
                    full,
                });
            }
            start = next;
        }
        let step = usual_step(&entries);
        MonitorLog {
            data,
            entries,
            step,
            problems,
        }
    }

    /// The messages in order.
    pub fn entries(&self) -> &[Entry] {
        &self.entries
    }

    /// The bytes of message `i`.
    pub fn message(&self, i: usize) -> &[u8] {
        let e = &self.entries[i];
        &self.data[e.start..e.end]
    }

    /// The playback length in seconds.
    pub fn duration(&self) -> f64 {
        self.entries.len().saturating_sub(1) as f64 * self.step
    }
}

fn find(haystack: &[u8], needle: &[u8]) -> Option<usize> {
    haystack.windows(needle.len()).position(|w| w == needle)
}

/// The number after the first `(time ` of a line.
fn time_of(line: &[u8]) -> Option<f64> {
    let at = find(line, b"(time ")? + 6;
    let rest = &line[at..];
    let len = rest.iter().position(|&b| b == b')')?;
    std::str::from_utf8(&rest[..len]).ok()?.trim().parse().ok()
}

/// The most common positive gap between consecutive messages' times (rounded to milliseconds).
fn usual_step(entries: &[Entry]) -> f64 {
    let mut counts: Vec<(i64, usize)> = Vec::new();
    for pair in entries.windows(2) {
        if let (Some(a), Some(b)) = (pair[0].time, pair[1].time) {
            let gap = ((b - a) * 1000.0).round() as i64;
            if gap > 0 && gap <= 1000 {
                match counts.iter_mut().find(|(g, _)| *g == gap) {
                    Some((_, n)) => *n += 1,
                    None => counts.push((gap, 1)),
                }
            }
        }
    }
    counts
        .iter()
        .max_by_key(|(gap, n)| (*n, -gap))
        .map_or(DEFAULT_STEP, |(gap, _)| *gap as f64 / 1000.0)
}

/// A command from the page's controls.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Control {
    /// Start or resume playback.
    Play,
    /// Pause.
    Pause,
    /// Set the speed (0.05 to 20 times real time).
    Speed(f64),
    /// Jump to this many seconds from the start.
    Seek(f64),
}

impl Control {
    /// Reads a command as the page sends it: `play`, `pause`, `speed 2`, `seek 12.5`.
    pub fn parse(text: &str) -> Option<Control> {
        let words: Vec<&str> = text.split_whitespace().collect();
        let number = |word: &str| word.parse::<f64>().ok().filter(|v| v.is_finite());
        match words.as_slice() {
            ["play"] => Some(Control::Play),
            ["pause"] => Some(Control::Pause),
            ["speed", n] => number(n).map(|s| Control::Speed(s.clamp(0.05, 20.0))),
            ["seek", t] => number(t).map(|t| Control::Seek(t.max(0.0))),
            _ => None,
        }
    }
}

/// Plays a [`MonitorLog`] into a [`Scene`].
pub struct Player {
    log: MonitorLog,
    scene: Scene,
    /// The next message to apply.
    next: usize,
    /// Playback position in seconds.
    position: f64,
    playing: bool,
    speed: f64,
    /// Messages that could not be applied.
    rejected: u64,
    last_problem: String,
}

impl Player {
    /// A player at the start of `log`, paused.
    pub fn new(log: MonitorLog) -> Player {
        let last_problem = log.problems.last().cloned().unwrap_or_default();
        let mut player = Player {
            log,
            scene: Scene::new(),
            next: 0,
            position: 0.0,
            playing: false,
            speed: 1.0,
            rejected: 0,
            last_problem,
        };
        player.seek(0.0);
        player
    }

    /// The scene at the current position.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The playback state.
    pub fn status(&self) -> LogStatus {
        LogStatus {
            position: self.position,
            duration: self.log.duration(),
            playing: self.playing,
            speed: self.speed,
        }
    }

    /// Messages that could not be applied, and the last problem (of the file or a message).
    pub fn problems(&self) -> (u64, &str) {
        (self.rejected, &self.last_problem)
    }

    /// Carries out one control command.
    pub fn control(&mut self, control: Control) {
        match control {
            Control::Play => {
                if self.next >= self.log.entries().len() {
                    self.seek(0.0);
                }
                self.playing = true;
            }
            Control::Pause => self.playing = false,
            Control::Speed(s) => self.speed = s,
            Control::Seek(t) => self.seek(t),
        }
    }

    /// Jumps to `seconds` from the start (clamped to the log): from the last full state at or
    /// before it, unless the target lies ahead of the current position with no full state
    /// between.
    pub fn seek(&mut self, seconds: f64) {
        let entries = self.log.entries();
        if entries.is_empty() {
            return;
        }
        let seconds = seconds.clamp(0.0, self.log.duration());
        let target = ((seconds / self.log.step).round() as usize).min(entries.len() - 1);
        let start = entries[..=target].iter().rposition(|e| e.full).unwrap_or(0);
        if self.next == 0 || start >= self.next || target < self.next - 1 {
            self.scene = Scene::new();
            self.next = start;
        }
        self.apply_through(target);
        self.position = seconds;
    }

    /// Advances playback by `elapsed` real time; returns whether the scene changed.
    pub fn advance(&mut self, elapsed: Duration) -> bool {
        if !self.playing {
            return false;
        }
        let duration = self.log.duration();
        self.position = (self.position + elapsed.as_secs_f64() * self.speed).min(duration);
        let target = ((self.position / self.log.step + 1e-9).floor() as usize)
            .min(self.log.entries().len().saturating_sub(1));
        let before = self.next;
        self.apply_through(target);
        if self.position >= duration {
            self.playing = false;
        }
        self.next != before
    }

    fn apply_through(&mut self, target: usize) {
        while self.next <= target && self.next < self.log.entries().len() {
            if let Err(e) = self.scene.apply(self.log.message(self.next)) {
                self.rejected += 1;
                self.last_problem = format!("message {} of the log: {e}", self.next + 1);
                tracing::warn!("{}", self.last_problem);
            }
            self.next += 1;
        }
    }
}

/// Runs playback forever: controls from `controls`, a frame into `slot` whenever the scene or
/// the playback state changed.
pub fn run(mut player: Player, source: String, controls: Receiver<Control>, slot: &FrameSlot) {
    let mut status = Status::new("log", source);
    status.connected = true;
    let tick = Duration::from_millis(20);
    let mut last = Instant::now();
    let mut changed = true;
    loop {
        if changed {
            status.log = Some(player.status());
            let (rejected, problem) = player.problems();
            status.rejected = rejected;
            status.message = problem.to_string();
            status.messages = player.scene().full_states + player.scene().updates;
            publish(slot, &status, player.scene());
        }
        changed = false;
        match controls.recv_timeout(tick) {
            Ok(control) => {
                player.control(control);
                changed = true;
            }
            Err(RecvTimeoutError::Timeout) => {}
            // The web server is gone: nothing will ever watch again.
            Err(RecvTimeoutError::Disconnected) => return,
        }
        let now = Instant::now();
        // A long stall (a suspended machine) does not jump the playback ahead.
        let elapsed = now.duration_since(last).min(Duration::from_millis(200));
        last = now;
        let was_playing = player.status().playing;
        changed |= player.advance(elapsed) || was_playing;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn full(t: f64, x: f64) -> String {
        format!(
            "((time {t}))(RSG 0 1)((nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 {x} 0 0.04 1)(nd StaticMesh (load models/soccerball.obj) (sSc 1 1 1))))"
        )
    }

    fn update(t: f64, x: f64) -> String {
        format!(
            "((time {t}))(RDS 0 1)((nd (SLT 1 0 0 0 0 1 0 0 0 0 1 0 {x} 0 0.04 1)(nd StaticMesh)))"
        )
    }

    fn ball_x(player: &Player) -> f64 {
        crate::snapshot::Snapshot::of(player.scene())
            .ball
            .expect("ball")
            .pos[0]
    }

    fn sample_log() -> MonitorLog {
        let mut text = String::new();
        for i in 0..10 {
            let t = i as f64 * 0.04;
            let line = if i % 4 == 0 {
                full(t, i as f64)
            } else {
                update(t, i as f64)
            };
            text.push_str(&line);
            text.push('\n');
        }
        MonitorLog::from_bytes(text.into_bytes())
    }

    #[test]
    fn indexes_lines_and_finds_the_step() {
        let log = sample_log();
        assert_eq!(log.entries().len(), 10);
        assert!(log.entries()[4].full && !log.entries()[5].full);
        assert_eq!(log.step, 0.04);
        assert!((log.duration() - 0.36).abs() < 1e-9);
        assert!(log.problems.is_empty());
    }

    #[test]
    fn seeking_backwards_and_forwards_gives_the_state_at_that_message() {
        let mut player = Player::new(sample_log());
        assert_eq!(ball_x(&player), 0.0);
        for (t, x) in [
            (0.2, 5.0),
            (0.08, 2.0),
            (0.36, 9.0),
            (0.0, 0.0),
            (0.28, 7.0),
        ] {
            player.seek(t);
            assert_eq!(ball_x(&player), x, "seek {t}");
        }
    }

    #[test]
    fn playback_advances_with_speed_and_stops_at_the_end() {
        let mut player = Player::new(sample_log());
        assert!(!player.advance(Duration::from_millis(100)), "paused");
        player.control(Control::Speed(2.0));
        player.control(Control::Play);
        player.advance(Duration::from_millis(40));
        assert_eq!(ball_x(&player), 2.0);
        player.advance(Duration::from_secs(5));
        assert_eq!(ball_x(&player), 9.0);
        assert!(!player.status().playing);
    }

    #[test]
    fn a_cut_off_log_and_bad_lines_are_reported_not_fatal() {
        let mut text = String::new();
        text.push_str(&full(0.0, 1.0));
        text.push_str("\nnot a monitor line\n");
        text.push_str(&update(0.04, 2.0));
        text.push('\n');
        // A bad update (one node too many) in the middle, then a line cut off at the end.
        text.push_str("((time 0.08))(RDS 0 1)((nd)(nd))\n");
        let cut = update(0.12, 3.0);
        text.push_str(&cut[..cut.len() - 10]);
        let log = MonitorLog::from_bytes(text.into_bytes());
        assert_eq!(log.entries().len(), 3);
        assert_eq!(log.problems.len(), 2, "{:?}", log.problems);
        assert!(log.problems[1].contains("cut off"));
        let mut player = Player::new(log);
        player.seek(10.0);
        assert_eq!(ball_x(&player), 2.0);
        assert_eq!(player.problems().0, 1);
    }

    #[test]
    fn a_file_without_a_full_state_is_an_error() {
        let dir = std::env::temp_dir().join(format!("viewer-log-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("empty.log");
        std::fs::write(&path, update(0.0, 1.0)).unwrap();
        assert!(matches!(
            MonitorLog::open(&path),
            Err(LogError::NoFullState { .. })
        ));
        assert!(matches!(
            MonitorLog::open(&dir.join("missing.log")),
            Err(LogError::Io { .. })
        ));
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn controls_parse() {
        assert_eq!(Control::parse("play"), Some(Control::Play));
        assert_eq!(Control::parse("speed 100"), Some(Control::Speed(20.0)));
        assert_eq!(Control::parse("seek 1.5"), Some(Control::Seek(1.5)));
        assert_eq!(Control::parse("seek"), None);
        assert_eq!(Control::parse("speed NaN"), None);
        assert_eq!(Control::parse("jump 3"), None);
        assert_eq!(Control::parse("play now"), None);
    }
}
