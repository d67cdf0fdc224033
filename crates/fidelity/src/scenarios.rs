//! The fidelity scenarios of the physics issue, each measured against the original server's recordings in
//! `../shared/conformance/rcssserver3d-0.7.3/` (read at run time, never part of the project).
//!
//! Every scenario returns the measured numbers and its pass/fail checks with the tolerances; the
//! tests and the `fidelity` example both run them.

use crate::harness::{
    BallPlacement, BeamPose, CYCLE, OriginalPlacement, Replay, ReplayError, ReplayOptions,
    SimPercept,
};
use crate::metrics::{Fidelity, compare, max_joint_error};
use crate::transcript::Transcript;
use physics::{Vec3, World, WorldParams};
use soccer::SimConfig;
use soccer::ball::Ball;
use soccer::field::add_ground;
use sparkrl_tests::TranscriptError;
use std::path::{Path, PathBuf};

/// The scenarios, named after their transcripts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scenario {
    /// `a_type4_idle`: type 4 stands for 300 cycles.
    IdleType4,
    /// `b_type0_idle`: type 0 stands for 300 cycles.
    IdleType0,
    /// `d_two_teams`, connection R1: a right-team type 0 (beamed to -2, 1, 90, i.e. (2, -1) facing -x) stands.
    IdleRightTeam,
    /// `c_type4_joints`: type 4 moves head, knee, shoulder (and toe) at constant speeds.
    JointsType4,
    /// `A3_type1_joints_agent`: type 1 on the same schedule without the toe.
    JointsType1,
    /// `A2_fall_type0_agent`: type 0 folds its hips and falls.
    FallType0,
    /// `A1_v2`: the ball rolls from 2 m/s.
    BallRoll,
    /// `A1_drop1m`: the ball drops from 1 m and bounces.
    BallDrop,
    /// `A4_kick3_seed42`: a scripted type 4 kick.
    Kick,
    /// `P1_type1_chirp_knees`: type 1, a 3 rad/s chirp (0.2 to 2 Hz) on both knees; falls.
    ChirpKnees,
    /// `P2_type2_chirp_hips`: type 2, chirps on both hip pitches and the left ankle pitch; falls.
    ChirpHips,
    /// `P3_type3_chirp_hipyaw`: type 3, a chirp on the hip yaw-pitch; falls near the chirp's end.
    ChirpHipYaw,
    /// `P4_type4_chirp_toes`: type 4, chirps on both toes and the left ankle roll; stays up.
    ChirpToes,
    /// `P5_type0_squat`: type 0, a coordinated 1 Hz squat; stays up.
    Squat,
}

impl Scenario {
    /// All scenarios in report order.
    pub const ALL: [Scenario; 14] = [
        Scenario::IdleType4,
        Scenario::IdleType0,
        Scenario::IdleRightTeam,
        Scenario::JointsType4,
        Scenario::JointsType1,
        Scenario::FallType0,
        Scenario::BallRoll,
        Scenario::BallDrop,
        Scenario::Kick,
        Scenario::ChirpKnees,
        Scenario::ChirpHips,
        Scenario::ChirpHipYaw,
        Scenario::ChirpToes,
        Scenario::Squat,
    ];

    /// The transcript name.
    pub fn name(self) -> &'static str {
        match self {
            Scenario::IdleType4 => "a_type4_idle",
            Scenario::IdleType0 => "b_type0_idle",
            Scenario::IdleRightTeam => "d_two_teams",
            Scenario::JointsType4 => "c_type4_joints",
            Scenario::JointsType1 => "A3_type1_joints_agent",
            Scenario::FallType0 => "A2_fall_type0_agent",
            Scenario::BallRoll => "A1_v2",
            Scenario::BallDrop => "A1_drop1m",
            Scenario::Kick => "A4_kick3_seed42",
            Scenario::ChirpKnees => "P1_type1_chirp_knees",
            Scenario::ChirpHips => "P2_type2_chirp_hips",
            Scenario::ChirpHipYaw => "P3_type3_chirp_hipyaw",
            Scenario::ChirpToes => "P4_type4_chirp_toes",
            Scenario::Squat => "P5_type0_squat",
        }
    }
}

