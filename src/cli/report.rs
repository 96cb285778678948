//! `skincal report`: a fit as one self-contained HTML file, plus each plot as SVG.

use std::path::{Path, PathBuf};

use clap::Args;
use skincal::io::write_all_atomic;
use skincal::report::{Locations, Sources, Tolerances, build};

use super::Failure;
use super::progress::Ui;
use super::render::load_calibration;

/// Write a self-contained HTML report of a fit (plots inline, opens offline).
///
/// Sections: 1 inputs, 2 the chart (previews, designed vs measured
/// concentrations), 3 separation (the density-plane figure), 4 methods (RMSE
/// bars with the paper's figures, per-channel table, predicted vs target,
/// per-patch error maps, error distributions), 5 the network's curves, 6 the
/// t-tests, 7 the calibration, 8 the closed loop when --closed-loop is
/// given, 9 a printed job with --comparison, and 10 the verification (per
/// region or checker patch the reference and reproduced colour with ΔE00,
/// worst first, pass or fail against --tolerance-mean/--tolerance-max)
/// when there is one of those or --camera. The measurement and target directories are found from the fit's
/// records; pass --meas / --target when they have moved. Every plot is also
/// written as its own SVG into `<report name>-plots/` next to the HTML.
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  skincal report fit -o report.html\n  skincal report fit --meas meas --target chart/manifest.json --calibration ujf-skin --registry cal -o report.html\n  skincal report demo-out/fit --closed-loop demo-out/closed-loop.json -o demo-out/report.html\n  skincal report fit --comparison cmp/comparison.json --camera camera/camera.json -o report.html"
)]
pub struct ReportArgs {
    /// Fit directory written by `skincal fit` (summary.json, loo.parquet).
    #[arg(value_name = "FIT_DIR")]
    pub fit_dir: PathBuf,

    /// Measurement directory (measurements.parquet, ingest.json, overlay.png); default: the one the fit read.
    #[arg(long, value_name = "MEAS_DIR")]
    pub meas: Option<PathBuf>,

    /// The chart's manifest.json, as in ingest and publish (its directory,
    /// the old meaning, is still accepted); default: the one ingest read.
    #[arg(long, value_name = "manifest.json")]
    pub target: Option<PathBuf>,

    /// The published calibration to cite: NAME[@VERSION] (with --registry) or a file.
    #[arg(long, value_name = "NAME[@V]|FILE")]
    pub calibration: Option<String>,

    /// Registry directory for --calibration NAME[@V].
    #[arg(long, value_name = "DIR", env = "SKINCAL_REGISTRY")]
    pub registry: Option<PathBuf>,

    /// closed-loop.json written by `skincal demo`: adds the closed-loop section.
    #[arg(long, value_name = "FILE")]
    pub closed_loop: Option<PathBuf>,

    /// comparison.json written by `skincal compare`: adds a section for that
    /// printed job against its original (the images beside the file).
    #[arg(long, value_name = "comparison.json")]
    pub comparison: Option<PathBuf>,

    /// camera.json written by `skincal camera`: adds its checker's patches
    /// to the verification section.
    #[arg(long, value_name = "camera.json")]
    pub camera: Option<PathBuf>,

    /// Verification: the largest mean CIEDE2000 of a set that passes.
    #[arg(long, value_name = "DE00", default_value_t = Tolerances::default().mean_delta_e00, value_parser = positive)]
    pub tolerance_mean: f64,

    /// Verification: the largest single CIEDE2000 of a set that passes.
    #[arg(long, value_name = "DE00", default_value_t = Tolerances::default().max_delta_e00, value_parser = positive)]
    pub tolerance_max: f64,

    /// Read this file although it differs from what the stage that wrote
    /// it recorded (a measurement table against its ingest.json, loo.parquet
    /// against summary.json): for a file you changed on purpose. Repeat for
    /// several files.
    #[arg(long, value_name = "FILE")]
    pub accept_modified: Vec<PathBuf>,

    /// The HTML file to write.
    #[arg(short, long, value_name = "REPORT.html")]
    pub output: PathBuf,
}

/// A tolerance: a finite number > 0.
fn positive(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("'{text}' is not a ΔE00 > 0, e.g. 1.5")),
    }
}

/// The directory the separate SVGs go to: `report.html` -> `report-plots/`.
pub fn plots_dir(output: &Path) -> PathBuf {
    let stem = output
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "report".into());
    output.with_file_name(format!("{stem}-plots"))
}

/// Runs `skincal report`.
pub fn run(args: ReportArgs, ui: &Ui) -> Result<(), Failure> {
    if args.output.is_dir() {
        return Err(Failure::user(anyhow::anyhow!(
            "-o '{}' is a directory: name the HTML file, e.g. -o {}",
            args.output.display(),
            args.output.join("report.html").display()
        )));
    }
    let calibration = match &args.calibration {
        Some(reference) => Some(load_calibration(reference, args.registry.as_ref())?),
        None => None,
    };
    ui.step("reading the fit and its inputs");
    let locations = Locations {
        meas_dir: args.meas.clone(),
        // One meaning of --target across commands: the manifest; the
        // report reads the chart's directory beside it.
        target_dir: args.target.as_ref().map(|t| {
            if t.is_dir() {
                t.clone()
            } else {
                t.parent().map(PathBuf::from).unwrap_or_default()
            }
        }),
        closed_loop: args.closed_loop.clone(),
        comparison: args.comparison.clone(),
        camera: args.camera.clone(),
        accept_modified: args.accept_modified.clone(),
    };
    let mut sources = Sources::load(&args.fit_dir, &locations, calibration)?;
    sources.tolerances = Tolerances {
        mean_delta_e00: args.tolerance_mean,
        max_delta_e00: args.tolerance_max,
    };
    for m in &sources.missing {
        ui.warn(&format!("not found: {m}"));
    }
    for w in &sources.custody.warnings {
        ui.warn(w);
    }
    ui.step("drawing the plots");
    let report = build(&sources)?;
    let plots = plots_dir(&args.output);
    let mut files = vec![(args.output.clone(), report.html.into_bytes())];
    files.extend(
        report
            .plots
            .iter()
            .map(|p| (plots.join(&p.name), p.svg.clone().into_bytes())),
    );
    write_all_atomic(&files)?;
    ui.clear();
    let size = files[0].1.len();
    ui.say(&format!(
        "wrote {} ({:.1} MB, self-contained) and {} plots as SVG in {}/",
        args.output.display(),
        size as f64 / 1e6,
        report.plots.len(),
        plots.display()
    ));
    Ok(())
}
