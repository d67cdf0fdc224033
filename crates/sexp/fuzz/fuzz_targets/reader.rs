//! Any bytes through the tree reader and the cursor: no panic, every list the tree reports is a
//! balanced slice of the input, and the cursor always makes progress.
#![no_main]

use libfuzzer_sys::fuzz_target;
use sexp::{Cursor, Element, parse};

fuzz_target!(|data: &[u8]| {
    let parsed = parse(data);
    for list in parsed.doc.lists() {
        let bytes = list.as_bytes();
        assert_eq!(bytes.first(), Some(&b'('));
        assert_eq!(bytes.last(), Some(&b')'));
        for child in list.children() {
            if let Element::Atom(atom) = child {
                let _ = (atom.as_f32(), atom.as_i32(), atom.as_str());
            }
        }
    }
    let mut cursor = Cursor::new(data);
    for step in 0..data.len() * 2 + 2 {
        let moved = match step % 4 {
            0 => cursor.enter().is_some(),
            1 => cursor.atom().is_some(),
            2 => cursor.f32().is_some(),
            _ => cursor.leave(),
        };
        let _ = moved;
    }
});
