//! Re-running a transcript's robot in our physics with the original's timing.
//!
//! Timing of rcssserver3d in sync mode, as the transcripts show it: a command sent in reply to server message k
//! is realised before the physics step of cycle k+2, whose state message k+2 reports. `beam` is realised the
//! same way: the robot stands upright at the beam pose (torso centre at z = 0.4, all velocities zero) and falls
//! onto its feet. Within a cycle the accelerometer is updated first, then beam and hinge effectors act (the
//! order of the nodes in `nao_hetero.rsg`), then the world steps; so ACC lags one step.
//!
//! The original also places the robot once before the beam: `init` (the reply before the beam) puts it upright
//! at z = 0.4 at rest one cycle earlier, *before* that cycle's accelerometer update. The transcripts show both
//! placements (ACC 29.42 at the first, and robots with long legs touching the ground a cycle before the beam).
//! The replay starts there, at the beam pose, so that the first accelerometer readings after the beam match.
//!
//! With [`ReplayOptions::original_placement`] the replay instead makes the original's placements themselves:
//! the robot created at its spawn with float positions, three free-fall steps, `init` and `beam` in single
//! precision, each with the torso's drag of its velocity before the move kept for the next step (see
//! [`OriginalPlacement`], `nao::single`, `Robot::keep_torso_drag`); the fast-motion scenarios use it.

use crate::transcript::Transcript;
use nao::{BEAM_HEIGHT, FrpValue, ModelError, Robot, robot_model};
use physics::{CollisionGroup, GeomId, Iso3, PhysicsError, Vec3, World, WorldParams};
use soccer::SimConfig;
use soccer::ball::Ball;
use soccer::field::add_ground;
use std::collections::BTreeMap;

/// Length of one simulation cycle (s).
pub const CYCLE: f64 = 0.02;

/// Cycles between the server message a command replies to and the first message that shows its effect.
pub const COMMAND_LATENCY: u32 = 2;

/// What can stop a replay.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The transcript asks for a robot type we do not have.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The transcript has no beam, so there is no defined start.
    #[error("the transcript has no beam command")]
    NoBeam,
    /// The physics refused to step.
    #[error(transparent)]
    Physics(#[from] PhysicsError),
}

/// Where and how the robot is beamed: torso centre x, y (m) and the world yaw of the robot frame (rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeamPose {
    /// Torso centre x (m).
    pub x: f64,
    /// Torso centre y (m).
    pub y: f64,
    /// World yaw of the robot frame (rad); 0 faces world +y.
    pub yaw: f64,
}

impl BeamPose {
    /// The pose a left-team `(beam X Y ANGLE)` asks for without beam noise: the original adds -90 degrees to
    /// the angle (which counts from the attack direction +x) to get the robot frame's yaw.
    pub fn from_left_team_beam(x: f64, y: f64, angle_deg: f64) -> BeamPose {
        Self::from_beam(x, y, angle_deg, false)
    }

    /// The pose `(beam X Y ANGLE)` asks for without beam noise, for either team: x is clamped to the own half
    /// (-15..0) and y to the field (-10..10); a right-team robot's position is mirrored through the centre
    /// and its angle gets +90 degrees instead of -90.
    pub fn from_beam(x: f64, y: f64, angle_deg: f64, right_team: bool) -> BeamPose {
        // The recordings ran on the default field (30 m x 20 m).
        let field = SimConfig::default();
        let (half_length, half_width) = (field.field_length / 2.0, field.field_width / 2.0);
        let (x, y) = (x.clamp(-half_length, 0.0), y.clamp(-half_width, half_width));
        if right_team {
            BeamPose {
                x: -x,
                y: -y,
                yaw: (angle_deg + 90.0).to_radians(),
            }
        } else {
            BeamPose {
                x,
                y,
                yaw: (angle_deg - 90.0).to_radians(),
            }
        }
    }
}

/// A trainer `ball` command: put the ball at `position` with `velocity` before the step of cycle `message`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BallPlacement {
    /// The message whose step first runs with the ball placed.
    pub message: u32,
    /// Ball centre (m).
    pub position: Vec3,
    /// Linear velocity (m/s).
    pub velocity: Vec3,
}

/// Choices that the transcript alone does not fix.
#[derive(Debug, Clone, Default)]
pub struct ReplayOptions {
    /// The actual beam pose (the original adds beam noise); `None` uses the transcript's beam without noise.
    pub beam_pose: Option<BeamPose>,
    /// Add a ball, placed as given (it rests far away until then).
    pub ball: Option<BallPlacement>,
    /// World parameters; `None` uses the rcssserver3d defaults.
    pub world: Option<WorldParams>,
    /// Place the robot as the original does, in single precision, from its spawn; `None` places it
    /// upright at the beam pose in double precision.
    pub original_placement: Option<OriginalPlacement>,
}

