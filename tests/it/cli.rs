//! Whole commands through the `skincal` binary: results, `--help`, and every
//! user error (exit code 2, a message that says what to fix, no output file).

use crate::common;

use std::path::{Path, PathBuf};

use common::{assert_user_error, path, skincal, stderr, write_basis};

use skincal::capture::Samples;
use skincal::capture::image_file::encode_rgb16_tiff;
use skincal::pigment::BasisFile;
use skincal::sim::{SkinOptions, synthesize_skin};

/// A 320x240 synthetic skin photo (16-bit linear TIFF, white at 0.9).
fn skin_photo(dir: &Path) -> PathBuf {
    let options = SkinOptions {
        width: 320,
        height: 240,
        ..SkinOptions::demo()
    };
    let skin = synthesize_skin(&options);
    let Samples::U16 { data, .. } = &skin.image.samples else {
        unreachable!()
    };
    let p = dir.join("skin.tiff");
    std::fs::write(&p, encode_rgb16_tiff(320, 240, data).unwrap()).unwrap();
    p
}

#[test]
fn basis_then_separate_recovers_the_synthetic_truth() {
    let dir = tempfile::tempdir().unwrap();
    let photo = skin_photo(dir.path());
    let basis = dir.path().join("out/basis.json");
    let o = skincal(&[
        "basis",
        path(&photo),
        "--white-level",
        "0.9",
        "-o",
        path(&basis),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    for word in [
        "melanin",
        "hemoglobin",
        "angle",
        "plane",
        "ICA",
        "converged",
    ] {
        assert!(stdout.contains(word), "{word} missing from: {stdout}");
    }
    let file = BasisFile::from_json(&std::fs::read_to_string(&basis).unwrap()).unwrap();
    let truth = skincal::sim::skin::reference_basis();
    let off = |a: [f64; 3], b: [f64; 3]| {
        a.iter()
            .zip(&b)
            .map(|(x, y)| x * y)
            .sum::<f64>()
            .acos()
            .to_degrees()
    };
    assert!(
        off(file.basis.melanin, truth.melanin) < 3.0,
        "{:?}",
        file.basis
    );
    assert!(
        off(file.basis.hemoglobin, truth.hemoglobin) < 3.0,
        "{:?}",
        file.basis
    );

    let maps = dir.path().join("maps");
    let o = skincal(&[
        "separate",
        path(&photo),
        "--basis",
        path(&basis),
        "--white-level",
        "0.9",
        "-o",
        path(&maps),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in [
        "melanin.tiff",
        "hemoglobin.tiff",
        "shading.tiff",
        "melanin.png",
        "hemoglobin.png",
        "shading.png",
        "separation.json",
    ] {
        assert!(maps.join(f).is_file(), "{f} missing");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(maps.join("separation.json")).unwrap())
            .unwrap();
    assert_eq!(summary["format"], "skincal.separation");
    assert_eq!(summary["width"], 320);
    assert!(summary["melanin"]["p1"].as_f64().unwrap().abs() < 0.05);
    let mut dec =
        tiff::decoder::Decoder::new(std::fs::File::open(maps.join("melanin.tiff")).unwrap())
            .unwrap();
    assert_eq!(dec.dimensions().unwrap(), (320, 240));
    assert!(matches!(
        dec.read_image().unwrap(),
        tiff::decoder::DecodingResult::F32(_)
    ));
}

#[test]
fn demo_runs_on_the_embedded_default() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("demo");
    // --fast: a smaller chart photo and 3 network epochs; every stage still runs.
    let o = skincal(&["demo", "--fast", "-o", path(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in [
        "chart-photo/chart.tiff",
        "meas/measurements.parquet",
        "fit/summary.json",
        "fit/loo.parquet",
        "registry/demo-skin/v0001.json",
        "registry/demo-skin/index.json",
        "mockup/manifest.json",
        "mockup/melanin-M.tiff",
        "mockup-photo/chart.tiff",
        "mockup-compare/comparison.json",
        "mockup-compare/print-delta-e00.svg",
        "mockup-compare/spectral.json",
        "conventional-compare/spectral.json",
        "closed-loop.json",
        "conventional/manifest.json",
        "conventional-compare/comparison.json",
        "skin/skin.tiff",
        "skin/white.tiff",
        "skin/dark.tiff",
        "skin/truth-melanin.tiff",
        "basis.json",
        "maps/melanin.tiff",
        "maps/separation.json",
        "chart/manifest.json",
        "chart/melanin-K.tiff",
        "chart/preview.png",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("vs truth") && stdout.contains("closed loop"),
        "{stdout}"
    );
    // The closed-loop figures are computed over the whole photo and written.
    let closed: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("closed-loop.json")).unwrap())
            .unwrap();
    let c = &closed["comparison"]["maps"];
    let rim = c["rim_px"].as_u64().unwrap();
    assert!((1..10).contains(&rim), "{c}");
    assert_eq!(
        c["pixels"].as_u64(),
        Some((640 - 2 * rim) * (480 - 2 * rim))
    );
    // Each print was found by its own registration marks, as `skincal
    // compare` finds a real one.
    let closed_file =
        skincal::closed_loop::ClosedLoopFile::read(&out.join("closed-loop.json")).unwrap();
    for (name, figures) in [
        ("mockup", &closed_file.comparison),
        ("conventional", &closed_file.conventional),
    ] {
        let file = skincal::closed_loop::ComparisonFile::read(
            &out.join(format!("{name}-compare/comparison.json")),
        )
        .unwrap();
        assert!(file.registration.max_residual_px < 1.0, "{name}");
        assert_eq!(&file.comparison, figures, "{name}");
        // Colour through the camera characterised on the virtual checker.
        assert!(
            file.colour.starts_with("characterised camera"),
            "{name}: {}",
            file.colour
        );
        assert!(file.inputs.contains_key("camera"), "{name}");
    }
    skincal::capture::characterisation::CameraFile::read(&out.join("camera/camera.json"))
        .expect("the demo's camera characterisation");
    // The judge held against the spectra: every region of compare's file,
    // each with its camera-based figure and the spectral ones.
    use skincal::sim::spectral_judge::SpectralJudgement;
    let spectral = out.join("mockup-compare/spectral.json");
    let judged = SpectralJudgement::read(&spectral).unwrap();
    // A mean that is not its regions' mean is refused, naming it.
    let mut edited: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&spectral).unwrap()).unwrap();
    edited["mean_d50"] = serde_json::json!(0.01);
    let edited_path = out.join("edited-spectral.json");
    std::fs::write(&edited_path, edited.to_string()).unwrap();
    let e = SpectralJudgement::read(&edited_path)
        .unwrap_err()
        .to_string();
    assert!(e.contains("mean_d50"), "{e}");
    let compared =
        skincal::closed_loop::ComparisonFile::read(&out.join("mockup-compare/comparison.json"))
            .unwrap();
    let regions = &compared.comparison.appearance.as_ref().unwrap().regions;
    assert_eq!(judged.regions.len(), regions.len());
    assert!(!regions.is_empty());
    for (j, r) in judged.regions.iter().zip(regions) {
        assert_eq!(j.label, r.label);
        assert_eq!(j.camera_delta_e00, r.delta_e00);
        assert!(j.delta_e00_d50.is_finite() && j.delta_e00_a.is_finite());
        assert!(
            j.print
                .iter()
                .chain(&j.skin)
                .all(|v| (0.0..1.0).contains(v))
        );
    }
    assert!(stdout.contains("judge"), "{stdout}");
    // Given another job than the comparison's, the judge refuses (exit 2).
    let wrong = out.join("wrong-judge.json");
    let o = skincal(&[
        "simulate",
        "judge",
        "--job",
        path(&out.join("conventional/manifest.json")),
        "--photo",
        path(&out.join("mockup-photo")),
        "--skin",
        path(&out.join("skin")),
        "--comparison",
        path(&out.join("mockup-compare/comparison.json")),
        "-o",
        path(&wrong),
    ]);
    assert_user_error(&o, "it is not a comparison of", &wrong);
    // The lightness is calibrated: the grey balance fitted from the two
    // grey-balance charts, refined on a chart at the skin's levels, leaves
    // the calibration chart nearly without shading, and the calibration
    // file says so. Measured (`demo --fast`): the first skin chart, at the
    // single-layer balance, 0.047 mean k (its rms 0.052), the fit's
    // prediction at the refined one 0.004 rms.
    let single = skincal::fit::grey_balance::GreyBalanceFile::read(
        &out.join("grey-balance/grey-balance.json"),
    )
    .unwrap();
    let balance = skincal::fit::grey_balance::GreyBalanceFile::read(
        &out.join("grey-balance/grey-balance-refined.json"),
    )
    .unwrap();
    assert!(single.refined.is_none());
    let refined = balance.refined.as_ref().expect("refined on the skin chart");
    assert_eq!(refined.single_layer_balance, single.grey_balance);
    assert!(
        refined.measured_mean[0] > 0.02 && refined.predicted_rms < refined.measured_rms[0] / 2.0,
        "{refined:?}"
    );
    assert!(
        balance.grey_balance.iter().all(|g| (0.05..0.5).contains(g))
            && balance.grey_balance[0] > single.grey_balance[0],
        "{balance:?}"
    );
    let calibration: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("registry/demo-skin/v0001.json")).unwrap(),
    )
    .unwrap();
    let shading = calibration["grey"]["chart_shading"]["mean"]
        .as_f64()
        .unwrap();
    assert_eq!(
        calibration["grey"]["grey_balance"][0].as_f64(),
        Some(balance.grey_balance[0])
    );
    assert!(shading.abs() < 0.08, "chart shading {shading}");
    let ti3 = std::fs::read_to_string(out.join("meas/measurements-melanin.ti3")).unwrap();
    assert!(
        ti3.contains("characterised camera"),
        "the chart's XYZ through the camera"
    );
    // The calibrated mockup looks more like the skin than the conventional print.
    let mean_de = |which: &str| closed[which]["appearance"]["mean"].as_f64().unwrap();
    assert!(mean_de("comparison") < mean_de("conventional"), "{closed}");
    for pigment in ["melanin", "hemoglobin"] {
        let r = c[pigment]["correlation"].as_f64().unwrap();
        let rmse = c[pigment]["rmse_percent_of_range"].as_f64().unwrap();
        assert!(r.is_finite() && rmse.is_finite() && rmse > 0.0, "{c}");
    }
    // The calibrated two-layer mockup reproduces both pigment maps better
    // than the conventional one-layer print.
    let conventional = &closed["conventional"]["maps"];
    for which in ["comparison", "conventional"] {
        let a = &closed[which]["appearance"];
        let (mean, p95, max) = (
            a["mean"].as_f64().unwrap(),
            a["p95"].as_f64().unwrap(),
            a["max"].as_f64().unwrap(),
        );
        assert!(mean > 0.0 && mean <= p95 * 1.5 && p95 <= max, "{a}");
    }
    for png in [
        "original.png",
        "mockup.png",
        "mockup-delta-e00.png",
        "conventional.png",
    ] {
        assert!(out.join("closed-loop").join(png).is_file(), "{png}");
    }
    for pigment in ["melanin", "hemoglobin"] {
        let rmse = |maps: &serde_json::Value| maps[pigment]["rmse_percent_of_range"].as_f64();
        assert!(
            rmse(c).unwrap() < rmse(conventional).unwrap(),
            "{pigment}: {closed}"
        );
    }
    // The metric's floor (the mockup against a second photo of itself, as
    // the demo photographs its prints): ΔE00 mean < 0.3 and both maps
    // within 1.5 % of the original's range (measured on the intermediate
    // skin: melanin 0.4 %, hemoglobin 1.2 %), a third of the mockup's errors
    // or less.
    let floor = &closed["floor"];
    assert!(
        floor["appearance"]["mean"].as_f64().unwrap() < 0.3,
        "{floor}"
    );
    for pigment in ["melanin", "hemoglobin"] {
        let rmse = |m: &serde_json::Value| m["maps"][pigment]["rmse_percent_of_range"].as_f64();
        let floor_rmse = rmse(floor).unwrap();
        assert!(floor_rmse < 1.5, "{pigment}: {floor}");
        assert!(
            floor_rmse < rmse(&closed["comparison"]).unwrap() / 3.0,
            "{pigment}"
        );
    }
    // The gamut floor: the calibration carries its chart's measured colours,
    // the mockup's job copies them, and compare judges the skin against
    // them over the pixels it judged the print on. The print's colours lie
    // on that sheet, so no calibration prints closer than the floor; the
    // conventional job (no chart) and the second photo get none.
    let v1 = skincal::calibration::Calibration::load(&out.join("registry/demo-skin/v0001.json"))
        .unwrap();
    let sheet = v1.reachable.as_ref().expect("the chart's colours");
    assert_eq!(sheet.levels, [30, 30]);
    assert!(sheet.rgb.iter().filter(|c| c.is_some()).count() > 850);
    let job = skincal::chart::Manifest::read(&out.join("mockup/manifest.json")).unwrap();
    assert_eq!(job.render.unwrap().reachable.as_ref(), Some(sheet));
    let gamut = &closed["comparison"]["gamut_floor"];
    let appearance = &closed["comparison"]["appearance"];
    let (gamut_mean, print_mean) = (
        gamut["mean"].as_f64().unwrap(),
        appearance["mean"].as_f64().unwrap(),
    );
    assert!(
        gamut_mean > 0.0 && gamut_mean < print_mean,
        "{gamut} vs {appearance}"
    );
    assert!(gamut["p95"].as_f64().unwrap() < appearance["p95"].as_f64().unwrap());
    assert_eq!(gamut["pixels"], appearance["pixels"]);
    assert!(closed["conventional"]["gamut_floor"].is_null());
    assert!(closed["floor"]["gamut_floor"].is_null());
    assert!(
        out.join("mockup-compare/gamut-floor-delta-e00.svg")
            .is_file()
    );
    assert!(stdout.contains("gamut floor, the skin against"), "{stdout}");
    // A job whose chart colours are not possible readings is refused.
    let tampered = dir.path().join("tampered");
    std::fs::create_dir_all(&tampered).unwrap();
    let mut manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("mockup/manifest.json")).unwrap())
            .unwrap();
    manifest["render"]["reachable"]["rgb"][0] = serde_json::json!([0.0, 0.5, 0.5]);
    std::fs::write(tampered.join("manifest.json"), manifest.to_string()).unwrap();
    let o = skincal(&[
        "compare",
        "--job",
        path(&tampered.join("manifest.json")),
        "--photo",
        path(&out.join("mockup-photo/chart.tiff")),
        "--white",
        path(&out.join("mockup-photo/white.tiff")),
        "-o",
        path(&tampered.join("cmp")),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("render.reachable"), "{}", stderr(&o));
    assert!(!tampered.join("cmp").exists());
    // Two refinements, each the next version, measured from the comparison
    // before it and printed, photographed and compared again.
    let refined = closed["refined"].as_array().expect("the refined mockups");
    let ids: Vec<&str> = refined
        .iter()
        .map(|r| r["calibration"].as_str().unwrap())
        .collect();
    assert_eq!(ids, ["demo-skin@2", "demo-skin@3"], "{closed}");
    let registry = out.join("registry");
    let load = |v: u32| {
        skincal::calibration::Calibration::load(&registry.join(format!("demo-skin/v{v:04}.json")))
            .unwrap()
    };
    let (v1, v2, v3) = (load(1), load(2), load(3));
    let r = &v2.refinements[0];
    assert_eq!(
        (r.refines.as_str(), &r.refines_checksum),
        ("demo-skin@1", &v1.checksum)
    );
    let sha = |p: &str| skincal::io::sha256_file(&out.join(p)).unwrap();
    assert_eq!(r.comparison.sha256, sha("mockup-compare/comparison.json"));
    assert_eq!(r.photo.sha256, sha("mockup-photo/chart.tiff"));
    assert_eq!(
        v3.refinements[1].comparison.sha256,
        sha("mockup-refined-1-compare/comparison.json")
    );
    // A refined version prints what the one before printed at the shifted target.
    for (m, h) in [(0.3, 0.15), (0.5, 0.3), (1.2, 0.1)] {
        let [dm, dh] = r.shift.at(m, h);
        assert_eq!(v2.predict_one(m, h), v1.predict_one(m + dm, h + dh));
    }
    let o = skincal(&["verify", path(&registry)]);
    assert!(
        o.status.success(),
        "the refined tables verify: {}",
        stderr(&o)
    );
    // The report has every section, the closed loop included, with its figures.
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    for id in skincal::report::SECTIONS
        .iter()
        .chain([&skincal::report::CLOSED_LOOP_SECTION])
    {
        assert!(html.contains(&format!("<section id=\"{id}\">")), "{id}");
    }
    for (which, pigment) in [("comparison", "melanin"), ("conventional", "hemoglobin")] {
        let value = closed[which]["maps"][pigment]["rmse_percent_of_range"].to_string();
        let key = format!(
            "data-key=\"closed_loop/{which}/{pigment}/rmse_percent_of_range\" data-value=\"{value}\""
        );
        assert!(html.contains(&key), "{key}");
    }
    assert!(out.join("report-plots/04-loo-rmse.svg").is_file());
    let key = format!(
        "data-key=\"closed_loop/comparison/gamut_floor/mean\" data-value=\"{}\"",
        closed["comparison"]["gamut_floor"]["mean"]
    );
    assert!(
        html.contains(&key),
        "the report shows the gamut floor: {key}"
    );
    // The verification: every print's 24 regions and the camera's checker,
    // the mockup's mean region ΔE00 as closed-loop.json's regions give it.
    for table in [
        "verification-closed_loop-comparison",
        "verification-closed_loop-conventional",
        "verification-closed_loop-floor",
        "verification-camera",
    ] {
        let at = html.find(&format!("id=\"{table}\"")).expect(table);
        let rows = html[at..html[at..].find("</table>").unwrap() + at]
            .matches("<tr>")
            .count();
        assert_eq!(rows, 1 + 24, "{table}");
    }
    let regions = closed["comparison"]["appearance"]["regions"]
        .as_array()
        .unwrap();
    let mean = regions
        .iter()
        .map(|r| r["delta_e00"].as_f64().unwrap())
        .sum::<f64>()
        / regions.len() as f64;
    let key = "data-key=\"verification/closed_loop/comparison/mean\" data-value=\"";
    let shown: f64 = html[html.find(key).unwrap() + key.len()..]
        .split('"')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((shown - mean).abs() < 1e-12, "{shown} vs {mean}");
    // One `compare` run as a section of its own, with its images.
    let page = dir.path().join("compare-report.html");
    let o = skincal(&[
        "report",
        path(&out.join("fit")),
        "--comparison",
        path(&out.join("mockup-compare/comparison.json")),
        "-o",
        path(&page),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let html = std::fs::read_to_string(&page).unwrap();
    let id = skincal::report::COMPARISON_SECTION;
    assert!(html.contains(&format!("<section id=\"{id}\">")), "{id}");
    assert!(
        html.contains("id=\"verification-comparison\""),
        "its regions verified"
    );
    let mockup =
        skincal::closed_loop::ComparisonFile::read(&out.join("mockup-compare/comparison.json"))
            .unwrap();
    let key = format!(
        "data-key=\"closed_loop/comparison_file/hemoglobin/correlation\" data-value=\"{:?}\"",
        mockup.comparison.maps.hemoglobin.correlation
    );
    assert!(html.contains(&key), "{key}");
    assert!(html.contains("data-key=\"closed_loop/comparison_file/gamut_floor/p95\""));
    assert!(
        !html.contains("were not found beside"),
        "the images are found"
    );
    // The published calibration verifies.
    let o = skincal(&["verify", path(&out.join("registry"))]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn help_lists_commands_and_examples() {
    let o = skincal(&["--help"]);
    let text = String::from_utf8_lossy(&o.stdout);
    for word in [
        "basis",
        "separate",
        "target",
        "simulate",
        "ingest",
        "fit",
        "publish",
        "verify",
        "calibrations",
        "render",
        "demo",
        "Examples",
    ] {
        assert!(text.contains(word), "{word} missing from --help");
    }
    // Every command and subcommand, found by walking the help's
    // `Commands:` lists, has an example in its --help.
    let mut queue: Vec<Vec<String>> = vec![Vec::new()];
    let mut seen = 0;
    while let Some(cmd) = queue.pop() {
        let mut args: Vec<&str> = cmd.iter().map(String::as_str).collect();
        args.push("--help");
        let o = skincal(&args);
        assert!(o.status.success(), "{cmd:?}");
        let help = String::from_utf8_lossy(&o.stdout).into_owned();
        assert!(help.contains("Example"), "{cmd:?} --help has no example");
        seen += 1;
        let listed = help
            .split("Commands:")
            .nth(1)
            .map(|rest| rest.split("\n\n").next().unwrap_or(""))
            .unwrap_or("");
        for line in listed.lines() {
            let name = line.split_whitespace().next().unwrap_or("");
            if !name.is_empty() && name != "help" && line.starts_with("  ") {
                let mut sub = cmd.clone();
                sub.push(name.to_string());
                queue.push(sub);
            }
        }
    }
    assert!(seen >= 20, "only {seen} commands found in the help");
}

#[test]
fn missing_and_corrupt_images_are_user_errors() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("basis.json");
    let o = skincal(&[
        "basis",
        path(&dir.path().join("nope.tiff")),
        "-o",
        path(&out),
    ]);
    assert_user_error(&o, "cannot open image", &out);

    let corrupt = dir.path().join("corrupt.tiff");
    std::fs::write(&corrupt, b"II*\0 this is not really a TIFF").unwrap();
    let o = skincal(&["basis", path(&corrupt), "-o", path(&out)]);
    assert_user_error(&o, "cannot decode image", &out);

    let grey = dir.path().join("grey.png");
    image::GrayImage::from_pixel(40, 40, image::Luma([100]))
        .save(&grey)
        .unwrap();
    let o = skincal(&["basis", path(&grey), "-o", path(&out)]);
    assert_user_error(&o, "greyscale", &out);
}

#[test]
fn white_reference_of_another_size_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let photo = skin_photo(dir.path());
    let white = dir.path().join("white.tiff");
    std::fs::write(&white, encode_rgb16_tiff(10, 10, &[60000; 300]).unwrap()).unwrap();
    let out = dir.path().join("basis.json");
    let o = skincal(&[
        "basis",
        path(&photo),
        "--white",
        path(&white),
        "-o",
        path(&out),
    ]);
    assert_user_error(
        &o,
        "white reference is 10x10 pixels but the image is 320x240",
        &out,
    );
    let maps = dir.path().join("maps");
    let basis = write_basis(dir.path());
    let o = skincal(&[
        "separate",
        path(&photo),
        "--basis",
        path(&basis),
        "--dark",
        path(&white),
        "-o",
        path(&maps),
    ]);
    assert_user_error(&o, "dark frame is 10x10", &maps);
}

#[test]
fn bad_regions_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let photo = skin_photo(dir.path());
    let out = dir.path().join("basis.json");
    let o = skincal(&[
        "basis",
        path(&photo),
        "--roi",
        "300,200,50,50",
        "-o",
        path(&out),
    ]);
    assert_user_error(&o, "reaches outside the 320x240 image", &out);
    let o = skincal(&[
        "basis",
        path(&photo),
        "--roi",
        "10,10,20,20",
        "-o",
        path(&out),
    ]);
    assert_user_error(&o, "only 400 usable pixels", &out);
    let o = skincal(&["basis", path(&photo), "--roi", "1,2,3", "-o", path(&out)]);
    assert_user_error(&o, "X,Y,W,H", &out);
}

#[test]
fn uniform_region_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let flat = dir.path().join("flat.tiff");
    let data: Vec<u16> = (0..100 * 100)
        .flat_map(|_| [30000u16, 25000, 20000])
        .collect();
    std::fs::write(&flat, encode_rgb16_tiff(100, 100, &data).unwrap()).unwrap();
    let out = dir.path().join("basis.json");
    let o = skincal(&["basis", path(&flat), "-o", path(&out)]);
    assert_user_error(&o, "nearly uniform", &out);
}

