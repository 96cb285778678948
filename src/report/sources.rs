//! What a report reads: the fit directory and, where they can be found,
//! the measurement directory, the target, the calibration and the closed loop.
//!
//! Paths recorded in `summary.json` and `ingest.json` are relative to where
//! those commands ran; they are tried as written, then re-rooted at the fit
//! directory's parent (so a moved or copied project still reports).

use std::path::{Path, PathBuf};

use crate::calibration::Calibration;
use crate::chart::Manifest;
use crate::closed_loop::ClosedLoopFile;
use crate::fit::summary::FitSummary;
use crate::fit::{Layer, MethodName};
use crate::ingest::IngestRecord;
use crate::io::{Custody, Seal, read_bytes, read_text, sha256_file};
use crate::pigment::PigmentBasis;
use crate::table::columns::{floats, ints, strings};
use crate::table::schema::INKS;
use crate::table::{MeasurementTable, read_measurements_bytes};

use super::{ReportError, Tolerances};
use crate::capture::characterisation::CameraFile;

/// One row of `loo.parquet`: a held-out prediction.
#[derive(Clone, Debug, PartialEq)]
pub struct LooRow {
    pub id: i64,
    pub melanin_index: usize,
    pub hemoglobin_index: usize,
    pub method: MethodName,
    pub layer: Layer,
    /// Held-out CMYK prediction, 0..1.
    pub pred: [f64; 4],
    /// The CMYK that printed the layer, 0..1.
    pub target: [f64; 4],
    /// RMSE over the 4 channels, CMYK 0..1.
    pub patch_error: f64,
}

/// One patch of the measurement table.
#[derive(Clone, Debug, PartialEq)]
pub struct MeasuredPatch {
    pub id: i64,
    pub melanin_index: usize,
    pub hemoglobin_index: usize,
    /// Designed `[c_m, c_h]`, density units.
    pub design: [f64; 2],
    /// Measured `[c_m, c_h]`, density units.
    pub measured: [f64; 2],
    /// Linear camera RGB relative to white (trimmed mean).
    pub rgb: [f64; 3],
    pub flagged: bool,
}

/// A file found for the report, and whether it still has the SHA-256 the fit recorded.
#[derive(Clone, Debug)]
pub struct Located {
    pub path: PathBuf,
    /// `None` when nothing was recorded to compare with.
    pub unchanged: Option<bool>,
}

/// The measurement directory's contents the report uses.
pub struct Measurements {
    pub table: Located,
    pub patches: Vec<MeasuredPatch>,
    /// `ingest.json`, when beside the table.
    pub ingest: Option<IngestRecord>,
    /// `overlay.png`, when beside the table.
    pub overlay_png: Option<PathBuf>,
}

/// The target the chart was printed from.
pub struct Target {
    pub manifest_path: Located,
    pub manifest: Manifest,
    /// `preview.png`, when beside the manifest.
    pub preview_png: Option<PathBuf>,
}

/// The closed-loop verification and its side-by-side images.
pub struct ClosedLoop {
    pub file: ClosedLoopFile,
    /// The directory with `original.png`, `mockup.png`, ... (`closed-loop/` beside the file).
    pub images: PathBuf,
}

/// One `comparison.json` and where it was read from (its images lie beside it).
pub struct ComparisonSource {
    pub file: crate::closed_loop::ComparisonFile,
    pub path: PathBuf,
}

/// Everything a report is made from.
pub struct Sources {
    pub fit_dir: PathBuf,
    pub summary: FitSummary,
    pub loo: Vec<LooRow>,
    pub measurements: Option<Measurements>,
    pub target: Option<Target>,
    /// The basis the chart was read with (from ingest.json, else the target).
    pub basis: Option<PigmentBasis>,
    /// The published calibration and where it came from (`name@vN` or a path).
    pub calibration: Option<(Calibration, String)>,
    pub closed_loop: Option<ClosedLoop>,
    /// `--comparison`: one `skincal compare` run.
    pub comparison: Option<ComparisonSource>,
    /// `--camera`: a camera characterisation and where it was read from.
    pub camera: Option<(CameraFile, PathBuf)>,
    /// What the verification section checks its sets against.
    pub tolerances: Tolerances,
    /// What could not be found, for the report to say.
    pub missing: Vec<String>,
    /// The custody of the fit's and the measurement directory's files: what
    /// could not be checked and what was accepted as modified.
    pub custody: Custody,
}

