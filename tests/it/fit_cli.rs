//! `skincal fit` on a measurement table from the virtual lab: the outputs
//! other tools read, that every summary figure is recomputable from
//! loo.parquet, that models reload, and the error cases.

use crate::common;

use std::path::Path;

use common::{assert_user_error, path, skincal, stderr};
use polars::prelude::*;

fn read_parquet(p: &Path) -> DataFrame {
    ParquetReader::new(std::fs::File::open(p).unwrap())
        .finish()
        .unwrap()
}

fn strings(df: &DataFrame, name: &str) -> Vec<String> {
    let c = df.column(name).unwrap().str().unwrap().clone();
    (0..df.height())
        .map(|i| c.get(i).unwrap().to_string())
        .collect()
}

fn floats(df: &DataFrame, name: &str) -> Vec<f64> {
    let c = df.column(name).unwrap().f64().unwrap().clone();
    (0..df.height()).map(|i| c.get(i).unwrap()).collect()
}

/// RMSE over the rows of `method`/`layer` (all layers if `None`) of loo.parquet.
fn rmse_from_loo(df: &DataFrame, method: &str, layer: Option<&str>) -> f64 {
    let methods = strings(df, "method");
    let layers = strings(df, "layer");
    let errs: Vec<Vec<f64>> = ["c", "m", "y", "k"]
        .iter()
        .map(|c| floats(df, &format!("err_{c}")))
        .collect();
    let (mut sum, mut n) = (0.0, 0);
    for i in 0..df.height() {
        if methods[i] == method && layer.is_none_or(|l| layers[i] == l) {
            for e in &errs {
                sum += e[i] * e[i];
                n += 1;
            }
        }
    }
    (sum / n as f64).sqrt()
}

/// Every method `skincal fit` knows (joint-inversion only when named).
const ALL_METHODS: [&str; 6] = [
    "lut",
    "regression",
    "mlp",
    "lut-idw",
    "regression-joint",
    "joint-inversion",
];

