//! A short CartPole-v1 run with a fixed seed must reach a mean return of 150 within 50 000 steps.

use ppo::envs::cartpole_v1;
use ppo::run::{RunOptions, train};
use ppo::{Ppo, PpoConfig, Preset};

#[test]
fn cartpole_reaches_mean_return_150_within_50k_steps() {
    // A fast-learning CartPole setting (rl-baselines3-zoo's tuned PPO): short rollouts, many epochs.
    let config = PpoConfig {
        seed: 1,
        n_envs: 8,
        n_steps: 32,
        n_minibatches: 1,
        n_epochs: 20,
        gamma: 0.98,
        gae_lambda: 0.8,
        ent_coef: 0.0,
        learning_rate: 1e-3,
        anneal_lr: true,
        total_timesteps: 50_000,
        ..PpoConfig::preset(Preset::Ppo2)
    };
    let mut ppo = Ppo::new(config, (0..8).map(|_| cartpole_v1()).collect()).unwrap();
    let summary = train(
        &mut ppo,
        &RunOptions {
            target_return: Some(150.0),
            ..Default::default()
        },
    )
    .unwrap();
    println!(
        "reached={:?} steps={} mean_return={:?}",
        summary.reached_target_at, summary.counters.global_step, summary.mean_return
    );
    assert!(
        summary.reached_target_at.is_some(),
        "mean return {:?} after {} steps",
        summary.mean_return,
        summary.counters.global_step
    );
    assert!(summary.counters.global_step <= 50_000);
}
