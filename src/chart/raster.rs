//! The printer plates at printer resolution: per pigment layer four
//! Floyd–Steinberg planes (C, M, Y, K) and a contone CMYK TIFF; the white
//! and clear plates as masks over the whole chart.
//!
//! Rows are generated on the fly from the layout, so no full-resolution
//! contone plane is ever held in memory. The fiducials and the orientation
//! mark are printed as solid K in the melanin (top) layer.

use rayon::prelude::*;

use super::ChartError;
use super::identity::IdentityMark;
use super::inks::LayerInk;
use super::layout::{Fiducial, Layout};
use super::spec::HalftoneSpec;
use super::tiff_out::{encode_bilevel, encode_cmyk8};
use crate::halftone::{BitPlane, diffuse_modulated};

/// Millimetres per inch.
pub const MM_PER_INCH: f64 = 25.4;
const NO_CELL: u32 = u32::MAX;

/// The two pigment layers of the stack.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlateLayer {
    /// The upper layer (under n1 clear layers).
    Melanin,
    /// The lower layer (under n2 more clear layers).
    Hemoglobin,
}

impl PlateLayer {
    /// `melanin` or `hemoglobin`.
    pub fn name(self) -> &'static str {
        match self {
            PlateLayer::Melanin => "melanin",
            PlateLayer::Hemoglobin => "hemoglobin",
        }
    }
}

/// Ink names in plane order.
pub const INKS: [&str; 4] = ["C", "M", "Y", "K"];

/// Pixel geometry of the chart at printer resolution.
pub struct RasterGrid {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Printer resolution, dpi (x, y).
    pub dpi: [u32; 2],
    col_of_x: Vec<u32>,
    row_of_y: Vec<u32>,
    cols: usize,
    /// Pixel rectangles `[x0, x1) x [y0, y1)` of the fiducials and the identity code's bars.
    fiducials: Vec<[usize; 4]>,
}

impl RasterGrid {
    /// Pixel size of a chart at `dpi` (x, y).
    pub fn size_px(layout: &Layout, dpi: [u32; 2]) -> (usize, usize) {
        let px = |mm: f64, d: u32| (mm / MM_PER_INCH * d as f64).ceil() as usize;
        (px(layout.width_mm, dpi[0]), px(layout.height_mm, dpi[1]))
    }

    /// Maps every pixel centre to its patch cell (or none).
    pub fn new(layout: &Layout, dpi: [u32; 2]) -> Self {
        let (width, height) = Self::size_px(layout, dpi);
        let patch = layout.patches.first().map_or(0.0, |p| p.size_mm);
        let axis = |n: usize, d: u32, cells: usize| -> Vec<u32> {
            (0..n)
                .map(|i| {
                    let mm = (i as f64 + 0.5) / d as f64 * MM_PER_INCH - layout.grid_origin_mm;
                    let cell = (mm / layout.pitch_mm).floor();
                    let inside =
                        mm >= 0.0 && cell < cells as f64 && mm - cell * layout.pitch_mm < patch;
                    if inside { cell as u32 } else { NO_CELL }
                })
                .collect()
        };
        let fiducials = mark_dots(
            &layout.fiducials,
            layout.identity.as_ref(),
            dpi,
            [width, height],
        );
        Self {
            width,
            height,
            dpi,
            col_of_x: axis(width, dpi[0], layout.cols),
            row_of_y: axis(height, dpi[1], layout.rows),
            cols: layout.cols,
            fiducials,
        }
    }

    /// Fills one row of one ink of a layer: `coverage[cell]` (0..=65535) in
    /// the patches, full K on the fiducials when `fiducial_ink`, 0 elsewhere.
    fn fill_row(&self, y: usize, coverage: &[u16], fiducial_ink: bool, row: &mut [u16]) {
        let r = self.row_of_y[y];
        if r == NO_CELL {
            row.fill(0);
        } else {
            let base = r as usize * self.cols;
            for (v, &c) in row.iter_mut().zip(&self.col_of_x) {
                *v = if c == NO_CELL {
                    0
                } else {
                    coverage[base + c as usize]
                };
            }
        }
        if fiducial_ink {
            for &[x0, x1, y0, y1] in &self.fiducials {
                if (y0..y1).contains(&y) {
                    row[x0..x1].fill(u16::MAX);
                }
            }
        }
    }
}

/// Dot rectangles `[x0, x1, y0, y1]` (half-open) of the solid K marks of a
/// `width × height`-dot plate at `dpi`, clipped to the plate: the
/// `fiducials`, then the bars of its `identity` code.
pub fn mark_dots(
    fiducials: &[Fiducial],
    identity: Option<&IdentityMark>,
    dpi: [u32; 2],
    [width, height]: [usize; 2],
) -> Vec<[usize; 4]> {
    let to_px = |mm: f64, d: u32| (mm / MM_PER_INCH * d as f64).round() as usize;
    let squares = fiducials
        .iter()
        .map(|f| [f.x_mm, f.y_mm, f.size_mm, f.size_mm]);
    // A mark written by this skincal always has bars; one that does not
    // (checked by the manifest's loader) prints none.
    let bars = identity.and_then(|m| m.bars().ok()).unwrap_or_default();
    squares
        .chain(bars)
        .map(|[x, y, w, h]| {
            [
                to_px(x, dpi[0]).min(width),
                to_px(x + w, dpi[0]).min(width),
                to_px(y, dpi[1]).min(height),
                to_px(y + h, dpi[1]).min(height),
            ]
        })
        .collect()
}

