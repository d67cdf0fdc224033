//! The zero-copy reader for SimSpark messages.
//!
//! A SimSpark message is a sequence of top-level lists with no enclosing list:
//! `(time (now 12.34))(GS (sl 0) (sr 0) (t 0.00) (pm BeforeKickOff))`. The reader turns
//! it into a flat arena of nodes that point back into the input bytes, so no atom is copied.
//!
//! Faults are handled the way rcssserver3d handles them, and reported with byte offsets:
//! - a list that is still open at the end of the input is dropped, the lists before it are kept;
//! - a `)` at the top level ends the message there;
//! - bare atoms between top-level lists are skipped (their byte ranges are reported).
//!
//! Atoms are runs of bytes other than white space (every byte up to 0x20) and parentheses.

use std::ops::Range;

use crate::decimal;
use crate::error::{ParseError, ParseErrorKind};

/// The cursor lives in its own module; it is reachable here too, where it used to be.
pub use crate::cursor::Cursor;

/// Index of "no node" (no parent: a top-level list while it is open).
const NONE: u32 = u32::MAX;

/// The `after` of an atom: its next sibling, if any, is simply the next node.
const ATOM: u32 = u32::MAX - 1;

/// Byte classes for the scanner: white space, parentheses, or atom bytes.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Class {
    Space,
    Open,
    Close,
    Atom,
}

/// One lookup per byte. White space is every byte up to 0x20 (space and all ASCII control
/// characters, NUL included: the original appends a NUL to every payload).
static CLASS: [Class; 256] = {
    let mut table = [Class::Atom; 256];
    let mut byte = 0;
    while byte <= 0x20 {
        table[byte] = Class::Space;
        byte += 1;
    }
    table[b'(' as usize] = Class::Open;
    table[b')' as usize] = Class::Close;
    table
};

/// One node of the parsed tree: an atom or a list.
///
/// Nodes are stored in the order their first byte appears (pre-order), so a list's descendants
/// follow it directly in the arena and its first child, if any, is the next node. A list records
/// where its descendants end, which is where its next sibling starts; an atom's next sibling is
/// the next node. Building the tree thus only appends nodes: no sibling links to patch (that
/// patching, a store to an earlier node per child, was a fifth of the reader's time).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Node {
    /// Offset of the first byte (the `(` of a list).
    start: u32,
    /// Offset one past the last byte (past the `)` of a list).
    end: u32,
    /// A list: the index one past its last descendant (while it is open: its parent's index,
    /// or `NONE` at the top level). An atom: `ATOM`.
    after: u32,
}

impl Node {
    /// The index of the node after this one and its descendants: its next sibling, if any.
    #[inline(always)]
    fn skip(&self, index: u32) -> u32 {
        if self.after == ATOM {
            index + 1
        } else {
            self.after
        }
    }
}

/// A parsed message: the input bytes and the node arena that points into them.
///
/// Build one with [`parse`] or, to reuse the arena's allocation across messages, with
/// [`Document::parse_with`] and [`Document::into_buffer`].
#[derive(Clone, Debug)]
pub struct Document<'a> {
    src: &'a [u8],
    /// Every node of the complete top-level lists (an unfinished one is cut off).
    nodes: Vec<Node>,
}

/// The result of reading one message: the complete top-level lists, and what went wrong.
#[derive(Clone, Debug)]
pub struct Parsed<'a> {
    /// The top-level lists that were complete before any fault.
    pub doc: Document<'a>,
    /// The fault that stopped the reader, if any (the lists before it are still in `doc`).
    pub error: Option<ParseError>,
    /// Byte ranges of bare top-level atoms that were skipped (rcssserver3d skips them too).
    pub skipped_atoms: Vec<Range<usize>>,
}

/// Reads one SimSpark message. Never panics, whatever the bytes.
///
/// ```
/// let parsed = sexp::parse(b"(time (now 1.50))(syn)");
/// let names: Vec<_> = parsed.doc.lists().map(|l| l.name().unwrap()).collect();
/// assert_eq!(names, ["time", "syn"]);
/// assert!(parsed.error.is_none());
/// ```
pub fn parse(src: &[u8]) -> Parsed<'_> {
    Document::parse_with(src, Vec::new())
}

