//! The demo's calibration loop: the same commands a user runs by hand, from
//! the printed chart to the photographed mockup, and the closed-loop check.

use std::path::{Path, PathBuf};
use std::time::Instant;

use skincal::capture::characterisation::CameraFile;
use skincal::closed_loop::{ClosedLoopFile, ComparisonFile, MockupComparison};
use skincal::io::write_all_atomic;
use skincal::sim::lab::{self, MOCKUP_CAMERA, PrintCamera};

use super::progress::Ui;
use super::{Failure, run_line};

/// Width of the printed mockup, mm.
const MOCKUP_WIDTH_MM: f64 = 60.0;
/// Name of the demo's calibration in `DIR/registry`.
pub const DEMO_CALIBRATION: &str = "demo-skin";

/// Runs one stage: prints `label`, its time, and the command it ran.
pub(super) fn stage(ui: &Ui, label: &str, args: &[String]) -> Result<(), Failure> {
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

/// A path as a command-line argument.
pub(super) fn s(p: &Path) -> String {
    p.display().to_string()
}

/// The grey balance fitted from two small charts
/// (`chart::spec::grey_balance_spec`, 6 × 6 levels, at the demo chart's
/// conversion and resolution) printed at grey balance 0 and
/// [`GREY_BALANCE_PROBE`], photographed, ingested and given to
/// `skincal grey-balance`: what a calibration engineer prints before the
/// calibration chart. Then the loop closed where the skin lies: a chart of
/// the same 6 × 6 size at the skin's levels (`--levels-from`) printed with
/// that balance, photographed, ingested and given to `grey-balance --chart`,
/// which refines the balance on its two-layer patches
/// (`grey-balance/grey-balance-refined.json`, what the calibration chart
/// is printed with). Last, the same small chart printed once more with the
/// refined balance and measured (`grey-balance/meas-skin-3`): its
/// response to its design is what the calibration chart's levels are
/// designed through (`target --measured-chart`).
/// `clear` (N1,N2,N3) overrides the spec's stack.
pub fn grey_balance(
    dir: &Path,
    seed: u64,
    clear: Option<[u32; 3]>,
    ui: &Ui,
) -> Result<GreyLoop, Failure> {
    let work = dir.join("grey-balance");
    let spec = work.join("spec.toml");
    // `target` takes its spec from a file.
    let text = skincal::chart::spec::grey_balance_spec().to_toml()?;
    skincal::io::write_all_atomic(&[(spec.clone(), text.into_bytes())])?;
    let seed_s = seed.to_string();
    let probe = format!("{GREY_BALANCE_PROBE},{GREY_BALANCE_PROBE}");
    let clear = clear.map(|[a, b, c]| format!("{a},{b},{c}"));
    // A 6 × 6 chart of the spec with the `design` arguments, printed,
    // photographed and ingested: its measurement directory.
    let small_chart = |label: &str, name: &str, design: &[String]| -> Result<String, Failure> {
        let (chart, photo, meas) = (
            work.join(format!("chart-{name}")),
            work.join(format!("photo-{name}")),
            work.join(format!("meas-{name}")),
        );
        let mut target: Vec<String> = [
            "target",
            "--spec",
            &s(&spec),
            "--basis",
            &s(&dir.join("basis.json")),
            "--profile",
            skincal::color::icc::FALLBACK_NAME,
            "--dpi",
            "720,1200",
        ]
        .map(String::from)
        .to_vec();
        target.extend(design.iter().cloned());
        target.extend(["-o".to_string(), s(&chart)]);
        if let Some(clear) = &clear {
            target.extend(["--clear".to_string(), clear.clone()]);
        }
        stage(ui, label, &target)?;
        photograph_and_ingest(dir, &chart, "1200x900", &seed_s, &photo, &[], &meas, ui)?;
        Ok(s(&meas))
    };
    let grey_balance = |charts: &[String], out: &Path| {
        let mut line = vec!["grey-balance".to_string()];
        line.extend(charts.iter().cloned());
        line.extend(["-o".to_string(), s(out)]);
        stage(ui, "grey-balance", &line)
    };
    let mut measured = Vec::new();
    for (name, balance) in [("a", "0,0"), ("b", probe.as_str())] {
        let design = ["--grey-balance".to_string(), balance.to_string()];
        measured.push(small_chart("grey chart", name, &design)?);
    }
    let mut balance = work.join("grey-balance.json");
    grey_balance(&measured, &balance)?;

    // The loop where the skin lies: a skin chart printed with the balance so
    // far, measured, the balance refined on every skin chart measured.
    let skin = dir.join("skin");
    let skin_chart = |round: usize, balance: &Path| {
        let design: Vec<String> = [
            "--levels-from",
            &s(&skin.join("skin.tiff")),
            "--white",
            &s(&skin.join("white.tiff")),
            "--dark",
            &s(&skin.join("dark.tiff")),
            "--grey-balance-from",
            &s(balance),
        ]
        .map(String::from)
        .to_vec();
        small_chart("skin chart", &format!("skin-{round}"), &design)
    };
    for round in 1..=SKIN_CHART_ROUNDS {
        let meas = skin_chart(round, &balance)?;
        measured.extend(["--chart".to_string(), meas]);
        balance = if round == SKIN_CHART_ROUNDS {
            work.join("grey-balance-refined.json")
        } else {
            work.join(format!("grey-balance-skin-{round}.json"))
        };
        grey_balance(&measured, &balance)?;
    }
    let response = PathBuf::from(skin_chart(SKIN_CHART_ROUNDS + 1, &balance)?);
    Ok(GreyLoop {
        refined: balance,
        response,
    })
}

/// What the demo's grey loop leaves for the calibration chart.
pub struct GreyLoop {
    /// The refined balance's file (`grey-balance-refined.json`).
    pub refined: PathBuf,
    /// The measurement directory of the skin chart printed with it, whose
    /// response designs the calibration chart's levels.
    pub response: PathBuf,
}

/// Prints and photographs the chart in `chart` (`camera` = WxH, `seed`)
/// into `photo` and ingests it with `DIR/basis.json` and the `extra`
/// ingest arguments into `meas`.
#[allow(clippy::too_many_arguments)]
fn photograph_and_ingest(
    dir: &Path,
    chart: &Path,
    camera: &str,
    seed: &str,
    photo: &Path,
    extra: &[&str],
    meas: &Path,
    ui: &Ui,
) -> Result<(), Failure> {
    let manifest = s(&chart.join("manifest.json"));
    let print = [
        "simulate",
        "print-photo",
        "--target",
        &manifest,
        "--camera-size",
        camera,
        "--seed",
        seed,
        "-o",
        &s(photo),
    ];
    stage(ui, "print-photo", &print.map(String::from))?;
    let mut ingest: Vec<String> = [
        "ingest",
        "--target",
        &manifest,
        "--basis",
        &s(&dir.join("basis.json")),
        "--photo",
        &s(&photo.join("chart.tiff")),
        "--white",
        &s(&photo.join("white.tiff")),
        "--dark",
        &s(&photo.join("dark.tiff")),
    ]
    .map(String::from)
    .to_vec();
    ingest.extend(extra.iter().map(|a| a.to_string()));
    ingest.extend(["-o".to_string(), s(meas)]);
    stage(ui, "ingest", &ingest)
}

/// Skin charts the demo's grey balance is refined on: the first printed
/// with the grey charts' balance, the second with the first refinement, so
/// that the second refinement measures the balance's effect at the skin's
/// levels. Measured on the brown skin, one round left the calibration
/// chart at k +0.24 (the grey charts' slope, extrapolated from their
/// levels 0..0.9 to the skin's 0.9..1.8, overstates the balance's effect).
const SKIN_CHART_ROUNDS: usize = 2;

/// The second grey balance the demo's grey-balance charts are printed at
/// (the first is 0): measured, it overshoots (the shading turns negative),
/// so the fitted balance lies between the two.
const GREY_BALANCE_PROBE: f64 = 0.3;

/// Print and photograph the chart, ingest, fit, publish, render the skin,
/// print and photograph the mockup and compare it with the skin photo; the
/// same for the conventional one-layer print.
pub fn calibration_loop(
    dir: &Path,
    fast: bool,
    seed: u64,
    method: Option<skincal::fit::MethodName>,
    ui: &Ui,
) -> Result<ClosedLoopFile, Failure> {
    let chart = dir.join("chart");
    let photos = dir.join("chart-photo");
    let camera = if fast { "1600x1200" } else { "2400x1800" };
    let seed_s = seed.to_string();
    let args = |v: &[&str]| v.iter().map(|a| a.to_string()).collect::<Vec<_>>();
    characterise_camera(dir, &seed_s, ui)?;
    let camera_json = s(&camera_file(&dir.join("camera")));
    photograph_and_ingest(
        dir,
        &chart,
        camera,
        &seed_s,
        &photos,
        &["--camera", &camera_json],
        &dir.join("meas"),
        ui,
    )?;
    let epochs = if fast { "3" } else { "30" };
    let mut fit = args(&[
        "fit",
        &s(&dir.join("meas")),
        "--epochs",
        epochs,
        "--seed",
        &seed_s,
        "-o",
        &s(&dir.join("fit")),
    ]);
    // A method fit leaves out by default (joint-inversion) is fitted when
    // it is the one to print with.
    if method.is_some() {
        let all: Vec<&str> = skincal::fit::MethodName::ALL
            .iter()
            .map(|m| m.as_str())
            .collect();
        fit.extend(["--methods".to_string(), all.join(",")]);
    }
    stage(ui, "fit", &fit)?;
    let registry = dir.join("registry");
    let mut publish = args(&[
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
    ]);
    if let Some(m) = method {
        publish.extend(["--method".to_string(), m.to_string()]);
    }
    stage(ui, "publish", &publish)?;
    let render = |out: &Path, conventional: bool| render_args(dir, out, conventional);
    stage(ui, "render", &render(&dir.join("mockup"), false))?;
    let calibrated = photograph_and_compare(dir, "mockup", seed, None, ui)?;

    // The paper's comparison: the skin photo's colour through a printing
    // ICC profile (the paper's Japan Color 2011 Coated; here the virtual
    // printer's vendor profile, perceptual, since the demo chart's
    // conversion is no profile file) into one CMYK layer, no calibration.
    stage(ui, "conventional", &render(&dir.join("conventional"), true))?;
    let conventional = photograph_and_compare(dir, "conventional", seed, None, ui)?;
    let floor = metric_floor(dir, "mockup", seed, ui)?;
    let first = skincal::calibration::registry::versions(&registry.join(DEMO_CALIBRATION))?
        .last()
        .copied()
        .unwrap_or(1);
    let refined = super::demo_refine::refinement_rounds(dir, seed, ui)?;
    let mut file = ClosedLoopFile::new(
        format!("{DEMO_CALIBRATION}@{first}"),
        MOCKUP_WIDTH_MM,
        calibrated,
        conventional,
        Some(floor),
    );
    file.refined = refined;
    file.write(&dir.join("closed-loop.json"))?;
    // Everything above is done and written; a report that cannot be drawn
    // (e.g. no font for the plots' labels) is a warning, not a lost demo.
    let report = stage(
        ui,
        "report",
        &args(&[
            "report",
            &s(&dir.join("fit")),
            "--calibration",
            &format!("{DEMO_CALIBRATION}@{first}"),
            "--registry",
            &s(&registry),
            "--closed-loop",
            &s(&dir.join("closed-loop.json")),
            "--camera",
            &s(&camera_file(&dir.join("camera"))),
            "-o",
            &s(&dir.join("report.html")),
        ]),
    );
    if let Err(f) = report {
        ui.warn(&format!("the report was not written: {:#}", f.error));
    }
    Ok(file)
}

/// `render` of the demo skin into `out` with the latest version of the
/// demo's calibration (or, `conventional`, through the printer's ICC
/// profile alone).
pub(super) fn render_args(dir: &Path, out: &Path, conventional: bool) -> Vec<String> {
    let skin = dir.join("skin");
    let mut line: Vec<String> = [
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
        &s(&dir.join("registry")),
        "--width-mm",
        &MOCKUP_WIDTH_MM.to_string(),
    ]
    .map(String::from)
    .to_vec();
    if conventional {
        line.push("--conventional".to_string());
    }
    line.extend(["-o".to_string(), s(out)]);
    line
}

/// Prints and photographs `DIR/{name}/manifest.json` into `DIR/{name}-photo`
/// (as `skincal simulate print-photo` does; `photo_seed` gives the camera
/// noise its own seed) and compares the photo with the
/// job's original into `DIR/{name}-compare` (as `skincal compare` does:
/// registered from the job's own marks). The lab's truth only measures
/// that registration's error, which is reported, and holds compare's
/// figure against the spectra (`simulate judge`, into
/// `DIR/{name}-compare/spectral.json`). The side-by-side images
/// go to `DIR/closed-loop/` as `{name}.png`, `{name}-delta-e00.{png,svg}`.
pub fn photograph_and_compare(
    dir: &Path,
    name: &str,
    seed: u64,
    photo_seed: Option<u64>,
    ui: &Ui,
) -> Result<MockupComparison, Failure> {
    let print = dir.join(name);
    let photo = dir.join(format!("{name}-photo"));
    stage(
        ui,
        "print-photo",
        &print_photo_args(&print, &photo, seed, &MOCKUP_CAMERA, photo_seed),
    )?;
    let compared = dir.join(format!("{name}-compare"));
    stage(
        ui,
        "compare",
        &compare_args(&print, &photo, &compared, &dir.join("camera"), &[]),
    )?;
    let (file, error) = lab::read_comparison(&compared, &photo)?;
    ui.say(&format!(
        "{:<12}         {name} found by its marks {error:.2} px from where the virtual lab put it (largest over the image; mark residuals up to {:.2} px)",
        "registration", file.registration.max_residual_px
    ));
    stage(
        ui,
        "judge",
        &[
            "simulate",
            "judge",
            "--job",
            &s(&print.join("manifest.json")),
            "--photo",
            &s(&photo),
            "--skin",
            &s(&dir.join("skin")),
            "--comparison",
            &s(&compared.join("comparison.json")),
            "-o",
            &s(&compared.join("spectral.json")),
        ]
        .map(String::from),
    )?;
    let judged = compared.join("spectral.json");
    // Written a moment ago by the demo itself: a refusal here is a bug.
    let j = skincal::sim::spectral_judge::SpectralJudgement::read(&judged)
        .map_err(Failure::internal)?;
    ui.say(&format!(
        "{:<12}         {name}: the regions' ΔE00 from the spectra D50 {:.2} (D65 {:.2}, A {:.2}), compare's camera-based {:.2}: {}",
        "judge",
        j.mean_d50,
        j.mean_d65,
        j.mean_a,
        j.camera_mean,
        if j.within_tolerance() {
            "the camera's figure holds".to_string()
        } else {
            format!(
                "the camera's figure is off by {:+.2}, the judge's own error (it reads the skin {:.2} and the print {:.2} from their spectra)",
                j.judge_error, j.camera_skin_error, j.camera_print_error
            )
        }
    ));
    let side = dir.join("closed-loop");
    let mut files = Vec::new();
    let mut images = vec![
        ("original.png", "original.png".to_string()),
        ("print.png", format!("{name}.png")),
        ("print-delta-e00.png", format!("{name}-delta-e00.png")),
        ("print-delta-e00.svg", format!("{name}-delta-e00.svg")),
    ];
    if file.comparison.gamut_floor.is_some() {
        images.push((
            "gamut-floor-delta-e00.png",
            format!("{name}-gamut-floor-delta-e00.png"),
        ));
    }
    for (from, to) in images {
        let bytes = std::fs::read(compared.join(from)).map_err(|e| {
            Failure::internal(anyhow::anyhow!("{}: {e}", compared.join(from).display()))
        })?;
        files.push((side.join(to), bytes));
    }
    write_all_atomic(&files)?;
    Ok(file.comparison)
}

/// The camera characterisation in `camera_dir`.
fn camera_file(camera_dir: &Path) -> std::path::PathBuf {
    camera_dir.join("camera.json")
}

/// Photographs the lab's colour checker with the mockups' camera
/// (`DIR/checker`) and characterises the camera from it (`DIR/camera`), as
/// a user does before comparing prints.
fn characterise_camera(dir: &Path, seed: &str, ui: &Ui) -> Result<(), Failure> {
    let (checker, camera) = (dir.join("checker"), dir.join("camera"));
    let args = |v: &[&str]| v.iter().map(|a| a.to_string()).collect::<Vec<_>>();
    stage(
        ui,
        "checker",
        &args(&[
            "simulate",
            "checker-photo",
            "--camera-size",
            "1600x1200",
            "--seed",
            seed,
            "-o",
            &s(&checker),
        ]),
    )?;
    stage(
        ui,
        "camera",
        &args(&[
            "camera",
            "--photo",
            &s(&checker.join("checker.tiff")),
            "--white",
            &s(&checker.join("white.tiff")),
            "--dark",
            &s(&checker.join("dark.tiff")),
            "-o",
            &s(&camera),
        ]),
    )?;
    let file = CameraFile::read(&camera_file(&camera))?;
    let m = file.selected_model();
    ui.say(&format!(
        "{:<12}         {} selected: ΔE00 on the checker {:.2} mean / {:.2} max, leave-one-out {:.2} / {:.2}",
        "camera",
        file.selected.name(),
        m.fit_delta_e00.mean,
        m.fit_delta_e00.max,
        m.loo_delta_e00.mean,
        m.loo_delta_e00.max
    ));
    Ok(())
}

/// `simulate print-photo` of the job in `print` into `photo` with
/// `camera` (the demo's mockups: [`MOCKUP_CAMERA`]), `seed` and, for a
/// second photo of the same print, the camera noise's own `photo_seed`.
fn print_photo_args(
    print: &Path,
    photo: &Path,
    seed: u64,
    camera: &PrintCamera,
    photo_seed: Option<u64>,
) -> Vec<String> {
    let mut args = vec![
        "simulate".to_string(),
        "print-photo".into(),
        "--target".into(),
        s(&print.join("manifest.json")),
    ];
    args.extend(camera.frame_flags());
    args.extend([
        "--seed".to_string(),
        seed.to_string(),
        "-o".into(),
        s(photo),
    ]);
    args.extend(camera.rotation_flags());
    if let Some(p) = photo_seed {
        args.extend(["--photo-seed".to_string(), p.to_string()]);
    }
    args
}

/// `compare` of the photo in `photo` of the job in `print` into `out`,
/// through the camera characterised in `DIR/camera` (`camera`), with `extra`.
fn compare_args(
    print: &Path,
    photo: &Path,
    out: &Path,
    camera: &Path,
    extra: &[String],
) -> Vec<String> {
    let mut args: Vec<String> = vec![
        "compare".into(),
        "--job".into(),
        s(&print.join("manifest.json")),
        "--photo".into(),
        s(&photo.join("chart.tiff")),
        "--white".into(),
        s(&photo.join("white.tiff")),
        "--dark".into(),
        s(&photo.join("dark.tiff")),
        "--camera".into(),
        s(&camera_file(camera)),
        "-o".into(),
        s(out),
    ];
    args.extend(extra.iter().cloned());
    args
}

/// The metric's floor: the print `DIR/{name}` photographed a second time
/// (the same print: the same seed for its defects, another camera noise,
/// rotated [`lab::FLOOR_ROTATION_DEG`] instead of 3°) into
/// `DIR/{name}-photo-2` and compared with its first photo (`skincal
/// compare --reference-photo`) into `DIR/{name}-floor`. What the closed
/// loop reports for a perfect print.
fn metric_floor(dir: &Path, name: &str, seed: u64, ui: &Ui) -> Result<MockupComparison, Failure> {
    let print = dir.join(name);
    let (first, second) = (
        dir.join(format!("{name}-photo")),
        dir.join(format!("{name}-photo-2")),
    );
    let camera = PrintCamera {
        rotation_deg: lab::FLOOR_ROTATION_DEG,
        ..MOCKUP_CAMERA
    };
    stage(
        ui,
        "print-photo",
        &print_photo_args(
            &print,
            &second,
            seed,
            &camera,
            Some(lab::floor_photo_seed(seed)),
        ),
    )?;
    let out = dir.join(format!("{name}-floor"));
    let reference = [
        "--reference-photo".to_string(),
        s(&first.join("chart.tiff")),
        "--reference-white".into(),
        s(&first.join("white.tiff")),
        "--reference-dark".into(),
        s(&first.join("dark.tiff")),
    ];
    stage(
        ui,
        "floor",
        &compare_args(&print, &second, &out, &dir.join("camera"), &reference),
    )?;
    Ok(ComparisonFile::read(&out.join("comparison.json"))?.comparison)
}
