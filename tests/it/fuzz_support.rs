//! A seeded mutation harness for every file loader: shared by the test
//! (`tests/fuzz_loaders.rs`, a few thousand cases) and the benchmark
//! (`cargo bench --bench fuzz`, as many as asked, with cases per second).
//!
//! Hand-written rather than `proptest`: the inputs are whole files that
//! other tools wrote, mutated at the byte level and (for JSON) at the value
//! level, then — for calibrations — resealed with a correct checksum, the
//! way a careless or hostile editor would. Every case runs on its own thread
//! under `catch_unwind` with a time limit, and is classed as accepted,
//! refused, panicked or hung. Some mutations are known to make a file wrong
//! (a truncated image, a negative RMSE, a stack of four billion layers):
//! those must be refused, and an acceptance is counted as wrong.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::mpsc;
use std::time::Duration;

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde_json::Value;

/// A case slower than this counts as a hang.
pub const HANG_LIMIT: Duration = Duration::from_secs(20);
/// A refusal may quote at most this many consecutive characters of its
/// input (the house rule is ~200; a run is detected from 300 on, see
/// [`echoes_input`]).
pub const MAX_ECHO_CHARS: usize = 300;
/// A refusal longer than this is too long to read, echo or not.
pub const MAX_MESSAGE_CHARS: usize = 4000;

/// Whether `message` quotes [`MAX_ECHO_CHARS`] or more consecutive
/// characters of `input`: every such run contains one of the message's
/// 200-character windows starting at a multiple of 100, so only those are
/// searched for.
pub fn echoes_input(message: &str, input: &[u8]) -> bool {
    let input = String::from_utf8_lossy(input);
    let chars: Vec<char> = message.chars().collect();
    (0..chars.len().saturating_sub(199))
        .step_by(100)
        .any(|i| input.contains(&chars[i..i + 200].iter().collect::<String>()))
}

/// How a loader reads its file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    /// JSON: mutated at the value level as well as the byte level.
    Json,
    /// Text or binary: byte-level mutations only.
    Bytes,
}

/// One loader under test: reads the file at the path, `Ok` if accepted.
pub struct Loader {
    pub name: &'static str,
    /// File name the case is written under (its extension matters).
    pub file: &'static str,
    pub kind: Kind,
    pub load: fn(&Path) -> Result<(), String>,
    /// The valid file mutations start from.
    pub seed: Vec<u8>,
    /// Whether to reseal a mutated calibration's checksum or record's seal.
    pub reseal: bool,
}

/// Counts of one run.
#[derive(Debug, Default, Clone)]
pub struct Tally {
    pub cases: usize,
    pub accepted: usize,
    pub refused: usize,
    pub panics: usize,
    pub hangs: usize,
    pub wrongly_accepted: usize,
    /// Refusals over [`MAX_MESSAGE_CHARS`] or quoting a run of the input.
    pub long_messages: usize,
    /// The first few failures, for the report.
    pub examples: Vec<String>,
}

impl Tally {
    /// No panic, hang, wrong acceptance or over-long message.
    pub fn clean(&self) -> bool {
        self.panics + self.hangs + self.wrongly_accepted + self.long_messages == 0
    }

    fn note(&mut self, what: String) {
        if self.examples.len() < 12 {
            self.examples.push(what);
        }
    }

    pub fn add(&mut self, other: &Tally) {
        self.cases += other.cases;
        self.accepted += other.accepted;
        self.refused += other.refused;
        self.panics += other.panics;
        self.hangs += other.hangs;
        self.wrongly_accepted += other.wrongly_accepted;
        self.long_messages += other.long_messages;
        for e in &other.examples {
            self.note(e.clone());
        }
    }
}

enum Outcome {
    Accepted,
    Refused(String),
    Panicked(String),
    Hung,
}

/// Runs `load` on `path` on a thread of its own, with the time limit.
fn guarded(load: fn(&Path) -> Result<(), String>, path: &Path) -> Outcome {
    let (tx, rx) = mpsc::channel();
    let path = path.to_path_buf();
    let spawned = std::thread::Builder::new()
        .name(CASE_THREAD.into())
        .spawn(move || {
            let r = std::panic::catch_unwind(|| load(&path));
            let _ = tx.send(match r {
                Ok(Ok(())) => Outcome::Accepted,
                Ok(Err(m)) => Outcome::Refused(m),
                Err(p) => Outcome::Panicked(skincal::io::panic_message(p.as_ref())),
            });
        });
    spawned.expect("a thread for the case");
    rx.recv_timeout(HANG_LIMIT).unwrap_or(Outcome::Hung)
}

