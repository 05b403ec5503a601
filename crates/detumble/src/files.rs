//! Writing outputs safely: every file detumble writes lies inside the output folder the user
//! named (`--out`), run folders are one path component from a safe alphabet, files are written
//! through a temporary name and renamed into place (a symlink at the destination is replaced,
//! never followed), and a folder is only ever removed after it was verified to be detumble's.
//!
//! The rules (see `docs/scenarios.md`, "Output folders"):
//! * a run name is 1 to [`MAX_NAME_LEN`] characters of `A-Z a-z 0-9 - _ .`, not `.` or `..`,
//!   not starting with `.` and not ending in `.partial` (the suffix of a run in progress);
//! * a run folder `OUT/NAME` (and `OUT/NAME.partial`) is replaced only when it is a real
//!   directory (not a symlink) holding detumble's marker file [`MARKER`]; anything else there is
//!   refused with an error naming the path, and nothing is deleted;
//! * a file is written only where no directory and no symlink to a directory is in the way.

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// Longest accepted run name \[characters\].
pub const MAX_NAME_LEN: usize = 100;

/// Marker file that every run folder detumble creates carries (its content names detumble).
pub const MARKER: &str = ".detumble-run";

const MARKER_TEXT: &str = "This folder was created by detumble; detumble may replace it.\n";

/// The error for an output path: `path` names the file or folder, `reason` what is wrong.
pub fn io_error(path: &Path, reason: impl std::fmt::Display) -> Error {
    Error::Io { path: path.display().to_string(), reason: reason.to_string() }
}

/// Checks a run name (`field` names where it came from, e.g. `name`): one path component of
/// the safe alphabet, so that `OUT/NAME` can never leave `OUT`.
pub fn check_run_name(field: &str, name: &str) -> Result<()> {
    let bad = |reason: String| Error::InvalidParameter { field: field.into(), reason };
    if name.is_empty() {
        return Err(bad("must not be empty".into()));
    }
    if name.chars().count() > MAX_NAME_LEN {
        return Err(bad(format!("must be at most {MAX_NAME_LEN} characters, got {}", name.chars().count())));
    }
    if let Some(c) = name.chars().find(|c| !(c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))) {
        return Err(bad(format!(
            "{c:?} is not allowed: a run name is one folder name of letters, digits, '-', '_' and '.' \
             (it becomes the folder OUT/NAME)"
        )));
    }
    if name.starts_with('.') {
        return Err(bad(format!("must not start with '.', got {name:?}")));
    }
    if name.ends_with(".partial") {
        return Err(bad(format!("must not end in '.partial' (the suffix of a run in progress), got {name:?}")));
    }
    Ok(())
}

/// An output folder that exists, resolved through symlinks (`--out`).
#[derive(Clone, Debug)]
pub struct OutDir {
    root: PathBuf,
    shown: PathBuf,
}

/// Whether `path` exists without following a final symlink.
fn lexists(path: &Path) -> bool {
    std::fs::symlink_metadata(path).is_ok()
}

/// Whether `dir` is a real directory (not a symlink) that holds detumble's marker file, or a
/// run folder of an earlier version (a `manifest.json` naming `detumble_version`).
pub fn is_detumble_folder(dir: &Path) -> bool {
    let Ok(meta) = std::fs::symlink_metadata(dir) else { return false };
    if !meta.file_type().is_dir() {
        return false;
    }
    let regular = |p: &Path| std::fs::symlink_metadata(p).map(|m| m.file_type().is_file()).unwrap_or(false);
    let marker = dir.join(MARKER);
    if regular(&marker) {
        return std::fs::read_to_string(&marker).map(|s| s.contains("detumble")).unwrap_or(false);
    }
    let manifest = dir.join("manifest.json");
    regular(&manifest)
        && std::fs::read_to_string(&manifest)
            .ok()
            .and_then(|s| serde_json::from_str::<serde_json::Value>(&s).ok())
            .is_some_and(|v| v.get("detumble_version").is_some_and(|x| x.is_string()))
}

impl OutDir {
    /// Creates `path` (and its parents) if needed and resolves it. Errors name the path.
    pub fn create(path: &Path) -> Result<OutDir> {
        if path.as_os_str().is_empty() {
            return Err(io_error(path, "the output folder must not be empty"));
        }
        std::fs::create_dir_all(path).map_err(|e| io_error(path, format!("cannot create the output folder: {e}")))?;
        let root = std::fs::canonicalize(path).map_err(|e| io_error(path, e))?;
        if !root.is_dir() {
            return Err(io_error(path, "is not a folder"));
        }
        Ok(OutDir { root, shown: path.to_path_buf() })
    }

    /// The resolved folder.
    pub fn path(&self) -> &Path {
        &self.root
    }

    /// The folder as the user named it (for messages).
    pub fn shown(&self) -> &Path {
        &self.shown
    }

    /// `OUT/name` for a checked single component `name` (the file name is checked too).
    fn child(&self, name: &str) -> Result<PathBuf> {
        let p = Path::new(name);
        let mut comps = p.components();
        match (comps.next(), comps.next()) {
            (Some(std::path::Component::Normal(_)), None) => Ok(self.root.join(p)),
            _ => Err(io_error(&self.shown.join(name), "a file or folder name must be a single path component")),
        }
    }

