//! The X-Rite (GretagMacbeth) ColorChecker Classic: its 24 patches, their
//! layout, reflectance spectra as published, and the reference CIELAB a
//! camera is characterised against when no reference file is given.
//!
//! Spectra: N. Ohta, *The Basis of Color Reproduction Engineering* (Corona,
//! 1997), the measurements of one chart, as tabulated by the colour-science
//! project (`colour.characterisation.datasets.colour_checkers`,
//! `DATA_COLORCHECKER_N_OHTA`; the same values as the Munsell Color Science
//! Laboratory's `MacbethColorChecker.xls`), sampled here at 400–700 nm in
//! 10 nm steps. The built-in reference is their CIELAB under D50 (CIE 1931
//! 2°) computed by [`crate::color::colorimetry`]; a lab's own chart comes
//! with its own measured reference (`--reference FILE`), which is better:
//! charts differ from batch to batch and age.
//!
//! Layout: 6 columns × 4 rows of square patches on a black surround, the
//! white-to-black neutral row at the bottom when the chart is upright
//! (patch 1, "dark skin", top left). Sizes are about the Classic's
//! (279 × 216 mm card; 40 mm patches here, 5 mm gaps, 9 mm border).

use super::colorimetry::{
    D50, D50_WHITE, LabWhite, Spectrum, lab_of_xyz, white_of, xyz_of_reflectance,
};

/// Number of patches.
pub const PATCHES: usize = 24;
/// Patch columns (the chart's long side).
pub const COLUMNS: usize = 6;
/// Patch rows.
pub const ROWS: usize = 4;
/// Side of a patch, mm.
pub const PATCH_MM: f64 = 40.0;
/// Gap between patches, mm.
pub const GAP_MM: f64 = 5.0;
/// Black border around the patches, mm.
pub const BORDER_MM: f64 = 9.0;
/// Reflectance of the black surround (flat; about that of the Classic's matte black card).
pub const SURROUND_REFLECTANCE: f64 = 0.035;

/// The chart's width (long side), mm.
pub fn width_mm() -> f64 {
    2.0 * BORDER_MM + COLUMNS as f64 * PATCH_MM + (COLUMNS - 1) as f64 * GAP_MM
}

/// The chart's height, mm.
pub fn height_mm() -> f64 {
    2.0 * BORDER_MM + ROWS as f64 * PATCH_MM + (ROWS - 1) as f64 * GAP_MM
}

/// Top-left corner of patch `i` (0-based, row-major from "dark skin"), mm
/// from the chart's top-left corner.
pub fn patch_origin_mm(i: usize) -> [f64; 2] {
    let (col, row) = ((i % COLUMNS) as f64, (i / COLUMNS) as f64);
    [
        BORDER_MM + col * (PATCH_MM + GAP_MM),
        BORDER_MM + row * (PATCH_MM + GAP_MM),
    ]
}

/// The patch under chart point (`x_mm`, `y_mm`), if any.
pub fn patch_at(x_mm: f64, y_mm: f64) -> Option<usize> {
    let pitch = PATCH_MM + GAP_MM;
    let (u, v) = (x_mm - BORDER_MM, y_mm - BORDER_MM);
    if u < 0.0 || v < 0.0 {
        return None;
    }
    let (col, row) = ((u / pitch) as usize, (v / pitch) as usize);
    let inside = u - col as f64 * pitch < PATCH_MM && v - row as f64 * pitch < PATCH_MM;
    (col < COLUMNS && row < ROWS && inside).then_some(row * COLUMNS + col)
}

/// Patch names, row-major from the top left.
pub const NAMES: [&str; PATCHES] = [
    "dark skin",
    "light skin",
    "blue sky",
    "foliage",
    "blue flower",
    "bluish green",
    "orange",
    "purplish blue",
    "moderate red",
    "purple",
    "yellow green",
    "orange yellow",
    "blue",
    "green",
    "red",
    "yellow",
    "magenta",
    "cyan",
    "white 9.5 (.05 D)",
    "neutral 8 (.23 D)",
    "neutral 6.5 (.44 D)",
    "neutral 5 (.70 D)",
    "neutral 3.5 (1.05 D)",
    "black 2 (1.5 D)",
];

/// The patch's label as X-Rite's and ArgyllCMS's reference files give it:
/// row letter A–D and column number 1–6 ("A1" is dark skin, "D6" black).
pub fn label(i: usize) -> String {
    format!(
        "{}{}",
        (b'A' + (i / COLUMNS) as u8) as char,
        i % COLUMNS + 1
    )
}

