//! `skincal ingest` on virtual-lab photos: outputs that other tools open,
//! merging photos, the manual fallback, and the error cases.

use crate::common;

use std::path::{Path, PathBuf};

use common::{assert_user_error, path, print_photo, skincal, stderr, write_basis};

/// The shared 180 x 300 dpi default chart and its photos with `seeds` (1, 2)
/// at 1600x1200, rotated 17°, 70 % fill ([`common::photo_180`]).
fn shared_chart_and_photos(seeds: &[u64]) -> (PathBuf, Vec<PathBuf>) {
    let chart = common::chart_180().join("chart");
    (chart, seeds.iter().map(|&s| common::photo_180(s)).collect())
}

/// A 180 x 300 dpi chart of `spec` and its photo(s) in `dir`, taken as
/// [`shared_chart_and_photos`] takes them.
fn chart_and_photo(
    dir: &Path,
    name: &str,
    spec: Option<&Path>,
    seeds: &[&str],
) -> (PathBuf, Vec<PathBuf>) {
    let basis = write_basis(dir);
    let chart = dir.join(name);
    let mut args = vec![
        "target",
        "--basis",
        path(&basis),
        "--dpi",
        "180,300",
        "-o",
        path(&chart),
    ];
    if let Some(spec) = spec {
        args.extend(["--spec", path(spec)]);
    }
    let o = skincal(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let photos = seeds
        .iter()
        .map(|seed| {
            let out = dir.join(format!("{name}-photo-{seed}"));
            let args = [&common::SHARED_PHOTO[..], &["--seed", seed][..]].concat();
            print_photo(&chart, &out, &args);
            out
        })
        .collect();
    (chart, photos)
}

fn ingest(chart: &Path, photos: &[PathBuf], extra: &[&str], out: &Path) -> std::process::Output {
    let basis = chart.parent().unwrap().join("basis.json");
    let mut args: Vec<String> = [
        "ingest",
        "--target",
        path(&chart.join("manifest.json")),
        "--basis",
        path(&basis),
    ]
    .map(String::from)
    .to_vec();
    for p in photos {
        args.extend([
            "--photo".to_string(),
            path(&p.join("chart.tiff")).to_string(),
        ]);
    }
    for (flag, file) in [("--white", "white.tiff"), ("--dark", "dark.tiff")] {
        args.extend([flag.to_string(), path(&photos[0].join(file)).to_string()]);
    }
    args.extend(extra.iter().map(|s| s.to_string()));
    args.extend(["-o".to_string(), path(out).to_string()]);
    skincal(&args.iter().map(String::as_str).collect::<Vec<_>>())
}

fn floats(df: &polars::prelude::DataFrame, name: &str) -> Vec<f64> {
    let c = df.column(name).unwrap().f64().unwrap().clone();
    (0..df.height()).map(|i| c.get(i).unwrap()).collect()
}

#[test]
fn ingest_writes_tables_that_other_tools_read() {
    let dir = tempfile::tempdir().unwrap();
    let (chart, photos) = shared_chart_and_photos(&[1]);
    let out = dir.path().join("meas");
    let o = ingest(&chart, &photos, &[], &out);
    assert!(o.status.success(), "{}", stderr(&o));

    let csv = std::fs::read_to_string(out.join("measurements.csv")).unwrap();
    assert_eq!(csv.lines().count(), 901);
    assert!(
        csv.lines()
            .next()
            .unwrap()
            .starts_with("id,location,row,col,melanin_index")
    );
    use polars::prelude::*;
    let df = ParquetReader::new(std::fs::File::open(out.join("measurements.parquet")).unwrap())
        .finish()
        .unwrap();
    assert_eq!(df.height(), 900);
    assert_eq!(df.column("id").unwrap().dtype(), &DataType::Int64);
    assert_eq!(
        df.column("flag_outlier").unwrap().dtype(),
        &DataType::Boolean
    );
    common::pyarrow_reads(&[(&out.join("measurements.parquet"), 900)]);
    argyll_takes_the_layer_files(&out);
    let ti3 = std::fs::read_to_string(out.join("measurements.ti3")).unwrap();
    assert!(
        ti3.starts_with("CTI3") && ti3.contains("NUMBER_OF_SETS 900") && ti3.contains("STDEV_R")
    );
    let ingest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("ingest.json")).unwrap()).unwrap();
    let residuals = ingest["photos"][0]["fiducial_residuals_px"]
        .as_array()
        .unwrap();
    assert!(
        residuals.iter().all(|r| r.as_f64().unwrap() < 1.0),
        "{residuals:?}"
    );
    assert_eq!(
        ingest["inputs"]["target"]["sha256"].as_str().unwrap().len(),
        64
    );
    assert!(image::open(out.join("overlay.png")).is_ok());

    // Measured RGB follows the lab's truth (area mean: see docs/measurements.md).
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(photos[0].join("truth.json")).unwrap())
            .unwrap();
    let g = floats(&df, "g_mean");
    let mut worst = 0.0f64;
    for (i, t) in truth["patches"].as_array().unwrap().iter().enumerate() {
        worst = worst.max((g[i] - t["linear_rgb"][1].as_f64().unwrap()).abs());
    }
    assert!(worst < 0.03, "worst green error {worst}");
}

