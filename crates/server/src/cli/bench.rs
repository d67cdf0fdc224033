//! Speed measurements: the simulation stepped in-process (no sockets), and a TCP load driver for
//! sync mode that runs the server as a child process and measures its CPU time and memory.

use std::io::{BufRead, BufReader};
use std::net::{SocketAddr, TcpStream};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use sexp::{FrameReader, FrameWriter};
use soccer::{SimConfig, Simulation};

/// Where robot `i` of a benchmark is beamed: alternately on two teams of up to 11, rows 2 m apart
/// on the own half.
pub fn bench_beam(i: usize) -> (String, u8, [f32; 3]) {
    let team = if i.is_multiple_of(2) {
        "BenchLeft"
    } else {
        "BenchRight"
    };
    let k = i / 2;
    let x = -1.5 - 2.0 * (k / 4) as f32;
    let y = -6.0 + 4.0 * (k % 4) as f32;
    (team.to_string(), (k + 1) as u8, [x, y, 0.0])
}

/// The start-up message of benchmark robot `i` in reply to server message `k` (1-based).
pub fn bench_reply(i: usize, k: u64) -> String {
    let (team, unum, [x, y, rot]) = bench_beam(i);
    match k {
        1 => format!("(init (unum {unum})(teamname {team}))(syn)"),
        2 => format!("(beam {x} {y} {rot})(syn)"),
        _ => "(syn)".to_string(),
    }
}

/// The scene of benchmark robot `i`: type 0, except that a team's 8th to 11th robots are types 1
/// to 4 (the rules allow at most 7 robots of one type in a team, as rcssserver3d's).
pub fn bench_scene(i: usize) -> String {
    match i / 2 {
        k @ 7.. => format!("(scene rsg/agent/nao/nao_hetero.rsg {})", k - 6),
        _ => "(scene rsg/agent/nao/nao.rsg)".to_string(),
    }
}

/// Steps `agents` NAOs (type 0, see [`bench_scene`]; beamed apart) in-process for `cycles` cycles
/// after `warm_up` of untimed cycles; returns cycles/s.
pub fn in_process(agents: usize, cycles: u64, seed: u64, warm_up: Duration) -> f64 {
    let mut sim = Simulation::new(SimConfig {
        seed,
        ..SimConfig::default()
    });
    let ids: Vec<_> = (0..agents).map(|_| sim.connect_agent()).collect();
    for (i, id) in ids.iter().enumerate() {
        sim.push_agent_message(*id, bench_scene(i).as_bytes());
    }
    // Scene import, then init and beam as an agent would send them, then a short settle.
    for k in 1..=20u64 {
        sim.step();
        for (i, id) in ids.iter().enumerate() {
            sim.push_agent_message(*id, bench_reply(i, k).as_bytes());
        }
    }
    let mut step = || {
        for id in &ids {
            sim.push_agent_message(*id, b"(syn)");
        }
        sim.step();
    };
    let warming = Instant::now();
    while warming.elapsed() < warm_up {
        step();
    }
    let start = Instant::now();
    for _ in 0..cycles {
        step();
    }
    cycles as f64 / start.elapsed().as_secs_f64()
}

/// The measured window of a TCP run, as the timed agent sees it: it opens at the first message
/// after the warm-up (at least [`Window::MIN_WARM_UP_CYCLES`] cycles and the warm-up time: this
/// machine's CPUs run slower for a second or so after being idle, and a server just started has
/// cold caches) and closes `cycles` messages later. At each end it notes the time and the
/// server's CPU seconds.
struct Window {
    pid: u32,
    cycles: u64,
    warm_up: Duration,
    started: Instant,
    opened_at: Option<u64>,
    marks: Vec<(Instant, f64)>,
}

impl Window {
    const MIN_WARM_UP_CYCLES: u64 = 50;

    fn new(pid: u32, cycles: u64, warm_up: Duration) -> Self {
        Window {
            pid,
            cycles,
            warm_up,
            started: Instant::now(),
            opened_at: None,
            marks: Vec::new(),
        }
    }

    /// Called with the number of each message; false once the window has closed.
    fn on_message(&mut self, k: u64) -> bool {
        let mark = |pid| (Instant::now(), process_cpu_seconds(pid).unwrap_or(f64::NAN));
        match self.opened_at {
            None if k >= Self::MIN_WARM_UP_CYCLES && self.started.elapsed() >= self.warm_up => {
                self.opened_at = Some(k);
                self.marks.push(mark(self.pid));
                true
            }
            Some(open) if k >= open + self.cycles => {
                self.marks.push(mark(self.pid));
                false
            }
            _ => true,
        }
    }
}

