//! `skincal simulate printer-characterisation` through the binary: its
//! ArgyllCMS files make a CMYK profile with `colprof`, the embedded vendor
//! profile describes a fresh print of the same printer (and not another
//! printer), and bad input is refused with nothing written.

use crate::common;

use std::path::{Path, PathBuf};

use common::{argyll_figure, assert_user_error, has_argyll, path, run_tool, skincal, stderr};
use skincal::color::icc::VIRTUAL_PRINTER_PROFILE;
use skincal::sim::cmyk_chart::patch_set;

/// Average ΔE*ab of a `-ql` (low quality) profile on its own readings: the
/// virtual printer is smooth and the instrument's noise 0.2 %, so a profile
/// that fits the readings stays well under 1.
const OWN_DATA_MAX_AVG_DE: f64 = 1.0;
/// Average ΔE*ab of the shipped `-qm` profile on a second print and reading
/// of the same printer (another seed of its defects and of the noise): a
/// profile that describes the printer, not only the data it was made from,
/// stays under half a unit.
const NEW_PRINT_MAX_AVG_DE: f64 = 0.5;
/// Average ΔE*ab of the shipped profile on another printer's readings
/// (`dye-like`) is at least this: the check above can fail.
const OTHER_PRINTER_MIN_AVG_DE: f64 = 3.0;

/// Runs the command into `dir/name` with `args`; asserts success.
fn characterise(dir: &Path, name: &str, args: &[&str]) -> PathBuf {
    let out = dir.join(name);
    let mut all = vec!["simulate", "printer-characterisation"];
    all.extend_from_slice(args);
    all.extend(["-o", path(&out)]);
    let o = skincal(&all);
    assert!(o.status.success(), "{}", stderr(&o));
    out
}

/// profcheck's average ΔE*ab of `profile` on `ti3`, exit code 0, no warning.
fn profcheck_average(dir: &Path, ti3: &Path, profile: &Path) -> f64 {
    let text = run_tool("profcheck", &["-v", path(ti3), path(profile)], dir);
    argyll_figure(&text, "avg.")
}

#[test]
fn the_files_are_argylls_and_make_a_profile() {
    let dir = tempfile::tempdir().unwrap();
    let out = characterise(dir.path(), "char", &["--printer", "ujf-like"]);
    let stem = "printer-characterisation";
    let ti1 = std::fs::read_to_string(out.join(format!("{stem}.ti1"))).unwrap();
    let ti3 = std::fs::read_to_string(out.join(format!("{stem}.ti3"))).unwrap();
    let sets = format!("NUMBER_OF_SETS {}", patch_set().len());
    assert!(ti1.starts_with("CTI1") && ti1.contains(&sets), "{ti1}");
    assert!(ti1.contains("COLOR_REP \"CMYK\""));
    for key in [
        "DEVICE_CLASS \"OUTPUT\"",
        "COLOR_REP \"CMYK_XYZ\"",
        "SPECTRAL_BANDS \"31\"",
        &sets,
    ] {
        assert!(ti3.starts_with("CTI3") && ti3.contains(key), "{key}");
    }
    // colprof builds a profile and its self-check agrees with profcheck's.
    if !has_argyll() {
        return;
    }
    common::printtarg_lays_out(&out, stem, patch_set().len());
    let made = run_tool(
        "colprof",
        &["-v", "-ql", "-D", "virtual printer", stem],
        &out,
    );
    let icc = out.join(format!("{stem}.icc"));
    let average = profcheck_average(&out, &out.join(format!("{stem}.ti3")), &icc);
    assert_eq!(average, argyll_figure(&made, "avg err"), "{made}");
    assert!(
        average < OWN_DATA_MAX_AVG_DE,
        "colprof -ql: avg {average} dE"
    );
    eprintln!("colprof -ql on its own readings: avg {average} dE*ab");
    // ArgyllCMS computes XYZ from the file's spectra as skincal did.
    run_tool(
        "spec2cie",
        &["-i", "D50", &format!("{stem}.ti3"), "spec2cie.ti3"],
        &out,
    );
    let theirs = std::fs::read_to_string(out.join("spec2cie.ti3")).unwrap();
    let (ours, theirs) = (xyz_rows(&ti3), xyz_rows(&theirs));
    assert_eq!(ours.len(), theirs.len());
    let mean = ours
        .iter()
        .zip(&theirs)
        .map(|(a, b)| delta_e(*a, *b))
        .sum::<f64>()
        / ours.len() as f64;
    assert!(
        mean < 0.5,
        "XYZ from the spectra: {mean} dE*ab from Argyll's"
    );
}

