//! One separable filter for planar images of `f32` or `f64` (row-major,
//! one value per pixel): a 1-D kernel along the rows, then the same kernel
//! along the columns, with the edge rule the caller names; and the sampled
//! Gaussian kernels the virtual lab blurs with.
//!
//! Every output is summed the same way, whatever the edge rule: from zero,
//! adding `kernel[t] · source` for the taps `t` in kernel order (first tap
//! first), each tap's source picked by the edge rule ([`Edge::Zero`] leaves
//! the taps outside the plane out of the sum). The columns then filter the
//! rows' result the same way. So a result does not depend on threads, and
//! the callers that each had their own copy of this loop keep their numbers:
//! the same taps, sources and order. (Some copies summed with
//! `Iterator::sum`, which starts from −0.0: the two starts differ only for
//! an output whose every term is −0.0, which those callers' non-negative
//! planes and positive kernels cannot make; for every other output the
//! sums are bit-identical.)
//!
//! Hand-written: no crate in the project's dependencies filters planar
//! `f32`/`f64` data with a caller's kernel and these edge rules.
//! `image::imageops::blur` works on `ImageBuffer` pixels converted to `f32`
//! (no `f64`), picks its kernel's length from σ by its own rule (not the
//! `⌈3σ⌉` radius, nor the given kernels of S-CIELAB), takes no kernel of
//! the caller's (its separable core is private to the crate), only clamps
//! at the edges (no mirror, no zero outside) and sums in its own order, so
//! every caller's figures would change; `filter3x3` is 3 × 3 only.
//! nalgebra's `convolve_*` are 1-D on vectors with zero padding, and
//! ndarray has no convolution.

use std::ops::{Add, Mul};

use rayon::prelude::*;

/// A value the filter works on: `f32` or `f64`.
pub trait Sample: Copy + Send + Sync + Add<Output = Self> + Mul<Output = Self> {
    /// `+0.0`, where every sum starts.
    const ZERO: Self;
}

impl Sample for f32 {
    const ZERO: Self = 0.0;
}

impl Sample for f64 {
    const ZERO: Self = 0.0;
}

/// What a tap that falls outside the plane reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Edge {
    /// The nearest pixel inside: the index clamped to `0..n`.
    Clamp,
    /// The plane mirrored about its edge, the edge pixel repeated
    /// (`-1 → 0`, `-2 → 1`, `n → n − 1`), again until inside.
    Mirror,
    /// Nothing: the tap is left out of the sum (zero outside the plane).
    Zero,
}

/// Index `i` of a line `n` long under `edge`; `None` for a tap left out.
fn source(i: isize, n: usize, edge: Edge) -> Option<usize> {
    let n = n as isize;
    if (0..n).contains(&i) {
        return Some(i as usize);
    }
    match edge {
        Edge::Clamp => Some(i.clamp(0, n - 1) as usize),
        Edge::Mirror => {
            let mut i = i;
            while i < 0 || i >= n {
                i = if i < 0 { -i - 1 } else { 2 * n - i - 1 };
            }
            Some(i as usize)
        }
        Edge::Zero => None,
    }
}

/// `out[x] = Σ_t kernel[t] · line[x + t − shift]`, taps in order, the
/// sources outside `line` by `edge`.
fn filter_line<T: Sample>(line: &[T], out: &mut [T], kernel: &[T], shift: usize, edge: Edge) {
    let (n, m) = (line.len() as isize, out.len() as isize);
    out.fill(T::ZERO);
    for (t, &k) in kernel.iter().enumerate() {
        let offset = t as isize - shift as isize;
        // The outputs whose source lies inside the line: a contiguous run.
        let lo = (-offset).clamp(0, m) as usize;
        let hi = ((n - offset).clamp(0, m) as usize).max(lo);
        if lo < hi {
            let from = (lo as isize + offset) as usize;
            for (o, &v) in out[lo..hi].iter_mut().zip(&line[from..]) {
                *o = *o + k * v;
            }
        }
        if edge != Edge::Zero {
            for x in (0..lo).chain(hi..out.len()) {
                let s = source(x as isize + offset, line.len(), edge).expect("inside");
                out[x] = out[x] + k * line[s];
            }
        }
    }
}

