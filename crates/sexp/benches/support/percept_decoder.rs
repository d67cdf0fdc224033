//! A typed decoder of NAO percepts, two ways (from the tree and with the cursor), shared by
//! the `parse` benchmark and the `parse_speed` example. The agent crate owns the real percept
//! types; this one exists to measure the reader on the work an agent does.

#![allow(dead_code)]

use sexp::{Atom, Cursor, Document, List};

/// Everything an agent reads from one percept, as typed values.
#[derive(Debug, Default)]
pub struct Percept<'a> {
    /// Simulation time (`time now`).
    pub time: f32,
    /// Uniform number, in the first message after `init`.
    pub unum: Option<i32>,
    /// Team side, in the first message after `init`.
    pub team: Option<&'a str>,
    /// Goals left and right.
    pub score: [i32; 2],
    /// Game time (`GS t`).
    pub game_time: f32,
    /// Play mode name.
    pub play_mode: &'a str,
    /// The gyroscope's name (`torso`).
    pub gyr_name: &'a str,
    /// Gyroscope rates, degrees per second.
    pub gyr: [f32; 3],
    /// The accelerometer's name (`torso`).
    pub acc_name: &'a str,
    /// Accelerometer, m/s^2.
    pub acc: [f32; 3],
    /// Joint perceptor names and angles in degrees.
    pub joints: Vec<(&'a str, f32)>,
    /// Force resistance perceptors: name, centre, force.
    pub feet: Vec<(&'a str, [f32; 3], [f32; 3])>,
    /// Seen objects and their polar coordinates.
    pub seen: Vec<(&'a str, [f32; 3])>,
    /// Seen field lines: both ends in polar coordinates.
    pub lines: Vec<[f32; 6]>,
    /// Seen players: team and uniform number.
    pub players: Vec<(&'a str, i32)>,
    /// Seen body parts of the players: index into `players`, part name, polar coordinates.
    pub player_parts: Vec<(usize, &'a str, [f32; 3])>,
    /// Heard messages.
    pub hear: Vec<Heard<'a>>,
}

/// One `(hear TEAM TIME self|DIRECTION MESSAGE)`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Heard<'a> {
    /// The speaker's team (empty in the older form without it).
    pub team: &'a str,
    /// When it was said.
    pub time: f32,
    /// The direction of the speaker in degrees, `None` for `self`.
    pub direction: Option<f32>,
    /// The message bytes.
    pub message: &'a [u8],
}

impl<'a> Heard<'a> {
    /// Reads the atoms of a `hear` predicate (four of them, or three in the older form).
    fn from_atoms(atoms: impl Iterator<Item = Atom<'a>>) -> Option<Heard<'a>> {
        let mut slots: [Option<Atom<'a>>; 4] = [None; 4];
        let mut count = 0;
        for atom in atoms {
            if let Some(slot) = slots.get_mut(count) {
                *slot = Some(atom);
            }
            count += 1;
        }
        let (team, [time, speaker, message]) = match (count, slots) {
            (4, [Some(team), Some(a), Some(b), Some(c)]) => (team.as_str()?, [a, b, c]),
            (3, [Some(a), Some(b), Some(c), None]) => ("", [a, b, c]),
            _ => return None,
        };
        let direction = match speaker.as_bytes() {
            b"self" => None,
            _ => Some(speaker.as_f32()?),
        };
        Some(Heard {
            team,
            time: time.as_f32()?,
            direction,
            message: message.as_bytes(),
        })
    }
}

/// Empties every list of `p` (their allocations are kept).
fn clear(p: &mut Percept<'_>) {
    p.joints.clear();
    p.feet.clear();
    p.seen.clear();
    p.lines.clear();
    p.players.clear();
    p.player_parts.clear();
    p.hear.clear();
}

fn floats<const N: usize>(list: Option<List<'_, '_>>) -> [f32; N] {
    let mut out = [0.0; N];
    if let Some(list) = list {
        for (slot, atom) in out.iter_mut().zip(list.args().filter_map(|e| e.as_atom())) {
            *slot = atom.as_f32().unwrap_or(0.0);
        }
    }
    out
}

/// The typed decode over the tree, reading children by position.
pub fn decode<'a>(doc: &Document<'a>, p: &mut Percept<'a>) {
    clear(p);
    for list in doc.lists() {
        let mut parts = list.children();
        let Some(head) = parts.next().and_then(|e| e.as_atom()) else {
            continue;
        };
        // Positional reads in the layout the server writes; a child that is not where it is
        // expected reads as a default value.
        let mut next_list = || parts.next().and_then(|e| e.as_list());
        match head.as_bytes() {
            b"HJ" => {
                let name = next_list()
                    .and_then(|l| l.atom_arg(0))
                    .and_then(|a| a.as_str());
                let angle = next_list()
                    .and_then(|l| l.atom_arg(0))
                    .and_then(|a| a.as_f32());
                p.joints.push((name.unwrap_or(""), angle.unwrap_or(0.0)));
            }
            b"time" => p.time = floats::<1>(next_list())[0],
            b"GS" => {
                for item in std::iter::from_fn(next_list) {
                    let value = item.atom_arg(0);
                    match item.head().map(|h| h.as_bytes()) {
                        Some(b"unum") => p.unum = value.and_then(|a| a.as_i32()),
                        Some(b"team") => p.team = value.and_then(|a| a.as_str()),
                        Some(b"sl") => p.score[0] = value.and_then(|a| a.as_i32()).unwrap_or(0),
                        Some(b"sr") => p.score[1] = value.and_then(|a| a.as_i32()).unwrap_or(0),
                        Some(b"t") => p.game_time = value.and_then(|a| a.as_f32()).unwrap_or(0.0),
                        Some(b"pm") => p.play_mode = value.and_then(|a| a.as_str()).unwrap_or(""),
                        _ => {}
                    }
                }
            }
            b"GYR" => {
                let name = next_list().and_then(|l| l.atom_arg(0));
                p.gyr_name = name.and_then(|a| a.as_str()).unwrap_or("");
                p.gyr = floats(next_list());
            }
            b"ACC" => {
                let name = next_list().and_then(|l| l.atom_arg(0));
                p.acc_name = name.and_then(|a| a.as_str()).unwrap_or("");
                p.acc = floats(next_list());
            }
            b"FRP" => {
                let name = next_list()
                    .and_then(|l| l.atom_arg(0))
                    .and_then(|a| a.as_str());
                let c = floats(next_list());
                let f = floats(next_list());
                p.feet.push((name.unwrap_or(""), c, f));
            }
            b"See" => {
                for object in std::iter::from_fn(next_list) {
                    let mut object_parts = object.children();
                    let name = object_parts.next().and_then(|e| e.as_atom());
                    let name = name.map(|a| a.as_bytes()).unwrap_or_default();
                    if name == b"L" {
                        let a: [f32; 3] = floats(object_parts.next().and_then(|e| e.as_list()));
                        let b: [f32; 3] = floats(object_parts.next().and_then(|e| e.as_list()));
                        p.lines.push([a[0], a[1], a[2], b[0], b[1], b[2]]);
                    } else if name == b"P" {
                        let (mut team, mut id) = ("", 0);
                        let player = p.players.len();
                        for part in object_parts.filter_map(|e| e.as_list()) {
                            let value = part.atom_arg(0);
                            match part.head().map(|h| h.as_bytes()) {
                                Some(b"team") => {
                                    team = value.and_then(|a| a.as_str()).unwrap_or("")
                                }
                                Some(b"id") => id = value.and_then(|a| a.as_i32()).unwrap_or(0),
                                _ => {
                                    let name = part.name().unwrap_or("");
                                    p.player_parts
                                        .push((player, name, floats(part.child("pol"))));
                                }
                            }
                        }
                        p.players.push((team, id));
                    } else {
                        let pol = object.child("pol");
                        p.seen
                            .push((std::str::from_utf8(name).unwrap_or(""), floats(pol)));
                    }
                }
            }
            b"hear" => {
                p.hear
                    .extend(Heard::from_atoms(parts.map_while(|e| e.as_atom())));
            }
            _ => {}
        }
    }
}

/// The first `N` values of the list just entered (a slot whose atom is not a number reads 0, as
/// in the tree decoder), leaving the list open.
#[inline(always)]
fn cursor_values<const N: usize>(c: &mut Cursor<'_>) -> [f32; N] {
    c.f32s().map(|value| value.unwrap_or(0.0))
}

/// The values of the list just entered, leaving it.
#[inline(always)]
fn cursor_floats<const N: usize>(c: &mut Cursor<'_>) -> [f32; N] {
    let out = cursor_values(c);
    c.leave();
    out
}

/// The values of the next child list, whatever its head (the ends of a line are read by
/// position), leaving it.
fn cursor_next_floats(c: &mut Cursor<'_>) -> [f32; 3] {
    if c.enter().is_some() {
        cursor_floats(c)
    } else {
        [0.0; 3]
    }
}

/// The values of the first child list named `pol`, leaving the list entered last: the layout
/// `(pol ...)` first by template, else a search of the children.
#[inline(always)]
fn cursor_pol(c: &mut Cursor<'_>) -> [f32; 3] {
    if c.expect(b"(pol ") {
        return cursor_floats(c);
    }
    let mut pol = None;
    while let Some(part) = c.enter() {
        if part.as_bytes() == b"pol" && pol.is_none() {
            pol = Some(cursor_floats(c));
        } else {
            c.leave();
        }
    }
    pol.unwrap_or_default()
}

/// The name in `(n NAME)` or `(team NAME)`, leaving the list.
#[inline]
fn cursor_name<'a>(c: &mut Cursor<'a>) -> &'a str {
    let name = c.atom_str().unwrap_or("");
    c.leave();
    name
}

/// The rest of `(HJ ...)` after its first child, by head; leaves the `HJ`.
fn cursor_joint_rest<'a>(c: &mut Cursor<'a>, mut name: &'a str) -> (&'a str, f32) {
    let mut angle = 0.0;
    while let Some(child) = c.enter() {
        match child.as_bytes() {
            b"n" => name = cursor_name(c),
            b"ax" => [angle] = cursor_floats(c),
            _ => {
                c.leave();
            }
        }
    }
    c.leave();
    (name, angle)
}

/// `(P (team NAME) (id N) (PART (pol ...)) ...)` after its head; leaves the `P`.
fn cursor_player<'a>(c: &mut Cursor<'a>, p: &mut Percept<'a>) {
    let (mut team, mut id) = ("", 0);
    let player = p.players.len();
    while let Some(part) = c.enter() {
        match part.as_bytes() {
            b"team" => team = cursor_name(c),
            b"id" => {
                id = c.atom().and_then(|a| a.as_i32()).unwrap_or(0);
                c.leave();
            }
            _ => {
                let pol = cursor_pol(c);
                c.leave();
                p.player_parts
                    .push((player, c.text_of(part).unwrap_or(""), pol));
            }
        }
    }
    p.players.push((team, id));
    c.leave();
}

