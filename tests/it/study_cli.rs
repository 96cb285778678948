//! `skincal study clear` and `skincal evaluate`: the samples, the rating
//! sheet, the virtual lab's objective measures, the evaluation of filled
//! sheets, and sheets with mistakes refused with their lines named.

use crate::common;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use common::{assert_user_error, path, skincal, stderr};
use serde_json::Value;

/// A published calibration, a synthetic skin photo and a small study of
/// them (n2, n3 in {2, 6}, with the virtual lab), shared by the tests.
fn studied() -> &'static Path {
    static CELL: OnceLock<PathBuf> = OnceLock::new();
    common::fixture(&CELL, "studied", |d| {
        let run = |args: &[&str]| {
            let o = skincal(args);
            assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        };
        let meas = common::measured().join("meas");
        let (fit, reg, skin) = (d.join("fit"), d.join("reg"), d.join("skin"));
        run(&[
            "fit",
            path(&meas),
            "--methods",
            "lut,regression",
            "-o",
            path(&fit),
        ]);
        run(&[
            "publish",
            path(&fit),
            "--registry",
            path(&reg),
            "--name",
            "lab",
        ]);
        run(&["simulate", "skin", "--size", "160x120", "-o", path(&skin)]);
        run(&[
            "study",
            "clear",
            "--calibration",
            "lab",
            "--registry",
            path(&reg),
            "--photo",
            path(&skin.join("skin.tiff")),
            "--white",
            path(&skin.join("white.tiff")),
            "--dark",
            path(&skin.join("dark.tiff")),
            "--n2",
            "2,6",
            "--n3",
            "2,6",
            "--width-mm",
            "20",
            "--virtual-lab",
            "-o",
            path(&d.join("study")),
        ]);
    })
}

