//! Conformance of the reader and the writer against every payload recorded from rcssserver3d 0.7.3.
//!
//! Needs `../shared` beside the checkout: skips without it, fails without it when `CI=true`.

use sexp::number::{write_fixed2, write_g6};
use sexp::{Element, FrameError, FrameReader, List, ParseErrorKind, parse};
use sparkrl_tests::{Direction, Line, transcript, transcript_names};

/// Writes `list` back in the agent percept layout: children separated by one space. Atoms that
/// look like two-decimal numbers go through the number writer, so a byte-identical result proves
/// both the structure and the number format.
fn write_agent_layout(list: &List<'_, '_>, out: &mut Vec<u8>) {
    out.push(b'(');
    for (i, child) in list.children().enumerate() {
        if i > 0 {
            out.push(b' ');
        }
        match child {
            Element::Atom(atom) => match atom.as_str().filter(|s| is_fixed2(s)) {
                Some(text) => write_fixed2(out, text.parse().expect("a fixed2 atom is a number")),
                None => out.extend_from_slice(atom.as_bytes()),
            },
            Element::List(inner) => write_agent_layout(&inner, out),
        }
    }
    out.push(b')');
}

/// `-?digits.dd`: the shape of every float in an agent percept.
fn is_fixed2(s: &str) -> bool {
    let s = s.strip_prefix('-').unwrap_or(s);
    match s.split_once('.') {
        Some((int, frac)) => {
            !int.is_empty()
                && int.bytes().all(|b| b.is_ascii_digit())
                && frac.len() == 2
                && frac.bytes().all(|b| b.is_ascii_digit())
        }
        None => false,
    }
}

/// A number as a C++ stream prints it: digits, sign, point, exponent, and at least one digit.
fn is_stream_number(s: &str) -> bool {
    s.bytes().any(|b| b.is_ascii_digit())
        && s.bytes()
            .all(|b| b.is_ascii_digit() || matches!(b, b'-' | b'+' | b'.' | b'e'))
        && s.parse::<f64>().is_ok()
}

/// White space folded: none next to parentheses, single spaces between atoms.
fn fold_space(bytes: &[u8]) -> Vec<u8> {
    let mut out: Vec<u8> = Vec::with_capacity(bytes.len());
    let mut pending_space = false;
    for &b in bytes {
        if b.is_ascii_whitespace() {
            pending_space = true;
            continue;
        }
        let after_paren = matches!(out.last(), Some(b'(' | b')'));
        if pending_space && !out.is_empty() && !matches!(b, b'(' | b')') && !after_paren {
            out.push(b' ');
        }
        pending_space = false;
        out.push(b);
    }
    out
}

fn messages(lines: &[Line]) -> impl Iterator<Item = &Line> {
    lines
        .iter()
        .filter(|l| l.dir != Direction::Note && l.note.is_none())
}

#[test]
fn every_recorded_payload_parses_with_the_same_structure() {
    let Some(names) = transcript_names() else {
        return;
    };
    assert!(
        names.len() >= 19,
        "expected the full set of transcripts, got {names:?}"
    );
    let mut checked = 0usize;
    for name in &names {
        let lines = transcript(name).expect("shared is present");
        for line in messages(&lines) {
            let parsed = parse(&line.payload);
            let context = || format!("{name} cycle {} {:?} {}", line.cycle, line.dir, line.conn);
            assert!(parsed.error.is_none(), "{}: {:?}", context(), parsed.error);
            assert!(parsed.skipped_atoms.is_empty(), "{}", context());
            let mut rebuilt = Vec::new();
            for list in parsed.doc.lists() {
                write_agent_layout(&list, &mut rebuilt);
            }
            if line.dir == Direction::ServerToClient && line.conn != "MON" {
                // Agent percepts: the exact layout, every number through the two-decimal writer.
                assert_eq!(
                    String::from_utf8_lossy(&rebuilt),
                    String::from_utf8_lossy(&line.payload),
                    "{}",
                    context()
                );
            } else {
                assert_eq!(
                    String::from_utf8_lossy(&fold_space(&rebuilt)),
                    String::from_utf8_lossy(&fold_space(&line.payload)),
                    "{}",
                    context()
                );
            }
            checked += 1;
        }
    }
    assert!(checked > 10_000, "only {checked} payloads checked");
}

