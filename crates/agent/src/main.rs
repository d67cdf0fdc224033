//! `spark-agent`: client tools for SimSpark-compatible servers.

use anyhow::Context;
use clap::{Parser, Subcommand};

use agent::demo::{self, DemoOptions, KICKER_BEAM, Role};

/// Client tools for a SimSpark-compatible soccer server (spark-server or rcssserver3d).
#[derive(Parser, Debug)]
#[command(version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Join a game, stand, and play the scripted kick of the A4 scenario (or only watch).
    ///
    /// The kicker sets PlayOn and places the ball at (0, -0.05) with trainer commands on the
    /// monitor port, then kicks it with its right foot; it reports how far the ball went, from its
    /// own vision. Use --watch for a second robot that only stands and reports the ball.
    Demo {
        /// Server host.
        #[arg(long, default_value = "127.0.0.1")]
        host: String,
        /// Agent port of the server.
        #[arg(long, default_value_t = 3100)]
        port: u16,
        /// Monitor port of the server (trainer commands).
        #[arg(long, default_value_t = 3200)]
        monitor_port: u16,
        /// Team name.
        #[arg(long, default_value = "sparkrl")]
        team: String,
        /// Uniform number (0: the lowest free one).
        #[arg(long, default_value_t = 0)]
        unum: u8,
        /// NAO robot type, 0..4 (the A4 kick uses type 4).
        #[arg(long = "type", default_value_t = 4, value_parser = clap::value_parser!(u8).range(0..=4))]
        robot_type: u8,
        /// Only stand and watch the ball (start watchers before the kicker: the kicker sets
        /// PlayOn, and the watcher runs until --messages after it); no trainer commands.
        #[arg(long)]
        watch: bool,
        /// Beam position X Y and rotation (degrees), own-half coordinates.
        #[arg(long, num_args = 3, value_names = ["X", "Y", "ROT"], allow_negative_numbers = true)]
        beam: Option<Vec<f32>>,
        /// Server messages to run for, 50 a second of game (a watcher counts from PlayOn).
        #[arg(long, default_value_t = 400)]
        messages: u64,
    },
}

fn main() -> anyhow::Result<()> {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
        )
        .with_writer(std::io::stderr)
        .init();
    match Cli::parse().command {
        Command::Demo {
            host,
            port,
            monitor_port,
            team,
            unum,
            robot_type,
            watch,
            beam,
            messages,
        } => {
            let role = if watch { Role::Watcher } else { Role::Kicker };
            let beam = match beam.as_deref() {
                Some([x, y, r]) => [*x, *y, *r],
                _ if watch => [-3.0, 0.0, 0.0],
                _ => KICKER_BEAM,
            };
            let options = DemoOptions {
                host,
                port,
                monitor_port,
                team,
                unum,
                robot_type,
                role,
                beam,
                messages,
            };
            let report = demo::run(&options).with_context(|| {
                format!(
                    "demo agent on {}:{} (start the server first, e.g. `spark-server --sync`)",
                    options.host, options.port
                )
            })?;
            print_report(&options, &report);
        }
    }
    Ok(())
}

fn print_report(options: &DemoOptions, report: &demo::DemoReport) {
    let who = format!(
        "{} {} #{} (type {}, {})",
        options.team,
        report.side.as_deref().unwrap_or("?"),
        report
            .unum
            .map_or_else(|| "?".to_string(), |u| u.to_string()),
        options.robot_type,
        if options.role == Role::Kicker {
            "kicker"
        } else {
            "watcher"
        }
    );
    println!(
        "{who}: {} messages, sim time {:.2} s, play mode {}, {} trainer commands",
        report.messages, report.time, report.play_mode, report.trainer_commands
    );
    let xy = |p: [f32; 3]| format!("({:.2}, {:.2})", p[0], p[1]);
    if let Some((ball, localised)) = report.ball_placed {
        println!(
            "{who}: had the ball put at {} ({})",
            xy(ball),
            if localised {
                "ahead of its right foot, from its own localisation"
            } else {
                "the scenario's spot: it could not localise"
            }
        );
    }
    match (
        report.ball_before,
        report.ball_after,
        report.ball_displacement(),
    ) {
        (Some(a), Some(b), Some(d)) => println!(
            "{who}: ball seen at {} before the kick, last at {}: moved {d:.2} m",
            xy(a),
            xy(b)
        ),
        (_, Some(b), _) => println!(
            "{who}: ball last seen at {} on the field (not in view before the kick: too close to the feet)",
            xy(b)
        ),
        _ => match report.ball_last_seen {
            Some(p) => println!(
                "{who}: ball last seen {:.2} m away (could not localise from the flags)",
                p.distance
            ),
            None => println!("{who}: never saw the ball"),
        },
    }
    println!(
        "{who}: robot {}",
        if report.fell {
            "lies on the ground"
        } else {
            "is standing"
        }
    );
}
