//! TCP-level conformance: every recorded agent scenario of rcssserver3d 0.7.3 that an agent-level
//! replay fits is replayed over real sockets to our server (`--sync`, seed 42, in this process on
//! free ports), and our replies are compared with the recorded ones message by message: the same
//! predicate structure (names, order, number formats, the set of objects in `See`) and the
//! numbers within the tolerances of the physics issue (HJ, ACC, GYR, FRP) and the vision noise
//! bands (`See`). Known, documented differences are listed, not failed. The table of
//! `docs/conformance.md` is this test's output:
//! `cargo test --release -p sparkrl-tests --test conformance_tcp -- --nocapture`
//! (with `CONFORMANCE_TABLE=FILE` it is also written to FILE).
//!
//! Needs `../shared` beside the checkout: skips without it, fails without it when `CI=true`.

mod common;
mod conformance;

use std::fmt::Write as _;
use std::time::Duration;

use common::{Client, TestServer};
use conformance::compare::{Comparer, ConnReport, KnownDeviation, Own, Tolerances};
use conformance::replay::replay;
use sparkrl_tests::{Direction, Line, transcript};

/// Standing still: the physics issue's limits for `a_type4_idle` and `b_type0_idle` (HJ within
/// 0.1 degrees, ACC within 0.05 m/s^2 once settled, FRP within 5%).
const IDLE: Tolerances = Tolerances {
    hj_deg: 0.1,
    acc: 0.05,
    gyr: 0.5,
    settled_from: 30,
    frp_rel: 0.05,
    frp_abs: 0.5,
};

/// Moving: HJ within 0.5 degrees in every message (the server issue; the physics issue asks 0.5
/// degrees RMS), ACC, GYR and FRP with the limits documented in `docs/conformance.md`.
const MOVING: Tolerances = Tolerances {
    hj_deg: 0.5,
    acc: 0.5,
    gyr: 5.0,
    settled_from: 3,
    frp_rel: 0.05,
    frp_abs: 0.5,
};

/// One scenario of the recordings.
struct Scenario {
    /// Its name in the table.
    name: &'static str,
    /// The agent transcript.
    agent: &'static str,
    /// The monitor transcript with the trainer commands, if any.
    monitor: Option<&'static str>,
    tolerances: Tolerances,
    known: Vec<KnownDeviation>,
    /// Other robots are left out of `See` (they stay on the field in the original only).
    ignore_other_players: bool,
}

/// The ACC of message 3: the original realised the beam's landing one free cycle differently.
fn free_cycle_acc(conn: &'static str) -> KnownDeviation {
    KnownDeviation {
        conn,
        messages: (3, 3),
        perceptors: &["ACC"],
        reason: "free-sync-cycle timing of the original (ACC of message 3)",
    }
}

