//! Reading a chart photo against its target: one 20 Mpx 16-bit
//! photo, chart found and all 900 patches read and separated in <= 3 s on the
//! project's 2-core machines (file I/O excluded). The photo comes from the
//! virtual lab (made first, not timed).
//!
//! Run: `cargo bench --bench ingest` (prints its figures; nothing is asserted).

use std::time::Instant;

use skincal::capture::patches::{ReadOptions, read_patches};
use skincal::capture::radiometry::densities;
use skincal::capture::registration::{luminance, register};
use skincal::capture::{Radiometry, RgbImage, Samples, WhiteReference};
use skincal::chart::{ChartLevels, ChartSpec, build_chart};
use skincal::color::{CmykConverter, Transfer};
use skincal::io::write_all_atomic;
use skincal::sim::print_photo::{read_manifest, read_planes};
use skincal::sim::{PrintPhotoOptions, print_and_photograph};

fn main() {
    let spec = ChartSpec::default_spec();
    let basis = skincal::sim::skin::reference_basis();
    let target = build_chart(
        &spec,
        &ChartLevels::from_spec(&spec),
        &basis,
        &CmykConverter::fallback(),
        &[],
    )
    .expect("default chart builds");
    let dir = tempfile::tempdir().expect("temp dir");
    let files: Vec<_> = target
        .files
        .into_iter()
        .map(|(n, b)| (dir.path().join(n), b))
        .collect();
    write_all_atomic(&files).expect("chart written");
    let manifest = read_manifest(&dir.path().join("manifest.json")).expect("manifest");
    let planes = read_planes(&manifest, dir.path()).expect("planes");
    let photo = print_and_photograph(&manifest, &planes, &PrintPhotoOptions::default());
    let frame = |data: &[u16]| RgbImage {
        width: photo.width,
        height: photo.height,
        samples: Samples::U16 {
            data: data.to_vec(),
            file_bits: 16,
        },
    };
    let image = frame(&photo.chart);
    let mut radiometry = Radiometry::new(Transfer::Linear);
    radiometry.white = WhiteReference::Image(frame(&photo.white));
    radiometry.dark = Some(frame(&photo.dark));
    for run in 0..3 {
        let t = Instant::now();
        let dens = densities(&image, &radiometry).expect("radiometry");
        let flat = t.elapsed().as_secs_f64();
        let reg = register(
            &luminance(&dens, image.width),
            image.width,
            image.height,
            &manifest.fiducials,
        )
        .expect("chart found");
        let registered = t.elapsed().as_secs_f64();
        let readings = read_patches(
            &dens,
            image.width,
            image.height,
            &reg.homography,
            &manifest.patches,
            &basis,
            &ReadOptions::default(),
        );
        let total = t.elapsed().as_secs_f64();
        println!(
            "run {run}: {} x {} px: flat-field {flat:.2} s, registration {:.2} s, {} patches read and separated {:.2} s; {total:.2} s in all (worst fiducial residual {:.2} px)  [target <= 3 s]",
            image.width,
            image.height,
            registered - flat,
            readings.len(),
            total - registered,
            reg.residuals_px.iter().copied().fold(0.0, f64::max)
        );
    }
}
