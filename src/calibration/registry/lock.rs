//! The publish lock of one calibration name: `NAME/.lock`, held with an
//! advisory file lock (`flock(2)` through `std::fs::File::lock`).
//!
//! The kernel releases the lock when its holder exits, however it ends
//! (killed included), so a lock left by a crashed publish never blocks the
//! next one: its file may remain, but it is unlocked and taken over at
//! once. The file records the holder's PID, host and start time so that a
//! publish kept waiting can say who it is waiting for.

use std::fs::{self, File};
use std::io::{Read, Seek, Write};
use std::path::PathBuf;
use std::time::{Duration, Instant};

use super::super::{CalibrationError, invalid};
use super::safe_fs::open_no_follow;
use crate::io::IoError;

/// Held while publishing; deletes the lock file, then unlocks, when dropped.
pub struct Lock {
    path: PathBuf,
    _file: File,
}

/// This machine's host name (`unknown` where it cannot be read).
pub fn host_name() -> String {
    #[cfg(unix)]
    {
        let mut buf = [0u8; 256];
        // SAFETY: the buffer is valid for its length; gethostname writes at most that.
        let rc = unsafe { libc::gethostname(buf.as_mut_ptr().cast(), buf.len()) };
        if rc == 0 {
            let end = buf.iter().position(|&b| b == 0).unwrap_or(buf.len());
            return String::from_utf8_lossy(&buf[..end]).into_owned();
        }
    }
    "unknown".into()
}

/// Whether `file` is still the one at `path` (a holder deletes the file just
/// before unlocking, so a waiter may lock an inode no longer in the directory).
fn is_current(file: &File, path: &std::path::Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        match (file.metadata(), fs::symlink_metadata(path)) {
            (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
            _ => false,
        }
    }
    #[cfg(not(unix))]
    {
        let _ = (file, path);
        true
    }
}

impl Lock {
    /// Takes the lock at `path`, waiting up to `wait` for a running holder.
    pub fn acquire(path: PathBuf, wait: Duration) -> Result<Self, CalibrationError> {
        let started = Instant::now();
        let io_err = |source| {
            CalibrationError::Io(IoError::Write {
                path: path.clone(),
                source,
            })
        };
        loop {
            let mut file = open_no_follow(&path).map_err(|e| {
                if e.raw_os_error() == Some(libc_eloop()) {
                    invalid(format!(
                        "'{}' is a symbolic link: refusing to lock through it; remove it",
                        path.display()
                    ))
                } else {
                    io_err(e)
                }
            })?;
            match file.try_lock() {
                Ok(()) if is_current(&file, &path) => {
                    let record = format!(
                        "pid {}\nhost {}\nsince {}\n",
                        std::process::id(),
                        host_name(),
                        crate::io::utc_timestamp()
                    );
                    file.set_len(0).map_err(io_err)?;
                    file.write_all(record.as_bytes()).map_err(io_err)?;
                    return Ok(Lock { path, _file: file });
                }
                // Locked an inode its holder had just deleted: open the new one.
                Ok(()) => continue,
                Err(fs::TryLockError::WouldBlock) => {
                    if started.elapsed() > wait {
                        let mut holder = String::new();
                        let _ = file.rewind();
                        let _ = file.take(400).read_to_string(&mut holder);
                        return Err(invalid(format!(
                            "'{}' is held by a running publish ({}) for over {} s: try again when it has finished",
                            path.display(),
                            holder.split_whitespace().collect::<Vec<_>>().join(" "),
                            wait.as_secs()
                        )));
                    }
                    std::thread::sleep(Duration::from_millis(20));
                }
                Err(fs::TryLockError::Error(e)) => {
                    return Err(invalid(format!(
                        "cannot lock '{}' ({e}): the registry's file system must support file locks",
                        path.display()
                    )));
                }
            }
        }
    }
}

fn libc_eloop() -> i32 {
    #[cfg(unix)]
    {
        libc::ELOOP
    }
    #[cfg(not(unix))]
    {
        -1
    }
}

impl Drop for Lock {
    fn drop(&mut self) {
        // Deleted while still locked; the lock goes when the file is closed.
        let _ = fs::remove_file(&self.path);
    }
}

#[cfg(all(test, unix))]
mod tests {
    use super::*;

    #[test]
    fn a_held_lock_blocks_and_names_its_holder_a_dead_one_does_not() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(".lock");
        // A lock file left by a killed publish: nobody holds it.
        fs::write(&path, b"pid 999999\nhost gone\n").unwrap();
        let held = Lock::acquire(path.clone(), Duration::from_millis(50)).unwrap();
        let text = fs::read_to_string(&path).unwrap();
        assert!(
            text.contains(&format!("pid {}", std::process::id())),
            "{text}"
        );
        let e = Lock::acquire(path.clone(), Duration::from_millis(100))
            .err()
            .expect("held")
            .to_string();
        assert!(
            e.contains("held by a running publish") && e.contains("pid"),
            "{e}"
        );
        drop(held);
        assert!(!path.exists(), "a clean release deletes the file");
        let again = Lock::acquire(path.clone(), Duration::from_millis(50));
        assert!(again.is_ok());
    }
}
