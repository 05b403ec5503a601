//! Scenario text to a validated [`Scenario`], with every error located: the source (file path,
//! built-in scenario or `--set KEY=VALUE`), the line where the value was written and the
//! field, each named once ([`Error::Scenario`]).
//!
//! Checks, in order: TOML syntax and nesting depth; the types and names of the fields (serde,
//! unknown keys refused); every `--set` override; array lengths (an array with more or fewer
//! elements than its field holds is refused, not truncated); every number of the fully
//! resolved scenario finite and at most [`MAX_MAGNITUDE`] in magnitude, used by the run or
//! not; then [`Scenario::validate`] (ranges, consistency, the run name).

use super::Scenario;
use crate::control::config::{old_spelling, OLD_SPELLINGS};
use crate::control::ControllerKind;
use crate::error::{num, Error, Result};
use toml::de::{DeTable, DeValue};

/// Largest magnitude accepted for any number of a scenario (SI units). Far above any physical
/// parameter of this problem, and small enough that products of a few inputs stay finite.
pub const MAX_MAGNITUDE: f64 = 1e12;

/// Smallest non-zero magnitude accepted (SI units): anything smaller is a typo, not a parameter.
pub const MIN_MAGNITUDE: f64 = 1e-30;

/// Deepest nesting of tables and arrays accepted in a scenario file (the format uses 4).
pub const MAX_DEPTH: usize = 32;

/// Longest accepted scenario text \[bytes\].
pub const MAX_TEXT_LEN: usize = 1 << 20;

/// Where each value of the input document was written: dotted path -> (byte span of the key and
/// value, 1-based line), and the length of every array.
struct Spans {
    entries: Vec<(String, std::ops::Range<usize>, usize)>,
    arrays: Vec<(String, usize, usize)>,
}

fn line_of(text: &str, offset: usize) -> usize {
    text.as_bytes()[..offset.min(text.len())].iter().filter(|&&b| b == b'\n').count() + 1
}

fn collect(text: &str, prefix: &str, table: &DeTable<'_>, spans: &mut Spans) {
    for (k, v) in table.iter() {
        let path = if prefix.is_empty() { k.get_ref().to_string() } else { format!("{prefix}.{}", k.get_ref()) };
        let span = k.span().start.min(v.span().start)..k.span().end.max(v.span().end);
        spans.entries.push((path.clone(), span, line_of(text, k.span().start)));
        collect_value(text, &path, v.get_ref(), line_of(text, k.span().start), spans);
    }
}

fn collect_value(text: &str, path: &str, v: &DeValue<'_>, line: usize, spans: &mut Spans) {
    match v {
        DeValue::Table(t) => collect(text, path, t, spans),
        DeValue::Array(a) => {
            spans.arrays.push((path.to_string(), a.len(), line));
            for (i, e) in a.iter().enumerate() {
                let p = format!("{path}[{i}]");
                let l = line_of(text, e.span().start);
                spans.entries.push((p.clone(), e.span(), l));
                collect_value(text, &p, e.get_ref(), l, spans);
            }
        }
        _ => {}
    }
}

impl Spans {
    /// The line of `field` or of the nearest enclosing value that was written.
    fn line(&self, field: &str) -> Option<usize> {
        let mut f = field;
        loop {
            if let Some((_, _, l)) = self.entries.iter().find(|(p, _, _)| p == f) {
                return Some(*l);
            }
            // a file in the old flat spelling of [control] wrote `control.smc_arm.k` for
            // `control.law.arm.k`
            if let Some(rest) = f.strip_prefix("control.law.") {
                for (old, new, _) in OLD_SPELLINGS {
                    if let Some(tail) = rest.strip_prefix(new).filter(|t| t.is_empty() || t.starts_with(['.', '['])) {
                        let written = format!("control.{old}{tail}");
                        if let Some((_, _, l)) = self.entries.iter().find(|(p, _, _)| *p == written) {
                            return Some(*l);
                        }
                    }
                }
            }
            f = parent(f)?;
        }
    }

