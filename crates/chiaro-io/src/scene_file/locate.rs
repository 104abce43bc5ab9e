//! Where a scene-file error is: the key path (`lights[2].cast_shadow`) and the
//! line and column of the key itself, and the message in words.
//!
//! TOML: the parser's error span points at the offending value, or at a whole
//! table for the tagged tables (geometry, lights) that serde reads from a
//! buffer; the span is looked up in toml's spanned document, and the fields
//! that `schema::keyed` names in the message ("`shadow`: `map_size`: ...") are
//! followed down from there. JSON: a scan of the text gives the path at the
//! parser's position.

use std::fmt::Write;
use std::ops::Range;

use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// One step of a key path.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Step {
    Key(String),
    Index(usize),
}

/// `lights[2].shadow.map_size`.
pub fn path_string(path: &[Step]) -> String {
    let mut out = String::new();
    for step in path {
        match step {
            Step::Key(k) if out.is_empty() => out.push_str(k),
            Step::Key(k) => {
                let _ = write!(out, ".{k}");
            }
            Step::Index(i) => {
                let _ = write!(out, "[{i}]");
            }
        }
    }
    out
}

/// 1-based line and column (in characters) of a byte offset.
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.bytes().filter(|&b| b == b'\n').count() + 1;
    let start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[start..].chars().count() + 1)
}

/// The steps a message names at its start ("[2]: `a`: `b`: rest", from
/// `schema::indexed` and `schema::keyed`, or "unknown field `a`, ..."), and
/// the rest of the message.
pub fn named_steps(message: &str) -> (Vec<Step>, &str) {
    let mut steps = Vec::new();
    let mut rest = message;
    loop {
        if let Some((index, after)) = rest.strip_prefix('[').and_then(|m| m.split_once("]: "))
            && let Ok(i) = index.parse()
        {
            steps.push(Step::Index(i));
            rest = after;
            continue;
        }
        match rest.strip_prefix('`').and_then(|m| m.split_once("`: ")) {
            Some((key, after))
                if !key.is_empty() && key.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') =>
            {
                steps.push(Step::Key(key.to_string()));
                rest = after;
            }
            _ => break,
        }
    }
    if let Some(field) = rest.strip_prefix("unknown field `").and_then(|m| m.split('`').next()) {
        steps.push(Step::Key(field.to_string()));
    }
    (steps, rest)
}

/// The message without the element indices `schema::indexed` puts first.
pub fn without_indices(mut message: &str) -> &str {
    while let Some((index, after)) = message.strip_prefix('[').and_then(|m| m.split_once("]: ")) {
        if index.parse::<usize>().is_err() {
            break;
        }
        message = after;
    }
    message
}

/// serde's "invalid type: X, expected Y" and "invalid value: X, expected Y"
/// as "must be Y, not X"; Rust type names as words.
pub fn in_words(message: &str) -> String {
    let message = message
        .replace("expected a boolean", "expected true or false")
        .replace("expected u32", "expected a whole number ≥ 0")
        .replace("expected u64", "expected a whole number ≥ 0")
        .replace("expected i64", "expected a whole number")
        .replace("expected f64", "expected a number")
        .replace("expected f32", "expected a number");
    for prefix in ["invalid type: ", "invalid value: "] {
        if let Some((got, want)) = message.strip_prefix(prefix).and_then(|m| m.split_once(", expected ")) {
            return format!("must be {want}, not {}", unexpected_in_words(got));
        }
    }
    message
}

/// serde's `Unexpected` display ("integer `5`", "string \"x\"", "sequence")
/// as a TOML user says it.
fn unexpected_in_words(got: &str) -> String {
    let got = got.replace('`', "");
    for number in ["integer ", "floating point ", "boolean "] {
        if let Some(v) = got.strip_prefix(number) {
            return v.to_string();
        }
    }
    match got.as_str() {
        "sequence" => "an array".into(),
        "map" => "a table".into(),
        g if g.starts_with("string ") => format!("the {g}"),
        g => g.to_string(),
    }
}

fn contains(span: &Range<usize>, offset: usize) -> bool {
    span.start <= offset && (offset < span.end || span.is_empty() && offset == span.start)
}

/// The deepest key path whose key or value holds `offset`, with the span of
/// that key (an array element's span for an index).
fn deepest(table: &DeTable<'_>, offset: usize, path: &mut Vec<Step>, best: &mut Option<(Vec<Step>, Range<usize>)>) {
    for (key, value) in table.iter() {
        path.push(Step::Key(key.get_ref().to_string()));
        let here = contains(&key.span(), offset) || contains(&value.span(), offset);
        if here && best.as_ref().is_none_or(|(p, _)| p.len() <= path.len()) {
            *best = Some((path.clone(), key.span()));
        }
        descend(value, offset, path, best);
        path.pop();
    }
}

fn descend(
    value: &Spanned<DeValue<'_>>,
    offset: usize,
    path: &mut Vec<Step>,
    best: &mut Option<(Vec<Step>, Range<usize>)>,
) {
    match value.get_ref() {
        DeValue::Table(t) => deepest(t, offset, path, best),
        DeValue::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                path.push(Step::Index(i));
                if contains(&item.span(), offset) && best.as_ref().is_none_or(|(p, _)| p.len() <= path.len()) {
                    *best = Some((path.clone(), item.span()));
                }
                descend(item, offset, path, best);
                path.pop();
            }
        }
        _ => {}
    }
}

