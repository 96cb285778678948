//! A photographed print against the skin photo it was rendered from: for
//! the pigment maps the photo is averaged over about the scale the eye
//! integrates a halftone over, separated with the original's basis and
//! resampled into the original's geometry; for appearance it is averaged
//! over each original pixel's footprint and compared with the original
//! without its shading through S-CIELAB ([`super::appearance`]).

use crate::capture::image_file::encode_srgb_preview_png;
use crate::capture::radiometry::{box_filter, densities};
use crate::capture::{CaptureError, Radiometry, RgbImage};
use crate::pigment::{Decomposer, DensitySource, PigmentBasis, PigmentMaps};

use super::appearance::{VIEWING_DISTANCE_MM, compare_appearance, warp_area_mean, without_shading};
use super::maps::{MockupComparison, compare_maps};

/// Box-filter radius on the original photo before separating, pixels
/// (7 px ≈ 0.5 mm at the demo print's scale).
pub const ORIGINAL_SMOOTH_PX: usize = 3;
/// Box-filter radius on the photographed print, pixels (13 px ≈ 0.5 mm at
/// the demo's 1600 × 1200 mockup photo).
pub const PRINT_SMOOTH_PX: usize = 6;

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
    let dens = densities(image, radiometry)?;
    Ok((0..image.pixel_count())
        .map(|i| dens.density(i).map(|v| (-v).exp()))
        .collect())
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

/// A photographed print compared with its original.
pub struct ComparedPrint {
    /// The photo's pigment maps, in the photo's geometry.
    pub maps: PigmentMaps,
    /// The figures.
    pub comparison: MockupComparison,
    /// The photographed print in the original's geometry, averaged over
    /// each original pixel (linear RGB, NaN outside).
    pub warped: Vec<[f32; 3]>,
    /// S-CIELAB CIEDE2000 per original pixel (NaN outside the interior).
    pub delta_e00: Vec<f32>,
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
}

impl ClosedLoopError {
    /// True when the user can fix it (a wrong or unreadable photo).
    pub fn is_user_error(&self) -> bool {
        match self {
            ClosedLoopError::Capture(e) => e.is_user_error(),
            ClosedLoopError::NoOverlap => true,
            ClosedLoopError::Encode(_) => false,
        }
    }
}

/// Compares a photo of a print with its original.
///
/// `print_mm` is the printed image's size (width, height) in millimetres;
/// `mm_to_photo(x_mm, y_mm)` maps a point of the print to photo pixel
/// coordinates whose pixel centres are at `i + 0.5` (the registration of
/// the photo). Original pixel `(x, y)` is printed at
/// `((x + 0.5) / w · width_mm, (y + 0.5) / h · height_mm)`.
pub fn compare_print(
    original: &Original,
    photo: &RgbImage,
    radiometry: &Radiometry,
    basis: &PigmentBasis,
    print_mm: [f64; 2],
    mm_to_photo: impl Fn(f64, f64) -> [f64; 2] + Sync,
) -> Result<ComparedPrint, ClosedLoopError> {
    // The camera resolves the print's halftone dots: average the light over
    // ~0.5 mm, as the eye does, before separating (the original was
    // averaged the same way).
    let image = box_filter(photo, PRINT_SMOOTH_PX);
    let dens = densities(&image, radiometry)?;
    let maps = dens.decompose(&Decomposer::new(basis), image.width, image.height);
    let (w, h) = (original.maps.width, original.maps.height);
    let to_photo = |x: f64, y: f64| {
        let x_mm = (x + 0.5) / w as f64 * print_mm[0];
        let y_mm = (y + 0.5) / h as f64 * print_mm[1];
        let [u, v] = mm_to_photo(x_mm, y_mm);
        [u - 0.5, v - 0.5]
    };
    let map_figures =
        compare_maps(&original.maps, &maps, to_photo).ok_or(ClosedLoopError::NoOverlap)?;
    let print_rgb = reflectance(photo, radiometry)?;
    let warped = warp_area_mean(&print_rgb, photo.width, photo.height, w, h, to_photo);
    let (delta_e00, appearance) = compare_appearance(
        &original.flat_reflectance,
        &warped,
        w,
        h,
        print_mm[0] / w as f64,
        VIEWING_DISTANCE_MM,
    );
    Ok(ComparedPrint {
        maps,
        comparison: MockupComparison {
            maps: map_figures,
            appearance,
        },
        warped,
        delta_e00,
    })
}

/// Linear RGB of the pixels a ΔE00 map leaves out (dark blue).
const OUTSIDE_INTERIOR: [f32; 3] = [0.0, 0.01, 0.12];

/// Side-by-side images for people, as `(file name, PNG)`: `original.png`
/// (the original without its shading, what the print is compared with),
/// `{name}.png` (the photographed print in the original's geometry) and
/// `{name}-delta-e00.png` (S-CIELAB CIEDE2000, black 0, white ≥ 10, dark
/// blue outside the compared interior).
pub fn side_by_side_pngs(
    original: &Original,
    compared: &ComparedPrint,
    name: &str,
) -> Result<Vec<(String, Vec<u8>)>, ClosedLoopError> {
    let (w, h) = (original.maps.width, original.maps.height);
    let png = |rgb: &[[f32; 3]]| {
        encode_srgb_preview_png(w, h, rgb).map_err(|e| ClosedLoopError::Encode(e.to_string()))
    };
    // Grey for the figure; pixels outside the compared interior (the rim
    // within the filter's support, masked pixels) in dark blue, so that
    // they do not read as "no difference".
    let delta_grey: Vec<[f32; 3]> = compared
        .delta_e00
        .iter()
        .map(|d| {
            if d.is_finite() {
                [(d / 10.0).min(1.0); 3]
            } else {
                OUTSIDE_INTERIOR
            }
        })
        .collect();
    Ok(vec![
        ("original.png".to_string(), png(&original.flat_reflectance)?),
        (format!("{name}.png"), png(&compared.warped)?),
        (format!("{name}-delta-e00.png"), png(&delta_grey)?),
    ])
}
