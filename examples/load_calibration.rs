//! What a production tool does with a published calibration: find it in the
//! registry, verify it, and turn a pixel into the CMYK of both layers.
//!
//! ```sh
//! cargo run --example load_calibration -- REGISTRY NAME[@VERSION] [R G B]
//! cargo run --example load_calibration -- skincal-demo/registry demo-skin 0.62 0.45 0.38
//! ```
//!
//! R G B is a pixel's linear camera RGB relative to the white reference
//! (0..1, as `skincal separate` reads photos); it is separated with the
//! calibration's own pigment basis, and the calibration predicts the CMYK
//! (0..1) of the melanin and the hemoglobin layer that print it.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use skincal::calibration::registry::{resolve, verify};
use skincal::calibration::{Calibration, CalibrationRef};
use skincal::pigment::Decomposer;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() != 2 && args.len() != 5 {
        eprintln!("usage: load_calibration REGISTRY NAME[@VERSION] [R G B]");
        return ExitCode::from(2);
    }
    let rgb = match args[2..]
        .iter()
        .map(|v| v.parse::<f64>())
        .collect::<Result<Vec<_>, _>>()
    {
        Ok(v) if v.is_empty() => [0.62, 0.45, 0.38],
        Ok(v) if v.iter().all(|x| *x > 0.0 && *x <= 1.0) => [v[0], v[1], v[2]],
        _ => {
            eprintln!("R G B must be three numbers in (0, 1]");
            return ExitCode::from(2);
        }
    };
    match run(Path::new(&args[0]), &args[1], rgb) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn run(registry: &Path, reference: &str, rgb: [f64; 3]) -> Result<(), Box<dyn std::error::Error>> {
    // NAME@VERSION (or NAME for the latest) in the registry, or a file.
    let file: PathBuf = match CalibrationRef::parse(reference)? {
        CalibrationRef::File(p) => p,
        CalibrationRef::Registry { name, version } => resolve(registry, &name, version)?,
    };
    // `verify` lists every problem; `load` refuses the first (a changed
    // byte, an unknown schema, a bad shape).
    let problems = verify(&file);
    if !problems.is_empty() {
        return Err(problems.join("; ").into());
    }
    let calibration = Calibration::load(&file)?;
    println!(
        "{} ({}), method {}, calibrated c_m {:?}, c_h {:?}",
        calibration.id(),
        file.display(),
        calibration.selected_method.as_str(),
        calibration.range.c_m,
        calibration.range.c_h
    );
    // Separate the pixel with the calibration's basis: densities -ln(v),
    // then [c_m, c_h, k] = M^-1 (d - e).
    let density = rgb.map(|v| -v.ln());
    let [c_m, c_h, shading] = Decomposer::new(&calibration.basis).concentrations_f64(density);
    let (melanin, hemoglobin, clamped) = calibration.predict_one(c_m, c_h);
    println!("pixel RGB {rgb:?}: c_m = {c_m:.4}, c_h = {c_h:.4}, shading k = {shading:.4}");
    println!("melanin layer CMYK    {}", cmyk(melanin));
    println!("hemoglobin layer CMYK {}", cmyk(hemoglobin));
    if clamped {
        println!("(outside the calibrated range: clamped to its edge)");
    }
    Ok(())
}

fn cmyk(v: [f64; 4]) -> String {
    format!("C {:.3} M {:.3} Y {:.3} K {:.3}", v[0], v[1], v[2], v[3])
}
