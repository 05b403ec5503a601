//! The states file of `detumble dynamics`: `{"states": [{"q": [...], "v": [...], "tau": [...]}]}`
//! (or a bare array of states), in the tree coordinates of `docs/conventions.md`.
//!
//! Parsed strictly: a duplicate key, an unknown field, a `null` or non-number entry, or a
//! missing `q`/`v` is an error naming the file and the field (e.g. `states[2].tau[5]`); JSON
//! syntax errors name the line. Lengths and finiteness against a model are checked by
//! [`crate::configuration`].

use crate::error::{Error, Result};
use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};

/// Longest accepted states file \[bytes\].
pub const MAX_TEXT_LEN: usize = 64 << 20;

/// One state: configuration, velocity and optional joint forces (tree coordinates).
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    /// Configuration `q` (free joint `[x y z qw qx qy qz]`, world frame) [m, -, rad].
    pub q: Vec<f64>,
    /// Velocity `v` (free joint `[omega_body, v_body]`) [rad/s, m/s].
    pub v: Vec<f64>,
    /// Joint forces `tau` [N m, N]; `None`: zero.
    pub tau: Option<Vec<f64>>,
}

const FORMAT: &str = r#"expected {"states": [{"q": [...], "v": [...], "tau": [...]}]} or a bare array of states"#;

/// A JSON value whose objects keep every key in order, so duplicates can be refused.
enum Json {
    Null,
    Bool,
    Number(f64),
    String,
    Array(Vec<Json>),
    Object(Vec<(String, Json)>),
}

impl Json {
    fn kind(&self) -> &'static str {
        match self {
            Json::Null => "null",
            Json::Bool => "a boolean",
            Json::Number(_) => "a number",
            Json::String => "a string",
            Json::Array(_) => "an array",
            Json::Object(_) => "an object",
        }
    }
}

struct JsonVisitor;

impl<'de> Visitor<'de> for JsonVisitor {
    type Value = Json;
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a JSON value")
    }
    fn visit_unit<E>(self) -> std::result::Result<Json, E> {
        Ok(Json::Null)
    }
    fn visit_bool<E>(self, _: bool) -> std::result::Result<Json, E> {
        Ok(Json::Bool)
    }
    fn visit_i64<E>(self, x: i64) -> std::result::Result<Json, E> {
        Ok(Json::Number(x as f64))
    }
    fn visit_u64<E>(self, x: u64) -> std::result::Result<Json, E> {
        Ok(Json::Number(x as f64))
    }
    fn visit_f64<E>(self, x: f64) -> std::result::Result<Json, E> {
        Ok(Json::Number(x))
    }
    fn visit_str<E>(self, _: &str) -> std::result::Result<Json, E> {
        Ok(Json::String)
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> std::result::Result<Json, A::Error> {
        let mut v = Vec::new();
        while let Some(x) = seq.next_element()? {
            v.push(x);
        }
        Ok(Json::Array(v))
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> std::result::Result<Json, A::Error> {
        let mut v: Vec<(String, Json)> = Vec::new();
        while let Some(k) = map.next_key::<String>()? {
            if v.iter().any(|(key, _)| *key == k) {
                return Err(de::Error::custom(format!("duplicate key `{k}`")));
            }
            let x = map.next_value()?;
            v.push((k, x));
        }
        Ok(Json::Object(v))
    }
}

impl<'de> serde::Deserialize<'de> for Json {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Json, D::Error> {
        d.deserialize_any(JsonVisitor)
    }
}

fn located(file: &str, line: Option<usize>, field: &str, reason: impl Into<String>) -> Error {
    Error::Scenario { origin: file.into(), line, field: field.into(), reason: reason.into() }
}

/// Parses a states file named `file`; every error names the file and the field at fault.
pub fn parse_states(file: &str, text: &str) -> Result<Vec<State>> {
    if text.len() > MAX_TEXT_LEN {
        return Err(located(file, None, "", format!("is {} bytes; at most {MAX_TEXT_LEN} are read", text.len())));
    }
    let value: Json = serde_json::from_str(text).map_err(|e| {
        let line = (e.line() > 0).then_some(e.line());
        if e.to_string().contains("duplicate key") {
            return located(file, line, "", e.to_string());
        }
        located(file, line, "", format!("not valid JSON ({e}); {FORMAT} (NaN and Infinity are not valid JSON)"))
    })?;
    let list = match value {
        Json::Array(a) => a,
        Json::Object(o) => {
            let mut states = None;
            for (k, v) in o {
                if k != "states" {
                    return Err(located(file, None, &k, format!("unknown top-level field; {FORMAT}")));
                }
                states = Some(v);
            }
            match states {
                Some(Json::Array(a)) => a,
                Some(other) => {
                    return Err(located(file, None, "states", format!("must be an array, found {}", other.kind())))
                }
                None => return Err(located(file, None, "states", format!("missing field; {FORMAT}"))),
            }
        }
        other => return Err(located(file, None, "", format!("found {} at the top level; {FORMAT}", other.kind()))),
    };
    let mut states = Vec::with_capacity(list.len());
    for (k, s) in list.into_iter().enumerate() {
        let Json::Object(fields) = s else {
            return Err(located(file, None, &format!("states[{k}]"), format!("must be an object, found {}", s.kind())));
        };
        let (mut q, mut v, mut tau) = (None, None, None);
        for (name, val) in fields {
            let field = format!("states[{k}].{name}");
            let slot = match name.as_str() {
                "q" => &mut q,
                "v" => &mut v,
                "tau" => &mut tau,
                _ => return Err(located(file, None, &field, "unknown field (expected `q`, `v` or `tau`)")),
            };
            let Json::Array(items) = val else {
                return Err(located(file, None, &field, format!("must be an array of numbers, found {}", val.kind())));
            };
            let nums = items
                .iter()
                .enumerate()
                .map(|(i, x)| match x {
                    Json::Number(n) if n.is_finite() => Ok(*n),
                    Json::Null => Err(located(
                        file,
                        None,
                        &format!("{field}[{i}]"),
                        "is null (NaN or infinity?); every entry must be a finite number",
                    )),
                    other => Err(located(
                        file,
                        None,
                        &format!("{field}[{i}]"),
                        format!("must be a finite number, found {}", other.kind()),
                    )),
                })
                .collect::<Result<Vec<_>>>()?;
            *slot = Some(nums);
        }
        let missing = |n: &str| located(file, None, &format!("states[{k}].{n}"), "missing field");
        states.push(State { q: q.ok_or_else(|| missing("q"))?, v: v.ok_or_else(|| missing("v"))?, tau });
    }
    Ok(states)
}