    /// The innermost path whose key or value spans `offset`.
    fn at(&self, offset: usize) -> Option<(&str, usize)> {
        self.entries
            .iter()
            .filter(|(_, s, _)| s.start <= offset && offset < s.end.max(s.start + 1))
            .min_by_key(|(_, s, _)| s.end - s.start)
            .map(|(p, _, l)| (p.as_str(), *l))
    }
}

/// `a.b[2]` -> `a.b`, `a.b` -> `a`, `a` -> none.
fn parent(path: &str) -> Option<&str> {
    if path.ends_with(']') {
        return path.rfind('[').map(|i| &path[..i]);
    }
    path.rfind('.').map(|i| &path[..i])
}

/// Deepest nesting of `[`/`{` outside strings and comments (a linear scan, so that a
/// pathological file cannot exhaust the parser's stack).
fn nesting_depth(text: &str) -> usize {
    let (mut depth, mut max) = (0usize, 0usize);
    let mut chars = text.chars().peekable();
    let mut line_start = true;
    while let Some(c) = chars.next() {
        match c {
            '#' => {
                for c in chars.by_ref() {
                    if c == '\n' {
                        break;
                    }
                }
                line_start = true;
                continue;
            }
            '"' | '\'' => {
                // strings (basic strings honour backslash escapes; multi-line ones are scanned
                // as a run of single-line ones, which only ever overestimates nothing)
                while let Some(d) = chars.next() {
                    if c == '"' && d == '\\' {
                        chars.next();
                    } else if d == c {
                        break;
                    }
                }
            }
            '[' if line_start => {
                // a table header: `[a.b]` or `[[a.b]]`, not a value
                for c in chars.by_ref() {
                    if c == '\n' {
                        break;
                    }
                }
                line_start = true;
                continue;
            }
            '[' | '{' => {
                depth += 1;
                max = max.max(depth);
            }
            ']' | '}' => depth = depth.saturating_sub(1),
            '\n' => {
                line_start = true;
                continue;
            }
            c if c.is_whitespace() => continue,
            _ => {}
        }
        line_start = false;
    }
    max
}

fn located(origin: &str, line: Option<usize>, field: &str, reason: impl Into<String>) -> Error {
    Error::Scenario { origin: origin.into(), line, field: field.into(), reason: reason.into() }
}

/// Checks every number under `v` (at `path`): finite, at most [`MAX_MAGNITUDE`].
fn check_numbers(path: &str, v: &toml::Value, bad: &mut dyn FnMut(&str, String) -> Error) -> Result<()> {
    match v {
        toml::Value::Float(x) => {
            if !x.is_finite() {
                return Err(bad(path, format!("must be a finite number, got {}", num(*x))));
            }
            if *x != 0.0 && x.abs() < MIN_MAGNITUDE {
                return Err(bad(
                    path,
                    format!("{} is out of range: non-zero numbers must be at least {MIN_MAGNITUDE:e} in magnitude (write 0 for zero)", num(*x)),
                ));
            }
            if x.abs() > MAX_MAGNITUDE {
                return Err(bad(
                    path,
                    format!("{} is out of range: numbers must be at most {MAX_MAGNITUDE:e} in magnitude", num(*x)),
                ));
            }
        }
        toml::Value::Integer(i) => {
            if (*i as f64).abs() > MAX_MAGNITUDE {
                return Err(bad(
                    path,
                    format!("{i:e} is out of range: numbers must be at most {MAX_MAGNITUDE:e} in magnitude"),
                ));
            }
        }
        toml::Value::Array(a) => {
            for (i, e) in a.iter().enumerate() {
                check_numbers(&format!("{path}[{i}]"), e, bad)?;
            }
        }
        toml::Value::Table(t) => {
            for (k, e) in t {
                let p = if path.is_empty() { k.clone() } else { format!("{path}.{k}") };
                check_numbers(&p, e, bad)?;
            }
        }
        toml::Value::String(_) | toml::Value::Boolean(_) | toml::Value::Datetime(_) => {}
    }
    Ok(())
}

/// The value at a dotted path with `[i]` indices in a resolved table.
fn lookup<'a>(table: &'a toml::Table, path: &str) -> Option<&'a toml::Value> {
    let mut parts = path.split('.');
    let first = parts.next()?;
    let (name, idx) = split_index(first);
    let mut v = index(table.get(name)?, &idx)?;
    for p in parts {
        let (name, idx) = split_index(p);
        v = index(v.as_table()?.get(name)?, &idx)?;
    }
    Some(v)
}

