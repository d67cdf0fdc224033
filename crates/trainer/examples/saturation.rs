//! Where the random baseline's quality stops rising with the SYNTHETIC student (sizes the budgets): the
//! quality every `step` episodes for a few seeds, and the first episode count after which it never gains
//! more than 0.5% of its final value per `step`.
//!
//! `cargo run --release -p trainer --example saturation -- [max_episodes] [step] [seeds]`

use trainer::source::TaskSource;
use trainer::synthetic::{SyntheticConfig, SyntheticStudent};
use trainer::{RewardKind, SharedTrainer, StrategyConfig, TaskGrid, Trainer, TrainerConfig};

fn main() {
    let args: Vec<u64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let max = args.first().copied().unwrap_or(100_000);
    let step = args.get(1).copied().unwrap_or(5_000);
    let seeds = args.get(2).copied().unwrap_or(3);
    let grid = TaskGrid::distance_direction();
    let mut curves = Vec::new();
    for seed in 1..=seeds {
        let config = TrainerConfig::new(StrategyConfig::Random, RewardKind::Friendly, max, seed);
        let shared = SharedTrainer::new(Trainer::new(grid.clone(), config).unwrap());
        let mut source = shared.runner();
        let mut student = SyntheticStudent::new(&grid, SyntheticConfig::default(), seed);
        let mut curve = Vec::new();
        for done in 1..=max {
            let task = source.next_task().unwrap();
            let reward = student.train(task.cell);
            source.report(&task, reward).unwrap();
            if done % step == 0 {
                curve.push(student.quality());
            }
        }
        curves.push(curve);
    }
    let points = curves[0].len();
    let mean: Vec<f64> = (0..points)
        .map(|k| curves.iter().map(|c| c[k]).sum::<f64>() / curves.len() as f64)
        .collect();
    for (k, q) in mean.iter().enumerate() {
        println!("episodes={} quality={q:.3}", (k as u64 + 1) * step);
    }
    let last = *mean.last().unwrap();
    let plateau = (0..points)
        .find(|&k| {
            mean[k..]
                .windows(2)
                .all(|w| w[1] - w[0] < 0.005 * last.abs())
        })
        .map(|k| (k as u64 + 1) * step);
    println!("plateau_episodes={plateau:?} final_quality={last:.3} seeds={seeds}");
}
