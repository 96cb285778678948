//! The standing probe of the chain of custody: the commands themselves,
//! run on files that are known to be wrong, each case classed by how the
//! command ended. Shared by the test (`tests/it/probe.rs`, a few cases of
//! each class) and the benchmark (`cargo bench --bench probe`, as many bit
//! flips as asked, the table in docs/benchmarks.md).
//!
//! Classes (every case changes what the command reads, so exit 0 is
//! counted as *accepted with changed content*, whose target is 0):
//! - `bit flips`: 1-8 random bits of a sealed file flipped (the measurement
//!   table, ingest.json, summary.json, a model, a calibration,
//!   camera.json), then the stage that reads it;
//! - `swapped files`: a file of one run put among another run's;
//! - `photo of another job`: a photo of another print job or chart;
//! - `camera matrix`: the selected model's matrix zeroed, negated or scaled,
//!   as edited and resealed by hand;
//! - `numbers that set work`: sizes and counts in a manifest or a
//!   calibration beyond their flags' bounds (a hang is counted too).
//!
//! One change cannot be detected: a flipped bit in a photo's pixels is a
//! different photo. Those cases are run and counted apart
//! ([`pixel_flips`]), with how far they move the figure.

#![allow(dead_code)]

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde_json::{Value, json};

use crate::fuzz_support::SeedFiles;

/// A case slower than this counts as a hang.
pub const CASE_LIMIT: Duration = Duration::from_secs(60);

/// How one run of a command ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Outcome {
    /// Exit 2: bad input, refused.
    Refused,
    /// Exit 1: an internal failure, contained.
    Contained,
    /// Exit 0.
    Accepted,
    /// A panic's message, or a death by signal.
    Panicked,
    /// Still running at [`CASE_LIMIT`] (killed).
    Hung,
}

/// The counts of one class.
#[derive(Clone, Debug, Default)]
pub struct ClassTally {
    pub cases: usize,
    pub refused: usize,
    pub contained: usize,
    /// Exit 0 on changed input: the figure the target holds at 0.
    pub accepted_changed: usize,
    pub panics: usize,
    pub hangs: usize,
    /// What each case that was not refused was, with its message.
    pub examples: Vec<String>,
}

impl ClassTally {
    fn add(&mut self, what: &str, outcome: Outcome, stderr: &str) {
        self.cases += 1;
        match outcome {
            Outcome::Refused => self.refused += 1,
            Outcome::Contained => self.contained += 1,
            Outcome::Accepted => self.accepted_changed += 1,
            Outcome::Panicked => self.panics += 1,
            Outcome::Hung => self.hangs += 1,
        }
        if outcome != Outcome::Refused && self.examples.len() < 10 {
            let last = stderr.lines().last().unwrap_or("");
            self.examples.push(format!("{what}: {outcome:?}: {last}"));
        }
    }

    /// No case accepted, panicked or hung.
    pub fn clean(&self) -> bool {
        self.accepted_changed == 0 && self.panics == 0 && self.hangs == 0
    }
}

