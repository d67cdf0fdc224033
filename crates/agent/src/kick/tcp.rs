//! The TCP door: one robot on a running server (spark-server or rcssserver3d) through the agent
//! port, and the monitor port's trainer commands for what the trainer does in-process with typed
//! calls (play mode, ball placement, standing a fallen robot up).
//!
//! The robot stays standing between episodes; only after a fall (or a tilt) is it driven back to
//! its standing posture, put upright at its spot by the trainer's `move`, and left to settle. The
//! ball's rest position comes from the monitor stream: the ball's last two positions give its
//! velocity, and the server's own ball model ([`super::ball_model`]) rolls it out, as in-process.
//!
//! Run the server in sync mode (`spark-server --sync`, rcssserver3d with `Spark.SyncMode`): every
//! message the robot sends ends with `(syn)`. One robot per server: a sync-mode server waits for
//! every robot, and an episode's stand phase runs cycles the other robots would not send.

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use physics::Vec3;

use super::ball_model::{BallPredictor, BallState};
use super::monitor_ball::ball_position;
use super::observation::stand_velocities;
use super::percept::{KickPercept, LEG_JOINTS};
use super::settings::KickSettings;
use super::transport::{KickTransport, TransportError};
use crate::commands::Commands;
use crate::connection::Connection;
use crate::percept::Percept;
use crate::trainer::{Team, Trainer};
use crate::vocab::{PlayMode, RobotType, Side};

/// Where a type-4 robot's torso is when it stands (m above the ground): where the trainer's
/// `move` puts it upright; it settles from there.
pub const STAND_TORSO_Z: f64 = 0.36;

/// Monitor messages are sent every second cycle (0.04 s), in both servers.
const MONITOR_DT: f64 = 0.04;

/// The ball as the monitor stream has shown it.
#[derive(Debug, Default, Clone, Copy)]
struct BallTrack {
    last: Option<[f64; 3]>,
    previous: Option<[f64; 3]>,
    messages: u64,
}

impl BallTrack {
    fn take(&mut self, message: &[u8]) {
        // An update leaves the ball out when it moved less than 5 mm: it is where it was.
        let now = ball_position(message).or(self.last);
        self.previous = self.last;
        self.last = now;
        self.messages += 1;
    }
}

/// Where the robot plays and who it is.
#[derive(Clone, Debug)]
pub struct TcpOptions {
    /// Server host.
    pub host: String,
    /// Agent port.
    pub agent_port: u16,
    /// Monitor port.
    pub monitor_port: u16,
    /// Team name.
    pub team: String,
}

/// The TCP transport.
pub struct TcpTransport {
    conn: Connection,
    trainer: Trainer,
    track: Arc<Mutex<BallTrack>>,
    commands: Commands,
    effectors: Vec<&'static str>,
    settings: KickSettings,
    team: Team,
    unum: u8,
    /// The robot's spot (field frame) and forward direction.
    origin: [f64; 2],
    forward: [f64; 2],
    yaw_deg: f64,
    stand: Option<[f32; LEG_JOINTS]>,
    message: Vec<u8>,
    percept: KickPercept,
    needs_setup: bool,
    ball_start: [f64; 3],
    /// The ball track when the game left PlayOn during the episode (the ball went out).
    frozen: Option<BallTrack>,
    sent_at: u64,
    predictor: BallPredictor,
}

impl std::fmt::Debug for TcpTransport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TcpTransport")
            .field("unum", &self.unum)
            .field("team", &self.team)
            .finish_non_exhaustive()
    }
}

fn setup(message: impl Into<String>) -> TransportError {
    TransportError::Setup(message.into())
}

