//! The kick episode in-process: termination rules (fall, kick window, 88 cycles), bit-for-bit
//! reproducibility of snapshot resets, and the ball's rest prediction against the simulation
//! itself rolling the ball out.

use std::sync::Arc;
use std::sync::atomic::Ordering;

use agent::kick::in_process::InProcessTransport;
use agent::kick::percept::KickPercept;
use agent::kick::scripted::scripted_kick;
use agent::kick::{KickCounters, KickEnv, KickSettings, KickTransport, OBS_SIZE};
use trainer::{Task, TaskGrid, UniformSource};

fn task(distance: f64) -> Task {
    Task {
        cell: 0,
        distance,
        direction_deg: 0.0,
        rel_x: trainer::grid::DEFAULT_REL.0,
        rel_y: trainer::grid::DEFAULT_REL.1,
    }
}

fn env(settings: &KickSettings, seed: u64) -> (KickEnv, Arc<KickCounters>) {
    let counters = Arc::new(KickCounters::default());
    let transport = InProcessTransport::new(settings, seed).expect("a standing robot");
    let env = KickEnv::new(
        settings.clone(),
        Box::new(transport),
        Box::new(UniformSource::new(TaskGrid::distance_direction(), seed)),
        counters.clone(),
    );
    (env, counters)
}

#[test]
fn a_still_robot_stands_through_the_kick_window_and_the_88_cycles() {
    let settings = KickSettings::default();
    let (mut env, counters) = env(&settings, 1);
    let mut decisions = 0;
    let outcome = env
        .run_episode(task(5.0), 7, |_| {
            decisions += 1;
            vec![0.0; 14]
        })
        .unwrap();
    assert_eq!(decisions, 18, "one decision per kick cycle");
    assert!(!outcome.fell, "{outcome:?}");
    assert_eq!(outcome.survived, 88);
    assert_eq!(counters.cycles.load(Ordering::Relaxed), 88);
    assert_eq!(counters.decisions.load(Ordering::Relaxed), 18);
    // The ball was not touched: d = d0 and the reward 0 (within the ball's settling).
    assert!(outcome.rest[0].hypot(outcome.rest[1]) < 0.05, "{outcome:?}");
    assert!(outcome.reward.abs() < 1.0, "{outcome:?}");

    // A shorter window: as many decisions as it has cycles, still 88 cycles in all.
    let short = KickSettings {
        kick_cycles: 12,
        ..KickSettings::default()
    };
    let (mut env, counters) = self::env(&short, 1);
    let mut decisions = 0;
    env.run_episode(task(5.0), 7, |_| {
        decisions += 1;
        vec![0.0; 14]
    })
    .unwrap();
    assert_eq!(decisions, 12);
    assert_eq!(counters.cycles.load(Ordering::Relaxed), 88);
}

#[test]
fn a_fall_ends_the_episode_and_costs_the_cycles_not_stood() {
    let settings = KickSettings::default();
    let (mut env, counters) = env(&settings, 2);
    // Every hip pitch and knee full speed one way: the robot folds and falls.
    let outcome = env
        .run_episode(task(5.0), 3, |_| {
            let mut a = vec![0.0; 14];
            for k in [2, 3, 9, 10] {
                a[k] = 1.0;
            }
            a
        })
        .unwrap();
    assert!(outcome.fell, "{outcome:?}");
    assert!(outcome.survived < 88, "{outcome:?}");
    let cycles = counters.cycles.load(Ordering::Relaxed) as u32;
    assert_eq!(
        outcome.survived,
        cycles - 1,
        "s counts the cycles before the fall"
    );
    let penalty = 25.0 * (1.0 - f64::from(outcome.survived) / 88.0);
    let distance_term = 100.0 * (5.0 - outcome.miss) / 5.0;
    assert!((outcome.reward - (distance_term - penalty)).abs() < 1e-9);
    assert!(penalty > 0.0);
}

#[test]
fn restored_episodes_repeat_bit_for_bit_and_reseeding_changes_the_noise() {
    let settings = KickSettings::default();
    // The ball 1 m ahead, where the camera sees it (vision noise shows in the observation).
    let seen = Task {
        rel_x: -1.0,
        ..task(6.0)
    };
    let record = |env: &mut KickEnv, seed: u64| {
        let mut trace: Vec<f32> = Vec::new();
        let mut k = 0;
        env.run_episode(seen, seed, |obs| {
            trace.extend_from_slice(obs);
            let a = scripted_kick(k, 18).map(|v| v / 6.1395).to_vec();
            k += 1;
            a
        })
        .unwrap();
        trace
    };
    let (mut env, _) = env(&settings, 3);
    let first = record(&mut env, 11);
    let again = record(&mut env, 11);
    assert_eq!(first.len(), 18 * OBS_SIZE);
    assert!(
        first
            .iter()
            .zip(&again)
            .all(|(a, b)| a.to_bits() == b.to_bits()),
        "the same seed after a restore gives the same episode"
    );
    let other = record(&mut env, 12);
    assert_ne!(first, other, "another seed, other vision noise");
}

