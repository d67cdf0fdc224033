//! The in-process door: one robot in a `soccer::Simulation` owned by the environment.
//!
//! Built once: the robot is imported, placed, and left to settle; the moving state is then kept
//! as a snapshot. Every episode restores the snapshot (no world rebuild, no waiting), reseeds
//! the game's random stream from the environment's, and places the ball with a typed trainer
//! call. The agent's leg commands go in as a typed call (`Simulation::set_joint_velocities`,
//! what the `(lle1 V)...` frame would do, without writing and parsing text: a tenth of a cycle's
//! cost); its percepts come out typed (`soccer::PerceptForm::Typed`: the values the text would
//! carry, rounded as printed, without writing or parsing the text; [`super::typed`]), or, for
//! tests, as the bytes a socket would carry, parsed as over TCP. The student reads the same
//! [`KickPercept`] either way.

use physics::Vec3;
use soccer::{AgentId, PerceptForm, SimState, Simulation};

use super::ball_model::{BallPredictor, BallState};
use super::percept::{KickPercept, LEG_JOINTS};
use super::settings::KickSettings;
use super::transport::{KickTransport, TransportError};
use super::typed::TypedReader;
use crate::commands::Commands;
use crate::vocab::RobotType;

/// The in-process transport.
#[derive(Clone)]
pub struct InProcessTransport {
    sim: Simulation,
    agent: AgentId,
    /// Typed percepts (the fast read) or text.
    form: PerceptForm,
    reader: TypedReader,
    standing: SimState,
    /// The leg joints' indices in the robot model, in [`RobotType::leg_joints`] order.
    joints: Vec<usize>,
    velocities: Vec<(usize, f64)>,
    /// The robot's position on the ground and its forward direction (unit), at the snapshot.
    origin: [f64; 2],
    forward: [f64; 2],
    ball_start: Vec3,
    /// The ball's state at the last cycle in PlayOn (a ball leaving the field is judged where it
    /// was before the referee took it).
    last_in_play: BallState,
    predictor: BallPredictor,
}

impl std::fmt::Debug for InProcessTransport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("InProcessTransport")
            .field("agent", &self.agent)
            .field("origin", &self.origin)
            .finish_non_exhaustive()
    }
}

/// Where the ball waits while the robot settles: behind it, out of the camera's view.
const BALL_PARKING: [f64; 2] = [-1.5, 0.0];

impl InProcessTransport {
    /// A simulation with one standing robot (its snapshot taken), for `settings`, its percepts
    /// read typed.
    pub fn new(settings: &KickSettings, seed: u64) -> Result<InProcessTransport, TransportError> {
        InProcessTransport::with_form(settings, seed, PerceptForm::Typed)
    }

