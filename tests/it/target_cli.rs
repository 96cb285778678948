//! `skincal target` through the binary: the default chart at reduced dpi,
//! its files, and the error cases (exit 2, a message that says what to fix,
//! nothing written).

use crate::common;

use std::path::Path;

use common::{assert_user_error, path, skincal, stderr, write_basis};

use sha2::{Digest, Sha256};
use skincal::capture::Samples;
use skincal::capture::image_file::encode_rgb16_tiff;
use skincal::chart::spec::DEFAULT_SPEC_TOML;
use skincal::sim::{SkinOptions, synthesize_skin};

const DEBIAN_CMYK_PROFILE: &str = "/usr/share/color/icc/ghostscript/default_cmyk.icc";

fn manifest(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap()).unwrap()
}

#[test]
fn default_chart_at_reduced_dpi_has_every_file_and_patch() {
    let dir = tempfile::tempdir().unwrap();
    let basis = write_basis(dir.path());
    let out = dir.path().join("chart");
    let o = skincal(&[
        "target",
        "--basis",
        path(&basis),
        "--dpi",
        "90,150",
        "--clear-series",
        "2,4,6x2,4,6",
        "-o",
        path(&out),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("built-in vendor profile"),
        "no note of the default profile"
    );

    let m = manifest(&out);
    assert_eq!(m["format"], "skincal.target-manifest");
    // Without --profile: the virtual printer's vendor profile, as a file's
    // is recorded (description and hashes of the embedded bytes), no path.
    let embedded = skincal::color::icc::VIRTUAL_PRINTER_PROFILE;
    assert_eq!(m["profile"]["sha256"], hex(&Sha256::digest(embedded)));
    assert_eq!(m["profile"]["md5"].as_str().unwrap().len(), 32);
    assert!(m["profile"]["path"].is_null());
    assert!(
        m["profile"]["description"]
            .as_str()
            .unwrap()
            .contains("virtual ujf-like printer"),
        "{}",
        m["profile"]
    );
    let patches = m["patches"].as_array().unwrap();
    assert_eq!(patches.len(), 900);
    let mut ids: Vec<u64> = patches.iter().map(|p| p["id"].as_u64().unwrap()).collect();
    ids.sort_unstable();
    assert_eq!(ids, (1..=900).collect::<Vec<_>>());
    assert_eq!(m["chart"]["dpi"], serde_json::json!([90, 150]));
    assert_eq!(m["clear_series"].as_array().unwrap().len(), 9);
    let order: Vec<&str> = m["stack"]["print_order"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["layer"].as_str().unwrap())
        .collect();
    assert_eq!(
        order,
        ["white", "clear", "hemoglobin", "clear", "melanin", "clear"]
    );

    // Every listed file exists and has the listed SHA-256.
    let files = m["files"].as_object().unwrap();
    assert_eq!(files.len(), 16);
    for (name, hash) in files {
        let bytes = std::fs::read(out.join(name)).unwrap();
        let got: String = Sha256::digest(&bytes)
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect();
        assert_eq!(&got, hash.as_str().unwrap(), "{name}");
    }
    // Plates carry the x and y resolution.
    let mut dec =
        tiff::decoder::Decoder::new(std::fs::File::open(out.join("melanin-C.tiff")).unwrap())
            .unwrap();
    let (xr, yr) = (
        dec.get_tag_u32_vec(tiff::tags::Tag::XResolution).unwrap(),
        dec.get_tag_u32_vec(tiff::tags::Tag::YResolution).unwrap(),
    );
    assert_eq!((xr[0] / xr[1], yr[0] / yr[1]), (90, 150));
    assert_eq!(
        dec.dimensions().unwrap().0 as u64,
        m["chart"]["width_px"].as_u64().unwrap()
    );
    let ti1 = std::fs::read_to_string(out.join("target.ti1")).unwrap();
    assert!(ti1.contains("NUMBER_OF_SETS 900") && ti1.contains("KEYWORD \"MELANIN\""));
    argyll_fakeread_takes_the_layer_targets(&out);
    assert!(image::open(out.join("preview.png")).is_ok());
}

#[test]
fn real_icc_profile_is_recorded_with_its_hashes() {
    if !Path::new(DEBIAN_CMYK_PROFILE).is_file() {
        common::missing_tool(&format!(
            "{DEBIAN_CMYK_PROFILE} not installed (apt-get install libgs-common)"
        ));
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let basis = write_basis(dir.path());
    let out = dir.path().join("chart");
    let o = skincal(&[
        "target",
        "--basis",
        path(&basis),
        "--dpi",
        "60,100",
        "--profile",
        DEBIAN_CMYK_PROFILE,
        "--intent",
        "relative-bpc",
        "-o",
        path(&out),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let m = manifest(&out);
    assert_eq!(m["profile"]["intent"], "relative-bpc");
    assert_eq!(m["profile"]["sha256"].as_str().unwrap().len(), 64);
    assert_eq!(m["profile"]["md5"].as_str().unwrap().len(), 32);
    assert!(!m["profile"]["description"].as_str().unwrap().is_empty());
}

/// `builtin-fallback` names the old approximate conversion, on the command
/// line and in a spec (where it is a name, not a path beside the spec).
#[test]
fn the_approximate_fallback_is_asked_for_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let basis = write_basis(dir.path());
    let spec = dir.path().join("specs").join("fallback.toml");
    std::fs::create_dir_all(spec.parent().unwrap()).unwrap();
    std::fs::write(
        &spec,
        DEFAULT_SPEC_TOML.replace(
            "# profile = \"printer.icc\"",
            "profile = \"builtin-fallback\"",
        ),
    )
    .unwrap();
    for (name, args) in [
        ("flag", vec!["--profile", "builtin-fallback"]),
        ("spec", vec!["--spec", path(&spec)]),
    ] {
        let out = dir.path().join(name);
        let mut all = vec!["target", "--basis", path(&basis), "--dpi", "60,100"];
        all.extend(args);
        all.extend(["-o", path(&out)]);
        let o = skincal(&all);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let m = manifest(&out);
        assert!(
            m["profile"]["description"]
                .as_str()
                .unwrap()
                .starts_with("built-in fallback"),
            "{name}: {}",
            m["profile"]
        );
        assert!(m["profile"]["sha256"].is_null(), "{name}");
    }
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

#[test]
fn levels_from_an_image_follow_its_separation() {
    let dir = tempfile::tempdir().unwrap();
    let basis = write_basis(dir.path());
    let skin = synthesize_skin(&SkinOptions {
        width: 200,
        height: 150,
        ..SkinOptions::demo()
    });
    let Samples::U16 { data, .. } = &skin.image.samples else {
        unreachable!()
    };
    std::fs::write(
        dir.path().join("face.tiff"),
        encode_rgb16_tiff(200, 150, data).unwrap(),
    )
    .unwrap();
    let spec = DEFAULT_SPEC_TOML.replace(
        "spacing = \"linear\"",
        "spacing = \"linear\"\nfrom_image = { image = \"face.tiff\", white_level = 0.9 }",
    );
    let spec_path = dir.path().join("spec.toml");
    std::fs::write(&spec_path, spec).unwrap();
    let out = dir.path().join("chart");
    let o = skincal(&[
        "target",
        "--spec",
        path(&spec_path),
        "--basis",
        path(&basis),
        "--dpi",
        "60,100",
        "-o",
        path(&out),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let m = manifest(&out);
    let hem: Vec<f64> = m["hemoglobin_levels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    // The synthetic hemoglobin spans roughly 0.05 .. 0.6 (its origin is at the image's percentile).
    assert_eq!(hem.len(), 30);
    assert!(hem[0] >= 0.0 && hem[29] > 0.2 && hem[29] < 1.5, "{hem:?}");
    assert_ne!(hem[29], 0.9, "the spec's explicit max was used");
}

/// `target` screens every plate with its own seeded threshold noise: the
/// same seed gives the same plates, byte for byte, another seed other dots,
/// and the manifest records the screen.
#[test]
fn chart_plates_are_reproducible_from_the_screen_seed() {
    let dir = tempfile::tempdir().unwrap();
    let basis = write_basis(dir.path());
    let make = |name: &str, extra: &[&str]| {
        let out = dir.path().join(name);
        let mut args = vec!["target", "--basis", path(&basis), "--dpi", "60,100"];
        args.extend_from_slice(extra);
        args.extend(["-o", path(&out)]);
        let o = skincal(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        out
    };
    let (a, b, c) = (
        make("a", &["--screen-seed", "3"]),
        make("b", &["--screen-seed", "3"]),
        make("c", &["--screen-seed", "4"]),
    );
    let bytes = |dir: &Path, plate: &str| std::fs::read(dir.join(plate)).unwrap();
    for plate in ["melanin-C.tiff", "hemoglobin-K.tiff"] {
        assert_eq!(bytes(&a, plate), bytes(&b, plate), "{plate}");
        assert_ne!(bytes(&a, plate), bytes(&c, plate), "{plate}");
    }
    let m = manifest(&a);
    assert_eq!(m["spec"]["halftone"]["seed"], 3);
    assert_eq!(m["spec"]["halftone"]["threshold_noise"], 0.25);
}

#[test]
fn profile_errors_are_user_errors() {
    let dir = tempfile::tempdir().unwrap();
    let basis = write_basis(dir.path());
    let out = dir.path().join("chart");
    let o = skincal(&[
        "target",
        "--basis",
        path(&basis),
        "--profile",
        path(&dir.path().join("none.icc")),
        "-o",
        path(&out),
    ]);
    assert_user_error(&o, "ICC profile", &out);
    let rgb = dir.path().join("srgb.icc");
    std::fs::write(&rgb, lcms2::Profile::new_srgb().icc().unwrap()).unwrap();
    let o = skincal(&[
        "target",
        "--basis",
        path(&basis),
        "--profile",
        path(&rgb),
        "-o",
        path(&out),
    ]);
    assert_user_error(&o, "not CMYK", &out);
}

#[test]
fn spec_errors_are_user_errors() {
    let dir = tempfile::tempdir().unwrap();
    let basis = write_basis(dir.path());
    let out = dir.path().join("chart");
    let cases = [
        (
            "patch_mm = 5.0",
            "patch_mm = 20.0",
            "needs 649.0 x 649.0 mm",
        ),
        ("patch_mm = 5.0", "patch_mm = 0.0", "patch_mm is 0"),
        ("gap_mm = 1.0", "gap_mm = -1.0", "gap_mm is -1"),
        (
            "melanin = { count = 30",
            "melanin = { count = 5000",
            "count is 5000",
        ),
        ("[layout]", "[layuot]", "layuot"),
        (
            "threshold_noise = 0.25",
            "threshold_noise = 0.9",
            "halftone.threshold_noise is 0.9",
        ),
    ];
    for (from, to, hint) in cases {
        let p = dir.path().join("bad.toml");
        std::fs::write(&p, DEFAULT_SPEC_TOML.replacen(from, to, 1)).unwrap();
        let o = skincal(&[
            "target",
            "--spec",
            path(&p),
            "--basis",
            path(&basis),
            "--dpi",
            "60,100",
            "-o",
            path(&out),
        ]);
        assert_user_error(&o, hint, &out);
    }
}

#[test]
fn oversized_output_is_refused_before_allocating() {
    // 100 x 100 patches of 25 mm at 4800 dpi: about 600 GB of plates, more
    // than any machine has, so the check must refuse it up front.
    let dir = tempfile::tempdir().unwrap();
    let basis = write_basis(dir.path());
    let out = dir.path().join("chart");
    let spec = DEFAULT_SPEC_TOML
        .replace("count = 30", "count = 100")
        .replace("patch_mm = 5.0", "patch_mm = 25.0")
        .replace("bed_mm = [300.0, 420.0]", "bed_mm = [3000.0, 3000.0]");
    let p = dir.path().join("huge.toml");
    std::fs::write(&p, spec).unwrap();
    let o = skincal(&[
        "target",
        "--spec",
        path(&p),
        "--basis",
        path(&basis),
        "--dpi",
        "4800,4800",
        "-o",
        path(&out),
    ]);
    assert_user_error(&o, "MiB of memory is available", &out);
}

#[test]
fn bad_flag_values_are_user_errors() {
    let dir = tempfile::tempdir().unwrap();
    let basis = write_basis(dir.path());
    let out = dir.path().join("chart");
    for (flag, value, hint) in [
        ("--clear-series", "2,4,6", "N2LIST x N3LIST"),
        ("--dpi", "0,100", "X,Y"),
        ("--intent", "absolute", "not an intent"),
        ("--threshold-noise", "0.7", "not a threshold noise"),
        ("--ink-limit", "450", "ink_limit_percent"),
        ("--ink-limit", "0", "ink_limit_percent"),
    ] {
        let o = skincal(&[
            "target",
            "--basis",
            path(&basis),
            flag,
            value,
            "-o",
            path(&out),
        ]);
        assert_user_error(&o, hint, &out);
    }
}

/// ArgyllCMS's `printtarg` lays out each layer's target and `fakeread`
/// "measures" it through a CMYK profile (Ghostscript's) into a `.ti3` of
/// its 30 patches.
fn argyll_fakeread_takes_the_layer_targets(chart: &Path) {
    let has_fakeread = std::process::Command::new("fakeread").output().is_ok();
    if !has_fakeread || !Path::new(DEBIAN_CMYK_PROFILE).is_file() {
        common::missing_tool("ArgyllCMS's fakeread (argyll) and libgs-common's CMYK profile");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    for layer in ["melanin", "hemoglobin"] {
        let name = format!("target-{layer}");
        let ti1 = std::fs::read_to_string(chart.join(format!("{name}.ti1"))).unwrap();
        assert!(ti1.contains("NUMBER_OF_SETS 30") && ti1.contains("COLOR_REP \"CMYK\""));
        std::fs::write(dir.path().join(format!("{name}.ti1")), ti1).unwrap();
        common::printtarg_lays_out(dir.path(), &name, 30);
        common::run_tool("fakeread", &[DEBIAN_CMYK_PROFILE, &name], dir.path());
        let ti3 = std::fs::read_to_string(dir.path().join(format!("{name}.ti3"))).unwrap();
        assert!(
            ti3.contains("NUMBER_OF_SETS 30") && ti3.contains("CMYK_XYZ"),
            "{ti3}"
        );
    }
}

/// `--levels-from`: each pigment's levels from the skin's own distribution,
/// every level inside the skin's range (widened by the stated 5 %),
/// denser where it has most pixels, and the choice in the manifest.
#[test]
fn levels_from_a_skin_photo_span_it_and_are_recorded() {
    let dir = tempfile::tempdir().unwrap();
    let basis = write_basis(dir.path());
    let skin = dir.path().join("skin");
    let o = skincal(&["simulate", "skin", "--size", "200x150", "-o", path(&skin)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = dir.path().join("chart");
    let o = target_from_skin(&basis, &skin, "60,100", &[], &out);
    assert!(o.status.success(), "{}", stderr(&o));
    let m = manifest(&out);
    assert_eq!(m["spec"]["levels"]["spacing"], "skin");
    assert_eq!(m["spec"]["levels"]["from_image"]["percentiles"][1], 99.9);
    assert!(
        m["spec"]["levels"]["from_image"]["white"]
            .as_str()
            .unwrap()
            .ends_with("white.tiff")
    );
    // The skin's own range, separated the same way.
    let maps = dir.path().join("maps");
    let o = skincal(&[
        "separate",
        path(&skin.join("skin.tiff")),
        "--white",
        path(&skin.join("white.tiff")),
        "--dark",
        path(&skin.join("dark.tiff")),
        "--basis",
        path(&basis),
        "-o",
        path(&maps),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for pigment in ["melanin", "hemoglobin"] {
        let levels: Vec<f64> = m[format!("{pigment}_levels")]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let values = common::read_f32_tiff(&maps.join(format!("{pigment}.tiff")));
        let (lo, hi) = values
            .iter()
            .filter(|v| v.is_finite())
            .fold((f64::MAX, f64::MIN), |(a, b), &v| {
                (a.min(v as f64), b.max(v as f64))
            });
        let span = hi - lo;
        assert_eq!(levels.len(), 30);
        assert!(
            levels.windows(2).all(|w| w[1] > w[0]),
            "{pigment}: {levels:?}"
        );
        assert!(
            levels[0] >= lo.max(0.0) - 0.05 * span - 1e-9 && levels[29] <= hi + 0.05 * span + 1e-9,
            "{pigment}: levels {:.3}..{:.3} outside the skin's {lo:.3}..{hi:.3}",
            levels[0],
            levels[29]
        );
        // Denser where the skin has most pixels: more levels below the
        // skin's median than a linear spacing puts there.
        let mut sorted: Vec<f64> = values
            .iter()
            .filter(|v| v.is_finite())
            .map(|&v| v as f64)
            .collect();
        sorted.sort_unstable_by(f64::total_cmp);
        let median = sorted[sorted.len() / 2];
        let below = levels.iter().filter(|&&l| l < median).count();
        let linear_below = (0..30)
            .filter(|i| levels[0] + (levels[29] - levels[0]) * *i as f64 / 29.0 < median)
            .count();
        assert!(
            below >= linear_below,
            "{pigment}: {below} vs {linear_below}"
        );
    }
    // --white without --levels-from is refused.
    let o = skincal(&[
        "target",
        "--basis",
        path(&basis),
        "--white",
        "w.tiff",
        "-o",
        path(&out),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

/// `--measured-chart`: a small chart printed and measured; the next chart's
/// levels are the designs the skin's concentrations need through its
/// measured response, recorded with that response, and the next chart,
/// measured, spans the skin; one printed with another grey balance is
/// used with a warning; a measured chart of another basis or colour
/// conversion is refused (exit 2, nothing written).
#[test]
fn levels_designed_through_a_measured_chart_span_the_skin() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let basis = write_basis(d);
    let skin = d.join("skin");
    let o = skincal(&["simulate", "skin", "--size", "200x150", "-o", path(&skin)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let spec = common::small_spec(d, 6);
    let [photo, white, dark] = ["skin.tiff", "white.tiff", "dark.tiff"].map(|f| skin.join(f));
    let chart = |out: &str, extra: &[&str]| {
        let out = d.join(out);
        let mut args = vec!["--spec", path(&spec)];
        args.extend_from_slice(extra);
        (target_from_skin(&basis, &skin, "180,300", &args, &out), out)
    };
    // A chart, photographed as the default one is at 1600 x 1200, ingested.
    let measure = |chart: &Path, name: &str| {
        let (w, h) = common::frame_like_default(chart, (1600, 1200));
        let shot = d.join(format!("photo-{name}"));
        common::print_photo(
            chart,
            &shot,
            &["--camera-size", &format!("{w}x{h}"), "--seed", "3"],
        );
        let meas = d.join(format!("meas-{name}"));
        common::ingest(chart, &basis, &shot, &meas);
        meas
    };
    let (o, first) = chart("chart-1", &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let meas = measure(&first, "1");
    let (o, second) = chart("chart-2", &["--measured-chart", path(&meas)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("measured chart: melanin"));
    assert!(
        !stderr(&o).contains("another design"),
        "printed alike, yet: {}",
        stderr(&o)
    );
    // Printed with another grey balance: used, with a warning naming both.
    let (o, _) = chart(
        "chart-other-balance",
        &["--measured-chart", path(&meas), "--grey-balance", "0.2,0.1"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("printed with grey balance 0.000, 0.000")
            && err.contains("(this chart: grey balance 0.200, 0.100"),
        "{err}"
    );
    let m = manifest(&second);
    let response = &m["spec"]["levels"]["from_image"]["design_response"];
    assert_eq!(
        response["measurements"]["sha256"].as_str().unwrap(),
        skincal::io::sha256_file(&meas.join("measurements.parquet")).unwrap()
    );
    assert!(response["patches"].as_u64().unwrap() >= 30, "{response}");

    // Measured, the second chart spans the skin's p1..p99 in both pigments.
    let maps = d.join("maps");
    let o = skincal(&[
        "separate",
        path(&photo),
        "--white",
        path(&white),
        "--dark",
        path(&dark),
        "--basis",
        path(&basis),
        "-o",
        path(&maps),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let separation: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(maps.join("separation.json")).unwrap())
            .unwrap();
    let table =
        skincal::table::read_measurements(&measure(&second, "2").join("measurements.parquet"))
            .unwrap();
    for (k, pigment) in ["melanin", "hemoglobin"].iter().enumerate() {
        let measured: Vec<f64> = table
            .rows
            .iter()
            .map(|r| if k == 0 { r.melanin } else { r.hemoglobin })
            .collect();
        let lo = measured.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = measured.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let (p1, p99) = (
            separation[pigment]["p1"].as_f64().unwrap(),
            separation[pigment]["p99"].as_f64().unwrap(),
        );
        assert!(
            lo <= p1 + 0.02 && hi >= p99 - 0.02,
            "{pigment}: the chart measured {lo:.3}..{hi:.3}, the skin's p1..p99 {p1:.3}..{p99:.3}"
        );
    }

    // Refused: a measured chart of another basis, or through another conversion.
    let other = d.join("other-basis.json");
    let mut b = skincal::sim::skin::reference_basis();
    b.hemoglobin = [0.3, 0.75, 0.59];
    let b = skincal::pigment::PigmentBasis::new(b.melanin, b.hemoglobin, b.origin).unwrap();
    std::fs::write(
        &other,
        skincal::pigment::BasisFile::new(b, None, Default::default()).to_json(),
    )
    .unwrap();
    let out = d.join("refused");
    let mut args = vec!["target", "--spec", path(&spec), "--basis", path(&other)];
    args.extend([
        "--levels-from",
        path(&photo),
        "--measured-chart",
        path(&meas),
    ]);
    args.extend(["--dpi", "180,300", "-o", path(&out)]);
    assert_user_error(&skincal(&args), "another basis", &out);
    let (o, out) = chart(
        "refused-2",
        &[
            "--measured-chart",
            path(&meas),
            "--profile",
            "builtin-fallback",
        ],
    );
    assert_user_error(&o, "went through", &out);
    // Without --levels-from it has nothing to design.
    let o = skincal(&[
        "target",
        "--basis",
        path(&basis),
        "--measured-chart",
        path(&meas),
        "-o",
        path(&d.join("refused-3")),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

/// `skincal target` at `dpi` (X,Y) with `basis` and its levels from the
/// simulated skin in `skin` (its photo, white and dark), the `extra`
/// arguments, into `out`.
fn target_from_skin(
    basis: &Path,
    skin: &Path,
    dpi: &str,
    extra: &[&str],
    out: &Path,
) -> std::process::Output {
    let [photo, white, dark] = ["skin.tiff", "white.tiff", "dark.tiff"].map(|f| skin.join(f));
    let mut args = vec![
        "target",
        "--basis",
        path(basis),
        "--levels-from",
        path(&photo),
        "--white",
        path(&white),
        "--dark",
        path(&dark),
        "--dpi",
        dpi,
    ];
    args.extend_from_slice(extra);
    args.extend(["-o", path(out)]);
    skincal(&args)
}

/// A `grey-balance.json` (schema 1.3.0) whose melanin offset is tinted.
fn tinted_grey_balance(tint: [f64; 3], base: [f64; 2]) -> String {
    let layer = serde_json::json!({
        "grey_balance": 0.2, "levels_used": 5, "rms_shading_measured": [0.1, 0.05],
        "rms_shading_predicted": 0.01, "mean_slope": -0.5, "slope_per_level": -1.5
    });
    serde_json::json!({
        "format": "skincal.grey-balance", "schema_version": "1.3.0",
        "created": "2026-12-25T00:00:00Z", "producer": "test",
        "grey_balance": [0.2, 0.3], "grey_offset": [1.5, 0.0],
        "grey_offset_tint": tint, "base": base, "white": [1.5, -0.2, -2.7],
        "melanin": layer, "hemoglobin": layer, "charts": []
    })
    .to_string()
}

/// A tinted grey offset inks the chart's blank patch in its tint and the
/// levels count from the base the file gives, not from the printer's
/// white; a tint that does not average 1 is refused before anything is
/// written.
#[test]
fn a_tinted_grey_offset_inks_the_blank_and_counts_the_levels_from_its_base() {
    let dir = tempfile::tempdir().unwrap();
    let basis = write_basis(dir.path());
    let spec = common::small_spec(dir.path(), 6);
    let skin = dir.path().join("skin");
    let o = skincal(&["simulate", "skin", "--size", "200x150", "-o", path(&skin)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let grey = dir.path().join("grey-balance.json");
    let extra = ["--spec", path(&spec), "--grey-balance-from", path(&grey)];
    let run = |out: &Path| target_from_skin(&basis, &skin, "60,100", &extra, out);
    let tint = [0.8, 1.0, 1.2];
    std::fs::write(&grey, tinted_grey_balance(tint, [0.3, 0.1])).unwrap();
    let out = dir.path().join("chart");
    let o = run(&out);
    assert!(o.status.success(), "{}", stderr(&o));
    let m = manifest(&out);
    let colour = &m["spec"]["color"];
    assert_eq!(colour["grey_offset_tint"], serde_json::json!(tint));
    assert_eq!(colour["grey_offset"][0], 1.5);
    let from = &m["spec"]["levels"]["from_image"];
    assert_eq!(from["printer_white"], serde_json::json!([0.3, 0.1]));
    let blank = m["patches"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["melanin_index"] == 0 && p["hemoglobin_index"] == 0)
        .unwrap();
    let rgb: Vec<f64> = (0..3)
        .map(|k| blank["melanin"]["linear_rgb"][k].as_f64().unwrap())
        .collect();
    for (k, w) in tint.iter().enumerate() {
        assert!((rgb[k] - (-1.5 * w).exp()).abs() < 1e-9, "{rgb:?}");
    }
    for bad in [[1.0, 1.0, 1.3], [-0.2, 1.6, 1.6]] {
        std::fs::write(&grey, tinted_grey_balance(bad, [0.3, 0.1])).unwrap();
        let out = dir.path().join("refused");
        assert_user_error(&run(&out), "grey_offset_tint", &out);
    }
}

/// A design whose darkest level needs more ink than `--ink-limit` allows is
/// refused before anything is written, naming the layer, the level and its
/// inks; within the limit the same chart is written and records it.
#[test]
fn a_design_over_the_ink_limit_is_refused_before_anything_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let basis = write_basis(dir.path());
    let spec = common::small_spec(dir.path(), 4);
    let chart = |limit: &str, out: &Path| {
        skincal(&[
            "target",
            "--spec",
            path(&spec),
            "--basis",
            path(&basis),
            "--dpi",
            "60,100",
            "--ink-limit",
            limit,
            "-o",
            path(out),
        ])
    };
    let out = dir.path().join("refused");
    let o = chart("10", &out);
    assert_user_error(&o, "over the ink limit of 10 %", &out);
    assert!(stderr(&o).contains("layer at level"), "{}", stderr(&o));
    let out = dir.path().join("chart");
    let o = chart("300", &out);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(manifest(&out)["spec"]["color"]["ink_limit_percent"], 300.0);
}
