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
//!
//! Grey offset: a skin darker along the grey axis than the printer's white
//! needs density at every level, the blank patch included (a balance
//! scales with the level and cannot reach it). It is neutral, the same in
//! every channel, unless that reaches [`GREY_OFFSET_LIMIT`]; then it is
//! tinted like the skin's own origin (the density of its lightest pixels,
//! `tint = origin / mean(origin)`), so that the chart's blank patch moves
//! from the printer's white toward the skin rather than toward a grey.
//! Measured on the lab's dark skin (seed 2026, `skincal demo --tone
//! dark`): neutral, capped at 1, the mockup's S-CIELAB ΔE00 was 6.89 and
//! its chart's gamut floor 6.34; neutral with a cap of 3, 8.23 and 8.29;
//! tinted, its levels counted from the tinted base
//! (`fit::grey_balance::predicted_base`), 0.73 and 0.64.

use serde::{Deserialize, Serialize};

use crate::color::{CmykConverter, Transfer};

/// The largest grey balance either way, density per unit concentration:
/// 1 takes out as much neutral density as a unit of pigment brings; a
/// negative balance adds neutral density (a darker, greyer design, for a
/// skin the pigments' own colours print lighter than).
pub const GREY_BALANCE_LIMIT: f64 = 1.0;

/// The largest neutral grey offset (density added in every channel at
/// every level), density.
pub const GREY_OFFSET_LIMIT: f64 = 1.0;

/// The largest tinted grey offset (`offset · tint` added, the tint's
/// channels averaging 1), density: 5 % transmission, past any skin's
/// origin (the darkest measured, ISSA's darkest skins, sit near 2.4).
pub const TINTED_GREY_OFFSET_LIMIT: f64 = 3.0;

/// The density an offset adds to a layer's design colour in each channel:
/// `offset · tint` (R, G, B), neutral (`offset` in every channel) without
/// a tint.
pub fn offset_density(offset: f64, tint: Option<[f64; 3]>) -> [f64; 3] {
    tint.unwrap_or([1.0; 3]).map(|w| offset * w)
}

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
    layer_inks_offset(levels, vector, grey, [0.0; 3], converter)
}

/// As [`layer_inks`], with `offset` of density (R, G, B, each ≥ 0; see
/// [`offset_density`]) added at every level:
/// `exp(-c max(s_k - γ, 0) - offset_k)`.
pub fn layer_inks_offset(
    levels: &[f64],
    vector: [f64; 3],
    grey: f64,
    offset: [f64; 3],
    converter: &CmykConverter,
) -> Vec<LayerInk> {
    let design = vector.map(|s| (s - grey).max(0.0));
    let colours: Vec<([f64; 3], [f64; 3])> = levels
        .iter()
        .map(|&c| {
            let linear: [f64; 3] = std::array::from_fn(|k| (-c * design[k] - offset[k]).exp());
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

    #[test]
    fn an_offset_adds_its_density_at_every_level_in_its_tint() {
        let s = [0.4143, 0.357, 0.8372];
        let conv = CmykConverter::fallback();
        let levels = [0.0, 0.6];
        let plain = layer_inks(&levels, s, 0.0, &conv);
        let tint = [0.8, 1.0, 1.2];
        let offset = offset_density(0.5, Some(tint));
        assert_eq!(offset, [0.4, 0.5, 0.6]);
        assert_eq!(offset_density(0.5, None), [0.5; 3]);
        let tinted = layer_inks_offset(&levels, s, 0.0, offset, &conv);
        for (p, t) in plain.iter().zip(&tinted) {
            for ((t, p), o) in t.linear_rgb.iter().zip(p.linear_rgb).zip(offset) {
                assert!((t / p - (-o).exp()).abs() < 1e-12, "{o}: {t} / {p}");
            }
        }
        // The blank patch is no longer white: it carries ink, most where
        // the tint is densest (blue: yellow).
        let blank = tinted[0].cmyk;
        assert!(blank[2] > blank[0] && blank[2] > 0.0, "{blank:?}");
    }
}
