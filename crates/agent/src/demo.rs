//! The demo agent: joins a game, stands, and (as the kicker) plays the scripted kick of the
//! conformance scenario `A4_kick3_seed42`, steering the game with trainer commands; as a watcher it
//! only stands and watches the ball. Either way it reports what it perceived.

use crate::commands::Commands;
use crate::connection::Connection;
use crate::error::ClientError;
use crate::localise::CameraPose;
use crate::percept::{Percept, Polar};
use crate::trainer::Trainer;
use crate::world::WorldModel;

/// What the demo agent does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// Sets PlayOn, places the ball in front of itself and kicks it.
    Kicker,
    /// Stands and watches.
    Watcher,
}

/// How to run the demo.
#[derive(Clone, Debug)]
pub struct DemoOptions {
    /// Server host.
    pub host: String,
    /// Agent port.
    pub port: u16,
    /// Monitor port (trainer commands; the kicker only).
    pub monitor_port: u16,
    /// Team name.
    pub team: String,
    /// Uniform number (0: the lowest free one).
    pub unum: u8,
    /// NAO robot type 0..4.
    pub robot_type: u8,
    /// Kicker or watcher.
    pub role: Role,
    /// Beam position and rotation (degrees) on the own half.
    pub beam: [f32; 3],
    /// How many server messages to run for (the watcher: counted from PlayOn).
    pub messages: u64,
}

/// The kick scenario's ball placement (before reply 52 in `A4_kick3_seed42`), for a robot of the
/// left team; a right-team kicker gets the mirror image (its right foot is on the other side).
pub const BALL_START: [f32; 3] = [0.0, -0.05, 0.042];

/// Where the scenario's ball lies relative to the beam spot, in the robot's frame (metres ahead,
/// to the left): `BALL_START` seen from `KICKER_BEAM`, just ahead of the right foot.
pub const BALL_FROM_ROBOT: [f32; 2] = [0.2, -0.05];

/// The ball placement for a kicker whose camera is at `camera` (from its own vision): the
/// scenario's offset from the robot turned with the robot's actual heading. Beam noise (up to
/// 5 cm and 10 degrees, `BeamNoiseXY` and `BeamNoiseAngle`) would otherwise move the robot
/// enough against a ball placed at a fixed spot to make the same kick miss or graze it.
pub fn ball_in_front(camera: &CameraPose) -> [f32; 3] {
    let flat = |column: usize| {
        let axis = camera.rotation.column(column);
        let norm = axis.x.hypot(axis.y).max(1e-6);
        [axis.x / norm, axis.y / norm]
    };
    let (ahead, left) = (flat(0), flat(1));
    let [forward, lateral] = BALL_FROM_ROBOT;
    [
        camera.position.x + forward * ahead[0] + lateral * left[0],
        camera.position.y + forward * ahead[1] + lateral * left[1],
        BALL_START[2],
    ]
}

/// Where the kicker has the trainer put the ball: ahead of its right foot where it really stands,
/// when it can see enough landmarks to tell; else the scenario's spot (mirrored in y on the right).
fn ball_placement(world: &WorldModel) -> [f32; 3] {
    match &world.camera {
        Some((_, camera)) => ball_in_front(camera),
        None => {
            let mirror = if world.side.as_deref() == Some("right") {
                -1.0
            } else {
                1.0
            };
            [BALL_START[0], mirror * BALL_START[1], BALL_START[2]]
        }
    }
}

/// A watcher gives up after this many messages if nobody starts the game.
const WATCHER_PATIENCE: u64 = 200_000;
/// The kick scenario's beam (type 4 robot at (-0.2, 0) facing the opponent goal).
pub const KICKER_BEAM: [f32; 3] = [-0.2, 0.0, 0.0];

/// The kick scenario's joint commands in the reply to server message `k` (1-based).
pub fn kick_commands(k: u64, c: &mut Commands) {
    let hips_and_ankles = |c: &mut Commands, v: f32| {
        // `0.0 - v` rather than `-v`: the stop command reads `0`, not `-0`.
        c.joint("lle2", 0.0 - v)
            .joint("rle2", 0.0 - v)
            .joint("lle6", v)
            .joint("rle6", v);
    };
    let kicking_leg = |c: &mut Commands, hip: f32, knee: f32, ankle: f32| {
        c.joint("rle3", hip)
            .joint("rle4", knee)
            .joint("rle5", ankle);
    };
    match k {
        // The recording's 0.5236, not pi/6: the wire text must be the same.
        #[allow(clippy::approx_constant)]
        60..=79 => hips_and_ankles(c, 0.5236),
        80 => hips_and_ankles(c, 0.0),
        81..=89 => kicking_leg(c, -2.0, -6.0, 2.0),
        90..=95 => kicking_leg(c, 6.0, 6.0, 0.0),
        96 => kicking_leg(c, 0.0, 0.0, 0.0),
        _ => {}
    }
}

/// What the demo agent perceived.
#[derive(Clone, Debug, Default)]
pub struct DemoReport {
    /// Server messages received.
    pub messages: u64,
    /// Side and number the server gave.
    pub side: Option<String>,
    /// Uniform number the server gave.
    pub unum: Option<i32>,
    /// Simulation time at the end.
    pub time: f32,
    /// Play mode at the end.
    pub play_mode: String,
    /// The ball's field position before the kick (from vision and self-localisation).
    pub ball_before: Option<[f32; 3]>,
    /// The ball's last known field position.
    pub ball_after: Option<[f32; 3]>,
    /// The ball as last seen, camera-relative (when localisation failed).
    pub ball_last_seen: Option<Polar>,
    /// The robot lies on the ground at the end.
    pub fell: bool,
    /// Trainer commands sent.
    pub trainer_commands: u32,
    /// The kicker: where it had the trainer put the ball, and whether that followed its own
    /// localisation (else the scenario's fixed spot).
    pub ball_placed: Option<([f32; 3], bool)>,
}