/// Every plate of the chart, encoded as TIFF files.
pub struct Plates {
    /// `(file name, TIFF bytes)`: `{layer}-{C,M,Y,K}.tiff`, `{layer}-cmyk.tiff`,
    /// `white.tiff`, `clear.tiff`.
    pub files: Vec<(String, Vec<u8>)>,
    /// Mean dot coverage of each halftoned plane (for the manifest), by file name.
    pub coverage: Vec<(String, f64)>,
}

/// One encoded plate.
struct RenderedPlate {
    name: String,
    bytes: Vec<u8>,
    /// Mean dot coverage, for halftoned planes.
    coverage: Option<f64>,
}

/// Coverage (0..=65535) of each ink at each grid cell, for one layer.
fn cell_coverage(layout: &Layout, inks: &[LayerInk], layer: PlateLayer, ink: usize) -> Vec<u16> {
    let mut cov = vec![0u16; layout.rows * layout.cols];
    for p in &layout.patches {
        let level = match layer {
            PlateLayer::Melanin => p.melanin_index,
            PlateLayer::Hemoglobin => p.hemoglobin_index,
        };
        cov[p.row * layout.cols + p.col] =
            (inks[level].cmyk[ink].clamp(0.0, 1.0) * 65535.0).round() as u16;
    }
    cov
}

/// Renders and encodes all plates, planes in parallel.
pub fn render_plates(
    layout: &Layout,
    melanin: &[LayerInk],
    hemoglobin: &[LayerInk],
    dpi: [u32; 2],
    halftone: &HalftoneSpec,
    white: bool,
) -> Result<Plates, ChartError> {
    let grid = RasterGrid::new(layout, dpi);
    let layers = [
        (PlateLayer::Melanin, melanin),
        (PlateLayer::Hemoglobin, hemoglobin),
    ];
    let coverage: Vec<Vec<u16>> = layers
        .iter()
        .flat_map(|&(layer, inks)| (0..4).map(move |k| cell_coverage(layout, inks, layer, k)))
        .collect();
    let is_fiducial_ink = |plane: usize| plane == 3; // melanin K
    encode_plates(
        [grid.width, grid.height],
        dpi,
        halftone,
        white,
        |plane, y, row| grid.fill_row(y, &coverage[plane], is_fiducial_ink(plane), row),
        None,
    )
}

