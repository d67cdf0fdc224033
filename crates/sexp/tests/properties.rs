//! Property tests: write -> read round trips, no panic on any bytes, framing across any split.

use bytes::BytesMut;
use proptest::prelude::*;
use sexp::{Cursor, Element, FrameCodec, FrameReader, List, Writer, encode_frame, parse};
use tokio_util::codec::Decoder;

/// A generated tree: an atom or a named list of children.
#[derive(Clone, Debug, PartialEq)]
enum Tree {
    Atom(String),
    List(String, Vec<Tree>),
}

fn atom_text() -> impl Strategy<Value = String> {
    // Any bytes but white space and parentheses are atom bytes; `;#'.-+` included on purpose.
    "[a-zA-Z0-9;#'.+\\-_:!?*/<>=@]{1,12}"
}

fn tree() -> impl Strategy<Value = Tree> {
    let leaf = atom_text().prop_map(Tree::Atom);
    leaf.prop_recursive(5, 64, 6, |inner| {
        (atom_text(), prop::collection::vec(inner, 0..6)).prop_map(|(n, c)| Tree::List(n, c))
    })
}

fn top_level() -> impl Strategy<Value = Vec<(String, Vec<Tree>)>> {
    prop::collection::vec((atom_text(), prop::collection::vec(tree(), 0..5)), 0..6)
}

fn write_children(w: &mut Writer, children: &[Tree]) {
    for child in children {
        match child {
            Tree::Atom(a) => {
                w.atom(a);
            }
            Tree::List(name, grand) => {
                w.child(name);
                write_children(w, grand);
                w.close();
            }
        }
    }
}

fn read_children(list: &List<'_, '_>) -> Vec<Tree> {
    list.args()
        .map(|e| match e {
            Element::Atom(a) => Tree::Atom(a.as_str().unwrap().to_string()),
            Element::List(l) => Tree::List(l.name().unwrap().to_string(), read_children(&l)),
        })
        .collect()
}

proptest! {
    #[test]
    fn written_trees_read_back_identically(lists in top_level()) {
        let mut w = Writer::new();
        for (name, children) in &lists {
            w.open(name);
            write_children(&mut w, children);
            w.close();
        }
        let parsed = parse(w.as_bytes());
        prop_assert!(parsed.error.is_none());
        let back: Vec<(String, Vec<Tree>)> = parsed
            .doc
            .lists()
            .map(|l| (l.name().unwrap().to_string(), read_children(&l)))
            .collect();
        prop_assert_eq!(back, lists);
    }

    #[test]
    fn numbers_survive_the_agent_writer(v in -1.0e6f32..1.0e6f32) {
        let mut w = Writer::new();
        w.open("ax").fixed2(v).close();
        let parsed = parse(w.as_bytes());
        let read = parsed.doc.lists().next().unwrap().atom_arg(0).unwrap().as_f32().unwrap();
        prop_assert!((read - v).abs() <= 0.005 + v.abs() * 1e-6, "{} -> {}", v, read);
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..512)) {
        let parsed = parse(&bytes);
        for list in parsed.doc.lists() {
            let b = list.as_bytes();
            prop_assert!(b.first() == Some(&b'(') && b.last() == Some(&b')'));
            for child in list.children() {
                if let Element::Atom(a) = child {
                    prop_assert!(!a.as_bytes().is_empty());
                }
            }
        }
        if let Some(e) = parsed.error {
            prop_assert!(e.offset < bytes.len());
        }
    }

    #[test]
    fn the_cursor_never_panics(
        bytes in prop::collection::vec(prop::sample::select(vec![b'(', b')', b' ', b'a', b'1', b'.', b'-']), 0..200),
        moves in prop::collection::vec(0u8..4, 0..400),
    ) {
        let mut cursor = Cursor::new(&bytes);
        for m in moves {
            match m {
                0 => { cursor.enter(); }
                1 => { cursor.atom(); }
                2 => { cursor.f32(); }
                _ => { cursor.leave(); }
            }
        }
        prop_assert!(cursor.depth() <= bytes.len());
    }

    #[test]
    fn the_cursor_and_atoms_read_numbers_like_str_parse(
        numbers in prop::collection::vec(
            "-?[0-9]{1,4}\\.[0-9]{1,3}|-?[0-9]{1,8}|[-0-9.e+x]{1,9}",
            1..8,
        ),
        spaces in prop::collection::vec(1usize..3, 8),
    ) {
        // Percept shapes (`-ddd.dd`), other decimals, integers and junk, after one or two
        // spaces, the last one right before the end of the input.
        let mut src = String::from("(v");
        for (number, count) in numbers.iter().zip(&spaces) {
            src.push_str(&" ".repeat(*count));
            src.push_str(number);
        }
        src.push(')');
        let expected: Vec<Option<u32>> =
            numbers.iter().map(|n| n.parse::<f32>().ok().map(f32::to_bits)).collect();
        let mut cursor = Cursor::new(src.as_bytes());
        cursor.enter();
        let read: Vec<Option<u32>> =
            numbers.iter().map(|_| cursor.f32().map(f32::to_bits)).collect();
        prop_assert_eq!(&read, &expected, "cursor on {}", src);
        prop_assert!(cursor.leave());
        let parsed = parse(src.as_bytes());
        let list = parsed.doc.lists().next().unwrap();
        let atoms: Vec<Option<u32>> =
            list.args().map(|a| a.as_atom().unwrap().as_f32().map(f32::to_bits)).collect();
        prop_assert_eq!(&atoms, &expected, "atoms of {}", src);
    }

    #[test]
    fn paren_heavy_bytes_never_panic(bytes in prop::collection::vec(prop::sample::select(vec![b'(', b')', b' ', b'a', b'1']), 0..256)) {
        let parsed = parse(&bytes);
        let _ = parsed.doc.lists().map(|l| l.children().count()).sum::<usize>();
    }

    #[test]
    fn frames_survive_any_split(
        payloads in prop::collection::vec(prop::collection::vec(any::<u8>(), 0..300), 0..8),
        cuts in prop::collection::vec(any::<prop::sample::Index>(), 0..10),
    ) {
        let mut wire = Vec::new();
        for p in &payloads {
            encode_frame(p, &mut wire).unwrap();
        }
        let expected: Vec<Vec<u8>> = payloads.iter().filter(|p| !p.is_empty()).cloned().collect();

        let mut points: Vec<usize> = cuts.iter().map(|i| i.index(wire.len() + 1)).collect();
        points.push(wire.len());
        points.sort_unstable();
        let mut codec = FrameCodec::new();
        let mut buf = BytesMut::new();
        let mut got = Vec::new();
        let mut last = 0;
        for point in points {
            buf.extend_from_slice(&wire[last..point]);
            last = point;
            while let Some(frame) = codec.decode(&mut buf).unwrap() {
                got.push(frame.to_vec());
            }
        }
        prop_assert!(codec.decode_eof(&mut buf).unwrap().is_none());
        prop_assert_eq!(&got, &expected);

        let mut reader = FrameReader::new(&wire[..]);
        let mut blocking = Vec::new();
        while let Some(frame) = reader.read_frame().unwrap() {
            blocking.push(frame.to_vec());
        }
        prop_assert_eq!(&blocking, &expected);
    }
}
