//! Registration of virtual-lab photos: the chart found at any rotation, the
//! fiducials within a pixel of where the lab put them.

use crate::common;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use common::{load_photo, photo_options, photograph_print};
use skincal::capture::radiometry::densities;
use skincal::capture::registration::{luminance, register};

/// The small 90 x 150 dpi chart ([`common::small_chart_90`]) printed once
/// and photographed at six rotations (`rotation-R/`, 70 % fill) and pushed
/// into two corners of the frame at 40 % and 30 % fill, rotated 8°
/// (`corner/`, `far-corner/`), each on the frame that sees it as a
/// 1600x1200 frame sees the default chart (marks and patches as many
/// pixels across).
fn photos_90() -> &'static Path {
    static CELL: OnceLock<PathBuf> = OnceLock::new();
    common::fixture(&CELL, "registration-photos", |d| {
        let chart = small_chart();
        let frame = common::frame_like_default(&chart, (1600, 1200));
        let mut shots: Vec<_> = ROTATIONS
            .iter()
            .map(|r| {
                let options = photo_options(frame, r.parse().unwrap(), 0.7);
                (d.join(format!("rotation-{r}")), options)
            })
            .collect();
        for (name, offset, fill) in CORNERS {
            let mut options = photo_options(frame, 8.0, fill);
            options.placement.offset = offset;
            shots.push((d.join(name), options));
        }
        photograph_print(&chart, &shots);
    })
}

fn small_chart() -> PathBuf {
    common::small_chart_90().join("chart")
}

const ROTATIONS: [&str; 6] = ["0", "90", "180", "270", "17", "-133"];
const CORNERS: [(&str, [f64; 2], f64); 2] = [
    ("corner", [-0.42, -0.27], 0.4),
    ("far-corner", [0.4, 0.3], 0.3),
];

#[test]
fn finds_the_chart_at_any_rotation_within_a_pixel() {
    let chart = small_chart();
    let manifest = skincal::sim::print_photo::read_manifest(&chart.join("manifest.json")).unwrap();
    for rotation in ROTATIONS {
        let photos = photos_90().join(format!("rotation-{rotation}"));
        let reg = register_photo(&photos, &manifest)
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

/// A chart pushed into a corner of the frame at 40 % fill (the case that
/// once halved a fiducial: its darkest pixels fall at the density floor, are
/// masked, and used to count as bright), and one at 30 % fill.
#[test]
fn a_chart_in_a_corner_of_the_frame_registers() {
    let chart = small_chart();
    let manifest = skincal::sim::print_photo::read_manifest(&chart.join("manifest.json")).unwrap();
    for (name, _, _) in CORNERS {
        let photos = photos_90().join(name);
        let reg = register_photo(&photos, &manifest).unwrap_or_else(|e| panic!("{name}: {e}"));
        let worst = reg.residuals_px.iter().copied().fold(0.0, f64::max);
        assert!(worst < 1.0, "{name}: fiducial residual {worst}");
    }
}

#[test]
fn masked_holes_take_their_neighbours_value() {
    use skincal::capture::registration::fill_masked;
    // A dark 5 x 5 blob with a masked 3 x 3 core, in a bright frame with a
    // masked (saturated) corner.
    let (w, h) = (9, 9);
    let mut v = vec![0.9f32; w * h];
    for y in 2..7 {
        for x in 2..7 {
            v[y * w + x] = if (3..6).contains(&x) && (3..6).contains(&y) {
                f32::NAN
            } else {
                0.05
            };
        }
    }
    v[0] = f32::NAN;
    v[1] = f32::NAN;
    fill_masked(&mut v, w);
    assert!(
        v[4 * w + 4] < 0.2,
        "the blob's core became {}",
        v[4 * w + 4]
    );
    assert!(v[0] > 0.8 && v[1] > 0.8, "the highlight became dark");
    let mut all = vec![f32::NAN; 4];
    fill_masked(&mut all, 2);
    assert_eq!(all, vec![1.0; 4]);
}

#[test]
fn a_photo_without_a_chart_is_refused() {
    let chart = common::chart_90().join("chart");
    let manifest = skincal::sim::print_photo::read_manifest(&chart.join("manifest.json")).unwrap();
    let blank = vec![0.8f32; 400 * 300];
    assert!(register(&blank, 400, 300, &manifest.fiducials).is_err());
}

/// Registers the `chart.tiff` of a print-photo directory.
fn register_photo(
    photos: &Path,
    manifest: &skincal::chart::Manifest,
) -> Result<skincal::capture::registration::Registration, String> {
    let (image, r) = load_photo(photos);
    let lum = luminance(&densities(&image, &r).unwrap(), image.width);
    register(&lum, image.width, image.height, &manifest.fiducials).map_err(|e| e.to_string())
}

fn truth(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("truth.json")).unwrap()).unwrap()
}

