//! Benchmark: `render` of a 12 Mpx skin photo to a 100 mm wide print at
//! 720 x 1200 dpi (target: <= 10 s on the 2-core machines).
//!
//! `cargo bench --bench render`. Timed: densities and decomposition of the
//! photo, resampling and prediction per printer dot, Floyd-Steinberg of the
//! 8 planes, encoding every plate and the manifest, and writing them to a
//! temporary directory. The calibration's baked table is synthetic (a
//! saturating ink response): rendering reads only the table.

use std::collections::BTreeMap;
use std::time::Instant;

use skincal::calibration::baked::{Axis, BakedTable};
use skincal::calibration::{
    Calibration, DeviceSetup, FORMAT, OUT_OF_RANGE_RULE, Producer, Range, SCHEMA_VERSION,
    Validation,
};
use skincal::capture::radiometry::densities;
use skincal::capture::{Radiometry, WhiteReference};
use skincal::chart::spec::StackSpec;
use skincal::color::{ProfileInfo, RenderingIntent, Transfer};
use skincal::fit::summary::TTestTable;
use skincal::fit::{MethodName, Scheme};
use skincal::pigment::Decomposer;
use skincal::render::{RenderSettings, render};
use skincal::sim::{SkinOptions, synthesize_skin};
use skincal::stats::TTestKind;

#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn calibration(basis: skincal::pigment::PigmentBasis) -> Calibration {
    let axis = |max| Axis {
        min: 0.0,
        max,
        count: 65,
    };
    let saturate = |c: f64, k: f64| (1.0 - (-k * c).exp()).clamp(0.0, 1.0);
    Calibration {
        format: FORMAT.into(),
        schema_version: SCHEMA_VERSION.into(),
        calibration: "bench".into(),
        version: 1,
        created: String::new(),
        producer: Producer {
            software: "bench".into(),
            git_commit: None,
        },
        note: None,
        device: DeviceSetup {
            printer: "bench".into(),
            ink_set: "bench".into(),
            clear_ink: "bench".into(),
            dpi: [720, 1200],
            profile: ProfileInfo {
                description: "built-in fallback".into(),
                path: None,
                sha256: None,
                md5: None,
                intent: RenderingIntent::Perceptual,
            },
            stack: StackSpec {
                n1: 1,
                n2: 2,
                n3: 2,
                white: true,
            },
        },
        basis,
        transfer: "linear".into(),
        range: Range {
            c_m: [0.0, 2.0],
            c_h: [0.0, 2.0],
        },
        selected_method: MethodName::Regression,
        models: BTreeMap::new(),
        baked: BakedTable::bake(axis(2.0), axis(2.0), |nodes| {
            nodes
                .iter()
                .map(|&(m, h)| {
                    (
                        [
                            saturate(m, 0.1),
                            saturate(m, 0.4),
                            saturate(m, 0.5),
                            saturate(m, 0.05),
                        ],
                        [saturate(h, 0.05), saturate(h, 0.6), saturate(h, 0.4), 0.0],
                    )
                })
                .collect()
        }),
        out_of_range: OUT_OF_RANGE_RULE.into(),
        validation: Validation {
            scheme: Scheme::LeaveOneOut,
            patches_used: 0,
            methods: Vec::new(),
            t_tests: TTestTable {
                kind: TTestKind::Paired,
                alpha: 0.05,
                correction: "holm".into(),
                comparisons: Vec::new(),
            },
        },
        provenance: BTreeMap::new(),
        accepted_modified: Vec::new(),
        grey: None,
        stacks: Vec::new(),
        refinements: Vec::new(),
        reachable: None,
        checksum: String::new(),
    }
}

fn main() {
    let options = SkinOptions {
        width: 4000,
        height: 3000,
        ..SkinOptions::demo()
    };
    let skin = synthesize_skin(&options);
    let mut radiometry = Radiometry::new(Transfer::Linear);
    radiometry.white = WhiteReference::Level([options.exposure; 3]);
    let cal = calibration(options.basis);
    let out = tempfile::tempdir().expect("temp dir");
    println!(
        "render benchmark: 12 Mpx photo -> 100 mm at 720 x 1200 dpi, {} threads",
        rayon::current_num_threads()
    );
    for run in 0..3 {
        let t = Instant::now();
        let dens = densities(&skin.image, &radiometry).expect("densities");
        let maps = dens.decompose(
            &Decomposer::new(&cal.basis),
            skin.image.width,
            skin.image.height,
        );
        let t_sep = t.elapsed().as_secs_f64();
        let job = render(
            &maps,
            &cal,
            &RenderSettings {
                width_mm: 100.0,
                stack: cal.device.stack,
                halftone: skincal::chart::ChartSpec::default_spec().halftone,
                source: "synthetic".into(),
                calibration_id: "bench@1".into(),
                original: None,
            },
        )
        .expect("render");
        let t_render = t.elapsed().as_secs_f64() - t_sep;
        let files: Vec<(std::path::PathBuf, Vec<u8>)> = job
            .files
            .into_iter()
            .map(|(n, b)| (out.path().join(format!("{run}-{n}")), b))
            .collect();
        let bytes: usize = files.iter().map(|f| f.1.len()).sum();
        skincal::io::write_all_atomic(&files).expect("write");
        let total = t.elapsed().as_secs_f64();
        println!(
            "  run {run}: separation {t_sep:.2} s, predict + halftone + encode {t_render:.2} s, write {:.2} s; total {total:.2} s ({} x {} dots, {:.0} MB) (target <= 10 s)",
            total - t_sep - t_render,
            job.manifest.chart.width_px,
            job.manifest.chart.height_px,
            bytes as f64 / 1e6
        );
    }
}
