//! Helpers and shared fixtures of the integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

use skincal::pigment::BasisFile;

/// Runs the `skincal` binary with `args`.
pub fn skincal(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_skincal"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// The process's stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A temp path as `&str` for the command line.
pub fn path(p: &Path) -> &str {
    p.to_str().expect("utf-8 temp path")
}

/// Writes the reference basis (Tsumura's vectors) to `dir/basis.json`.
pub fn write_basis(dir: &Path) -> PathBuf {
    let p = dir.join("basis.json");
    let b = skincal::sim::skin::reference_basis();
    std::fs::write(&p, BasisFile::new(b, None, Default::default()).to_json()).unwrap();
    p
}

/// Asserts exit code 2, a message containing `hint`, no panic, and that
/// `output` was not created.
pub fn assert_user_error(o: &Output, hint: &str, output: &Path) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "stderr: {err}");
    assert!(err.contains(hint), "expected '{hint}' in: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(!output.exists(), "{} was created", output.display());
}

/// Writes the reference basis and a default-spec target at `dpi` ("X,Y")
/// into `dir/chart`; returns the chart directory.
pub fn make_target(dir: &Path, dpi: &str) -> PathBuf {
    make_target_with(dir, dpi, &[])
}

/// As [`make_target`], with `extra` `skincal target` arguments.
pub fn make_target_with(dir: &Path, dpi: &str, extra: &[&str]) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let basis = write_basis(dir);
    let chart = dir.join("chart");
    let mut args = vec!["target", "--basis", path(&basis), "--dpi", dpi];
    args.extend_from_slice(extra);
    args.extend(["-o", path(&chart)]);
    let o = skincal(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    chart
}

/// Prints and photographs `chart/manifest.json` into `out` with the extra
/// `simulate print-photo` arguments; asserts success.
pub fn print_photo(chart: &Path, out: &Path, args: &[&str]) {
    let manifest = chart.join("manifest.json");
    let mut all = vec!["simulate", "print-photo", "--target", path(&manifest)];
    all.extend_from_slice(args);
    all.extend(["-o", path(out)]);
    let o = skincal(&all);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// What `simulate print-photo --camera-size WxH --rotation R --fill F`
/// sets (the virtual lab's default printer and industrial camera, seed 1):
/// [`skincal::sim::lab::PrintCamera::options`].
pub fn photo_options(
    size: (usize, usize),
    rotation_deg: f64,
    fill: f64,
) -> skincal::sim::print_photo::PrintPhotoOptions {
    skincal::sim::lab::PrintCamera {
        size,
        studio_sensor: false,
        fill,
        rotation_deg,
    }
    .options(1)
}

/// Prints the chart in `chart` once and photographs that one print once
/// per `(dir, options)` into `dir`, writing what `simulate print-photo`
/// writes (the same library calls). Each shot's options may differ from
/// the first only in the camera's frame, placement and noise seed: the
/// print is made with the first's printer, seed and camera bands.
pub fn photograph_print(
    chart: &Path,
    shots: &[(PathBuf, skincal::sim::print_photo::PrintPhotoOptions)],
) {
    use skincal::sim::photo_files::print_photo_files;
    use skincal::sim::print_photo::{photograph, print, read_manifest, read_planes};
    let manifest = read_manifest(&chart.join("manifest.json")).unwrap();
    let planes = read_planes(&manifest, chart).unwrap();
    let printed = print(&manifest, &planes, &shots[0].1);
    for (dir, options) in shots {
        assert_eq!(options.seed, shots[0].1.seed, "one print, one printer seed");
        let photo = photograph(&manifest, printed.clone(), options);
        let files = print_photo_files(dir, &photo, options.camera.exposure).unwrap();
        skincal::io::write_all_atomic(&files).unwrap();
    }
}

/// The `chart.tiff` of a print-photo directory and its radiometry (linear,
/// the directory's white reference and dark frame).
pub fn load_photo(dir: &Path) -> (skincal::capture::RgbImage, skincal::capture::Radiometry) {
    use skincal::capture::{Radiometry, WhiteReference, load_rgb};
    let load = |name: &str| load_rgb(&dir.join(name), "photo").unwrap();
    let mut r = Radiometry::new(skincal::color::Transfer::Linear);
    r.white = WhiteReference::Image(load("white.tiff"));
    r.dark = Some(load("dark.tiff"));
    (load("chart.tiff"), r)
}

/// The folder the shared fixtures are built in: `target/tmp/it-fixtures`
/// (Cargo's scratch folder for integration tests, inside the build
/// directory), emptied when a run first asks for it. A run leaves its one
/// set of fixtures there (for a failed test's files to be looked at) and
/// nothing in the system's temporary folder.
pub fn fixture_root() -> &'static Path {
    static ROOT: OnceLock<PathBuf> = OnceLock::new();
    ROOT.get_or_init(|| {
        let root = Path::new(env!("CARGO_TARGET_TMPDIR")).join("it-fixtures");
        let _ = std::fs::remove_dir_all(&root);
        std::fs::create_dir_all(&root).unwrap();
        root
    })
}

