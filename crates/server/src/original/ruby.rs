//! Reading the original's Ruby scripts as data: the assignments (`$agentSyncMode = true`) and
//! calls (`addSoccerVar('RuleHalfTime', 5.0 * 60)`) that tools set, line by line. Everything
//! else in a script (definitions, `require`, other calls) is not ours to run and is passed
//! over; comments (`#` to the end of the line, `=begin` ... `=end`) are skipped.

/// One statement of interest, with its 1-based line number.
#[derive(Clone, Debug, PartialEq)]
pub struct Statement<'a> {
    /// The line it is on.
    pub line: usize,
    /// What it is.
    pub kind: StatementKind<'a>,
}

/// An assignment or a call.
#[derive(Clone, Debug, PartialEq)]
pub enum StatementKind<'a> {
    /// `name = value` or `$name = value` (the `$` is dropped from the name).
    Assign {
        /// The variable.
        name: &'a str,
        /// The text on the right, trimmed.
        value: &'a str,
    },
    /// `callee(arg, ...)`, `callee` possibly dotted (`gameControlServer.initControlAspect`).
    Call {
        /// The function or method.
        callee: &'a str,
        /// The arguments' texts, trimmed.
        args: Vec<&'a str>,
    },
}

/// The statements of interest in a script, in order.
pub fn statements(text: &str) -> Vec<Statement<'_>> {
    let mut out = Vec::new();
    let mut in_block_comment = false;
    for (index, raw) in text.lines().enumerate() {
        if in_block_comment {
            in_block_comment = !raw.starts_with("=end");
            continue;
        }
        if raw.starts_with("=begin") {
            in_block_comment = true;
            continue;
        }
        let code = strip_comment(raw).trim().trim_end_matches(';').trim_end();
        if let Some(kind) = assignment(code).or_else(|| call(code)) {
            out.push(Statement {
                line: index + 1,
                kind,
            });
        }
    }
    out
}

/// The line without a `#` comment (a `#` inside quotes is text).
fn strip_comment(line: &str) -> &str {
    let mut quote: Option<char> = None;
    for (i, c) in line.char_indices() {
        match quote {
            Some(q) if c == q => quote = None,
            Some(_) => {}
            None if c == '\'' || c == '"' => quote = Some(c),
            None if c == '#' => return &line[..i],
            None => {}
        }
    }
    line
}

fn is_identifier(text: &str) -> bool {
    let mut chars = text.chars();
    chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

fn assignment(code: &str) -> Option<StatementKind<'_>> {
    let (left, right) = code.split_once('=')?;
    // Not `==`, `<=`, `>=`, `!=`, `+=` and the like.
    if right.starts_with('=') || left.ends_with(['<', '>', '!', '+', '-', '*', '/']) {
        return None;
    }
    let name = left.trim();
    let name = name.strip_prefix('$').unwrap_or(name);
    is_identifier(name).then(|| StatementKind::Assign {
        name,
        value: right.trim(),
    })
}

fn call(code: &str) -> Option<StatementKind<'_>> {
    let open = code.find('(')?;
    let callee = code[..open].trim_end();
    if callee.is_empty() || !callee.split('.').all(is_identifier) || !code.ends_with(')') {
        return None;
    }
    let inner = &code[open + 1..code.len() - 1];
    Some(StatementKind::Call {
        callee,
        args: split_args(inner),
    })
}

/// Splits at the commas outside quotes and parentheses.
fn split_args(inner: &str) -> Vec<&str> {
    let mut args = Vec::new();
    let (mut depth, mut quote, mut start) = (0i32, None::<char>, 0);
    for (i, c) in inner.char_indices() {
        match quote {
            Some(q) if c == q => quote = None,
            Some(_) => {}
            None => match c {
                '\'' | '"' => quote = Some(c),
                '(' => depth += 1,
                ')' => depth -= 1,
                ',' if depth == 0 => {
                    args.push(inner[start..i].trim());
                    start = i + 1;
                }
                _ => {}
            },
        }
    }
    if !inner[start..].trim().is_empty() || !args.is_empty() {
        args.push(inner[start..].trim());
    }
    args
}

/// A Ruby value as data.
#[derive(Clone, Debug, PartialEq)]
pub enum RubyValue {
    /// `true` or `false`.
    Bool(bool),
    /// A whole number.
    Integer(i64),
    /// A real number, or arithmetic on numbers (`5.0 * 60`).
    Float(f64),
    /// A quoted string.
    Str(String),
}

impl RubyValue {
    /// The value as TOML.
    pub fn to_toml(&self) -> toml::Value {
        match self {
            RubyValue::Bool(b) => toml::Value::Boolean(*b),
            RubyValue::Integer(i) => toml::Value::Integer(*i),
            RubyValue::Float(f) => toml::Value::Float(*f),
            RubyValue::Str(s) => toml::Value::String(s.clone()),
        }
    }
}

