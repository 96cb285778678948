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
    /// A file is not what the stage that wrote it recorded (see [`Custody`]);
    /// the message names it and says what to do.
    #[error("{0}")]
    Custody(String),
}

/// A file to write: its path and its complete contents.
pub type OutputFile = (PathBuf, Vec<u8>);

/// Reads a whole file, with the path in the error message.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>, IoError> {
    fs::read(path).map_err(|source| IoError::Read {
        path: path.to_path_buf(),
        source,
    })
}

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

/// What the stage that wrote a file recorded of it, for a stage that reads it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Seal {
    /// `record` (e.g. `meas/ingest.json`) holds the file's SHA-256; `writer`
    /// is the command that wrote both (e.g. `skincal ingest`).
    Recorded {
        sha256: String,
        record: PathBuf,
        writer: &'static str,
    },
    /// Nothing to check against, and why (a table made by another tool):
    /// the file is used, with a warning.
    Unrecorded(String),
    /// Nothing recorded where its writer records every file it writes, and
    /// what to do: refused unless the file is accepted.
    Missing(String),
}

/// A file used although it is not what its writer recorded, because the
/// user named it with `--accept-modified`.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct AcceptedModified {
    /// The file, as read.
    pub file: String,
    /// SHA-256 of the bytes read, lower-case hex.
    pub sha256: String,
    /// The SHA-256 its writer recorded; `None` where it recorded none.
    pub recorded_sha256: Option<String>,
    /// The command that accepted it (`fit`, `publish`, ...).
    pub accepted_by: String,
}

/// The chain of custody of one command's inputs: every file that another
/// stage wrote and sealed (recorded by its SHA-256) is checked against its
/// seal, from the bytes about to be used, before it is used. A file that
/// differs is refused unless the user named it with `--accept-modified`,
/// and then it is listed in [`Custody::accepted`] for the command's output.
#[derive(Debug)]
pub struct Custody {
    command: &'static str,
    /// `--accept-modified` files: as given and resolved, and whether a check read it.
    accept: Vec<(PathBuf, PathBuf, bool)>,
    /// Files used though they differ from their seal (or have none).
    pub accepted: Vec<AcceptedModified>,
    /// What could not be checked, for the user to read.
    pub warnings: Vec<String>,
}

impl Custody {
    /// The custody of `command`'s inputs (`fit`, `publish`, ...), with the
    /// files the user accepts as modified (each must exist).
    pub fn new(command: &'static str, accept_modified: &[PathBuf]) -> Result<Self, IoError> {
        let accept = accept_modified
            .iter()
            .map(|p| {
                let resolved = fs::canonicalize(p).map_err(|e| {
                    IoError::Custody(format!("--accept-modified '{}': {e}", p.display()))
                })?;
                Ok((p.clone(), resolved, false))
            })
            .collect::<Result<_, IoError>>()?;
        Ok(Self {
            command,
            accept,
            accepted: Vec::new(),
            warnings: Vec::new(),
        })
    }

    /// Whether the user accepts `path` as modified (marks the entry read).
    fn accepts(&mut self, path: &Path) -> bool {
        let Ok(resolved) = fs::canonicalize(path) else {
            return false;
        };
        let mut hit = false;
        for (_, r, read) in &mut self.accept {
            if *r == resolved {
                *read = true;
                hit = true;
            }
        }
        hit
    }