    /// As [`InProcessTransport::new`], with the percepts in `form` (text: written and parsed as
    /// over TCP; the same simulation and the same values, more slowly).
    pub fn with_form(
        settings: &KickSettings,
        seed: u64,
        form: PerceptForm,
    ) -> Result<InProcessTransport, TransportError> {
        let robot = RobotType::new(settings.robot_type)
            .ok_or_else(|| TransportError::Setup("no such robot type".into()))?;
        let mut sim = Simulation::new(settings.game.sim_config(seed));
        let agent = sim.connect_agent();
        sim.set_percept_form(agent, form);
        let mut commands = Commands::new();
        sim.push_agent_message(agent, commands.nao_scene(robot.number()).as_bytes());
        sim.step();
        sim.push_agent_message(agent, commands.clear().init(1, "kicker").as_bytes());
        sim.step();
        let [x, y, rot] = settings.beam;
        sim.push_agent_message(
            agent,
            commands
                .clear()
                .beam(x as f32, y as f32, rot as f32)
                .as_bytes(),
        );
        sim.step();
        sim.set_play_mode(soccer::PlayMode::PlayOn);
        let (origin, forward) = robot_frame(&sim, agent)?;
        let park = to_world(origin, forward, BALL_PARKING);
        sim.place_ball(Vec3::new(park[0], park[1], BALL_RADIUS), Vec3::zeros());
        for _ in 0..settings.settle_cycles {
            sim.step();
        }
        let has_percept = match form {
            PerceptForm::Text => sim.percept(agent).is_some(),
            PerceptForm::Typed => sim.typed_percept(agent).is_some(),
        };
        if !has_percept {
            return Err(TransportError::Setup("the robot gets no percepts".into()));
        }
        let (origin, forward) = robot_frame(&sim, agent)?;
        let model = sim
            .robot(agent)
            .ok_or_else(|| TransportError::Setup("the robot was not built".into()))?
            .model();
        let reader = TypedReader::new(
            model.joints().iter().map(|j| j.perceptor.as_str()),
            model.frps().iter().map(|f| f.name.as_str()),
        );
        let joints = robot
            .leg_joints()
            .iter()
            .map(|j| {
                model.joint_by_effector(j.effector).ok_or_else(|| {
                    TransportError::Setup(format!("the robot has no effector {}", j.effector))
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let standing = sim.snapshot();
        Ok(InProcessTransport {
            sim,
            agent,
            form,
            reader,
            standing,
            velocities: Vec::with_capacity(joints.len()),
            joints,
            origin,
            forward,
            ball_start: Vec3::zeros(),
            last_in_play: BallState {
                position: Vec3::zeros(),
                velocity: Vec3::zeros(),
                spin: Vec3::zeros(),
            },
            predictor: BallPredictor::new(),
        })
    }

    /// The simulation (for tests and tools).
    pub fn simulation(&self) -> &Simulation {
        &self.sim
    }

    /// The robot's agent id.
    pub fn agent(&self) -> AgentId {
        self.agent
    }

    /// Puts what the message to hand over now says into `percept`.
    fn read(&self, percept: &mut KickPercept, missing: &str) -> Result<(), TransportError> {
        let none = || TransportError::Setup(missing.into());
        match self.form {
            PerceptForm::Text => percept.parse(self.sim.percept(self.agent).ok_or_else(none)?),
            PerceptForm::Typed => self.reader.read(
                self.sim.typed_percept(self.agent).ok_or_else(none)?,
                percept,
            ),
        }
        Ok(())
    }

    /// The ball's state now (the trainer's view; the student never sees it).
    pub fn ball_state(&self) -> BallState {
        let (velocity, spin) = self.sim.ball_velocity();
        BallState {
            position: self.sim.ball_position(),
            velocity,
            spin,
        }
    }

    /// A point given in the robot's start frame, on the field.
    pub fn to_field(&self, robot_frame: [f64; 2]) -> [f64; 2] {
        to_world(self.origin, self.forward, robot_frame)
    }

    /// A field displacement in the robot's start frame.
    pub fn field_to_robot(&self, d: [f64; 2]) -> [f64; 2] {
        let [fx, fy] = self.forward;
        [d[0] * fx + d[1] * fy, -d[0] * fy + d[1] * fx]
    }
}

const BALL_RADIUS: f64 = soccer::ball::DEFAULT_BALL_RADIUS;

fn to_world(origin: [f64; 2], forward: [f64; 2], p: [f64; 2]) -> [f64; 2] {
    let [fx, fy] = forward;
    // Left is forward turned by +90 degrees.
    [
        origin[0] + p[0] * fx - p[1] * fy,
        origin[1] + p[0] * fy + p[1] * fx,
    ]
}

/// The torso's ground position and forward direction (the robot frame's y axis).
fn robot_frame(sim: &Simulation, agent: AgentId) -> Result<([f64; 2], [f64; 2]), TransportError> {
    let robot = sim
        .robot(agent)
        .ok_or_else(|| TransportError::Setup("the robot was not built".into()))?;
    let pose = robot.torso_pose(sim.world());
    let ahead = pose.rotation * Vec3::y();
    let norm = ahead.x.hypot(ahead.y);
    if norm < 1e-6 {
        return Err(TransportError::Setup("the robot does not stand".into()));
    }
    let t = pose.translation.vector;
    Ok(([t.x, t.y], [ahead.x / norm, ahead.y / norm]))
}

impl KickTransport for InProcessTransport {
    fn begin(
        &mut self,
        ball: [f64; 2],
        seed: u64,
        percept: &mut KickPercept,
    ) -> Result<(), TransportError> {
        self.sim.restore(&self.standing);
        self.sim.reseed(seed);
        let [x, y] = to_world(self.origin, self.forward, ball);
        self.ball_start = Vec3::new(x, y, BALL_RADIUS);
        self.sim.place_ball(self.ball_start, Vec3::zeros());
        self.last_in_play = self.ball_state();
        self.read(percept, "no percept in the snapshot")
    }

    fn cycle(
        &mut self,
        legs: &[f32; LEG_JOINTS],
        percept: &mut KickPercept,
    ) -> Result<(), TransportError> {
        self.velocities.clear();
        self.velocities.extend(
            self.joints
                .iter()
                .zip(legs)
                .map(|(&j, &v)| (j, f64::from(v))),
        );
        self.sim.set_joint_velocities(self.agent, &self.velocities);
        self.sim.step();
        if self.sim.game().play_mode == soccer::PlayMode::PlayOn {
            self.last_in_play = self.ball_state();
        }
        self.read(percept, "the robot gets no percepts")
    }

    fn ball_rest(&mut self) -> Result<[f64; 2], TransportError> {
        let rest = self.predictor.rest(&self.last_in_play);
        let d = rest - self.ball_start;
        Ok(self.field_to_robot([d.x, d.y]))
    }

    /// A clone: `begin` restores the shared standing snapshot and reseeds, so what ran before on
    /// either does not matter.
    fn spare(&self) -> Option<Box<dyn KickTransport>> {
        Some(Box::new(self.clone()))
    }
}
