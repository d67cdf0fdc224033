//! [`Simulation`]: the one place where the game happens. The network server, the in-process
//! training door, tests and benchmarks all drive this object.
//!
//! One [`Simulation::step`] is one cycle of the original, in its order:
//! 1. (before the step) agent and trainer frames are realised as they arrive
//!    ([`Simulation::push_agent_message`]): joint motors and `syn` at once, `scene`/`init`/`beam`
//!    deferred;
//! 2. the send phase: the percepts built at the end of the previous step become the messages to
//!    send now (the original sends them in the next cycle's SenseAgent phase, hence a command sent
//!    in reply to message k shows in message k+2). A server may run this phase on its own,
//!    before the step, with [`Simulation::release_percepts`], and send them while the physics runs;
//! 3. pre-physics: accelerometers, then the deferred actions, then the rules that hold the ball;
//! 4. one physics step of 0.02 s, then the force sensors;
//! 5. rules and clocks;
//! 6. every agent's next percept is written.

use nao::Robot;
use physics::{Iso3, Vec3, World, WorldParams};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sexp::Writer;

use crate::agent::{AgentSlot, PerceptForm};
use crate::ball::Ball;
use crate::config::SimConfig;
use crate::effectors::{self, EffectorContext};
use crate::field::{FieldMarks, build_static_world};
use crate::game::GameState;
use crate::ids::{AgentId, MonitorId};
use crate::log_limit::LogLimiter;
use crate::monitor::{self, MonitorStream};
use crate::perceptors::{self, Heard, PlayerView, WorldView};
use crate::referee::{Referee, observe, orders};
use crate::robots::{self, ParkedRobot};
use crate::trainer::{self, Requests, TrainerContext};
use protocol::PlayMode;

/// The length of one cycle (s): one physics step per cycle.
pub const CYCLE: f64 = 0.02;

/// What never changes while the simulation runs (the model, as MuJoCo's mjModel).
#[derive(Clone, Debug)]
pub struct SimModel {
    /// Rules and field.
    pub config: SimConfig,
    /// Landmarks and lines.
    pub marks: FieldMarks,
}

/// A monitor-port connection.
#[derive(Clone, Debug)]
pub struct MonitorSlot {
    /// Its handle.
    pub id: MonitorId,
    /// What it has been sent, and its message after the last step.
    pub stream: MonitorStream,
    /// Its budget of log lines about bad trainer commands.
    pub(crate) log_limit: LogLimiter,
}

/// Everything that moves (as MuJoCo's mjData): cheap to clone for a snapshot.
#[derive(Debug)]
pub struct SimState {
    /// The physics world.
    pub world: World,
    /// The ball.
    pub ball: Ball,
    /// Connected agents in connection order.
    pub agents: Vec<AgentSlot>,
    /// Connected monitors.
    pub monitors: Vec<MonitorSlot>,
    /// The game.
    pub game: GameState,
    /// Cycles stepped so far.
    pub cycle: u64,
    /// The trainer's selected agent.
    pub selected: Option<AgentId>,
    /// A trainer asked for `killsim`.
    pub quit_requested: bool,
    /// A monitor asked for a full state.
    pub full_state_requested: bool,
    /// A trainer sent `getAck`.
    pub ack_requested: bool,
    /// The referee's memory.
    pub referee: Referee,
    /// Agents that asked for a pass mode this cycle.
    pub(crate) pass_requests: Vec<AgentId>,
    /// Which agent (by index) owns each geom, rebuilt every step.
    geom_owner: Vec<Option<u32>>,
    /// Every random draw of the game (beam and vision noise); reseeded by `Simulation::reseed`.
    pub(crate) rng: ChaCha8Rng,
    next_agent: u32,
    next_monitor: u32,
    /// The collision group of the next robot built.
    pub(crate) next_group: u32,
    /// Robots whose agents left, for the next agents of their types.
    pub(crate) parked: Vec<ParkedRobot>,
    writer: Writer,
    /// [`Simulation::release_percepts`] ran since the last step (the step must not swap again).
    percepts_released: bool,
}

