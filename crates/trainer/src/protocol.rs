//! The messages of the trainer <-> runner protocol (`protocol/trainer.md`), as values, with their encoding
//! and decoding. Framing is `sexp`'s 4-byte length prefix; this module sees only payloads.

use crate::grid::Task;

/// The protocol's name in `hello` and `welcome`.
pub const PROTOCOL_NAME: &str = "sparkrl-trainer";
/// The protocol version this crate speaks.
pub const PROTOCOL_VERSION: u64 = 1;
/// The largest payload either side accepts.
pub const MAX_MESSAGE: usize = 64 * 1024;

/// A message from a runner to the trainer.
#[derive(Debug, Clone, PartialEq)]
pub enum ToTrainer {
    /// The first message: the protocol the runner speaks and an optional name.
    Hello {
        /// Protocol name (should be [`PROTOCOL_NAME`]).
        protocol: String,
        /// Protocol version (should be [`PROTOCOL_VERSION`]).
        version: u64,
        /// The runner's name for logs.
        runner: Option<String>,
    },
    /// Ask for the next task.
    Next,
    /// The student's reward for a task.
    Report {
        /// The task's id.
        task: u64,
        /// The task's cell.
        cell: usize,
        /// The reward.
        reward: f64,
    },
}

/// Error codes of an `(error ...)` message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorCode {
    /// Another protocol or version.
    Version,
    /// Not a message of this protocol.
    Malformed,
    /// A message at the wrong time.
    OutOfOrder,
    /// An unusable value.
    BadValue,
    /// The trainer failed.
    Internal,
}

impl ErrorCode {
    /// The code's atom.
    pub fn as_str(&self) -> &'static str {
        match self {
            ErrorCode::Version => "version",
            ErrorCode::Malformed => "malformed",
            ErrorCode::OutOfOrder => "out-of-order",
            ErrorCode::BadValue => "bad-value",
            ErrorCode::Internal => "internal",
        }
    }

    /// The code of an atom.
    pub fn parse(text: &str) -> Option<ErrorCode> {
        [
            ErrorCode::Version,
            ErrorCode::Malformed,
            ErrorCode::OutOfOrder,
            ErrorCode::BadValue,
            ErrorCode::Internal,
        ]
        .into_iter()
        .find(|c| c.as_str() == text)
    }
}

/// A message from the trainer to a runner.
#[derive(Debug, Clone, PartialEq)]
pub enum ToRunner {
    /// The hello was accepted.
    Welcome {
        /// The grid's name.
        grid: String,
        /// Its number of cells.
        cells: usize,
        /// The runner's id in the trainer.
        runner: u64,
    },
    /// The next task.
    Task {
        /// Its id.
        id: u64,
        /// The task.
        task: Task,
    },
    /// A report was recorded.
    Ok {
        /// The task reported.
        task: u64,
        /// Episodes recorded in the run so far.
        episodes: u64,
    },
    /// Something was wrong; the connection closes.
    Error {
        /// What kind of fault.
        code: ErrorCode,
        /// A human-readable explanation.
        detail: String,
    },
}

/// A payload that is not a message of this protocol.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("malformed message: {0}")]
pub struct MalformedMessage(pub String);

/// Words safe as atoms: parentheses would end the list, so they become brackets.
fn atoms(text: &str) -> String {
    text.replace('(', "[").replace(')', "]")
}

/// A name atom: runs of white space or parentheses become `_` (one atom, never empty).
fn name_atom(text: &str) -> String {
    let cleaned: String = text
        .chars()
        .map(|c| {
            if c <= ' ' || c == '(' || c == ')' {
                '_'
            } else {
                c
            }
        })
        .collect();
    if cleaned.is_empty() {
        "_".into()
    } else {
        cleaned
    }
}

impl ToTrainer {
    /// The payload.
    pub fn encode(&self) -> Vec<u8> {
        match self {
            ToTrainer::Hello {
                protocol,
                version,
                runner,
            } => {
                let mut text = format!("(hello (protocol {} {version})", name_atom(protocol));
                if let Some(name) = runner {
                    text.push_str(&format!(" (runner {})", name_atom(name)));
                }
                text.push(')');
                text.into_bytes()
            }
            ToTrainer::Next => b"(next)".to_vec(),
            ToTrainer::Report { task, cell, reward } => {
                format!("(report (task {task}) (cell {cell}) (reward {reward}))").into_bytes()
            }
        }
    }