fn study() -> Value {
    let text = std::fs::read_to_string(studied().join("study/study.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

#[test]
fn study_writes_a_job_per_sample_and_the_rating_sheet() {
    let s = study();
    let ids: Vec<&str> = s["samples"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x["id"].as_str().unwrap())
        .collect();
    assert_eq!(
        ids,
        [
            "n2-2-n3-2",
            "n2-2-n3-6",
            "n2-6-n3-2",
            "n2-6-n3-6",
            "single-clear",
            "conventional"
        ]
    );
    for sample in s["samples"].as_array().unwrap() {
        let dir = studied()
            .join("study")
            .join(sample["dir"].as_str().unwrap());
        let manifest: Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap())
                .unwrap();
        let stack = &manifest["stack"]["spec"];
        assert_eq!(stack["n2"], sample["stack"]["n2"], "{dir:?}");
        assert_eq!(stack["n3"], sample["stack"]["n3"], "{dir:?}");
        let two_layer = sample["kind"] == "two-layer";
        assert_eq!(dir.join("edge/manifest.json").is_file(), two_layer);
    }
    let sheet = std::fs::read_to_string(studied().join("study/ratings-template.csv")).unwrap();
    let lines: Vec<&str> = sheet.lines().collect();
    assert_eq!(lines.len(), 1 + 9 * ids.len(), "nine subjects by default");
    let header: Vec<&str> = lines[0].split(',').collect();
    assert_eq!(&header[..2], ["subject", "sample"]);
    assert_eq!(header.len(), 2 + 13, "the 13 adjective pairs of Table 2");
    assert_eq!(header[2], "rough_smooth: Rough – Smooth");
    assert_eq!(
        header[14],
        "artificial_natural: Artificial – Natural (orients skin-ness)"
    );
}

#[test]
fn the_virtual_lab_measures_every_sample() {
    let s = study();
    let objective = s["objective"].as_array().unwrap();
    assert_eq!(objective.len(), 6);
    for m in objective {
        let maps = &m["closed_loop"]["maps"];
        for pigment in ["melanin", "hemoglobin"] {
            let rmse = maps[pigment]["rmse_percent_of_range"].as_f64().unwrap();
            assert!(rmse.is_finite() && rmse > 0.0, "{m}");
        }
    }
    let spread = |i: usize| objective[i]["edge_spread"]["width"].as_f64().unwrap();
    // The virtual printer spreads light sideways in the clear layers between
    // the pigment layers (n2) and under the hemoglobin layer (n3): the edge
    // widens with either, most with both, least with single clear layers.
    let (n2_2_n3_2, n2_2_n3_6, n2_6_n3_2, n2_6_n3_6, single) =
        (spread(0), spread(1), spread(2), spread(3), spread(4));
    assert!(n2_6_n3_2 > n2_2_n3_2, "n2: {objective:?}");
    assert!(n2_2_n3_6 > n2_2_n3_2, "n3: {objective:?}");
    assert!(n2_6_n3_6 > n2_6_n3_2.max(n2_2_n3_6), "{objective:?}");
    assert!(n2_2_n3_2 > single && single > 0.0 && n2_6_n3_6 < 1.0);
    assert!(objective[5]["edge_spread"].is_null(), "no hemoglobin layer");
}

/// The template filled in by `subjects` subjects: eight of Table 2's pairs
/// follow a latent skin-ness per sample (`latent`; the most variance, so the
/// first factor), the other five a second latent, with a deterministic jitter.
fn filled_sheet(subjects: usize, latent: &[f64]) -> String {
    let template = std::fs::read_to_string(studied().join("study/ratings-template.csv")).unwrap();
    fill(&template, subjects, latent, &SKIN_PAIRS)
}

/// Table 2's pairs that [`filled_sheet`] drives with the skin-ness latent.
const SKIN_PAIRS: [&str; 8] = [
    "artificial_natural",
    "not_transparent_transparent",
    "nonelastic_elastic",
    "dry_wet",
    "hard_soft",
    "rough_smooth",
    "mat_glossy",
    "heavy_light",
];

/// A template's header with rows for `subjects` subjects: pairs whose id is
/// in `skin` follow `latent`, the others a second latent.
fn fill(template: &str, subjects: usize, latent: &[f64], skin: &[&str]) -> String {
    let mut lines = template.lines();
    let header = lines.next().unwrap();
    let pairs: Vec<&str> = header
        .split(',')
        .skip(2)
        .map(|h| h.split(':').next().unwrap())
        .collect();
    let samples: Vec<String> = lines
        .filter(|l| l.starts_with("S1,"))
        .map(|l| l.split(',').nth(1).unwrap().to_string())
        .collect();
    let mut out = format!("{header}\n");
    let mut state = 12345u64;
    let mut jitter = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 33) as f64 / (1u64 << 31) as f64 - 0.5) * 1.6
    };
    for u in 0..subjects {
        for (s, sample) in samples.iter().enumerate() {
            let other = [1.0, -1.5, 0.5, -0.2, 0.8, -1.0][s];
            let scores: Vec<String> = pairs
                .iter()
                .map(|p| {
                    let base = if skin.contains(p) { latent[s] } else { other };
                    ((base + jitter()).round().clamp(-5.0, 5.0) as i32).to_string()
                })
                .collect();
            out.push_str(&format!("S{},{sample},{}\n", u + 1, scores.join(",")));
        }
    }
    out
}

#[test]
fn evaluate_finds_skin_ness_and_ranks_the_samples() {
    let dir = tempfile::tempdir().unwrap();
    let sheet = dir.path().join("ratings.csv");
    std::fs::write(&sheet, filled_sheet(8, &[1.0, 2.0, 3.0, 4.0, -1.0, -3.0])).unwrap();
    let out = dir.path().join("eval");
    let study_json = studied().join("study/study.json");
    let o = skincal(&[
        "evaluate",
        path(&sheet),
        "--study",
        path(&study_json),
        "-o",
        path(&out),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("evaluation.json")).unwrap())
            .unwrap();
    assert_eq!(e["format"], "skincal.evaluation");
    assert!(e["skin_ness_factor"].is_u64(), "{}", e["factor_names"]);
    let mut ranked: Vec<(u64, String)> = e["sample_results"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            (
                r["rank"].as_u64().unwrap(),
                r["sample"].as_str().unwrap().to_string(),
            )
        })
        .collect();
    ranked.sort();
    let order: Vec<&str> = ranked.iter().map(|r| r.1.as_str()).collect();
    assert_eq!(
        order,
        [
            "n2-6-n3-6",
            "n2-6-n3-2",
            "n2-2-n3-6",
            "n2-2-n3-2",
            "single-clear",
            "conventional"
        ]
    );
    let csv = std::fs::read_to_string(out.join("samples.csv")).unwrap();
    assert_eq!(csv.lines().count(), 7);
    assert!(csv.starts_with("sample,value,rank,"));
    let html = std::fs::read_to_string(out.join("evaluation.html")).unwrap();
    for id in [
        "loadings-table",
        "contribution-table",
        "values-table",
        "comparisons-table",
    ] {
        assert!(html.contains(&format!("<table id=\"{id}\">")), "{id}");
    }
    assert!(out.join("values.svg").is_file());
}

