//! The cursor: a reader for decoders that know the layout they expect.
//!
//! The common case of every call is the layout the server writes (one space between children,
//! a number in the two-decimal shape, the list's `)` right after its last value); it is handled
//! inline with few branches, anything else in an out-of-line general path with the same result.

use crate::decimal;
use crate::error::{ParseError, ParseErrorKind};
use crate::reader::{Atom, atom_end};

/// A cursor for decoders that know the layout they expect: each call reads one expected piece
/// (`enter` a list, read an `atom`, `leave` the list) and says whether it was there.
///
/// This is the fastest way to read typed values: every call site expects one outcome, so the
/// branches are predictable, and nothing is allocated. A decoder that finds something else can
/// `leave` the list and go on; rcssserver3d's fault rules are kept as far as a cursor can (a
/// stray top-level `)` ends the message; see [`Cursor::error`]).
///
/// ```
/// let mut c = sexp::Cursor::new(b"(HJ (n hj1) (ax -1.50))(syn)");
/// assert_eq!(c.enter().map(|h| h.as_bytes()), Some(&b"HJ"[..]));
/// c.enter(); // (n
/// assert_eq!(c.atom().and_then(|a| a.as_str()), Some("hj1"));
/// c.leave();
/// c.enter(); // (ax
/// assert_eq!(c.f32(), Some(-1.5));
/// c.leave();
/// c.leave(); // HJ
/// assert_eq!(c.enter().map(|h| h.as_bytes()), Some(&b"syn"[..]));
/// ```
#[derive(Clone, Debug)]
pub struct Cursor<'a> {
    src: &'a [u8],
    /// The whole message as text, when it is known to be UTF-8 (see [`Cursor::from_text`]).
    text: Option<&'a str>,
    pos: usize,
    depth: usize,
    error: Option<ParseError>,
}

impl<'a> Cursor<'a> {
    /// A cursor at the start of `src`.
    pub fn new(src: &'a [u8]) -> Self {
        Cursor {
            src,
            text: None,
            pos: 0,
            depth: 0,
            error: None,
        }
    }

    /// A cursor at the start of a message already known to be text: [`Cursor::text_of`] and
    /// [`Cursor::atom_str`] then give atoms as `&str` without checking each one for UTF-8.
    ///
    /// ```
    /// let message = std::str::from_utf8(b"(n hj1)").unwrap(); // one check for the whole message
    /// let mut c = sexp::Cursor::from_text(message);
    /// c.enter();
    /// assert_eq!(c.atom_str(), Some("hj1"));
    /// ```
    pub fn from_text(text: &'a str) -> Self {
        Cursor {
            text: Some(text),
            ..Cursor::new(text.as_bytes())
        }
    }

    /// The fault found so far: a stray top-level `)` (the message ends there) or, once the end is
    /// reached inside a list, the unclosed list.
    pub fn error(&self) -> Option<ParseError> {
        self.error
    }

    /// Nesting depth (0 between top-level lists).
    pub fn depth(&self) -> usize {
        self.depth
    }

    /// Skips white space and, at the top level, bare atoms; returns the next byte.
    ///
    /// Inline for the layout of percepts (at most one space before the next piece, inside a list
    /// or at a top-level `(`); everything else in [`Cursor::peek_slow`].
    #[inline(always)]
    fn peek(&mut self) -> Option<u8> {
        let at = |offset: usize| self.src.get(self.pos + offset).copied();
        let ready = |byte: u8| byte > 0x20 && (self.depth > 0 || byte == b'(');
        match at(0) {
            Some(byte) if ready(byte) => return Some(byte),
            Some(b' ') => {
                if let Some(byte) = at(1).filter(|&b| ready(b)) {
                    self.pos += 1;
                    return Some(byte);
                }
            }
            _ => {}
        }
        self.peek_slow()
    }

    #[inline(never)]
    fn peek_slow(&mut self) -> Option<u8> {
        loop {
            let byte = *self.src.get(self.pos)?;
            if byte <= 0x20 {
                self.pos += 1;
            } else if self.depth == 0 && byte != b'(' {
                if byte == b')' {
                    self.fail(ParseErrorKind::UnexpectedClose, self.pos);
                    return None;
                }
                self.pos = atom_end(self.src, self.pos + 1);
            } else {
                return Some(byte);
            }
        }
    }

    #[cold]
    fn fail(&mut self, kind: ParseErrorKind, offset: usize) {
        self.error.get_or_insert(ParseError { kind, offset });
        self.pos = self.src.len();
    }

