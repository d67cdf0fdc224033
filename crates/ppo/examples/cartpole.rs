//! Trains PPO on CartPole-v1; passes when the mean return of the last 100 episodes reaches 475 within
//! 500 000 steps. `cargo run --release -p ppo --example cartpole -- --seed 1`

mod common;

use clap::Parser;
use common::{TaskArgs, run_task};
use ppo::envs::cartpole_v1;
use ppo::{PpoConfig, Preset};

/// Train PPO on CartPole-v1 and print `PASS cartpole seed=S steps=N mean_return=X` or `FAIL ...`.
#[derive(Parser)]
struct Cli {
    #[command(flatten)]
    task: TaskArgs,
}

/// The configuration the example trains with: rl-baselines3-zoo's tuned PPO for CartPole (8 environments,
/// 32-step rollouts, 20 epochs over one minibatch, gamma 0.98, lambda 0.8, lr 1e-3 annealed, no entropy
/// bonus) on top of the ppo2 preset. The plain ppo2 preset with annealing reached 475 in 2 of 3 seeds
/// (see docs/benchmarks.md); run it with `--preset ppo2`.
fn tuned() -> PpoConfig {
    PpoConfig {
        n_steps: 32,
        n_minibatches: 1,
        n_epochs: 20,
        gamma: 0.98,
        gae_lambda: 0.8,
        ent_coef: 0.0,
        learning_rate: 1e-3,
        anneal_lr: true,
        ..PpoConfig::preset(Preset::Ppo2)
    }
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    if let Some(code) = ppo::threads::rerun_with_compute_threads(1)? {
        std::process::exit(code);
    }
    let passed = run_task("cartpole", &cli.task, tuned(), 500_000, 475.0, cartpole_v1)?;
    std::process::exit(if passed { 0 } else { 1 });
}