impl TcpTransport {
    /// Connects a type-4 robot and a trainer, and stands the robot at its spot.
    pub fn connect(
        options: &TcpOptions,
        settings: &KickSettings,
    ) -> Result<TcpTransport, TransportError> {
        let robot =
            RobotType::new(settings.robot_type).ok_or_else(|| setup("no such robot type"))?;
        let mut conn = Connection::connect(&options.host, options.agent_port)?;
        conn.set_read_timeout(Some(Duration::from_secs(10)))?;
        let track = Arc::new(Mutex::new(BallTrack::default()));
        let sink = track.clone();
        let trainer = Trainer::connect_observing(&options.host, options.monitor_port, move |m| {
            if let Ok(mut t) = sink.lock() {
                t.take(m);
            }
        })?;
        let mut commands = Commands::new();
        commands.nao_scene(robot.number()).syn();
        conn.send_commands(&commands)?;
        conn.receive()?;
        commands.clear().init(0, &options.team).syn();
        conn.send_commands(&commands)?;
        // Wait for the server to say who we are.
        let mut who = None;
        for _ in 0..100 {
            let p = Percept::from_bytes(conn.receive()?);
            if let Some(game) = p.game
                && let (Some(unum), Some(side)) = (game.unum, game.team.as_deref())
            {
                who = Some((unum, Side::from_percept_name(side)));
                break;
            }
            conn.send_commands(commands.clear().syn())?;
        }
        let Some((unum, Some(side))) = who else {
            return Err(setup(
                "the server never told the robot its uniform number and side",
            ));
        };
        let unum = u8::try_from(unum).map_err(|_| setup("uniform number out of range"))?;
        // The spot is given in own-half coordinates; the right team's field frame is turned.
        let [bx, by, rot] = settings.beam;
        let (origin, yaw_deg) = match side {
            Side::Left => ([bx, by], rot),
            Side::Right => ([-bx, -by], rot + 180.0),
        };
        let (s, c) = yaw_deg.to_radians().sin_cos();
        let mut t = TcpTransport {
            conn,
            trainer,
            track,
            commands,
            effectors: robot.leg_joints().iter().map(|j| j.effector).collect(),
            settings: settings.clone(),
            team: match side {
                Side::Left => Team::Left,
                Side::Right => Team::Right,
            },
            unum,
            origin,
            forward: [c, s],
            yaw_deg,
            stand: None,
            message: Vec::new(),
            percept: KickPercept::default(),
            needs_setup: true,
            ball_start: [0.0; 3],
            frozen: None,
            sent_at: 0,
            predictor: BallPredictor::new(),
        };
        t.trainer.play_mode(PlayMode::PlayOn.name())?;
        t.stand_up()?;
        Ok(t)
    }

    /// The robot's uniform number.
    pub fn unum(&self) -> u8 {
        self.unum
    }

    /// The standing posture the robot holds between episodes (rad), once known.
    pub fn stand_pose(&self) -> Option<&[f32; LEG_JOINTS]> {
        self.stand.as_ref()
    }

    fn to_world(&self, p: [f64; 2]) -> [f64; 2] {
        let [fx, fy] = self.forward;
        [
            self.origin[0] + p[0] * fx - p[1] * fy,
            self.origin[1] + p[0] * fy + p[1] * fx,
        ]
    }

    fn field_to_robot(&self, d: [f64; 2]) -> [f64; 2] {
        let [fx, fy] = self.forward;
        [d[0] * fx + d[1] * fy, -d[0] * fy + d[1] * fx]
    }

    fn send_legs(&mut self, legs: &[f32; LEG_JOINTS]) -> Result<(), TransportError> {
        self.commands.clear();
        for (name, v) in self.effectors.iter().zip(legs) {
            self.commands.joint(name, *v);
        }
        self.commands.syn();
        self.sent_at = self.track.lock().map(|t| t.messages).unwrap_or(0);
        self.conn.send_commands(&self.commands)?;
        let message = self.conn.receive()?;
        self.message.clear();
        self.message.extend_from_slice(message);
        self.percept.parse(&self.message);
        Ok(())
    }

    /// Leg speeds that hold the standing posture (zero before it is known).
    fn hold(&self) -> [f32; LEG_JOINTS] {
        match &self.stand {
            Some(stand) => {
                let angles = self.percept.legs.map(f32::to_radians);
                stand_velocities(&angles, stand, self.settings.stand_gain, 6.1395)
            }
            None => [0.0; LEG_JOINTS],
        }
    }