impl<'a> Document<'a> {
    /// Reads `src` into the arena `buffer` (cleared first), reusing its allocation.
    pub fn parse_with(src: &'a [u8], buffer: Vec<Node>) -> Parsed<'a> {
        Builder::new(src, buffer).run()
    }

    /// Gives back the arena so that the next message can reuse its allocation.
    pub fn into_buffer(self) -> Vec<Node> {
        self.nodes
    }

    /// The bytes this document was read from.
    pub fn source(&self) -> &'a [u8] {
        self.src
    }

    /// The top-level lists in order.
    pub fn lists(&self) -> Lists<'_, 'a> {
        Lists { doc: self, next: 0 }
    }

    /// The first top-level list whose head is `name`.
    pub fn find(&self, name: &str) -> Option<List<'_, 'a>> {
        self.lists().find(|l| l.name() == Some(name))
    }

    /// True when no complete top-level list was read.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    fn node(&self, index: u32) -> &Node {
        &self.nodes[index as usize]
    }

    fn element(&self, index: u32) -> Element<'_, 'a> {
        let node = self.node(index);
        if node.after != ATOM {
            Element::List(List { doc: self, index })
        } else {
            Element::Atom(Atom {
                bytes: &self.src[node.start as usize..node.end as usize],
                offset: node.start as usize,
            })
        }
    }
}

/// Iterator over the top-level lists of a [`Document`].
#[derive(Clone)]
pub struct Lists<'d, 'a> {
    doc: &'d Document<'a>,
    next: u32,
}

impl<'d, 'a> Iterator for Lists<'d, 'a> {
    type Item = List<'d, 'a>;

    fn next(&mut self) -> Option<Self::Item> {
        let index = self.next;
        // Only lists are stored at the top level (bare atoms there are skipped).
        let node = self.doc.nodes.get(index as usize)?;
        self.next = node.skip(index);
        Some(List {
            doc: self.doc,
            index,
        })
    }
}

/// A list: `(head child child ...)`.
#[derive(Clone, Copy)]
pub struct List<'d, 'a> {
    doc: &'d Document<'a>,
    index: u32,
}

impl<'d, 'a> List<'d, 'a> {
    /// The head atom as text, if the list starts with an atom that is valid UTF-8.
    pub fn name(&self) -> Option<&'a str> {
        self.head().and_then(|a| a.as_str())
    }

    /// The head atom, if the list starts with an atom (`((x))` and `()` have none).
    pub fn head(&self) -> Option<Atom<'a>> {
        match self.children().next()? {
            Element::Atom(atom) => Some(atom),
            Element::List(_) => None,
        }
    }

    /// All children, the head included.
    pub fn children(&self) -> Children<'d, 'a> {
        Children {
            doc: self.doc,
            next: self.index + 1,
            stop: self.doc.node(self.index).after,
        }
    }

    /// The children after the head atom (all children if there is no head atom).
    pub fn args(&self) -> Children<'d, 'a> {
        let mut children = self.children();
        if self.head().is_some() {
            children.next();
        }
        children
    }

    /// The `n`-th argument after the head, if it is an atom.
    pub fn atom_arg(&self, n: usize) -> Option<Atom<'a>> {
        self.args().nth(n)?.as_atom()
    }

    /// The first child list whose head is `name`, as in `(GS (sl 0) (t 1.00))` -> `(t 1.00)`.
    pub fn child(&self, name: &str) -> Option<List<'d, 'a>> {
        self.children()
            .filter_map(|e| e.as_list())
            .find(|l| l.head().is_some_and(|h| h.as_bytes() == name.as_bytes()))
    }

    /// The single atom value of a child list `(name value)`, e.g. `(n hj1)` -> `hj1`.
    pub fn value_of(&self, name: &str) -> Option<Atom<'a>> {
        self.child(name)?.atom_arg(0)
    }

    /// The raw bytes of the list, parentheses included.
    pub fn as_bytes(&self) -> &'a [u8] {
        let node = self.doc.node(self.index);
        &self.doc.src[node.start as usize..node.end as usize]
    }

    /// Byte offset of the list's `(` in the message.
    pub fn offset(&self) -> usize {
        self.doc.node(self.index).start as usize
    }
}

