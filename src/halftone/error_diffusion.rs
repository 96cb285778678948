//! Floyd–Steinberg error diffusion (Floyd & Steinberg 1976, "An adaptive
//! algorithm for spatial greyscale", Proc. SID 17(2)): each pixel is set where
//! its value plus the diffused error reaches one half, and the quantisation
//! error goes 7/16 to the next pixel, 3/16 below-behind, 5/16 below and 1/16
//! below-ahead. Serpentine scanning (Ulichney 1987, "Digital Halftoning")
//! reverses every other row, mirroring the weights, to break up the
//! directional "worm" texture of a raster scan.
//!
//! Hand-written: no crate dithers to packed bits at this speed with a
//! row-streaming input (a full-resolution contone plane of the chart would
//! need gigabytes). The arithmetic is fixed point, 0..=65535 per pixel; the
//! four error shares are computed so that they sum exactly to the error, so
//! no tone is lost to rounding. The loops are in [`super::kernel`]; a raster
//! scan runs two rows per loop there, and on several cores in
//! [`super::wavefront`].

use super::bitplane::BitPlane;
use super::kernel::{ForwardRow, PairRows, ThresholdNoise, backward_row, forward_span, pair_span};

/// Threshold modulation of the error diffusion (Ulichney 1987, "Digital
/// Halftoning", ch. 8: a random threshold breaks up the regular textures of
/// Floyd–Steinberg at simple tones). Its purpose here is independence:
/// plates with their own seeds place their dots independently, so two inks
/// overlap as often as chance says (Demichel) wherever they are printed,
/// instead of coinciding where their tones match. The error fed forward is
/// the same as without it, so every plane keeps its tone.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Modulation {
    /// Seed of the plane's noise (two planes with different seeds get
    /// independent noise; the same seed, the same bytes).
    pub seed: u64,
    /// Half-width of the uniform threshold offsets, as a fraction of full
    /// coverage (0 = plain Floyd–Steinberg; at most 0.5).
    pub amplitude: f64,
}

impl Modulation {
    /// No modulation: plain Floyd–Steinberg.
    pub const NONE: Modulation = Modulation {
        seed: 0,
        amplitude: 0.0,
    };

    /// The noise of row `y`.
    pub(super) fn row(&self, y: usize) -> ThresholdNoise {
        let amplitude = (self.amplitude.clamp(0.0, 0.5) * 65535.0).round() as i32;
        ThresholdNoise::for_row(self.seed, y, amplitude)
    }

    /// The same modulation with the seed of plane `plane` derived from this one.
    pub fn for_plane(&self, plane: u64) -> Modulation {
        Modulation {
            seed: mix(self.seed ^ mix(plane.wrapping_add(1))),
            ..*self
        }
    }
}

/// SplitMix64's finaliser (Steele, Lea & Flood 2014, "Fast splittable
/// pseudorandom number generators", OOPSLA): a well-mixed 64-bit hash.
pub(super) fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Scan order of the rows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Scan {
    /// Every row left to right.
    #[default]
    Raster,
    /// Even rows left to right, odd rows right to left.
    Serpentine,
}

/// Diffuses a plane whose rows are produced on demand: `fill_row(y, row)`
/// writes the coverage of row `y` (0 = no ink, 65535 = full) into `row`,
/// once per row, top to bottom. Memory: three rows of input and error and
/// the output, never the whole contone plane.
pub fn diffuse<F: FnMut(usize, &mut [u16])>(
    width: usize,
    height: usize,
    scan: Scan,
    fill_row: F,
) -> BitPlane {
    diffuse_modulated(width, height, scan, Modulation::NONE, fill_row)
}

