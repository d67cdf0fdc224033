//! `spark-agent`: client tools for SimSpark-compatible servers.

use anyhow::Context;
use clap::{Parser, Subcommand};

use agent::demo::{self, DemoOptions, KICKER_BEAM, Role};

/// Client tools for a SimSpark-compatible soccer server (spark-server or rcssserver3d).
#[derive(Parser, Debug)]
#[command(version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Join a game, stand, and play the scripted kick of the A4 scenario (or only watch).
    ///
    /// The kicker sets PlayOn and places the ball at (0, -0.05) with trainer commands on the
    /// monitor port, then kicks it with its right foot; it reports how far the ball went, from its
    /// own vision. Use --watch for a second robot that only stands and reports the ball.
    Demo {
        /// Server host.
        #[arg(long, default_value = "127.0.0.1")]
        host: String,
        /// Agent port of the server.
        #[arg(long, default_value_t = 3100)]
        port: u16,
        /// Monitor port of the server (trainer commands).
        #[arg(long, default_value_t = 3200)]
        monitor_port: u16,
        /// Team name.
        #[arg(long, default_value = "sparkrl")]
        team: String,
        /// Uniform number (0: the lowest free one).
        #[arg(long, default_value_t = 0)]
        unum: u8,
        /// NAO robot type, 0..4 (the A4 kick uses type 4).
        #[arg(long = "type", default_value_t = 4, value_parser = clap::value_parser!(u8).range(0..=4))]
        robot_type: u8,
        /// Only stand and watch the ball (start watchers before the kicker: the kicker sets
        /// PlayOn, and the watcher runs until --messages after it); no trainer commands.
        #[arg(long)]
        watch: bool,
        /// Beam position X Y and rotation (degrees), own-half coordinates.
        #[arg(long, num_args = 3, value_names = ["X", "Y", "ROT"], allow_negative_numbers = true)]
        beam: Option<Vec<f32>>,
        /// Server messages to run for, 50 a second of game (a watcher counts from PlayOn).
        #[arg(long, default_value_t = 400)]
        messages: u64,
    },
    /// Train the kick student with PPO (preset ppo2): parallel kick episodes, one learner.
    ///
    /// Writes DIR/kick.ckpt (with the observation normaliser), DIR/train.csv (one line per
    /// iteration), DIR/settings.toml and DIR/ppo.toml. The last line printed is
    /// `DONE train-kick episodes=E env_steps=S steps_per_s=X mean_reward_last_1000=R`.
    TrainKick(TrainKickArgs),
    /// Evaluate a trained kick: K repetitions of every cell of a grid, deterministic policy.
    ///
    /// Writes the per-cell CSV and a heatmap PNG next to --out; the last line is
    /// `quality=Q cells=C reps=K` (Q: the unweighted mean over cells of the mean reward).
    EvalKick(EvalKickArgs),
    /// Play one learned kick against a running server (sync mode), to watch in a monitor.
    ///
    /// The robot (type 4) joins, stands at the spot of the settings' `beam`, the trainer places
    /// the ball in front of its right foot, and the policy kicks; prints where the ball will rest.
    Kick(KickArgs),
    /// Run agents on a server and report how they play: first ball contact, goals, falls, time
    /// on the ground, fouls, distance walked, cycles per second.
    ///
    /// Starts the server (ours by default: spark-server in sync mode with --seed, on free ports;
    /// or --server CMD; or none with --connect), then each --agent command. Once every robot has
    /// joined and stood upright for 50 monitor messages it sets PlayOn, watches --seconds of game
    /// time on the monitor port, stops the agents and the server (their process groups; also on
    /// Ctrl-C or when one fails) and prints the summary. Commands run with `sh -c`; {host},
    /// {port}, {monitor_port} and {seed} in them are replaced, and SPARK_HOST, SPARK_PORT and
    /// SPARK_MONITOR_PORT are set for the agents. Exit status 1 if the trial did not complete.
    ///
    /// Example: spark-agent trial --seed 42 --seconds 60 --agent 'cd $FCP_DIR && python
    /// Run_Player.py -i {host} -p {port} -m {monitor_port} -u 9 -t FCPortugal -P 0 -D 0'
    Trial(TrialArgs),
}

