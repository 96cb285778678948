//! `skincal publish`, `skincal verify`, `skincal calibrations`: the calibration
//! registry from the command line.

use std::path::{Path, PathBuf};

use clap::{Args, Subcommand};
use skincal::calibration::build::{BuildOptions, from_fit_dirs};
use skincal::calibration::registry::{self, publish, read_index, repair, resolve, verify};
use skincal::calibration::{Calibration, CalibrationRef};
use skincal::fit::MethodName;

use super::Failure;
use super::progress::Ui;

/// Publish a fit as the next version of a named calibration in a registry.
///
/// Several fit directories, one per clear stack (each fitted from a chart
/// printed with its stack, e.g. from `skincal target --clear-series`), make
/// one file that holds every stack's models; the first is its default.
/// Writes REGISTRY/NAME/vNNNN.json (never overwritten; versions from 1) and
/// updates REGISTRY/NAME/index.json. The file holds every fitted model, the
/// selected method (best leave-one-out RMSE unless --method), a 65 x 65
/// baked table, the basis, the device and stack, the validation figures and
/// the SHA-256 of every input, sealed by a checksum.
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  skincal publish fit --registry /shared/calibrations --name ujf-skin --printer-model 'UJF-6042' --note 'new white ink'\n  skincal publish fit --registry cal --name ujf-skin --method mlp\n  skincal publish fit-1-2-4 fit-1-6-6 --registry cal --name ujf-skin-stacks\n  skincal publish fit --registry cal --name ujf-skin --accept-modified fit/models/lut-melanin.json"
)]
pub struct PublishArgs {
    /// The fit directory written by `skincal fit`; one per clear stack for
    /// a stack-aware calibration (the first is the default stack).
    #[arg(value_name = "FIT_DIR", required = true, num_args = 1..)]
    pub fit: Vec<PathBuf>,
    /// The registry directory (created if absent).
    #[arg(long, value_name = "DIR", env = "SKINCAL_REGISTRY")]
    pub registry: PathBuf,
    /// Calibration name: 1-64 letters, digits, '.', '_', '-', starting with
    /// a letter or digit; no trailing '.', no Windows device name (NUL,
    /// COM1, ...), not index.json or vNNNN.json.
    #[arg(long)]
    pub name: String,
    /// Select this method instead of the best by LOO RMSE.
    #[arg(long)]
    pub method: Option<MethodName>,
    /// A note stored in the file and the index.
    #[arg(long)]
    pub note: Option<String>,
    /// Printer model, recorded in the file (e.g. 'UJF-6042 MkII'); free
    /// text (`simulate --printer` names a virtual printer instead). The old
    /// spelling --printer is accepted for one release.
    #[arg(
        long = "printer-model",
        alias = "printer",
        value_name = "TEXT",
        default_value = "unspecified"
    )]
    pub printer: String,
    /// Ink set, recorded in the file (e.g. 'LH-100').
    #[arg(long, default_value = "unspecified")]
    pub ink_set: String,
    /// Clear ink, recorded in the file.
    #[arg(long, default_value = "unspecified")]
    pub clear_ink: String,
    /// The chart's manifest.json, if the path ingest recorded is not reachable from here.
    #[arg(long, value_name = "manifest.json")]
    pub target: Option<PathBuf>,
    /// The basis.json ingest used, likewise.
    #[arg(long, value_name = "basis.json")]
    pub basis: Option<PathBuf>,
    /// Publish this model file although it differs from what `skincal fit`
    /// recorded of it in summary.json (a model you changed on purpose); it
    /// is listed, with its SHA-256, in the calibration's
    /// `accepted_modified`. Repeat for several files.
    #[arg(long, value_name = "FILE")]
    pub accept_modified: Vec<PathBuf>,
}

/// Runs `skincal publish`.
pub fn run_publish(args: PublishArgs, ui: &Ui) -> Result<(), Failure> {
    registry::validate_name(&args.name)?;
    let dirs: Vec<String> = args.fit.iter().map(|d| d.display().to_string()).collect();
    ui.step(&format!(
        "building the calibration from {}",
        dirs.join(", ")
    ));
    let calibration = from_fit_dirs(
        &args.fit,
        &BuildOptions {
            method: args.method,
            note: args.note.clone(),
            printer: args.printer.clone(),
            ink_set: args.ink_set.clone(),
            clear_ink: args.clear_ink.clone(),
            target: args.target.clone(),
            basis: args.basis.clone(),
            accept_modified: args.accept_modified.clone(),
            ..Default::default()
        },
    )?;
    for a in &calibration.accepted_modified {
        ui.warn(&format!(
            "{} is not what its writer recorded (accepted as modified at `skincal {}`): listed in the calibration's accepted_modified",
            a.file, a.accepted_by
        ));
    }
    ui.step("publishing");
    let published = publish(&args.registry, &args.name, calibration)?;
    ui.clear();
    for repair in &published.repairs {
        eprintln!("repaired: {repair}");
    }
    let c = &published.calibration;
    let stacks: Vec<String> = c
        .stacks_held()
        .iter()
        .map(skincal::calibration::stacks::clear_label)
        .collect();
    ui.say(&format!(
        "published {} ({}, method {}, clear stack{} {}) -> {}",
        c.id(),
        &c.checksum[..12],
        c.selected_method,
        if stacks.len() > 1 { "s" } else { "" },
        stacks.join(" and "),
        published.file.display()
    ));
    Ok(())
}

