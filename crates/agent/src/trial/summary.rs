//! The trial's summary, accumulated frame by frame from the monitor stream: first ball contact,
//! goals, falls and time on the ground, distance walked, fouls, cycles per second.
//!
//! The rules (documented in docs/agent.md):
//! - **The clock** starts at the first frame whose play mode is not `BeforeKickOff` (the
//!   original's clock does not run before kick-off); every time below is game seconds from then.
//! - **A fall** starts when the torso's up axis tilts more than 60 degrees from vertical (its
//!   world z component below [`FALL_UP_Z`] = cos 60°) and ends when the robot is back within 30
//!   degrees ([`RISE_UP_Z`] = cos 30°): the gap between the two is the hysteresis that keeps a
//!   robot wobbling at one threshold from counting many falls. Time on the ground is the sum of
//!   the falls' durations. A robot already down when the clock starts has a fall from 0.
//! - **First ball contact**: the first frame in which the ball moved more than
//!   [`CONTACT_MOVE`] since the previous frame while some robot part's centre was within
//!   [`CONTACT_RANGE`] of the ball's centre; the robot with the nearest part made it.
//! - **Touches**: every run of such contact frames is a touch (a kick, or a step of a dribble),
//!   made by the robot nearest in its first frame. Its travel is how far the ball went on the
//!   ground from where it was before the touch to where it was when the next touch began, the
//!   referee moved it (a jump of more than [`BEAM_JUMP`]) or the trial ended; its top speed is
//!   the ball's fastest movement between two frames in that time.
//! - **Distance walked**: the torso's path on the ground while the robot is not fallen, counted in
//!   steps of at least [`STEP`] (the torso's sway within a step is not walking); a jump of more than
//!   [`BEAM_JUMP`] between two frames is a beam or a referee's move and is not counted.
//! - **Goals**: each increase of a score, with the side that scored and the score after it.
//! - **Fouls**: the `(foul ...)` predicates of the monitor stream.

use std::collections::BTreeMap;

use serde::Serialize;

use super::watch::{FoulEvent, Frame, RobotId, Side};

/// Below this up-axis z component a robot has fallen (cos 60°).
pub const FALL_UP_Z: f64 = 0.5;
/// Above this a fallen robot is up again (cos 30°); also what "upright" means before kick-off.
pub const RISE_UP_Z: f64 = 0.866;
/// Ball movement between two frames that counts as being moved (m).
pub const CONTACT_MOVE: f64 = 0.003;
/// How near a robot part's centre must be to the ball's centre for a contact (m).
pub const CONTACT_RANGE: f64 = 0.25;
/// The smallest step of the walked path (m).
pub const STEP: f64 = 0.1;
/// A torso jump larger than this between two frames is a beam, not a walk (m).
pub const BEAM_JUMP: f64 = 0.5;

/// One fall.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Fall {
    /// When the robot went down (s from the clock's start).
    pub start: f64,
    /// When it was up again (`None`: still down at the end).
    pub end: Option<f64>,
    /// Seconds on the ground (to the end of the trial if still down).
    pub seconds: f64,
}

/// What one robot did.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RobotSummary {
    /// Who.
    #[serde(flatten)]
    pub id: RobotId,
    /// Its team's name.
    pub team: String,
    /// How many times it fell.
    pub falls: usize,
    /// Seconds on the ground in all.
    pub ground_seconds: f64,
    /// Each fall.
    pub fall_list: Vec<Fall>,
    /// Metres walked.
    pub distance: f64,
    /// Whether its torso's orientation was seen (without it, falls are not counted).
    pub orientation_seen: bool,
}

/// The first contact with the ball.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Contact {
    /// When (s).
    pub time: f64,
    /// Who.
    pub robot: RobotId,
    /// Its nearest part's centre from the ball's centre (m).
    pub distance: f64,
}

/// One touch of the ball and where the ball went after it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Touch {
    /// When it began (s).
    pub time: f64,
    /// Who (the nearest robot in its first frame).
    pub robot: RobotId,
    /// The ball on the ground before the touch (x, y).
    pub from: [f64; 2],
    /// The ball on the ground when the next touch began, the referee moved it, or the trial ended.
    pub to: [f64; 2],
    /// Metres from `from` to `to`.
    pub travel: f64,
    /// The ball's fastest movement between two frames in that time (m/s).
    pub top_speed: f64,
}