#[derive(clap::Args, Debug)]
struct TrialArgs {
    /// An agent's command line (repeat for more agents).
    #[arg(long = "agent", value_name = "CMD")]
    agents: Vec<String>,
    /// Game seconds to watch after kick-off.
    #[arg(long, default_value_t = 60.0)]
    seconds: f64,
    /// The server's command line instead of ours (e.g. `rcssserver3d --agent-port {port}
    /// --server-port {monitor_port}`); it should run in sync mode.
    #[arg(long, value_name = "CMD", conflicts_with = "connect")]
    server: Option<String>,
    /// Use a running server at host:agentport:monitorport instead of starting one.
    #[arg(long, value_name = "HOST:PORT:MONITOR_PORT")]
    connect: Option<String>,
    /// The server's seed (ours: --seed; a --server command: {seed}).
    #[arg(long, default_value_t = 42)]
    seed: u64,
    /// Run our server in real time as well as sync mode (a cycle takes at least 20 ms, as in
    /// competitions): for agents whose loop misses a percept that arrives too soon after their
    /// (syn), such as magmaRelease's (docs/dropin.md).
    #[arg(long, conflicts_with_all = ["server", "connect"])]
    real_time: bool,
    /// Robots that must stand before PlayOn (default: one per agent).
    #[arg(long)]
    robots: Option<usize>,
    /// Print the report as JSON.
    #[arg(long)]
    json: bool,
    /// Folder for the server's and the agents' logs (default: a new one in the temp folder).
    #[arg(long)]
    log_dir: Option<std::path::PathBuf>,
    /// Seconds the server may take to open its monitor port.
    #[arg(long, default_value_t = 20.0)]
    server_timeout: f64,
    /// Seconds the robots may take to join and stand.
    #[arg(long, default_value_t = 120.0)]
    stand_timeout: f64,
    /// Seconds the game clock may stand still after kick-off before the trial gives up.
    #[arg(long, default_value_t = 60.0)]
    stall_timeout: f64,
}

#[derive(clap::Args, Debug)]
struct KickArgs {
    /// The checkpoint (kick.ckpt of a train-kick run; the committed one by default).
    #[arg(long, default_value = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/kick.ckpt"))]
    checkpoint: std::path::PathBuf,
    /// Desired distance (m).
    #[arg(long, default_value_t = 4.0)]
    distance: f64,
    /// Desired direction (degrees, positive to the robot's left).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    direction: f64,
    /// Episode settings (TOML); default: the settings.toml beside the checkpoint, if any.
    #[arg(long)]
    settings: Option<std::path::PathBuf>,
    /// Server host.
    #[arg(long, default_value = "127.0.0.1")]
    host: String,
    /// Agent port of the server.
    #[arg(long, default_value_t = 3100)]
    port: u16,
    /// Monitor port of the server (trainer commands).
    #[arg(long, default_value_t = 3200)]
    monitor_port: u16,
}

/// Where the kick tasks come from and what an episode is (shared by train-kick and eval-kick).
#[derive(clap::Args, Debug)]
struct KickCommon {
    /// Task grid: `distance-direction`, `relative-position`, or a TOML file.
    #[arg(long, default_value = "distance-direction")]
    grid: String,
    /// Episode and game settings (TOML, see docs/kick.md); defaults: the paper's episode.
    #[arg(long)]
    settings: Option<std::path::PathBuf>,
    /// Worker threads (0: one per core).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// The run's seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

#[derive(clap::Args, Debug)]
struct TrainKickArgs {
    #[command(flatten)]
    common: KickCommon,
    /// Episodes to train (in total, counting those before --resume).
    #[arg(long, default_value_t = 100_000)]
    episodes: u64,
    /// Parallel environments (0: 4 per thread).
    #[arg(long, default_value_t = 0)]
    envs: usize,
    /// Output directory.
    #[arg(long, default_value = "runs/kick")]
    out: std::path::PathBuf,
    /// Train against running servers (sync mode) instead of in-process, one robot per server:
    /// host:agentport:monitorport[,host:agentport:monitorport...]; --envs is then their number.
    #[arg(long)]
    server: Option<String>,
    /// Ask a remote trainer for tasks (host:port) instead of drawing them uniformly.
    #[arg(long)]
    trainer: Option<String>,
    /// Continue from DIR/kick.ckpt.
    #[arg(long)]
    resume: bool,
    /// PPO overrides on top of the kick's configuration (a TOML file of PpoConfig fields).
    #[arg(long)]
    ppo: Option<std::path::PathBuf>,
    /// Iterations between checkpoints.
    #[arg(long, default_value_t = 10)]
    checkpoint_every: u64,
    /// Run each PPO update while the next rollout is collected (faster; one iteration of policy
    /// lag, so not exactly on-policy; see docs/ppo.md `overlap_update`).
    #[arg(long)]
    overlap_update: bool,
}

#[derive(clap::Args, Debug)]
struct EvalKickArgs {
    #[command(flatten)]
    common: KickCommon,
    /// The checkpoint (kick.ckpt of a train-kick run).
    #[arg(long)]
    checkpoint: std::path::PathBuf,
    /// Repetitions per cell.
    #[arg(long, default_value_t = 100)]
    reps: u32,
    /// Output prefix: PREFIX.csv and PREFIX.png.
    #[arg(long, default_value = "eval-kick")]
    out: std::path::PathBuf,
}

fn threads(n: usize) -> usize {
    if n > 0 {
        n
    } else {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    }
}

fn kick_grid(name: &str) -> anyhow::Result<trainer::TaskGrid> {
    match trainer::TaskGrid::builtin(name) {
        Ok(grid) => Ok(grid),
        Err(_) => {
            let text = std::fs::read_to_string(name).with_context(|| {
                format!("--grid {name}: not a built-in grid nor a readable file")
            })?;
            Ok(trainer::TaskGrid::from_toml_str(&text)?)
        }
    }
}

fn kick_settings(path: Option<&std::path::Path>) -> anyhow::Result<agent::kick::KickSettings> {
    match path {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading {}", path.display()))?;
            Ok(agent::kick::KickSettings::from_toml_str(&text)?)
        }
        None => Ok(agent::kick::KickSettings::default()),
    }
}

