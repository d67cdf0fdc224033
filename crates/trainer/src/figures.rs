//! The report's figures as PNG (plotters): per-cell quality of the baseline (paper fig. 3), each
//! configuration's per-cell delta to the baseline (figs. 5 and 7), exploration counts per cell (figs. 6 and
//! 8), and the student learning curves per configuration (fig. 4, which shows why learning curves mislead).
//! Per-cell values are means across seeds.

use crate::grid::TaskGrid;
use crate::run::RunResult;
use plotters::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

type Failure = Box<dyn std::error::Error>;

/// The mean across runs of a per-cell vector (`None` when no run has it).
fn mean_cells(
    runs: &[RunResult],
    get: impl Fn(&RunResult) -> Option<Vec<f64>>,
) -> Option<Vec<f64>> {
    let all: Vec<Vec<f64>> = runs.iter().filter_map(get).collect();
    let first = all.first()?;
    Some(
        (0..first.len())
            .map(|c| all.iter().map(|v| v[c]).sum::<f64>() / all.len() as f64)
            .collect(),
    )
}

/// A colour for `t` in [0, 1]: white to dark blue (`diverging`: red below 0.5, blue above).
fn colour(t: f64, diverging: bool) -> RGBColor {
    let t = t.clamp(0.0, 1.0);
    let mix = |a: f64, b: f64, s: f64| (a + (b - a) * s).round() as u8;
    if diverging {
        if t < 0.5 {
            let s = 1.0 - 2.0 * t;
            RGBColor(
                mix(255.0, 200.0, s),
                mix(255.0, 30.0, s),
                mix(255.0, 30.0, s),
            )
        } else {
            let s = 2.0 * t - 1.0;
            RGBColor(
                mix(255.0, 30.0, s),
                mix(255.0, 60.0, s),
                mix(255.0, 200.0, s),
            )
        }
    } else {
        RGBColor(
            mix(255.0, 20.0, t),
            mix(255.0, 60.0, t),
            mix(255.0, 150.0, t),
        )
    }
}

/// An axis label at the centre of a cell's segment.
fn label(segment: &SegmentValue<usize>, values: &[f64]) -> String {
    match segment {
        SegmentValue::CenterOf(i) => values.get(*i).map_or(String::new(), |v| format!("{v}")),
        _ => String::new(),
    }
}