/// The plane `width × height` filtered by `kernel` (odd length, its centre
/// tap on the pixel) along the rows and then the columns, the same size,
/// taps outside the plane by `edge`. An empty plane gives an empty one.
pub fn separable<T: Sample>(
    plane: &[T],
    width: usize,
    height: usize,
    kernel: &[T],
    edge: Edge,
) -> Vec<T> {
    assert_eq!(plane.len(), width * height, "plane size");
    let mut out = vec![T::ZERO; plane.len()];
    if !plane.is_empty() {
        let rows = filter_rows(plane, width, kernel, edge);
        filter_columns(&rows, &mut out, width, height, kernel, edge);
    }
    out
}

/// [`separable`] into the plane itself (one plane of scratch, not two).
pub fn separable_in_place<T: Sample>(
    plane: &mut [T],
    width: usize,
    height: usize,
    kernel: &[T],
    edge: Edge,
) {
    assert_eq!(plane.len(), width * height, "plane size");
    if !plane.is_empty() {
        let rows = filter_rows(plane, width, kernel, edge);
        filter_columns(&rows, plane, width, height, kernel, edge);
    }
}

/// Every row of `plane` (rows `width` long, `width` > 0) filtered, same size.
fn filter_rows<T: Sample>(plane: &[T], width: usize, kernel: &[T], edge: Edge) -> Vec<T> {
    let mut rows = vec![T::ZERO; plane.len()];
    rows.par_chunks_mut(width)
        .zip(plane.par_chunks(width))
        .for_each(|(out, line)| filter_line(line, out, kernel, kernel.len() / 2, edge));
    rows
}

/// `out` = the columns of `rows` filtered, row by row of the output: each
/// output row sums the kernel's rows in kernel order.
fn filter_columns<T: Sample>(
    rows: &[T],
    out: &mut [T],
    width: usize,
    height: usize,
    kernel: &[T],
    edge: Edge,
) {
    let r = (kernel.len() / 2) as isize;
    out.par_chunks_mut(width).enumerate().for_each(|(y, line)| {
        line.fill(T::ZERO);
        for (t, &k) in kernel.iter().enumerate() {
            if let Some(sy) = source(y as isize + t as isize - r, height, edge) {
                for (o, &v) in line.iter_mut().zip(&rows[sy * width..(sy + 1) * width]) {
                    *o = *o + k * v;
                }
            }
        }
    });
}

/// The plane `width × height` filtered by `kernel` along the rows and then
/// the columns where the kernel lies wholly inside it: output pixel `(x, y)`
/// sums the input's `(x .. x + len, y .. y + len)`, so the output is
/// `(width − len + 1) × (height − len + 1)` (empty when the kernel is longer
/// than a side). Row-major, that width.
pub fn separable_valid<T: Sample>(
    plane: &[T],
    width: usize,
    height: usize,
    kernel: &[T],
) -> Vec<T> {
    assert_eq!(plane.len(), width * height, "plane size");
    let len = kernel.len();
    if len == 0 || width < len || height < len {
        return Vec::new();
    }
    let (ow, oh) = (width - len + 1, height - len + 1);
    let mut rows = vec![T::ZERO; ow * height];
    rows.par_chunks_mut(ow)
        .zip(plane.par_chunks(width))
        .for_each(|(out, line)| filter_line(line, out, kernel, 0, Edge::Zero));
    let mut out = vec![T::ZERO; ow * oh];
    out.par_chunks_mut(ow).enumerate().for_each(|(y, line)| {
        for (t, &k) in kernel.iter().enumerate() {
            let sy = y + t;
            for (o, &v) in line.iter_mut().zip(&rows[sy * ow..(sy + 1) * ow]) {
                *o = *o + k * v;
            }
        }
    });
    out
}

