//! The simulation task: the only owner of the game. It takes events from the connection tasks,
//! pushes frames into the [`Engine`], steps it (paced by the real-time clock, or in sync mode as
//! soon as every awaited agent has sent `(syn)`), and queues each client's next message.
//!
//! Slow clients never slow it down: every send is a non-blocking write into the socket, and what
//! the socket does not take waits in a bounded backlog; when the backlog is full the new message
//! is dropped (as rcssserver3d drops a message while a partial send
//! is pending) and counted, with one log line per episode of dropping. In sync mode the loop
//! waits for a connected agent that is thinking as long as it takes, as the original does (logged
//! after a second and every ten seconds); with a stall timeout set, an agent that has not synced
//! within it is logged and no longer waited for instead; it rejoins as soon as a frame from it
//! arrives. An agent stuck inside a half-received frame is never waited for (the connection
//! reports it). An agent is only waited for when the last step sent it a message: one that has been
//! sent nothing (no scene imported yet, or its message was dropped) has nothing to answer, and
//! waiting for it would deadlock (the original can: an agent whose scene arrives after its five
//! free cycles waits for its first message while the server waits for its `(syn)`).

use std::collections::BTreeMap;
use std::pin::Pin;
use std::time::Duration;

use tokio::sync::mpsc;
use tokio::time::{Instant, MissedTickBehavior, Sleep};

use crate::engine::Engine;
use crate::event::{ClientHandle, ClientKind, CloseReason, ConnKey, Event};
use crate::outbox::Sent;

/// The length of one simulation cycle in real time (rcssserver3d's `SimStep`).
pub const CYCLE: Duration = Duration::from_millis(20);

/// Sync mode: how long the loop waits for the reply of an agent that counts as synced only by
/// its free cycles (it has not answered its last message yet). Prompt agents thus get their
/// replies realised in the next cycle, as in the original's recordings; an agent that never
/// answers in its free cycles costs at most this much per cycle. One second, as the original's
/// sync-mode wait for input: a slow agent answering its first message with an `(init)` and no
/// `(syn)` (FCPCodebase's agents do) must get it in before its free cycles run out, or it would
/// wait for a message while the server waits for its `(syn)`.
pub const FREE_CYCLE_GRACE: Duration = Duration::from_secs(1);

/// Sync mode: an agent the loop has waited for this long is logged (the simulation pauses for it).
pub const WAIT_LOG_AFTER: Duration = Duration::from_secs(1);
/// Sync mode: while the wait goes on, it is logged again this often.
pub const WAIT_LOG_EVERY: Duration = Duration::from_secs(10);

/// How the simulation task paces the game.
#[derive(Clone, Copy, Debug)]
pub struct LoopConfig {
    /// Sync mode (`agentSyncMode`): step only when every awaited agent has synced.
    pub sync: bool,
    /// Real-time mode (`enableRealTimeMode`): a cycle takes at least 20 ms of wall time. With
    /// sync mode as well, the loop waits for the agents and for the clock; with neither, it
    /// steps as fast as it can while an agent is connected.
    pub real_time: bool,
    /// Sync mode: how long an agent may take to sync before it is no longer waited for; `None`
    /// (the default, as the original): it is waited for as long as it is connected.
    pub stall_timeout: Option<Duration>,
    /// Sync mode: once the first reply of a cycle has arrived, the loop polls the sockets for
    /// this long without sleeping (yielding the CPU to other processes between polls), so the
    /// other agents' replies, due about then, are taken in one go instead of with a wake-up of
    /// the thread each; zero: sleep at once. With a single agent it never polls.
    pub busy_poll: Duration,
    /// Sync mode: how long an agent in its free cycles may take to answer before the loop steps
    /// without its reply ([`FREE_CYCLE_GRACE`] by default).
    pub free_cycle_grace: Duration,
}

/// Counters the loop keeps, for logs and benchmarks.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoopStats {
    /// Cycles stepped.
    pub cycles: u64,
    /// Messages not sent because a client's outbox was full.
    pub dropped_messages: u64,
    /// Times an agent was declared stalled (stall timeout, or stuck inside a frame).
    pub stalls: u64,
    /// Sync mode: log lines saying the simulation waits for a silent agent.
    pub wait_logs: u64,
    /// Episodes of dropping: a client's outbox was full after its messages had been going out.
    pub drop_episodes: u64,
}

/// Whether the loop goes on after an event.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flow {
    /// Keep running.
    Continue,
    /// Shut down (Ctrl-C, or every sender gone).
    Stop,
}

