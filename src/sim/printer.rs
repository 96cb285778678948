//! The virtual UV inkjet printer: ink layers on a white reflector.
//!
//! Optics, per wavelength band:
//! - An ink at full coverage in one layer transmits `T_i = exp(-A_i)` with a
//!   smooth absorbance band `A_i(λ)`; overprinted inks in one layer multiply
//!   (Beer–Lambert).
//! - Within a layer the 16 overprints of C, M, Y, K are mixed with the
//!   Demichel weights of the fractional coverages (Demichel 1924; Wyble &
//!   Berns 2000, "A critical review of spectral models applied to binary
//!   color printing", Color Res. Appl. 25), with the Yule–Nielsen factor `n`
//!   (Yule & Nielsen 1951): `T^(1/n) = Σ_s w_s T_s^(1/n)` (see below for
//!   its value).
//! - Layers and clear layers combine by double-pass transmission over the
//!   white ink: `R = R_white · (T_clear^(n1+n2+n3) · T_mel · T_hem)²`
//!   (light goes down through every layer and back up).
//! - The top surface: Williams–Clapper's correction for the light trapped
//!   by internal reflection ([`super::optics::Surface`]).
//!   `white_reflectance` is the white ink's reflectance as measured, seen
//!   through that surface; under the surface it is higher
//!   ([`super::optics::Surface::under_the_surface`]).
//! - Lateral light transport, in a print ([`super::print_photo::print_reflectance`]),
//!   on a grid of `cell_mm` cells, a property of the printer and the same
//!   for every print whatever observes it: light spreads sideways in the
//!   clear layers in proportion to their thickness, in the white ink by its
//!   scattering, and across the whole stack by internal reflection (see
//!   [`super::optics`]). Per band, with `L_t` the spread of a clear slab of
//!   thickness t, `W` the white ink's, `∗` convolution and `S` the surface
//!   correction:
//!   `R = S[L_n1 ∗ (T_mel · L_n2 ∗ (T_hem · L_n3 ∗ W ∗ L_n3 ∗ (R_white T_clear^2n3 · T_hem · L_n2 ∗ T_mel))) · T_clear^2(n1+n2)]`.
//!   Light from above is uniform, so the n1 layers on top only spread the
//!   way up. Spreading light, not ink, keeps the mean: a uniform area
//!   reflects the double-pass product above.
//! - Within one grid cell (0.05 mm, a few dots) the inks' transmittances
//!   are mixed by their area shares (Demichel weights; a Yule–Nielsen factor
//!   `n` = 1). That is the complete mixing of the light among the cell's
//!   dots, which the white ink's spread (σ 0.035 mm) all but achieves: the
//!   0.05 mm grid prints an error-diffused halftone as a grid ten times
//!   finer does with the spread alone, within 0.006 in reflectance (tested
//!   in `print_photo`; for random dots the finer grid is 0.015 lighter at
//!   25 % coverage). So the optical dot gain comes from the lateral
//!   transport itself, not from an exponent on cell averages; `n` stays a
//!   parameter, acting on the fixed 0.05 mm cell, for printers whose ink
//!   spreads less than their cell.

use serde::{Deserialize, Serialize};

use super::optics::{Surface, WhiteInk};
use super::spectral::{BANDS, Spectrum, add, flat, from_fn, gaussian};

/// Printer imperfections, each with a strength (0 = off).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PrinterDefects {
    /// Relative amplitude of coverage banding along the feed (y) direction, e.g. 0.02.
    pub banding_amplitude: f64,
    /// Period of the banding, mm.
    pub banding_period_mm: f64,
    /// Missing-nozzle white streaks per 100 mm of feed, per layer (each one dot row).
    pub streaks_per_100mm: f64,
    /// Registration error of the hemoglobin layer relative to the melanin layer, mm (x, y).
    pub registration_mm: [f64; 2],
}

impl PrinterDefects {
    /// No defects at all.
    pub fn none() -> Self {
        Self {
            banding_amplitude: 0.0,
            banding_period_mm: 10.0,
            streaks_per_100mm: 0.0,
            registration_mm: [0.0, 0.0],
        }
    }
}

/// Side of the virtual printers' simulation grid, mm.
pub const PRINT_CELL_MM: f64 = 0.05;