impl DemoReport {
    /// How far the ball moved on the field, if both ends are known.
    pub fn ball_displacement(&self) -> Option<f32> {
        let (a, b) = (self.ball_before?, self.ball_after?);
        Some(((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt())
    }
}

/// Runs the demo to the end and reports.
pub fn run(options: &DemoOptions) -> Result<DemoReport, ClientError> {
    let mut connection = Connection::connect(&options.host, options.port)?;
    let mut trainer = match options.role {
        Role::Kicker => Some(Trainer::connect(&options.host, options.monitor_port)?),
        Role::Watcher => None,
    };
    let mut report = DemoReport::default();
    let mut commands = Commands::new();
    let mut percept = Percept::default();
    let mut world = WorldModel::new();
    commands.nao_scene(options.robot_type);
    connection.send_commands(&commands)?;
    let mut since_play_on: Option<u64> = None;
    for k in 1.. {
        percept.parse(connection.receive()?);
        world.update(&percept);
        if world.play_mode == "PlayOn" {
            since_play_on = Some(since_play_on.map_or(0, |n| n + 1));
        }
        if let Some(trainer) = trainer.as_mut() {
            // Sent before the agent's reply, as in the recording.
            let sent = match k {
                49 => trainer.play_mode("PlayOn").map(|()| true)?,
                51 => {
                    let ball = ball_placement(&world);
                    report.ball_placed = Some((ball, world.camera.is_some()));
                    trainer.ball(ball, Some([0.0; 3])).map(|()| true)?
                }
                _ => false,
            };
            report.trainer_commands += u32::from(sent);
        }
        // The ball as it lies before anything touches it: after the trainer placed it, until
        // the kick begins (the kicker's messages 53..59; the watcher's 4..29 after PlayOn).
        let before_kick = match options.role {
            Role::Kicker => (53..60).contains(&k),
            Role::Watcher => since_play_on.is_some_and(|n| (4..30).contains(&n)),
        };
        if let (true, Some((_, ball))) = (before_kick, world.ball_field) {
            report.ball_before = Some(ball);
        }
        commands.clear();
        match k {
            1 => {
                commands.init(options.unum, &options.team);
            }
            2 => {
                commands.beam(options.beam[0], options.beam[1], options.beam[2]);
            }
            _ if options.role == Role::Kicker => kick_commands(k, &mut commands),
            _ => {}
        }
        commands.syn();
        connection.send_commands(&commands)?;
        let done = match options.role {
            Role::Kicker => k >= options.messages,
            Role::Watcher => {
                since_play_on.is_some_and(|n| n >= options.messages) || k >= WATCHER_PATIENCE
            }
        };
        if done {
            break;
        }
    }
    report.messages = world.percepts;
    report.side = world.side.clone();
    report.unum = world.unum;
    report.time = world.time;
    report.play_mode = world.play_mode.clone();
    report.ball_after = world.ball_field.map(|(_, b)| b);
    report.ball_last_seen = world.ball_seen.map(|(_, b)| b);
    report.fell = world.has_fallen();
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ball_goes_ahead_of_the_right_foot_whichever_way_the_robot_faces() {
        use nalgebra::{Matrix3, Vector3};
        let pose = |yaw_deg: f32, x: f32, y: f32| {
            let (s, c) = yaw_deg.to_radians().sin_cos();
            CameraPose {
                rotation: Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
                position: Vector3::new(x, y, 0.5),
                residual: 0.0,
            }
        };
        // Facing +x from the beam spot: the scenario's own placement.
        let ball = ball_in_front(&pose(0.0, KICKER_BEAM[0], KICKER_BEAM[1]));
        for (got, want) in ball.iter().zip(BALL_START) {
            assert!((got - want).abs() < 1e-6, "{ball:?}");
        }
        // A right-team kicker faces -x: ahead is -x, its right foot is on the +y side.
        let ball = ball_in_front(&pose(180.0, 0.2, 0.0));
        assert!(
            (ball[0] - 0.0).abs() < 1e-6 && (ball[1] - 0.05).abs() < 1e-6,
            "{ball:?}"
        );
        // Turned 10 degrees by beam noise: the ball turns with the robot.
        let ball = ball_in_front(&pose(10.0, -0.2, 0.0));
        let (s, c) = 10f32.to_radians().sin_cos();
        let want = [-0.2 + 0.2 * c + 0.05 * s, 0.2 * s - 0.05 * c];
        assert!((ball[0] - want[0]).abs() < 1e-6 && (ball[1] - want[1]).abs() < 1e-6);
    }

    #[test]
    fn the_kick_schedule_of_a4() {
        let mut c = Commands::new();
        let text = |k: u64, c: &mut Commands| {
            c.clear();
            kick_commands(k, c);
            String::from_utf8(c.as_bytes().to_vec()).unwrap()
        };
        assert_eq!(text(59, &mut c), "");
        assert_eq!(
            text(60, &mut c),
            "(lle2 -0.5236)(rle2 -0.5236)(lle6 0.5236)(rle6 0.5236)"
        );
        assert_eq!(text(79, &mut c), text(60, &mut c));
        assert_eq!(text(80, &mut c), "(lle2 0)(rle2 0)(lle6 0)(rle6 0)");
        assert_eq!(text(81, &mut c), "(rle3 -2)(rle4 -6)(rle5 2)");
        assert_eq!(text(95, &mut c), "(rle3 6)(rle4 6)(rle5 0)");
        assert_eq!(text(96, &mut c), "(rle3 0)(rle4 0)(rle5 0)");
        assert_eq!(text(97, &mut c), "");
    }
}