/// Halftones and encodes the plates of a two-layer print, planes in
/// parallel: `{layer}-{C,M,Y,K}.tiff` (error diffusion), `{layer}-cmyk.tiff`
/// (8-bit contone, for RIPs that screen themselves), `clear.tiff` and, with
/// `white`, `white.tiff`. `fill_row(plane, y, row)` writes row `y` of plane
/// `plane` (`4 × layer + ink`, melanin first) as coverage 0..=65535;
/// `inked[y × width + x]` says where clear and white ink go (`None`:
/// everywhere). Every plate is screened with its own threshold noise
/// ([`HalftoneSpec::plate_modulation`]). Shared by `skincal target` and
/// `skincal render`: the same halftone spec gives the same bytes.
pub fn encode_plates(
    [width, height]: [usize; 2],
    dpi: [u32; 2],
    halftone: &HalftoneSpec,
    white: bool,
    fill_row: impl Fn(usize, usize, &mut [u16]) + Sync,
    inked: Option<&[bool]>,
) -> Result<Plates, ChartError> {
    const LAYERS: [PlateLayer; 2] = [PlateLayer::Melanin, PlateLayer::Hemoglobin];
    enum Job {
        Halftone(usize),
        Contone(usize),
        Mask(&'static str),
    }
    let mut jobs: Vec<Job> = (0..8).map(Job::Halftone).collect();
    jobs.extend([Job::Contone(0), Job::Contone(1), Job::Mask("clear")]);
    if white {
        jobs.push(Job::Mask("white"));
    }
    let results: Vec<Result<RenderedPlate, ChartError>> = jobs
        .par_iter()
        .map(|job| match *job {
            Job::Halftone(j) => {
                let plane = diffuse_modulated(
                    width,
                    height,
                    halftone.scan,
                    halftone.plate_modulation(j),
                    |y, row| fill_row(j, y, row),
                );
                Ok(RenderedPlate {
                    name: format!("{}-{}.tiff", LAYERS[j / 4].name(), INKS[j % 4]),
                    bytes: encode_bilevel(&plane, dpi)?,
                    coverage: Some(mean_coverage(&plane)),
                })
            }
            Job::Contone(l) => {
                let mut line = vec![0u16; width];
                let bytes = encode_cmyk8(width, height, dpi, |y, row| {
                    for k in 0..4 {
                        fill_row(4 * l + k, y, &mut line);
                        for (x, &v) in line.iter().enumerate() {
                            row[4 * x + k] = (v >> 8) as u8;
                        }
                    }
                })?;
                Ok(RenderedPlate {
                    name: format!("{}-cmyk.tiff", LAYERS[l].name()),
                    bytes,
                    coverage: None,
                })
            }
            Job::Mask(name) => {
                let mut plane = BitPlane::new(width, height);
                for y in 0..height {
                    match inked {
                        None => plane.row_mut(y).fill(0xFF),
                        Some(inked) => {
                            for (x, _) in inked[y * width..(y + 1) * width]
                                .iter()
                                .enumerate()
                                .filter(|(_, i)| **i)
                            {
                                plane.set(x, y, true);
                            }
                        }
                    }
                }
                Ok(RenderedPlate {
                    name: format!("{name}.tiff"),
                    bytes: encode_bilevel(&plane, dpi)?,
                    coverage: None,
                })
            }
        })
        .collect();
    let mut plates = Plates {
        files: Vec::new(),
        coverage: Vec::new(),
    };
    for r in results {
        let plate = r?;
        if let Some(m) = plate.coverage {
            plates.coverage.push((plate.name.clone(), m));
        }
        plates.files.push((plate.name, plate.bytes));
    }
    Ok(plates)
}

/// Share of set bits in a plane (padding bits are always zero).
fn mean_coverage(plane: &BitPlane) -> f64 {
    let ones: u64 = plane.as_bytes().iter().map(|b| b.count_ones() as u64).sum();
    ones as f64 / (plane.width() * plane.height()).max(1) as f64
}

/// Bytes the plates will need in memory and on disk (uncompressed bound), for
/// the check before anything is allocated.
pub fn planned_bytes(layout: &Layout, dpi: [u32; 2], white: bool) -> u64 {
    let (w, h) = RasterGrid::size_px(layout, dpi);
    let bilevel = (w.div_ceil(8) * h) as u64;
    let planes = 8 + 1 + u64::from(white);
    let contone = 2 * (w * h * 4) as u64;
    planes * bilevel + contone
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chart::inks::layer_inks;
    use crate::chart::spec::ChartSpec;
    use crate::color::CmykConverter;

    #[test]
    fn patches_map_to_their_cells_and_halftones_keep_tone() {
        let spec = ChartSpec::default_spec();
        let layout = Layout::new(&spec.layout, 3, 3).unwrap();
        let conv = CmykConverter::fallback();
        let mel = layer_inks(&[0.0, 0.4, 0.8], [0.4143, 0.357, 0.8372], 0.0, &conv);
        let hem = layer_inks(&[0.0, 0.4, 0.8], [0.2988, 0.6838, 0.6657], 0.0, &conv);
        let dpi = [360, 600];
        let grid = RasterGrid::new(&layout, dpi);
        let plates =
            render_plates(&layout, &mel, &hem, dpi, &HalftoneSpec::default(), true).unwrap();
        assert_eq!(plates.files.len(), 12);
        // Decode the melanin Y plane and check each patch's dot coverage.
        let (_, bytes) = plates
            .files
            .iter()
            .find(|(n, _)| n == "melanin-Y.tiff")
            .unwrap();
        let img = image::load_from_memory(bytes).unwrap().to_luma8();
        assert_eq!(
            (img.width() as usize, img.height() as usize),
            (grid.width, grid.height)
        );
        for p in &layout.patches {
            let px = |mm: f64, d: u32| (mm / 25.4 * d as f64) as u32;
            let (x0, x1) = (px(p.x_mm, dpi[0]) + 4, px(p.x_mm + p.size_mm, dpi[0]) - 4);
            let (y0, y1) = (px(p.y_mm, dpi[1]) + 4, px(p.y_mm + p.size_mm, dpi[1]) - 4);
            let mut ink = 0u32;
            for y in y0..y1 {
                for x in x0..x1 {
                    ink += u32::from(img.get_pixel(x, y).0[0] == 0);
                }
            }
            let got = ink as f64 / ((x1 - x0) * (y1 - y0)) as f64;
            let want = mel[p.melanin_index].cmyk[2] as f64;
            assert!((got - want).abs() < 0.02, "patch {}: {got} vs {want}", p.id);
        }
        // The fiducials are solid K in the melanin layer.
        let (_, k) = plates
            .files
            .iter()
            .find(|(n, _)| n == "melanin-K.tiff")
            .unwrap();
        let k = image::load_from_memory(k).unwrap().to_luma8();
        let f = &layout.fiducials[0];
        let c = |mm: f64, d: u32| ((mm / 25.4) * d as f64) as u32;
        assert_eq!(
            k.get_pixel(c(f.x_mm + 1.0, dpi[0]), c(f.y_mm + 1.0, dpi[1]))
                .0[0],
            0
        );
    }
}
