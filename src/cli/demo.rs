//! `skincal demo`: the whole calibration on the embedded default, with no
//! input files, each stage the command a user runs (printed with its time).
//!
//! A synthetic spectral skin photo (640 × 480, the studio camera's 14-bit
//! noise, vignetting; with its white reference and dark frame: `simulate
//! skin`), its basis and maps (`basis`, `separate`), compared with the
//! truth maps, the grey balance from two 6 × 6 charts (photographed at
//! 1200 × 900), and the 900-patch chart at the printer's 720 × 1200 dpi
//! with levels from the skin (`target --levels-from`); then the
//! calibration loop of [`super::demo_loop`] (the chart photographed at
//! 2400 × 1800, 1600 × 1200 with `--fast`; the camera characterised on a
//! 1600 × 1200 photo of the colour checker; the mockups photographed at
//! 2400 × 1800 with the studio sensor).

use std::path::PathBuf;

use clap::Args;
use skincal::capture::image_file::load_map;
use skincal::closed_loop::MapAgreement;
use skincal::closed_loop::gamut_floor::{
    AppearanceVerdict, FLOOR_JUDGED_ABOVE, FLOOR_MARGIN, TARGET_MEAN, TARGET_P95,
    appearance_verdict,
};
use skincal::stats::pearson;

use super::Failure;
use super::demo_loop::{s, stage};
use super::demo_refine::REFINEMENT_ROUNDS;
use super::progress::Ui;
use skincal::color::icc::FALLBACK_NAME;

/// Plate resolution of the demo chart and mockup, dpi (x, y): the printer's own
/// (at a quarter of it, halftone noise dominated the closed loop: melanin
/// RMSE 23 % of range instead of 7 %).
const DEMO_CHART_DPI: [u32; 2] = [720, 1200];
/// Size of the demo skin photo, pixels.
const DEMO_SKIN_SIZE: (usize, usize) = (640, 480);

/// Run the whole pipeline on a built-in synthetic skin photo (no input files needed).
///
/// Renders a 640x480 palm-like skin photo with a spectral two-layer skin model
/// from known melanin, hemoglobin and shading maps (seeded; 14-bit studio
/// camera noise, vignetting, with white reference and dark frame), estimates
/// the pigment basis from it, separates it, compares the maps with the
/// truth, fits the grey balance from two small grey charts and two small
/// skin charts, prints a third skin chart with that balance, makes the
/// 900-patch chart with levels from the skin designed through the third
/// chart's measured response (`--measured-chart`), every chart through the
/// built-in conversion (`--profile builtin-fallback`),
/// and runs the stages a user runs: print and photograph the chart
/// (2400x1800), characterise the camera on the virtual colour checker
/// (1600x1200), ingest, fit, publish, render the skin and the conventional
/// one-layer print, photograph both (2400x1800, studio sensor) and compare
/// them with the skin, refine the calibration twice from the mockup's
/// comparison (each version printed and compared), and write the report.
#[derive(Debug, Args)]
#[command(after_help = "Example:\n  skincal demo -o demo-out")]
pub struct DemoArgs {
    /// Output directory.
    #[arg(short, long, value_name = "DIR", default_value = "skincal-demo")]
    pub output: PathBuf,

    /// Seed of the synthetic skin, the photos and the network.
    #[arg(long, default_value_t = 2026)]
    pub seed: u64,

    /// A quick look (the test suite's): a smaller chart photo and 3 network epochs.
    #[arg(long)]
    pub fast: bool,

    /// Skin tone of the synthetic skin: an ITA category of measured human
    /// skin (very-light, light, intermediate, tan, brown, dark; `medium` is
    /// an alias of intermediate).
    #[arg(long, value_enum, default_value_t = super::simulate::Tone::Intermediate)]
    pub tone: super::simulate::Tone,

    /// Run the demo on a photo of this measured skin spectrum instead of a
    /// tone (`simulate skin --spectrum`; CSV `wavelength_nm,reflectance`).
    #[arg(long, value_name = "FILE.csv", conflicts_with_all = ["tone", "benchmark"])]
    pub spectrum: Option<std::path::PathBuf>,

