//! Appearance of a photographed print against its original: S-CIELAB
//! ΔE00 for a stated viewing distance ([`crate::color::scielab`]).
//!
//! The reference is what a flat print should reproduce: the original photo
//! without its shading (`v · exp(k)`, the shading density `k` taken out
//! along (1, 1, 1)), since the print is rendered from shading-free maps.
//! The photographed print is averaged over each original pixel's footprint
//! (4 × 4 samples) into the original's geometry, and both images go
//! through the same filter there; pixels whose filter support reaches the
//! image's edge, the print's edge or a masked pixel are left out, so the
//! backdrop never mixes into the rim. The interior is also read as a grid
//! of area-mean colours ([`super::regions`]), for a verification table.

use crate::color::appearance::delta_e00;
use crate::color::camera_model::CameraColorimetry;
use crate::color::scielab::{Scielab, mm_per_degree};
use crate::stats::percentile;

use super::maps::{AppearanceDifference, sample_with};
use super::regions::region_colours;

/// The viewing distance the closed loop judges a print at, mm (a hand-held
/// print; the compare issue's default).
pub const VIEWING_DISTANCE_MM: f64 = 400.0;

/// How [`compare_appearance`] computes without a camera characterisation,
/// as written into `closed-loop.json`.
pub const APPEARANCE_METHOD: &str = "S-CIELAB (Zhang & Wandell 1996) CIEDE2000 under D65, camera RGB read as linear sRGB; reference: the original without its shading; rim within the filter's support excluded";

/// How the appearance is judged: the viewer's distance and the camera's colorimetry.
#[derive(Debug, Clone, PartialEq)]
pub struct AppearanceSettings {
    /// Viewing distance the S-CIELAB filter is made for, mm (> 0).
    pub viewing_distance_mm: f64,
    /// How camera RGB becomes colour.
    pub colorimetry: CameraColorimetry,
}

impl Default for AppearanceSettings {
    /// [`VIEWING_DISTANCE_MM`], camera RGB read as linear sRGB.
    fn default() -> Self {
        Self {
            viewing_distance_mm: VIEWING_DISTANCE_MM,
            colorimetry: CameraColorimetry::ApproximateSrgb,
        }
    }
}

impl AppearanceSettings {
    /// The method line written into the files.
    pub fn method(&self) -> String {
        match &self.colorimetry {
            CameraColorimetry::ApproximateSrgb => APPEARANCE_METHOD.to_string(),
            CameraColorimetry::Characterised { transform, .. } => format!(
                "S-CIELAB (Zhang & Wandell 1996) CIEDE2000 under D50 through the camera's {} characterisation; reference: the original without its shading; rim within the filter's support excluded",
                transform.kind.name()
            ),
        }
    }
}

/// The original without its shading: `rgb · exp(k)` per pixel (NaN stays NaN).
pub fn without_shading(rgb: &[[f32; 3]], shading: &[f32]) -> Vec<[f32; 3]> {
    rgb.iter()
        .zip(shading)
        .map(|(c, &k)| c.map(|v| v * k.exp()))
        .collect()
}

/// The print's linear RGB (photo geometry) averaged over each original
/// pixel's footprint; NaN where a sample falls outside the photo or on a
/// masked pixel.
pub fn warp_area_mean(
    photo: &[[f32; 3]],
    photo_width: usize,
    photo_height: usize,
    width: usize,
    height: usize,
    to_photo: impl Fn(f64, f64) -> [f64; 2] + Sync,
) -> Vec<[f32; 3]> {
    use rayon::prelude::*;
    const OFFSETS: [f64; 4] = [-0.375, -0.125, 0.125, 0.375];
    (0..width * height)
        .into_par_iter()
        .map(|i| {
            let (x, y) = ((i % width) as f64, (i / width) as f64);
            let mut sum = [0.0f64; 3];
            for dy in OFFSETS {
                for dx in OFFSETS {
                    let [u, v] = to_photo(x + dx, y + dy);
                    for (k, s) in sum.iter_mut().enumerate() {
                        match sample_with(photo_width, photo_height, |j| photo[j][k], u, v) {
                            Some(value) => *s += value,
                            None => return [f32::NAN; 3],
                        }
                    }
                }
            }
            sum.map(|s| (s / 16.0) as f32)
        })
        .collect()
}

/// S-CIELAB ΔE00 per original pixel between `reference` and `print` (both
/// linear RGB on the original's grid, NaN where unknown), for an original
/// whose pixels are `mm_per_px` wide seen from `viewing_distance_mm`: the
/// map (NaN outside the interior) and its summary (`None` without an
/// interior pixel).
pub fn compare_appearance(
    reference: &[[f32; 3]],
    print: &[[f32; 3]],
    width: usize,
    height: usize,
    mm_per_px: f64,
    settings: &AppearanceSettings,
) -> (Vec<f32>, Option<AppearanceDifference>) {
    JudgedReference::new(reference, [width, height], mm_per_px, settings).judge(print)
}

/// A reference filtered once, to judge several prints against it as
/// [`compare_appearance`] does (the photographed print, and the gamut
/// floor's nearest colours): the filter over the reference is a third of
/// a comparison's cost.
pub struct JudgedReference<'a> {
    reference: &'a [[f32; 3]],
    size: [usize; 2],
    settings: &'a AppearanceSettings,
    filter: Scielab,
    lab: Vec<Option<[f64; 3]>>,
}

