//! A spectrophotometer reading patches of a print on the virtual printer,
//! as a printer vendor measures a characterisation chart: the area mean of
//! the spectral reflectance over an aperture inside each patch (its edges
//! left out), with the instrument's small reading noise.
//!
//! The print is the one the camera photographs ([`print_reflectance`]: the
//! same dots, defects, ink mixing and lateral light transport, on the
//! printer's grid).

use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;

use super::print_photo::{LayerPlanes, PrintPhotoOptions, Sheet, print_reflectance};
use super::spectral::{BANDS, Spectrum};

/// The instrument's reading noise, per band and reading: `R (1 + relative
/// n₁) + floor n₂` with independent standard normal `n₁, n₂`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Spectrophotometer {
    /// Standard deviation relative to the reflectance (0.002 = 0.2 %).
    pub noise_relative: f64,
    /// Standard deviation independent of it, reflectance units (0..1).
    pub noise_floor: f64,
}

impl Default for Spectrophotometer {
    /// A hand-held 45°/0° instrument's repeatability, about 0.2 % of the
    /// reading (e.g. the X-Rite i1Pro 2's specified short-term
    /// repeatability, ΔE*ab 0.1 on white, is of this order), and a 0.0002
    /// floor that dominates only on the darkest patches.
    fn default() -> Self {
        Self {
            noise_relative: 0.002,
            noise_floor: 0.0002,
        }
    }
}

