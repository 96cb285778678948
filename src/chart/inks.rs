//! The colour of each pigment layer and the CMYK that prints it.
//!
//! A layer at concentration `c` of pigment vector `s` transmits
//! `exp(-c s)` (linear RGB relative to white; Tsumura et al. 2003, eq. 1
//! without shading and origin). That colour is encoded as sRGB and converted
//! to printer CMYK through the ICC profile.

use serde::{Deserialize, Serialize};

use crate::color::{CmykConverter, Transfer};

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

/// The inks of every level of a layer with pigment vector `vector`.
pub fn layer_inks(levels: &[f64], vector: [f64; 3], converter: &CmykConverter) -> Vec<LayerInk> {
    let colours: Vec<([f64; 3], [f64; 3])> = levels
        .iter()
        .map(|&c| {
            let linear = vector.map(|s| (-c * s).exp());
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
}