/// The name of the threads the cases run on.
pub const CASE_THREAD: &str = "fuzz-case";

/// Silences the panics of the cases' threads (they are counted, not
/// printed) and leaves every other thread's panic message as it was: the
/// tests of other modules run beside the fuzz run in the same process.
pub fn quiet_case_panics() {
    let previous = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if std::thread::current().name() != Some(CASE_THREAD) {
            previous(info);
        }
    }));
}

/// Classifies one case (its `input` bytes) into `tally`; `must_refuse` for
/// known-bad mutations.
fn record(
    tally: &mut Tally,
    loader: &Loader,
    (what, input): (&str, &[u8]),
    outcome: Outcome,
    must_refuse: bool,
) {
    tally.cases += 1;
    match outcome {
        Outcome::Accepted => {
            tally.accepted += 1;
            if must_refuse {
                tally.wrongly_accepted += 1;
                tally.note(format!("{}: accepted {what}", loader.name));
            }
        }
        Outcome::Refused(m) => {
            tally.refused += 1;
            let long = m.chars().count() > MAX_MESSAGE_CHARS;
            if long || (m.len() >= 200 && echoes_input(&m, input)) {
                tally.long_messages += 1;
                tally.note(format!(
                    "{}: {what}: a {}-character message{}",
                    loader.name,
                    m.chars().count(),
                    if long { "" } else { " quoting its input" }
                ));
            }
        }
        Outcome::Panicked(m) => {
            tally.panics += 1;
            tally.note(format!("{}: {what}: panicked: {}", loader.name, m));
        }
        Outcome::Hung => {
            tally.hangs += 1;
            tally.note(format!(
                "{}: {what}: no answer in {HANG_LIMIT:?}",
                loader.name
            ));
        }
    }
}