/// Where to look, beyond the fit directory.
#[derive(Clone, Debug, Default)]
pub struct Locations {
    pub meas_dir: Option<PathBuf>,
    pub target_dir: Option<PathBuf>,
    pub closed_loop: Option<PathBuf>,
    pub comparison: Option<PathBuf>,
    /// A `camera.json`, for the verification of its checker.
    pub camera: Option<PathBuf>,
    /// Files to read although they differ from what the stage that wrote
    /// them recorded (`--accept-modified`).
    pub accept_modified: Vec<PathBuf>,
}

impl Sources {
    /// Reads a fit directory and whatever `locations` and its records lead to.
    pub fn load(
        fit_dir: &Path,
        locations: &Locations,
        calibration: Option<(Calibration, String)>,
    ) -> Result<Self, ReportError> {
        let summary_path = fit_dir.join("summary.json");
        if !summary_path.is_file() {
            return Err(ReportError::Input(format!(
                "'{}' is not a fit directory: it has no summary.json (run `skincal fit ... -o {}` first)",
                fit_dir.display(),
                fit_dir.display()
            )));
        }
        let summary = FitSummary::parse(&summary_path, &read_text(&summary_path)?)
            .map_err(|e| ReportError::Input(e.to_string()))?;
        let mut custody = Custody::new("report", &locations.accept_modified)?;
        let loo = read_loo(
            &fit_dir.join("loo.parquet"),
            &summary_path,
            &summary,
            &mut custody,
        )?;
        let mut missing = Vec::new();

        let measurements = match find_measurements(fit_dir, &summary, locations, &mut custody)? {
            Some(m) => Some(m),
            None => {
                missing.push(
                    "the measurement table (pass --meas MEAS_DIR): sections 1-3 show only what summary.json records".into(),
                );
                None
            }
        };
        let ingest = measurements.as_ref().and_then(|m| m.ingest.as_ref());
        let target = find_target(fit_dir, &summary, ingest, locations)?;
        if target.is_none() {
            missing.push("the target manifest (pass --target TARGET_DIR)".into());
        }
        let basis = ingest
            .map(|i| i.basis)
            .or_else(|| target.as_ref().map(|t| t.manifest.basis));
        let closed_loop = match &locations.closed_loop {
            Some(p) => Some(read_closed_loop(p)?),
            None => None,
        };
        let comparison = match &locations.comparison {
            Some(p) => Some(ComparisonSource {
                file: crate::closed_loop::ComparisonFile::read(p)
                    .map_err(|e| ReportError::Input(e.to_string()))?,
                path: p.clone(),
            }),
            None => None,
        };
        let camera = match &locations.camera {
            Some(p) => Some((
                CameraFile::read(p).map_err(|e| ReportError::Input(e.to_string()))?,
                p.clone(),
            )),
            None => None,
        };
        custody.finish()?;
        Ok(Self {
            fit_dir: fit_dir.to_path_buf(),
            summary,
            loo,
            measurements,
            target,
            basis,
            calibration,
            closed_loop,
            comparison,
            camera,
            tolerances: Tolerances::default(),
            missing,
            custody,
        })
    }
}

/// `recorded` as written, else its trailing components re-rooted at `base`.
fn locate(recorded: &str, base: &Path) -> Option<PathBuf> {
    let path = Path::new(recorded);
    if path.exists() {
        return Some(path.to_path_buf());
    }
    let parts: Vec<_> = path.components().collect();
    (1..parts.len()).find_map(|skip| {
        let candidate: PathBuf = base.join(parts[skip..].iter().collect::<PathBuf>());
        candidate.exists().then_some(candidate)
    })
}