/// `(See OBJECT ...)` after its head; leaves the `See`.
fn cursor_see<'a>(c: &mut Cursor<'a>, p: &mut Percept<'a>) {
    loop {
        // Lines are most of what is seen: `(L (pol ...) (pol ...))` by template.
        if c.expect(b"(L (pol ") {
            let [a0, a1, a2] = cursor_values(c);
            let [b0, b1, b2] = if c.expect(b") (pol ") {
                cursor_values(c)
            } else {
                c.leave();
                cursor_next_floats(c)
            };
            p.lines.push([a0, a1, a2, b0, b1, b2]);
            if !c.expect(b"))") {
                c.leave();
                c.leave();
            }
            continue;
        }
        let Some(object) = c.enter() else {
            break;
        };
        match object.as_bytes() {
            b"L" => {
                let [a0, a1, a2] = cursor_next_floats(c);
                let [b0, b1, b2] = cursor_next_floats(c);
                p.lines.push([a0, a1, a2, b0, b1, b2]);
                c.leave();
            }
            b"P" => cursor_player(c, p),
            _ => {
                let pol = cursor_pol(c);
                p.seen.push((c.text_of(object).unwrap_or(""), pol));
                c.leave();
            }
        }
    }
    c.leave();
}

/// The rest of `(time ...)`, `(GYR ...)` or `(ACC ...)` (named by `head`): their lists by
/// head, in any order and spacing; leaves the predicate.
fn cursor_sensor_rest<'a>(c: &mut Cursor<'a>, p: &mut Percept<'a>, head: &[u8]) {
    while let Some(child) = c.enter() {
        match (head, child.as_bytes()) {
            (_, b"now") => [p.time] = cursor_floats(c),
            (_, b"rt") => p.gyr = cursor_floats(c),
            (_, b"a") => p.acc = cursor_floats(c),
            (b"GYR", b"n") => p.gyr_name = cursor_name(c),
            (b"ACC", b"n") => p.acc_name = cursor_name(c),
            _ => {
                c.leave();
            }
        }
    }
    c.leave();
}

