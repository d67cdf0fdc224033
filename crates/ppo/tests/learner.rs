//! Properties of the learner that a few iterations can check: exact first ratio, clipped gradients,
//! checkpoint round trip and resume.

use ppo::checkpoint;
use ppo::envs::{cartpole_v1, pendulum_v1};
use ppo::{Ppo, PpoConfig, Preset};

fn small(preset: Preset, n_envs: usize) -> PpoConfig {
    PpoConfig {
        n_envs,
        n_steps: 64,
        n_minibatches: 4,
        n_epochs: 2,
        total_timesteps: 10_000,
        seed: 7,
        ..PpoConfig::preset(preset)
    }
}

#[test]
fn ratio_is_exactly_one_on_the_first_minibatch_of_the_first_epoch() {
    let mut discrete = Ppo::new(
        small(Preset::Ppo2, 4),
        (0..4).map(|_| cartpole_v1()).collect(),
    )
    .unwrap();
    let mut continuous = Ppo::new(
        small(Preset::Cleanrl, 2),
        (0..2).map(|_| pendulum_v1()).collect(),
    )
    .unwrap();
    for _ in 0..3 {
        let d = discrete.iterate().unwrap();
        let c = continuous.iterate().unwrap();
        assert_eq!(d.first_minibatch_ratio_deviation, 0.0);
        assert_eq!(c.first_minibatch_ratio_deviation, 0.0);
        // Later minibatches see an updated policy, so the ratio does move: the check above is not vacuous.
        assert!(d.approx_kl > 0.0 && c.approx_kl > 0.0);
    }
}

#[test]
fn gradient_norm_after_clipping_is_at_most_max_grad_norm() {
    let config = PpoConfig {
        max_grad_norm: 0.05,
        ..small(Preset::Cleanrl, 2)
    };
    let mut ppo = Ppo::new(config, (0..2).map(|_| pendulum_v1()).collect()).unwrap();
    let s = ppo.iterate().unwrap();
    assert!(
        s.grad_norm > 0.05,
        "raw gradients should exceed the tiny limit, got {}",
        s.grad_norm
    );
    assert!(
        s.max_clipped_grad_norm <= 0.05 + 1e-6,
        "{}",
        s.max_clipped_grad_norm
    );
}

#[test]
fn checkpoint_round_trip_restores_identical_actions_and_counters() {
    let dir = std::env::temp_dir().join(format!("ppo-ckpt-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("run.ckpt");
    let mut ppo = Ppo::new(
        small(Preset::Cleanrl, 2),
        (0..2).map(|_| pendulum_v1()).collect(),
    )
    .unwrap();
    ppo.iterate().unwrap();
    ppo.iterate().unwrap();
    checkpoint::save(&ppo.state(), &path).unwrap();
    assert!(
        !dir.join("run.ckpt.tmp").exists(),
        "the temporary file is renamed away"
    );
    let restored = Ppo::from_state(
        checkpoint::load(&path).unwrap(),
        (0..2).map(|_| pendulum_v1()).collect(),
    )
    .unwrap();

    let probe: Vec<f32> = (0..30).map(|i| ((i as f32) * 0.61).sin() * 2.0).collect();
    assert_eq!(
        ppo.act_deterministic(&probe),
        restored.act_deterministic(&probe)
    );
    assert_eq!(ppo.net().params(), restored.net().params());
    assert_eq!(ppo.obs_normalizer(), restored.obs_normalizer());
    let (a, b) = (ppo.state(), restored.state());
    assert_eq!(a.adam, b.adam);
    assert_eq!(a.rng, b.rng);
    assert_eq!(
        a.reward_scaler.as_ref().map(|r| &r.stats),
        b.reward_scaler.as_ref().map(|r| &r.stats)
    );
    assert_eq!(a.counters, b.counters);
    assert_eq!(a.recent_returns, b.recent_returns);

    // A resumed run continues counting from the saved step.
    let mut resumed = restored;
    let before = resumed.counters();
    let s = resumed.iterate().unwrap();
    assert_eq!(s.counters.global_step, before.global_step + 128);
    assert_eq!(s.counters.iteration, before.iteration + 1);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn runs_are_reproducible_from_their_seed() {
    let run = || {
        let mut ppo = Ppo::new(
            small(Preset::Ppo2, 3),
            (0..3).map(|_| cartpole_v1()).collect(),
        )
        .unwrap();
        let stats: Vec<_> = (0..2).map(|_| ppo.iterate().unwrap().policy_loss).collect();
        (stats, ppo.net().params().to_vec())
    };
    assert_eq!(run(), run());
}
