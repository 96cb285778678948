//! Benchmark: the complete cross-validation of lut, regression and mlp (and
//! the variants, joint-inversion among them) on both layers of a 900-patch chart.
//!
//! `cargo bench --bench fit [-- MEAS/measurements.parquet]`: with a table
//! (e.g. from `skincal demo` or `skincal ingest`) it fits that; without, a
//! 30 x 30 chart-like table with measurement noise is synthesised.
//! Target: lut + regression + mlp LOO on both layers <= 20 s.

use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_distr::Normal;
use rand_xoshiro::Xoshiro256PlusPlus;
use skincal::fit::joint::JointInversion;
use skincal::fit::lut::{Lut, LutIdw};
use skincal::fit::mlp::Mlp;
use skincal::fit::regression::Regression;
use skincal::fit::{
    AnyMethod, FitData, Folds, Layer, LayerData, MethodName, PatchInputs, fit_data,
};

/// 30 x 30 levels with a saturating ink response and noisy measurement.
fn synthetic_chart() -> FitData {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    let noise = Normal::new(0.0, 0.01).unwrap();
    let s_m = [0.74, 0.56, 0.37];
    let s_h = [0.23, 0.72, 0.66];
    let mut mel = Vec::new();
    let mut hem = Vec::new();
    let mut keys = Vec::new();
    let mut concentrations = Vec::new();
    for i in 0..30 {
        for j in 0..30 {
            let cm = 0.05 + 1.5 * i as f64 / 29.0;
            let ch = 0.05 + 1.2 * j as f64 / 29.0;
            let measured_m = cm * (1.0 + rng.sample(noise)) + 0.02 * ch;
            let measured_h = ch * (1.0 + rng.sample(noise)) + 0.03 * cm;
            concentrations.push([measured_m, measured_h]);
            let own_m = s_m.map(|s| (-measured_m * s).exp());
            let own_h = s_h.map(|s| (-measured_h * s).exp());
            let cmyk_m = [0.1 * cm, 0.35 * cm, 0.45 * cm, 0.05 * cm * cm].map(|v: f64| v.min(1.0));
            let cmyk_h = [0.05 * ch, 0.6 * ch, 0.4 * ch, 0.0].map(|v: f64| v.min(1.0));
            mel.push((
                PatchInputs {
                    own: own_m,
                    other: own_h,
                },
                cmyk_m,
                cmyk_h,
            ));
            hem.push((
                PatchInputs {
                    own: own_h,
                    other: own_m,
                },
                cmyk_h,
                cmyk_m,
            ));
            keys.push(skincal::fit::data::PatchKey {
                id: (i * 30 + j) as i64,
                melanin_index: i as i64,
                hemoglobin_index: j as i64,
            });
        }
    }
    let layer = |layer, rows: Vec<(PatchInputs, [f64; 4], [f64; 4])>| LayerData {
        layer,
        inputs: rows.iter().map(|r| r.0).collect(),
        targets: rows.iter().map(|r| r.1).collect(),
        other_targets: rows.iter().map(|r| r.2).collect(),
    };
    FitData {
        keys,
        concentrations,
        melanin: layer(Layer::Melanin, mel),
        hemoglobin: layer(Layer::Hemoglobin, hem),
        excluded: Vec::new(),
    }
}

/// The allocator the `skincal` binary uses (see src/main.rs).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() {
    let table = std::env::args().skip(1).find(|a| !a.starts_with('-'));
    let data = match &table {
        Some(path) => {
            let df = skincal::table::read_measurements(std::path::Path::new(path))
                .expect("a measurement table");
            fit_data(&df, false).expect("usable patches")
        }
        None => synthetic_chart(),
    };
    let source = table.as_deref().unwrap_or("synthetic 30 x 30 chart");
    println!(
        "fit benchmark: {} patches ({source}), {} threads",
        data.len(),
        rayon::current_num_threads()
    );
    let folds = Folds::leave_one_out(data.len());

    let methods: Vec<Box<dyn AnyMethod>> = vec![
        Box::new(Lut),
        Box::new(Regression::own()),
        Box::new(Mlp::default()),
        Box::new(LutIdw::default()),
        Box::new(Regression::joint()),
        Box::new(JointInversion::default()),
    ];
    let mut paper_total = 0.0;
    for m in &methods {
        let mut seconds = 0.0;
        let mut rmse = Vec::new();
        for layer in Layer::BOTH {
            let d = data.layer(layer);
            let started = Instant::now();
            let cv = m.cross_validate(d, &folds, &|_, _| {}).expect("cv");
            seconds += started.elapsed().as_secs_f64();
            let s = skincal::fit::evaluate::scores(&[(&cv.predictions, &d.targets)]);
            rmse.push(s.rmse);
        }
        if matches!(
            m.name(),
            MethodName::Lut | MethodName::Regression | MethodName::Mlp
        ) {
            paper_total += seconds;
        }
        println!(
            "  {:<17} LOO both layers {:>7.2} s   RMSE melanin {:.4} hemoglobin {:.4}",
            m.name().as_str(),
            seconds,
            rmse[0],
            rmse[1]
        );
    }
    println!("  lut + regression + mlp: {paper_total:.2} s (target <= 20 s)");
}