    /// The closed-loop benchmark: the whole demo for 3 seeds x the 6 skin
    /// tones (DIR/SEED-TONE/) and for three measured ISSA spectra (light,
    /// tan, dark; DIR/2026-issa-…/), one table of the closed loop's figures
    /// with the metric's floor (about 22 minutes on 2 cores).
    #[arg(long, conflicts_with = "fast")]
    pub benchmark: bool,

    /// Publish and print with this method instead of the best by LOO RMSE
    /// (to compare methods through the closed loop).
    #[arg(long)]
    pub method: Option<skincal::fit::MethodName>,

    /// Clear layers N1,N2,N3 of the grey-balance charts, the chart and the
    /// mockup (the spec's 1,2,4 by default): the closed loop of a
    /// calibration fitted at that stack.
    #[arg(long, value_name = "N1,N2,N3", value_parser = skincal::chart::stack::parse_clear)]
    pub clear: Option<[u32; 3]>,
}

/// The seeds of `demo --benchmark`.
const BENCHMARK_SEEDS: [u64; 3] = [2026, 7, 11];

/// The measured skins of `demo --benchmark` (ISSA spectra, one light, one
/// tan, one dark; `examples/spectra/`), run at the first seed: name and CSV.
const BENCHMARK_SPECTRA: [(&str, &str); 3] = [
    (
        "issa-light-2943",
        include_str!("../../examples/spectra/issa-light-2943.csv"),
    ),
    (
        "issa-tan-2460",
        include_str!("../../examples/spectra/issa-tan-2460.csv"),
    ),
    (
        "issa-dark-416",
        include_str!("../../examples/spectra/issa-dark-416.csv"),
    ),
];