/// The simulation's side of one connection.
#[derive(Debug)]
struct Peer {
    handle: ClientHandle,
    /// Inbound bytes pushed into the engine since the last step (permits to return).
    held: usize,
    /// Messages dropped because the outbox was full.
    dropped: u64,
    /// Messages dropped in the current episode of dropping (0: its messages go out).
    dropping: u64,
}

impl Peer {
    fn new(handle: ClientHandle) -> Self {
        Peer {
            handle,
            held: 0,
            dropped: 0,
            dropping: 0,
        }
    }

    /// Sends `payload` without waiting; counts a drop when the backlog is full, and logs the
    /// first drop of an episode (one line, however long the client does not read; a debug line
    /// when it reads again). Returns whether it was sent, and whether an episode began.
    fn send(&mut self, payload: &[u8]) -> (bool, bool) {
        match self.handle.outbox.send(payload) {
            Sent::Written | Sent::Queued => {
                if self.dropping > 0 {
                    tracing::debug!(
                        key = %self.handle.key,
                        peer = %self.handle.peer,
                        dropped = self.dropping,
                        "{} reads again: its messages go out",
                        self.handle.kind
                    );
                    self.dropping = 0;
                }
                (true, false)
            }
            Sent::Dropped => {
                self.dropped += 1;
                self.dropping += 1;
                let began = self.dropping == 1;
                if began {
                    tracing::warn!(
                        key = %self.handle.key,
                        peer = %self.handle.peer,
                        dropped_before = self.dropped - 1,
                        "{} is not reading its messages: outbox full, its messages are dropped until it reads again (it stays connected)",
                        self.handle.kind
                    );
                }
                (false, began)
            }
            // The writer has ended; the reader's Closed event is on its way.
            Sent::Closed => (true, false),
        }
    }

    /// Gives the reader back the inbound budget of the frames consumed by the last step.
    fn release(&mut self) {
        if self.held > 0 {
            self.handle.budget.add_permits(self.held);
            self.held = 0;
        }
    }
}

#[derive(Debug)]
struct AgentSlot<A> {
    id: A,
    peer: Peer,
    /// No longer waited for in sync mode, until it speaks again.
    stalled: bool,
    /// The last step queued a message for it: only then can it be expected to answer.
    owes_reply: bool,
    /// A frame from it arrived since its last message was queued.
    replied: bool,
    /// When the current wait for its `(syn)` began (its last percept, or its rejoining).
    waiting_since: Instant,
    /// Sync mode without a stall timeout: when the wait for it is logged next.
    next_wait_log: Instant,
    /// The current wait was logged (its end is logged too).
    wait_logged: bool,
}

#[derive(Debug)]
struct MonitorSlot<M> {
    id: M,
    peer: Peer,
}

/// The simulation task's state: the engine and the connections.
pub struct SimLoop<E: Engine> {
    engine: E,
    config: LoopConfig,
    agents: BTreeMap<ConnKey, AgentSlot<E::Agent>>,
    monitors: BTreeMap<ConnKey, MonitorSlot<E::Monitor>>,
    stats: LoopStats,
    /// Sync mode's deadline timer, kept across cycles: re-arming a timer every cycle costs more
    /// than the rare early wake-up of a deadline that has meanwhile moved later.
    /// Created at the first wait (a timer needs the runtime, the loop may be built outside it).
    deadline: Option<Pin<Box<Sleep>>>,
    /// The last wait gave the other tasks of this thread a turn (it had to wait for an event).
    waited: bool,
    /// Sync mode: until when the loop polls instead of sleeping (wall clock: the window is about
    /// the machine's latency, not simulated time). It opens with the first reply of a cycle.
    poll_until: std::time::Instant,
    /// A reply has arrived since the last step (the polling window of this cycle is open).
    first_reply_seen: bool,
}

impl<E: Engine> SimLoop<E> {
    /// A loop around `engine`.
    pub fn new(engine: E, config: LoopConfig) -> Self {
        SimLoop {
            engine,
            config,
            agents: BTreeMap::new(),
            monitors: BTreeMap::new(),
            stats: LoopStats::default(),
            deadline: None,
            waited: false,
            poll_until: std::time::Instant::now(),
            first_reply_seen: false,
        }
    }

    /// The engine.
    pub fn engine(&self) -> &E {
        &self.engine
    }

