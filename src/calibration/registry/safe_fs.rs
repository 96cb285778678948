//! File operations for a directory other people can write to: nothing here
//! follows a symbolic link it did not expect, and nothing is overwritten
//! that must not be.
//!
//! Written by hand because no maintained crate combines the three things a
//! shared registry needs: exclusive, non-following creation (`O_CREAT |
//! O_EXCL | O_NOFOLLOW`), link-not-rename publication of files that must
//! never be replaced, and a containment check of the directory written to.

use std::fs::{self, File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use super::super::{CalibrationError, invalid};
use crate::io::IoError;

/// Marks the registry's temporary files: `.FILE.tmp-PID-N`.
pub const TEMP_MARK: &str = ".tmp-";

fn write_err(path: &Path, source: std::io::Error) -> CalibrationError {
    CalibrationError::Io(IoError::Write {
        path: path.to_path_buf(),
        source,
    })
}

/// The registry directory, created if absent and resolved to its real path
/// (a registry reached through a link the user named is that link's target;
/// everything below it is checked).
pub fn registry_root(registry: &Path) -> Result<PathBuf, CalibrationError> {
    fs::create_dir_all(registry).map_err(|e| write_err(registry, e))?;
    let root = fs::canonicalize(registry).map_err(|e| write_err(registry, e))?;
    if !root.is_dir() {
        return Err(invalid(format!(
            "registry '{}' is not a directory",
            registry.display()
        )));
    }
    Ok(root)
}

/// `root/name` as a real directory directly inside `root`: created when
/// absent, refused when it is a symbolic link or anything but a directory
/// (a planted link would send the calibration somewhere else).
pub fn name_dir(root: &Path, name: &str) -> Result<PathBuf, CalibrationError> {
    let dir = root.join(name);
    match fs::create_dir(&dir) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
        Err(e) => return Err(write_err(&dir, e)),
    }
    check_real_dir(root, &dir)?;
    Ok(dir)
}

/// Refuses `dir` unless it is a directory (not a link) whose real parent is `root`.
pub fn check_real_dir(root: &Path, dir: &Path) -> Result<(), CalibrationError> {
    let meta = fs::symlink_metadata(dir).map_err(|e| write_err(dir, e))?;
    if meta.file_type().is_symlink() || !meta.is_dir() {
        return Err(invalid(format!(
            "'{}' is not a plain directory (a symbolic link or a file): refusing to write through it; remove it or move it aside",
            dir.display()
        )));
    }
    let real = fs::canonicalize(dir).map_err(|e| write_err(dir, e))?;
    if real.parent() != Some(root) {
        return Err(invalid(format!(
            "'{}' resolves to '{}', outside the registry '{}'",
            dir.display(),
            real.display(),
            root.display()
        )));
    }
    Ok(())
}

/// Opens `path` for writing only if it does not exist yet, and never through
/// a symbolic link (`O_CREAT | O_EXCL`, plus `O_NOFOLLOW` on Unix).
pub fn create_exclusive(path: &Path) -> std::io::Result<File> {
    let mut options = OpenOptions::new();
    options.write(true).create_new(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NOFOLLOW).mode(0o644);
    }
    options.open(path)
}

/// Opens (creating when absent) `path` for reading and writing, never
/// through a symbolic link.
pub fn open_no_follow(path: &Path) -> std::io::Result<File> {
    let mut options = OpenOptions::new();
    options.read(true).write(true).create(true).truncate(false);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NOFOLLOW).mode(0o644);
    }
    options.open(path)
}

/// A fresh temporary file beside `target`, created exclusively, with its path.
fn temp_beside(dir: &Path, target: &str) -> std::io::Result<(PathBuf, File)> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    loop {
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.subsec_nanos());
        let path = dir.join(format!(
            ".{target}{TEMP_MARK}{}-{nanos}{n}",
            std::process::id()
        ));
        match create_exclusive(&path) {
            Ok(f) => return Ok((path, f)),
            // Someone else's file (or a planted link) of that name: pick another.
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        }
    }
}

fn write_temp(dir: &Path, target: &str, bytes: &[u8]) -> std::io::Result<PathBuf> {
    let (temp, mut f) = temp_beside(dir, target)?;
    let written = f.write_all(bytes).and_then(|()| f.sync_all());
    if let Err(e) = written {
        let _ = fs::remove_file(&temp);
        return Err(e);
    }
    Ok(temp)
}

/// Writes `dir/name` as a new file: fails (and writes nothing) if `name`
/// exists in any form, a planted link included. The file appears complete
/// or not at all (written under a temporary name, then hard-linked).
/// `hold` names the [`super::hold`] point between the two.
pub fn write_new(
    dir: &Path,
    name: &str,
    bytes: &[u8],
    hold: &str,
) -> Result<PathBuf, CalibrationError> {
    let target = dir.join(name);
    let temp = write_temp(dir, name, bytes).map_err(|e| write_err(&target, e))?;
    super::hold::reached(hold);
    // link(2) never follows or replaces an existing target.
    let linked = fs::hard_link(&temp, &target);
    let _ = fs::remove_file(&temp);
    linked.map_err(|e| write_err(&target, e))?;
    sync_dir(dir);
    Ok(target)
}

