//! Percepts (server to agent messages) decoded into typed values with [`sexp::Cursor`].
//!
//! One [`Percept`] is reused from cycle to cycle: [`Percept::parse`] clears it and fills it in,
//! keeping its allocations. Unknown predicates are skipped, so newer servers still parse; a
//! malformed message yields what could be read before the fault.

use sexp::{Atom, Cursor};

/// Spherical coordinates as the vision perceptor reports them: distance (m), horizontal and
/// vertical angle (degrees), relative to the camera.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Polar {
    /// Distance in metres.
    pub distance: f32,
    /// Horizontal angle in degrees (positive to the left).
    pub horizontal: f32,
    /// Vertical angle in degrees (positive up).
    pub vertical: f32,
}

impl Polar {
    /// The point in the camera's Cartesian frame (x forward, y left, z up).
    pub fn to_cartesian(self) -> [f32; 3] {
        let (h, v) = (self.horizontal.to_radians(), self.vertical.to_radians());
        [
            self.distance * v.cos() * h.cos(),
            self.distance * v.cos() * h.sin(),
            self.distance * v.sin(),
        ]
    }
}

/// The game state predicate `GS`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GameState {
    /// Own uniform number (only in the first message after `init`).
    pub unum: Option<i32>,
    /// Own side, `left` or `right` (only in the first message after `init`).
    pub team: Option<String>,
    /// Goals of the left team.
    pub score_left: i32,
    /// Goals of the right team.
    pub score_right: i32,
    /// Game time in seconds.
    pub game_time: f32,
    /// The play mode's name (`BeforeKickOff`, `PlayOn`, ...).
    pub play_mode: String,
}

/// One hinge joint's angle (`HJ`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct JointAngle {
    /// The perceptor name (`hj1`, `llj4`, ...).
    pub name: String,
    /// The angle in degrees.
    pub degrees: f32,
}

/// A force resistance perceptor (`FRP`), present only while that foot part touches something.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FootForce {
    /// `lf`, `rf`, `lf1`, `rf1`.
    pub name: String,
    /// Centre of pressure in the foot's frame, metres.
    pub centre: [f32; 3],
    /// The force in newtons.
    pub force: [f32; 3],
}

/// A seen object with a name (flags, goal posts, the ball `B`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SeenObject {
    /// `F1L`, `G2R`, `B`, ...
    pub name: String,
    /// Where it is.
    pub pol: Polar,
}

/// A seen player and its visible body parts.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SeenPlayer {
    /// Its team name.
    pub team: String,
    /// Its uniform number.
    pub id: i32,
    /// Body parts (`head`, `rlowerarm`, `llowerarm`, `rfoot`, `lfoot`) and where they are.
    pub parts: Vec<(String, Polar)>,
}

/// The vision perceptor's message (`See`), every third cycle.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Vision {
    /// Flags, goal posts and the ball.
    pub objects: Vec<SeenObject>,
    /// Field lines, both ends (clipped to the view).
    pub lines: Vec<[Polar; 2]>,
    /// Other robots (and one's own arms).
    pub players: Vec<SeenPlayer>,
}

impl Vision {
    /// The seen object with this name.
    pub fn object(&self, name: &str) -> Option<Polar> {
        self.objects.iter().find(|o| o.name == name).map(|o| o.pol)
    }

    /// The ball, if seen.
    pub fn ball(&self) -> Option<Polar> {
        self.object("B")
    }
}

/// Where a heard message came from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Speaker {
    /// One's own message.
    Myself,
    /// Someone else, in this direction (degrees).
    Direction(f32),
}

/// A heard message (`hear`).
#[derive(Clone, Debug, PartialEq)]
pub struct Heard {
    /// The speaker's team name (servers since 0.7 label messages; empty otherwise).
    pub team: String,
    /// The game time it was said.
    pub time: f32,
    /// Who said it.
    pub speaker: Speaker,
    /// The message.
    pub message: String,
}

/// One decoded percept.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Percept {
    /// Simulation time (`time now`).
    pub time: Option<f32>,
    /// Game state.
    pub game: Option<GameState>,
    /// Gyroscope rates, degrees per second.
    pub gyr: Option<[f32; 3]>,
    /// Accelerometer, m/s^2.
    pub acc: Option<[f32; 3]>,
    /// Joint angles in message order.
    pub joints: Vec<JointAngle>,
    /// Foot forces of the feet in contact.
    pub feet: Vec<FootForce>,
    /// Vision, in the cycles that have it.
    pub see: Option<Vision>,
    /// Heard messages.
    pub hear: Vec<Heard>,
}

impl Percept {
    /// Decodes `message` into a fresh percept.
    pub fn from_bytes(message: &[u8]) -> Percept {
        let mut percept = Percept::default();
        percept.parse(message);
        percept
    }

