//! A photo with its white reference and dark frame, as a photo session
//! hands them over in one directory (`chart.tiff`, `white.tiff`,
//! `dark.tiff`: what `skincal simulate print-photo` writes).

use std::path::Path;

use super::radiometry::{box_filter, densities};
use super::{CaptureError, Radiometry, RgbImage, WhiteReference, load_rgb};
use crate::chart::spec::FromImage;
use crate::color::Transfer;
use crate::pigment::{Decomposer, PigmentBasis, PigmentMaps};

/// Box-filter radius applied to a white-reference image before use, pixels
/// (takes the camera noise off the flat field; `--white-smooth`'s default).
pub const WHITE_SMOOTH_PX: usize = 3;
/// The largest radius `--white-smooth` and a job's manifest accept.
pub use crate::chart::manifest_check::MAX_WHITE_SMOOTH_PX;

/// Linear-light radiometry from a white-reference frame (box-filtered over
/// `white_smooth_px`, 0 = as taken) and an optional dark frame.
pub fn radiometry_from_frames(
    white: &RgbImage,
    dark: Option<RgbImage>,
    white_smooth_px: usize,
) -> Radiometry {
    let mut radiometry = Radiometry::new(Transfer::Linear);
    radiometry.white = WhiteReference::Image(if white_smooth_px > 0 {
        box_filter(white, white_smooth_px)
    } else {
        white.clone()
    });
    radiometry.dark = dark;
    radiometry
}

/// Reads `dir/{photo}` with `dir/white.tiff` and `dir/dark.tiff` as its
/// references (the white smoothed by [`WHITE_SMOOTH_PX`]). `what` names
/// the photo in messages.
pub fn load_photo_set(
    dir: &Path,
    photo: &str,
    what: &'static str,
) -> Result<(RgbImage, Radiometry), CaptureError> {
    // The three files decode side by side.
    let (image, (white, dark)) = rayon::join(
        || load_rgb(&dir.join(photo), what),
        || {
            rayon::join(
                || load_rgb(&dir.join("white.tiff"), "white reference"),
                || load_rgb(&dir.join("dark.tiff"), "dark frame"),
            )
        },
    );
    let (image, white, dark) = (image?, white?, dark?);
    Ok((
        image,
        radiometry_from_frames(&white, Some(dark), WHITE_SMOOTH_PX),
    ))
}

/// The skin photo a chart spec's `levels.from_image` names, read with its
/// white reference (a photo, smoothed by [`WHITE_SMOOTH_PX`] as `basis`
/// and `separate` smooth it by default, or a level) and dark frame
/// (paths relative to `spec_dir`) at its transfer curve (by default the
/// file's), and separated with `basis`: the maps
/// `chart::levels::levels_from_maps` takes a chart's levels from
/// (`skincal target --levels-from`).
pub fn separate_levels_photo(
    from: &FromImage,
    spec_dir: &Path,
    basis: &PigmentBasis,
) -> Result<PigmentMaps, CaptureError> {
    let image = load_rgb(&spec_dir.join(&from.image), "levels.from_image image")?;
    let transfer = match &from.transfer {
        Some(t) => t
            .parse::<Transfer>()
            .map_err(|e| CaptureError::Setting(format!("levels.from_image.transfer: {e}")))?,
        None => image.default_transfer(),
    };
    let mut radiometry = Radiometry::new(transfer);
    if let Some(w) = from.white_level {
        radiometry.white = WhiteReference::Level([w; 3]);
    }
    if let Some(w) = &from.white {
        let white = load_rgb(&spec_dir.join(w), "white reference")?;
        radiometry.white = WhiteReference::Image(box_filter(&white, WHITE_SMOOTH_PX));
    }
    if let Some(d) = &from.dark {
        radiometry.dark = Some(load_rgb(&spec_dir.join(d), "dark frame")?);
    }
    Ok(densities(&image, &radiometry)?.decompose(
        &Decomposer::new(basis),
        image.width,
        image.height,
    ))
}
