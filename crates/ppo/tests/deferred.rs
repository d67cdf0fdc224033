//! Deferred steps (`Env::take_deferred`): an environment that leaves the reward of its episodes' last
//! steps for later trains to exactly the same weights as the same environment giving it at once, and
//! `VecEnv::settle` hands every deferred step back once, complete.

use ppo::envs::{CartPole, cartpole_v1};
use ppo::vec_env::VecEnv;
use ppo::{
    Action, ActionSpace, Deferred, DeferredOutcome, Env, EnvRng, Ppo, PpoConfig, Preset,
    StepOutcome, TimeLimit,
};

/// CartPole whose terminating steps (not the truncated ones) defer their reward and final observation.
struct Deferring {
    inner: TimeLimit<CartPole>,
    defer: bool,
    ending: Option<Later>,
}

/// A reward and final observation given after three calls of `advance`.
struct Later {
    outcome: DeferredOutcome,
    calls: u32,
}

impl Deferred for Later {
    fn advance(&mut self, _budget: u32) -> Option<DeferredOutcome> {
        self.calls += 1;
        (self.calls >= 3).then(|| self.outcome.clone())
    }
}

impl Env for Deferring {
    fn observation_size(&self) -> usize {
        self.inner.observation_size()
    }
    fn action_space(&self) -> ActionSpace {
        self.inner.action_space()
    }
    fn reset(&mut self, rng: &mut EnvRng, obs: &mut [f32]) {
        self.inner.reset(rng, obs);
    }
    fn step(&mut self, action: Action<'_>, rng: &mut EnvRng, obs: &mut [f32]) -> StepOutcome {
        let outcome = self.inner.step(action, rng, obs);
        if self.defer && outcome.terminated && !outcome.truncated {
            self.ending = Some(Later {
                outcome: DeferredOutcome {
                    reward: outcome.reward,
                    final_obs: obs.to_vec(),
                },
                calls: 0,
            });
            // The placeholder must not matter.
            return StepOutcome {
                reward: f64::NAN,
                ..outcome
            };
        }
        outcome
    }
    fn take_deferred(&mut self) -> Option<Box<dyn Deferred>> {
        self.ending.take().map(|l| Box::new(l) as Box<dyn Deferred>)
    }
}

fn envs(defer: bool, n: usize) -> Vec<Deferring> {
    (0..n)
        .map(|_| Deferring {
            inner: cartpole_v1(),
            defer,
            ending: None,
        })
        .collect()
}

#[test]
fn deferring_the_last_reward_changes_no_weight_and_no_statistic() {
    let run = |defer: bool| {
        let config = PpoConfig {
            n_envs: 4,
            n_steps: 64,
            n_minibatches: 4,
            n_epochs: 2,
            seed: 9,
            env_threads: 2,
            norm_obs: true,
            norm_reward: true,
            ..PpoConfig::preset(Preset::Ppo2)
        };
        let mut ppo = Ppo::new(config, envs(defer, 4)).unwrap();
        let stats: Vec<_> = (0..3).map(|_| ppo.iterate().unwrap()).collect();
        (ppo, stats)
    };
    let (a, sa) = run(false);
    let (b, sb) = run(true);
    assert_eq!(a.net().params(), b.net().params());
    for (x, y) in sa.iter().zip(&sb) {
        assert_eq!(x.counters.episodes, y.counters.episodes);
        assert!(
            x.counters.episodes > 0,
            "random CartPole episodes end quickly"
        );
        assert_eq!(x.mean_return, y.mean_return);
        assert_eq!(x.policy_loss, y.policy_loss);
        assert_eq!(x.value_loss, y.value_loss);
    }
}

#[test]
fn settle_gives_each_deferred_step_once_with_its_reward_and_episode() {
    let (mut v, _) = VecEnv::new(envs(true, 3), 2, 4).unwrap();
    let (mut deferred, mut immediate) = (Vec::new(), 0);
    for t in 0..80 {
        let actions: Vec<f32> = (0..3).map(|e| ((t + e) % 2) as f32).collect();
        let s = v.step(&actions).unwrap();
        for (e, d) in s.deferred.iter().enumerate() {
            if *d {
                assert!(s.terminated[e] && s.final_obs[e].is_none());
                deferred.push((t, e));
            }
        }
        immediate += s.episodes.len();
    }
    assert!(
        !deferred.is_empty(),
        "some CartPole episodes end in 80 steps"
    );
    assert_eq!(immediate, 0, "every episode ended by termination here");
    let settled = v.settle().unwrap();
    let got: Vec<(usize, usize)> = settled.iter().map(|s| (s.step, s.env)).collect();
    assert_eq!(got, deferred);
    for s in &settled {
        // CartPole pays 1 a step, the last one included.
        assert_eq!(s.reward, 1.0);
        assert_eq!(s.episode.total_reward, f64::from(s.episode.length));
        assert_eq!(s.final_obs.len(), 4);
    }
    assert!(v.settle().unwrap().is_empty(), "nothing is given twice");
}
