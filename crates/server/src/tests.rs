//! Tests of the simulation loop against a small scripted engine, with tokio's clock paused so
//! timeouts are exact and instant.

use std::collections::BTreeMap;
use std::net::{Ipv4Addr, SocketAddr};
use std::sync::Arc;
use std::time::Duration;

use std::io::{self, IoSlice};

use bytes::BytesMut;
use tokio::sync::{Semaphore, mpsc};

use crate::engine::Engine;
use crate::event::{ClientHandle, ClientKind, CloseReason, ConnKey, Event};
use crate::outbox::{DirectWrite, Outbox};
use crate::sim_loop::{Flow, LoopConfig, SimLoop};

/// Free percept cycles before an agent must sync, as in the original.
const FREE_CYCLES: u32 = 5;

#[derive(Default)]
struct ScriptedAgent {
    synced: bool,
    percepts: u32,
    frames: Vec<Vec<u8>>,
    message: Vec<u8>,
}

/// Syncs on any frame containing `(syn)`; its percept is `(time (now T))`.
#[derive(Default)]
struct ScriptedEngine {
    next: u32,
    agents: BTreeMap<u32, ScriptedAgent>,
    disconnected: Vec<u32>,
    monitor_frames: Vec<Vec<u8>>,
    cycle: u64,
    quit: bool,
}

impl Engine for ScriptedEngine {
    type Agent = u32;
    type Monitor = u32;

    fn connect_agent(&mut self) -> u32 {
        self.next += 1;
        self.agents.insert(self.next, ScriptedAgent::default());
        self.next
    }
    fn disconnect_agent(&mut self, id: u32) {
        self.agents.remove(&id);
        self.disconnected.push(id);
    }
    fn push_agent_message(&mut self, id: u32, payload: &[u8]) {
        if let Some(agent) = self.agents.get_mut(&id) {
            agent.synced |= payload.windows(5).any(|w| w == b"(syn)");
            agent.frames.push(payload.to_vec());
        }
    }
    fn connect_monitor(&mut self) -> u32 {
        self.next += 1;
        self.next
    }
    fn disconnect_monitor(&mut self, _id: u32) {}
    fn push_monitor_message(&mut self, _id: u32, payload: &[u8]) {
        self.quit |= payload == b"(killsim)";
        self.monitor_frames.push(payload.to_vec());
    }
    fn step(&mut self) {
        self.cycle += 1;
        let time = self.time();
        for agent in self.agents.values_mut() {
            agent.percepts += 1;
            agent.synced = false;
            agent.message = format!("(time (now {time:.2}))").into_bytes();
        }
    }
    fn percept(&self, id: u32) -> Option<&[u8]> {
        self.agents.get(&id).map(|a| a.message.as_slice())
    }
    fn monitor_message(&self, _id: u32) -> Option<&[u8]> {
        None
    }
    fn agent_synced(&self, id: u32) -> bool {
        self.agents
            .get(&id)
            .is_some_and(|a| a.synced || a.percepts < FREE_CYCLES)
    }
    fn time(&self) -> f64 {
        self.cycle as f64 * 0.02
    }
    fn cycle(&self) -> u64 {
        self.cycle
    }
    fn quit_requested(&self) -> bool {
        self.quit
    }
}

/// A socket whose buffer holds `capacity` writes: a write into a full one would block.
struct FakeSocket(mpsc::Sender<Vec<u8>>);

