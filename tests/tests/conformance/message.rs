//! A message as the comparison sees it: a small S-expression tree that keeps every atom's text
//! (the number format is part of what must match), and the message's structure with the numbers
//! replaced by their format.

/// One node of a message.
#[derive(Clone, Debug, PartialEq)]
pub enum Node {
    /// An atom, as written.
    Atom(String),
    /// A parenthesised list.
    List(Vec<Node>),
}

impl Node {
    /// The list's first atom (its name), if it is a named list.
    pub fn name(&self) -> Option<&str> {
        match self {
            Node::List(items) => match items.first() {
                Some(Node::Atom(a)) => Some(a),
                _ => None,
            },
            Node::Atom(_) => None,
        }
    }

    /// The list's elements after the name (empty for an atom).
    pub fn args(&self) -> &[Node] {
        match self {
            Node::List(items) if !items.is_empty() => &items[1..],
            _ => &[],
        }
    }

    /// The first sub-list named `key`.
    pub fn child(&self, key: &str) -> Option<&Node> {
        self.args().iter().find(|n| n.name() == Some(key))
    }

    /// The numbers after the name of the sub-list `key` (`(a 1 2 3)` -> [1, 2, 3]).
    pub fn numbers_of(&self, key: &str) -> Vec<f64> {
        self.child(key).map(Node::numbers).unwrap_or_default()
    }

    /// The numeric atoms among this list's arguments.
    pub fn numbers(&self) -> Vec<f64> {
        self.args()
            .iter()
            .filter_map(|n| match n {
                Node::Atom(a) => a.parse().ok(),
                Node::List(_) => None,
            })
            .collect()
    }

    /// The text of the first atom after the name of the sub-list `key` (`(n hj1)` -> `hj1`).
    pub fn text_of(&self, key: &str) -> Option<&str> {
        match self.child(key)?.args().first()? {
            Node::Atom(a) => Some(a),
            Node::List(_) => None,
        }
    }
}

/// The top-level lists of a message. Bytes that are not UTF-8 become U+FFFD; unbalanced input
/// gives what could be read (our messages and the recorded ones are well formed).
pub fn parse(payload: &[u8]) -> Vec<Node> {
    let text = String::from_utf8_lossy(payload);
    let mut stack: Vec<Vec<Node>> = vec![Vec::new()];
    let mut atom = String::new();
    let flush = |atom: &mut String, stack: &mut Vec<Vec<Node>>| {
        if let (false, Some(top)) = (atom.is_empty(), stack.last_mut()) {
            top.push(Node::Atom(std::mem::take(atom)));
        }
    };
    for c in text.chars() {
        match c {
            '(' => {
                flush(&mut atom, &mut stack);
                stack.push(Vec::new());
            }
            ')' => {
                flush(&mut atom, &mut stack);
                if stack.len() > 1 {
                    let list = stack.pop().unwrap_or_default();
                    if let Some(top) = stack.last_mut() {
                        top.push(Node::List(list));
                    }
                }
            }
            c if c.is_whitespace() => flush(&mut atom, &mut stack),
            c => atom.push(c),
        }
    }
    stack.swap_remove(0)
}

/// The format class of an atom that is a number: `f2` for `-0.00`, `i` for `12`; `None` for text.
pub fn number_format(atom: &str) -> Option<String> {
    let digits = atom.strip_prefix('-').unwrap_or(atom);
    let (int, frac) = match digits.split_once('.') {
        Some((i, f)) => (i, Some(f)),
        None => (digits, None),
    };
    let all_digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    if !all_digits(int) {
        return None;
    }
    match frac {
        None => Some("i".into()),
        Some(f) if all_digits(f) => Some(format!("f{}", f.len())),
        Some(_) => None,
    }
}

/// A node written with every number replaced by its format and, inside `GS`, the play mode
/// replaced by `*` (a value, compared on its own).
pub fn structure(node: &Node) -> String {
    fn write(node: &Node, in_pm: bool, out: &mut String) {
        match node {
            Node::Atom(a) => match number_format(a) {
                Some(f) => out.push_str(&f),
                None if in_pm => out.push('*'),
                None => out.push_str(a),
            },
            Node::List(items) => {
                let pm = node.name() == Some("pm");
                out.push('(');
                for (i, item) in items.iter().enumerate() {
                    if i > 0 {
                        out.push(' ');
                    }
                    write(item, pm && i > 0, out);
                }
                out.push(')');
            }
        }
    }
    let mut out = String::new();
    write(node, false, &mut out);
    out
}

/// A node written back as text (for diagnostics).
pub fn structure_with_numbers(node: &Node) -> String {
    match node {
        Node::Atom(a) => a.clone(),
        Node::List(items) => format!(
            "({})",
            items
                .iter()
                .map(structure_with_numbers)
                .collect::<Vec<_>>()
                .join(" ")
        ),
    }
}

/// The structure of a whole message, predicate by predicate; `See` is reduced to its name (its
/// objects are compared as a set, since the original's order of object groups is arbitrary).
pub fn message_structure(nodes: &[Node]) -> Vec<String> {
    nodes
        .iter()
        .map(|n| match n.name() {
            Some("See") => "(See ...)".to_string(),
            _ => structure(n),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn structure_keeps_names_and_number_formats() {
        let nodes = parse(b"(time (now 3.80))(GS (t 0.00) (pm PlayOn))(HJ (n hj1) (ax -0.00))");
        assert_eq!(
            message_structure(&nodes),
            [
                "(time (now f2))",
                "(GS (t f2) (pm *))",
                "(HJ (n hj1) (ax f2))"
            ]
        );
        assert_eq!(nodes[2].text_of("n"), Some("hj1"));
        assert_eq!(nodes[2].numbers_of("ax"), [0.0]);
        assert_eq!(number_format("12"), Some("i".into()));
        assert_eq!(number_format("1e-5"), None);
        assert_eq!(number_format("-"), None);
    }
}
