//! `skincal compare`: a photographed print job found by its own
//! registration marks at any rotation, compared with its recorded
//! original; the metric's floor (one print, two photos); bad inputs.

use crate::common;

use std::path::{Path, PathBuf};

use common::{assert_user_error, load_photo, path, print_photo, skincal, stderr};
use skincal::capture::photo_set::{WHITE_SMOOTH_PX, load_photo_set};
use skincal::chart::{ChartSpec, Manifest};
use skincal::closed_loop::{
    AppearanceSettings, ComparisonFile, OriginalFiles, compare_job, print_as_original,
    record_original, reflectance,
};
use skincal::color::CmykConverter;
use skincal::render::{RenderSettings, render_conventional};
use skincal::sim::lab::registration_error_px;
use skincal::sim::photo_files::read_photo_truth;
use skincal::sim::skin::reference_basis;

/// Writes a 160 × 120 synthetic skin photo set to `dir/skin` and its
/// conventional one-layer print job, 30 mm wide at 360 × 600 dpi, to
/// `dir/job` (framed by registration marks, its original recorded);
/// returns the job's manifest path.
fn conventional_job(dir: &Path) -> PathBuf {
    conventional_job_screened(dir, ChartSpec::default_spec().halftone.seed)
}

/// As [`conventional_job`], screened with halftone seed `screen_seed`: another
/// job of the same skin and the same marks.
fn conventional_job_screened(dir: &Path, screen_seed: u64) -> PathBuf {
    let skin = dir.join("skin");
    let o = skincal(&[
        "simulate",
        "skin",
        "--size",
        "160x120",
        "--seed",
        "5",
        "-o",
        path(&skin),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (image, radiometry) = load_photo_set(&skin, "skin.tiff", "skin photo").unwrap();
    let original = record_original(
        &OriginalFiles::in_photo_set(&skin, "skin.tiff"),
        &radiometry,
        WHITE_SMOOTH_PX,
        None,
    )
    .unwrap();
    let stack = skincal::chart::spec::StackSpec {
        n2: 0,
        n3: 0,
        ..ChartSpec::default_spec().stack
    };
    let job = render_conventional(
        &reflectance(&image, &radiometry).unwrap(),
        image.width,
        image.height,
        &CmykConverter::fallback(),
        reference_basis(),
        [360, 600],
        &RenderSettings {
            width_mm: 30.0,
            stack,
            halftone: skincal::chart::spec::HalftoneSpec {
                seed: screen_seed,
                ..ChartSpec::default_spec().halftone
            },
            source: skin.join("skin.tiff").display().to_string(),
            calibration_id: "conventional".into(),
            original: Some(original),
        },
    )
    .unwrap();
    let job_dir = dir.join("job");
    std::fs::create_dir_all(&job_dir).unwrap();
    for (name, bytes) in job.files {
        std::fs::write(job_dir.join(name), bytes).unwrap();
    }
    job_dir.join("manifest.json")
}

/// `skincal compare` of the photo in `photo` into `out`.
fn compare(job: &Path, photo: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    let files = ["chart.tiff", "white.tiff", "dark.tiff"].map(|f| photo.join(f));
    let mut args = vec![
        "compare",
        "--job",
        path(job),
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
fn finds_a_print_job_by_its_marks_at_any_rotation() {
    let dir = tempfile::tempdir().unwrap();
    let job = conventional_job(dir.path());
    let job_dir = job.parent().unwrap();
    let manifest = Manifest::read(&job).unwrap();
    assert_eq!(manifest.fiducials.len(), 5);
    // One print photographed at four rotations (`simulate print-photo
    // --camera-size 1200x900 --rotation R --fill 0.7`); every photo has the
    // lab's default perspective tilt (3 %).
    const ROTATIONS: [&str; 4] = ["0", "90", "180", "17"];
    let photo_of = |rotation: &str| dir.path().join(format!("photo{rotation}"));
    let shots: Vec<_> = ROTATIONS
        .iter()
        .map(|r| {
            (
                photo_of(r),
                common::photo_options((1200, 900), r.parse().unwrap(), 0.7),
            )
        })
        .collect();
    common::photograph_print(job_dir, &shots);
    for rotation in ROTATIONS {
        let photo = photo_of(rotation);
        let out = dir.path().join(format!("cmp{rotation}"));
        let o = compare(&job, &photo, &out, &["--write-maps"]);
        assert!(o.status.success(), "rotation {rotation}: {}", stderr(&o));
        let file = ComparisonFile::read(&out.join("comparison.json")).unwrap();
        let r = &file.registration;
        assert_eq!(r.residuals_px.len(), 5);
        assert!(
            r.max_residual_px < 1.0,
            "rotation {rotation}: mark residual {} px",
            r.max_residual_px
        );
        let truth = read_photo_truth(&photo.join("truth.json")).unwrap();
        let error = registration_error_px(
            |x, y| truth.homography.apply(x, y),
            &r.homography,
            &file.print.image_mm,
        );
        assert!(
            error < 0.5,
            "rotation {rotation}: the compared grid is {error:.2} px from the lab's truth"
        );
        // The print is of its original: the maps correlate.
        let maps = &file.comparison.maps;
        let rim = maps.rim_px.expect("the rim is recorded");
        assert!((1..10).contains(&rim), "{maps:?}");
        assert_eq!(maps.pixels, (160 - 2 * rim) * (120 - 2 * rim));
        assert_eq!(maps.melanin.decile_rmse_percent.len(), 10);
        assert!(maps.melanin.correlation > 0.5, "{maps:?}");
        for name in [
            "original.png",
            "print.png",
            "print-delta-e00.png",
            "print-delta-e00.svg",
            "maps/melanin.tiff",
        ] {
            assert!(out.join(name).is_file(), "{name}");
        }
        for role in [
            "job",
            "photo",
            "white",
            "dark",
            "original",
            "original_white",
        ] {
            assert_eq!(file.inputs[role].sha256.len(), 64, "{role}");
        }
    }
}

/// One print photographed twice (another camera noise, another placement)
/// and compared with itself: what the metric reports for a perfect print.
/// Its appearance floor is far below a just-noticeable difference, and its
/// map floor below what it measures of the print against its original (so
/// that figure is the print's, not the metric's noise). The map floor of
/// this small job at half the printer's resolution, photographed with the
/// industrial sensor at 1600 × 1200, is not below 1 % of range; the demo's
/// prints, photographed with the studio sensor at 2400 × 1800, are (the
/// demo test asserts it; the README gives the figures).
#[test]
fn a_print_against_a_second_photo_of_itself_is_the_metric_floor() {
    let dir = tempfile::tempdir().unwrap();
    let job = conventional_job(dir.path());
    let job_dir = job.parent().unwrap();
    let manifest = Manifest::read(&job).unwrap();
    let (first, second) = (dir.path().join("first"), dir.path().join("second"));
    let camera = ["--camera-size", "1600x1200", "--fill", "0.9", "--seed", "3"];
    // The same print (the same seed for its defects), another camera noise.
    print_photo(
        job_dir,
        &first,
        &[&camera[..], &["--rotation", "3"]].concat(),
    );
    print_photo(
        job_dir,
        &second,
        &[&camera[..], &["--rotation", "-2", "--photo-seed", "77"]].concat(),
    );
    let (image, radiometry) = load_photo(&first);
    let size = manifest.render.as_ref().unwrap().source_px;
    let original = print_as_original(&manifest, &image, &radiometry, size).unwrap();
    let (image, radiometry) = load_photo(&second);
    let floor = compare_job(
        &manifest,
        &original,
        &image,
        &radiometry,
        &AppearanceSettings::default(),
        skincal::closed_loop::Gamut::Skip,
    )
    .unwrap()
    .compared
    .comparison;
    eprintln!("metric floor: {floor:?}");
    let appearance = floor.appearance.as_ref().expect("interior pixels");
    assert!(appearance.mean < 0.3, "{appearance:?}");
    // The same photo against the job's original.
    let (original, _) = skincal::closed_loop::load_original(
        manifest.render.as_ref().unwrap().original.as_ref(),
        &OriginalFiles::default(),
        &manifest.basis,
    )
    .unwrap();
    let measured = compare_job(
        &manifest,
        &original,
        &image,
        &radiometry,
        &AppearanceSettings::default(),
        skincal::closed_loop::Gamut::Judge,
    )
    .unwrap()
    .compared
    .comparison;
    eprintln!("against the original: {measured:?}");
    for (f, m) in [
        (&floor.maps.melanin, &measured.maps.melanin),
        (&floor.maps.hemoglobin, &measured.maps.hemoglobin),
    ] {
        assert!(
            f.rmse_percent_of_range < m.rmse_percent_of_range,
            "floor {f:?} against the original {m:?}"
        );
        assert!(f.correlation > 0.8, "{f:?}");
    }
    let against_original = measured.appearance.unwrap();
    assert!(appearance.mean < against_original.mean / 5.0);
    // The area-mean regions: all 24 read; a print against itself agrees
    // within the noise of a region's mean, far closer than the original.
    for a in [appearance, &against_original] {
        assert_eq!(
            a.regions.len(),
            skincal::closed_loop::REGION_COLUMNS * skincal::closed_loop::REGION_ROWS
        );
    }
    let worst = |a: &skincal::closed_loop::AppearanceDifference| {
        a.regions.iter().map(|r| r.delta_e00).fold(0.0, f64::max)
    };
    assert!(worst(appearance) < 0.3, "{:?}", appearance.regions);
    assert!(worst(appearance) < worst(&against_original) / 5.0);
}

#[test]
fn refuses_what_it_cannot_compare() {
    let dir = tempfile::tempdir().unwrap();
    let job = conventional_job(dir.path());
    let job_dir = job.parent().unwrap();
    let photo = dir.path().join("photo");
    print_photo(
        job_dir,
        &photo,
        &["--camera-size", "800x600", "--fill", "0.8"],
    );

    // A chart's manifest is not a print job.
    let chart = common::chart_90().join("chart");
    let out = dir.path().join("out");
    let o = compare(&chart.join("manifest.json"), &photo, &out, &[]);
    assert_user_error(&o, "not a print job", &out);

    // A photo without the job in it (the white reference).
    let blank = dir.path().join("blank");
    std::fs::create_dir_all(&blank).unwrap();
    for f in ["white.tiff", "dark.tiff"] {
        std::fs::copy(photo.join(f), blank.join(f)).unwrap();
    }
    std::fs::copy(photo.join("white.tiff"), blank.join("chart.tiff")).unwrap();
    let o = compare(&job, &blank, &out, &[]);
    assert_user_error(&o, "registration marks", &out);

    // A photo of another job with the same marks (the same skin, screened
    // with another seed): refused by its identity code, naming both.
    let other_job = conventional_job_screened(&dir.path().join("other"), 99);
    let other_photo = dir.path().join("other-photo");
    print_photo(
        other_job.parent().unwrap(),
        &other_photo,
        &["--camera-size", "800x600", "--fill", "0.8"],
    );
    let code = |job: &Path| Manifest::read(job).unwrap().identity.unwrap().code;
    let (mine, theirs) = (code(&job), code(&other_job));
    assert_ne!(mine, theirs);
    let o = compare(&job, &other_photo, &out, &[]);
    assert_user_error(&o, &format!("shows identity code {theirs}"), &out);
    assert!(stderr(&o).contains(&format!("this manifest is of {mine}")));
    let o = compare(&job, &photo, &out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let file = ComparisonFile::read(&out.join("comparison.json")).unwrap();
    assert_eq!(file.registration.identity.as_deref(), Some(mine.as_str()));
    std::fs::remove_dir_all(&out).unwrap();
    // A job made before the code (its manifest without one) is compared
    // with a warning.
    let mut json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&job).unwrap()).unwrap();
    json.as_object_mut().unwrap().remove("identity");
    let legacy = job_dir.join("legacy-manifest.json");
    std::fs::write(&legacy, json.to_string()).unwrap();
    let o = compare(&legacy, &photo, &out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("carries no identity code"),
        "{}",
        stderr(&o)
    );
    std::fs::remove_dir_all(&out).unwrap();

    // A white reference of another size.
    let o = compare(
        &job,
        &photo,
        &out,
        &["--white", path(&dir.path().join("skin/white.tiff"))],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(!out.exists());

    // The original is not the one the job was rendered from.
    let other = dir.path().join("other.tiff");
    std::fs::copy(photo.join("white.tiff"), &other).unwrap();
    let o = compare(&job, &photo, &out, &["--original", path(&other)]);
    assert_user_error(&o, "rendered from a 160x120 photo", &out);

    // The recorded original has changed, then is gone.
    let skin = dir.path().join("skin/skin.tiff");
    let bytes = std::fs::read(&skin).unwrap();
    std::fs::write(&skin, &bytes[..bytes.len() - 1]).unwrap();
    let o = compare(&job, &photo, &out, &[]);
    assert_user_error(&o, "has changed since the render", &out);
    std::fs::remove_file(&skin).unwrap();
    let o = compare(&job, &photo, &out, &[]);
    assert_user_error(&o, "pass --original", &out);

    // A viewing distance that is not one.
    let o = compare(&job, &photo, &out, &["--viewing-distance-cm", "0"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(!out.exists());
}
