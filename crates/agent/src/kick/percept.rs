//! The part of a server message the kick student reads, decoded without allocating: leg and head
//! joint angles, gyroscope, accelerometer, foot forces, the ball if seen, play mode and time.
//! Both doors hand the student the server's message bytes; this is the only parser it uses.

use sexp::Cursor;

use crate::percept::Polar;
use crate::vocab::{PlayMode, RobotType};

/// Leg joints of type 4.
pub const LEG_JOINTS: usize = 14;
/// Foot force sensors of type 4: `lf`, `rf`, `lf1`, `rf1`.
pub const FOOT_SENSORS: usize = 4;

/// One foot sensor's reading.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FootReading {
    /// Centre of pressure (foot frame, m).
    pub centre: [f32; 3],
    /// Force (N).
    pub force: [f32; 3],
}

/// What the kick student reads from one message.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct KickPercept {
    /// `time now`.
    pub time: Option<f32>,
    /// The play mode, if the message said it.
    pub play_mode: Option<PlayMode>,
    /// Gyroscope (deg/s, torso frame).
    pub gyr: [f32; 3],
    /// Accelerometer (m/s^2, torso frame).
    pub acc: [f32; 3],
    /// Leg joint angles (degrees) in [`RobotType::leg_joints`] order.
    pub legs: [f32; LEG_JOINTS],
    /// Head yaw and pitch (`hj1`, `hj2`, degrees).
    pub head: [f32; 2],
    /// Foot sensors in contact, in `lf, rf, lf1, rf1` order (`None`: no contact, no FRP sent).
    pub feet: [Option<FootReading>; FOOT_SENSORS],
    /// The message had vision.
    pub vision: bool,
    /// The ball, if vision saw it.
    pub ball: Option<Polar>,
    /// Leg joints the message named (a complete type-4 message names all 14).
    pub legs_seen: u32,
}

impl KickPercept {
    /// Replaces the contents with what `message` says; unknown predicates are skipped and a
    /// malformed message yields what came before the fault.
    pub fn parse(&mut self, message: &[u8]) {
        *self = KickPercept::default();
        let robot = RobotType::TOES;
        let mut c = Cursor::new(message);
        while let Some(head) = c.enter() {
            match head.as_bytes() {
                b"time" => {
                    while let Some(h) = c.enter() {
                        if h.as_bytes() == b"now" {
                            self.time = c.f32();
                        }
                        c.leave();
                    }
                }
                b"GS" => {
                    while let Some(h) = c.enter() {
                        if h.as_bytes() == b"pm" {
                            self.play_mode = c.atom_str().and_then(PlayMode::from_name);
                        }
                        c.leave();
                    }
                }
                b"GYR" => self.gyr = child_f32s(&mut c, b"rt").unwrap_or_default(),
                b"ACC" => self.acc = child_f32s(&mut c, b"a").unwrap_or_default(),
                b"HJ" => self.read_joint(&mut c, robot),
                b"FRP" => self.read_foot(&mut c),
                b"See" => {
                    self.vision = true;
                    while let Some(h) = c.enter() {
                        if h.as_bytes() == b"B" {
                            self.ball = child_f32s::<3>(&mut c, b"pol").map(|[d, h, v]| Polar {
                                distance: d,
                                horizontal: h,
                                vertical: v,
                            });
                        }
                        c.leave();
                    }
                }
                _ => {}
            }
            c.leave();
        }
    }

    fn read_joint(&mut self, c: &mut Cursor<'_>, robot: RobotType) {
        let mut name: &[u8] = b"";
        let mut angle = None;
        while let Some(h) = c.enter() {
            match h.as_bytes() {
                b"n" => name = c.atom().map_or(b"", |a| a.as_bytes()),
                b"ax" => angle = c.f32(),
                _ => {}
            }
            c.leave();
        }
        let Some(angle) = angle else { return };
        if let Some(k) = head_slot(name) {
            self.head[k] = angle;
        } else if let Some(k) = robot.leg_index(name) {
            self.legs[k] = angle;
            self.legs_seen += 1;
        }
    }

