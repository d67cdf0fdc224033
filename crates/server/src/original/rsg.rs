//! Reading the vision perceptor's settings from a robot description (`naoneckhead.rsg`): the
//! calls inside `(nd RestrictedVisionPerceptor ...)`, read with lexpr as the S-expressions
//! they are.

use lexpr::Value;
use lexpr::datum::Ref;

/// One call inside the perceptor's node: `(setViewCones 120 120)` is `setViewCones` with the
/// arguments `120` and `120`.
#[derive(Clone, Debug, PartialEq)]
pub struct NodeCall {
    /// The 1-based line of the call.
    pub line: usize,
    /// The method.
    pub method: String,
    /// The arguments.
    pub args: Vec<RsgArg>,
}

/// An argument of a call, as data.
#[derive(Clone, Debug, PartialEq)]
pub enum RsgArg {
    /// A number.
    Number(f64),
    /// A symbol (`true`, `false`, `$Var`, a name).
    Symbol(String),
}

impl std::fmt::Display for RsgArg {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RsgArg::Number(n) => write!(f, "{n}"),
            RsgArg::Symbol(s) => f.write_str(s),
        }
    }
}

/// The calls inside every `(nd <node_class> ...)` of the text, in order; an error (with the
/// line) if the text is not S-expressions.
pub fn node_calls(text: &str, node_class: &str) -> Result<Vec<NodeCall>, String> {
    // The original's strings are in single quotes ('models/naohead.obj'), which lexpr reads as
    // quote syntax; turning them into double quotes keeps every line where it was.
    let text = single_to_double_quotes(text);
    let mut parser = lexpr::Parser::from_str(&text);
    let mut calls = Vec::new();
    for datum in parser.datum_iter() {
        let datum = datum.map_err(|e| match e.location() {
            Some(at) => format!("line {}: {e}", at.line()),
            None => e.to_string(),
        })?;
        collect(datum.as_ref(), node_class, &mut calls);
    }
    Ok(calls)
}

fn single_to_double_quotes(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut in_comment = false;
    for c in text.chars() {
        match c {
            '\n' => in_comment = false,
            ';' => in_comment = true,
            '\'' if !in_comment => {
                out.push('"');
                continue;
            }
            _ => {}
        }
        out.push(c);
    }
    out
}

fn symbol_name(value: &Value) -> Option<&str> {
    value.as_symbol().or_else(|| value.as_str())
}

fn collect(node: Ref<'_>, node_class: &str, calls: &mut Vec<NodeCall>) {
    let Some(items) = node.list_iter() else {
        return;
    };
    let items: Vec<Ref<'_>> = items.collect();
    let is_node = items.len() >= 2
        && symbol_name(items[0].value()) == Some("nd")
        && symbol_name(items[1].value()) == Some(node_class);
    for item in &items {
        if is_node && let Some(call) = as_call(item) {
            calls.push(call);
        }
        collect(*item, node_class, calls);
    }
}

fn as_call(item: &Ref<'_>) -> Option<NodeCall> {
    let mut parts = item.list_iter()?;
    let method = parts.next()?.value().as_symbol()?.to_string();
    if method == "nd" {
        return None;
    }
    let args = parts
        .map(|arg| match arg.value() {
            Value::Number(n) => RsgArg::Number(n.as_f64().unwrap_or(f64::NAN)),
            Value::Bool(b) => RsgArg::Symbol(b.to_string()),
            other => {
                RsgArg::Symbol(symbol_name(other).map_or_else(|| other.to_string(), str::to_string))
            }
        })
        .collect();
    Some(NodeCall {
        line: item.span().start().line(),
        method,
        args,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "; -*- mode: lisp; -*-\n(RSG 0 1)\n(\n  (def $X 1)\n  (nd Transform\n    (setName head)\n    (nd StaticMesh (load 'models/naohead.obj'))\n    (nd RestrictedVisionPerceptor\n      (setViewCones 360 120)\n      (setSenseMyPos true) ; a comment's ' quote\n      (addNoise false)\n    )\n  )\n)\n";

    #[test]
    fn the_perceptor_calls_are_read_with_their_lines() {
        let calls = node_calls(TEXT, "RestrictedVisionPerceptor").unwrap();
        assert_eq!(
            calls,
            vec![
                NodeCall {
                    line: 9,
                    method: "setViewCones".into(),
                    args: vec![RsgArg::Number(360.0), RsgArg::Number(120.0)]
                },
                NodeCall {
                    line: 10,
                    method: "setSenseMyPos".into(),
                    args: vec![RsgArg::Symbol("true".into())]
                },
                NodeCall {
                    line: 11,
                    method: "addNoise".into(),
                    args: vec![RsgArg::Symbol("false".into())]
                },
            ]
        );
    }

    #[test]
    fn a_broken_file_is_an_error_with_its_line() {
        let error = node_calls("(RSG 0 1)\n(\n (nd X\n", "X").unwrap_err();
        assert!(!error.is_empty());
    }

    #[test]
    fn the_original_naoneckhead_reads() {
        // The original's file, where the shared reference files are present.
        let Some(shared) = sparkrl_tests::shared_dir() else {
            return;
        };
        let path = shared.join("reference/rsg/agent/nao/naoneckhead.rsg");
        let text = std::fs::read_to_string(&path).unwrap();
        let calls = node_calls(&text, "RestrictedVisionPerceptor").unwrap();
        let methods: Vec<&str> = calls.iter().map(|c| c.method.as_str()).collect();
        assert!(
            methods.contains(&"setViewCones") && methods.contains(&"setSenseMyPos"),
            "{methods:?}"
        );
    }
}