/// One goal.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Goal {
    /// When (s).
    pub time: f64,
    /// The side that scored.
    pub side: Side,
    /// That team's name.
    pub team: String,
    /// Left and right scores after it.
    pub score: [u32; 2],
}

/// One foul, with its time.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Foul {
    /// When (s).
    pub time: f64,
    /// What and who.
    #[serde(flatten)]
    pub foul: FoulEvent,
}

/// The summary of a trial.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// Game seconds watched since the clock started.
    pub game_seconds: f64,
    /// Simulation cycles in that time (20 ms each).
    pub cycles: u64,
    /// Wall-clock seconds in that time.
    pub wall_seconds: f64,
    /// Cycles per wall-clock second.
    pub cycles_per_second: f64,
    /// Monitor messages seen in all.
    pub monitor_messages: u64,
    /// The score at the end.
    pub score: [u32; 2],
    /// Where the ball was last seen.
    pub ball: Option<[f64; 3]>,
    /// The first contact with the ball.
    pub first_contact: Option<Contact>,
    /// Every touch of the ball in order.
    pub touches: Vec<Touch>,
    /// The goals in order.
    pub goals: Vec<Goal>,
    /// Every robot seen, by side and number.
    pub robots: Vec<RobotSummary>,
    /// The fouls in order.
    pub fouls: Vec<Foul>,
}

#[derive(Debug, Default)]
struct Track {
    team: String,
    fallen: bool,
    falls: Vec<Fall>,
    anchor: Option<[f64; 2]>,
    last: Option<[f64; 2]>,
    distance: f64,
    orientation_seen: bool,
}

/// Accumulates the summary from frames.
#[derive(Debug, Default)]
pub struct Tracker {
    start: Option<(f64, f64)>,
    last: Option<(f64, f64)>,
    ball: Option<[f64; 3]>,
    score: [u32; 2],
    messages: u64,
    contact: Option<Contact>,
    touches: Vec<Touch>,
    /// Whether the previous frame was a contact frame (a touch goes on).
    touching: bool,
    /// Whether the last touch still follows the ball.
    touch_open: bool,
    goals: Vec<Goal>,
    fouls: Vec<Foul>,
    robots: BTreeMap<RobotId, Track>,
}

impl Tracker {
    /// A tracker before any frame.
    pub fn new() -> Tracker {
        Tracker::default()
    }

    /// Whether the clock has started (the play mode left `BeforeKickOff`).
    pub fn started(&self) -> bool {
        self.start.is_some()
    }

    /// Game seconds since the clock started (0 before).
    pub fn elapsed(&self) -> f64 {
        match (self.start, self.last) {
            (Some((t0, _)), Some((t, _))) => t - t0,
            _ => 0.0,
        }
    }

