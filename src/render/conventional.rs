//! The paper's conventional comparison: the skin photo's own colour
//! through the printer's ICC profile into one CMYK layer, no calibration
//! (`skincal render --conventional`, the study's conventional sample, the
//! demo's one-layer print).

use rayon::prelude::*;

use super::{
    Frame, MAX_DOTS, PrintJob, RenderError, RenderSettings, bilinear, check_render_memory,
    encode_job, fill_planes, job_code, print_size,
};
use crate::calibration::Calibration;
use crate::capture::radiometry::linear_light;
use crate::capture::{Radiometry, RgbImage};
use crate::chart::manifest::RenderInfo;
use crate::chart::spec::StackSpec;
use crate::color::{CmykConverter, RenderingIntent};

/// The stack of a conventional print on a printer set up as `stack`: its
/// top clear layers and white, no clear layers between or under the one
/// CMYK layer (n2 = n3 = 0).
pub fn conventional_stack(stack: StackSpec) -> StackSpec {
    StackSpec {
        n2: 0,
        n3: 0,
        ..stack
    }
}

/// The conversion of a conventional print with `calibration`'s printer,
/// the paper's (the photo's sRGB through the chart's printing profile):
/// the calibration's ICC profile file when it is on this machine (with its
/// intent), else the virtual printer's vendor profile, perceptual — with a
/// warning to show when the calibration names a file that is not here or
/// cannot be used.
pub fn conventional_converter(calibration: &Calibration) -> (CmykConverter, Option<String>) {
    let profile = &calibration.device.profile;
    let embedded = || CmykConverter::virtual_printer(RenderingIntent::Perceptual);
    match &profile.path {
        Some(p) if p.is_file() => match CmykConverter::from_profile(p, profile.intent) {
            Ok(c) => (c, None),
            Err(e) => (
                embedded(),
                Some(format!(
                    "the conventional print uses the virtual printer's vendor profile: {e}"
                )),
            ),
        },
        Some(p) => (
            embedded(),
            Some(format!(
                "the calibration's ICC profile {} is not on this machine: the conventional print uses the virtual printer's vendor profile",
                p.display()
            )),
        ),
        None => (embedded(), None),
    }
}

/// The conventional print of a skin photo (`image` read with `radiometry`)
/// on `calibration`'s printer (its resolution; its basis recorded in the
/// manifest): [`render_conventional`] of the photo's light through
/// `converter` (see [`conventional_converter`]), with `settings` (whose
/// stack is normally [`conventional_stack`] of the calibration's and whose
/// screen [`super::CONVENTIONAL_SCREEN`]).
pub fn render_conventional_job(
    image: &RgbImage,
    radiometry: &Radiometry,
    calibration: &Calibration,
    converter: &CmykConverter,
    settings: &RenderSettings,
) -> Result<PrintJob, RenderError> {
    let reflectance = linear_light(image, radiometry)?;
    render_conventional(
        &reflectance,
        image.width,
        image.height,
        converter,
        calibration.basis,
        calibration.device.dpi,
        settings,
    )
}

/// The paper's conventional comparison (no calibration): the photo's own
/// colour — `reflectance`, linear RGB relative to white, NaN where masked —
/// encoded as sRGB and taken through the ICC profile into one CMYK layer
/// (printed in the melanin layer's place; the hemoglobin layer stays empty).
pub fn render_conventional(
    reflectance: &[[f32; 3]],
    w: usize,
    h: usize,
    converter: &crate::color::CmykConverter,
    basis: crate::pigment::PigmentBasis,
    dpi: [u32; 2],
    settings: &RenderSettings,
) -> Result<PrintJob, RenderError> {
    if reflectance.len() != w * h || w == 0 || h == 0 {
        return Err(RenderError::Invalid("the photo has no pixels".into()));
    }
    let (height_mm, wx, hy) = print_size(w, h, settings.width_mm, dpi);
    if settings.width_mm.is_nan() || settings.width_mm <= 0.0 || wx.saturating_mul(hy) > MAX_DOTS {
        return Err(RenderError::Invalid(format!(
            "a {} mm wide print is not possible here",
            settings.width_mm
        )));
    }
    // The conventional print holds each image dot's sRGB and CMYK besides
    // (about 30 B more a dot); counted as a second render, not measured.
    let code = job_code(
        settings,
        dpi,
        ("", "conventional"),
        [w, h],
        converter.info(),
    );
    let frame = Frame::new(settings.width_mm, height_mm, dpi, [wx, hy], Some(code));
    check_render_memory(frame.plate_dots() + wx * hy)?;
    let (sx, sy) = (w as f64 / wx as f64, h as f64 / hy as f64);
    let srgb = crate::color::Transfer::Srgb;
    let colours: Vec<Option<[u16; 3]>> = (0..wx * hy)
        .into_par_iter()
        .map(|i| {
            let (x, y) = (i % wx, i / wx);
            let (px, py) = ((x as f64 + 0.5) * sx - 0.5, (y as f64 + 0.5) * sy - 0.5);
            let v = bilinear(w, h, |k| reflectance[k], px, py)?;
            Some(v.map(|c| (srgb.from_linear(c.clamp(0.0, 1.0) as f32) * 65535.0).round() as u16))
        })
        .collect();
    let known: Vec<[u16; 3]> = colours.iter().map(|c| c.unwrap_or([65535; 3])).collect();
    let cmyk = converter.convert(&known);
    let coverage = fill_planes(&frame, |x, y| {
        let i = y * wx + x;
        colours[i]?;
        Some((cmyk[i].map(f64::from), [0.0; 4], false))
    });
    let info = RenderInfo {
        calibration: "none (conventional: sRGB through the ICC profile, one layer)".into(),
        calibration_checksum: String::new(),
        method: "conventional".into(),
        source: settings.source.clone(),
        source_px: [w, h],
        dots: wx * hy,
        masked_dots: coverage.masked,
        clamped_dots: 0,
        image_mm: None,
        original: settings.original.clone(),
        reachable: None,
    };
    encode_job(
        coverage,
        frame,
        settings,
        basis,
        converter.info().clone(),
        info,
    )
}
