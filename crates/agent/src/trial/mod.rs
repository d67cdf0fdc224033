//! `spark-agent trial`: run agents on a server, set PlayOn once their robots stand, watch the
//! monitor stream for a number of game seconds and report what happened (first ball contact,
//! goals, falls and time on the ground, fouls, distance walked, cycles per second).
//!
//! - [`process`]: the server and the agents as shell commands in process groups of their own,
//!   stopped at the end, on Ctrl-C, or when one of them fails.
//! - [`watch`]: a monitor message as a [`watch::Frame`] (the viewer's scene parser underneath).
//! - [`summary`]: the summary's rules, frame by frame.
//! - [`output`]: the report as text or JSON.

pub mod output;
pub mod process;
pub mod summary;
pub mod watch;

use std::net::TcpListener;
use std::path::PathBuf;
use std::sync::mpsc::{Receiver, RecvTimeoutError, channel};
use std::time::{Duration, Instant};

use anyhow::{Context, bail};

use crate::trainer::Trainer;
use output::{Ending, Launch, Report};
use process::{Interrupt, Launched, Ports, substitute};
use summary::{RISE_UP_Z, Tracker};
use watch::{Frame, Watcher};

/// Which server the trial plays on.
#[derive(Clone, Debug, PartialEq)]
pub enum ServerChoice {
    /// Our spark-server (beside this executable, else on `PATH`) in sync mode on free ports.
    Ours {
        /// Also in real time: a cycle takes at least 20 ms.
        real_time: bool,
    },
    /// Any command (run with `sh -c`; `{port}`, `{monitor_port}`, `{seed}`, `{host}` replaced by
    /// free ports on 127.0.0.1 and the seed).
    Command(String),
    /// A server already running there; none is started.
    Connect(Ports),
}

/// How to run a trial.
#[derive(Clone, Debug)]
pub struct TrialOptions {
    /// Agent commands (run with `sh -c`, placeholders as for the server, and the environment
    /// variables `SPARK_HOST`, `SPARK_PORT`, `SPARK_MONITOR_PORT`).
    pub agents: Vec<String>,
    /// Game seconds to watch after kick-off.
    pub seconds: f64,
    /// The server.
    pub server: ServerChoice,
    /// The server's seed (`--seed` of ours, `{seed}` of a command).
    pub seed: u64,
    /// Robots that must stand before PlayOn (default: one per agent, at least one).
    pub robots: Option<usize>,
    /// Where the logs go (default: a new folder in the temporary directory).
    pub log_dir: Option<PathBuf>,
    /// How long the server may take to open its monitor port.
    pub server_timeout: Duration,
    /// How long the robots may take to join and stand.
    pub stand_timeout: Duration,
    /// How long the game clock may stand still after kick-off before the trial gives up.
    pub stall_timeout: Duration,
}

/// Consecutive monitor messages in which every robot must be upright before PlayOn (with the
/// default monitor step of two cycles: 2 s of simulation).
pub const STAND_MESSAGES: u64 = 50;

