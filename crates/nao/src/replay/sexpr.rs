//! A tiny S-expression reader for transcript payloads: `(name value ...)` lists of atoms and sub-lists.
//!
//! Only what the replay needs; the full, fast reader lives in the `sexp` crate. Malformed input never panics:
//! an unbalanced `)` ends the message and an unclosed list is dropped, as the original server does.

/// One parsed node.
#[derive(Debug, Clone, PartialEq)]
pub enum Node<'a> {
    /// A bare token.
    Atom(&'a str),
    /// A parenthesised list.
    List(Vec<Node<'a>>),
}

impl<'a> Node<'a> {
    /// The atom text, if this is an atom.
    pub fn atom(&self) -> Option<&'a str> {
        match self {
            Node::Atom(a) => Some(a),
            Node::List(_) => None,
        }
    }

    /// The list items, if this is a list.
    pub fn items(&self) -> Option<&[Node<'a>]> {
        match self {
            Node::List(items) => Some(items),
            Node::Atom(_) => None,
        }
    }

    /// The first atom of a list (its predicate name).
    pub fn head(&self) -> Option<&'a str> {
        self.items()?.first()?.atom()
    }

    /// The sub-list whose head is `name`, e.g. `(n torso)` inside `(GYR (n torso) (rt 1 2 3))`.
    pub fn child(&self, name: &str) -> Option<&Node<'a>> {
        self.items()?.iter().find(|n| n.head() == Some(name))
    }

    /// The numbers following the head of the sub-list `name`, e.g. `[1, 2, 3]` for `(rt 1 2 3)`.
    pub fn numbers(&self, name: &str) -> Option<Vec<f64>> {
        let items = self.child(name)?.items()?;
        items[1..].iter().map(|n| n.atom()?.parse().ok()).collect()
    }
}

/// Parses a message: a sequence of top-level lists (atoms between them are skipped).
pub fn parse_message(text: &str) -> Vec<Node<'_>> {
    let mut stack: Vec<Vec<Node<'_>>> = Vec::new();
    let mut top = Vec::new();
    let bytes = text.as_bytes();
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'(' => {
                stack.push(Vec::new());
                i += 1;
            }
            b')' => {
                let Some(done) = stack.pop() else { break };
                match stack.last_mut() {
                    Some(parent) => parent.push(Node::List(done)),
                    None => top.push(Node::List(done)),
                }
                i += 1;
            }
            c if c.is_ascii_whitespace() => i += 1,
            _ => {
                let start = i;
                while i < bytes.len()
                    && !matches!(bytes[i], b'(' | b')')
                    && !bytes[i].is_ascii_whitespace()
                {
                    i += 1;
                }
                if let Some(list) = stack.last_mut() {
                    list.push(Node::Atom(&text[start..i]));
                }
            }
        }
    }
    top
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_nested_lists_and_numbers() {
        let msg = parse_message("(time (now 1.5))(GYR (n torso) (rt 1 -2 3.5))(he1 0.5)");
        assert_eq!(msg.len(), 3);
        assert_eq!(msg[1].head(), Some("GYR"));
        assert_eq!(msg[1].numbers("rt"), Some(vec![1.0, -2.0, 3.5]));
        assert_eq!(msg[2].items().unwrap()[1].atom(), Some("0.5"));
    }

    #[test]
    fn malformed_input_is_cut_not_fatal() {
        assert_eq!(parse_message("(a 1))(b 2)").len(), 1);
        assert_eq!(parse_message("(a 1)(b (c 2)").len(), 1);
        assert!(parse_message("").is_empty());
        assert_eq!(parse_message("(GYR (rt x y z))")[0].numbers("rt"), None);
    }
}