/// The original's placements of a robot before the recorded motion, all done by
/// `SoccerBase::MoveAndRotateAgent` in `float` (see `nao::single`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OriginalPlacement {
    /// Where the scene creates the torso (`nao_hetero.rsg`'s `TorsoInit`), facing world +y.
    pub spawn: Vec3,
    /// World steps between the creation and `init` (the robot falls freely meanwhile).
    pub spawn_steps: u32,
    /// `init`'s torso position and world yaw (degrees), realised before the accelerometer update of the
    /// cycle of message (beam message - 1).
    pub init: ([f32; 3], f32),
    /// `beam`'s torso position and world yaw (degrees), with the original's beam noise.
    pub beam: ([f32; 3], f32),
}

impl OriginalPlacement {
    /// The placements of the fast-motion recordings P1-P5: one left-team agent on a fresh server with
    /// seed 42, beamed to (-3, 0, 0). The spawn is `nao_hetero.rsg`'s `TorsoInit` (0, -1, 1.5), three world
    /// steps before `init`; `init` puts the first left agent at `GameStateAspect::RequestInitPosition`'s
    /// (-FieldLength/2 + 2 AgentRadius, FieldWidth/2 - 2 AgentRadius, AgentRadius) = (-14.2, 9.2, 0.4), turned
    /// by `RequestInitOrientation`'s -90 degrees; the beam adds the server's beam noise (0.05 m, 10 degrees:
    /// the first draws of its seeded generator), which moved the torso to (-3.0206511, -0.04944779, 0.4) and
    /// turned it to -99.71841 degrees (each the `float` nearest these decimals). Those numbers were read from the original with an `LD_PRELOAD` logger of
    /// `dBodySetPosition` / `dBodySetRotation` (docs/fidelity-hiprec.md, "Second pass").
    pub fn seed42_first_left_agent() -> OriginalPlacement {
        let (length, width, radius) = (30.0f32, 20.0f32, 0.4f32);
        OriginalPlacement {
            spawn: Vec3::new(0.0, -1.0, 1.5),
            spawn_steps: 3,
            init: (
                [
                    (-f64::from(length) / 2.0 + f64::from(radius * 2.0)) as f32,
                    width / 2.0 - radius * 2.0,
                    radius,
                ],
                -90.0,
            ),
            beam: ([-3.020_651, -0.049_447_79, radius], -99.718_41),
        }
    }
}

/// Our values for one server message.
#[derive(Debug, Clone, PartialEq)]
pub struct SimPercept {
    /// Message number k.
    pub index: u32,
    /// Joint angles in degrees, in model (perceptor) order.
    pub joints: Vec<f64>,
    /// `GYR`, deg/s, torso frame.
    pub gyr: Vec3,
    /// `ACC`, m/s², torso frame.
    pub acc: Vec3,
    /// FRPs in model order; `None` where the foot had no contact.
    pub frps: Vec<Option<FrpValue>>,
    /// Torso pose after the step.
    pub torso: Iso3,
    /// Ball centre after the step, if there is a ball.
    pub ball: Option<Vec3>,
}

/// A running replay: the world, the robot and the schedule of commands still to come.
#[derive(Debug, Clone)]
pub struct Replay {
    /// The physics world (ground, robot, optional ball).
    pub world: World,
    /// The replayed robot.
    pub robot: Robot,
    /// The ball, if the options asked for one.
    pub ball: Option<Ball>,
    ball_placement: Option<BallPlacement>,
    gravity: Vec3,
    /// Hinge commands keyed by the message whose step first uses them.
    schedule: BTreeMap<u32, Vec<(String, f64)>>,
    /// The message whose cycle realises the beam, and the pose.
    beam: (u32, BeamPose),
    next_message: u32,
    original_placement: Option<OriginalPlacement>,
}

impl Replay {
    /// Sets up the world at the placement before the beam of `transcript` (see the module notes): the next
    /// [`Replay::step`] produces the message before the first one that shows the beam.
    pub fn new(transcript: &Transcript, options: &ReplayOptions) -> Result<Replay, ReplayError> {
        let model = robot_model(transcript.robot_type())?;
        let (beam_reply, [bx, by, angle]) = transcript.beam().ok_or(ReplayError::NoBeam)?;
        let pose = options.beam_pose.unwrap_or_else(|| {
            BeamPose::from_beam(bx, by, angle, transcript.team() == Some("right"))
        });
        let params = options.world.clone().unwrap_or_default();
        let gravity = params.gravity;
        let mut world = World::new(params);
        add_ground(&mut world);
        let torso = Iso3::from_parts(
            Vec3::new(pose.x, pose.y, BEAM_HEIGHT).into(),
            nao::upright(pose.yaw),
        );
        let robot = match options.original_placement {
            None => Robot::build(&mut world, model, torso, CollisionGroup(1)),
            Some(place) => {
                let spawn = Iso3::from_parts(place.spawn.into(), nao::upright(0.0));
                let mut robot = Robot::build_single(&mut world, model, spawn, CollisionGroup(1));
                for _ in 0..place.spawn_steps {
                    robot.update_accelerometer(&world, CYCLE, gravity);
                    world.step(CYCLE)?;
                }
                robot
            }
        };
        // Until its placement the ball (the default ball of the recordings) waits at rest far
        // from the robot.
        let config = SimConfig::default();
        let ball = options.ball.map(|_| {
            Ball::add(
                &mut world,
                &config,
                Vec3::new(20.0, 20.0, config.ball_radius),
            )
        });
        let mut schedule: BTreeMap<u32, Vec<(String, f64)>> = BTreeMap::new();
        for command in &transcript.commands {
            if !command.joint_velocities.is_empty() {
                schedule
                    .entry(command.reply_to.saturating_add(COMMAND_LATENCY))
                    .or_default()
                    .extend(command.joint_velocities.iter().cloned());
            }
        }
        Ok(Replay {
            world,
            robot,
            ball,
            ball_placement: options.ball,
            gravity,
            schedule,
            beam: (beam_reply.saturating_add(COMMAND_LATENCY), pose),
            next_message: beam_reply.saturating_add(COMMAND_LATENCY - 1),
            original_placement: options.original_placement,
        })
    }

