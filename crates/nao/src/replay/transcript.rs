//! Reading conformance transcripts (`NAME.txt`, see `../shared/conformance/README.md`): the server's percepts
//! and the client's commands of one connection, with the message numbering the timing rules refer to.

use super::sexpr::{Node, parse_message};

/// What can go wrong when a transcript is read.
#[derive(Debug, thiserror::Error)]
pub enum TranscriptError {
    /// A line does not have the six tab-separated columns.
    #[error("line {line}: expected 6 tab-separated columns")]
    Columns {
        /// 1-based line number.
        line: usize,
    },
    /// The cycle column is not a number.
    #[error("line {line}: bad cycle number `{text}`")]
    Cycle {
        /// 1-based line number.
        line: usize,
        /// The offending text.
        text: String,
    },
}

/// One force resistance perceptor reading: centre and force in the foot frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FrpReading {
    /// Perceptor name (`rf`, `lf`, `rf1`, `lf1`).
    pub name: String,
    /// Force centre (m, foot frame).
    pub centre: [f64; 3],
    /// Total force (N, foot frame).
    pub force: [f64; 3],
}

/// The values of one server message that the physics determines.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Percept {
    /// The message number k (the k-th server message of the connection).
    pub index: u32,
    /// Game time from `GS (t ...)`.
    pub game_time: Option<f64>,
    /// Play mode from `GS (pm ...)`.
    pub play_mode: Option<String>,
    /// Team side from `GS (team left|right)` (only in the first message after `init`).
    pub team: Option<String>,
    /// `GYR (rt ...)`, deg/s in the torso frame.
    pub gyr: Option<[f64; 3]>,
    /// `ACC (a ...)`, m/s² in the torso frame.
    pub acc: Option<[f64; 3]>,
    /// `HJ` angles in message order, degrees.
    pub joints: Vec<(String, f64)>,
    /// `FRP` readings in message order (only feet in contact appear).
    pub frps: Vec<FrpReading>,
}

impl Percept {
    /// The angle reported for a joint perceptor.
    pub fn joint(&self, name: &str) -> Option<f64> {
        self.joints.iter().find(|(n, _)| n == name).map(|&(_, v)| v)
    }

    /// The FRP reading with this name, if the foot was in contact.
    pub fn frp(&self, name: &str) -> Option<&FrpReading> {
        self.frps.iter().find(|f| f.name == name)
    }
}

/// One client message: what the agent sent in reply to server message `reply_to`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Command {
    /// The number of server messages received when this was sent.
    pub reply_to: u32,
    /// `(scene PATH [TYPE])`: the robot type, if a scene was requested.
    pub scene_type: Option<u8>,
    /// `(beam X Y ANGLE)`.
    pub beam: Option<[f64; 3]>,
    /// Hinge commands `(effector velocity)` in the order sent (rad/s).
    pub joint_velocities: Vec<(String, f64)>,
}

/// A transcript reduced to one connection's percepts and commands.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Transcript {
    /// Server messages in order.
    pub percepts: Vec<Percept>,
    /// Client messages in order.
    pub commands: Vec<Command>,
}

impl Transcript {
    /// Parses the text of a transcript, keeping only the lines of connection `conn` (e.g. `A1`).
    pub fn parse(text: &str, conn: &str) -> Result<Transcript, TranscriptError> {
        let mut transcript = Transcript::default();
        for (n, line) in text.lines().enumerate() {
            if line.starts_with('#') || line.trim().is_empty() {
                continue;
            }
            let columns: Vec<&str> = line.splitn(6, '\t').collect();
            let [cycle, dir, connection, _wall, _len, payload] = columns[..] else {
                return Err(TranscriptError::Columns { line: n + 1 });
            };
            if connection != conn {
                continue;
            }
            let index: u32 = cycle.parse().map_err(|_| TranscriptError::Cycle {
                line: n + 1,
                text: cycle.to_string(),
            })?;
            // A deliberately malformed send ends with a tab and a note; the payload is what comes before it.
            let payload = payload.split('\t').next().unwrap_or("");
            let payload = unescape(payload);
            match dir {
                "S>C" => transcript.percepts.push(read_percept(index, &payload)),
                "C>S" => transcript.commands.push(read_command(index, &payload)),
                _ => {}
            }
        }
        Ok(transcript)
    }

    /// The percept with message number `index`.
    pub fn percept(&self, index: u32) -> Option<&Percept> {
        self.percepts.iter().find(|p| p.index == index)
    }

    /// The robot type the client asked for (`(scene ... TYPE)`), 0 if none was given.
    pub fn robot_type(&self) -> u8 {
        self.commands.iter().find_map(|c| c.scene_type).unwrap_or(0)
    }

    /// The side the robot plays on (`left` or `right`), from the first `GS` that names it.
    pub fn team(&self) -> Option<&str> {
        self.percepts.iter().find_map(|p| p.team.as_deref())
    }

    /// The first beam command and the message it replied to.
    pub fn beam(&self) -> Option<(u32, [f64; 3])> {
        self.commands
            .iter()
            .find_map(|c| c.beam.map(|b| (c.reply_to, b)))
    }
}

/// Undoes the transcript escaping: `\\`, `\n`, `\r`, `\t` and `\xNN`.
fn unescape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut chars = text.chars();
    while let Some(c) = chars.next() {
        if c != '\\' {
            out.push(c);
            continue;
        }
        match chars.next() {
            Some('n') => out.push('\n'),
            Some('r') => out.push('\r'),
            Some('t') => out.push('\t'),
            Some('x') => {
                let hex: String = chars.by_ref().take(2).collect();
                if let Ok(byte) = u8::from_str_radix(&hex, 16) {
                    out.push(char::from(byte));
                }
            }
            Some(other) => out.push(other),
            None => out.push('\\'),
        }
    }
    out
}

