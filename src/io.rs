//! Atomic file output: every file is written to a temporary sibling and renamed
//! into place, so a failed run never leaves a half-written output behind.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

/// An error while writing output files.
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    /// The output location could not be created or written.
    #[error("cannot write '{path}': {source}")]
    Write {
        /// The file or directory that failed.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// A file given as input could not be read.
    #[error("cannot read '{path}': {source}")]
    Read {
        /// The file that failed.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
}

/// A file to write: its path and its complete contents.
pub type OutputFile = (PathBuf, Vec<u8>);

/// Reads a whole text file, with the path in the error message.
pub fn read_text(path: &Path) -> Result<String, IoError> {
    fs::read_to_string(path).map_err(|source| IoError::Read {
        path: path.to_path_buf(),
        source,
    })
}

/// SHA-256 of bytes, lower-case hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::{Digest, Sha256};
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// SHA-256 of a file's contents, lower-case hex.
pub fn sha256_file(path: &Path) -> Result<String, IoError> {
    let bytes = fs::read(path).map_err(|source| IoError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(sha256_hex(&bytes))
}

/// Writes one file atomically: `path.tmp-<pid>` first, then a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), IoError> {
    write_all_atomic(&[(path.to_path_buf(), bytes.to_vec())])
}

/// Writes several files so that either all of them appear or none does.
///
/// Every file is first written and flushed under a temporary name beside its
/// destination; only when all have been written are they renamed into place.
/// On failure every temporary file, and every file this call already renamed
/// into place, is removed. Parent directories are created
/// as needed (only at this point, so a run that fails earlier creates nothing).
pub fn write_all_atomic(files: &[OutputFile]) -> Result<(), IoError> {
    let mut staged: Vec<(PathBuf, PathBuf)> = Vec::with_capacity(files.len());
    let mut renamed: Vec<PathBuf> = Vec::with_capacity(files.len());
    let result = (|| {
        for (path, bytes) in files {
            if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
                fs::create_dir_all(parent).map_err(|source| IoError::Write {
                    path: parent.to_path_buf(),
                    source,
                })?;
            }
            let tmp = temporary_sibling(path);
            let write = |tmp: &Path| -> std::io::Result<()> {
                let mut f = fs::File::create(tmp)?;
                f.write_all(bytes)?;
                f.sync_all()
            };
            staged.push((tmp.clone(), path.clone()));
            write(&tmp).map_err(|source| IoError::Write {
                path: path.clone(),
                source,
            })?;
        }
        for (tmp, path) in &staged {
            fs::rename(tmp, path).map_err(|source| IoError::Write {
                path: path.clone(),
                source,
            })?;
            renamed.push(path.clone());
        }
        Ok(())
    })();
    if result.is_err() {
        // Renames cannot be made jointly atomic; undo the ones that happened so
        // that a failed run leaves no partial set of outputs.
        for path in &renamed {
            let _ = fs::remove_file(path);
        }
        for (tmp, _) in &staged {
            let _ = fs::remove_file(tmp);
        }
    }
    result
}

/// Memory the system can give this process now (Linux `MemAvailable`), or
/// `None` where that cannot be read.
pub fn available_memory_bytes() -> Option<u64> {
    let text = fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Sections now running under [`contain_panic`].
static CONTAINED: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// Runs a dependency's decoder on untrusted bytes, turning a panic inside
/// it (also on its worker threads, which propagate to the caller) into an
/// error message. Some decoders assert on malformed input (polars' Parquet
/// reader does, on a damaged bitmap): for skincal that is a damaged file, to
/// be refused like any other.
pub fn contain_panic<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    use std::sync::atomic::Ordering;
    CONTAINED.fetch_add(1, Ordering::SeqCst);
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    CONTAINED.fetch_sub(1, Ordering::SeqCst);
    result.map_err(|payload| panic_message(payload.as_ref()))
}

/// A panic's message (its `&str` or `String` payload), clipped to 200
/// characters.
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    let what = payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "no message".into());
    crate::format::clip(&what)
}

/// Whether a [`contain_panic`] section is running (a panic hook stays
/// silent then: the panic becomes an ordinary error).
pub fn panic_is_contained() -> bool {
    CONTAINED.load(std::sync::atomic::Ordering::SeqCst) > 0
}

