//! Benchmark: `skincal compare` of a 20 Mpx photo of a printed job (the
//! target: ≤ 3 s on the 2-core machines).
//!
//! `cargo bench --bench compare`. Set up (not timed): a 640 × 480 synthetic
//! skin photo, its conventional one-layer print job 60 mm wide at
//! 720 × 1200 dpi with registration marks, printed and photographed by the
//! virtual lab at 5472 × 3648. Timed, as the command does it: reading the
//! photo, its white reference (box-filtered) and dark frame; separating the
//! recorded original; finding the marks and comparing; the side-by-side
//! images; the SHA-256 of every input; writing the outputs.

use std::time::Instant;

use skincal::capture::photo_set::{WHITE_SMOOTH_PX, load_photo_set};
use skincal::chart::Manifest;
use skincal::closed_loop::{
    AppearanceSettings, OriginalFiles, compare_job, load_original, record_original, reflectance,
    side_by_side_images,
};
use skincal::color::CmykConverter;
use skincal::io::{InputFile, write_all_atomic};
use skincal::render::{RenderSettings, render_conventional};
use skincal::sim::lab::mockup_photo_options;
use skincal::sim::photo_files::{print_and_photograph_job, print_photo_files, skin_photo_files};
use skincal::sim::skin_model::simulate_skin;

#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() {
    let dir = tempfile::tempdir().expect("temp dir");
    let (skin, job, photo) = (
        dir.path().join("skin"),
        dir.path().join("job"),
        dir.path().join("photo"),
    );
    eprintln!("setting up: skin photo, print job, 20 Mpx photo of it ...");
    let seed = 2026;
    let simulated = simulate_skin(640, 480, seed);
    write_all_atomic(&skin_photo_files(&skin, &simulated, seed).expect("skin files"))
        .expect("write skin");
    let (image, radiometry) = load_photo_set(&skin, "skin.tiff", "skin photo").expect("skin");
    let basis = skincal::sim::skin::reference_basis();
    let settings = RenderSettings {
        width_mm: 60.0,
        stack: skincal::chart::spec::StackSpec {
            n2: 0,
            n3: 0,
            ..skincal::chart::ChartSpec::default_spec().stack
        },
        halftone: skincal::chart::ChartSpec::default_spec().halftone,
        source: "skin.tiff".into(),
        calibration_id: "conventional".into(),
        original: Some(
            record_original(
                &OriginalFiles::in_photo_set(&skin, "skin.tiff"),
                &radiometry,
                WHITE_SMOOTH_PX,
                None,
            )
            .expect("record"),
        ),
    };
    let printed = render_conventional(
        &reflectance(&image, &radiometry).expect("reflectance"),
        image.width,
        image.height,
        &CmykConverter::fallback(),
        basis,
        [720, 1200],
        &settings,
    )
    .expect("render");
    write_all_atomic(
        &printed
            .files
            .into_iter()
            .map(|(n, b)| (job.join(n), b))
            .collect::<Vec<_>>(),
    )
    .expect("write job");
    let mut options = mockup_photo_options(seed);
    (options.camera.width, options.camera.height) = (5472, 3648);
    let (_, shot) =
        print_and_photograph_job(&job.join("manifest.json"), &options).expect("photograph");
    write_all_atomic(&print_photo_files(&photo, &shot, options.camera.exposure).expect("files"))
        .expect("write photo");

    for run in 1..=3 {
        let out = dir.path().join(format!("cmp{run}"));
        let t = Instant::now();
        let manifest = Manifest::read(&job.join("manifest.json")).expect("manifest");
        let (photo_image, photo_radiometry) =
            load_photo_set(&photo, "chart.tiff", "print photo").expect("photo");
        let t_read = t.elapsed().as_secs_f64();
        let render = manifest.render.as_ref().expect("a job");
        let (original, files) =
            load_original(render.original.as_ref(), &OriginalFiles::default(), &basis)
                .expect("original");
        let t_original = t.elapsed().as_secs_f64();
        let compared = compare_job(
            &manifest,
            &original,
            &photo_image,
            &photo_radiometry,
            &AppearanceSettings::default(),
            skincal::closed_loop::Gamut::Judge,
        )
        .expect("compare");
        let t_compare = t.elapsed().as_secs_f64();
        let mut outputs = side_by_side_images(&original, &compared.compared, "print")
            .expect("images")
            .into_iter()
            .map(|(n, b)| (out.join(n), b))
            .collect::<Vec<_>>();
        let t_images = t.elapsed().as_secs_f64();
        let paths = [
            job.join("manifest.json"),
            photo.join("chart.tiff"),
            photo.join("white.tiff"),
            photo.join("dark.tiff"),
            files.photo.clone(),
        ];
        let inputs: Vec<InputFile> =
            InputFile::hashed_all(&paths.iter().map(|p| p.as_path()).collect::<Vec<_>>())
                .expect("hash");
        let t_hash = t.elapsed().as_secs_f64();
        outputs.push((
            out.join("comparison.json"),
            serde_json::to_vec(&(inputs, &compared.compared.comparison)).expect("json"),
        ));
        write_all_atomic(&outputs).expect("write");
        let total = t.elapsed().as_secs_f64();
        let m = &compared.compared.comparison.maps;
        println!(
            "compare of a {}x{} photo (run {run}): {total:.2} s = read {t_read:.2} + original {:.2} + marks and comparison {:.2} + images {:.2} + SHA-256 {:.2} + write {:.2}; melanin RMSE {:.4} %, mark residual {:.2} px",
            photo_image.width,
            photo_image.height,
            t_original - t_read,
            t_compare - t_original,
            t_images - t_compare,
            t_hash - t_images,
            total - t_hash,
            m.melanin.rmse_percent_of_range,
            compared
                .registration
                .residuals_px
                .iter()
                .copied()
                .fold(0.0, f64::max)
        );
    }
}
