//! `spark-agent trial` end to end: our demo agents (standing watchers) on a real spark-server,
//! the JSON summary's fields checked; and the bad inputs (an agent that dies at once, a server
//! that never listens) give a clear message and no panic.

use std::net::SocketAddr;
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use server::{Server, ServerConfig};
use soccer::{SimConfig, Simulation};

const EXE: &str = env!("CARGO_BIN_EXE_spark-agent");

/// spark-server's server in a thread of this test, sync mode, on free ports; stopped on drop.
struct TestServer {
    agents: SocketAddr,
    monitors: SocketAddr,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    thread: Option<JoinHandle<()>>,
}

impl TestServer {
    fn start() -> TestServer {
        let (addrs_tx, addrs_rx) = std::sync::mpsc::channel();
        let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
        let thread = std::thread::spawn(move || {
            let runtime = tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()
                .expect("runtime");
            runtime.block_on(async move {
                let config = ServerConfig {
                    agent_port: 0,
                    monitor_port: 0,
                    sync: true,
                    real_time: false,
                    stall_timeout: Some(Duration::from_secs(5)),
                    ..ServerConfig::default()
                };
                let server = Server::bind(config).await.expect("bind on free ports");
                addrs_tx
                    .send((server.agent_addr(), server.monitor_addr()))
                    .unwrap();
                let sim = Simulation::new(SimConfig {
                    seed: 42,
                    ..SimConfig::default()
                });
                let _ = server
                    .run(sim, async {
                        let _ = stop_rx.await;
                    })
                    .await;
            })
        });
        let (agents, monitors) = addrs_rx
            .recv_timeout(Duration::from_secs(10))
            .expect("server started");
        TestServer {
            agents,
            monitors,
            stop: Some(stop_tx),
            thread: Some(thread),
        }
    }

    fn connect(&self) -> String {
        format!(
            "{}:{}:{}",
            self.agents.ip(),
            self.agents.port(),
            self.monitors.port()
        )
    }
}