/// Reads a literal: `true`, `false`, a quoted string, a number, or `+ - * /` and parentheses
/// over numbers. Variables and calls are not read (the error says what was found).
pub fn value(text: &str) -> Result<RubyValue, String> {
    let text = text.trim();
    match text {
        "true" => return Ok(RubyValue::Bool(true)),
        "false" => return Ok(RubyValue::Bool(false)),
        _ => {}
    }
    for q in ['\'', '"'] {
        if let Some(inner) = text.strip_prefix(q).and_then(|t| t.strip_suffix(q))
            && !inner.contains(q)
        {
            return Ok(RubyValue::Str(inner.to_string()));
        }
    }
    if let Ok(i) = text.replace('_', "").parse::<i64>() {
        return Ok(RubyValue::Integer(i));
    }
    let mut parser = Arithmetic {
        text: text.as_bytes(),
        at: 0,
    };
    let result = parser.sum().filter(|_| {
        parser.skip_spaces();
        parser.at == parser.text.len()
    });
    match result {
        Some(v) if v.is_finite() => Ok(RubyValue::Float(v)),
        _ => Err(format!(
            "cannot read `{text}`: expected true, false, a number or a quoted string"
        )),
    }
}

/// A small recursive-descent reader of arithmetic on number literals.
struct Arithmetic<'a> {
    text: &'a [u8],
    at: usize,
}

impl Arithmetic<'_> {
    fn skip_spaces(&mut self) {
        while self.text.get(self.at).is_some_and(u8::is_ascii_whitespace) {
            self.at += 1;
        }
    }

    fn peek(&mut self) -> Option<u8> {
        self.skip_spaces();
        self.text.get(self.at).copied()
    }

    fn sum(&mut self) -> Option<f64> {
        let mut v = self.product()?;
        while let Some(op @ (b'+' | b'-')) = self.peek() {
            self.at += 1;
            let w = self.product()?;
            v = if op == b'+' { v + w } else { v - w };
        }
        Some(v)
    }

    fn product(&mut self) -> Option<f64> {
        let mut v = self.factor()?;
        while let Some(op @ (b'*' | b'/')) = self.peek() {
            self.at += 1;
            let w = self.factor()?;
            v = if op == b'*' { v * w } else { v / w };
        }
        Some(v)
    }

    fn factor(&mut self) -> Option<f64> {
        match self.peek()? {
            b'-' => {
                self.at += 1;
                Some(-self.factor()?)
            }
            b'+' => {
                self.at += 1;
                self.factor()
            }
            b'(' => {
                self.at += 1;
                let v = self.sum()?;
                (self.peek()? == b')').then(|| self.at += 1)?;
                Some(v)
            }
            _ => {
                let start = self.at;
                while self
                    .text
                    .get(self.at)
                    .is_some_and(|c| c.is_ascii_digit() || matches!(c, b'.' | b'_' | b'e' | b'E'))
                {
                    self.at += 1;
                }
                let literal = std::str::from_utf8(&self.text[start..self.at]).ok()?;
                literal.replace('_', "").parse().ok()
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn assignments_and_calls_are_found_and_comments_skipped() {
        let text = "# a comment\n$agentSyncMode = true # trailing\n  monitorStep = 0.02\n\
                    def addSoccerVar(name, value)\n  createVariable($soccerNameSpace, name, value)\nend\n\
                    addSoccerVar('PenaltyShootout', false)\n\
                    #gameControlServer.initControlAspect('SoccerRuleAspect')\n\
                    =begin\n$enableRealTimeMode = false\n=end\n\
                    if $x == 3\n  gameControlServer.initControlAspect('GameStateAspect');\n";
        let found = statements(text);
        let kinds: Vec<_> = found.iter().map(|s| (s.line, s.kind.clone())).collect();
        assert_eq!(
            kinds,
            vec![
                (
                    2,
                    StatementKind::Assign {
                        name: "agentSyncMode",
                        value: "true"
                    }
                ),
                (
                    3,
                    StatementKind::Assign {
                        name: "monitorStep",
                        value: "0.02"
                    }
                ),
                (
                    5,
                    StatementKind::Call {
                        callee: "createVariable",
                        args: vec!["$soccerNameSpace", "name", "value"]
                    }
                ),
                (
                    7,
                    StatementKind::Call {
                        callee: "addSoccerVar",
                        args: vec!["'PenaltyShootout'", "false"]
                    }
                ),
                (
                    13,
                    StatementKind::Call {
                        callee: "gameControlServer.initControlAspect",
                        args: vec!["'GameStateAspect'"]
                    }
                ),
            ]
        );
    }

    #[test]
    fn values_are_read_as_data() {
        assert_eq!(value("true"), Ok(RubyValue::Bool(true)));
        assert_eq!(value(" 3100 "), Ok(RubyValue::Integer(3100)));
        assert_eq!(value("0.04"), Ok(RubyValue::Float(0.04)));
        assert_eq!(value("5.0 * 60"), Ok(RubyValue::Float(300.0)));
        assert_eq!(value("-(1 + 2) / 4"), Ok(RubyValue::Float(-0.75)));
        assert_eq!(
            value("'SelfCollisions.txt'"),
            Ok(RubyValue::Str("SelfCollisions.txt".into()))
        );
        for bad in ["maybe", "$fieldLength", "1 +", "'open", "2 ** 3", "1/0"] {
            assert!(value(bad).is_err(), "{bad}");
        }
    }
}
