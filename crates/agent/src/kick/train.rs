//! `spark-agent train-kick`: n kick environments, one PPO learner (preset `ppo2`), a progress bar,
//! a CSV log, checkpoints with the normaliser's state, and resume.

use std::collections::VecDeque;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::Instant;

use anyhow::{Context, bail};
use indicatif::{ProgressBar, ProgressStyle};
use ppo::{Ppo, PpoConfig, Preset};
use serde::{Deserialize, Serialize};
use trainer::{TaskGrid, TaskSource, UniformSource};

use super::env::{KickCounters, KickEnv};
use super::in_process::InProcessTransport;
use super::settings::KickSettings;
use super::tcp::{TcpOptions, TcpTransport};
use super::transport::KickTransport;

/// How many recent episodes the reported mean reward averages.
pub const RECENT: usize = 1000;

/// A running server: host, agent port, monitor port.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ServerAddress {
    /// Server host.
    pub host: String,
    /// Agent port.
    pub agent_port: u16,
    /// Monitor port (trainer commands).
    pub monitor_port: u16,
}

/// Where the environments run.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Door {
    /// A `soccer::Simulation` per environment, in this process.
    InProcess,
    /// One robot per server, environment `i` on server `i` (sync mode; see [`super::tcp`]).
    Servers(Vec<ServerAddress>),
}

impl Door {
    /// Reads `host:agentport:monitorport[,host:agentport:monitorport...]`.
    pub fn parse_servers(text: &str) -> anyhow::Result<Door> {
        let servers = text
            .split(',')
            .map(|one| {
                let parts: Vec<&str> = one.rsplitn(3, ':').collect();
                let [monitor, agent, host] = parts.as_slice() else {
                    bail!("--server wants host:agentport:monitorport, got {one:?}");
                };
                Ok(ServerAddress {
                    host: host.to_string(),
                    agent_port: agent.parse().context("the agent port")?,
                    monitor_port: monitor.parse().context("the monitor port")?,
                })
            })
            .collect::<anyhow::Result<Vec<_>>>()?;
        Ok(Door::Servers(servers))
    }

    /// How many environments the door can hold (`None`: any number).
    pub fn capacity(&self) -> Option<usize> {
        match self {
            Door::InProcess => None,
            Door::Servers(s) => Some(s.len()),
        }
    }
}

/// What `train-kick` does.
#[derive(Clone, Debug)]
pub struct TrainOptions {
    /// The task grid.
    pub grid: TaskGrid,
    /// Episodes to train (in total, counting those before a resume).
    pub episodes: u64,
    /// Environment threads.
    pub threads: usize,
    /// Parallel environments.
    pub envs: usize,
    /// The run's seed.
    pub seed: u64,
    /// Output directory (checkpoint, CSV, settings).
    pub out: PathBuf,
    /// Where the environments run.
    pub door: Door,
    /// A remote trainer `host:port` instead of uniform tasks.
    pub trainer: Option<String>,
    /// Continue from the checkpoint in `out`.
    pub resume: bool,
    /// Episode settings.
    pub settings: KickSettings,
    /// PPO overrides (TOML text) on top of the kick's ppo2 configuration.
    pub ppo_toml: Option<String>,
    /// Iterations between checkpoints.
    pub checkpoint_every: u64,
    /// Show a progress bar.
    pub progress: bool,
}

/// How a training run ended.
#[derive(Clone, Debug, PartialEq)]
pub struct TrainSummary {
    /// Episodes in total (counting those before a resume).
    pub episodes: u64,
    /// Simulated cycles in this run.
    pub env_steps: u64,
    /// Policy decisions in this run.
    pub decisions: u64,
    /// Wall time of this run (s).
    pub wall_seconds: f64,
    /// Time in the learner's rollouts (s).
    pub acting_seconds: f64,
    /// Time in the learner's updates (s).
    pub learning_seconds: f64,
    /// CPU time of the process during this run, all threads (s; Linux only).
    pub cpu_seconds: Option<f64>,
    /// Mean reward of the last [`RECENT`] episodes.
    pub mean_reward_last_1000: f64,
    /// Share of falls among them.
    pub fall_rate_last_1000: f64,
}

impl TrainSummary {
    /// The last line `train-kick` prints.
    pub fn done_line(&self) -> String {
        format!(
            "DONE train-kick episodes={} env_steps={} steps_per_s={:.0} mean_reward_last_1000={:.2}",
            self.episodes,
            self.env_steps,
            self.env_steps as f64 / self.wall_seconds.max(1e-9),
            self.mean_reward_last_1000
        )
    }
}

