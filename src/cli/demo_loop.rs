//! The demo's calibration loop: the same commands a user runs by hand, from
//! the printed chart to the photographed mockup, and the closed-loop check.

use std::path::Path;
use std::time::Instant;

use skincal::capture::photo_set::load_photo_set;
use skincal::chart::Manifest;
use skincal::closed_loop::{
    CLOSED_LOOP_FORMAT, CLOSED_LOOP_SCHEMA_VERSION, ClosedLoopFile, MockupComparison, Original,
    reflectance, side_by_side_pngs,
};
use skincal::io::write_all_atomic;
use skincal::pigment::PigmentBasis;
use skincal::sim::lab::compare_photographed;

use super::progress::Ui;
use super::separate::separation_outputs;
use super::{Failure, run_line};

/// Width of the printed mockup, mm.
const MOCKUP_WIDTH_MM: f64 = 60.0;
/// Name of the demo's calibration in `DIR/registry`.
pub const DEMO_CALIBRATION: &str = "demo-skin";

/// Runs one stage: prints `label`, its time, and the command it ran.
fn stage(ui: &Ui, label: &str, args: &[String]) -> Result<(), Failure> {
    ui.step(&format!("{label}: skincal {}", shown(args)));
    let t = Instant::now();
    run_line(args)?;
    ui.say(&format!(
        "{label:<12} {:>5.1} s   skincal {}",
        t.elapsed().as_secs_f64(),
        shown(args)
    ));
    Ok(())
}