#[test]
fn two_photos_merge_and_manual_corners_agree_with_detection() {
    let dir = tempfile::tempdir().unwrap();
    let (chart, photos) = shared_chart_and_photos(&[1, 2]);
    let out = dir.path().join("meas");
    let o = ingest(&chart, &photos, &[], &out);
    assert!(o.status.success(), "{}", stderr(&o));
    use polars::prelude::*;
    let df = ParquetReader::new(std::fs::File::open(out.join("measurements.parquet")).unwrap())
        .finish()
        .unwrap();
    let used = df.column("photos_used").unwrap().i64().unwrap().clone();
    assert!((0..900).filter(|&i| used.get(i) == Some(2)).count() > 850);
    let dis = floats(&df, "g_disagreement");
    assert!(dis.iter().any(|&v| v > 0.0));

    // --corners with the lab's fiducial centres gives the same readings.
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(photos[0].join("truth.json")).unwrap())
            .unwrap();
    let centre = |name: &str| {
        let f = truth["fiducials"]
            .as_array()
            .unwrap()
            .iter()
            .find(|f| f["name"] == name)
            .unwrap();
        (
            f["centre_px"][0].as_f64().unwrap(),
            f["centre_px"][1].as_f64().unwrap(),
        )
    };
    let corners: Vec<String> = ["top-left", "top-right", "bottom-right", "bottom-left"]
        .iter()
        .flat_map(|n| {
            let (x, y) = centre(n);
            [format!("{x}"), format!("{y}")]
        })
        .collect();
    let manual = dir.path().join("manual");
    let o = ingest(
        &chart,
        &photos[..1],
        &["--corners", &corners.join(",")],
        &manual,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let auto = dir.path().join("auto");
    assert!(ingest(&chart, &photos[..1], &[], &auto).status.success());
    let read = |d: &Path| {
        ParquetReader::new(std::fs::File::open(d.join("measurements.parquet")).unwrap())
            .finish()
            .unwrap()
    };
    let (a, m) = (read(&auto), read(&manual));
    let (ga, gm) = (floats(&a, "g_mean"), floats(&m, "g_mean"));
    // The two registrations differ by a fraction of a pixel (the detected
    // centroids vs the lab's projected centres), which moves ~3 % of each
    // window's pixels in or out; with the halftone texture resolved (window
    // edge vs centre differ by a few hundredths) that changes a patch mean by
    // ~0.002 on average and up to ~0.01 (measured: 0.0020, 0.0113).
    let diffs: Vec<f64> = ga.iter().zip(&gm).map(|(x, y)| (x - y).abs()).collect();
    let (mean, worst) = (
        diffs.iter().sum::<f64>() / diffs.len() as f64,
        diffs.iter().copied().fold(0.0, f64::max),
    );
    eprintln!("manual vs automatic registration: mean |dG| {mean:.5}, worst {worst:.4}");
    assert!(
        mean < 0.005 && worst < 0.03,
        "manual and automatic registration differ: mean {mean}, worst {worst}"
    );
}

