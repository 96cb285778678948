//! The standing probe (`probe_support.rs`) at a few cases a class: bit
//! flips in every sealed file, files swapped between runs, photos of
//! other jobs and charts, a changed camera matrix and numbers that set
//! work must all be refused; none accepted, none panicking or hanging. The
//! longer run is `cargo bench --bench probe`.

use crate::probe_support as probe;

use std::path::PathBuf;
use std::sync::OnceLock;

/// The probe's files, made once per run beside the loader fuzz's seeds.
fn seeds() -> &'static probe::ProbeSeeds {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    static SEEDS: OnceLock<probe::ProbeSeeds> = OnceLock::new();
    SEEDS.get_or_init(|| {
        let fuzz = crate::fuzz_loaders::seeds();
        let mut files = None;
        crate::common::fixture(&DIR, "probe-seeds", |d| {
            files = Some(probe::probe_seeds(fuzz, d))
        });
        files.expect("the probe's files are made once")
    })
}

fn check(name: &str, t: &probe::ClassTally) {
    eprintln!(
        "{name}: {} cases, {} refused, {} contained, {} accepted with changed content, {} panics, {} hangs",
        t.cases, t.refused, t.contained, t.accepted_changed, t.panics, t.hangs
    );
    for e in &t.examples {
        eprintln!("  {e}");
    }
    assert!(t.cases > 0, "{name}: no cases ran");
    assert!(t.clean(), "{name}: see the cases above");
}

#[test]
fn every_known_wrong_input_is_refused_by_the_stage_that_reads_it() {
    let seeds = seeds();
    let work = tempfile::tempdir().unwrap();
    seeds.check_clean(&work.path().join("clean"));
    check(
        "bit flips",
        &probe::bit_flips(seeds, 2, 20261224, work.path()),
    );
    check("swapped files", &probe::swapped_files(seeds, work.path()));
    check(
        "photo of another job",
        &probe::other_jobs(seeds, work.path()),
    );
    check("camera matrix", &probe::camera_matrices(seeds, work.path()));
    check(
        "numbers that set work",
        &probe::numbers_that_set_work(seeds, work.path()),
    );
}
