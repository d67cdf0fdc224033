//! Trains PPO on CartPole-v1; passes when the mean return of the last 100 episodes reaches 475 within
//! 500 000 steps. `cargo run --release -p ppo --example cartpole -- --seed 1`

mod common;

use clap::Parser;
use common::{TaskArgs, run_task};
use ppo::envs::cartpole_v1;
use ppo::{PpoConfig, Preset};

/// Train PPO on CartPole-v1 and print `PASS cartpole seed=S steps=N mean_return=X` or `FAIL ...`.
#[derive(Parser)]
#[command(about)]
struct Cli {
    #[command(flatten)]
    task: TaskArgs,
}

/// The configuration the example trains with: the ppo2 preset with learning-rate annealing (CleanRL's
/// `ppo.py` setting for CartPole) and 8 environments.
fn tuned() -> PpoConfig {
    PpoConfig { anneal_lr: true, ..PpoConfig::preset(Preset::Ppo2) }
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    let passed = run_task("cartpole", &cli.task, tuned(), 500_000, 475.0, cartpole_v1)?;
    std::process::exit(if passed { 0 } else { 1 });
}