/// The process's CPU time so far, user plus system, all threads (s), from `/proc/self/stat`
/// (clock ticks of 1/100 s, the Linux default). On a shared machine the wall-clock rate says
/// little; cycles per CPU second say what the code costs.
pub fn process_cpu_seconds() -> Option<f64> {
    let stat = fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command name (which is in parentheses and may hold spaces).
    let rest = &stat[stat.rfind(')')? + 2..];
    let fields: Vec<&str> = rest.split(' ').collect();
    let utime: f64 = fields.get(11)?.parse().ok()?;
    let stime: f64 = fields.get(12)?.parse().ok()?;
    Some((utime + stime) / 100.0)
}

/// The PPO configuration of a kick run: the paper's `ppo2` preset, with observation and reward
/// normalisation (the observation mixes radians, newtons and metres; the reward reaches 100).
pub fn kick_ppo_config(options: &TrainOptions) -> anyhow::Result<PpoConfig> {
    let base = PpoConfig {
        seed: options.seed,
        n_envs: options.envs,
        env_threads: options.threads,
        total_timesteps: u64::MAX / 4,
        norm_obs: true,
        norm_reward: true,
        ..PpoConfig::preset(Preset::Ppo2)
    };
    let config = match &options.ppo_toml {
        Some(text) => {
            let table: toml::Table = text.parse().context("the PPO overrides")?;
            base.with_overrides(table)?
        }
        None => base,
    };
    config.validate()?;
    Ok(config)
}

/// The task source of environment `index`: a remote trainer (`spark-trainer serve`, the
/// trainer's TCP protocol) if one is named, one connection per environment, each a runner of
/// the trainer; else uniform random tasks over the grid from the run's seed.
pub fn task_source(
    grid: &TaskGrid,
    trainer: Option<&str>,
    seed: u64,
    index: usize,
) -> anyhow::Result<Box<dyn TaskSource>> {
    match trainer {
        Some(address) => Ok(Box::new(
            trainer::RemoteSource::connect(address, &format!("kick-{}", index + 1))
                .with_context(|| format!("connecting to the trainer at {address}"))?,
        )),
        None => Ok(Box::new(UniformSource::new(
            grid.clone(),
            seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (index as u64 + 1),
        ))),
    }
}

/// The transport of environment `index`.
pub fn transport(
    door: &Door,
    settings: &KickSettings,
    seed: u64,
    index: usize,
) -> anyhow::Result<Box<dyn KickTransport>> {
    match door {
        Door::InProcess => Ok(Box::new(
            InProcessTransport::new(settings, seed ^ ((index as u64) << 32))
                .context("setting up the in-process simulation")?,
        )),
        Door::Servers(servers) => {
            let server = servers
                .get(index)
                .context("more environments than servers (one robot per server)")?;
            let options = TcpOptions {
                host: server.host.clone(),
                agent_port: server.agent_port,
                monitor_port: server.monitor_port,
                team: format!("Kick{}", index + 1),
            };
            Ok(Box::new(
                TcpTransport::connect(&options, settings).with_context(|| {
                    format!(
                        "robot {} on {}:{} (monitor {})",
                        index + 1,
                        server.host,
                        server.agent_port,
                        server.monitor_port
                    )
                })?,
            ))
        }
    }
}

/// Builds the environments of a run.
pub fn kick_envs(
    options: &TrainOptions,
    counters: &Arc<KickCounters>,
) -> anyhow::Result<Vec<KickEnv>> {
    (0..options.envs)
        .map(|i| {
            let mut env = KickEnv::new(
                options.settings.clone(),
                transport(&options.door, &options.settings, options.seed, i)?,
                task_source(&options.grid, options.trainer.as_deref(), options.seed, i)?,
                counters.clone(),
            );
            env.set_index(i);
            // The uniform source ignores rewards, so an episode's end may run later, beside the
            // next episode (the same rewards; a remote trainer needs each reward before the next task).
            env.defer_endings(options.trainer.is_none());
            Ok(env)
        })
        .collect()
}

/// The run's files in its output directory.
pub fn checkpoint_path(out: &Path) -> PathBuf {
    out.join("kick.ckpt")
}

/// What a resumed run needs besides the learner's checkpoint.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
struct Progress {
    recent_rewards: Vec<f64>,
    recent_falls: Vec<bool>,
}