    /// The engine, mutably (tests script it).
    #[cfg(test)]
    pub(crate) fn engine_mut(&mut self) -> &mut E {
        &mut self.engine
    }

    /// The counters so far.
    pub fn stats(&self) -> LoopStats {
        self.stats
    }

    /// Connected agents.
    pub fn agent_count(&self) -> usize {
        self.agents.len()
    }

    /// Connected monitors.
    pub fn monitor_count(&self) -> usize {
        self.monitors.len()
    }

    /// Whether the agent on this connection is currently not waited for.
    pub fn is_stalled(&self, key: ConnKey) -> bool {
        self.agents.get(&key).is_some_and(|slot| slot.stalled)
    }

    /// Applies one event from the connection tasks.
    pub fn handle(&mut self, event: Event) -> Flow {
        match event {
            Event::Connected(handle) => self.connected(handle),
            Event::Frame { key, payload } => self.frame(key, &payload),
            Event::StuckInFrame { key, have } => self.stuck_in_frame(key, have),
            Event::Closed { key, reason } => self.closed(key, reason),
            Event::Shutdown => return Flow::Stop,
        }
        Flow::Continue
    }

    fn connected(&mut self, handle: ClientHandle) {
        let key = handle.key;
        tracing::info!(%key, peer = %handle.peer, "{} connected", handle.kind);
        match handle.kind {
            ClientKind::Agent => {
                let id = self.engine.connect_agent();
                let slot = AgentSlot {
                    id,
                    peer: Peer::new(handle),
                    stalled: false,
                    owes_reply: false,
                    replied: false,
                    waiting_since: Instant::now(),
                    next_wait_log: Instant::now() + WAIT_LOG_AFTER,
                    wait_logged: false,
                };
                self.agents.insert(key, slot);
            }
            ClientKind::Monitor => {
                let id = self.engine.connect_monitor();
                // A monitor may be owed a message at once (the header); the engine says.
                let mut peer = Peer::new(handle);
                if let Some(message) = self.engine.monitor_message(id) {
                    let _ = peer.send(message);
                }
                self.monitors.insert(key, MonitorSlot { id, peer });
            }
        }
    }

    fn frame(&mut self, key: ConnKey, payload: &[u8]) {
        if let Some(slot) = self.agents.get_mut(&key) {
            if !self.first_reply_seen && slot.owes_reply && self.config.sync {
                // The other agents' replies of this cycle are due about now: poll for them
                // rather than sleep and be woken for each.
                self.first_reply_seen = true;
                self.poll_until = std::time::Instant::now() + self.config.busy_poll;
            }
            self.engine.push_agent_message(slot.id, payload);
            slot.peer.held += payload.len().max(1);
            slot.replied = true;
            if std::mem::take(&mut slot.wait_logged) {
                tracing::info!(
                    %key,
                    peer = %slot.peer.handle.peer,
                    waited_s = format_args!("{:.1}", slot.waiting_since.elapsed().as_secs_f64()),
                    "agent spoke again: the simulation goes on"
                );
            }
            if slot.stalled {
                slot.stalled = false;
                slot.waiting_since = Instant::now();
                tracing::info!(%key, peer = %slot.peer.handle.peer, "stalled agent spoke again: waited for again");
            }
        } else if let Some(slot) = self.monitors.get_mut(&key) {
            self.engine.push_monitor_message(slot.id, payload);
            slot.peer.held += payload.len().max(1);
        }
    }

    /// An agent stopped inside a frame: it cannot sync before the rest arrives, so it is no
    /// longer waited for (the next complete frame makes it waited for again).
    fn stuck_in_frame(&mut self, key: ConnKey, have: usize) {
        let Some(slot) = self.agents.get_mut(&key) else {
            return;
        };
        if !slot.stalled {
            slot.stalled = true;
            slot.wait_logged = false;
            self.stats.stalls += 1;
            tracing::warn!(
                %key,
                peer = %slot.peer.handle.peer,
                have,
                cycle = self.engine.cycle(),
                "agent sent part of a frame and then nothing: no longer waited for until it completes a frame"
            );
        }
    }

    fn closed(&mut self, key: ConnKey, reason: CloseReason) {
        let (kind, peer) = if let Some(slot) = self.agents.remove(&key) {
            self.engine.disconnect_agent(slot.id);
            (ClientKind::Agent, slot.peer.handle.peer)
        } else if let Some(slot) = self.monitors.remove(&key) {
            self.engine.disconnect_monitor(slot.id);
            (ClientKind::Monitor, slot.peer.handle.peer)
        } else {
            return;
        };
        if reason.is_ordinary_leave() {
            tracing::info!(%key, %peer, "{kind} left: {reason}");
        } else {
            tracing::warn!(%key, %peer, "{kind} dropped: {reason}");
        }
    }