/// Field by field, so that `clone_from` (a snapshot restore) copies into the buffers it
/// overwrites (the world's bodies and contacts, the agents' messages) instead of allocating a new
/// state and freeing the old one every episode. The exhaustive patterns make a new field a compile
/// error here until it is copied.
impl Clone for SimState {
    fn clone(&self) -> SimState {
        let SimState {
            world,
            ball,
            agents,
            monitors,
            game,
            cycle,
            selected,
            quit_requested,
            full_state_requested,
            ack_requested,
            referee,
            pass_requests,
            geom_owner,
            rng,
            next_agent,
            next_monitor,
            next_group,
            parked,
            writer,
            percepts_released,
        } = self;
        SimState {
            world: world.clone(),
            ball: *ball,
            agents: agents.clone(),
            monitors: monitors.clone(),
            game: game.clone(),
            cycle: *cycle,
            selected: *selected,
            quit_requested: *quit_requested,
            full_state_requested: *full_state_requested,
            ack_requested: *ack_requested,
            referee: referee.clone(),
            pass_requests: pass_requests.clone(),
            geom_owner: geom_owner.clone(),
            rng: rng.clone(),
            next_agent: *next_agent,
            next_monitor: *next_monitor,
            next_group: *next_group,
            parked: parked.clone(),
            writer: writer.clone(),
            percepts_released: *percepts_released,
        }
    }

    fn clone_from(&mut self, source: &SimState) {
        let SimState {
            world,
            ball,
            agents,
            monitors,
            game,
            cycle,
            selected,
            quit_requested,
            full_state_requested,
            ack_requested,
            referee,
            pass_requests,
            geom_owner,
            rng,
            next_agent,
            next_monitor,
            next_group,
            parked,
            writer,
            percepts_released,
        } = source;
        self.world.clone_from(world);
        self.ball = *ball;
        self.agents.clone_from(agents);
        self.monitors.clone_from(monitors);
        self.game.clone_from(game);
        self.cycle = *cycle;
        self.selected = *selected;
        self.quit_requested = *quit_requested;
        self.full_state_requested = *full_state_requested;
        self.ack_requested = *ack_requested;
        self.referee.clone_from(referee);
        self.pass_requests.clone_from(pass_requests);
        self.geom_owner.clone_from(geom_owner);
        self.rng.clone_from(rng);
        self.next_agent = *next_agent;
        self.next_monitor = *next_monitor;
        self.next_group = *next_group;
        self.parked.clone_from(parked);
        self.writer.clone_from(writer);
        self.percepts_released = *percepts_released;
    }
}

/// The soccer simulation: model plus state.
#[derive(Clone, Debug)]
pub struct Simulation {
    model: SimModel,
    state: SimState,
    /// The players others see, rebuilt by every step's percepts in these buffers (scratch, not
    /// state: never part of a snapshot's meaning).
    players: Vec<PlayerView>,
}

impl Simulation {
    /// A new game: empty field, ball at the centre, BeforeKickOff.
    pub fn new(config: SimConfig) -> Simulation {
        let mut world = World::new(WorldParams::default());
        build_static_world(&mut world, &config);
        let ball = Ball::add(&mut world, &config, Vec3::new(0.0, 0.0, config.ball_radius));
        let marks = FieldMarks::new(&config);
        let rng = ChaCha8Rng::seed_from_u64(config.seed);
        Simulation {
            state: SimState {
                world,
                ball,
                agents: Vec::new(),
                monitors: Vec::new(),
                game: GameState::default(),
                cycle: 0,
                selected: None,
                quit_requested: false,
                full_state_requested: false,
                ack_requested: false,
                referee: Referee::new(&config),
                pass_requests: Vec::new(),
                geom_owner: Vec::new(),
                rng,
                next_agent: 1,
                next_monitor: 1,
                next_group: 1,
                parked: Vec::new(),
                writer: Writer::with_capacity(4096),
                percepts_released: false,
            },
            model: SimModel { config, marks },
            players: Vec::new(),
        }
    }

