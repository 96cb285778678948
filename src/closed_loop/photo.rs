//! A photographed print against the skin photo it was rendered from: for
//! the pigment maps the photo is averaged over about the scale the eye
//! integrates a halftone over, separated with the original's basis and
//! resampled into the original's geometry; for appearance it is averaged
//! over each original pixel's footprint and compared with the original
//! without its shading through S-CIELAB ([`super::appearance`]).

use std::ops::Range;

use rayon::prelude::*;

use crate::capture::radiometry::{box_filter, box_filter_rgb, densities, linear_light};
use crate::capture::{CaptureError, Radiometry, RgbImage};
use crate::color::DEFAULT_DENSITY_EPS;
use crate::pigment::{Decomposer, DensitySource, PigmentBasis, PigmentMaps};

use super::appearance::{JudgedReference, warp_area_mean, without_shading};
use super::maps::{MockupComparison, compare_maps, sample_n};

/// Box-filter radius on the original photo before separating, pixels
/// (7 px ≈ 0.66 mm at the demo print's scale, about the scale the eye
/// integrates a halftone over). The photographed print is averaged over
/// the same footprint in millimetres ([`print_smooth_px`]).
pub const ORIGINAL_SMOOTH_PX: usize = 3;

/// Box-filter radius on a photographed print, pixels, whose box covers as
/// many millimetres of the print as [`ORIGINAL_SMOOTH_PX`]'s box covers of
/// an original pixel grid `original_width` wide printed `print_width_mm`
/// wide, at the photo's scale `photo_px_per_mm` (so the comparison does not
/// depend on how large the camera saw the print).
pub fn print_smooth_px(original_width: usize, print_width_mm: f64, photo_px_per_mm: f64) -> usize {
    let box_mm = (2 * ORIGINAL_SMOOTH_PX + 1) as f64 * print_width_mm / original_width as f64;
    ((box_mm * photo_px_per_mm - 1.0) / 2.0).round().max(0.0) as usize
}

/// The skin photo as the closed loop compares it.
pub struct Original {
    /// Its pigment maps.
    pub maps: PigmentMaps,
    /// Linear RGB relative to white per pixel (0..~1), NaN where masked.
    pub reflectance: Vec<[f32; 3]>,
    /// What a flat print of it should look like: the unaveraged photo's
    /// linear RGB without its shading (see [`without_shading`]).
    pub flat_reflectance: Vec<[f32; 3]>,
}

impl Original {
    /// The original of a skin photo: averaged over [`ORIGINAL_SMOOTH_PX`]
    /// and separated with `basis`.
    pub fn from_photo(
        image: &RgbImage,
        radiometry: &Radiometry,
        basis: &PigmentBasis,
    ) -> Result<Self, CaptureError> {
        let (maps, reflectance) =
            maps_and_reflectance(&box_filter(image, ORIGINAL_SMOOTH_PX), radiometry, basis)?;
        let (raw_maps, raw_reflectance) = maps_and_reflectance(image, radiometry, basis)?;
        Ok(Original {
            maps,
            reflectance,
            flat_reflectance: without_shading(&raw_reflectance, &raw_maps.shading),
        })
    }
}

/// Linear RGB relative to white of every pixel (NaN where masked).
pub fn reflectance(
    image: &RgbImage,
    radiometry: &Radiometry,
) -> Result<Vec<[f32; 3]>, CaptureError> {
    linear_light(image, radiometry)
}

/// Every pixel of `image` decomposed with `basis`, and its [`reflectance`],
/// from one flat-fielding.
fn maps_and_reflectance(
    image: &RgbImage,
    radiometry: &Radiometry,
    basis: &PigmentBasis,
) -> Result<(PigmentMaps, Vec<[f32; 3]>), CaptureError> {
    let dens = densities(image, radiometry)?;
    let maps = dens.decompose(&Decomposer::new(basis), image.width, image.height);
    let rgb = (0..image.pixel_count())
        .map(|i| dens.density(i).map(|v| (-v).exp()))
        .collect();
    Ok((maps, rgb))
}

/// A photo in linear light relative to white (0..~1 per channel, NaN where
/// masked), flat-fielded once for everything the closed loop reads of it.
pub struct PhotoLight {
    /// Width, pixels.
    pub width: usize,
    /// Height, pixels.
    pub height: usize,
    /// Row-major RGB.
    pub rgb: Vec<[f32; 3]>,
}