/// Replaces `dir/name` atomically: readers see the old or the new content.
/// A link of that name is replaced itself (rename(2) does not follow it).
/// `hold` names the [`super::hold`] point between writing and renaming.
pub fn replace(dir: &Path, name: &str, bytes: &[u8], hold: &str) -> Result<(), CalibrationError> {
    let target = dir.join(name);
    let temp = write_temp(dir, name, bytes).map_err(|e| write_err(&target, e))?;
    super::hold::reached(hold);
    if let Err(e) = fs::rename(&temp, &target) {
        let _ = fs::remove_file(&temp);
        return Err(write_err(&target, e));
    }
    sync_dir(dir);
    Ok(())
}

/// Makes renames and links in `dir` durable (best effort: not every file
/// system lets a directory be synced).
fn sync_dir(dir: &Path) {
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

/// Removes temporary files left by interrupted publishes (call with the
/// lock held: then no temporary file belongs to a running publish). Returns
/// the names removed. A link is removed itself, never its target.
pub fn remove_stray_temps(dir: &Path) -> Vec<String> {
    let Ok(entries) = fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut removed = Vec::new();
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let is_file = entry
            .file_type()
            .is_ok_and(|t| t.is_file() || t.is_symlink());
        if is_temp_name(&name) && is_file && fs::remove_file(entry.path()).is_ok() {
            removed.push(name);
        }
    }
    removed.sort();
    removed
}

/// Whether `name` is a temporary file in a name directory: one of the
/// registry's own (`.FILE.tmp-…`) or any other hidden `.tmp` file of a
/// version or the index (`.v0005.json.tmp`, `.index.json.tmp3`: what an
/// editor or another tool leaves). None of them is ever a published file.
pub fn is_temp_name(name: &str) -> bool {
    let Some(rest) = name.strip_prefix('.') else {
        return false;
    };
    name.contains(TEMP_MARK)
        || ((rest.starts_with('v') || rest.starts_with("index")) && rest.contains(".tmp"))
}

/// Whether `path` is a symbolic link (false when it does not exist).
pub fn is_link(path: &Path) -> bool {
    fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_symlink())
}

#[cfg(all(test, unix))]
mod tests {
    use super::*;
    use std::os::unix::fs::symlink;

    #[test]
    fn exclusive_creation_never_follows_a_planted_link() {
        let dir = tempfile::tempdir().unwrap();
        let outside = dir.path().join("outside.json");
        let planted = dir.path().join(".v0002.json.tmp-1234");
        symlink(&outside, &planted).unwrap();
        let e = create_exclusive(&planted).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::AlreadyExists);
        assert!(!outside.exists(), "created through the link");
        assert!(open_no_follow(&planted).is_err());
        assert!(!outside.exists());
    }

    #[test]
    fn write_new_refuses_an_existing_name_and_replace_replaces_a_link() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let outside = d.join("outside");
        fs::write(&outside, b"keep").unwrap();
        symlink(&outside, d.join("v0001.json")).unwrap();
        assert!(write_new(d, "v0001.json", b"new", "test").is_err());
        assert_eq!(fs::read(&outside).unwrap(), b"keep");
        symlink(&outside, d.join("index.json")).unwrap();
        replace(d, "index.json", b"{}", "test").unwrap();
        assert_eq!(fs::read(&outside).unwrap(), b"keep");
        assert_eq!(fs::read(d.join("index.json")).unwrap(), b"{}");
        assert!(!is_link(&d.join("index.json")));
        let left: Vec<String> = remove_stray_temps(d);
        assert!(left.is_empty(), "temporaries left: {left:?}");
    }

    #[test]
    fn every_hidden_tmp_file_of_a_version_or_the_index_is_a_temporary() {
        for name in [
            ".v0002.json.tmp-1234-5",
            ".v0005.json.tmp",
            ".v0005.json.tmp3",
            ".index.json.tmp",
            ".index.json.tmp-1-2",
        ] {
            assert!(is_temp_name(name), "{name}");
        }
        for name in [
            ".lock",
            "v0005.json",
            "index.json",
            "v0005.json.tmp",
            ".vimrc",
        ] {
            assert!(!is_temp_name(name), "{name}");
        }
        let dir = tempfile::tempdir().unwrap();
        fs::write(dir.path().join(".v0005.json.tmp"), b"{}").unwrap();
        fs::write(dir.path().join(".lock"), b"").unwrap();
        assert_eq!(remove_stray_temps(dir.path()), [".v0005.json.tmp"]);
        assert!(dir.path().join(".lock").exists());
    }

    #[test]
    fn a_linked_name_directory_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let root = fs::canonicalize(dir.path()).unwrap();
        let elsewhere = tempfile::tempdir().unwrap();
        symlink(elsewhere.path(), root.join("evil")).unwrap();
        let e = name_dir(&root, "evil").unwrap_err().to_string();
        assert!(e.contains("not a plain directory"), "{e}");
        assert!(name_dir(&root, "good").is_ok());
    }
}
