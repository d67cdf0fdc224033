//! Baselines of the kick problem and the in-process episode's speed without learning:
//! standing still, random actions, and the scripted kick squeezed into the kick window, each over
//! uniform random tasks of the distance x direction grid, on one thread.
//!
//! `cargo run -p agent --release --example kick_baselines -- [EPISODES]`

use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::Instant;

use agent::kick::env::MAX_JOINT_SPEED;
use agent::kick::in_process::InProcessTransport;
use agent::kick::scripted::scripted_kick;
use agent::kick::{KickCounters, KickEnv, KickSettings};
use rand::{Rng, SeedableRng};
use trainer::{TaskGrid, TaskSource, UniformSource};

fn main() -> anyhow::Result<()> {
    let episodes: u32 = std::env::args()
        .nth(1)
        .map(|a| a.parse())
        .transpose()?
        .unwrap_or(500);
    let settings = KickSettings::default();
    let grid = TaskGrid::distance_direction();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    // The in-process reset: snapshot restore, reseed, ball placement, first percept.
    let mut transport = InProcessTransport::new(&settings, 1)?;
    let mut percept = agent::kick::percept::KickPercept::default();
    let resets = 20_000;
    let started = Instant::now();
    for k in 0..resets {
        use agent::kick::KickTransport;
        transport.begin([0.18, -0.05], k, &mut percept)?;
        std::hint::black_box(&percept);
    }
    println!(
        "reset (restore, reseed, place the ball): {:.2} us each over {resets}",
        1e6 * started.elapsed().as_secs_f64() / f64::from(resets as u32)
    );
    for name in ["stand still", "random", "scripted kick"] {
        let counters = Arc::new(KickCounters::default());
        let mut env = KickEnv::new(
            settings.clone(),
            Box::new(InProcessTransport::new(&settings, 1)?),
            Box::new(UniformSource::new(grid.clone(), 2)),
            counters.clone(),
        );
        let mut tasks = UniformSource::new(grid.clone(), 3);
        let (mut reward, mut falls, mut kick) = (0.0, 0, 0.0);
        let started = Instant::now();
        for e in 0..episodes {
            let task = tasks.next_task()?;
            let mut k = 0;
            let o = env.run_episode(task, u64::from(e), |_| {
                let a: Vec<f32> = match name {
                    "stand still" => vec![0.0; 14],
                    "random" => (0..14).map(|_| rng.random_range(-1.0..1.0)).collect(),
                    _ => scripted_kick(k, settings.kick_cycles)
                        .iter()
                        .map(|v| v / MAX_JOINT_SPEED as f32)
                        .collect(),
                };
                k += 1;
                a
            })?;
            reward += o.reward;
            falls += u32::from(o.fell);
            kick += o.rest[0].hypot(o.rest[1]);
        }
        let seconds = started.elapsed().as_secs_f64();
        let cycles = counters.cycles.load(Ordering::Relaxed);
        let n = f64::from(episodes);
        println!(
            "{name:>14}: mean reward {:7.2}  falls {:5.1}%  ball moved {:5.2} m  ({} cycles in {:.2} s: {:.0} cycles/s, {:.1} us a cycle, one thread)",
            reward / n,
            100.0 * f64::from(falls) / n,
            kick / n,
            cycles,
            seconds,
            cycles as f64 / seconds,
            1e6 * seconds / cycles as f64
        );
    }
    Ok(())
}
