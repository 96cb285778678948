//! The standing probe at length: `cargo bench --bench probe [-- FLIPS_PER_FILE [SEED]]`
//! (default 30 flips per sealed file, seed 1) makes the probe's files with
//! skincal itself, runs every class of known-wrong input through the
//! command that reads it and prints, per class, how the cases ended:
//! refused (exit 2), contained (exit 1), accepted with changed content
//! (exit 0), panics and hangs; then the flipped photo pixels that no check
//! can see, counted apart. Exit code 1 when any case of a class was
//! accepted, panicked or hung.

#[path = "../tests/it/fuzz_support.rs"]
mod fuzz_support;
#[path = "../tests/it/probe_support.rs"]
mod probe_support;

use std::time::Instant;

use probe_support as probe;

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let flips: usize = args.first().and_then(|a| a.parse().ok()).unwrap_or(30);
    let seed: u64 = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(1);
    let dir = tempfile::tempdir().expect("a temporary directory");
    eprintln!(
        "making the probe's files (charts, photos, fits, a calibration, a camera, two print jobs) ..."
    );
    let [seeds_dir, probe_dir] = ["seeds", "probe"].map(|d| dir.path().join(d));
    for d in [&seeds_dir, &probe_dir] {
        std::fs::create_dir_all(d).expect("a folder for the probe's files");
    }
    let fuzz = fuzz_support::seed_files(&seeds_dir);
    let seeds = probe::probe_seeds(&fuzz, &probe_dir);
    let work = dir.path().join("work");
    seeds.check_clean(&work.join("clean"));
    println!(
        "{:<24} {:>6} {:>8} {:>10} {:>9} {:>6} {:>6} {:>8}",
        "class", "cases", "refused", "contained", "accepted", "panic", "hang", "cases/s"
    );
    let mut clean = true;
    type Class<'a> = Box<dyn Fn() -> probe::ClassTally + 'a>;
    let classes: [(&str, Class); 5] = [
        (
            "bit flips",
            Box::new(|| probe::bit_flips(&seeds, flips, seed, &work)),
        ),
        (
            "swapped files",
            Box::new(|| probe::swapped_files(&seeds, &work)),
        ),
        (
            "photo of another job",
            Box::new(|| probe::other_jobs(&seeds, &work)),
        ),
        (
            "camera matrix",
            Box::new(|| probe::camera_matrices(&seeds, &work)),
        ),
        (
            "numbers that set work",
            Box::new(|| probe::numbers_that_set_work(&seeds, &work)),
        ),
    ];
    for (name, class) in classes {
        let started = Instant::now();
        let t = class();
        println!(
            "{:<24} {:>6} {:>8} {:>10} {:>9} {:>6} {:>6} {:>8.1}",
            name,
            t.cases,
            t.refused,
            t.contained,
            t.accepted_changed,
            t.panics,
            t.hangs,
            t.cases as f64 / started.elapsed().as_secs_f64()
        );
        for e in &t.examples {
            println!("  {e}");
        }
        clean &= t.clean();
    }
    let (cases, accepted, largest) = probe::pixel_flips(&seeds, flips, seed, &work);
    println!(
        "undetectable: {cases} photos with 1-8 pixel bits flipped, {accepted} accepted, mean dE00 moved by at most {largest:.4}"
    );
    if !clean {
        std::process::exit(1);
    }
}