/// Runs `skincal demo --benchmark`: the demo per seed and tone, quietly,
/// and one row of figures each, then the medians.
fn benchmark(args: &DemoArgs, ui: &Ui) -> Result<(), Failure> {
    use super::simulate::Tone;
    ui.say("closed-loop benchmark: the calibrated two-layer mockup (and the conventional print through its ICC profile) against the skin; map RMSE % of range / r, S-CIELAB CIEDE2000 mean / p95");
    ui.say(&format!("seed  skin            | mockup: melanin      hemoglobin     ΔE00 mean  p95 | refined ×{REFINEMENT_ROUNDS}: ΔE00 mean  p95 | conventional: melanin  hemoglobin    ΔE00 mean  p95 | metric floor mean p95 | gamut floor mean p95 beyond | ΔE00 target | time"));
    let spectra = args.output.join("spectra");
    let mut files = Vec::new();
    for (name, csv) in BENCHMARK_SPECTRA {
        let path = spectra.join(format!("{name}.csv"));
        files.push((path, csv.as_bytes().to_vec()));
    }
    skincal::io::write_all_atomic(&files)?;
    let mut cases: Vec<(u64, String, Tone, Option<std::path::PathBuf>)> = Vec::new();
    for seed in BENCHMARK_SEEDS {
        for tone in Tone::ALL {
            cases.push((seed, tone.name().to_string(), tone, None));
        }
    }
    for ((name, _), (path, _)) in BENCHMARK_SPECTRA.iter().zip(files) {
        cases.push((
            BENCHMARK_SEEDS[0],
            name.to_string(),
            Tone::Intermediate,
            Some(path),
        ));
    }
    let mut rows: Vec<[f64; 15]> = Vec::new();
    let (mut appearance_met, mut at_chart_floor) = (0, 0);
    let mut failed = 0;
    let total = cases.len();
    for (seed, skin, tone, spectrum) in cases {
        let name = format!("{seed}-{skin}");
        let started = std::time::Instant::now();
        ui.step(&format!(
            "demo {name} ({} of {total})",
            rows.len() + failed + 1
        ));
        {
            let closed = run_once(
                &DemoArgs {
                    output: args.output.join(&name),
                    seed,
                    fast: false,
                    tone,
                    spectrum,
                    benchmark: false,
                    method: args.method,
                    clear: args.clear,
                },
                &Ui::silent(),
            );
            // A case whose loop fails (a user error of a stage: a chart too
            // dark to register, say) is a row of the table, not the end of it.
            let closed = match closed {
                Ok(closed) => closed,
                Err(f) if f.code == super::failure::USER_ERROR => {
                    ui.clear();
                    ui.say(&format!(
                        "{seed:<5} {skin:<15} | failed: {:#} | {:.0} s",
                        f.error,
                        started.elapsed().as_secs_f64()
                    ));
                    failed += 1;
                    continue;
                }
                Err(f) => return Err(f),
            };
            let figures = |c: &skincal::closed_loop::MockupComparison| {
                let a = c.appearance.as_ref();
                [
                    c.maps.melanin.rmse_percent_of_range,
                    c.maps.melanin.correlation,
                    c.maps.hemoglobin.rmse_percent_of_range,
                    c.maps.hemoglobin.correlation,
                    a.map_or(f64::NAN, |a| a.mean),
                    a.map_or(f64::NAN, |a| a.p95),
                ]
            };
            let (m, c) = (figures(&closed.comparison), figures(&closed.conventional));
            let f = closed.floor.as_ref().map_or([f64::NAN; 6], figures);
            // The last refinement's mockup; NaN where refine refused to make one.
            let r = match closed.refined.len() {
                REFINEMENT_ROUNDS => figures(&closed.refined[REFINEMENT_ROUNDS - 1].comparison),
                _ => [f64::NAN; 6],
            };
            let gamut = closed.comparison.gamut_floor.as_ref();
            let g = gamut.map_or([f64::NAN; 3], |g| [g.mean, g.p95, g.share_beyond]);
            let verdict = closed
                .comparison
                .appearance
                .as_ref()
                .map_or(AppearanceVerdict::Missed, |a| appearance_verdict(a, gamut));
            appearance_met += usize::from(verdict == AppearanceVerdict::Met);
            at_chart_floor += usize::from(verdict == AppearanceVerdict::AtChartFloor);
            ui.clear();
            ui.say(&format!(
                "{seed:<5} {skin:<15} | {:5.1} % {:.3}   {:5.1} % {:.3}   {:5.2} {:5.2} | {:5.2} {:5.2} | {:5.1} % {:.3}   {:5.1} % {:.3}   {:5.2} {:5.2} | {:5.2} {:5.2} | {:5.2} {:5.2} {:5.1} % | {} | {:.0} s",
                m[0], m[1], m[2], m[3], m[4], m[5], r[4], r[5], c[0], c[1], c[2], c[3], c[4], c[5], f[4], f[5],
                g[0], g[1], 100.0 * g[2],
                verdict.name(),
                started.elapsed().as_secs_f64()
            ));
            rows.push([
                m[0], m[1], m[2], m[3], m[4], m[5], c[4], c[5], f[4], f[5], r[4], r[5], g[0], g[1],
                g[2],
            ]);
        }
    }
    let median = |k: usize| {
        let finite: Vec<f64> = rows
            .iter()
            .map(|r| r[k])
            .filter(|v| v.is_finite())
            .collect();
        skincal::stats::median(&finite)
    };
    let refined = rows.iter().filter(|r| r[10].is_finite()).count();
    ui.say(&format!(
        "median of {} | {:5.1} % {:.3}   {:5.1} % {:.3}   {:5.2} {:5.2} | refined ({refined} cases) {:5.2} {:5.2} | conventional ΔE00 {:5.2} {:5.2} | metric floor {:5.2} {:5.2} | gamut floor {:5.2} {:5.2} | ΔE00 target met in {appearance_met} of {}, {at_chart_floor} more at their chart's floor",
        rows.len(),
        median(0), median(1), median(2), median(3), median(4), median(5), median(10), median(11), median(6), median(7), median(8), median(9), median(12), median(13),
        rows.len()
    ));
    if failed > 0 {
        ui.warn(&format!(
            "{failed} of {total} cases failed (their rows above say why)"
        ));
    }
    ui.say(&format!("targets: ΔE00 mean ≤ {TARGET_MEAN}, p95 ≤ {TARGET_P95}; \"at its chart's floor\": missed, the gamut floor's mean above {FLOOR_JUDGED_ABOVE} and the mockup within {FLOOR_MARGIN} of it (the chart's design misses the skin); each map RMSE ≤ 4 % with r ≥ 0.97"));
    Ok(())
}

