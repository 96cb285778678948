//! `skincal demo`: the main job on the embedded default, with no input files.
//!
//! At this stage: a synthetic skin photo with known pigment maps, basis
//! estimation and separation on it, a comparison with the truth, and the
//! printable chart made with the estimated basis (at a reduced resolution).

use std::collections::BTreeMap;
use std::path::PathBuf;

use clap::Args;
use skincal::capture::image_file::encode_rgb16_tiff;
use skincal::capture::{Radiometry, Region, Samples, WhiteReference};
use skincal::color::CmykConverter;
use skincal::color::Transfer;
use skincal::io::write_all_atomic;
use skincal::pigment::{BasisFile, EstimationOptions};
use skincal::sim::{SkinOptions, synthesize_skin};
use skincal::stats::pearson;
use skincal::target::{ChartLevels, ChartSpec, build_target};

use super::Failure;
use super::basis::{estimate, print_basis};
use super::progress::Ui;
use super::separate::{separate, separation_outputs};

/// Plate resolution of the demo chart, dpi (x, y): a quarter of the printer's.
const DEMO_CHART_DPI: [u32; 2] = [180, 300];

/// Run the whole pipeline on a built-in synthetic skin photo (no input files needed).
///
/// Synthesises a 640x480 16-bit skin photo with known melanin, hemoglobin and
/// shading (seeded), estimates the pigment basis from it, separates it,
/// compares the results with the truth, and makes the 900-patch chart.
#[derive(Debug, Args)]
#[command(after_help = "Example:\n  skincal demo -o demo-out")]
pub struct DemoArgs {
    /// Output directory.
    #[arg(short, long, value_name = "DIR", default_value = "skincal-demo")]
    pub output: PathBuf,

    /// Seed of the synthetic skin.
    #[arg(long, default_value_t = 2026)]
    pub seed: u64,
}

/// Runs `skincal demo`.
pub fn run(args: DemoArgs, ui: &Ui) -> Result<(), Failure> {
    let dir = &args.output;
    ui.step("synthesising a skin photo");
    let options = SkinOptions {
        seed: args.seed,
        ..SkinOptions::demo()
    };
    let skin = synthesize_skin(&options);
    let image = &skin.image;
    let mut radiometry = Radiometry::new(Transfer::Linear);
    radiometry.white = WhiteReference::Level([options.exposure; 3]);
    let region = Region::new(image.width, image.height, None, None)?;

    let (basis, report) = estimate(
        image,
        &radiometry,
        &region,
        &EstimationOptions::default(),
        ui,
    )?;
    let maps = separate(image, &radiometry, &basis, ui)?;

    ui.step("writing outputs");
    let white = format!("{}", options.exposure);
    let provenance = BTreeMap::from([
        (
            "image".to_string(),
            dir.join("skin.tiff").display().to_string(),
        ),
        ("transfer".to_string(), "linear".to_string()),
        ("white_level".to_string(), white.clone()),
        ("synthetic_seed".to_string(), args.seed.to_string()),
    ]);
    let (mut files, _) = separation_outputs(&dir.join("maps"), &maps, &basis, provenance.clone())?;
    let Samples::U16 { data, .. } = &image.samples else {
        return Err(Failure::internal(anyhow::anyhow!(
            "the synthetic photo is not 16-bit"
        )));
    };
    files.push((
        dir.join("skin.tiff"),
        encode_rgb16_tiff(image.width, image.height, data)?,
    ));
    files.push((
        dir.join("basis.json"),
        BasisFile::new(basis, Some(report.clone()), provenance)
            .to_json()
            .into_bytes(),
    ));
    ui.step("making the chart");
    let mut spec = ChartSpec::default_spec();
    spec.layout.dpi = DEMO_CHART_DPI;
    let chart = build_target(
        &spec,
        &ChartLevels::from_spec(&spec),
        &basis,
        &CmykConverter::fallback(),
        &[],
    )?;
    let chart_dir = dir.join("chart");
    files.extend(
        chart
            .files
            .into_iter()
            .map(|(name, bytes)| (chart_dir.join(name), bytes)),
    );
    let truth = BasisFile::new(
        options.basis,
        None,
        BTreeMap::from([("note".into(), "true basis of the synthetic photo".into())]),
    );
    files.push((dir.join("truth-basis.json"), truth.to_json().into_bytes()));
    write_all_atomic(&files)?;
    ui.clear();

    ui.say(&format!(
        "synthetic skin photo: {}x{} pixels, 12-bit sensor noise, seed {}",
        image.width, image.height, args.seed
    ));
    print_basis(ui, &basis, &report);
    let off = |a: [f64; 3], b: [f64; 3]| {
        let dot: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
        dot.clamp(-1.0, 1.0).acos().to_degrees()
    };
    ui.say(&format!(
        "vs truth    melanin vector off by {:.2}°, hemoglobin by {:.2}°",
        off(basis.melanin, options.basis.melanin),
        off(basis.hemoglobin, options.basis.hemoglobin)
    ));
    let r = |a: &[f32], b: &[f32]| pearson(a, b).unwrap_or(f64::NAN);
    ui.say(&format!(
        "            map correlation with the truth: melanin r = {:.4}, hemoglobin r = {:.4}, shading r = {:.4}",
        r(&maps.melanin, &skin.melanin),
        r(&maps.hemoglobin, &skin.hemoglobin),
        r(&maps.shading, &skin.shading)
    ));
    ui.say(&format!(
        "chart       {} patches, {:.0} x {:.0} mm, plates at {} x {} dpi (a real print uses 720 x 1200 and the printer's ICC profile)",
        chart.manifest.patches.len(),
        chart.manifest.chart.width_mm,
        chart.manifest.chart.height_mm,
        DEMO_CHART_DPI[0],
        DEMO_CHART_DPI[1]
    ));
    ui.say(&format!(
        "wrote {0}/skin.tiff, {0}/basis.json, {0}/truth-basis.json, {0}/maps/ and {0}/chart/",
        dir.display()
    ));
    ui.say(&format!(
        "the same by hand: skincal basis {0}/skin.tiff --white-level {white} -o basis.json && skincal separate {0}/skin.tiff --basis basis.json --white-level {white} -o maps && skincal target --basis basis.json --dpi 180,300 -o chart",
        dir.display()
    ));
    Ok(())
}