fn checked(path: PathBuf, recorded_sha: Option<&str>) -> Result<Located, ReportError> {
    let unchanged = match recorded_sha {
        Some(sha) => Some(sha256_file(&path)? == sha),
        None => None,
    };
    Ok(Located { path, unchanged })
}

/// The directory holding `path` (`.` for a bare name).
fn fit_parent(path: &Path) -> PathBuf {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
        .to_path_buf()
}

fn find_measurements(
    fit_dir: &Path,
    summary: &FitSummary,
    locations: &Locations,
    custody: &mut Custody,
) -> Result<Option<Measurements>, ReportError> {
    let recorded = summary.inputs.get("measurements");
    let table = match &locations.meas_dir {
        Some(dir) => {
            let name = recorded
                .and_then(|r| Path::new(&r.path).file_name().map(PathBuf::from))
                .unwrap_or_else(|| "measurements.parquet".into());
            let path = if dir.is_file() {
                dir.clone()
            } else {
                dir.join(name)
            };
            if !path.is_file() {
                return Err(ReportError::Input(format!(
                    "--meas '{}': no measurement table there (expected {})",
                    dir.display(),
                    path.display()
                )));
            }
            Some(path)
        }
        None => recorded.and_then(|r| locate(&r.path, &fit_parent(fit_dir))),
    };
    let Some(table) = table else {
        return Ok(None);
    };
    let dir = fit_parent(&table);
    let ingest_path = dir.join("ingest.json");
    let ingest = if ingest_path.is_file() {
        Some(IngestRecord::read(&ingest_path).map_err(|e| ReportError::Input(e.to_string()))?)
    } else {
        None
    };
    let bytes = read_bytes(&table)?;
    let seal = match &ingest {
        Some(record) => record.seal_of(&ingest_path, &table),
        None => {
            Seal::Unrecorded("no ingest.json beside it (not a table `skincal ingest` wrote)".into())
        }
    };
    custody.check(&table, &bytes, &seal)?;
    let rows =
        read_measurements_bytes(&table, &bytes).map_err(|e| ReportError::Input(e.to_string()))?;
    let patches = measured_patches(&rows)
        .map_err(|e| ReportError::Input(format!("{}: {e}", table.display())))?;
    let overlay = dir.join("overlay.png");
    Ok(Some(Measurements {
        table: checked(table, recorded.map(|r| r.sha256.as_str()))?,
        patches,
        ingest,
        overlay_png: overlay.is_file().then_some(overlay),
    }))
}

/// The report's view of the table's patches (it needs the design columns
/// and the trimmed means besides what every table has).
fn measured_patches(table: &MeasurementTable) -> Result<Vec<MeasuredPatch>, String> {
    table
        .rows
        .iter()
        .map(|r| {
            let design = r
                .design
                .ok_or("the table has no columns 'design_melanin', 'design_hemoglobin'")?;
            let rgb = r
                .rgb
                .ok_or("the table has no columns '{r,g,b}_trimmed_mean'")?;
            Ok(MeasuredPatch {
                id: r.id,
                melanin_index: r.melanin_index.max(0) as usize,
                hemoglobin_index: r.hemoglobin_index.max(0) as usize,
                design,
                measured: [r.melanin, r.hemoglobin],
                rgb,
                flagged: r.flags.any(),
            })
        })
        .collect()
}

fn find_target(
    fit_dir: &Path,
    summary: &FitSummary,
    ingest: Option<&IngestRecord>,
    locations: &Locations,
) -> Result<Option<Target>, ReportError> {
    let recorded = ingest.and_then(|i| i.inputs.get("target")).or_else(|| {
        summary
            .ingest_inputs
            .as_ref()
            .and_then(|i| i.inputs.get("target"))
    });
    let recorded_path = recorded.map(|t| t.path.as_str());
    let recorded_sha = recorded.map(|t| t.sha256.as_str());
    let path = match &locations.target_dir {
        Some(dir) => {
            let p = if dir.is_file() {
                dir.clone()
            } else {
                dir.join("manifest.json")
            };
            if !p.is_file() {
                return Err(ReportError::Input(format!(
                    "--target '{}': no manifest.json there (a directory written by `skincal target`)",
                    dir.display()
                )));
            }
            Some(p)
        }
        None => recorded_path.and_then(|p| locate(p, &fit_parent(fit_dir))),
    };
    let Some(path) = path else {
        return Ok(None);
    };
    let manifest = Manifest::read(&path).map_err(|e| ReportError::Input(e.to_string()))?;
    let preview = path.with_file_name("preview.png");
    Ok(Some(Target {
        manifest_path: checked(path, recorded_sha)?,
        manifest,
        preview_png: preview.is_file().then_some(preview),
    }))
}

