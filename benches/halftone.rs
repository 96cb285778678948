//! Floyd–Steinberg speed against its targets: one plane
//! on one core >= 2x Pillow's C dithering (`convert('1')`, 190-195 Mpx/s on
//! these machines: `benches/compare.sh` measures it in the same run), the
//! wavefront on every core for one plane, and planes side by side.
//!
//! Run: `cargo bench --bench halftone` (prints its figures; nothing is asserted).

use std::hint::black_box;
use std::time::Instant;

use rayon::prelude::*;
use skincal::halftone::{Modulation, Scan, diffuse, diffuse_modulated, diffuse_wavefront};

fn main() {
    // One plane of the default chart: ~200 mm square at 720 x 1200 dpi.
    let (w, h) = (5669usize, 9449usize);
    let mpx = (w * h) as f64 / 1e6;
    // Patch-like content: flat 5 mm tiles of varying coverage, computed once
    // so that the figures are the diffusion's own (as Pillow's are: it
    // dithers an image already in memory); a row is then a copy.
    let tile = |x: usize, y: usize| {
        let (tx, ty) = (x / 142, y / 236);
        (((tx * 31 + ty * 17) % 97) as u32 * 65535 / 96) as u16
    };
    let plane: Vec<u16> = (0..w * h).map(|i| tile(i % w, i / w)).collect();
    let fill = |y: usize, row: &mut [u16]| row.copy_from_slice(&plane[y * w..(y + 1) * w]);
    for scan in [Scan::Raster, Scan::Serpentine] {
        let mut best = f64::MAX;
        for _ in 0..3 {
            let t = Instant::now();
            black_box(diffuse(w, h, scan, fill));
            best = best.min(t.elapsed().as_secs_f64());
        }
        println!(
            "Floyd-Steinberg {scan:?}, one plane {w}x{h} ({mpx:.1} Mpx), one core: {:.0} Mpx/s  [target >= 2x Pillow]",
            mpx / best
        );
    }
    // Every plate of a chart or print job is screened with its own threshold
    // noise (the default spec's 0.25): the cost of drawing it.
    let mut best = f64::MAX;
    for _ in 0..3 {
        let t = Instant::now();
        let m = Modulation {
            seed: 1,
            amplitude: 0.25,
        };
        black_box(diffuse_modulated(w, h, Scan::Raster, m, fill));
        best = best.min(t.elapsed().as_secs_f64());
    }
    println!(
        "Floyd-Steinberg Raster with threshold noise 0.25, one plane, one core: {:.0} Mpx/s",
        mpx / best
    );
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut best = f64::MAX;
    for _ in 0..3 {
        let t = Instant::now();
        black_box(diffuse_wavefront(w, h, Scan::Raster, threads, fill));
        best = best.min(t.elapsed().as_secs_f64());
    }
    println!(
        "Floyd-Steinberg Raster, one plane, wavefront on {threads} threads: {:.0} Mpx/s",
        mpx / best
    );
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