/// Quotes an argument for display when it has spaces.
fn shown(args: &[String]) -> String {
    args.iter()
        .map(|a| {
            if a.contains(' ') {
                format!("'{a}'")
            } else {
                a.clone()
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

fn s(p: &Path) -> String {
    p.display().to_string()
}

/// Print and photograph the chart, ingest, fit, publish, render the skin,
/// print and photograph the mockup, separate it and compare with `original`
/// (the skin's maps separated from its photo averaged over ~0.5 mm).
pub fn calibration_loop(
    dir: &Path,
    original: &Original,
    basis: &PigmentBasis,
    fast: bool,
    seed: u64,
    ui: &Ui,
) -> Result<ClosedLoopFile, Failure> {
    let (chart, skin) = (dir.join("chart"), dir.join("skin"));
    let photos = dir.join("chart-photo");
    let camera = if fast { "1600x1200" } else { "2400x1800" };
    let seed_s = seed.to_string();
    let args = |v: &[&str]| v.iter().map(|a| a.to_string()).collect::<Vec<_>>();
    stage(
        ui,
        "print-photo",
        &args(&[
            "simulate",
            "print-photo",
            "--target",
            &s(&chart.join("manifest.json")),
            "--camera-size",
            camera,
            "--seed",
            &seed_s,
            "-o",
            &s(&photos),
        ]),
    )?;
    stage(
        ui,
        "ingest",
        &args(&[
            "ingest",
            "--target",
            &s(&chart.join("manifest.json")),
            "--basis",
            &s(&dir.join("basis.json")),
            "--photo",
            &s(&photos.join("chart.tiff")),
            "--white",
            &s(&photos.join("white.tiff")),
            "--dark",
            &s(&photos.join("dark.tiff")),
            "-o",
            &s(&dir.join("meas")),
        ]),
    )?;
    let epochs = if fast { "3" } else { "30" };
    stage(
        ui,
        "fit",
        &args(&[
            "fit",
            &s(&dir.join("meas")),
            "--epochs",
            epochs,
            "--seed",
            &seed_s,
            "-o",
            &s(&dir.join("fit")),
        ]),
    )?;
    let registry = dir.join("registry");
    stage(
        ui,
        "publish",
        &args(&[
            "publish",
            &s(&dir.join("fit")),
            "--registry",
            &s(&registry),
            "--name",
            DEMO_CALIBRATION,
            "--printer-model",
            "virtual ujf-like",
            "--note",
            "skincal demo",
        ]),
    )?;
    let mockup = dir.join("mockup");
    stage(
        ui,
        "render",
        &args(&[
            "render",
            &s(&skin.join("skin.tiff")),
            "--white",
            &s(&skin.join("white.tiff")),
            "--dark",
            &s(&skin.join("dark.tiff")),
            "--white-smooth",
            "3",
            "--calibration",
            DEMO_CALIBRATION,
            "--registry",
            &s(&registry),
            "--width-mm",
            &MOCKUP_WIDTH_MM.to_string(),
            "-o",
            &s(&mockup),
        ]),
    )?;
    let calibrated = photograph_and_compare(dir, "mockup", original, basis, &seed_s, ui)?;

    // The paper's comparison: the skin photo's colour through the ICC
    // profile into one CMYK layer, no calibration.
    ui.step("rendering the conventional single-layer mockup");
    let t = Instant::now();
    let (skin_image, radiometry) = load_photo_set(&skin, "skin.tiff", "skin photo")?;
    let reflectance = reflectance(&skin_image, &radiometry)?;
    let chart_manifest = Manifest::read(&chart.join("manifest.json"))?;
    let stack = skincal::chart::spec::StackSpec {
        n2: 0,
        n3: 0,
        ..chart_manifest.spec.stack
    };
    let job = skincal::render::render_conventional(
        &reflectance,
        skin_image.width,
        skin_image.height,
        &skincal::color::CmykConverter::fallback(),
        *basis,
        chart_manifest.chart.dpi,
        &skincal::render::RenderSettings {
            width_mm: MOCKUP_WIDTH_MM,
            stack,
            scan: skincal::halftone::Scan::Raster,
            source: s(&skin.join("skin.tiff")),
            calibration_id: "conventional".into(),
        },
    )?;
    let conventional_dir = dir.join("conventional");
    write_all_atomic(
        &job.files
            .into_iter()
            .map(|(n, b)| (conventional_dir.join(n), b))
            .collect::<Vec<_>>(),
    )?;
    ui.say(&format!(
        "{:<12} {:>5.1} s   the skin photo's sRGB through the built-in approximate CMYK conversion into one CMYK layer (the paper's comparison, which used a printing ICC profile) -> {}",
        "conventional",
        t.elapsed().as_secs_f64(),
        conventional_dir.display()
    ));
    let conventional = photograph_and_compare(dir, "conventional", original, basis, &seed_s, ui)?;
    let file = ClosedLoopFile {
        format: CLOSED_LOOP_FORMAT.into(),
        schema_version: CLOSED_LOOP_SCHEMA_VERSION.into(),
        calibration: format!("{DEMO_CALIBRATION} (latest in {})", registry.display()),
        mockup_width_mm: MOCKUP_WIDTH_MM,
        comparison: calibrated,
        conventional,
    };
    write_all_atomic(&[(
        dir.join("closed-loop.json"),
        serde_json::to_vec_pretty(&file).map_err(Failure::internal)?,
    )])?;
    // Everything above is done and written; a report that cannot be drawn
    // (e.g. no font for the plots' labels) is a warning, not a lost demo.
    let report = stage(
        ui,
        "report",
        &args(&[
            "report",
            &s(&dir.join("fit")),
            "--calibration",
            DEMO_CALIBRATION,
            "--registry",
            &s(&registry),
            "--closed-loop",
            &s(&dir.join("closed-loop.json")),
            "-o",
            &s(&dir.join("report.html")),
        ]),
    );
    if let Err(f) = report {
        ui.warn(&format!("the report was not written: {:#}", f.error));
    }
    Ok(file)
}

/// Prints and photographs `DIR/{name}/manifest.json` into `DIR/{name}-photo`
/// (as `skincal simulate print-photo` does), separates the photo with `basis`
/// into `DIR/{name}-maps` and compares it with `original`
/// ([`skincal::closed_loop`]); the side-by-side images go to `DIR/closed-loop/`.
pub fn photograph_and_compare(
    dir: &Path,
    name: &str,
    original: &Original,
    basis: &PigmentBasis,
    seed: &str,
    ui: &Ui,
) -> Result<MockupComparison, Failure> {
    let print = dir.join(name);
    let photo = dir.join(format!("{name}-photo"));
    let args = [
        "simulate",
        "print-photo",
        "--target",
        &s(&print.join("manifest.json")),
        "--camera-size",
        "1600x1200",
        "--rotation",
        "3",
        "--fill",
        "0.9",
        "--seed",
        seed,
        "-o",
        &s(&photo),
    ]
    .map(String::from);
    stage(ui, "print-photo", &args)?;
    ui.step(&format!("separating the photographed {name}"));
    let t = Instant::now();
    let compared = compare_photographed(&print, &photo, original, basis)?;
    let (mut files, _) = separation_outputs(
        &dir.join(format!("{name}-maps")),
        &compared.maps,
        basis,
        Default::default(),
    )?;
    let side = dir.join("closed-loop");
    files.extend(
        side_by_side_pngs(original, &compared, name)?
            .into_iter()
            .map(|(n, b)| (side.join(n), b)),
    );
    write_all_atomic(&files)?;
    ui.say(&format!(
        "{:<12} {:>5.1} s   {name} photo separated with the basis and compared with the original maps",
        "compare",
        t.elapsed().as_secs_f64()
    ));
    Ok(compared.comparison)
}