    /// Replaces the contents with the decoded `message`.
    pub fn parse(&mut self, message: &[u8]) {
        self.time = None;
        self.game = None;
        self.gyr = None;
        self.acc = None;
        self.joints.clear();
        self.feet.clear();
        self.see = None;
        self.hear.clear();
        let mut c = Cursor::new(message);
        while let Some(head) = c.enter() {
            match head.as_bytes() {
                b"time" => self.time = read_child_f32s::<1>(&mut c, b"now").map(|[t]| t),
                b"GS" => self.game = Some(read_game_state(&mut c)),
                b"GYR" => self.gyr = read_child_f32s::<3>(&mut c, b"rt"),
                b"ACC" => self.acc = read_child_f32s::<3>(&mut c, b"a"),
                b"HJ" => self.joints.push(read_joint(&mut c)),
                b"FRP" => self.feet.push(read_foot(&mut c)),
                b"See" => self.see = Some(read_vision(&mut c)),
                b"hear" => self.hear.extend(read_hear(&mut c)),
                _ => {}
            }
            c.leave();
        }
    }

    /// The angle of this joint perceptor in degrees.
    pub fn joint(&self, name: &str) -> Option<f32> {
        self.joints
            .iter()
            .find(|j| j.name == name)
            .map(|j| j.degrees)
    }
}

fn text(atom: Option<Atom<'_>>) -> String {
    atom.map(|a| String::from_utf8_lossy(a.as_bytes()).into_owned())
        .unwrap_or_default()
}

fn read_f32s<const N: usize>(c: &mut Cursor<'_>) -> [f32; N] {
    let mut out = [0.0; N];
    for slot in &mut out {
        *slot = c.f32().unwrap_or(0.0);
    }
    out
}

/// Reads the sub-lists of the current list; returns the numbers of the one named `name`.
fn read_child_f32s<const N: usize>(c: &mut Cursor<'_>, name: &[u8]) -> Option<[f32; N]> {
    let mut found = None;
    while let Some(head) = c.enter() {
        if head.as_bytes() == name {
            found = Some(read_f32s::<N>(c));
        }
        c.leave();
    }
    found
}

fn read_game_state(c: &mut Cursor<'_>) -> GameState {
    let mut gs = GameState::default();
    while let Some(head) = c.enter() {
        match head.as_bytes() {
            b"unum" => gs.unum = c.atom().and_then(|a| a.as_i32()),
            b"team" => gs.team = Some(text(c.atom())),
            b"sl" => gs.score_left = c.atom().and_then(|a| a.as_i32()).unwrap_or(0),
            b"sr" => gs.score_right = c.atom().and_then(|a| a.as_i32()).unwrap_or(0),
            b"t" => gs.game_time = c.f32().unwrap_or(0.0),
            b"pm" => gs.play_mode = text(c.atom()),
            _ => {}
        }
        c.leave();
    }
    gs
}

fn read_joint(c: &mut Cursor<'_>) -> JointAngle {
    let mut joint = JointAngle::default();
    while let Some(head) = c.enter() {
        match head.as_bytes() {
            b"n" => joint.name = text(c.atom()),
            b"ax" => joint.degrees = c.f32().unwrap_or(0.0),
            _ => {}
        }
        c.leave();
    }
    joint
}

fn read_foot(c: &mut Cursor<'_>) -> FootForce {
    let mut foot = FootForce::default();
    while let Some(head) = c.enter() {
        match head.as_bytes() {
            b"n" => foot.name = text(c.atom()),
            b"c" => foot.centre = read_f32s(c),
            b"f" => foot.force = read_f32s(c),
            _ => {}
        }
        c.leave();
    }
    foot
}

fn read_pol(c: &mut Cursor<'_>) -> Polar {
    let [distance, horizontal, vertical] = read_f32s(c);
    Polar {
        distance,
        horizontal,
        vertical,
    }
}

/// Reads the `(pol ...)` sub-lists of the current list, up to `N`.
fn read_pols<const N: usize>(c: &mut Cursor<'_>) -> [Polar; N] {
    let mut out = [Polar::default(); N];
    let mut n = 0;
    while let Some(head) = c.enter() {
        if head.as_bytes() == b"pol" && n < N {
            out[n] = read_pol(c);
            n += 1;
        }
        c.leave();
    }
    out
}

fn read_vision(c: &mut Cursor<'_>) -> Vision {
    let mut vision = Vision::default();
    while let Some(head) = c.enter() {
        match head.as_bytes() {
            b"L" => vision.lines.push(read_pols::<2>(c)),
            b"P" => vision.players.push(read_player(c)),
            name => {
                let [pol] = read_pols::<1>(c);
                vision.objects.push(SeenObject {
                    name: String::from_utf8_lossy(name).into_owned(),
                    pol,
                });
            }
        }
        c.leave();
    }
    vision
}