impl PhotoLight {
    /// Flat-fields `photo` with `radiometry` ([`reflectance`]).
    pub fn of(photo: &RgbImage, radiometry: &Radiometry) -> Result<Self, CaptureError> {
        Ok(PhotoLight {
            width: photo.width,
            height: photo.height,
            rgb: reflectance(photo, radiometry)?,
        })
    }

    /// The light of columns `xs` and rows `ys` (within the photo)
    /// box-filtered over `(2 r + 1)²` pixels, edges of that window clamped,
    /// interleaved RGB, row-major over the window; NaN wherever the box
    /// holds a masked pixel. Read in place: no copy of the window.
    fn box_mean(&self, xs: Range<usize>, ys: Range<usize>, r: usize) -> Vec<f32> {
        let (w, h) = (xs.len(), ys.len());
        let at =
            |x: usize, y: usize, c: usize| self.rgb[(ys.start + y) * self.width + xs.start + x][c];
        if r == 0 || w == 0 || h == 0 {
            return (0..3 * w * h)
                .map(|i| at(i / 3 % w, i / 3 / w, i % 3))
                .collect();
        }
        let mut mean = box_filter_rgb(w, h, r, |x, y, c| {
            let v = at(x, y, c);
            if v.is_nan() { 0.0 } else { v }
        });
        let any_masked = ys.clone().into_par_iter().any(|y| {
            self.rgb[y * self.width + xs.start..y * self.width + xs.end]
                .iter()
                .flatten()
                .any(|v| v.is_nan())
        });
        if any_masked {
            // Where the box reaches a masked pixel, the mean is not the print's.
            let holes = box_filter_rgb(w, h, r, |x, y, c| f32::from(at(x, y, c).is_nan()));
            for (m, n) in mean.iter_mut().zip(holes) {
                if n > 0.0 {
                    *m = f32::NAN;
                }
            }
        }
        mean
    }
}

/// The pigment maps of a photographed print in a `w × h` original's
/// geometry: at each original pixel, through `to_photo`, the bilinear
/// sample of the concentrations of the photo's light averaged over a box
/// of radius `smooth_px` ([`print_smooth_px`]) — the camera resolves the
/// print's halftone dots, so the light is averaged as the eye does before
/// separating (the original is averaged the same way; averaging densities
/// instead would make a halftoned print look darker than its original, by
/// Jensen's inequality). NaN where the sample leaves the photo or meets a
/// masked pixel. Only the photo pixels the samples need are separated.
fn print_maps_on_grid(
    light: &PhotoLight,
    basis: &PigmentBasis,
    smooth_px: usize,
    [w, h]: [usize; 2],
    to_photo: impl Fn(f64, f64) -> [f64; 2] + Sync,
) -> PigmentMaps {
    // Only the part of the photo the samples' boxes reach is averaged: the
    // printed image's footprint with the box's radius and the bilinear
    // neighbour to spare, so every value sampled is what averaging the
    // whole photo gives.
    let [x0, y0, x1, y1] = footprint(&to_photo, [w, h], smooth_px + 2, light);
    let (crop_width, crop_height) = (x1 - x0, y1 - y0);
    let mean = light.box_mean(x0..x1, y0..y1, smooth_px);
    let decomposer = Decomposer::new(basis);
    let concentrations = |j: usize| {
        let v = [mean[3 * j], mean[3 * j + 1], mean[3 * j + 2]];
        // A box that met a masked pixel has no colour (`max` would turn NaN into eps).
        if v.iter().any(|v| v.is_nan()) {
            return [f32::NAN; 3];
        }
        decomposer.concentrations(v.map(|v| -v.max(DEFAULT_DENSITY_EPS).ln()))
    };
    let at: Vec<[f32; 3]> = (0..w * h)
        .into_par_iter()
        .map(|i| {
            let [u, v] = to_photo((i % w) as f64, (i / w) as f64);
            let (u, v) = (u - x0 as f64, v - y0 as f64);
            sample_n(crop_width, crop_height, concentrations, u, v)
                .map_or([f32::NAN; 3], |c| c.map(|x| x as f32))
        })
        .collect();
    PigmentMaps {
        width: w,
        height: h,
        melanin: at.iter().map(|c| c[0]).collect(),
        hemoglobin: at.iter().map(|c| c[1]).collect(),
        shading: at.iter().map(|c| c[2]).collect(),
    }
}