    /// Takes one frame, received `wall` seconds after some fixed instant.
    pub fn observe(&mut self, frame: &Frame, wall: f64) {
        self.messages += 1;
        if self.start.is_none() {
            if frame.play_mode.is_empty() || frame.play_mode == "BeforeKickOff" {
                return;
            }
            self.start = Some((frame.time, wall));
            self.score = frame.score;
            self.ball = frame.ball;
        }
        let Some((t0, _)) = self.start else { return };
        let t = frame.time - t0;
        let dt = self
            .last
            .map_or(0.0, |(last, _)| (frame.time - last).max(0.0));
        self.last = Some((frame.time, wall));
        self.contact(frame, t, dt);
        for (i, side) in [Side::Left, Side::Right].into_iter().enumerate() {
            if frame.score[i] > self.score[i] {
                self.goals.push(Goal {
                    time: t,
                    side,
                    team: frame.teams[i].clone(),
                    score: frame.score,
                });
            }
        }
        self.score = frame.score;
        self.fouls.extend(frame.fouls.iter().map(|f| Foul {
            time: t,
            foul: f.clone(),
        }));
        for robot in &frame.robots {
            let track = self.robots.entry(robot.id).or_default();
            let side = match robot.id.side {
                Side::Left => 0,
                Side::Right => 1,
            };
            if track.team.is_empty() {
                track.team = frame.teams[side].clone();
            }
            let xy = [robot.torso[0], robot.torso[1]];
            if let Some(up) = robot.up_z {
                track.orientation_seen = true;
                if let Some(fall) = track.falls.last_mut().filter(|_| track.fallen) {
                    fall.seconds += dt;
                    if up > RISE_UP_Z {
                        fall.end = Some(t);
                        track.fallen = false;
                        track.anchor = Some(xy);
                    }
                } else if up < FALL_UP_Z {
                    track.fallen = true;
                    track.falls.push(Fall {
                        start: t,
                        end: None,
                        seconds: 0.0,
                    });
                }
            }
            let jumped = track.last.is_some_and(|last| planar(last, xy) > BEAM_JUMP);
            track.last = Some(xy);
            if track.fallen || jumped {
                track.anchor = if jumped { Some(xy) } else { None };
                continue;
            }
            match track.anchor {
                None => track.anchor = Some(xy),
                Some(anchor) => {
                    let step = planar(anchor, xy);
                    if step >= STEP {
                        track.distance += step;
                        track.anchor = Some(xy);
                    }
                }
            }
        }
    }

    fn contact(&mut self, frame: &Frame, t: f64, dt: f64) {
        let previous = self.ball;
        self.ball = frame.ball.or(previous);
        let (Some(before), Some(now)) = (previous, frame.ball) else {
            return;
        };
        let moved = super::watch::distance(before, now);
        if planar([before[0], before[1]], [now[0], now[1]]) > BEAM_JUMP {
            // The referee put the ball somewhere: the touch before it ended where the ball was.
            self.touch_open = false;
            self.touching = false;
            return;
        }
        let nearest = frame
            .robots
            .iter()
            .filter_map(|r| r.ball_distance.map(|d| (r.id, d)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .filter(|(_, d)| *d <= CONTACT_RANGE && moved > CONTACT_MOVE);
        match nearest {
            Some((robot, distance)) if !self.touching => {
                if self.contact.is_none() {
                    self.contact = Some(Contact {
                        time: t,
                        robot,
                        distance,
                    });
                }
                let from = [before[0], before[1]];
                self.touches.push(Touch {
                    time: t,
                    robot,
                    from,
                    to: from,
                    travel: 0.0,
                    top_speed: 0.0,
                });
                self.touch_open = true;
            }
            _ => {}
        }
        self.touching = nearest.is_some();
        if let Some(touch) = self.touches.last_mut().filter(|_| self.touch_open) {
            touch.to = [now[0], now[1]];
            touch.travel = planar(touch.from, touch.to);
            if dt > 0.0 {
                touch.top_speed = touch.top_speed.max(moved / dt);
            }
        }
    }

    /// The summary so far.
    pub fn summary(&self) -> Summary {
        let (game_seconds, wall_seconds) = match (self.start, self.last) {
            (Some((t0, w0)), Some((t, w))) => (t - t0, w - w0),
            _ => (0.0, 0.0),
        };
        let cycles = (game_seconds / 0.02).round() as u64;
        Summary {
            game_seconds,
            cycles,
            wall_seconds,
            cycles_per_second: if wall_seconds > 0.0 {
                cycles as f64 / wall_seconds
            } else {
                0.0
            },
            monitor_messages: self.messages,
            score: self.score,
            ball: self.ball,
            first_contact: self.contact.clone(),
            touches: self.touches.clone(),
            goals: self.goals.clone(),
            robots: self
                .robots
                .iter()
                .map(|(id, track)| RobotSummary {
                    id: *id,
                    team: track.team.clone(),
                    falls: track.falls.len(),
                    ground_seconds: track.falls.iter().fold(0.0, |sum, f| sum + f.seconds),
                    fall_list: track.falls.clone(),
                    distance: track.distance,
                    orientation_seen: track.orientation_seen,
                })
                .collect(),
            fouls: self.fouls.clone(),
        }
    }
}

fn planar(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}