/// Runs `skincal demo`.
pub fn run(args: DemoArgs, ui: &Ui) -> Result<(), Failure> {
    if args.benchmark {
        return benchmark(&args, ui);
    }
    run_once(&args, ui).map(|_| ())
}

/// The demo's first stages, each the command a user runs: the synthetic
/// skin photo (`simulate skin`), its basis (`basis`) and maps (`separate`),
/// compared with the photo's true maps; the grey balance from small
/// charts (`demo_loop::grey_balance`); and the 900-patch chart at the
/// printer's resolution with levels from the skin (`target --levels-from`),
/// designed through the last small chart (`--measured-chart`).
fn skin_and_chart(args: &DemoArgs, ui: &Ui) -> Result<(), Failure> {
    let dir = &args.output;
    let (skin, maps) = (dir.join("skin"), dir.join("maps"));
    let basis = dir.join("basis.json");
    let [photo, white, dark] = ["skin.tiff", "white.tiff", "dark.tiff"].map(|f| s(&skin.join(f)));
    let (w, h) = DEMO_SKIN_SIZE;
    let seed = args.seed.to_string();
    let owned = |v: &[&str]| v.iter().map(|a| a.to_string()).collect::<Vec<_>>();
    let size = format!("{w}x{h}");
    let mut skin_line = owned(&["simulate", "skin", "--size", &size, "--seed", &seed]);
    match &args.spectrum {
        Some(file) => skin_line.extend(owned(&["--spectrum", &s(file)])),
        None => skin_line.extend(owned(&["--tone", args.tone.name()])),
    }
    skin_line.extend(owned(&["-o", &s(&skin)]));
    stage(ui, "skin", &skin_line)?;
    let (basis_s, maps_s) = (s(&basis), s(&maps));
    let basis_line = [
        "basis", &photo, "--white", &white, "--dark", &dark, "-o", &basis_s,
    ];
    stage(ui, "basis", &owned(&basis_line))?;
    let separate_line = [
        "separate", &photo, "--basis", &basis_s, "--white", &white, "--dark", &dark, "-o", &maps_s,
    ];
    stage(ui, "separate", &owned(&separate_line))?;
    let r = |name: &str| -> Result<f64, Failure> {
        let (_, _, found) = load_map(&maps.join(format!("{name}.tiff")), "separated map")?;
        let (_, _, truth) = load_map(&skin.join(format!("truth-{name}.tiff")), "true map")?;
        Ok(pearson(&found, &truth).unwrap_or(f64::NAN))
    };
    ui.say(&format!(
        "vs truth    map correlation: melanin r = {:.4}, hemoglobin r = {:.4}, shading r = {:.4} (the spectral skin is not linear in density, so there are no true vectors to compare)",
        r("melanin")?,
        r("hemoglobin")?,
        r("shading")?
    ));
    let grey_loop = super::demo_loop::grey_balance(dir, args.seed, args.clear, ui)?;
    // The chart's layer colours through the built-in conversion, not the
    // vendor profile `target` uses by default. Through the vendor profile,
    // counted from the printer's white, the chart measured hemoglobin
    // −0.20 … −0.02 against the skin's 0 … 0.40 (mockup hemoglobin r 0.05).
    // The levels from the skin itself (`--levels-from`): the default 0..0.9
    // stops below the skin's nevi (melanin p99.9 1.94), whose clamping
    // alone made the melanin map's top decile 29 % of range wrong. The
    // levels designed through the skin chart printed with the refined
    // balance (`--measured-chart`), not counted from the chart's base:
    // measured on seed 2026, the dark skin's mockup went from melanin r
    // 0.856, hemoglobin r 0.880, ΔE00 0.73 to 0.966, 0.923, 0.57 (its
    // inked dots beyond the chart 45.5 % → 25.7 %), the brown skin's from
    // 0.937, 0.969, 0.85 to 0.946, 0.975, 0.84, the intermediate skin's
    // ΔE00 from 0.45 to 0.43.
    let dpi = format!("{},{}", DEMO_CHART_DPI[0], DEMO_CHART_DPI[1]);
    let grey = s(&grey_loop.refined);
    let mut target = owned(&[
        "target",
        "--basis",
        &s(&basis),
        "--dpi",
        &dpi,
        "--profile",
        FALLBACK_NAME,
        "--levels-from",
        &photo,
        "--white",
        &white,
        "--dark",
        &dark,
        "--grey-balance-from",
        &grey,
        "-o",
        &s(&dir.join("chart")),
    ]);
    if let Some([n1, n2, n3]) = args.clear {
        target.extend(["--clear".to_string(), format!("{n1},{n2},{n3}")]);
    }
    target.extend(measured_chart_arguments(&grey_loop.response, ui)?);
    stage(ui, "chart", &target)?;
    let chart = skincal::chart::Manifest::read(&dir.join("chart/manifest.json"))?;
    let range = |v: &[f64]| match (v.first(), v.last()) {
        (Some(a), Some(b)) => format!("{a:.3} .. {b:.3}"),
        _ => "none".into(),
    };
    let colour = &chart.spec.color;
    let g = colour.grey_balance;
    let above = match colour.grey_offset_tint {
        Some(_) => format!(
            "above the chart's base (melanin grey offset {:.3}, tinted like the skin's origin)",
            colour.grey_offset[0]
        ),
        None => "above the printer's white".to_string(),
    };
    let through = chart
        .spec
        .levels
        .from_image
        .as_ref()
        .and_then(|f| f.design_response.as_ref())
        .map_or(String::new(), |r| {
            let [gm, gh] = r.own_gains();
            format!(
                ", designed through the third skin chart (a unit of design measured {gm:.3} melanin, {gh:.3} hemoglobin)"
            )
        });
    ui.say(&format!(
        "{:<12}         {} patches, {:.0} x {:.0} mm; grey balance melanin {:.3}, hemoglobin {:.3}; levels from the skin: melanin {}, hemoglobin {} {above}{through}",
        "chart",
        chart.patches.len(),
        chart.chart.width_mm,
        chart.chart.height_mm,
        g[0],
        g[1],
        range(&chart.melanin_levels),
        range(&chart.hemoglobin_levels)
    ));
    Ok(())
}

