//! `skincal refine` refuses, with exit code 2 and nothing published, every
//! comparison that does not match its calibration or cannot be trusted.
//! (Refinements that succeed are the demo's: `cli.rs` checks its two.)

use crate::common;

use std::path::{Path, PathBuf};

use common::{path, skincal, stderr};
use skincal::calibration::registry::versions;

/// A 30 mm mockup of a 200 × 150 skin printed with `cal@1` (the shared
/// fitted chart) in `dir/reg`, photographed into `dir/photo` and compared
/// into `dir/cmp`. Returns the registry.
fn compared_mockup(dir: &Path) -> PathBuf {
    let reg = dir.join("reg");
    publish(&reg);
    let skin = dir.join("skin");
    let o = skincal(&[
        "simulate",
        "skin",
        "--size",
        "200x150",
        "--seed",
        "4",
        "-o",
        path(&skin),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    render(dir, &reg, "cal@1", "job");
    photograph(dir, "job", "photo", &[]);
    compare(dir, "job", "photo", "cmp", &[]);
    reg
}

/// Publishes the shared fitted chart as the next version of `cal` in `reg`.
fn publish(reg: &Path) {
    let fit = crate::calibration_cli::fitted().join("fit");
    let o = skincal(&[
        "publish",
        path(&fit),
        "--registry",
        path(reg),
        "--name",
        "cal",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// `render` of `dir/skin` with `calibration` into `dir/{out}`.
fn render(dir: &Path, reg: &Path, calibration: &str, out: &str) {
    let skin = dir.join("skin");
    let o = skincal(&[
        "render",
        path(&skin.join("skin.tiff")),
        "--white",
        path(&skin.join("white.tiff")),
        "--dark",
        path(&skin.join("dark.tiff")),
        "--calibration",
        calibration,
        "--registry",
        path(reg),
        "--width-mm",
        "30",
        "-o",
        path(&dir.join(out)),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}

fn photograph(dir: &Path, job: &str, out: &str, extra: &[&str]) {
    let mut args = vec!["simulate", "print-photo", "--target"];
    let manifest = dir.join(job).join("manifest.json");
    let photo = dir.join(out);
    args.extend([
        path(&manifest),
        "--camera-size",
        "1200x900",
        "--seed",
        "3",
        "--rotation",
        "2",
    ]);
    args.extend_from_slice(extra);
    args.extend(["-o", path(&photo)]);
    let o = skincal(&args);
    assert!(o.status.success(), "{}", stderr(&o));
}

fn compare(dir: &Path, job: &str, photo: &str, out: &str, extra: &[&str]) {
    let photo = dir.join(photo);
    let [image, white, dark] = ["chart.tiff", "white.tiff", "dark.tiff"].map(|f| photo.join(f));
    let manifest = dir.join(job).join("manifest.json");
    let out = dir.join(out);
    let mut args = vec![
        "compare",
        "--job",
        path(&manifest),
        "--photo",
        path(&image),
        "--white",
        path(&white),
        "--dark",
        path(&dark),
        "-o",
        path(&out),
    ];
    args.extend_from_slice(extra);
    let o = skincal(&args);
    assert!(o.status.success(), "{}", stderr(&o));
}

fn refine(cmp: &Path, reg: &Path, calibration: &str) -> std::process::Output {
    skincal(&[
        "refine",
        path(cmp),
        "--calibration",
        calibration,
        "--registry",
        path(reg),
    ])
}

/// Exit code 2 naming `hint`, and the registry still holds `held`.
fn refused(o: &std::process::Output, hint: &str, reg: &Path, held: &[u32]) {
    assert_eq!(o.status.code(), Some(2), "{}", stderr(o));
    assert!(
        stderr(o).contains(hint),
        "expected '{hint}' in: {}",
        stderr(o)
    );
    assert_eq!(versions(&reg.join("cal")).unwrap(), held);
}

#[test]
fn what_does_not_match_is_refused_and_nothing_is_published() {
    let dir = common::scratch();
    let d = dir.path();
    let reg = compared_mockup(d);
    let cmp = d.join("cmp");
    // A skin beyond the calibrated range (the shared small chart's levels
    // stop below this skin's hemoglobin): no pixel to measure the print's
    // response on, and the fix named.
    refused(&refine(&cmp, &reg, "cal@1"), "--levels-from", &reg, &[1]);
    // A comparison made with paths relative to where compare ran is made
    // again from there: refine reads it as far as the response (whose
    // refusal above is the skin's range, not the files).
    let in_dir = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_skincal"))
            .current_dir(d)
            .args(args)
            .output()
            .unwrap()
    };
    let o = in_dir(&[
        "compare",
        "--job",
        "job/manifest.json",
        "--photo",
        "photo/chart.tiff",
        "--white",
        "photo/white.tiff",
        "--dark",
        "photo/dark.tiff",
        "-o",
        "cmp-relative",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = in_dir(&[
        "refine",
        "cmp-relative",
        "--calibration",
        "cal@1",
        "--registry",
        "reg",
    ]);
    refused(&o, "--levels-from", &reg, &[1]);
    // A calibration file, or a name the registry does not hold.
    let file = reg.join("cal/v0001.json");
    refused(
        &refine(&cmp, &reg, path(&file)),
        "registry calibration",
        &reg,
        &[1],
    );
    refused(
        &refine(&cmp, &reg, "other"),
        "no calibration named",
        &reg,
        &[1],
    );
    // The metric's floor (the print against a second photo of itself).
    photograph(d, "job", "photo-b", &["--photo-seed", "8"]);
    let photo = d.join("photo");
    compare(
        d,
        "job",
        "photo-b",
        "floor",
        &["--reference-photo", path(&photo.join("chart.tiff"))],
    );
    refused(
        &refine(&d.join("floor"), &reg, "cal"),
        "metric's floor",
        &reg,
        &[1],
    );

    // Edited comparisons: a registration the refinement cannot trust, a
    // photo not confirmed to be of the job, figures that are not what the
    // files give.
    let text = std::fs::read_to_string(cmp.join("comparison.json")).unwrap();
    let edited = |name: &str, edit: &dyn Fn(&mut serde_json::Value)| -> PathBuf {
        let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
        edit(&mut v);
        let p = d.join(format!("{name}.json"));
        std::fs::write(&p, serde_json::to_vec_pretty(&v).unwrap()).unwrap();
        p
    };
    let off = edited("off", &|v| {
        v["registration"]["max_residual_px"] = 2.5.into();
    });
    refused(
        &refine(&off, &reg, "cal"),
        "mark residual is 2.50 px",
        &reg,
        &[1],
    );
    let anonymous = edited("anonymous", &|v| {
        v["registration"]
            .as_object_mut()
            .unwrap()
            .remove("identity");
    });
    refused(
        &refine(&anonymous, &reg, "cal"),
        "not confirmed",
        &reg,
        &[1],
    );
    let figures = edited("figures", &|v| {
        v["comparison"]["maps"]["melanin"]["rmse_percent_of_range"] = 1.0.into();
    });
    refused(&refine(&figures, &reg, "cal"), "made again", &reg, &[1]);

    // Another calibration than the job's: a newer version published since.
    publish(&reg);
    refused(
        &refine(&cmp, &reg, "cal"),
        "printed with cal@1",
        &reg,
        &[1, 2],
    );
    refused(
        &refine(&cmp, &reg, "cal@1"),
        "not the latest",
        &reg,
        &[1, 2],
    );

    // Another job than the comparison's: its manifest replaced since.
    render(d, &reg, "cal@2", "job-2");
    std::fs::copy(d.join("job-2/manifest.json"), d.join("job/manifest.json")).unwrap();
    refused(
        &refine(&cmp, &reg, "cal"),
        "has changed since compare",
        &reg,
        &[1, 2],
    );

    // A damping outside (0, 1].
    let o = skincal(&[
        "refine",
        path(&cmp),
        "--calibration",
        "cal",
        "--registry",
        path(&reg),
        "--damping",
        "0",
    ]);
    refused(&o, "--damping", &reg, &[1, 2]);
}
