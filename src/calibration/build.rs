//! A calibration from a fit directory: the fit's models and figures, the
//! target's device and stack, the ingest's basis and transfer, and the SHA-256
//! of every input along the way.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::baked::{Axis, BakedTable, DEFAULT_GRID, MAX_GRID};
use super::{
    Calibration, CalibrationError, DeviceSetup, FORMAT, LayerModels, OUT_OF_RANGE_RULE, Producer,
    Range, SCHEMA_VERSION, Validation, invalid,
};
use crate::chart::Manifest;
use crate::chart::reachable::ReachableColours;
use crate::fit::summary::{FitSummary, InputFile};
use crate::fit::{FittedModel, Layer, MethodName};
use crate::io::Custody;
use crate::pigment::BasisFile;

/// What the fit directory does not say.
#[derive(Clone, Debug)]
pub struct BuildOptions {
    /// Use this method instead of the best by LOO RMSE.
    pub method: Option<MethodName>,
    pub note: Option<String>,
    pub printer: String,
    pub ink_set: String,
    pub clear_ink: String,
    /// The target manifest, when the path ingest recorded is not reachable.
    pub target: Option<PathBuf>,
    /// The basis file, likewise.
    pub basis: Option<PathBuf>,
    /// Baked grid nodes per axis (2..=[`MAX_GRID`]).
    pub grid: usize,
    /// The git commit of the build, when known.
    pub git_commit: Option<String>,
    /// Model files to publish although they differ from what `skincal fit`
    /// recorded of them in summary.json (`--accept-modified`).
    pub accept_modified: Vec<PathBuf>,
}

impl Default for BuildOptions {
    fn default() -> Self {
        Self {
            method: None,
            note: None,
            printer: "unspecified".into(),
            ink_set: "unspecified".into(),
            clear_ink: "unspecified".into(),
            target: None,
            basis: None,
            grid: DEFAULT_GRID,
            git_commit: option_env!("SKINCAL_GIT_COMMIT").map(String::from),
            accept_modified: Vec::new(),
        }
    }
}

/// A file an earlier stage recorded as `given`: as given (relative to the
/// working directory), else relative to the fit directory's parent; `None`
/// when neither is a file.
fn recorded_file(given: &str, fit_dir: &Path) -> Option<PathBuf> {
    let given = PathBuf::from(given);
    let beside = fit_dir.parent().unwrap_or(Path::new(".")).join(&given);
    [given, beside].into_iter().find(|p| p.is_file())
}

/// Finds an input that ingest recorded: the override, else the recorded path
/// as given (relative to the working directory), else relative to the
/// measurement directory's parent.
fn locate(
    role: &str,
    flag: &str,
    override_path: &Option<PathBuf>,
    recorded: Option<&InputFile>,
    fit_dir: &Path,
) -> Result<(PathBuf, String), CalibrationError> {
    let sha = recorded.map(|r| r.sha256.clone());
    let path = match override_path {
        Some(p) => p.clone(),
        None => {
            let given = recorded.map(|r| r.path.as_str()).ok_or_else(|| {
                invalid(format!(
                    "the fit's summary does not record the {role} (fit a measurement table written by `skincal ingest`), pass {flag}"
                ))
            })?;
            recorded_file(given, fit_dir).ok_or_else(|| {
                invalid(format!(
                    "the {role} '{given}' that ingest used is not found from here: pass {flag}"
                ))
            })?
        }
    };
    let actual = crate::io::sha256_file(&path)?;
    if let Some(want) = sha
        && want != actual
    {
        return Err(invalid(format!(
            "{role} '{}' has changed since ingest (SHA-256 {actual:.12}… not {want:.12}…): pass the file ingest used",
            path.display()
        )));
    }
    Ok((path, actual))
}