/// Runs `skincal args` with [`CASE_LIMIT`]: how it ended and its stderr.
pub fn run(args: &[String]) -> (Outcome, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_skincal"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("skincal starts");
    let mut pipe = child.stderr.take().expect("stderr piped");
    let reader = std::thread::spawn(move || {
        let mut text = String::new();
        let _ = pipe.read_to_string(&mut text);
        text
    });
    let started = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().expect("waits") {
            break Some(status);
        }
        if started.elapsed() > CASE_LIMIT {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let stderr = reader.join().unwrap_or_default();
    let outcome = match status.map(|s| s.code()) {
        None => Outcome::Hung,
        _ if stderr.contains("panicked") => Outcome::Panicked,
        Some(Some(2)) => Outcome::Refused,
        Some(Some(1)) => Outcome::Contained,
        Some(Some(0)) => Outcome::Accepted,
        Some(_) => Outcome::Panicked,
    };
    (outcome, stderr)
}

fn s(p: &Path) -> String {
    p.to_str().expect("a UTF-8 path").to_string()
}

fn args(parts: &[&str]) -> Vec<String> {
    parts.iter().map(|p| p.to_string()).collect()
}

fn skincal_ok(parts: &[&str]) {
    let (outcome, stderr) = run(&args(parts));
    assert_eq!(outcome, Outcome::Accepted, "skincal {parts:?}: {stderr}");
}

/// Copies every file of `from` (and its `models/`) into `to`.
fn copy_dir(from: &Path, to: &Path) {
    for sub in ["", "models"] {
        let Ok(entries) = std::fs::read_dir(from.join(sub)) else {
            continue;
        };
        std::fs::create_dir_all(to.join(sub)).unwrap();
        for e in entries {
            let e = e.unwrap();
            if e.file_type().unwrap().is_file() {
                std::fs::copy(e.path(), to.join(sub).join(e.file_name())).unwrap();
            }
        }
    }
}

/// The arguments that name the photo set `photo` (as `simulate
/// print-photo` writes it): `--photo`, `--white`, `--dark`.
fn photo_set(photo: &Path) -> Vec<String> {
    [
        ("--photo", "chart.tiff"),
        ("--white", "white.tiff"),
        ("--dark", "dark.tiff"),
    ]
    .into_iter()
    .flat_map(|(flag, file)| [flag.to_string(), s(&photo.join(file))])
    .collect()
}

/// `skincal ingest` of the photo set `photo` of `chart` with `basis` into `out`.
fn ingest_args(chart: &Path, basis: &Path, photo: &Path, out: &Path) -> Vec<String> {
    let mut a = args(&[
        "ingest",
        "--target",
        &s(&chart.join("manifest.json")),
        "--basis",
        &s(basis),
    ]);
    a.extend(photo_set(photo));
    a.extend(args(&["-o", &s(out)]));
    a
}

/// The files the probe attacks, made by skincal itself beside the loader
/// fuzz's seed files: a second photo of the chart and its measurement and
/// fit, a second chart (the same layout at another dpi) and its photo, a
/// camera characterisation, a skin, its calibrated print job and its
/// conventional print job, each photographed.
pub struct ProbeSeeds {
    pub files: PathBuf,
    pub basis: PathBuf,
    pub chart: PathBuf,
    pub photo: PathBuf,
    pub meas: PathBuf,
    pub fit: PathBuf,
    pub calibration: PathBuf,
    pub registry: PathBuf,
    pub meas_b: PathBuf,
    pub fit_b: PathBuf,
    pub chart_b: PathBuf,
    pub chart_b_photo: PathBuf,
    pub camera: PathBuf,
    pub skin: PathBuf,
    pub job: PathBuf,
    pub job_photo: PathBuf,
    pub other_job: PathBuf,
    pub other_photo: PathBuf,
}

/// Makes the probe's files in `dir` around the loader fuzz's `seeds`.
pub fn probe_seeds(seeds: &SeedFiles, dir: &Path) -> ProbeSeeds {
    let d = |name: &str| dir.join(name);
    let photo = seeds.chart.parent().unwrap().join("photo");
    let photo_b = d("photo-b");
    let manifest = s(&seeds.chart.join("manifest.json"));
    skincal_ok(&[
        "simulate",
        "print-photo",
        "--target",
        &manifest,
        "--camera-size",
        "1200x900",
        "--seed",
        "2",
        "-o",
        &s(&photo_b),
    ]);
    let ingest = ingest_args(&seeds.chart, &seeds.basis, &photo_b, &d("meas-b"));
    let (outcome, stderr) = run(&ingest);
    assert_eq!(outcome, Outcome::Accepted, "{ingest:?}: {stderr}");
    skincal_ok(&[
        "fit",
        &s(&d("meas-b")),
        "--methods",
        "lut,lut-idw,regression,regression-joint,mlp",
        "--epochs",
        "1",
        "-o",
        &s(&d("fit-b")),
    ]);
    skincal_ok(&[
        "target",
        "--basis",
        &s(&seeds.basis),
        "--dpi",
        "60,100",
        "-o",
        &s(&d("chart-b")),
    ]);
    skincal_ok(&[
        "simulate",
        "print-photo",
        "--target",
        &s(&d("chart-b/manifest.json")),
        "--camera-size",
        "1200x900",
        "-o",
        &s(&d("chart-b-photo")),
    ]);
    skincal_ok(&["simulate", "checker-photo", "-o", &s(&d("checker"))]);
    skincal_ok(&[
        "camera",
        "--photo",
        &s(&d("checker/checker.tiff")),
        "--white",
        &s(&d("checker/white.tiff")),
        "--dark",
        &s(&d("checker/dark.tiff")),
        "-o",
        &s(&d("camera")),
    ]);
    skincal_ok(&[
        "simulate",
        "skin",
        "--size",
        "160x120",
        "--seed",
        "5",
        "-o",
        &s(&d("skin")),
    ]);
    let render = |out: &str, extra: &[&str]| {
        let mut parts = vec![
            "render".to_string(),
            s(&d("skin/skin.tiff")),
            "--white".into(),
            s(&d("skin/white.tiff")),
            "--dark".into(),
            s(&d("skin/dark.tiff")),
            "--calibration".into(),
            s(&seeds.calibration),
            "--width-mm".into(),
            "30".into(),
            "-o".into(),
            s(&d(out)),
        ];
        parts.extend(extra.iter().map(|e| e.to_string()));
        let (outcome, stderr) = run(&parts);
        assert_eq!(outcome, Outcome::Accepted, "render: {stderr}");
        skincal_ok(&[
            "simulate",
            "print-photo",
            "--target",
            &s(&d(out).join("manifest.json")),
            "--camera-size",
            "800x600",
            "--fill",
            "0.8",
            "-o",
            &s(&d(&format!("{out}-photo"))),
        ]);
    };
    render("job", &[]);
    render("other", &["--conventional"]);
    ProbeSeeds {
        files: dir.to_path_buf(),
        basis: seeds.basis.clone(),
        chart: seeds.chart.clone(),
        photo,
        meas: seeds.meas.clone(),
        fit: seeds.fit.clone(),
        calibration: seeds.calibration.clone(),
        registry: seeds.registry.clone(),
        meas_b: d("meas-b"),
        fit_b: d("fit-b"),
        chart_b: d("chart-b"),
        chart_b_photo: d("chart-b-photo"),
        camera: d("camera/camera.json"),
        skin: d("skin"),
        job: d("job/manifest.json"),
        job_photo: d("job-photo"),
        other_job: d("other/manifest.json"),
        other_photo: d("other-photo"),
    }
}

/// The commands a case runs, given where its files are.
impl ProbeSeeds {
    fn fit(&self, table: &Path, out: &Path) -> Vec<String> {
        args(&["fit", &s(table), "--methods", "lut", "-o", &s(out)])
    }

    fn publish(&self, fit: &Path, registry: &Path) -> Vec<String> {
        args(&[
            "publish",
            &s(fit),
            "--registry",
            &s(registry),
            "--name",
            "probe",
        ])
    }

    fn render(&self, calibration: &Path, out: &Path) -> Vec<String> {
        args(&[
            "render",
            &s(&self.skin.join("skin.tiff")),
            "--calibration",
            &s(calibration),
            "--width-mm",
            "30",
            "-o",
            &s(out),
        ])
    }

    fn compare(&self, job: &Path, photo: &Path, camera: &Path, out: &Path) -> Vec<String> {
        let mut a = args(&["compare", "--job", &s(job)]);
        a.extend(photo_set(photo));
        a.extend(args(&["--camera", &s(camera), "-o", &s(out)]));
        a
    }

    fn report(&self, fit: &Path, out: &Path) -> Vec<String> {
        args(&["report", &s(fit), "-o", &s(out)])
    }

    fn ingest(&self, chart: &Path, photo: &Path, out: &Path) -> Vec<String> {
        ingest_args(chart, &self.basis, photo, out)
    }

    /// Every stage the probe attacks runs on the clean files (else the
    /// probe would measure nothing).
    pub fn check_clean(&self, work: &Path) {
        let runs = [
            self.fit(&self.meas.join("measurements.parquet"), &work.join("fit")),
            self.publish(&self.fit, &work.join("registry")),
            self.render(&self.calibration, &work.join("render")),
            self.compare(&self.job, &self.job_photo, &self.camera, &work.join("cmp")),
            self.ingest(&self.chart, &self.photo, &work.join("meas")),
            self.report(&self.fit, &work.join("report.html")),
        ];
        for a in runs {
            let (outcome, stderr) = run(&a);
            assert_eq!(outcome, Outcome::Accepted, "{a:?}: {stderr}");
        }
    }
}

/// Runs a case's command on its files unchanged, which must be accepted:
/// else its refusals would be for another reason than the change (a path
/// the case got wrong), and the probe could not fail.
fn control(what: &str, command: &[String]) {
    let (outcome, stderr) = run(command);
    assert_eq!(
        outcome,
        Outcome::Accepted,
        "{what}, unchanged: {command:?}: {stderr}"
    );
}

/// Flips `count` distinct random bits of the file at `path`.
fn flip_bits(rng: &mut Xoshiro256PlusPlus, path: &Path, count: usize, from_byte: usize) {
    let mut bytes = std::fs::read(path).unwrap();
    let span = bytes.len() - from_byte;
    let mut done = std::collections::HashSet::new();
    while done.len() < count {
        let bit = rng.gen_range(0..span * 8);
        if done.insert(bit) {
            bytes[from_byte + bit / 8] ^= 1 << (bit % 8);
        }
    }
    std::fs::write(path, bytes).unwrap();
}

/// A fresh directory for case `n` under `work`.
fn case_dir(work: &Path, class: &str, n: usize) -> PathBuf {
    let d = work.join(format!("{}-{n}", class.replace(' ', "-")));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `flips` cases per sealed file: 1-8 random bits flipped, then the stage
/// that reads the file.
pub fn bit_flips(seeds: &ProbeSeeds, flips: usize, seed: u64, work: &Path) -> ClassTally {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut tally = ClassTally::default();
    type Stage = fn(&ProbeSeeds, &Path) -> (PathBuf, Vec<String>);
    // (what, the stage that reads it: prepares the case's copy, returns
    // the file to flip and the command)
    let stages: [(&str, Stage); 7] = [
        ("meas/measurements.parquet (fit)", |p, d| {
            copy_dir(&p.meas, &d.join("meas"));
            let table = d.join("meas/measurements.parquet");
            (table.clone(), p.fit(&table, &d.join("out")))
        }),
        ("meas/ingest.json (fit)", |p, d| {
            copy_dir(&p.meas, &d.join("meas"));
            let table = d.join("meas/measurements.parquet");
            (d.join("meas/ingest.json"), p.fit(&table, &d.join("out")))
        }),
        ("fit/summary.json (publish)", |p, d| {
            copy_dir(&p.fit, &d.join("fit"));
            (
                d.join("fit/summary.json"),
                p.publish(&d.join("fit"), &d.join("registry")),
            )
        }),
        ("fit/models/lut-melanin.json (publish)", |p, d| {
            copy_dir(&p.fit, &d.join("fit"));
            (
                d.join("fit/models/lut-melanin.json"),
                p.publish(&d.join("fit"), &d.join("registry")),
            )
        }),
        ("fit/loo.parquet (report)", |p, d| {
            copy_dir(&p.fit, &d.join("fit"));
            (
                d.join("fit/loo.parquet"),
                p.report(&d.join("fit"), &d.join("report.html")),
            )
        }),
        ("a published calibration (render)", |p, d| {
            let cal = d.join("v0001.json");
            std::fs::copy(&p.calibration, &cal).unwrap();
            (cal.clone(), p.render(&cal, &d.join("out")))
        }),
        ("camera.json (compare)", |p, d| {
            let cam = d.join("camera.json");
            std::fs::copy(&p.camera, &cam).unwrap();
            (
                cam.clone(),
                p.compare(&p.job, &p.job_photo, &cam, &d.join("out")),
            )
        }),
    ];
    for (what, stage) in stages {
        let (_, unchanged) = stage(seeds, &case_dir(work, "flip-control", 0));
        control(what, &unchanged);
        for n in 0..flips {
            let d = case_dir(work, "flip", n);
            let (file, command) = stage(seeds, &d);
            let bits = rng.gen_range(1..=8);
            flip_bits(&mut rng, &file, bits, 0);
            let (outcome, stderr) = run(&command);
            tally.add(&format!("{what}, {bits} bits"), outcome, &stderr);
        }
    }
    tally
}

/// Files of one run among another run's.
pub fn swapped_files(seeds: &ProbeSeeds, work: &Path) -> ClassTally {
    let mut tally = ClassTally::default();
    let p = seeds;
    type Stage = fn(&ProbeSeeds, &Path, &Path) -> Vec<String>;
    let fit: Stage = |p, dir, out| p.fit(&dir.join("measurements.parquet"), out);
    let publish: Stage = |p, dir, out| p.publish(dir, out);
    let report: Stage = |p, dir, out| p.report(dir, &out.join("report.html"));
    // (what, the run copied, the run the file or folder comes from, which, the stage)
    let cases: [(&str, &Path, &Path, &str, Stage); 6] = [
        (
            "a measurement table under another run's ingest.json (fit)",
            &p.meas_b,
            &p.meas,
            "measurements.parquet",
            fit,
        ),
        (
            "an ingest.json beside another run's table (fit)",
            &p.meas,
            &p.meas_b,
            "ingest.json",
            fit,
        ),
        (
            "a model of another fit (publish)",
            &p.fit,
            &p.fit_b,
            "models/lut-melanin.json",
            publish,
        ),
        (
            "every model of another fit (publish)",
            &p.fit,
            &p.fit_b,
            "models",
            publish,
        ),
        (
            "a summary.json of another fit (publish)",
            &p.fit,
            &p.fit_b,
            "summary.json",
            publish,
        ),
        (
            "a loo.parquet of another fit (report)",
            &p.fit,
            &p.fit_b,
            "loo.parquet",
            report,
        ),
    ];
    for (n, (what, base, other, swapped, stage)) in cases.into_iter().enumerate() {
        let d = case_dir(work, "swap", n);
        let copy = d.join("run");
        copy_dir(base, &copy);
        control(what, &stage(p, &copy, &d.join("control")));
        if other.join(swapped).is_dir() {
            copy_dir(&other.join(swapped), &copy.join(swapped));
        } else {
            std::fs::copy(other.join(swapped), copy.join(swapped)).unwrap();
        }
        let (outcome, stderr) = run(&stage(p, &copy, &d.join("out")));
        tally.add(what, outcome, &stderr);
    }
    tally
}

/// Photos of other jobs and charts.
pub fn other_jobs(seeds: &ProbeSeeds, work: &Path) -> ClassTally {
    let mut tally = ClassTally::default();
    let p = seeds;
    let cases = [
        (
            "the conventional print's photo against the calibrated job (compare)",
            p.compare(&p.job, &p.other_photo, &p.camera, &work.join("o1")),
        ),
        (
            "the calibrated job's photo against the conventional job (compare)",
            p.compare(&p.other_job, &p.job_photo, &p.camera, &work.join("o2")),
        ),
        (
            "another chart's photo (ingest)",
            p.ingest(&p.chart, &p.chart_b_photo, &work.join("o3")),
        ),
        (
            "the photo of this chart against another chart (ingest)",
            p.ingest(&p.chart_b, &p.photo, &work.join("o4")),
        ),
    ];
    for (what, command) in cases {
        let (outcome, stderr) = run(&command);
        tally.add(what, outcome, &stderr);
    }
    tally
}

/// The selected model's matrix changed, as edited (its seal broken) and
/// resealed by hand, then compare.
pub fn camera_matrices(seeds: &ProbeSeeds, work: &Path) -> ClassTally {
    let mut tally = ClassTally::default();
    let good: Value =
        serde_json::from_str(&std::fs::read_to_string(&seeds.camera).unwrap()).unwrap();
    let selected = good["selected"].clone();
    let index = good["models"]
        .as_array()
        .unwrap()
        .iter()
        .position(|m| m["transform"]["kind"] == selected)
        .expect("the selected model");
    let scales: [(&str, f64); 8] = [
        ("zeroed", 0.0),
        ("negated", -1.0),
        ("halved", 0.5),
        ("x 0.99", 0.99),
        ("x 1.01", 1.01),
        ("x 1.1", 1.1),
        ("doubled", 2.0),
        ("x 1e6", 1e6),
    ];
    let unchanged = case_dir(work, "camera-control", 0).join("camera.json");
    std::fs::write(
        &unchanged,
        skincal::record_seal::sealed_json(&good).unwrap(),
    )
    .unwrap();
    control(
        "camera.json resealed",
        &seeds.compare(
            &seeds.job,
            &seeds.job_photo,
            &unchanged,
            &unchanged.with_file_name("out"),
        ),
    );
    for (n, (name, scale)) in scales.iter().enumerate() {
        for resealed in [false, true] {
            let mut bad = good.clone();
            for row in bad["models"][index]["transform"]["matrix"]
                .as_array_mut()
                .unwrap()
            {
                for v in row.as_array_mut().unwrap() {
                    *v = json!(v.as_f64().unwrap() * scale);
                }
            }
            let d = case_dir(work, "camera", 2 * n + usize::from(resealed));
            let file = d.join("camera.json");
            let text = if resealed {
                skincal::record_seal::sealed_json(&bad).unwrap()
            } else {
                serde_json::to_string_pretty(&bad).unwrap()
            };
            std::fs::write(&file, text).unwrap();
            let command = seeds.compare(&seeds.job, &seeds.job_photo, &file, &d.join("out"));
            let (outcome, stderr) = run(&command);
            let how = if resealed { "resealed" } else { "as edited" };
            tally.add(&format!("matrix {name}, {how}"), outcome, &stderr);
        }
    }
    tally
}

/// Sizes and counts beyond their flags' bounds in the files that carry
/// them: a job's and a chart's manifest, a calibration (resealed).
pub fn numbers_that_set_work(seeds: &ProbeSeeds, work: &Path) -> ClassTally {
    let mut tally = ClassTally::default();
    let read =
        |p: &Path| -> Value { serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap() };
    let set = |v: &mut Value, pointer: &str, to: Value| {
        *v.pointer_mut(pointer)
            .unwrap_or_else(|| panic!("no {pointer} in the seed")) = to;
    };
    let huge = [json!(1e9), json!(4294967296u64), json!(-1), json!(1e308)];
    let mut n = 0;
    // The job's manifest, read by compare (written beside the job's own:
    // the original it records is found as for the job).
    let copy = seeds.job.with_file_name("probe-control.json");
    std::fs::write(&copy, read(&seeds.job).to_string()).unwrap();
    let out = case_dir(work, "numbers-control", 0);
    control(
        "a job's manifest rewritten",
        &seeds.compare(&copy, &seeds.job_photo, &seeds.camera, &out.join("job")),
    );
    let _ = std::fs::remove_file(&copy);
    for pointer in ["/render/original/white_smooth_px", "/render/source_px/0"] {
        for value in &huge {
            let mut m = read(&seeds.job);
            set(&mut m, pointer, value.clone());
            let file = seeds.job.with_file_name(format!("probe-{n}.json"));
            std::fs::write(&file, m.to_string()).unwrap();
            let d = case_dir(work, "numbers", n);
            let command = seeds.compare(&file, &seeds.job_photo, &seeds.camera, &d.join("out"));
            let (outcome, stderr) = run(&command);
            let _ = std::fs::remove_file(&file);
            tally.add(&format!("job {pointer} = {value}"), outcome, &stderr);
            n += 1;
        }
    }
    // The chart's manifest, read by ingest.
    std::fs::create_dir_all(out.join("chart")).unwrap();
    let copy = read(&seeds.chart.join("manifest.json")).to_string();
    std::fs::write(out.join("chart/manifest.json"), copy).unwrap();
    control(
        "a chart's manifest rewritten alone",
        &seeds.ingest(&out.join("chart"), &seeds.photo, &out.join("meas")),
    );
    for pointer in ["/chart/width_px", "/chart/dpi/0", "/spec/layout/patch_mm"] {
        for value in &huge {
            let mut m = read(&seeds.chart.join("manifest.json"));
            set(&mut m, pointer, value.clone());
            let d = case_dir(work, "numbers", n);
            std::fs::create_dir_all(d.join("chart")).unwrap();
            std::fs::write(d.join("chart/manifest.json"), m.to_string()).unwrap();
            let command = seeds.ingest(&d.join("chart"), &seeds.photo, &d.join("out"));
            let (outcome, stderr) = run(&command);
            tally.add(&format!("chart {pointer} = {value}"), outcome, &stderr);
            n += 1;
        }
    }
    // The calibration's baked grid, resealed as a hand editor would.
    let mut copy = read(&seeds.calibration);
    crate::fuzz_support::reseal(&mut copy);
    std::fs::write(out.join("v0001.json"), copy.to_string()).unwrap();
    control(
        "a calibration resealed",
        &seeds.render(&out.join("v0001.json"), &out.join("render")),
    );
    for pointer in ["/baked/c_m/count", "/baked/c_h/count"] {
        for value in &huge {
            let mut c = read(&seeds.calibration);
            set(&mut c, pointer, value.clone());
            crate::fuzz_support::reseal(&mut c);
            let d = case_dir(work, "numbers", n);
            let file = d.join("v0001.json");
            std::fs::write(&file, c.to_string()).unwrap();
            let (outcome, stderr) = run(&seeds.render(&file, &d.join("out")));
            tally.add(
                &format!("calibration {pointer} = {value}"),
                outcome,
                &stderr,
            );
            n += 1;
        }
    }
    tally
}

/// What a flipped bit in a photo's pixels does: `cases` photos of the
/// calibrated job with 1-8 bits flipped past the TIFF's first kilobyte
/// (its header and tags), compared. Returns how many were accepted and
/// the largest change of the mean ΔE00 from the clean photo's.
pub fn pixel_flips(
    seeds: &ProbeSeeds,
    cases: usize,
    seed: u64,
    work: &Path,
) -> (usize, usize, f64) {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mean = |dir: &Path| -> Option<f64> {
        let text = std::fs::read_to_string(dir.join("comparison.json")).ok()?;
        let v: Value = serde_json::from_str(&text).ok()?;
        v["comparison"]["appearance"]["mean"].as_f64()
    };
    let clean_dir = work.join("pixels-clean");
    let _ = std::fs::remove_dir_all(&clean_dir);
    let (outcome, stderr) =
        run(&seeds.compare(&seeds.job, &seeds.job_photo, &seeds.camera, &clean_dir));
    assert_eq!(outcome, Outcome::Accepted, "{stderr}");
    let clean = mean(&clean_dir).expect("the clean comparison's mean ΔE00");
    let (mut accepted, mut largest) = (0, 0.0f64);
    for n in 0..cases {
        let d = case_dir(work, "pixels", n);
        let photo = d.join("photo");
        std::fs::create_dir_all(&photo).unwrap();
        for f in ["chart.tiff", "white.tiff", "dark.tiff"] {
            std::fs::copy(seeds.job_photo.join(f), photo.join(f)).unwrap();
        }
        let bits = rng.gen_range(1..=8);
        flip_bits(&mut rng, &photo.join("chart.tiff"), bits, 1024);
        let out = d.join("out");
        let (outcome, _) = run(&seeds.compare(&seeds.job, &photo, &seeds.camera, &out));
        if outcome == Outcome::Accepted {
            accepted += 1;
            if let Some(m) = mean(&out) {
                largest = largest.max((m - clean).abs());
            }
        }
    }
    (cases, accepted, largest)
}