/// The precision a sampled Gaussian's taps are evaluated in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Taps {
    /// σ, the radius and `exp` in `f32` (the synthetic skin's texture and
    /// its dermis point spread).
    F32,
    /// σ, the radius and `exp` in `f64`, each tap rounded to `f32` (the
    /// camera lens of print-photo).
    F64,
}

/// A sampled Gaussian of standard deviation `sigma` taps (> 0):
/// `exp(−i² / (2σ²))` at `i = −r..=r`, `r = ⌈3σ⌉`, evaluated as `taps`
/// says, then divided by its sum (in `f32`), so it sums to 1 up to rounding.
pub fn gaussian_kernel(sigma: f64, taps: Taps) -> Vec<f32> {
    let raw: Vec<f32> = match taps {
        Taps::F32 => {
            let sigma = sigma as f32;
            let r = (3.0 * sigma).ceil() as isize;
            (-r..=r)
                .map(|i| (-(i * i) as f32 / (2.0 * sigma * sigma)).exp())
                .collect()
        }
        Taps::F64 => {
            let r = (3.0 * sigma).ceil() as isize;
            (-r..=r)
                .map(|i| (-(i * i) as f64 / (2.0 * sigma * sigma)).exp() as f32)
                .collect()
        }
    };
    let sum: f32 = raw.iter().sum();
    raw.into_iter().map(|v| v / sum).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    // A 3 × 2 plane and the kernel [1, 2, 1] / 4 (exact in binary).
    const PLANE: [f64; 6] = [1.0, 2.0, 4.0, 8.0, 16.0, 32.0];
    const KERNEL: [f64; 3] = [0.25, 0.5, 0.25];

    #[test]
    fn clamp_repeats_the_edge_pixel() {
        // Rows: [1,2,4] → [(1+2+2)/4, (1+4+4)/4, (2+8+4)/4] = [1.25, 2.25, 3.5];
        // [8,16,32] → [10, 18, 28]. Columns, clamped (row 0 twice above it,
        // row 1 twice below): (3a + b)/4 and (a + 3b)/4.
        let out = separable(&PLANE, 3, 2, &KERNEL, Edge::Clamp);
        assert_eq!(out, vec![3.4375, 6.1875, 9.625, 7.8125, 14.0625, 21.875]);
    }

    #[test]
    fn mirror_reflects_about_the_edge_pixel() {
        // The line [2, 6] mirrors as ... 6 2 | 2 6 | 6 2 ...; the kernel
        // [1, 4, 6, 4, 1] / 16 reads, at x = 0, indices -2..=2 → 6 2 2 6 6:
        // (6 + 8 + 12 + 24 + 6) / 16 = 3.5; at x = 1, -1..=3 → 2 2 6 6 2:
        // (2 + 8 + 36 + 24 + 2) / 16 = 4.5. One row: the columns read it
        // five times, and the taps sum to 1.
        let k = [1.0 / 16.0, 4.0 / 16.0, 6.0 / 16.0, 4.0 / 16.0, 1.0 / 16.0];
        assert_eq!(
            separable(&[2.0, 6.0], 2, 1, &k, Edge::Mirror),
            vec![3.5, 4.5]
        );
        // Clamped it reads 2 2 2 6 6 → 52 / 16 and 2 2 6 6 6 → 76 / 16.
        assert_eq!(
            separable(&[2.0, 6.0], 2, 1, &k, Edge::Clamp),
            vec![3.25, 4.75]
        );
    }

    #[test]
    fn zero_leaves_out_the_taps_outside() {
        // Rows: [1,2,4] → [(2+2)/4, (1+4+4)/4, (2+8)/4] = [1, 2.25, 2.5];
        // [8,16,32] → [(16+16)/4, 18, (16+64)/4] = [8, 18, 20].
        // Columns: a/2 + b/4 above, a/4 + b/2 below.
        let out = separable(&PLANE, 3, 2, &KERNEL, Edge::Zero);
        assert_eq!(out, vec![2.5, 5.625, 6.25, 4.25, 9.5625, 10.625]);
    }

    #[test]
    fn valid_keeps_only_the_inside() {
        // 4 × 3, kernel [1, 1] (2 taps): output 3 × 2 of 2 × 2 box sums.
        let plane: Vec<f32> = (0..12).map(|v| v as f32).collect();
        let out = separable_valid(&plane, 4, 3, &[1.0f32, 1.0]);
        assert_eq!(out, vec![10.0, 14.0, 18.0, 26.0, 30.0, 34.0]);
        assert!(separable_valid(&plane, 4, 3, &[1.0f32; 5]).is_empty());
    }

    #[test]
    fn a_kernel_longer_than_the_plane_still_reads_by_the_edge_rule() {
        // One pixel, 5 taps summing to 1: every tap reads the pixel (clamp,
        // mirror), or only the centre does (zero).
        let k = [0.125f64, 0.125, 0.5, 0.125, 0.125];
        assert_eq!(separable(&[8.0], 1, 1, &k, Edge::Clamp), vec![8.0]);
        assert_eq!(separable(&[8.0], 1, 1, &k, Edge::Mirror), vec![8.0]);
        assert_eq!(separable(&[8.0], 1, 1, &k, Edge::Zero), vec![2.0]);
        assert!(separable::<f32>(&[], 0, 0, &[1.0], Edge::Clamp).is_empty());
    }

    #[test]
    fn gaussian_kernel_has_radius_3_sigma_and_sums_to_one() {
        // σ = 1: r = 3, taps e^{-i²/2}: e^0 = 1, e^-0.5, e^-2, e^-4.5.
        let raw = [
            (-4.5f64).exp(),
            (-2.0f64).exp(),
            (-0.5f64).exp(),
            1.0,
            (-0.5f64).exp(),
            (-2.0f64).exp(),
            (-4.5f64).exp(),
        ];
        let sum: f64 = raw.iter().sum(); // 2.50662... ≈ √(2π)
        for taps in [Taps::F32, Taps::F64] {
            let k = gaussian_kernel(1.0, taps);
            assert_eq!(k.len(), 7);
            for (a, b) in k.iter().zip(raw) {
                assert!(
                    (*a as f64 - b / sum).abs() < 1e-6,
                    "{taps:?}: {a} vs {}",
                    b / sum
                );
            }
            assert_eq!(k[0], k[6]);
            assert!((k.iter().map(|v| *v as f64).sum::<f64>() - 1.0).abs() < 1e-6);
        }
        // σ = 0.4: r = ⌈1.2⌉ = 2.
        assert_eq!(gaussian_kernel(0.4, Taps::F64).len(), 5);
    }

    #[test]
    fn in_place_equals_the_copy() {
        let plane: Vec<f32> = (0..35).map(|i| ((i * 7 % 11) as f32).sqrt()).collect();
        let k = gaussian_kernel(1.3, Taps::F64);
        let mut p = plane.clone();
        separable_in_place(&mut p, 7, 5, &k, Edge::Clamp);
        assert_eq!(p, separable(&plane, 7, 5, &k, Edge::Clamp));
    }

    /// The copies this filter replaced, verbatim but for their signatures:
    /// its results must be theirs, bit for bit, on the kind of data each
    /// filtered.
    mod replaced {
        use rayon::prelude::*;

        /// `sim::print_photo::gaussian_blur` (clamped; sums by `Iterator::sum`).
        pub fn print_photo(map: &mut [f32], w: usize, h: usize, sigma: f64) {
            let r = (3.0 * sigma).ceil() as isize;
            let mut kernel: Vec<f32> = (-r..=r)
                .map(|i| (-(i * i) as f64 / (2.0 * sigma * sigma)).exp() as f32)
                .collect();
            let sum: f32 = kernel.iter().sum();
            kernel.iter_mut().for_each(|k| *k /= sum);
            let mut tmp = vec![0.0f32; map.len()];
            tmp.par_chunks_mut(w).enumerate().for_each(|(y, out)| {
                let row = &map[y * w..(y + 1) * w];
                for x in 0..w {
                    out[x] = (-r..=r)
                        .map(|i| {
                            kernel[(i + r) as usize]
                                * row[(x as isize + i).clamp(0, w as isize - 1) as usize]
                        })
                        .sum();
                }
            });
            map.par_chunks_mut(w).enumerate().for_each(|(y, out)| {
                for x in 0..w {
                    out[x] = (-r..=r)
                        .map(|i| {
                            kernel[(i + r) as usize]
                                * tmp[(y as isize + i).clamp(0, h as isize - 1) as usize * w + x]
                        })
                        .sum();
                }
            });
        }

        /// `sim::skin_texture::gaussian_kernel`.
        pub fn texture_kernel(sigma: f32) -> Vec<f32> {
            let r = (3.0 * sigma).ceil() as isize;
            let k: Vec<f32> = (-r..=r)
                .map(|i| (-(i * i) as f32 / (2.0 * sigma * sigma)).exp())
                .collect();
            let s: f32 = k.iter().sum();
            k.into_iter().map(|v| v / s).collect()
        }

        /// `sim::skin_render::blur` (mirrored).
        pub fn skin_render(plane: &[f32], w: usize, h: usize, kernel: &[f32]) -> Vec<f32> {
            let r = (kernel.len() / 2) as isize;
            let mirror = |i: isize, n: usize| -> usize {
                let n = n as isize;
                let mut i = i;
                while i < 0 || i >= n {
                    i = if i < 0 { -i - 1 } else { 2 * n - i - 1 };
                }
                i as usize
            };
            let mut rows = vec![0.0f32; w * h];
            rows.par_chunks_mut(w).enumerate().for_each(|(y, out)| {
                let src = &plane[y * w..(y + 1) * w];
                for (x, o) in out.iter_mut().enumerate() {
                    *o = kernel
                        .iter()
                        .enumerate()
                        .map(|(k, kv)| kv * src[mirror(x as isize + k as isize - r, w)])
                        .sum();
                }
            });
            let mut out = vec![0.0f32; w * h];
            out.par_chunks_mut(w).enumerate().for_each(|(y, out)| {
                for (k, kv) in kernel.iter().enumerate() {
                    let yy = mirror(y as isize + k as isize - r, h);
                    for (o, s) in out.iter_mut().zip(&rows[yy * w..(yy + 1) * w]) {
                        *o += kv * s;
                    }
                }
            });
            out
        }

        /// The filtering of `sim::skin_texture::smooth_noise` (valid part only).
        pub fn smooth_noise(white: &[f32], pw: usize, ph: usize, kernel: &[f32]) -> Vec<f32> {
            let dot = |a: &[f32], b: &[f32]| -> f32 { a.iter().zip(b).map(|(x, y)| x * y).sum() };
            let r = kernel.len() / 2;
            let (cw, ch) = (pw - 2 * r, ph - 2 * r);
            let mut rows = vec![0.0f32; cw * ph];
            for y in 0..ph {
                let src = &white[y * pw..(y + 1) * pw];
                for x in 0..cw {
                    rows[y * cw + x] = dot(&src[x..x + kernel.len()], kernel);
                }
            }
            let mut lattice = vec![0.0f32; cw * ch];
            for y in 0..ch {
                for x in 0..cw {
                    let mut s = 0.0;
                    for (k, kv) in kernel.iter().enumerate() {
                        s += rows[(y + k) * cw + x] * kv;
                    }
                    lattice[y * cw + x] = s;
                }
            }
            lattice
        }

        /// `color::scielab::convolve_separable` (zero outside).
        pub fn scielab(plane: &[f64], width: usize, height: usize, kernel: &[f64]) -> Vec<f64> {
            let r = kernel.len() / 2;
            let width = width.max(1);
            let mut rows = vec![0.0; plane.len()];
            rows.par_chunks_mut(width)
                .zip(plane.par_chunks(width))
                .for_each(|(out, line)| {
                    for (t, &weight) in kernel.iter().enumerate() {
                        let (lo, hi) = (
                            r.saturating_sub(t),
                            (width + r).saturating_sub(t).min(width),
                        );
                        if lo >= hi {
                            continue;
                        }
                        let from = lo + t - r;
                        for (o, v) in out[lo..hi].iter_mut().zip(&line[from..from + hi - lo]) {
                            *o += weight * v;
                        }
                    }
                });
            let mut out = vec![0.0; plane.len()];
            out.par_chunks_mut(width).enumerate().for_each(|(y, line)| {
                let lo = y.saturating_sub(r);
                let hi = (y + r).min(height - 1);
                for k in lo..=hi {
                    let weight = kernel[k + r - y];
                    for (o, v) in line.iter_mut().zip(&rows[k * width..(k + 1) * width]) {
                        *o += weight * v;
                    }
                }
            });
            out
        }
    }

    /// Seeded values in `lo..hi`, with some exact zeros.
    fn values(n: usize, seed: u64, lo: f64, hi: f64) -> Vec<f64> {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
        (0..n)
            .map(|_| {
                if rng.gen_bool(0.1) {
                    0.0
                } else {
                    rng.gen_range(lo..hi)
                }
            })
            .collect()
    }

    fn bits32(v: &[f32]) -> Vec<u32> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    #[test]
    fn the_replaced_copies_give_the_same_bits() {
        for (w, h, sigma) in [(37, 23, 0.7), (64, 9, 2.4), (5, 41, 6.3), (3, 3, 1.9)] {
            let plane: Vec<f32> = values(w * h, 1, 0.0, 1.0)
                .iter()
                .map(|&v| v as f32)
                .collect();
            // print-photo's lens blur.
            let mut old = plane.clone();
            replaced::print_photo(&mut old, w, h, sigma);
            let mut new = plane.clone();
            separable_in_place(
                &mut new,
                w,
                h,
                &gaussian_kernel(sigma, Taps::F64),
                Edge::Clamp,
            );
            assert_eq!(bits32(&old), bits32(&new), "print_photo {w}x{h} σ {sigma}");
            // The skin's kernel and its dermis blur.
            let k = gaussian_kernel(sigma as f32 as f64, Taps::F32);
            assert_eq!(bits32(&k), bits32(&replaced::texture_kernel(sigma as f32)));
            assert_eq!(
                bits32(&replaced::skin_render(&plane, w, h, &k)),
                bits32(&separable(&plane, w, h, &k, Edge::Mirror)),
                "skin_render {w}x{h} σ {sigma}"
            );
            // smooth_noise's white noise (signed).
            let white: Vec<f32> = values(w * h, 2, -3.0, 3.0)
                .iter()
                .map(|&v| v as f32)
                .collect();
            if w >= k.len() && h >= k.len() {
                assert_eq!(
                    bits32(&replaced::smooth_noise(&white, w, h, &k)),
                    bits32(&separable_valid(&white, w, h, &k)),
                    "smooth_noise {w}x{h} σ {sigma}"
                );
            }
            // S-CIELAB's opponent planes (signed, f64) and a kernel with
            // weights of every size.
            let opponent = values(w * h, 3, -1.0, 1.0);
            let r = (sigma * 2.0).ceil() as isize;
            let raw: Vec<f64> = (-r..=r)
                .map(|x| (-0.5 * (x as f64 / sigma).powi(2)).exp())
                .collect();
            let total: f64 = raw.iter().sum();
            let kd: Vec<f64> = raw.iter().map(|v| v / total).collect();
            let old = replaced::scielab(&opponent, w, h, &kd);
            let new = separable(&opponent, w, h, &kd, Edge::Zero);
            assert_eq!(
                old.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                new.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                "scielab {w}x{h} σ {sigma}"
            );
        }
    }
}
