//! The virtual lab through the binary: print-photo of a real target, its
//! truth, determinism, bad manifests; the spectral skin separated by the
//! foundation's commands.

use crate::common;

use std::path::Path;

use common::{assert_user_error, make_target, path, print_photo, skincal, stderr};
use skincal::capture::{Samples, load_rgb};

fn codes(p: &Path) -> (usize, usize, Vec<u16>) {
    let img = load_rgb(p, "photo").unwrap();
    let Samples::U16 { data, .. } = img.samples else {
        panic!("not 16-bit")
    };
    (img.width, img.height, data)
}

#[test]
fn print_photo_flat_fields_to_the_truth_and_is_deterministic() {
    let dir = tempfile::tempdir().unwrap();
    // Determinism on the small chart (10 x 10 levels): the same seed gives
    // the same files, another seed other files.
    let small = common::small_chart_180().join("chart");
    let shoot = |chart: &Path, seed: &str, size: &str, out: &Path| {
        print_photo(chart, out, &["--camera-size", size, "--seed", seed])
    };
    let (b, c, d) = (
        dir.path().join("b"),
        dir.path().join("c"),
        dir.path().join("d"),
    );
    shoot(&small, "5", "400x300", &b);
    shoot(&small, "5", "400x300", &c);
    shoot(&small, "6", "400x300", &d);
    for f in ["chart.tiff", "white.tiff", "dark.tiff"] {
        assert_eq!(
            std::fs::read(b.join(f)).unwrap(),
            std::fs::read(c.join(f)).unwrap(),
            "{f} differs for the same seed"
        );
    }
    assert_ne!(
        std::fs::read(b.join("chart.tiff")).unwrap(),
        std::fs::read(d.join("chart.tiff")).unwrap()
    );

    // Flat-field accuracy on the default chart (900 patches), photographed
    // at 1600x1200 (the shared photo: rotated 17°, 70 % fill, seed 1).
    let a = common::photo_180(1);
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("truth.json")).unwrap()).unwrap();
    let patches = truth["patches"].as_array().unwrap();
    assert_eq!(patches.len(), 900);
    assert_eq!(truth["fiducials"].as_array().unwrap().len(), 5);
    let (w, h, img) = codes(&a.join("chart.tiff"));
    let (_, _, white) = codes(&a.join("white.tiff"));
    let (_, _, dark) = codes(&a.join("dark.tiff"));
    // Flat-field an 11 x 11 window (about 2 mm: the halftone of a 180 x 300 dpi
    // plate is coarse) at each patch centre and compare with the truth.
    let mut worst = 0.0f64;
    let mut sum = 0.0;
    for p in patches {
        let cx = p["placed"]["centre_px"][0].as_f64().unwrap() as usize;
        let cy = p["placed"]["centre_px"][1].as_f64().unwrap() as usize;
        assert!(cx < w && cy < h);
        for ch in 0..3 {
            let mut v = 0.0;
            for y in cy - 5..=cy + 5 {
                for x in cx - 5..=cx + 5 {
                    let i = (y * w + x) * 3 + ch;
                    v += (img[i] as f64 - dark[i] as f64) / (white[i] as f64 - dark[i] as f64);
                }
            }
            let err = (v / 121.0 - p["linear_rgb"][ch].as_f64().unwrap()).abs();
            worst = worst.max(err);
            sum += err;
        }
    }
    let mean = sum / (900.0 * 3.0);
    eprintln!(
        "flat-fielded patch centres vs truth.json: mean abs error {mean:.4}, worst {worst:.4}"
    );
    assert!(
        mean < 0.01 && worst < 0.06,
        "flat-fielded patches vs truth: mean error {mean:.4}, worst {worst:.4}"
    );
}

