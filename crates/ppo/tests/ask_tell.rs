//! The ask/tell learner, the policy's own exploration noise, action scaling and log-std bounds.

use ppo::env::{Action, ActionSpace, Env, EnvRng, StepOutcome};
use ppo::envs::pendulum_v1;
use ppo::{ActionScaling, Feedback, Ppo, PpoConfig, Preset, checkpoint};
use rand::SeedableRng;
use std::sync::{Arc, Mutex};

fn small(n_envs: usize) -> PpoConfig {
    PpoConfig {
        n_envs,
        n_steps: 32,
        n_minibatches: 4,
        n_epochs: 2,
        total_timesteps: 10_000,
        seed: 11,
        ..PpoConfig::preset(Preset::Cleanrl)
    }
}

/// The stream `VecEnv` gives environment `index` for a run seeded `seed` (its documented layout: stream
/// `index + 1` of a generator seeded with the run's seed at iteration 0).
fn env_rng(seed: u64, index: usize) -> EnvRng {
    let mut rng = EnvRng::seed_from_u64(seed);
    rng.set_stream(index as u64 + 1);
    rng
}

/// Steps `n` pendulums by hand through an ask/tell learner for `steps` decisions, resetting an ended
/// episode as `VecEnv` does; returns the learner.
fn drive(
    mut ppo: Ppo,
    envs: &mut [(ppo::TimeLimit<ppo::envs::Pendulum>, EnvRng)],
    obs: &mut [f32],
    steps: usize,
) -> Ppo {
    let obs_size = 3;
    for _ in 0..steps {
        let asked = ppo.ask(obs).unwrap();
        let mut outcomes = Vec::new();
        let mut finals = Vec::new();
        for (e, (env, rng)) in envs.iter_mut().enumerate() {
            let o = &mut obs[e * obs_size..(e + 1) * obs_size];
            let a = &asked.actions[e..e + 1];
            let outcome = env.step(Action::Continuous(a), rng, o);
            finals.push(outcome.done().then(|| o.to_vec()));
            if outcome.done() {
                env.reset(rng, o);
            }
            outcomes.push(outcome);
        }
        let feedback: Vec<Feedback> = outcomes
            .iter()
            .zip(&finals)
            .map(|(o, f)| Feedback {
                reward: o.reward,
                terminated: o.terminated,
                truncated: o.truncated,
                final_obs: f.as_deref(),
            })
            .collect();
        ppo.tell(&feedback).unwrap();
    }
    ppo
}

fn fresh_envs(
    seed: u64,
    n: usize,
) -> (Vec<(ppo::TimeLimit<ppo::envs::Pendulum>, EnvRng)>, Vec<f32>) {
    let mut obs = vec![0.0; 3 * n];
    let envs = (0..n)
        .map(|i| {
            let mut env = pendulum_v1();
            let mut rng = env_rng(seed, i);
            env.reset(&mut rng, &mut obs[3 * i..3 * i + 3]);
            (env, rng)
        })
        .collect();
    (envs, obs)
}

#[test]
fn ask_tell_runs_the_same_algorithm_as_iterate() {
    let config = small(2);
    let mut own = Ppo::new(config.clone(), (0..2).map(|_| pendulum_v1()).collect()).unwrap();
    own.iterate().unwrap();
    own.iterate().unwrap();

    let (mut envs, mut obs) = fresh_envs(config.seed, 2);
    let external = Ppo::external(config.clone(), 3, pendulum_v1().action_space()).unwrap();
    // Two rollouts of 32 decisions; the update of the second runs at the 65th ask.
    let mut external = drive(external, &mut envs, &mut obs, 64);
    let asked = external.ask(&obs).unwrap();
    assert!(asked.update.is_some(), "the second rollout is complete");
    assert_eq!(external.counters().iteration, 2);
    assert_eq!(external.counters().global_step, own.counters().global_step);
    assert_eq!(external.net().params(), own.net().params());
    assert_eq!(external.obs_normalizer(), own.obs_normalizer());
}