    /// The number of the message the next [`Replay::step`] produces.
    pub fn next_message(&self) -> u32 {
        self.next_message
    }

    /// Runs one cycle: accelerometer update, due commands, ball placement, physics step; returns our values
    /// for that message.
    pub fn step(&mut self) -> Result<SimPercept, ReplayError> {
        let index = self.next_message;
        let (beam_message, pose) = self.beam;
        if let Some(place) = self.original_placement
            && index.saturating_add(1) == beam_message
        {
            self.robot.keep_torso_drag(&mut self.world);
            self.robot
                .move_and_rotate_single(&mut self.world, place.init.0, place.init.1);
        }
        self.robot
            .update_accelerometer(&self.world, CYCLE, self.gravity);
        if index == beam_message {
            match self.original_placement {
                Some(place) => {
                    self.robot.keep_torso_drag(&mut self.world);
                    self.robot
                        .move_and_rotate_single(&mut self.world, place.beam.0, place.beam.1)
                }
                None => self.robot.move_upright(
                    &mut self.world,
                    Vec3::new(pose.x, pose.y, BEAM_HEIGHT),
                    pose.yaw,
                ),
            }
        }
        if let Some(commands) = self.schedule.get(&index) {
            for (effector, velocity) in commands {
                self.robot
                    .command_effector(&mut self.world, effector, *velocity);
            }
        }
        if let (Some(ball), Some(placement)) = (self.ball, self.ball_placement)
            && placement.message == index
        {
            ball.place(&mut self.world, placement.position, placement.velocity);
        }
        self.world.step(CYCLE)?;
        let ball: &[GeomId] = match &self.ball {
            Some(ball) => std::slice::from_ref(&ball.geom),
            None => &[],
        };
        self.robot.update_force_sensors(&self.world, ball);
        self.next_message = self.next_message.saturating_add(1);
        Ok(self.percept(index))
    }

    /// Runs until message `last` (inclusive) and returns our values for every message produced.
    pub fn run_until(&mut self, last: u32) -> Result<Vec<SimPercept>, ReplayError> {
        let mut out = Vec::new();
        while self.next_message <= last && self.next_message < u32::MAX {
            out.push(self.step()?);
        }
        Ok(out)
    }

    fn percept(&self, index: u32) -> SimPercept {
        let world = &self.world;
        SimPercept {
            index,
            joints: self.robot.joint_angles_deg(world),
            gyr: self.robot.gyro_deg(world),
            acc: self.robot.accelerometer(),
            frps: (0..self.robot.model().frps().len())
                .map(|i| self.robot.frp(i))
                .collect(),
            torso: self.robot.torso_pose(world),
            ball: self.ball.map(|b| b.position(world)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn beam_poses_follow_the_team_rules() {
        let left = BeamPose::from_beam(-3.0, 1.0, 0.0, false);
        assert_eq!((left.x, left.y), (-3.0, 1.0));
        assert!((left.yaw + std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        let right = BeamPose::from_beam(-2.0, 1.0, 90.0, true);
        assert_eq!((right.x, right.y), (2.0, -1.0));
        assert!((right.yaw - std::f64::consts::PI).abs() < 1e-12);
        let clamped = BeamPose::from_beam(5.0, -30.0, 0.0, false);
        assert_eq!((clamped.x, clamped.y), (0.0, -10.0));
    }

    #[test]
    fn the_recordings_placements_are_the_floats_the_original_set() {
        // The values the original passed to dBodySetPosition for the torso (docs/fidelity-hiprec.md).
        let p = OriginalPlacement::seed42_first_left_agent();
        let wide = |v: [f32; 3]| v.map(f64::from);
        assert_eq!(
            wide(p.init.0),
            [
                -14.199_999_809_265_137,
                9.199_999_809_265_137,
                0.400_000_005_960_464_5
            ]
        );
        assert_eq!(
            wide(p.beam.0),
            [
                -3.020_651_102_066_04,
                -0.049_447_789_788_246_155,
                0.400_000_005_960_464_5
            ]
        );
        assert_eq!(f64::from(p.beam.1), -99.718_406_677_246_1);
    }
}