#[test]
fn ingest_errors_are_user_errors() {
    let dir = tempfile::tempdir().unwrap();
    let (chart, photos) = shared_chart_and_photos(&[1]);
    let out = dir.path().join("meas");

    // A photo with no chart in it: the white reference itself.
    let blank = dir.path().join("blank");
    std::fs::create_dir(&blank).unwrap();
    for f in ["white.tiff", "dark.tiff"] {
        std::fs::copy(photos[0].join(f), blank.join(f)).unwrap();
    }
    std::fs::copy(photos[0].join("white.tiff"), blank.join("chart.tiff")).unwrap();
    assert_user_error(
        &ingest(&chart, &[blank], &[], &out),
        "corner fiducials",
        &out,
    );

    // The photo of another chart (8 x 8 levels) ingested against this manifest.
    let other_spec = common::small_spec(dir.path(), 8);
    let (_, other) = chart_and_photo(dir.path(), "other", Some(&other_spec), &["1"]);
    assert_user_error(&ingest(&chart, &other, &[], &out), "--corners", &out);

    // The photo of a chart with this layout but other content (the same
    // chart at 90 x 150 dpi): its identity code names both.
    let chart_90 = common::chart_90().join("chart");
    let code = |chart: &Path| {
        let m = skincal::chart::Manifest::read(&chart.join("manifest.json")).unwrap();
        m.identity.expect("an identity code").code
    };
    let (mine, theirs) = (code(&chart_90), code(&chart));
    assert_ne!(mine, theirs);
    let o = ingest(&chart_90, &photos, &[], &out);
    assert_user_error(&o, &format!("shows identity code {theirs}"), &out);
    assert!(stderr(&o).contains(&format!("this manifest is of {mine}")));

    // A chart made before the code (its manifest without one) is read with a warning.
    let legacy = dir.path().join("legacy");
    std::fs::create_dir(&legacy).unwrap();
    let basis = chart.parent().unwrap().join("basis.json");
    std::fs::copy(basis, dir.path().join("basis.json")).unwrap();
    let text = std::fs::read_to_string(chart.join("manifest.json")).unwrap();
    let mut json: serde_json::Value = serde_json::from_str(&text).unwrap();
    json.as_object_mut().unwrap().remove("identity");
    std::fs::write(legacy.join("manifest.json"), json.to_string()).unwrap();
    let legacy_out = dir.path().join("legacy-meas");
    let o = ingest(&legacy, &photos, &[], &legacy_out);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("carries no identity code"),
        "{}",
        stderr(&o)
    );
    let record = std::fs::read_to_string(legacy_out.join("ingest.json")).unwrap();
    assert!(record.contains("carries no identity code") && !record.contains("\"identity\""));
    let record = std::fs::read_to_string(common::measured().join("meas/ingest.json")).unwrap();
    assert!(
        record.contains(&format!("\"identity\": \"{theirs}\"")),
        "{record}"
    );

    // Unreadable photo, white reference of another size.
    let broken = dir.path().join("broken");
    std::fs::create_dir(&broken).unwrap();
    std::fs::write(broken.join("chart.tiff"), b"II*\0 not a tiff").unwrap();
    for f in ["white.tiff", "dark.tiff"] {
        std::fs::copy(photos[0].join(f), broken.join(f)).unwrap();
    }
    assert_user_error(
        &ingest(&chart, &[broken], &[], &out),
        "cannot decode image",
        &out,
    );
    let small = dir.path().join("small");
    std::fs::create_dir(&small).unwrap();
    std::fs::copy(photos[0].join("chart.tiff"), small.join("chart.tiff")).unwrap();
    std::fs::copy(photos[0].join("dark.tiff"), small.join("dark.tiff")).unwrap();
    std::fs::write(
        small.join("white.tiff"),
        skincal::capture::image_file::encode_rgb16_tiff(8, 8, &[60000; 192]).unwrap(),
    )
    .unwrap();
    assert_user_error(
        &ingest(&chart, &[small], &[], &out),
        "white reference is 8x8",
        &out,
    );
    let o = ingest(&chart, &photos, &["--corners", "1,2,3"], &out);
    assert_user_error(&o, "eight numbers", &out);
}