    /// Applies every event that is already waiting, without blocking.
    pub fn drain(&mut self, events: &mut mpsc::UnboundedReceiver<Event>) -> Flow {
        loop {
            match events.try_recv() {
                Ok(event) => {
                    if self.handle(event) == Flow::Stop {
                        return Flow::Stop;
                    }
                }
                Err(mpsc::error::TryRecvError::Empty) => return Flow::Continue,
                Err(mpsc::error::TryRecvError::Disconnected) => return Flow::Stop,
            }
        }
    }

    /// Sync mode: marks every awaited agent whose wait passed the stall timeout (if one is set)
    /// as stalled, logs the agents waited for long (without a stall timeout), and returns the
    /// earliest deadline among those still awaited (`None`: nobody is awaited).
    pub fn check_sync(&mut self, now: Instant) -> Option<Instant> {
        let mut earliest: Option<Instant> = None;
        for (key, slot) in &mut self.agents {
            if slot.stalled || !slot.owes_reply {
                continue;
            }
            if self.engine.agent_synced(slot.id) {
                // Synced by a (syn), or only by its free cycles: then give it a moment to answer.
                let grace = slot.waiting_since + self.config.free_cycle_grace;
                if !slot.replied && grace > now {
                    earliest = Some(earliest.map_or(grace, |e| e.min(grace)));
                }
                continue;
            }
            let Some(timeout) = self.config.stall_timeout else {
                // As the original: wait as long as it takes, saying so now and then.
                if slot.next_wait_log <= now {
                    slot.wait_logged = true;
                    self.stats.wait_logs += 1;
                    tracing::warn!(
                        %key,
                        peer = %slot.peer.handle.peer,
                        cycle = self.engine.cycle(),
                        "agent sent no (syn) for {:.0} s: the simulation waits for it (--stall-timeout SECONDS to stop waiting after a while)",
                        (now - slot.waiting_since).as_secs_f64()
                    );
                    while slot.next_wait_log <= now {
                        slot.next_wait_log += WAIT_LOG_EVERY;
                    }
                }
                let log = slot.next_wait_log;
                earliest = Some(earliest.map_or(log, |e| e.min(log)));
                continue;
            };
            let deadline = slot.waiting_since + timeout;
            if deadline <= now {
                slot.stalled = true;
                self.stats.stalls += 1;
                tracing::warn!(
                    %key,
                    peer = %slot.peer.handle.peer,
                    cycle = self.engine.cycle(),
                    "agent sent no (syn) for {:.2} s: no longer waited for until it speaks again",
                    timeout.as_secs_f64()
                );
            } else {
                earliest = Some(earliest.map_or(deadline, |e| e.min(deadline)));
            }
        }
        earliest
    }

    /// Sync mode: handles events until every agent is synced or stalled.
    pub async fn wait_for_sync(&mut self, events: &mut mpsc::UnboundedReceiver<Event>) -> Flow {
        loop {
            if self.drain(events) == Flow::Stop {
                return Flow::Stop;
            }
            let now = Instant::now();
            let Some(deadline) = self.check_sync(now) else {
                return Flow::Continue;
            };
            // A timer still armed for an earlier deadline just wakes the loop early once.
            let timer = self
                .deadline
                .get_or_insert_with(|| Box::pin(tokio::time::sleep_until(deadline)));
            let armed = timer.deadline();
            if armed <= now || deadline < armed {
                timer.as_mut().reset(deadline);
            }
            self.waited = true;
            if std::time::Instant::now() < self.poll_until {
                // Let other processes (the agents, often) run, then poll the sockets again:
                // the runtime looks for ready sockets without blocking before it resumes us.
                std::thread::yield_now();
                tokio::task::yield_now().await;
                continue;
            }
            tokio::select! {
                biased;
                event = events.recv() => match event {
                    Some(event) => if self.handle(event) == Flow::Stop { return Flow::Stop },
                    None => return Flow::Stop,
                },
                _ = timer.as_mut() => {}
            }
        }
    }

