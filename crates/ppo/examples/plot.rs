//! Turns a training CSV into a PNG learning curve (mean return against environment steps).
//! `cargo run -p ppo --example plot -- run.csv out.png`

use anyhow::{Context, bail};
use clap::Parser;
use plotters::prelude::*;
use std::path::PathBuf;

/// Plot the mean return column of one or more training CSVs against global_step.
#[derive(Parser)]
struct Cli {
    /// One or more CSV files written by training runs (one line each), then the output PNG.
    #[arg(required = true, num_args = 2.., value_name = "PATH")]
    paths: Vec<PathBuf>,
    /// Plot title.
    #[arg(long, default_value = "PPO learning curve")]
    title: String,
}

fn read_curve(path: &PathBuf) -> anyhow::Result<Vec<(f64, f64)>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().context("empty CSV")?.split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .with_context(|| format!("{} has no {name} column", path.display()))
    };
    let (step_col, ret_col) = (col("global_step")?, col("mean_return")?);
    let mut points = Vec::new();
    for line in lines {
        let fields: Vec<&str> = line.split(',').collect();
        let (Some(s), Some(r)) = (fields.get(step_col), fields.get(ret_col)) else {
            continue;
        };
        if let (Ok(s), Ok(r)) = (s.parse::<f64>(), r.parse::<f64>())
            && s.is_finite()
            && r.is_finite()
        {
            points.push((s, r));
        }
    }
    Ok(points)
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    let mut inputs = cli.paths.clone();
    let Some(output) = inputs.pop().filter(|_| !inputs.is_empty()) else {
        bail!("usage: plot <run.csv>... <out.png>");
    };
    let curves: Vec<(String, Vec<(f64, f64)>)> = inputs
        .iter()
        .map(|p| {
            Ok((
                p.file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default(),
                read_curve(p)?,
            ))
        })
        .collect::<anyhow::Result<_>>()?;
    let all = curves.iter().flat_map(|c| c.1.iter());
    let (mut x_max, mut y_min, mut y_max) = (1.0f64, f64::INFINITY, f64::NEG_INFINITY);
    for &(x, y) in all {
        x_max = x_max.max(x);
        y_min = y_min.min(y);
        y_max = y_max.max(y);
    }
    if !y_min.is_finite() {
        bail!("no mean_return values to plot");
    }
    let pad = ((y_max - y_min) * 0.05).max(1.0);
    let root = BitMapBackend::new(&output, (900, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(&cli.title, ("sans-serif", 24))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..x_max, (y_min - pad)..(y_max + pad))?;
    chart
        .configure_mesh()
        .x_desc("environment steps")
        .y_desc("mean return (last 100 episodes)")
        .draw()?;
    for (i, (name, points)) in curves.iter().enumerate() {
        let color = Palette99::pick(i).to_rgba();
        chart
            .draw_series(LineSeries::new(
                points.iter().copied(),
                color.stroke_width(2),
            ))?
            .label(name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()
        .with_context(|| format!("writing {}", output.display()))?;
    println!("wrote {}", output.display());
    Ok(())
}