fn split_index(part: &str) -> (&str, Vec<usize>) {
    match part.find('[') {
        None => (part, Vec::new()),
        Some(i) => {
            let idx = part[i..].split(['[', ']']).filter(|s| !s.is_empty()).filter_map(|s| s.parse().ok()).collect();
            (&part[..i], idx)
        }
    }
}

fn index<'a>(mut v: &'a toml::Value, idx: &[usize]) -> Option<&'a toml::Value> {
    for &i in idx {
        v = v.as_array()?.get(i)?;
    }
    Some(v)
}

/// One `--set KEY=VALUE` override, parsed.
struct Override {
    text: String,
    key: String,
    value: toml::Value,
}

fn parse_override(o: &str) -> Result<Override> {
    let shown = format!("--set {o}");
    let (key, value) = o
        .split_once('=')
        .ok_or_else(|| located(&shown, None, "", "expected KEY=VALUE, e.g. contact.friction.mu=0.2"))?;
    let (key, value) = (key.trim(), value.trim());
    if key.is_empty()
        || key.split('.').any(|p| p.is_empty() || !p.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'))
    {
        return Err(located(&shown, None, key, "a key is a dotted path of field names, e.g. control.dt"));
    }
    if nesting_depth(value) > MAX_DEPTH {
        return Err(located(&shown, None, key, format!("nested deeper than {MAX_DEPTH} levels")));
    }
    // a TOML value, or else the text as a string (so `--set integrator=rk4` works)
    let value = match toml::from_str::<toml::Table>(&format!("v = {value}")) {
        Ok(mut t) if t.len() == 1 && t.contains_key("v") => t.remove("v").unwrap_or(toml::Value::Boolean(false)),
        _ => toml::Value::String(value.to_string()),
    };
    Ok(Override { text: shown, key: key.to_string(), value })
}

/// A parsed TOML document with the line of every value, for located errors.
struct Document<'t> {
    text: &'t str,
    source: &'t str,
    spans: Spans,
}

impl<'t> Document<'t> {
    /// Checks size and nesting depth, parses, and indexes every value; `prefix` is prepended
    /// to every path (for files holding one table's fields at the top level).
    fn parse(text: &'t str, source: &'t str, prefix: &str) -> Result<Self> {
        if text.len() > MAX_TEXT_LEN {
            return Err(located(source, None, "", format!("is {} bytes; at most {MAX_TEXT_LEN} are read", text.len())));
        }
        if nesting_depth(text) > MAX_DEPTH {
            return Err(located(
                source,
                None,
                "",
                format!("arrays or inline tables nested deeper than {MAX_DEPTH} levels"),
            ));
        }
        let doc = DeTable::parse(text).map_err(|e| {
            let line = e.span().map(|s| line_of(text, s.start));
            located(source, line, "", e.message().trim().to_string())
        })?;
        let mut spans = Spans { entries: Vec::new(), arrays: Vec::new() };
        collect(text, prefix, doc.get_ref(), &mut spans);
        Ok(Document { text, source, spans })
    }

    /// A serde error of this document, at its line and field.
    fn serde_error(&self, e: toml::de::Error) -> Error {
        let at = e.span().and_then(|s| self.spans.at(s.start).map(|(p, l)| (p.to_string(), l)));
        let (field, line) = match at {
            Some((p, l)) => (p, Some(l)),
            None => (String::new(), e.span().map(|s| line_of(self.text, s.start))),
        };
        located(self.source, line, &field, e.message().trim().to_string())
    }
}