/// A heatmap of one value per cell: columns (x) the grid's second axis, rows (y) its first.
fn heatmap(
    path: &Path,
    grid: &TaskGrid,
    values: &[f64],
    title: &str,
    diverging: bool,
) -> Result<(), Failure> {
    let rows = grid.rows.values.len();
    let columns = grid.columns.values.len();
    let (lo, hi) = if diverging {
        let m = values.iter().fold(1e-9f64, |m, v| m.max(v.abs()));
        (-m, m)
    } else {
        let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        (lo, if hi > lo { hi } else { lo + 1.0 })
    };
    let root = BitMapBackend::new(path, (760, 640)).into_drawing_area();
    root.fill(&WHITE)?;
    let caption = format!("{title} (range {lo:.1} .. {hi:.1})");
    let mut chart = ChartBuilder::on(&root)
        .caption(caption, ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d((0..columns).into_segmented(), (0..rows).into_segmented())?;
    let (xs, ys) = (grid.columns.values.clone(), grid.rows.values.clone());
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(format!("{:?}", grid.columns.param))
        .y_desc(format!("{:?}", grid.rows.param))
        .x_labels(columns)
        .y_labels(rows)
        .x_label_formatter(&|s| label(s, &xs))
        .y_label_formatter(&|s| label(s, &ys))
        .draw()?;
    chart.draw_series((0..rows * columns).map(|cell| {
        let (r, c) = (cell / columns, cell % columns);
        let t = (values[cell] - lo) / (hi - lo);
        let corner = |c, r| (SegmentValue::Exact(c), SegmentValue::Exact(r));
        Rectangle::new(
            [corner(c, r), corner(c + 1, r + 1)],
            colour(t, diverging).filled(),
        )
    }))?;
    root.present()?;
    Ok(())
}

/// Mean learning curves (mean student reward per block of episodes) of every configuration.
fn curves(path: &Path, runs: &BTreeMap<String, Vec<RunResult>>) -> Result<(), Failure> {
    let mut lines: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    for (label, results) in runs {
        let Some(first) = results.first() else {
            continue;
        };
        let points = first.curve.len();
        if points == 0 {
            continue;
        }
        let block = first.spec.trainer.planned_episodes as f64 / points as f64;
        let line = (0..points)
            .map(|k| {
                let ys: Vec<f64> = results
                    .iter()
                    .filter_map(|r| r.curve.get(k).copied())
                    .collect();
                (
                    (k as f64 + 1.0) * block,
                    ys.iter().sum::<f64>() / ys.len().max(1) as f64,
                )
            })
            .collect();
        lines.push((label.clone(), line));
    }
    let ys = lines.iter().flat_map(|l| l.1.iter().map(|p| p.1));
    let (lo, hi) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
        (a.min(y), b.max(y))
    });
    if !lo.is_finite() {
        return Ok(());
    }
    let x_max = lines
        .iter()
        .flat_map(|l| l.1.last().map(|p| p.0))
        .fold(1.0, f64::max);
    let root = BitMapBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "Student learning curves (mean reward of training episodes)",
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..x_max, (lo - 2.0)..(hi + 2.0))?;
    chart
        .configure_mesh()
        .x_desc("episodes")
        .y_desc("mean student reward")
        .draw()?;
    for (k, (label, line)) in lines.iter().enumerate() {
        let style = Palette99::pick(k).stroke_width(2);
        chart
            .draw_series(LineSeries::new(line.iter().copied(), style))?
            .label(label.clone())
            .legend(move |(x, y)| {
                PathElement::new(
                    vec![(x, y), (x + 20, y)],
                    Palette99::pick(k).stroke_width(2),
                )
            });
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(SeriesLabelPosition::LowerRight)
        .draw()?;
    root.present()?;
    Ok(())
}

/// Writes every figure into `dir`; returns the files written.
pub fn write_all(
    dir: &Path,
    grid: &TaskGrid,
    runs: &BTreeMap<String, Vec<RunResult>>,
) -> Result<Vec<PathBuf>, Failure> {
    std::fs::create_dir_all(dir)?;
    let mut written = Vec::new();
    let baseline = runs
        .get("random")
        .and_then(|r| mean_cells(r, |x| x.cell_quality.clone()));
    if let Some(base) = &baseline {
        let path = dir.join("quality-random.png");
        heatmap(
            &path,
            grid,
            base,
            "Per-cell quality, random baseline (fig. 3)",
            false,
        )?;
        written.push(path);
    }
    for (label, results) in runs {
        if let (Some(base), Some(q)) = (&baseline, mean_cells(results, |x| x.cell_quality.clone()))
            && label != "random"
        {
            let delta: Vec<f64> = q.iter().zip(base).map(|(a, b)| a - b).collect();
            let path = dir.join(format!("delta-{label}.png"));
            let title = format!("{label} minus random, per cell (blue: better)");
            heatmap(&path, grid, &delta, &title, true)?;
            written.push(path);
        }
        if let Some(picks) = mean_cells(results, |x| {
            Some(x.picks.iter().map(|p| *p as f64).collect())
        }) {
            let path = dir.join(format!("picks-{label}.png"));
            heatmap(
                &path,
                grid,
                &picks,
                &format!("{label}: tasks per cell"),
                false,
            )?;
            written.push(path);
        }
    }
    let path = dir.join("curves.png");
    curves(&path, runs)?;
    written.push(path);
    Ok(written)
}