fn train_kick(args: TrainKickArgs) -> anyhow::Result<()> {
    use agent::kick::train::{Door, TrainOptions, train_kick};
    let threads = threads(args.common.threads);
    let door = match &args.server {
        Some(text) => Door::parse_servers(text)?,
        None => Door::InProcess,
    };
    let envs = match door.capacity() {
        Some(n) => n,
        None if args.envs > 0 => args.envs,
        None => 4 * threads,
    };
    let ppo_toml = match &args.ppo {
        Some(path) => Some(
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?,
        ),
        None => None,
    };
    let ppo_toml = if args.overlap_update {
        let mut table: toml::Table = ppo_toml
            .as_deref()
            .unwrap_or_default()
            .parse()
            .context("the PPO overrides")?;
        table.insert("overlap_update".into(), toml::Value::Boolean(true));
        Some(table.to_string())
    } else {
        ppo_toml
    };
    let options = TrainOptions {
        grid: kick_grid(&args.common.grid)?,
        episodes: args.episodes,
        threads,
        envs,
        seed: args.common.seed,
        out: args.out,
        door,
        trainer: args.trainer,
        resume: args.resume,
        settings: kick_settings(args.common.settings.as_deref())?,
        ppo_toml,
        checkpoint_every: args.checkpoint_every,
        progress: !args.common.quiet,
    };
    let summary = train_kick(&options)?;
    println!(
        "train-kick: {} decisions, acting {:.1} s, learning {:.1} s of {:.1} s; falls {:.1}% of the last 1000",
        summary.decisions,
        summary.acting_seconds,
        summary.learning_seconds,
        summary.wall_seconds,
        100.0 * summary.fall_rate_last_1000
    );
    if let Some(cpu) = summary.cpu_seconds {
        println!(
            "train-kick: {:.1} CPU s: {:.0} cycles and {:.0} decisions per CPU second",
            cpu,
            summary.env_steps as f64 / cpu.max(1e-9),
            summary.decisions as f64 / cpu.max(1e-9)
        );
    }
    println!("{}", summary.done_line());
    Ok(())
}

/// The settings of a run: `path` if given, else the settings.toml beside the checkpoint, else
/// the defaults.
fn run_settings(
    path: Option<&std::path::Path>,
    checkpoint: &std::path::Path,
) -> anyhow::Result<agent::kick::KickSettings> {
    if path.is_some() {
        return kick_settings(path);
    }
    let beside = checkpoint.with_file_name("settings.toml");
    match std::fs::read_to_string(&beside) {
        Ok(text) => agent::kick::KickSettings::from_toml_str(&text)
            .with_context(|| format!("reading {}", beside.display())),
        Err(_) => Ok(agent::kick::KickSettings::default()),
    }
}