    /// Reads a payload.
    pub fn decode(payload: &[u8]) -> Result<ToTrainer, MalformedMessage> {
        let parsed = one_list(payload)?;
        let list = parsed
            .doc
            .lists()
            .next()
            .expect("one_list checked there is one list");
        match list.name() {
            Some("hello") => {
                let protocol = list
                    .child("protocol")
                    .ok_or_else(|| missing("hello", "protocol"))?;
                let name = protocol
                    .atom_arg(0)
                    .and_then(|a| a.as_str())
                    .ok_or_else(|| missing("protocol", "name"))?;
                let version = protocol
                    .atom_arg(1)
                    .and_then(|a| a.as_str()?.parse::<u64>().ok())
                    .ok_or_else(|| missing("protocol", "version"))?;
                let runner = list
                    .value_of("runner")
                    .and_then(|a| a.as_str())
                    .map(str::to_owned);
                Ok(ToTrainer::Hello {
                    protocol: name.to_owned(),
                    version,
                    runner,
                })
            }
            Some("next") => Ok(ToTrainer::Next),
            Some("report") => Ok(ToTrainer::Report {
                task: integer(&list, "report", "task")?,
                cell: integer(&list, "report", "cell")? as usize,
                reward: number(&list, "report", "reward")?,
            }),
            Some(other) => Err(MalformedMessage(format!("unknown message {other:?}"))),
            None => Err(MalformedMessage("a list without a name".into())),
        }
    }
}

impl ToRunner {
    /// The payload.
    pub fn encode(&self) -> Vec<u8> {
        match self {
            ToRunner::Welcome {
                grid,
                cells,
                runner,
            } => format!(
                "(welcome (protocol {PROTOCOL_NAME} {PROTOCOL_VERSION}) (grid {}) (cells {cells}) (runner {runner}))",
                name_atom(grid)
            ),
            ToRunner::Task { id, task } => format!(
                "(task (id {id}) (cell {}) (distance {}) (direction {}) (rel_x {}) (rel_y {}))",
                task.cell, task.distance, task.direction_deg, task.rel_x, task.rel_y
            ),
            ToRunner::Ok { task, episodes } => format!("(ok (task {task}) (episodes {episodes}))"),
            ToRunner::Error { code, detail } => {
                format!("(error (code {}) (detail {}))", code.as_str(), atoms(detail))
            }
        }
        .into_bytes()
    }

    /// Reads a payload.
    pub fn decode(payload: &[u8]) -> Result<ToRunner, MalformedMessage> {
        let parsed = one_list(payload)?;
        let list = parsed
            .doc
            .lists()
            .next()
            .expect("one_list checked there is one list");
        match list.name() {
            Some("welcome") => Ok(ToRunner::Welcome {
                grid: list
                    .value_of("grid")
                    .and_then(|a| a.as_str())
                    .ok_or_else(|| missing("welcome", "grid"))?
                    .to_owned(),
                cells: integer(&list, "welcome", "cells")? as usize,
                runner: integer(&list, "welcome", "runner")?,
            }),
            Some("task") => Ok(ToRunner::Task {
                id: integer(&list, "task", "id")?,
                task: Task {
                    cell: integer(&list, "task", "cell")? as usize,
                    distance: number(&list, "task", "distance")?,
                    direction_deg: number(&list, "task", "direction")?,
                    rel_x: number(&list, "task", "rel_x")?,
                    rel_y: number(&list, "task", "rel_y")?,
                },
            }),
            Some("ok") => Ok(ToRunner::Ok {
                task: integer(&list, "ok", "task")?,
                episodes: integer(&list, "ok", "episodes")?,
            }),
            Some("error") => {
                let code = list
                    .value_of("code")
                    .and_then(|a| ErrorCode::parse(a.as_str()?))
                    .ok_or_else(|| missing("error", "code"))?;
                let detail = list
                    .child("detail")
                    .map(|d| {
                        d.args()
                            .filter_map(|e| e.as_atom().and_then(|a| a.as_str()))
                            .collect::<Vec<_>>()
                            .join(" ")
                    })
                    .unwrap_or_default();
                Ok(ToRunner::Error { code, detail })
            }
            Some(other) => Err(MalformedMessage(format!("unknown message {other:?}"))),
            None => Err(MalformedMessage("a list without a name".into())),
        }
    }
}

