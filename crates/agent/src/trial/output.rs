//! The trial's report: the summary as text for a person, or as JSON.

use std::fmt::Write as _;

use serde::Serialize;

use super::summary::Summary;
use super::watch::RobotId;

/// A touch that sends the ball at least this far (m) is listed as a kick in the text report.
pub const KICK_TRAVEL: f64 = 1.0;

/// How the trial ended.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "reason", content = "detail", rename_all = "snake_case")]
pub enum Ending {
    /// The asked-for game time was watched.
    Completed,
    /// Ctrl-C or SIGTERM.
    Interrupted,
    /// An agent exited with a failure before the end.
    AgentFailed(String),
    /// The server exited, or its monitor stream closed.
    ServerGone(String),
    /// The game clock stopped advancing.
    Stalled(String),
}

/// One command the trial ran.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Launch {
    /// The command line.
    pub command: String,
    /// Its log file.
    pub log: String,
    /// How it ended (`None`: still running when the trial stopped it).
    pub exit: Option<String>,
}

/// Everything the trial reports.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Report {
    /// How it ended.
    pub ending: Ending,
    /// The server's seed, when the trial started the server.
    pub seed: Option<u64>,
    /// The server command (`None` with `--connect`).
    pub server: Option<Launch>,
    /// The agents.
    pub agents: Vec<Launch>,
    /// What happened on the field.
    pub summary: Summary,
}

impl Report {
    /// The report as pretty JSON.
    pub fn json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    }

    /// The report as text.
    pub fn text(&self) -> String {
        let s = &self.summary;
        let mut out = String::new();
        let who = |id: &RobotId| format!("{} {}", id.side.name(), id.unum);
        let _ = writeln!(
            out,
            "trial: {:.2} s of game ({} cycles) in {:.1} s wall: {:.1} cycles/s; score {}:{}",
            s.game_seconds, s.cycles, s.wall_seconds, s.cycles_per_second, s.score[0], s.score[1]
        );
        let _ = writeln!(out, "ending: {}", ending_text(&self.ending));
        if let Some([x, y, _]) = s.ball {
            let _ = writeln!(out, "ball at the end: ({x:.2}, {y:.2})");
        }
        match &s.first_contact {
            Some(c) => {
                let _ = writeln!(
                    out,
                    "first ball contact: {:.2} s by {} ({:.2} m)",
                    c.time,
                    who(&c.robot),
                    c.distance
                );
            }
            None => {
                let _ = writeln!(out, "first ball contact: none");
            }
        }
        let kicks: Vec<_> = s
            .touches
            .iter()
            .filter(|k| k.travel >= KICK_TRAVEL)
            .collect();
        let _ = writeln!(
            out,
            "ball touches: {} ({} sent the ball {KICK_TRAVEL} m or more)",
            s.touches.len(),
            kicks.len()
        );
        for k in kicks {
            let _ = writeln!(
                out,
                "  kick: {:.2} s by {}: {:.2} m, ({:.2}, {:.2}) to ({:.2}, {:.2}), top speed {:.2} m/s",
                k.time,
                who(&k.robot),
                k.travel,
                k.from[0],
                k.from[1],
                k.to[0],
                k.to[1],
                k.top_speed
            );
        }
        if s.goals.is_empty() {
            let _ = writeln!(out, "goals: none");
        }
        for g in &s.goals {
            let _ = writeln!(
                out,
                "goal: {:.2} s by {} ({}), score {}:{}",
                g.time,
                g.side.name(),
                g.team,
                g.score[0],
                g.score[1]
            );
        }
        for r in &s.robots {
            let falls: Vec<String> = r
                .fall_list
                .iter()
                .map(|f| match f.end {
                    Some(end) => format!("{:.2}-{:.2}", f.start, end),
                    None => format!("{:.2}-", f.start),
                })
                .collect();
            let _ = writeln!(
                out,
                "robot {} ({}): {} falls, {:.2} s on the ground{}, walked {:.2} m{}",
                who(&r.id),
                r.team,
                r.falls,
                r.ground_seconds,
                if falls.is_empty() {
                    String::new()
                } else {
                    format!(" [{}]", falls.join(", "))
                },
                r.distance,
                if r.orientation_seen {
                    ""
                } else {
                    " (torso orientation not seen: falls not counted)"
                }
            );
        }
        let _ = writeln!(out, "fouls: {}", s.fouls.len());
        for f in &s.fouls {
            let side = f.foul.side.map_or("?", |side| side.name());
            let _ = writeln!(
                out,
                "  foul: {:.2} s {} by {} {}",
                f.time, f.foul.kind, side, f.foul.unum
            );
        }
        if let Some(server) = &self.server {
            let _ = writeln!(out, "server log: {}", server.log);
        }
        for (i, a) in self.agents.iter().enumerate() {
            let _ = writeln!(
                out,
                "agent {} log: {}{}",
                i + 1,
                a.log,
                a.exit
                    .as_deref()
                    .map_or(String::new(), |e| format!(" (exited: {e})"))
            );
        }
        out
    }
}

fn ending_text(ending: &Ending) -> String {
    match ending {
        Ending::Completed => "completed".into(),
        Ending::Interrupted => "interrupted (Ctrl-C or SIGTERM)".into(),
        Ending::AgentFailed(d) => format!("an agent failed: {d}"),
        Ending::ServerGone(d) => format!("the server went away: {d}"),
        Ending::Stalled(d) => format!("stalled: {d}"),
    }
}