/// The photo pixels `[x0, y0, x1, y1)` (clipped to the photo) that the
/// `w × h` original's grid covers through `to_photo` (original pixel
/// centres to photo pixel centres), widened by `margin` pixels; the whole
/// photo when the grid misses it.
fn footprint(
    to_photo: impl Fn(f64, f64) -> [f64; 2],
    [w, h]: [usize; 2],
    margin: usize,
    light: &PhotoLight,
) -> [usize; 4] {
    // A homography maps the grid's outline to a quadrilateral, so its
    // corners bound it.
    let corners = [
        (-0.5, -0.5),
        (w as f64 - 0.5, -0.5),
        (w as f64 - 0.5, h as f64 - 0.5),
        (-0.5, h as f64 - 0.5),
    ]
    .map(|(x, y)| to_photo(x, y));
    let lowest = |k: usize| corners.iter().map(|c| c[k]).fold(f64::INFINITY, f64::min);
    let highest = |k: usize| {
        corners
            .iter()
            .map(|c| c[k])
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let clip = |v: f64, n: usize| v.clamp(0.0, n as f64) as usize;
    let m = margin as f64;
    let x0 = clip(lowest(0).floor() - m, light.width);
    let y0 = clip(lowest(1).floor() - m, light.height);
    let x1 = clip(highest(0).ceil() + 1.0 + m, light.width);
    let y1 = clip(highest(1).ceil() + 1.0 + m, light.height);
    if x1 <= x0 || y1 <= y0 || !corners.iter().flatten().all(|v| v.is_finite()) {
        return [0, 0, light.width, light.height];
    }
    [x0, y0, x1, y1]
}

/// A photographed print resampled into a `w × h` original's grid, as the
/// closed loop compares it.
pub(super) struct PrintOnGrid {
    /// Its pigment maps ([`print_maps_on_grid`]).
    pub maps: PigmentMaps,
    /// Its light averaged over each original pixel's footprint (NaN outside).
    pub warped: Vec<[f32; 3]>,
    /// Width of the rim along each edge, original pixels, where the maps'
    /// averaging box reaches past the printed image (one pixel to spare).
    pub rim_px: usize,
}

impl PrintOnGrid {
    /// The print in `light`, printed `print_mm` large, found through
    /// `mm_to_photo` (print mm to photo pixels, centres at `i + 0.5`).
    pub fn new(
        light: &PhotoLight,
        basis: &PigmentBasis,
        [w, h]: [usize; 2],
        print_mm: [f64; 2],
        mm_to_photo: impl Fn(f64, f64) -> [f64; 2] + Sync,
    ) -> Self {
        let to_photo = original_to_photo([w, h], print_mm, mm_to_photo);
        let px_per_mm = photo_px_per_mm(&to_photo, [w, h], print_mm);
        let smooth_px = print_smooth_px(w, print_mm[0], px_per_mm);
        let photo_px_per_original_px = px_per_mm * print_mm[0] / w as f64;
        PrintOnGrid {
            maps: print_maps_on_grid(light, basis, smooth_px, [w, h], &to_photo),
            warped: warp_area_mean(&light.rgb, light.width, light.height, w, h, &to_photo),
            rim_px: ((smooth_px as f64 + 1.0) / photo_px_per_original_px).ceil() as usize + 1,
        }
    }
}

/// Original pixel `(x, y)` (centres at integers) of a `w × h` original
/// printed `print_mm` large to photo pixel coordinates (centres at
/// integers), through `mm_to_photo` (centres at `i + 0.5`).
fn original_to_photo(
    [w, h]: [usize; 2],
    print_mm: [f64; 2],
    mm_to_photo: impl Fn(f64, f64) -> [f64; 2] + Sync,
) -> impl Fn(f64, f64) -> [f64; 2] + Sync {
    move |x: f64, y: f64| {
        let x_mm = (x + 0.5) / w as f64 * print_mm[0];
        let y_mm = (y + 0.5) / h as f64 * print_mm[1];
        let [u, v] = mm_to_photo(x_mm, y_mm);
        [u - 0.5, v - 0.5]
    }
}

/// Photo pixels per print millimetre at the print's centre, from the
/// original-to-photo mapping of a `w × h` original printed `print_mm` large.
fn photo_px_per_mm(
    to_photo: impl Fn(f64, f64) -> [f64; 2],
    [w, h]: [usize; 2],
    print_mm: [f64; 2],
) -> f64 {
    let (cx, cy) = (w as f64 / 2.0, h as f64 / 2.0);
    let ([u0, v0], [u1, v1]) = (to_photo(cx - 0.5, cy), to_photo(cx + 0.5, cy));
    (u1 - u0).hypot(v1 - v0) * w as f64 / print_mm[0]
}

/// A photographed print compared with its original.
pub struct ComparedPrint {
    /// The print's pigment maps in the original's geometry (NaN outside).
    pub maps: PigmentMaps,
    /// The figures.
    pub comparison: MockupComparison,
    /// The photographed print in the original's geometry, averaged over
    /// each original pixel (linear RGB, NaN outside).
    pub warped: Vec<[f32; 3]>,
    /// S-CIELAB CIEDE2000 per original pixel (NaN outside the interior).
    pub delta_e00: Vec<f32>,
    /// The gamut floor's ΔE00 per original pixel, where it was computed
    /// (`super::gamut_floor`).
    pub gamut_floor_delta_e00: Option<Vec<f32>>,
}

/// Why a print could not be compared.
#[derive(Debug, thiserror::Error)]
pub enum ClosedLoopError {
    /// The photo could not be flat-fielded.
    #[error(transparent)]
    Capture(#[from] CaptureError),
    /// The print does not appear where the mapping puts it.
    #[error(
        "the photo of the print does not overlap the original: is it the photo of this print job?"
    )]
    NoOverlap,
    /// An image could not be encoded.
    #[error("cannot encode a closed-loop image: {0}")]
    Encode(String),
    /// The manifest is not of a print job with registration marks.
    #[error("the manifest is not of a print job that can be compared: {0}")]
    NotAJob(String),
    /// The original is not the size the job was rendered from.
    #[error(
        "the original is {}x{} pixels but the job was rendered from a {}x{} photo: is it the job's original (and its --roi)?",
        original[0], original[1], job[0], job[1]
    )]
    OriginalMismatch {
        /// The size the job records, pixels.
        job: [usize; 2],
        /// The original's size, pixels.
        original: [usize; 2],
    },
    /// The job's marks were not found in the photo.
    #[error("the photo does not show this print job's registration marks: {0}")]
    Registration(crate::capture::registration::RegistrationError),
    /// The photo is of another job (or shows no readable code).
    #[error(transparent)]
    Identity(#[from] crate::capture::identity::IdentityError),
}