#[test]
fn flat_field_removes_uneven_light_between_corner_and_centre() {
    // The same chart photographed small, once at the frame centre and once
    // in a corner, where vignetting and the light gradient are strongest.
    // One print of the small chart (without the printer's defects), two
    // photos of it (`simulate print-photo --camera-size WxH --fill 0.4
    // --rotation 3 --offset X,Y --no-defects`) on the frame that sees it as
    // 2000x1500 sees the default chart.
    let dir = tempfile::tempdir().unwrap();
    let chart = common::small_chart_180().join("chart");
    let frame = common::frame_like_default(&chart, (2000, 1500));
    let (centre, corner) = (dir.path().join("centre"), dir.path().join("corner"));
    let shot = |offset: [f64; 2]| {
        let mut options = common::photo_options(frame, 3.0, 0.4);
        options.placement.offset = offset;
        options.printer.defects = skincal::sim::printer::PrinterDefects::none();
        options
    };
    common::photograph_print(
        &chart,
        &[
            (centre.clone(), shot([0.0, 0.0])),
            (corner.clone(), shot([-0.36, -0.2])),
        ],
    );
    let read = |photo: &PathBuf, name: &str| {
        let out = dir.path().join(name);
        let o = ingest(&chart, std::slice::from_ref(photo), &[], &out);
        assert!(o.status.success(), "{}", stderr(&o));
        use polars::prelude::*;
        ParquetReader::new(std::fs::File::open(out.join("measurements.parquet")).unwrap())
            .finish()
            .unwrap()
    };
    let (a, b) = (read(&centre, "m-centre"), read(&corner, "m-corner"));
    for ch in ["r", "g", "b"] {
        let (x, y) = (
            floats(&a, &format!("{ch}_mean")),
            floats(&b, &format!("{ch}_mean")),
        );
        let ratios: Vec<f64> = x.iter().zip(&y).map(|(p, q)| q / p).collect();
        let mean_ratio = ratios.iter().sum::<f64>() / ratios.len() as f64;
        eprintln!("{ch}: corner / centre patch means: mean ratio {mean_ratio:.4}");
        assert!(
            (mean_ratio - 1.0).abs() < 0.01,
            "{ch}: corner reads {mean_ratio:.4} x the centre"
        );
    }
}

#[test]
fn a_saturated_white_reference_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (chart, photos) = shared_chart_and_photos(&[1]);
    let sat = dir.path().join("sat");
    std::fs::create_dir(&sat).unwrap();
    std::fs::copy(photos[0].join("chart.tiff"), sat.join("chart.tiff")).unwrap();
    std::fs::copy(photos[0].join("dark.tiff"), sat.join("dark.tiff")).unwrap();
    std::fs::write(
        sat.join("white.tiff"),
        skincal::capture::image_file::encode_rgb16_tiff(1600, 1200, &vec![65535; 1600 * 1200 * 3])
            .unwrap(),
    )
    .unwrap();
    let out = dir.path().join("meas");
    assert_user_error(&ingest(&chart, &[sat], &[], &out), "saturated", &out);
}

/// ArgyllCMS's tools take each layer's `.ti3` as written: `average`,
/// `splitti3 -w` (white patches in both halves), `colprof` (a CMYK output
/// profile from its 30 patches) and `profcheck`, each with exit code 0 and
/// no warning; colprof's self-check and profcheck agree.
fn argyll_takes_the_layer_files(meas: &Path) {
    if !common::has_argyll() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    for layer in ["melanin", "hemoglobin"] {
        let name = format!("measurements-{layer}");
        let ti3 = std::fs::read_to_string(meas.join(format!("{name}.ti3"))).unwrap();
        assert!(ti3.contains("NUMBER_OF_SETS 30"), "{ti3}");
        std::fs::write(dir.path().join(format!("{name}.ti3")), &ti3).unwrap();
        let run = |tool: &str, args: &[&str]| common::run_tool(tool, args, dir.path());
        let ti3_file = format!("{name}.ti3");
        run("average", &["-v", &ti3_file, "averaged.ti3"]);
        let split = run("splitti3", &["-w", "-v", &ti3_file, "a.ti3", "b.ti3"]);
        assert!(split.contains("Putting 15 sets"), "{split}");
        let made = run("colprof", &["-v", "-ql", "-D", &name, &name]);
        let checked = run("profcheck", &["-v", &ti3_file, &format!("{name}.icc")]);
        // colprof's self-check and profcheck report the same errors.
        let figure = common::argyll_figure;
        let (peak, average) = (figure(&made, "peak err"), figure(&made, "avg err"));
        assert_eq!(peak, figure(&checked, "max."), "{made}\n{checked}");
        assert_eq!(average, figure(&checked, "avg."), "{made}\n{checked}");
        eprintln!("argyll {layer}: colprof -ql self-check peak {peak}, avg {average} dE");
    }
}

