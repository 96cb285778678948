//! The whole default chart (199 mm square, 720 x 1200 dpi, two CMYK layers,
//! white and clear plates) built and written, against the
//! figure of <= 10 s on the project's 2-core machines.
//!
//! Run: `cargo bench --bench target` (prints its figures; nothing is asserted).

use std::time::Instant;

use skincal::chart::{ChartLevels, ChartSpec, build_chart};
use skincal::color::CmykConverter;
use skincal::io::write_all_atomic;

fn main() {
    let spec = ChartSpec::default_spec();
    let levels = ChartLevels::from_spec(&spec);
    let basis = skincal::sim::skin::reference_basis();
    let profile = std::path::Path::new("/usr/share/color/icc/ghostscript/default_cmyk.icc");
    let converter = if profile.is_file() {
        CmykConverter::from_profile(profile, spec.color.intent)
            .expect("Debian's CMYK profile loads")
    } else {
        println!("(no Debian CMYK profile installed: using the fallback conversion)");
        CmykConverter::fallback()
    };
    let dir = tempfile::tempdir().expect("temp dir");
    for run in 0..3 {
        let t = Instant::now();
        let target =
            build_chart(&spec, &levels, &basis, &converter, &[]).expect("default chart builds");
        let built = t.elapsed().as_secs_f64();
        let files: Vec<_> = target
            .files
            .into_iter()
            .map(|(n, b)| (dir.path().join(n), b))
            .collect();
        let bytes: usize = files.iter().map(|(_, b)| b.len()).sum();
        write_all_atomic(&files).expect("written");
        let total = t.elapsed().as_secs_f64();
        println!(
            "run {run}: default chart {} x {} px x 12 plates: built in {built:.2} s, written ({:.1} MB) in {total:.2} s in all  [target <= 10 s]",
            target.manifest.chart.width_px,
            target.manifest.chart.height_px,
            bytes as f64 / 1e6
        );
    }
}
