//! The crate's architecture rules, checked on its sources:
//! - modules are declared in `lib.rs` in pipeline order, and a module uses only modules declared
//!   before it (`crate::later` in an earlier module is an upward import);
//! - no source file is over 600 lines, and `sim/mod.rs` (the simulation's front) at most 400.

use std::path::{Path, PathBuf};

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// The top-level modules in the order `lib.rs` declares them.
fn module_order() -> Vec<String> {
    let lib = std::fs::read_to_string(src().join("lib.rs")).unwrap();
    lib.lines()
        .filter_map(|l| l.trim().strip_prefix("pub mod ").or_else(|| l.trim().strip_prefix("mod ")))
        .filter_map(|rest| rest.strip_suffix(';'))
        .map(str::to_string)
        .collect()
}

/// Every `.rs` file under `path` (a file or a folder).
fn rust_files(path: &Path, out: &mut Vec<PathBuf>) {
    if path.is_dir() {
        let mut entries: Vec<_> = std::fs::read_dir(path).unwrap().map(|e| e.unwrap().path()).collect();
        entries.sort();
        for p in entries {
            rust_files(&p, out);
        }
    } else if path.extension().is_some_and(|e| e == "rs") {
        out.push(path.to_path_buf());
    }
}

/// The files of top-level module `m`: `src/m.rs` and everything under `src/m/`.
fn module_files(m: &str) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for p in [src().join(format!("{m}.rs")), src().join(m)] {
        if p.exists() {
            rust_files(&p, &mut out);
        }
    }
    out
}

/// Whether `text` names `crate::name` as a path (not a longer identifier that starts with it),
/// outside line comments.
fn uses(text: &str, name: &str) -> bool {
    let pat = format!("crate::{name}");
    text.lines().filter(|l| !l.trim_start().starts_with("//")).any(|l| {
        l.match_indices(&pat).any(|(i, _)| {
            let next = l[i + pat.len()..].chars().next();
            !next.is_some_and(|c| c.is_alphanumeric() || c == '_')
        })
    })
}

#[test]
fn no_module_uses_one_declared_after_it() {
    let order = module_order();
    assert!(order.len() >= 10, "lib.rs declares {order:?}");
    let mut violations = Vec::new();
    for (i, m) in order.iter().enumerate() {
        for f in module_files(m) {
            let text = std::fs::read_to_string(&f).unwrap();
            for later in &order[i + 1..] {
                if uses(&text, later) {
                    violations.push(format!("{} (module {m}) uses crate::{later}", f.display()));
                }
            }
        }
    }
    assert!(violations.is_empty(), "upward imports:\n{}", violations.join("\n"));
}

#[test]
fn the_checker_sees_an_upward_import() {
    // the detector itself: a path use is found, a longer identifier and a comment are not
    assert!(uses("use crate::sim::Scenario;", "sim"));
    assert!(uses("    let x = crate::sim::f();", "sim"));
    assert!(!uses("use crate::simple::X;", "sim"));
    assert!(!uses("// see crate::sim", "sim"));
}

#[test]
fn source_files_stay_small() {
    let mut files = Vec::new();
    rust_files(&src(), &mut files);
    assert!(files.len() > 20);
    let mut long = Vec::new();
    for f in &files {
        let n = std::fs::read_to_string(f).unwrap().lines().count();
        let limit = if f.ends_with("sim/mod.rs") { 400 } else { 600 };
        if n > limit {
            long.push(format!("{}: {n} lines (limit {limit})", f.display()));
        }
    }
    assert!(long.is_empty(), "files over their limit:\n{}", long.join("\n"));
}