fn missing(message: &str, field: &str) -> MalformedMessage {
    MalformedMessage(format!("{message} lacks a valid {field}"))
}

/// Parses `payload` and checks that it is exactly one complete list and nothing else.
fn one_list(payload: &[u8]) -> Result<sexp::Parsed<'_>, MalformedMessage> {
    let parsed = sexp::parse(payload);
    if let Some(error) = parsed.error {
        return Err(MalformedMessage(error.to_string()));
    }
    if !parsed.skipped_atoms.is_empty() {
        return Err(MalformedMessage("text outside a list".into()));
    }
    let count = parsed.doc.lists().count();
    if count != 1 {
        return Err(MalformedMessage(format!(
            "{count} lists in one message, expected 1"
        )));
    }
    Ok(parsed)
}

fn integer(list: &sexp::List<'_, '_>, message: &str, field: &str) -> Result<u64, MalformedMessage> {
    list.value_of(field)
        .and_then(|a| a.as_str()?.parse::<u64>().ok())
        .ok_or_else(|| missing(message, field))
}

fn number(list: &sexp::List<'_, '_>, message: &str, field: &str) -> Result<f64, MalformedMessage> {
    list.value_of(field)
        .and_then(|a| a.as_f64())
        .ok_or_else(|| missing(message, field))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::TaskGrid;

    #[test]
    fn every_message_round_trips_exactly() {
        let grid = TaskGrid::distance_direction();
        let mut task = grid.task(37);
        task.rel_x = -0.1 - 0.2; // a number with a long shortest form
        let to_runner = [
            ToRunner::Welcome {
                grid: "distance-direction".into(),
                cells: 252,
                runner: 3,
            },
            ToRunner::Task { id: 17, task },
            ToRunner::Ok {
                task: 17,
                episodes: 99,
            },
            ToRunner::Error {
                code: ErrorCode::OutOfOrder,
                detail: "task 2 is still outstanding".into(),
            },
        ];
        for message in to_runner {
            assert_eq!(ToRunner::decode(&message.encode()).unwrap(), message);
        }
        let to_trainer = [
            ToTrainer::Hello {
                protocol: PROTOCOL_NAME.into(),
                version: PROTOCOL_VERSION,
                runner: Some("kick-0".into()),
            },
            ToTrainer::Hello {
                protocol: PROTOCOL_NAME.into(),
                version: 7,
                runner: None,
            },
            ToTrainer::Next,
            ToTrainer::Report {
                task: 1,
                cell: 251,
                reward: -12.345678901234567,
            },
        ];
        for message in to_trainer {
            assert_eq!(ToTrainer::decode(&message.encode()).unwrap(), message);
        }
    }

    #[test]
    fn malformed_payloads_are_errors() {
        for bad in [
            &b""[..],
            b"(next",
            b"(next))",
            b"(next)(next)",
            b"next",
            b"(fly)",
            b"(())",
            b"(report (task 1) (cell 2))",
            b"(report (task -1) (cell 2) (reward 1))",
            b"(report (task 1) (cell x) (reward 1))",
            b"(report (task 1) (cell 2) (reward abc))",
            b"(hello (protocol sparkrl-trainer))",
            b"(hello)",
            b"\xff\xfe",
        ] {
            assert!(
                ToTrainer::decode(bad).is_err(),
                "{:?}",
                String::from_utf8_lossy(bad)
            );
        }
        // A non-finite reward parses (the trainer refuses it as a bad value, not as malformed).
        assert!(matches!(
            ToTrainer::decode(b"(report (task 1) (cell 2) (reward nan))"),
            Ok(ToTrainer::Report { reward, .. }) if reward.is_nan()
        ));
        // Parentheses in an error's detail do not break the message.
        let error = ToRunner::Error {
            code: ErrorCode::Malformed,
            detail: "unexpected ')' (rest dropped)".into(),
        };
        assert!(matches!(
            ToRunner::decode(&error.encode()),
            Ok(ToRunner::Error { .. })
        ));
    }
}
