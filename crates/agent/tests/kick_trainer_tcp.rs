//! The real student against a curriculum trainer over TCP: `train-kick --trainer ADDR` with the
//! trainer served by the same code as `spark-trainer serve` (the trainer crate's `TrainerServer`),
//! adversarial SCL on a 2 x 2 grid. Every episode the student trains is one task asked for and one
//! reward reported, on the cell the trainer picked.

use std::path::PathBuf;

use agent::kick::KickSettings;
use agent::kick::reward as kick_reward;
use agent::kick::train::{Door, TrainOptions, train_kick};
use trainer::grid::{Axis, DEFAULT_REL, Fixed, Param};
use trainer::server::{ServerOptions, TrainerServer};
use trainer::{RewardKind, SharedTrainer, StrategyConfig, TaskGrid, Trainer, TrainerConfig};

const PPO: &str = include_str!("../configs/kick-ppo.toml");

fn small_grid() -> TaskGrid {
    TaskGrid {
        name: "two-by-two".into(),
        rows: Axis {
            param: Param::Direction,
            values: vec![0.0, 30.0],
        },
        columns: Axis {
            param: Param::Distance,
            values: vec![2.0, 4.0],
        },
        fixed: Fixed {
            distance: 2.0,
            direction_deg: 0.0,
            rel_x: DEFAULT_REL.0,
            rel_y: DEFAULT_REL.1,
        },
    }
}

#[test]
fn train_kick_takes_its_tasks_from_a_trainer_over_tcp_and_reports_every_episode() {
    let grid = small_grid();
    let planned = 300;
    let config = TrainerConfig::new(
        StrategyConfig::from_name("scl").unwrap(),
        RewardKind::from_name("adversarial").unwrap(),
        planned,
        7,
    );
    let shared = SharedTrainer::new(Trainer::new(grid.clone(), config).unwrap());
    let server = TrainerServer::bind("127.0.0.1:0", shared.clone(), ServerOptions::default())
        .unwrap()
        .spawn()
        .unwrap();
    let out: PathBuf =
        std::env::temp_dir().join(format!("sparkrl-kick-tcp-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let envs = 4;
    let summary = train_kick(&TrainOptions {
        grid: grid.clone(),
        episodes: planned,
        threads: 1,
        envs,
        seed: 5,
        out: out.clone(),
        door: Door::InProcess,
        trainer: Some(server.address().to_string()),
        resume: false,
        settings: KickSettings::default(),
        ppo_toml: Some(PPO.to_string()),
        checkpoint_every: 100,
        progress: false,
    })
    .unwrap();
    assert!(summary.episodes >= planned);

    let trainer = shared.lock();
    let counters = trainer.counters();
    // Every finished episode was reported; at most one task per environment was still open when
    // the run stopped, and those are the only ones not reported.
    assert_eq!(counters.reported, summary.episodes, "{counters:?}");
    assert!(
        counters.issued >= counters.reported && counters.issued <= counters.reported + envs as u64,
        "{counters:?}"
    );
    let table = trainer.table();
    assert_eq!(table.picks().iter().sum::<u64>(), counters.issued);
    assert_eq!(table.reports().iter().sum::<u64>(), counters.reported);
    // The trainer's observation of each trained cell is a mean of student rewards, so within the
    // reward's range: at most 100 (the ball at the target, the robot up all along); at least
    // -25 - 100 * r / d0, with d0 the cell's distance and r the farthest the ball can rest from its
    // start (a fall costs at most 25, and the miss is at most d0 + r: the ball kicked away from the
    // target). The ball cannot leave the field: r is at most the field's diagonal.
    let field = soccer::SimConfig::default();
    let field_diagonal = field.field_length.hypot(field.field_width);
    for cell in 0..grid.cells() {
        if table.reports()[cell] > 0 {
            let seen = table.observation(cell);
            let d0 = grid.task(cell).distance;
            let lowest =
                -kick_reward::FALL_WEIGHT - kick_reward::DISTANCE_WEIGHT * field_diagonal / d0;
            assert!(
                seen.is_finite() && (lowest..=100.0).contains(&seen),
                "cell {cell} ({d0} m): {seen}"
            );
        }
    }
    // Adversarial SCL on four cells still tries each of them.
    assert!(table.picks().iter().all(|&p| p > 0), "{:?}", table.picks());
    drop(trainer);
    server.stop();
    let _ = std::fs::remove_dir_all(&out);
}