/// A named printer: ink spectra, white and clear inks, dot gain, depth blur, defects.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct VirtualPrinter {
    /// Profile name, recorded in `truth.json`.
    pub name: String,
    /// Absorbance (natural log) of C, M, Y, K at full coverage in one layer.
    pub ink_absorbance: [Spectrum; 4],
    /// Reflectance of the white ink reflector (0..1).
    pub white_reflectance: Spectrum,
    /// Absorbance of one clear layer.
    pub clear_absorbance: Spectrum,
    /// Thickness of one clear layer, mm: the lateral spread in the clear
    /// layers grows in proportion to it ([`super::optics::slab_kernel`]).
    pub clear_layer_mm: f64,
    /// The white ink's lateral scattering.
    pub white_ink: WhiteInk,
    /// The top ink–air surface.
    pub surface: Surface,
    /// Side of the print's simulation grid, mm: the printer's optical cell,
    /// the same for every print (chart, mockup, sample) whatever camera or
    /// instrument observes it.
    pub cell_mm: f64,
    /// Yule–Nielsen factor n of the mixing within one grid cell (1 = none);
    /// see the module docs.
    pub yule_nielsen_n: f64,
    /// Imperfections.
    pub defects: PrinterDefects,
}

impl VirtualPrinter {
    /// A UJF-3042HG-like printer with pigment UV inks. Ink bands: cyan absorbs
    /// red (peak ~620 nm), magenta green (~540 nm), yellow blue (~440 nm), each
    /// with the unwanted side absorptions real inks have; K broadband.
    /// White ink ~0.87 reflectance, a little lower in the blue (TiO2 pigment
    /// with a UV-curing binder); clear ink ~1 % absorbance per layer, more in the blue.
    pub fn ujf_like() -> Self {
        let cyan = add(&gaussian(625.0, 55.0, 2.4), &gaussian(450.0, 40.0, 0.25));
        let magenta = add(&gaussian(540.0, 35.0, 2.2), &gaussian(430.0, 30.0, 0.45));
        let yellow = add(&gaussian(435.0, 35.0, 2.3), &gaussian(520.0, 25.0, 0.12));
        let black = add(&flat(2.6), &gaussian(420.0, 60.0, 0.3));
        Self {
            name: "ujf-like".into(),
            ink_absorbance: [cyan, magenta, yellow, black],
            white_reflectance: from_fn(|l| 0.88 - 0.06 * (-(l - 400.0) / 40.0).exp()),
            clear_absorbance: from_fn(|l| 0.006 + 0.02 * (-(l - 400.0) / 50.0).exp()),
            clear_layer_mm: 0.010,
            white_ink: WhiteInk {
                scatter_sigma_mm: 0.035,
            },
            surface: Surface::ink(),
            cell_mm: PRINT_CELL_MM,
            yule_nielsen_n: 1.0,
            defects: PrinterDefects {
                banding_amplitude: 0.015,
                banding_period_mm: 7.0,
                streaks_per_100mm: 1.0,
                registration_mm: [0.04, -0.03],
            },
        }
    }

    /// A second, different printer for tests: narrower dye-like inks, a
    /// bluer white, thicker clear layers and a more scattering white (more
    /// optical dot gain and more spread).
    pub fn dye_like() -> Self {
        let cyan = gaussian(610.0, 45.0, 2.8);
        let magenta = gaussian(550.0, 30.0, 2.5);
        let yellow = gaussian(450.0, 30.0, 2.6);
        let black = flat(3.0);
        Self {
            name: "dye-like".into(),
            ink_absorbance: [cyan, magenta, yellow, black],
            white_reflectance: from_fn(|l| 0.85 + 0.03 * (-(l - 400.0) / 60.0).exp()),
            clear_absorbance: flat(0.01),
            clear_layer_mm: 0.015,
            white_ink: WhiteInk {
                scatter_sigma_mm: 0.06,
            },
            surface: Surface::ink(),
            cell_mm: PRINT_CELL_MM,
            yule_nielsen_n: 1.0,
            defects: PrinterDefects::none(),
        }
    }

    /// Looks a profile up by name: `ujf-like` (default) or `dye-like`.
    pub fn by_name(name: &str) -> Option<Self> {
        match name {
            "ujf-like" => Some(Self::ujf_like()),
            "dye-like" => Some(Self::dye_like()),
            _ => None,
        }
    }

