//! `detumble compare`: the metrics of two or more runs side by side (`detumble::report::compare`).

use crate::dynamics_cmd::write_stdout;
use crate::sim_cmd::read_text;
use anyhow::{Context, Result};
use clap::Args;
use detumble::files::OutDir;
use detumble::report::compare::{compare, Column};
use std::path::PathBuf;

/// Arguments of `detumble compare`.
#[derive(Args, Debug)]
pub struct CompareArgs {
    /// Two or more run folders (as written by `detumble run` or `paper`) or `summary.json` files.
    #[arg(required = true, num_args = 2..)]
    runs: Vec<PathBuf>,
    /// Also write `compare.md` and `compare.csv` into this folder.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Runs `detumble compare`: the metrics of two or more runs side by side (units and
/// definitions: `detumble::sim::metrics::Summary`), as Markdown on stdout and, with `--out`,
/// as `compare.md` and `compare.csv`.
pub fn run_compare(args: CompareArgs) -> Result<()> {
    let mut runs: Vec<(String, serde_json::Value)> = Vec::new();
    for p in &args.runs {
        let file = if p.is_dir() { p.join("summary.json") } else { p.clone() };
        let text = read_text(&file)?;
        let mut v: serde_json::Value =
            serde_json::from_str(&text).with_context(|| format!("{}: not a JSON run summary", file.display()))?;
        let name = v.get("name").and_then(|n| n.as_str()).unwrap_or("run").to_string();
        let status = v.get("status").and_then(|n| n.as_str()).unwrap_or("?").to_string();
        let summary = v
            .get_mut("summary")
            .map(serde_json::Value::take)
            .with_context(|| format!("{}: no \"summary\" field (not written by detumble?)", file.display()))?;
        runs.push((format!("{name} ({status})"), summary));
    }
    let columns: Vec<Column> = runs.iter().map(|(h, s)| Column { heading: h.clone(), summary: s }).collect();
    let c = compare(&columns);
    write_stdout(&c.markdown)?;
    if let Some(out) = &args.out {
        let out = OutDir::create(out)?;
        out.write("compare.md", c.markdown.as_bytes())?;
        out.write("compare.csv", c.csv.as_bytes())?;
    }
    Ok(())
}
