//! The message writer: builds SimSpark messages into one reused buffer, with no allocation per value.
//!
//! The writer gives exact control of the spacing, because the two streams differ:
//! - agent percepts: predicates concatenated with no separator, children separated by one space,
//!   `(HJ (n hj1) (ax -0.00))`;
//! - monitor messages: `(nd TRF (SLT 1 0 ...)(nd Light (setDiffuse 1 1 1 1) (setAmbient ...`, where
//!   some lists follow their sibling with a space and some without.
//!
//! [`Writer::open`] starts a list with no space before it, [`Writer::child`] with one space;
//! every value method writes one space and then the value.

use crate::number::{write_fixed2, write_g6, write_i64};

/// A growing message buffer with SimSpark's formatting rules.
///
/// ```
/// let mut w = sexp::Writer::new();
/// w.open("HJ").child("n").atom("hj1").close().child("ax").fixed2(-0.001).close().close();
/// w.open("syn").close();
/// assert_eq!(w.as_bytes(), b"(HJ (n hj1) (ax -0.00))(syn)");
/// ```
#[derive(Clone, Debug, Default)]
pub struct Writer {
    buf: Vec<u8>,
}

impl Writer {
    /// An empty writer.
    pub fn new() -> Self {
        Self::default()
    }

    /// An empty writer with room for `capacity` bytes.
    pub fn with_capacity(capacity: usize) -> Self {
        Writer {
            buf: Vec::with_capacity(capacity),
        }
    }

    /// Empties the buffer, keeping its allocation for the next message.
    pub fn clear(&mut self) {
        self.buf.clear();
    }

    /// The message written so far.
    pub fn as_bytes(&self) -> &[u8] {
        &self.buf
    }

    /// Bytes written so far.
    pub fn len(&self) -> usize {
        self.buf.len()
    }

    /// True when nothing has been written.
    pub fn is_empty(&self) -> bool {
        self.buf.is_empty()
    }

    /// Takes the buffer out of the writer.
    pub fn into_inner(self) -> Vec<u8> {
        self.buf
    }

    /// Starts a list `(name` with no space before it (a top-level predicate, or a list glued to
    /// its predecessor as the monitor stream does).
    pub fn open(&mut self, name: &str) -> &mut Self {
        self.buf.push(b'(');
        self.buf.extend_from_slice(name.as_bytes());
        self
    }

    /// Starts a nested list ` (name`, separated from what precedes it by one space.
    pub fn child(&mut self, name: &str) -> &mut Self {
        self.buf.extend_from_slice(b" (");
        self.buf.extend_from_slice(name.as_bytes());
        self
    }

    /// Starts a list `(` with no head and no space before it (the monitor's outer lists).
    pub fn open_bare(&mut self) -> &mut Self {
        self.buf.push(b'(');
        self
    }

    /// Closes the innermost list.
    pub fn close(&mut self) -> &mut Self {
        self.buf.push(b')');
        self
    }

    /// Writes ` text` (an atom or a name; the caller keeps it free of white space and parentheses).
    pub fn atom(&mut self, text: &str) -> &mut Self {
        self.buf.push(b' ');
        self.buf.extend_from_slice(text.as_bytes());
        self
    }

    /// Writes ` value` in the agent format: fixed, two decimals (`-0.00` for small negatives).
    pub fn fixed2(&mut self, value: f32) -> &mut Self {
        self.buf.push(b' ');
        write_fixed2(&mut self.buf, value);
        self
    }

    /// Writes ` value` in the monitor format: 6 significant digits like a C++ stream.
    pub fn g6(&mut self, value: f64) -> &mut Self {
        self.buf.push(b' ');
        write_g6(&mut self.buf, value);
        self
    }

    /// Writes ` value` as a decimal integer.
    pub fn int(&mut self, value: i64) -> &mut Self {
        self.buf.push(b' ');
        write_i64(&mut self.buf, value);
        self
    }

    /// Appends raw bytes as they are.
    pub fn raw(&mut self, bytes: &[u8]) -> &mut Self {
        self.buf.extend_from_slice(bytes);
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn agent_percept_spacing() {
        let mut w = Writer::new();
        w.open("time").child("now").fixed2(69.62).close().close();
        w.open("GS")
            .child("sl")
            .int(0)
            .close()
            .child("sr")
            .int(0)
            .close()
            .child("t")
            .fixed2(0.0)
            .close()
            .child("pm")
            .atom("BeforeKickOff")
            .close()
            .close();
        assert_eq!(
            w.as_bytes(),
            b"(time (now 69.62))(GS (sl 0) (sr 0) (t 0.00) (pm BeforeKickOff))".as_slice()
        );
    }

    #[test]
    fn monitor_spacing() {
        let mut w = Writer::new();
        w.open("nd").atom("TRF").child("SLT");
        for v in [1.0, 0.0, -8.742278e-8_f32 as f64, -0.0] {
            w.g6(v);
        }
        w.close();
        w.open("nd").atom("Light").child("setDiffuse");
        for _ in 0..4 {
            w.g6(1.0);
        }
        w.close().close().close();
        assert_eq!(
            w.as_bytes(),
            b"(nd TRF (SLT 1 0 -8.74228e-08 -0)(nd Light (setDiffuse 1 1 1 1)))".as_slice()
        );
    }

    #[test]
    fn clear_keeps_the_allocation() {
        let mut w = Writer::with_capacity(64);
        w.open("syn").close();
        let cap = w.buf.capacity();
        w.clear();
        assert!(w.is_empty());
        assert_eq!(w.buf.capacity(), cap);
    }
}