/// Byte-level mutations: a changed byte, a cut, a deleted or doubled span,
/// inserted noise, a stray quote, a megabyte string.
fn mutate_bytes(rng: &mut Xoshiro256PlusPlus, seed: &[u8]) -> (Vec<u8>, String) {
    let mut b = seed.to_vec();
    if b.is_empty() {
        return (b"x".to_vec(), "empty seed".into());
    }
    let at = rng.gen_range(0..b.len());
    let span = rng.gen_range(1..=64.min(b.len() - at));
    let what = match rng.gen_range(0..7) {
        0 => {
            b[at] = rng.r#gen();
            format!("byte {at} changed")
        }
        1 => {
            b.truncate(at);
            format!("cut at byte {at}")
        }
        2 => {
            b.drain(at..at + span);
            format!("{span} bytes deleted at {at}")
        }
        3 => {
            let copy: Vec<u8> = b[at..at + span].to_vec();
            b.splice(at..at, copy);
            format!("{span} bytes doubled at {at}")
        }
        4 => {
            let noise: Vec<u8> = (0..span).map(|_| rng.r#gen()).collect();
            b.splice(at..at, noise);
            format!("{span} random bytes inserted at {at}")
        }
        5 => {
            b.insert(at, b'"');
            format!("a quote inserted at {at}")
        }
        _ => {
            let big = vec![b'x'; 1 << 20];
            b.splice(at..at, big);
            format!("1 MB inserted at {at}")
        }
    };
    (b, what)
}

/// Value-level mutations of JSON: a number set to an extreme, a string to
/// something long or hostile, an array element dropped or doubled, a key
/// removed or added, a boolean flipped.
fn mutate_json(rng: &mut Xoshiro256PlusPlus, value: &mut Value) -> String {
    let mut paths = Vec::new();
    collect_paths(value, String::new(), &mut paths);
    if paths.is_empty() {
        return "nothing to mutate".into();
    }
    let path = paths[rng.gen_range(0..paths.len())].clone();
    let target = value.pointer_mut(&path).expect("a collected path");
    match target {
        Value::Number(_) => {
            let extremes = [
                -1.0,
                0.0,
                -55.0,
                3.0,
                65536.0,
                4294967296.0,
                4e9,
                1e308,
                -1e308,
                1e-300,
                1e30,
            ];
            let v = extremes[rng.gen_range(0..extremes.len())];
            *target = serde_json::Number::from_f64(v).map_or(Value::Null, Value::Number);
            format!("{path} = {v}")
        }
        Value::String(_) => {
            let options = ["", "../../../../etc/passwd", "/etc/passwd", "NUL", "é\u{0}"];
            let pick = rng.gen_range(0..=options.len());
            *target = Value::String(if pick == options.len() {
                "x".repeat(100_000)
            } else {
                options[pick].to_string()
            });
            format!("{path} = string #{pick}")
        }
        Value::Bool(b) => {
            *b = !*b;
            format!("{path} flipped")
        }
        Value::Array(a) if !a.is_empty() => {
            let i = rng.gen_range(0..a.len());
            match rng.gen_range(0..3) {
                0 => {
                    a.remove(i);
                    format!("{path}[{i}] removed")
                }
                1 => {
                    let e = a[i].clone();
                    a.insert(i, e);
                    format!("{path}[{i}] doubled")
                }
                _ => {
                    a.clear();
                    format!("{path} emptied")
                }
            }
        }
        Value::Object(o) if !o.is_empty() => {
            let keys: Vec<String> = o.keys().cloned().collect();
            let k = keys[rng.gen_range(0..keys.len())].clone();
            o.remove(&k);
            format!("{path}/{k} removed")
        }
        other => {
            *other = Value::Null;
            format!("{path} = null")
        }
    }
}

/// JSON pointers of every value (arrays longer than 8 sampled at 8 places,
/// so that a 900-patch file is not all patches).
fn collect_paths(v: &Value, at: String, out: &mut Vec<String>) {
    out.push(at.clone());
    match v {
        Value::Object(o) => {
            for (k, child) in o {
                collect_paths(
                    child,
                    format!("{at}/{}", k.replace('~', "~0").replace('/', "~1")),
                    out,
                );
            }
        }
        Value::Array(a) => {
            let step = (a.len() / 8).max(1);
            for i in (0..a.len()).step_by(step) {
                collect_paths(&a[i], format!("{at}/{i}"), out);
            }
        }
        _ => {}
    }
}

/// Recomputes a calibration's checksum, or a stage record's own seal
/// (`skincal::record_seal`), as someone editing it by hand with skincal's
/// own canonical form would.
pub fn reseal(value: &mut Value) {
    let is_calibration = value["format"].as_str() == Some(skincal::calibration::FORMAT);
    let sum = if is_calibration {
        skincal::calibration::canonical::checksum_of(value)
    } else {
        skincal::record_seal::seal_of(value)
    };
    if let Value::Object(o) = value {
        o.insert("checksum".into(), Value::String(sum));
    }
}

/// `cases` seeded random mutations of each loader's seed, written to `dir`.
pub fn run_random(loaders: &[Loader], cases: usize, seed: u64, dir: &Path) -> Tally {
    let mut tally = Tally::default();
    for (li, loader) in loaders.iter().enumerate() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ ((li as u64) << 32));
        let parsed: Option<Value> = (loader.kind == Kind::Json)
            .then(|| serde_json::from_slice(&loader.seed).ok())
            .flatten();
        let path = dir.join(loader.file);
        for case in 0..cases {
            let (bytes, what) = match &parsed {
                Some(v) if case % 3 != 0 => {
                    let mut v = v.clone();
                    let what = mutate_json(&mut rng, &mut v);
                    if loader.reseal {
                        reseal(&mut v);
                    }
                    (serde_json::to_vec_pretty(&v).unwrap(), what)
                }
                _ => mutate_bytes(&mut rng, &loader.seed),
            };
            std::fs::write(&path, &bytes).unwrap();
            let outcome = guarded(loader.load, &path);
            record(&mut tally, loader, (&what, &bytes), outcome, false);
        }
    }
    tally
}

/// One known-bad edit of a loader's seed.
pub struct BadCase {
    pub loader: &'static str,
    pub what: &'static str,
    pub edit: Edit,
}

