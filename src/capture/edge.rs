//! Edge spread: how far a printed edge is smeared by light travelling
//! sideways inside the print (a translucency measure).
//!
//! Given a profile of reflectance sampled across a straight edge, the spread
//! is the distance between the points where the profile crosses 10 % and
//! 90 % of the way from one plateau to the other (the 10–90 % rise distance
//! of the edge spread function, as in ISO 12233's edge method; for a
//! Gaussian blur of standard deviation σ it equals 2.563 σ).

use serde::{Deserialize, Serialize};

use crate::stats::high_median;

/// The 10–90 % width of an edge and the plateaus it was measured between.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EdgeSpread {
    /// Distance between the 10 % and 90 % crossings, in the profile's unit (mm).
    pub width: f64,
    /// High median ([`crate::stats::high_median`]) of the profile's first plateau.
    pub start_level: f64,
    /// High median of the profile's last plateau.
    pub end_level: f64,
}

/// The 10–90 % width of `profile` sampled every `step` (mm), or `None` when
/// the two plateaus (the first and last `plateau_share` of the samples) are
/// indistinguishable or the profile has non-finite values.
///
/// The profile is first box-filtered over `smooth` samples (a halftoned
/// edge: the dot pitch, so the dots' ripple does not cross the levels).
/// The edge is the 50 % crossing nearest the middle; the 10 % and 90 %
/// crossings are the ones nearest it on either side, found by linear
/// interpolation between samples.
pub fn edge_spread(
    profile: &[f64],
    step: f64,
    plateau_share: f64,
    smooth: usize,
) -> Option<EdgeSpread> {
    let n = profile.len();
    let k = ((n as f64 * plateau_share).round() as usize).max(1);
    if n < 2 * k + 2 || profile.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let profile = box_smooth(profile, smooth.max(1));
    let (a, b) = (high_median(&profile[..k]), high_median(&profile[n - k..]));
    if (b - a).abs() < 1e-6 {
        return None;
    }
    // Progress of each sample from the start plateau (0) to the end (1).
    let t: Vec<f64> = profile.iter().map(|v| (v - a) / (b - a)).collect();
    let crosses = |i: usize, level: f64| (t[i - 1] < level) != (t[i] < level);
    let at = |i: usize, level: f64| (i - 1) as f64 + (level - t[i - 1]) / (t[i] - t[i - 1]);
    let mid = (1..n)
        .filter(|&i| crosses(i, 0.5))
        .min_by_key(|&i| i.abs_diff(n / 2))?;
    let lo = (1..=mid).rev().find(|&i| crosses(i, 0.1))?;
    let hi = (mid..n).find(|&i| crosses(i, 0.9))?;
    Some(EdgeSpread {
        width: (at(hi, 0.9) - at(lo, 0.1)).abs() * step,
        start_level: a,
        end_level: b,
    })
}

/// Centred moving average over `w` samples (shorter at the ends).
fn box_smooth(v: &[f64], w: usize) -> Vec<f64> {
    let half = w / 2;
    (0..v.len())
        .map(|i| {
            let (s, e) = (i.saturating_sub(half), (i + w - half).min(v.len()));
            v[s..e].iter().sum::<f64>() / (e - s) as f64
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The edge spread function of a Gaussian blur: the normal CDF.
    fn blurred_edge(sigma: f64, step: f64, n: usize) -> Vec<f64> {
        let centre = n as f64 * step / 2.0;
        (0..n)
            .map(|i| {
                let x = (i as f64 * step - centre) / (sigma * std::f64::consts::SQRT_2);
                0.8 - 0.5 * 0.5 * (1.0 + erf(x))
            })
            .collect()
    }

    /// Abramowitz & Stegun 7.1.26 (|error| < 1.5e-7).
    fn erf(x: f64) -> f64 {
        let s = x.signum();
        let x = x.abs();
        let t = 1.0 / (1.0 + 0.327_591_1 * x);
        let y = 1.0
            - (((((1.061_405_429 * t - 1.453_152_027) * t) + 1.421_413_741) * t - 0.284_496_736)
                * t
                + 0.254_829_592)
                * t
                * (-x * x).exp();
        s * y
    }

    #[test]
    fn a_gaussian_edge_spreads_2_563_sigma() {
        for sigma in [0.05, 0.1, 0.3] {
            let profile = blurred_edge(sigma, 0.005, 800);
            let e = edge_spread(&profile, 0.005, 0.1, 1).unwrap();
            assert!(
                (e.width / sigma - 2.563).abs() < 0.01,
                "{sigma}: {}",
                e.width
            );
            assert!((e.start_level - 0.8).abs() < 1e-3 && (e.end_level - 0.3).abs() < 1e-3);
        }
    }

    #[test]
    fn ripple_on_the_plateaus_does_not_widen_the_edge() {
        let step = 0.005;
        // A 0.14 mm dot ripple of 15 % of the step's height on a 0.1 mm blur.
        let profile: Vec<f64> = blurred_edge(0.1, step, 800)
            .iter()
            .enumerate()
            .map(|(i, v)| v + 0.075 * (2.0 * std::f64::consts::PI * i as f64 * step / 0.14).sin())
            .collect();
        let rough = edge_spread(&profile, step, 0.1, 1).unwrap();
        let smooth = edge_spread(&profile, step, 0.1, 28).unwrap();
        // Box smoothing over the ripple's period adds its own 10-90 % width
        // (0.8 x 0.14 mm) in quadrature, roughly; the ripple is gone.
        assert!(
            smooth.width > 0.25 && smooth.width < 0.33,
            "{}",
            smooth.width
        );
        assert!(
            rough.width < 1.0,
            "the nearest crossings are used: {}",
            rough.width
        );
    }

    #[test]
    fn flat_or_broken_profiles_have_no_edge() {
        assert!(edge_spread(&[0.5; 100], 0.01, 0.1, 1).is_none());
        let mut p = blurred_edge(0.1, 0.01, 100);
        p[50] = f64::NAN;
        assert!(edge_spread(&p, 0.01, 0.1, 1).is_none());
        assert!(edge_spread(&[0.1, 0.9], 0.01, 0.1, 1).is_none());
    }
}
