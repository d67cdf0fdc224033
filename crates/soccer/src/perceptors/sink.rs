//! Where the perceptors put their readings. Each perceptor computes its values once, as the `f32`s
//! the wire prints, and hands them to a [`PerceptSink`]: the text sink ([`sexp::Writer`]) writes the
//! message rcssserver3d sends, byte for byte; the typed sink ([`TypedPercept`], for an in-process
//! client) keeps the numbers a reader of that text would get, rounded to two decimals as printed
//! and read back ([`sexp::number::fixed2_value`]), without writing the text.

use protocol::PlayMode;
use sexp::Writer;
use sexp::number::fixed2_value;

/// What `GS` says.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GameStateReading<'a> {
    /// `(unum N) (team left|right)`, in the first message after the team was assigned.
    pub unum_team: Option<(u32, &'a str)>,
    /// `(sl L) (sr R)`, when the server reports the score.
    pub score: Option<[u32; 2]>,
    /// `(t T)`: the game time (s).
    pub time: f32,
    /// `(pm MODE)`.
    pub play_mode: PlayMode,
}

/// Receives one message's readings in the message's order. Every number is the `f32` the text
/// prints (two decimals, [`sexp::number::write_fixed2`]).
pub trait PerceptSink {
    /// `(time (now T))`.
    fn time(&mut self, now: f32);
    /// `(GS ...)`.
    fn game_state(&mut self, state: &GameStateReading<'_>);
    /// `(hear [TEAM] T self|DIR MSG)`.
    fn hear(&mut self, team: Option<&str>, time: f32, direction: Option<f32>, text: &str);
    /// `(GYR (n NAME) (rt X Y Z))`, deg/s.
    fn gyro(&mut self, name: &'static str, rate: [f32; 3]);
    /// `(ACC (n NAME) (a X Y Z))`, m/s^2.
    fn accelerometer(&mut self, name: &'static str, acc: [f32; 3]);
    /// `(HJ (n NAME) (ax DEG))` of joint `index` of the robot model.
    fn joint(&mut self, index: usize, name: &str, angle: f32);
    /// `(FRP (n NAME) (c X Y Z) (f FX FY FZ))` of force sensor `index` of the robot model.
    fn foot(&mut self, index: usize, name: &str, centre: [f32; 3], force: [f32; 3]);
    /// `(See` opens.
    fn vision_begin(&mut self);
    /// `(NAME X Y Z)` or `(NAME DEG)` inside `See`: the absolute readings (`mypos`, `myorien`,
    /// `ballpos`).
    fn see_absolute(&mut self, name: &str, values: &[f32]);
    /// `(NAME (pol D H V))` inside `See`: a landmark.
    fn see_landmark(&mut self, name: &str, pol: [f32; 3]);
    /// `(B (pol D H V))`.
    fn see_ball(&mut self, pol: [f32; 3]);
    /// `(P (team T) (id N)` opens: a player, whose parts follow.
    fn see_player(&mut self, team: &str, unum: u32);
    /// `(PART (pol D H V))` of the player last opened.
    fn see_part(&mut self, name: &str, pol: [f32; 3]);
    /// The player's `)`.
    fn see_player_end(&mut self);
    /// `(L (pol ...) (pol ...))`: a line's seen ends.
    fn see_line(&mut self, a: [f32; 3], b: [f32; 3]);
    /// `See`'s `)`.
    fn vision_end(&mut self);
    /// Whether the sink keeps lines; if not, the camera draws their noise (the random stream goes
    /// on as with text) without computing where they are.
    fn keeps_lines(&self) -> bool {
        true
    }
}

fn fixed3(out: &mut Writer, [x, y, z]: [f32; 3]) -> &mut Writer {
    out.fixed2(x).fixed2(y).fixed2(z)
}

/// The text of the message, as rcssserver3d writes it.
impl PerceptSink for Writer {
    fn time(&mut self, now: f32) {
        self.open("time").child("now").fixed2(now).close().close();
    }

    fn game_state(&mut self, state: &GameStateReading<'_>) {
        self.open("GS");
        if let Some((unum, team)) = state.unum_team {
            self.child("unum").int(i64::from(unum)).close();
            self.child("team").atom(team).close();
        }
        if let Some([l, r]) = state.score {
            self.child("sl").int(i64::from(l)).close();
            self.child("sr").int(i64::from(r)).close();
        }
        self.child("t").fixed2(state.time).close();
        self.child("pm").atom(state.play_mode.name()).close();
        self.close();
    }

    fn hear(&mut self, team: Option<&str>, time: f32, direction: Option<f32>, text: &str) {
        self.open("hear");
        if let Some(team) = team {
            self.atom(team);
        }
        self.fixed2(time);
        match direction {
            Some(d) => self.fixed2(d),
            None => self.atom("self"),
        };
        self.atom(text).close();
    }

    fn gyro(&mut self, name: &'static str, rate: [f32; 3]) {
        self.open("GYR").child("n").atom(name).close().child("rt");
        fixed3(self, rate).close().close();
    }

    fn accelerometer(&mut self, name: &'static str, acc: [f32; 3]) {
        self.open("ACC").child("n").atom(name).close().child("a");
        fixed3(self, acc).close().close();
    }

    fn joint(&mut self, _index: usize, name: &str, angle: f32) {
        self.open("HJ").child("n").atom(name).close();
        self.child("ax").fixed2(angle).close().close();
    }

    fn foot(&mut self, _index: usize, name: &str, centre: [f32; 3], force: [f32; 3]) {
        self.open("FRP").child("n").atom(name).close().child("c");
        fixed3(self, centre).close();
        self.child("f");
        fixed3(self, force).close().close();
    }

    fn vision_begin(&mut self) {
        self.open("See");
    }

    fn see_absolute(&mut self, name: &str, values: &[f32]) {
        self.child(name);
        for &v in values {
            self.fixed2(v);
        }
        self.close();
    }

    fn see_landmark(&mut self, name: &str, pol: [f32; 3]) {
        self.child(name).child("pol");
        fixed3(self, pol).close().close();
    }

    fn see_ball(&mut self, pol: [f32; 3]) {
        self.see_landmark("B", pol);
    }

    fn see_player(&mut self, team: &str, unum: u32) {
        self.child("P").child("team").atom(team).close();
        self.child("id").int(i64::from(unum)).close();
    }

    fn see_part(&mut self, name: &str, pol: [f32; 3]) {
        self.see_landmark(name, pol);
    }

    fn see_player_end(&mut self) {
        self.close();
    }

    fn see_line(&mut self, a: [f32; 3], b: [f32; 3]) {
        self.child("L").child("pol");
        fixed3(self, a).close().child("pol");
        fixed3(self, b).close().close();
    }

    fn vision_end(&mut self) {
        // rcssserver3d writes every top-level predicate as `(name ` + arguments + `)`, so a See
        // with nothing in view is `(See )`. Agents rely on the space: FCPCodebase reads a tag up
        // to the next space, and after a bare `(See)` lost the joint reading that follows.
        if self.as_bytes().ends_with(b"(See") {
            self.atom("");
        }
        self.close();
    }
}

/// A force sensor's typed reading.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FootReading {
    /// Centre of pressure (m).
    pub centre: [f32; 3],
    /// Force (N).
    pub force: [f32; 3],
}

/// One message as typed values: what a reader of the text gets for the readings below (every
/// number rounded to two decimals as printed and read back, so equal, bit for bit, to parsing the
/// text). Landmarks, other players, lines, `hear`, `GS`'s team announcement and score, and the
/// absolute vision readings are text only: a client that needs them reads the text.
///
/// Cleared and refilled every cycle; its buffers are reused (no allocation once sized, and a
/// snapshot restore copies into them).
#[derive(Debug, PartialEq)]
pub struct TypedPercept {
    /// The message is empty (the agent has no robot).
    pub empty: bool,
    /// `time now`.
    pub time: Option<f32>,
    /// `GS`'s `t` and `pm`.
    pub game: Option<(f32, PlayMode)>,
    /// Gyroscopes in message order: (name, deg/s).
    pub gyros: Vec<(&'static str, [f32; 3])>,
    /// Accelerometers in message order: (name, m/s^2).
    pub accelerometers: Vec<(&'static str, [f32; 3])>,
    /// Joint angles (degrees) by the robot model's joint index (`None`: not in the message).
    pub joints: Vec<Option<f32>>,
    /// Force sensors by the robot model's force sensor index (`None`: no contact, no `FRP`).
    pub feet: Vec<Option<FootReading>>,
    /// The message has `See`.
    pub vision: bool,
    /// `(B (pol D H V))`, if the ball was seen.
    pub ball: Option<[f32; 3]>,
}

impl Clone for TypedPercept {
    fn clone(&self) -> TypedPercept {
        let mut copy = TypedPercept::default();
        copy.clone_from(self);
        copy
    }

    fn clone_from(&mut self, source: &TypedPercept) {
        let TypedPercept {
            empty,
            time,
            game,
            gyros,
            accelerometers,
            joints,
            feet,
            vision,
            ball,
        } = source;
        self.empty = *empty;
        self.time = *time;
        self.game = *game;
        self.gyros.clone_from(gyros);
        self.accelerometers.clone_from(accelerometers);
        self.joints.clone_from(joints);
        self.feet.clone_from(feet);
        self.vision = *vision;
        self.ball = *ball;
    }
}

impl Default for TypedPercept {
    /// No message yet.
    fn default() -> TypedPercept {
        TypedPercept {
            empty: true,
            time: None,
            game: None,
            gyros: Vec::new(),
            accelerometers: Vec::new(),
            joints: Vec::new(),
            feet: Vec::new(),
            vision: false,
            ball: None,
        }
    }
}

fn value3([x, y, z]: [f32; 3]) -> [f32; 3] {
    [fixed2_value(x), fixed2_value(y), fixed2_value(z)]
}

impl TypedPercept {
    /// Starts a new message (keeps the buffers).
    pub(crate) fn clear(&mut self) {
        self.empty = true;
        self.time = None;
        self.game = None;
        self.gyros.clear();
        self.accelerometers.clear();
        self.joints.iter_mut().for_each(|j| *j = None);
        self.feet.iter_mut().for_each(|f| *f = None);
        self.vision = false;
        self.ball = None;
    }
}

/// Keeps the typed values (and notes that the message is not empty).
impl PerceptSink for TypedPercept {
    fn time(&mut self, now: f32) {
        self.empty = false;
        self.time = Some(fixed2_value(now));
    }

    fn game_state(&mut self, state: &GameStateReading<'_>) {
        self.empty = false;
        self.game = Some((fixed2_value(state.time), state.play_mode));
    }

    fn hear(&mut self, _: Option<&str>, _: f32, _: Option<f32>, _: &str) {
        self.empty = false;
    }

    fn gyro(&mut self, name: &'static str, rate: [f32; 3]) {
        self.empty = false;
        self.gyros.push((name, value3(rate)));
    }

    fn accelerometer(&mut self, name: &'static str, acc: [f32; 3]) {
        self.empty = false;
        self.accelerometers.push((name, value3(acc)));
    }

    fn joint(&mut self, index: usize, _name: &str, angle: f32) {
        self.empty = false;
        if self.joints.len() <= index {
            self.joints.resize(index + 1, None);
        }
        self.joints[index] = Some(fixed2_value(angle));
    }

    fn foot(&mut self, index: usize, _name: &str, centre: [f32; 3], force: [f32; 3]) {
        self.empty = false;
        if self.feet.len() <= index {
            self.feet.resize(index + 1, None);
        }
        self.feet[index] = Some(FootReading {
            centre: value3(centre),
            force: value3(force),
        });
    }

    fn vision_begin(&mut self) {
        self.empty = false;
        self.vision = true;
    }

    fn see_absolute(&mut self, _: &str, _: &[f32]) {}

    fn see_landmark(&mut self, _: &str, _: [f32; 3]) {}

    fn see_ball(&mut self, pol: [f32; 3]) {
        self.ball = Some(value3(pol));
    }

    fn see_player(&mut self, _: &str, _: u32) {}

    fn see_part(&mut self, _: &str, _: [f32; 3]) {}

    fn see_player_end(&mut self) {}

    fn see_line(&mut self, _: [f32; 3], _: [f32; 3]) {}

    fn vision_end(&mut self) {}

    fn keeps_lines(&self) -> bool {
        false
    }
}