impl Spectrophotometer {
    /// Reads each aperture (`[x0, y0, x1, y1]` on the sheet, mm) of `planes` printed on
    /// `sheet` with `options` (printer, grid, seed of the defects): the area
    /// mean reflectance (0..1 per band) plus the reading noise seeded with
    /// `noise_seed`, clamped at 0.
    pub fn read(
        &self,
        sheet: &Sheet,
        planes: &LayerPlanes,
        options: &PrintPhotoOptions,
        apertures: &[[f64; 4]],
        noise_seed: u64,
    ) -> Vec<Spectrum> {
        let cell = options.printer.cell_mm;
        // Per aperture, the weights of the grid columns and rows it reads
        // (first cell, weights): the cells whose centres it holds.
        let weights = |a: f64, b: f64| -> (usize, Vec<f64>) {
            let (c0, c1) = ((a / cell).round() as usize, (b / cell).round() as usize);
            (c0, vec![1.0; c1.saturating_sub(c0)])
        };
        let windows: Vec<[(usize, Vec<f64>); 2]> = apertures
            .iter()
            .map(|&[x0, y0, x1, y1]| [weights(x0, x1), weights(y0, y1)])
            .collect();
        let (_, rows) = print_reflectance(sheet, planes, options, |y, spectra| {
            let mut sums: Vec<(usize, Spectrum)> = Vec::new();
            for (a, [(fx, wx), (fy, wy)]) in windows.iter().enumerate() {
                let Some(wy) = y.checked_sub(*fy).and_then(|i| wy.get(i)) else {
                    continue;
                };
                let mut sum = [0.0; BANDS];
                for (w, s) in wx.iter().zip(spectra.get(*fx..).unwrap_or(&[])) {
                    for b in 0..BANDS {
                        sum[b] += w * s[b];
                    }
                }
                sums.push((a, sum.map(|v| v * wy)));
            }
            sums
        });
        let mut means = vec![[0.0; BANDS]; apertures.len()];
        for (a, sum) in rows.into_iter().flatten() {
            for b in 0..BANDS {
                means[a][b] += sum[b];
            }
        }
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(noise_seed);
        for (mean, [(_, wx), (_, wy)]) in means.iter_mut().zip(&windows) {
            let total: f64 = wx.iter().sum::<f64>() * wy.iter().sum::<f64>();
            for v in mean.iter_mut() {
                let (n1, n2): (f64, f64) = (rng.sample(StandardNormal), rng.sample(StandardNormal));
                let r = *v / total;
                *v = (r * (1.0 + self.noise_relative * n1) + self.noise_floor * n2).max(0.0);
            }
        }
        means
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::VirtualPrinter;
    use crate::sim::printer::PrinterDefects;

    /// A blank sheet (white ink and clear only) reads as the white ink
    /// through the clear layers, noise-free and with the instrument's noise.
    #[test]
    fn a_blank_sheet_reads_as_its_white() {
        let sheet = Sheet {
            width_mm: 12.0,
            height_mm: 9.0,
            dpi: [360, 600],
            stack: crate::sim::cmyk_chart::conventional_stack(),
        };
        let dots = |_| vec![0u8; 170 * 213];
        let planes = LayerPlanes {
            width: 170,
            height: 213,
            dots: [std::array::from_fn(dots), std::array::from_fn(dots)],
        };
        let mut options = PrintPhotoOptions::default();
        options.printer.defects = PrinterDefects::none();
        let p = VirtualPrinter::ujf_like();
        // The white under the n1 clear layers, through the surface correction.
        let clear = [1.0; BANDS];
        let want = p.stack_reflectance(&clear, &clear, sheet.stack.n1, true);
        let apertures = [[1.0, 1.0, 4.0, 3.0], [6.0, 2.5, 11.0, 8.0]];
        let quiet = Spectrophotometer {
            noise_relative: 0.0,
            noise_floor: 0.0,
        };
        for r in quiet.read(&sheet, &planes, &options, &apertures, 1) {
            for b in 0..BANDS {
                assert!(
                    (r[b] - want[b]).abs() < 1e-6,
                    "band {b}: {} vs {}",
                    r[b],
                    want[b]
                );
            }
        }
        let noisy = Spectrophotometer::default();
        let a = noisy.read(&sheet, &planes, &options, &apertures, 1);
        let b = noisy.read(&sheet, &planes, &options, &apertures, 2);
        assert_eq!(a, noisy.read(&sheet, &planes, &options, &apertures, 1));
        let mut worst = 0.0f64;
        for (ra, rb) in a.iter().zip(&b) {
            for k in 0..BANDS {
                assert_ne!(ra[k], rb[k]);
                worst = worst.max((ra[k] / want[k] - 1.0).abs());
            }
        }
        // 0.2 % per reading: 62 readings stay within 5 sigma, and move.
        assert!(worst > 0.0005 && worst < 0.011, "{worst}");
    }

    #[test]
    fn a_half_inked_aperture_reads_between_ink_and_white() {
        // Left half of the sheet solid magenta: an aperture across the
        // edge reads between one on each side, a little below their mean:
        // near the edge the white side loses more of its trapped light to
        // the magenta than the magenta side gains (Williams–Clapper's
        // correction is not linear in the reflectance under the surface).
        let (w, h) = (170, 213);
        let magenta: Vec<u8> = (0..w * h).map(|i| u8::from(i % w < w / 2)).collect();
        let planes = LayerPlanes {
            width: w,
            height: h,
            dots: [
                [vec![0; w * h], magenta, vec![0; w * h], vec![0; w * h]],
                std::array::from_fn(|_| vec![0; w * h]),
            ],
        };
        let sheet = Sheet {
            width_mm: 12.0,
            height_mm: 9.0,
            dpi: [360, 600],
            stack: crate::sim::cmyk_chart::conventional_stack(),
        };
        let mut options = PrintPhotoOptions::default();
        options.printer.defects = PrinterDefects::none();
        let quiet = Spectrophotometer {
            noise_relative: 0.0,
            noise_floor: 0.0,
        };
        let edge = w as f64 / 2.0 / 360.0 * 25.4;
        let r = quiet.read(
            &sheet,
            &planes,
            &options,
            &[
                [edge - 2.0, 2.0, edge + 2.0, 6.0],
                [1.0, 2.0, edge - 1.0, 6.0],
                [edge + 1.0, 2.0, 11.0, 6.0],
            ],
            1,
        );
        let green = 14; // 540 nm
        let mid = 0.5 * (r[1][green] + r[2][green]);
        assert!(r[1][green] < 0.2 && r[2][green] > 0.8, "{r:?}");
        assert!(
            r[0][green] < mid && r[0][green] > mid - 0.03,
            "{} vs {mid}",
            r[0][green]
        );
    }
}