#[test]
fn every_monitor_number_reproduces_through_the_stream_writer() {
    let Some(names) = transcript_names() else {
        return;
    };
    let mut numbers = 0usize;
    for name in names.iter().filter(|n| n.ends_with("_monitor")) {
        let lines = transcript(name).expect("shared is present");
        for line in messages(&lines).filter(|l| l.dir == Direction::ServerToClient) {
            let text = String::from_utf8(line.payload.clone()).expect("monitor text is ASCII");
            for token in text.split(|c: char| c.is_whitespace() || c == '(' || c == ')') {
                if !is_stream_number(token) {
                    continue;
                }
                let value: f32 = token.parse().expect("checked above");
                let mut out = Vec::new();
                write_g6(&mut out, value as f64);
                assert_eq!(
                    String::from_utf8_lossy(&out),
                    token,
                    "{name} cycle {}",
                    line.cycle
                );
                numbers += 1;
            }
        }
    }
    assert!(numbers > 50_000, "only {numbers} monitor numbers checked");
}

fn frames(bytes: &[u8]) -> (Vec<Vec<u8>>, Option<FrameError>) {
    let mut reader = FrameReader::new(bytes);
    let mut out = Vec::new();
    loop {
        match reader.read_frame() {
            Ok(Some(frame)) => out.push(frame.to_vec()),
            Ok(None) => return (out, None),
            Err(e) => return (out, Some(e)),
        }
    }
}

fn names_of(payload: &[u8]) -> Vec<Option<String>> {
    parse(payload)
        .doc
        .lists()
        .map(|l| l.name().map(str::to_string))
        .collect()
}

fn some(names: &[&str]) -> Vec<Option<String>> {
    names.iter().map(|n| Some(n.to_string())).collect()
}

#[test]
fn each_malformed_input_of_e_malformed_is_read_as_the_original_reads_it() {
    let Some(lines) = transcript("e_malformed") else {
        return;
    };
    let malformed: Vec<&Line> = lines
        .iter()
        .filter(|l| l.dir == Direction::ClientToServer && l.note.is_some())
        .collect();
    assert_eq!(
        malformed.len(),
        12,
        "the scenario's set of malformed sends changed"
    );
    for line in malformed {
        let note = line.note.as_deref().unwrap_or_default();
        let payload = &line.payload[..];
        let parsed = parse(payload);
        match note {
            n if n.starts_with("unknown effector") => {
                assert_eq!(names_of(payload), some(&["syn", "foo", "lle99"]));
                assert!(parsed.error.is_none());
            }
            n if n.starts_with("unknown top-level atom") => {
                assert_eq!(names_of(payload), some(&["syn"]));
                assert_eq!(parsed.skipped_atoms.len(), 2);
            }
            n if n.starts_with("unbalanced: missing close") => {
                assert_eq!(names_of(payload), some(&["syn"]));
                assert_eq!(
                    parsed.error.map(|e| e.kind),
                    Some(ParseErrorKind::UnclosedList)
                );
            }
            n if n.starts_with("unbalanced: extra close") => {
                assert_eq!(names_of(payload), some(&["syn"]));
                assert_eq!(
                    parsed.error.map(|e| e.kind),
                    Some(ParseErrorKind::UnexpectedClose)
                );
            }
            n if n.starts_with("zero-length message") => {
                let (frames, error) = frames(payload);
                assert!(error.is_none());
                assert_eq!(frames, vec![b"(syn)".to_vec()]);
            }
            n if n.starts_with("two messages in one TCP write") => {
                let (frames, error) = frames(payload);
                assert!(error.is_none());
                assert_eq!(frames, vec![b"(syn)".to_vec(), b"(he1 0.25)".to_vec()]);
            }
            n if n.starts_with("effector with wrong arg type") => {
                assert_eq!(names_of(payload), some(&["syn", "he1", "beam"]));
                let he1 = parsed.doc.find("he1").unwrap();
                assert_eq!(he1.atom_arg(0).unwrap().as_f32(), None);
            }
            n if n.starts_with("nested junk") => {
                assert_eq!(names_of(payload), vec![Some("syn".into()), None, None]);
                assert!(parsed.error.is_none());
            }
            n if n.starts_with("non-ASCII bytes") => {
                let say = parsed.doc.find("say").unwrap();
                assert_eq!(say.atom_arg(0).unwrap().as_bytes(), b"\xff\xfe");
                assert_eq!(say.atom_arg(0).unwrap().as_str(), None);
            }
            n if n.starts_with("length prefix SHORTER") => {
                // The original stalls this client forever; we read the 3-byte frame, then the
                // next "prefix" is payload text announcing ~1.8 GB: refused at once.
                let (frames, error) = frames(payload);
                assert_eq!(frames, vec![b"(sy".to_vec()]);
                assert!(matches!(error, Some(FrameError::FrameTooLarge { .. })));
            }
            n if n.starts_with("huge length") || n.starts_with("length 0xffffffff") => {
                let (frames, error) = frames(payload);
                assert!(frames.is_empty());
                assert!(
                    matches!(error, Some(FrameError::FrameTooLarge { .. })),
                    "{note}"
                );
            }
            other => panic!("no expectation for malformed case {other:?}"),
        }
    }
}
