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

use std::ops::Range;

use crate::error::{ParseError, ParseErrorKind};

/// Index of "no node" in the arena's links.
const NONE: u32 = u32::MAX;

/// Byte classes for the scanner: white space, parentheses, or atom bytes.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Class {
    Space,
    Open,
    Close,
    Atom,
}

/// One lookup per byte: the scanner's hot loop never branches on ranges.
static CLASS: [Class; 256] = {
    let mut table = [Class::Atom; 256];
    table[b' ' as usize] = Class::Space;
    table[b'\t' as usize] = Class::Space;
    table[b'\n' as usize] = Class::Space;
    table[b'\r' as usize] = Class::Space;
    table[0x0b] = Class::Space;
    table[0x0c] = Class::Space;
    // The original appends a NUL to every payload; treat stray NULs as white space too.
    table[0] = Class::Space;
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
    /// First child of a list, or `NONE`.
    first_child: u32,
    /// Next sibling, or `NONE`.
    next: u32,
    /// True for lists, false for atoms.
    is_list: bool,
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
        if node.is_list {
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
            .find(|l| l.name() == Some(name))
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
    pub fn as_f32(&self) -> Option<f32> {
        self.as_str()?.parse().ok()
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

/// An open list on the builder's stack.
struct Open {
    index: u32,
    last_child: u32,
}

/// The iterative scanner: an explicit stack, so deep nesting cannot overflow the call stack.
struct Builder<'a> {
    src: &'a [u8],
    nodes: Vec<Node>,
    stack: Vec<Open>,
    first_top: u32,
    last_top: u32,
    skipped_atoms: Vec<Range<usize>>,
}

impl<'a> Builder<'a> {
    fn new(src: &'a [u8], mut nodes: Vec<Node>) -> Self {
        nodes.clear();
        Builder {
            src,
            nodes,
            stack: Vec::new(),
            first_top: NONE,
            last_top: NONE,
            skipped_atoms: Vec::new(),
        }
    }

    fn run(mut self) -> Parsed<'a> {
        // Offsets are stored as u32; a message beyond 4 GiB is cut there (frames are far smaller).
        let len = self.src.len().min(u32::MAX as usize - 1);
        let src = &self.src[..len];
        let mut error = None;
        let mut pos = 0usize;
        while pos < len {
            match CLASS[src[pos] as usize] {
                Class::Space => pos += 1,
                Class::Open => {
                    self.open(pos);
                    pos += 1;
                }
                Class::Close => {
                    if self.stack.is_empty() {
                        error = Some(ParseError {
                            kind: ParseErrorKind::UnexpectedClose,
                            offset: pos,
                        });
                        break;
                    }
                    self.close(pos + 1);
                    pos += 1;
                }
                Class::Atom => {
                    let start = pos;
                    while pos < len && CLASS[src[pos] as usize] == Class::Atom {
                        pos += 1;
                    }
                    if self.stack.is_empty() {
                        self.skipped_atoms.push(start..pos);
                    } else {
                        self.push(start, pos, false);
                    }
                }
            }
        }
        if error.is_none()
            && let Some(outermost) = self.stack.first()
        {
            let offset = self.nodes[outermost.index as usize].start as usize;
            error = Some(ParseError {
                kind: ParseErrorKind::UnclosedList,
                offset,
            });
        }
        if let Some(outermost) = self.stack.first() {
            // Drop the unfinished top-level list and everything inside it.
            self.nodes.truncate(outermost.index as usize);
            if self.last_top != NONE {
                self.nodes[self.last_top as usize].next = NONE;
            }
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

    /// Appends a node as the next child of the innermost open list and returns its index.
    fn push(&mut self, start: usize, end: usize, is_list: bool) -> u32 {
        let index = self.nodes.len() as u32;
        self.nodes.push(Node {
            start: start as u32,
            end: end as u32,
            first_child: NONE,
            next: NONE,
            is_list,
        });
        if let Some(parent) = self.stack.last_mut() {
            if parent.last_child == NONE {
                self.nodes[parent.index as usize].first_child = index;
            } else {
                self.nodes[parent.last_child as usize].next = index;
            }
            parent.last_child = index;
        }
        index
    }

    fn open(&mut self, pos: usize) {
        let index = self.push(pos, pos, true);
        self.stack.push(Open {
            index,
            last_child: NONE,
        });
    }

    fn close(&mut self, end: usize) {
        let Some(done) = self.stack.pop() else {
            return;
        };
        self.nodes[done.index as usize].end = end as u32;
        if self.stack.is_empty() {
            // A top-level list is complete: link it into the document's list of lists.
            if self.last_top == NONE {
                self.first_top = done.index;
            } else {
                self.nodes[self.last_top as usize].next = done.index;
            }
            self.last_top = done.index;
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
        assert_eq!(lists[1].value_of("pm").unwrap().as_str(), Some("BeforeKickOff"));
        assert_eq!(lists[1].value_of("t").unwrap().as_f32(), Some(0.0));
        assert_eq!(lists[1].args().count(), 4);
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
