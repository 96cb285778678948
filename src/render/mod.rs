//! The production path: a separated skin photo and a calibration become a
//! print job — per printer dot the CMYK of the melanin and the hemoglobin
//! layer, Floyd–Steinberg halftoned, written as the same plates and
//! manifest that `skincal target` writes, so the printer (or the virtual
//! lab) takes it the same way.
//!
//! Resampling: each printer dot takes the concentrations at its centre from
//! the photo by bilinear interpolation (nearest pixel where a neighbour is
//! masked); concentrations then go through the calibration's baked table.

use std::collections::BTreeMap;

use rayon::prelude::*;

use crate::calibration::Calibration;
use crate::chart::identity::{IdentityMark, code_of};
use crate::chart::layout::{Fiducial, corner_fiducials};
use crate::chart::manifest::{
    ChartSize, ImagePlacement, MANIFEST_FORMAT, MANIFEST_SCHEMA_VERSION, OriginalPhoto, RenderInfo,
};
use crate::chart::raster::{MM_PER_INCH, encode_plates, mark_dots};
use crate::chart::spec::{HalftoneSpec, StackSpec};
use crate::chart::stack::StackDescription;
use crate::chart::{ChartSpec, Manifest};
use crate::pigment::PigmentMaps;

pub mod conventional;
pub mod stacks;

pub use conventional::{conventional_converter, render_conventional, render_conventional_job};
pub use stacks::{MissingStack, calibration_for_stack};

/// Most printer dots a render accepts per plane (about a 300 × 300 mm print at 720 × 1200 dpi).
pub const MAX_DOTS: usize = 400_000_000;

/// Peak memory of a render per printed dot, bytes: the eight 16-bit
/// coverage planes and the ink mask (17), the 8-bit planes being
/// error-diffused, the two uncompressed contone CMYK files (8) and the
/// packed plates, partly overlapping in time. Measured peak RSS: 23.6 B per
/// dot (+70 MB) from 4 to 63 million dots (docs/benchmarks.md, "Memory").
pub const RENDER_BYTES_PER_DOT: u64 = 25;

/// Refuses a print of `dots` that would not fit in memory now.
pub(crate) fn check_render_memory(dots: usize) -> Result<(), RenderError> {
    crate::io::check_memory(
        &format!("a print of {dots} dots"),
        dots as u64 * RENDER_BYTES_PER_DOT + (80 << 20),
        "print narrower (--width-mm) or free memory",
    )
    .map_err(RenderError::Invalid)
}