/// Environment variable that caps the memory skincal plans to use, MiB
/// (for shared machines and CI; the available memory caps it anyway).
pub const MEMORY_LIMIT_VAR: &str = "SKINCAL_MEMORY_LIMIT_MB";

/// The memory a command may plan to use now, bytes: what the system can
/// give (Linux `MemAvailable`), lowered by [`MEMORY_LIMIT_VAR`] when set;
/// `None` when neither is known.
pub fn memory_budget_bytes() -> Option<u64> {
    let limit = std::env::var(MEMORY_LIMIT_VAR)
        .ok()
        .and_then(|v| v.trim().parse::<u64>().ok())
        .map(|mb| mb << 20);
    match (available_memory_bytes(), limit) {
        (Some(a), Some(l)) => Some(a.min(l)),
        (a, l) => a.or(l),
    }
}

/// Refuses work whose estimated peak memory (`needed`, bytes) exceeds the
/// [`memory_budget_bytes`]: the message states both, in MiB, and `advice`
/// (what to change). Passes where no budget is known.
pub fn check_memory(what: &str, needed: u64, advice: &str) -> Result<(), String> {
    match memory_budget_bytes() {
        Some(budget) if needed > budget => Err(format!(
            "{what} would need about {} MiB of memory, {} MiB is available{}: {advice}",
            needed >> 20,
            budget >> 20,
            if std::env::var_os(MEMORY_LIMIT_VAR).is_some() {
                format!(" (with {MEMORY_LIMIT_VAR} set)")
            } else {
                String::new()
            }
        )),
        _ => Ok(()),
    }
}

/// The current time in UTC as ISO 8601 (`2026-12-12T21:30:05Z`).
pub fn utc_timestamp() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    format_utc(secs)
}

/// Formats seconds since 1970 as ISO 8601 UTC, with the civil-from-days
/// algorithm of Howard Hinnant ("chrono-compatible low-level date
/// algorithms", 2013): exact for the proleptic Gregorian calendar.
pub fn format_utc(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

fn temporary_sibling(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_formatting_hits_known_dates() {
        assert_eq!(format_utc(0), "1970-01-01T00:00:00Z");
        assert_eq!(format_utc(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(format_utc(1_797_107_405), "2026-12-12T20:30:05Z");
    }

    #[test]
    fn writes_all_files_and_leaves_no_temporaries() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("out/a.txt");
        let b = dir.path().join("out/b.txt");
        write_all_atomic(&[(a.clone(), b"one".to_vec()), (b.clone(), b"two".to_vec())]).unwrap();
        assert_eq!(fs::read(&a).unwrap(), b"one");
        assert_eq!(fs::read(&b).unwrap(), b"two");
        let names: Vec<_> = fs::read_dir(dir.path().join("out")).unwrap().collect();
        assert_eq!(names.len(), 2);
    }

    #[test]
    fn failure_leaves_nothing_behind() {
        let dir = tempfile::tempdir().unwrap();
        let good = dir.path().join("good.txt");
        // A directory where a file should go makes the rename fail.
        let blocked = dir.path().join("blocked");
        fs::create_dir(&blocked).unwrap();
        fs::write(blocked.join("x"), b"keep").unwrap();
        let err = write_all_atomic(&[
            (good.clone(), b"1".to_vec()),
            (blocked.clone(), b"2".to_vec()),
        ]);
        assert!(err.is_err());
        let left: Vec<_> = fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(left, vec!["blocked".to_string()], "left behind: {left:?}");
    }
}

/// A file a stage read, with its SHA-256 (hex).
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct InputFile {
    /// As given on the command line (relative to where the command ran).
    pub path: String,
    /// SHA-256 of its bytes, lowercase hex.
    pub sha256: String,
}

impl InputFile {
    /// `path` with the SHA-256 of its bytes.
    pub fn hashed(path: &Path) -> Result<Self, IoError> {
        Ok(InputFile {
            path: path.display().to_string(),
            sha256: sha256_file(path)?,
        })
    }

    /// [`Self::hashed`] of every path, side by side on rayon (three 20 Mpx
    /// TIFFs are 0.4 s of SHA-256 on one core), in the order given.
    pub fn hashed_all(paths: &[&Path]) -> Result<Vec<Self>, IoError> {
        use rayon::prelude::*;
        paths.par_iter().map(|p| Self::hashed(p)).collect()
    }
}
