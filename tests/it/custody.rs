//! The chain of custody: `ingest` and `fit` seal every file they write by
//! its SHA-256 in `ingest.json` / `summary.json`; `fit`, `grey-balance`,
//! `report` and `publish` check what they read against those seals, refuse
//! a changed file (exit 2, naming it) unless `--accept-modified` names it,
//! and record what they accepted.

use crate::calibration_cli::fitted;
use crate::common;

use std::path::{Path, PathBuf};

use common::{path, skincal, stderr};
use skincal::calibration::Calibration;

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn sha(p: &Path) -> String {
    skincal::io::sha256_file(p).unwrap()
}

/// The `outputs` entry `name` of a record (ingest.json or summary.json).
fn sealed(record: &serde_json::Value, name: &str) -> String {
    record["outputs"]
        .as_array()
        .expect("outputs")
        .iter()
        .find(|o| o["path"] == name)
        .unwrap_or_else(|| panic!("{name} is not sealed in {record}"))["sha256"]
        .as_str()
        .unwrap()
        .to_string()
}

/// A copy of the shared measurement directory's tables and ingest.json.
fn copy_meas(dir: &Path) -> PathBuf {
    let from = common::measured().join("meas");
    let to = dir.join("meas");
    std::fs::create_dir_all(&to).unwrap();
    for name in ["measurements.parquet", "measurements.csv", "ingest.json"] {
        std::fs::copy(from.join(name), to.join(name)).unwrap();
    }
    to
}

/// A copy of a fit directory (its files and models/).
fn copy_fit(from: &Path, to: &Path) {
    std::fs::create_dir_all(to.join("models")).unwrap();
    for sub in ["", "models"] {
        for e in std::fs::read_dir(from.join(sub)).unwrap() {
            let e = e.unwrap();
            if e.file_type().unwrap().is_file() {
                std::fs::copy(e.path(), to.join(sub).join(e.file_name())).unwrap();
            }
        }
    }
}

fn flip_byte(p: &Path, at: usize) {
    let mut b = std::fs::read(p).unwrap();
    let i = at % b.len();
    b[i] ^= 0x5a;
    std::fs::write(p, b).unwrap();
}

fn fit(table: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["fit", path(table), "--methods", "lut"];
    args.extend_from_slice(extra);
    args.extend(["-o", path(out)]);
    skincal(&args)
}

#[test]
fn ingest_and_fit_seal_every_file_they_write() {
    let meas = common::measured().join("meas");
    let record = json(&meas.join("ingest.json"));
    for name in [
        "measurements.parquet",
        "measurements.csv",
        "measurements.ti3",
        "measurements-melanin.ti3",
        "measurements-hemoglobin.ti3",
        "overlay.png",
    ] {
        assert_eq!(sealed(&record, name), sha(&meas.join(name)), "{name}");
    }
    let fit = fitted().join("fit");
    let summary = json(&fit.join("summary.json"));
    let mut files = vec!["loo.parquet", "loo.csv", "curves.csv"];
    let models: Vec<String> = ["lut", "regression", "mlp"]
        .iter()
        .flat_map(|m| ["melanin", "hemoglobin"].map(|l| format!("models/{m}-{l}.json")))
        .collect();
    files.extend(models.iter().map(String::as_str));
    for name in &files {
        assert_eq!(sealed(&summary, name), sha(&fit.join(name)), "{name}");
    }
    assert_eq!(summary["outputs"].as_array().unwrap().len(), files.len());
    // The fit records the table it read by the seal ingest gave it.
    assert_eq!(
        summary["inputs"]["measurements"]["sha256"],
        sealed(&record, "measurements.parquet").as_str()
    );
    assert!(summary.get("accepted_modified").is_none(), "{summary}");
}