impl std::fmt::Debug for List<'_, '_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "List({})", String::from_utf8_lossy(self.as_bytes()))
    }
}

/// Iterator over a list's children.
#[derive(Clone)]
pub struct Children<'d, 'a> {
    doc: &'d Document<'a>,
    next: u32,
    /// One past the parent's last descendant.
    stop: u32,
}

impl<'d, 'a> Iterator for Children<'d, 'a> {
    type Item = Element<'d, 'a>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.next >= self.stop {
            return None;
        }
        let index = self.next;
        self.next = self.doc.node(index).skip(index);
        Some(self.doc.element(index))
    }
}

/// A child of a list: an atom or a nested list.
#[derive(Clone, Copy, Debug)]
pub enum Element<'d, 'a> {
    /// A run of bytes other than white space and parentheses.
    Atom(Atom<'a>),
    /// A nested list.
    List(List<'d, 'a>),
}

impl<'d, 'a> Element<'d, 'a> {
    /// The atom, if this is one.
    pub fn as_atom(&self) -> Option<Atom<'a>> {
        match self {
            Element::Atom(a) => Some(*a),
            Element::List(_) => None,
        }
    }

    /// The list, if this is one.
    pub fn as_list(&self) -> Option<List<'d, 'a>> {
        match self {
            Element::List(l) => Some(*l),
            Element::Atom(_) => None,
        }
    }
}

/// An atom: a borrowed run of bytes with typed accessors.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct Atom<'a> {
    pub(crate) bytes: &'a [u8],
    pub(crate) offset: usize,
}

impl<'a> Atom<'a> {
    /// The raw bytes (atoms may hold any byte but white space and parentheses).
    pub fn as_bytes(&self) -> &'a [u8] {
        self.bytes
    }

    /// The atom as text, or `None` if it is not valid UTF-8.
    pub fn as_str(&self) -> Option<&'a str> {
        std::str::from_utf8(self.bytes).ok()
    }

    /// The atom as an `f32` (`-0.00`, `1e-3`, `12` all parse), or `None`.
    ///
    /// Correctly rounded, like `str::parse`; the short decimals of percepts take a fast path.
    pub fn as_f32(&self) -> Option<f32> {
        decimal::short_decimal_f32(self.bytes).or_else(|| self.as_str()?.parse().ok())
    }

    /// The atom as an `f64`, or `None`.
    pub fn as_f64(&self) -> Option<f64> {
        self.as_str()?.parse().ok()
    }

    /// The atom as an `i32`, or `None` (the same as `str::parse`).
    pub fn as_i32(&self) -> Option<i32> {
        // Scores and uniform numbers without the general machinery; anything else (a `+`, ten
        // digits or more, which may overflow) through `str::parse`.
        let (negative, digits) = match self.bytes.split_first() {
            Some((b'-', rest)) => (true, rest),
            _ => (false, self.bytes),
        };
        if (1..=9).contains(&digits.len()) && digits.iter().all(u8::is_ascii_digit) {
            let magnitude = digits
                .iter()
                .fold(0i32, |n, &d| n * 10 + i32::from(d - b'0'));
            return Some(if negative { -magnitude } else { magnitude });
        }
        self.as_str()?.parse().ok()
    }

    /// Byte offset of the atom in the message.
    pub fn offset(&self) -> usize {
        self.offset
    }
}

impl std::fmt::Debug for Atom<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Atom({:?})", String::from_utf8_lossy(self.bytes))
    }
}