impl Drop for TestServer {
    fn drop(&mut self) {
        if let Some(stop) = self.stop.take() {
            let _ = stop.send(());
        }
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

/// A demo watcher of team `team`: it joins, stands at (-3, y) on its half and watches until stopped.
fn watcher(team: &str, y: f32) -> String {
    format!(
        "'{EXE}' demo --watch --host {{host}} --port {{port}} --monitor-port {{monitor_port}} \
         --team {team} --beam -3 {y} 0 --messages 1000000"
    )
}

fn trial(args: &[&str]) -> Output {
    static RUNS: AtomicUsize = AtomicUsize::new(0);
    let log_dir = std::env::temp_dir().join(format!(
        "trial-test-{}-{}",
        std::process::id(),
        RUNS.fetch_add(1, Ordering::Relaxed)
    ));
    let out = Command::new(EXE)
        .arg("trial")
        .args(["--log-dir", log_dir.to_str().unwrap()])
        .args(args)
        .output()
        .expect("run spark-agent trial");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    out
}

fn json(out: &Output) -> serde_json::Value {
    let stdout = String::from_utf8_lossy(&out.stdout);
    serde_json::from_str(&stdout).unwrap_or_else(|e| {
        panic!(
            "not JSON ({e}): {stdout}\nstderr: {}",
            String::from_utf8_lossy(&out.stderr)
        )
    })
}

fn check_standing_report(report: &serde_json::Value, robots: usize, seconds: f64) {
    assert_eq!(report["ending"]["reason"], "completed", "{report:#}");
    let s = &report["summary"];
    let game = s["game_seconds"].as_f64().unwrap();
    assert!(game >= seconds - 1e-6 && game < seconds + 0.1, "{game}");
    assert!(s["cycles_per_second"].as_f64().unwrap() > 0.0, "{s:#}");
    assert_eq!(s["cycles"].as_u64().unwrap(), (game / 0.02).round() as u64);
    let list = s["robots"].as_array().unwrap();
    assert_eq!(list.len(), robots, "every agent joined: {s:#}");
    for r in list {
        assert_eq!(r["orientation_seen"], true, "{r:#}");
        // A watcher stands still where it was beamed: no fall, no walk, no ball.
        assert_eq!(r["falls"], 0, "{r:#}");
        assert_eq!(r["ground_seconds"].as_f64().unwrap(), 0.0);
        assert!(r["distance"].as_f64().unwrap() < 0.1, "{r:#}");
    }
    assert!(s["first_contact"].is_null(), "{s:#}");
    assert_eq!(s["goals"].as_array().unwrap().len(), 0);
    assert_eq!(s["fouls"].as_array().unwrap().len(), 0);
}

#[test]
fn two_standing_demo_agents_on_a_running_server_stand_for_the_whole_trial() {
    let server = TestServer::start();
    let start = Instant::now();
    let out = trial(&[
        "--connect",
        &server.connect(),
        "--seconds",
        "3",
        "--json",
        "--agent",
        &watcher("Alpha", 0.0),
        "--agent",
        &watcher("Beta", 1.0),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report = json(&out);
    check_standing_report(&report, 2, 3.0);
    let mut teams: Vec<(&str, &str)> = report["summary"]["robots"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| (r["team"].as_str().unwrap(), r["side"].as_str().unwrap()))
        .collect();
    // The first team to join plays on the left; the agents start at once, so either may.
    teams.sort();
    assert!(
        teams == [("Alpha", "left"), ("Beta", "right")]
            || teams == [("Alpha", "right"), ("Beta", "left")],
        "{teams:?}"
    );
    assert!(report["server"].is_null(), "--connect starts no server");
    println!("trial took {:.1} s", start.elapsed().as_secs_f64());
}

/// Whether our server is beside spark-agent, where the trial looks for it (a workspace build puts
/// both there); says why a test skips, and fails with CI=true.
fn our_server_is_built() -> bool {
    let beside = std::path::Path::new(EXE).with_file_name("spark-server");
    if !beside.is_file() {
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "spark-server is not built beside spark-agent"
        );
        eprintln!(
            "skipped: {} not built (cargo build --release -p server)",
            beside.display()
        );
        return false;
    }
    true
}

#[test]
fn with_real_time_our_server_takes_at_least_20_ms_a_cycle() {
    if !our_server_is_built() {
        return;
    }
    let out = trial(&[
        "--seconds",
        "2",
        "--real-time",
        "--json",
        "--agent",
        &watcher("Delta", 0.0),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report = json(&out);
    check_standing_report(&report, 1, 2.0);
    let command = report["server"]["command"].as_str().unwrap();
    assert!(command.contains("--sync --real-time true"), "{command}");
    // A standing watcher alone makes hundreds of cycles a second in sync mode; real time holds
    // it to 50 (the frames' wall times are when the trial read them: a little slack).
    let rate = report["summary"]["cycles_per_second"].as_f64().unwrap();
    assert!(rate <= 55.0, "{rate} cycles/s in real time");
}

#[test]
fn with_our_server_by_default_the_text_report_names_the_robot() {
    if !our_server_is_built() {
        return;
    }
    let out = trial(&[
        "--seconds",
        "2",
        "--seed",
        "43",
        "--agent",
        &watcher("Gamma", 0.0),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("ending: completed"), "{stdout}");
    assert!(
        stdout.contains("robot left 1 (Gamma): 0 falls, 0.00 s on the ground"),
        "{stdout}"
    );
    assert!(stdout.contains("server log: "), "{stdout}");
}

#[test]
fn an_agent_that_dies_at_once_is_named_with_its_output() {
    let server = TestServer::start();
    let out = trial(&[
        "--connect",
        &server.connect(),
        "--agent",
        "echo no such robot >&2; exit 3",
    ]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("agent 1"), "{stderr}");
    assert!(stderr.contains("exit status: 3"), "{stderr}");
    assert!(stderr.contains("no such robot"), "{stderr}");
}

#[test]
fn a_server_that_never_listens_or_dies_is_reported_and_stopped() {
    let start = Instant::now();
    let out = trial(&[
        "--server",
        "sleep 30",
        "--server-timeout",
        "1",
        "--agent",
        "true",
    ]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("no server listened on the monitor port"),
        "{stderr}"
    );
    // The sleeping server was stopped, not waited for.
    assert!(
        start.elapsed() < Duration::from_secs(10),
        "{:?}",
        start.elapsed()
    );
    let out = trial(&[
        "--server",
        "echo broken config >&2; exit 2",
        "--agent",
        "true",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.contains("exited (exit status: 2) before opening its monitor port"),
        "{stderr}"
    );
    assert!(stderr.contains("broken config"), "{stderr}");
}