/// The loopback limit: round trips per second of a 2 KB message answered with 5 bytes between two
/// threads over TCP (what a sync-mode cycle costs with a server that does no work at all).
pub fn loopback_round_trips(count: u64) -> anyhow::Result<f64> {
    use std::io::{Read, Write};
    let listener = std::net::TcpListener::bind("127.0.0.1:0")?;
    let addr = listener.local_addr()?;
    let echo = std::thread::spawn(move || -> std::io::Result<()> {
        let (mut stream, _) = listener.accept()?;
        stream.set_nodelay(true)?;
        let mut message = vec![0u8; 2048];
        for _ in 0..count {
            stream.read_exact(&mut message)?;
            stream.write_all(b"(syn)")?;
        }
        Ok(())
    });
    let mut stream = TcpStream::connect(addr)?;
    stream.set_nodelay(true)?;
    let message = vec![b'x'; 2048];
    let mut reply = [0u8; 5];
    let start = Instant::now();
    for _ in 0..count {
        stream.write_all(&message)?;
        stream.read_exact(&mut reply)?;
    }
    let rate = count as f64 / start.elapsed().as_secs_f64();
    echo.join()
        .map_err(|_| anyhow::anyhow!("echo thread panicked"))??;
    Ok(rate)
}

/// Result of a TCP load run.
#[derive(Clone, Copy, Debug)]
pub struct TcpBench {
    /// Cycles per second over the measured window.
    pub cycles_per_s: f64,
    /// The server process's CPU time per cycle, milliseconds (user + system).
    pub server_cpu_ms_per_cycle: f64,
    /// The server's resident memory at the end, MiB.
    pub server_rss_mib: f64,
    /// The server's peak resident memory, MiB.
    pub server_peak_rss_mib: f64,
}

/// How the load agents of a TCP run are driven.
#[derive(Copy, Clone, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Driver {
    /// One thread per agent with blocking sockets: every message wakes its own thread, as with
    /// separate agent processes.
    Threads,
    /// All agents on one thread with non-blocking sockets (epoll): one wake-up serves every
    /// agent whose message has arrived.
    OneThread,
}

/// Runs `spark-server --sync` (the binary at `server_exe`) on free ports, connects `agents`
/// load agents that answer every message with `(syn)` at once, and measures `cycles` cycles after
/// a warm-up of at least 50 cycles and `warm_up` (see [`Window`]).
///
/// `server_args` are passed on to the server (e.g. `--busy-poll-us 100`).
pub fn tcp(
    server_exe: &Path,
    server_args: &[String],
    agents: usize,
    cycles: u64,
    driver: Driver,
    warm_up: Duration,
) -> anyhow::Result<TcpBench> {
    let mut child = Command::new(server_exe)
        .args(["--sync", "--agent-port", "0", "--server-port", "0"])
        .args(server_args)
        .env("RUST_LOG", "warn")
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .with_context(|| format!("starting {}", server_exe.display()))?;
    let result = drive_server(&mut child, agents, cycles, driver, warm_up);
    let _ = child.kill();
    let _ = child.wait();
    result
}

/// Reads the server's `listening` line from its stdout: the agent port's address.
pub fn read_listening_line(child: &mut Child) -> anyhow::Result<(SocketAddr, SocketAddr)> {
    let stdout = child.stdout.take().context("server stdout")?;
    let mut line = String::new();
    BufReader::new(stdout).read_line(&mut line)?;
    parse_listening_line(&line).with_context(|| format!("unexpected server output {line:?}"))
}

/// Parses `spark-server listening agents=ADDR monitors=ADDR ...`.
pub fn parse_listening_line(line: &str) -> Option<(SocketAddr, SocketAddr)> {
    let field = |name: &str| {
        line.split_whitespace()
            .find_map(|w| w.strip_prefix(name))
            .and_then(|a| a.parse().ok())
    };
    Some((field("agents=")?, field("monitors=")?))
}

/// Connects the load agents to the started server through `driver`, then measures the window.
fn drive_server(
    child: &mut Child,
    agents: usize,
    cycles: u64,
    driver: Driver,
    warm_up: Duration,
) -> anyhow::Result<TcpBench> {
    let (agent_addr, _) = read_listening_line(child)?;
    let mut window = Window::new(child.id(), cycles, warm_up);
    let (rss, peak) = match driver {
        Driver::Threads => drive(child, agent_addr, agents, &mut window)?,
        Driver::OneThread => drive_one_thread(child.id(), agent_addr, agents, &mut window)?,
    };
    measured(&window.marks, cycles, rss, peak)
}

