//! `skincal publish / verify / calibrations / render`: the calibration file's
//! round trip, tamper detection, versioning under concurrency, bad names and
//! registries, and rendering a skin photo that the virtual lab can print.

use crate::common;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use common::{assert_user_error, path, print_photo, skincal, stderr};
use skincal::calibration::Calibration;
use skincal::fit::{FittedModel, PatchInputs};

/// One measured and fitted virtual-lab chart shared by the tests of this file
/// and `custody.rs`.
pub(crate) fn fitted() -> &'static Path {
    static CELL: OnceLock<PathBuf> = OnceLock::new();
    common::fixture(&CELL, "fitted", |d| {
        let o = skincal(&[
            "fit",
            path(&common::measured().join("meas")),
            "--methods",
            "lut,regression,mlp",
            "--epochs",
            "2",
            "-o",
            path(&d.join("fit")),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    })
}

fn publish(registry: &Path, name: &str, extra: &[&str]) -> std::process::Output {
    let fit = fitted().join("fit");
    let mut args = vec![
        "publish",
        path(&fit),
        "--registry",
        path(registry),
        "--name",
        name,
    ];
    args.extend_from_slice(extra);
    skincal(&args)
}

#[test]
fn published_calibration_predicts_like_the_fitted_models() {
    let dir = tempfile::tempdir().unwrap();
    let reg = dir.path().join("reg");
    let o = publish(
        &reg,
        "ujf-skin",
        &["--method", "regression", "--printer-model", "UJF-6042"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let cal = Calibration::load(&reg.join("ujf-skin/v0001.json")).unwrap();
    assert_eq!(cal.id(), "ujf-skin@1");
    assert_eq!(cal.selected_method.as_str(), "regression");
    assert_eq!(cal.device.printer, "UJF-6042");
    assert_eq!(cal.models.len(), 3);
    assert_eq!(cal.baked.melanin.len(), 65 * 65);
    for role in [
        "target",
        "basis",
        "measurements",
        "fit_summary",
        "white",
        "photo_1",
    ] {
        assert!(cal.provenance.contains_key(role), "no {role} in provenance");
    }
    // Every method in the file predicts exactly what its model file predicts.
    let grid: Vec<(f64, f64)> = (0..50)
        .map(|i| {
            let t = 0.01 + 0.98 * i as f64 / 49.0;
            (
                cal.range.c_m[0] + t * (cal.range.c_m[1] - cal.range.c_m[0]),
                cal.range.c_h[1] - t * (cal.range.c_h[1] - cal.range.c_h[0]),
            )
        })
        .collect();
    for method in ["lut", "regression", "mlp"] {
        let load = |layer: &str| -> FittedModel {
            let p = fitted().join(format!("fit/models/{method}-{layer}.json"));
            serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
        };
        let colour = |c: f64, s: [f64; 3]| s.map(|v| (-c * v).exp());
        let inputs: Vec<PatchInputs> = grid
            .iter()
            .map(|&(m, h)| PatchInputs {
                own: colour(m, cal.basis.melanin),
                other: colour(h, cal.basis.hemoglobin),
            })
            .collect();
        let unit = |v: Vec<[f64; 4]>| -> Vec<[f64; 4]> {
            v.into_iter()
                .map(|c| c.map(|x| x.clamp(0.0, 1.0)))
                .collect()
        };
        let want_mel = unit(load("melanin").predict(&inputs));
        let hem_inputs: Vec<PatchInputs> = inputs
            .iter()
            .map(|x| PatchInputs {
                own: x.other,
                other: x.own,
            })
            .collect();
        let want_hem = unit(load("hemoglobin").predict(&hem_inputs));
        let got = cal.predict_with(method.parse().unwrap(), &grid).unwrap();
        assert_eq!(got.melanin, want_mel, "{method}");
        assert_eq!(got.hemoglobin, want_hem, "{method}");
        assert_eq!(got.clamped_inputs, 0);
    }
    // Outside the range: clamped, counted, equal to the edge.
    let p = cal.predict(&[
        (cal.range.c_m[1] + 5.0, cal.range.c_h[0] - 1.0),
        (f64::NAN, 0.5),
    ]);
    assert_eq!(p.clamped_inputs, 2);
    let (mel, hem, clamped) = cal.predict_one(grid[7].0, grid[7].1);
    let batch = cal.predict(&grid[7..8]);
    assert_eq!(
        (mel, hem, clamped),
        (batch.melanin[0], batch.hemoglobin[0], false)
    );
    assert_eq!(
        p.melanin[0],
        cal.predict(&[(cal.range.c_m[1], cal.range.c_h[0])]).melanin[0]
    );
    // The baked table agrees with the model at its nodes.
    let (m0, h0) = (cal.baked.c_m.node(10), cal.baked.c_h.node(20));
    let (bm, _) = cal.baked.lookup(m0, h0);
    let exact = cal.predict(&[(m0, h0)]).melanin[0];
    for k in 0..4 {
        assert!((bm[k] - exact[k]).abs() < 1e-12);
    }
    // show / list name it.
    let o = skincal(&[
        "calibrations",
        "--registry",
        path(&reg),
        "show",
        "ujf-skin@1",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("regression"));
}

#[test]
fn any_changed_byte_is_caught_and_unknown_schemas_refused() {
    let dir = tempfile::tempdir().unwrap();
    let reg = dir.path().join("reg");
    assert!(publish(&reg, "cal", &[]).status.success());
    let file = reg.join("cal/v0001.json");
    let original = std::fs::read_to_string(&file).unwrap();
    assert!(skincal(&["verify", path(&reg)]).status.success());

    // A digit of a number deep in the models, a letter of the note field's
    // neighbour, and the selected method: each is reported.
    let digit_at = original.find("\"slopes\"").unwrap() + 30;
    let pos = original[digit_at..]
        .find(|c: char| c.is_ascii_digit() && c != '9')
        .unwrap()
        + digit_at;
    let mut bytes = original.clone().into_bytes();
    bytes[pos] += 1;
    let tampered = [
        String::from_utf8(bytes).unwrap(),
        original.replacen(
            "\"printer\": \"unspecified\"",
            "\"printer\": \"unspecifiee\"",
            1,
        ),
    ];
    for text in tampered {
        assert_ne!(text, original);
        std::fs::write(&file, &text).unwrap();
        let e = Calibration::load(&file).unwrap_err().to_string();
        assert!(e.contains("checksum mismatch"), "{e}");
        let o = skincal(&["verify", path(&reg)]);
        assert_eq!(o.status.code(), Some(2));
        let err = stderr(&o);
        assert!(
            err.contains("checksum mismatch") && err.contains("v0001.json"),
            "{err}"
        );
    }
    std::fs::write(
        &file,
        original.replacen(
            &format!(
                "\"schema_version\": \"{}\"",
                skincal::calibration::SCHEMA_VERSION
            ),
            "\"schema_version\": \"99.0.0\"",
            1,
        ),
    )
    .unwrap();
    let e = Calibration::load(&file).unwrap_err().to_string();
    assert!(
        e.contains("99.0.0") && e.contains("reads 2.x.y") && e.contains("1.x.y"),
        "{e}"
    );
    // And rendering with it is refused the same way.
    let o = skincal(&[
        "render",
        "x.tiff",
        "--calibration",
        path(&file),
        "--width-mm",
        "10",
        "-o",
        path(&dir.path().join("p")),
    ]);
    assert_user_error(&o, "99.0.0", &dir.path().join("p"));
}

#[test]
fn two_publishes_at_once_get_two_versions() {
    let dir = tempfile::tempdir().unwrap();
    let reg = dir.path().join("reg");
    let fit = fitted().join("fit");
    let spawn = || {
        std::process::Command::new(env!("CARGO_BIN_EXE_skincal"))
            .args([
                "publish",
                path(&fit),
                "--registry",
                path(&reg),
                "--name",
                "race",
                "-q",
            ])
            .spawn()
            .unwrap()
    };
    let (mut a, mut b) = (spawn(), spawn());
    assert!(a.wait().unwrap().success());
    assert!(b.wait().unwrap().success());
    let index: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(reg.join("race/index.json")).unwrap())
            .unwrap();
    let versions: Vec<u64> = index["versions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v["version"].as_u64().unwrap())
        .collect();
    assert_eq!(versions.len(), 2);
    assert!(
        versions.contains(&1) && versions.contains(&2),
        "{versions:?}"
    );
    for v in ["v0001.json", "v0002.json"] {
        assert!(Calibration::load(&reg.join("race").join(v)).is_ok());
    }
    assert!(!reg.join("race/.lock").exists());
    let o = skincal(&["verify", path(&reg)]);
    assert!(o.status.success(), "{}", stderr(&o));
}

fn spawn_publish(reg: &Path, name: &str) -> std::process::Child {
    spawn_publish_held(reg, name, "SKINCAL_UNUSED", "")
}

/// As [`spawn_publish`], with the environment variable `key` set to `value`.
fn spawn_publish_held(reg: &Path, name: &str, key: &str, value: &str) -> std::process::Child {
    std::process::Command::new(env!("CARGO_BIN_EXE_skincal"))
        .env(key, value)
        .args([
            "publish",
            path(&fitted().join("fit")),
            "--registry",
            path(reg),
            "--name",
            name,
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap()
}

/// The versions a registry name's index lists, and its version files.
fn listed_and_present(dir: &Path) -> (Vec<u64>, Vec<String>) {
    let index: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("index.json")).unwrap()).unwrap();
    let listed = index["versions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v["version"].as_u64().unwrap())
        .collect();
    let mut files: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('v') && n.ends_with(".json"))
        .collect();
    files.sort();
    (listed, files)
}

#[test]
fn sixteen_publishes_at_once_get_distinct_versions_round_after_round() {
    let dir = tempfile::tempdir().unwrap();
    let reg = dir.path().join("reg");
    for round in 1..=3u64 {
        let children: Vec<_> = (0..16).map(|_| spawn_publish(&reg, "crowd")).collect();
        for c in children {
            let o = c.wait_with_output().unwrap();
            assert!(o.status.success(), "round {round}: {}", stderr(&o));
        }
        let (listed, files) = listed_and_present(&reg.join("crowd"));
        let mut sorted = listed.clone();
        sorted.sort_unstable();
        assert_eq!(
            sorted,
            (1..=16 * round).collect::<Vec<_>>(),
            "round {round}"
        );
        assert_eq!(files.len() as u64, 16 * round);
        let o = skincal(&["verify", path(&reg)]);
        assert!(o.status.success(), "round {round}: {}", stderr(&o));
    }
}

/// Publishes killed (SIGKILL) at each point a crash can stop one
/// (`skincal::calibration::registry::hold`: lock held, version file half
/// written, linked but not indexed, index half written, indexed with the
/// lock still held), each twice: the next publish is never blocked, no
/// published version is lost or overwritten, and one `verify --repair` (or
/// the next publish) leaves a registry that verifies.
#[test]
fn killed_publishes_never_leave_the_registry_unverifiable() {
    use skincal::calibration::registry::hold::{HOLD_ENV, HOLD_POINTS};
    use std::io::BufRead;
    let dir = tempfile::tempdir().unwrap();
    let reg = dir.path().join("reg");
    assert!(publish(&reg, "killed", &[]).status.success());
    let mut published: std::collections::BTreeMap<u64, String> = Default::default();
    let checksum_of = |v: u64| {
        Calibration::load(&reg.join(format!("killed/v{v:04}.json")))
            .unwrap()
            .checksum
    };
    published.insert(1, checksum_of(1));
    let version_of = |o: &std::process::Output| -> u64 {
        let out = String::from_utf8_lossy(&o.stdout).into_owned();
        out.split("killed@")
            .nth(1)
            .and_then(|r| r.split(' ').next())
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("no version in: {out}"))
    };
    for (round, point) in HOLD_POINTS.iter().chain(HOLD_POINTS.iter()).enumerate() {
        let mut child = spawn_publish_held(&reg, "killed", HOLD_ENV, point);
        // Wait for the publish to say it holds there; then kill it.
        let mut said = String::new();
        let mut lines = std::io::BufReader::new(child.stderr.take().unwrap()).lines();
        for line in lines.by_ref() {
            let line = line.unwrap();
            said.push_str(&line);
            said.push('\n');
            if line == format!("publish: holding at {point}") {
                break;
            }
        }
        child.kill().unwrap();
        let status = child.wait().unwrap();
        assert!(
            !status.success() && said.contains("holding at"),
            "round {round}: the publish never held at {point}: {said}"
        );
        if round % 3 == 2 {
            // The next publish after kills is not blocked, and repairs.
            let o = publish(&reg, "killed", &[]);
            assert!(o.status.success(), "round {round}: {}", stderr(&o));
            let v = version_of(&o);
            published.insert(v, checksum_of(v));
            let o = skincal(&["verify", path(&reg)]);
            assert!(
                o.status.success(),
                "after a publish, round {round}: {}",
                stderr(&o)
            );
        }
    }
    let o = skincal(&["verify", "--repair", path(&reg)]);
    assert!(o.status.success(), "{}", stderr(&o));
    eprintln!("{}", String::from_utf8_lossy(&o.stdout));
    let (listed, files) = listed_and_present(&reg.join("killed"));
    assert_eq!(listed.len(), files.len());
    for (v, sum) in &published {
        assert_eq!(&checksum_of(*v), sum, "v{v} was overwritten");
        assert!(listed.contains(v), "v{v} was lost");
    }
    let left: Vec<String> = std::fs::read_dir(reg.join("killed"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(left.is_empty(), "left behind: {left:?}");
    crash_states_are_repaired(&reg.join("killed"));
}

/// The states a kill can leave, made by hand as well (beside the kills at
/// each hold point, a leftover from another host or an older skincal): a
/// version the index does not list, stray temporary files and a lock file
/// nobody holds.
fn crash_states_are_repaired(dir: &Path) {
    let reg = dir.parent().unwrap();
    let index_path = dir.join("index.json");
    let mut index: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&index_path).unwrap()).unwrap();
    let dropped = index["versions"].as_array_mut().unwrap().pop().unwrap();
    std::fs::write(&index_path, serde_json::to_vec_pretty(&index).unwrap()).unwrap();
    std::fs::write(dir.join(".v0999.json.tmp-4242-1"), b"{\"partial").unwrap();
    std::fs::write(dir.join(".index.json.tmp-4242-2"), b"").unwrap();
    std::fs::write(dir.join(".lock"), b"pid 4242\nhost gone\n").unwrap();
    let o = skincal(&["verify", path(reg)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("not listed in index.json"),
        "{}",
        stderr(&o)
    );
    assert!(stderr(&o).contains("stray temporary"), "{}", stderr(&o));
    // `verify --repair` mends it...
    let o = skincal(&["verify", "--repair", path(reg)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout_of(&o).contains("listed (its file was not in the index)"),
        "{}",
        stdout_of(&o)
    );
    let (listed, _) = listed_and_present(dir);
    assert!(listed.contains(&dropped["version"].as_u64().unwrap()));
    // ... and so does the next publish, through a lock file nobody holds.
    let mut index: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&index_path).unwrap()).unwrap();
    index["versions"].as_array_mut().unwrap().pop();
    std::fs::write(&index_path, serde_json::to_vec_pretty(&index).unwrap()).unwrap();
    std::fs::write(dir.join(".lock"), b"pid 4242\nhost gone\n").unwrap();
    std::fs::write(dir.join(".v0998.json.tmp-4242-1"), b"{").unwrap();
    // A lock nobody holds blocks nobody: a publish waiting on a held lock
    // gives up with an error (after 30 s), so success means it was not
    // blocked — no clock needed.
    let o = publish(reg, "killed", &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("repaired:"), "{}", stderr(&o));
    let o = skincal(&["verify", path(reg)]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// Links planted in a shared registry (a version file, the index, the lock,
/// a name directory) never make a publish write outside the registry.
#[cfg(unix)]
#[test]
fn planted_symlinks_never_redirect_a_publish() {
    use std::os::unix::fs::symlink;
    let dir = tempfile::tempdir().unwrap();
    let reg = dir.path().join("reg");
    let outside = dir.path().join("outside");
    std::fs::create_dir(&outside).unwrap();
    let victim = outside.join("victim.json");
    std::fs::write(&victim, b"untouched").unwrap();
    assert!(publish(&reg, "cal", &[]).status.success());
    let cal = reg.join("cal");
    let outside_is_intact = || {
        let names: Vec<String> = std::fs::read_dir(&outside)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, vec!["victim.json".to_string()], "written outside");
        assert_eq!(std::fs::read(&victim).unwrap(), b"untouched");
    };
    // The next version's file, planted as a link: skipped, never followed.
    symlink(outside.join("v2.json"), cal.join("v0002.json")).unwrap();
    let o = publish(&reg, "cal", &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout_of(&o).contains("cal@3"), "{}", stdout_of(&o));
    outside_is_intact();
    let o = skincal(&["verify", path(&reg)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("symbolic link"), "{}", stderr(&o));
    std::fs::remove_file(cal.join("v0002.json")).unwrap();
    // The index, as a link to a file outside: replaced, not written through.
    std::fs::remove_file(cal.join("index.json")).unwrap();
    symlink(&victim, cal.join("index.json")).unwrap();
    let o = publish(&reg, "cal", &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    outside_is_intact();
    assert!(
        !std::fs::symlink_metadata(cal.join("index.json"))
            .unwrap()
            .file_type()
            .is_symlink()
    );
    // The lock, as a link: refused.
    symlink(outside.join("lock"), cal.join(".lock")).unwrap();
    let o = publish(&reg, "cal", &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("symbolic link"), "{}", stderr(&o));
    outside_is_intact();
    std::fs::remove_file(cal.join(".lock")).unwrap();
    // A name directory that is a link to outside: refused.
    symlink(&outside, reg.join("evil")).unwrap();
    let o = publish(&reg, "evil", &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("not a plain directory"),
        "{}",
        stderr(&o)
    );
    outside_is_intact();
    std::fs::remove_file(reg.join("evil")).unwrap();
    let o = skincal(&["verify", "--repair", path(&reg)]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// A render that would not fit the memory budget is refused before any
/// allocation, with the estimate; one that fits runs.
#[test]
fn a_render_too_large_for_memory_is_refused_up_front() {
    let dir = tempfile::tempdir().unwrap();
    let reg = dir.path().join("reg");
    assert!(publish(&reg, "mem", &[]).status.success());
    let skin = dir.path().join("skin");
    let o = skincal(&[
        "simulate",
        "skin",
        "--size",
        "160x120",
        "-o",
        path(&skin),
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let render = |width: &str, limit_mb: &str, out: &Path| {
        std::process::Command::new(env!("CARGO_BIN_EXE_skincal"))
            .env("SKINCAL_MEMORY_LIMIT_MB", limit_mb)
            .args([
                "render",
                path(&skin.join("skin.tiff")),
                "--white",
                path(&skin.join("white.tiff")),
                "--calibration",
                "mem",
                "--registry",
                path(&reg),
                "--width-mm",
                width,
                "-o",
                path(out),
            ])
            .output()
            .unwrap()
    };
    let big = dir.path().join("big");
    let o = render("2000", "2000", &big);
    assert_user_error(&o, "would need about", &big);
    assert!(
        stderr(&o).contains("SKINCAL_MEMORY_LIMIT_MB"),
        "{}",
        stderr(&o)
    );
    let small = dir.path().join("small");
    let o = render("40", "2000", &small);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// A calibration's checksum is RFC 8785 (JCS) canonical JSON: the few
/// lines of Python in docs/calibration-format.md reproduce it; a file of
/// schema 1 (skincal's own canonical form) still loads.
#[test]
fn the_checksum_is_jcs_python_reproduces_it_and_schema_1_still_loads() {
    let dir = tempfile::tempdir().unwrap();
    let reg = dir.path().join("reg");
    assert!(publish(&reg, "jcs", &[]).status.success());
    let file = reg.join("jcs/v0001.json");
    let text = std::fs::read_to_string(&file).unwrap();
    let cal = Calibration::load(&file).unwrap();
    assert_eq!(cal.schema_version, skincal::calibration::SCHEMA_VERSION);

    let python = "import hashlib, json, rfc8785, sys\n\
        doc = json.load(open(sys.argv[1]))\n\
        stated = doc.pop('checksum')\n\
        print(hashlib.sha256(rfc8785.dumps(doc)).hexdigest() == stated)\n";
    let has_jcs = std::process::Command::new("python3")
        .args(["-c", "import rfc8785"])
        .output()
        .is_ok_and(|o| o.status.success());
    if has_jcs {
        let o = std::process::Command::new("python3")
            .args(["-c", python, path(&file)])
            .output()
            .unwrap();
        assert_eq!(
            String::from_utf8_lossy(&o.stdout).trim(),
            "True",
            "{}",
            stderr(&o)
        );
    } else {
        common::missing_tool("python3 with the rfc8785 package (pip install rfc8785)");
    }

    // The same content as a schema-1 file, sealed the old way, still loads.
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["schema_version"] = "1.0.0".into();
    let old = skincal::calibration::canonical::canonical_without_checksum(&v);
    v["checksum"] = skincal::io::sha256_hex(old.as_bytes()).into();
    let v1 = dir.path().join("v1.json");
    std::fs::write(&v1, serde_json::to_vec_pretty(&v).unwrap()).unwrap();
    let loaded = Calibration::load(&v1).unwrap();
    assert_eq!(loaded.predict_one(0.2, 0.1), cal.predict_one(0.2, 0.1));
    // Sealed with the wrong form for its schema, it is refused.
    v["schema_version"] = "2.0.0".into();
    std::fs::write(&v1, serde_json::to_vec_pretty(&v).unwrap()).unwrap();
    assert!(Calibration::load(&v1).is_err());
}

/// `skincal render` of a `simulate skin` directory with `cal@1` from `registry`.
fn render_skin(skin: &Path, registry: &Path, extra: &[&str], out: &Path) -> std::process::Output {
    let [photo, white, dark] = ["skin.tiff", "white.tiff", "dark.tiff"].map(|f| skin.join(f));
    let mut args = vec![
        "render",
        path(&photo),
        "--white",
        path(&white),
        "--dark",
        path(&dark),
        "--calibration",
        "cal@1",
        "--registry",
        path(registry),
    ];
    args.extend_from_slice(extra);
    args.extend(["-o", path(out)]);
    skincal(&args)
}

fn stdout_of(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn bad_names_and_unwritable_registries_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let reg = dir.path().join("reg");
    for name in [
        "../x",
        "a/b",
        "",
        ".hidden",
        "a..b",
        "x y",
        "NUL",
        "x.",
        "index.json",
        "v0001.json",
    ] {
        let o = publish(&reg, name, &[]);
        assert_user_error(&o, "not a valid calibration name", &reg);
    }
    // A registry that cannot be written: a read-only directory, or (where the
    // tests run as root, which ignores permissions) a path under a file.
    let ro = dir.path().join("ro");
    std::fs::create_dir(&ro).unwrap();
    let mut perms = std::fs::metadata(&ro).unwrap().permissions();
    std::os::unix::fs::PermissionsExt::set_mode(&mut perms, 0o555);
    std::fs::set_permissions(&ro, perms).unwrap();
    let probe = ro.join("probe");
    let registry = if std::fs::write(&probe, b"x").is_ok() {
        std::fs::remove_file(&probe).unwrap();
        let file = dir.path().join("plain-file");
        std::fs::write(&file, b"not a directory").unwrap();
        file.join("reg")
    } else {
        ro.clone()
    };
    let o = publish(&registry, "ok-name", &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("cannot write"), "{}", stderr(&o));
    assert!(!registry.join("ok-name/v0001.json").exists());
    assert!(
        std::fs::read_dir(&ro).unwrap().next().is_none(),
        "something partial was left"
    );
    // Unknown names and versions name what exists.
    let reg2 = dir.path().join("reg2");
    assert!(publish(&reg2, "cal", &[]).status.success());
    let o = skincal(&["calibrations", "--registry", path(&reg2), "show", "cal@7"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("has no version 7 (published: 1)"),
        "{}",
        stderr(&o)
    );
    // --registry before or after the subcommand, or from SKINCAL_REGISTRY;
    // -q hides progress, never results.
    let o = skincal(&["-q", "calibrations", "list", "--registry", path(&reg2)]);
    assert!(
        o.status.success() && stdout_of(&o).contains("cal"),
        "{}",
        stderr(&o)
    );
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_skincal"))
        .env("SKINCAL_REGISTRY", &reg2)
        .args(["calibrations", "show", "cal@1"])
        .output()
        .unwrap();
    assert!(
        o.status.success() && stdout_of(&o).contains("cal@1"),
        "{}",
        stderr(&o)
    );
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_skincal"))
        .env_remove("SKINCAL_REGISTRY")
        .args(["calibrations", "list"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("SKINCAL_REGISTRY"), "{}", stderr(&o));
    let o = skincal(&[
        "render",
        "x.tiff",
        "--calibration",
        "cal@1",
        "--width-mm",
        "10",
        "-o",
        "p",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--registry"), "{}", stderr(&o));
}

#[test]
fn render_makes_a_print_job_the_virtual_lab_can_photograph() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let reg = d.join("reg");
    assert!(publish(&reg, "cal", &[]).status.success());
    let skin = d.join("skin");
    let o = skincal(&["simulate", "skin", "--size", "400x300", "-o", path(&skin)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let print = d.join("print");
    let o = render_skin(
        &skin,
        &reg,
        &["--width-mm", "40", "--clear", "1,3,2", "--any-stack"],
        &print,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let m = skincal::chart::Manifest::read(&print.join("manifest.json")).unwrap();
    // 40 mm at 180 x 300 dpi (the chart's), 30 mm high from the 4:3 photo,
    // inside a frame of registration marks 6.5 mm wide on each side.
    assert_eq!(m.chart.dpi, [180, 300]);
    let (image_x, image_y) = (
        (40.0f64 / 25.4 * 180.0).round() as usize,
        (30.0f64 / 25.4 * 300.0).round() as usize,
    );
    let (frame_x, frame_y) = (
        (6.5f64 / 25.4 * 180.0).round() as usize,
        (6.5f64 / 25.4 * 300.0).round() as usize,
    );
    assert_eq!(
        (m.chart.width_px, m.chart.height_px),
        (image_x + 2 * frame_x, image_y + 2 * frame_y)
    );
    assert_eq!(m.fiducials.len(), 5);
    let placed = m.render.as_ref().unwrap().image_mm.unwrap();
    assert_eq!((placed.width_mm, placed.height_mm), (40.0, 30.0));
    assert!((placed.x_mm - frame_x as f64 * 25.4 / 180.0).abs() < 1e-9);
    assert_eq!(
        (m.spec.stack.n1, m.spec.stack.n2, m.spec.stack.n3),
        (1, 3, 2)
    );
    let info = m.render.as_ref().unwrap();
    assert_eq!(info.calibration, "cal@1");
    assert_eq!(info.dots, image_x * image_y);
    assert!(
        info.original
            .as_ref()
            .unwrap()
            .photo
            .path
            .ends_with("skin.tiff")
    );
    for (name, sha) in &m.files {
        let bytes = std::fs::read(print.join(name)).unwrap();
        assert_eq!(&skincal::io::sha256_hex(&bytes), sha, "{name}");
    }
    let plate = image::open(print.join("melanin-M.tiff")).unwrap();
    assert_eq!(
        (plate.width() as usize, plate.height() as usize),
        (m.chart.width_px, m.chart.height_px)
    );
    // Skin needs ink: neither layer is blank (each layer's four plates
    // together cover more than 3 % of its dots: about 7 and 11 % with the
    // virtual lab's second edition, whose new printer and skin leave the
    // largest plate at 4.5 %, under the 5 % this test asked of one plate
    // on the first edition).
    for layer in ["melanin", "hemoglobin"] {
        let total: f64 = m
            .plane_coverage
            .iter()
            .filter(|(name, _)| name.starts_with(&format!("{layer}-")))
            .map(|(_, c)| *c)
            .sum();
        assert!(total > 0.03, "{layer}: {:?}", m.plane_coverage);
    }
    // The screen is seeded: the same seed gives the same plates byte for
    // byte, another seed other dots; every plate has its own noise.
    let rerender = |seed: &str, out: &Path| {
        let extra = [
            "--width-mm",
            "40",
            "--clear",
            "1,3,2",
            "--any-stack",
            "--screen-seed",
            seed,
        ];
        let o = render_skin(&skin, &reg, &extra, out);
        assert!(o.status.success(), "{}", stderr(&o));
    };
    let (same, other) = (d.join("same"), d.join("other"));
    rerender("0", &same);
    rerender("5", &other);
    assert_eq!(m.spec.halftone.threshold_noise, 0.25);
    for plate in ["melanin-M.tiff", "hemoglobin-Y.tiff"] {
        let bytes = |dir: &Path| std::fs::read(dir.join(plate)).unwrap();
        assert_eq!(bytes(&print), bytes(&same), "{plate}: the same seed");
        assert_ne!(bytes(&print), bytes(&other), "{plate}: another seed");
    }
    let photo = d.join("photo");
    print_photo(&print, &photo, &["--camera-size", "800x600"]);
    assert!(photo.join("chart.tiff").is_file());
    // Bad sizes are user errors with nothing written.
    let out = d.join("bad");
    let o = skincal(&[
        "render",
        path(&skin.join("skin.tiff")),
        "--calibration",
        "cal",
        "--registry",
        path(&reg),
        "--width-mm",
        "0",
        "-o",
        path(&out),
    ]);
    assert_user_error(&o, "--width-mm must be in (0, 2000]", &out);
}

/// A skin darker than the calibrated range (the dark tone against the
/// default chart's 0..0.9 levels): its out-of-range dots are counted in the
/// job, compressed softly into the range (see `render::soft_compress`), and
/// `render` warns and names the fix.
#[test]
fn a_skin_darker_than_the_chart_is_compressed_counted_and_warned_about() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let reg = d.join("reg");
    assert!(publish(&reg, "cal", &[]).status.success());
    let skin = d.join("skin");
    let o = skincal(&[
        "simulate",
        "skin",
        "--size",
        "200x150",
        "--tone",
        "dark",
        "-o",
        path(&skin),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let print = d.join("print");
    let o = render_skin(&skin, &reg, &["--width-mm", "20"], &print);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("outside the calibrated range") && err.contains("--levels-from"),
        "{err}"
    );
    let m = skincal::chart::Manifest::read(&print.join("manifest.json")).unwrap();
    let info = m.render.unwrap();
    assert!(
        info.clamped_dots * 100 > info.dots,
        "{} of {} dots out of range",
        info.clamped_dots,
        info.dots
    );
}

/// A small chart printed with clear stack `clear` (N1,N2,N3),
/// photographed, ingested and fitted into `dir/fit`.
fn fitted_at_stack(dir: &Path, clear: &str) -> std::path::PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    // The small chart (10 x 10 levels), photographed as 1600x1200 sees the
    // default chart.
    let spec = common::small_spec(dir, 10);
    let chart =
        common::make_target_with(dir, "180,300", &["--clear", clear, "--spec", path(&spec)]);
    let basis = dir.join("basis.json");
    let photo = dir.join("photo");
    let (w, h) = common::frame_like_default(&chart, (1600, 1200));
    print_photo(
        &chart,
        &photo,
        &["--camera-size", &format!("{w}x{h}"), "--seed", "3"],
    );
    let meas = dir.join("meas");
    common::ingest(&chart, &basis, &photo, &meas);
    let fit = dir.join("fit");
    let o = skincal(&[
        "fit",
        path(&meas),
        "--methods",
        "lut,regression,mlp",
        "--epochs",
        "2",
        "-o",
        path(&fit),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    fit
}

#[test]
fn a_stack_aware_calibration_renders_each_stack_with_its_own_models() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let deep = fitted_at_stack(&d.join("stack-1-6-6"), "1,6,6");
    let (both, deep_only) = (d.join("both"), d.join("deep-only"));
    let o = skincal(&[
        "publish",
        path(&fitted().join("fit")),
        path(&deep),
        "--registry",
        path(&both),
        "--name",
        "cal",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout_of(&o).contains("clear stacks 1,2,4 and 1,6,6"),
        "{}",
        stdout_of(&o)
    );
    let o = skincal(&[
        "publish",
        path(&deep),
        "--registry",
        path(&deep_only),
        "--name",
        "cal",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let file = both.join("cal/v0001.json");
    let cal = Calibration::load(&file).unwrap();
    let held: Vec<[u32; 3]> = cal
        .stacks_held()
        .iter()
        .map(|s| [s.n1, s.n2, s.n3])
        .collect();
    assert_eq!(held, [[1, 2, 4], [1, 6, 6]]);
    // The deeper stack's chart measured other pigments: its models differ.
    let deep_cal = cal.for_stack([1, 6, 6]).unwrap();
    assert_ne!(deep_cal.baked, cal.baked);
    assert_eq!(deep_cal.device.stack.n2, 6);
    let o = skincal(&["calibrations", "--registry", path(&both), "show", "cal"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout_of(&o).contains("n1 1, n2 6, n3 6"),
        "{}",
        stdout_of(&o)
    );

    // Rendered at 1,6,6 through the file, the plates are those of the
    // calibration fitted at 1,6,6 alone, byte for byte; at 1,2,4 they differ.
    let skin = d.join("skin");
    // The very-light tone, the lightest measured skin: on the default
    // intermediate skin the two stacks printed the same hemoglobin plate,
    // byte for byte, against these small charts' levels.
    let o = skincal(&[
        "simulate",
        "skin",
        "--size",
        "200x150",
        "--tone",
        "very-light",
        "-o",
        path(&skin),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let render = |registry: &Path, clear: &str, out: &Path| {
        render_skin(
            &skin,
            registry,
            &["--width-mm", "20", "--clear", clear],
            out,
        )
    };
    let (at_deep, alone, at_first) = (d.join("at-deep"), d.join("alone"), d.join("at-first"));
    for (registry, clear, out) in [
        (&both, "1,6,6", &at_deep),
        (&deep_only, "1,6,6", &alone),
        (&both, "1,2,4", &at_first),
    ] {
        let o = render(registry, clear, out);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    for plate in [
        "melanin-cmyk.tiff",
        "hemoglobin-cmyk.tiff",
        "melanin-M.tiff",
    ] {
        let bytes = |dir: &Path| std::fs::read(dir.join(plate)).unwrap();
        assert_ne!(bytes(&at_deep), bytes(&at_first), "{plate}");
        if plate != "melanin-cmyk.tiff" {
            assert_eq!(bytes(&at_deep), bytes(&alone), "{plate}");
        }
    }
    // The melanin layer's K also prints the job's identity code, which names
    // the calibration: the same above the code's row, another code in it.
    let rows_above_code = |dir: &Path| {
        let m = skincal::chart::Manifest::read(&dir.join("manifest.json")).unwrap();
        let code = m.identity.expect("an identity code");
        let rows = (code.y_mm / 25.4 * m.chart.dpi[1] as f64).floor() as usize;
        let file = std::fs::File::open(dir.join("melanin-cmyk.tiff")).unwrap();
        let mut decoder = tiff::decoder::Decoder::new(std::io::BufReader::new(file)).unwrap();
        let (width, _) = decoder.dimensions().unwrap();
        let tiff::decoder::DecodingResult::U8(v) = decoder.read_image().unwrap() else {
            panic!("8-bit CMYK")
        };
        (code.code, v[..rows * width as usize * 4].to_vec())
    };
    let (deep_code, deep_rows) = rows_above_code(&at_deep);
    let (alone_code, alone_rows) = rows_above_code(&alone);
    assert_eq!(deep_rows, alone_rows);
    assert_ne!(deep_code, alone_code);
    // study clear prints each sample with its own stack's models where the
    // file has them (n2-6-n3-6 as the render at 1,6,6) and names the others.
    let study = d.join("study");
    let [photo, white, dark] = ["skin.tiff", "white.tiff", "dark.tiff"].map(|f| skin.join(f));
    let o = skincal(&[
        "study",
        "clear",
        "--calibration",
        "cal@1",
        "--registry",
        path(&both),
        "--photo",
        path(&photo),
        "--white",
        path(&white),
        "--dark",
        path(&dark),
        "--n2",
        "2,6",
        "--n3",
        "4,6",
        "--width-mm",
        "20",
        "-o",
        path(&study),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(
            "holds models for clear stack(s) 1,2,4 and 1,6,6 only: 3 of the samples (n2-2-n3-6, n2-6-n3-4, single-clear)"
        ),
        "{}",
        stderr(&o)
    );
    for (sample, rendered) in [("n2-6-n3-6", &at_deep), ("n2-2-n3-4", &at_first)] {
        let bytes = |dir: &Path| std::fs::read(dir.join("melanin-cmyk.tiff")).unwrap();
        assert_eq!(
            bytes(&study.join("samples").join(sample)),
            bytes(rendered),
            "{sample}"
        );
    }
    // A stack the file holds no models for is refused, naming those it has.
    let refused = d.join("refused");
    let o = render(&both, "1,4,4", &refused);
    assert_user_error(&o, "it holds 1,2,4 and 1,6,6", &refused);
    let o = render(&deep_only, "1,2,4", &refused);
    assert_user_error(&o, "it holds 1,6,6", &refused);

    // verify evaluates every stack: a file whose second stack's baked table
    // no longer matches its models (sealed anew, so the checksum holds) fails.
    let o = skincal(&["verify", path(&both)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut bad = cal.clone();
    let node = &mut bad.stacks[0].baked.melanin[100];
    node[1] = if node[1] > 0.5 { 0.0 } else { 1.0 };
    let tampered = d.join("tampered.json");
    std::fs::write(&tampered, bad.seal()).unwrap();
    let o = skincal(&["verify", path(&tampered)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("stack 1,6,6: the baked table differs"),
        "{}",
        stderr(&o)
    );
    // Charts printed differently cannot share a file.
    let mut foreign = Calibration::load(&deep_only.join("cal/v0001.json")).unwrap();
    foreign.device.dpi = [360, 600];
    assert!(
        cal.for_stack([1, 2, 4])
            .unwrap()
            .merge(vec![foreign])
            .unwrap_err()
            .to_string()
            .contains("differ in their dpi")
    );
}

/// Any hidden `.v*.tmp*` file in a name directory (another tool's, not only
/// the registry's own `.vNNNN.json.tmp-PID-N`) is reported by `verify` and
/// removed by `verify --repair`.
#[test]
fn any_stray_temporary_file_is_reported_and_repaired() {
    let dir = tempfile::tempdir().unwrap();
    let reg = dir.path().join("reg");
    let o = publish(&reg, "stray", &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let stray = reg.join("stray/.v0005.json.tmp");
    std::fs::write(&stray, b"{\"partial").unwrap();
    let o = skincal(&["verify", path(&reg)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("stray temporary"), "{}", stderr(&o));
    let o = skincal(&["verify", "--repair", path(&reg)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout_of(&o).contains(".v0005.json.tmp: stray temporary file removed"),
        "{}",
        stdout_of(&o)
    );
    assert!(!stray.exists());
    let o = skincal(&["verify", path(&reg)]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// A fit summary with every number negated is bad input: `publish` exits 2
/// naming the field, before anything is baked or written.
#[test]
fn a_negated_fit_summary_is_refused_naming_the_field() {
    fn negate(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Number(n) if n.is_f64() => {
                *v = serde_json::json!(-n.as_f64().unwrap());
            }
            serde_json::Value::Array(a) => a.iter_mut().for_each(negate),
            serde_json::Value::Object(o) => o.values_mut().for_each(negate),
            _ => {}
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let fit = dir.path().join("fit");
    std::fs::create_dir_all(fit.join("models")).unwrap();
    let source = fitted().join("fit");
    for entry in std::fs::read_dir(source.join("models")).unwrap() {
        let entry = entry.unwrap();
        std::fs::copy(entry.path(), fit.join("models").join(entry.file_name())).unwrap();
    }
    let mut summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(source.join("summary.json")).unwrap())
            .unwrap();
    negate(&mut summary);
    let reg = dir.path().join("reg");
    let publish = || {
        skincal(&[
            "publish",
            path(&fit),
            "--registry",
            path(&reg),
            "--name",
            "negated",
        ])
    };
    // As edited, the summary's own seal no longer matches.
    std::fs::write(
        fit.join("summary.json"),
        serde_json::to_vec_pretty(&summary).unwrap(),
    )
    .unwrap();
    let o = publish();
    assert_user_error(&o, "re-run `skincal fit`", &reg.join("negated"));
    assert!(stderr(&o).contains("summary.json"), "{}", stderr(&o));
    // Resealed, as a hand editor with skincal's canonical form would: the
    // figures themselves are refused, naming the field.
    std::fs::write(
        fit.join("summary.json"),
        skincal::record_seal::sealed_json(&summary).unwrap(),
    )
    .unwrap();
    let o = publish();
    assert_user_error(&o, "measured_range", &reg.join("negated"));
    assert!(stderr(&o).contains("summary.json"), "{}", stderr(&o));
}