    /// Checks that a run folder `OUT/NAME` could be written (before a run starts, so that no
    /// work is lost at the end): nothing is there, or a folder detumble made.
    pub fn check_run_destination(&self, name: &str) -> Result<()> {
        check_run_name("name", name)?;
        for p in [self.child(name)?, self.child(&format!("{name}.partial"))?] {
            if lexists(&p) && !is_detumble_folder(&p) {
                return Err(io_error(
                    &p,
                    "exists and was not made by detumble (no marker file); it is left alone: \
                     move it away or choose another --out or name",
                ));
            }
        }
        Ok(())
    }

    /// Starts a run folder: `OUT/NAME.partial/`, created fresh with detumble's marker (a
    /// leftover partial folder of detumble's is replaced; anything else there is refused).
    pub fn start_run(&self, name: &str) -> Result<RunFolder> {
        self.check_run_destination(name)?;
        let partial = self.child(&format!("{name}.partial"))?;
        if lexists(&partial) {
            remove_detumble_folder(&partial)?;
        }
        std::fs::create_dir(&partial).map_err(|e| io_error(&partial, format!("cannot create the run folder: {e}")))?;
        let resolved = std::fs::canonicalize(&partial).map_err(|e| io_error(&partial, e))?;
        if resolved.parent() != Some(self.root.as_path()) {
            return Err(io_error(&partial, "resolves outside the output folder"));
        }
        write_file(&partial, MARKER, MARKER_TEXT.as_bytes())?;
        Ok(RunFolder { partial, final_dir: self.child(name)? })
    }

    /// Writes `OUT/file` (a single component) through a temporary file and a rename.
    pub fn write(&self, file: &str, bytes: &[u8]) -> Result<PathBuf> {
        self.child(file)?;
        write_file(&self.root, file, bytes)
    }
}

/// Removes a folder that [`is_detumble_folder`] verified; anything else is an error.
fn remove_detumble_folder(dir: &Path) -> Result<()> {
    if !is_detumble_folder(dir) {
        return Err(io_error(dir, "exists and was not made by detumble (no marker file); it is left alone"));
    }
    // std's remove_dir_all does not follow symlinks inside the folder
    std::fs::remove_dir_all(dir).map_err(|e| io_error(dir, format!("cannot replace the earlier run: {e}")))
}

/// A run folder being written (`OUT/NAME.partial/`), renamed to `OUT/NAME/` by [`RunFolder::finish`].
#[derive(Debug)]
pub struct RunFolder {
    partial: PathBuf,
    final_dir: PathBuf,
}

impl RunFolder {
    /// The folder being written.
    pub fn path(&self) -> &Path {
        &self.partial
    }

    /// Where the run will be once finished.
    pub fn final_path(&self) -> &Path {
        &self.final_dir
    }

    /// Renames the partial folder to its final name, replacing an earlier run folder only if it
    /// is detumble's. On error the partial folder (and everything computed) stays in place.
    pub fn finish(self) -> Result<PathBuf> {
        if lexists(&self.final_dir) {
            remove_detumble_folder(&self.final_dir).map_err(|e| {
                io_error(&self.final_dir, format!("{e}; the finished run is kept in {}", self.partial.display()))
            })?;
        }
        std::fs::rename(&self.partial, &self.final_dir).map_err(|e| {
            io_error(&self.final_dir, format!("{e}; the finished run is kept in {}", self.partial.display()))
        })?;
        Ok(self.final_dir)
    }
}

static TMP_COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// A fresh temporary path in `dir` for writing `file` (hidden, unique to this process; it
/// keeps `file`'s extension, which some encoders go by).
pub fn temp_path(dir: &Path, file: &str) -> PathBuf {
    let n = TMP_COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    dir.join(format!(".tmp-{}-{n}-{file}", std::process::id()))
}

/// Moves a finished temporary file onto `dir/file`: a regular file or a symlink there is
/// replaced (the link itself, never what it points to); a folder there is refused.
pub fn rename_into_place(tmp: &Path, dir: &Path, file: &str) -> Result<PathBuf> {
    let dest = dir.join(file);
    if let Ok(meta) = std::fs::symlink_metadata(&dest) {
        if meta.file_type().is_dir() {
            let _ = std::fs::remove_file(tmp);
            return Err(io_error(&dest, "is a folder; refusing to replace it with a file"));
        }
    }
    std::fs::rename(tmp, &dest).map_err(|e| {
        let _ = std::fs::remove_file(tmp);
        io_error(&dest, e)
    })?;
    Ok(dest)
}

/// Writes `dir/file` through a temporary file in `dir` and a rename (see [`rename_into_place`]).
pub fn write_file(dir: &Path, file: &str, bytes: &[u8]) -> Result<PathBuf> {
    let tmp = temp_path(dir, file);
    std::fs::write(&tmp, bytes).map_err(|e| io_error(&dir.join(file), e))?;
    rename_into_place(&tmp, dir, file)
}

/// Writes a file the user named on the command line (e.g. `--urdf OUT.urdf`): its folder must
/// exist; a folder at `path` is refused; a symlink there is replaced, not followed.
pub fn write_user_file(path: &Path, bytes: &[u8]) -> Result<PathBuf> {
    let file = path
        .file_name()
        .and_then(|f| f.to_str())
        .ok_or_else(|| io_error(path, "must name a file (with a UTF-8 file name)"))?;
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !parent.is_dir() {
        return Err(io_error(path, "its folder does not exist"));
    }
    write_file(parent, file, bytes)
}
