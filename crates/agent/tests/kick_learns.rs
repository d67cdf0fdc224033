//! `train-kick` end to end in-process: on one easy cell (2 m straight ahead) the mean reward rises
//! by a stated margin within a stated number of episodes (fixed seed), and a run resumes from its
//! checkpoint.

use std::path::{Path, PathBuf};

use agent::kick::KickSettings;
use agent::kick::train::{Door, TrainOptions, train_kick};
use trainer::TaskGrid;
use trainer::grid::{Axis, DEFAULT_REL, Fixed, Param};

/// The PPO overrides of the project's kick runs.
const PPO: &str = include_str!("../configs/kick-ppo.toml");

fn easy_grid() -> TaskGrid {
    TaskGrid {
        name: "easy".into(),
        rows: Axis {
            param: Param::Direction,
            values: vec![0.0],
        },
        columns: Axis {
            param: Param::Distance,
            values: vec![2.0],
        },
        fixed: Fixed {
            distance: 2.0,
            direction_deg: 0.0,
            rel_x: DEFAULT_REL.0,
            rel_y: DEFAULT_REL.1,
        },
    }
}

fn options(out: PathBuf, episodes: u64, resume: bool) -> TrainOptions {
    TrainOptions {
        grid: easy_grid(),
        episodes,
        threads: 2,
        envs: 8,
        seed: 3,
        out,
        door: Door::InProcess,
        trainer: None,
        resume,
        settings: KickSettings::default(),
        ppo_toml: Some(PPO.to_string()),
        checkpoint_every: 5,
        progress: false,
    }
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sparkrl-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// The `mean_reward_iteration` column of a run's CSV, with each iteration's episode count.
fn iteration_means(out: &Path) -> Vec<(u64, f64)> {
    let text = std::fs::read_to_string(out.join("train.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let (episodes, mean) = (col("episodes"), col("mean_reward_iteration"));
    lines
        .filter_map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            Some((f[episodes].parse().ok()?, f[mean].parse().ok()?))
        })
        .collect()
}

#[test]
fn the_mean_reward_on_an_easy_cell_rises_by_20_within_4000_episodes() {
    let out = scratch("kick-learns");
    let summary = train_kick(&options(out.clone(), 4000, false)).unwrap();
    let means = iteration_means(&out);
    let first: f64 = means[..5].iter().map(|m| m.1).sum::<f64>() / 5.0;
    let last: f64 = means[means.len() - 5..].iter().map(|m| m.1).sum::<f64>() / 5.0;
    println!(
        "{} episodes, {} cycles in {:.1} s: first 5 iterations {first:.1}, last 5 {last:.1}",
        summary.episodes, summary.env_steps, summary.wall_seconds
    );
    println!("{}", summary.done_line());
    assert!(summary.episodes >= 4000);
    assert!(
        last > first + 20.0,
        "the mean reward went from {first:.1} to {last:.1}"
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_run_resumes_from_its_checkpoint() {
    let out = scratch("kick-resume");
    let a = train_kick(&options(out.clone(), 200, false)).unwrap();
    assert!(out.join("kick.ckpt").exists() && out.join("train.csv").exists());
    let lines = |p: &Path| {
        std::fs::read_to_string(p.join("train.csv"))
            .unwrap()
            .lines()
            .count()
    };
    let before = lines(&out);
    let b = train_kick(&options(out.clone(), 400, true)).unwrap();
    assert!(b.episodes >= 400 && a.episodes < 400);
    // It went on from the checkpoint: the CSV was appended to, its iterations and episode
    // counts carry on across the resume without a restart.
    assert!(lines(&out) > before);
    let text = std::fs::read_to_string(out.join("train.csv")).unwrap();
    let rows: Vec<(u64, u64)> = text
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[0].parse().unwrap(), f[1].parse().unwrap())
        })
        .collect();
    for pair in rows.windows(2) {
        assert_eq!(pair[1].0, pair[0].0 + 1, "iterations {rows:?}");
        assert!(pair[1].1 > pair[0].1, "episodes {rows:?}");
    }
    let _ = std::fs::remove_dir_all(&out);
}

/// `train.csv` without its timing columns (wall, acting and learning seconds).
fn csv_without_timings(out: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(out.join("train.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let timing: Vec<usize> = header
        .iter()
        .enumerate()
        .filter(|(_, h)| h.ends_with("_seconds"))
        .map(|(i, _)| i)
        .collect();
    assert_eq!(timing.len(), 3, "{header:?}");
    text.lines()
        .map(|l| {
            l.split(',')
                .enumerate()
                .filter(|(i, _)| !timing.contains(i))
                .map(|(_, f)| f)
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect()
}

#[test]
fn a_seed_gives_the_same_log_and_weights_whatever_the_threads_timing() {
    // More episodes than the 1000 the logged mean covers, so the window rolls and its contents
    // depend on the order of the episodes, which the two env threads finish in varying order.
    let (a, b) = (scratch("kick-same-a"), scratch("kick-same-b"));
    train_kick(&options(a.clone(), 1300, false)).unwrap();
    train_kick(&options(b.clone(), 1300, false)).unwrap();
    let (log_a, log_b) = (csv_without_timings(&a), csv_without_timings(&b));
    assert!(log_a.len() > 10);
    for (row_a, row_b) in log_a.iter().zip(&log_b) {
        assert_eq!(row_a, row_b);
    }
    assert_eq!(log_a.len(), log_b.len());
    assert_eq!(
        std::fs::read(a.join("kick.ckpt")).unwrap(),
        std::fs::read(b.join("kick.ckpt")).unwrap()
    );
    let _ = std::fs::remove_dir_all(&a);
    let _ = std::fs::remove_dir_all(&b);
}