/// The fixture `name`: built once per run by `build` in its own folder
/// under [`fixture_root`], then shared, read-only, by every test that asks.
pub fn fixture(
    cell: &'static OnceLock<PathBuf>,
    name: &str,
    build: impl FnOnce(&Path),
) -> &'static Path {
    cell.get_or_init(|| {
        let dir = fixture_root().join(name);
        std::fs::create_dir_all(&dir).unwrap();
        build(&dir);
        dir
    })
}

/// A per-test scratch folder, removed when dropped (also when the test fails).
pub fn scratch() -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix("skincal-it-")
        .tempdir()
        .unwrap()
}

/// Writes the default chart spec with `n` × `n` levels (same ranges,
/// layout, stack, colour and screen) to `dir/spec-NxN.toml`: the small
/// charts of the tests where 900 patches are not the point.
pub fn small_spec(dir: &Path, n: usize) -> PathBuf {
    use skincal::chart::spec::{ChartSpec, DEFAULT_SPEC_TOML};
    let mut spec = ChartSpec::from_toml(DEFAULT_SPEC_TOML, "default").unwrap();
    spec.levels.melanin.count = n;
    spec.levels.hemoglobin.count = n;
    let p = dir.join(format!("spec-{n}x{n}.toml"));
    std::fs::write(&p, toml::to_string(&spec).unwrap()).unwrap();
    p
}

/// The shared default chart (900 patches) at 180 x 300 dpi: `chart/` and
/// its `basis.json`.
pub fn chart_180() -> &'static Path {
    static CELL: OnceLock<PathBuf> = OnceLock::new();
    fixture(&CELL, "chart-180", |d| {
        make_target(d, "180,300");
    })
}

/// The shared default chart (900 patches) at 90 x 150 dpi: `chart/` and
/// its `basis.json`.
pub fn chart_90() -> &'static Path {
    static CELL: OnceLock<PathBuf> = OnceLock::new();
    fixture(&CELL, "chart-90", |d| {
        make_target(d, "90,150");
    })
}

/// A small chart (10 x 10 levels of the default spec, 79 mm square) at 90 x
/// 150 dpi: `chart/` and its `basis.json`. Photographed through
/// [`frame_like_default`] it looks to the camera as the default chart does,
/// patch for patch and mark for mark, on a frame 6 times smaller.
pub fn small_chart_90() -> &'static Path {
    static CELL: OnceLock<PathBuf> = OnceLock::new();
    fixture(&CELL, "small-chart-90", |d| {
        let spec = small_spec(d, 10);
        make_target_with(d, "90,150", &["--spec", path(&spec)]);
    })
}