#[test]
fn sheets_with_mistakes_are_refused_with_their_lines() {
    let dir = tempfile::tempdir().unwrap();
    let study_json = studied().join("study/study.json");
    let good = filled_sheet(3, &[1.0, 2.0, 0.5, 1.5, 0.0, -1.0]);
    let header = good.lines().next().unwrap().to_string();
    let mut rows: Vec<String> = good.lines().skip(1).map(String::from).collect();
    let check = |name: &str, text: String, hint: &str| {
        let sheet = dir.path().join(format!("{name}.csv"));
        std::fs::write(&sheet, text).unwrap();
        let out = dir.path().join(format!("{name}-out"));
        let o = skincal(&[
            "evaluate",
            path(&sheet),
            "--study",
            path(&study_json),
            "-o",
            path(&out),
        ]);
        assert_user_error(&o, hint, &out);
    };
    // Line 3 (the second data row): a score off the scale.
    let mut off = rows.clone();
    let mut cells: Vec<&str> = off[1].split(',').collect();
    cells[2] = "7";
    off[1] = cells.join(",");
    check(
        "off-scale",
        format!("{header}\n{}\n", off.join("\n")),
        "line 3 (`rough_smooth: Rough – Smooth` = \"7\")",
    );
    // An unknown sample.
    let mut unknown = rows.clone();
    unknown[0] = unknown[0].replacen("n2-2-n3-2", "n2-9-n3-9", 1);
    check(
        "unknown",
        format!("{header}\n{}\n", unknown.join("\n")),
        "n2-9-n3-9",
    );
    // A missing row: subject S3 did not rate the conventional sample.
    rows.pop();
    check(
        "missing",
        format!("{header}\n{}\n", rows.join("\n")),
        "conventional",
    );
}

#[test]
fn study_refuses_bad_input_without_output() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("study");
    let reg = studied().join("reg");
    let skin = studied().join("skin/skin.tiff");
    let missing = dir.path().join("none.tiff");
    let study = |calibration: &str, image: &Path, extra: &[&str]| {
        let mut args = vec![
            "study",
            "clear",
            "--calibration",
            calibration,
            "--registry",
            path(&reg),
            "--photo",
            path(image),
            "-o",
            path(&out),
        ];
        args.extend_from_slice(extra);
        skincal(&args)
    };
    let base = |extra: &[&str]| study("lab", &skin, extra);
    assert_user_error(&base(&["--n2", "2,99"]), "0..50", &out);
    assert_user_error(&base(&["--width-mm", "0"]), "--width-mm", &out);
    assert_user_error(
        &study("nobody", &skin, &[]),
        "no calibration named 'nobody'",
        &out,
    );
    assert_user_error(&study("lab", &missing, &[]), "none.tiff", &out);
}