    /// The immutable model.
    pub fn model(&self) -> &SimModel {
        &self.model
    }

    /// The moving state (read-only; change it through messages).
    pub fn state(&self) -> &SimState {
        &self.state
    }

    /// The moving state, for tests and tools that set up situations by hand.
    pub fn state_mut(&mut self) -> &mut SimState {
        &mut self.state
    }

    /// A TCP connection on the agent port opened. Nothing is sent to it until its scene is imported.
    pub fn connect_agent(&mut self) -> AgentId {
        let id = AgentId(self.state.next_agent);
        self.state.next_agent += 1;
        self.state.agents.push(AgentSlot::new(id));
        tracing::info!(agent = id.0, "agent connected");
        id
    }

    /// The connection closed; the robot leaves the field in the next step.
    pub fn disconnect_agent(&mut self, id: AgentId) {
        if let Some(agent) = self.agent_mut(id) {
            agent.disconnected = true;
            tracing::info!(agent = id.0, "agent disconnected");
        }
    }

    /// One complete frame from an agent, realised at once (joint motors, `syn`) or queued for the
    /// next step (`scene`, `init`, `beam`, `pass`, `say`). Malformed input is logged and handled as
    /// the original does.
    pub fn push_agent_message(&mut self, id: AgentId, payload: &[u8]) {
        let SimState { world, agents, .. } = &mut self.state;
        let Some(agent) = agents.iter_mut().find(|a| a.id == id && !a.disconnected) else {
            tracing::debug!(agent = id.0, "message for an unknown agent dropped");
            return;
        };
        let mut ctx = EffectorContext { world, agent };
        effectors::realise_message(&mut ctx, payload);
    }

    /// A connection on the monitor port opened.
    pub fn connect_monitor(&mut self) -> MonitorId {
        let id = MonitorId(self.state.next_monitor);
        self.state.next_monitor += 1;
        // The full state goes out at once, before the next step.
        let mut stream = MonitorStream::new(&self.model.config, self.state.ball.body);
        stream.write(&monitor::view(&self.state, &self.model.config), true);
        self.state.monitors.push(MonitorSlot {
            id,
            stream,
            log_limit: LogLimiter::default(),
        });
        tracing::info!(monitor = id.0, "monitor connected");
        id
    }

    /// A monitor connection closed.
    pub fn disconnect_monitor(&mut self, id: MonitorId) {
        self.state.monitors.retain(|m| m.id != id);
    }

    /// One frame of trainer commands, realised at once (so in sync mode it takes effect in the
    /// next step, always the same one).
    pub fn push_monitor_message(&mut self, id: MonitorId, payload: &[u8]) {
        let state = &mut self.state;
        let Some(monitor) = state.monitors.iter_mut().find(|m| m.id == id) else {
            tracing::debug!(monitor = id.0, "message for an unknown monitor dropped");
            return;
        };
        let mut ctx = TrainerContext {
            config: &self.model.config,
            world: &mut state.world,
            ball: &state.ball,
            agents: &mut state.agents,
            game: &mut state.game,
            referee: &mut state.referee,
            geom_owner: &mut state.geom_owner,
            selected: &mut state.selected,
            requests: Requests {
                quit: &mut state.quit_requested,
                full_state: &mut state.full_state_requested,
                ack: &mut state.ack_requested,
            },
            log_limit: &mut monitor.log_limit,
        };
        trainer::realise_message(&mut ctx, payload);
    }

    /// The message to send to this agent now, or `None`.
    pub fn percept(&self, id: AgentId) -> Option<&[u8]> {
        let agent = self.state.agents.iter().find(|a| a.id == id)?;
        (!agent.outbox.is_empty()).then_some(&agent.outbox[..])
    }

    /// How this agent takes its messages from the next step on: [`PerceptForm::Text`] (the
    /// default; [`Simulation::percept`]) or [`PerceptForm::Typed`] ([`Simulation::typed_percept`],
    /// for an in-process client: the same readings, without writing text). `false` if there is
    /// no such agent.
    pub fn set_percept_form(&mut self, id: AgentId, form: PerceptForm) -> bool {
        let Some(agent) = self.agent_mut(id) else {
            return false;
        };
        agent.percept_form = form;
        true
    }