impl Scenario {
    /// The name for reports: the transcript, with the connection when it is not the only agent.
    pub fn label(self) -> String {
        match self.connection() {
            "A1" => self.name().to_string(),
            connection => format!("{} ({connection})", self.name()),
        }
    }

    /// The connection of the transcript that holds the replayed robot.
    pub fn connection(self) -> &'static str {
        match self {
            Scenario::IdleRightTeam => "R1",
            _ => "A1",
        }
    }
}

/// What can go wrong when a scenario runs.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// A recording could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A transcript is malformed.
    #[error(transparent)]
    Transcript(#[from] TranscriptError),
    /// A data file lacks what the scenario needs.
    #[error("{0}")]
    Data(String),
    /// The replay failed.
    #[error(transparent)]
    Replay(#[from] ReplayError),
}

/// One pass/fail criterion with the measured value.
#[derive(Debug, Clone, PartialEq)]
pub struct Check {
    /// What is checked.
    pub what: String,
    /// The measured value.
    pub measured: f64,
    /// The tolerance in words.
    pub limit: String,
    /// Whether the measurement is within the tolerance.
    pub pass: bool,
}

/// The measurements of one scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// Which scenario.
    pub scenario: Scenario,
    /// Cycles simulated.
    pub cycles: usize,
    /// The joint with the largest RMS error and that error (degrees).
    pub worst_joint_rms: Option<(String, f64)>,
    /// Largest relative FRP force error where both report the foot.
    pub frp_error: Option<f64>,
    /// Largest relative FRP force error where the original's foot force is at least 10 N.
    pub frp_error_loaded: Option<f64>,
    /// RMS FRP force error (N).
    pub frp_rms: Option<f64>,
    /// FRP readings present on one side only.
    pub frp_mismatches: Option<usize>,
    /// RMS ACC error (m/s²).
    pub acc_rms: Option<f64>,
    /// RMS GYR error (deg/s).
    pub gyr_rms: Option<f64>,
    /// The criteria of the issue.
    pub checks: Vec<Check>,
}

impl Report {
    fn new(scenario: Scenario, cycles: usize) -> Report {
        Report {
            scenario,
            cycles,
            worst_joint_rms: None,
            frp_error: None,
            frp_error_loaded: None,
            frp_rms: None,
            frp_mismatches: None,
            acc_rms: None,
            gyr_rms: None,
            checks: Vec::new(),
        }
    }

    fn record(&mut self, f: &crate::metrics::Fidelity) {
        let (name, rms) = f.worst_joint();
        self.worst_joint_rms = Some((name.to_string(), rms));
        self.frp_error = Some(f.frp_force_max_rel);
        self.frp_error_loaded = Some(f.frp_force_max_rel_loaded);
        self.frp_rms = Some(f.frp_force_rms);
        self.frp_mismatches = Some(f.frp_presence_mismatches);
        self.acc_rms = Some(f.acc_rms);
        self.gyr_rms = Some(f.gyr_rms);
    }

    fn check(&mut self, what: &str, measured: f64, limit: &str, pass: bool) {
        self.checks.push(Check {
            what: what.to_string(),
            measured,
            limit: limit.to_string(),
            pass,
        });
    }

    /// Whether every check passed.
    pub fn passed(&self) -> bool {
        self.checks.iter().all(|c| c.pass)
    }
}

/// The directory of the original's recordings, `../shared/conformance/rcssserver3d-0.7.3` beside the
/// workspace, or `None` (after printing why) when it is absent outside CI (see
/// [`sparkrl_tests::shared_dir`]).
pub fn recordings_dir() -> Option<PathBuf> {
    Some(sparkrl_tests::shared_dir()?.join(sparkrl_tests::RCSSSERVER3D_0_7_3))
}

fn read(path: PathBuf) -> Result<String, ScenarioError> {
    std::fs::read_to_string(&path).map_err(|source| ScenarioError::Io { path, source })
}