#[test]
fn a_labs_own_pairs_go_through_the_sheet_to_the_evaluation_without_flags() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    let standin = repo.join("patches/pairs-standin.toml");
    let out = d.join("study");
    let o = study_clear(
        &out,
        &[
            "--n2",
            "2,6",
            "--n3",
            "2,6",
            "--width-mm",
            "10",
            "--pairs",
            path(&standin),
            "--subjects",
            "4",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("holds models for clear stack(s) 1,2,4 only: 5 of the samples"),
        "{}",
        stderr(&o)
    );
    let template = std::fs::read_to_string(out.join("ratings-template.csv")).unwrap();
    assert_eq!(template.lines().count(), 1 + 4 * 6);
    assert!(template.starts_with(
        "subject,sample,not_skin_like_skin_like: not skin-like – skin-like (orients skin-ness),"
    ));
    let skin = [
        "not_skin_like_skin_like",
        "artificial_natural",
        "opaque_translucent",
        "flat_deep",
        "unhealthy_healthy",
        "dry_moist",
        "hard_soft",
        "rough_smooth",
    ];
    let sheet = d.join("ratings.csv");
    let latent = [1.0, 2.0, 3.0, 4.0, -1.0, -3.0];
    std::fs::write(&sheet, fill(&template, 8, &latent, &skin)).unwrap();
    // No --pairs, no --study: the sheet says which pairs it has.
    let eval = d.join("eval");
    let o = skincal(&["evaluate", path(&sheet), "-o", path(&eval)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e: Value =
        serde_json::from_str(&std::fs::read_to_string(eval.join("evaluation.json")).unwrap())
            .unwrap();
    let pairs: Vec<&str> = e["pairs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["id"].as_str().unwrap())
        .collect();
    assert_eq!(pairs.len(), 13);
    assert_eq!(pairs[0], "not_skin_like_skin_like");
    assert_eq!(e["skin_ness_factor"], 0);
    let first = e["factor_solution"]["loadings"][0][0].as_f64().unwrap();
    assert!(first > 0.5, "the orienting pair loads positively: {first}");
    // Table 3 in the paper's layout, from the sample ids.
    let table3 = std::fs::read_to_string(eval.join("table3.csv")).unwrap();
    let rows: Vec<&str> = table3.lines().collect();
    assert_eq!(rows.len(), 1 + 4, "{table3}");
    assert!(rows[0].starts_with(
        "Sample No.,Number of 2nd Clear Layers,Number of 3rd Clear Layers,Evaluation Value"
    ));
    assert!(
        rows[1].starts_with("1,2,2,") && rows[4].starts_with("4,6,6,"),
        "{table3}"
    );
    // The paper's Table 3 value of n2 = 2, n3 = 2 beside ours.
    assert!(rows[1].ends_with(",0.9428"), "{table3}");
    let printed = String::from_utf8_lossy(&o.stdout);
    assert!(printed.contains("the paper: -2.37 vs +0.06"), "{printed}");
    assert!(
        printed.contains("sample means, eigenvalues of the correlation matrix"),
        "{printed}"
    );
}

#[test]
fn bad_pairs_files_and_sheets_are_refused_naming_the_problem() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let pair = |id: &str, orient: bool| {
        format!(
            "[[pair]]\nid = \"{id}\"\nleft = \"a\"\nright = \"b\"\n{}",
            if orient { "skin_ness = true\n" } else { "" }
        )
    };
    let duplicate = d.join("duplicate.toml");
    std::fs::write(&duplicate, pair("x_y", true) + &pair("x_y", false)).unwrap();
    let unoriented = d.join("unoriented.toml");
    std::fs::write(&unoriented, pair("x_y", false) + &pair("u_v", false)).unwrap();
    let sheet = d.join("ratings.csv");
    std::fs::write(&sheet, filled_sheet(3, &[1.0, 2.0, 0.5, 1.5, 0.0, -1.0])).unwrap();
    let out = d.join("eval");
    let evaluate = |extra: &[&str]| {
        let mut args = vec!["evaluate", path(&sheet), "-o", path(&out)];
        args.extend_from_slice(extra);
        skincal(&args)
    };
    assert_user_error(
        &evaluate(&["--pairs", path(&duplicate)]),
        "[[pair]] 2 repeats the id \"x_y\" of [[pair]] 1",
        &out,
    );
    assert_user_error(
        &evaluate(&["--pairs", path(&unoriented)]),
        "set `skin_ness = true` on one pair",
        &out,
    );
    // A long-form sheet naming a pair the sheet does not have.
    let long = d.join("long.csv");
    std::fs::write(
        &long,
        "subject,sample,pair,score\nS1,a,rough_smooth,1\nS1,a,no_such_pair,2\n",
    )
    .unwrap();
    let o = skincal(&["evaluate", path(&long), "-o", path(&out)]);
    assert_user_error(&o, "line 3", &out);
    assert_user_error(&o, "no_such_pair", &out);
    // study clear refuses the same pairs file before writing anything.
    let study_out = d.join("study");
    let o = study_clear(&study_out, &["--pairs", path(&unoriented)]);
    assert_user_error(&o, "skin_ness", &study_out);
}

/// `skincal study clear` of the shared calibration and skin into `out`.
fn study_clear(out: &Path, extra: &[&str]) -> std::process::Output {
    let (reg, skin) = (studied().join("reg"), studied().join("skin/skin.tiff"));
    let mut args = vec![
        "study",
        "clear",
        "--calibration",
        "lab",
        "--registry",
        path(&reg),
        "--image", // the old spelling, kept for one release
        path(&skin),
        "-o",
        path(out),
    ];
    args.extend_from_slice(extra);
    skincal(&args)
}
