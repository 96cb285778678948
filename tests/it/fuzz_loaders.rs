//! Every file loader under seeded mutation (`fuzz_support.rs`): a few
//! thousand mutated manifests, calibrations (resealed with a valid checksum
//! and not), basis, closed-loop, ingest, summary and index files,
//! measurement tables (CSV and Parquet), adjective pairs, rating sheets and
//! PNG/JPEG/TIFF images. None may panic or hang, no refusal may quote a
//! run of 300 characters of its input (or exceed 4000), and each known-bad edit
//! must be refused. The longer run is `cargo bench --bench fuzz`.

use crate::fuzz_support as fuzz;

use std::path::PathBuf;
use std::sync::OnceLock;

/// The loaders' seed files, made once per run in a shared fixture folder.
pub(crate) fn seeds() -> &'static fuzz::SeedFiles {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    static SEEDS: OnceLock<fuzz::SeedFiles> = OnceLock::new();
    SEEDS.get_or_init(|| {
        let mut files = None;
        crate::common::fixture(&DIR, "fuzz-seeds", |d| files = Some(fuzz::seed_files(d)));
        files.expect("the seed files are made once")
    })
}

fn report(name: &str, t: &fuzz::Tally) {
    eprintln!(
        "{name}: {} cases, {} accepted, {} refused, {} panics, {} hangs, {} wrongly accepted, {} over-long or echoing messages",
        t.cases, t.accepted, t.refused, t.panics, t.hangs, t.wrongly_accepted, t.long_messages
    );
    for e in &t.examples {
        eprintln!("  {e}");
    }
}

#[test]
fn known_bad_files_are_refused() {
    let files = seeds();
    let loaders = fuzz::loaders(files);
    let work = tempfile::tempdir().unwrap();
    fuzz::check_seeds(&loaders, work.path());
    let cases = fuzz::bad_cases();
    let tally = fuzz::run_bad(&loaders, &cases, work.path());
    report("known-bad", &tally);
    assert_eq!(tally.cases, cases.len());
    assert!(tally.clean(), "see the cases above");
    assert_eq!(tally.refused, cases.len());
}

#[test]
fn mutated_files_never_panic_hang_or_echo() {
    let files = seeds();
    let loaders = fuzz::loaders(files);
    let work = tempfile::tempdir().unwrap();
    // Quiet: the panics being counted would otherwise print their messages.
    fuzz::quiet_case_panics();
    let tally = fuzz::run_random(&loaders, 200, 20261217, work.path());
    report("random", &tally);
    assert_eq!(tally.cases, 200 * loaders.len());
    assert!(tally.clean(), "see the cases above");
    // The harness must reach past the first check: some mutations of every
    // kind are accepted (harmless edits), most are refused.
    assert!(
        tally.accepted > 0 && tally.refused > tally.cases / 4,
        "{tally:?}"
    );
}