fn scenarios() -> Vec<Scenario> {
    let plain = |name: &'static str, tolerances: Tolerances| Scenario {
        name,
        agent: name,
        monitor: None,
        tolerances,
        known: vec![free_cycle_acc("A1")],
        ignore_other_players: false,
    };
    let with_monitor = |name: &'static str, agent: &'static str, monitor: &'static str| Scenario {
        name,
        agent,
        monitor: Some(monitor),
        tolerances: MOVING,
        known: vec![free_cycle_acc("A1")],
        ignore_other_players: false,
    };
    let mut list = vec![
        plain("a_type4_idle", IDLE),
        plain("b_type0_idle", IDLE),
        plain("det_type4_idle_run1", IDLE),
        plain("det_type4_idle_run2", IDLE),
        plain("c_type4_joints", MOVING),
        plain("A3_type1_joints_agent", MOVING),
        plain("A2_fall_type0_agent", MOVING),
        Scenario {
            known: vec![free_cycle_acc("L1"), free_cycle_acc("R1")],
            ..plain("d_two_teams", IDLE)
        },
        with_monitor("A1_v2", "A1_v2_agent", "A1_v2_monitor"),
        with_monitor("A1_drop1m", "A1_drop1m_agent", "A1_drop1m_monitor"),
        with_monitor(
            "A4_kick3_seed42",
            "A4_kick3_seed42_agent",
            "A4_kick3_seed42_monitor",
        ),
        with_monitor("f_monitor", "f_monitor_agent", "f_monitor_monitor"),
    ];
    let kick = list.len() - 2;
    list[kick].known.push(KnownDeviation {
        conn: "A1",
        messages: (94, 502),
        perceptors: &["*"],
        reason: "the kick's contact with the ball and the fall after it depend on where the beam noise put the robot (different draws on the two servers)",
    });
    // f_monitor: the trainer's `agent (pos ...)` moves the resting robot into the air, where it hangs asleep
    // for the rest of the recording (the original moves agents without waking them), and the dropBall's
    // repositioning leaves it asleep too; every message matches but the free sync cycle's ACC.
    let f = list.len() - 1;
    list[f].known = vec![free_cycle_acc("L1")];
    list.push(Scenario {
        known: vec![
            free_cycle_acc("A1"),
            free_cycle_acc("A2"),
            free_cycle_acc("A3"),
            KnownDeviation {
                conn: "A1",
                messages: (52, 65),
                perceptors: &["*"],
                reason: "(beam x y z) puts the robot onto the ball; the original lifts it away (52-56, not modelled yet) and it stands elsewhere from then on",
            },
        ],
        ignore_other_players: true,
        ..plain("e_malformed", MOVING)
    });
    list
}

/// Trainer commands: the monitor transcript's, or the agent transcript's notes
/// `#monitor sends CMD` (before the reply to that message).
fn commands(agent: &[Line], monitor: Option<&[Line]>) -> Vec<(u32, Vec<u8>)> {
    if let Some(monitor) = monitor {
        return sparkrl_tests::trainer_commands(monitor, agent);
    }
    agent
        .iter()
        .filter(|l| l.dir == Direction::Note)
        .filter_map(|l| {
            let text = String::from_utf8_lossy(&l.payload);
            let command = text.strip_prefix("#monitor sends ")?;
            Some((l.cycle, command.trim().as_bytes().to_vec()))
        })
        .collect()
}

/// The play mode, game time and score of a message's `GS`.
fn game_state(payload: &[u8]) -> Option<(String, f64, f64, f64)> {
    let nodes = conformance::message::parse(payload);
    let gs = nodes.iter().find(|n| n.name() == Some("GS"))?;
    let number = |k: &str| gs.numbers_of(k).first().copied().unwrap_or(f64::NAN);
    Some((
        gs.text_of("pm")?.to_string(),
        number("t"),
        number("sl"),
        number("sr"),
    ))
}

