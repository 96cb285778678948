//! Floyd–Steinberg speed against the target issue's reference: >= 186 Mpx/s
//! per plane on one core (Pillow's C dithering measured 186 Mpx/s on these
//! machines), planes in parallel.
//!
//! Run: `cargo bench --bench halftone` (prints its figures; nothing is asserted).

use std::hint::black_box;
use std::time::Instant;

use rayon::prelude::*;
use skincal::halftone::{Scan, diffuse};

fn main() {
    // One plane of the default chart: ~200 mm square at 720 x 1200 dpi.
    let (w, h) = (5669usize, 9449usize);
    let mpx = (w * h) as f64 / 1e6;
    // Patch-like content: flat 5 mm tiles of varying coverage.
    let fill = |y: usize, row: &mut [u16]| {
        let ty = y / 236;
        for (x, v) in row.iter_mut().enumerate() {
            let tx = x / 142;
            *v = (((tx * 31 + ty * 17) % 97) as u32 * 65535 / 96) as u16;
        }
    };
    for scan in [Scan::Raster, Scan::Serpentine] {
        let mut best = f64::MAX;
        for _ in 0..3 {
            let t = Instant::now();
            black_box(diffuse(w, h, scan, fill));
            best = best.min(t.elapsed().as_secs_f64());
        }
        println!(
            "Floyd-Steinberg {scan:?}, one plane {w}x{h} ({mpx:.1} Mpx), one core: {:.0} Mpx/s  [reference 186]",
            mpx / best
        );
    }
    let planes = 10;
    let t = Instant::now();
    let out: Vec<_> = (0..planes)
        .into_par_iter()
        .map(|_| diffuse(w, h, Scan::Raster, fill))
        .collect();
    black_box(out);
    let s = t.elapsed().as_secs_f64();
    println!(
        "{planes} planes in parallel on {} threads: {:.2} s, {:.0} Mpx/s in all",
        rayon::current_num_threads(),
        s,
        planes as f64 * mpx / s
    );
}
