//! The in-process door's typed percepts say what the text says, bit for bit: two simulations of
//! the same seed, one writing text (parsed by `KickPercept::parse`, as over TCP) and one typed
//! percepts (read by `kick::typed`), driven by the same random commands with vision noise on, give
//! equal percepts every cycle, the ball in and out of view, the robot standing and falling; and
//! whole episodes through `KickEnv` give the same observations and rewards.

use std::sync::Arc;

use agent::kick::env::MAX_JOINT_SPEED;
use agent::kick::in_process::InProcessTransport;
use agent::kick::percept::KickPercept;
use agent::kick::{KickCounters, KickEnv, KickSettings, KickTransport, OBS_SIZE};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use soccer::PerceptForm;
use trainer::{Task, TaskGrid, UniformSource};

/// Bit-level equality: `Debug` of an `f32` tells `-0.0` from `0.0` and every value from the next.
fn same(a: &KickPercept, b: &KickPercept) -> bool {
    format!("{a:?}") == format!("{b:?}")
}

#[test]
fn typed_percepts_equal_the_parsed_text_over_random_runs() {
    let settings = KickSettings::default();
    assert!(
        settings.game.vision_noise,
        "the noise is part of what is compared"
    );
    let mut text = InProcessTransport::with_form(&settings, 7, PerceptForm::Text).unwrap();
    let mut typed = InProcessTransport::with_form(&settings, 7, PerceptForm::Typed).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (mut a, mut b) = (KickPercept::default(), KickPercept::default());
    let (mut cycles, mut seen, mut unseen, mut feet, mut no_feet) = (0, 0, 0, 0, 0);
    for episode in 0..16u64 {
        // Ahead, beside, behind and far away: in and out of the camera's view.
        let ball = match episode % 4 {
            0 => [rng.random_range(0.1..0.3), rng.random_range(-0.1..0.1)],
            1 => [rng.random_range(-0.2..0.2), rng.random_range(1.0..3.0)],
            2 => [rng.random_range(-2.0..-0.5), rng.random_range(-0.5..0.5)],
            _ => [rng.random_range(2.0..8.0), rng.random_range(-3.0..3.0)],
        };
        text.begin(ball, episode, &mut a).unwrap();
        typed.begin(ball, episode, &mut b).unwrap();
        assert!(same(&a, &b), "episode {episode} begin:\n{a:?}\n{b:?}");
        // Gentle commands keep it standing a while; strong ones make it fall.
        let strength = [0.3, 1.0, 3.0, MAX_JOINT_SPEED][episode as usize % 4] as f32;
        for k in 0..60 {
            let legs: [f32; 14] = std::array::from_fn(|_| rng.random_range(-strength..strength));
            text.cycle(&legs, &mut a).unwrap();
            typed.cycle(&legs, &mut b).unwrap();
            assert!(same(&a, &b), "episode {episode} cycle {k}:\n{a:?}\n{b:?}");
            cycles += 1;
            if a.vision {
                if a.ball.is_some() {
                    seen += 1;
                } else {
                    unseen += 1;
                }
            }
            if a.feet.iter().any(Option::is_some) {
                feet += 1;
            } else {
                no_feet += 1;
            }
        }
    }
    println!(
        "{cycles} cycles: ball seen {seen}, not seen {unseen} (vision cycles); feet touching \
         {feet}, in the air {no_feet}"
    );
    assert!(seen > 20 && unseen > 20, "seen {seen} unseen {unseen}");
    assert!(
        feet > 100 && no_feet > 5,
        "feet {feet} in the air {no_feet}"
    );
}

#[test]
fn whole_episodes_with_typed_percepts_repeat_those_with_text() {
    let settings = KickSettings::default();
    let env = |form| {
        KickEnv::new(
            settings.clone(),
            Box::new(InProcessTransport::with_form(&settings, 3, form).unwrap()),
            Box::new(UniformSource::new(TaskGrid::distance_direction(), 1)),
            Arc::new(KickCounters::default()),
        )
    };
    let (mut text, mut typed) = (env(PerceptForm::Text), env(PerceptForm::Typed));
    let task = Task {
        cell: 0,
        distance: 3.0,
        direction_deg: -10.0,
        rel_x: -0.18,
        rel_y: 0.05,
    };
    for seed in 0..4u64 {
        let run = |env: &mut KickEnv| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut observations = Vec::new();
            let outcome = env
                .run_episode(task, seed, |obs| {
                    assert_eq!(obs.len(), OBS_SIZE);
                    observations.extend(obs.iter().map(|x| x.to_bits()));
                    (0..14).map(|_| rng.random_range(-1.0..1.0)).collect()
                })
                .unwrap();
            (outcome, observations)
        };
        let (a, b) = (run(&mut text), run(&mut typed));
        assert_eq!(
            a.0.reward.to_bits(),
            b.0.reward.to_bits(),
            "{:?} {:?}",
            a.0,
            b.0
        );
        assert_eq!(a.0, b.0);
        assert!(a.1 == b.1, "the observations differ (seed {seed})");
    }
}
