//! `skincal report`: every section present, every number equal to
//! summary.json, self-contained, each plot also as SVG, renders in headless
//! Chromium (where installed), and bad input is refused.

use crate::common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use common::{assert_user_error, path, skincal, stderr};
use serde_json::Value;

/// One measured, fitted and published chart with its report, shared by the tests.
fn reported() -> &'static Path {
    static CELL: OnceLock<PathBuf> = OnceLock::new();
    common::fixture(&CELL, "reported", |d| {
        let meas = common::measured().join("meas");
        let run = |args: &[&str]| {
            let o = skincal(args);
            assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        };
        run(&[
            "fit",
            path(&meas),
            "--epochs",
            "2",
            "-o",
            path(&d.join("fit")),
        ]);
        // A characterised camera: its checker is verified in the report.
        run(&[
            "simulate",
            "checker-photo",
            "--camera-size",
            "1200x900",
            "-o",
            path(&d.join("checker")),
        ]);
        let checker = |f: &str| d.join("checker").join(f);
        run(&[
            "camera",
            "--photo",
            path(&checker("checker.tiff")),
            "--white",
            path(&checker("white.tiff")),
            "-o",
            path(&d.join("camera")),
        ]);
        let reg = d.join("reg");
        run(&[
            "publish",
            path(&d.join("fit")),
            "--registry",
            path(&reg),
            "--name",
            "lab",
        ]);
        // From another working directory: the measurement table and target
        // are found from the fit's records (relative records are re-rooted
        // at the fit's parent: unit-tested in report::sources).
        let o = Command::new(env!("CARGO_BIN_EXE_skincal"))
            .current_dir(std::env::temp_dir())
            .args([
                "report",
                path(&d.join("fit")),
                "--calibration",
                "lab",
                "--registry",
                path(&reg),
                "--camera",
                path(&d.join("camera/camera.json")),
                "-o",
                path(&d.join("out/report.html")),
            ])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
    })
}

fn html() -> String {
    std::fs::read_to_string(reported().join("out/report.html")).unwrap()
}

fn summary() -> Value {
    serde_json::from_str(&std::fs::read_to_string(reported().join("fit/summary.json")).unwrap())
        .unwrap()
}

/// Every `data-key` of the report with its exact `data-value` and shown text.
fn numbers(html: &str) -> BTreeMap<String, (f64, String)> {
    let mut out = BTreeMap::new();
    for chunk in html.split("data-key=\"").skip(1) {
        let key = &chunk[..chunk.find('"').unwrap()];
        let rest = &chunk[chunk.find("data-value=\"").unwrap() + 12..];
        let value: f64 = rest[..rest.find('"').unwrap()].parse().unwrap();
        let shown = &rest[rest.find('>').unwrap() + 1..rest.find("</td>").unwrap()];
        let previous = out.insert(key.to_string(), (value, shown.to_string()));
        assert!(previous.is_none(), "key {key} appears twice");
    }
    out
}

#[test]
fn every_section_is_present_and_self_contained() {
    let html = html();
    for id in skincal::report::SECTIONS {
        assert!(
            html.contains(&format!("<section id=\"{id}\">")),
            "section {id} missing"
        );
    }
    assert!(
        !html.contains("<section id=\"closed-loop\">"),
        "no closed loop was given"
    );
    for external in [
        "src=\"http",
        "href=\"http",
        "<link",
        "<script src",
        "url(http",
    ] {
        assert!(!html.contains(external), "external asset: {external}");
    }
    // The patches were found from the fit's records (the report ran elsewhere).
    assert!(
        html.contains("Patches in the pigment plane"),
        "density-plane figure"
    );
    assert!(!html.contains("Not found:"), "every input located");
    assert!(
        html.contains("data:image/jpeg;base64,"),
        "preview and overlay embedded"
    );
}