    /// Drives the legs to the standing posture, puts the robot upright at its spot, parks the
    /// ball behind it, and lets it settle.
    fn stand_up(&mut self) -> Result<(), TransportError> {
        if self.stand.is_some() {
            for _ in 0..25 {
                let v = self.hold();
                self.send_legs(&v)?;
            }
        }
        let [x, y] = self.origin;
        self.trainer.move_agent(
            self.team,
            self.unum,
            [x as f32, y as f32, STAND_TORSO_Z as f32],
            // `move`'s yaw is the torso's: yaw 0 faces field +y, a beam's rotation 0 faces +x.
            (self.yaw_deg - 90.0) as f32,
        )?;
        let park = self.to_world([-1.5, 0.0]);
        self.trainer
            .ball([park[0] as f32, park[1] as f32, 0.042], Some([0.0; 3]))?;
        for _ in 0..self.settings.settle_cycles.max(1) {
            let v = self.hold();
            self.send_legs(&v)?;
        }
        if self.stand.is_none() {
            self.stand = Some(self.percept.legs.map(f32::to_radians));
        }
        self.needs_setup = false;
        Ok(())
    }

    /// Whether the robot, at rest, stands upright (its accelerometer points up).
    fn upright(&self) -> bool {
        let a = self.percept.acc.map(f64::from);
        let norm = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        norm > 1.0 && a[2] / norm > 0.95
    }

    /// The ball track, after waiting a little for the monitor message of the last step. A sync
    /// server sends it with the percept, but only every second step: when none comes within
    /// `patience` the previous one serves (the ball one cycle earlier rolls to the same rest).
    fn monitor_caught_up(&self, patience: Duration) -> BallTrack {
        let deadline = Instant::now() + patience;
        loop {
            let t = self.track.lock().map(|t| *t).unwrap_or_default();
            if t.messages > self.sent_at || Instant::now() > deadline {
                return t;
            }
            std::thread::sleep(Duration::from_micros(100));
        }
    }
}

impl KickTransport for TcpTransport {
    fn begin(
        &mut self,
        ball: [f64; 2],
        _seed: u64,
        percept: &mut KickPercept,
    ) -> Result<(), TransportError> {
        if self.percept.play_mode != Some(PlayMode::PlayOn) && !self.message.is_empty() {
            self.trainer.play_mode(PlayMode::PlayOn.name())?;
        }
        if self.needs_setup || !self.upright() {
            self.stand_up()?;
        }
        let [x, y] = self.to_world(ball);
        self.ball_start = [x, y, 0.042];
        self.trainer
            .ball([x as f32, y as f32, 0.042], Some([0.0; 3]))?;
        // Hold still until the monitor shows the ball at its place (the trainer's command and
        // the robot's messages travel on different connections).
        for _ in 0..25 {
            let v = self.hold();
            self.send_legs(&v)?;
            let t = self.monitor_caught_up(Duration::from_millis(2));
            if t.last.is_some_and(|p| (p[0] - x).hypot(p[1] - y) < 0.01) {
                break;
            }
        }
        self.frozen = None;
        percept.clone_from(&self.percept);
        Ok(())
    }

    fn cycle(
        &mut self,
        legs: &[f32; LEG_JOINTS],
        percept: &mut KickPercept,
    ) -> Result<(), TransportError> {
        self.send_legs(legs)?;
        if self.frozen.is_none()
            && self
                .percept
                .play_mode
                .is_some_and(|m| m != PlayMode::PlayOn)
        {
            self.frozen = Some(self.track.lock().map(|t| *t).unwrap_or_default());
        }
        percept.clone_from(&self.percept);
        Ok(())
    }

    fn ball_rest(&mut self) -> Result<[f64; 2], TransportError> {
        let t = match self.frozen {
            Some(t) => t,
            None => self.monitor_caught_up(Duration::from_millis(5)),
        };
        let last = t
            .last
            .ok_or_else(|| setup("the monitor never showed the ball"))?;
        let previous = t.previous.unwrap_or(last);
        let v = Vec3::new(
            (last[0] - previous[0]) / MONITOR_DT,
            (last[1] - previous[1]) / MONITOR_DT,
            0.0,
        );
        let r = soccer::ball::DEFAULT_BALL_RADIUS;
        // A ball this late after a kick rolls: its spin matches its speed.
        let state = BallState {
            position: Vec3::new(last[0], last[1], last[2].max(r)),
            velocity: v,
            spin: Vec3::new(-v.y / r, v.x / r, 0.0),
        };
        let rest = self.predictor.rest(&state);
        if !self.upright() {
            self.needs_setup = true;
        }
        Ok(self.field_to_robot([rest.x - self.ball_start[0], rest.y - self.ball_start[1]]))
    }
}
