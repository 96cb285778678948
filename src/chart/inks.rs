//! The colour of each pigment layer and the CMYK that prints it.
//!
//! A layer at concentration `c` of pigment vector `s` transmits
//! `exp(-c s)` (linear RGB relative to white; Tsumura et al. 2003, eq. 1
//! without shading and origin). That colour is encoded as sRGB and converted
//! to printer CMYK through the ICC profile.
//!
//! Grey balance: the printed stack comes out greyer than its design (the
//! light trapped under the surface passes the inks again, the dots spread
//! it), so a chart designed as the pigments' own colours measures a large
//! shading component `k` that no pigment model controls, and the mockup
//! prints darker than the skin. The design can take `γ c` of neutral
//! density out of the layer's colour, `exp(-c max(s - γ, 0))`: a more
//! saturated, lighter colour whose print has the pigment's hue at less
//! grey. `γ` is chosen from measured charts (`crate::fit::grey_balance`).

use serde::{Deserialize, Serialize};

use crate::color::{CmykConverter, Transfer};

/// The largest grey balance either way, density per unit concentration:
/// 1 takes out as much neutral density as a unit of pigment brings; a
/// negative balance adds neutral density (a darker, greyer design, for a
/// skin the pigments' own colours print lighter than).
pub const GREY_BALANCE_LIMIT: f64 = 1.0;

/// The largest grey offset (neutral density added at every level), density.
pub const GREY_OFFSET_LIMIT: f64 = 1.0;

/// One level of one layer.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LayerInk {
    /// Concentration, density units.
    pub concentration: f64,
    /// Linear RGB relative to white, `exp(-c s)`, 0..1.
    pub linear_rgb: [f64; 3],
    /// The same colour, sRGB-encoded, 0..1.
    pub srgb: [f64; 3],
    /// CMYK coverages that print it, 0..1.
    pub cmyk: [f32; 4],
}

/// The inks of every level of a layer with pigment vector `vector`, with
/// the grey balance `grey` (density taken out per unit concentration in
/// every channel, 0 = none, negative = added, within ±[`GREY_BALANCE_LIMIT`];
/// no channel goes below zero density).
pub fn layer_inks(
    levels: &[f64],
    vector: [f64; 3],
    grey: f64,
    converter: &CmykConverter,
) -> Vec<LayerInk> {
    layer_inks_offset(levels, vector, grey, 0.0, converter)
}

/// As [`layer_inks`], with `offset` of neutral density (0..=[`GREY_OFFSET_LIMIT`])
/// added in every channel at every level: `exp(-c max(s - γ, 0) - offset)`.
pub fn layer_inks_offset(
    levels: &[f64],
    vector: [f64; 3],
    grey: f64,
    offset: f64,
    converter: &CmykConverter,
) -> Vec<LayerInk> {
    let design = vector.map(|s| (s - grey).max(0.0));
    let colours: Vec<([f64; 3], [f64; 3])> = levels
        .iter()
        .map(|&c| {
            let linear = design.map(|s| (-c * s - offset).exp());
            let srgb = linear.map(|v| Transfer::Srgb.from_linear(v as f32) as f64);
            (linear, srgb)
        })
        .collect();
    let srgb16: Vec<[u16; 3]> = colours
        .iter()
        .map(|(_, s)| s.map(|v| (v.clamp(0.0, 1.0) * 65535.0).round() as u16))
        .collect();
    let cmyk = converter.convert(&srgb16);
    levels
        .iter()
        .zip(colours)
        .zip(cmyk)
        .map(|((&concentration, (linear_rgb, srgb)), cmyk)| LayerInk {
            concentration,
            linear_rgb,
            srgb,
            cmyk,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_concentration_is_white_and_ink_grows_with_concentration() {
        let inks = layer_inks(
            &[0.0, 0.5, 1.0],
            [0.4143, 0.357, 0.8372],
            0.0,
            &CmykConverter::fallback(),
        );
        assert_eq!(inks[0].linear_rgb, [1.0, 1.0, 1.0]);
        assert_eq!(inks[0].cmyk, [0.0, 0.0, 0.0, 0.0]);
        let total = |i: &LayerInk| i.cmyk.iter().sum::<f32>();
        assert!(total(&inks[0]) < total(&inks[1]) && total(&inks[1]) < total(&inks[2]));
        // Melanin absorbs blue most: yellow is the main ink.
        let c = inks[2].cmyk;
        assert!(c[2] > c[0] && c[2] > c[1], "{c:?}");
    }

    #[test]
    fn grey_balance_takes_neutral_density_out_and_keeps_the_hue() {
        let s = [0.4143, 0.357, 0.8372];
        let conv = CmykConverter::fallback();
        let plain = layer_inks(&[0.6], s, 0.0, &conv)[0];
        let balanced = layer_inks(&[0.6], s, 0.2, &conv)[0];
        // Lighter in every channel, by exp(0.2 c) where no channel clips.
        for k in 0..3 {
            let ratio = balanced.linear_rgb[k] / plain.linear_rgb[k];
            assert!((ratio - (0.2f64 * 0.6).exp()).abs() < 1e-12, "{k}: {ratio}");
        }
        // Less of every ink; blue is still absorbed most.
        assert!(balanced.cmyk.iter().zip(&plain.cmyk).all(|(b, p)| b <= p));
        assert!(balanced.cmyk[2] > balanced.cmyk[0]);
        // Past the smallest component that channel stays at zero density.
        let far = layer_inks(&[0.6], s, 0.5, &conv)[0];
        assert_eq!(far.linear_rgb[0], 1.0);
        assert_eq!(far.linear_rgb[1], 1.0);
    }
}
