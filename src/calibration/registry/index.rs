//! `NAME/index.json`: the list of a calibration's versions, and its
//! reconciliation with the version files, which are the truth (a publish
//! killed between writing its version and the index leaves a file the index
//! does not list; the next publish or `verify --repair` lists it).

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::super::{Calibration, CalibrationError, invalid};
use super::{safe_fs, version_file, versions};

/// `format` of `index.json`.
pub const INDEX_FORMAT: &str = "skincal.calibration-index";
/// The index file's name in a name directory.
pub const INDEX_FILE: &str = "index.json";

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

impl IndexEntry {
    /// The entry of a published calibration.
    pub fn of(calibration: &Calibration) -> Self {
        let rmse = calibration
            .validation
            .methods
            .iter()
            .find(|m| m.method == calibration.selected_method)
            .map_or(f64::NAN, |m| m.both.rmse);
        Self {
            version: calibration.version,
            file: version_file(calibration.version),
            created: calibration.created.clone(),
            checksum: calibration.checksum.clone(),
            method: calibration.selected_method.to_string(),
            loo_rmse: rmse,
            note: calibration.note.clone(),
        }
    }
}

/// `NAME/index.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Index {
    pub format: String,
    pub name: String,
    pub versions: Vec<IndexEntry>,
}

impl Index {
    fn empty(name: &str) -> Self {
        Self {
            format: INDEX_FORMAT.into(),
            name: name.into(),
            versions: Vec::new(),
        }
    }
}

/// Reads `NAME/index.json` (an empty index when absent).
pub fn read_index(dir: &Path, name: &str) -> Result<Index, CalibrationError> {
    let path = dir.join(INDEX_FILE);
    if !path.exists() && !safe_fs::is_link(&path) {
        return Ok(Index::empty(name));
    }
    if safe_fs::is_link(&path) {
        return Err(invalid(format!(
            "{}: is a symbolic link, not the registry's index (run `skincal verify --repair {}`)",
            path.display(),
            dir.display()
        )));
    }
    let text = crate::io::read_text(&path)?;
    let index: Index = serde_json::from_str(&text).map_err(|e| {
        invalid(format!(
            "{}: not a calibration index ({e}); `skincal verify --repair {}` rebuilds it from the version files",
            path.display(),
            dir.display()
        ))
    })?;
    if index.format != INDEX_FORMAT {
        return Err(invalid(format!(
            "{}: format is '{:.60}', expected '{INDEX_FORMAT}'",
            path.display(),
            index.format
        )));
    }
    Ok(index)
}

/// Writes `NAME/index.json` atomically.
pub fn write_index(dir: &Path, index: &Index) -> Result<(), CalibrationError> {
    let bytes = serde_json::to_vec_pretty(index).expect("an index serialises");
    safe_fs::replace(dir, INDEX_FILE, &bytes, "index-temp-written")
}

/// The index the version files call for, and what differs from the one on
/// disk (one line per change; empty when they agree).
#[derive(Debug)]
pub struct Reconciled {
    pub index: Index,
    pub changes: Vec<String>,
}

/// How much of the version files [`reconcile`] reads.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Depth {
    /// Only files the index does not list (what a killed publish leaves):
    /// cheap enough for every publish, however many versions there are.
    Unlisted,
    /// Every file, its entry checked against it (`verify --repair`).
    Every,
}

/// Rebuilds the index from the version files: every file that loads and
/// says it is `name@v` is listed (its existing entry kept when the checksum
/// agrees, so notes survive); entries without a file are dropped. Files that
/// do not load are left in place, unlisted, and reported. With
/// [`Depth::Unlisted`] a listed file is trusted without being read.
pub fn reconcile(dir: &Path, name: &str, depth: Depth) -> Result<Reconciled, CalibrationError> {
    let mut changes = Vec::new();
    let old = match read_index(dir, name) {
        Ok(i) => i,
        Err(e) => {
            changes.push(format!("index.json rebuilt: {e}"));
            Index::empty(name)
        }
    };
    let mut index = Index::empty(name);
    for v in versions(dir)? {
        let file = dir.join(version_file(v));
        let listed = old.versions.iter().find(|e| e.version == v);
        if let (Depth::Unlisted, Some(entry)) = (depth, listed)
            && entry.file == version_file(v)
            && !safe_fs::is_link(&file)
        {
            index.versions.push(entry.clone());
            continue;
        }
        if safe_fs::is_link(&file) {
            changes.push(format!("{}: a symbolic link, not listed", version_file(v)));
            continue;
        }
        let cal = match Calibration::load(&file) {
            Ok(c) if c.calibration == name && c.version == v => c,
            Ok(c) => {
                changes.push(format!(
                    "{}: says it is {}, not listed",
                    version_file(v),
                    c.id()
                ));
                continue;
            }
            Err(e) => {
                changes.push(format!("{}: not listed ({e})", version_file(v)));
                continue;
            }
        };
        match listed {
            Some(e)
                if e.checksum == cal.checksum
                    && e.method == cal.selected_method.as_str()
                    && e.file == version_file(v) =>
            {
                index.versions.push(e.clone())
            }
            Some(_) => {
                changes.push(format!("v{v}: entry corrected from its file"));
                index.versions.push(IndexEntry::of(&cal));
            }
            None => {
                changes.push(format!("v{v}: listed (its file was not in the index)"));
                index.versions.push(IndexEntry::of(&cal));
            }
        }
    }
    for e in &old.versions {
        if !index.versions.iter().any(|n| n.version == e.version) && !dir.join(&e.file).exists() {
            changes.push(format!(
                "v{}: dropped from the index ({} is missing)",
                e.version, e.file
            ));
        }
    }
    Ok(Reconciled { index, changes })
}
