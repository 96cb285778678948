//! The print's optics at the scale of its grid: how light spreads sideways
//! in the clear layers, in the white ink and by internal reflection at the
//! top surface. Used by [`super::print_photo::print_reflectance`].
//!
//! Every spread is given as the line-spread function (LSF) of a radially
//! symmetric point-spread function (PSF), integrated over each grid cell,
//! and applied separably (along x, then along y). The separable product of
//! an LSF with itself is not the radial PSF, but it has the same LSF: an
//! edge along either axis, and every uniform area, come out exactly as the
//! radial PSF would make them.
//!
//! - **Clear layers** (no scattering, refractive index ~1.5): light that a
//!   diffuse layer below sends up is Lambertian inside the ink, so it meets
//!   a plane at height `t` above its point of origin with irradiance
//!   `∝ cos²θ / d² = t² / (t² + r²)²` (the inverse-square and Lambert
//!   cosines, e.g. Hébert, Hersch & Becker 2007, "Compositional reflectance
//!   and transmittance model for multilayer specimens", JOSA A 24). The PSF
//!   `t² / (π (t² + r²)²)`, LSF `t² / (2 (t² + x²)^{3/2})`: its width grows
//!   in proportion to the thickness, and its tail falls only as `x⁻³`.
//! - **White ink** (TiO₂ in a binder, strongly scattering): light entering
//!   it comes out again around its point of entry, a Gaussian PSF of
//!   standard deviation [`WhiteInk::scatter_sigma_mm`], the main source of
//!   optical dot gain (the point-spread view of the Yule–Nielsen effect:
//!   Yule & Nielsen 1951; Arney 1997, J. Imaging Sci. Technol. 41).
//! - **Internal reflection at the top surface**: of the diffuse light
//!   reaching the ink–air surface from below, the share `r_i ≈ 0.6` (for a
//!   refractive index of 1.5; Judd 1942) is reflected back down, meets the
//!   white again, and so on: for a uniform print Williams & Clapper (1953,
//!   JOSA 43) give `R = (1 - r_s)(1 - r_i) R_b / (1 - r_i R_b)` with `R_b`
//!   the reflectance under the surface and `r_s` the specular share of the
//!   light coming in. The trapped light travels down and up the whole stack
//!   once per reflection, so it lands far from where it left: here the
//!   Lambertian-slab LSF of twice the stack's thickness, and the
//!   denominator's `R_b` the local mean reflectance under that spread (the
//!   first-order local form of the Clapper–Yule multiple-reflection series,
//!   exact for a uniform area).

/// Thickness of one clear layer, mm (a UV clear ink pass lays 8–15 µm).
pub const CLEAR_LAYER_MM: f64 = 0.010;
/// Thickness of one CMYK ink layer, mm (counted in the path of the light
/// trapped by internal reflection).
pub const INK_LAYER_MM: f64 = 0.008;

/// The Fresnel terms of the top ink–air surface.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Surface {
    /// Share of the incoming light reflected specularly (0..1): about 0.05
    /// for 45° light on a surface of refractive index 1.5.
    pub specular: f64,
    /// Share of the diffuse light from below reflected back down (0..1):
    /// 0.596 for a refractive index of 1.5 (Judd 1942).
    pub internal: f64,
}

impl Surface {
    /// The surface of a UV-cured ink of refractive index 1.5.
    pub fn ink() -> Self {
        Self {
            specular: 0.05,
            internal: 0.596,
        }
    }

    /// Williams–Clapper: the reflectance seen from above of a uniform area
    /// whose reflectance under the surface is `under` (0..1).
    pub fn seen_from_above(&self, under: f64) -> f64 {
        (1.0 - self.specular) * (1.0 - self.internal) * under / (1.0 - self.internal * under)
    }

    /// The inverse of [`Self::seen_from_above`]: the reflectance under the
    /// surface that is seen from above as `seen` (0..1).
    pub fn under_the_surface(&self, seen: f64) -> f64 {
        let a = (1.0 - self.specular) * (1.0 - self.internal);
        seen / (a + self.internal * seen)
    }
}

/// The white ink's scattering.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WhiteInk {
    /// Standard deviation of its Gaussian point-spread, mm.
    pub scatter_sigma_mm: f64,
}