fn read_player(c: &mut Cursor<'_>) -> SeenPlayer {
    let mut player = SeenPlayer::default();
    while let Some(head) = c.enter() {
        match head.as_bytes() {
            b"team" => player.team = text(c.atom()),
            b"id" => player.id = c.atom().and_then(|a| a.as_i32()).unwrap_or(0),
            part => {
                let name = String::from_utf8_lossy(part).into_owned();
                let [pol] = read_pols::<1>(c);
                player.parts.push((name, pol));
            }
        }
        c.leave();
    }
    player
}

/// `(hear TEAM TIME self|DIR MSG)`, or the unlabelled `(hear TIME self|DIR MSG)` of older servers.
fn read_hear(c: &mut Cursor<'_>) -> Option<Heard> {
    let mut atoms = Vec::with_capacity(4);
    while let Some(atom) = c.atom() {
        atoms.push(atom);
    }
    let (team, rest) = match atoms.len() {
        4 => (text(Some(atoms[0])), &atoms[1..]),
        3 => (String::new(), &atoms[..]),
        _ => return None,
    };
    let speaker = match rest[1].as_bytes() {
        b"self" => Speaker::Myself,
        _ => Speaker::Direction(rest[1].as_f32()?),
    };
    Some(Heard {
        team,
        time: rest[0].as_f32()?,
        speaker,
        message: text(Some(rest[2])),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const TYPE4: &[u8] = b"(time (now 104.01))(GS (unum 1) (team left) (t 0.00) (pm BeforeKickOff))(hear TestL 0.00 self hello)(hear TestR 1.50 -11.83 hi)(GYR (n torso) (rt 0.01 -0.20 3.00))(ACC (n torso) (a 0.00 -0.01 9.81))(HJ (n hj1) (ax -0.00))(HJ (n hj2) (ax 12.50))(See (G2R (pol 20.04 6.68 0.86)) (B (pol 1.89 -0.09 -57.99)) (P (team TestL) (id 1) (rlowerarm (pol 0.18 -35.72 -22.17)) (llowerarm (pol 0.18 35.04 -22.08))) (L (pol 6.09 60.00 -5.11) (pol 5.84 -59.99 -5.36)))(HJ (n raj1) (ax -90.00))(FRP (n rf) (c -0.00 -0.02 -0.01) (f 0.00 0.00 16.51))(HJ (n rlj6) (ax -0.00))";

    #[test]
    fn decodes_every_predicate() {
        let p = Percept::from_bytes(TYPE4);
        assert_eq!(p.time, Some(104.01));
        let gs = p.game.as_ref().unwrap();
        assert_eq!(gs.unum, Some(1));
        assert_eq!(gs.team.as_deref(), Some("left"));
        assert_eq!(gs.play_mode, "BeforeKickOff");
        assert_eq!(p.gyr, Some([0.01, -0.2, 3.0]));
        assert_eq!(p.acc, Some([0.0, -0.01, 9.81]));
        assert_eq!(p.joints.len(), 4);
        assert_eq!(p.joint("hj2"), Some(12.5));
        assert_eq!(p.joint("raj1"), Some(-90.0));
        assert_eq!(p.feet[0].name, "rf");
        assert_eq!(p.feet[0].force, [0.0, 0.0, 16.51]);
        let see = p.see.as_ref().unwrap();
        assert_eq!(see.ball().unwrap().vertical, -57.99);
        assert_eq!(see.object("G2R").unwrap().distance, 20.04);
        assert_eq!(see.players[0].team, "TestL");
        assert_eq!(see.players[0].parts.len(), 2);
        assert_eq!(see.lines.len(), 1);
        assert_eq!(see.lines[0][1].horizontal, -59.99);
        assert_eq!(p.hear.len(), 2);
        assert_eq!(p.hear[0].speaker, Speaker::Myself);
        assert_eq!(p.hear[1].speaker, Speaker::Direction(-11.83));
        assert_eq!(p.hear[1].message, "hi");
    }

    #[test]
    fn malformed_input_gives_what_came_before_the_fault() {
        let p = Percept::from_bytes(
            b"(time (now 1.00))(GS (sl 2) (sr x) (t 3.5) (pm PlayOn))(HJ (n hj1) (ax 5",
        );
        assert_eq!(p.time, Some(1.0));
        let gs = p.game.unwrap();
        assert_eq!((gs.score_left, gs.score_right), (2, 0));
        assert!(Percept::from_bytes(b"))((( garbage").time.is_none());
        assert!(Percept::from_bytes(b"").joints.is_empty());
    }

    #[test]
    fn polar_to_cartesian() {
        let p = Polar {
            distance: 2.0,
            horizontal: 90.0,
            vertical: 0.0,
        };
        let [x, y, z] = p.to_cartesian();
        assert!(x.abs() < 1e-6 && (y - 2.0).abs() < 1e-6 && z.abs() < 1e-6);
    }
}