/// Offset of the first byte at or after `pos` that is not an atom byte (or `src.len()`).
///
/// Eight bytes at a time: atoms are short, so most end inside the first word and the loop exit is
/// no longer a per-byte branch. A word's lowest flagged byte is exact: the bit tricks can only
/// misflag bytes above a real hit.
#[inline(always)]
pub(crate) fn atom_end(src: &[u8], mut pos: usize) -> usize {
    const ONES: u64 = 0x0101_0101_0101_0101;
    const HIGHS: u64 = 0x8080_8080_8080_8080;
    while let Some(chunk) = src.get(pos..pos + 8) {
        let word = u64::from_le_bytes(chunk.try_into().unwrap_or([0; 8]));
        let below_33 = word.wrapping_sub(ONES * 0x21) & !word & HIGHS;
        let open = word ^ (ONES * b'(' as u64);
        let close = word ^ (ONES * b')' as u64);
        let parens = (open.wrapping_sub(ONES) & !open | close.wrapping_sub(ONES) & !close) & HIGHS;
        let flagged = below_33 | parens;
        if flagged == 0 {
            pos += 8;
            continue;
        }
        return pos + (flagged.trailing_zeros() / 8) as usize;
    }
    while pos < src.len() && CLASS[src[pos] as usize] == Class::Atom {
        pos += 1;
    }
    pos
}

/// The iterative scanner. No stack of its own: while a list is open, its node's `after` field
/// holds the index of its parent; when it closes, the parent comes back from there and `after`
/// gets its final value. Deep nesting cannot overflow anything, and nothing but the reused arena
/// is allocated.
struct Builder<'a> {
    src: &'a [u8],
    nodes: Vec<Node>,
    /// The innermost open list, or `NONE` at the top level.
    current: u32,
    /// The outermost open list (dropped if the input ends inside it), or `NONE`.
    outermost: u32,
    skipped_atoms: Vec<Range<usize>>,
}

impl<'a> Builder<'a> {
    fn new(src: &'a [u8], mut nodes: Vec<Node>) -> Self {
        nodes.clear();
        // A percept has about one node per 3 bytes; one reservation avoids regrowth.
        nodes.reserve(src.len() / 3 + 8);
        Builder {
            src,
            nodes,
            current: NONE,
            outermost: NONE,
            skipped_atoms: Vec::new(),
        }
    }