/// A line-spread function sampled on the grid: weights of cells `-r..=r`,
/// summing to 1.
pub type Kernel = Vec<f32>;

/// Share of a Lambertian-slab LSF's mass left out, both sides together:
/// the kernel stops where the tail beyond holds this much (the tail mass
/// beyond `x` is `1 - x / √(t² + x²)`: at 2 %, about 5 t) and is
/// renormalised, so that share lands nearer. The print's cost grows with
/// the kernels' length; the light that travels farthest is the one trapped
/// by internal reflection, spread separately.
const SLAB_TAIL_LEFT_OUT: f64 = 0.02;
/// Longest kernel radius, cells (a 50-layer stack on a 0.05 mm grid).
const MAX_RADIUS_CELLS: usize = 200;

/// The LSF of a Lambertian slab of thickness `thickness_mm` on a grid of
/// `cell_mm` cells: `[1]` for no thickness.
pub fn slab_kernel(thickness_mm: f64, cell_mm: f64) -> Kernel {
    if thickness_mm <= 0.0 {
        return vec![1.0];
    }
    let t = thickness_mm / cell_mm;
    // Cumulative LSF, F(x) = 1/2 + x / (2 √(t² + x²)).
    let cdf = |x: f64| 0.5 + x / (2.0 * (t * t + x * x).sqrt());
    // 1 - x/√(t²+x²) = ε  ⇔  x = t (1 - ε) / √(1 - (1 - ε)²).
    let e = 1.0 - SLAB_TAIL_LEFT_OUT;
    let reach = t * e / (1.0 - e * e).sqrt();
    let r = (reach.ceil() as usize).min(MAX_RADIUS_CELLS) as isize;
    normalised((-r..=r).map(|i| cdf(i as f64 + 0.5) - cdf(i as f64 - 0.5)))
}

/// The LSF of a Gaussian PSF of standard deviation `sigma_mm`, integrated
/// over each cell (radius 3.5 sigma); `[1]` for none.
pub fn gaussian_kernel_mm(sigma_mm: f64, cell_mm: f64) -> Kernel {
    if sigma_mm <= 0.0 {
        return vec![1.0];
    }
    let s = sigma_mm / cell_mm;
    let cdf = |x: f64| 0.5 * (1.0 + libm_erf(x / (s * std::f64::consts::SQRT_2)));
    let r = ((3.5 * s).ceil() as usize).min(MAX_RADIUS_CELLS) as isize;
    normalised((-r..=r).map(|i| cdf(i as f64 + 0.5) - cdf(i as f64 - 0.5)))
}

/// `statrs`' error function (the project's statistics crate).
fn libm_erf(x: f64) -> f64 {
    statrs::function::erf::erf(x)
}

/// The LSF of light passing one spread and then another: their convolution.
pub fn convolve(a: &[f32], b: &[f32]) -> Kernel {
    let mut out = vec![0.0f64; a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            out[i + j] += *x as f64 * *y as f64;
        }
    }
    normalised(out.into_iter())
}

fn normalised(weights: impl Iterator<Item = f64>) -> Kernel {
    let w: Vec<f64> = weights.collect();
    let sum: f64 = w.iter().sum();
    w.iter().map(|v| (v / sum) as f32).collect()
}

/// `kernel` without its outer taps, as many as hold at most `share` of its
/// weight on both sides together, renormalised: a composed spread's far
/// tail costs taps (the print's time grows with them) and carries little.
pub fn trimmed(kernel: &[f32], share: f64) -> Kernel {
    let r = radius(kernel);
    let mut cut = 0;
    let mut removed = 0.0f64;
    while cut < r {
        let next = kernel[cut] as f64 + kernel[kernel.len() - 1 - cut] as f64;
        if removed + next > share {
            break;
        }
        removed += next;
        cut += 1;
    }
    normalised(kernel[cut..kernel.len() - cut].iter().map(|v| *v as f64))
}

/// The grid-cell radius of a kernel.
pub fn radius(kernel: &[f32]) -> usize {
    kernel.len() / 2
}