    fn read_foot(&mut self, c: &mut Cursor<'_>) {
        let mut slot = None;
        let mut reading = FootReading::default();
        while let Some(h) = c.enter() {
            match h.as_bytes() {
                b"n" => slot = c.atom().and_then(|a| foot_slot(a.as_bytes())),
                b"c" => reading.centre = f32s(c),
                b"f" => reading.force = f32s(c),
                _ => {}
            }
            c.leave();
        }
        if let Some(k) = slot {
            self.feet[k] = Some(reading);
        }
    }
}

fn f32s<const N: usize>(c: &mut Cursor<'_>) -> [f32; N] {
    let mut out = [0.0; N];
    for slot in &mut out {
        *slot = c.f32().unwrap_or(0.0);
    }
    out
}

/// Inside a list: the numbers of its sub-list named `name`.
fn child_f32s<const N: usize>(c: &mut Cursor<'_>, name: &[u8]) -> Option<[f32; N]> {
    let mut found = None;
    while let Some(h) = c.enter() {
        if h.as_bytes() == name {
            found = Some(f32s::<N>(c));
        }
        c.leave();
    }
    found
}

/// The slot in [`KickPercept::head`] of the head joint perceptor named `name` (`hj1`, `hj2`).
pub(super) fn head_slot(name: &[u8]) -> Option<usize> {
    match name {
        b"hj1" => Some(0),
        b"hj2" => Some(1),
        _ => None,
    }
}

/// The slot in [`KickPercept::feet`] of the force sensor named `name` (`lf`, `rf`, `lf1`, `rf1`).
pub(super) fn foot_slot(name: &[u8]) -> Option<usize> {
    match name {
        b"lf" => Some(0),
        b"rf" => Some(1),
        b"lf1" => Some(2),
        b"rf1" => Some(3),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_what_the_kick_needs_and_nothing_else() {
        let message = b"(time (now 12.34))(GS (t 0.00) (pm PlayOn))(GYR (n torso) (rt 1.5 -2 3))(ACC (n torso) (a 0.1 0.2 9.8))(HJ (n hj1) (ax 5))(HJ (n hj2) (ax -3))(See (F1L (pol 1 2 3)) (B (pol 0.5 -10 -40)))(HJ (n raj1) (ax -90))(HJ (n llj1) (ax 1))(FRP (n lf) (c 0.01 0.02 -0.01) (f 0 0 20))(HJ (n llj7) (ax 7))(HJ (n rlj1) (ax -1))(FRP (n rf1) (c 0 0 0) (f 1 2 3))(HJ (n rlj7) (ax -7))";
        let mut p = KickPercept::default();
        p.parse(message);
        assert_eq!(p.time, Some(12.34));
        assert_eq!(p.play_mode, Some(PlayMode::PlayOn));
        assert_eq!(p.gyr, [1.5, -2.0, 3.0]);
        assert_eq!(p.acc, [0.1, 0.2, 9.8]);
        assert_eq!(p.head, [5.0, -3.0]);
        assert_eq!(
            (p.legs[0], p.legs[6], p.legs[7], p.legs[13]),
            (1.0, 7.0, -1.0, -7.0)
        );
        assert_eq!(p.legs_seen, 4);
        assert_eq!(p.feet[0].unwrap().force, [0.0, 0.0, 20.0]);
        assert!(p.feet[1].is_none() && p.feet[2].is_none());
        assert_eq!(p.feet[3].unwrap().force, [1.0, 2.0, 3.0]);
        assert!(p.vision);
        assert_eq!(p.ball.unwrap().vertical, -40.0);
        // A second parse forgets the first.
        p.parse(b"(time (now 1))(HJ (n llj1) (ax 2");
        assert_eq!(p.time, Some(1.0));
        assert!(p.ball.is_none() && !p.vision && p.feet[0].is_none());
    }
}