#[test]
fn bad_manifests_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let spec = common::small_spec(dir.path(), 6);
    let chart = common::make_target_with(dir.path(), "180,300", &["--spec", path(&spec)]);
    let manifest = chart.join("manifest.json");
    let out = dir.path().join("photo");
    let args = |m: &Path| {
        vec![
            "simulate",
            "print-photo",
            "--target",
            path(m),
            "--camera-size",
            "400x300",
            "-o",
            path(&out),
        ]
        .into_iter()
        .map(String::from)
        .collect::<Vec<_>>()
    };
    let run = |m: &Path| {
        let a = args(m);
        skincal(&a.iter().map(String::as_str).collect::<Vec<_>>())
    };

    std::fs::rename(chart.join("melanin-C.tiff"), chart.join("moved.tiff")).unwrap();
    assert_user_error(&run(&manifest), "melanin-C.tiff", &out);
    std::fs::rename(chart.join("moved.tiff"), chart.join("melanin-C.tiff")).unwrap();

    let small = skincal::chart::tiff_out::encode_bilevel(
        &skincal::halftone::BitPlane::new(10, 10),
        [60, 100],
    )
    .unwrap();
    std::fs::write(chart.join("hemoglobin-Y.tiff"), small).unwrap();
    assert_user_error(&run(&manifest), "hemoglobin-Y.tiff", &out);
    assert_user_error(&run(&manifest), "10x10", &out);

    let not_manifest = dir.path().join("basis.json");
    assert_user_error(
        &run(&not_manifest),
        "expected \"skincal.target-manifest\"",
        &out,
    );
    assert_user_error(&run(&dir.path().join("missing.json")), "missing.json", &out);
}

#[test]
fn skin_tones_come_out_lighter_to_darker_and_say_so_in_the_truth() {
    use skincal::sim::skin_tones::SkinTone;
    let dir = tempfile::tempdir().unwrap();
    let mut lightness = Vec::new();
    for tone in SkinTone::ALL {
        let out = dir.path().join(tone.name());
        let o = skincal(&[
            "simulate",
            "skin",
            "--size",
            "96x64",
            "--tone",
            tone.name(),
            "-o",
            path(&out),
        ]);
        assert!(o.status.success(), "{}: {}", tone.name(), stderr(&o));
        let truth: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("truth.json")).unwrap()).unwrap();
        assert_eq!(truth["tone"], tone.name());
        assert_eq!(truth["mm_per_pixel"], 0.1);
        // The truth states the skin's median spectrum and its colour, in
        // the tone's measured ITA category.
        let median = &truth["median_reflectance"];
        assert_eq!(median["reflectance"].as_array().unwrap().len(), 31);
        let ita = median["ita_deg"].as_f64().unwrap();
        let (lo, hi) = tone.ita_range();
        assert!((lo..hi).contains(&ita), "{}: ITA {ita}", tone.name());
        lightness.push(median["lab_d50"][0].as_f64().unwrap());
    }
    assert!(lightness.windows(2).all(|w| w[0] > w[1]), "{lightness:?}");
    // `medium` is the documented alias of intermediate.
    let alias = dir.path().join("alias");
    let o = skincal(&[
        "simulate",
        "skin",
        "--size",
        "32x24",
        "--tone",
        "medium",
        "-o",
        path(&alias),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let truth: serde_json::Value =
        serde_json::from_slice(&std::fs::read(alias.join("truth.json")).unwrap()).unwrap();
    assert_eq!(truth["tone"], "intermediate");
    let o = skincal(&[
        "simulate",
        "skin",
        "--tone",
        "olive",
        "-o",
        path(dir.path()),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

/// `simulate skin --spectrum`: the photo's median pixel has the file's
/// colour (within ΔE00 1), and a file that is not a skin spectrum is
/// refused with its line named and nothing written.
#[test]
fn a_measured_spectrum_becomes_the_skins_median_and_bad_files_are_refused() {
    use skincal::sim::skin_fit::lab_d50;
    let dir = tempfile::tempdir().unwrap();
    let spectra = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/spectra");
    let mut files: Vec<_> = std::fs::read_dir(&spectra)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "csv"))
        .collect();
    files.sort();
    assert_eq!(files.len(), 6, "{files:?}");
    for file in &files {
        let out = dir.path().join(file.file_stem().unwrap());
        let o = skincal(&[
            "simulate",
            "skin",
            "--size",
            "120x90",
            "--spectrum",
            path(file),
            "-o",
            path(&out),
        ]);
        assert!(o.status.success(), "{}: {}", file.display(), stderr(&o));
        let measured = skincal::sim::spectrum_file::read_spectrum(file).unwrap();
        let truth: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("truth.json")).unwrap()).unwrap();
        let median: Vec<f64> =
            serde_json::from_value(truth["median_reflectance"]["reflectance"].clone()).unwrap();
        let median: [f64; 31] = median.try_into().unwrap();
        let de = skincal::color::appearance::delta_e00(lab_d50(&measured), lab_d50(&median));
        eprintln!(
            "{}: median pixel ΔE00 {de:.2} from the file",
            file.display()
        );
        assert!(de < 1.0, "{}: ΔE00 {de}", file.display());
        assert!(truth["spectrum_fit"]["delta_e00"].as_f64().unwrap() < 3.0);
    }
    let header = "wavelength_nm,reflectance\n";
    let grid = |f: &dyn Fn(usize) -> String| -> String {
        header.to_string()
            + &(0..31)
                .map(|i| format!("{},{}\n", 400 + 10 * i, f(i)))
                .collect::<String>()
    };
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "descending",
            header.to_string() + "400,0.3\n410,0.3\n405,0.3\n",
            "line 4",
        ),
        ("percent", grid(&|_| "35".into()), "outside 0..1"),
        (
            "nan",
            grid(&|i| if i == 7 { "NaN".into() } else { "0.4".into() }),
            "line 9",
        ),
        ("short", header.to_string() + "400,0.3\n500,0.3\n", "line 3"),
        (
            "column",
            "wavelength_nm,value\n400,0.3\n".into(),
            "no 'reflectance' column",
        ),
        // A saturated blue: no skin the model can make.
        (
            "blue",
            grid(&|i| if i < 8 { "0.8".into() } else { "0.02".into() }),
            "fits it only within",
        ),
    ];
    for (name, text, says) in cases {
        let file = dir.path().join(format!("{name}.csv"));
        std::fs::write(&file, text).unwrap();
        let out = dir.path().join(format!("out-{name}"));
        let o = skincal(&[
            "simulate",
            "skin",
            "--size",
            "32x24",
            "--spectrum",
            path(&file),
            "-o",
            path(&out),
        ]);
        assert_user_error(&o, says, &out);
    }
}

