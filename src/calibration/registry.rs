//! A registry: a directory a team shares (a network drive, a git checkout)
//! holding `NAME/vNNNN.json` calibration files, never overwritten, and
//! `NAME/index.json` listing them. Publishing takes `NAME/.lock` (created
//! exclusively) so two publishes at once get two versions.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime};

use serde::{Deserialize, Serialize};

use super::{Calibration, CalibrationError, invalid};
use crate::io::IoError;

/// `format` of `index.json`.
pub const INDEX_FORMAT: &str = "skincal.calibration-index";
/// How long a publish waits for another to release the lock.
const LOCK_WAIT: Duration = Duration::from_secs(30);
/// A lock older than this is left over from a crashed publish and is removed.
const STALE_LOCK: Duration = Duration::from_secs(600);

/// One published version.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IndexEntry {
    pub version: u32,
    pub file: String,
    pub created: String,
    pub checksum: String,
    pub method: String,
    /// Cross-validated RMSE of the selected method over both layers (CMYK 0..1).
    pub loo_rmse: f64,
    pub note: Option<String>,
}

/// `NAME/index.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Index {
    pub format: String,
    pub name: String,
    pub versions: Vec<IndexEntry>,
}

/// Names: 1..=64 characters of `A-Z a-z 0-9 . _ -`, starting with a letter
/// or digit (so no path separators, no `..`, nothing hidden).
pub fn validate_name(name: &str) -> Result<(), CalibrationError> {
    let ok_chars = name
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-'));
    let first_ok = name
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_alphanumeric());
    if name.is_empty() || name.len() > 64 || !ok_chars || !first_ok || name.contains("..") {
        return Err(invalid(format!(
            "'{name}' is not a valid calibration name: use 1-64 letters, digits, '.', '_' or '-', starting with a letter or digit (e.g. ujf-clear-2026-12)"
        )));
    }
    Ok(())
}

fn version_file(version: u32) -> String {
    format!("v{version:04}.json")
}

fn parse_version_file(name: &str) -> Option<u32> {
    name.strip_prefix('v')?.strip_suffix(".json")?.parse().ok()
}

fn write_err(path: &Path) -> impl Fn(std::io::Error) -> CalibrationError + '_ {
    move |source| {
        CalibrationError::Io(IoError::Write {
            path: path.to_path_buf(),
            source,
        })
    }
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

/// Held while publishing; removes the lock file when dropped.
struct Lock(PathBuf);

impl Lock {
    fn acquire(path: PathBuf) -> Result<Self, CalibrationError> {
        let started = Instant::now();
        loop {
            match fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    let _ = writeln!(f, "pid {}", std::process::id());
                    return Ok(Lock(path));
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let age = fs::metadata(&path)
                        .and_then(|m| m.modified())
                        .ok()
                        .and_then(|t| SystemTime::now().duration_since(t).ok());
                    if age.is_some_and(|a| a > STALE_LOCK) {
                        let _ = fs::remove_file(&path);
                        continue;
                    }
                    if started.elapsed() > LOCK_WAIT {
                        return Err(invalid(format!(
                            "'{}' is held by another publish for over {} s: if none is running, delete the file",
                            path.display(),
                            LOCK_WAIT.as_secs()
                        )));
                    }
                    std::thread::sleep(Duration::from_millis(20));
                }
                Err(e) => return Err(write_err(&path)(e)),
            }
        }
    }
}

impl Drop for Lock {
    fn drop(&mut self) {
        let _ = fs::remove_file(&self.0);
    }
}

/// Reads `NAME/index.json` (an empty index when absent).
pub fn read_index(dir: &Path, name: &str) -> Result<Index, CalibrationError> {
    let path = dir.join("index.json");
    if !path.exists() {
        return Ok(Index {
            format: INDEX_FORMAT.into(),
            name: name.into(),
            versions: Vec::new(),
        });
    }
    let text = crate::io::read_text(&path)?;
    serde_json::from_str(&text)
        .map_err(|e| invalid(format!("{}: not a calibration index ({e})", path.display())))
}

