//! A photo of a printed job found by its registration marks and compared
//! with the job's original: the same marks and the same registration code
//! as a chart photo (`capture::registration`, any rotation, perspective),
//! then [`compare_print`] over the image the marks frame.

use crate::capture::identity::confirm;
use crate::capture::registration::{Registration, luminance_of_light, register};
use crate::capture::{Radiometry, RgbImage};
use crate::chart::Manifest;
use crate::chart::manifest::ImagePlacement;

use super::appearance::{AppearanceSettings, JudgedReference};
use super::gamut_floor::gamut_floor;
use super::photo::{
    ClosedLoopError, ComparedPrint, Original, PhotoLight, PrintOnGrid, compare_print,
};
use crate::pigment::PigmentMaps;

/// A registered and compared photo of a print job.
pub struct JobComparison {
    /// Where the marks were found: job millimetres (the plate's) to photo pixels.
    pub registration: Registration,
    /// Where the image lies on the plate.
    pub placement: ImagePlacement,
    /// The comparison over the image.
    pub compared: ComparedPrint,
    /// The job's identity code as the photo showed it; `None` where the job
    /// prints none ([`NO_IDENTITY_WARNING`]).
    pub identity: Option<String>,
}

/// The image placement of a print job with registration marks, or why the
/// manifest is not one.
pub fn job_placement(manifest: &Manifest) -> Result<ImagePlacement, ClosedLoopError> {
    let render = manifest.render.as_ref().ok_or_else(|| {
        ClosedLoopError::NotAJob(
            "it is a chart (made by `skincal target`), not a print job of `skincal render`".into(),
        )
    })?;
    match render.image_mm {
        Some(p) if !manifest.fiducials.is_empty() => Ok(p),
        _ => Err(ClosedLoopError::NotAJob(
            "the job has no registration marks (rendered before manifest schema 1.1.0, or an edge test print): render it again with this skincal".into(),
        )),
    }
}

/// Finds the print job `manifest` in `photo` by its marks and compares the
/// image they frame with `original` (which must be the job's original, of
/// the size the job records) through the job's basis, for a viewer at
/// `viewing_distance_mm`. With `gamut` ([`Gamut::Judge`]) and a job that
/// carries its calibration's chart colours, the comparison holds the
/// skin's gamut floor too.
pub fn compare_job(
    manifest: &Manifest,
    original: &Original,
    photo: &RgbImage,
    radiometry: &Radiometry,
    appearance: &AppearanceSettings,
    gamut: Gamut,
) -> Result<JobComparison, ClosedLoopError> {
    let placement = job_placement(manifest)?;
    let render = manifest.render.as_ref().expect("checked by job_placement");
    let size = [original.maps.width, original.maps.height];
    if render.source_px != size {
        return Err(ClosedLoopError::OriginalMismatch {
            job: render.source_px,
            original: size,
        });
    }
    let light = PhotoLight::of(photo, radiometry)?;
    let (registration, identity) = register_job(manifest, &light)?;
    let h = &registration.homography;
    // The reference filtered once, for the print and its gamut floor.
    let reference = JudgedReference::new(
        &original.flat_reflectance,
        size,
        placement.width_mm / size[0] as f64,
        appearance,
    );
    let mut compared = compare_print(
        original,
        &light,
        &manifest.basis,
        [placement.width_mm, placement.height_mm],
        &reference,
        |x, y| h.apply([x + placement.x_mm, y + placement.y_mm]),
    )?;
    if let (Gamut::Judge, Some(sheet)) = (gamut, &render.reachable) {
        let (map, floor) = gamut_floor(&reference, sheet, &compared.delta_e00);
        compared.comparison.gamut_floor = floor;
        compared.gamut_floor_delta_e00 = Some(map);
    }
    Ok(JobComparison {
        registration,
        placement,
        compared,
        identity,
    })
}

/// Whether [`compare_job`] computes the skin's gamut floor.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Gamut {
    /// Against the skin photo: the floor where the job carries its
    /// calibration's chart colours.
    Judge,
    /// Not (a second photo of the print is on the sheet by construction).
    Skip,
}

/// Finds the marks of `manifest` in a photo's light and confirms the job's
/// identity code there: the registration and the code read (`None` for a
/// job that prints none), or why the photo is not of this job.
fn register_job(
    manifest: &Manifest,
    light: &PhotoLight,
) -> Result<(Registration, Option<String>), ClosedLoopError> {
    let luminance = luminance_of_light(&light.rgb, light.width);
    let registration = register(&luminance, light.width, light.height, &manifest.fiducials)?;
    let identity = match &manifest.identity {
        Some(mark) => Some(confirm(
            &luminance,
            [light.width, light.height],
            &registration.homography,
            mark,
        )?),
        None => None,
    };
    Ok((registration, identity))
}

/// The warning of a job whose manifest prints no identity code.
pub const NO_IDENTITY_WARNING: &str = "the job's manifest carries no identity code (rendered before manifest 1.3.0, or too small a frame for one): the photo could not be confirmed to be of this job";

/// A photo of a print job as the [`Original`] of a `w × h`-pixel original:
/// the photographed image, registered from the job's marks, resampled into
/// that grid — its pigment maps separated as [`compare_print`] separates a
/// print, its light averaged over each pixel's footprint (there is no
/// shading to remove). A second photo of the same print compared with it
/// measures the metric's own floor.
pub fn print_as_original(
    manifest: &Manifest,
    photo: &RgbImage,
    radiometry: &Radiometry,
    [w, h]: [usize; 2],
) -> Result<Original, ClosedLoopError> {
    let placement = job_placement(manifest)?;
    let light = PhotoLight::of(photo, radiometry)?;
    let (registration, _) = register_job(manifest, &light)?;
    let hom = &registration.homography;
    let print = PrintOnGrid::new(
        &light,
        &manifest.basis,
        [w, h],
        [placement.width_mm, placement.height_mm],
        |x, y| hom.apply([x + placement.x_mm, y + placement.y_mm]),
    );
    let maps = PigmentMaps {
        shading: vec![0.0; w * h],
        ..print.maps
    };
    Ok(Original {
        maps,
        reflectance: print.warped.clone(),
        flat_reflectance: print.warped,
    })
}
