//! What an analysis tool does with a measurement table written by
//! `skincal ingest`: read it (Parquet or CSV), check it, and summarise the
//! measured pigments per design level.
//!
//! ```sh
//! cargo run --example read_measurements -- skincal-demo/meas/measurements.parquet
//! ```
//!
//! The columns and their units are in `docs/measurements.md`; pandas reads
//! the same files with `pd.read_parquet` / `pd.read_csv`.

use std::path::Path;
use std::process::ExitCode;

use skincal::table::read_measurements;

fn main() -> ExitCode {
    let Some(path) = std::env::args().nth(1) else {
        eprintln!("usage: read_measurements MEAS_DIR/measurements.parquet|.csv");
        return ExitCode::from(2);
    };
    match run(Path::new(&path)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn run(path: &Path) -> Result<(), Box<dyn std::error::Error>> {
    let table = read_measurements(path)?;
    let design: Vec<f64> = table
        .rows
        .iter()
        .map(|r| r.design.map_or(f64::NAN, |d| d[0]))
        .collect();
    let melanin: Vec<f64> = table.rows.iter().map(|r| r.melanin).collect();
    let hemoglobin: Vec<f64> = table.rows.iter().map(|r| r.hemoglobin).collect();
    let flagged: Vec<bool> = table.rows.iter().map(|r| r.flags.any()).collect();
    println!(
        "{}: {} patches, {} columns, {} flagged",
        path.display(),
        table.len(),
        table.columns.len(),
        flagged.iter().filter(|f| **f).count()
    );
    let range = |v: &[f64]| {
        v.iter()
            .filter(|x| x.is_finite())
            .fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], &x| {
                [lo.min(x), hi.max(x)]
            })
    };
    let [mlo, mhi] = range(&melanin);
    let [hlo, hhi] = range(&hemoglobin);
    println!("measured c_m {mlo:.4} … {mhi:.4}, c_h {hlo:.4} … {hhi:.4} (density units)");
    // Mean measured melanin per designed melanin level (unflagged patches).
    let mut levels: Vec<(f64, f64, usize)> = Vec::new();
    for i in 0..table.len() {
        if flagged[i] || !melanin[i].is_finite() || !design[i].is_finite() {
            continue;
        }
        match levels.iter_mut().find(|l| l.0 == design[i]) {
            Some(l) => {
                l.1 += melanin[i];
                l.2 += 1;
            }
            None => levels.push((design[i], melanin[i], 1)),
        }
    }
    levels.sort_by(|a, b| a.0.total_cmp(&b.0));
    println!("design c_m  measured c_m (mean)  patches");
    for (d, sum, n) in levels {
        println!("{d:>10.4}  {:>20.4}  {n:>7}", sum / n as f64);
    }
    Ok(())
}