/// The verification section lists the camera's checker patches worst
/// first with camera.json's ΔE00, and passes or fails the set as its
/// figures and the default tolerances (mean 1.5, max 4) say.
#[test]
fn the_camera_checker_is_verified_worst_first() {
    let html = html();
    let id = skincal::report::VERIFICATION_SECTION;
    assert!(html.contains(&format!("<section id=\"{id}\">")));
    let camera: Value = serde_json::from_str(
        &std::fs::read_to_string(reported().join("camera/camera.json")).unwrap(),
    )
    .unwrap();
    let mut expected: Vec<f64> = camera["patches"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["delta_e00"].as_f64().unwrap())
        .collect();
    let n = numbers(&html);
    let table = &html[html.find("id=\"verification-camera\"").unwrap()..];
    let table = &table[..table.find("</table>").unwrap()];
    let shown: Vec<f64> = numbers(table).values().map(|v| v.0).collect();
    // In the table's order (numbers() sorts by key): read the rows in turn.
    let in_order: Vec<f64> = table
        .split("data-value=\"")
        .skip(1)
        .map(|c| c[..c.find('"').unwrap()].parse().unwrap())
        .collect();
    assert_eq!(in_order.len(), 24);
    assert!(
        in_order.windows(2).all(|w| w[0] >= w[1]),
        "worst first: {in_order:?}"
    );
    expected.sort_by(|a, b| b.total_cmp(a));
    assert_eq!(in_order, expected);
    assert_eq!(shown.len(), 24);
    assert_eq!(table.matches("class=\"swatch\"").count(), 48);
    let mean = expected.iter().sum::<f64>() / 24.0;
    assert!((n["verification/camera/mean"].0 - mean).abs() < 1e-12);
    assert_eq!(n["verification/camera/max"].0, expected[0]);
    let summary = &html[html.find("id=\"verification-summary\"").unwrap()..];
    let verdict = if mean <= 1.5 && expected[0] <= 4.0 {
        "pass"
    } else {
        "fail"
    };
    assert!(
        summary[..summary.find("</table>").unwrap()].contains(&format!("class=\"{verdict}\"")),
        "mean {mean}, max {}",
        expected[0]
    );
}

#[test]
fn every_plot_is_inline_and_a_separate_svg() {
    let html = html();
    let files: Vec<&str> = html
        .split("data-file=\"")
        .skip(1)
        .map(|c| &c[..c.find('"').unwrap()])
        .collect();
    assert!(files.len() >= 8, "plots: {files:?}");
    let dir = reported().join("out/report-plots");
    let written = std::fs::read_dir(&dir).unwrap().count();
    assert_eq!(written, files.len(), "one SVG per inline plot");
    for f in &files {
        let svg = std::fs::read_to_string(dir.join(f)).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{f}"
        );
        assert!(svg.contains("<text"), "{f} has labels");
    }
    assert_eq!(html.matches("<svg").count(), files.len());
}

