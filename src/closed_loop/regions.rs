//! Area-mean colour readings of a compared print: the interior split into a
//! grid of regions, each read as a spectrophotometer with a large aperture
//! would (the mean linear RGB of its pixels, then colour), for the original
//! and the print side by side, as a profile verification (DisplayCAL's,
//! ArgyllCMS's `profcheck -v`) lists patches.

use serde::{Deserialize, Serialize};

use crate::color::appearance::delta_e00;
use crate::color::camera_model::CameraColorimetry;
use crate::color::colorimetry::{LabWhite, lab_of_xyz};

/// Columns of the region grid over the compared interior.
pub const REGION_COLUMNS: usize = 6;
/// Rows of the region grid (6 × 4, as a ColorChecker's patches).
pub const REGION_ROWS: usize = 4;
/// A region is read when at least this share of it lies in the interior.
const MIN_INTERIOR_SHARE: f64 = 0.5;

/// One region's reading of the original and of the print.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RegionColour {
    /// Row letter and column number, `A1` at the top left (as a checker's).
    pub label: String,
    /// Its pixels in the original's grid: `[x0, y0, x1, y1]`, end exclusive.
    pub bounds_px: [usize; 4],
    /// Interior pixels it averages.
    pub pixels: usize,
    /// CIELAB of the original's mean colour (white as the file's appearance method says).
    pub reference_lab: [f64; 3],
    /// CIELAB of the print's mean colour.
    pub print_lab: [f64; 3],
    /// CIEDE2000 between them.
    pub delta_e00: f64,
    /// The original's colour as 8-bit sRGB, for a swatch on screen.
    pub reference_srgb: [u8; 3],
    /// The print's colour as 8-bit sRGB.
    pub print_srgb: [u8; 3],
}

/// The regions of `interior` (row-major, `width` × `height`) in a
/// [`REGION_COLUMNS`] × [`REGION_ROWS`] grid over its bounding box, each
/// the mean of `reference` and of `print` (linear camera RGB) over its
/// interior pixels, taken to colour by `colorimetry`. Regions less than
/// half interior are left out.
pub fn region_colours(
    reference: &[[f32; 3]],
    print: &[[f32; 3]],
    interior: &[bool],
    width: usize,
    colorimetry: &CameraColorimetry,
) -> Vec<RegionColour> {
    let Some([x0, y0, x1, y1]) = bounding_box(interior, width) else {
        return Vec::new();
    };
    let edges = |lo: usize, hi: usize, parts: usize| -> Vec<usize> {
        (0..=parts).map(|i| lo + (hi - lo) * i / parts).collect()
    };
    let (xs, ys) = (edges(x0, x1, REGION_COLUMNS), edges(y0, y1, REGION_ROWS));
    let white = colorimetry.white();
    let lab = |rgb: [f32; 3]| lab_of_xyz(colorimetry.xyz(rgb), white);
    let mut out = Vec::new();
    for row in 0..REGION_ROWS {
        for column in 0..REGION_COLUMNS {
            let bounds = [xs[column], ys[row], xs[column + 1], ys[row + 1]];
            let area = (bounds[2] - bounds[0]) * (bounds[3] - bounds[1]);
            let mut sums = [[0.0f64; 3]; 2];
            let mut pixels = 0usize;
            for y in bounds[1]..bounds[3] {
                for x in bounds[0]..bounds[2] {
                    let i = y * width + x;
                    if !interior[i] {
                        continue;
                    }
                    pixels += 1;
                    for k in 0..3 {
                        sums[0][k] += reference[i][k] as f64;
                        sums[1][k] += print[i][k] as f64;
                    }
                }
            }
            if area == 0 || (pixels as f64) < MIN_INTERIOR_SHARE * area as f64 {
                continue;
            }
            let mean = |s: [f64; 3]| s.map(|v| (v / pixels as f64) as f32);
            let (reference_lab, print_lab) = (lab(mean(sums[0])), lab(mean(sums[1])));
            out.push(RegionColour {
                label: format!("{}{}", (b'A' + row as u8) as char, column + 1),
                bounds_px: bounds,
                pixels,
                reference_lab,
                print_lab,
                delta_e00: delta_e00(reference_lab, print_lab),
                reference_srgb: srgb_of_lab(reference_lab, white),
                print_srgb: srgb_of_lab(print_lab, white),
            });
        }
    }
    out
}