/// `(GS (sl N) (sr N) (t T) (pm MODE))` after its head (with `unum` and `team` in the first
/// message): the usual children by template, any other child by head; leaves the `GS`.
fn cursor_game_state<'a>(c: &mut Cursor<'a>, p: &mut Percept<'a>) {
    loop {
        if c.expect(b"(sl ") {
            p.score[0] = c.atom().and_then(|a| a.as_i32()).unwrap_or(0);
        } else if c.expect(b"(sr ") {
            p.score[1] = c.atom().and_then(|a| a.as_i32()).unwrap_or(0);
        } else if c.expect(b"(t ") {
            p.game_time = c.f32().unwrap_or(0.0);
        } else if c.expect(b"(pm ") {
            p.play_mode = c.atom_str().unwrap_or("");
        } else if let Some(child) = c.enter() {
            let value = c.atom();
            match child.as_bytes() {
                b"unum" => p.unum = value.and_then(|a| a.as_i32()),
                b"team" => p.team = value.and_then(|a| c.text_of(a)),
                b"sl" => p.score[0] = value.and_then(|a| a.as_i32()).unwrap_or(0),
                b"sr" => p.score[1] = value.and_then(|a| a.as_i32()).unwrap_or(0),
                b"t" => p.game_time = value.and_then(|a| a.as_f32()).unwrap_or(0.0),
                b"pm" => p.play_mode = value.and_then(|a| c.text_of(a)).unwrap_or(""),
                _ => {}
            }
        } else {
            break;
        }
        c.leave();
    }
    c.leave();
}

