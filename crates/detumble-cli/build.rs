//! Build script: records the commit the program is built from as `DETUMBLE_GIT_COMMIT` (written
//! to every run's `manifest.json`): the environment variable of that name when set (packaged
//! builds), else `git rev-parse --short=12 HEAD`, else `unknown`.

use std::path::Path;
use std::process::Command;

/// The trimmed output of `git ARGS` in the crate's folder, if git ran and succeeded.
fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    if !out.status.success() {
        return None;
    }
    let s = String::from_utf8(out.stdout).ok()?.trim().to_string();
    (!s.is_empty()).then_some(s)
}

/// Asks cargo to rerun this script when the git file `name` (e.g. `HEAD`) changes, if it exists
/// (a missing file would rerun it on every build).
fn watch(name: &str) {
    if let Some(p) = git(&["rev-parse", "--git-path", name]) {
        if Path::new(&p).is_file() {
            println!("cargo:rerun-if-changed={p}");
        }
    }
}

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=DETUMBLE_GIT_COMMIT");
    let commit = match std::env::var("DETUMBLE_GIT_COMMIT") {
        Ok(c) if !c.trim().is_empty() => c.trim().to_string(),
        _ => {
            // rebuild when HEAD moves: HEAD itself, the branch it names, the packed refs
            watch("HEAD");
            if let Some(branch) = git(&["symbolic-ref", "-q", "HEAD"]) {
                watch(&branch);
            }
            watch("packed-refs");
            git(&["rev-parse", "--short=12", "HEAD"]).unwrap_or_else(|| "unknown".into())
        }
    };
    println!("cargo:rustc-env=DETUMBLE_GIT_COMMIT={commit}");
}