/// The patch a label names ("A1".."D6", also "A01" as ArgyllCMS writes it;
/// case-insensitive), if any.
pub fn index_of_label(label: &str) -> Option<usize> {
    let mut chars = label.trim().chars();
    let row = chars.next()?.to_ascii_uppercase();
    let col: usize = chars.as_str().parse().ok()?;
    let row = (row as u32).checked_sub('A' as u32)? as usize;
    (row < ROWS && (1..=COLUMNS).contains(&col)).then(|| row * COLUMNS + col - 1)
}

/// The built-in reference: CIELAB (D50, 2°) of each patch from [`SPECTRA`],
/// relative to the perfect diffuser computed with the same tables (scaled
/// to CIE 15's D50 white point, which CIELAB here is taken against).
pub fn builtin_reference_lab() -> [[f64; 3]; PATCHES] {
    let computed = white_of(&D50);
    let standard = D50_WHITE;
    std::array::from_fn(|i| {
        let xyz = xyz_of_reflectance(&SPECTRA[i], &D50);
        lab_of_xyz(
            std::array::from_fn(|c| xyz[c] * standard[c] / computed[c]),
            LabWhite::D50,
        )
    })
}

/// Spectral reflectance (0..1) of each patch, row-major (Ohta 1997).
// 0.318 in "blue flower" is a measured reflectance, not 1/π.
#[allow(clippy::approx_constant)]
pub const SPECTRA: [Spectrum; PATCHES] = [
    // dark skin
    [
        0.065, 0.068, 0.064, 0.059, 0.055, 0.053, 0.052, 0.052, 0.054, 0.057, 0.061, 0.065, 0.07,
        0.074, 0.076, 0.079, 0.087, 0.1, 0.115, 0.129, 0.138, 0.146, 0.154, 0.163, 0.173, 0.188,
        0.204, 0.222, 0.242, 0.261, 0.282,
    ],
    // light skin
    [
        0.182, 0.197, 0.201, 0.205, 0.212, 0.224, 0.24, 0.262, 0.282, 0.293, 0.301, 0.321, 0.322,
        0.298, 0.292, 0.3, 0.295, 0.305, 0.358, 0.435, 0.494, 0.53, 0.55, 0.564, 0.574, 0.59,
        0.605, 0.624, 0.652, 0.682, 0.713,
    ],
    // blue sky
    [
        0.266, 0.32, 0.336, 0.337, 0.335, 0.331, 0.322, 0.31, 0.293, 0.276, 0.26, 0.243, 0.225,
        0.208, 0.198, 0.191, 0.183, 0.172, 0.163, 0.157, 0.15, 0.144, 0.137, 0.13, 0.123, 0.118,
        0.112, 0.108, 0.105, 0.104, 0.103,
    ],
    // foliage
    [
        0.05, 0.049, 0.05, 0.052, 0.054, 0.058, 0.061, 0.064, 0.067, 0.07, 0.078, 0.106, 0.155,
        0.181, 0.177, 0.157, 0.137, 0.126, 0.122, 0.115, 0.104, 0.098, 0.098, 0.1, 0.097, 0.095,
        0.095, 0.101, 0.125, 0.174, 0.247,
    ],
    // blue flower
    [
        0.328, 0.418, 0.446, 0.448, 0.444, 0.434, 0.421, 0.405, 0.381, 0.362, 0.342, 0.314, 0.271,
        0.231, 0.211, 0.209, 0.201, 0.196, 0.206, 0.223, 0.235, 0.245, 0.243, 0.247, 0.269, 0.318,
        0.384, 0.446, 0.49, 0.511, 0.52,
    ],
    // bluish green
    [
        0.252, 0.303, 0.322, 0.336, 0.353, 0.375, 0.408, 0.46, 0.523, 0.566, 0.582, 0.58, 0.569,
        0.549, 0.519, 0.48, 0.436, 0.392, 0.346, 0.302, 0.26, 0.234, 0.221, 0.215, 0.21, 0.208,
        0.211, 0.22, 0.233, 0.244, 0.252,
    ],
    // orange
    [
        0.054, 0.053, 0.052, 0.052, 0.052, 0.052, 0.052, 0.053, 0.055, 0.057, 0.061, 0.068, 0.086,
        0.12, 0.17, 0.228, 0.297, 0.38, 0.452, 0.503, 0.532, 0.552, 0.566, 0.578, 0.587, 0.599,
        0.604, 0.608, 0.615, 0.622, 0.628,
    ],
    // purplish blue
    [
        0.231, 0.293, 0.324, 0.348, 0.373, 0.387, 0.374, 0.345, 0.301, 0.247, 0.202, 0.167, 0.137,
        0.116, 0.106, 0.099, 0.09, 0.083, 0.083, 0.086, 0.087, 0.085, 0.084, 0.088, 0.098, 0.111,
        0.123, 0.126, 0.12, 0.115, 0.116,
    ],
    // moderate red
    [
        0.144, 0.144, 0.138, 0.132, 0.131, 0.129, 0.126, 0.125, 0.119, 0.109, 0.103, 0.1, 0.094,
        0.089, 0.092, 0.102, 0.108, 0.112, 0.157, 0.274, 0.415, 0.517, 0.567, 0.591, 0.601, 0.607,
        0.607, 0.605, 0.605, 0.605, 0.606,
    ],
    // purple
    [
        0.177, 0.199, 0.206, 0.19, 0.168, 0.144, 0.12, 0.101, 0.086, 0.075, 0.067, 0.061, 0.058,
        0.054, 0.052, 0.053, 0.055, 0.054, 0.052, 0.053, 0.059, 0.074, 0.099, 0.126, 0.149, 0.172,
        0.193, 0.217, 0.248, 0.282, 0.319,
    ],
    // yellow green
    [
        0.06, 0.061, 0.062, 0.064, 0.068, 0.075, 0.085, 0.104, 0.135, 0.185, 0.269, 0.384, 0.484,
        0.534, 0.545, 0.533, 0.513, 0.487, 0.454, 0.416, 0.374, 0.346, 0.331, 0.325, 0.32, 0.319,
        0.324, 0.337, 0.354, 0.368, 0.379,
    ],
    // orange yellow
    [
        0.065, 0.064, 0.064, 0.064, 0.065, 0.067, 0.069, 0.077, 0.092, 0.107, 0.123, 0.146, 0.193,
        0.273, 0.374, 0.456, 0.512, 0.554, 0.584, 0.609, 0.624, 0.635, 0.645, 0.654, 0.662, 0.672,
        0.676, 0.678, 0.685, 0.69, 0.696,
    ],
    // blue
    [
        0.136, 0.175, 0.208, 0.244, 0.29, 0.335, 0.338, 0.302, 0.239, 0.172, 0.12, 0.086, 0.066,
        0.054, 0.048, 0.045, 0.043, 0.041, 0.04, 0.04, 0.039, 0.04, 0.04, 0.041, 0.042, 0.042,
        0.043, 0.044, 0.044, 0.045, 0.048,
    ],
    // green
    [
        0.058, 0.059, 0.059, 0.062, 0.065, 0.07, 0.078, 0.091, 0.113, 0.14, 0.18, 0.244, 0.324,
        0.363, 0.355, 0.323, 0.281, 0.238, 0.196, 0.158, 0.124, 0.101, 0.089, 0.084, 0.08, 0.077,
        0.075, 0.075, 0.078, 0.082, 0.088,
    ],
    // red
    [
        0.051, 0.05, 0.049, 0.049, 0.049, 0.049, 0.048, 0.047, 0.045, 0.044, 0.044, 0.044, 0.044,
        0.044, 0.045, 0.047, 0.05, 0.057, 0.072, 0.109, 0.192, 0.332, 0.486, 0.598, 0.654, 0.686,
        0.7, 0.707, 0.718, 0.724, 0.729,
    ],
    // yellow
    [
        0.053, 0.053, 0.052, 0.053, 0.053, 0.055, 0.059, 0.075, 0.121, 0.202, 0.303, 0.394, 0.475,
        0.544, 0.597, 0.63, 0.66, 0.686, 0.708, 0.726, 0.737, 0.746, 0.753, 0.761, 0.768, 0.777,
        0.78, 0.781, 0.785, 0.787, 0.792,
    ],
    // magenta
    [
        0.283, 0.343, 0.359, 0.35, 0.327, 0.298, 0.267, 0.239, 0.209, 0.182, 0.163, 0.146, 0.124,
        0.106, 0.102, 0.107, 0.106, 0.112, 0.141, 0.198, 0.279, 0.394, 0.522, 0.628, 0.696, 0.742,
        0.766, 0.78, 0.791, 0.798, 0.804,
    ],
    // cyan
    [
        0.195, 0.238, 0.258, 0.281, 0.315, 0.352, 0.391, 0.434, 0.458, 0.457, 0.433, 0.392, 0.339,
        0.282, 0.228, 0.18, 0.141, 0.114, 0.097, 0.088, 0.08, 0.075, 0.073, 0.073, 0.073, 0.074,
        0.076, 0.077, 0.075, 0.074, 0.072,
    ],
    // white 9.5 (.05 D)
    [
        0.409, 0.671, 0.84, 0.878, 0.883, 0.886, 0.887, 0.888, 0.888, 0.888, 0.887, 0.887, 0.887,
        0.887, 0.887, 0.886, 0.887, 0.888, 0.887, 0.886, 0.887, 0.889, 0.891, 0.891, 0.89, 0.889,
        0.889, 0.888, 0.888, 0.888, 0.888,
    ],
    // neutral 8 (.23 D)
    [
        0.372, 0.529, 0.58, 0.585, 0.587, 0.588, 0.586, 0.583, 0.581, 0.58, 0.58, 0.58, 0.581,
        0.582, 0.583, 0.583, 0.584, 0.586, 0.588, 0.588, 0.588, 0.586, 0.585, 0.583, 0.58, 0.578,
        0.576, 0.574, 0.572, 0.57, 0.568,
    ],
    // neutral 6.5 (.44 D)
    [
        0.289, 0.346, 0.357, 0.359, 0.361, 0.362, 0.361, 0.358, 0.357, 0.356, 0.356, 0.356, 0.357,
        0.357, 0.358, 0.358, 0.359, 0.36, 0.361, 0.361, 0.36, 0.359, 0.357, 0.355, 0.353, 0.351,
        0.349, 0.346, 0.345, 0.343, 0.341,
    ],
    // neutral 5 (.70 D)
    [
        0.183, 0.199, 0.202, 0.203, 0.205, 0.205, 0.204, 0.203, 0.202, 0.202, 0.202, 0.202, 0.202,
        0.203, 0.203, 0.203, 0.203, 0.204, 0.205, 0.205, 0.204, 0.204, 0.203, 0.201, 0.2, 0.198,
        0.197, 0.196, 0.195, 0.194, 0.192,
    ],
    // neutral 3.5 (1.05 D)
    [
        0.091, 0.094, 0.094, 0.094, 0.095, 0.095, 0.094, 0.094, 0.093, 0.093, 0.092, 0.093, 0.093,
        0.093, 0.093, 0.093, 0.093, 0.093, 0.093, 0.093, 0.092, 0.092, 0.091, 0.09, 0.09, 0.089,
        0.089, 0.088, 0.087, 0.087, 0.086,
    ],
    // black 2 (1.5 D)
    [
        0.035, 0.036, 0.036, 0.036, 0.035, 0.035, 0.035, 0.035, 0.034, 0.034, 0.034, 0.034, 0.034,
        0.034, 0.034, 0.034, 0.033, 0.033, 0.033, 0.033, 0.033, 0.033, 0.033, 0.033, 0.033, 0.033,
        0.033, 0.033, 0.033, 0.032, 0.032,
    ],
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_layout_is_the_classics() {
        assert_eq!(width_mm(), 283.0);
        assert_eq!(height_mm(), 193.0);
        assert_eq!(label(0), "A1");
        assert_eq!(label(5), "A6");
        assert_eq!(label(18), "D1");
        assert_eq!(label(23), "D6");
        for i in 0..PATCHES {
            assert_eq!(index_of_label(&label(i)), Some(i));
        }
        assert_eq!(index_of_label("b03"), Some(8));
        assert_eq!(index_of_label("D06"), Some(23));
        assert_eq!(index_of_label("E1"), None);
        assert_eq!(index_of_label("A7"), None);
        for i in 0..PATCHES {
            let [x, y] = patch_origin_mm(i);
            assert_eq!(patch_at(x + 20.0, y + 20.0), Some(i));
        }
        assert_eq!(patch_at(BORDER_MM + PATCH_MM + 1.0, 20.0), None, "a gap");
        assert_eq!(patch_at(2.0, 2.0), None, "the border");
    }

    #[test]
    fn the_reference_is_near_the_published_values() {
        // X-Rite's published D50 values for the pre-2009 chart (BabelColor,
        // "ColorChecker RGB and spectra"): dark skin 37.99/13.56/14.06,
        // white 96.54/-0.43/1.19, black 20.46/-0.08/-0.97. Ohta's single
        // chart, truncated to 400–700 nm, lands within a few units.
        let lab = builtin_reference_lab();
        let de = |i: usize, want: [f64; 3]| crate::color::appearance::delta_e00(lab[i], want);
        assert!(de(0, [37.99, 13.56, 14.06]) < 3.0, "{:?}", lab[0]);
        assert!(de(18, [96.54, -0.43, 1.19]) < 2.0, "{:?}", lab[18]);
        assert!(de(23, [20.46, -0.08, -0.97]) < 2.0, "{:?}", lab[23]);
        // The neutral row gets darker left to right.
        for i in 18..23 {
            assert!(lab[i][0] > lab[i + 1][0] + 10.0);
        }
    }
}
