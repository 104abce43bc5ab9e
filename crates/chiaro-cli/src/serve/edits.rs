//! The page's controls as scene-file edits: each control is the scene-file key
//! it sets (`renderer.shadow_map.type`, `lights[1].shadow.bias`,
//! `materials.stone.normal_map`, ...), checked against this list and its
//! ranges before it touches the document.

use std::path::Path;

use serde_json::Value as Json;
use toml::Value;

use super::files;
use super::http_error::HttpError;

/// Largest image side the page may ask for (the library allows 16384).
pub const MAX_SIDE: u32 = 2048;
/// Largest shadow map the page may ask for.
pub const MAX_MAP_SIZE: u32 = 4096;
/// Most edits in one request.
pub const MAX_EDITS: usize = 512;

/// One step of a key path: a table key or an array index.
#[derive(Clone, Debug, PartialEq)]
pub enum Step {
    Key(String),
    Index(usize),
}

/// One scene-file key set to a value, or removed (`None`: a map turned off).
#[derive(Clone, Debug, PartialEq)]
pub struct Edit {
    pub key: String,
    pub path: Vec<Step>,
    pub value: Option<Value>,
}

/// What the edits are checked against: the base document's shape.
pub struct Shape<'a> {
    pub root: &'a Path,
    pub light_types: Vec<String>,
    pub objects: usize,
    pub materials: Vec<String>,
}

/// `lights[2].shadow.bias` as steps; `None` for a malformed key.
pub fn parse_key(key: &str) -> Option<Vec<Step>> {
    let mut steps = Vec::new();
    for part in key.split('.') {
        let (name, index) = match part.split_once('[') {
            Some((name, rest)) => (name, Some(rest.strip_suffix(']')?.parse::<usize>().ok()?)),
            None => (part, None),
        };
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') {
            return None;
        }
        steps.push(Step::Key(name.to_string()));
        if let Some(i) = index {
            steps.push(Step::Index(i));
        }
    }
    Some(steps)
}

fn key_of(steps: &[Step]) -> Vec<&str> {
    steps
        .iter()
        .map(|s| match s {
            Step::Key(k) => k.as_str(),
            Step::Index(_) => "[]",
        })
        .collect()
}

/// The edits of a request's `edits` object, each checked: a known key, a value
/// of the key's type within the server's bounds.
pub fn parse_edits(edits: &Json, shape: &Shape) -> Result<Vec<Edit>, HttpError> {
    let Json::Object(map) = edits else {
        return Err(HttpError::bad_request("`edits` must be an object of scene-file keys"));
    };
    if map.len() > MAX_EDITS {
        return Err(HttpError::bad_request(format!("at most {MAX_EDITS} edits per request")));
    }
    map.iter().map(|(key, value)| parse_edit(key, value, shape)).collect()
}

fn parse_edit(key: &str, json: &Json, shape: &Shape) -> Result<Edit, HttpError> {
    let bad = |why: String| HttpError::bad_request(format!("{key}: {why}"));
    let path = parse_key(key).ok_or_else(|| bad("not a scene-file key".into()))?;
    let index = |i: usize| match path.get(i) {
        Some(Step::Index(k)) => *k,
        _ => usize::MAX,
    };
    let value = match key_of(&path).as_slice() {
        ["renderer", "perspective_correct"] | ["renderer", "shadow_map", "enabled"] => {
            Some(boolean(json).map_err(bad)?)
        }
        ["renderer", "shadow_map", "type"] => {
            let name = json.as_str().ok_or_else(|| bad("must be a string".into()))?;
            let kind = chiaro::ShadowType::from_name(name)
                .ok_or_else(|| bad(format!("'{name}': must be basic, pcf, pcf-soft, vsm or pcss")))?;
            Some(Value::String(kind.name().into()))
        }
        ["renderer", "width" | "height"] => Some(integer(json, 1, MAX_SIDE as i64).map_err(bad)?),
        ["renderer", "samples"] => {
            let n = integer(json, 1, 16).map_err(bad)?;
            if ![1, 4, 8, 16].contains(&n.as_integer().unwrap_or(0)) {
                return Err(bad("must be 1, 4, 8 or 16".into()));
            }
            Some(n)
        }
        ["camera", "position" | "look_at"] => Some(vector(json, 3, 1e6).map_err(bad)?),
        ["lights", "[]", rest @ ..] => {
            let k = index(1);
            let Some(kind) = shape.light_types.get(k) else {
                return Err(bad(format!("the scene has {} light(s)", shape.light_types.len())));
            };
            let casts = matches!(kind.as_str(), "directional" | "point" | "spot");
            match rest {
                ["cast_shadow"] if casts => Some(boolean(json).map_err(bad)?),
                ["cast_shadow"] => return Err(bad(format!("a {kind} light casts no shadow"))),
                ["position"] => Some(vector(json, 3, 1e6).map_err(bad)?),
                ["shadow", "bias"] => Some(number(json, -1.0, 1.0).map_err(bad)?),
                ["shadow", "normal_bias"] => Some(number(json, -100.0, 100.0).map_err(bad)?),
                ["shadow", "map_size"] => Some(integer(json, 1, MAX_MAP_SIZE as i64).map_err(bad)?),
                _ => return Err(bad("not a control of the page".into())),
            }
        }
        ["objects", "[]", "cast_shadow" | "receive_shadow"] => {
            if index(1) >= shape.objects {
                return Err(bad(format!("the scene has {} object(s)", shape.objects)));
            }
            Some(boolean(json).map_err(bad)?)
        }
        ["materials", name, slot] => {
            if !shape.materials.iter().any(|m| m == name) {
                return Err(bad(format!("no material named '{name}' in the scene file")));
            }
            match *slot {
                "map" | "bump_map" | "normal_map" => texture(json, shape.root, key)?,
                "bump_scale" => Some(number(json, -100.0, 100.0).map_err(bad)?),
                "normal_scale" => Some(vector(json, 2, 100.0).map_err(bad)?),
                "tangents" => {
                    let name = json.as_str().ok_or_else(|| bad("must be a string".into()))?;
                    if !["auto", "mesh", "mikktspace", "derivative"].contains(&name) {
                        return Err(bad(format!("'{name}': must be auto, mesh, mikktspace or derivative")));
                    }
                    Some(Value::String(name.into()))
                }
                _ => return Err(bad("not a control of the page".into())),
            }
        }
        _ => return Err(bad("not a control of the page".into())),
    };
    Ok(Edit { key: key.to_string(), path, value })
}