/// [`diffuse`] with the threshold modulated by `modulation`'s noise.
pub fn diffuse_modulated<F: FnMut(usize, &mut [u16])>(
    width: usize,
    height: usize,
    scan: Scan,
    modulation: Modulation,
    mut fill_row: F,
) -> BitPlane {
    let mut out = BitPlane::new(width, height);
    if width == 0 {
        // No pixels, no rows to hand out (`rows_mut` yields none).
        return out;
    }
    let mut upper = vec![0u16; width];
    let mut lower = vec![0u16; width];
    // Error rows with one guard cell on each side: cell x + 1 belongs to pixel x.
    let mut above = vec![0i32; width + 2];
    let mut below = vec![0i32; width + 2];
    let mut rows = out.rows_mut();
    let mut y = 0;
    while y < height {
        fill_row(y, &mut upper);
        let bits = rows.next().expect("a row per y");
        if scan == Scan::Serpentine && y % 2 == 1 {
            backward_row(&upper, &above, &mut below, bits, modulation.row(y));
            y += 1;
        } else if scan == Scan::Raster && y + 1 < height && width >= 2 {
            fill_row(y + 1, &mut lower);
            let bits_lower = rows.next().expect("a row per y");
            let mut state = PairRows::new([modulation.row(y), modulation.row(y + 1)]);
            pair_span(
                [&upper, &lower],
                0..width,
                &above[..],
                &mut below[..],
                [bits, bits_lower],
                &mut state,
            );
            y += 2;
        } else {
            let mut state = ForwardRow::new(modulation.row(y));
            forward_span(
                &upper,
                0..width,
                &above[..],
                &mut below[..],
                bits,
                &mut state,
            );
            y += 1;
        }
        std::mem::swap(&mut above, &mut below);
    }
    out
}

/// Diffuses a plane of coverages 0..1 (row-major; values are clamped).
///
/// ```
/// use skincal::halftone::{Scan, diffuse_f32};
///
/// // A 25 % grey: a quarter of the dots are set.
/// let plane = diffuse_f32(&vec![0.25; 64 * 64], 64, 64, Scan::Raster);
/// assert!((plane.coverage(0, 0, 64, 64) - 0.25).abs() < 0.01);
/// ```
pub fn diffuse_f32(plane: &[f32], width: usize, height: usize, scan: Scan) -> BitPlane {
    diffuse(width, height, scan, |y, row| {
        for (o, &v) in row.iter_mut().zip(&plane[y * width..(y + 1) * width]) {
            *o = (v.clamp(0.0, 1.0) * 65535.0).round() as u16;
        }
    })
}

