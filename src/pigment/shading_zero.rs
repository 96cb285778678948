//! The shading's zero: where the skin faces the light.
//!
//! Tsumura's model fixes the shading `k` only up to a constant, which the
//! pigment plane's origin absorbs; the estimation ([`super::estimate`])
//! puts the median shading at zero. A skin photographed over a curved
//! surface (a cheek, a forearm) is darker towards its edges, so with the
//! median at zero its mean shading stays in the origin, and everything that
//! judges or prints "the skin without its shading" (`compare`'s reference,
//! the chart's grey loop, the mockup) carries that darkening: on the lab's
//! skins, whose true shading averages 0.10, the reference came out about
//! 2.4 L* darker than the skin is.
//!
//! Shading cannot make a surface brighter than where it faces the light
//! (Lambert's factor `cos θ ≤ 1`, so `k ≥ 0`), so the physical zero is the
//! skin's best-lit part: the [`BEST_LIT_PERCENTILE`]th percentile of the
//! shading map smoothed by a Gaussian of σ = [`SMOOTHING_SHARE`] of the
//! image's shorter side. Smoothed, because pores, creases, the pigments'
//! blotches and the separation's own noise (its per-pixel error on the
//! lab's skins has an SD of about 0.05) are finer than a surface's
//! curvature, and the lowest percentiles of the raw map are that noise. A
//! flat, evenly lit skin has a flat smoothed map, and the rule moves its
//! zero by little.
//!
//! Measured on the lab's skins (seed 2026; the separated shading's mean
//! less the truth's, density units): very-light −0.003, intermediate
//! −0.005, the measured tan spectrum −0.002, dark −0.005, brown +0.045
//! (its melanin leaks into the shading at the scale of its blotches); the
//! median zero gives −0.085 to −0.100. Smoothing over 2 % of the side gave
//! +0.001 to +0.065, over 10 % −0.029 to +0.014.

use crate::filter::{Edge, Taps, gaussian_kernel, separable};
use crate::stats::percentile;

use super::{PigmentBasis, PigmentError};

/// Percentile (0..100) of the smoothed shading taken as unshaded.
pub const BEST_LIT_PERCENTILE: f64 = 2.0;

/// The smoothing's σ as a share of the image's shorter side.
pub const SMOOTHING_SHARE: f64 = 0.05;

/// Where a basis puts its shading's zero.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum ShadingZero {
    /// The skin's best-lit part, where it faces the light.
    #[default]
    BestLit,
    /// The region's median shading (Tsumura's origin).
    Median,
}

/// The shading, on the estimation's median-zero scale, of the region's
/// best-lit part: the [`BEST_LIT_PERCENTILE`]th percentile over the
/// `usable` pixels of `shading` (row-major `width × height`, density
/// units) smoothed by a Gaussian of σ = [`SMOOTHING_SHARE`] of the shorter
/// side. The smoothing is normalised by the usable pixels' own weight, so
/// masked pixels and the image's edge do not pull it; pixels whose
/// neighbourhood is less than half usable are left out. `None` when no
/// pixel is left.
pub fn best_lit_shading(
    shading: &[f32],
    width: usize,
    height: usize,
    usable: &[bool],
) -> Option<f64> {
    assert_eq!(shading.len(), width * height, "shading size");
    assert_eq!(usable.len(), width * height, "mask size");
    let sigma = (SMOOTHING_SHARE * width.min(height) as f64).max(1.0);
    let kernel = gaussian_kernel(sigma, Taps::F64);
    let weight: Vec<f32> = usable
        .iter()
        .zip(shading)
        .map(|(&u, k)| f32::from(u && k.is_finite()))
        .collect();
    let weighted: Vec<f32> = shading
        .iter()
        .zip(&weight)
        .map(|(k, w)| if *w > 0.0 { k * w } else { 0.0 })
        .collect();
    let sum = separable(&weighted, width, height, &kernel, Edge::Zero);
    let mass = separable(&weight, width, height, &kernel, Edge::Zero);
    let smoothed: Vec<f32> = (0..width * height)
        .filter(|&i| weight[i] > 0.0 && mass[i] >= 0.5)
        .map(|i| sum[i] / mass[i])
        .collect();
    percentile(&smoothed, BEST_LIT_PERCENTILE)
}

/// `basis` with its origin moved along `(1,1,1)` by `k0`: a pixel whose
/// shading read `k` reads `k − k0` after.
pub fn shift_shading_zero(basis: &PigmentBasis, k0: f64) -> Result<PigmentBasis, PigmentError> {
    PigmentBasis::new(
        basis.melanin,
        basis.hemoglobin,
        basis.origin.map(|e| e + k0),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pigment::Decomposer;
    use crate::pigment::basis::tests::reference_basis;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// A bowl of shading `0.25 (u² + v²) / 2` (zero at the centre, the
    /// lab's skins' form) with pixel noise of SD `noise`.
    fn bowl(w: usize, h: usize, noise: f32) -> Vec<f32> {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let normal = Normal::new(0.0f32, noise.max(f32::MIN_POSITIVE)).unwrap();
        (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f32, (i / w) as f32);
                let u = 2.0 * x / w as f32 - 1.0;
                let v = 2.0 * y / h as f32 - 1.0;
                0.125 * (u * u + v * v) + normal.sample(&mut rng)
            })
            .collect()
    }

    #[test]
    fn the_best_lit_part_of_a_noisy_bowl_is_its_centre_not_its_noise() {
        let (w, h) = (200, 150);
        let mut k = bowl(w, h, 0.05);
        let median = percentile(&k, 50.0).unwrap() as f32;
        k.iter_mut().for_each(|v| *v -= median);
        let zero = best_lit_shading(&k, w, h, &vec![true; w * h]).unwrap();
        // The true zero, on the median-zero scale, is −median; the raw 2nd
        // percentile lies well below it (the noise), the smoothed one near.
        let raw = percentile(&k, BEST_LIT_PERCENTILE).unwrap();
        assert!(
            (zero + median as f64).abs() < 0.015,
            "{zero} vs {}",
            -median
        );
        assert!(raw < zero - 0.03, "raw {raw}, smoothed {zero}");
    }

    #[test]
    fn masked_pixels_do_not_pull_the_zero() {
        let (w, h) = (120, 120);
        let mut k = bowl(w, h, 0.0);
        let mut usable = vec![true; w * h];
        // A masked blob of very low values at the centre.
        for y in 50..70 {
            for x in 50..70 {
                k[y * w + x] = -5.0;
                usable[y * w + x] = false;
            }
        }
        // The usable pixels' lowest 2 % ring the blob out to about 15 px
        // from the centre, where the bowl reads 0.008 (a little more once
        // smoothed): the masked blob's −5 must not show.
        let zero = best_lit_shading(&k, w, h, &usable).unwrap();
        assert!((0.0..0.02).contains(&zero), "{zero}");
        assert!(best_lit_shading(&k, w, h, &vec![false; w * h]).is_none());
    }

    #[test]
    fn shifting_the_zero_moves_only_the_shading() {
        let basis = reference_basis();
        let moved = shift_shading_zero(&basis, -0.1).unwrap();
        let d = [1.0, 1.2, 1.5];
        let (a, b) = (
            Decomposer::new(&basis).concentrations_f64(d),
            Decomposer::new(&moved).concentrations_f64(d),
        );
        assert!((a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12);
        assert!((b[2] - (a[2] + 0.1)).abs() < 1e-12, "{a:?} {b:?}");
    }
}