/// Checks a resolved value against what was written: arrays of the length written (serde
/// keeps the first elements of a longer one), every number in range; `locate` names the origin
/// and line of a path.
fn check_resolved(
    table: &toml::Table,
    lengths: impl Iterator<Item = (String, usize, String)>,
    locate: &dyn Fn(&str) -> (String, Option<usize>),
    default_origin: &str,
    spans: &Spans,
) -> Result<()> {
    for (path, n, origin) in lengths {
        if let Some(toml::Value::Array(a)) = lookup(table, &path) {
            let (o, line) = locate(&path);
            if a.len() != n && o == origin {
                return Err(located(
                    &o,
                    line,
                    &path,
                    format!("expected {} values, found {n} (extra values are not ignored)", a.len()),
                ));
            }
        }
    }
    let mut bad = |f: &str, r: String| {
        let (origin, line) = locate(f);
        let r = if origin == default_origin && spans.line(f).is_none() { format!("{r} (a default value)") } else { r };
        located(&origin, line, f, r)
    };
    for (k, v) in table {
        check_numbers(k, v, &mut bad)?;
    }
    Ok(())
}

/// Locates a validation error (an [`Error::InvalidParameter`] naming a field) with `locate`.
fn locate_validation(e: Error, locate: &dyn Fn(&str) -> (String, Option<usize>), source: &str) -> Error {
    match e {
        Error::InvalidParameter { field, reason } => {
            let (origin, line) = locate(&field);
            let reason =
                if origin == source && line.is_none() { format!("{reason} (a default value)") } else { reason };
            located(&origin, line, &field, reason)
        }
        Error::Scenario { .. } => e,
        other => located(source, None, "", other.to_string()),
    }
}

/// Parses one table of a TOML file named `source` that holds either the table `[key]` (as
/// in a scenario file) or its fields at the top level, checking lengths and numbers like
/// [`parse_scenario`], then `validate` (whose field names start with `key.`), with located
/// errors.
pub fn parse_table<T>(text: &str, source: &str, key: &str, validate: impl FnOnce(&T) -> Result<()>) -> Result<T>
where
    T: serde::de::DeserializeOwned + serde::Serialize,
{
    let probe = Document::parse(text, source, "")?;
    let nested = probe.spans.entries.iter().any(|(p, _, _)| p == key);
    let doc = if nested { probe } else { Document::parse(text, source, key)? };
    if nested {
        if let Some((p, _, l)) =
            doc.spans.entries.iter().find(|(p, _, _)| !(p == key || p.starts_with(&format!("{key}."))))
        {
            return Err(located(source, Some(*l), p, format!("unexpected beside [{key}]")));
        }
    }
    let value: T = if nested {
        let mut t: toml::Table = toml::from_str(text).map_err(|e| doc.serde_error(e))?;
        let sub = t.remove(key).unwrap_or(toml::Value::Table(Default::default()));
        T::deserialize(sub).map_err(|e| located(source, doc.spans.line(key), key, e.message().trim().to_string()))?
    } else {
        toml::from_str(text).map_err(|e| doc.serde_error(e))?
    };
    let mut resolved = toml::Table::new();
    resolved.insert(
        key.to_string(),
        toml::Value::try_from(&value).map_err(|e| located(source, None, key, format!("cannot be resolved: {e}")))?,
    );
    let locate = |f: &str| (source.to_string(), doc.spans.line(f));
    let lengths = doc.spans.arrays.iter().map(|(p, n, _)| (p.clone(), *n, source.to_string()));
    check_resolved(&resolved, lengths, &locate, source, &doc.spans)?;
    validate(&value).map_err(|e| locate_validation(e, &locate, source))?;
    Ok(value)
}