/// Width of the 10–90 % rise of the edge a kernel makes of a step, cells
/// (interpolated between cells).
pub fn edge_width_10_90(kernel: &[f32]) -> f64 {
    let mut cumulative = Vec::with_capacity(kernel.len());
    let mut s = 0.0f64;
    for k in kernel {
        s += *k as f64;
        cumulative.push(s);
    }
    let crossing = |level: f64| -> f64 {
        let i = cumulative.iter().position(|&c| c >= level).unwrap_or(0);
        let below = if i == 0 { 0.0 } else { cumulative[i - 1] };
        let rise = cumulative[i] - below;
        i as f64 - 1.0
            + if rise > 0.0 {
                (level - below) / rise
            } else {
                1.0
            }
    };
    crossing(0.9) - crossing(0.1)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sum(k: &[f32]) -> f64 {
        k.iter().map(|v| *v as f64).sum()
    }

    #[test]
    fn every_kernel_integrates_to_one_and_is_symmetric() {
        let kernels = [
            slab_kernel(0.0, 0.05),
            slab_kernel(0.02, 0.05),
            slab_kernel(0.12, 0.05),
            gaussian_kernel_mm(0.03, 0.05),
            convolve(&slab_kernel(0.04, 0.05), &gaussian_kernel_mm(0.03, 0.05)),
        ];
        for k in &kernels {
            assert!((sum(k) - 1.0).abs() < 1e-6, "{}", sum(k));
            assert_eq!(k.len() % 2, 1);
            for i in 0..k.len() / 2 {
                assert!((k[i] - k[k.len() - 1 - i]).abs() < 1e-7);
            }
        }
    }

    #[test]
    fn the_slab_spread_grows_in_proportion_to_its_thickness() {
        // On a grid fine enough to resolve it, the 10–90 % width of the
        // slab's edge is a fixed multiple of its thickness: the edge of the
        // LSF t²/(2(t²+x²)^{3/2}) rises from 0.1 to 0.9 over 2 · (4/3) t
        // (F(x) = 0.9 at x/√(t²+x²) = 0.8), a little less once the kernel's
        // far tail (2 %) is left out and renormalised.
        // (0.002 mm cells keep the thickest slab's kernel under the
        // longest radius, 200 cells.)
        let cell = 0.002;
        let ratio = |t: f64| edge_width_10_90(&slab_kernel(t, cell)) * cell / t;
        let first = ratio(0.02);
        assert!(first < 8.0 / 3.0 && first > 0.8 * 8.0 / 3.0, "{first}");
        for t in [0.04, 0.08] {
            assert!((ratio(t) / first - 1.0).abs() < 0.01, "t {t}: {}", ratio(t));
        }
    }

    #[test]
    fn the_slab_has_a_heavier_tail_than_a_gaussian_of_the_same_edge() {
        let cell = 0.005;
        let slab = slab_kernel(0.04, cell);
        let width = edge_width_10_90(&slab) * cell;
        // A Gaussian's 10–90 % edge is 2.563 sigma.
        let gauss = gaussian_kernel_mm(width / 2.563, cell);
        let beyond = |k: &[f32], cells: usize| -> f64 {
            let r = radius(k);
            k.iter()
                .enumerate()
                .filter(|(i, _)| i.abs_diff(r) > cells)
                .map(|(_, v)| *v as f64)
                .sum()
        };
        // Beyond 1.5 widths (4 t), inside the kernel's reach (5 t).
        let far = (1.5 * width / cell) as usize;
        assert!(
            beyond(&slab, far) > 10.0 * beyond(&gauss, far),
            "{} vs {}",
            beyond(&slab, far),
            beyond(&gauss, far)
        );
    }

    #[test]
    fn the_surface_correction_inverts_and_keeps_its_limits() {
        let s = Surface::ink();
        assert_eq!(s.seen_from_above(0.0), 0.0);
        // A perfect diffuse reflector under the surface returns all but the
        // specular share: (1 - r_s)(1 - r_i) / (1 - r_i) = 1 - r_s.
        assert!((s.seen_from_above(1.0) - (1.0 - s.specular)).abs() < 1e-12);
        for r in [0.01, 0.2, 0.5, 0.88] {
            assert!((s.seen_from_above(s.under_the_surface(r)) - r).abs() < 1e-12);
            // Trapped light gives the dark a smaller share of what is under.
            assert!(s.under_the_surface(r) > r);
        }
        // Seen from above, reflectance is increasing in what is under.
        let mut last = 0.0;
        for i in 1..=100 {
            let v = s.seen_from_above(i as f64 / 100.0);
            assert!(v > last);
            last = v;
        }
    }
}