/// Runs a trial. Errors before kick-off (the server never listens, an agent fails, the robots do
/// not stand) are errors; whatever ends it after kick-off is the report's [`Ending`].
pub fn run(options: &TrialOptions, interrupt: &Interrupt) -> anyhow::Result<Report> {
    let log_dir = match &options.log_dir {
        Some(dir) => dir.clone(),
        None => std::env::temp_dir().join(format!("spark-trial-{}", std::process::id())),
    };
    std::fs::create_dir_all(&log_dir)
        .with_context(|| format!("creating the log folder {}", log_dir.display()))?;
    let (ports, server_command) = match &options.server {
        ServerChoice::Connect(ports) => (ports.clone(), None),
        ServerChoice::Command(template) => on_free_ports(template, options.seed)?,
        ServerChoice::Ours { real_time } => on_free_ports(&our_server(*real_time), options.seed)?,
    };
    let mut server = match &server_command {
        Some(command) => Some(Launched::spawn(
            "server",
            command,
            &log_dir.join("server.log"),
            &[],
        )?),
        None => None,
    };
    let (mut trainer, rx) = connect_monitor(&ports, server.as_mut(), options, interrupt)?;
    let env = [
        ("SPARK_HOST", ports.host.clone()),
        ("SPARK_PORT", ports.agent.to_string()),
        ("SPARK_MONITOR_PORT", ports.monitor.to_string()),
    ];
    let mut agents = Vec::new();
    for (i, command) in options.agents.iter().enumerate() {
        let command = substitute(command, &ports, options.seed);
        let log = log_dir.join(format!("agent-{}.log", i + 1));
        agents.push(Launched::spawn(
            &format!("agent {}", i + 1),
            &command,
            &log,
            &env,
        )?);
    }
    let expected = options.robots.unwrap_or(options.agents.len()).max(1);
    let mut watcher = Watcher::new();
    let mut tracker = Tracker::new();
    let wall0 = Instant::now();
    let stand_deadline = wall0 + options.stand_timeout;
    let mut upright_run = 0u64;
    let mut play_on_sent = false;
    let mut last_frame = Frame::default();
    let mut progress = (Instant::now(), f64::NEG_INFINITY);
    let ending = loop {
        if interrupt.is_set() {
            break Ending::Interrupted;
        }
        if let Some(failed) = failed_agent(&mut agents) {
            if !tracker.started() {
                bail!("{failed}");
            }
            break Ending::AgentFailed(failed);
        }
        if let Some(s) = server.as_mut()
            && let Some(status) = s.exited()
        {
            let detail = format!(
                "the server exited ({status}); last lines of {}:\n{}",
                s.log.display(),
                s.log_tail(10)
            );
            if !tracker.started() {
                bail!("{detail}");
            }
            break Ending::ServerGone(detail);
        }
        match rx.recv_timeout(Duration::from_millis(100)) {
            Ok(message) => {
                if let Some(frame) = watcher.apply(&message) {
                    tracker.observe(&frame, wall0.elapsed().as_secs_f64());
                    if frame.time > progress.1 {
                        progress = (Instant::now(), frame.time);
                    }
                    if !tracker.started() && !play_on_sent {
                        upright_run = if all_upright(&frame, expected) {
                            upright_run + 1
                        } else {
                            0
                        };
                        if upright_run >= STAND_MESSAGES {
                            tracing::info!(robots = frame.robots.len(), "the robots stand: PlayOn");
                            trainer
                                .play_mode("PlayOn")
                                .context("sending PlayOn on the monitor port")?;
                            play_on_sent = true;
                        }
                    }
                    last_frame = frame;
                    if tracker.started() && tracker.elapsed() >= options.seconds - 1e-9 {
                        break Ending::Completed;
                    }
                }
            }
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => {
                let detail = "the monitor stream closed".to_string();
                if !tracker.started() {
                    bail!("{detail} before kick-off");
                }
                break Ending::ServerGone(detail);
            }
        }
        if !tracker.started() && Instant::now() > stand_deadline {
            bail!(
                "the robots did not stand within {} s: {} of {expected} robots joined{}",
                options.stand_timeout.as_secs(),
                last_frame.robots.len(),
                robot_list(&last_frame)
            );
        }
        if tracker.started() && progress.0.elapsed() > options.stall_timeout {
            break Ending::Stalled(format!(
                "the game clock stood still at {:.2} s for {} s",
                progress.1,
                options.stall_timeout.as_secs()
            ));
        }
    };
    // Agents first, so none of them sees its server vanish and logs a spurious failure.
    for a in agents.iter_mut() {
        a.stop();
    }
    if let Some(s) = server.as_mut() {
        s.stop();
    }
    let launch = |p: &mut Launched| Launch {
        command: p.command.clone(),
        log: p.log.display().to_string(),
        exit: p.exited().map(|s| s.to_string()),
    };
    Ok(Report {
        ending,
        seed: server.is_some().then_some(options.seed),
        server: server.as_mut().map(launch),
        agents: agents.iter_mut().map(launch).collect(),
        summary: tracker.summary(),
    })
}