/// Parses a scenario from TOML text named `source`, applying `KEY=VALUE` overrides (dotted
/// keys, TOML values; a bare word is a string) to the fully resolved scenario, and validates
/// the result. Every error is an [`Error::Scenario`] naming the source, line and field once.
pub fn parse_scenario(text: &str, source: &str, overrides: &[String]) -> Result<Scenario> {
    let doc = Document::parse(text, source, "")?;
    // field names and types
    let base: Scenario = toml::from_str(text).map_err(|e| doc.serde_error(e))?;
    // the overrides, on the fully resolved scenario (so one field of a tagged table can be set alone)
    let mut overrides: Vec<Override> = overrides.iter().map(|o| parse_override(o)).collect::<Result<_>>()?;
    let to_table = |sc: &Scenario| {
        toml::Table::try_from(sc).map_err(|e| located(source, None, "", format!("cannot be resolved: {e}")))
    };
    let mut table = to_table(&base)?;
    let mut scenario = base;
    for o in &mut overrides {
        // the old flat spelling of [control] (`control.kind`, `control.smc_arm.k`, ...)
        let current = controller_kind(&table);
        if let Some(k) = old_spelling(&o.key, current).map_err(|r| located(&o.text, None, &o.key, r))? {
            o.key = k;
        }
        let parts: Vec<&str> = o.key.split('.').collect();
        let mut node = &mut table;
        for (i, p) in parts[..parts.len() - 1].iter().enumerate() {
            let here = parts[..=i].join(".");
            node = node
                .entry(p.to_string())
                .or_insert_with(|| toml::Value::Table(Default::default()))
                .as_table_mut()
                .ok_or_else(|| located(&o.text, None, &here, "is not a table"))?;
        }
        let last = parts[parts.len() - 1];
        // a new tag switches the variant of a tagged table: its fields start from the new
        // variant's defaults (the old variant's fields would be unknown to it)
        if last == "kind" && node.get("kind").is_some_and(|k| k.is_str() && Some(k) != Some(&o.value)) {
            node.clear();
        }
        node.insert(last.to_string(), o.value.clone());
        scenario = Scenario::deserialize_table(table.clone()).map_err(|e| located(&o.text, None, &o.key, e))?;
        // round trip, so the next override sees every default of a table this one switched
        table = to_table(&scenario)?;
    }
    // a step not written anywhere is the integrator's own default
    if doc.spans.line("dt").is_none() && !overrides.iter().any(|o| o.key == "dt") {
        scenario.dt = scenario.integrator.default_dt(scenario.control.dt);
    }
    // where a value came from: the last override that set it or an enclosing table, else the file
    let locate = |field: &str| -> (String, Option<usize>) {
        let covers = |k: &str| field == k || field.starts_with(&format!("{k}.")) || field.starts_with(&format!("{k}["));
        match overrides.iter().rev().find(|o| covers(&o.key)) {
            Some(o) => (o.text.clone(), None),
            None => (source.to_string(), doc.spans.line(field)),
        }
    };
    // arrays written in the old spelling of [control] are checked at their new place
    let kind = controller_kind(&table);
    let written = |p: &String| old_spelling(p, kind).ok().flatten().unwrap_or_else(|| p.clone());
    let lengths = doc.spans.arrays.iter().map(|(p, n, _)| (written(p), *n, source.to_string())).chain(
        overrides.iter().flat_map(|o| {
            let mut v = Vec::new();
            array_lengths(&o.key, &o.value, &mut v);
            v.into_iter().map(move |(p, n)| (p, n, o.text.clone()))
        }),
    );
    check_resolved(&table, lengths, &locate, source, &doc.spans)?;
    scenario.validate().map_err(|e| locate_validation(e, &locate, source))?;
    Ok(scenario)
}

/// The controller kind of a resolved scenario table (`control.law.kind`).
fn controller_kind(table: &toml::Table) -> ControllerKind {
    let kind = lookup(table, "control.law.kind").and_then(|k| k.as_str());
    [ControllerKind::Smc, ControllerKind::Ppasmc, ControllerKind::ComputedTorque]
        .into_iter()
        .find(|k| Some(k.as_str()) == kind)
        .unwrap_or(ControllerKind::Ppasmc)
}

fn array_lengths(path: &str, v: &toml::Value, out: &mut Vec<(String, usize)>) {
    match v {
        toml::Value::Array(a) => {
            out.push((path.to_string(), a.len()));
            for (i, e) in a.iter().enumerate() {
                array_lengths(&format!("{path}[{i}]"), e, out);
            }
        }
        toml::Value::Table(t) => {
            for (k, e) in t {
                array_lengths(&format!("{path}.{k}"), e, out);
            }
        }
        _ => {}
    }
}

impl Scenario {
    /// A scenario from a resolved TOML table (serde's message on error).
    fn deserialize_table(table: toml::Table) -> std::result::Result<Scenario, String> {
        use serde::Deserialize as _;
        Scenario::deserialize(toml::Value::Table(table)).map_err(|e| e.message().trim().to_string())
    }
}