/// The value at `path` below `root`.
fn value_at<'a, 'i>(root: &'a DeTable<'i>, path: &[Step]) -> Option<&'a DeValue<'i>> {
    let mut table = root;
    let mut value: Option<&'a DeValue<'i>> = None;
    for step in path {
        let v = match (step, value) {
            (Step::Key(k), _) => table.iter().find(|(key, _)| key.get_ref() == k).map(|(_, v)| v)?,
            (Step::Index(i), Some(DeValue::Array(items))) => items.get(*i)?,
            _ => return None,
        };
        value = Some(v.get_ref());
        if let DeValue::Table(t) = v.get_ref() {
            table = t;
        }
    }
    value
}

/// The span of `step` directly inside the value at `path`: a key's span, or
/// an array element's.
fn child(root: &DeTable<'_>, path: &[Step], step: &Step) -> Option<Range<usize>> {
    let parent = if path.is_empty() { None } else { Some(value_at(root, path)?) };
    match (parent, step) {
        (None, Step::Key(k)) => root.iter().find(|(key, _)| key.get_ref() == k).map(|(key, _)| key.span()),
        (Some(DeValue::Table(t)), Step::Key(k)) => {
            t.iter().find(|(key, _)| key.get_ref() == k).map(|(key, _)| key.span())
        }
        (Some(DeValue::Array(items)), Step::Index(i)) => items.get(*i).map(|item| item.span()),
        _ => None,
    }
}

/// A located error: the key path, the byte offset of the key, the message.
pub struct Located {
    pub path: Vec<Step>,
    pub offset: usize,
    pub message: String,
}

/// Locates a toml error at `offset` (its span's start) in `text`.
pub fn locate_toml(text: &str, offset: usize, message: &str) -> Located {
    let (steps, rest) = named_steps(message);
    let unknown = rest.starts_with("unknown field");
    let Ok(root) = DeTable::parse(text) else {
        return Located { path: Vec::new(), offset, message: in_words(message) };
    };
    let root = root.get_ref();
    let mut best = None;
    deepest(root, offset, &mut Vec::new(), &mut best);
    let (mut path, mut at) = best.map_or((Vec::new(), offset), |(p, span)| (p, span.start));
    for step in steps {
        if path.last() == Some(&step) {
            continue;
        }
        // toml places an error inside an array of tables at the array's
        // first element: the index the message names replaces it.
        if matches!(step, Step::Index(_)) && matches!(path.last(), Some(Step::Index(_))) {
            path.pop();
        }
        match child(root, &path, &step) {
            Some(span) => {
                path.push(step);
                at = span.start;
            }
            None => break,
        }
    }
    Located { path, offset: at, message: in_words(if unknown { message } else { rest }) }
}

/// The key path at `offset` in JSON text: the containers open there and the
/// key (or index) of each.
pub fn json_path_at(text: &str, offset: usize) -> Vec<Step> {
    // (is an object, its current key or index, whether a key string comes next)
    enum Open {
        Object { key: Option<String>, want_key: bool },
        Array(usize),
    }
    let mut stack: Vec<Open> = Vec::new();
    let bytes = text.as_bytes();
    let mut i = 0;
    while i < bytes.len().min(offset) {
        match bytes[i] {
            b'"' => {
                let start = i + 1;
                i += 1;
                while i < bytes.len() && bytes[i] != b'"' {
                    i += if bytes[i] == b'\\' { 2 } else { 1 };
                }
                if let Some(Open::Object { key, want_key: want @ true }) = stack.last_mut() {
                    *key = text.get(start..i.min(text.len())).map(str::to_string);
                    *want = false;
                }
            }
            b'{' => stack.push(Open::Object { key: None, want_key: true }),
            b'[' => stack.push(Open::Array(0)),
            b'}' | b']' => {
                stack.pop();
            }
            b',' => match stack.last_mut() {
                Some(Open::Array(n)) => *n += 1,
                Some(Open::Object { want_key, .. }) => *want_key = true,
                None => {}
            },
            _ => {}
        }
        i += 1;
    }
    stack
        .into_iter()
        .filter_map(|o| match o {
            Open::Object { key, .. } => key.map(Step::Key),
            Open::Array(n) => Some(Step::Index(n)),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn toml_paths_name_the_key_and_its_column() {
        let text = "[renderer]\nwidth = \"800\"\n\n[[lights]]\ntype = \"ambient\"\n\n[[lights]]\ntype = \"point\"\n  shadow = { map_size = -1 }\n";
        let value = text.find("\"800\"").unwrap();
        let l = locate_toml(text, value, "invalid type: string \"800\", expected a whole number");
        assert_eq!(path_string(&l.path), "renderer.width");
        assert_eq!(line_column(text, l.offset), (2, 1));
        assert_eq!(l.message, "must be a whole number, not the string \"800\"");
        // An error at the array of light tables, naming the element and its fields.
        let lights = text.find("[[lights]]").unwrap();
        let l = locate_toml(text, lights, "[1]: `shadow`: `map_size`: must be 1..=8192 (got -1)");
        assert_eq!(path_string(&l.path), "lights[1].shadow.map_size");
        assert_eq!(line_column(text, l.offset), (9, 14));
        assert_eq!(l.message, "must be 1..=8192 (got -1)");
    }

    #[test]
    fn json_paths_follow_objects_and_arrays() {
        let text = r#"{"objects": [{"geometry": {"type": "box"}}, {"scale": "big", "x": 1}]}"#;
        let at = text.find("\"big\"").unwrap() + 5;
        assert_eq!(path_string(&json_path_at(text, at)), "objects[1].scale");
    }

    #[test]
    fn serde_messages_in_words() {
        assert_eq!(
            in_words("invalid type: string \"yes\", expected true or false"),
            "must be true or false, not the string \"yes\""
        );
        assert_eq!(in_words("invalid value: integer `-1`, expected u32"), "must be a whole number ≥ 0, not -1");
    }
}