/// Check calibration files, a calibration's versions, or a whole registry.
///
/// Verifies every file's checksum, schema version, shapes and ranges, that
/// no version file is a link, and that index.json matches the files. Reports every
/// problem found; exit code 2 if there is any.
///
/// With --repair, first mends what an interrupted publish can leave behind:
/// removes stray temporary files and rebuilds index.json from the version
/// files (a version a killed publish wrote but did not list is listed).
/// Version files are never changed or deleted.
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  skincal verify /shared/calibrations\n  skincal verify /shared/calibrations/ujf-skin/v0003.json\n  skincal verify --repair /shared/calibrations"
)]
pub struct VerifyArgs {
    /// A calibration file, a REGISTRY/NAME directory or a registry.
    #[arg(value_name = "FILE|DIR")]
    pub path: PathBuf,
    /// Rebuild index.json from the version files and remove stray
    /// temporary files before verifying.
    #[arg(long)]
    pub repair: bool,
}

/// Runs `skincal verify`.
pub fn run_verify(args: VerifyArgs, ui: &Ui) -> Result<(), Failure> {
    if args.repair && args.path.is_dir() {
        for done in repair(&args.path)? {
            ui.say(&format!("repaired: {done}"));
        }
    }
    let problems = verify(&args.path);
    if problems.is_empty() {
        ui.say(&format!("{}: ok", args.path.display()));
        return Ok(());
    }
    for p in &problems {
        eprintln!("problem: {p}");
    }
    Err(Failure::user(anyhow::anyhow!(
        "{} problem(s) found in {}",
        problems.len(),
        args.path.display()
    )))
}

/// List, show and compare the calibrations of a registry.
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  skincal calibrations --registry cal list\n  skincal calibrations --registry cal show ujf-skin@2\n  skincal calibrations --registry cal diff ujf-skin@1 ujf-skin@2"
)]
pub struct CalibrationsArgs {
    /// The registry directory (before or after the subcommand; required).
    #[arg(long, value_name = "DIR", env = "SKINCAL_REGISTRY", global = true)]
    pub registry: Option<PathBuf>,
    #[command(subcommand)]
    pub command: CalibrationsCommand,
}

#[derive(Debug, Subcommand)]
pub enum CalibrationsCommand {
    /// Every calibration and its versions (date, method, LOO RMSE, note).
    #[command(after_help = "Example:\n  skincal calibrations --registry /shared/calibrations list")]
    List,
    /// One calibration: NAME (latest) or NAME@VERSION.
    #[command(
        after_help = "Examples:\n  skincal calibrations --registry cal show ujf-skin\n  skincal calibrations --registry cal show ujf-skin@2"
    )]
    Show { reference: String },
    /// What changed between two calibrations: method, figures, basis, stack, device.
    #[command(
        after_help = "Example:\n  skincal calibrations --registry cal diff ujf-skin@1 ujf-skin@2"
    )]
    Diff { a: String, b: String },
}

fn load_ref(registry: &Path, reference: &str) -> Result<Calibration, Failure> {
    let path = match CalibrationRef::parse(reference)? {
        CalibrationRef::File(p) => p,
        CalibrationRef::Registry { name, version } => resolve(registry, &name, version)?,
    };
    Ok(Calibration::load(&path)?)
}

fn rmse_of(c: &Calibration, m: MethodName) -> Option<(f64, f64, f64)> {
    c.validation
        .methods
        .iter()
        .find(|f| f.method == m)
        .map(|f| (f.melanin.scores.rmse, f.hemoglobin.scores.rmse, f.both.rmse))
}

/// Angle between the two pigment vectors, degrees.
fn basis_angle(c: &Calibration) -> f64 {
    let (a, b) = (c.basis.melanin, c.basis.hemoglobin);
    let dot: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
    dot.clamp(-1.0, 1.0).acos().to_degrees()
}