/// The smallest `[x0, y0, x1, y1]` (end exclusive) holding every true pixel.
fn bounding_box(mask: &[bool], width: usize) -> Option<[usize; 4]> {
    let mut b: Option<[usize; 4]> = None;
    for (i, _) in mask.iter().enumerate().filter(|(_, m)| **m) {
        let (x, y) = (i % width, i / width);
        let v = b.get_or_insert([x, y, x + 1, y + 1]);
        *v = [v[0].min(x), v[1].min(y), v[2].max(x + 1), v[3].max(y + 1)];
    }
    b
}

/// 8-bit sRGB of a CIELAB colour against `white` (D50 adapted to sRGB's
/// D65 with the Bradford transform), clipped to the sRGB gamut: a swatch.
pub fn srgb_of_lab(lab: [f64; 3], white: LabWhite) -> [u8; 3] {
    use palette::chromatic_adaptation::AdaptFromUnclamped;
    use palette::white_point::{D50, D65};
    use palette::{FromColor, Lab, Srgb, Xyz};
    let xyz: Xyz<D65, f64> = match white {
        LabWhite::D65 => Xyz::from_color(Lab::<D65, f64>::new(lab[0], lab[1], lab[2])),
        LabWhite::D50 => {
            let d50 = Xyz::<D50, f64>::from_color(Lab::<D50, f64>::new(lab[0], lab[1], lab[2]));
            Xyz::<D65, f64>::adapt_from_unclamped(d50)
        }
    };
    let rgb = Srgb::<f64>::from_color(xyz);
    [rgb.red, rgb.green, rgb.blue].map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regions_read_the_mean_of_their_interior_and_leave_the_rim_out() {
        let (w, h) = (60, 40);
        // Interior: everything but a 6 px rim; the print is darker on the right half.
        let interior: Vec<bool> = (0..w * h)
            .map(|i| (6..w - 6).contains(&(i % w)) && (6..h - 6).contains(&(i / w)))
            .collect();
        let reference = vec![[0.5f32, 0.4, 0.35]; w * h];
        let print: Vec<[f32; 3]> = (0..w * h)
            .map(|i| {
                if i % w < w / 2 {
                    [0.5, 0.4, 0.35]
                } else {
                    [0.45, 0.36, 0.315]
                }
            })
            .collect();
        let regions = region_colours(
            &reference,
            &print,
            &interior,
            w,
            &CameraColorimetry::ApproximateSrgb,
        );
        assert_eq!(regions.len(), REGION_COLUMNS * REGION_ROWS);
        assert_eq!(regions[0].label, "A1");
        assert_eq!(regions[0].bounds_px[..2], [6, 6]);
        assert_eq!(regions.last().unwrap().label, "D6");
        assert_eq!(regions.iter().map(|r| r.pixels).sum::<usize>(), 48 * 28);
        assert!(regions[0].delta_e00 < 1e-9, "left: the same colour");
        assert!(regions[5].delta_e00 > 2.0, "right: darker");
        assert!(regions[0].reference_lab[0] > regions[5].print_lab[0]);
    }

    #[test]
    fn no_interior_no_regions() {
        let none = region_colours(
            &[[0.5; 3]; 4],
            &[[0.5; 3]; 4],
            &[false; 4],
            2,
            &CameraColorimetry::ApproximateSrgb,
        );
        assert!(none.is_empty());
    }

    #[test]
    fn white_and_grey_swatches() {
        assert_eq!(
            srgb_of_lab([100.0, 0.0, 0.0], LabWhite::D65),
            [255, 255, 255]
        );
        assert_eq!(
            srgb_of_lab([100.0, 0.0, 0.0], LabWhite::D50),
            [255, 255, 255]
        );
        // L* 53.39 is sRGB's middle code (0.5 encoded, 0.214 linear).
        let grey = srgb_of_lab([53.39, 0.0, 0.0], LabWhite::D50);
        assert!(grey.iter().all(|&v| (127..=129).contains(&v)), "{grey:?}");
    }
}