/// `--measured-chart DIR` for the calibration chart when the skin chart
/// measured in `dir` can design it; else none, with a warning that says
/// why (`DesignResponse::validate`: a pigment its design barely moves),
/// and the chart counts its levels from its base, as `target` does
/// without the flag. What an engineer does when `target` refuses the
/// measured chart.
fn measured_chart_arguments(dir: &std::path::Path, ui: &Ui) -> Result<Vec<String>, Failure> {
    let mut custody = skincal::io::Custody::new("demo", &[])?;
    match skincal::fit::grey_chart::read_design_response(dir, &mut custody) {
        Ok(_) => Ok(vec!["--measured-chart".into(), s(dir)]),
        Err(e) => {
            ui.warn(&format!(
                "the skin chart printed with the refined balance cannot design the calibration chart ({e}): its levels count from the chart's base"
            ));
            Ok(Vec::new())
        }
    }
}

/// The mockup's figures after 0, 1, … refinements, one line.
fn refinement_line(closed: &skincal::closed_loop::ClosedLoopFile) -> String {
    let all: Vec<&skincal::closed_loop::MockupComparison> = std::iter::once(&closed.comparison)
        .chain(closed.refined.iter().map(|r| &r.comparison))
        .collect();
    let joined = |f: &dyn Fn(&skincal::closed_loop::MockupComparison) -> String| {
        all.iter().map(|c| f(c)).collect::<Vec<_>>().join(", ")
    };
    let rounds: Vec<String> = (0..all.len()).map(|k| k.to_string()).collect();
    format!(
        "refinement  after {} refinements ({}): S-CIELAB CIEDE2000 mean / p95 {}; melanin RMSE {} % of range; hemoglobin RMSE {} %",
        rounds.join(", "),
        std::iter::once(closed.calibration.clone())
            .chain(closed.refined.iter().map(|r| r.calibration.clone()))
            .collect::<Vec<_>>()
            .join(", "),
        joined(&|c| c
            .appearance
            .as_ref()
            .map_or("-".into(), |a| format!("{:.2} / {:.2}", a.mean, a.p95))),
        joined(&|c| format!("{:.1}", c.maps.melanin.rmse_percent_of_range)),
        joined(&|c| format!("{:.1}", c.maps.hemoglobin.rmse_percent_of_range)),
    )
}

