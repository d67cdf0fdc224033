//! Trains PPO on Pendulum-v1; passes when the mean return of the last 100 episodes reaches -250 within
//! 300 000 steps. `cargo run --release -p ppo --example pendulum -- --seed 1`

mod common;

use clap::Parser;
use common::{TaskArgs, run_task};
use ppo::envs::pendulum_v1;
use ppo::{PpoConfig, Preset};

/// Train PPO on Pendulum-v1 and print `PASS pendulum seed=S steps=N mean_return=X` or `FAIL ...`.
#[derive(Parser)]
struct Cli {
    #[command(flatten)]
    task: TaskArgs,
}

/// The configuration the example trains with: the cleanrl preset (normalisation, annealing) with the
/// shorter horizon and larger steps that suit Pendulum (as in rl-baselines3-zoo's tuned PPO).
fn tuned() -> PpoConfig {
    PpoConfig {
        n_envs: 4,
        n_steps: 1024,
        n_minibatches: 16,
        n_epochs: 10,
        gamma: 0.9,
        learning_rate: 1e-3,
        ..PpoConfig::preset(Preset::Cleanrl)
    }
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    if let Some(code) = ppo::threads::rerun_with_compute_threads(1)? {
        std::process::exit(code);
    }
    let passed = run_task("pendulum", &cli.task, tuned(), 300_000, -250.0, pendulum_v1)?;
    std::process::exit(if passed { 0 } else { 1 });
}
