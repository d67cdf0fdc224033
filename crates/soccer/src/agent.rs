//! One connected agent: its robot (once the scene is imported), team, uniform number, the actions
//! waiting for the next step, and its outgoing messages.

use nao::Robot;
use physics::Vec3;

use crate::effectors::DeferredActions;
use crate::ids::AgentId;
use crate::log_limit::LogLimiter;
use crate::perceptors::TypedPercept;
use protocol::Side;

/// How an agent takes its messages.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PerceptForm {
    /// As text, the bytes a socket carries (every network client).
    #[default]
    Text,
    /// As a [`TypedPercept`] equal to what the text would say (an in-process client); no text is
    /// written.
    Typed,
}

/// Perceptor cycles after the TCP connect during which an agent counts as synced without `(syn)`.
pub const FREE_SYNC_CYCLES: u64 = 5;

/// A message the agent said, waiting for the hearing phase.
#[derive(Clone, Debug, PartialEq)]
pub struct Utterance {
    /// The message text (printable ASCII, no spaces or parentheses, at most 20 characters).
    pub text: String,
}

/// Joints frozen by a self-collision penalty.
#[derive(Clone, Debug, PartialEq)]
pub struct JointFreeze {
    /// The joints, as indices into the robot model's joints.
    pub joints: Vec<usize>,
    /// Cycles since the freeze began.
    pub elapsed: u64,
    /// Cycles fully frozen.
    pub frozen_cycles: u64,
    /// Cycles of thawing afterwards.
    pub thaw_cycles: u64,
}

impl JointFreeze {
    /// How much of the commanded velocity the joints get now: 0 while frozen, rising linearly
    /// to 1 while thawing; `None` once the freeze is over.
    pub fn factor(&self) -> Option<f64> {
        if self.elapsed < self.frozen_cycles {
            Some(0.0)
        } else if self.elapsed < self.frozen_cycles + self.thaw_cycles {
            Some((self.elapsed - self.frozen_cycles) as f64 / self.thaw_cycles as f64)
        } else {
            None
        }
    }
}

/// The robot of an agent, with what its perceptors remember.
#[derive(Clone, Debug)]
pub struct Body {
    /// The robot in the physics world.
    pub robot: Robot,
    /// The fixed calibration error of this agent's camera (head frame, m).
    pub calibration: Vec3,
    /// A self-collision penalty being served.
    pub freeze: Option<JointFreeze>,
}

/// An agent connection and everything the game knows of it.
#[derive(Clone, Debug)]
pub struct AgentSlot {
    /// Its handle.
    pub id: AgentId,
    /// The robot, once `(scene ...)` was realised.
    pub body: Option<Body>,
    /// The team side, once `init` succeeded.
    pub side: Option<Side>,
    /// The uniform number, once `init` succeeded (1..=11).
    pub unum: u32,
    /// `GS` announces unum and team in the next message.
    pub announce_team: bool,
    /// Steps since the TCP connect.
    pub cycles_since_connect: u64,
    /// Perceptor cycles since the scene was imported (vision is sent when this is a multiple of 3).
    pub perceptor_cycle: u64,
    /// `(syn)` arrived since the last percept.
    pub synced: bool,
    /// Frames received, not yet realised.
    pub inbox: Vec<Vec<u8>>,
    /// Actions for the next pre-physics phase.
    pub deferred: DeferredActions,
    /// What it said this cycle.
    pub said: Option<Utterance>,
    /// Hearing budgets for teammates and opponents (each starts at 2, costs 2, regains 1 a cycle).
    pub hear_capacity: [u32; 2],
    /// The message to send now (built in the previous step, as the original sends it).
    pub outbox: Vec<u8>,
    /// The message built at the end of this step, sent after the next one.
    pub next_outbox: Vec<u8>,
    /// How the agent takes its messages ([`AgentSlot::outbox`] or [`AgentSlot::typed`]).
    pub percept_form: PerceptForm,
    /// With [`PerceptForm::Typed`], the message to hand over now (as `outbox`).
    pub typed: TypedPercept,
    /// With [`PerceptForm::Typed`], the message built at the end of this step (as `next_outbox`).
    pub next_typed: TypedPercept,
    /// The connection closed; the slot goes away in the next step.
    pub disconnected: bool,
    /// Its budget of log lines about bad input.
    pub(crate) log_limit: LogLimiter,
}

impl AgentSlot {
    /// A fresh connection with no robot yet.
    pub fn new(id: AgentId) -> AgentSlot {
        AgentSlot {
            id,
            body: None,
            side: None,
            unum: 0,
            announce_team: false,
            cycles_since_connect: 0,
            perceptor_cycle: 0,
            synced: false,
            inbox: Vec::new(),
            deferred: DeferredActions::default(),
            said: None,
            hear_capacity: [2, 2],
            outbox: Vec::new(),
            next_outbox: Vec::new(),
            percept_form: PerceptForm::Text,
            typed: TypedPercept::default(),
            next_typed: TypedPercept::default(),
            disconnected: false,
            log_limit: LogLimiter::default(),
        }
    }

    /// Whether sync mode may go on without waiting for this agent (as `AgentAspect::IsSynced`).
    pub fn is_synced(&self) -> bool {
        self.synced || self.cycles_since_connect < FREE_SYNC_CYCLES
    }
}