/// The colours the fit's chart printed, from the measurement table the fit
/// read (checked against the SHA-256 it recorded): one reading per design
/// node, flagged patches left out. `None` when the table is not found from
/// here or holds no camera readings (a table of skincal before 0.2); a
/// table that changed since the fit, or that does not match the chart's
/// design, is refused.
fn reachable_colours(
    summary: &FitSummary,
    manifest: &Manifest,
    fit_dir: &Path,
) -> Result<Option<ReachableColours>, CalibrationError> {
    let Some(recorded) = summary.inputs.get("measurements") else {
        return Ok(None);
    };
    let Some(path) = recorded_file(&recorded.path, fit_dir) else {
        return Ok(None);
    };
    let bytes = crate::io::read_bytes(&path)?;
    if crate::io::sha256_hex(&bytes) != recorded.sha256 {
        return Err(invalid(format!(
            "the measurement table '{}' has changed since `skincal fit` read it: fit it again",
            path.display()
        )));
    }
    let table =
        crate::table::read_measurements_bytes(&path, &bytes).map_err(|e| invalid(e.to_string()))?;
    if table.rows.iter().any(|r| r.rgb.is_none()) {
        return Ok(None);
    }
    let levels = [
        manifest.spec.levels.melanin.count,
        manifest.spec.levels.hemoglobin.count,
    ];
    let index = |i: i64| usize::try_from(i).unwrap_or(usize::MAX);
    let patches = table.rows.iter().map(|r| {
        let clean = crate::table::measurement::raised_flags(&r.flags).is_empty();
        (
            [index(r.melanin_index), index(r.hemoglobin_index)],
            r.rgb.filter(|_| clean),
        )
    });
    ReachableColours::from_patches(levels, patches)
        .map(Some)
        .map_err(|e| invalid(format!("{}: {e}", path.display())))
}

/// Builds an unpublished calibration of one or more clear stacks, one fit
/// directory per stack (each fitted from a chart printed with its stack);
/// the first is the file's top level (see [`super::stacks`]). Every model
/// file is checked against the SHA-256 its fit recorded in summary.json
/// (see [`from_fit_dir`]).
pub fn from_fit_dirs(
    fit_dirs: &[PathBuf],
    options: &BuildOptions,
) -> Result<Calibration, CalibrationError> {
    let (first, rest) = fit_dirs
        .split_first()
        .ok_or_else(|| invalid("no fit directory given"))?;
    let mut custody = Custody::new("publish", &options.accept_modified)?;
    let top = from_fit_dir(first, options, &mut custody)?;
    let others = rest
        .iter()
        .map(|d| from_fit_dir(d, options, &mut custody))
        .collect::<Result<Vec<_>, _>>()?;
    custody.finish()?;
    top.merge(others)
}