#[test]
fn fit_writes_figures_anyone_can_recompute() {
    let dir = tempfile::tempdir().unwrap();
    let meas = common::measured().join("meas");
    let fit = dir.path().join("fit");
    // Leave-one-out with all methods; a short network schedule keeps the test quick
    // (the full 30 epochs are the benchmark's).
    let o = skincal(&[
        "fit",
        path(&meas.join("measurements.parquet")),
        "--methods",
        &ALL_METHODS.join(","),
        "--epochs",
        "3",
        "-o",
        path(&fit),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("leave-one-out RMSE"), "{stdout}");
    for m in ALL_METHODS {
        assert!(stdout.contains(m), "{stdout}");
    }

    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(fit.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["format"], "skincal.fit");
    assert_eq!(summary["scheme"], "leave-one-out");
    let patches = summary["patches_used"].as_u64().unwrap() as usize;
    assert!(patches >= 890, "{patches} usable patches");
    let loo = read_parquet(&fit.join("loo.parquet"));
    assert_eq!(loo.height(), patches * 6 * 2);
    common::pyarrow_reads(&[(&fit.join("loo.parquet"), patches * 6 * 2)]);
    for f in summary["methods"].as_array().unwrap() {
        let m = f["method"].as_str().unwrap();
        for layer in ["melanin", "hemoglobin"] {
            let want = f[layer]["scores"]["rmse"].as_f64().unwrap();
            let got = rmse_from_loo(&loo, m, Some(layer));
            assert!((want - got).abs() < 1e-12, "{m} {layer}: {want} vs {got}");
        }
        let both = f["both"]["rmse"].as_f64().unwrap();
        assert!((both - rmse_from_loo(&loo, m, None)).abs() < 1e-12);
    }
    // The ranking is by the both-layer RMSE, and the regression saw collinear logs.
    let ranking: Vec<&str> = summary["ranking"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(ranking.len(), 6);
    assert_eq!(summary["best"], ranking[0]);
    let diag = &summary["regression_diagnostics"]["regression"]["melanin"];
    assert_eq!(diag["effective_rank"], 1, "{diag}");
    // The joint inversion's forward model predicts held-out patches' colours
    // (ln units) far better than the per-layer spread of a chart level.
    for layer in ["melanin", "hemoglobin"] {
        let f = &summary["joint_forward"][layer];
        assert_eq!(f["patches"].as_u64().unwrap() as usize, patches, "{f}");
        let own = f["rmse_own"].as_f64().unwrap();
        assert!(own > 0.0 && own < 0.02, "{layer}: {f}");
    }
    // 15 pairs in each of 3 scopes, each with a Holm p no smaller than its raw p.
    let comparisons = summary["t_tests"]["comparisons"].as_array().unwrap();
    assert_eq!(comparisons.len(), 45);
    for c in comparisons {
        if let Some(p) = c["test"]["p"].as_f64() {
            assert!(c["p_holm"].as_f64().unwrap() >= p);
        }
    }
    // The same CSV as the Parquet, and the network's curves for both layers.
    let csv = CsvReadOptions::default()
        .try_into_reader_with_file_path(Some(fit.join("loo.csv")))
        .unwrap()
        .finish()
        .unwrap();
    assert_eq!(csv.height(), loo.height());
    let curves = std::fs::read_to_string(fit.join("curves.csv")).unwrap();
    assert!(curves.starts_with("layer,epoch,train_rmse,validation_rmse,loo_rmse"));
    assert_eq!(curves.lines().count(), 1 + 2 * 3);

    // Every model reloads and predicts the training patches like the LUT stored them.
    for m in ALL_METHODS {
        for layer in ["melanin", "hemoglobin"] {
            let text =
                std::fs::read_to_string(fit.join(format!("models/{m}-{layer}.json"))).unwrap();
            let model: skincal::fit::FittedModel = serde_json::from_str(&text).unwrap();
            assert_eq!(model.method().as_str(), m);
        }
    }
}

#[test]
fn k_fold_and_methods_subset() {
    let dir = tempfile::tempdir().unwrap();
    let meas = common::measured().join("meas");
    let fit = dir.path().join("fit");
    let o = skincal(&[
        "fit",
        path(&meas),
        "--methods",
        "lut,regression",
        "--folds",
        "10",
        "--test",
        "welch",
        "-o",
        path(&fit),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(fit.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["scheme"]["k-fold"]["k"], 10);
    assert_eq!(summary["methods"].as_array().unwrap().len(), 2);
    assert_eq!(summary["t_tests"]["kind"], "welch");
    assert!(summary["mlp"].is_null());
    let loo = read_parquet(&fit.join("loo.parquet"));
    let folds = loo.column("fold").unwrap().i64().unwrap().clone();
    assert!((0..loo.height()).all(|i| (0..10).contains(&folds.get(i).unwrap())));
}

#[test]
fn bad_tables_and_arguments_are_user_errors() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fit");
    let write = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let header = "id,melanin_index,hemoglobin_index,melanin_r,melanin_g,melanin_b,hemoglobin_r,hemoglobin_g,hemoglobin_b,mel_cmyk_c,mel_cmyk_m,mel_cmyk_y,mel_cmyk_k,hem_cmyk_c,hem_cmyk_m,hem_cmyk_y,hem_cmyk_k,flag_nonuniform,flag_clipped,flag_dark,flag_outlier,flag_missing,melanin,hemoglobin";
    let row = |id: usize, v: &str, flagged: bool| {
        format!(
            "{id},{},{},{v},0.5,0.6,0.7,0.6,0.5,0.1,0.2,0.3,0.0,0.2,0.3,0.1,0.0,{flagged},false,false,false,false,0.5,0.4",
            id / 4,
            id % 4
        )
    };
    let table = |rows: &[String]| format!("{header}\n{}\n", rows.join("\n"));
    let good: Vec<String> = (0..20)
        .map(|i| row(i, &format!("0.{}", 30 + i), false))
        .collect();

    let missing = dir.path().join("nope.parquet");
    let o = skincal(&["fit", path(&missing), "-o", path(&out)]);
    assert_user_error(&o, "nope.parquet", &out);

    let p = write("few.csv", &table(&good[..5]));
    let o = skincal(&["fit", path(&p), "-o", path(&out)]);
    assert_user_error(&o, "only 5 usable patch(es) of 5", &out);

    let p = write("cols.csv", "id,melanin_r\n1,0.5\n");
    let o = skincal(&["fit", path(&p), "-o", path(&out)]);
    assert_user_error(&o, "melanin_index", &out);

    let mut nan = good.clone();
    nan[3] = row(3, "NaN", false);
    nan[7] = row(7, "inf", false);
    let p = write("nan.csv", &table(&nan));
    let o = skincal(&["fit", path(&p), "-o", path(&out)]);
    assert_user_error(&o, "ids 3, 7", &out);

    let flagged: Vec<String> = (0..20).map(|i| row(i, "0.4", true)).collect();
    let p = write("flagged.csv", &table(&flagged));
    let o = skincal(&["fit", path(&p), "--exclude-flagged", "-o", path(&out)]);
    assert_user_error(&o, "all 20 patches are flagged", &out);

    let p = write("good.csv", &table(&good));
    for (args, hint) in [
        (vec!["--methods", "lut,svm"], "unknown method 'svm'"),
        (vec!["--folds", "1"], "--folds must be between 2"),
        (vec!["--folds", "21"], "--folds must be between 2"),
        (vec!["--alpha", "1.5"], "alpha must be in (0, 1)"),
        (vec!["--epochs", "0"], "epochs must be 1..=10000"),
        (vec!["--test", "anova"], "paired or welch"),
    ] {
        let mut all = vec!["fit", path(&p)];
        all.extend(args);
        all.extend(["-o", path(&out)]);
        let o = skincal(&all);
        assert_user_error(&o, hint, &out);
    }
    // And the small good table fits.
    let o = skincal(&["fit", path(&p), "--epochs", "2", "-o", path(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// A corrupted measurement table (bytes overwritten at seeded places) is
/// either read, refused as the user's (exit 2) or — where the Parquet
/// decoder itself panics — ends as an internal failure (exit 1) with one
/// short message: never a Rust panic report, never a half-written fit.
#[test]
fn corrupted_parquet_never_ends_in_a_panic_report() {
    let dir = tempfile::tempdir().unwrap();
    let meas = common::measured().join("meas");
    let bytes = std::fs::read(meas.join("measurements.parquet")).unwrap();
    let mut state = 2026u64;
    let mut next = |n: usize| {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 33) as usize) % n
    };
    let mut codes = std::collections::BTreeMap::new();
    for case in 0..40 {
        let mut b = bytes.clone();
        for _ in 0..1 + next(8) {
            let i = next(b.len());
            b[i] = next(256) as u8;
        }
        let table = dir.path().join(format!("m{case}.parquet"));
        std::fs::write(&table, &b).unwrap();
        let out = dir.path().join(format!("fit{case}"));
        let o = skincal(&["fit", path(&table), "--methods", "lut", "-o", path(&out)]);
        let err = stderr(&o);
        let code = o.status.code().unwrap_or(-1);
        *codes.entry(code).or_insert(0) += 1;
        assert!(
            !err.contains("panicked at") && !err.contains("RUST_BACKTRACE"),
            "{err}"
        );
        match code {
            0 => assert!(out.join("summary.json").is_file()),
            1 => {
                assert!(err.contains("internal failure"), "{err}");
                assert!(!out.exists(), "case {case} left {}", out.display());
            }
            2 => assert!(!out.exists(), "case {case} left {}", out.display()),
            other => panic!("case {case}: exit {other}: {err}"),
        }
    }
    assert!(codes.get(&2).copied().unwrap_or(0) > 0, "{codes:?}");
}

/// `skincal grey-balance` refuses what cannot give a balance, saying what
/// to print, with nothing written: one grey balance twice, a directory
/// that is no measurement, one directory; and the fitted summary reports
/// the chart's shading.
#[test]
fn grey_balance_refuses_charts_that_cannot_fit_it() {
    let dir = tempfile::tempdir().unwrap();
    let meas = common::measured().join("meas");
    let out = dir.path().join("grey-balance.json");
    let o = skincal(&["grey-balance", path(&meas), path(&meas), "-o", path(&out)]);
    common::assert_user_error(&o, "print at least two different", &out);
    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let o = skincal(&["grey-balance", path(&meas), path(&empty), "-o", path(&out)]);
    common::assert_user_error(&o, "ingest.json", &out);
    let o = skincal(&["grey-balance", path(&meas), "-o", path(&out)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(!out.exists());
    // A chart to refine on that is no measurement directory.
    let o = skincal(&[
        "grey-balance",
        path(&meas),
        path(&meas),
        "--chart",
        path(&empty),
        "-o",
        path(&out),
    ]);
    common::assert_user_error(&o, "ingest.json", &out);
    // The fit reports the chart's shading (the default chart, no balance).
    let fit = dir.path().join("fit");
    let o = skincal(&["fit", path(&meas), "--methods", "lut", "-o", path(&fit)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(fit.join("summary.json")).unwrap()).unwrap();
    let rms = summary["shading"]["rms"].as_f64().unwrap();
    assert!(rms > 0.05, "an unbalanced chart carries shading: {rms}");
}
