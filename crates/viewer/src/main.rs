//! `spark-viewer`: a browser viewer for SimSpark-compatible servers and recorded monitor logs.

use std::net::{IpAddr, SocketAddr};
use std::path::PathBuf;
use std::sync::mpsc;
use std::time::Duration;

use anyhow::Context;
use clap::Parser;

use viewer::feed::frame_slot;
use viewer::live::{self, LiveOptions};
use viewer::replay::{self, MonitorLog, Player};
use viewer::web::WebServer;

/// Watch a RoboCup 3D game in the browser: live from a server's monitor port, or from a
/// recorded monitor log.
///
/// The viewer is one monitor of the server (spark-server or rcssserver3d) and serves a page at
/// http://BIND:PORT/ that any number of browser tabs can open; each tab gets the latest state,
/// so a slow tab never slows the server. When the server goes away the page says so and the
/// viewer reconnects. With --log it plays a monitor log (one monitor message per line, as
/// rcssserver3d's monitor logger and `spark-server --monitor-log` write it) with play/pause,
/// speed and a time slider.
#[derive(Parser, Debug)]
#[command(version, about, long_about)]
struct Cli {
    /// The server's monitor port, HOST:PORT.
    #[arg(long, default_value = "127.0.0.1:3200", conflicts_with = "log")]
    server: String,
    /// Play this monitor log instead of connecting to a server.
    #[arg(long, value_name = "FILE")]
    log: Option<PathBuf>,
    /// Port of the web page (0 picks a free one).
    #[arg(long, default_value_t = 8080)]
    port: u16,
    /// Address the page listens on (0.0.0.0 to watch from other machines).
    #[arg(long, default_value = "127.0.0.1")]
    bind: IpAddr,
    /// Seconds between attempts to reach the server.
    #[arg(long, default_value_t = 1.0)]
    retry_seconds: f64,
    /// Largest accepted monitor message in bytes.
    #[arg(long, default_value_t = sexp::DEFAULT_MAX_FRAME)]
    max_frame: usize,
    /// With --log: start playing at once (otherwise paused at the start).
    #[arg(long, requires = "log")]
    autoplay: bool,
    /// Serve the page's files (index.html, viewer.js, vendor/three/...) from this directory
    /// where it has them, instead of the ones built in: for working on the page, or measuring
    /// another version of it, without rebuilding.
    #[arg(long, value_name = "DIR")]
    page_dir: Option<PathBuf>,
}

fn main() -> anyhow::Result<()> {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
        )
        .with_writer(std::io::stderr)
        .init();
    let cli = Cli::parse();
    anyhow::ensure!(
        cli.retry_seconds.is_finite() && cli.retry_seconds > 0.0,
        "--retry-seconds must be a positive number"
    );
    let slot = frame_slot();
    let (controls, source) = match &cli.log {
        Some(path) => {
            let log = MonitorLog::open(path)?;
            for problem in &log.problems {
                tracing::warn!("{}: {problem}", path.display());
            }
            tracing::info!(
                messages = log.entries().len(),
                seconds = log.duration(),
                "log read"
            );
            let mut player = Player::new(log);
            if cli.autoplay {
                player.control(replay::Control::Play);
            }
            let (tx, rx) = mpsc::channel();
            let slot = slot.clone();
            let name = path.display().to_string();
            std::thread::Builder::new()
                .name("log-player".into())
                .spawn(move || replay::run(player, name, rx, &slot))
                .context("starting the log player")?;
            (Some(tx), format!("log {}", path.display()))
        }
        None => {
            let options = LiveOptions {
                server: cli.server.clone(),
                max_frame: cli.max_frame,
                retry: Duration::from_secs_f64(cli.retry_seconds),
            };
            let slot = slot.clone();
            std::thread::Builder::new()
                .name("monitor".into())
                .spawn(move || live::run(&options, &slot))
                .context("starting the monitor connection")?;
            (None, format!("server {}", cli.server))
        }
    };
    let mut web = WebServer::bind(SocketAddr::new(cli.bind, cli.port), slot, controls)?;
    if let Some(dir) = cli.page_dir {
        anyhow::ensure!(
            dir.is_dir(),
            "--page-dir {} is not a directory",
            dir.display()
        );
        web = web.with_page_dir(dir);
    }
    let addr = web.addr().context("the web server has no IP address")?;
    println!("spark-viewer serving http://{addr}/ ({source})");
    tracing::info!(%addr, "page ready");
    web.serve();
    Ok(())
}
