//! The server as a whole: configuration, the bound ports, and the run that ties the accept loops,
//! the connection tasks and the simulation task together.

use std::future::Future;
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::sync::Arc;
use std::sync::atomic::AtomicU64;
use std::time::Duration;

use tokio::net::TcpListener;
use tokio::sync::mpsc;

use crate::connection::ConnectionLimits;
use crate::engine::Engine;
use crate::event::{ClientKind, Event};
use crate::listener::{self, BindError};
use crate::sim_loop::{LoopConfig, LoopStats, SimLoop};

/// The default of [`ServerConfig::busy_poll`] (and of `--busy-poll-us`).
pub const DEFAULT_BUSY_POLL: Duration = Duration::from_micros(100);

/// Everything the network front needs to know (the game's own settings live in `soccer`).
#[derive(Clone, Debug)]
pub struct ServerConfig {
    /// The address both ports listen on.
    pub bind: IpAddr,
    /// The agent port (rcssserver3d: 3100). 0 picks a free port.
    pub agent_port: u16,
    /// The monitor port (rcssserver3d: 3200). 0 picks a free port.
    pub monitor_port: u16,
    /// Sync mode (step when every agent has sent `(syn)`).
    pub sync: bool,
    /// Real-time mode: a cycle takes at least 20 ms (see [`LoopConfig::real_time`]).
    pub real_time: bool,
    /// Sync mode: an agent that does not sync for this long is no longer waited for, and an
    /// agent that reads nothing for this long while messages wait is disconnected; `None` (the
    /// default, as the original): agents are waited for while connected, and kept.
    pub stall_timeout: Option<Duration>,
    /// Largest accepted frame payload in bytes.
    pub max_frame: usize,
    /// Sync mode: how long after the first reply of a cycle the simulation task polls for the
    /// others before it sleeps (see [`LoopConfig::busy_poll`]).
    pub busy_poll: Duration,
    /// Sync mode: how long an agent in its free cycles may take to answer before a step goes on
    /// without its reply (see [`LoopConfig::free_cycle_grace`]). Replays that must land every
    /// reply in the recorded cycle, whatever the machine's load, give it more time.
    pub free_cycle_grace: Duration,
}

impl Default for ServerConfig {
    fn default() -> Self {
        ServerConfig {
            bind: IpAddr::V4(Ipv4Addr::LOCALHOST),
            agent_port: 3100,
            monitor_port: 3200,
            sync: false,
            real_time: true,
            stall_timeout: None,
            max_frame: sexp::DEFAULT_MAX_FRAME,
            busy_poll: DEFAULT_BUSY_POLL,
            free_cycle_grace: crate::sim_loop::FREE_CYCLE_GRACE,
        }
    }
}

/// A server with both ports open, ready to [`run`](Server::run).
#[derive(Debug)]
pub struct Server {
    config: ServerConfig,
    agents: TcpListener,
    monitors: TcpListener,
}

impl Server {
    /// Opens both ports.
    pub async fn bind(config: ServerConfig) -> Result<Server, BindError> {
        let agent_addr = SocketAddr::new(config.bind, config.agent_port);
        let monitor_addr = SocketAddr::new(config.bind, config.monitor_port);
        let agents = listener::bind(agent_addr, ClientKind::Agent, "--agent-port").await?;
        let monitors = listener::bind(monitor_addr, ClientKind::Monitor, "--server-port").await?;
        Ok(Server {
            config,
            agents,
            monitors,
        })
    }

    /// The address agents connect to (the real port when 0 was asked for).
    pub fn agent_addr(&self) -> SocketAddr {
        self.agents
            .local_addr()
            .unwrap_or_else(|_| SocketAddr::new(self.config.bind, self.config.agent_port))
    }

    /// The address monitors and trainers connect to.
    pub fn monitor_addr(&self) -> SocketAddr {
        self.monitors
            .local_addr()
            .unwrap_or_else(|_| SocketAddr::new(self.config.bind, self.config.monitor_port))
    }

    /// Serves `engine` until `shutdown` completes or a trainer sends `(killsim)`; returns the
    /// engine and the loop's counters.
    ///
    /// The simulation loop runs as a task of its own (not as the future this returns): a
    /// connection task waking it then only queues it on the runtime, where waking the future a
    /// runtime's `block_on` polls costs an extra poll of the sockets every cycle.
    pub async fn run<E: Engine + Send + 'static>(
        self,
        engine: E,
        shutdown: impl Future<Output = ()> + Send + 'static,
    ) -> (E, LoopStats) {
        let (events_tx, events_rx) = mpsc::unbounded_channel();
        let agent_limits = ConnectionLimits {
            max_frame: self.config.max_frame,
            write_timeout: self.config.stall_timeout,
            stuck_frame_timeout: self
                .config
                .stall_timeout
                .unwrap_or(crate::connection::STUCK_FRAME_TIMEOUT),
        };
        // Monitors are never closed for not reading: tools open the port only to send
        // trainer commands (the original drops their messages and keeps them).
        let monitor_limits = ConnectionLimits {
            write_timeout: None,
            ..agent_limits
        };
        let next_key = Arc::new(AtomicU64::new(1));
        let accept_agents = tokio::spawn(listener::accept_loop(
            self.agents,
            ClientKind::Agent,
            agent_limits,
            next_key.clone(),
            events_tx.clone(),
        ));
        let accept_monitors = tokio::spawn(listener::accept_loop(
            self.monitors,
            ClientKind::Monitor,
            monitor_limits,
            next_key,
            events_tx.clone(),
        ));
        let watcher = tokio::spawn(async move {
            shutdown.await;
            let _ = events_tx.send(Event::Shutdown);
        });
        let sim = SimLoop::new(
            engine,
            LoopConfig {
                sync: self.config.sync,
                real_time: self.config.real_time,
                stall_timeout: self.config.stall_timeout,
                busy_poll: self.config.busy_poll,
                free_cycle_grace: self.config.free_cycle_grace,
            },
        );
        let result = match tokio::spawn(sim.run(events_rx)).await {
            Ok(result) => result,
            Err(e) if e.is_panic() => std::panic::resume_unwind(e.into_panic()),
            Err(e) => panic!("the simulation task was cancelled: {e}"),
        };
        accept_agents.abort();
        accept_monitors.abort();
        watcher.abort();
        result
    }
}
