//! `skincal camera`: the camera characterised from a photographed colour
//! checker, end to end through the command line.

use crate::common;

use std::path::Path;

use common::{assert_user_error, missing_tool, path, skincal, stderr};
use skincal::capture::characterisation::CameraFile;
use skincal::color::appearance::delta_e00;
use skincal::color::checker::builtin_reference_lab;

/// `simulate checker-photo` at 1600 × 1200 into `dir`, with `extra`.
fn checker_photo(dir: &Path, extra: &[&str]) {
    let mut args = vec![
        "simulate",
        "checker-photo",
        "--camera-size",
        "1600x1200",
        "-o",
        path(dir),
    ];
    args.extend_from_slice(extra);
    let o = skincal(&args);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// `camera` of the checker photo in `photos` into `out`, with `extra`.
fn camera(photos: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    let files = ["checker.tiff", "white.tiff", "dark.tiff"].map(|f| photos.join(f));
    let mut args = vec![
        "camera",
        "--photo",
        path(&files[0]),
        "--white",
        path(&files[1]),
        "--dark",
        path(&files[2]),
        "-o",
        path(out),
    ];
    args.extend_from_slice(extra);
    skincal(&args)
}

#[test]
fn characterises_the_virtual_camera_and_holds_on_a_second_photo() {
    let tmp = tempfile::tempdir().unwrap();
    let photos = tmp.path().join("checker");
    checker_photo(&photos, &[]);
    let out = tmp.path().join("camera");
    let o = camera(&photos, &out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let file = CameraFile::read(&out.join("camera.json")).unwrap();
    let text = String::from_utf8_lossy(&o.stdout).into_owned() + &stderr(&o);
    assert!(text.contains("selected"), "{text}");

    // The file's figures are what its transform does to its readings.
    let chosen = file.selected_model();
    let reference = builtin_reference_lab();
    let recomputed: Vec<f64> = file
        .patches
        .iter()
        .zip(&reference)
        .map(|(p, r)| delta_e00(chosen.transform.lab(p.camera_rgb), *r))
        .collect();
    for (p, d) in file.patches.iter().zip(&recomputed) {
        assert!(
            (p.delta_e00 - d).abs() < 1e-9,
            "{}: {} vs {d}",
            p.label,
            p.delta_e00
        );
    }
    let mean = recomputed.iter().sum::<f64>() / recomputed.len() as f64;
    assert!((mean - chosen.fit_delta_e00.mean).abs() < 1e-9);
    // The virtual camera is not colorimetric and the chart is not the
    // published one: a real error, but a small one.
    assert!(
        (0.2..1.5).contains(&chosen.fit_delta_e00.mean),
        "{:?}",
        chosen.fit_delta_e00
    );
    assert!(chosen.loo_delta_e00.mean >= chosen.fit_delta_e00.mean);

    // Another photo of the same chart (turned 180°, smaller in the frame):
    // the transform reproduces the reference as well as the fit reported.
    let second = tmp.path().join("checker-2");
    checker_photo(&second, &["--rotation", "183", "--fill", "0.6"]);
    let out2 = tmp.path().join("camera-2");
    let o = camera(&second, &out2, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let again = CameraFile::read(&out2.join("camera.json")).unwrap();
    let mean_on_second: f64 = again
        .patches
        .iter()
        .zip(&reference)
        .map(|(p, r)| delta_e00(chosen.transform.lab(p.camera_rgb), *r))
        .sum::<f64>()
        / 24.0;
    assert!(
        mean_on_second <= chosen.fit_delta_e00.mean + 0.2,
        "{mean_on_second} on the second photo vs {:?} fitted",
        chosen.fit_delta_e00
    );
    // It found the turned chart: the corner by "dark skin" is now bottom right.
    let [a1, _, d6, _] = again.corners_px;
    assert!(a1[0] > d6[0] && a1[1] > d6[1], "{:?}", again.corners_px);
}

#[test]
fn bad_checker_photos_and_references_exit_2() {
    let tmp = tempfile::tempdir().unwrap();
    let photos = tmp.path().join("checker");
    checker_photo(&photos, &[]);

    // No checker in the photo: the white reference photographed as the photo.
    let out = tmp.path().join("none");
    let o = skincal(&[
        "camera",
        "--photo",
        path(&photos.join("white.tiff")),
        "--white",
        path(&photos.join("white.tiff")),
        "-o",
        path(&out),
    ]);
    assert_user_error(&o, "no ColorChecker Classic found", &out);

    // Overexposed: everything above 40 % of full scale saturates.
    let out = tmp.path().join("saturated");
    let o = camera(&photos, &out, &["--saturation", "0.4"]);
    assert_user_error(&o, "saturated", &out);

    // A reference with a patch missing.
    let reference = tmp.path().join("short.cie");
    let rows: String = (0..23)
        .map(|i| format!("{} 50 0 0\n", skincal::color::checker::label(i)))
        .collect();
    std::fs::write(
        &reference,
        format!("BEGIN_DATA_FORMAT\nSAMPLE_ID LAB_L LAB_A LAB_B\nEND_DATA_FORMAT\nBEGIN_DATA\n{rows}END_DATA\n"),
    )
    .unwrap();
    let out = tmp.path().join("short");
    let o = camera(&photos, &out, &["--reference", path(&reference)]);
    assert_user_error(&o, "23 patches", &out);

    // Corners that are not a quadrilateral.
    let out = tmp.path().join("corners");
    let o = camera(&photos, &out, &["--corners", "0,0,0,0,0,0,0,0"]);
    assert_user_error(&o, "degenerate", &out);
    let o = camera(&photos, &out, &["--corners", "1,2,3"]);
    assert_user_error(&o, "X1,Y1,X2,Y2,X3,Y3,X4,Y4", &out);

    // A damaged camera.json is refused by compare before any work.
    let bad = tmp.path().join("camera.json");
    std::fs::write(
        &bad,
        r#"{"format":"skincal.camera","schema_version":"1.0.0"}"#,
    )
    .unwrap();
    let out = tmp.path().join("cmp");
    let o = skincal(&[
        "compare",
        "--job",
        path(&tmp.path().join("no-job.json")),
        "--photo",
        path(&photos.join("checker.tiff")),
        "--camera",
        path(&bad),
        "-o",
        path(&out),
    ]);
    assert_user_error(&o, "camera.json", &out);
}

#[test]
fn reads_argylls_colorchecker_reference() {
    let argyll = Path::new("/usr/share/color/argyll/ref/ColorChecker.cie");
    if !argyll.is_file() {
        missing_tool("ArgyllCMS's ref/ColorChecker.cie is not installed (apt-get install argyll)");
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let photos = tmp.path().join("checker");
    checker_photo(&photos, &[]);
    let out = tmp.path().join("camera");
    let o = camera(&photos, &out, &["--reference", path(argyll)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let file = CameraFile::read(&out.join("camera.json")).unwrap();
    assert_eq!(file.reference, argyll.display().to_string());
    assert!(file.inputs.contains_key("reference"));
    // X-Rite's values (Argyll's file) for the chart: A1 dark skin 37.99/13.56/14.06.
    assert_eq!(file.patches[0].reference_lab, [37.99, 13.56, 14.06]);
    // The virtual chart is Ohta's, not X-Rite's average: the fit is worse
    // than against the built-in reference, but it is a fit.
    assert!(file.selected_model().fit_delta_e00.mean < 4.0);
}

/// A `camera.json` whose selected matrix was zeroed, negated or scaled is
/// refused wherever it is read (here by `compare`, before any other work),
/// naming the file and the figure the stored readings contradict.
#[test]
fn a_camera_file_whose_matrix_is_not_its_readings_fit_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let photos = tmp.path().join("checker");
    checker_photo(&photos, &[]);
    let out = tmp.path().join("camera");
    let o = camera(&photos, &out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let good: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("camera.json")).unwrap()).unwrap();
    let selected = good["selected"].as_str().unwrap().to_string();
    let index = good["models"]
        .as_array()
        .unwrap()
        .iter()
        .position(|m| m["transform"]["kind"] == selected.as_str())
        .unwrap();
    type Edit = fn(f64) -> f64;
    let cases: [(&str, Edit, &str); 3] = [
        ("zeroed", |_| 0.0, "singular"),
        ("negated", |v| -v, "fit_delta_e00"),
        ("scaled", |v| 1.5 * v, "fit_delta_e00"),
    ];
    for (name, f, hint) in cases {
        let mut bad = good.clone();
        for row in bad["models"][index]["transform"]["matrix"]
            .as_array_mut()
            .unwrap()
        {
            for v in row.as_array_mut().unwrap() {
                *v = serde_json::json!(f(v.as_f64().unwrap()));
            }
        }
        let file = tmp.path().join(format!("{name}.json"));
        // As edited, its own seal no longer holds; resealed by hand, the
        // matrix itself is refused.
        std::fs::write(&file, serde_json::to_vec_pretty(&bad).unwrap()).unwrap();
        let e = CameraFile::read(&file).unwrap_err().to_string();
        assert!(e.contains("re-run `skincal camera`"), "{name}: {e}");
        std::fs::write(&file, skincal::record_seal::sealed_json(&bad).unwrap()).unwrap();
        let e = CameraFile::read(&file).unwrap_err().to_string();
        assert!(e.contains(hint), "{name}: {e}");
        let cmp = tmp.path().join(format!("cmp-{name}"));
        let o = skincal(&[
            "compare",
            "--job",
            path(&tmp.path().join("no-job.json")),
            "--photo",
            path(&photos.join("checker.tiff")),
            "--camera",
            path(&file),
            "-o",
            path(&cmp),
        ]);
        assert_user_error(&o, hint, &cmp);
        assert!(
            stderr(&o).contains(&format!("{name}.json")),
            "{}",
            stderr(&o)
        );
    }
}