    /// The 16 overprint transmittances raised to `1/n`, indexed by the ink
    /// bit set (bit 0 = C .. bit 3 = K), and the table that raises their
    /// mixture back to the power `n`.
    pub fn primaries(&self) -> Box<Overprints> {
        let n = self.yule_nielsen_n;
        Box::new(Overprints {
            transmittance_1_n: std::array::from_fn(|set| {
                std::array::from_fn(|b| {
                    let a: f64 = (0..4)
                        .filter(|i| set & (1 << i) != 0)
                        .map(|i| self.ink_absorbance[i][b])
                        .sum();
                    (-a / n).exp()
                })
            }),
            power_n: PowerTable::new(n),
        })
    }

    /// Transmittance of one layer with ink coverages `cov` (C, M, Y, K in 0..1).
    pub fn layer_transmittance(&self, overprints: &Overprints, cov: [f64; 4]) -> Spectrum {
        if overprints.power_n.n == 1.0 {
            // With n = 1 the Demichel sum of the Beer–Lambert overprints
            // factorises: Σ_s Π_{i∈s} c_i t_i Π_{i∉s} (1 - c_i) =
            // Π_i (1 - c_i + c_i t_i), 4 terms a band instead of 16.
            let single = &overprints.transmittance_1_n;
            return std::array::from_fn(|b| {
                (0..4)
                    .map(|i| 1.0 - cov[i] + cov[i] * single[1 << i][b])
                    .product()
            });
        }
        let mut acc = [0.0; BANDS];
        for (set, p) in overprints.transmittance_1_n.iter().enumerate() {
            let w: f64 = (0..4)
                .map(|i| {
                    if set & (1 << i) != 0 {
                        cov[i]
                    } else {
                        1.0 - cov[i]
                    }
                })
                .product();
            if w > 0.0 {
                for b in 0..BANDS {
                    acc[b] += w * p[b];
                }
            }
        }
        acc.map(|t| overprints.power_n.at(t))
    }

    /// The white (or, without white ink, the bare substrate's 0.05) under
    /// the top surface, per band.
    pub fn base_under_the_surface(&self, white: bool) -> Spectrum {
        std::array::from_fn(|b| {
            if white {
                self.surface.under_the_surface(self.white_reflectance[b])
            } else {
                0.05
            }
        })
    }

    /// Reflectance of a uniform area of a stack, as seen from above: white,
    /// clear x `clear_layers` in all, and the two pigment layers'
    /// transmittances, double pass, through the surface correction.
    pub fn stack_reflectance(
        &self,
        melanin: &Spectrum,
        hemoglobin: &Spectrum,
        clear_layers: u32,
        white: bool,
    ) -> Spectrum {
        let base = self.base_under_the_surface(white);
        std::array::from_fn(|b| {
            let clear = (-self.clear_absorbance[b] * clear_layers as f64).exp();
            let t = clear * melanin[b] * hemoglobin[b];
            self.surface.seen_from_above(base[b] * t * t)
        })
    }
}

/// The Yule–Nielsen overprints of one printer (see [`VirtualPrinter::primaries`]).
pub struct Overprints {
    /// `T_s^(1/n)` of the 16 ink sets, per band.
    pub transmittance_1_n: [Spectrum; 16],
    /// `x ↦ x^n` on 0..1.
    pub power_n: PowerTable,
}

/// `x ↦ x^n` on `[0, 1]`: tabulated at `POWER_STEPS` + 1 points and
/// interpolated linearly from `EXACT_BELOW` up, computed exactly below it
/// (where `x^(n-2)` makes the curvature large). Written by hand because
/// `powf` per band and cell was a third of the print-photo time (libm's
/// `pow`). The interpolation error is at most
/// `n |n - 1| max(1, EXACT_BELOW^(n-2)) / (8 POWER_STEPS²)`, below 1e-7 for
/// `n` in 1..2.5, far under the camera's noise.
pub struct PowerTable {
    n: f64,
    values: Vec<f64>,
}

const POWER_STEPS: usize = 4096;
const EXACT_BELOW: f64 = 1.0 / 64.0;

impl PowerTable {
    pub fn new(n: f64) -> Self {
        let values = (0..=POWER_STEPS)
            .map(|i| (i as f64 / POWER_STEPS as f64).powf(n))
            .collect();
        Self { n, values }
    }