#[test]
fn simulated_skin_separates_into_maps_that_follow_the_truth() {
    let dir = tempfile::tempdir().unwrap();
    let skin = dir.path().join("skin");
    let o = skincal(&["simulate", "skin", "--size", "640x480", "-o", path(&skin)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let again = dir.path().join("again");
    assert!(
        skincal(&["simulate", "skin", "--size", "640x480", "-o", path(&again)])
            .status
            .success()
    );
    assert_eq!(
        std::fs::read(skin.join("skin.tiff")).unwrap(),
        std::fs::read(again.join("skin.tiff")).unwrap()
    );

    let (img, white, dark) = (
        skin.join("skin.tiff"),
        skin.join("white.tiff"),
        skin.join("dark.tiff"),
    );
    let basis = dir.path().join("basis.json");
    let refs = ["--white", path(&white), "--dark", path(&dark)];
    let mut a = vec!["basis", path(&img)];
    a.extend(refs);
    a.extend(["-o", path(&basis)]);
    let o = skincal(&a);
    assert!(o.status.success(), "{}", stderr(&o));
    let maps = dir.path().join("maps");
    let mut a = vec!["separate", path(&img), "--basis", path(&basis)];
    a.extend(refs);
    a.extend(["-o", path(&maps)]);
    let o = skincal(&a);
    assert!(o.status.success(), "{}", stderr(&o));
    // The default skin is the median measured one (intermediate). Its
    // surface remittance (3.4 %, a flat reflectance Tsumura's density model
    // has no term for) costs the separation: measured at seed 2026, melanin
    // r 0.855, hemoglobin 0.846, shading 0.784; the same skin without it
    // gives melanin 0.984, hemoglobin 0.876, shading 0.847
    // (docs/virtual-lab.md). The bars below sit under those figures.
    for (name, bar) in [("melanin", 0.8), ("hemoglobin", 0.8), ("shading", 0.7)] {
        let got = common::read_f32_tiff(&maps.join(format!("{name}.tiff")));
        let truth = common::read_f32_tiff(&skin.join(format!("truth-{name}.tiff")));
        let r = skincal::stats::pearson(&got, &truth).unwrap();
        assert!(r > bar, "{name}: r = {r:.4}");
    }
    // The shading's zero is where the skin faces the light, so the separated
    // shading's mean is the truth's (the lab's skin is a bowl, unshaded at
    // its centre, 0.10 on average); Tsumura's median zero loses that mean.
    let mean = |v: &[f32]| v.iter().map(|&x| f64::from(x)).sum::<f64>() / v.len() as f64;
    let truth = mean(&common::read_f32_tiff(&skin.join("truth-shading.tiff")));
    let got = mean(&common::read_f32_tiff(&maps.join("shading.tiff")));
    assert!(
        (got - truth).abs() < 0.03,
        "shading mean {got:.4}, truth {truth:.4}"
    );
    let median_zero = dir.path().join("median.json");
    let mut a = vec!["basis", path(&img), "--shading-zero", "median"];
    a.extend(refs);
    a.extend(["-o", path(&median_zero)]);
    assert!(skincal(&a).status.success());
    let origin = |p: &std::path::Path| -> Vec<f64> {
        let v: serde_json::Value = serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap();
        v["origin"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    // The median zero sits the truth's mean shading (0.10) darker along (1,1,1).
    let (best, median) = (origin(&basis), origin(&median_zero));
    for c in 0..3 {
        let moved = median[c] - best[c];
        assert!(
            (moved - truth).abs() < 0.03,
            "channel {c}: origin moved {moved:.4}"
        );
    }
}

#[test]
fn more_clear_layers_blur_the_lower_layer_with_a_small_optical_dot_gain() {
    use skincal::sim::print_photo::{PrintPhotoOptions, print, read_manifest, read_planes};
    // The small chart (10 x 10 levels) at 180 x 300 dpi.
    let chart = common::small_chart_180().join("chart");
    let manifest = read_manifest(&chart.join("manifest.json")).unwrap();
    let planes = read_planes(&manifest, &chart).unwrap();
    let mut options = PrintPhotoOptions::default();
    options.printer.defects = skincal::sim::printer::PrinterDefects::none();
    options.printer.clear_absorbance = [0.0; 31];
    options.printer.cell_mm = 0.1;
    let printed = |n2: u32| {
        let mut m = manifest.clone();
        m.spec.stack.n2 = n2;
        print(&m, &planes, &options)
    };
    let (thin, thick) = (printed(0), printed(12));
    // Inside each patch: less texture under 12 clear layers, and the tone
    // moved only by the optical dot gain of light meeting the halftone at one
    // place going down and at another coming back up.
    let (mut var_thin, mut var_thick) = (0.0f64, 0.0f64);
    let (mut largest_relative_shift, mut shift_sum) = (0.0f64, 0.0f64);
    for p in &manifest.patches {
        let inset = 0.25 * p.size_mm;
        let (x0, y0, x1, y1) = (
            p.x_mm + inset,
            p.y_mm + inset,
            p.x_mm + p.size_mm - inset,
            p.y_mm + p.size_mm - inset,
        );
        let (a, b) = (thin.mean(x0, y0, x1, y1), thick.mean(x0, y0, x1, y1));
        let shift = b[1] - a[1];
        if p.id == 1 {
            // No ink (both levels 0): nothing to spread, the same white
            // but for the light trapped under the surface, which reaches
            // farther into it from its inked neighbours under the deeper
            // stack (1.3e-5 here).
            assert!(shift.abs() < 1e-4, "un-inked patch moved by {shift}");
        }
        shift_sum += shift;
        largest_relative_shift = largest_relative_shift.max(shift.abs() / a[1]);
        let var = |img: &skincal::sim::print_photo::PrintImage, m: f64| {
            let mut acc = 0.0;
            let mut n = 0.0;
            let mut y = y0;
            while y < y1 {
                let mut x = x0;
                while x < x1 {
                    acc += (img.sample(x, y).unwrap()[1] as f64 - m).powi(2);
                    n += 1.0;
                    x += 0.1;
                }
                y += 0.1;
            }
            acc / n
        };
        var_thin += var(&thin, a[1]);
        var_thick += var(&thick, b[1]);
    }
    assert!(
        var_thick < 0.8 * var_thin,
        "texture variance {var_thick} vs {var_thin}"
    );
    // Spreading light between the two passes through a halftone darkens it
    // (E[t·(G∗t)] <= E[t²]): on average the patches get darker, and by far
    // less than the 10-20 % a Yule-Nielsen n of 2 moves a mid-tone.
    assert!(
        shift_sum < 0.0,
        "mean shift {}",
        shift_sum / manifest.patches.len() as f64
    );
    assert!(
        largest_relative_shift < 0.1,
        "a patch moved by {:.1} % of its reflectance",
        100.0 * largest_relative_shift
    );
}

/// A change made to a manifest's JSON.
type Corruption = dyn Fn(&mut serde_json::Value);

/// Manifests edited by hand or corrupted (the hardening issue's
/// reproducers): a negative or huge chart size used to panic print-photo,
/// a huge clear-layer count made it run forever, and out-of-range inks and
/// level indices were accepted. Each is refused (exit 2, the field named,
/// nothing written) by `simulate print-photo` and by `ingest`.
#[test]
fn corrupted_manifests_are_refused_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let chart = make_target(dir.path(), "36,60");
    let text = std::fs::read_to_string(chart.join("manifest.json")).unwrap();
    let good: serde_json::Value = serde_json::from_str(&text).unwrap();
    let out = dir.path().join("photo");
    // A render job's record of its original, smoothing the white photo over
    // a radius no `--white-smooth` accepts (the filter would run for hours).
    let smooth: &Corruption = &|m| {
        m["render"] = serde_json::json!({
            "calibration": "cal@1",
            "calibration_checksum": "0",
            "method": "regression",
            "source": "skin.tiff",
            "source_px": [10, 10],
            "dots": 100,
            "masked_dots": 0,
            "clamped_dots": 0,
            "original": {
                "photo": {"path": "skin.tiff", "sha256": "0"},
                "white": {"path": "white.tiff", "sha256": "0"},
                "transfer": "linear",
                "white_smooth_px": 1_000_000_000u64,
                "white_reflectance": 1.0,
                "saturation": 0.999
            }
        })
    };
    let cases: [(&str, &Corruption, &str); 6] = [
        ("smooth", smooth, "render.original.white_smooth_px"),
        (
            "negative",
            &|m| m["chart"]["width_mm"] = (-55.0).into(),
            "chart.width_mm",
        ),
        (
            "huge",
            &|m| m["chart"]["height_mm"] = 1e308.into(),
            "chart.height_mm",
        ),
        (
            "deep",
            &|m| m["spec"]["stack"]["n2"] = 4_000_000_000u64.into(),
            "spec.stack",
        ),
        (
            "ink",
            &|m| m["patches"][0]["melanin"]["cmyk"][0] = 3.0.into(),
            "CMYK",
        ),
        (
            "index",
            &|m| m["patches"][0]["hemoglobin_index"] = 65536.into(),
            "level indices",
        ),
    ];
    for (name, corrupt, hint) in cases {
        let mut m = good.clone();
        corrupt(&mut m);
        let manifest = chart.join(format!("{name}.json"));
        std::fs::write(&manifest, serde_json::to_string(&m).unwrap()).unwrap();
        let o = skincal(&[
            "simulate",
            "print-photo",
            "--target",
            path(&manifest),
            "--camera-size",
            "400x300",
            "-o",
            path(&out),
        ]);
        assert_user_error(&o, hint, &out);
        let meas = dir.path().join("meas");
        let o = skincal(&[
            "ingest",
            "--target",
            path(&manifest),
            "--basis",
            path(&dir.path().join("basis.json")),
            "--photo",
            path(&manifest),
            "-o",
            path(&meas),
        ]);
        assert_user_error(&o, hint, &meas);
        // `compare` reads the job's manifest before any photo.
        let cmp = dir.path().join("cmp");
        let o = skincal(&[
            "compare",
            "--job",
            path(&manifest),
            "--photo",
            path(&manifest),
            "-o",
            path(&cmp),
        ]);
        assert_user_error(&o, hint, &cmp);
    }
    // The flag refuses the radius the manifest was refused for, with the same bound.
    let cmp = dir.path().join("cmp");
    let o = skincal(&[
        "compare",
        "--job",
        path(&chart.join("manifest.json")),
        "--photo",
        path(&chart.join("manifest.json")),
        "--white-smooth",
        "1000000000",
        "-o",
        path(&cmp),
    ]);
    let bound = format!("0..={}", skincal::capture::photo_set::MAX_WHITE_SMOOTH_PX);
    assert_user_error(&o, &bound, &cmp);
}

/// A photo that would not fit the memory budget is refused before any
/// allocation, naming what to change.
#[test]
fn a_print_photo_too_large_for_memory_is_refused_up_front() {
    let dir = tempfile::tempdir().unwrap();
    let chart = common::chart_90().join("chart");
    let out = dir.path().join("photo");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_skincal"))
        .env("SKINCAL_MEMORY_LIMIT_MB", "500")
        .args([
            "simulate",
            "print-photo",
            "--target",
            common::path(&chart.join("manifest.json")),
            "--camera-size",
            "8000x6000",
            "-o",
            common::path(&out),
        ])
        .output()
        .unwrap();
    common::assert_user_error(&o, "smaller --camera-size", &out);
}

/// Flat-fielded patch means (`{r,g,b}_mean`) by patch id, from `ingest`'s
/// `measurements.csv`.
fn patch_means(csv: &Path) -> std::collections::BTreeMap<String, [f64; 3]> {
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (id, r, g, b) = (col("id"), col("r_mean"), col("g_mean"), col("b_mean"));
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let v = |i: usize| f[i].parse::<f64>().unwrap();
            (f[id].to_string(), [v(r), v(g), v(b)])
        })
        .collect()
}

#[test]
fn the_print_does_not_depend_on_the_camera_that_photographs_it() {
    // The same chart photographed at 2400 x 1800 and at 4800 x 3600, each
    // pixel coarser than the printer's 0.05 mm grid in the first and about
    // as fine in the second (the chart fills 30 % of the frame): the
    // flat-fielded patch means agree within 0.002 in every channel (a print
    // grid that followed the camera would fail this).
    let dir = tempfile::tempdir().unwrap();
    let spec_path = common::small_spec(dir.path(), 8);
    let basis = common::write_basis(dir.path());
    let chart = dir.path().join("chart");
    let o = skincal(&[
        "target",
        "--spec",
        path(&spec_path),
        "--basis",
        path(&basis),
        "-o",
        path(&chart),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let means = |size: &str| {
        let photo = dir.path().join(format!("photo-{size}"));
        print_photo(
            &chart,
            &photo,
            &[
                "--camera-size",
                size,
                "--fill",
                "0.3",
                "--no-defects",
                "--seed",
                "4",
            ],
        );
        let meas = dir.path().join(format!("meas-{size}"));
        common::ingest(&chart, &basis, &photo, &meas);
        patch_means(&meas.join("measurements.csv"))
    };
    let (coarse, fine) = (means("2400x1800"), means("4800x3600"));
    assert_eq!(coarse.len(), 64);
    let mut worst = 0.0f64;
    for (id, a) in &coarse {
        let b = fine[id];
        for k in 0..3 {
            worst = worst.max((a[k] - b[k]).abs());
        }
    }
    eprintln!("largest patch-mean difference between the two cameras: {worst:.4}");
    assert!(worst < 0.002, "{worst}");
}