/// Builds an unpublished calibration (name empty, version 0, unsealed).
///
/// The calibration seals only what the fit sealed: every model file is
/// checked by `custody` against the SHA-256 `summary.json` records of it
/// (refused when it differs or is not recorded, unless the user accepts it
/// as modified); the files the fit and this build accepted as modified are
/// listed in the calibration's `accepted_modified`.
pub fn from_fit_dir(
    fit_dir: &Path,
    options: &BuildOptions,
    custody: &mut Custody,
) -> Result<Calibration, CalibrationError> {
    let summary_path = fit_dir.join("summary.json");
    if !summary_path.is_file() {
        return Err(invalid(format!(
            "'{}' is not a fit directory (no summary.json): run `skincal fit` first",
            fit_dir.display()
        )));
    }
    let summary_text = crate::io::read_text(&summary_path)?;
    let summary =
        FitSummary::parse(&summary_path, &summary_text).map_err(|e| invalid(e.to_string()))?;
    let selected = options.method.unwrap_or(summary.best);
    if !summary.methods.iter().any(|m| m.method == selected) {
        let fitted: Vec<&str> = summary.methods.iter().map(|m| m.method.as_str()).collect();
        return Err(invalid(format!(
            "method {selected} was not fitted in {} (fitted: {})",
            fit_dir.display(),
            fitted.join(", ")
        )));
    }
    if !(2..=MAX_GRID).contains(&options.grid) {
        return Err(invalid(format!(
            "the baked grid needs 2..={MAX_GRID} nodes per axis, not {}",
            options.grid
        )));
    }
    let accepted_before = custody.accepted.len();
    let mut models = BTreeMap::new();
    for figures in &summary.methods {
        let mut load = |l: Layer| -> Result<FittedModel, CalibrationError> {
            let rel = figures
                .models
                .get(&l)
                .ok_or_else(|| invalid("the summary lists no model file"))?;
            let p = fit_dir.join(rel);
            let bytes = crate::io::read_bytes(&p)?;
            custody.check(&p, &bytes, &summary.seal_of(&summary_path, rel))?;
            serde_json::from_slice(&bytes)
                .map_err(|e| invalid(format!("{}: not a fitted model ({e})", p.display())))
        };
        models.insert(
            figures.method,
            LayerModels {
                melanin: load(Layer::Melanin)?,
                hemoglobin: load(Layer::Hemoglobin)?,
            },
        );
    }
    let ingest = summary.ingest_inputs.as_ref();
    let recorded = |role: &str| ingest.and_then(|i| i.inputs.get(role));
    let (target_path, target_sha) = locate(
        "target manifest",
        "--target",
        &options.target,
        recorded("target"),
        fit_dir,
    )?;
    let manifest = Manifest::read(&target_path).map_err(|e| invalid(e.to_string()))?;
    let (basis_path, basis_sha) = locate(
        "basis",
        "--basis",
        &options.basis,
        recorded("basis"),
        fit_dir,
    )?;
    let basis = BasisFile::from_json(&crate::io::read_text(&basis_path)?)
        .map_err(|e| invalid(format!("{}: {e}", basis_path.display())))?
        .basis;
    // A fit of a table without its ingest.json has no recorded transfer;
    // `skincal ingest` reads 16-bit and float photos (the charts') as linear.
    let transfer = ingest.map_or_else(|| "linear".to_string(), |i| i.radiometry.transfer.clone());
    let range = Range {
        c_m: summary.measured_range[&Layer::Melanin],
        c_h: summary.measured_range[&Layer::Hemoglobin],
    };

    let mut provenance: BTreeMap<String, InputFile> = summary.inputs.clone();
    provenance.insert(
        "fit_summary".into(),
        InputFile {
            path: summary_path.display().to_string(),
            sha256: crate::io::sha256_hex(summary_text.as_bytes()),
        },
    );
    provenance.insert(
        "target".into(),
        InputFile {
            path: target_path.display().to_string(),
            sha256: target_sha,
        },
    );
    provenance.insert(
        "basis".into(),
        InputFile {
            path: basis_path.display().to_string(),
            sha256: basis_sha,
        },
    );
    for role in ["white", "dark"] {
        if let Some(file) = recorded(role) {
            provenance.insert(role.into(), file.clone());
        }
    }
    for (i, photo) in ingest.into_iter().flat_map(|i| &i.photos).enumerate() {
        provenance.insert(format!("photo_{}", i + 1), photo.clone());
    }

    let mut calibration = Calibration {
        format: FORMAT.into(),
        schema_version: SCHEMA_VERSION.into(),
        calibration: String::new(),
        version: 0,
        created: crate::io::utc_timestamp(),
        producer: Producer {
            software: format!("skincal {}", env!("CARGO_PKG_VERSION")),
            git_commit: options.git_commit.clone(),
        },
        note: options.note.clone(),
        device: DeviceSetup {
            printer: options.printer.clone(),
            ink_set: options.ink_set.clone(),
            clear_ink: options.clear_ink.clone(),
            dpi: manifest.chart.dpi,
            profile: manifest.profile.clone(),
            stack: manifest.spec.stack,
        },
        basis,
        transfer,
        range,
        selected_method: selected,
        models,
        baked: BakedTable {
            c_m: Axis {
                min: 0.0,
                max: 1.0,
                count: 2,
            },
            c_h: Axis {
                min: 0.0,
                max: 1.0,
                count: 2,
            },
            interpolation: String::new(),
            melanin: Vec::new(),
            hemoglobin: Vec::new(),
        },
        out_of_range: OUT_OF_RANGE_RULE.into(),
        validation: Validation {
            scheme: summary.scheme,
            patches_used: summary.patches_used,
            methods: summary.methods.clone(),
            t_tests: summary.t_tests.clone(),
        },
        provenance,
        accepted_modified: summary
            .accepted_modified
            .iter()
            .chain(&custody.accepted[accepted_before..])
            .cloned()
            .collect(),
        grey: summary
            .shading
            .clone()
            .map(|chart_shading| super::GreyCalibration {
                grey_balance: manifest.spec.color.grey_balance,
                grey_offset: manifest.spec.color.grey_offset,
                grey_offset_tint: manifest.spec.color.grey_offset_tint,
                chart_shading,
            }),
        stacks: Vec::new(),
        refinements: Vec::new(),
        reachable: reachable_colours(&summary, &manifest, fit_dir)?,
        checksum: String::new(),
    };
    // The range and every model checked before the bake evaluates them.
    calibration.validate_models()?;
    let axis = |r: [f64; 2]| Axis {
        min: r[0],
        max: r[1],
        count: options.grid,
    };
    calibration.baked = BakedTable::bake(axis(range.c_m), axis(range.c_h), |nodes| {
        let p = calibration.predict(nodes);
        p.melanin.into_iter().zip(p.hemoglobin).collect()
    });
    calibration.validate()?;
    Ok(calibration)
}