/// The same typed decode with the cursor: each call expects the piece the server's layout puts
/// there, so branches are predictable; the most frequent layouts (joints, lines, `(pol ...)`) are
/// read by template with [`Cursor::expect`], and whatever differs from a template goes on through
/// the general path (by head, any spacing). Unknown children are left unread.
pub fn decode_cursor<'a>(src: &'a [u8], p: &mut Percept<'a>) {
    clear(p);
    // One UTF-8 check for the whole message: names are then slices of it, with no check each.
    let mut c = match std::str::from_utf8(src) {
        Ok(text) => Cursor::from_text(text),
        Err(_) => Cursor::new(src),
    };
    loop {
        // The joint layout the server writes, `(HJ (n NAME) (ax DEG))`, by template.
        if c.expect(b"(HJ (n ") {
            let name = c.atom_str().unwrap_or("");
            let joint = if c.expect(b") (ax ") {
                let angle = c.f32().unwrap_or(0.0);
                if !c.expect(b"))") {
                    c.leave();
                    c.leave();
                }
                (name, angle)
            } else {
                c.leave();
                cursor_joint_rest(&mut c, name)
            };
            p.joints.push(joint);
            continue;
        }
        // The other predicates of every percept, by template too.
        if c.expect(b"(time (now ") {
            p.time = c.f32().unwrap_or(0.0);
            if !c.expect(b"))") {
                c.leave();
                cursor_sensor_rest(&mut c, p, b"time");
            }
            continue;
        }
        if c.expect(b"(GS ") {
            cursor_game_state(&mut c, p);
            continue;
        }
        if c.expect(b"(GYR (n ") {
            p.gyr_name = c.atom_str().unwrap_or("");
            if c.expect(b") (rt ") {
                p.gyr = cursor_values(&mut c);
                if c.expect(b"))") {
                    continue;
                }
            }
            c.leave();
            cursor_sensor_rest(&mut c, p, b"GYR");
            continue;
        }
        if c.expect(b"(ACC (n ") {
            p.acc_name = c.atom_str().unwrap_or("");
            if c.expect(b") (a ") {
                p.acc = cursor_values(&mut c);
                if c.expect(b"))") {
                    continue;
                }
            }
            c.leave();
            cursor_sensor_rest(&mut c, p, b"ACC");
            continue;
        }
        if c.expect(b"(See ") {
            cursor_see(&mut c, p);
            continue;
        }
        let Some(head) = c.enter() else {
            break;
        };
        match head.as_bytes() {
            b"HJ" => {
                let joint = cursor_joint_rest(&mut c, "");
                p.joints.push(joint);
            }
            b"See" => cursor_see(&mut c, p),
            name @ (b"time" | b"GYR" | b"ACC") => cursor_sensor_rest(&mut c, p, name),
            b"GS" => cursor_game_state(&mut c, p),
            b"FRP" => {
                let (mut name, mut centre, mut force) = ("", [0.0f32; 3], [0.0f32; 3]);
                while let Some(child) = c.enter() {
                    match child.as_bytes() {
                        b"n" => name = cursor_name(&mut c),
                        b"c" => centre = cursor_floats(&mut c),
                        b"f" => force = cursor_floats(&mut c),
                        _ => {
                            c.leave();
                        }
                    }
                }
                p.feet.push((name, centre, force));
                c.leave();
            }
            b"hear" => {
                p.hear
                    .extend(Heard::from_atoms(std::iter::from_fn(|| c.atom())));
                c.leave();
            }
            _ => {
                c.leave();
            }
        }
    }
}
