//! Outputs stay inside `--out`, and nothing detumble did not create is deleted or written
//! through (issue 10, defect 1).
//!
//! Every test works in its own temporary directory `T` (removed by `tempfile` when the test
//! ends) and puts a sentinel folder `T/sentinel` (a file inside, known content) outside the
//! output folder `T/out`; each hostile input is tried, and afterwards the sentinel must hold
//! exactly what it held before, and nothing may have appeared beside it in `T`. No test aims at
//! a path outside `T`: absolute names are built from `T`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A short run: the smallest duration with records (build + IK + 20 steps).
const SHORT: [&str; 4] = ["--set", "duration=0.02", "--no-plots", "--out"];

struct Sandbox {
    dir: tempfile::TempDir,
}

impl Sandbox {
    fn new() -> Self {
        let s = Sandbox { dir: tempfile::tempdir().expect("temporary directory") };
        std::fs::create_dir(s.sentinel()).unwrap();
        std::fs::write(s.sentinel().join("keep.txt"), "precious").unwrap();
        std::fs::create_dir(s.path().join("out")).unwrap();
        s
    }
    fn path(&self) -> &Path {
        self.dir.path()
    }
    fn sentinel(&self) -> PathBuf {
        self.path().join("sentinel")
    }
    fn out(&self) -> PathBuf {
        self.path().join("out")
    }
    fn run(&self, args: &[&str]) -> Output {
        Command::new(env!("CARGO_BIN_EXE_detumble")).args(args).current_dir(self.out()).output().expect("run detumble")
    }
    /// Everything under the sandbox except `out/`, with file contents (symlinks as their target).
    fn outside_out(&self) -> Vec<(PathBuf, String)> {
        fn walk(root: &Path, p: &Path, skip: &Path, acc: &mut Vec<(PathBuf, String)>) {
            let mut entries: Vec<_> = std::fs::read_dir(p).unwrap().map(|e| e.unwrap().path()).collect();
            entries.sort();
            for e in entries {
                if e == skip {
                    continue;
                }
                let meta = std::fs::symlink_metadata(&e).unwrap();
                let rel = e.strip_prefix(root).unwrap().to_path_buf();
                if meta.file_type().is_symlink() {
                    acc.push((rel, format!("-> {}", std::fs::read_link(&e).unwrap().display())));
                } else if meta.is_dir() {
                    acc.push((rel, "dir".into()));
                    walk(root, &e, skip, acc);
                } else {
                    acc.push((rel, std::fs::read_to_string(&e).unwrap_or_default()));
                }
            }
        }
        let mut acc = Vec::new();
        walk(self.path(), self.path(), &self.out(), &mut acc);
        acc
    }
    fn assert_sentinel_untouched(&self, before: &[(PathBuf, String)], what: &str) {
        assert_eq!(self.outside_out(), before, "{what}: something outside --out changed");
        assert_eq!(std::fs::read_to_string(self.sentinel().join("keep.txt")).unwrap(), "precious", "{what}");
    }
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn hostile_names_are_refused_and_nothing_outside_out_changes() {
    let sb = Sandbox::new();
    let before = sb.outside_out();
    let abs = sb.sentinel().display().to_string();
    let names = [
        "\"../sentinel\"".to_string(),
        "\"../../x\"".to_string(),
        "\"x/../../sentinel\"".to_string(),
        format!("\"{abs}\""),
        format!("\"{abs}/inner\""),
        "\".\"".to_string(),
        "\"..\"".to_string(),
        "\"\"".to_string(),
        "\"a\\\\b\"".to_string(),
        "\"run.partial\"".to_string(),
        format!("\"{}\"", "n".repeat(300)),
    ];
    for n in &names {
        // from --set ...
        let set = format!("name={n}");
        let o = sb.run(&["run", "sim2_smc", "--set", &set, "--set", "duration=0.02", "--no-plots", "--out", "."]);
        assert_eq!(o.status.code(), Some(2), "--set {set}: {}", stderr(&o));
        assert!(stderr(&o).contains("name"), "--set {set}: the message names the field: {}", stderr(&o));
        // ... and from a scenario file
        let file = sb.out().join("hostile.toml");
        std::fs::write(&file, format!("name = {n}\nduration = 0.02\n")).unwrap();
        let o = sb.run(&["run", "hostile.toml", "--no-plots", "--out", "."]);
        assert_eq!(o.status.code(), Some(2), "file name = {n}: {}", stderr(&o));
        assert!(stderr(&o).contains("hostile.toml:1: name:"), "file name = {n}: located message: {}", stderr(&o));
        sb.assert_sentinel_untouched(&before, n);
    }
    // nothing was written into out/ either, but the scenario file itself
    let left: Vec<_> = std::fs::read_dir(sb.out()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(left, vec![std::ffi::OsString::from("hostile.toml")]);
}

#[test]
fn existing_folders_and_symlinks_at_the_destination_are_never_deleted_or_followed() {
    let sb = Sandbox::new();
    let before = sb.outside_out();
    let run = |name: &str| {
        let set = format!("name=\"{name}\"");
        sb.run(&["run", "sim2_smc", "--set", &set, SHORT[0], SHORT[1], SHORT[2], SHORT[3], "."])
    };
    // OUT/NAME is a symlink to the sentinel
    std::os::unix::fs::symlink(sb.sentinel(), sb.out().join("linked")).unwrap();
    let o = run("linked");
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("not made by detumble"), "{}", stderr(&o));
    assert!(std::fs::symlink_metadata(sb.out().join("linked")).unwrap().file_type().is_symlink());
    sb.assert_sentinel_untouched(&before, "NAME is a symlink");
    // OUT/NAME.partial is a symlink to the sentinel
    std::os::unix::fs::symlink(sb.sentinel(), sb.out().join("p.partial")).unwrap();
    let o = run("p");
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    sb.assert_sentinel_untouched(&before, "NAME.partial is a symlink");
    // OUT/NAME is a user's folder (no marker): refused, left as it is
    std::fs::create_dir(sb.out().join("mine")).unwrap();
    std::fs::write(sb.out().join("mine/notes.txt"), "mine").unwrap();
    let o = run("mine");
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(sb.out().join("mine/notes.txt")).unwrap(), "mine");
    // a run folder detumble made is replaced by the next run of the same name
    let o = run("ours");
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(sb.out().join("ours/.detumble-run").is_file());
    let o = run("ours");
    assert_eq!(o.status.code(), Some(0), "a run replaces its own earlier folder: {}", stderr(&o));
    // a file inside a run folder that is a symlink to the sentinel's file: replaced, not written through
    std::fs::remove_file(sb.out().join("ours/summary.json")).unwrap();
    std::os::unix::fs::symlink(sb.sentinel().join("keep.txt"), sb.out().join("ours/summary.json")).unwrap();
    let o = run("ours");
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    sb.assert_sentinel_untouched(&before, "a file of the run folder is a symlink");
}

