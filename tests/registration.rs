//! Registration of virtual-lab photos: the chart found at any rotation, the
//! fiducials within a pixel of where the lab put them.

mod common;

use std::path::Path;

use common::{path, skincal, stderr, write_basis};
use skincal::capture::radiometry::densities;
use skincal::capture::registration::{luminance, register};
use skincal::capture::{Radiometry, WhiteReference, load_rgb};
use skincal::color::Transfer;

#[test]
fn finds_the_chart_at_any_rotation_within_a_pixel() {
    let dir = tempfile::tempdir().unwrap();
    let basis = write_basis(dir.path());
    let chart = dir.path().join("chart");
    assert!(
        skincal(&[
            "target",
            "--basis",
            path(&basis),
            "--dpi",
            "90,150",
            "-o",
            path(&chart)
        ])
        .status
        .success()
    );
    let manifest = skincal::sim::print_photo::read_manifest(&chart.join("manifest.json")).unwrap();
    for rotation in ["0", "90", "180", "270", "17", "-133"] {
        let photos = dir.path().join(format!("photo{rotation}"));
        let o = skincal(&[
            "simulate",
            "print-photo",
            "--target",
            path(&chart.join("manifest.json")),
            "--camera-size",
            "1600x1200",
            "--rotation",
            rotation,
            "--fill",
            "0.7",
            "-o",
            path(&photos),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let load = |name: &str| load_rgb(&photos.join(name), "photo").unwrap();
        let image = load("chart.tiff");
        let mut r = Radiometry::new(Transfer::Linear);
        r.white = WhiteReference::Image(load("white.tiff"));
        r.dark = Some(load("dark.tiff"));
        let lum = luminance(&densities(&image, &r).unwrap());
        let reg = register(&lum, image.width, image.height, &manifest.fiducials)
            .unwrap_or_else(|e| panic!("rotation {rotation}: {e}"));
        let truth = truth(&photos);
        let worst_fiducial = reg.residuals_px.iter().copied().fold(0.0, f64::max);
        assert!(
            worst_fiducial < 1.0,
            "rotation {rotation}: fiducial residual {worst_fiducial}"
        );
        for (found, want) in reg
            .fiducial_centres_px
            .iter()
            .zip(truth["fiducials"].as_array().unwrap())
        {
            let (wx, wy) = (
                want["centre_px"][0].as_f64().unwrap(),
                want["centre_px"][1].as_f64().unwrap(),
            );
            assert!(
                (found[0] - wx).hypot(found[1] - wy) < 1.0,
                "rotation {rotation}: {} at {found:?}, truth ({wx}, {wy})",
                want["name"]
            );
        }
        // Every patch centre maps to where the lab put it.
        let mut worst = 0.0f64;
        for (p, t) in manifest
            .patches
            .iter()
            .zip(truth["patches"].as_array().unwrap())
        {
            let m = reg
                .homography
                .apply([p.x_mm + p.size_mm / 2.0, p.y_mm + p.size_mm / 2.0]);
            let (tx, ty) = (
                t["placed"]["centre_px"][0].as_f64().unwrap(),
                t["placed"]["centre_px"][1].as_f64().unwrap(),
            );
            worst = worst.max((m[0] - tx).hypot(m[1] - ty));
        }
        assert!(
            worst < 1.0,
            "rotation {rotation}: patch centres off by up to {worst:.2} px"
        );
    }
}

#[test]
fn a_photo_without_a_chart_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let basis = write_basis(dir.path());
    let chart = dir.path().join("chart");
    assert!(
        skincal(&[
            "target",
            "--basis",
            path(&basis),
            "--dpi",
            "60,100",
            "-o",
            path(&chart)
        ])
        .status
        .success()
    );
    let manifest = skincal::sim::print_photo::read_manifest(&chart.join("manifest.json")).unwrap();
    let blank = vec![0.8f32; 400 * 300];
    assert!(register(&blank, 400, 300, &manifest.fiducials).is_err());
}

fn truth(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("truth.json")).unwrap()).unwrap()
}
