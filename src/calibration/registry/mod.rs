//! A registry: a directory a team shares (a network drive, a git checkout)
//! holding `NAME/vNNNN.json` calibration files, never overwritten, and
//! `NAME/index.json` listing them.
//!
//! Publishing is safe against crashes, concurrency and planted links:
//! - the version file appears complete or not at all (exclusive temporary
//!   file, then a hard link that fails if the version exists);
//! - `NAME/.lock` is a kernel file lock, released when its holder dies
//!   ([`lock`]), so two publishes at once get two versions and a killed one
//!   blocks nobody;
//! - the index is reconciled with the version files under the lock
//!   ([`index::reconcile`]): an entry a killed publish did not write is added
//!   by the next publish or by `skincal verify --repair`;
//! - temporary files are created with `O_CREAT | O_EXCL | O_NOFOLLOW` in a
//!   name directory checked to be a real directory inside the registry
//!   ([`safe_fs`]), and stray ones are removed.

pub mod hold;
pub mod index;
pub mod lock;
pub mod names;
pub mod safe_fs;
mod verify;

use std::fs;
use std::path::{Path, PathBuf};
use std::time::Duration;

use super::{Calibration, CalibrationError, invalid};
use crate::io::IoError;

pub use index::{INDEX_FORMAT, Index, IndexEntry, read_index};
pub use names::validate_name;
pub use verify::{repair, verify};

/// How long a publish waits for another running publish to finish.
const LOCK_WAIT: Duration = Duration::from_secs(30);

/// `vNNNN.json`.
pub fn version_file(version: u32) -> String {
    format!("v{version:04}.json")
}

/// The version of a `vNNNN.json` name (four or more digits), if it is one.
pub fn parse_version_file(name: &str) -> Option<u32> {
    let digits = name.strip_prefix('v')?.strip_suffix(".json")?;
    if digits.len() < 4 || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    digits.parse().ok().filter(|&v| v > 0)
}

/// Versions present as files in a name directory, ascending.
pub fn versions(dir: &Path) -> Result<Vec<u32>, CalibrationError> {
    let mut v: Vec<u32> = match fs::read_dir(dir) {
        Ok(entries) => entries
            .filter_map(|e| e.ok())
            .filter_map(|e| parse_version_file(&e.file_name().to_string_lossy()))
            .collect(),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Vec::new(),
        Err(source) => {
            return Err(CalibrationError::Io(IoError::Read {
                path: dir.to_path_buf(),
                source,
            }));
        }
    };
    v.sort_unstable();
    Ok(v)
}

/// What [`publish`] did.
#[derive(Debug)]
pub struct Published {
    /// The version file written.
    pub file: PathBuf,
    /// The calibration as written (name, version, date and checksum set).
    pub calibration: Calibration,
    /// Repairs made on the way: index entries added or dropped, stray
    /// temporary files removed (empty when the registry was in order).
    pub repairs: Vec<String>,
}

/// Publishes `calibration` as the next version of `name`: assigns the
/// version, seals the checksum, writes `vNNNN.json` (never over an existing
/// file) and the updated `index.json`, repairing the index first if an
/// interrupted publish left it behind the files.
pub fn publish(
    registry: &Path,
    name: &str,
    mut calibration: Calibration,
) -> Result<Published, CalibrationError> {
    validate_name(name)?;
    // What a reader would refuse is never published.
    calibration.validate()?;
    let root = safe_fs::registry_root(registry)?;
    let dir = safe_fs::name_dir(&root, name)?;
    let _lock = lock::Lock::acquire(dir.join(".lock"), LOCK_WAIT)?;
    hold::reached("locked");
    // Under the lock no temporary file belongs to a running publish.
    let mut repairs: Vec<String> = safe_fs::remove_stray_temps(&dir)
        .into_iter()
        .map(|f| format!("{f}: stray temporary file removed"))
        .collect();
    let reconciled = index::reconcile(&dir, name, index::Depth::Unlisted)?;
    repairs.extend(reconciled.changes);
    let mut index = reconciled.index;
    hold::reached("reconciled");
    let next = versions(&dir)?.last().copied().unwrap_or(0) + 1;
    calibration.calibration = name.to_string();
    calibration.version = next;
    calibration.created = crate::io::utc_timestamp();
    let bytes = calibration.seal();
    let file = safe_fs::write_new(&dir, &version_file(next), &bytes, "version-temp-written")?;
    hold::reached("version-linked");
    index.versions.push(IndexEntry::of(&calibration));
    if let Err(e) = index::write_index(&dir, &index) {
        // The version file alone would be repaired by the next publish, but a
        // failed publish should leave nothing: take it back.
        let _ = fs::remove_file(&file);
        return Err(e);
    }
    hold::reached("indexed");
    Ok(Published {
        file,
        calibration,
        repairs,
    })
}

/// The file of `name` at `version` (the latest when `None`).
pub fn resolve(
    registry: &Path,
    name: &str,
    version: Option<u32>,
) -> Result<PathBuf, CalibrationError> {
    validate_name(name)?;
    let dir = registry.join(name);
    let present = versions(&dir)?;
    if present.is_empty() {
        return Err(invalid(format!(
            "no calibration named '{name}' in registry '{}'",
            registry.display()
        )));
    }
    let v = match version {
        Some(v) if present.contains(&v) => v,
        Some(v) => {
            return Err(invalid(format!(
                "'{name}' has no version {v} (published: {})",
                present
                    .iter()
                    .map(|v| v.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
        None => *present.last().expect("not empty"),
    };
    Ok(dir.join(version_file(v)))
}

/// Names in a registry, sorted (real directories with a valid name only).
pub fn names(registry: &Path) -> Result<Vec<String>, CalibrationError> {
    let entries = fs::read_dir(registry).map_err(|source| {
        CalibrationError::Io(IoError::Read {
            path: registry.to_path_buf(),
            source,
        })
    })?;
    let mut n: Vec<String> = entries
        .filter_map(|e| e.ok())
        .filter(|e| e.file_type().is_ok_and(|t| t.is_dir()))
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| validate_name(n).is_ok())
        .collect();
    n.sort();
    Ok(n)
}