    /// With [`PerceptForm::Typed`], the message to hand this agent now, as typed values equal to
    /// what [`Simulation::percept`]'s text would say; `None` when there is none.
    pub fn typed_percept(&self, id: AgentId) -> Option<&crate::perceptors::TypedPercept> {
        let agent = self.state.agents.iter().find(|a| a.id == id)?;
        (!agent.typed.empty).then_some(&agent.typed)
    }

    /// The message to send to this monitor now, or `None`: the full state right after
    /// [`Simulation::connect_monitor`] (send it before the next step), then after every second
    /// step an update, or a full state after a scene change or `reqfullstate`.
    pub fn monitor_message(&self, id: MonitorId) -> Option<&[u8]> {
        let monitor = self.state.monitors.iter().find(|m| m.id == id)?;
        monitor.stream.message()
    }

    /// The monitor's last message could not be delivered (a slow monitor's outbox was full): its
    /// next message is a full state, since updates only say what changed since the last one it
    /// got.
    pub fn monitor_message_dropped(&mut self, id: MonitorId) {
        if let Some(monitor) = self.state.monitors.iter_mut().find(|m| m.id == id) {
            monitor.stream.resend_full_state();
        }
    }

    /// Sync mode: whether the simulation may step without waiting for this agent.
    pub fn agent_synced(&self, id: AgentId) -> bool {
        self.agent(id)
            .is_none_or(|a| a.disconnected || a.is_synced())
    }

    /// Whether the agent's robot exists (its scene was imported); only such agents get percepts.
    pub fn agent_has_robot(&self, id: AgentId) -> bool {
        self.agent(id).is_some_and(|a| a.body.is_some())
    }

