//! `skincal verify [--repair]`: every problem of a calibration file, a name
//! directory or a whole registry, and the repair of what a crashed publish
//! can leave behind (an index behind its files, stray temporary files).

use std::path::Path;

use super::super::{Calibration, CalibrationError};
use super::index::{Depth, INDEX_FILE, read_index, reconcile, write_index};
use super::{lock, names, safe_fs, version_file, versions};

/// Every problem found in a calibration file, a name directory or a whole
/// registry (empty when all is well).
pub fn verify(path: &Path) -> Vec<String> {
    if safe_fs::is_link(path) && path.is_file() {
        return vec![format!(
            "'{}' is a symbolic link, not a published calibration file",
            path.display()
        )];
    }
    if path.is_file() {
        return match Calibration::load(path) {
            Ok(c) => baked_problems(&c, path),
            Err(e) => vec![e.to_string()],
        };
    }
    if !path.is_dir() {
        return vec![format!(
            "'{}' is neither a calibration file nor a directory",
            path.display()
        )];
    }
    let mut problems: Vec<String> = linked_names(path)
        .into_iter()
        .map(|n| {
            format!(
                "{}: a symbolic link where a name directory belongs",
                path.join(n).display()
            )
        })
        .collect();
    problems.extend(for_each_name_dir(path, verify_name_dir));
    problems
}

/// Largest difference (CMYK 0..1) a baked node may have from its stack's
/// selected models: the models are evaluated as at publishing, so only
/// floating-point reordering separates them.
pub const BAKED_TOLERANCE: f64 = 1e-9;

/// Every stack's baked table against its models (see
/// [`Calibration::baked_problems`]), each problem naming the file.
fn baked_problems(c: &Calibration, path: &Path) -> Vec<String> {
    c.baked_problems(BAKED_TOLERANCE)
        .into_iter()
        .map(|p| format!("{}: {p}", path.display()))
        .collect()
}

/// Entries of a registry with a calibration's name that are symbolic links.
fn linked_names(registry: &Path) -> Vec<String> {
    std::fs::read_dir(registry)
        .into_iter()
        .flatten()
        .flatten()
        .filter(|e| e.file_type().is_ok_and(|t| t.is_symlink()))
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| names::validate_name(n).is_ok())
        .collect()
}

/// Repairs what interrupted publishes leave (under each name's lock): stray
/// temporary files removed, `index.json` rebuilt from the version files.
/// Returns the repairs made; what cannot be repaired (a damaged version
/// file) is left for [`verify`] to report.
pub fn repair(path: &Path) -> Result<Vec<String>, CalibrationError> {
    let root = std::fs::canonicalize(path).map_err(|source| {
        CalibrationError::Io(crate::io::IoError::Read {
            path: path.to_path_buf(),
            source,
        })
    })?;
    let mut done = Vec::new();
    for (dir, name) in name_dirs(&root) {
        if let Some(parent) = dir.parent() {
            safe_fs::check_real_dir(&std::fs::canonicalize(parent).unwrap_or_default(), &dir)?;
        }
        let _lock = lock::Lock::acquire(dir.join(".lock"), std::time::Duration::from_secs(30))?;
        let mut changes: Vec<String> = safe_fs::remove_stray_temps(&dir)
            .into_iter()
            .map(|f| format!("{f}: stray temporary file removed"))
            .collect();
        let reconciled = reconcile(&dir, &name, Depth::Every)?;
        if !reconciled.changes.is_empty() || !dir.join(INDEX_FILE).is_file() {
            write_index(&dir, &reconciled.index)?;
        }
        changes.extend(reconciled.changes);
        done.extend(changes.into_iter().map(|c| format!("{name}: {c}")));
    }
    Ok(done)
}

/// A name directory itself (it has an index or version files), or every
/// name directory of a registry.
fn name_dirs(path: &Path) -> Vec<(std::path::PathBuf, String)> {
    let is_name_dir =
        path.join(INDEX_FILE).is_file() || versions(path).is_ok_and(|v| !v.is_empty());
    if is_name_dir {
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        return vec![(path.to_path_buf(), name)];
    }
    names(path)
        .unwrap_or_default()
        .into_iter()
        .map(|n| (path.join(&n), n))
        .collect()
}

fn for_each_name_dir(path: &Path, f: impl Fn(&Path, &str) -> Vec<String>) -> Vec<String> {
    let dirs = name_dirs(path);
    if dirs.is_empty() {
        return match names(path) {
            Err(e) => vec![e.to_string()],
            Ok(_) => vec![format!("'{}' holds no calibrations", path.display())],
        };
    }
    dirs.iter().flat_map(|(d, n)| f(d, n)).collect()
}

fn verify_name_dir(dir: &Path, name: &str) -> Vec<String> {
    let mut problems = Vec::new();
    if safe_fs::is_link(dir) {
        problems.push(format!(
            "{}: the name directory is a symbolic link",
            dir.display()
        ));
    }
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
    if !dir.join(INDEX_FILE).is_file() {
        problems.push(format!("{}: index.json is missing", dir.display()));
    }
    let mut strays: Vec<String> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| safe_fs::is_temp_name(n))
        .collect();
    if !strays.is_empty() {
        strays.sort();
        let shown: Vec<String> = strays
            .iter()
            .take(5)
            .map(|n| crate::format::clip_to(n, 60))
            .collect();
        problems.push(format!(
            "{name}: {} stray temporary file(s) from an interrupted publish or another tool ({}{}; `skincal verify --repair` removes them)",
            strays.len(),
            shown.join(", "),
            if strays.len() > shown.len() { ", …" } else { "" }
        ));
    }
    for &v in &present {
        let file = dir.join(version_file(v));
        if safe_fs::is_link(&file) {
            problems.push(format!(
                "{}: a symbolic link, not a published file",
                file.display()
            ));
            continue;
        }
        match Calibration::load(&file) {
            Ok(c) => {
                problems.extend(baked_problems(&c, &file));
                if c.calibration != name || c.version != v {
                    problems.push(format!(
                        "{}: says it is {} but is filed as {name}@{v}",
                        file.display(),
                        c.id()
                    ));
                }
                if let Some(index) = &index {
                    match index.versions.iter().find(|e| e.version == v) {
                        None => problems.push(format!(
                            "{name}@{v}: not listed in index.json (`skincal verify --repair` lists it)"
                        )),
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