/// Per pixel, whether every channel is known.
fn known(img: &[[f32; 3]]) -> Vec<bool> {
    img.iter()
        .map(|c| c.iter().all(|v| v.is_finite()))
        .collect()
}

impl<'a> JudgedReference<'a> {
    /// `reference` (linear RGB, `size` = width × height pixels of
    /// `mm_per_px`) through `settings`' S-CIELAB filter.
    pub fn new(
        reference: &'a [[f32; 3]],
        size: [usize; 2],
        mm_per_px: f64,
        settings: &'a AppearanceSettings,
    ) -> Self {
        let filter = Scielab::new(mm_per_degree(settings.viewing_distance_mm) / mm_per_px);
        let lab = filter.lab(
            reference,
            &known(reference),
            size[0],
            size[1],
            &settings.colorimetry,
        );
        JudgedReference {
            reference,
            size,
            settings,
            filter,
            lab,
        }
    }

    /// The reference's linear RGB.
    pub fn reference(&self) -> &'a [[f32; 3]] {
        self.reference
    }

    /// The settings it is judged with.
    pub fn settings(&self) -> &'a AppearanceSettings {
        self.settings
    }

    /// [`compare_appearance`] of `print` against the reference.
    pub fn judge(&self, print: &[[f32; 3]]) -> (Vec<f32>, Option<AppearanceDifference>) {
        let [width, height] = self.size;
        let colorimetry = &self.settings.colorimetry;
        let b = self
            .filter
            .lab(print, &known(print), width, height, colorimetry);
        let delta: Vec<f32> = self
            .lab
            .iter()
            .zip(&b)
            .map(|(a, b)| match (a, b) {
                (Some(a), Some(b)) => delta_e00(*a, *b) as f32,
                _ => f32::NAN,
            })
            .collect();
        let valid: Vec<f32> = delta.iter().copied().filter(|v| v.is_finite()).collect();
        let interior: Vec<bool> = delta.iter().map(|v| v.is_finite()).collect();
        let summary = (!valid.is_empty()).then(|| AppearanceDifference {
            mean: valid.iter().map(|&v| v as f64).sum::<f64>() / valid.len() as f64,
            p95: percentile(&valid, 95.0).unwrap_or(f64::NAN),
            max: valid.iter().copied().fold(0.0f32, f32::max) as f64,
            pixels: valid.len(),
            method: Some(self.settings.method()),
            viewing_distance_mm: Some(self.settings.viewing_distance_mm),
            regions: region_colours(self.reference, print, &interior, width, colorimetry),
        });
        (delta, summary)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_print_equal_to_the_reference_differs_by_zero_over_the_interior() {
        let (w, h) = (120, 100);
        let img: Vec<[f32; 3]> = (0..w * h)
            .map(|i| {
                [
                    0.3 + 0.002 * (i % w) as f32,
                    0.25,
                    0.2 + 0.003 * (i / w) as f32,
                ]
            })
            .collect();
        // 0.1 mm pixels at 400 mm: ~70 px per degree, radius 35 px.
        let (delta, s) = compare_appearance(&img, &img, w, h, 0.1, &AppearanceSettings::default());
        let s = s.expect("an interior");
        assert_eq!(s.pixels, (w - 70) * (h - 70));
        assert!(s.max < 1e-6, "{s:?}");
        assert!(delta[0].is_nan(), "the rim is excluded");
    }

    #[test]
    fn a_darker_print_shows_and_a_masked_print_has_no_interior() {
        let (w, h) = (90, 90);
        let reference = vec![[0.5f32, 0.4, 0.35]; w * h];
        let darker = vec![[0.45f32, 0.36, 0.315]; w * h];
        let (_, s) = compare_appearance(
            &reference,
            &darker,
            w,
            h,
            0.1,
            &AppearanceSettings::default(),
        );
        assert!(s.unwrap().mean > 2.0);
        let masked = vec![[f32::NAN; 3]; w * h];
        assert!(
            compare_appearance(
                &reference,
                &masked,
                w,
                h,
                0.1,
                &AppearanceSettings::default()
            )
            .1
            .is_none()
        );
    }

    #[test]
    fn shading_is_taken_out_along_grey() {
        let flat = without_shading(&[[0.5, 0.4, 0.3]], &[0.2]);
        let e = 0.2f32.exp();
        assert!((flat[0][0] - 0.5 * e).abs() < 1e-6 && (flat[0][2] - 0.3 * e).abs() < 1e-6);
    }

    #[test]
    fn the_area_mean_warp_averages_a_fine_pattern() {
        // A photo at twice the original's resolution with a 1-pixel stripe
        // pattern: each original pixel sees its mean.
        let (pw, ph) = (40, 40);
        let photo: Vec<[f32; 3]> = (0..pw * ph)
            .map(|i| {
                if (i % pw) % 2 == 0 {
                    [0.2; 3]
                } else {
                    [0.6; 3]
                }
            })
            .collect();
        let out = warp_area_mean(&photo, pw, ph, 18, 18, |x, y| {
            [2.0 * x + 1.5, 2.0 * y + 1.5]
        });
        for v in &out {
            assert!((v[0] - 0.4).abs() < 1e-3, "{v:?}");
        }
    }
}