impl DirectWrite for FakeSocket {
    fn try_write_vectored(&self, bufs: &[IoSlice<'_>]) -> io::Result<usize> {
        let bytes: Vec<u8> = bufs.iter().flat_map(|b| b.iter().copied()).collect();
        let len = bytes.len();
        match self.0.try_send(bytes) {
            Ok(()) => Ok(len),
            Err(mpsc::error::TrySendError::Full(_)) => Err(io::ErrorKind::WouldBlock.into()),
            Err(mpsc::error::TrySendError::Closed(_)) => Err(io::ErrorKind::BrokenPipe.into()),
        }
    }
}

/// The test's end of a fake connection: what its socket took, write by write.
struct FakeClient {
    key: ConnKey,
    outbox: mpsc::Receiver<Vec<u8>>,
}

/// A fake connection whose socket holds `capacity` messages and whose backlog as many again.
fn connect(
    events: &mpsc::UnboundedSender<Event>,
    key: u64,
    kind: ClientKind,
    capacity: usize,
) -> FakeClient {
    let (tx, rx) = mpsc::channel(capacity);
    let key = ConnKey(key);
    let (outbox, _writer_end) = Outbox::new(Arc::new(FakeSocket(tx)), capacity);
    let handle = ClientHandle {
        key,
        kind,
        peer: SocketAddr::from((Ipv4Addr::LOCALHOST, 40000 + key.0 as u16)),
        outbox,
        budget: Arc::new(Semaphore::new(1 << 20)),
    };
    events.send(Event::Connected(handle)).unwrap();
    FakeClient { key, outbox: rx }
}

fn send(events: &mpsc::UnboundedSender<Event>, client: &FakeClient, payload: &[u8]) {
    events
        .send(Event::Frame {
            key: client.key,
            payload: BytesMut::from(payload),
        })
        .unwrap();
}

const STALL: Duration = Duration::from_millis(500);

fn sync_loop() -> SimLoop<ScriptedEngine> {
    SimLoop::new(
        ScriptedEngine::default(),
        LoopConfig {
            sync: true,
            real_time: false,
            stall_timeout: Some(STALL),
            busy_poll: Duration::ZERO,
            free_cycle_grace: crate::sim_loop::FREE_CYCLE_GRACE,
        },
    )
}

/// Steps past the free cycles with both agents syncing at once.
async fn warm_up(
    sim: &mut SimLoop<ScriptedEngine>,
    events: &mpsc::UnboundedSender<Event>,
    rx: &mut mpsc::UnboundedReceiver<Event>,
    clients: &[&FakeClient],
) {
    for _ in 0..FREE_CYCLES {
        assert_eq!(sim.wait_for_sync(rx).await, Flow::Continue);
        sim.step_and_send();
        for client in clients {
            send(events, client, b"(syn)");
        }
    }
}

#[tokio::test(start_paused = true)]
async fn sync_mode_waits_for_every_agent() {
    let (events, mut rx) = mpsc::unbounded_channel();
    let mut sim = sync_loop();
    let a = connect(&events, 1, ClientKind::Agent, 64);
    let b = connect(&events, 2, ClientKind::Agent, 64);
    warm_up(&mut sim, &events, &mut rx, &[&a, &b]).await;
    sim.wait_for_sync(&mut rx).await;
    sim.step_and_send();

    // Only A answers: the wait must not end before the stall timeout.
    send(&events, &a, b"(syn)");
    let early = tokio::time::timeout(STALL / 2, sim.wait_for_sync(&mut rx)).await;
    assert!(early.is_err(), "stepped without B's (syn)");
    // B answers late but within the timeout: the wait ends and nobody is stalled.
    send(&events, &b, b"(he1 0.5)(syn)");
    let done = tokio::time::timeout(STALL / 4, sim.wait_for_sync(&mut rx)).await;
    assert_eq!(done.ok(), Some(Flow::Continue));
    assert!(!sim.is_stalled(a.key) && !sim.is_stalled(b.key));
    assert_eq!(sim.stats().stalls, 0);
}

#[tokio::test(start_paused = true)]
async fn a_silent_agent_is_skipped_after_the_stall_timeout_and_rejoins() {
    let (events, mut rx) = mpsc::unbounded_channel();
    let mut sim = sync_loop();
    let a = connect(&events, 1, ClientKind::Agent, 64);
    let b = connect(&events, 2, ClientKind::Agent, 64);
    warm_up(&mut sim, &events, &mut rx, &[&a, &b]).await;
    sim.wait_for_sync(&mut rx).await;
    sim.step_and_send();

    // B goes silent. The wait ends at the stall timeout, not before, and B is marked.
    send(&events, &a, b"(syn)");
    let start = tokio::time::Instant::now();
    assert_eq!(sim.wait_for_sync(&mut rx).await, Flow::Continue);
    let waited = start.elapsed();
    assert!(
        waited >= STALL && waited < STALL + Duration::from_millis(50),
        "{waited:?}"
    );
    assert!(sim.is_stalled(b.key) && !sim.is_stalled(a.key));
    assert_eq!(sim.stats().stalls, 1);

    // While B is stalled the loop runs at A's pace: no waiting at all.
    for _ in 0..10 {
        sim.step_and_send();
        send(&events, &a, b"(syn)");
        let start = tokio::time::Instant::now();
        sim.wait_for_sync(&mut rx).await;
        assert!(start.elapsed() < Duration::from_millis(1));
    }

    // B speaks again: it is waited for again from then on.
    sim.step_and_send();
    send(&events, &b, b"(syn)");
    send(&events, &a, b"(syn)");
    sim.wait_for_sync(&mut rx).await;
    assert!(!sim.is_stalled(b.key));
    sim.step_and_send();
    send(&events, &a, b"(syn)");
    let early = tokio::time::timeout(STALL / 2, sim.wait_for_sync(&mut rx)).await;
    assert!(early.is_err(), "the rejoined agent was not waited for");
}

#[tokio::test(start_paused = true)]
async fn an_agent_that_was_sent_nothing_is_not_waited_for() {
    let (events, mut rx) = mpsc::unbounded_channel();
    let mut sim = sync_loop();
    let a = connect(&events, 1, ClientKind::Agent, 64);
    warm_up(&mut sim, &events, &mut rx, &[&a]).await;
    sim.wait_for_sync(&mut rx).await;
    sim.step_and_send();
    // A newcomer past its free cycles that has had no message yet (the scripted engine has a
    // percept for everyone, so drop it from the engine's view by leaving its percepts unsent).
    let late = connect(&events, 2, ClientKind::Agent, 64);
    sim.drain(&mut rx);
    sim.engine_mut().agents.get_mut(&2).unwrap().percepts = FREE_CYCLES;
    send(&events, &a, b"(syn)");
    let start = tokio::time::Instant::now();
    assert_eq!(sim.wait_for_sync(&mut rx).await, Flow::Continue);
    assert!(
        start.elapsed() < Duration::from_millis(1),
        "waited for an agent sent nothing"
    );
    assert!(!sim.is_stalled(late.key));
    // Once it has been sent a message, it is waited for.
    sim.step_and_send();
    send(&events, &a, b"(syn)");
    let early = tokio::time::timeout(STALL / 2, sim.wait_for_sync(&mut rx)).await;
    assert!(early.is_err());
}

#[tokio::test(start_paused = true)]
async fn a_client_that_never_reads_loses_messages_but_never_blocks_the_loop() {
    let (events, mut rx) = mpsc::unbounded_channel();
    let mut sim = SimLoop::new(
        ScriptedEngine::default(),
        LoopConfig {
            sync: false,
            real_time: true,
            stall_timeout: Some(STALL),
            busy_poll: Duration::ZERO,
            free_cycle_grace: crate::sim_loop::FREE_CYCLE_GRACE,
        },
    );
    let mut reader = connect(&events, 1, ClientKind::Agent, 8);
    let _sleeper = connect(&events, 2, ClientKind::Agent, 8);
    sim.drain(&mut rx);
    for _ in 0..100 {
        sim.step_and_send();
        // The reader takes every message; the sleeper takes none.
        while reader.outbox.try_recv().is_ok() {}
    }
    assert_eq!(sim.stats().cycles, 100);
    // The sleeper's socket took 8 messages and its backlog holds 8 more; the rest were dropped.
    assert_eq!(sim.stats().dropped_messages, 100 - 2 * 8);
    // Messages are framed: 4-byte big-endian length, then the payload.
    sim.step_and_send();
    let message = reader.outbox.try_recv().unwrap();
    assert_eq!(&message[..4], &(message.len() as u32 - 4).to_be_bytes());
    assert_eq!(&message[4..], b"(time (now 2.02))");
}

#[tokio::test(start_paused = true)]
async fn agents_joining_and_leaving_in_the_same_cycle() {
    let (events, mut rx) = mpsc::unbounded_channel();
    let mut sim = sync_loop();
    let clients: Vec<FakeClient> = (1..=50)
        .map(|k| connect(&events, k, ClientKind::Agent, 64))
        .collect();
    let _monitor = connect(&events, 100, ClientKind::Monitor, 64);
    for client in clients.iter().step_by(2) {
        events
            .send(Event::Closed {
                key: client.key,
                reason: CloseReason::Eof,
            })
            .unwrap();
    }
    // A close for a connection that never existed is ignored.
    events
        .send(Event::Closed {
            key: ConnKey(999),
            reason: CloseReason::ServerClosed,
        })
        .unwrap();
    assert_eq!(sim.drain(&mut rx), Flow::Continue);
    assert_eq!(sim.agent_count(), 25);
    assert_eq!(sim.monitor_count(), 1);
    assert_eq!(sim.engine().disconnected.len(), 25);
    sim.step_and_send();
    assert_eq!(sim.engine().agents.len(), 25);
}

#[tokio::test(start_paused = true)]
async fn real_time_mode_steps_fifty_times_a_second_and_stops_on_killsim() {
    let (events, rx) = mpsc::unbounded_channel();
    let sim = SimLoop::new(
        ScriptedEngine::default(),
        LoopConfig {
            sync: false,
            real_time: true,
            stall_timeout: Some(STALL),
            busy_poll: Duration::ZERO,
            free_cycle_grace: crate::sim_loop::FREE_CYCLE_GRACE,
        },
    );
    let monitor = connect(&events, 1, ClientKind::Monitor, 64);
    let feeder = {
        let events = events.clone();
        tokio::spawn(async move {
            tokio::time::sleep(Duration::from_millis(1010)).await;
            send(&events, &monitor, b"(killsim)");
        })
    };
    let (engine, stats) = sim.run(rx).await;
    feeder.await.unwrap();
    // Ticks at 0, 20, ..., 1000 ms, then the killsim is realised by the step at 1020 ms.
    assert_eq!(stats.cycles, 52);
    assert_eq!(engine.monitor_frames, vec![b"(killsim)".to_vec()]);
}

#[tokio::test(start_paused = true)]
async fn shutdown_event_stops_the_loop() {
    let (events, rx) = mpsc::unbounded_channel();
    let sim = sync_loop();
    let _a = connect(&events, 1, ClientKind::Agent, 64);
    events.send(Event::Shutdown).unwrap();
    let (_, stats) = tokio::time::timeout(Duration::from_secs(1), sim.run(rx))
        .await
        .expect("the loop did not stop");
    assert_eq!(stats.cycles, 0);
}

#[tokio::test(start_paused = true)]
async fn with_every_agent_stalled_sync_mode_keeps_the_real_time_pace() {
    let (events, rx) = mpsc::unbounded_channel();
    let sim = sync_loop();
    let mut agent = connect(&events, 1, ClientKind::Agent, 1024);
    let feeder = {
        let events = events.clone();
        tokio::spawn(async move {
            // Answer the first few messages, then fall silent (still connected).
            for _ in 0..8 {
                if agent.outbox.recv().await.is_none() {
                    return;
                }
                send(&events, &agent, b"(syn)");
            }
            tokio::time::sleep(Duration::from_secs(2)).await;
            events.send(Event::Shutdown).unwrap();
        })
    };
    let (_, stats) = sim.run(rx).await;
    feeder.await.unwrap();
    assert_eq!(stats.stalls, 1);
    // 8 answered cycles, one stall timeout (0.5 s), then about 1.5 s at 50 cycles/s.
    assert!(
        (70..=90).contains(&stats.cycles),
        "{} cycles: spinning or not stepping",
        stats.cycles
    );
}

#[tokio::test(start_paused = true)]
async fn busy_polling_still_waits_for_every_agent_and_for_the_stall_timeout() {
    let (events, mut rx) = mpsc::unbounded_channel();
    let mut sim = SimLoop::new(
        ScriptedEngine::default(),
        LoopConfig {
            sync: true,
            real_time: false,
            stall_timeout: Some(STALL),
            busy_poll: Duration::from_millis(2),
            free_cycle_grace: crate::sim_loop::FREE_CYCLE_GRACE,
        },
    );
    let a = connect(&events, 1, ClientKind::Agent, 64);
    let b = connect(&events, 2, ClientKind::Agent, 64);
    warm_up(&mut sim, &events, &mut rx, &[&a, &b]).await;
    sim.wait_for_sync(&mut rx).await;
    // Both answers are in: the first opens the polling window, the second ends the wait at once.
    sim.step_and_send();
    send(&events, &a, b"(syn)");
    send(&events, &b, b"(syn)");
    let start = tokio::time::Instant::now();
    assert_eq!(sim.wait_for_sync(&mut rx).await, Flow::Continue);
    assert!(start.elapsed() < Duration::from_millis(1));
    // B falls silent: polling after A's reply gives up after its window (2 ms of real time),
    // then the loop sleeps and the stall timeout still holds.
    sim.step_and_send();
    send(&events, &a, b"(syn)");
    let start = tokio::time::Instant::now();
    assert_eq!(sim.wait_for_sync(&mut rx).await, Flow::Continue);
    let waited = start.elapsed();
    assert!(
        waited >= STALL && waited < STALL + Duration::from_millis(50),
        "{waited:?}"
    );
    assert!(sim.is_stalled(b.key) && !sim.is_stalled(a.key));
}

/// Sync mode as rcssserver3d: no stall timeout.
fn patient_sync_loop() -> SimLoop<ScriptedEngine> {
    SimLoop::new(
        ScriptedEngine::default(),
        LoopConfig {
            sync: true,
            real_time: false,
            stall_timeout: None,
            busy_poll: Duration::ZERO,
            free_cycle_grace: crate::sim_loop::FREE_CYCLE_GRACE,
        },
    )
}

#[tokio::test(start_paused = true)]
async fn without_a_stall_timeout_a_silent_agent_is_waited_for_20_s_and_no_cycle_is_lost() {
    let (events, mut rx) = mpsc::unbounded_channel();
    let mut sim = patient_sync_loop();
    let mut a = connect(&events, 1, ClientKind::Agent, 1024);
    let mut b = connect(&events, 2, ClientKind::Agent, 1024);
    warm_up(&mut sim, &events, &mut rx, &[&a, &b]).await;
    sim.wait_for_sync(&mut rx).await;
    sim.step_and_send();
    let cycle_before = sim.engine().cycle;

    // B thinks for 20 s (a learner's update): the simulation must not step without it.
    send(&events, &a, b"(syn)");
    let wait = tokio::time::timeout(Duration::from_secs(20), sim.wait_for_sync(&mut rx)).await;
    assert!(wait.is_err(), "stepped without the silent agent");
    assert_eq!(sim.engine().cycle, cycle_before, "simulated time passed");
    assert!(!sim.is_stalled(b.key));
    assert_eq!(sim.stats().stalls, 0);
    // Logged after 1 s and again every 10 s: at 1 s and 11 s.
    assert_eq!(sim.stats().wait_logs, 2, "{:?}", sim.stats());

    // B answers: the simulation goes on from the very cycle it paused at.
    send(&events, &b, b"(syn)");
    let done = tokio::time::timeout(Duration::from_millis(1), sim.wait_for_sync(&mut rx)).await;
    assert_eq!(done.ok(), Some(Flow::Continue));
    sim.step_and_send();
    assert_eq!(sim.engine().cycle, cycle_before + 1);
    // Every percept reached both agents, in order, one per cycle: none was skipped.
    for client in [&mut a, &mut b] {
        let mut times = Vec::new();
        while let Ok(message) = client.outbox.try_recv() {
            times.push(String::from_utf8_lossy(&message[4..]).into_owned());
        }
        let expected: Vec<String> = (1..=cycle_before + 1)
            .map(|c| format!("(time (now {:.2}))", c as f64 * 0.02))
            .collect();
        assert_eq!(times, expected);
    }
}

#[tokio::test(start_paused = true)]
async fn without_a_stall_timeout_an_agent_stuck_inside_a_frame_is_no_longer_waited_for() {
    let (events, mut rx) = mpsc::unbounded_channel();
    let mut sim = patient_sync_loop();
    let a = connect(&events, 1, ClientKind::Agent, 1024);
    let b = connect(&events, 2, ClientKind::Agent, 1024);
    warm_up(&mut sim, &events, &mut rx, &[&a, &b]).await;
    sim.wait_for_sync(&mut rx).await;
    sim.step_and_send();
    // B's reader reports a half-received frame (as the connection does after its timeout).
    send(&events, &a, b"(syn)");
    events
        .send(Event::StuckInFrame {
            key: b.key,
            have: 7,
        })
        .unwrap();
    let done = tokio::time::timeout(Duration::from_millis(1), sim.wait_for_sync(&mut rx)).await;
    assert_eq!(done.ok(), Some(Flow::Continue));
    assert!(sim.is_stalled(b.key));
    assert_eq!(sim.stats().stalls, 1);
    // Its next complete frame makes it waited for again.
    sim.step_and_send();
    send(&events, &b, b"(syn)");
    send(&events, &a, b"(syn)");
    sim.wait_for_sync(&mut rx).await;
    assert!(!sim.is_stalled(b.key));
}

/// Runs the loop with one agent answering every message at once until it has had `cycles`
/// messages; returns the (paused, so exact) time that took.
async fn time_for(sync: bool, real_time: bool, cycles: usize) -> Duration {
    let (events, rx) = mpsc::unbounded_channel();
    let sim = SimLoop::new(
        ScriptedEngine::default(),
        LoopConfig {
            sync,
            real_time,
            stall_timeout: None,
            busy_poll: Duration::ZERO,
            free_cycle_grace: crate::sim_loop::FREE_CYCLE_GRACE,
        },
    );
    let mut agent = connect(&events, 1, ClientKind::Agent, 1 << 16);
    let start = tokio::time::Instant::now();
    let feeder = {
        let events = events.clone();
        tokio::spawn(async move {
            for _ in 0..cycles {
                if agent.outbox.recv().await.is_none() {
                    return;
                }
                send(&events, &agent, b"(syn)");
            }
            events.send(Event::Shutdown).unwrap();
        })
    };
    let _ = sim.run(rx).await;
    feeder.await.unwrap();
    start.elapsed()
}

#[tokio::test(start_paused = true)]
async fn real_time_mode_paces_sync_mode_and_neither_mode_runs_free() {
    // enableRealTimeMode with agentSyncMode: the agent and the clock both wait: 20 ms a cycle.
    let paced = time_for(true, true, 100).await;
    assert!(
        paced >= Duration::from_millis(1960) && paced <= Duration::from_millis(2040),
        "{paced:?} for 100 cycles"
    );
    // Sync mode alone, and neither mode: no clock; as fast as the agent answers (at once here).
    for sync in [true, false] {
        let fast = time_for(sync, false, 100).await;
        assert!(
            fast < Duration::from_millis(100),
            "sync {sync}: {fast:?} for 100 cycles"
        );
    }
}

#[tokio::test(start_paused = true)]
async fn a_slow_agent_answering_its_first_message_with_init_alone_gets_its_next_message() {
    // FCPCodebase's agent: its first message, a slow first world update (300 ms), an (init)
    // without (syn), then it waits for a message. Had its free cycles run out meanwhile, it
    // would wait for a message while the server waits for its (syn).
    let (events, rx) = mpsc::unbounded_channel();
    let sim = patient_sync_loop();
    let mut agent = connect(&events, 1, ClientKind::Agent, 1024);
    let feeder = tokio::spawn(async move {
        agent.outbox.recv().await.unwrap();
        tokio::time::sleep(Duration::from_millis(300)).await;
        while agent.outbox.try_recv().is_ok() {}
        send(&events, &agent, b"(init (unum 1)(teamname A))");
        let next = tokio::time::timeout(Duration::from_secs(30), agent.outbox.recv()).await;
        events.send(Event::Shutdown).unwrap();
        next.is_ok_and(|m| m.is_some())
    });
    let _ = sim.run(rx).await;
    assert!(
        feeder.await.unwrap(),
        "deadlock: the agent waits for a message, the server for its (syn)"
    );
}
