//! Any bytes through the tree reader and the pull reader: no panic, and every list they report
//! is a balanced slice of the input.
#![no_main]

use libfuzzer_sys::fuzz_target;
use sexp::{Element, Token, Tokens, parse};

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
    let mut depth = 0i64;
    for token in Tokens::new(data) {
        match token {
            Token::Open(_) => depth += 1,
            Token::Close => depth -= 1,
            Token::Atom(_) => assert!(depth > 0),
        }
        assert!(depth >= 0);
    }
});