    /// The agents currently connected.
    pub fn agents(&self) -> impl Iterator<Item = AgentId> + '_ {
        self.state
            .agents
            .iter()
            .filter(|a| !a.disconnected)
            .map(|a| a.id)
    }

    /// Simulation time (s): the `time now` of the last message built.
    pub fn time(&self) -> f64 {
        self.state.cycle as f64 * CYCLE
    }

    /// Cycles stepped so far.
    pub fn cycle(&self) -> u64 {
        self.state.cycle
    }

    /// The game state.
    pub fn game(&self) -> &GameState {
        &self.state.game
    }

    /// A trainer sent `(killsim)`.
    pub fn quit_requested(&self) -> bool {
        self.state.quit_requested
    }

    /// The ball centre.
    pub fn ball_position(&self) -> Vec3 {
        self.state.ball.position(&self.state.world)
    }

    /// The robot of an agent, if its scene has been imported.
    pub fn robot(&self, id: AgentId) -> Option<&Robot> {
        self.agent(id)?.body.as_ref().map(|b| &b.robot)
    }

    /// The physics world (read-only).
    pub fn world(&self) -> &World {
        &self.state.world
    }

    fn agent(&self, id: AgentId) -> Option<&AgentSlot> {
        self.state.agents.iter().find(|a| a.id == id)
    }

    fn agent_mut(&mut self, id: AgentId) -> Option<&mut AgentSlot> {
        self.state.agents.iter_mut().find(|a| a.id == id)
    }

    /// One cycle (see the module notes for the order).
    pub fn step(&mut self) {
        self.remove_disconnected();
        self.release_percepts();
        self.state.percepts_released = false;
        self.pre_physics();
        self.physics();
        self.state.cycle += 1;
        self.rules();
        self.tick_log_limits();
        self.write_percepts();
        monitor::prepare_messages(&mut self.state, &self.model.config);
    }

    /// Makes the messages the last step built the ones [`Simulation::percept`] returns, as the
    /// next [`Simulation::step`] would do first (a percept goes out one cycle after it was
    /// taken, as in rcssserver3d). A server may call this, send them, and then step: the physics
    /// then runs while the agents think, and what an agent receives, and which step realises its
    /// reply, stay the same, since no message is realised in between.
    pub fn release_percepts(&mut self) {
        if std::mem::replace(&mut self.state.percepts_released, true) {
            return;
        }
        for agent in &mut self.state.agents {
            std::mem::swap(&mut agent.outbox, &mut agent.next_outbox);
            agent.next_outbox.clear();
            std::mem::swap(&mut agent.typed, &mut agent.next_typed);
            agent.next_typed.clear();
        }
    }

    fn remove_disconnected(&mut self) {
        let state = &mut self.state;
        let mut k = 0;
        while k < state.agents.len() {
            if !state.agents[k].disconnected {
                k += 1;
                continue;
            }
            let agent = state.agents.remove(k);
            if let Some(body) = agent.body {
                robots::park(&mut state.world, &mut state.parked, body.robot);
            }
            if state.selected == Some(agent.id) {
                state.selected = None;
            }
        }
    }

    /// The pre-physics phase in the order the transcripts show: `init` moves the robot before
    /// the accelerometers read their velocity (the original's ACC shows the jump in the same
    /// cycle), a robot imported this cycle gets its first reading next cycle, and `beam` comes
    /// after the accelerometers (its jump shows one cycle later).
    fn pre_physics(&mut self) {
        let config = &self.model.config;
        let state = &mut self.state;
        apply_joint_freezes(state);
        let deferred = effectors::take_deferred(&mut state.agents);
        effectors::realise_inits(state, config, &deferred);
        let gravity = state.world.params().gravity;
        for agent in &mut state.agents {
            if let Some(body) = agent.body.as_mut() {
                body.robot
                    .update_accelerometer(&state.world, CYCLE, gravity);
            }
        }
        effectors::realise_deferred(state, config, deferred);
        // BeforeKickOff: the referee holds the ball at the centre once agents are on the field.
        if config.soccer_rules
            && state.game.play_mode == PlayMode::BeforeKickOff
            && !state.agents.is_empty()
        {
            let r = config.ball_radius;
            state
                .world
                .set_body_pose(state.ball.body, Iso3::translation(0.0, 0.0, r));
            state
                .world
                .set_body_velocity(state.ball.body, Vec3::zeros(), Vec3::zeros());
        }
    }

    /// One physics step, then the force sensors read its contacts.
    fn physics(&mut self) {
        let state = &mut self.state;
        if let Err(error) = state.world.step(CYCLE) {
            // The world refuses to step further; the game goes on reporting the last state.
            tracing::error!(%error, cycle = state.cycle, "physics step failed");
        }
        for agent in &mut state.agents {
            if let Some(body) = agent.body.as_mut() {
                body.robot
                    .update_force_sensors(&state.world, &[state.ball.geom]);
            }
        }
    }

    /// The clock, then the referee: it judges the [`observe`]d situation and its orders are
    /// carried out.
    fn rules(&mut self) {
        let config = &self.model.config;
        let state = &mut self.state;
        state.game.advance_clock(CYCLE);
        // Without the original's SoccerRuleAspect nothing referees: the modes change only when
        // a trainer says so.
        if !config.soccer_rules {
            // Nobody grants a pass mode either.
            state.pass_requests.clear();
            return;
        }
        let tolerance = (config.foul_on_self_collisions
            && Referee::judges_fouls(state.game.play_mode))
        .then_some(config.self_collisions_tolerance);
        let situation = observe::situation(
            &state.world,
            &state.ball,
            &state.agents,
            &mut state.geom_owner,
            &mut state.pass_requests,
            tolerance,
        );
        let orders = state
            .referee
            .update(&mut state.game, &situation, config, state.cycle);
        orders::apply_orders(&mut state.world, &state.ball, &mut state.agents, &orders);
        if state.referee.quit_due(config) && !state.quit_requested {
            tracing::info!("game over: automatic quit");
            state.quit_requested = true;
        }
    }

    /// A cycle of every client's log budget: one summary line for what a client's bad input
    /// had suppressed in the last simulated second.
    fn tick_log_limits(&mut self) {
        for agent in &mut self.state.agents {
            if let Some(suppressed) = agent.log_limit.tick() {
                tracing::warn!(
                    agent = agent.id.0,
                    suppressed,
                    "log lines about this agent's input suppressed in the last second"
                );
            }
        }
        for monitor in &mut self.state.monitors {
            if let Some(suppressed) = monitor.log_limit.tick() {
                tracing::warn!(
                    monitor = monitor.id.0,
                    suppressed,
                    "log lines about this trainer's commands suppressed in the last second"
                );
            }
        }
    }

    fn write_percepts(&mut self) {
        let model = &self.model;
        let state = &mut self.state;
        let heard: Vec<Heard> = state
            .agents
            .iter_mut()
            .filter_map(|a| {
                let said = a.said.take()?;
                let side = a.side?;
                let body = a.body.as_ref()?;
                Some(Heard {
                    speaker: a.id,
                    side,
                    team: state.game.team_names[side.index()]
                        .clone()
                        .unwrap_or_default(),
                    position: state.world.body_pose(body.robot.torso()).translation.vector,
                    text: said.text,
                })
            })
            .collect();
        let mut players = std::mem::take(&mut self.players);
        let mut seen = 0;
        for a in &state.agents {
            let (Some(side), Some(body)) = (a.side, a.body.as_ref()) else {
                continue;
            };
            let Some(team) = state.game.team_names[side.index()].as_ref() else {
                continue;
            };
            if seen == players.len() {
                players.push(PlayerView {
                    agent: a.id,
                    team: String::new(),
                    unum: 0,
                    parts: Vec::new(),
                });
            }
            let robot = &body.robot;
            let model: &'static nao::RobotModel = robot.model();
            let player = &mut players[seen];
            player.agent = a.id;
            player.team.clone_from(team);
            player.unum = a.unum;
            player.parts.clear();
            player.parts.extend(model.seen_parts().map(|(i, name)| {
                (
                    name,
                    state.world.body_pose(robot.bodies()[i]).translation.vector,
                )
            }));
            seen += 1;
        }
        players.truncate(seen);
        let view = WorldView {
            world: &state.world,
            time: state.cycle as f64 * CYCLE,
            game: &state.game,
            config: &model.config,
            marks: &model.marks,
            ball: state.ball.position(&state.world),
            players: &players,
            heard: &heard,
        };
        for agent in &mut state.agents {
            agent.cycles_since_connect += 1;
            agent.synced = false;

            if agent.body.is_none() {
                continue;
            }
            match agent.percept_form {
                PerceptForm::Text => {
                    state.writer.clear();
                    perceptors::write_percept(&view, agent, &mut state.rng, &mut state.writer);
                    agent.next_outbox.extend_from_slice(state.writer.as_bytes());
                }
                PerceptForm::Typed => {
                    // Out of the slot while the perceptors read it; no allocation (buffers move).
                    let mut typed = std::mem::take(&mut agent.next_typed);
                    typed.clear();
                    perceptors::write_percept(&view, agent, &mut state.rng, &mut typed);
                    agent.next_typed = typed;
                }
            }
            agent.perceptor_cycle += 1;
        }
        self.players = players;
    }
}

/// Self-collision penalties: frozen joints get a zero (then a rising share of the commanded)
/// velocity for this step; a finished freeze gives the joints their commands back.
fn apply_joint_freezes(state: &mut SimState) {
    let SimState { world, agents, .. } = state;
    for body in agents.iter_mut().filter_map(|a| a.body.as_mut()) {
        let Some(freeze) = body.freeze.as_mut() else {
            continue;
        };
        let factor = freeze.factor();
        for &j in &freeze.joints {
            if let Some(&joint) = body.robot.joints().get(j) {
                let commanded = body.robot.motor_velocity(j);
                world.set_hinge_velocity(joint, commanded * factor.unwrap_or(1.0));
            }
        }
        freeze.elapsed += 1;
        if factor.is_none() {
            body.freeze = None;
        }
    }
}