    /// `x^n`; exact outside `[EXACT_BELOW, 1]`.
    pub fn at(&self, x: f64) -> f64 {
        if !(EXACT_BELOW..=1.0).contains(&x) {
            return x.powf(self.n);
        }
        let f = x * POWER_STEPS as f64;
        let i = (f as usize).min(POWER_STEPS - 1);
        let w = f - i as f64;
        self.values[i] + w * (self.values[i + 1] - self.values[i])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_power_table_matches_powf() {
        for n in [1.0, 1.3, 1.7, 2.5] {
            let table = PowerTable::new(n);
            let worst = (0..=100_000)
                .map(|i| i as f64 / 100_000.0)
                .map(|x| (table.at(x) - x.powf(n)).abs())
                .fold(0.0, f64::max);
            assert!(worst < 1e-7, "n = {n}: {worst:e}");
            assert_eq!(table.at(1.0), 1.0);
            assert_eq!(table.at(0.0), 0.0);
        }
    }

    fn reflect(p: &VirtualPrinter, mel: [f64; 4], hem: [f64; 4]) -> Spectrum {
        let prim = p.primaries();
        p.stack_reflectance(
            &p.layer_transmittance(&prim, mel),
            &p.layer_transmittance(&prim, hem),
            0,
            true,
        )
    }

    fn mean(s: &Spectrum) -> f64 {
        s.iter().sum::<f64>() / BANDS as f64
    }

    #[test]
    fn no_ink_is_the_white_ink() {
        for p in [VirtualPrinter::ujf_like(), VirtualPrinter::dye_like()] {
            let r = reflect(&p, [0.0; 4], [0.0; 4]);
            for (r, w) in r.iter().zip(&p.white_reflectance) {
                assert!((r - w).abs() < 1e-12);
            }
            assert!(
                p.white_reflectance
                    .iter()
                    .all(|&w| (0.8..0.92).contains(&w))
            );
        }
    }

    #[test]
    fn more_ink_is_never_brighter_and_full_k_is_darkest() {
        let p = VirtualPrinter::ujf_like();
        for ink in 0..4 {
            let mut last = reflect(&p, [0.0; 4], [0.0; 4]);
            for step in 1..=10 {
                let mut cov = [0.0; 4];
                cov[ink] = step as f64 / 10.0;
                let r = reflect(&p, cov, [0.0; 4]);
                assert!(
                    r.iter().zip(&last).all(|(a, b)| a <= &(b + 1e-15)),
                    "ink {ink} step {step}"
                );
                last = r;
            }
        }
        let k = mean(&reflect(&p, [0.0, 0.0, 0.0, 1.0], [0.0; 4]));
        for ink in 0..3 {
            let mut cov = [0.0; 4];
            cov[ink] = 1.0;
            assert!(mean(&reflect(&p, cov, [0.0; 4])) > k);
        }
    }

    #[test]
    fn without_an_exponent_the_demichel_sum_is_the_product_of_the_inks() {
        let p = VirtualPrinter::ujf_like();
        let prim = p.primaries();
        let mut general = p.primaries();
        // The same table with n a hair off 1 takes the 16-term sum.
        general.power_n = PowerTable::new(1.0 + 1e-12);
        for cov in [
            [0.0; 4],
            [0.3, 0.0, 0.7, 0.1],
            [1.0, 0.5, 0.25, 0.9],
            [1.0; 4],
        ] {
            let (a, b) = (
                p.layer_transmittance(&prim, cov),
                p.layer_transmittance(&general, cov),
            );
            for k in 0..BANDS {
                assert!(
                    (a[k] - b[k]).abs() < 1e-9,
                    "{cov:?} band {k}: {} vs {}",
                    a[k],
                    b[k]
                );
            }
        }
    }

    #[test]
    fn half_coverage_shows_dot_gain() {
        // The light mixed among the dots between its way down and its way
        // back up: 50 % coverage is darker than the linear (Murray–Davies)
        // mix of paper and solid, and lighter than the solid.
        let p = VirtualPrinter::ujf_like();
        let (w, full) = (
            reflect(&p, [0.0; 4], [0.0; 4]),
            reflect(&p, [0.0, 1.0, 0.0, 0.0], [0.0; 4]),
        );
        let half = reflect(&p, [0.0, 0.5, 0.0, 0.0], [0.0; 4]);
        let b = 14; // 540 nm, magenta's band
        let linear = 0.5 * (w[b] + full[b]);
        assert!(
            half[b] < linear - 0.02 && half[b] > full[b],
            "{} vs linear {linear}",
            half[b]
        );
    }
}