/// Trains; returns the summary (the caller prints its DONE line).
pub fn train_kick(options: &TrainOptions) -> anyhow::Result<TrainSummary> {
    options.settings.validate()?;
    fs::create_dir_all(&options.out)
        .with_context(|| format!("creating {}", options.out.display()))?;
    let ckpt = checkpoint_path(&options.out);
    let progress_path = options.out.join("progress.toml");
    let counters = Arc::new(KickCounters::default());
    let envs = kick_envs(options, &counters)?;
    let (mut ppo, mut progress) = if options.resume && ckpt.exists() {
        let state = ppo::checkpoint::load(&ckpt)?;
        let progress: Progress = fs::read_to_string(&progress_path)
            .ok()
            .and_then(|t| toml::from_str(&t).ok())
            .unwrap_or_default();
        tracing::info!(
            episodes = state.counters.episodes,
            "resuming from {}",
            ckpt.display()
        );
        (Ppo::from_state(state, envs)?, progress)
    } else {
        if options.resume {
            tracing::warn!("no checkpoint at {}: starting afresh", ckpt.display());
        }
        (
            Ppo::new(kick_ppo_config(options)?, envs)?,
            Progress::default(),
        )
    };
    fs::write(
        options.out.join("settings.toml"),
        options.settings.to_toml_string(),
    )?;
    fs::write(options.out.join("ppo.toml"), ppo.config().to_toml())?;
    let csv_path = options.out.join("train.csv");
    let resumed = ppo.counters().iteration > 0 && csv_path.exists();
    let mut csv = fs::OpenOptions::new()
        .create(true)
        .append(resumed)
        .write(true)
        .truncate(!resumed)
        .open(&csv_path)?;
    if !resumed {
        writeln!(
            csv,
            "iteration,episodes,env_cycles,decisions,wall_seconds,mean_reward_last_1000,fall_rate_last_1000,mean_reward_iteration,policy_loss,value_loss,entropy,approx_kl,explained_variance,acting_seconds,learning_seconds"
        )?;
    }
    let bar = if options.progress {
        ProgressBar::new(options.episodes)
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} episodes  {per_sec}  eta {eta}  {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_position(ppo.counters().episodes);
    let mut recent: VecDeque<(f64, bool)> = progress
        .recent_rewards
        .iter()
        .copied()
        .zip(progress.recent_falls.iter().copied())
        .collect();
    let started = Instant::now();
    let cpu_start = process_cpu_seconds();
    let (mut acting, mut learning) = (0.0, 0.0);
    let mean = |recent: &VecDeque<(f64, bool)>| {
        let n = recent.len().max(1) as f64;
        (
            recent.iter().map(|r| r.0).sum::<f64>() / n,
            recent.iter().filter(|r| r.1).count() as f64 / n,
        )
    };
    while ppo.counters().episodes < options.episodes {
        let stats = ppo.iterate()?;
        if counters.failed.load(Ordering::Relaxed) {
            bail!("an environment's transport failed (see the log above)");
        }
        acting += stats.acting_seconds;
        learning += stats.learning_seconds;
        let finished = counters.take_episodes();
        let iteration_mean = (!finished.is_empty())
            .then(|| finished.iter().map(|e| e.reward).sum::<f64>() / finished.len() as f64);
        for e in &finished {
            recent.push_back((e.reward, e.fell));
            if recent.len() > RECENT {
                recent.pop_front();
            }
        }
        let (mean_reward, fall_rate) = mean(&recent);
        let c = stats.counters;
        writeln!(
            csv,
            "{},{},{},{},{:.3},{:.3},{:.4},{},{},{},{},{},{},{:.3},{:.3}",
            c.iteration,
            c.episodes,
            counters.cycles.load(Ordering::Relaxed),
            counters.decisions.load(Ordering::Relaxed),
            started.elapsed().as_secs_f64(),
            mean_reward,
            fall_rate,
            iteration_mean.map_or(String::new(), |m| format!("{m:.3}")),
            stats.policy_loss,
            stats.value_loss,
            stats.entropy,
            stats.approx_kl,
            stats.explained_variance,
            stats.acting_seconds,
            stats.learning_seconds
        )?;
        bar.set_position(c.episodes);
        bar.set_message(format!(
            "mean reward {mean_reward:.1}  falls {:.0}%",
            100.0 * fall_rate
        ));
        if options.checkpoint_every > 0 && c.iteration.is_multiple_of(options.checkpoint_every) {
            save(&ppo, &ckpt, &progress_path, &recent, &mut progress)?;
        }
    }
    save(&ppo, &ckpt, &progress_path, &recent, &mut progress)?;
    bar.finish_and_clear();
    let (mean_reward, fall_rate) = mean(&recent);
    Ok(TrainSummary {
        episodes: ppo.counters().episodes,
        env_steps: counters.cycles.load(Ordering::Relaxed),
        decisions: counters.decisions.load(Ordering::Relaxed),
        wall_seconds: started.elapsed().as_secs_f64(),
        cpu_seconds: process_cpu_seconds().zip(cpu_start).map(|(b, a)| b - a),
        acting_seconds: acting,
        learning_seconds: learning,
        mean_reward_last_1000: mean_reward,
        fall_rate_last_1000: fall_rate,
    })
}

fn save(
    ppo: &Ppo,
    ckpt: &Path,
    progress_path: &Path,
    recent: &VecDeque<(f64, bool)>,
    progress: &mut Progress,
) -> anyhow::Result<()> {
    ppo::checkpoint::save(&ppo.state(), ckpt)?;
    progress.recent_rewards = recent.iter().map(|r| r.0).collect();
    progress.recent_falls = recent.iter().map(|r| r.1).collect();
    fs::write(progress_path, toml::to_string(progress).unwrap_or_default())?;
    Ok(())
}