#[test]
fn invalid_basis_files_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let photo = skin_photo(dir.path());
    let maps = dir.path().join("maps");
    let cases = [
        ("garbage.json", "{ not json".to_string(), "not JSON"),
        (
            "other.json",
            r#"{"format": "something-else"}"#.to_string(),
            "expected \"skincal.pigment-basis\"",
        ),
        (
            "parallel.json",
            r#"{"format": "skincal.pigment-basis", "schema_version": "1.0.0",
                "melanin": [0.6, 0.6, 0.529150262], "hemoglobin": [0.6, 0.6, 0.529150262],
                "origin": [0, 0, 0]}"#
                .to_string(),
            "apart",
        ),
    ];
    for (name, text, hint) in cases {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        let o = skincal(&[
            "separate",
            path(&photo),
            "--basis",
            path(&p),
            "-o",
            path(&maps),
        ]);
        assert_user_error(&o, hint, &maps);
    }
    let o = skincal(&[
        "separate",
        path(&photo),
        "--basis",
        path(&dir.path().join("missing.json")),
        "-o",
        path(&maps),
    ]);
    assert_user_error(&o, "cannot read", &maps);
}

#[test]
fn bad_option_values_are_user_errors() {
    let dir = tempfile::tempdir().unwrap();
    let photo = skin_photo(dir.path());
    let out = dir.path().join("basis.json");
    let o = skincal(&[
        "basis",
        path(&photo),
        "--transfer",
        "gamma:abc",
        "-o",
        path(&out),
    ]);
    assert_user_error(&o, "gamma:G", &out);
    let o = skincal(&[
        "basis",
        path(&photo),
        "--white-level",
        "1.5",
        "-o",
        path(&out),
    ]);
    assert_user_error(&o, "0 < level <= 1", &out);
}