/// Trainer commands moved to the message the original realised them at. The original reads its
/// monitor socket apart from the agent sync, so a command sent before the reply to message n
/// shows in message n+1, n+2 or n+3 of the recording, where ours always shows it in n+2 (the
/// conformance README: align on the game state, not on message numbers). A command whose effect
/// the GS shows (play mode, score, time) is aligned on it; one it does not show (ball, agent)
/// takes the lag of the command before it.
fn aligned(commands: Vec<(u32, Vec<u8>)>, agent: &[Line]) -> Vec<(u32, Vec<u8>)> {
    let first = agent
        .iter()
        .find(|l| l.dir != Direction::Note)
        .map(|l| l.conn.clone());
    let states: Vec<_> = agent
        .iter()
        .filter(|l| l.dir == Direction::ServerToClient && Some(&l.conn) == first.as_ref())
        .map(|l| game_state(&l.payload))
        .collect();
    let state = |k: usize| states.get(k.wrapping_sub(1)).cloned().flatten();
    let mut lag = 2usize;
    commands
        .into_iter()
        .map(|(n, command)| {
            let text = String::from_utf8_lossy(&command).to_string();
            let words: Vec<&str> = text
                .split(|c: char| c == '(' || c == ')' || c.is_whitespace())
                .filter(|w| !w.is_empty())
                .collect();
            let shows = |gs: &(String, f64, f64, f64)| -> Option<bool> {
                match words.as_slice() {
                    ["playMode", mode] => Some(gs.0 == *mode),
                    ["kickOff", side] => Some(gs.0 == format!("KickOff_{side}")),
                    ["dropBall"] => Some(gs.0 == "PlayOn"),
                    ["score", "left", l, "right", r] => {
                        Some(gs.2 == l.parse::<f64>().ok()? && gs.3 == r.parse::<f64>().ok()?)
                    }
                    ["time", t] => Some((gs.1 - t.parse::<f64>().ok()?).abs() < 0.005),
                    _ => None,
                }
            };
            let n = n as usize;
            let before = state(n).and_then(|gs| shows(&gs));
            let realised =
                (n + 1..=n + 4).find(|&m| state(m).and_then(|gs| shows(&gs)) == Some(true));
            if let (Some(false), Some(m)) = (before, realised) {
                lag = m - n;
            }
            ((n + lag).saturating_sub(2) as u32, command)
        })
        .collect()
}

/// The team and number a connection asks for in its `init`.
fn own_robot(lines: &[Line], conn: &str) -> Option<Own> {
    lines
        .iter()
        .filter(|l| l.dir == Direction::ClientToServer && l.conn == conn)
        .find_map(|l| {
            let text = String::from_utf8_lossy(&l.payload);
            let unum = text
                .split_once("(unum ")?
                .1
                .split(')')
                .next()?
                .trim()
                .to_string();
            let team = text
                .split_once("(teamname ")?
                .1
                .split(')')
                .next()?
                .trim()
                .to_string();
            Some(Own { team, unum })
        })
}

/// Our server for a replay: sync mode, and in their free cycles agents are always given the time
/// to answer (the replay answers every message at once, but a loaded machine may delay it beyond
/// the default 20 ms, which would land a reply a cycle late).
fn replay_server() -> TestServer {
    TestServer::start(server::ServerConfig {
        agent_port: 0,
        monitor_port: 0,
        sync: true,
        real_time: false,
        stall_timeout: Some(Duration::from_secs(5)),
        free_cycle_grace: Duration::from_secs(2),
        ..server::ServerConfig::default()
    })
}

/// One row of the table.
struct Row {
    scenario: &'static str,
    conn: String,
    report: ConnReport,
    ours: usize,
    recorded: usize,
    reaction: String,
}

fn run(scenario: &Scenario) -> Option<Vec<Row>> {
    let agent = transcript(scenario.agent)?;
    let monitor = match scenario.monitor {
        Some(name) => Some(transcript(name)?),
        None => None,
    };
    let commands = aligned(commands(&agent, monitor.as_deref()), &agent);
    let server = replay_server();
    let replayed = replay(&server, &agent, &commands);
    drop(server);
    let mut rows = Vec::new();
    for conn in replayed {
        let recorded: Vec<&Line> = agent
            .iter()
            .filter(|l| l.dir == Direction::ServerToClient && l.conn == conn.name)
            .collect();
        let mut comparer = Comparer {
            conn: &conn.name,
            tolerances: scenario.tolerances,
            known: &scenario.known,
            own: own_robot(&agent, &conn.name),
            ignore_other_players: scenario.ignore_other_players,
            report: ConnReport::default(),
        };
        for (k, (ours, theirs)) in conn.messages.iter().zip(&recorded).enumerate() {
            comparer.compare(k + 1, ours, &theirs.payload);
            dump(scenario.name, &conn.name, k + 1, ours, &theirs.payload);
        }
        let reaction = reaction(&agent, &conn.name, conn.closed_by_server);
        rows.push(Row {
            scenario: scenario.name,
            conn: conn.name.clone(),
            report: comparer.report,
            ours: conn.messages.len(),
            recorded: recorded.len(),
            reaction,
        });
    }
    Some(rows)
}