fn triple(values: Option<Vec<f64>>) -> Option<[f64; 3]> {
    match values?.as_slice() {
        &[x, y, z] => Some([x, y, z]),
        _ => None,
    }
}

fn name_of<'a>(node: &Node<'a>) -> Option<&'a str> {
    node.child("n")?.items()?.get(1)?.atom()
}

fn read_percept(index: u32, payload: &str) -> Percept {
    let mut percept = Percept {
        index,
        ..Percept::default()
    };
    for node in parse_message(payload) {
        match node.head() {
            Some("GS") => {
                percept.game_time = node.numbers("t").and_then(|v| v.first().copied());
                percept.play_mode = node
                    .child("pm")
                    .and_then(|pm| pm.items()?.get(1)?.atom())
                    .map(str::to_string);
                percept.team = node
                    .child("team")
                    .and_then(|t| t.items()?.get(1)?.atom())
                    .map(str::to_string);
            }
            Some("GYR") => percept.gyr = triple(node.numbers("rt")),
            Some("ACC") => percept.acc = triple(node.numbers("a")),
            Some("HJ") => {
                let angle = node.numbers("ax").and_then(|v| v.first().copied());
                if let (Some(name), Some(angle)) = (name_of(&node), angle) {
                    percept.joints.push((name.to_string(), angle));
                }
            }
            Some("FRP") => {
                let (centre, force) = (triple(node.numbers("c")), triple(node.numbers("f")));
                if let (Some(name), Some(centre), Some(force)) = (name_of(&node), centre, force) {
                    percept.frps.push(FrpReading {
                        name: name.to_string(),
                        centre,
                        force,
                    });
                }
            }
            _ => {}
        }
    }
    percept
}

fn read_command(reply_to: u32, payload: &str) -> Command {
    let mut command = Command {
        reply_to,
        ..Command::default()
    };
    for node in parse_message(payload) {
        let Some(items) = node.items() else { continue };
        let atoms: Vec<&str> = items.iter().filter_map(Node::atom).collect();
        match atoms.as_slice() {
            ["scene", _path, robot_type] => command.scene_type = robot_type.parse().ok(),
            ["scene", _path] => command.scene_type = Some(0),
            ["beam", x, y, angle] => {
                if let (Ok(x), Ok(y), Ok(a)) = (x.parse(), y.parse(), angle.parse()) {
                    command.beam = Some([x, y, a]);
                }
            }
            // A hinge effector: a name and one number. Like the original, an unparsable value acts as 0.
            [name, value] if items.len() == 2 && is_hinge_effector(name) => {
                command
                    .joint_velocities
                    .push((name.to_string(), value.parse().unwrap_or(0.0)));
            }
            _ => {}
        }
    }
    command
}

/// Hinge effector names of the NAO: he1, he2, rae1..4, lae1..4, rle1..7, lle1..7.
fn is_hinge_effector(name: &str) -> bool {
    let Some(prefix) = name.strip_suffix(|c: char| c.is_ascii_digit()) else {
        return false;
    };
    matches!(prefix, "he" | "rae" | "lae" | "rle" | "lle")
}

#[cfg(test)]
mod tests {
    use super::*;

    const SAMPLE: &str = "# cycle\tdir\tconn\tt_wall_s\tlen\tpayload(escaped)\n\
        0\tC>S\tA1\t0.0\t38\t(scene rsg/agent/nao/nao_hetero.rsg 4)\n\
        2\tC>S\tA1\t0.1\t18\t(beam -3 0 0)(syn)\n\
        7\tS>C\tA1\t0.2\t10\t(time (now 1.00))(GS (unum 1) (team right) (t 0.00) (pm BeforeKickOff))(GYR (n torso) (rt 0.53 0.00 -0.00))\
(ACC (n torso) (a 0.00 -0.00 0.02))(HJ (n hj1) (ax -0.57))(FRP (n rf) (c -0.00 -0.02 -0.01) (f 0.00 -0.14 74.74))\n\
        7\tC>S\tA1\t0.3\t20\t(syn)(he1 0.5)(lle4 abc)(foo 1)\n\
        7\t--\tA1\t0.3\t-1\t#note\n\
        8\tS>C\tA2\t0.2\t10\t(HJ (n hj1) (ax 9))\n";

    #[test]
    fn reads_percepts_and_commands() {
        let t = Transcript::parse(SAMPLE, "A1").unwrap();
        assert_eq!(t.robot_type(), 4);
        assert_eq!(t.team(), Some("right"));
        assert_eq!(t.beam(), Some((2, [-3.0, 0.0, 0.0])));
        assert_eq!(t.percepts.len(), 1);
        let p = t.percept(7).unwrap();
        assert_eq!(p.gyr, Some([0.53, 0.0, -0.0]));
        assert_eq!(p.joint("hj1"), Some(-0.57));
        assert_eq!(p.frp("rf").unwrap().force, [0.0, -0.14, 74.74]);
        assert_eq!(p.play_mode.as_deref(), Some("BeforeKickOff"));
        let c = &t.commands[2];
        assert_eq!(
            c.joint_velocities,
            vec![("he1".to_string(), 0.5), ("lle4".to_string(), 0.0)]
        );
    }

    #[test]
    fn bad_lines_are_errors() {
        assert!(Transcript::parse("1\tS>C\n", "A1").is_err());
        assert!(Transcript::parse("x\tS>C\tA1\t0\t0\t()\n", "A1").is_err());
        assert_eq!(unescape(r"a\\b\x41\t"), "a\\bA\t");
        assert!(!is_hinge_effector("hé") && !is_hinge_effector("") && is_hinge_effector("lle7"));
    }
}