#[test]
fn a_symlinked_out_is_resolved_and_writes_stay_inside_it() {
    let sb = Sandbox::new();
    let real = sb.out().join("real");
    std::fs::create_dir(&real).unwrap();
    std::os::unix::fs::symlink(&real, sb.out().join("link")).unwrap();
    let before = sb.outside_out();
    for name in ["\"../sentinel\"", "\"../../sentinel\""] {
        let set = format!("name={name}");
        let o = sb.run(&["run", "sim2_smc", "--set", &set, SHORT[0], SHORT[1], SHORT[2], SHORT[3], "link"]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    }
    let o = sb.run(&["run", "sim2_smc", SHORT[0], SHORT[1], SHORT[2], SHORT[3], "link"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(real.join("sim2_smc/summary.json").is_file(), "the run is inside the folder --out points to");
    sb.assert_sentinel_untouched(&before, "symlinked --out");
}

#[test]
fn paper_refuses_a_name_before_writing_anything() {
    let sb = Sandbox::new();
    let before = sb.outside_out();
    for set in ["name=\"../sentinel\"", "name=x"] {
        let o = sb.run(&["paper", "--set", set, "--no-plots", "--out", "p"]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains("`name` cannot be set"), "{}", stderr(&o));
        assert!(!sb.out().join("p").exists(), "paper wrote before failing");
    }
    sb.assert_sentinel_untouched(&before, "paper --set name");
}

#[test]
fn other_writers_replace_symlinks_instead_of_following_them() {
    let sb = Sandbox::new();
    let before = sb.outside_out();
    // compare --out: compare.md is a symlink to the sentinel's file
    let o = sb.run(&["run", "sim2_smc", SHORT[0], SHORT[1], SHORT[2], SHORT[3], "."]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    std::fs::create_dir(sb.out().join("cmp")).unwrap();
    std::os::unix::fs::symlink(sb.sentinel().join("keep.txt"), sb.out().join("cmp/compare.md")).unwrap();
    let o = sb.run(&["compare", "sim2_smc", "sim2_smc", "--out", "cmp"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(!std::fs::symlink_metadata(sb.out().join("cmp/compare.md")).unwrap().file_type().is_symlink());
    // robot --urdf onto a symlink; onto a folder (refused)
    std::os::unix::fs::symlink(sb.sentinel().join("keep.txt"), sb.out().join("robot.urdf")).unwrap();
    let o = sb.run(&["robot", "--urdf", "robot.urdf"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = sb.run(&["robot", "--urdf", "cmp"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    // envelope --out with a figure that is a symlink
    std::fs::create_dir(sb.out().join("env")).unwrap();
    std::os::unix::fs::symlink(sb.sentinel().join("keep.txt"), sb.out().join("env/tilt.csv")).unwrap();
    std::os::unix::fs::symlink(sb.sentinel().join("keep.txt"), sb.out().join("env/jump.png")).unwrap();
    let o = sb.run(&["envelope", "--out", "env"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    sb.assert_sentinel_untouched(&before, "compare, robot, envelope");
}
