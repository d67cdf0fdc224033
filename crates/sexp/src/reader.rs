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

use crate::error::{ParseError, ParseErrorKind};

/// Index of "no node" in the arena's links.
const NONE: u32 = u32::MAX;

/// The `first_child` of an atom (a list with no children has `NONE`); keeps a node at 16 bytes.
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

/// One node of the parsed tree: an atom or a list, with links to its first child and next sibling.
///
/// Nodes are stored in the order their opening byte appears, so a list's descendants follow it
/// directly in the arena.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Node {
    /// Offset of the first byte (the `(` of a list).
    start: u32,
    /// Offset one past the last byte (past the `)` of a list).
    end: u32,
    /// First child of a list, `NONE` for an empty list, `ATOM` for an atom.
    first_child: u32,
    /// Next sibling, or `NONE`.
    next: u32,
}

/// A parsed message: the input bytes and the node arena that points into them.
///
/// Build one with [`parse`] or, to reuse the arena's allocation across messages, with
/// [`Document::parse_with`] and [`Document::into_buffer`].
#[derive(Clone, Debug)]
pub struct Document<'a> {
    src: &'a [u8],
    nodes: Vec<Node>,
    first_top: u32,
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
        Lists {
            doc: self,
            next: self.first_top,
        }
    }

    /// The first top-level list whose head is `name`.
    pub fn find(&self, name: &str) -> Option<List<'_, 'a>> {
        self.lists().find(|l| l.name() == Some(name))
    }

    /// True when no complete top-level list was read.
    pub fn is_empty(&self) -> bool {
        self.first_top == NONE
    }

    fn node(&self, index: u32) -> &Node {
        &self.nodes[index as usize]
    }

    fn element(&self, index: u32) -> Element<'_, 'a> {
        let node = self.node(index);
        if node.first_child != ATOM {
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
        if self.next == NONE {
            return None;
        }
        let index = self.next;
        self.next = self.doc.node(index).next;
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
            next: self.doc.node(self.index).first_child,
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
}

impl<'d, 'a> Iterator for Children<'d, 'a> {
    type Item = Element<'d, 'a>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.next == NONE {
            return None;
        }
        let index = self.next;
        self.next = self.doc.node(index).next;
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
    bytes: &'a [u8],
    offset: usize,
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
        short_decimal_f32(self.bytes).or_else(|| self.as_str()?.parse().ok())
    }

    /// The atom as an `f64`, or `None`.
    pub fn as_f64(&self) -> Option<f64> {
        self.as_str()?.parse().ok()
    }

    /// The atom as an `i32`, or `None`.
    pub fn as_i32(&self) -> Option<i32> {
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
fn atom_end(src: &[u8], mut pos: usize) -> usize {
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
    pos: usize,
    depth: usize,
    error: Option<ParseError>,
}

impl<'a> Cursor<'a> {
    /// A cursor at the start of `src`.
    pub fn new(src: &'a [u8]) -> Self {
        Cursor {
            src,
            pos: 0,
            depth: 0,
            error: None,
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
    #[inline(always)]
    fn peek(&mut self) -> Option<u8> {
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

    fn fail(&mut self, kind: ParseErrorKind, offset: usize) {
        self.error.get_or_insert(ParseError { kind, offset });
        self.pos = self.src.len();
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
        Some(Atom {
            bytes: &self.src[start..self.pos],
            offset: start,
        })
    }

    /// Consumes `literal` if the input continues with exactly these bytes (after white space);
    /// otherwise reads nothing. Parentheses in `literal` count towards the depth, so
    /// `c.expect(b"(HJ (n ")` enters two lists. The fastest way through a fixed layout.
    #[inline]
    pub fn expect(&mut self, literal: &[u8]) -> bool {
        if self.peek().is_none() {
            return false;
        }
        let end = self.pos + literal.len();
        if self.src.get(self.pos..end) != Some(literal) {
            return false;
        }
        for &byte in literal {
            if byte == b'(' {
                self.depth += 1;
            } else if byte == b')' {
                // A literal never closes more than it is inside of; saturate to stay safe.
                self.depth = self.depth.saturating_sub(1);
            }
        }
        self.pos = end;
        true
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
        Some(Atom {
            bytes: &self.src[start..self.pos],
            offset: start,
        })
    }

    /// Reads the next atom as an `f32` (`None` if there is none or it is not a number).
    ///
    /// The number is read while the atom is scanned (one pass over its bytes) when it has the
    /// short decimal shape of percepts; anything else takes the general path.
    #[inline]
    pub fn f32(&mut self) -> Option<f32> {
        let byte = self.peek()?;
        if byte == b'(' || byte == b')' {
            return None;
        }
        let start = self.pos;
        let src = self.src;
        let mut i = start + usize::from(byte == b'-');
        if let Some((magnitude, end)) = two_decimal_word(src, i) {
            self.pos = end;
            return Some(if byte == b'-' { -magnitude } else { magnitude });
        }
        let mut mantissa: u32 = 0;
        let digits_start = i;
        while let Some(d) = src.get(i).map(|b| b.wrapping_sub(b'0')).filter(|d| *d < 10) {
            mantissa = mantissa.wrapping_mul(10).wrapping_add(d as u32);
            i += 1;
        }
        let int_digits = i - digits_start;
        let mut decimals = 0;
        if src.get(i) == Some(&b'.') {
            i += 1;
            while let Some(d) = src.get(i).map(|b| b.wrapping_sub(b'0')).filter(|d| *d < 10) {
                mantissa = mantissa.wrapping_mul(10).wrapping_add(d as u32);
                i += 1;
                decimals += 1;
            }
        }
        let ends_here = src.get(i).is_none_or(|&b| CLASS[b as usize] != Class::Atom);
        if ends_here && int_digits + decimals <= 7 && int_digits + decimals > 0 {
            self.pos = i;
            // Fewer than 2^24 and an exact power of ten: one correctly rounded division.
            let magnitude = mantissa as f32 / POW10_F32[decimals];
            return Some(if byte == b'-' { -magnitude } else { magnitude });
        }
        self.pos = atom_end(src, start + 1);
        Atom {
            bytes: &src[start..self.pos],
            offset: start,
        }
        .as_f32()
    }

    /// Skips what is left of the current list, nested lists included, and its `)`. Returns
    /// `false` if the input ended first (recorded as an unclosed list) or there is no open list.
    pub fn leave(&mut self) -> bool {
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

/// Reads `d.dd` to `ddddd.dd` followed by white space or a parenthesis at `src[i..]`, eight bytes
/// at a time with no per-digit branch (the shape of every percept number), or `None`.
///
/// The integer digits are right-aligned into a word and combined with the classic multiply-shift
/// steps; the value is then `(int * 100 + frac) / 100`, one correctly rounded `f32` division since
/// the numerator stays below 2^24.
#[inline(always)]
fn two_decimal_word(src: &[u8], i: usize) -> Option<(f32, usize)> {
    const ONES: u64 = 0x0101_0101_0101_0101;
    let chunk = src.get(i..i + 8)?;
    let word = u64::from_le_bytes(chunk.try_into().ok()?);
    let dots = word ^ (ONES * b'.' as u64);
    let dot_mask = dots.wrapping_sub(ONES) & !dots & (ONES << 7);
    if dot_mask == 0 {
        return None;
    }
    let point = (dot_mask.trailing_zeros() / 8) as usize;
    if !(1..=5).contains(&point) {
        return None;
    }
    let tens = chunk[point + 1].wrapping_sub(b'0');
    let ones = chunk[point + 2].wrapping_sub(b'0');
    let after = *src.get(i + point + 3).unwrap_or(&b' ');
    if tens > 9 || ones > 9 || CLASS[after as usize] == Class::Atom {
        return None;
    }
    // The integer digits, most significant first, as the high `point` bytes of a word of eight.
    let low = (1u64 << (8 * point)) - 1;
    let digits = (word & low).wrapping_sub((ONES * b'0' as u64) & low);
    // Every one of them must be 0..=9 (a byte of 10 or more reaches 0x80 when 0x76 is added).
    if (digits | digits.wrapping_add((ONES * 0x76) & low)) & (ONES << 7) != 0 {
        return None;
    }
    let aligned = digits << (8 * (8 - point));
    let pairs = (aligned.wrapping_mul(10)).wrapping_add(aligned >> 8);
    let value = ((pairs & 0x0000_00FF_0000_00FF)
        .wrapping_mul(100 + (1_000_000 << 32))
        .wrapping_add(((pairs >> 16) & 0x0000_00FF_0000_00FF).wrapping_mul(1 + (10_000 << 32))))
        >> 32;
    let mantissa = value as u32 * 100 + tens as u32 * 10 + ones as u32;
    Some((mantissa as f32 / 100.0, i + point + 3))
}

/// Powers of ten that are exact in `f32` (5^10 < 2^24).
const POW10_F32: [f32; 11] = [1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10];

/// Parses `-?digits[.digits]` with at most 7 digits in all, or returns `None`.
///
/// With fewer than 2^24 as the digit value and an exact power of ten, one IEEE `f32` division
/// is correctly rounded: the same result as `str::parse`, several times faster.
fn short_decimal_f32(bytes: &[u8]) -> Option<f32> {
    let (negative, digits) = match bytes.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, bytes),
    };
    // The percept shape, `d.dd` to `ddddd.dd`: no per-digit search for the point.
    if let [int @ .., b'.', tens, ones] = digits
        && !int.is_empty()
        && int.len() <= 5
    {
        let digit = |b: u8| b.wrapping_sub(b'0') as u32;
        let (t, o) = (digit(*tens), digit(*ones));
        let mut mantissa = 0u32;
        let mut valid = t < 10 && o < 10;
        for &b in int {
            let d = digit(b);
            valid &= d < 10;
            mantissa = mantissa * 10 + d;
        }
        if valid {
            let magnitude = (mantissa * 100 + t * 10 + o) as f32 / 100.0;
            return Some(if negative { -magnitude } else { magnitude });
        }
        return general_short_decimal(negative, digits);
    }
    general_short_decimal(negative, digits)
}

/// The general case of [`short_decimal_f32`]: any position of the point.
fn general_short_decimal(negative: bool, digits: &[u8]) -> Option<f32> {
    if digits.is_empty() || digits.len() > 8 {
        return None;
    }
    let mut mantissa: u32 = 0;
    let mut count = 0usize;
    let mut decimals: Option<usize> = None;
    for &b in digits {
        match b {
            b'0'..=b'9' => {
                mantissa = mantissa * 10 + (b - b'0') as u32;
                count += 1;
                if let Some(d) = decimals.as_mut() {
                    *d += 1;
                }
            }
            b'.' if decimals.is_none() => decimals = Some(0),
            _ => return None,
        }
    }
    if count == 0 || count > 7 {
        return None;
    }
    let magnitude = mantissa as f32 / POW10_F32[decimals.unwrap_or(0)];
    Some(if negative { -magnitude } else { magnitude })
}

/// The iterative scanner. No stack of its own: while a list is open, its node's `next` field holds
/// the index of its parent (its real `next` is set only after it closes, when a sibling follows).
/// When a list closes it is, by construction, the last child of its parent, so the parent's last
/// child needs no storage either. Deep nesting cannot overflow anything, and nothing but the
/// reused arena is allocated.
struct Builder<'a> {
    src: &'a [u8],
    nodes: Vec<Node>,
    /// The innermost open list, or `NONE` at the top level.
    current: u32,
    /// The last child of `current` so far, or `NONE`.
    last_child: u32,
    /// The outermost open list (dropped if the input ends inside it), or `NONE`.
    outermost: u32,
    first_top: u32,
    last_top: u32,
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
            last_child: NONE,
            outermost: NONE,
            first_top: NONE,
            last_top: NONE,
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
                    self.push_child(start as u32, pos as u32, ATOM);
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
                    self.push_child(start as u32, pos as u32, ATOM);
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
                first_top: self.first_top,
            },
            error,
            skipped_atoms: self.skipped_atoms,
        }
    }

    /// Appends a node after the last child of the innermost open list and returns its index.
    #[inline(always)]
    fn push_child(&mut self, start: u32, end: u32, first_child: u32) -> u32 {
        let index = self.nodes.len() as u32;
        self.nodes.push(Node {
            start,
            end,
            first_child,
            next: NONE,
        });
        if self.last_child != NONE {
            self.nodes[self.last_child as usize].next = index;
        } else if self.current != NONE {
            self.nodes[self.current as usize].first_child = index;
        }
        self.last_child = index;
        index
    }

    #[inline(always)]
    fn open(&mut self, pos: usize) {
        let index = if self.current == NONE {
            // Top-level lists are linked only once complete (an unclosed one is dropped).
            self.nodes.push(Node {
                start: pos as u32,
                end: pos as u32,
                first_child: NONE,
                next: NONE,
            });
            let index = self.nodes.len() as u32 - 1;
            self.outermost = index;
            index
        } else {
            let index = self.push_child(pos as u32, pos as u32, NONE);
            self.nodes[index as usize].next = self.current; // parent, until the list closes
            index
        };
        self.current = index;
        self.last_child = NONE;
    }

    #[inline(always)]
    fn close(&mut self, end: usize) {
        let index = self.current;
        let node = &mut self.nodes[index as usize];
        let parent = node.next;
        node.next = NONE;
        node.end = end as u32;
        self.current = parent;
        self.last_child = index;
        if parent == NONE {
            // A top-level list is complete: link it into the document's list of lists.
            if self.last_top == NONE {
                self.first_top = index;
            } else {
                self.nodes[self.last_top as usize].next = index;
            }
            self.last_top = index;
            self.outermost = NONE;
            self.last_child = NONE;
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
    fn the_fast_float_path_agrees_with_str_parse() {
        let mut texts: Vec<String> = Vec::new();
        for i in (0..10_000_000u32).step_by(997) {
            texts.push(format!("{}.{:02}", i / 100, i % 100));
            texts.push(format!("-{}.{:03}", i / 1000, i % 1000));
            texts.push(format!("{i}"));
        }
        texts.extend(
            [
                "0.", ".5", "-.5", "1234567", "12345678", "1.5e3", "-", ".", "1.2.3",
            ]
            .map(String::from),
        );
        for text in &texts {
            let atom = Atom {
                bytes: text.as_bytes(),
                offset: 0,
            };
            let expected = text.parse::<f32>().ok();
            let got = atom.as_f32();
            assert_eq!(got.map(f32::to_bits), expected.map(f32::to_bits), "{text}");
        }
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