/// `CONFORMANCE_DUMP=SCENARIO:CONN:FROM-TO[:PREDICATE,...]` prints those messages' chosen
/// predicates, ours above the original's (a diagnostic for looking into a difference).
fn dump(scenario: &str, conn: &str, k: usize, ours: &[u8], theirs: &[u8]) {
    let Ok(spec) = std::env::var("CONFORMANCE_DUMP") else {
        return;
    };
    let parts: Vec<&str> = spec.split(':').collect();
    let [s, c, range, rest @ ..] = &parts[..] else {
        return;
    };
    let (from, to) = range.split_once('-').unwrap_or((range, range));
    let (from, to): (usize, usize) = (from.parse().unwrap_or(0), to.parse().unwrap_or(0));
    if *s != scenario || *c != conn || k < from || k > to {
        return;
    }
    let wanted: Vec<&str> = rest
        .first()
        .map_or(vec!["GS", "ACC", "GYR", "FRP"], |w| w.split(',').collect());
    let pick = |payload: &[u8]| -> String {
        conformance::message::parse(payload)
            .iter()
            .filter(|n| n.name().is_some_and(|name| wanted.contains(&name)))
            .map(conformance::message::structure_with_numbers)
            .collect::<Vec<_>>()
            .join("")
    };
    println!("{k:4} ours {}\n{k:4} orig {}", pick(ours), pick(theirs));
}

/// How a connection ended, ours against the recording's notes.
fn reaction(lines: &[Line], conn: &str, closed_by_us: bool) -> String {
    let notes: Vec<String> = lines
        .iter()
        .filter(|l| l.dir == Direction::Note && l.conn == conn)
        .map(|l| String::from_utf8_lossy(&l.payload).to_string())
        .collect();
    let original = if notes.iter().any(|n| n.contains("server_returncode=1")) {
        "original crashed"
    } else if notes
        .iter()
        .any(|n| n.contains("closed connection (EOF)") && n.contains("0xffffffff"))
    {
        "original closed"
    } else if notes
        .iter()
        .any(|n| n.contains("no server message") || n.contains("received in 8 s"))
    {
        "original stalled it"
    } else if notes.iter().any(|n| n.contains("server closed connection")) {
        "original quit (killsim)"
    } else {
        ""
    };
    match (closed_by_us, original) {
        (true, "original quit (killsim)") => "both quit (killsim)".into(),
        (true, o) => format!("ours closed it (documented better); {o}"),
        (false, "") => String::new(),
        (false, o) => format!("ours kept it; {o}"),
    }
}

fn table(rows: &[Row]) -> String {
    let mut out = String::new();
    out.push_str(
        "| scenario | conn | messages compared (ours / recorded) | structure matches | HJ worst (deg) | ACC worst (m/s2), RMS | GYR worst (deg/s), RMS | FRP worst (force fraction >= 10 N / N below) | See worst (distance m / angle deg / view rotation deg) | GS t worst (s) | differences under known deviations (messages) | failures | end of connection |\n",
    );
    out.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for row in rows {
        let r = &row.report;
        let w_str = |w: &conformance::compare::Worst| match w.value {
            0.0 => "0".to_string(),
            v => format!("{v:.3} (m{})", w.message),
        };
        let w = |q: &str| r.worst.get(q).map_or("-".to_string(), w_str);
        let rms = |q: &str| {
            r.worst.get(q).map_or("-".to_string(), |w| {
                format!("{} rms {:.3}", w_str(w), w.rms())
            })
        };
        let frp = format!(
            "{} / {}",
            w("FRP f (fraction, >= 10 N)"),
            w("FRP f (N, < 10 N)")
        );
        let see = format!(
            "{} / {} / {}",
            w("See distance (m)"),
            w("See angles (deg)"),
            w("See view rotation (deg)")
        );
        let mut known: Vec<usize> = r.known.iter().map(|(k, _)| *k).collect();
        known.dedup();
        let known = match (known.first(), known.last()) {
            (Some(a), Some(b)) if a == b => format!("{} ({a})", r.known.len()),
            (Some(a), Some(b)) => format!("{} ({a}-{b})", r.known.len()),
            _ => "0".into(),
        };
        let _ = writeln!(
            out,
            "| {} | {} | {} ({} / {}) | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            row.scenario,
            row.conn,
            r.messages,
            row.ours,
            row.recorded,
            r.structure_matches,
            w("HJ (deg)"),
            rms("ACC (m/s2)"),
            rms("GYR (deg/s)"),
            frp,
            see,
            w("GS t (s)"),
            known,
            r.failures.len(),
            row.reaction
        );
    }
    out
}