/// Publishes `calibration` as the next version of `name`: assigns the
/// version, seals the checksum, writes `vNNNN.json` (never over an existing
/// file) and the updated `index.json`. Returns the file written.
pub fn publish(
    registry: &Path,
    name: &str,
    mut calibration: Calibration,
) -> Result<(PathBuf, Calibration), CalibrationError> {
    validate_name(name)?;
    let dir = registry.join(name);
    fs::create_dir_all(&dir).map_err(write_err(&dir))?;
    let _lock = Lock::acquire(dir.join(".lock"))?;
    let next = versions(&dir)?.last().copied().unwrap_or(0) + 1;
    calibration.calibration = name.to_string();
    calibration.version = next;
    calibration.created = crate::io::utc_timestamp();
    let bytes = calibration.seal();
    let file = dir.join(version_file(next));
    let temp = dir.join(format!(
        ".{}.tmp-{}",
        version_file(next),
        std::process::id()
    ));
    let written = (|| {
        let mut f = fs::File::create(&temp)?;
        f.write_all(&bytes)?;
        f.sync_all()?;
        // A hard link fails if the target exists: a version is never overwritten.
        fs::hard_link(&temp, &file)
    })();
    let _ = fs::remove_file(&temp);
    written.map_err(write_err(&file))?;

    let mut index = match read_index(&dir, name) {
        Ok(i) => i,
        Err(e) => {
            let _ = fs::remove_file(&file);
            return Err(e);
        }
    };
    let rmse = calibration
        .validation
        .methods
        .iter()
        .find(|m| m.method == calibration.selected_method)
        .map_or(f64::NAN, |m| m.both.rmse);
    index.versions.push(IndexEntry {
        version: next,
        file: version_file(next),
        created: calibration.created.clone(),
        checksum: calibration.checksum.clone(),
        method: calibration.selected_method.to_string(),
        loo_rmse: rmse,
        note: calibration.note.clone(),
    });
    let index_bytes = serde_json::to_vec_pretty(&index).expect("an index serialises");
    if let Err(e) = crate::io::write_atomic(&dir.join("index.json"), &index_bytes) {
        let _ = fs::remove_file(&file);
        return Err(e.into());
    }
    Ok((file, calibration))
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

/// Names in a registry, sorted.
pub fn names(registry: &Path) -> Result<Vec<String>, CalibrationError> {
    let entries = fs::read_dir(registry).map_err(|source| {
        CalibrationError::Io(IoError::Read {
            path: registry.to_path_buf(),
            source,
        })
    })?;
    let mut n: Vec<String> = entries
        .filter_map(|e| e.ok())
        .filter(|e| e.path().is_dir())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| validate_name(n).is_ok())
        .collect();
    n.sort();
    Ok(n)
}

/// Every problem found in a calibration file, a name directory or a whole
/// registry (empty when all is well).
pub fn verify(path: &Path) -> Vec<String> {
    if path.is_file() {
        return match Calibration::load(path) {
            Ok(_) => Vec::new(),
            Err(e) => vec![e.to_string()],
        };
    }
    if !path.is_dir() {
        return vec![format!(
            "'{}' is neither a calibration file nor a directory",
            path.display()
        )];
    }
    if path.join("index.json").is_file() || versions(path).is_ok_and(|v| !v.is_empty()) {
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        return verify_name_dir(path, &name);
    }
    match names(path) {
        Ok(names) if names.is_empty() => {
            vec![format!("'{}' holds no calibrations", path.display())]
        }
        Ok(names) => names
            .iter()
            .flat_map(|n| verify_name_dir(&path.join(n), n))
            .collect(),
        Err(e) => vec![e.to_string()],
    }
}

fn verify_name_dir(dir: &Path, name: &str) -> Vec<String> {
    let mut problems = Vec::new();
    let present = match versions(dir) {
        Ok(v) => v,
        Err(e) => return vec![e.to_string()],
    };
    let index = match read_index(dir, name) {
        Ok(i) => Some(i),
        Err(e) => {
            problems.push(e.to_string());
            None
        }
    };
    if !dir.join("index.json").is_file() {
        problems.push(format!("{}: index.json is missing", dir.display()));
    }
    for (i, &v) in present.iter().enumerate() {
        if v != i as u32 + 1 {
            problems.push(format!(
                "{name}: versions are not 1..{} without gaps (found v{v})",
                present.len()
            ));
            break;
        }
    }
    for &v in &present {
        let file = dir.join(version_file(v));
        match Calibration::load(&file) {
            Ok(c) => {
                if c.calibration != name || c.version != v {
                    problems.push(format!(
                        "{}: says it is {} but is filed as {name}@{v}",
                        file.display(),
                        c.id()
                    ));
                }
                if let Some(index) = &index {
                    match index.versions.iter().find(|e| e.version == v) {
                        None => problems.push(format!("{name}@{v}: not listed in index.json")),
                        Some(e) if e.checksum != c.checksum => problems.push(format!(
                            "{name}@{v}: index.json lists checksum {:.12}…, the file has {:.12}…",
                            e.checksum, c.checksum
                        )),
                        Some(e) if e.method != c.selected_method.as_str() => {
                            problems.push(format!(
                                "{name}@{v}: index.json lists method {}, the file selects {}",
                                e.method, c.selected_method
                            ))
                        }
                        Some(_) => {}
                    }
                }
            }
            Err(e) => problems.push(e.to_string()),
        }
    }
    if let Some(index) = &index {
        for e in &index.versions {
            if !present.contains(&e.version) {
                problems.push(format!(
                    "{name}@{}: listed in index.json but {} is missing",
                    e.version, e.file
                ));
            }
        }
    }
    problems
}