/// Diffuses a plane of 8-bit coverages (255 = full ink).
pub fn diffuse_u8(plane: &[u8], width: usize, height: usize, scan: Scan) -> BitPlane {
    diffuse(width, height, scan, |y, row| {
        for (o, &v) in row.iter_mut().zip(&plane[y * width..(y + 1) * width]) {
            *o = v as u16 * 257;
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tone_is_preserved_across_the_range() {
        let (w, h) = (256, 256);
        for i in 0..=40 {
            let level = i as f32 / 40.0;
            for scan in [Scan::Raster, Scan::Serpentine] {
                let plane = diffuse_f32(&vec![level; w * h], w, h, scan);
                // Away from the edges, where the error has had room to settle.
                let got = plane.coverage(16, 16, w - 16, h - 16);
                assert!(
                    (got - level as f64).abs() < 0.005,
                    "{scan:?} level {level}: coverage {got}"
                );
            }
        }
    }

    #[test]
    fn textbook_case_by_hand() {
        // Input (3 x 2), coverage: row 0 = 0.6 0.3 0.2, row 1 = 0.4 0.4 0.4.
        // Raster scan, threshold 0.5, errors in exact sixteenths of coverage:
        // (0,0): 0.6 -> dot, e = -0.4: right -0.175, below 0 n/a(left), below -0.125, below-right -0.025
        // (1,0): 0.3 - 0.175 = 0.125 -> none, e = 0.125: right +0.0546875,
        //        below-left +0.0234375, below +0.0390625, below-right +0.0078125
        // (2,0): 0.2 + 0.0546875 = 0.2546875 -> none, e = 0.2546875: below-left +0.0477539,
        //        below +0.0795898
        // (0,1): 0.4 - 0.125 + 0.0234375 = 0.2984375 -> none, e -> right +0.1305664
        // (1,1): 0.4 - 0.025 + 0.0390625 + 0.0477539 + 0.1305664 = 0.5923828 -> dot
        // (2,1): 0.4 + 0.0078125 + 0.0795898 + 7/16 * (0.5923828 - 1) = 0.3090... -> none
        let plane = diffuse_f32(&[0.6, 0.3, 0.2, 0.4, 0.4, 0.4], 3, 2, Scan::Raster);
        let bits: Vec<bool> = (0..2)
            .flat_map(|y| (0..3).map(move |x| (x, y)))
            .map(|(x, y)| plane.get(x, y))
            .collect();
        assert_eq!(bits, [true, false, false, false, true, false]);
    }

    #[test]
    fn serpentine_differs_from_raster_only_from_the_second_row() {
        let (w, h) = (64, 8);
        let plane: Vec<f32> = (0..w * h)
            .map(|i| ((i * 37) % 101) as f32 / 100.0)
            .collect();
        let raster = diffuse_f32(&plane, w, h, Scan::Raster);
        let serp = diffuse_f32(&plane, w, h, Scan::Serpentine);
        // Row 0 is scanned the same way by both.
        assert_eq!(&raster.as_bytes()[..8], &serp.as_bytes()[..8]);
        assert_ne!(raster.as_bytes()[8..], serp.as_bytes()[8..]);
        // Mirroring the input and the odd rows' direction mirrors a serpentine
        // scan that starts right to left: check one row of that symmetry.
        let single: Vec<f32> = (0..w).map(|i| (i % 7) as f32 / 7.0).collect();
        let fwd = diffuse_f32(&single, w, 1, Scan::Raster);
        let mirrored: Vec<f32> = single.iter().rev().copied().collect();
        let rev = diffuse_f32(&mirrored, w, 1, Scan::Raster);
        for x in 0..w {
            assert_eq!(fwd.get(x, 0), rev.get(w - 1 - x, 0));
        }
    }

    #[test]
    fn empty_planes_give_empty_planes() {
        for scan in [Scan::Raster, Scan::Serpentine] {
            assert_eq!(diffuse_u8(&[], 0, 5, scan).height(), 5);
            assert_eq!(diffuse_u8(&[], 7, 0, scan).as_bytes().len(), 0);
        }
        let plane = crate::halftone::diffuse_wavefront(0, 4, Scan::Raster, 2, |_, _| {});
        assert_eq!(plane.as_bytes().len(), 0);
    }

    #[test]
    fn extremes_and_u8_input() {
        let zero = diffuse_u8(&[0; 100], 10, 10, Scan::Raster);
        assert!(zero.as_bytes().iter().all(|&b| b == 0));
        let full = diffuse_u8(&[255; 100], 10, 10, Scan::Serpentine);
        assert!((full.coverage(0, 0, 10, 10) - 1.0).abs() < 1e-12);
    }

    use crate::halftone::diffuse_wavefront;

    /// Full coverage and the threshold of the fixed-point scale.
    const FULL: i32 = 65535;
    const HALF: i32 = 32768;

    /// The textbook loop (read-modify-write of the error row, a branch per
    /// dot): what the fast kernels must reproduce bit for bit.
    fn reference(plane: &[u16], width: usize, height: usize, scan: Scan) -> Vec<u8> {
        reference_modulated(plane, width, height, scan, Modulation::NONE)
    }

    /// [`reference`] with the threshold offset by the modulation's noise,
    /// drawn pixel by pixel in scan order.
    fn reference_modulated(
        plane: &[u16],
        width: usize,
        height: usize,
        scan: Scan,
        modulation: Modulation,
    ) -> Vec<u8> {
        let mut out = BitPlane::new(width, height);
        let mut err_this = vec![0i32; width + 2];
        let mut err_next = vec![0i32; width + 2];
        for y in 0..height {
            err_next.fill(0);
            let backward = scan == Scan::Serpentine && y % 2 == 1;
            let xs: Vec<usize> = if backward {
                (0..width).rev().collect()
            } else {
                (0..width).collect()
            };
            let mut carry = 0;
            let mut noise = modulation.row(y);
            for x in xs {
                let v = plane[y * width + x] as i32 + carry + err_this[x + 1];
                let e = if v >= HALF + noise.next() {
                    out.set(x, y, true);
                    v - FULL
                } else {
                    v
                };
                let (behind, below, ahead) = ((e * 3) >> 4, (e * 5) >> 4, e >> 4);
                let next = e - behind - below - ahead;
                let (behind_cell, ahead_cell) = if backward { (x + 2, x) } else { (x, x + 2) };
                err_next[behind_cell] += behind;
                err_next[x + 1] += below;
                err_next[ahead_cell] += ahead;
                carry = next;
            }
            std::mem::swap(&mut err_this, &mut err_next);
        }
        out.as_bytes().to_vec()
    }

    /// A plane with smooth gradients, flat areas, extremes and noise.
    fn test_plane(width: usize, height: usize, seed: u64) -> Vec<u16> {
        let mut state = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        (0..width * height)
            .map(|i| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                let (x, y) = (i % width, i / width);
                match (x / 97 + y / 13) % 4 {
                    0 => (state >> 48) as u16,
                    1 => ((x * 65535) / width.max(1)) as u16,
                    2 => [0, 65535, 32768, 32767][(x / 5) % 4],
                    _ => 21845,
                }
            })
            .collect()
    }

    #[test]
    fn fast_kernels_equal_the_textbook_loop_bit_for_bit() {
        for (width, height) in [(1, 3), (7, 5), (8, 4), (9, 6), (63, 9), (1000, 17)] {
            let plane = test_plane(width, height, width as u64);
            for scan in [Scan::Raster, Scan::Serpentine] {
                let fast = diffuse(width, height, scan, |y, row| {
                    row.copy_from_slice(&plane[y * width..(y + 1) * width])
                });
                assert_eq!(
                    fast.as_bytes(),
                    reference(&plane, width, height, scan),
                    "{width}x{height} {scan:?}"
                );
            }
        }
    }

    #[test]
    fn modulated_kernels_equal_the_modulated_textbook_loop_bit_for_bit() {
        let modulation = Modulation {
            seed: 11,
            amplitude: 0.25,
        };
        for (width, height) in [(1, 3), (7, 5), (9, 6), (63, 9), (1000, 17)] {
            let plane = test_plane(width, height, width as u64);
            for scan in [Scan::Raster, Scan::Serpentine] {
                let fast = diffuse_modulated(width, height, scan, modulation, |y, row| {
                    row.copy_from_slice(&plane[y * width..(y + 1) * width])
                });
                assert_eq!(
                    fast.as_bytes(),
                    reference_modulated(&plane, width, height, scan, modulation),
                    "{width}x{height} {scan:?}"
                );
            }
        }
        let (width, height) = (2053, 40);
        let plane = test_plane(width, height, 5);
        let fill =
            |y: usize, row: &mut [u16]| row.copy_from_slice(&plane[y * width..(y + 1) * width]);
        assert_eq!(
            diffuse_modulated(width, height, Scan::Raster, modulation, fill),
            crate::halftone::diffuse_wavefront_modulated(
                width,
                height,
                Scan::Raster,
                modulation,
                3,
                fill
            )
        );
    }

    /// Zero-lag normalised cross-correlation of two dot patterns:
    /// (P(both) − a b) / √(a(1−a) b(1−b)); for independent random patterns
    /// of n dots it is 0 with standard deviation 1/√n.
    fn dot_correlation(a: &BitPlane, b: &BitPlane) -> f64 {
        let (w, h) = (a.width(), a.height());
        let (mut na, mut nb, mut both) = (0usize, 0usize, 0usize);
        for y in 0..h {
            for x in 0..w {
                let (p, q) = (a.get(x, y), b.get(x, y));
                na += p as usize;
                nb += q as usize;
                both += (p && q) as usize;
            }
        }
        let n = (w * h) as f64;
        let (pa, pb) = (na as f64 / n, nb as f64 / n);
        (both as f64 / n - pa * pb) / (pa * (1.0 - pa) * pb * (1.0 - pb)).sqrt()
    }

    #[test]
    fn plates_with_their_own_seeds_place_their_dots_independently() {
        let (w, h) = (256, 256);
        let noise_sd = 1.0 / ((w * h) as f64).sqrt();
        let screen = Modulation {
            seed: 7,
            amplitude: DEFAULT_AMPLITUDE_FOR_TESTS,
        };
        for (ta, tb) in [(0.3, 0.3), (0.5, 0.5), (0.1, 0.1), (0.02, 0.04), (0.3, 0.2)] {
            let plate = |tone: f32, m: Modulation| {
                diffuse_modulated(w, h, Scan::Raster, m, |_, row| {
                    row.fill((tone * 65535.0).round() as u16)
                })
            };
            let shared = dot_correlation(&plate(ta, screen), &plate(tb, screen));
            let own = dot_correlation(
                &plate(ta, screen.for_plane(0)),
                &plate(tb, screen.for_plane(1)),
            );
            let plain = dot_correlation(&plate(ta, Modulation::NONE), &plate(tb, Modulation::NONE));
            eprintln!(
                "tones {ta}/{tb}: shared screen {shared:.4}, plain {plain:.4}, own seeds {own:.4} (noise sd {noise_sd:.4})"
            );
            assert!(
                own.abs() < 4.0 * noise_sd,
                "tones {ta}/{tb}: correlation {own:.4} with own seeds, noise sd {noise_sd:.4}"
            );
            // The test can fail: one screen for both makes the dots coincide.
            if ta == tb {
                assert!(shared > 0.99 && plain > 0.99, "{shared} {plain}");
            }
        }
        // Seeds reproduce bytes.
        let a = diffuse_modulated(w, h, Scan::Raster, screen.for_plane(3), |_, r| r.fill(9000));
        let b = diffuse_modulated(w, h, Scan::Raster, screen.for_plane(3), |_, r| r.fill(9000));
        assert_eq!(a.as_bytes(), b.as_bytes());
    }

    #[test]
    fn modulated_planes_keep_their_tone() {
        let (w, h) = (256, 256);
        let m = Modulation {
            seed: 3,
            amplitude: DEFAULT_AMPLITUDE_FOR_TESTS,
        };
        for i in 0..=20 {
            let level = i as f32 / 20.0;
            for scan in [Scan::Raster, Scan::Serpentine] {
                let plane = diffuse_modulated(w, h, scan, m, |_, row| {
                    row.fill((level * 65535.0).round() as u16)
                });
                let got = plane.coverage(16, 16, w - 16, h - 16);
                assert!(
                    (got - level as f64).abs() < 0.005,
                    "{scan:?} {level}: {got}"
                );
            }
        }
    }

    const DEFAULT_AMPLITUDE_FOR_TESTS: f64 = 0.25;

    #[test]
    fn the_wavefront_gives_the_serial_result_bit_for_bit() {
        for (width, height, threads) in [(1024, 9, 2), (1500, 31, 2), (2053, 40, 3), (3001, 7, 8)] {
            let plane = test_plane(width, height, 7 * width as u64);
            let fill =
                |y: usize, row: &mut [u16]| row.copy_from_slice(&plane[y * width..(y + 1) * width]);
            let serial = diffuse(width, height, Scan::Raster, fill);
            let parallel = diffuse_wavefront(width, height, Scan::Raster, threads, fill);
            assert_eq!(serial, parallel, "{width}x{height} on {threads} threads");
        }
        // Serpentine and small planes fall back to the serial pass.
        let plane = test_plane(100, 10, 3);
        let fill = |y: usize, row: &mut [u16]| row.copy_from_slice(&plane[y * 100..(y + 1) * 100]);
        assert_eq!(
            diffuse(100, 10, Scan::Serpentine, fill),
            diffuse_wavefront(100, 10, Scan::Serpentine, 4, fill)
        );
    }
}