/// By hand, not `#[from]`: the message already holds the registration's,
/// and a source would print it a second time in the error chain.
impl From<crate::capture::registration::RegistrationError> for ClosedLoopError {
    fn from(e: crate::capture::registration::RegistrationError) -> Self {
        ClosedLoopError::Registration(e)
    }
}

impl ClosedLoopError {
    /// True when the user can fix it (a wrong or unreadable photo).
    pub fn is_user_error(&self) -> bool {
        match self {
            ClosedLoopError::Capture(e) => e.is_user_error(),
            ClosedLoopError::Encode(_) => false,
            ClosedLoopError::NoOverlap
            | ClosedLoopError::NotAJob(_)
            | ClosedLoopError::OriginalMismatch { .. }
            | ClosedLoopError::Registration(_)
            | ClosedLoopError::Identity(_) => true,
        }
    }
}

/// Compares a photo of a print with its original, its appearance against
/// `reference` (the original's shading-free reflectance, filtered for the
/// viewer and camera colorimetry it was made with).
///
/// `print_mm` is the printed image's size (width, height) in millimetres;
/// `mm_to_photo(x_mm, y_mm)` maps a point of the print to photo pixel
/// coordinates whose pixel centres are at `i + 0.5` (the registration of
/// the photo). Original pixel `(x, y)` is printed at
/// `((x + 0.5) / w · width_mm, (y + 0.5) / h · height_mm)`.
pub fn compare_print(
    original: &Original,
    light: &PhotoLight,
    basis: &PigmentBasis,
    print_mm: [f64; 2],
    reference: &JudgedReference,
    mm_to_photo: impl Fn(f64, f64) -> [f64; 2] + Sync,
) -> Result<ComparedPrint, ClosedLoopError> {
    let (w, h) = (original.maps.width, original.maps.height);
    let print = PrintOnGrid::new(light, basis, [w, h], print_mm, mm_to_photo);
    let map_figures = compare_maps(&original.maps, &print.maps, print.rim_px, |x, y| [x, y])
        .ok_or(ClosedLoopError::NoOverlap)?;
    let (maps, warped) = (print.maps, print.warped);
    let (delta_e00, appearance_figures) = reference.judge(&warped);
    Ok(ComparedPrint {
        maps,
        comparison: MockupComparison {
            maps: map_figures,
            appearance: appearance_figures,
            gamut_floor: None,
        },
        warped,
        delta_e00,
        gamut_floor_delta_e00: None,
    })
}
