//! Pigment separation speed, against its targets:
//! decomposition of a 12 Mpx 16-bit image (density computation included,
//! file I/O excluded) >= 250 Mpx/s on the lookup path and >= 100 Mpx/s with a
//! white image, and basis estimation on a 1 Mpx region <= 0.5 s, on the
//! project's 2-core machines.
//!
//! Run: `cargo bench --bench pigment` (prints its figures; nothing is asserted).

use std::hint::black_box;
use std::time::{Duration, Instant};

use skincal::capture::radiometry::densities;
use skincal::capture::{Radiometry, Region, Roi, WhiteReference};
use skincal::color::Transfer;
use skincal::pigment::{Decomposer, EstimationOptions, estimate_basis};
use skincal::sim::{SkinOptions, synthesize_skin};

const RUNS: usize = 7;

/// The allocator the `skincal` binary uses (see src/main.rs).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() {
    println!("threads: {}", rayon::current_num_threads());
    let t = Instant::now();
    let options = SkinOptions {
        width: 4000,
        height: 3000,
        ..SkinOptions::demo()
    };
    let skin = synthesize_skin(&options);
    let image = &skin.image;
    let mpx = image.pixel_count() as f64 / 1e6;
    println!(
        "synthetic 16-bit photo: {}x{} ({mpx:.1} Mpx) in {:.1} s",
        image.width,
        image.height,
        t.elapsed().as_secs_f64()
    );

    let mut radiometry = Radiometry::new(Transfer::Linear);
    radiometry.white = WhiteReference::Level([options.exposure; 3]);
    let decomposer = Decomposer::new(&options.basis);

    let (best, median) = time(|| {
        let dens = densities(image, &radiometry).expect("valid radiometry");
        black_box(dens.decompose(&decomposer, image.width, image.height));
    });
    println!(
        "decomposition, 16-bit lookup path (density + solve): best {:.0} Mpx/s, median {:.0} Mpx/s  [target >= 250]",
        mpx / best.as_secs_f64(),
        mpx / median.as_secs_f64()
    );

    let mut flat_field = radiometry.clone();
    flat_field.white = WhiteReference::Image(white_frame(image.width, image.height));
    let (best, median) = time(|| {
        let dens = densities(image, &flat_field).expect("valid radiometry");
        black_box(dens.decompose(&decomposer, image.width, image.height));
    });
    println!(
        "decomposition, white-image path (flat-field + ln + solve): best {:.0} Mpx/s, median {:.0} Mpx/s  [target >= 100]",
        mpx / best.as_secs_f64(),
        mpx / median.as_secs_f64()
    );

    let region = Region::new(
        image.width,
        image.height,
        Some(Roi {
            x: 1000,
            y: 1000,
            w: 1000,
            h: 1000,
        }),
        None,
    )
    .expect("ROI inside");
    let dens = densities(image, &radiometry).expect("valid radiometry");
    let (best, median) = time(|| {
        let samples = dens.sample(&region);
        black_box(estimate_basis(&samples, &EstimationOptions::default()).expect("separable"));
    });
    println!(
        "basis estimation, 1 Mpx region (sampling + PCA + FastICA on 200k + refinement + origin): best {:.3} s, median {:.3} s  [target <= 0.5]",
        best.as_secs_f64(),
        median.as_secs_f64()
    );
}

/// A uniform white reference at 0.9 of full scale with a gentle vignette.
fn white_frame(width: usize, height: usize) -> skincal::capture::RgbImage {
    let data = (0..width * height)
        .flat_map(|i| {
            let u = (i % width) as f32 / width as f32 - 0.5;
            let v = (i / width) as f32 / height as f32 - 0.5;
            let level = 0.9 * (1.0 - 0.2 * (u * u + v * v));
            [(level * 65535.0) as u16; 3]
        })
        .collect();
    skincal::capture::RgbImage {
        width,
        height,
        samples: skincal::capture::Samples::U16 {
            data,
            file_bits: 16,
        },
    }
}

/// Best and median wall time of `RUNS` runs after one warm-up.
fn time(mut f: impl FnMut()) -> (Duration, Duration) {
    f();
    let mut times: Vec<Duration> = (0..RUNS)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed()
        })
        .collect();
    times.sort();
    (times[0], times[RUNS / 2])
}