/// Light mixes linearly, densities do not: where the camera resolves the
/// dots, the decomposition of a patch's area-mean RGB (the default,
/// `melanin` and `melanin_area_mean`) matches the decomposition of the lab's
/// true area mean; the mean of per-pixel pigments (`*_density_mean`) reads
/// the patch darker (Jensen's inequality), and their trimmed mean
/// (`*_per_pixel`, the robust option) lighter: trimming drops the dots.
#[test]
fn patches_are_read_in_the_light_domain_and_the_density_domain_reads_darker() {
    let dir = tempfile::tempdir().unwrap();
    // 6 x 6 levels at 180 x 300 dpi filling 70 % of a 1600 x 1200 frame:
    // about 0.04 mm a pixel against 0.14 x 0.085 mm dots.
    let spec = common::small_spec(dir.path(), 6);
    let (chart, photos) = chart_and_photo(dir.path(), "chart", Some(&spec), &["1"]);
    let out = dir.path().join("meas");
    let o = ingest(&chart, &photos, &[], &out);
    assert!(o.status.success(), "{}", stderr(&o));
    use polars::prelude::*;
    let df = ParquetReader::new(std::fs::File::open(out.join("measurements.parquet")).unwrap())
        .finish()
        .unwrap();
    let basis = skincal::pigment::BasisFile::from_json(
        &std::fs::read_to_string(dir.path().join("basis.json")).unwrap(),
    )
    .unwrap()
    .basis;
    let decomposer = skincal::pigment::Decomposer::new(&basis);
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(photos[0].join("truth.json")).unwrap())
            .unwrap();
    let column = |estimate: &str| {
        ["melanin", "hemoglobin", "shading"].map(|p| floats(&df, &format!("{p}_{estimate}")))
    };
    let (chosen, area, pixels, trimmed) = (
        floats(&df, "melanin"),
        column("area_mean"),
        column("density_mean"),
        column("per_pixel"),
    );
    // How dark a reading is: its recomposed density, averaged over R, G, B.
    let density = |c: [f64; 3]| {
        skincal::pigment::decompose::recompose(&basis, c)
            .iter()
            .sum::<f64>()
            / 3.0
    };
    assert_eq!(chosen, area[0], "the default reading is the area mean");
    let (mut worst_area, mut worst_k, mut inked) = (0.0f64, 0.0f64, 0usize);
    let (mut bias, mut square) = ([0.0f64; 2], 0.0f64);
    let (mut shift, mut darker, mut trimmed_darker) = ([0.0f64; 3], 0.0f64, 0.0f64);
    for (i, t) in truth["patches"].as_array().unwrap().iter().enumerate() {
        let rgb: Vec<f64> = (0..3)
            .map(|k| t["linear_rgb"][k].as_f64().unwrap())
            .collect();
        let want = decomposer.concentrations_f64([-rgb[0].ln(), -rgb[1].ln(), -rgb[2].ln()]);
        if i == 0 {
            continue; // the blank patch: no dots, nothing to mix
        }
        inked += 1;
        for p in 0..3 {
            shift[p] += (pixels[p][i] - area[p][i]) / 35.0;
        }
        // The pigments the fit uses; the shading, noisier, is reported.
        worst_area = worst_area.max(
            (area[0][i] - want[0])
                .abs()
                .max((area[1][i] - want[1]).abs()),
        );
        worst_k = worst_k.max((area[2][i] - want[2]).abs());
        for p in 0..2 {
            bias[p] += (area[p][i] - want[p]) / 35.0;
            square += (area[p][i] - want[p]).powi(2) / 70.0;
        }
        let at = |c: &[Vec<f64>; 3]| [c[0][i], c[1][i], c[2][i]];
        darker += (density(at(&pixels)) - density(at(&area))) / 35.0;
        trimmed_darker += (density(at(&trimmed)) - density(at(&area))) / 35.0;
    }
    assert_eq!(inked, 35);
    let rms = square.sqrt();
    eprintln!(
        "area mean vs truth: c_m/c_h bias {bias:.4?}, RMS {rms:.4}, worst {worst_area:.4}, k worst {worst_k:.4}; density mean minus area mean: c_m, c_h, k {shift:.4?}, density {darker:.4}; trimmed per-pixel minus area mean: density {trimmed_darker:.4}"
    );
    // The estimator's error is its bias and spread over the patches: one
    // patch's reading differs from the true area mean by up to 0.004 (the
    // 0.14 mm dots sampled by the window's edge pixels, camera noise; 0.0028
    // in a release build and 0.0038 in a debug build of this seeded photo).
    assert!(
        bias.iter().all(|b| b.abs() < 0.001) && rms < 0.003,
        "area-mean pigments vs truth: bias {bias:.4?}, RMS {rms:.4}"
    );
    assert!(
        darker > 0.01,
        "the density-domain mean should be darker (denser) than the area mean: {darker:.4}"
    );
    assert!(
        trimmed_darker < -0.01,
        "the trimmed per-pixel mean should be lighter than the area mean: {trimmed_darker:.4}"
    );
}
