//! The virtual lab's speed against its target: print-photo of the
//! full default chart (720 x 1200 dpi plates) at the default 20 Mpx camera in
//! <= 30 s on the project's 2-core machines, plates read from disk and the
//! three 16-bit frames encoded included.
//!
//! Run: `cargo bench --bench simulate` (prints its figures; nothing is asserted).

use std::time::Instant;

use skincal::capture::image_file::encode_rgb16_tiff;
use skincal::chart::{ChartLevels, ChartSpec, build_chart};
use skincal::color::CmykConverter;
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
    let options = PrintPhotoOptions::default();
    for run in 0..2 {
        let t = Instant::now();
        let manifest = read_manifest(&dir.path().join("manifest.json")).expect("manifest");
        let planes = read_planes(&manifest, dir.path()).expect("planes");
        let read = t.elapsed().as_secs_f64();
        let photo = print_and_photograph(&manifest, &planes, &options);
        let simulated = t.elapsed().as_secs_f64();
        let frames: Vec<Vec<u8>> = [&photo.chart, &photo.white, &photo.dark]
            .iter()
            .map(|f| encode_rgb16_tiff(photo.width, photo.height, f).expect("encodes"))
            .collect();
        let total = t.elapsed().as_secs_f64();
        println!(
            "run {run}: {} x {} px photo of the default chart: plates read {read:.1} s, printed + photographed {:.1} s, frames encoded ({:.0} MB) {total:.1} s in all  [target <= 30 s]",
            photo.width,
            photo.height,
            simulated - read,
            frames.iter().map(Vec::len).sum::<usize>() as f64 / 1e6
        );
    }
}