fn play_kick(args: KickArgs) -> anyhow::Result<()> {
    let mut policy = agent::kick::policy::KickPolicy::load(&args.checkpoint)
        .with_context(|| format!("reading {}", args.checkpoint.display()))?;
    let settings = run_settings(args.settings.as_deref(), &args.checkpoint)?;
    let task = trainer::Task {
        cell: 0,
        distance: args.distance,
        direction_deg: args.direction,
        rel_x: trainer::grid::DEFAULT_REL.0,
        rel_y: trainer::grid::DEFAULT_REL.1,
    };
    anyhow::ensure!(
        task.distance.is_finite() && task.distance > 0.0 && task.direction_deg.is_finite(),
        "--distance must be positive and --direction finite"
    );
    let options = agent::kick::tcp::TcpOptions {
        host: args.host,
        agent_port: args.port,
        monitor_port: args.monitor_port,
        team: "KickStudent".into(),
    };
    let o = agent::kick::play::play_kick(&mut policy, task, &options, &settings)?;
    println!(
        "kick: wanted {:.1} m at {:.0} deg; the ball will rest {:.2} m ahead, {:.2} m left (miss {:.2} m); robot {} ({} of {} cycles); reward {:.1}",
        task.distance,
        task.direction_deg,
        o.rest[0],
        o.rest[1],
        o.miss,
        if o.fell { "fell" } else { "stood" },
        o.survived,
        settings.episode_cycles,
        o.reward
    );
    Ok(())
}

fn eval_kick(args: EvalKickArgs) -> anyhow::Result<()> {
    use agent::kick::eval::{EvalOptions, eval_kick, write_heatmap};
    let state = ppo::checkpoint::load(&args.checkpoint)
        .with_context(|| format!("reading {}", args.checkpoint.display()))?;
    // The run's own settings, unless others are given.
    let settings = run_settings(args.common.settings.as_deref(), &args.checkpoint)?;
    let grid = kick_grid(&args.common.grid)?;
    let options = EvalOptions {
        grid: grid.clone(),
        reps: args.reps,
        threads: threads(args.common.threads),
        seed: args.common.seed,
        settings,
        progress: !args.common.quiet,
    };
    let report = eval_kick(&state, &options)?;
    let csv = args.out.with_extension("csv");
    let png = args.out.with_extension("png");
    if let Some(dir) = csv.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    std::fs::write(&csv, report.csv()).with_context(|| format!("writing {}", csv.display()))?;
    write_heatmap(&report, &grid, &png).with_context(|| format!("writing {}", png.display()))?;
    println!(
        "eval-kick: {} episodes, {} cycles in {:.1} s ({:.0} cycles/s); wrote {} and {}",
        report.cells.len() as u64 * u64::from(report.reps),
        report.cycles,
        report.wall_seconds,
        report.cycles as f64 / report.wall_seconds.max(1e-9),
        csv.display(),
        png.display()
    );
    println!("{}", report.quality_line());
    Ok(())
}

/// Sets `RAYON_NUM_THREADS=1` unless the user set it. candle reads that variable at every matrix
/// product and, when it is unset, counts the physical cores by parsing `/proc/cpuinfo` each time: a
/// third of the kick's PPO update went there. The learner keeps every product on one thread anyway
/// (`compute_threads = 1`), so the value changes no result (same checkpoint, byte for byte).
#[allow(unsafe_code)]
fn pin_candle_threads() {
    if std::env::var_os(ppo::threads::THREADS_VAR).is_none() {
        // SAFETY: called first thing in `main`, before any thread exists, so nothing can read or
        // write the environment concurrently (the reason `set_var` is unsafe).
        unsafe { std::env::set_var(ppo::threads::THREADS_VAR, "1") };
    }
}

fn main() -> anyhow::Result<()> {
    pin_candle_threads();
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
        )
        .with_writer(std::io::stderr)
        .init();
    match Cli::parse().command {
        Command::Demo {
            host,
            port,
            monitor_port,
            team,
            unum,
            robot_type,
            watch,
            beam,
            messages,
        } => {
            let role = if watch { Role::Watcher } else { Role::Kicker };
            let beam = match beam.as_deref() {
                Some([x, y, r]) => [*x, *y, *r],
                _ if watch => [-3.0, 0.0, 0.0],
                _ => KICKER_BEAM,
            };
            let options = DemoOptions {
                host,
                port,
                monitor_port,
                team,
                unum,
                robot_type,
                role,
                beam,
                messages,
            };
            let report = demo::run(&options).with_context(|| {
                format!(
                    "demo agent on {}:{} (start the server first, e.g. `spark-server --sync`)",
                    options.host, options.port
                )
            })?;
            print_report(&options, &report);
        }
        Command::TrainKick(args) => train_kick(args)?,
        Command::EvalKick(args) => eval_kick(args)?,
        Command::Kick(args) => play_kick(args)?,
        Command::Trial(args) => trial(args)?,
    }
    Ok(())
}