#[test]
fn recorded_scenarios_replayed_over_tcp_match_the_original() {
    let mut rows = Vec::new();
    for scenario in scenarios() {
        let Some(mut scenario_rows) = run(&scenario) else {
            return;
        };
        rows.append(&mut scenario_rows);
    }
    let Some(e2) = e2_noprefix_row() else { return };
    let table = table(&rows);
    println!("{table}{e2}");
    if let Ok(path) = std::env::var("CONFORMANCE_TABLE") {
        std::fs::write(&path, format!("{table}\n{e2}\n")).expect("write the table");
    }
    let mut failed = Vec::new();
    for row in &rows {
        let r = &row.report;
        for (k, what) in r.failures.iter().take(8) {
            println!("FAIL {} {} message {k}: {what}", row.scenario, row.conn);
        }
        for (k, what) in r.known.iter().take(3) {
            println!("known {} {} message {k}: {what}", row.scenario, row.conn);
        }
        if !r.failures.is_empty() {
            failed.push(format!(
                "{} {}: {} failures",
                row.scenario,
                row.conn,
                r.failures.len()
            ));
        }
        // Every recorded message was answered (a closed connection ends where the recording's did).
        if row.ours < row.recorded
            && !row.reaction.contains("closed")
            && !row.reaction.contains("quit")
        {
            failed.push(format!(
                "{} {}: {} of {} messages",
                row.scenario, row.conn, row.ours, row.recorded
            ));
        }
    }
    assert!(failed.is_empty(), "{failed:#?}");
}

/// `e2_noprefix`: the recorded reaction (the unprefixed scene stalls the original; the second
/// agent never gets a message) against ours (that connection is closed, the second agent plays).
fn e2_noprefix_row() -> Option<String> {
    let lines = transcript("e2_noprefix")?;
    let unprefixed = lines
        .iter()
        .find(|l| l.conn == "A1" && l.dir == Direction::ClientToServer)
        .expect("the unprefixed scene");
    let recorded_a2 = lines
        .iter()
        .filter(|l| l.conn == "A2" && l.dir == Direction::ServerToClient)
        .count();
    let server = TestServer::start_sync(Duration::from_secs(5));
    let mut a1 = Client::connect(server.agents, Duration::from_secs(10));
    a1.send_raw(&unprefixed.payload);
    assert!(
        a1.closed_within(Duration::from_secs(3)),
        "e2_noprefix: A1 not closed"
    );
    let mut a2 = Client::connect(server.agents, Duration::from_secs(10));
    a2.start_robot(4, 2, "Test", -3.0);
    for _ in 0..20 {
        a2.expect();
        a2.send(b"(syn)");
    }
    let got = a2.received;
    drop(server);
    Some(format!(
        "\ne2_noprefix: the unprefixed `(scene` closes A1 at once on ours (the original stalled); A2 got {got} messages on ours, {recorded_a2} on the original (documented better reaction).\n"
    ))
}