#[test]
fn eight_bit_jpeg_read_as_linear_warns_loudly() {
    let dir = tempfile::tempdir().unwrap();
    let jpeg = dir.path().join("phone.jpg");
    let img = image::RgbImage::from_fn(64, 64, |x, y| {
        image::Rgb([200 - x as u8, 150 - y as u8, 120])
    });
    img.save(&jpeg).unwrap();
    let out = dir.path().join("maps");
    let basis = write_basis(dir.path());
    let o = skincal(&[
        "separate",
        path(&jpeg),
        "--basis",
        path(&basis),
        "--transfer",
        "linear",
        "-o",
        path(&out),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("LINEAR light"), "{}", stderr(&o));
    let o = skincal(&[
        "separate",
        path(&jpeg),
        "--basis",
        path(&basis),
        "-o",
        path(&out),
    ]);
    assert!(!stderr(&o).contains("LINEAR light"));
    assert!(String::from_utf8_lossy(&o.stdout).contains("reading it as sRGB"));
}

#[test]
fn completions_and_man_pages_come_from_the_command_definitions() {
    for shell in ["bash", "zsh", "fish", "elvish", "powershell"] {
        let o = skincal(&["completions", shell]);
        assert!(o.status.success(), "{shell}: {}", stderr(&o));
        let script = String::from_utf8_lossy(&o.stdout);
        assert!(
            script.contains("calibrations") && script.contains("print-photo"),
            "{shell} completion lacks commands"
        );
    }
    let o = skincal(&["completions", "tcsh"]);
    assert_eq!(o.status.code(), Some(2));
    let dir = tempfile::tempdir().unwrap();
    let man = dir.path().join("man");
    let o = skincal(&["man", "-o", path(&man)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let main = std::fs::read_to_string(man.join("skincal.1")).unwrap();
    assert!(
        main.starts_with(".ie") || main.contains(".TH"),
        "{main:.200}"
    );
    for page in [
        "skincal-fit.1",
        "skincal-calibrations-list.1",
        "skincal-simulate-print-photo.1",
    ] {
        let text = std::fs::read_to_string(man.join(page)).unwrap();
        assert!(text.contains(".TH"), "{page} is not a man page");
    }
    assert!(!man.join("skincal-help.1").exists());
}
