//! Optical density `d = -ln(v)` of linear RGB relative to white.
//!
//! Tsumura, Haneishi & Miyake (1999), "Independent-component analysis of skin
//! color image", JOSA A 16(9): the skin model is linear in optical density, so
//! every pigment computation starts here.

use super::Transfer;

/// Default lower bound on `v` (linear, relative to white): 1e-4, i.e. density
/// 9.21. Pixels at or below it carry no usable signal and are masked.
pub const DEFAULT_DENSITY_EPS: f32 = 1e-4;

/// Optical density of one linear value relative to white, or `None` when the
/// value is at or below `eps` (masked, never clamped into a fit) or not finite.
#[inline]
pub fn optical_density(v: f32, eps: f32) -> Option<f32> {
    if v > eps && v.is_finite() {
        Some(-v.ln())
    } else {
        None
    }
}

/// A per-code-value table of densities for 16-bit input (8-bit data is
/// widened to 16 bits by `x * 257`).
///
/// Entry `i` holds `-ln(transfer(i / 65535) / white)` for one channel, or NaN
/// where the pixel must be masked: at or below `eps`, or at the saturation
/// code. Looking densities up instead of calling `ln` per pixel is what lets
/// decomposition run at memory speed (see `benches/pigment.rs`).
#[derive(Debug, Clone)]
pub struct DensityLut {
    table: Vec<f32>,
}

impl DensityLut {
    /// Builds the table for one channel.
    ///
    /// - `transfer`: how code values map to linear light.
    /// - `white`: the linear value (0..1 of full scale) of the white reference
    ///   in this channel; `v = linear / white`.
    /// - `saturation_code`: code values at or above this (0..=65535) are masked.
    /// - `eps`: lower bound on `v`, see [`DEFAULT_DENSITY_EPS`].
    pub fn new(transfer: Transfer, white: f32, saturation_code: u16, eps: f32) -> Self {
        let table = (0..=u16::MAX)
            .map(|code| {
                if code >= saturation_code {
                    return f32::NAN;
                }
                let linear = transfer.to_linear(code as f32 / 65535.0);
                optical_density(linear / white, eps).unwrap_or(f32::NAN)
            })
            .collect();
        Self { table }
    }

    /// Density of one code value; NaN means masked.
    #[inline(always)]
    pub fn get(&self, code: u16) -> f32 {
        // The table has exactly 65536 entries, so any u16 indexes it.
        self.table[code as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn density_masks_non_positive_and_tiny_values() {
        assert_eq!(optical_density(1.0, 1e-4), Some(0.0));
        assert!((optical_density(0.5, 1e-4).unwrap() - std::f32::consts::LN_2).abs() < 1e-7);
        assert_eq!(optical_density(1e-4, 1e-4), None);
        assert_eq!(optical_density(0.0, 1e-4), None);
        assert_eq!(optical_density(-0.1, 1e-4), None);
        assert_eq!(optical_density(f32::NAN, 1e-4), None);
    }

    #[test]
    fn lut_matches_direct_computation_and_masks_saturation() {
        let lut = DensityLut::new(Transfer::Srgb, 0.8, 65535, 1e-4);
        for code in [1u16, 100, 1000, 30000, 65534] {
            let direct = -(Transfer::Srgb.to_linear(code as f32 / 65535.0) / 0.8).ln();
            let got = lut.get(code);
            if direct > 9.2 {
                assert!(got.is_nan());
            } else {
                assert!((got - direct).abs() < 1e-5, "{code}: {got} vs {direct}");
            }
        }
        assert!(lut.get(0).is_nan());
        assert!(lut.get(65535).is_nan());
    }
}
