//! Trainer commands on the monitor port (rcssserver3d: 3200): set the play mode, place the ball
//! and the robots, quit the simulator. Command names are case-sensitive, as the server reads them.

use std::fmt::Write as _;
use std::net::TcpStream;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use sexp::{FrameReader, FrameWriter};

use crate::error::ClientError;

/// A team as trainer commands name it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Team {
    /// The left team.
    Left,
    /// The right team.
    Right,
    /// No team (`kickOff None`: coin toss).
    None,
}

impl Team {
    fn as_str(self) -> &'static str {
        match self {
            Team::Left => "Left",
            Team::Right => "Right",
            Team::None => "None",
        }
    }
}

/// What the monitor stream has delivered so far.
#[derive(Debug, Default)]
struct MonitorInbox {
    latest: Mutex<Vec<u8>>,
    count: AtomicU64,
}

/// A connection on the monitor port that sends trainer commands.
///
/// A background thread reads (and keeps the latest of) the monitor messages the server sends, so
/// the server never sees a client that stops reading.
#[derive(Debug)]
pub struct Trainer {
    writer: FrameWriter<TcpStream>,
    inbox: Arc<MonitorInbox>,
    text: String,
}

impl Trainer {
    /// Connects to the monitor port at `host:port`.
    pub fn connect(host: &str, port: u16) -> Result<Trainer, ClientError> {
        Trainer::connect_observing(host, port, |_| {})
    }

    /// Connects like [`Trainer::connect`], and hands every monitor message to `observe` (on the
    /// reader thread) before keeping it as the latest.
    pub fn connect_observing(
        host: &str,
        port: u16,
        mut observe: impl FnMut(&[u8]) + Send + 'static,
    ) -> Result<Trainer, ClientError> {
        let addr = format!("{host}:{port}");
        let stream = TcpStream::connect(&addr).map_err(|source| ClientError::Connect {
            addr: addr.clone(),
            source,
        })?;
        stream.set_nodelay(true)?;
        let inbox = Arc::new(MonitorInbox::default());
        let mut reader = FrameReader::new(stream.try_clone()?);
        let sink = inbox.clone();
        std::thread::Builder::new()
            .name("monitor-reader".into())
            .spawn(move || {
                while let Ok(Some(message)) = reader.read_frame() {
                    observe(message);
                    if let Ok(mut latest) = sink.latest.lock() {
                        latest.clear();
                        latest.extend_from_slice(message);
                    }
                    sink.count.fetch_add(1, Ordering::Relaxed);
                }
            })?;
        Ok(Trainer {
            writer: FrameWriter::new(stream),
            inbox,
            text: String::new(),
        })
    }

    /// Monitor messages received so far.
    pub fn monitor_messages(&self) -> u64 {
        self.inbox.count.load(Ordering::Relaxed)
    }

    /// The latest monitor message (empty before the first).
    pub fn latest_monitor_message(&self) -> Vec<u8> {
        self.inbox
            .latest
            .lock()
            .map(|m| m.clone())
            .unwrap_or_default()
    }

    /// Sends a command as text, e.g. `(playMode PlayOn)`.
    pub fn send_raw(&mut self, command: &str) -> Result<(), ClientError> {
        Ok(self.writer.write_frame(command.as_bytes())?)
    }

    fn send_text(&mut self) -> Result<(), ClientError> {
        let text = std::mem::take(&mut self.text);
        let result = self.send_raw(&text);
        self.text = text;
        result
    }

    /// `(playMode MODE)`, e.g. `PlayOn`, `BeforeKickOff`, `KickOff_Left`.
    pub fn play_mode(&mut self, mode: &str) -> Result<(), ClientError> {
        self.text.clear();
        let _ = write!(self.text, "(playMode {mode})");
        self.send_text()
    }

    /// `(ball (pos X Y Z) [(vel VX VY VZ)])`: place the ball (and set its velocity).
    pub fn ball(&mut self, pos: [f32; 3], vel: Option<[f32; 3]>) -> Result<(), ClientError> {
        self.text.clear();
        let _ = write!(self.text, "(ball (pos {} {} {})", pos[0], pos[1], pos[2]);
        if let Some(v) = vel {
            let _ = write!(self.text, " (vel {} {} {})", v[0], v[1], v[2]);
        }
        self.text.push(')');
        self.send_text()
    }

    /// `(agent (unum N) (team T) (move X Y Z YAW))`: put a robot upright at a place, facing `yaw`
    /// degrees in field coordinates, at rest.
    pub fn move_agent(
        &mut self,
        team: Team,
        unum: u8,
        pos: [f32; 3],
        yaw_deg: f32,
    ) -> Result<(), ClientError> {
        self.text.clear();
        let _ = write!(
            self.text,
            "(agent (unum {unum}) (team {}) (move {} {} {} {yaw_deg}))",
            team.as_str(),
            pos[0],
            pos[1],
            pos[2]
        );
        self.send_text()
    }

    /// `(agent (unum N) (team T) (pos X Y Z))`: shift a robot, keeping its orientation.
    pub fn shift_agent(&mut self, team: Team, unum: u8, pos: [f32; 3]) -> Result<(), ClientError> {
        self.text.clear();
        let _ = write!(
            self.text,
            "(agent (unum {unum}) (team {}) (pos {} {} {}))",
            team.as_str(),
            pos[0],
            pos[1],
            pos[2]
        );
        self.send_text()
    }

    /// `(kickOff T)`.
    pub fn kick_off(&mut self, team: Team) -> Result<(), ClientError> {
        self.text.clear();
        let _ = write!(self.text, "(kickOff {})", team.as_str());
        self.send_text()
    }

    /// `(dropBall)`.
    pub fn drop_ball(&mut self) -> Result<(), ClientError> {
        self.send_raw("(dropBall)")
    }

    /// `(time T)`: set the game time.
    pub fn set_time(&mut self, seconds: f32) -> Result<(), ClientError> {
        self.text.clear();
        let _ = write!(self.text, "(time {seconds})");
        self.send_text()
    }

    /// `(score (left L) (right R))`.
    pub fn set_score(&mut self, left: u32, right: u32) -> Result<(), ClientError> {
        self.text.clear();
        let _ = write!(self.text, "(score (left {left}) (right {right}))");
        self.send_text()
    }

    /// `(reqfullstate)`: the next monitor message is a full state.
    pub fn request_full_state(&mut self) -> Result<(), ClientError> {
        self.send_raw("(reqfullstate)")
    }

    /// `(killsim)`: quit the simulator.
    pub fn kill_sim(&mut self) -> Result<(), ClientError> {
        self.send_raw("(killsim)")
    }
}