/// [`Driver::Threads`]: a thread per load agent. Returns the server's memory (resident, peak;
/// MiB) while every agent is still connected.
fn drive(
    child: &mut Child,
    agent_addr: SocketAddr,
    agents: usize,
    window: &mut Window,
) -> anyhow::Result<(f64, f64)> {
    let pid = child.id();
    let stop = Arc::new(AtomicBool::new(false));
    let mut load = Vec::new();
    for i in 1..agents {
        let stop = stop.clone();
        load.push(std::thread::spawn(move || {
            load_agent(agent_addr, i, &stop, |_, _| true)
        }));
    }
    // Agent 0 keeps time: it sees every cycle, as every agent does in sync mode.
    let timed = load_agent(agent_addr, 0, &stop, |k, _| window.on_message(k));
    stop.store(true, Ordering::Relaxed);
    let memory = process_memory_mib(pid).unwrap_or((f64::NAN, f64::NAN));
    timed?;
    // The load agents end when the server closes their connections.
    let _ = child.kill();
    for handle in load {
        let _ = handle.join();
    }
    Ok(memory)
}

/// The figures of a run from the timed agent's two marks (time, server CPU seconds).
fn measured(
    marks: &[(Instant, f64)],
    cycles: u64,
    rss: f64,
    peak: f64,
) -> anyhow::Result<TcpBench> {
    let [(t0, cpu0), (t1, cpu1)] = marks[..] else {
        bail!("the timed agent did not reach the end of the run");
    };
    let wall = (t1 - t0).as_secs_f64();
    Ok(TcpBench {
        cycles_per_s: cycles as f64 / wall,
        server_cpu_ms_per_cycle: (cpu1 - cpu0) * 1e3 / cycles as f64,
        server_rss_mib: rss,
        server_peak_rss_mib: peak,
    })
}

/// [`Driver::OneThread`]: every load agent a task of one single-threaded tokio runtime. Returns
/// the server's memory as [`drive`] does.
fn drive_one_thread(
    pid: u32,
    agent_addr: SocketAddr,
    agents: usize,
    window: &mut Window,
) -> anyhow::Result<(f64, f64)> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("starting the load driver's runtime")?;
    runtime.block_on(async {
        for i in 1..agents {
            tokio::spawn(async move {
                if let Err(e) = async_load_agent(agent_addr, i, |_| true).await {
                    tracing::debug!("load agent {i}: {e:#}");
                }
            });
        }
        async_load_agent(agent_addr, 0, |k| window.on_message(k)).await
    })?;
    let memory = process_memory_mib(pid).unwrap_or((f64::NAN, f64::NAN));
    // Dropping the runtime drops the other agents' connections.
    drop(runtime);
    Ok(memory)
}

/// One load agent as a task: scene, init, beam, then `(syn)` in reply to every message at once,
/// until `on_message` (given each message's number) says stop or the server closes.
async fn async_load_agent(
    addr: SocketAddr,
    i: usize,
    mut on_message: impl FnMut(u64) -> bool,
) -> anyhow::Result<()> {
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    use tokio_util::codec::Decoder;
    let mut stream = tokio::net::TcpStream::connect(addr)
        .await
        .with_context(|| format!("connecting to {addr}"))?;
    stream.set_nodelay(true)?;
    let mut codec = sexp::FrameCodec::new();
    let mut buf = bytes::BytesMut::with_capacity(16 * 1024);
    let mut out = Vec::new();
    sexp::framing::encode_frame(bench_scene(i).as_bytes(), &mut out)?;
    stream.write_all(&out).await?;
    let syn = {
        let mut syn = Vec::new();
        sexp::framing::encode_frame(b"(syn)", &mut syn)?;
        syn
    };
    let mut k = 0;
    loop {
        let Some(_message) = codec.decode(&mut buf)? else {
            let read = tokio::time::timeout(Duration::from_secs(10), stream.read_buf(&mut buf))
                .await
                .context("no message for 10 s")??;
            if read == 0 {
                bail!("load agent {i}: the server closed after {k} messages");
            }
            continue;
        };
        k += 1;
        if !on_message(k) {
            return Ok(());
        }
        if k <= 2 {
            out.clear();
            sexp::framing::encode_frame(bench_reply(i, k).as_bytes(), &mut out)?;
            stream.write_all(&out).await?;
        } else {
            stream.write_all(&syn).await?;
        }
    }
}