/// Why a print job cannot be made.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error("{0}")]
    Invalid(String),
    #[error(transparent)]
    Target(#[from] crate::chart::ChartError),
    /// The photo cannot be read as light (e.g. a dark frame of another size).
    #[error(transparent)]
    Capture(#[from] crate::capture::CaptureError),
    /// The calibration holds no models for the stack asked for.
    #[error(transparent)]
    Calibration(#[from] crate::calibration::CalibrationError),
}

/// The screen of a conventional print: plain Floyd–Steinberg, one screen
/// for every plate, as the vendor's RIP screened the sheet its ICC profile
/// was measured from (`sim::cmyk_chart`); another screen would print other
/// colours than the profile describes.
pub const CONVENTIONAL_SCREEN: HalftoneSpec = HalftoneSpec {
    scan: crate::halftone::Scan::Raster,
    seed: 0,
    threshold_noise: 0.0,
};

/// How to print.
#[derive(Clone, Debug)]
pub struct RenderSettings {
    /// Printed width, mm (the height follows the photo's aspect).
    pub width_mm: f64,
    /// Clear layers and white (the calibration's stack unless overridden).
    pub stack: StackSpec,
    /// The screen: scan order, seed and threshold noise of the plates.
    pub halftone: HalftoneSpec,
    /// What the manifest names as the source photo.
    pub source: String,
    /// How the manifest names the calibration.
    pub calibration_id: String,
    /// The skin photo and how it was read, recorded for `skincal compare`.
    pub original: Option<OriginalPhoto>,
}

/// The registration frame around a print job's image, mm: the fiducials'
/// distance from the plate's edge, their side (the orientation mark is half
/// of it), and the gap between them and the image. The image starts
/// `margin + side + gap` = 6.5 mm in from each edge of the plate.
pub const FRAME_MARGIN_MM: f64 = 2.0;
/// See [`FRAME_MARGIN_MM`].
pub const FRAME_FIDUCIAL_MM: f64 = 3.0;
/// See [`FRAME_MARGIN_MM`].
pub const FRAME_GAP_MM: f64 = 1.5;

/// A job's plate: the image's dots and where they lie, and the
/// registration marks around them.
pub(crate) struct Frame {
    /// The plate's size block for the manifest.
    size: ChartSize,
    /// Offset of the image's first dot on the plate, dots (x, y).
    image_at: [usize; 2],
    /// The image, dots (x, y).
    image: [usize; 2],
    /// The image on the plate, mm.
    placement: ImagePlacement,
    /// The marks, mm, in the manifest's order.
    fiducials: Vec<Fiducial>,
    /// The job's identity code along the bottom edge, where the frame has room.
    identity: Option<IdentityMark>,
    /// The marks' dot rectangles `[x0, x1, y0, y1]`.
    marks: Vec<[usize; 4]>,
}

impl Frame {
    /// A `wx × hy`-dot image of `width_mm × height_mm` inside a frame of
    /// registration marks printing the job's identity `code`
    /// (`Some`, see [`job_code`]), or alone on its plate (`None`).
    pub(crate) fn new(
        width_mm: f64,
        height_mm: f64,
        dpi: [u32; 2],
        [wx, hy]: [usize; 2],
        code: Option<u16>,
    ) -> Self {
        let with_marks = code.is_some();
        let offset_mm = if with_marks {
            FRAME_MARGIN_MM + FRAME_FIDUCIAL_MM + FRAME_GAP_MM
        } else {
            0.0
        };
        let dots = |d: u32| (offset_mm / MM_PER_INCH * d as f64).round() as usize;
        let image_at = [dots(dpi[0]), dots(dpi[1])];
        let at_mm = [0, 1].map(|k| image_at[k] as f64 * MM_PER_INCH / dpi[k] as f64);
        let size = ChartSize {
            width_mm: width_mm + 2.0 * at_mm[0],
            height_mm: height_mm + 2.0 * at_mm[1],
            dpi,
            width_px: wx + 2 * image_at[0],
            height_px: hy + 2 * image_at[1],
        };
        let fiducials = if with_marks {
            corner_fiducials(
                size.width_mm,
                size.height_mm,
                FRAME_MARGIN_MM,
                FRAME_FIDUCIAL_MM,
            )
        } else {
            Vec::new()
        };
        let identity = code.and_then(|code| {
            IdentityMark::place(
                code,
                size.width_mm,
                size.height_mm,
                FRAME_MARGIN_MM,
                FRAME_FIDUCIAL_MM,
            )
        });
        let marks = mark_dots(
            &fiducials,
            identity.as_ref(),
            dpi,
            [size.width_px, size.height_px],
        );
        Frame {
            placement: ImagePlacement {
                x_mm: at_mm[0],
                y_mm: at_mm[1],
                width_mm,
                height_mm,
            },
            size,
            image_at,
            image: [wx, hy],
            fiducials,
            identity,
            marks,
        }
    }

    /// Dots of the whole plate, frame included.
    pub(crate) fn plate_dots(&self) -> usize {
        self.size.width_px * self.size.height_px
    }
}

/// The identity code of a print job (`chart::identity`): the SHA-256 of
/// what it prints — the calibration (by checksum) and its method, the source
/// and its size, the original photo's record, the print's width, dpi, stack
/// and screen, the profile — never when: two renders of the same inputs
/// get the same code (16 bits: two different jobs share one with a chance
/// of 1 in 65 536).
pub(crate) fn job_code(
    settings: &RenderSettings,
    dpi: [u32; 2],
    (calibration_checksum, method): (&str, &str),
    source_px: [usize; 2],
    profile: &crate::color::ProfileInfo,
) -> u16 {
    let content = (
        calibration_checksum,
        method,
        &settings.source,
        source_px,
        &settings.original,
        settings.width_mm,
        dpi,
        &settings.stack,
        &settings.halftone,
        profile,
    );
    // Plain structs and numbers: serde_json cannot fail on them (a width
    // that is not finite is refused before a job is made).
    code_of(&serde_json::to_vec(&content).unwrap_or_default())
}

/// The files of a print job (name, bytes), the manifest last.
pub struct PrintJob {
    pub files: Vec<(String, Vec<u8>)>,
    pub manifest: Manifest,
}

/// Printer size in dots of a `width_mm` print of a `w × h` photo at `dpi`.
pub fn print_size(w: usize, h: usize, width_mm: f64, dpi: [u32; 2]) -> (f64, usize, usize) {
    let height_mm = width_mm * h as f64 / w as f64;
    let wx = (width_mm / 25.4 * dpi[0] as f64).round().max(1.0) as usize;
    let hy = (height_mm / 25.4 * dpi[1] as f64).round().max(1.0) as usize;
    (height_mm, wx, hy)
}

/// The `N` values of a `w × h` image at position `(x, y)` (pixel centres at
/// integers): bilinear, or the nearest pixel when a neighbour is masked (any
/// value not finite); `None` if that one is masked too.
pub(crate) fn bilinear<const N: usize>(
    w: usize,
    h: usize,
    at: impl Fn(usize) -> [f32; N],
    x: f64,
    y: f64,
) -> Option<[f64; N]> {
    let x = x.clamp(0.0, (w - 1) as f64);
    let y = y.clamp(0.0, (h - 1) as f64);
    let (x0, y0) = (x.floor() as usize, y.floor() as usize);
    let (x1, y1) = ((x0 + 1).min(w - 1), (y0 + 1).min(h - 1));
    let (fx, fy) = (x - x0 as f64, y - y0 as f64);
    let v = [y0 * w + x0, y0 * w + x1, y1 * w + x0, y1 * w + x1].map(&at);
    if v.iter().flatten().all(|c| c.is_finite()) {
        return Some(std::array::from_fn(|k| {
            let top = v[0][k] as f64 + (v[1][k] - v[0][k]) as f64 * fx;
            let bottom = v[2][k] as f64 + (v[3][k] - v[2][k]) as f64 * fx;
            top + (bottom - top) * fy
        }));
    }
    let near = at((y.round() as usize) * w + x.round() as usize);
    near.iter()
        .all(|c| c.is_finite())
        .then(|| near.map(f64::from))
}

/// Concentrations `(c_m, c_h)` at photo position `(x, y)`.
fn sample(maps: &PigmentMaps, x: f64, y: f64) -> Option<(f64, f64)> {
    let [m, h] = bilinear(
        maps.width,
        maps.height,
        |i| [maps.melanin[i], maps.hemoglobin[i]],
        x,
        y,
    )?;
    Some((m, h))
}

/// A test print for the lateral light spread of a stack: the hemoglobin
/// layer printed solid magenta + yellow on the left half and left empty on
/// the right, no melanin ink, `settings.width_mm` x 0.6 of it. Solid ink has
/// no halftone ripple, so the photographed edge shows only the print's
/// (and the camera's) blur.
pub fn render_edge_test(
    settings: &RenderSettings,
    dpi: [u32; 2],
    basis: crate::pigment::PigmentBasis,
    profile: crate::color::ProfileInfo,
) -> Result<PrintJob, RenderError> {
    let (w, h) = (1000, 600);
    let (height_mm, wx, hy) = print_size(w, h, settings.width_mm, dpi);
    if !(settings.width_mm > 0.0 && settings.width_mm <= 100.0) {
        return Err(RenderError::Invalid(format!(
            "an edge test print of {} mm is not possible (0..100 mm)",
            settings.width_mm
        )));
    }
    let frame = Frame::new(settings.width_mm, height_mm, dpi, [wx, hy], None);
    let coverage = fill_planes(&frame, |x, _| {
        let solid = [0.0, 1.0, 1.0, 0.0];
        Some(([0.0; 4], if x < wx / 2 { solid } else { [0.0; 4] }, false))
    });
    let info = RenderInfo {
        calibration: "none (edge test: solid M+Y hemoglobin layer on the left half)".into(),
        calibration_checksum: String::new(),
        method: "edge-test".into(),
        source: settings.source.clone(),
        source_px: [w, h],
        dots: wx * hy,
        masked_dots: 0,
        clamped_dots: 0,
        image_mm: None,
        original: None,
        reachable: None,
    };
    encode_job(coverage, frame, settings, basis, profile, info)
}

/// Renders the print job of `maps` with `calibration`.
pub fn render(
    maps: &PigmentMaps,
    calibration: &Calibration,
    settings: &RenderSettings,
) -> Result<PrintJob, RenderError> {
    if !(settings.width_mm > 0.0 && settings.width_mm <= 2000.0) {
        return Err(RenderError::Invalid(format!(
            "--width-mm must be in (0, 2000], not {}",
            settings.width_mm
        )));
    }
    if maps.width == 0 || maps.height == 0 {
        return Err(RenderError::Invalid("the photo has no pixels".into()));
    }
    let dpi = calibration.device.dpi;
    let (height_mm, wx, hy) = print_size(maps.width, maps.height, settings.width_mm, dpi);
    if wx.saturating_mul(hy) > MAX_DOTS {
        return Err(RenderError::Invalid(format!(
            "a {:.0} x {height_mm:.0} mm print at {} x {} dpi is {wx} x {hy} dots, over the {MAX_DOTS} this command accepts: print smaller",
            settings.width_mm, dpi[0], dpi[1]
        )));
    }
    let code = job_code(
        settings,
        dpi,
        (
            &calibration.checksum,
            &calibration.selected_method.to_string(),
        ),
        [maps.width, maps.height],
        &calibration.device.profile,
    );
    let frame = Frame::new(settings.width_mm, height_mm, dpi, [wx, hy], Some(code));
    check_render_memory(frame.plate_dots())?;
    let baked = &calibration.baked;
    let (rm, rh) = (calibration.range.c_m, calibration.range.c_h);
    let sx = maps.width as f64 / wx as f64;
    let sy = maps.height as f64 / hy as f64;
    let coverage = fill_planes(&frame, |x, y| {
        let (px, py) = ((x as f64 + 0.5) * sx - 0.5, (y as f64 + 0.5) * sy - 0.5);
        let (cm, ch) = sample(maps, px, py)?;
        let outside = cm < rm[0] || cm > rm[1] || ch < rh[0] || ch > rh[1];
        let (mel, hem) = baked.lookup(soft_compress(cm, rm), soft_compress(ch, rh));
        Some((mel, hem, outside))
    });
    let info = RenderInfo {
        calibration: settings.calibration_id.clone(),
        calibration_checksum: calibration.checksum.clone(),
        method: calibration.selected_method.to_string(),
        source: settings.source.clone(),
        source_px: [maps.width, maps.height],
        dots: wx * hy,
        masked_dots: coverage.masked,
        clamped_dots: coverage.clamped,
        image_mm: None,
        original: settings.original.clone(),
        // The chart was measured at the calibration's own stack only.
        reachable: (settings.stack == calibration.device.stack)
            .then(|| calibration.reachable.clone())
            .flatten(),
    };
    encode_job(
        coverage,
        frame,
        settings,
        calibration.basis,
        calibration.device.profile.clone(),
        info,
    )
}

/// Share of the calibrated range, at each end, over which [`soft_compress`]
/// rolls concentrations off.
pub const SOFT_KNEE_SHARE: f64 = 0.1;

/// The gamut mapping of `render`: a concentration `v` outside the
/// calibrated range `[lo, hi]` is compressed softly into it instead of
/// clipped, so that a freckle darker than the chart keeps its gradation.
/// With the knee `w = SOFT_KNEE_SHARE · (hi − lo)`, values inside
/// `[lo + w, hi − w]` are unchanged; above, `v ↦ hi − w + w tanh((v − hi + w) / w)`
/// (continuous with slope 1 at the knee, approaching `hi`), and the
/// mirror image below. The price: values within `w` of the ends print a
/// little lighter (or darker) than the chart could, at most `w (1 − tanh 1)`
/// = 0.24 w at the range's ends.
pub fn soft_compress(v: f64, [lo, hi]: [f64; 2]) -> f64 {
    if v.is_nan() {
        return lo;
    }
    let w = SOFT_KNEE_SHARE * (hi - lo);
    if w <= 0.0 {
        return v.clamp(lo, hi);
    }
    if v > hi - w {
        hi - w + w * ((v - hi + w) / w).tanh()
    } else if v < lo + w {
        lo + w - w * ((lo + w - v) / w).tanh()
    } else {
        v
    }
}

/// Per-dot coverage of the eight pigment planes and the ink mask.
pub(crate) struct Coverage {
    /// 0..=65535 per dot: `[mel C, M, Y, K, hem C, M, Y, K]`.
    planes: Vec<Vec<u16>>,
    /// Dots that get ink (not background).
    ink: Vec<bool>,
    masked: usize,
    clamped: usize,
}

/// Fills the planes of `frame`'s plate row by row in parallel: the image
/// from `dot(x, y)` (image dots) -> both layers' CMYK (0..1) and whether the
/// input was clamped, `None` = background (no ink, counted as masked); the
/// registration marks solid K in the melanin layer; the rest of the frame
/// blank with white and clear ink under it (the marks' white surround).
pub(crate) fn fill_planes(
    frame: &Frame,
    dot: impl Fn(usize, usize) -> Option<([f64; 4], [f64; 4], bool)> + Sync,
) -> Coverage {
    let (wx, hy) = (frame.size.width_px, frame.size.height_px);
    let ([ox, oy], [iw, ih]) = (frame.image_at, frame.image);
    let mut planes: Vec<Vec<u16>> = vec![vec![0u16; wx * hy]; 8];
    let mut ink = vec![false; wx * hy];
    let counts: Vec<(usize, usize)> = {
        let mut plane_rows: Vec<_> = planes.iter_mut().map(|p| p.chunks_mut(wx)).collect();
        let mut ink_rows = ink.chunks_mut(wx);
        let mut work = Vec::with_capacity(hy);
        for y in 0..hy {
            let rows: Vec<&mut [u16]> = plane_rows
                .iter_mut()
                .map(|it| it.next().expect("row"))
                .collect();
            work.push((y, rows, ink_rows.next().expect("row")));
        }
        work.into_par_iter()
            .map(|(y, mut rows, ink_row)| {
                let (mut masked, mut clamped) = (0, 0);
                let in_image_rows = (oy..oy + ih).contains(&y);
                for x in 0..wx {
                    if !(in_image_rows && (ox..ox + iw).contains(&x)) {
                        ink_row[x] = true;
                        continue;
                    }
                    let Some((mel, hem, was_clamped)) = dot(x - ox, y - oy) else {
                        masked += 1;
                        continue;
                    };
                    clamped += usize::from(was_clamped);
                    for k in 0..4 {
                        rows[k][x] = (mel[k].clamp(0.0, 1.0) * 65535.0).round() as u16;
                        rows[4 + k][x] = (hem[k].clamp(0.0, 1.0) * 65535.0).round() as u16;
                    }
                    ink_row[x] = true;
                }
                for &[x0, x1, y0, y1] in &frame.marks {
                    if (y0..y1).contains(&y) {
                        rows[3][x0..x1].fill(u16::MAX);
                    }
                }
                (masked, clamped)
            })
            .collect()
    };
    Coverage {
        planes,
        ink,
        masked: counts.iter().map(|c| c.0).sum(),
        clamped: counts.iter().map(|c| c.1).sum(),
    }
}

/// Halftones and encodes the planes and writes the manifest of the job.
pub(crate) fn encode_job(
    coverage: Coverage,
    frame: Frame,
    settings: &RenderSettings,
    basis: crate::pigment::PigmentBasis,
    profile: crate::color::ProfileInfo,
    info: RenderInfo,
) -> Result<PrintJob, RenderError> {
    // Where the image lies on the plate: the frame's to say.
    let info = RenderInfo {
        image_mm: Some(frame.placement),
        ..info
    };
    let chart = frame.size;
    let (wx, hy, dpi) = (chart.width_px, chart.height_px, chart.dpi);
    let Coverage { planes, ink, .. } = coverage;
    let plates = encode_plates(
        [wx, hy],
        dpi,
        &settings.halftone,
        settings.stack.white,
        |plane, y, row| row.copy_from_slice(&planes[plane][y * wx..(y + 1) * wx]),
        Some(&ink),
    )?;
    let coverage: BTreeMap<String, f64> = plates.coverage.into_iter().collect();
    let mut files = plates.files;
    let hashes = files
        .iter()
        .map(|(n, b)| (n.clone(), crate::io::sha256_hex(b)))
        .collect();
    let mut spec = ChartSpec::default_spec();
    spec.layout.dpi = dpi;
    spec.stack = settings.stack;
    spec.halftone = settings.halftone;
    let manifest = Manifest {
        format: MANIFEST_FORMAT.into(),
        schema_version: MANIFEST_SCHEMA_VERSION.into(),
        created: crate::io::utc_timestamp(),
        producer: format!("skincal {}", env!("CARGO_PKG_VERSION")),
        spec,
        melanin_levels: Vec::new(),
        hemoglobin_levels: Vec::new(),
        basis,
        profile,
        chart,
        fiducials: frame.fiducials,
        identity: frame.identity,
        patches: Vec::new(),
        stack: StackDescription::new(settings.stack),
        clear_series: Vec::new(),
        plane_coverage: coverage,
        files: hashes,
        render: Some(info),
    };
    files.push(("manifest.json".into(), manifest.to_json().into_bytes()));
    Ok(PrintJob { files, manifest })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn soft_compression_keeps_the_middle_and_the_gradation_beyond_the_range() {
        let r = [0.0, 1.0];
        for v in [0.1, 0.5, 0.9] {
            assert_eq!(soft_compress(v, r), v);
        }
        // Monotone, inside the range, continuous at the knees (strictly so
        // within 10 knee widths of the ends; far beyond, tanh rounds to 1).
        assert!(soft_compress(50.0, r) <= 1.0 && soft_compress(-50.0, r) >= 0.0);
        let mut last = f64::MIN;
        for i in -100..=200 {
            let v = i as f64 / 100.0;
            let c = soft_compress(v, r);
            assert!(c > last && c > 0.0 && c < 1.0, "{v}: {c}");
            last = c;
        }
        assert!((soft_compress(0.9 + 1e-9, r) - 0.9).abs() < 1e-8);
        // Out-of-range values stay apart (a clamp would make them equal).
        assert!(soft_compress(1.2, r) < soft_compress(1.5, r));
        assert!(soft_compress(-0.2, r) > soft_compress(-0.5, r));
        assert_eq!(soft_compress(f64::NAN, r), 0.0);
    }
}
