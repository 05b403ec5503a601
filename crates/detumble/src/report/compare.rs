//! `detumble compare`: the summary metrics of two or more runs side by side, as Markdown (four
//! significant digits) and CSV (every digit), one row per number of the summary.

use super::{flatten_json, short};
use std::collections::HashMap;
use std::fmt::Write as _;

/// One run to compare: its column heading and its `summary` object from `summary.json`.
pub struct Column<'a> {
    /// Column heading, e.g. `NAME (STATUS)`.
    pub heading: String,
    /// The run's summary metrics (units and definitions: `crate::sim::metrics::Summary`).
    pub summary: &'a serde_json::Value,
}

/// The comparison as Markdown and CSV.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    /// `| metric | run 1 | run 2 ... |`, numbers with four significant digits, `-` where a
    /// run lacks the metric.
    pub markdown: String,
    /// `metric,run 1,...`: names and headings quoted, numbers unquoted with every digit,
    /// missing values empty.
    pub csv: String,
}

/// The summary's numbers as `(name, value)` rows: arrays become `name[i]` (nested `name[i][j]`),
/// numbers and booleans as written in the JSON.
fn rows(summary: &serde_json::Value) -> Vec<(String, String)> {
    let mut out = Vec::new();
    flatten_json("", summary, false, &mut |name, v| out.push((name.to_string(), v.to_string())));
    out
}

/// The metrics of `runs` side by side, in the row order of the first run (none: empty tables
/// with their headers).
pub fn compare(runs: &[Column]) -> Comparison {
    let names: Vec<&str> = runs.iter().map(|r| r.heading.as_str()).collect();
    let tables: Vec<Vec<(String, String)>> = runs.iter().map(|r| rows(r.summary)).collect();
    let lookup: Vec<HashMap<&str, &str>> =
        tables.iter().map(|t| t.iter().map(|(k, v)| (k.as_str(), v.as_str())).collect()).collect();
    let mut md = format!("| metric | {} |\n|---|{}\n", names.join(" | "), "---|".repeat(names.len()));
    let q = |x: &str| format!("\"{}\"", x.replace('"', "'"));
    let mut csv = format!("metric,{}\n", names.iter().map(|n| q(n)).collect::<Vec<_>>().join(","));
    let cell = |v: &str| v.parse::<f64>().map(short).unwrap_or_else(|_| v.to_string());
    for (key, _) in tables.first().map(Vec::as_slice).unwrap_or_default() {
        let vals: Vec<&str> = lookup.iter().map(|l| l.get(key.as_str()).copied().unwrap_or("-")).collect();
        let _ = writeln!(md, "| {key} | {} |", vals.iter().map(|v| cell(v)).collect::<Vec<_>>().join(" | "));
        let cells: Vec<&str> = vals.iter().map(|v| if *v == "-" { "" } else { v }).collect();
        let _ = writeln!(csv, "{},{}", q(key), cells.join(","));
    }
    Comparison { markdown: md, csv }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_follow_the_first_run_and_missing_metrics_show_as_dashes() {
        let a = serde_json::json!({"x": 0.000123456, "v": [1.5, 2], "flag": true, "s": "skip"});
        let b = serde_json::json!({"x": 12345.678, "extra": 1});
        let c = compare(&[
            Column { heading: "a (duration)".into(), summary: &a },
            Column { heading: "b \"q\"".into(), summary: &b },
        ]);
        let md: Vec<&str> = c.markdown.lines().collect();
        assert_eq!(md[0], "| metric | a (duration) | b \"q\" |");
        assert_eq!(md[1], "|---|---|---|");
        // serde_json keeps object fields sorted: flag, s (skipped), v, x
        assert_eq!(
            &md[2..],
            ["| flag | true | - |", "| v[0] | 1.500 | - |", "| v[1] | 2.000 | - |", "| x | 1.235e-4 | 12346 |"]
        );
        let csv: Vec<&str> = c.csv.lines().collect();
        assert_eq!(csv[0], "metric,\"a (duration)\",\"b 'q'\"");
        assert_eq!(&csv[1..], ["\"flag\",true,", "\"v[0]\",1.5,", "\"v[1]\",2,", "\"x\",0.000123456,12345.678"]);
    }
}