#[test]
fn ask_tell_misuse_is_an_error() {
    let mut ppo = Ppo::external(small(1), 3, pendulum_v1().action_space()).unwrap();
    let fb = [Feedback {
        reward: 0.0,
        terminated: false,
        truncated: false,
        final_obs: None,
    }];
    assert!(ppo.tell(&fb).is_err(), "tell before ask");
    assert!(ppo.ask(&[0.0; 2]).is_err(), "wrong observation length");
    ppo.ask(&[0.0; 3]).unwrap();
    assert!(ppo.ask(&[0.0; 3]).is_err(), "ask twice");
    assert!(ppo.tell(&[fb[0], fb[0]]).is_err(), "too many outcomes");
    ppo.tell(&fb).unwrap();
    assert!(
        ppo.iterate().is_err(),
        "an ask/tell learner has no environments"
    );
}

#[test]
fn an_ask_tell_learner_resumes_mid_rollout_exactly() {
    let config = small(1);
    let space = pendulum_v1().action_space();
    let dir = std::env::temp_dir().join(format!("ppo-asktell-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("trainer.ckpt");

    let (mut envs, mut obs) = fresh_envs(3, 1);
    let whole = drive(
        Ppo::external(config.clone(), 3, space.clone()).unwrap(),
        &mut envs,
        &mut obs,
        80,
    );

    let (mut envs, mut obs) = fresh_envs(3, 1);
    let first = drive(
        Ppo::external(config.clone(), 3, space.clone()).unwrap(),
        &mut envs,
        &mut obs,
        45,
    );
    checkpoint::save(&first.state(), &path).unwrap();
    drop(first);
    let restored = Ppo::external_from_state(checkpoint::load(&path).unwrap(), 3, space).unwrap();
    let resumed = drive(restored, &mut envs, &mut obs, 35);
    assert_eq!(resumed.counters(), whole.counters());
    assert_eq!(resumed.net().params(), whole.net().params());
    assert_eq!(resumed.state().pending, whole.state().pending);
    assert!(
        Ppo::from_state(checkpoint::load(&path).unwrap(), vec![pendulum_v1()]).is_err(),
        "an ask/tell checkpoint is not loaded as a learner over environments"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// A one-dimensional environment that records every action it receives.
struct Recorder {
    seen: Arc<Mutex<Vec<f32>>>,
    tag: u64,
}

impl Env for Recorder {
    fn observation_size(&self) -> usize {
        1
    }
    fn action_space(&self) -> ActionSpace {
        ActionSpace::Box {
            low: vec![-100.0],
            high: vec![100.0],
        }
    }
    fn reset(&mut self, _rng: &mut EnvRng, obs: &mut [f32]) {
        obs[0] = 0.0;
    }
    fn step(&mut self, action: Action<'_>, _rng: &mut EnvRng, obs: &mut [f32]) -> StepOutcome {
        if let Action::Continuous(a) = action {
            self.seen.lock().unwrap().push(a[0]);
        }
        obs[0] = 0.0;
        self.tag += 1;
        StepOutcome {
            reward: 0.0,
            terminated: self.tag.is_multiple_of(10),
            truncated: false,
        }
    }
    fn episode_tag(&self) -> Option<u64> {
        Some(self.tag)
    }
}

#[test]
fn acting_samples_with_the_policys_own_standard_deviation() {
    let seen = Arc::new(Mutex::new(Vec::new()));
    let config = PpoConfig {
        n_envs: 1,
        n_steps: 4000,
        n_minibatches: 1,
        n_epochs: 1,
        init_log_std: -1.0,
        ..PpoConfig::preset(Preset::Ppo2)
    };
    let mut ppo = Ppo::new(
        config,
        vec![Recorder {
            seen: Arc::clone(&seen),
            tag: 0,
        }],
    )
    .unwrap();
    assert_eq!(ppo.net().log_std(), &[-1.0]);
    ppo.iterate().unwrap();
    let seen = seen.lock().unwrap();
    let n = seen.len() as f64;
    let mean = seen.iter().map(|&a| f64::from(a)).sum::<f64>() / n;
    let std = (seen
        .iter()
        .map(|&a| (f64::from(a) - mean).powi(2))
        .sum::<f64>()
        / n)
        .sqrt();
    let want = (-1.0f64).exp();
    assert!(
        (std / want - 1.0).abs() < 0.06,
        "sampled std {std:.4}, the policy's {want:.4}"
    );
}

#[test]
fn episode_tags_reach_the_episode_summaries() {
    use ppo::vec_env::VecEnv;
    let seen = Arc::new(Mutex::new(Vec::new()));
    let env = Recorder { seen, tag: 0 };
    let (mut envs, _) = VecEnv::new(vec![env], 1, 5).unwrap();
    let mut tags = Vec::new();
    for _ in 0..30 {
        tags.extend(envs.step(&[0.0]).unwrap().episodes.iter().map(|e| e.tag));
    }
    assert_eq!(tags, vec![Some(10), Some(20), Some(30)]);
}

#[test]
fn tanh_scaling_keeps_actions_in_the_box_and_reaches_its_bounds() {
    let space = ActionSpace::Box {
        low: vec![-7.0, 0.0],
        high: vec![7.0, 2.0],
    };
    let config = PpoConfig {
        n_envs: 1,
        action_scaling: ActionScaling::Tanh,
        hidden_sizes: vec![4],
        ..PpoConfig::preset(Preset::Ppo2)
    };
    let mut ppo = Ppo::external(config, 2, space).unwrap();
    // A freshly initialised policy has a mean near 0: the middle of each box.
    let mid = ppo.act_deterministic(&[0.1, -0.2]);
    assert!(mid[0].abs() < 0.2 && (mid[1] - 1.0).abs() < 0.05, "{mid:?}");
    // Huge inputs saturate tanh: the deterministic action sits on the bounds, never beyond.
    for x in [1e6f32, -1e6] {
        let a = ppo.act_deterministic(&[x, x]);
        assert!(a[0].abs() <= 7.0 && (0.0..=2.0).contains(&a[1]), "{a:?}");
    }
    let asked = ppo.ask(&[0.0, 0.0]).unwrap();
    assert!(asked.actions[0].abs() <= 7.0 && (0.0..=2.0).contains(&asked.actions[1]));
}

#[test]
fn the_log_std_stays_within_its_range() {
    let config = PpoConfig {
        log_std_range: Some([-1.5, -0.5]),
        init_log_std: 0.0,
        ent_coef: 5.0,
        learning_rate: 0.05,
        ..small(2)
    };
    let mut ppo = Ppo::new(config, (0..2).map(|_| pendulum_v1()).collect()).unwrap();
    assert_eq!(
        ppo.net().log_std(),
        &[-0.5],
        "the initial value is held in range"
    );
    for _ in 0..3 {
        ppo.iterate().unwrap();
        let l = ppo.net().log_std()[0];
        // A large entropy bonus pushes the log-std up: the bound holds it.
        assert!((-1.5..=-0.5).contains(&l), "log std {l}");
    }
    assert_eq!(ppo.net().log_std(), &[-0.5]);
}

#[test]
fn a_weights_only_checkpoint_acts_the_same_in_a_third_of_the_size() {
    let config = small(2);
    let dir = std::env::temp_dir().join(format!("ppo-weights-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (full_path, lean_path) = (dir.join("full.ckpt"), dir.join("lean.ckpt"));
    let mut ppo = Ppo::new(config, vec![pendulum_v1(), pendulum_v1()]).unwrap();
    ppo.iterate().unwrap();
    ppo.iterate().unwrap();
    let state = ppo.state();
    assert!(
        state.adam.m.iter().any(|&m| m != 0.0),
        "trained: Adam has moments"
    );
    checkpoint::save(&state, &full_path).unwrap();
    checkpoint::save_weights_only(&state, &lean_path).unwrap();
    let size = |p: &std::path::Path| std::fs::metadata(p).unwrap().len() as usize;
    let body = 4 * state.params.len();
    // The two moment vectors go; the headers differ only in the `weights_only` flag.
    let saved = size(&full_path) - size(&lean_path);
    assert!(
        saved.abs_diff(2 * body) <= 8,
        "saved {saved} bytes of {}",
        2 * body
    );

    let lean = checkpoint::load(&lean_path).unwrap();
    assert_eq!(lean.params, state.params);
    assert!(lean.adam.m.iter().chain(&lean.adam.v).all(|&x| x == 0.0));
    assert_eq!(lean.adam.m.len(), state.params.len());
    let restored = Ppo::from_state(lean, vec![pendulum_v1(), pendulum_v1()]).unwrap();
    for obs in [[1.0f32, 0.0, 0.5], [0.3, -0.9, -2.0]] {
        assert_eq!(
            restored.act_deterministic(&obs),
            ppo.act_deterministic(&obs)
        );
    }
    // A truncated weights-only file is an error, not a short policy.
    let bytes = std::fs::read(&lean_path).unwrap();
    std::fs::write(&lean_path, &bytes[..bytes.len() - 4]).unwrap();
    assert!(checkpoint::load(&lean_path).is_err());
    std::fs::remove_dir_all(&dir).ok();
}