/// Registers and reads the shared photo of the 180 x 300 dpi chart
/// ([`common::photo_180`]`(1)`: 1600x1200, rotated 17°, 70 % fill) after
/// `tamper` edits it in memory; returns the readings and the truth.
fn photograph_and_read(
    tamper: impl Fn(&mut skincal::capture::RgbImage, &serde_json::Value),
) -> (
    Vec<skincal::capture::patches::PatchReading>,
    serde_json::Value,
) {
    let chart = common::chart_180().join("chart");
    let photos = common::photo_180(1);
    let manifest = skincal::sim::print_photo::read_manifest(&chart.join("manifest.json")).unwrap();
    let truth = truth(&photos);
    let (mut image, r) = load_photo(&photos);
    tamper(&mut image, &truth);
    let dens = densities(&image, &r).unwrap();
    let reg = register(
        &luminance(&dens, image.width),
        image.width,
        image.height,
        &manifest.fiducials,
    )
    .unwrap();
    let basis = skincal::sim::skin::reference_basis();
    let readings = skincal::capture::patches::read_patches(
        &dens,
        image.width,
        image.height,
        &reg.homography,
        &manifest.patches,
        &basis,
        &Default::default(),
    );
    (readings, truth)
}

#[test]
fn patch_means_match_the_lab_truth_and_clean_patches_are_not_flagged() {
    let (readings, truth) = photograph_and_read(|_, _| {});
    assert_eq!(readings.len(), 900);
    // The arithmetic mean is compared: the print's truth is an area mean, and
    // where the camera resolves the halftone dots the pixel distribution is
    // skewed, so a trimmed mean is biased (+0.009 in R measured here).
    let (mut sum, mut worst, mut signed) = (0.0f64, 0.0f64, [0.0f64; 3]);
    for (r, t) in readings.iter().zip(truth["patches"].as_array().unwrap()) {
        for k in 0..3 {
            let e = r.rgb[k].mean - t["linear_rgb"][k].as_f64().unwrap();
            signed[k] += e / 900.0;
            sum += e.abs();
            worst = worst.max(e.abs());
        }
    }
    eprintln!("signed mean error per channel {signed:?}");
    let mean = sum / 2700.0;
    eprintln!("patch trimmed means vs truth: mean abs error {mean:.4}, worst {worst:.4}");
    assert!(mean < 0.005 && worst < 0.03, "mean {mean}, worst {worst}");
    let flagged: Vec<usize> = readings
        .iter()
        .filter(|r| r.flags.any())
        .map(|r| r.id)
        .collect();
    eprintln!("clean photo: {} patches flagged {flagged:?}", flagged.len());
    assert!(
        flagged.is_empty(),
        "clean photo flagged {} patches: {flagged:?}",
        flagged.len()
    );
}

#[test]
fn dust_over_a_few_patches_flags_those_patches() {
    // A dark dust speck over the centre of the three darkest patches and of
    // three mid-tones (chosen from the lab's truth by mean linear RGB).
    let dusty: Vec<usize> = {
        let (_, truth) = photograph_and_read(|_, _| {});
        let mut by_level: Vec<(f64, usize)> = truth["patches"]
            .as_array()
            .unwrap()
            .iter()
            .enumerate()
            .map(|(i, t)| {
                let rgb = &t["linear_rgb"];
                let mean = (0..3).map(|k| rgb[k].as_f64().unwrap()).sum::<f64>() / 3.0;
                (mean, i + 1)
            })
            .collect();
        by_level.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mid = by_level.len() / 2;
        [0, 1, 2, mid - 1, mid, mid + 1]
            .iter()
            .map(|&k| by_level[k].1)
            .collect()
    };
    let (readings, _) = photograph_and_read(|image, truth| {
        let w = image.width;
        let skincal::capture::Samples::U16 { data, .. } = &mut image.samples else {
            unreachable!()
        };
        for &id in &dusty {
            let c = &truth["patches"][id - 1]["placed"]["centre_px"];
            let (cx, cy) = (
                c[0].as_f64().unwrap() as isize,
                c[1].as_f64().unwrap() as isize,
            );
            for y in cy - 2..=cy + 3 {
                for x in cx - 3..=cx + 2 {
                    for ch in 0..3 {
                        data[(y as usize * w + x as usize) * 3 + ch] /= 4;
                    }
                }
            }
        }
    });
    for &id in &dusty {
        assert!(
            readings[id - 1].flags.nonuniform,
            "dusty patch {id} not flagged: {:?}",
            readings[id - 1].flags
        );
    }
    let others: Vec<usize> = readings
        .iter()
        .filter(|r| !dusty.contains(&r.id) && r.flags.any())
        .map(|r| r.id)
        .collect();
    eprintln!(
        "dusty photo: {} other patches flagged {others:?}",
        others.len()
    );
    assert!(
        others.is_empty(),
        "{} clean patches flagged: {others:?}",
        others.len()
    );
}
