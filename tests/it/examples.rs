//! The programs in `examples/` run against files the CLI made: a measured
//! chart, its fit and a published calibration. `cargo test` builds the
//! examples before it runs the tests.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{path, skincal, stderr};

/// `target/<profile>/examples/<name>`, beside the skincal binary.
fn example(name: &str) -> PathBuf {
    let bin = Path::new(env!("CARGO_BIN_EXE_skincal"));
    let exe = bin.with_file_name("examples").join(name);
    assert!(
        exe.is_file(),
        "{} is not built: run the whole suite (`cargo test` builds the examples)",
        exe.display()
    );
    exe
}

#[test]
fn the_examples_read_a_measurement_table_and_a_published_calibration() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let meas = common::measured().join("meas");
    let o = skincal(&[
        "fit",
        path(&meas),
        "--methods",
        "lut,regression",
        "-o",
        path(&d.join("fit")),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let registry = d.join("registry");
    let o = skincal(&[
        "publish",
        path(&d.join("fit")),
        "--registry",
        path(&registry),
        "--name",
        "example-skin",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));

    let o = Command::new(example("read_measurements"))
        .arg(meas.join("measurements.parquet"))
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.contains("900 patches"), "{out}");
    // 30 designed melanin levels, each a row of the summary.
    let rows = out
        .lines()
        .skip_while(|l| !l.starts_with("design c_m"))
        .skip(1);
    assert_eq!(rows.count(), 30, "{out}");

    let o = Command::new(example("load_calibration"))
        .args([path(&registry), "example-skin@1", "0.62", "0.45", "0.38"])
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.contains("example-skin@1"), "{out}");
    for layer in ["melanin layer CMYK", "hemoglobin layer CMYK"] {
        let line = out.lines().find(|l| l.starts_with(layer)).expect(layer);
        let values: Vec<f64> = line
            .split_whitespace()
            .filter_map(|w| w.parse().ok())
            .collect();
        assert_eq!(values.len(), 4, "{line}");
        assert!(values.iter().all(|v| (0.0..=1.0).contains(v)), "{line}");
    }
    // A calibration that is not there is refused with exit 2.
    let o = Command::new(example("load_calibration"))
        .args([path(&registry), "no-such@1"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
}
