//! The long fuzz run: `cargo bench --bench fuzz [-- CASES_PER_LOADER [SEED]]`
//! (default 2000 per loader) mutates every loader's seed file and prints
//! cases per second and the counts of panics, hangs, wrongly accepted
//! inputs and over-long or input-quoting messages, per loader and in all. Exit code 1 when
//! any of those is not 0.

#[path = "../tests/it/fuzz_support.rs"]
mod fuzz;

use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let cases: usize = args.first().and_then(|a| a.parse().ok()).unwrap_or(2000);
    let seed: u64 = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(1);
    let dir = tempfile::tempdir().expect("a temporary directory");
    eprintln!("making seed files (a chart, a fit, a calibration) ...");
    let files = fuzz::seed_files(dir.path());
    let loaders = fuzz::loaders(&files);
    let work = dir.path().join("work");
    std::fs::create_dir_all(&work).unwrap();
    fuzz::check_seeds(&loaders, &work);
    std::panic::set_hook(Box::new(|_| {}));
    let mut all = fuzz::Tally::default();
    println!(
        "{:<22} {:>7} {:>9} {:>8} {:>7} {:>6} {:>6} {:>6}",
        "loader", "cases", "cases/s", "accepted", "refused", "panic", "hang", "wrong"
    );
    for loader in &loaders {
        let started = Instant::now();
        let t = fuzz::run_random(std::slice::from_ref(loader), cases, seed, &work);
        let rate = t.cases as f64 / started.elapsed().as_secs_f64();
        println!(
            "{:<22} {:>7} {:>9.0} {:>8} {:>7} {:>6} {:>6} {:>6}",
            loader.name,
            t.cases,
            rate,
            t.accepted,
            t.refused,
            t.panics,
            t.hangs,
            t.wrongly_accepted
        );
        all.add(&t);
    }
    let started = Instant::now();
    let bad = fuzz::run_bad(&loaders, &fuzz::bad_cases(), &work);
    println!(
        "{:<22} {:>7} {:>9.0} {:>8} {:>7} {:>6} {:>6} {:>6}",
        "known-bad",
        bad.cases,
        bad.cases as f64 / started.elapsed().as_secs_f64(),
        bad.accepted,
        bad.refused,
        bad.panics,
        bad.hangs,
        bad.wrongly_accepted
    );
    all.add(&bad);
    let _ = std::panic::take_hook();
    println!(
        "total: {} cases, {} panics, {} hangs, {} wrongly accepted, {} over-long or echoing messages",
        all.cases, all.panics, all.hangs, all.wrongly_accepted, all.long_messages
    );
    for e in &all.examples {
        println!("  {e}");
    }
    if !all.clean() {
        std::process::exit(1);
    }
}
