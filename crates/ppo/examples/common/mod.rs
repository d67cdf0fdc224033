//! The command line shared by the learning examples: train one task, print one PASS/FAIL line.

use anyhow::Context;
use clap::Args;
use ppo::run::{RunOptions, train};
use ppo::{Env, Ppo, PpoConfig, Preset, checkpoint};
use std::path::PathBuf;

/// Options every learning example accepts.
#[derive(Debug, Args)]
pub struct TaskArgs {
    /// Seed of the run (weights, sampling, shuffling, environments).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Step budget; the task's pass criterion is judged within it.
    #[arg(long)]
    pub steps: Option<u64>,
    /// Start from this preset instead of the example's tuned configuration ("ppo2" or "cleanrl").
    #[arg(long)]
    pub preset: Option<String>,
    /// TOML file overriding configuration fields (may also name `preset = "..."`).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Write the learning curve CSV here.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Save checkpoints here (every 10 iterations and at the end).
    #[arg(long)]
    pub checkpoint: Option<PathBuf>,
    /// Resume from this checkpoint (its configuration wins over the options above, except `--steps`).
    #[arg(long)]
    pub resume: Option<PathBuf>,
    /// Keep training after the target is reached, until the budget is spent.
    #[arg(long)]
    pub no_early_stop: bool,
    /// Hide the progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Print the effective configuration as TOML and exit.
    #[arg(long)]
    pub print_config: bool,
}

/// Trains `task` and prints `PASS <task> seed=S steps=N mean_return=X` (or `FAIL ...`).
pub fn run_task<E: Env + 'static>(
    task: &str,
    args: &TaskArgs,
    tuned: PpoConfig,
    budget: u64,
    target: f64,
    make_env: impl Fn() -> E,
) -> anyhow::Result<bool> {
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .with_writer(std::io::stderr)
        .init();
    let mut config = match &args.preset {
        Some(name) => PpoConfig::preset(name.parse::<Preset>()?),
        None => tuned,
    };
    config.seed = args.seed;
    config.total_timesteps = args.steps.unwrap_or(budget);
    if let Some(path) = &args.config {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let table: toml::Table = text
            .parse()
            .with_context(|| format!("parsing {}", path.display()))?;
        let base = match table.get("preset").and_then(|v| v.as_str()) {
            Some(name) => {
                let mut p = PpoConfig::preset(name.parse::<Preset>()?);
                p.seed = config.seed;
                p.total_timesteps = config.total_timesteps;
                p
            }
            None => config,
        };
        let mut table = table;
        table.remove("preset");
        config = base.with_overrides(table)?;
    }
    if args.print_config {
        print!("{}", config.to_toml());
        return Ok(true);
    }
    let mut ppo = match &args.resume {
        Some(path) => {
            let mut state = checkpoint::load(path)?;
            // `--steps` on resume extends (or shortens) the budget; everything else comes from the checkpoint.
            if let Some(steps) = args.steps {
                state.config.total_timesteps = steps;
            }
            let envs = (0..state.config.n_envs).map(|_| make_env()).collect();
            Ppo::from_state(state, envs)?
        }
        None => {
            let envs = (0..config.n_envs).map(|_| make_env()).collect();
            Ppo::new(config, envs)?
        }
    };
    let options = RunOptions {
        csv: args.csv.clone(),
        checkpoint: args.checkpoint.clone(),
        checkpoint_every: 10,
        progress: !args.quiet,
        target_return: (!args.no_early_stop).then_some(target),
    };
    let summary = train(&mut ppo, &options)?;
    let mean = summary.mean_return.unwrap_or(f64::NEG_INFINITY);
    let passed = summary.reached_target_at.is_some() || (args.no_early_stop && mean >= target);
    let steps = summary
        .reached_target_at
        .unwrap_or(summary.counters.global_step);
    eprintln!(
        "{} iterations, {:.1} s wall ({:.1} s acting, {:.1} s learning), {:.0} steps/s",
        summary.counters.iteration,
        summary.wall_seconds,
        summary.acting_seconds,
        summary.learning_seconds,
        summary.counters.global_step as f64 / summary.wall_seconds.max(1e-9)
    );
    println!(
        "{} {task} seed={} steps={steps} mean_return={mean:.1}",
        if passed { "PASS" } else { "FAIL" },
        ppo.config().seed
    );
    Ok(passed)
}