fn read_closed_loop(path: &Path) -> Result<ClosedLoop, ReportError> {
    let file = ClosedLoopFile::read(path).map_err(|e| ReportError::Input(e.to_string()))?;
    Ok(ClosedLoop {
        file,
        images: path.with_file_name("closed-loop"),
    })
}

/// `loo.parquet`, checked against the seal `summary` (read from
/// `summary_path`) holds of it; a summary from before the fit sealed its
/// files passes with a warning.
fn read_loo(
    path: &Path,
    summary_path: &Path,
    summary: &FitSummary,
    custody: &mut Custody,
) -> Result<Vec<LooRow>, ReportError> {
    let bad = |e: String| ReportError::Input(format!("{}: {e}", path.display()));
    if !path.is_file() {
        return Err(bad(
            "missing: the fit directory is incomplete (rerun `skincal fit`)".into(),
        ));
    }
    let bytes = read_bytes(path)?;
    let seal = match summary.seal_of(summary_path, "loo.parquet") {
        Seal::Missing(why) if summary.outputs.is_empty() => Seal::Unrecorded(why),
        seal => seal,
    };
    custody.check(path, &bytes, &seal)?;
    let df = crate::table::read_parquet_bytes(&bytes).map_err(bad)?;
    let four = |prefix: &str| -> Result<Vec<[f64; 4]>, String> {
        let cols: Vec<Vec<f64>> = INKS
            .iter()
            .map(|c| floats(&df, &format!("{prefix}_{c}")))
            .collect::<Result<_, _>>()?;
        Ok((0..cols[0].len())
            .map(|i| [cols[0][i], cols[1][i], cols[2][i], cols[3][i]])
            .collect())
    };
    let ids = ints(&df, "id").map_err(bad)?;
    let mi = ints(&df, "melanin_index").map_err(bad)?;
    let hi = ints(&df, "hemoglobin_index").map_err(bad)?;
    let methods = strings(&df, "method").map_err(bad)?;
    let layers = strings(&df, "layer").map_err(bad)?;
    let pred = four("pred").map_err(bad)?;
    let target = four("target").map_err(bad)?;
    let errors = floats(&df, "patch_error").map_err(bad)?;
    (0..ids.len())
        .map(|i| {
            let method = methods[i]
                .parse::<MethodName>()
                .map_err(|e| bad(format!("row {i}: {e}")))?;
            let layer = match layers[i].as_str() {
                "melanin" => Layer::Melanin,
                "hemoglobin" => Layer::Hemoglobin,
                other => return Err(bad(format!("row {i}: unknown layer '{other}'"))),
            };
            Ok(LooRow {
                id: ids[i],
                melanin_index: mi[i].max(0) as usize,
                hemoglobin_index: hi[i].max(0) as usize,
                method,
                layer,
                pred: pred[i],
                target: target[i],
                patch_error: errors[i],
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recorded_paths_are_rerooted_at_the_fit_parent() {
        let dir = tempfile::tempdir().unwrap();
        let meas = dir.path().join("meas");
        std::fs::create_dir(&meas).unwrap();
        std::fs::write(meas.join("measurements.parquet"), b"x").unwrap();
        let found = locate("elsewhere/run/meas/measurements.parquet", dir.path()).unwrap();
        assert_eq!(found, meas.join("measurements.parquet"));
        assert!(locate("elsewhere/run/meas/other.parquet", dir.path()).is_none());
    }
}