#[test]
fn numbers_in_the_report_equal_summary_json() {
    let n = numbers(&html());
    let s = summary();
    let mut checked = 0;
    let mut check = |key: String, expected: f64| {
        let (value, shown) = n
            .get(&key)
            .unwrap_or_else(|| panic!("{key} not in the report"));
        assert_eq!(*value, expected, "{key}");
        let digits = shown.split('.').nth(1).map_or(0, |d| d.len());
        if shown == "&lt; 0.0001" {
            assert!(expected < 1e-4, "{key} shown {shown} for {expected}");
        } else if shown
            .trim_start_matches('-')
            .chars()
            .all(|c| c == '0' || c == '.')
        {
            assert_eq!(
                format!("{:.digits$}", expected.abs()),
                *shown,
                "{key} shown"
            );
        } else {
            assert_eq!(shown, &format!("{expected:.digits$}"), "{key} shown");
        }
        checked += 1;
    };
    let f = |v: &Value| v.as_f64().unwrap();
    check("patches_used".into(), f(&s["patches_used"]));
    for m in s["methods"].as_array().unwrap() {
        let name = m["method"].as_str().unwrap();
        for layer in ["melanin", "hemoglobin", "both"] {
            let scores = if layer == "both" {
                &m["both"]
            } else {
                &m[layer]["scores"]
            };
            for what in ["rmse", "p95", "max"] {
                check(format!("{what}/{name}/{layer}"), f(&scores[what]));
            }
            for (i, c) in ["c", "m", "y", "k"].iter().enumerate() {
                check(
                    format!("channel_rmse/{name}/{layer}/{c}"),
                    f(&scores["per_channel_rmse"][i]),
                );
            }
        }
    }
    for c in s["t_tests"]["comparisons"].as_array().unwrap() {
        let key = |w: &str| {
            format!(
                "ttest/{}/{}/{}/{w}",
                c["scope"].as_str().unwrap(),
                c["a"].as_str().unwrap(),
                c["b"].as_str().unwrap()
            )
        };
        if c["test"].is_object() {
            for w in ["t", "df", "p", "mean_difference"] {
                check(key(w), f(&c["test"][w]));
            }
            check(key("p_holm"), f(&c["p_holm"]));
        }
    }
    for layer in ["melanin", "hemoglobin"] {
        let r = &s["measured_range"][layer];
        check(format!("measured_range/{layer}/min"), f(&r[0]));
        check(format!("measured_range/{layer}/max"), f(&r[1]));
        let curve = &s["mlp"]["validation"][layer];
        let last = |v: &Value| f(v.as_array().unwrap().last().unwrap());
        check(
            format!("mlp/{layer}/final_train_rmse"),
            last(&curve["train_rmse"]),
        );
        check(
            format!("mlp/{layer}/final_validation_rmse"),
            last(&curve["validation_rmse"]),
        );
        let mlp = s["methods"]
            .as_array()
            .unwrap()
            .iter()
            .find(|m| m["method"] == "mlp")
            .unwrap();
        check(
            format!("mlp/{layer}/final_cv_rmse"),
            last(&mlp[layer]["cv_rmse_per_epoch"]),
        );
    }
    // 5 methods x 3 scopes x 7 figures, 30 comparisons x 5, ranges, curves.
    assert!(checked >= 105 + 150 + 4 + 6, "checked {checked}");
    let calibration: Value = serde_json::from_str(
        &std::fs::read_to_string(reported().join("reg/lab/v0001.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(n["calibration/version"].0, f(&calibration["version"]));
    assert!(html().contains(calibration["checksum"].as_str().unwrap()));
}

/// Chromium's binary, if this machine has one.
fn chromium() -> Option<PathBuf> {
    ["chromium", "chromium-browser", "google-chrome"]
        .iter()
        .find_map(|name| {
            let o = Command::new("sh")
                .args(["-c", &format!("command -v {name}")])
                .output()
                .ok()?;
            let p = String::from_utf8_lossy(&o.stdout).trim().to_string();
            (o.status.success() && !p.is_empty()).then(|| PathBuf::from(p))
        })
}

/// Loads the report in headless Chromium inside a probe page that reports,
/// after layout, the sections it finds, the plots with a non-empty bounding
/// box and the images that decoded, and saves a screenshot for humans.
#[test]
fn report_renders_in_headless_chromium() {
    let Some(chromium) = chromium() else {
        common::missing_tool("no chromium on this machine (.ci/run installs Debian's chromium)");
        return;
    };
    let dir = reported().join("out");
    let probe = dir.join("probe.html");
    std::fs::write(
        &probe,
        r#"<!DOCTYPE html><html><body><pre id="result">pending</pre>
<iframe id="r" src="report.html" style="width:1000px;height:900px;border:0"></iframe>
<script>
document.getElementById('r').addEventListener('load', () => {
  const d = document.getElementById('r').contentDocument;
  const sections = [...d.querySelectorAll('section')].map(s => s.id);
  const svgs = [...d.querySelectorAll('figure.plot svg')];
  const drawn = svgs.filter(s => { const b = s.getBBox(); return b.width > 10 && b.height > 10; });
  const imgs = [...d.querySelectorAll('img')];
  const decoded = imgs.filter(i => i.complete && i.naturalWidth > 0);
  // Every piece of text: its rendered size (an SVG's font size times the
  // SVG's scale on the page) and whether it stays inside its box.
  const small = [], overflowing = [];
  let texts = 0, smallest = 1e9;
  const walker = d.createTreeWalker(d.body, NodeFilter.SHOW_TEXT);
  while (walker.nextNode()) {
    const node = walker.currentNode;
    if (!node.textContent.trim()) continue;
    const el = node.parentElement;
    if (el.closest('style,script,title')) continue;
    texts++;
    let px = parseFloat(d.defaultView.getComputedStyle(el).fontSize);
    const svg = el.closest('svg');
    if (svg) {
      const vb = svg.viewBox.baseVal;
      if (vb && vb.width) px *= svg.getBoundingClientRect().width / vb.width;
      const t = el.getBoundingClientRect(), s = svg.getBoundingClientRect();
      if (t.left < s.left - 1 || t.right > s.right + 1 || t.top < s.top - 1 || t.bottom > s.bottom + 1)
        overflowing.push('svg: ' + node.textContent.trim().slice(0, 40));
    } else if (el.scrollWidth > el.clientWidth + 1 && d.defaultView.getComputedStyle(el).display !== 'inline') {
      overflowing.push(el.tagName + ': ' + node.textContent.trim().slice(0, 40));
    }
    smallest = Math.min(smallest, px);
    if (px < 11) small.push(px.toFixed(1) + 'px: ' + node.textContent.trim().slice(0, 40));
  }
  const pageWidth = d.documentElement.scrollWidth;
  document.getElementById('result').textContent =
    'RESULT ' + JSON.stringify({sections, svgs: svgs.length, drawn: drawn.length,
                                imgs: imgs.length, decoded: decoded.length, texts, smallest,
                                small: small.slice(0, 10), overflowing: overflowing.slice(0, 10),
                                pageWidth});
});
</script></body></html>"#,
    )
    .unwrap();
    let run = |extra: &[&str], target: &Path| {
        let mut args = vec![
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--allow-file-access-from-files",
            "--enable-logging=stderr",
            "--v=0",
        ];
        args.extend_from_slice(extra);
        let url = format!("file://{}", target.display());
        Command::new(&chromium)
            .args(&args)
            .arg(url)
            .output()
            .expect("chromium runs")
    };
    let o = run(
        &[
            "--virtual-time-budget=10000",
            "--hide-scrollbars",
            "--dump-dom",
        ],
        &probe,
    );
    let dom = String::from_utf8_lossy(&o.stdout);
    let log = String::from_utf8_lossy(&o.stderr);
    let json = dom
        .split("RESULT ")
        .nth(1)
        .and_then(|r| r.split('<').next())
        .unwrap_or_else(|| panic!("the probe did not run: {dom}\n{log}"));
    let result: Value = serde_json::from_str(&json.replace("&quot;", "\"")).unwrap();
    let sections: Vec<&str> = result["sections"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap())
        .collect();
    let mut expected = skincal::report::SECTIONS.to_vec();
    expected.push(skincal::report::VERIFICATION_SECTION);
    assert_eq!(sections, expected, "{result}");
    assert!(result["svgs"].as_u64().unwrap() >= 8, "{result}");
    assert_eq!(
        result["drawn"], result["svgs"],
        "every plot laid out: {result}"
    );
    assert_eq!(
        result["decoded"], result["imgs"],
        "every image decoded: {result}"
    );
    // Readable at a 1000 px window: no text under 11 px, none outside its
    // box, nothing wider than the window.
    assert!(result["texts"].as_u64().unwrap() > 500, "{result}");
    assert!(result["smallest"].as_f64().unwrap() >= 11.0, "{result}");
    assert_eq!(result["small"], serde_json::json!([]), "{result}");
    assert_eq!(result["overflowing"], serde_json::json!([]), "{result}");
    assert!(result["pageWidth"].as_u64().unwrap() <= 1000, "{result}");
    eprintln!("rendered in chromium: {result}");
    let console_errors: Vec<&str> = log
        .lines()
        .filter(|l| l.contains("CONSOLE") || l.contains("Uncaught"))
        .collect();
    assert!(console_errors.is_empty(), "console: {console_errors:?}");

    let shot = Path::new(env!("CARGO_TARGET_TMPDIR")).join("report-screenshot.png");
    let arg = format!("--screenshot={}", shot.display());
    let o = run(
        &[&arg, "--window-size=1000,2400", "--hide-scrollbars"],
        &dir.join("report.html"),
    );
    assert!(shot.is_file(), "no screenshot: {}", stderr(&o));
    eprintln!("report screenshot: {}", shot.display());
}

#[test]
fn bad_input_is_refused_without_output() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.html");
    let o = skincal(&["report", path(dir.path()), "-o", path(&out)]);
    assert_user_error(&o, "has no summary.json", &out);

    let fit = reported().join("fit");
    let o = skincal(&[
        "report",
        path(&fit),
        "--meas",
        path(dir.path()),
        "-o",
        path(&out),
    ]);
    assert_user_error(&o, "no measurement table there", &out);

    let o = skincal(&[
        "report",
        path(&fit),
        "--target",
        path(dir.path()),
        "-o",
        path(&out),
    ]);
    assert_user_error(&o, "no manifest.json there", &out);

    let o = skincal(&[
        "report",
        path(&fit),
        "--calibration",
        "nobody",
        "-o",
        path(&out),
    ]);
    assert_user_error(&o, "--registry", &out);

    // --target is the chart's manifest, as in ingest and publish.
    let chart = common::chart_180().join("chart/manifest.json");
    let fine = dir.path().join("with-target.html");
    let o = skincal(&[
        "report",
        path(&fit),
        "--target",
        path(&chart),
        "-o",
        path(&fine),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(fine.is_file());

    let o = skincal(&["report", path(&fit), "-o", path(dir.path())]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("is a directory"));

    let junk = dir.path().join("closed.json");
    std::fs::write(&junk, "{\"format\": \"x\"}").unwrap();
    let o = skincal(&[
        "report",
        path(&fit),
        "--closed-loop",
        path(&junk),
        "-o",
        path(&out),
    ]);
    assert_user_error(&o, "closed-loop.json", &out);
}