/// The small chart of [`small_chart_90`] at 180 x 300 dpi.
pub fn small_chart_180() -> &'static Path {
    static CELL: OnceLock<PathBuf> = OnceLock::new();
    fixture(&CELL, "small-chart-180", |d| {
        let spec = small_spec(d, 10);
        make_target_with(d, "180,300", &["--spec", path(&spec)]);
    })
}

/// The camera frame that photographs the chart in `chart` at the scale a
/// `(width, height)` frame photographs the default 900-patch chart
/// ([`chart_90`], 199 mm square) at the same fill: the same millimetres per pixel, so marks and
/// patches cover as many pixels (and as many printer cells per pixel) as
/// on the default chart.
pub fn frame_like_default(chart: &Path, (width, height): (usize, usize)) -> (usize, usize) {
    let size = |c: &Path| {
        let m = skincal::chart::Manifest::read(&c.join("manifest.json")).unwrap();
        m.chart.width_mm.max(m.chart.height_mm)
    };
    let scale = size(chart) / size(&chart_90().join("chart"));
    let s = |v: usize| (v as f64 * scale).round() as usize;
    (s(width), s(height))
}

/// How the shared photos of the 180 x 300 dpi charts are taken
/// (`simulate print-photo` arguments besides `--seed`).
pub const SHARED_PHOTO: [&str; 6] = [
    "--camera-size",
    "1600x1200",
    "--rotation",
    "17",
    "--fill",
    "0.7",
];

/// The photo set of [`chart_180`] as `simulate print-photo --camera-size
/// 1600x1200 --rotation 17 --fill 0.7 --seed SEED` takes it, for seed 1 or
/// 2 (`photo-1/`, `photo-2/`: two prints, two photos). Built once per run.
pub fn photo_180(seed: u64) -> PathBuf {
    static CELL: OnceLock<PathBuf> = OnceLock::new();
    assert!(seed == 1 || seed == 2, "photo_180 has seeds 1 and 2");
    let d = fixture(&CELL, "photo-180", |d| {
        let chart = chart_180().join("chart");
        for seed in ["1", "2"] {
            let args = [&SHARED_PHOTO[..], &["--seed", seed][..]].concat();
            print_photo(&chart, &d.join(format!("photo-{seed}")), &args);
        }
    });
    d.join(format!("photo-{seed}"))
}

/// The shared measured chart: [`chart_180`]'s photo [`photo_180`]`(1)`
/// ingested into `meas/` (as `skincal ingest` with no options). Built once
/// per run.
pub fn measured() -> &'static Path {
    static CELL: OnceLock<PathBuf> = OnceLock::new();
    fixture(&CELL, "measured", |d| {
        let chart = chart_180();
        ingest(
            &chart.join("chart"),
            &chart.join("basis.json"),
            &photo_180(1),
            &d.join("meas"),
        );
    })
}