    /// The atom of `start..end` (a run of atom bytes found by the scanner).
    #[inline(always)]
    fn atom_between(&self, start: usize, end: usize) -> Atom<'a> {
        Atom {
            bytes: self.src.get(start..end).unwrap_or_default(),
            offset: start,
        }
    }

    /// Enters the next list if one comes next in the current list (or at the top level) and
    /// returns its head atom (empty for `((` or `()`); otherwise reads nothing and returns `None`.
    #[inline]
    pub fn enter(&mut self) -> Option<Atom<'a>> {
        if self.peek()? != b'(' {
            return None;
        }
        self.depth += 1;
        let start = self.pos + 1;
        self.pos = atom_end(self.src, start);
        Some(self.atom_between(start, self.pos))
    }

    /// Consumes `literal` if the input continues with exactly these bytes (after white space);
    /// otherwise reads nothing. Parentheses in `literal` count towards the depth, so
    /// `c.expect(b"(HJ (n ")` enters two lists. The fastest way through a fixed layout.
    #[inline(always)]
    pub fn expect(&mut self, literal: &[u8]) -> bool {
        // Inline: the literal right here or after one space, where the general path would look
        // for it too (it skips white space, and bare atoms only at the top level before a `(`).
        // A match moves the position by a constant, with no wait on a loaded byte.
        if let Some(&first) = literal.first()
            && first > 0x20
            && (first == b'(' || self.depth > 0)
        {
            let rest = self.src.get(self.pos..).unwrap_or_default();
            if rest.starts_with(literal) {
                self.consume(literal, self.pos);
                return true;
            }
            let spaced = rest.first() == Some(&b' ');
            if spaced && rest.get(1..).is_some_and(|r| r.starts_with(literal)) {
                self.consume(literal, self.pos + 1);
                return true;
            }
            // When the byte there is one the general path would stop at too (not white space,
            // and at the top level a `(`), the answer found here is final.
            if rest
                .get(usize::from(spaced))
                .is_some_and(|&b| b > 0x20 && (b == b'(' || self.depth > 0))
            {
                return false;
            }
        }
        self.expect_slow(literal)
    }

    #[inline(never)]
    fn expect_slow(&mut self, literal: &[u8]) -> bool {
        if self.peek().is_none() {
            return false;
        }
        if self.src.get(self.pos..self.pos + literal.len()) != Some(literal) {
            return false;
        }
        self.consume(literal, self.pos);
        true
    }

    /// Moves past `literal`, found at `at`, counting its parentheses towards the depth.
    #[inline(always)]
    fn consume(&mut self, literal: &[u8], at: usize) {
        for &byte in literal {
            if byte == b'(' {
                self.depth += 1;
            } else if byte == b')' {
                // A literal never closes more than it is inside of; saturate to stay safe.
                self.depth = self.depth.saturating_sub(1);
            }
        }
        self.pos = at + literal.len();
    }

    /// Reads the next atom of the current list, or `None` if a list or the list's end comes next.
    #[inline]
    pub fn atom(&mut self) -> Option<Atom<'a>> {
        let byte = self.peek()?;
        if byte == b'(' || byte == b')' {
            return None;
        }
        let start = self.pos;
        self.pos = atom_end(self.src, start + 1);
        Some(self.atom_between(start, self.pos))
    }

    /// Reads the next atom as text, or `None` if no atom comes next or it is not UTF-8.
    ///
    /// No check per atom on a cursor made with [`Cursor::from_text`].
    #[inline]
    pub fn atom_str(&mut self) -> Option<&'a str> {
        let atom = self.atom()?;
        self.text_of(atom)
    }

    /// An atom this cursor read, as text (`None` if it is not UTF-8).
    ///
    /// On a cursor made with [`Cursor::from_text`] this is a slice of the message, with no
    /// UTF-8 check; otherwise (or for an atom from elsewhere) it is [`Atom::as_str`].
    #[inline]
    pub fn text_of(&self, atom: Atom<'a>) -> Option<&'a str> {
        let range = atom.offset..atom.offset + atom.bytes.len();
        match self.text.and_then(|text| text.get(range)) {
            Some(text) if std::ptr::eq(text.as_ptr(), atom.bytes.as_ptr()) => Some(text),
            _ => atom.as_str(),
        }
    }

    /// Reads the next atom as an `f32` (`None` if there is none or it is not a number).
    ///
    /// Correctly rounded, like `str::parse`. The percept shapes (`-d.dd` to `ddd.dd`, after at
    /// most one space) are read inline from one word with no branch per digit; anything else
    /// takes the general path.
    #[inline(always)]
    pub fn f32(&mut self) -> Option<f32> {
        let [value] = self.f32s::<1>();
        value
    }

    /// Reads the next `N` atoms as numbers: the same as `N` calls of [`Cursor::f32`], with the
    /// position kept in a register from one to the next (`(pol 1.00 2.00 3.00)` is three).
    ///
    /// ```
    /// let mut c = sexp::Cursor::new(b"(pol 18.68 -53.49 x)");
    /// c.enter();
    /// assert_eq!(c.f32s::<4>(), [Some(18.68), Some(-53.49), None, None]);
    /// ```
    #[inline(always)]
    pub fn f32s<const N: usize>(&mut self) -> [Option<f32>; N] {
        let mut values = [None; N];
        let src = self.src;
        let inside = self.depth > 0;
        let mut pos = self.pos;
        for value in &mut values {
            // The number starts here or after one space: both words are loaded at once, so that
            // the choice between them does not wait for a load of its own. Near the end of the
            // input (less than nine bytes left) the general path reads it.
            if inside
                && let Some(window) = src.get(pos..).and_then(|rest| rest.first_chunk::<9>())
                && let (Some(here), Some(next)) = (window.first_chunk::<8>(), window.last_chunk())
            {
                let space = window[0] == b' ';
                let word = u64::from_le_bytes(if space { *next } else { *here });
                if let Some((number, len)) = decimal::two_decimals(word) {
                    pos += usize::from(space) + len;
                    *value = Some(number);
                    continue;
                }
            }
            self.pos = pos;
            *value = self.f32_slow();
            pos = self.pos;
        }
        self.pos = pos;
        values
    }

    /// [`Cursor::f32`] for every shape but the common ones: short decimals are read as they are
    /// scanned, longer numbers through `str::parse`.
    #[inline(never)]
    fn f32_slow(&mut self) -> Option<f32> {
        let byte = self.peek()?;
        if byte == b'(' || byte == b')' {
            return None;
        }
        let start = self.pos;
        if let Some((value, len)) = decimal::short_decimal_at(self.src, start) {
            self.pos += len;
            return Some(value);
        }
        self.pos = atom_end(self.src, start + 1);
        self.atom_between(start, self.pos).as_f32()
    }

    /// Skips what is left of the current list, nested lists included, and its `)`. Returns
    /// `false` if the input ended first (recorded as an unclosed list) or there is no open list.
    #[inline]
    pub fn leave(&mut self) -> bool {
        // The common case: the list's values have been read and its `)` comes next.
        if self.depth > 0 && self.src.get(self.pos) == Some(&b')') {
            self.pos += 1;
            self.depth -= 1;
            return true;
        }
        self.leave_slow()
    }

    #[inline(never)]
    fn leave_slow(&mut self) -> bool {
        if self.depth == 0 {
            return false;
        }
        let target = self.depth - 1;
        while let Some(&byte) = self.src.get(self.pos) {
            self.pos += 1;
            if byte == b'(' {
                self.depth += 1;
            } else if byte == b')' {
                self.depth -= 1;
                if self.depth == target {
                    return true;
                }
            }
        }
        self.fail(ParseErrorKind::UnclosedList, self.src.len());
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn the_cursor_reads_expected_layouts_and_recovers() {
        let mut c = Cursor::new(b"junk (GS (sl 0) (t 1.25) (pm PlayOn)) (x (y (z))) (a 1");
        assert_eq!(c.enter().unwrap().as_bytes(), b"GS");
        assert_eq!(c.atom(), None); // a list comes next, not an atom
        assert_eq!(c.enter().unwrap().as_bytes(), b"sl");
        assert_eq!(c.atom().unwrap().as_i32(), Some(0));
        assert_eq!(c.atom(), None); // the list ends here
        assert!(c.leave());
        assert_eq!(c.enter().unwrap().as_bytes(), b"t");
        assert_eq!(c.f32(), Some(1.25));
        assert!(c.leave());
        assert!(c.leave()); // the rest of GS, (pm PlayOn) included
        assert_eq!(c.depth(), 0);
        assert_eq!(c.enter().unwrap().as_bytes(), b"x");
        assert!(c.leave()); // nested lists skipped
        assert_eq!(c.enter().unwrap().as_bytes(), b"a");
        assert!(!c.leave());
        assert_eq!(
            c.error().map(|e| e.kind),
            Some(ParseErrorKind::UnclosedList)
        );
        assert_eq!(c.enter(), None);

        let mut numbers = Cursor::new(b"(v 1.25 -0.00 12 1e3 abc 12345678 -7.5)");
        numbers.enter();
        let values: Vec<Option<u32>> = (0..7).map(|_| numbers.f32().map(f32::to_bits)).collect();
        let expected: Vec<Option<u32>> = ["1.25", "-0.00", "12", "1e3", "abc", "12345678", "-7.5"]
            .iter()
            .map(|t| t.parse::<f32>().ok().map(f32::to_bits))
            .collect();
        assert_eq!(values, expected);
        assert_eq!(numbers.f32(), None);
        assert!(numbers.leave());

        let mut layout = Cursor::new(b"(HJ (n hj1) (ax -1.50))(HJ (x 1))");
        assert!(layout.expect(b"(HJ (n "));
        assert_eq!(layout.depth(), 2);
        assert_eq!(layout.atom().unwrap().as_bytes(), b"hj1");
        assert!(layout.expect(b") (ax "));
        assert_eq!(layout.f32(), Some(-1.5));
        assert!(layout.expect(b"))"));
        assert_eq!(layout.depth(), 0);
        assert!(layout.expect(b"(HJ "));
        assert!(!layout.expect(b"(n "), "a different layout reads nothing");
        assert_eq!(layout.enter().unwrap().as_bytes(), b"x");

        let mut stray = Cursor::new(b"(syn))(he1 1)");
        assert!(stray.enter().is_some());
        assert!(stray.leave());
        assert_eq!(stray.enter(), None);
        assert_eq!(
            stray.error().map(|e| (e.kind, e.offset)),
            Some((ParseErrorKind::UnexpectedClose, 5))
        );
    }

    #[test]
    fn the_cursor_reads_every_number_like_str_parse() {
        let mut texts: Vec<String> = Vec::new();
        for i in (0..10_000_000u32).step_by(7919) {
            texts.push(format!("{}.{:02}", i / 100, i % 100));
            texts.push(format!("-{}.{:02}", i / 100, i % 100));
            texts.push(format!("{}.{:03}", i / 1000, i % 1000));
        }
        texts.extend(
            [
                "0.00",
                "-0.00",
                "99999.99",
                "123456.78",
                "1.5",
                "12",
                "1e3",
                "1.2.3",
                "1.x5",
                "a.bc",
                "00012.34",
            ]
            .map(String::from),
        );
        for text in &texts {
            for tail in [")", " ", "", "x)"] {
                let src = format!("(v {text}{tail}");
                let mut c = Cursor::new(src.as_bytes());
                c.enter();
                let expected = format!("{text}{}", if tail == "x)" { "x" } else { "" })
                    .parse::<f32>()
                    .ok();
                assert_eq!(
                    c.f32().map(f32::to_bits),
                    expected.map(f32::to_bits),
                    "{src:?}"
                );
            }
        }
    }

    #[test]
    fn atoms_come_as_text_from_a_text_cursor_and_a_byte_cursor_alike() {
        let src = "(See (F1L (pol 1.00 2.00 3.00)) (P (team Caf\u{e9}) (id 7)))";
        for mut c in [Cursor::from_text(src), Cursor::new(src.as_bytes())] {
            c.enter();
            let flag = c.enter().unwrap();
            assert_eq!(c.text_of(flag), Some("F1L"));
            assert!(c.leave());
            c.enter();
            c.enter();
            assert_eq!(c.atom_str(), Some("Caf\u{e9}"));
            assert!(c.leave());
            c.enter();
            assert_eq!(c.atom().and_then(|a| a.as_i32()), Some(7));
        }
        // Invalid UTF-8 stays `None` on a byte cursor.
        let mut bytes = Cursor::new(b"(say \xff\xfe)");
        bytes.enter();
        assert_eq!(bytes.atom_str(), None);
        // An atom from another message is checked, not sliced out of this one.
        let other = Cursor::from_text("(abc)").enter().unwrap();
        let text = Cursor::from_text("(\u{e9}\u{e9}\u{e9})");
        assert_eq!(text.text_of(other), Some("abc"));
    }

    #[test]
    fn the_inline_paths_and_the_general_paths_agree_on_spacing() {
        // Several spaces, tabs, NULs and newlines take the general path: the same values.
        for src in [
            "(a 1.00 -2.50 (b 3.25))",
            "(a  1.00\t-2.50 \n (b\t3.25) )",
            "\0 (a 1.00 -2.50(b 3.25)\0)",
        ] {
            let mut c = Cursor::new(src.as_bytes());
            assert_eq!(c.enter().unwrap().as_bytes(), b"a", "{src:?}");
            assert_eq!((c.f32(), c.f32()), (Some(1.0), Some(-2.5)), "{src:?}");
            assert_eq!(c.enter().unwrap().as_bytes(), b"b", "{src:?}");
            assert_eq!(c.f32(), Some(3.25), "{src:?}");
            assert!(c.leave() && c.leave(), "{src:?}");
            assert_eq!((c.depth(), c.error()), (0, None), "{src:?}");
        }
    }
}