    /// Checks `bytes`, read from `path` to be used, against `seal`: equal
    /// SHA-256 passes, [`Seal::Unrecorded`] passes with a warning, anything
    /// else is refused (naming the file, the record and what to do) unless
    /// `--accept-modified` named the file.
    pub fn check(&mut self, path: &Path, bytes: &[u8], seal: &Seal) -> Result<(), IoError> {
        let accepted = self.accepts(path);
        let actual = sha256_hex(bytes);
        let shown = path.display();
        match seal {
            Seal::Recorded { sha256, .. } if *sha256 == actual => Ok(()),
            Seal::Unrecorded(why) => {
                self.warnings
                    .push(format!("{shown}: {why}, so its custody cannot be checked"));
                Ok(())
            }
            _ if accepted => {
                let recorded_sha256 = match seal {
                    Seal::Recorded { sha256, .. } => Some(sha256.clone()),
                    _ => None,
                };
                self.warnings.push(format!(
                    "{shown}: used as modified (--accept-modified), SHA-256 {actual:.12}…; recorded in the output"
                ));
                self.accepted.push(AcceptedModified {
                    file: shown.to_string(),
                    sha256: actual,
                    recorded_sha256,
                    accepted_by: self.command.to_string(),
                });
                Ok(())
            }
            Seal::Recorded {
                sha256,
                record,
                writer,
            } => Err(IoError::Custody(format!(
                "{shown} has changed since `{writer}` wrote it (its SHA-256 is {actual:.12}…, {} records {sha256:.12}…): re-run `{writer}`, or pass --accept-modified {shown} if you changed it on purpose",
                record.display()
            ))),
            Seal::Missing(why) => Err(IoError::Custody(format!(
                "{shown}: {why}; or pass --accept-modified {shown} to use it as it is"
            ))),
        }
    }

    /// Refuses an `--accept-modified` file that no check read (a typo, or a
    /// file this command does not use): call once every input is checked.
    pub fn finish(&self) -> Result<(), IoError> {
        match self.accept.iter().find(|(_, _, read)| !read) {
            Some((given, _, _)) => Err(IoError::Custody(format!(
                "--accept-modified '{}': `skincal {}` reads no such sealed file (name the measurement table or model file it refused)",
                given.display(),
                self.command
            ))),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod custody_tests {
    use super::*;

    fn seal(bytes: &[u8]) -> Seal {
        Seal::Recorded {
            sha256: sha256_hex(bytes),
            record: PathBuf::from("meas/ingest.json"),
            writer: "skincal ingest",
        }
    }

    #[test]
    fn a_sealed_file_passes_and_a_changed_one_is_refused_by_name() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("measurements.parquet");
        fs::write(&file, b"table").unwrap();
        let mut custody = Custody::new("fit", &[]).unwrap();
        custody.check(&file, b"table", &seal(b"table")).unwrap();
        let err = custody
            .check(&file, b"tablE", &seal(b"table"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("measurements.parquet has changed since `skincal ingest` wrote it"));
        assert!(err.contains("meas/ingest.json records"), "{err}");
        assert!(err.contains("--accept-modified"), "{err}");
        assert!(custody.accepted.is_empty() && custody.warnings.is_empty());
        custody.finish().unwrap();
    }

    #[test]
    fn an_accepted_file_is_recorded_and_an_unused_acceptance_refused() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("m.json");
        let other = dir.path().join("other.json");
        fs::write(&file, b"x").unwrap();
        fs::write(&other, b"y").unwrap();
        let mut custody = Custody::new("publish", &[file.clone(), other.clone()]).unwrap();
        // Named through another spelling of the same path.
        let spelled = dir.path().join(".").join("m.json");
        custody.check(&spelled, b"x2", &seal(b"x")).unwrap();
        assert_eq!(custody.accepted.len(), 1);
        let a = &custody.accepted[0];
        assert_eq!(a.sha256, sha256_hex(b"x2"));
        assert_eq!(a.recorded_sha256, Some(sha256_hex(b"x")));
        assert_eq!(a.accepted_by, "publish");
        let err = custody.finish().unwrap_err().to_string();
        assert!(err.contains("other.json"), "{err}");
        // A missing seal: refused, accepted when named.
        let mut strict = Custody::new("publish", &[]).unwrap();
        let why = Seal::Missing("summary.json records no SHA-256 of it".into());
        assert!(strict.check(&file, b"x", &why).is_err());
        let mut lenient = Custody::new("publish", std::slice::from_ref(&file)).unwrap();
        lenient.check(&file, b"x", &why).unwrap();
        assert_eq!(lenient.accepted[0].recorded_sha256, None);
        // An unrecorded file passes with a warning; a missing --accept-modified file is refused.
        let mut open = Custody::new("fit", &[]).unwrap();
        open.check(
            &file,
            b"x",
            &Seal::Unrecorded("no ingest.json beside it".into()),
        )
        .unwrap();
        assert!(open.warnings[0].contains("custody cannot be checked"));
        assert!(Custody::new("fit", &[dir.path().join("nope")]).is_err());
    }
}