/// How a [`BadCase`] changes its seed.
pub enum Edit {
    /// Sets the JSON value at a pointer.
    Set(&'static str, Value),
    /// Any change of the bytes.
    Bytes(fn(&mut Vec<u8>)),
}

/// A JSON edit as a [`BadCase`] edit: parse, change, write back.
pub fn json_edit(bytes: &mut Vec<u8>, f: impl FnOnce(&mut Value)) {
    let mut v: Value = serde_json::from_slice(bytes).unwrap();
    f(&mut v);
    *bytes = serde_json::to_vec_pretty(&v).unwrap();
}

/// Runs the known-bad cases: each must be refused.
pub fn run_bad(loaders: &[Loader], cases: &[BadCase], dir: &Path) -> Tally {
    let mut tally = Tally::default();
    for case in cases {
        let loader = loaders
            .iter()
            .find(|l| l.name == case.loader)
            .unwrap_or_else(|| panic!("no loader {}", case.loader));
        let mut bytes = loader.seed.clone();
        match &case.edit {
            Edit::Set(pointer, value) => json_edit(&mut bytes, |v| set(v, pointer, value.clone())),
            Edit::Bytes(edit) => edit(&mut bytes),
        }
        if loader.reseal {
            let mut v: Value = serde_json::from_slice(&bytes).unwrap();
            reseal(&mut v);
            bytes = serde_json::to_vec_pretty(&v).unwrap();
        }
        let path = dir.join(loader.file);
        std::fs::write(&path, &bytes).unwrap();
        let outcome = guarded(loader.load, &path);
        record(&mut tally, loader, (case.what, &bytes), outcome, true);
    }
    tally
}

/// Every seed loads as it is (else the harness would measure nothing).
pub fn check_seeds(loaders: &[Loader], dir: &Path) {
    for loader in loaders {
        let path = dir.join(loader.file);
        std::fs::write(&path, &loader.seed).unwrap();
        if let Err(e) = (loader.load)(&path) {
            panic!("the {} seed itself is refused: {e}", loader.name);
        }
    }
}

fn skincal(args: &[&str]) {
    let o = Command::new(env!("CARGO_BIN_EXE_skincal"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "skincal {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// Valid files of every kind, made by skincal itself in `dir`: a chart
/// (90 x 150 dpi, photographed, ingested), a fit and its published
/// calibration, a basis, a closed-loop file, images and rating sheets.
pub fn seed_files(dir: &Path) -> SeedFiles {
    let basis = dir.join("basis.json");
    std::fs::write(
        &basis,
        skincal::pigment::BasisFile::new(
            skincal::sim::skin::reference_basis(),
            None,
            Default::default(),
        )
        .to_json(),
    )
    .unwrap();
    let chart = dir.join("chart");
    skincal(&[
        "target",
        "--basis",
        p(&basis),
        "--dpi",
        "90,150",
        "-o",
        p(&chart),
    ]);
    let photo = dir.join("photo");
    skincal(&[
        "simulate",
        "print-photo",
        "--target",
        p(&chart.join("manifest.json")),
        "--camera-size",
        "1200x900",
        "-o",
        p(&photo),
    ]);
    let meas = dir.join("meas");
    skincal(&[
        "ingest",
        "--target",
        p(&chart.join("manifest.json")),
        "--basis",
        p(&basis),
        "--photo",
        p(&photo.join("chart.tiff")),
        "--white",
        p(&photo.join("white.tiff")),
        "--dark",
        p(&photo.join("dark.tiff")),
        "-o",
        p(&meas),
    ]);
    let fit = dir.join("fit");
    skincal(&[
        "fit",
        p(&meas),
        "--methods",
        "lut,lut-idw,regression,regression-joint,mlp",
        "--epochs",
        "1",
        "-o",
        p(&fit),
    ]);
    let registry = dir.join("registry");
    skincal(&[
        "publish",
        p(&fit),
        "--registry",
        p(&registry),
        "--name",
        "seed",
        "-q",
    ]);
    SeedFiles {
        chart,
        meas,
        fit,
        basis,
        calibration: registry.join("seed/v0001.json"),
        registry,
    }
}

/// Where [`seed_files`] put its files.
pub struct SeedFiles {
    pub chart: PathBuf,
    pub meas: PathBuf,
    pub fit: PathBuf,
    pub basis: PathBuf,
    pub calibration: PathBuf,
    pub registry: PathBuf,
}

fn read(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn image_bytes(format: image::ImageFormat) -> Vec<u8> {
    let img = image::RgbImage::from_fn(40, 30, |x, y| {
        image::Rgb([60 + x as u8 * 4, 50 + y as u8 * 5, 120])
    });
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, format).unwrap();
    out.into_inner()
}

fn closed_loop_seed() -> Vec<u8> {
    use skincal::closed_loop::{
        AppearanceDifference, ClosedLoopFile, MapAgreement, MapComparison, MockupComparison,
    };
    let agreement = |r: f64| MapAgreement {
        rmse_percent_of_range: r,
        mean_difference: -0.01,
        correlation: 0.8,
        decile_rmse_percent: vec![Some(r); 10],
    };
    let comparison = |r: f64| MockupComparison {
        gamut_floor: None,
        maps: MapComparison {
            melanin: agreement(r),
            hemoglobin: agreement(r / 2.0),
            pixels: 1000,
            rim_px: Some(5),
        },
        appearance: Some(AppearanceDifference {
            mean: 2.5,
            p95: 4.9,
            max: 14.0,
            pixels: 1000,
            method: Some(skincal::closed_loop::appearance::APPEARANCE_METHOD.into()),
            viewing_distance_mm: Some(400.0),
            regions: Vec::new(),
        }),
    };
    let file = ClosedLoopFile {
        format: skincal::closed_loop::CLOSED_LOOP_FORMAT.into(),
        schema_version: skincal::closed_loop::CLOSED_LOOP_SCHEMA_VERSION.into(),
        calibration: "demo@1".into(),
        mockup_width_mm: 60.0,
        comparison: comparison(22.8),
        conventional: comparison(63.7),
        floor: Some(comparison(0.4)),
        refined: Vec::new(),
    };
    serde_json::to_vec_pretty(&file).unwrap()
}

fn comparison_seed() -> Vec<u8> {
    use skincal::closed_loop::comparison::{PrintedImage, RegistrationRecord};
    use skincal::closed_loop::{ClosedLoopFile, ComparisonFile};
    let closed: ClosedLoopFile = serde_json::from_slice(&closed_loop_seed()).unwrap();
    let input = |name: &str| skincal::io::InputFile {
        path: format!("/data/{name}.tiff"),
        sha256: "0".repeat(64),
    };
    let file = ComparisonFile {
        format: skincal::closed_loop::COMPARISON_FORMAT.into(),
        schema_version: skincal::closed_loop::COMPARISON_SCHEMA_VERSION.into(),
        created: "2026-12-17T00:00:00Z".into(),
        producer: "skincal test".into(),
        inputs: ["job", "photo", "white", "original"]
            .map(|r| (r.to_string(), input(r)))
            .into_iter()
            .collect(),
        photo_reading: None,
        against: skincal::closed_loop::comparison::AGAINST_ORIGINAL.into(),
        colour: skincal::closed_loop::comparison::APPROXIMATE_COLOUR.into(),
        print: PrintedImage {
            calibration: "demo@1".into(),
            method: "regression".into(),
            image_mm: skincal::chart::manifest::ImagePlacement {
                x_mm: 6.5,
                y_mm: 6.5,
                width_mm: 60.0,
                height_mm: 45.0,
            },
            original_px: [640, 480],
        },
        registration: RegistrationRecord {
            homography: skincal::capture::homography::PlaneHomography {
                matrix: [[14.0, 0.5, 100.0], [-0.5, 14.0, 80.0], [0.0, 0.0, 1.0]],
            },
            fiducial_centres_px: vec![[120.0, 100.0]; 5],
            residuals_px: vec![0.2; 5],
            max_residual_px: 0.2,
            identity: Some("beef".into()),
        },
        comparison: closed.comparison,
    };
    serde_json::to_vec_pretty(&file).unwrap()
}

fn ratings_seed() -> Vec<u8> {
    use skincal::study::pairs::paper_pairs;
    let samples: Vec<String> = (1..=3).map(|i| format!("s{i}")).collect();
    let template = skincal::study::ratings::template_csv(&samples, &paper_pairs(), 2);
    // The template's empty cells filled with scores -5..+5.
    let mut n: i64 = 0;
    let mut out = String::new();
    for (i, line) in template.lines().enumerate() {
        if i == 0 {
            out.push_str(line);
        } else {
            let cells: Vec<String> = line
                .split(',')
                .enumerate()
                .map(|(k, c)| {
                    if k >= 2 && c.is_empty() {
                        n += 1;
                        (n % 11 - 5).to_string()
                    } else {
                        c.to_string()
                    }
                })
                .collect();
            out.push_str(&cells.join(","));
        }
        out.push('\n');
    }
    out.into_bytes()
}

fn err(e: impl std::fmt::Display) -> String {
    e.to_string()
}

fn load_manifest(p: &Path) -> Result<(), String> {
    skincal::chart::manifest::Manifest::read(p)
        .map(|_| ())
        .map_err(err)
}
fn load_calibration(p: &Path) -> Result<(), String> {
    skincal::calibration::Calibration::load(p)
        .map(|_| ())
        .map_err(err)
}
fn load_basis(p: &Path) -> Result<(), String> {
    let text = std::fs::read_to_string(p).map_err(err)?;
    skincal::pigment::BasisFile::from_json(&text)
        .map(|_| ())
        .map_err(err)
}
fn load_closed_loop(p: &Path) -> Result<(), String> {
    skincal::closed_loop::ClosedLoopFile::read(p)
        .map(|_| ())
        .map_err(err)
}
fn load_comparison(p: &Path) -> Result<(), String> {
    skincal::closed_loop::ComparisonFile::read(p)
        .map(|_| ())
        .map_err(err)
}
fn load_ingest(p: &Path) -> Result<(), String> {
    skincal::ingest::IngestRecord::read(p)
        .map(|_| ())
        .map_err(err)
}
fn load_summary(p: &Path) -> Result<(), String> {
    let text = std::fs::read_to_string(p).map_err(err)?;
    skincal::fit::summary::FitSummary::parse(p, &text)
        .map(|_| ())
        .map_err(err)
}
fn load_measurements(p: &Path) -> Result<(), String> {
    let df = skincal::table::read_measurements(p).map_err(err)?;
    skincal::fit::fit_data(&df, false).map(|_| ()).map_err(err)
}
fn load_pairs(p: &Path) -> Result<(), String> {
    skincal::study::pairs::read_pairs_file(p)
        .map(|_| ())
        .map_err(err)
}
fn load_ratings(p: &Path) -> Result<(), String> {
    let (header, rows) = skincal::table::columns::read_text_csv(p)?;
    let table = skincal::study::ratings::RawTable { header, rows };
    skincal::study::ratings::parse_ratings(&table, &skincal::study::pairs::paper_pairs(), None)
        .map(|_| ())
        .map_err(err)
}
fn load_image(p: &Path) -> Result<(), String> {
    skincal::capture::load_rgb(p, "photo")
        .map(|_| ())
        .map_err(err)
}
fn load_index(p: &Path) -> Result<(), String> {
    let dir = p.parent().unwrap();
    skincal::calibration::registry::read_index(dir, "seed")
        .map(|_| ())
        .map_err(err)
}

/// Every loader with its seed.
pub fn loaders(seeds: &SeedFiles) -> Vec<Loader> {
    let json = |name, file, load, seed, reseal| Loader {
        name,
        file,
        kind: Kind::Json,
        load,
        seed,
        reseal,
    };
    let bytes = |name, file, load, seed| Loader {
        name,
        file,
        kind: Kind::Bytes,
        load,
        seed,
        reseal: false,
    };
    let meas_csv = seeds.meas.join("measurements.csv");
    vec![
        json(
            "manifest",
            "manifest.json",
            load_manifest as fn(&Path) -> _,
            read(&seeds.chart.join("manifest.json")),
            false,
        ),
        json(
            "calibration",
            "calibration.json",
            load_calibration,
            read(&seeds.calibration),
            true,
        ),
        json(
            "calibration-unsealed",
            "calibration-unsealed.json",
            load_calibration,
            read(&seeds.calibration),
            false,
        ),
        json("basis", "basis.json", load_basis, read(&seeds.basis), false),
        json(
            "closed-loop",
            "closed-loop.json",
            load_closed_loop,
            closed_loop_seed(),
            false,
        ),
        json(
            "comparison",
            "comparison.json",
            load_comparison,
            comparison_seed(),
            false,
        ),
        json(
            "ingest",
            "ingest.json",
            load_ingest,
            read(&seeds.meas.join("ingest.json")),
            true,
        ),
        json(
            "ingest-unsealed",
            "ingest-unsealed.json",
            load_ingest,
            read(&seeds.meas.join("ingest.json")),
            false,
        ),
        json(
            "summary",
            "summary.json",
            load_summary,
            read(&seeds.fit.join("summary.json")),
            true,
        ),
        json(
            "summary-unsealed",
            "summary-unsealed.json",
            load_summary,
            read(&seeds.fit.join("summary.json")),
            false,
        ),
        json(
            "index",
            "index.json",
            load_index,
            read(&seeds.registry.join("seed/index.json")),
            false,
        ),
        bytes(
            "measurements-csv",
            "measurements.csv",
            load_measurements as fn(&Path) -> _,
            read(&meas_csv),
        ),
        bytes(
            "measurements-parquet",
            "measurements.parquet",
            load_measurements,
            read(&seeds.meas.join("measurements.parquet")),
        ),
        bytes(
            "pairs",
            "pairs.toml",
            load_pairs,
            include_bytes!("../../patches/pairs-table2.toml").to_vec(),
        ),
        bytes("ratings", "ratings.csv", load_ratings, ratings_seed()),
        bytes(
            "png",
            "photo.png",
            load_image,
            image_bytes(image::ImageFormat::Png),
        ),
        bytes(
            "jpeg",
            "photo.jpg",
            load_image,
            image_bytes(image::ImageFormat::Jpeg),
        ),
        bytes(
            "tiff",
            "photo.tiff",
            load_image,
            image_bytes(image::ImageFormat::Tiff),
        ),
    ]
}

fn set(v: &mut Value, pointer: &str, to: Value) {
    *v.pointer_mut(pointer)
        .unwrap_or_else(|| panic!("no {pointer} in the seed")) = to;
}

fn cut(bytes: &mut Vec<u8>, n: usize) {
    bytes.truncate(bytes.len() - n);
}

/// The reproducers of the hardening issue, and their relatives: each must
/// be refused.
pub fn bad_cases() -> Vec<BadCase> {
    use serde_json::json;
    let set_at =
        |loader: &'static str, what: &'static str, pointer: &'static str, value: Value| BadCase {
            loader,
            what,
            edit: Edit::Set(pointer, value),
        };
    let custom = |loader: &'static str, what: &'static str, edit: fn(&mut Vec<u8>)| BadCase {
        loader,
        what,
        edit: Edit::Bytes(edit),
    };
    vec![
        set_at(
            "manifest",
            "chart.width_mm = -55",
            "/chart/width_mm",
            json!(-55.0),
        ),
        set_at(
            "manifest",
            "chart.width_mm = 1e308",
            "/chart/width_mm",
            json!(1e308),
        ),
        set_at(
            "manifest",
            "stack n2 = 4000000000",
            "/stack/spec/n2",
            json!(4_000_000_000u64),
        ),
        set_at(
            "manifest",
            "spec.stack.n2 = 4000000000",
            "/spec/stack/n2",
            json!(4_000_000_000u64),
        ),
        set_at(
            "manifest",
            "a CMYK of 3.0",
            "/patches/0/melanin/cmyk/0",
            json!(3.0),
        ),
        set_at(
            "manifest",
            "hemoglobin_index = 65536",
            "/patches/0/hemoglobin_index",
            json!(65536),
        ),
        set_at("manifest", "patches: []", "/patches", json!([])),
        custom("manifest", "a duplicated patch", |b| {
            json_edit(b, |v| {
                let p = v["patches"][0].clone();
                v["patches"].as_array_mut().unwrap().push(p);
            })
        }),
        custom("manifest", "no white layer", |b| {
            json_edit(b, |v| {
                v["stack"]["print_order"]
                    .as_array_mut()
                    .unwrap()
                    .retain(|s| s["layer"] != "white");
            })
        }),
        set_at(
            "manifest",
            "a plate at ../../../../etc/passwd",
            "/stack/print_order/0/plates/0",
            json!("../../../../etc/passwd"),
        ),
        set_at(
            "manifest",
            "a plate at an absolute path",
            "/stack/print_order/0/plates/0",
            json!("/etc/passwd"),
        ),
        custom("calibration", "a network weight row deleted", |b| {
            json_edit(b, |v| {
                let layer = &mut v["models"]["mlp"]["melanin"]["net"]["layers"][1];
                let w = layer["w"].as_array_mut().unwrap();
                w.truncate(w.len() - 20);
            })
        }),
        custom(
            "calibration",
            "a LUT with 899 targets for 900 inputs",
            |b| {
                json_edit(b, |v| {
                    let targets = &mut v["models"]["lut"]["melanin"]["targets"];
                    targets.as_array_mut().unwrap().pop();
                })
            },
        ),
        set_at(
            "calibration",
            "a LUT value of 4294967296",
            "/models/lut/melanin/targets/3/0",
            json!(4294967296.0),
        ),
        set_at(
            "calibration",
            "a LUT value of -1",
            "/models/lut/hemoglobin/targets/3/2",
            json!(-1.0),
        ),
        set_at(
            "calibration",
            "a non-unit basis",
            "/basis/melanin",
            json!([1.0, 1.0, 1.0]),
        ),
        custom("calibration", "a regression slope missing", |b| {
            json_edit(b, |v| {
                let slopes = &mut v["models"]["regression"]["melanin"]["slopes"][0];
                slopes.as_array_mut().unwrap().pop();
            })
        }),
        set_at(
            "calibration",
            "an IDW k of 0",
            "/models/lut-idw/melanin/k",
            json!(0),
        ),
        set_at(
            "calibration",
            "clear layers n2 = 4000000000",
            "/device/stack/n2",
            json!(4_000_000_000u64),
        ),
        set_at(
            "calibration",
            "a negative LOO RMSE",
            "/validation/methods/0/both/rmse",
            json!(-0.1),
        ),
        set_at(
            "calibration-unsealed",
            "one changed number",
            "/range/c_m/0",
            json!(-0.123),
        ),
        set_at(
            "summary",
            "a measured range with min > max",
            "/measured_range/melanin",
            json!([0.9, 0.1]),
        ),
        set_at(
            "summary",
            "a negative RMSE",
            "/methods/0/both/rmse",
            json!(-0.03),
        ),
        set_at(
            "basis",
            "a non-unit vector",
            "/melanin",
            json!([1.0, 1.0, 1.0]),
        ),
        set_at(
            "closed-loop",
            "a negative RMSE",
            "/comparison/maps/melanin/rmse_percent_of_range",
            json!(-3.0),
        ),
        set_at(
            "closed-loop",
            "r = 1e30",
            "/conventional/maps/hemoglobin/correlation",
            json!(1e30),
        ),
        set_at(
            "closed-loop",
            "a ΔE00 mean above its max",
            "/comparison/appearance/mean",
            json!(99.0),
        ),
        custom("measurements-csv", "a row one field short", |b| {
            edit_lines(b, |lines| {
                let cut_at = lines[5].rfind(',').unwrap();
                lines[5].truncate(cut_at);
            })
        }),
        custom("measurements-csv", "a duplicated row", |b| {
            edit_lines(b, |lines| {
                let row = lines[3].clone();
                lines.push(row);
            })
        }),
        custom("measurements-csv", "a duplicated column name", |b| {
            edit_lines(b, |lines| {
                let mut names: Vec<String> = lines[0].split(',').map(String::from).collect();
                names[3] = names[2].clone();
                lines[0] = names.join(",");
            })
        }),
        custom("ratings", "a row one field short", |b| {
            edit_lines(b, |lines| {
                let cut_at = lines[2].rfind(',').unwrap();
                lines[2].truncate(cut_at);
            })
        }),
        custom("png", "cut by 4 bytes", |b| cut(b, 4)),
        custom("png", "cut by 40 bytes", |b| cut(b, 40)),
        custom("jpeg", "cut by 2 bytes", |b| cut(b, 2)),
        custom("jpeg", "cut by 7 bytes", |b| cut(b, 7)),
        custom("jpeg", "cut in half", |b| {
            let half = b.len() / 2;
            cut(b, half)
        }),
        custom("tiff", "cut by 5 bytes", |b| cut(b, 5)),
        custom("tiff", "cut in half", |b| {
            let half = b.len() / 2;
            cut(b, half)
        }),
    ]
}

/// A text file edited line by line.
fn edit_lines(bytes: &mut Vec<u8>, f: impl FnOnce(&mut Vec<String>)) {
    let text = String::from_utf8(bytes.clone()).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    f(&mut lines);
    *bytes = (lines.join("\n") + "\n").into_bytes();
}