#[test]
fn the_embedded_profile_describes_a_new_print_of_the_printer_and_not_another() {
    if !has_argyll() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let icc = dir.path().join("virtual-printer-ujf.icc");
    std::fs::write(&icc, VIRTUAL_PRINTER_PROFILE).unwrap();
    let ti3 = |d: &Path| d.join("printer-characterisation.ti3");
    let again = characterise(dir.path(), "again", &["--seed", "2"]);
    let average = profcheck_average(dir.path(), &ti3(&again), &icc);
    eprintln!("embedded profile on a second print (seed 2): avg {average} dE*ab");
    assert!(average < NEW_PRINT_MAX_AVG_DE, "avg {average} dE");
    let other = characterise(
        dir.path(),
        "other",
        &["--printer", "dye-like", "--seed", "2"],
    );
    let average = profcheck_average(dir.path(), &ti3(&other), &icc);
    eprintln!("embedded profile on the dye-like printer: avg {average} dE*ab");
    assert!(average > OTHER_PRINTER_MIN_AVG_DE, "avg {average} dE");
}

#[test]
fn bad_input_is_refused_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("char");
    let o = skincal(&[
        "simulate",
        "printer-characterisation",
        "--printer",
        "laser",
        "-o",
        path(&out),
    ]);
    assert_user_error(&o, "unknown printer profile 'laser'", &out);
    let o = skincal(&[
        "simulate",
        "printer-characterisation",
        "--seed=-3",
        "-o",
        path(&out),
    ]);
    assert_user_error(&o, "--seed", &out);
    // An output under a plain file cannot be made.
    let file = dir.path().join("file");
    std::fs::write(&file, b"x").unwrap();
    let under = file.join("char");
    let o = skincal(&["simulate", "printer-characterisation", "-o", path(&under)]);
    assert_user_error(&o, "char", &under);
    assert_eq!(std::fs::read(&file).unwrap(), b"x");
}

/// XYZ of each data row of a CTI3 text, by its `XYZ_*` fields.
fn xyz_rows(text: &str) -> Vec<[f64; 3]> {
    let fields: Vec<&str> = text
        .split("BEGIN_DATA_FORMAT")
        .nth(1)
        .and_then(|t| t.split("END_DATA_FORMAT").next())
        .unwrap()
        .split_whitespace()
        .collect();
    let at = |name: &str| fields.iter().position(|f| *f == name).unwrap();
    let (x, y, z) = (at("XYZ_X"), at("XYZ_Y"), at("XYZ_Z"));
    let data = text.split("\nBEGIN_DATA\n").nth(1).unwrap();
    data.lines()
        .take_while(|l| !l.starts_with("END_DATA"))
        .map(|l| {
            let v: Vec<&str> = l.split_whitespace().collect();
            [x, y, z].map(|i| v[i].parse::<f64>().unwrap() / 100.0)
        })
        .collect()
}

/// CIE 1976 ΔE*ab of two XYZ (white Y = 1) against D50.
fn delta_e(a: [f64; 3], b: [f64; 3]) -> f64 {
    use skincal::color::colorimetry::{LabWhite, lab_of_xyz};
    let (a, b) = (lab_of_xyz(a, LabWhite::D50), lab_of_xyz(b, LabWhite::D50));
    (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt()
}