fn trial(args: TrialArgs) -> anyhow::Result<()> {
    use agent::trial::output::Ending;
    use agent::trial::process::{Interrupt, Ports};
    use agent::trial::{ServerChoice, TrialOptions};
    let seconds = |what: &str, s: f64| {
        if s.is_finite() && s > 0.0 {
            Ok(std::time::Duration::from_secs_f64(s))
        } else {
            Err(anyhow::anyhow!(
                "--{what} must be a positive number of seconds, not {s}"
            ))
        }
    };
    seconds("seconds", args.seconds)?;
    if args.agents.is_empty() && args.connect.is_none() {
        anyhow::bail!(
            "give at least one --agent CMD (or --connect to watch agents started elsewhere)"
        );
    }
    let server = match (args.connect, args.server) {
        (Some(connect), _) => {
            let parts: Vec<&str> = connect.rsplitn(3, ':').collect();
            let [monitor, agent, host] = parts[..] else {
                anyhow::bail!("--connect wants HOST:AGENTPORT:MONITORPORT, not `{connect}`");
            };
            let port = |p: &str| {
                p.parse::<u16>()
                    .with_context(|| format!("`{p}` in --connect is not a port"))
            };
            ServerChoice::Connect(Ports {
                host: host.to_string(),
                agent: port(agent)?,
                monitor: port(monitor)?,
            })
        }
        (None, Some(command)) => ServerChoice::Command(command),
        (None, None) => ServerChoice::Ours {
            real_time: args.real_time,
        },
    };
    let options = TrialOptions {
        agents: args.agents,
        seconds: args.seconds,
        server,
        seed: args.seed,
        robots: args.robots,
        log_dir: args.log_dir,
        server_timeout: seconds("server-timeout", args.server_timeout)?,
        stand_timeout: seconds("stand-timeout", args.stand_timeout)?,
        stall_timeout: seconds("stall-timeout", args.stall_timeout)?,
    };
    let interrupt = Interrupt::catch().context("catching Ctrl-C")?;
    let report = agent::trial::run(&options, &interrupt)?;
    if args.json {
        println!("{}", report.json());
    } else {
        print!("{}", report.text());
    }
    if report.ending != Ending::Completed {
        anyhow::bail!("the trial did not complete");
    }
    Ok(())
}

fn print_report(options: &DemoOptions, report: &demo::DemoReport) {
    let who = format!(
        "{} {} #{} (type {}, {})",
        options.team,
        report.side.as_deref().unwrap_or("?"),
        report
            .unum
            .map_or_else(|| "?".to_string(), |u| u.to_string()),
        options.robot_type,
        if options.role == Role::Kicker {
            "kicker"
        } else {
            "watcher"
        }
    );
    println!(
        "{who}: {} messages, sim time {:.2} s, play mode {}, {} trainer commands",
        report.messages, report.time, report.play_mode, report.trainer_commands
    );
    let xy = |p: [f32; 3]| format!("({:.2}, {:.2})", p[0], p[1]);
    if let Some((ball, localised)) = report.ball_placed {
        println!(
            "{who}: had the ball put at {} ({})",
            xy(ball),
            if localised {
                "ahead of its right foot, from its own localisation"
            } else {
                "the scenario's spot: it could not localise"
            }
        );
    }
    match (
        report.ball_before,
        report.ball_after,
        report.ball_displacement(),
    ) {
        (Some(a), Some(b), Some(d)) => println!(
            "{who}: ball seen at {} before the kick, last at {}: moved {d:.2} m",
            xy(a),
            xy(b)
        ),
        (_, Some(b), _) => println!(
            "{who}: ball last seen at {} on the field (not in view before the kick: too close to the feet)",
            xy(b)
        ),
        _ => match report.ball_last_seen {
            Some(p) => println!(
                "{who}: ball last seen {:.2} m away (could not localise from the flags)",
                p.distance
            ),
            None => println!("{who}: never saw the ball"),
        },
    }
    println!(
        "{who}: robot {}",
        if report.fell {
            "lies on the ground"
        } else {
            "is standing"
        }
    );
}