fn describe(c: &Calibration) -> Vec<(String, String)> {
    let s = c.device.stack;
    let mut rows = vec![
        ("calibration".to_string(), c.id()),
        ("created".into(), c.created.clone()),
        ("note".into(), c.note.clone().unwrap_or_default()),
        ("checksum".into(), c.checksum.clone()),
        ("producer".into(), c.producer.software.clone()),
        ("printer".into(), c.device.printer.clone()),
        ("ink set".into(), c.device.ink_set.clone()),
        ("clear ink".into(), c.device.clear_ink.clone()),
        (
            "dpi".into(),
            format!("{} x {}", c.device.dpi[0], c.device.dpi[1]),
        ),
        ("profile".into(), c.device.profile.description.clone()),
        (
            "stack".into(),
            format!("n1 {}, n2 {}, n3 {}, white {}", s.n1, s.n2, s.n3, s.white),
        ),
        ("basis melanin".into(), format!("{:.4?}", c.basis.melanin)),
        (
            "basis hemoglobin".into(),
            format!("{:.4?}", c.basis.hemoglobin),
        ),
        ("basis angle".into(), format!("{:.2}°", basis_angle(c))),
        (
            "range c_m".into(),
            format!("{:.4} .. {:.4}", c.range.c_m[0], c.range.c_m[1]),
        ),
        (
            "range c_h".into(),
            format!("{:.4} .. {:.4}", c.range.c_h[0], c.range.c_h[1]),
        ),
        ("selected method".into(), c.selected_method.to_string()),
        ("patches".into(), c.validation.patches_used.to_string()),
    ];
    for (role, label) in [
        ("measurements", "measurements"),
        ("ingest", "ingest record"),
        ("fit_summary", "fit summary"),
    ] {
        if let Some(f) = c.provenance.get(role) {
            rows.push((label.into(), format!("{} (SHA-256 {})", f.path, f.sha256)));
        }
    }
    for a in &c.accepted_modified {
        rows.push((
            "accepted modified".into(),
            format!(
                "{} (SHA-256 {}, recorded {}; accepted at `skincal {}`)",
                a.file,
                a.sha256,
                a.recorded_sha256.as_deref().unwrap_or("none"),
                a.accepted_by
            ),
        ));
    }
    for (i, other) in c.stacks.iter().enumerate() {
        let (a, b, both) = other
            .validation
            .methods
            .iter()
            .find(|f| f.method == other.selected_method)
            .map_or((f64::NAN, f64::NAN, f64::NAN), |f| {
                (f.melanin.scores.rmse, f.hemoglobin.scores.rmse, f.both.rmse)
            });
        let t = other.stack;
        rows.push((
            format!("stack {}", i + 2),
            format!(
                "n1 {}, n2 {}, n3 {}: {} (LOO RMSE melanin {a:.4}, hemoglobin {b:.4}, both {both:.4}), {} patches, range c_m {:.4} .. {:.4}, c_h {:.4} .. {:.4}",
                t.n1,
                t.n2,
                t.n3,
                other.selected_method,
                other.validation.patches_used,
                other.range.c_m[0],
                other.range.c_m[1],
                other.range.c_h[0],
                other.range.c_h[1]
            ),
        ));
    }
    if let Some(g) = &c.grey {
        rows.push((
            "grey balance".into(),
            format!(
                "melanin {:.3}, hemoglobin {:.3}; chart shading k mean {:+.3}, RMS {:.3}",
                g.grey_balance[0], g.grey_balance[1], g.chart_shading.mean, g.chart_shading.rms
            ),
        ));
    }
    for m in c.models.keys() {
        if let Some((a, b, both)) = rmse_of(c, *m) {
            rows.push((
                format!("LOO RMSE {m}"),
                format!("melanin {a:.4}, hemoglobin {b:.4}, both {both:.4}"),
            ));
        }
    }
    rows
}

/// Runs `skincal calibrations`.
pub fn run_calibrations(args: CalibrationsArgs, ui: &Ui) -> Result<(), Failure> {
    // Optional to clap (a global option cannot be required), required here.
    let registry = args.registry.ok_or_else(|| {
        Failure::user(anyhow::anyhow!(
            "which registry? Give --registry DIR (before or after the subcommand) or set SKINCAL_REGISTRY"
        ))
    })?;
    match args.command {
        CalibrationsCommand::List => {
            let names = registry::names(&registry)?;
            if names.is_empty() {
                ui.say(&format!("{}: no calibrations yet", registry.display()));
            }
            for name in names {
                let index = read_index(&registry.join(&name), &name)?;
                ui.say(&name);
                for e in index.versions {
                    ui.say(&format!(
                        "  v{:<4} {}  {:<17} LOO RMSE {:.4}  {}",
                        e.version,
                        e.created,
                        e.method,
                        e.loo_rmse,
                        e.note.unwrap_or_default()
                    ));
                }
            }
        }
        CalibrationsCommand::Show { reference } => {
            let c = load_ref(&registry, &reference)?;
            for (k, v) in describe(&c) {
                ui.say(&format!("{k:<20} {v}"));
            }
        }
        CalibrationsCommand::Diff { a, b } => {
            let (ca, cb) = (load_ref(&registry, &a)?, load_ref(&registry, &b)?);
            let (da, db) = (describe(&ca), describe(&cb));
            let mut same = 0;
            for (k, va) in &da {
                let vb = db
                    .iter()
                    .find(|(kb, _)| kb == k)
                    .map(|(_, v)| v.clone())
                    .unwrap_or_default();
                if *va == vb {
                    same += 1;
                } else if !matches!(k.as_str(), "calibration" | "checksum" | "created") {
                    ui.say(&format!("{k:<20} {va}\n{:<20} {vb}", ""));
                }
            }
            ui.say(&format!(
                "basis angle change   {:+.2}° ; {same} other fields equal",
                basis_angle(&cb) - basis_angle(&ca)
            ));
        }
    }
    Ok(())
}