    /// Steps the engine once and queues every client's message. The agents' messages go out
    /// before the physics when the engine has them ready then ([`Engine::release_percepts`]): the
    /// agents think while the server steps, instead of one after the other.
    pub fn step_and_send(&mut self) {
        if self.engine.release_percepts() {
            self.send_percepts();
            self.engine.step();
        } else {
            self.engine.step();
            self.send_percepts();
        }
        self.stats.cycles += 1;
        self.send_monitor_messages();
    }

    fn send_percepts(&mut self) {
        let now = Instant::now();
        self.first_reply_seen = false;
        for slot in self.agents.values_mut() {
            slot.peer.release();
            slot.owes_reply = false;
            slot.replied = false;
            if let Some(percept) = self.engine.percept(slot.id) {
                let (sent, began) = slot.peer.send(percept);
                if sent {
                    slot.owes_reply = true;
                } else {
                    self.stats.dropped_messages += 1;
                }
                self.stats.drop_episodes += u64::from(began);
            }
            slot.waiting_since = now;
            slot.next_wait_log = now + WAIT_LOG_AFTER;
            slot.wait_logged = false;
        }
    }

    fn send_monitor_messages(&mut self) {
        for slot in self.monitors.values_mut() {
            slot.peer.release();
            let Some(message) = self.engine.monitor_message(slot.id) else {
                continue;
            };
            let (sent, began) = slot.peer.send(message);
            self.stats.drop_episodes += u64::from(began);
            if !sent {
                self.stats.dropped_messages += 1;
                self.engine.monitor_message_dropped(slot.id);
            }
        }
    }

    /// Sync mode: whether some agent can be waited for (not stalled, and sent a message by the
    /// last step). When none can, the loop keeps the real-time pace instead of spinning.
    pub fn anyone_awaitable(&self) -> bool {
        self.agents.values().any(|s| !s.stalled && s.owes_reply)
    }

    /// Runs until Ctrl-C (an [`Event::Shutdown`]), a `(killsim)`, or every event sender gone;
    /// returns the engine.
    ///
    /// Real time: one step every 20 ms; when a step runs late the missed ticks are skipped, not
    /// caught up (the original's lag dropping). Sync mode: steps as soon as the agents have
    /// synced (and, in real time too, the 20 ms have passed); while no agent can be waited for
    /// (none connected, none with a robot yet, all stalled) it keeps the real-time pace instead of
    /// spinning. Neither: steps as fast as it can while an agent is connected.
    pub async fn run(mut self, mut events: mpsc::UnboundedReceiver<Event>) -> (E, LoopStats) {
        let mut ticker = tokio::time::interval(CYCLE);
        ticker.set_missed_tick_behavior(MissedTickBehavior::Skip);
        loop {
            let flow = if self.config.sync && self.anyone_awaitable() {
                match self.wait_for_sync(&mut events).await {
                    Flow::Continue if self.config.real_time => {
                        self.wait_for_tick(&mut ticker, &mut events).await
                    }
                    flow => flow,
                }
            } else if !self.config.sync && !self.config.real_time && !self.agents.is_empty() {
                Flow::Continue
            } else {
                self.wait_for_tick(&mut ticker, &mut events).await
            };
            if flow == Flow::Stop || self.drain(&mut events) == Flow::Stop {
                tracing::info!(cycle = self.engine.cycle(), "shutting down");
                break;
            }
            self.step_and_send();
            if self.engine.quit_requested() {
                tracing::info!(
                    cycle = self.engine.cycle(),
                    "a trainer sent (killsim): shutting down"
                );
                break;
            }
            // The connection tasks share this thread: a sync-mode cycle whose agents were all
            // synced already never waited, so let them have their turn now.
            if !std::mem::take(&mut self.waited) {
                tokio::task::yield_now().await;
            }
        }
        (self.engine, self.stats)
    }

    async fn wait_for_tick(
        &mut self,
        ticker: &mut tokio::time::Interval,
        events: &mut mpsc::UnboundedReceiver<Event>,
    ) -> Flow {
        self.waited = true;
        loop {
            tokio::select! {
                biased;
                _ = ticker.tick() => return Flow::Continue,
                event = events.recv() => match event {
                    Some(event) => if self.handle(event) == Flow::Stop { return Flow::Stop },
                    None => return Flow::Stop,
                },
            }
            // A stalled agent speaking again ends the idle pacing of sync mode (not the clock's
            // own pacing of a real-time sync mode).
            if self.config.sync && !self.config.real_time && self.anyone_awaitable() {
                return Flow::Continue;
            }
        }
    }
}