fn transcript(dir: &Path, name: &str) -> Result<Transcript, ScenarioError> {
    transcript_of(dir, name, "A1")
}

fn transcript_of(dir: &Path, name: &str, connection: &str) -> Result<Transcript, ScenarioError> {
    Ok(Transcript::read(
        &dir.join(format!("{name}.txt")),
        connection,
    )?)
}

/// Reads a CSV file with a header into rows of named columns (non-numbers become NaN).
fn csv(dir: &Path, name: &str) -> Result<(Vec<String>, Vec<Vec<f64>>), ScenarioError> {
    let text = read(dir.join("data").join(name))?;
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap_or("")
        .split(',')
        .map(str::to_string)
        .collect();
    let rows: Vec<Vec<f64>> = lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            l.split(',')
                .map(|x| x.trim().parse().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    // Every row has a value for every column, so column indices from the header are safe to use.
    if rows.iter().any(|r| r.len() < header.len()) {
        return Err(ScenarioError::Data(format!(
            "{name}: a row has fewer columns than the header"
        )));
    }
    if rows.len() < 2 {
        return Err(ScenarioError::Data(format!("{name}: fewer than two rows")));
    }
    Ok((header, rows))
}

fn column(header: &[String], name: &str) -> Result<usize, ScenarioError> {
    header
        .iter()
        .position(|h| h == name)
        .ok_or_else(|| ScenarioError::Data(format!("no column `{name}`")))
}

/// Runs one scenario against the recordings in `dir`.
pub fn run(scenario: Scenario, dir: &Path) -> Result<Report, ScenarioError> {
    match scenario {
        Scenario::IdleType4 | Scenario::IdleType0 | Scenario::IdleRightTeam => idle(scenario, dir),
        Scenario::JointsType4 | Scenario::JointsType1 => joints(scenario, dir),
        Scenario::FallType0 => fall(dir),
        Scenario::BallRoll => ball_roll(dir),
        Scenario::BallDrop => ball_drop(dir),
        Scenario::Kick => kick(dir),
        Scenario::ChirpKnees
        | Scenario::ChirpHips
        | Scenario::ChirpHipYaw
        | Scenario::ChirpToes
        | Scenario::Squat => fast_motion(scenario, dir),
    }
}

/// The last message before the original's robot starts to fall in a fast-motion scenario, from the
/// recordings' README: P1 loses both feet' contact at message 108, P2 at 68, P3 falls at the chirp's end
/// (its ACC peaks at 162; the chirp stops at 160); P4 and P5 never fall.
fn upright_until(scenario: Scenario) -> u32 {
    match scenario {
        Scenario::ChirpKnees => 107,
        Scenario::ChirpHips => 67,
        Scenario::ChirpHipYaw => 155,
        _ => LAST_MESSAGE,
    }
}

/// A fast-motion scenario: the slow scenarios' limits while the robot is up (worst joint RMS 0.5 deg,
/// ACC RMS 0.5 m/s2, GYR RMS 5 deg/s, FRP force within 5% where the foot carries at least
/// [`crate::metrics::LOADED_FOOT`]), and 3 deg worst joint RMS through the fall to the end.
fn fast_motion(scenario: Scenario, dir: &Path) -> Result<Report, ScenarioError> {
    let t = transcript(dir, scenario.name())?;
    // The recordings' placements as the original made them (single precision, the torso's drag kept;
    // docs/fidelity-hiprec.md, "Second pass").
    let options = ReplayOptions {
        original_placement: Some(OriginalPlacement::seed42_first_left_agent()),
        ..ReplayOptions::default()
    };
    let (replay, ours) = replay(&t, &options, LAST_MESSAGE)?;
    let model = replay.robot.model();
    let start = first_after_beam(&t);
    let until = upright_until(scenario);
    let up = compare(model, &t, &ours, start, until, SETTLED_FROM);
    let mut report = Report::new(scenario, ours.len());
    report.record(&up);
    let (name, rms) = up.worst_joint();
    report.check(
        &format!("worst joint RMS to message {until} (deg) [{name}]"),
        rms,
        "<= 0.5",
        rms <= 0.5,
    );
    report.check(
        &format!("ACC RMS to message {until} (m/s2)"),
        up.acc_rms,
        "<= 0.5",
        up.acc_rms <= 0.5,
    );
    report.check(
        &format!("GYR RMS to message {until} (deg/s)"),
        up.gyr_rms,
        "<= 5",
        up.gyr_rms <= 5.0,
    );
    report.check(
        &format!("FRP force max relative error at >= 10 N to message {until}"),
        up.frp_force_max_rel_loaded,
        "<= 0.05",
        up.frp_force_max_rel_loaded <= 0.05,
    );
    if until < LAST_MESSAGE {
        let all = compare(model, &t, &ours, start, LAST_MESSAGE, SETTLED_FROM);
        let (name, rms) = all.worst_joint();
        report.check(
            &format!("worst joint RMS through the fall (deg) [{name}]"),
            rms,
            "<= 3",
            rms <= 3.0,
        );
    }
    Ok(report)
}

/// The last message of the 300 cycles the joint and idle scenarios cover.
const LAST_MESSAGE: u32 = 300;
/// From this message on the robot has landed and settled (0.5 s after the beam).
const SETTLED_FROM: u32 = 30;

fn replay(
    t: &Transcript,
    options: &ReplayOptions,
    last: u32,
) -> Result<(Replay, Vec<SimPercept>), ScenarioError> {
    let mut replay = Replay::new(t, options)?;
    let ours = replay.run_until(last)?;
    Ok((replay, ours))
}

/// The first message after the beam: sensors are compared from here on.
fn first_after_beam(t: &Transcript) -> u32 {
    t.beam()
        .map_or(0, |(reply, _)| reply + crate::harness::COMMAND_LATENCY)
}

fn idle(scenario: Scenario, dir: &Path) -> Result<Report, ScenarioError> {
    let t = transcript_of(dir, scenario.name(), scenario.connection())?;
    let (replay, ours) = replay(&t, &ReplayOptions::default(), LAST_MESSAGE)?;
    let model = replay.robot.model();
    let start = first_after_beam(&t);
    let all = compare(model, &t, &ours, start, LAST_MESSAGE, start);
    let settled = compare(model, &t, &ours, SETTLED_FROM, LAST_MESSAGE, SETTLED_FROM);
    let mut report = Report::new(scenario, ours.len());
    report.record(&all);
    report.acc_rms = Some(settled.acc_rms);
    report.gyr_rms = Some(settled.gyr_rms);
    let (_, _, max_error) = max_joint_error(model, &t, &ours, start, LAST_MESSAGE);
    report.check(
        "max abs HJ error (deg), all cycles",
        max_error,
        "< 0.1",
        max_error < 0.1,
    );
    let upright = Vec3::new(0.0, 0.0, 9.81);
    let acc_error = ours
        .iter()
        .filter(|p| p.index >= SETTLED_FROM)
        .map(|p| (p.acc - upright).norm())
        .fold(0.0, f64::max);
    report.check(
        "max norm(ACC - (0,0,9.81)) once settled (m/s2)",
        acc_error,
        "< 0.05",
        acc_error < 0.05,
    );
    report.check(
        "max FRP force error (fraction), all cycles",
        all.frp_force_max_rel,
        "< 0.05",
        all.frp_force_max_rel < 0.05,
    );
    check_frp_presence(&mut report, &all);
    Ok(report)
}

/// The check that every FRP the original sent we sent too, and no other: a foot touching something
/// in one server but not in the other.
fn check_frp_presence(report: &mut Report, f: &Fidelity) {
    let mismatches = f.frp_presence_mismatches as f64;
    report.check(
        "FRP present on one side only (count)",
        mismatches,
        "= 0",
        mismatches == 0.0,
    );
}

fn joints(scenario: Scenario, dir: &Path) -> Result<Report, ScenarioError> {
    let t = transcript(dir, scenario.name())?;
    let (replay, ours) = replay(&t, &ReplayOptions::default(), LAST_MESSAGE)?;
    let model = replay.robot.model();
    let start = first_after_beam(&t);
    let f = compare(model, &t, &ours, start, LAST_MESSAGE, start);
    let mut report = Report::new(scenario, ours.len());
    report.record(&f);
    let (name, rms) = f.worst_joint();
    report.check(
        &format!("worst joint RMS (deg) [{name}]"),
        rms,
        "< 0.5",
        rms < 0.5,
    );
    Ok(report)
}

/// Message at which the original's fallen robot lies still.
const FALL_AT_REST: u32 = 130;

fn fall(dir: &Path) -> Result<Report, ScenarioError> {
    let scenario = Scenario::FallType0;
    let t = transcript(dir, scenario.name())?;
    let (replay, ours) = replay(&t, &ReplayOptions::default(), FALL_AT_REST)?;
    let model = replay.robot.model();
    let start = first_after_beam(&t);
    let f = compare(model, &t, &ours, start, FALL_AT_REST, start);
    let mut report = Report::new(scenario, ours.len());
    report.record(&f);
    let (name, rms) = f.worst_joint();
    report.check(
        &format!("worst joint RMS until rest (deg) [{name}]"),
        rms,
        "< 3",
        rms < 3.0,
    );

    // The original's torso height comes from the monitor, stamped with game time; the agent's messages
    // carry the same game time, which maps it to a message number.
    let (agent_header, agent_rows) = csv(dir, "A2_fall_type0_agent.csv")?;
    let (k_col, t_col) = (
        column(&agent_header, "k")?,
        column(&agent_header, "t_game")?,
    );
    let (torso_header, torso_rows) = csv(dir, "A2_fall_type0_torso.csv")?;
    let (tt_col, z_col) = (
        column(&torso_header, "t_game")?,
        column(&torso_header, "torso_z")?,
    );
    let drop_time = torso_rows
        .iter()
        .find(|r| r[tt_col] > 0.0 && r[z_col] < 0.25)
        .map(|r| r[tt_col])
        .ok_or_else(|| {
            ScenarioError::Data("the original's torso never drops below 0.25 m".into())
        })?;
    let original = agent_rows
        .iter()
        .find(|r| (r[t_col] - drop_time).abs() < 1e-6)
        .map(|r| r[k_col] as i64)
        .ok_or_else(|| ScenarioError::Data(format!("no agent message at game time {drop_time}")))?;
    let ours_drop = ours
        .iter()
        .find(|p| p.torso.translation.z < 0.25)
        .map_or(i64::MAX, |p| i64::from(p.index));
    let lag = (ours_drop - original) as f64;
    report.check(
        &format!("torso below 0.25 m: message {ours_drop} vs original {original} (cycles)"),
        lag,
        "abs(lag) <= 2",
        lag.abs() <= 2.0,
    );
    Ok(report)
}

/// A world with only the ground and a ball at rest on it (the A1 scenarios' robot stands 10 m away and
/// never touches the ball).
fn ball_world() -> (World, Ball) {
    let mut world = World::new(WorldParams::default());
    add_ground(&mut world);
    let config = SimConfig::default();
    let ball = Ball::add(&mut world, &config, Vec3::new(0.0, 0.0, config.ball_radius));
    (world, ball)
}

fn ball_roll(dir: &Path) -> Result<Report, ScenarioError> {
    let (header, rows) = csv(dir, "A1_v2_ball.csv")?;
    let x_col = column(&header, "x")?;
    let original_distance = rows
        .last()
        .map(|r| r[x_col])
        .ok_or_else(|| ScenarioError::Data("empty".into()))?;
    // The monitor samples every 0.04 s; the first row is the ball as placed, the second two steps later.
    let original_speed = (rows[1][x_col] - rows[0][x_col]) / (2.0 * CYCLE);

    let (mut world, ball) = ball_world();
    for _ in 0..10 {
        world.step(CYCLE).map_err(ReplayError::from)?;
    }
    let start = ball.position(&world);
    ball.place(
        &mut world,
        Vec3::new(0.0, 0.0, start.z),
        Vec3::new(2.0, 0.0, 0.0),
    );
    let mut cycles = 0;
    let mut early_speed = 0.0;
    for step in 1..=600 {
        world.step(CYCLE).map_err(ReplayError::from)?;
        cycles += 1;
        if step == 2 {
            early_speed = ball.position(&world).x / (2.0 * CYCLE);
        }
    }
    let distance = ball.position(&world).x;
    let mut report = Report::new(Scenario::BallRoll, cycles);
    let rel = (distance - original_distance).abs() / original_distance;
    report.check(
        &format!("roll distance {distance:.4} m vs original {original_distance:.4} m (fraction)"),
        rel,
        "< 0.05",
        rel < 0.05,
    );
    let loss = 1.0 - early_speed / 2.0;
    let original_loss = 1.0 - original_speed / 2.0;
    report.check(
        &format!(
            "speed lost in the first 0.04 s: {loss:.3} vs original {original_loss:.3} (difference)"
        ),
        (loss - original_loss).abs(),
        "< 0.02",
        (loss - original_loss).abs() < 0.02,
    );
    Ok(report)
}

fn ball_drop(dir: &Path) -> Result<Report, ScenarioError> {
    let (header, rows) = csv(dir, "A1_drop1m_ball.csv")?;
    let z_col = column(&header, "z")?;
    let original_peak = first_bounce_peak(rows.iter().map(|r| r[z_col]));

    let (mut world, ball) = ball_world();
    ball.place(&mut world, Vec3::new(0.0, 0.0, 1.0), Vec3::zeros());
    let mut heights = Vec::new();
    for _ in 0..100 {
        world.step(CYCLE).map_err(ReplayError::from)?;
        heights.push(ball.position(&world).z);
    }
    let peak = first_bounce_peak(heights.iter().copied());
    let mut report = Report::new(Scenario::BallDrop, heights.len());
    let rel = (peak - original_peak).abs() / original_peak;
    report.check(
        &format!("first bounce peak {peak:.4} m vs original {original_peak:.4} m (fraction)"),
        rel,
        "< 0.10",
        rel < 0.10,
    );
    Ok(report)
}

/// The highest point between the first and the second lowest point of a bouncing trajectory.
fn first_bounce_peak(heights: impl Iterator<Item = f64>) -> f64 {
    let z: Vec<f64> = heights.collect();
    let Some(first_low) =
        (1..z.len().saturating_sub(1)).find(|&i| z[i] < z[i - 1] && z[i] <= z[i + 1])
    else {
        return f64::NAN;
    };
    let mut peak = z[first_low];
    for &h in &z[first_low + 1..] {
        if h < peak {
            break;
        }
        peak = h;
    }
    peak
}

/// The torso's world yaw from the monitor stream: the first `SLT` matrix whose translation is `position`.
fn torso_yaw_from_monitor(monitor: &str, position: [f64; 3]) -> Option<f64> {
    for chunk in monitor.split("(SLT ").skip(1) {
        let numbers: Vec<f64> = chunk
            .split([')', '('])
            .next()?
            .split_whitespace()
            .filter_map(|x| x.parse().ok())
            .collect();
        if numbers.len() == 16 && (0..3).all(|i| (numbers[12 + i] - position[i]).abs() < 1e-5) {
            // Column-major: the first column is the image of the robot's x axis.
            return Some(numbers[1].atan2(numbers[0]));
        }
    }
    None
}

fn kick(dir: &Path) -> Result<Report, ScenarioError> {
    let scenario = Scenario::Kick;
    let t = transcript(dir, "A4_kick3_seed42_agent")?;
    let (header, rows) = csv(dir, "A4_kick3_seed42_ball_torso.csv")?;
    let col = |n: &str| column(&header, n);
    let (bx, by, tx, ty, tz) = (
        col("ball_x")?,
        col("ball_y")?,
        col("torso_x")?,
        col("torso_y")?,
        col("torso_z")?,
    );
    let first = rows
        .first()
        .ok_or_else(|| ScenarioError::Data("empty ball/torso data".into()))?;
    let last = rows
        .last()
        .ok_or_else(|| ScenarioError::Data("empty ball/torso data".into()))?;
    let torso = [first[tx], first[ty], first[tz]];
    let monitor = read(dir.join("A4_kick3_seed42_monitor.txt"))?;
    let yaw = torso_yaw_from_monitor(&monitor, torso)
        .ok_or_else(|| ScenarioError::Data("torso pose not found in the monitor stream".into()))?;
    let placed = Vec3::new(0.0, -0.05, SimConfig::default().ball_radius);
    let original_travel = ((last[bx] - placed.x).powi(2) + (last[by] - placed.y).powi(2)).sqrt();
    // The ball command sent before reply 52 shows at the monitor's game time 0.08, i.e. by message 56; the
    // ball lies still there either way.
    let options = ReplayOptions {
        beam_pose: Some(BeamPose {
            x: torso[0],
            y: torso[1],
            yaw,
        }),
        ball: Some(BallPlacement {
            message: 55,
            position: placed,
            velocity: Vec3::zeros(),
        }),
        world: None,
        original_placement: None,
    };
    let last_message = t.percepts.last().map_or(LAST_MESSAGE, |p| p.index);
    let mut replay = Replay::new(&t, &options)?;
    let ball = replay
        .ball
        .ok_or_else(|| ScenarioError::Data("the replay has no ball".into()))?;
    let model = replay.robot.model();
    let feet: Vec<_> = ["rfoot", "rtoe", "lfoot", "ltoe"]
        .iter()
        .filter_map(|name| replay.robot.geoms()[model.body_index(name)?])
        .collect();
    let mut ours = Vec::new();
    let mut foot_touches = 0;
    while replay.next_message() <= last_message && replay.next_message() < u32::MAX {
        ours.push(replay.step()?);
        let touching = replay.world.contacts().iter().any(|c| {
            (c.geom_a == ball.geom && feet.contains(&c.geom_b))
                || (c.geom_b == ball.geom && feet.contains(&c.geom_a))
        });
        foot_touches += usize::from(touching);
    }
    let start = first_after_beam(&t);
    // Joints are compared up to the moment the foot meets the ball; afterwards beam noise dominates.
    let f = compare(model, &t, &ours, start, 100, start);
    let mut report = Report::new(scenario, ours.len());
    report.record(&f);
    // The toe that meets the ball must not feel it: in the original the ball's own handler makes that
    // contact (nao::Robot::update_force_sensors), so its FRP stays absent while the ball is touched.
    check_frp_presence(&mut report, &f);
    report.check(
        "cycles with a foot touching the ball",
        foot_touches as f64,
        ">= 1",
        foot_touches >= 1,
    );
    let end = ours.last().and_then(|p| p.ball).unwrap_or(placed);
    let travel = ((end.x - placed.x).powi(2) + (end.y - placed.y).powi(2)).sqrt();
    report.check(
        &format!("ball travel (m), original {original_travel:.3} (range of three seeds 1.19-1.49)"),
        travel,
        "1.0 ..= 1.6",
        (1.0..=1.6).contains(&travel),
    );
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounce_peak_of_a_synthetic_trajectory() {
        let z = [1.0, 0.5, 0.1, 0.3, 0.4, 0.35, 0.05, 0.2];
        assert_eq!(first_bounce_peak(z.into_iter()), 0.4);
        assert!(first_bounce_peak([1.0, 0.9].into_iter()).is_nan());
    }

    #[test]
    fn yaw_from_a_monitor_matrix() {
        let text = "(nd (SLT 0 1 0 0 -1 0 0 0 0 0 1 0 1.5 2.5 0.38 1)(nd))";
        let yaw = torso_yaw_from_monitor(text, [1.5, 2.5, 0.38]).unwrap();
        assert!((yaw - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!(torso_yaw_from_monitor(text, [0.0, 0.0, 0.0]).is_none());
    }
}