fn boolean(json: &Json) -> Result<Value, String> {
    json.as_bool().map(Value::Boolean).ok_or_else(|| format!("must be true or false, not {json}"))
}

fn integer(json: &Json, lo: i64, hi: i64) -> Result<Value, String> {
    match json.as_i64() {
        Some(n) if (lo..=hi).contains(&n) => Ok(Value::Integer(n)),
        _ => Err(format!("must be a whole number in {lo}..={hi}, not {json}")),
    }
}

/// A number as the f32 the scene will hold, so the document and the render agree.
fn float(json: &Json) -> Option<f64> {
    let x = json.as_f64()? as f32;
    x.is_finite().then_some(x as f64)
}

fn number(json: &Json, lo: f64, hi: f64) -> Result<Value, String> {
    match float(json) {
        Some(x) if (lo..=hi).contains(&x) => Ok(Value::Float(x)),
        _ => Err(format!("must be a number in {lo}..={hi}, not {json}")),
    }
}

fn vector(json: &Json, n: usize, bound: f64) -> Result<Value, String> {
    let why = || format!("must be {n} numbers within ±{bound}, not {json}");
    let items = json.as_array().filter(|a| a.len() == n).ok_or_else(why)?;
    let values = items.iter().map(|v| float(v).filter(|x| x.abs() <= bound).map(Value::Float).ok_or_else(why));
    Ok(Value::Array(values.collect::<Result<_, _>>()?))
}

/// A map slot: `null` (off), a path under the served folder, or a texture
/// table whose `path` is one; other table keys are checked by the scene loader.
fn texture(json: &Json, root: &Path, key: &str) -> Result<Option<Value>, HttpError> {
    let bad = |why: &str| HttpError::bad_request(format!("{key}: {why}"));
    let path = match json {
        Json::Null => return Ok(None),
        Json::String(p) => p.as_str(),
        Json::Object(t) => t.get("path").and_then(Json::as_str).ok_or_else(|| bad("a texture table needs a `path`"))?,
        _ => return Err(bad("must be null, a path or a texture table")),
    };
    files::resolve_image(root, path).map_err(|e| HttpError::new(e.status, format!("{key}: {}", e.message)))?;
    let value: Value = serde_json::from_value(json.clone()).map_err(|e| bad(&format!("not a texture: {e}")))?;
    Ok(Some(value))
}

/// The document with the edits applied, in order.
pub fn apply(doc: &toml::Table, edits: &[Edit]) -> Result<toml::Table, HttpError> {
    let mut doc = doc.clone();
    for edit in edits {
        set(&mut doc, &edit.path, edit.value.clone())
            .map_err(|why| HttpError::bad_request(format!("{}: {why}", edit.key)))?;
    }
    Ok(doc)
}

fn set(table: &mut toml::Table, path: &[Step], value: Option<Value>) -> Result<(), String> {
    let (Step::Key(key), rest) = path.split_first().ok_or("empty key")? else {
        return Err("a key path starts with a name".into());
    };
    if rest.is_empty() {
        match value {
            Some(v) => table.insert(key.clone(), v),
            None => table.remove(key),
        };
        return Ok(());
    }
    if value.is_none() && !table.contains_key(key) {
        return Ok(());
    }
    let child = table.entry(key.clone()).or_insert_with(|| Value::Table(toml::Table::new()));
    match (child, &rest[0]) {
        (Value::Table(t), Step::Key(_)) => set(t, rest, value),
        (Value::Array(items), Step::Index(i)) => match items.get_mut(*i) {
            Some(Value::Table(t)) if rest.len() > 1 => set(t, &rest[1..], value),
            _ => Err(format!("no element {i}")),
        },
        _ => Err(format!("`{key}` is not a table here")),
    }
}