/// One demo: everything `run` does without `--benchmark`; its closed loop.
fn run_once(args: &DemoArgs, ui: &Ui) -> Result<skincal::closed_loop::ClosedLoopFile, Failure> {
    let started = std::time::Instant::now();
    let dir = &args.output;
    skin_and_chart(args, ui)?;
    let closed = super::demo_loop::calibration_loop(dir, args.fast, args.seed, args.method, ui)?;
    ui.clear();
    let line = |name: &str, a: &MapAgreement| {
        format!(
            "{name} RMSE {:.1} % of range (mean offset {:+.3}), r = {:.3}",
            a.rmse_percent_of_range, a.mean_difference, a.correlation
        )
    };
    for (what, c) in [
        ("calibrated two-layer mockup", &closed.comparison),
        ("conventional one-layer print", &closed.conventional),
    ] {
        ui.say(&format!(
            "closed loop, {what} vs the skin ({} pixels): {}; {}",
            c.maps.pixels,
            line("melanin", &c.maps.melanin),
            line("hemoglobin", &c.maps.hemoglobin)
        ));
        if let Some(a) = &c.appearance {
            ui.say(&format!(
                "            appearance S-CIELAB CIEDE2000 at {:.0} cm against the skin without its shading ({} interior pixels; D50, through the camera characterised on the virtual checker): mean {:.2}, p95 {:.2}, max {:.2}",
                a.viewing_distance_mm.unwrap_or(f64::NAN) / 10.0,
                a.pixels,
                a.mean,
                a.p95,
                a.max
            ));
        }
    }
    if let Some(f) = &closed.floor {
        let appearance = f.appearance.as_ref().map_or(String::new(), |a| {
            format!(
                "; S-CIELAB CIEDE2000 mean {:.2}, p95 {:.2}, max {:.2}",
                a.mean, a.p95, a.max
            )
        });
        ui.say(&format!(
            "metric floor, the mockup against a second photo of itself: melanin RMSE {:.1} % of range, r = {:.3}; hemoglobin RMSE {:.1} %, r = {:.3}{appearance}",
            f.maps.melanin.rmse_percent_of_range,
            f.maps.melanin.correlation,
            f.maps.hemoglobin.rmse_percent_of_range,
            f.maps.hemoglobin.correlation,
        ));
    }
    if let Some(g) = &closed.comparison.gamut_floor {
        ui.say(&format!(
            "gamut floor, the skin against the nearest colours its calibration's chart printed: S-CIELAB CIEDE2000 mean {:.2}, p95 {:.2}; {:.1} % of the pixels beyond {:.1}",
            g.mean,
            g.p95,
            100.0 * g.share_beyond,
            g.beyond_delta_e00
        ));
    }
    if !closed.refined.is_empty() {
        ui.say(&refinement_line(&closed));
    }
    ui.say(&format!(
        "wrote {0}/: skin/, basis.json, maps/, grey-balance/, chart/, checker/, camera/, chart-photo/, meas/, fit/, registry/, mockup{{,-photo,-compare,-photo-2,-floor}}/, mockup-refined-K{{,-photo,-compare}}/, conventional{{,-photo,-compare}}/, closed-loop.json — in {1:.1} s\nopen {0}/report.html in a browser for the report",
        dir.display(),
        started.elapsed().as_secs_f64()
    ));
    Ok(closed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_skin_chart_that_cannot_design_leaves_the_flag_out() {
        // No measurement there: the demo warns and the chart counts its
        // levels from its base, as `target` does without the flag.
        let dir = tempfile::tempdir().unwrap();
        let args = measured_chart_arguments(&dir.path().join("meas-skin-3"), &Ui::new(true));
        assert!(args.unwrap().is_empty());
    }
}