#[test]
fn a_changed_measurement_table_is_refused_unless_accepted() {
    let dir = common::scratch();
    let meas = copy_meas(dir.path());
    let table = meas.join("measurements.parquet");
    // The clean copy fits (its seal holds wherever the directory goes).
    let clean = dir.path().join("fit-clean");
    let o = fit(&table, &clean, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("custody"), "{}", stderr(&o));

    // One flipped byte anywhere: refused by name before it is decoded.
    let len = std::fs::metadata(&table).unwrap().len() as usize;
    for at in [0, len / 3, len / 2, len - 1] {
        std::fs::copy(common::measured().join("meas/measurements.parquet"), &table).unwrap();
        flip_byte(&table, at);
        let out = dir.path().join("fit-flipped");
        let o = fit(&table, &out, &[]);
        common::assert_user_error(
            &o,
            "measurements.parquet has changed since `skincal ingest`",
            &out,
        );
        let err = stderr(&o);
        assert!(err.contains("ingest.json records"), "{err}");
        assert!(err.contains("--accept-modified"), "{err}");
    }
    // The report of the clean fit reads the (now changed) table it recorded: refused too.
    let html = dir.path().join("report.html");
    let o = skincal(&["report", path(&clean), "-o", path(&html)]);
    common::assert_user_error(&o, "measurements.parquet has changed since", &html);
    // grey-balance reads the directory's table: refused, naming it.
    let grey = dir.path().join("grey-balance.json");
    let shared = common::measured().join("meas");
    let o = skincal(&[
        "grey-balance",
        path(&meas),
        path(&shared),
        "-o",
        path(&grey),
    ]);
    common::assert_user_error(&o, "measurements.parquet has changed since", &grey);

    // A table changed on purpose (one digit of a measured value in the
    // CSV): refused, then fitted when accepted, and recorded.
    let csv = meas.join("measurements.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let col = lines[0].split(',').position(|c| c == "melanin").unwrap();
    let mut fields: Vec<String> = lines[1].split(',').map(String::from).collect();
    let last = fields[col].pop().unwrap();
    fields[col].push(if last == '7' { '3' } else { '7' });
    lines[1] = fields.join(",");
    std::fs::write(&csv, lines.join("\n") + "\n").unwrap();
    let edited = std::fs::read(&csv).unwrap();
    let out = dir.path().join("fit-edited");
    let o = fit(&csv, &out, &[]);
    common::assert_user_error(&o, "measurements.csv has changed since", &out);
    let o = fit(&csv, &out, &["--accept-modified", path(&csv)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("used as modified"), "{}", stderr(&o));
    let summary = json(&out.join("summary.json"));
    let accepted = &summary["accepted_modified"][0];
    assert_eq!(accepted["file"], path(&csv));
    assert_eq!(
        accepted["sha256"],
        skincal::io::sha256_hex(&edited).as_str()
    );
    assert_eq!(
        accepted["recorded_sha256"],
        sealed(&json(&meas.join("ingest.json")), "measurements.csv").as_str()
    );
    assert_eq!(accepted["accepted_by"], "fit");
    assert_eq!(
        summary["inputs"]["measurements"]["sha256"],
        accepted["sha256"]
    );
    // ... and the calibration published from that fit carries it.
    let reg = dir.path().join("reg");
    let o = skincal(&[
        "publish",
        path(&out),
        "--registry",
        path(&reg),
        "--name",
        "edited",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let cal = Calibration::load(&reg.join("edited/v0001.json")).unwrap();
    assert_eq!(cal.accepted_modified.len(), 1);
    assert_eq!(cal.accepted_modified[0].accepted_by, "fit");
    assert_eq!(
        cal.provenance["measurements"].sha256,
        accepted["sha256"].as_str().unwrap()
    );

    // An --accept-modified file the fit does not read is refused.
    std::fs::copy(shared.join("measurements.parquet"), &table).unwrap();
    let out = dir.path().join("fit-typo");
    let o = fit(
        &meas.join("measurements.parquet"),
        &out,
        &["--accept-modified", path(&csv)],
    );
    common::assert_user_error(&o, "reads no such sealed file", &out);
}

#[test]
fn a_table_without_ingest_json_still_fits_with_a_warning() {
    let dir = common::scratch();
    let table = dir.path().join("other-tool.parquet");
    std::fs::copy(common::measured().join("meas/measurements.parquet"), &table).unwrap();
    let out = dir.path().join("fit");
    let o = fit(&table, &out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("no ingest.json beside it"), "{err}");
    assert!(err.contains("custody cannot be checked"), "{err}");
}

#[test]
fn a_changed_model_file_is_not_published_unless_accepted() {
    let dir = common::scratch();
    let reg = dir.path().join("reg");
    let publish = |fit: &Path, name: &str, extra: &[&str]| {
        let mut args = vec![
            "publish",
            path(fit),
            "--registry",
            path(&reg),
            "--name",
            name,
            "--method",
            "lut",
        ];
        args.extend_from_slice(extra);
        skincal(&args)
    };
    // The clean fit publishes; the file names the table its models came from.
    let shared = fitted().join("fit");
    let o = publish(&shared, "clean", &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let file = reg.join("clean/v0001.json");
    let cal = Calibration::load(&file).unwrap();
    assert!(cal.accepted_modified.is_empty());
    assert!(
        !std::fs::read_to_string(&file)
            .unwrap()
            .contains("accepted_modified")
    );
    let meas = common::measured().join("meas");
    let record = json(&meas.join("ingest.json"));
    assert_eq!(
        cal.provenance["measurements"].sha256,
        sealed(&record, "measurements.parquet")
    );
    assert_eq!(
        cal.provenance["ingest"].sha256,
        sha(&meas.join("ingest.json"))
    );
    let o = skincal(&["calibrations", "--registry", path(&reg), "show", "clean"]);
    let shown = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        shown.contains(&cal.provenance["measurements"].sha256),
        "{shown}"
    );

    // Every float of one model scaled by 1000: refused by name.
    let fit = dir.path().join("fit");
    copy_fit(&shared, &fit);
    let model = fit.join("models/regression-melanin.json");
    fn scale(v: &mut serde_json::Value) {
        if v.is_f64() {
            *v = serde_json::json!(v.as_f64().unwrap() * 1000.0);
            return;
        }
        match v {
            serde_json::Value::Array(a) => a.iter_mut().for_each(scale),
            serde_json::Value::Object(o) => o.values_mut().for_each(scale),
            _ => {}
        }
    }
    let mut v = json(&model);
    scale(&mut v);
    std::fs::write(&model, serde_json::to_vec(&v).unwrap()).unwrap();
    let o = publish(&fit, "scaled", &[]);
    common::assert_user_error(
        &o,
        "regression-melanin.json has changed since `skincal fit` wrote it",
        &reg.join("scaled"),
    );
    assert!(
        stderr(&o).contains("summary.json records"),
        "{}",
        stderr(&o)
    );
    // Accepted on purpose: published and recorded.
    let o = publish(&fit, "scaled", &["--accept-modified", path(&model)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let cal = Calibration::load(&reg.join("scaled/v0001.json")).unwrap();
    assert_eq!(cal.accepted_modified.len(), 1);
    let a = &cal.accepted_modified[0];
    assert_eq!(a.file, path(&model));
    assert_eq!(a.sha256, sha(&model));
    assert_eq!(a.accepted_by, "publish");
    let o = skincal(&["calibrations", "--registry", path(&reg), "show", "scaled"]);
    let shown = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(shown.contains("accepted modified"), "{shown}");
    let o = skincal(&["verify", path(&reg)]);
    assert!(o.status.success(), "{}", stderr(&o));

    // A summary that seals nothing (an older fit): publish seals only what
    // the fit sealed, so it is refused.
    copy_fit(&shared, &fit);
    let summary_path = fit.join("summary.json");
    let mut summary = json(&summary_path);
    summary.as_object_mut().unwrap().remove("outputs");
    std::fs::write(
        &summary_path,
        skincal::record_seal::sealed_json(&summary).unwrap(),
    )
    .unwrap();
    let o = publish(&fit, "unsealed", &[]);
    common::assert_user_error(&o, "records no SHA-256", &reg.join("unsealed"));
}

/// Changes the first digit after `key` in the text of `p` (the file still
/// parses; one number differs).
fn change_digit_after(p: &Path, key: &str) {
    let mut text = std::fs::read_to_string(p).unwrap();
    let from = text
        .find(key)
        .unwrap_or_else(|| panic!("{key} in {}", p.display()));
    let (i, d) = text[from..]
        .char_indices()
        .find(|(_, c)| c.is_ascii_digit())
        .map(|(i, c)| (from + i, c))
        .unwrap();
    let other = char::from(b'0' + (d as u8 - b'0' + 1) % 10);
    text.replace_range(i..i + 1, &other.to_string());
    std::fs::write(p, text).unwrap();
}

#[test]
fn a_changed_stage_record_is_refused_by_its_own_seal() {
    let dir = common::scratch();
    // ingest.json with one basis number changed: fit refuses it.
    let meas = copy_meas(dir.path());
    change_digit_after(&meas.join("ingest.json"), "\"basis\"");
    let out = dir.path().join("fit");
    let o = fit(&meas.join("measurements.parquet"), &out, &[]);
    common::assert_user_error(&o, "re-run `skincal ingest`", &out);
    assert!(stderr(&o).contains("ingest.json"), "{}", stderr(&o));
    // summary.json with one measured range changed: publish refuses it.
    let fit_dir = dir.path().join("fit-copy");
    copy_fit(&fitted().join("fit"), &fit_dir);
    change_digit_after(&fit_dir.join("summary.json"), "\"measured_range\"");
    let reg = dir.path().join("reg");
    let o = skincal(&[
        "publish",
        path(&fit_dir),
        "--registry",
        path(&reg),
        "--name",
        "edited",
    ]);
    common::assert_user_error(&o, "re-run `skincal fit`", &reg.join("edited"));
}