/// One load agent: scene, init, beam, then `(syn)` in reply to every message at once, until
/// `on_message` (given each message's number) says stop or `stop` is set; the server closing
/// first is an error.
fn load_agent(
    addr: SocketAddr,
    i: usize,
    stop: &AtomicBool,
    mut on_message: impl FnMut(u64, &[u8]) -> bool,
) -> anyhow::Result<()> {
    let stream = TcpStream::connect(addr).with_context(|| format!("connecting to {addr}"))?;
    stream.set_nodelay(true)?;
    stream.set_read_timeout(Some(Duration::from_secs(10)))?;
    let mut writer = FrameWriter::new(stream.try_clone()?);
    let mut reader = FrameReader::new(stream);
    writer.write_frame(bench_scene(i).as_bytes())?;
    let mut k = 0;
    while !stop.load(Ordering::Relaxed) {
        let Ok(Some(message)) = reader.read_frame() else {
            bail!("load agent {i}: no more messages after {k}");
        };
        k += 1;
        if !on_message(k, message) {
            return Ok(());
        }
        let reply = if k <= 2 {
            bench_reply(i, k)
        } else {
            String::new()
        };
        writer.write_frame(if k <= 2 { reply.as_bytes() } else { b"(syn)" })?;
    }
    Ok(())
}

/// User plus system CPU seconds of a process (Linux `/proc`; clock ticks of 100 Hz).
pub fn process_cpu_seconds(pid: u32) -> Option<f64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // Fields after the command name (which may contain spaces) start at state (field 3).
    let rest = &stat[stat.rfind(')')? + 2..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let utime: f64 = fields.get(11)?.parse().ok()?;
    let stime: f64 = fields.get(12)?.parse().ok()?;
    Some((utime + stime) / 100.0)
}

/// Resident and peak resident memory of a process in MiB (Linux `/proc`).
pub fn process_memory_mib(pid: u32) -> Option<(f64, f64)> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let kib = |key: &str| -> Option<f64> {
        let line = status.lines().find(|l| l.starts_with(key))?;
        line.split_whitespace().nth(1)?.parse().ok()
    };
    Some((kib("VmRSS:")? / 1024.0, kib("VmHWM:")? / 1024.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bench_robots_are_apart_and_on_two_teams() {
        let spots: Vec<_> = (0..22).map(bench_beam).collect();
        for (i, a) in spots.iter().enumerate() {
            for b in &spots[i + 1..] {
                if a.0 == b.0 {
                    let d = ((a.2[0] - b.2[0]).powi(2) + (a.2[1] - b.2[1]).powi(2)).sqrt();
                    assert!(d >= 2.0, "{a:?} {b:?}");
                    assert_ne!(a.1, b.1);
                }
            }
        }
        assert_eq!(spots.iter().filter(|s| s.0 == "BenchLeft").count(), 11);
        let hetero = (0..22)
            .filter(|i| bench_scene(*i).contains("hetero"))
            .count();
        assert_eq!(hetero, 8);
    }

    #[test]
    fn the_window_opens_after_the_warm_up_and_spans_the_cycles() {
        let pid = std::process::id();
        let mut window = Window::new(pid, 100, Duration::ZERO);
        let last = (1..).find(|&k| !window.on_message(k)).unwrap();
        assert_eq!(last, Window::MIN_WARM_UP_CYCLES + 100);
        assert_eq!(window.marks.len(), 2);
        // A warm-up time not yet over keeps the window shut, however many cycles pass.
        let mut waiting = Window::new(pid, 10, Duration::from_secs(3600));
        assert!((1..10_000).all(|k| waiting.on_message(k)));
        assert!(waiting.marks.is_empty());
    }

    #[test]
    fn parses_the_listening_line() {
        let (a, m) = parse_listening_line(
            "spark-server listening agents=127.0.0.1:3100 monitors=127.0.0.1:3200 mode=sync\n",
        )
        .unwrap();
        assert_eq!(a.port(), 3100);
        assert_eq!(m.port(), 3200);
        assert!(parse_listening_line("hello").is_none());
    }

    #[test]
    fn reads_this_process_cpu_and_memory() {
        let pid = std::process::id();
        assert!(process_cpu_seconds(pid).is_some_and(|s| s >= 0.0));
        assert!(process_memory_mib(pid).is_some_and(|(rss, peak)| rss > 0.0 && peak >= rss));
    }
}
