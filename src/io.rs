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