/// Ingests the print-photo directory `photo` of `chart` with `basis` into
/// `meas`; asserts success.
pub fn ingest(chart: &Path, basis: &Path, photo: &Path, meas: &Path) {
    let o = skincal(&[
        "ingest",
        "--target",
        path(&chart.join("manifest.json")),
        "--basis",
        path(basis),
        "--photo",
        path(&photo.join("chart.tiff")),
        "--white",
        path(&photo.join("white.tiff")),
        "--dark",
        path(&photo.join("dark.tiff")),
        "-o",
        path(meas),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// A test that needs a tool this machine lacks: skipped with a note, or —
/// where `SKINCAL_REQUIRE_ALL` is on (set to anything but empty or `0`, as
/// `.ci/run` sets it to 1) — failed, so a green CI cannot hide a test that
/// never ran. The ICC unit test in `src/color/icc.rs` reads it the same way.
pub fn missing_tool(why: &str) {
    let required = std::env::var("SKINCAL_REQUIRE_ALL").is_ok_and(|v| !v.is_empty() && v != "0");
    assert!(!required, "SKINCAL_REQUIRE_ALL is set and {why}");
    eprintln!("SKIPPED: {why}");
}

/// Opens each Parquet file with pyarrow in Python — in CI the oldest
/// pyarrow with a wheel for its Python (10.0.1), which knows no Arrow view
/// types — and asserts that it reads `rows` rows from each; a note (or, under
/// `SKINCAL_REQUIRE_ALL`, a failure) where pyarrow is not installed.
pub fn pyarrow_reads(files: &[(&Path, usize)]) {
    let has_pyarrow = Command::new("python3")
        .args(["-c", "import pyarrow.parquet"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !has_pyarrow {
        missing_tool("python3 with pyarrow (pip install pyarrow==10.0.1 'numpy<2')");
        return;
    }
    let script = "import sys, pyarrow, pyarrow.parquet as pq\n\
        print(pyarrow.__version__, pq.read_table(sys.argv[1]).num_rows)\n";
    for (file, rows) in files {
        let o = Command::new("python3")
            .args(["-c", script, path(file)])
            .output()
            .unwrap();
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(o.status.success(), "{}: {}", file.display(), stderr(&o));
        assert_eq!(
            out.split_whitespace().nth(1),
            Some(rows.to_string().as_str()),
            "{out}"
        );
        eprintln!("pyarrow {out}");
    }
}

/// Runs a colour tool (ArgyllCMS) in `dir`; asserts exit code 0 and that it
/// printed no warning; returns what it printed.
pub fn run_tool(tool: &str, args: &[&str], dir: &Path) -> String {
    let o = Command::new(tool)
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap_or_else(|e| panic!("{tool}: {e}"));
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(o.status.success(), "{tool} {args:?}: {text}");
    assert!(!text.contains("Warning"), "{tool} {args:?}: {text}");
    text
}

/// ArgyllCMS's `printtarg` lays out `dir/stem.ti1` for a spectrophotometer
/// strip reader on A4 (its default instrument): exit 0, no warning, and a
/// `.ti2` with every one of its `sets` patches placed.
pub fn printtarg_lays_out(dir: &Path, stem: &str, sets: usize) {
    run_tool("printtarg", &["-i", "SS", "-p", "A4", stem], dir);
    let ti2 = std::fs::read_to_string(dir.join(format!("{stem}.ti2"))).unwrap();
    assert!(
        ti2.starts_with("CTI2") && ti2.contains(&format!("NUMBER_OF_SETS {sets}")),
        "{ti2}"
    );
}

/// The number after `key` (and any `=` or spaces) in an ArgyllCMS tool's
/// report, e.g. `avg.` in profcheck's "errors: max. = 2.03, avg. = 0.32".
pub fn argyll_figure(text: &str, key: &str) -> f64 {
    let at = text
        .find(key)
        .unwrap_or_else(|| panic!("no '{key}' in: {text}"))
        + key.len();
    text[at..]
        .trim_start_matches([' ', '='])
        .split(|c: char| c == ',' || c.is_whitespace())
        .next()
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no number after '{key}' in: {text}"))
}

/// True when ArgyllCMS's tools are on the PATH; else a skip note (or, under
/// `SKINCAL_REQUIRE_ALL`, a failure).
pub fn has_argyll() -> bool {
    let found = Command::new("colprof").arg("-?").output().is_ok();
    if !found {
        missing_tool("ArgyllCMS (Debian's argyll: colprof, profcheck, spec2cie, ...)");
    }
    found
}

/// The samples of a 32-bit float TIFF (a pigment map).
pub fn read_f32_tiff(p: &Path) -> Vec<f32> {
    let mut dec = tiff::decoder::Decoder::new(std::fs::File::open(p).unwrap()).unwrap();
    match dec.read_image().unwrap() {
        tiff::decoder::DecodingResult::F32(v) => v,
        _ => panic!("{} is not float", p.display()),
    }
}