#[test]
fn the_rest_prediction_matches_the_simulation_rolling_the_ball_out() {
    let settings = KickSettings::default();
    let mut transport = InProcessTransport::new(&settings, 4).unwrap();
    let ball = [0.18, -0.05];
    // Kick with the scripted kick, then hold still; predict after 88 cycles, then let the full
    // simulation run on for 8 s.
    let mut percept = KickPercept::default();
    transport.begin(ball, 5, &mut percept).unwrap();
    for k in 0..88 {
        let v = if k < 18 {
            scripted_kick(k, 18)
        } else {
            [0.0; 14]
        };
        transport.cycle(&v, &mut percept).unwrap();
    }
    let predicted = transport.ball_rest().unwrap();
    for _ in 0..400 {
        transport.cycle(&[0.0; 14], &mut percept).unwrap();
    }
    let state = transport.ball_state();
    let start = transport.to_field(ball);
    let rolled =
        transport.field_to_robot([state.position.x - start[0], state.position.y - start[1]]);
    let error = (predicted[0] - rolled[0]).hypot(predicted[1] - rolled[1]);
    println!("predicted {predicted:?}, rolled out {rolled:?}");
    assert!(
        rolled[0].hypot(rolled[1]) > 0.3,
        "the scripted kick moves the ball"
    );
    assert!(
        error < 0.2,
        "predicted {predicted:?}, rolled out {rolled:?}"
    );
}

#[test]
fn the_committed_checkpoint_kicks_4_m_ahead() {
    let assets = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    let settings = KickSettings::from_toml_str(
        &std::fs::read_to_string(assets.join("settings.toml")).unwrap(),
    )
    .unwrap();
    let mut policy = agent::kick::policy::KickPolicy::load(&assets.join("kick.ckpt")).unwrap();
    let (mut env, _) = env(&settings, 6);
    let task = Task {
        direction_deg: 5.0,
        ..task(4.0)
    };
    let mut total = 0.0;
    for seed in 0..5 {
        let o = env.run_episode(task, seed, |obs| policy.act(obs)).unwrap();
        println!("{o:?}");
        total += o.reward;
    }
    // eval-kick --reps 100 measured 84 for this cell; the baselines score at most 1.
    assert!(total / 5.0 > 40.0, "mean reward {}", total / 5.0);
}

/// `KickEnv::defer_endings`: the stand phase and reward of an episode run later on the simulation
/// it ran in, while the environment goes on with its next episode on a spare one; the rewards and
/// observations are those of endings in place, bit for bit.
#[test]
fn deferred_endings_give_the_rewards_and_observations_of_endings_in_place() {
    use ppo::vec_env::VecEnv;
    let settings = KickSettings {
        residual_kick: true,
        ..KickSettings::default()
    };
    let run = |defer: bool| {
        let envs = (0..2)
            .map(|i| {
                let (mut e, _) = env(&settings, 3 + i);
                e.defer_endings(defer);
                e
            })
            .collect();
        let (mut v, first) = VecEnv::new(envs, 2, 11).unwrap();
        let (mut rewards, mut observations, mut deferred) = (Vec::new(), first, 0);
        for _ in 0..40 {
            // The scripted kick alone: it moves the ball and often falls.
            let s = v.step(&[0.0f32; 28]).unwrap();
            rewards.push(s.rewards.clone());
            observations.extend(s.obs);
            deferred += s.deferred.iter().filter(|d| **d).count();
        }
        for s in v.settle().unwrap() {
            rewards[s.step][s.env] = s.reward;
        }
        (rewards, observations, deferred)
    };
    let (in_place, obs_in_place, none) = run(false);
    let (later, obs_later, some) = run(true);
    assert_eq!(none, 0);
    assert!(some >= 2, "two environments end episodes within 40 steps");
    assert_eq!(in_place, later);
    assert_eq!(obs_in_place, obs_later);
    assert!(
        in_place.iter().flatten().any(|r| r.abs() > 1.0),
        "the scripted kick earns rewards: {in_place:?}"
    );
}