    fn run(mut self) -> Parsed<'a> {
        // Offsets are stored as u32; a message beyond 4 GiB is cut there (frames are far smaller).
        let len = self.src.len().min(u32::MAX as usize - 2);
        let src = &self.src[..len];
        let mut error = None;
        let mut pos = 0usize;
        // Branches are ordered and split by context (the head atom right after `(` has its own
        // loop) because mispredicted token dispatch, not the bytes, is the cost of this loop.
        while pos < len {
            let byte = src[pos];
            if byte == b'(' {
                self.open(pos);
                pos += 1;
                let start = pos;
                pos = atom_end(src, pos);
                if pos > start {
                    self.push_atom(start, pos);
                }
            } else if byte == b')' {
                if self.current == NONE {
                    error = Some(ParseError {
                        kind: ParseErrorKind::UnexpectedClose,
                        offset: pos,
                    });
                    break;
                }
                pos += 1;
                self.close(pos);
            } else if CLASS[byte as usize] == Class::Space {
                pos += 1;
            } else {
                let start = pos;
                pos = atom_end(src, pos + 1);
                if self.current == NONE {
                    self.skipped_atoms.push(start..pos);
                } else {
                    self.push_atom(start, pos);
                }
            }
        }
        if self.outermost != NONE {
            if error.is_none() {
                error = Some(ParseError {
                    kind: ParseErrorKind::UnclosedList,
                    offset: self.nodes[self.outermost as usize].start as usize,
                });
            }
            // Drop the unfinished top-level list and everything inside it.
            self.nodes.truncate(self.outermost as usize);
        }
        Parsed {
            doc: Document {
                src: self.src,
                nodes: self.nodes,
            },
            error,
            skipped_atoms: self.skipped_atoms,
        }
    }

    /// Appends an atom to the innermost open list.
    #[inline(always)]
    fn push_atom(&mut self, start: usize, end: usize) {
        self.nodes.push(Node {
            start: start as u32,
            end: end as u32,
            after: ATOM,
        });
    }

    #[inline(always)]
    fn open(&mut self, pos: usize) {
        let index = self.nodes.len() as u32;
        self.nodes.push(Node {
            start: pos as u32,
            end: pos as u32,
            after: self.current, // the parent, until the list closes
        });
        if self.current == NONE {
            self.outermost = index;
        }
        self.current = index;
    }

    #[inline(always)]
    fn close(&mut self, end: usize) {
        let after = self.nodes.len() as u32;
        let node = &mut self.nodes[self.current as usize];
        let parent = node.after;
        node.after = after;
        node.end = end as u32;
        self.current = parent;
        if parent == NONE {
            // A top-level list is complete: it stays even if a later one is cut off.
            self.outermost = NONE;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(src: &[u8]) -> Vec<String> {
        parse(src)
            .doc
            .lists()
            .map(|l| l.name().unwrap_or("<none>").to_string())
            .collect()
    }

    #[test]
    fn reads_a_sequence_of_top_level_lists() {
        let p = parse(b"(time (now 12.34))(GS (sl 0) (sr 0) (t 0.00) (pm BeforeKickOff))");
        assert!(p.error.is_none());
        let lists: Vec<_> = p.doc.lists().collect();
        assert_eq!(lists.len(), 2);
        assert_eq!(lists[0].name(), Some("time"));
        let now = lists[0].child("now").unwrap();
        assert_eq!(now.atom_arg(0).unwrap().as_f32(), Some(12.34));
        assert_eq!(
            lists[1].value_of("pm").unwrap().as_str(),
            Some("BeforeKickOff")
        );
        assert_eq!(lists[1].value_of("t").unwrap().as_f32(), Some(0.0));
        assert_eq!(lists[1].args().count(), 4);
    }

    #[test]
    fn the_word_scanner_agrees_with_the_byte_table() {
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        for _ in 0..20_000 {
            let mut bytes = [0u8; 24];
            for b in bytes.iter_mut() {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                // Mostly atom bytes, with some structure and control bytes mixed in.
                *b = match state % 16 {
                    0 => b'(',
                    1 => b')',
                    2 => b' ',
                    3 => (state >> 8) as u8 % 0x21,
                    _ => (state >> 8) as u8,
                };
            }
            for start in 0..bytes.len() {
                let mut expected = start;
                while expected < bytes.len() && CLASS[bytes[expected] as usize] == Class::Atom {
                    expected += 1;
                }
                assert_eq!(atom_end(&bytes, start), expected, "{bytes:?} from {start}");
            }
        }
    }

    #[test]
    fn integers_read_like_str_parse() {
        let mut texts: Vec<String> = ["-", "+", "+7", "-0", "007", "1.0", "1e3", "", "x1", "1x"]
            .map(String::from)
            .to_vec();
        for n in [
            0i64,
            1,
            9,
            10,
            11,
            999_999_999,
            1_000_000_000,
            2_147_483_647,
            2_147_483_648,
        ] {
            texts.push(n.to_string());
            texts.push((-n).to_string());
            texts.push(format!("-{}", n + 1));
        }
        texts.push("99999999999".to_string());
        for text in &texts {
            let atom = Atom {
                bytes: text.as_bytes(),
                offset: 0,
            };
            assert_eq!(atom.as_i32(), text.parse::<i32>().ok(), "{text:?}");
        }
    }

    #[test]
    fn punctuation_inside_atoms_is_ordinary() {
        let p = parse(b"(say hi;there#1'x.-+)");
        let say = p.doc.lists().next().unwrap();
        assert_eq!(say.atom_arg(0).unwrap().as_str(), Some("hi;there#1'x.-+"));
        assert!(p.error.is_none());
    }

    #[test]
    fn negative_zero_and_integers_parse() {
        let p = parse(b"(ax -0.00)(unum 7)(x abc)");
        let l: Vec<_> = p.doc.lists().collect();
        let v = l[0].atom_arg(0).unwrap().as_f32().unwrap();
        assert_eq!(v, 0.0);
        assert!(v.is_sign_negative());
        assert_eq!(l[1].atom_arg(0).unwrap().as_i32(), Some(7));
        assert_eq!(l[2].atom_arg(0).unwrap().as_f32(), None);
    }

    #[test]
    fn missing_close_drops_only_the_unfinished_predicate() {
        let p = parse(b"(syn)(he1 0.5");
        assert_eq!(names(b"(syn)(he1 0.5"), ["syn"]);
        let e = p.error.unwrap();
        assert_eq!(e.kind, ParseErrorKind::UnclosedList);
        assert_eq!(e.offset, 5);
    }

    #[test]
    fn missing_close_deep_inside_drops_the_whole_top_level_list() {
        assert_eq!(names(b"(a)(b (c (d 1) (e 2)"), ["a"]);
        assert_eq!(parse(b"(a)(b (c (d 1) (e 2)").error.unwrap().offset, 3);
    }

    #[test]
    fn stray_close_ends_the_message() {
        let p = parse(b"(syn))(he1 -0.5)");
        assert_eq!(names(b"(syn))(he1 -0.5)"), ["syn"]);
        let e = p.error.unwrap();
        assert_eq!(e.kind, ParseErrorKind::UnexpectedClose);
        assert_eq!(e.offset, 5);
    }

    #[test]
    fn bare_atoms_between_lists_are_skipped_and_reported() {
        let p = parse(b"hello world (syn)");
        assert!(p.error.is_none());
        assert_eq!(p.skipped_atoms, vec![0..5, 6..11]);
        assert_eq!(names(b"hello world (syn)"), ["syn"]);
    }

    #[test]
    fn nested_junk_parses_as_lists_without_names() {
        let p = parse(b"(syn)((he1 0.5))(())");
        assert!(p.error.is_none());
        let l: Vec<_> = p.doc.lists().collect();
        assert_eq!(l.len(), 3);
        assert_eq!(l[1].name(), None);
        assert_eq!(l[2].name(), None);
        assert_eq!(l[2].children().count(), 1);
    }

    #[test]
    fn non_utf8_atoms_keep_their_bytes() {
        let p = parse(b"(syn)(say \xff\xfe)");
        let say = p.doc.find("say").unwrap();
        let atom = say.atom_arg(0).unwrap();
        assert_eq!(atom.as_bytes(), b"\xff\xfe");
        assert_eq!(atom.as_str(), None);
    }

    #[test]
    fn empty_input_and_white_space_only() {
        assert!(parse(b"").doc.is_empty());
        assert!(parse(b" \n\t\0").doc.is_empty());
        assert!(parse(b" \n\t\0").error.is_none());
    }

    #[test]
    fn offsets_point_into_the_input() {
        let src = b"(a 1) (bb (c 22))";
        let p = parse(src);
        let bb = p.doc.find("bb").unwrap();
        assert_eq!(bb.offset(), 6);
        assert_eq!(bb.as_bytes(), b"(bb (c 22))");
        let c = bb.child("c").unwrap();
        assert_eq!(c.atom_arg(0).unwrap().offset(), 13);
    }

    #[test]
    fn the_arena_is_reused() {
        let first = parse(b"(a (b c) d)");
        let buffer = first.doc.into_buffer();
        let capacity = buffer.capacity();
        let second = Document::parse_with(b"(x)", buffer);
        assert_eq!(second.doc.lists().count(), 1);
        assert_eq!(second.doc.into_buffer().capacity(), capacity);
    }

    #[test]
    fn deep_nesting_does_not_overflow() {
        let mut src = vec![b'('; 200_000];
        src.extend(std::iter::repeat_n(b')', 200_000));
        let p = parse(&src);
        assert!(p.error.is_none());
        assert_eq!(p.doc.lists().count(), 1);
    }
}