/// The command line of our server: spark-server beside this executable, else on `PATH`, in sync
/// mode and, if asked, real time.
fn our_server(real_time: bool) -> String {
    let beside = std::env::current_exe()
        .ok()
        .and_then(|exe| exe.parent().map(|d| d.join("spark-server")))
        .filter(|p| p.is_file());
    let program = match beside {
        Some(path) => format!("'{}'", path.display().to_string().replace('\'', r"'\''")),
        None => "spark-server".to_string(),
    };
    format!(
        "{program} --sync --real-time {real_time} --seed {{seed}} --agent-port {{port}} --server-port {{monitor_port}}"
    )
}

/// Free ports on 127.0.0.1 and the server command `template` for them and `seed`.
fn on_free_ports(template: &str, seed: u64) -> anyhow::Result<(Ports, Option<String>)> {
    let ports = Ports {
        host: "127.0.0.1".into(),
        agent: free_port()?,
        monitor: free_port()?,
    };
    let command = substitute(template, &ports, seed);
    Ok((ports, Some(command)))
}

/// A port free on 127.0.0.1 now (the system's pick for port 0).
fn free_port() -> anyhow::Result<u16> {
    let listener = TcpListener::bind("127.0.0.1:0").context("looking for a free port")?;
    Ok(listener.local_addr()?.port())
}

/// Connects the trainer to the monitor port, retrying until the server listens; every monitor
/// message arrives on the receiver.
fn connect_monitor(
    ports: &Ports,
    mut server: Option<&mut Launched>,
    options: &TrialOptions,
    interrupt: &Interrupt,
) -> anyhow::Result<(Trainer, Receiver<Vec<u8>>)> {
    let start = Instant::now();
    loop {
        let (tx, rx) = channel();
        let observe = move |message: &[u8]| {
            let _ = tx.send(message.to_vec());
        };
        match Trainer::connect_observing(&ports.host, ports.monitor, observe) {
            Ok(trainer) => return Ok((trainer, rx)),
            Err(error) => {
                if interrupt.is_set() {
                    bail!("interrupted while waiting for the server");
                }
                if let Some(s) = server.as_deref_mut()
                    && let Some(status) = s.exited()
                {
                    bail!(
                        "the server `{}` exited ({status}) before opening its monitor port {}; last lines of {}:\n{}",
                        s.command,
                        ports.monitor,
                        s.log.display(),
                        s.log_tail(10)
                    );
                }
                if start.elapsed() > options.server_timeout {
                    let log = server.as_deref().map_or(String::new(), |s| {
                        format!("; last lines of {}:\n{}", s.log.display(), s.log_tail(10))
                    });
                    bail!(
                        "no server listened on the monitor port {}:{} within {} s ({error}){log}",
                        ports.host,
                        ports.monitor,
                        options.server_timeout.as_secs()
                    );
                }
                std::thread::sleep(Duration::from_millis(100));
            }
        }
    }
}

/// A message for the first agent that exited with a failure, if any.
fn failed_agent(agents: &mut [Launched]) -> Option<String> {
    agents.iter_mut().find_map(|a| {
        let status = a.exited()?;
        (!status.success()).then(|| {
            format!(
                "{} `{}` exited ({status}); last lines of {}:\n{}",
                a.label,
                a.command,
                a.log.display(),
                a.log_tail(10)
            )
        })
    })
}

/// Whether at least `expected` robots are in the frame and all of them upright.
fn all_upright(frame: &Frame, expected: usize) -> bool {
    frame.robots.len() >= expected
        && frame
            .robots
            .iter()
            .all(|r| r.up_z.is_some_and(|u| u > RISE_UP_Z))
}

fn robot_list(frame: &Frame) -> String {
    if frame.robots.is_empty() {
        return String::new();
    }
    let list: Vec<String> = frame
        .robots
        .iter()
        .map(|r| {
            format!(
                "{} {} up_z={}",
                r.id.side.name(),
                r.id.unum,
                r.up_z.map_or("?".into(), |u| format!("{u:.2}"))
            )
        })
        .collect();
    format!(" ({}; upright means up_z > {RISE_UP_Z})", list.join(", "))
}
