//! Print a chart on the virtual printer and photograph it: reads the
//! target's real 1-bit plates, turns the dots into ink coverage on a fine
//! grid over the chart, applies the printer's defects and depth blur, mixes
//! the inks spectrally, and takes the chart photo, a white-reference photo and
//! a dark frame with the virtual camera.

use std::path::{Path, PathBuf};

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::camera::{Camera, Homography, Placement};
use super::printer::VirtualPrinter;
use super::spectral::{BANDS, Spectrum, flat};
use crate::chart::Manifest;

/// Why a print-photo cannot be simulated.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The manifest cannot be read or understood.
    #[error("target manifest '{path}': {reason}")]
    Manifest {
        /// Its path.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A plate the manifest names is missing, unreadable or of the wrong size.
    #[error("plate '{path}': {reason}")]
    Plate {
        /// Its path.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}

/// Reflectance of the white-reference reflector (a Spectralon-like target), flat.
pub const REFERENCE_REFLECTANCE: f64 = 0.99;
/// Reflectance of the table around the chart.
const BACKDROP_REFLECTANCE: f64 = 0.08;

/// Settings of one simulated print and photo.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PrintPhotoOptions {
    /// The printer.
    pub printer: VirtualPrinter,
    /// The camera and its light.
    pub camera: Camera,
    /// Where the chart lands in the frame.
    pub placement: Placement,
    /// Finest cell side of the print grid, mm (default 0.05). The grid is
    /// coarsened to 1.5 cells per camera pixel when the camera is coarser.
    pub grid_mm: f64,
    /// Seed of the defects and the noise.
    pub seed: u64,
    /// Seed of the camera's noise alone, when it differs from `seed`: a
    /// second photo of the same physical print.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub photo_seed: Option<u64>,
}

impl Default for PrintPhotoOptions {
    fn default() -> Self {
        Self {
            printer: VirtualPrinter::ujf_like(),
            camera: Camera::industrial_20mp(),
            placement: Placement::default(),
            grid_mm: 0.05,
            seed: 1,
            photo_seed: None,
        }
    }
}

/// The 1-bit planes of the two pigment layers, `[layer][ink]` as 0/1 bytes per dot.
pub struct LayerPlanes {
    /// Plate width, dots.
    pub width: usize,
    /// Plate height, dots.
    pub height: usize,
    /// `[melanin, hemoglobin][C, M, Y, K]`, row-major, 1 = ink.
    pub dots: [[Vec<u8>; 4]; 2],
}

/// Reads a manifest file (see [`Manifest::read`]).
pub fn read_manifest(path: &Path) -> Result<Manifest, SimError> {
    Manifest::read(path).map_err(|e| match e {
        crate::chart::ChartError::Manifest { path, reason } => SimError::Manifest { path, reason },
        other => SimError::Manifest {
            path: path.to_path_buf(),
            reason: other.to_string(),
        },
    })
}

/// Reads the eight halftone plates the manifest's stack names, checking
/// that each has the manifest's pixel size.
pub fn read_planes(manifest: &Manifest, dir: &Path) -> Result<LayerPlanes, SimError> {
    let (w, h) = (manifest.chart.width_px, manifest.chart.height_px);
    let plates = |layer: &str| -> Result<Vec<String>, SimError> {
        let step = manifest
            .stack
            .print_order
            .iter()
            .find(|s| s.layer == layer)
            .ok_or_else(|| SimError::Manifest {
                path: dir.join("manifest.json"),
                reason: format!("its stack has no {layer} layer"),
            })?;
        if step.plates.len() != 4 {
            return Err(SimError::Manifest {
                path: dir.join("manifest.json"),
                reason: format!("the {layer} layer must list 4 plates (C, M, Y, K)"),
            });
        }
        Ok(step.plates.clone())
    };
    let names = [plates("melanin")?, plates("hemoglobin")?];
    let jobs: Vec<(usize, usize, PathBuf)> = (0..2)
        .flat_map(|l| (0..4).map(move |k| (l, k)))
        .map(|(l, k)| (l, k, dir.join(&names[l][k])))
        .collect();
    let read: Vec<Result<Vec<u8>, SimError>> = jobs
        .par_iter()
        .map(|(_, _, p)| read_bilevel(p, w, h))
        .collect();
    let mut dots: [[Vec<u8>; 4]; 2] = Default::default();
    for ((l, k, _), r) in jobs.iter().zip(read) {
        dots[*l][*k] = r?;
    }
    Ok(LayerPlanes {
        width: w,
        height: h,
        dots,
    })
}

/// Decodes a 1-bit plate (ink = 1) of the expected size into one byte per dot.
fn read_bilevel(path: &Path, width: usize, height: usize) -> Result<Vec<u8>, SimError> {
    let err = |reason: String| SimError::Plate {
        path: path.to_path_buf(),
        reason,
    };
    let file = std::fs::File::open(path).map_err(|e| err(format!("cannot open it ({e})")))?;
    let mut dec = tiff::decoder::Decoder::new(std::io::BufReader::new(file))
        .map_err(|e| err(format!("not a TIFF ({e})")))?;
    let (fw, fh) = dec.dimensions().map_err(|e| err(e.to_string()))?;
    if (fw as usize, fh as usize) != (width, height) {
        return Err(err(format!(
            "it is {fw}x{fh} dots but the manifest says {width}x{height}"
        )));
    }
    let bytes = match dec
        .read_image()
        .map_err(|e| err(format!("cannot decode it ({e})")))?
    {
        tiff::decoder::DecodingResult::U8(v) => v,
        _ => return Err(err("it is not a 1-bit plate".into())),
    };
    let row_bytes = width.div_ceil(8);
    if bytes.len() != row_bytes * height {
        return Err(err("it is not a 1-bit plate".into()));
    }
    let mut dots = vec![0u8; width * height];
    dots.par_chunks_mut(width).enumerate().for_each(|(y, row)| {
        let packed = &bytes[y * row_bytes..(y + 1) * row_bytes];
        for (x, d) in row.iter_mut().enumerate() {
            // The tiff decoder normalises bilevel data to BlackIsZero
            // (a WhiteIsZero file comes back inverted): 0 = black = ink.
            *d = 1 - ((packed[x / 8] >> (7 - x % 8)) & 1);
        }
    });
    Ok(dots)
}

/// The noise-free print as camera RGB relative to a perfect white, on the grid.
pub struct PrintImage {
    /// Grid width, cells.
    pub width: usize,
    /// Grid height, cells.
    pub height: usize,
    /// Cell side, mm.
    pub cell_mm: f64,
    /// Linear RGB per cell (0..1).
    pub rgb: Vec<[f32; 3]>,
}

impl PrintImage {
    /// Bilinear sample at chart position (mm); `None` outside the chart.
    pub fn sample(&self, x_mm: f64, y_mm: f64) -> Option<[f32; 3]> {
        let (fx, fy) = (x_mm / self.cell_mm - 0.5, y_mm / self.cell_mm - 0.5);
        if !(fx >= -0.5
            && fy >= -0.5
            && fx < self.width as f64 - 0.5
            && fy < self.height as f64 - 0.5)
        {
            return None;
        }
        let (x0, y0) = (fx.floor().max(0.0) as usize, fy.floor().max(0.0) as usize);
        let (x1, y1) = ((x0 + 1).min(self.width - 1), (y0 + 1).min(self.height - 1));
        let (tx, ty) = (
            (fx - x0 as f64).clamp(0.0, 1.0) as f32,
            (fy - y0 as f64).clamp(0.0, 1.0) as f32,
        );
        let at = |x: usize, y: usize| self.rgb[y * self.width + x];
        let (a, b, c, d) = (at(x0, y0), at(x1, y0), at(x0, y1), at(x1, y1));
        Some(std::array::from_fn(|k| {
            (a[k] * (1.0 - tx) + b[k] * tx) * (1.0 - ty) + (c[k] * (1.0 - tx) + d[k] * tx) * ty
        }))
    }

    /// Mean RGB over a rectangle in mm.
    pub fn mean(&self, x0: f64, y0: f64, x1: f64, y1: f64) -> [f64; 3] {
        let c = |mm: f64, n: usize| ((mm / self.cell_mm).round().max(0.0) as usize).min(n);
        let (gx0, gx1, gy0, gy1) = (
            c(x0, self.width),
            c(x1, self.width),
            c(y0, self.height),
            c(y1, self.height),
        );
        let mut acc = [0.0f64; 3];
        let mut n = 0usize;
        for y in gy0..gy1 {
            for x in gx0..gx1 {
                let v = self.rgb[y * self.width + x];
                for k in 0..3 {
                    acc[k] += v[k] as f64;
                }
                n += 1;
            }
        }
        acc.map(|a| a / n.max(1) as f64)
    }
}

/// What the print optics need to know of a print: its size on the plates,
/// their resolution and the layer stack it is printed with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sheet {
    /// Width, mm.
    pub width_mm: f64,
    /// Height, mm.
    pub height_mm: f64,
    /// Plate resolution, dpi (x, y).
    pub dpi: [u32; 2],
    /// Clear layers and white.
    pub stack: crate::chart::spec::StackSpec,
}

impl Sheet {
    /// The sheet of a chart or print job.
    pub fn of(manifest: &Manifest) -> Self {
        Self {
            width_mm: manifest.chart.width_mm,
            height_mm: manifest.chart.height_mm,
            dpi: manifest.chart.dpi,
            stack: manifest.spec.stack,
        }
    }
}

/// The print grid of [`print_reflectance`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrintGrid {
    /// Width, cells.
    pub width: usize,
    /// Height, cells.
    pub height: usize,
    /// Cell side, mm.
    pub cell_mm: f64,
    /// Sideways spread of the light coming back up through the n1 clear
    /// layers on top: Gaussian sigma, cells (see [`print_reflectance`]).
    pub top_sigma_cells: f64,
}

/// Prints the chart: coverage from the dots, defects, depth blur, spectral mixing.
pub fn print(manifest: &Manifest, planes: &LayerPlanes, options: &PrintPhotoOptions) -> PrintImage {
    let camera = &options.camera;
    let (grid, rows) = print_reflectance(&Sheet::of(manifest), planes, options, |_, row| {
        row.iter()
            .map(|r| camera.rgb_of(r).map(|v| v as f32))
            .collect::<Vec<_>>()
    });
    let mut rgb: Vec<[f32; 3]> = rows.into_iter().flatten().collect();
    // The n1 layers' spread of the returning light commutes with the
    // camera's band integration (both linear), so it is applied to the RGB.
    for ch in 0..3 {
        let mut plane: Vec<f32> = rgb.iter().map(|v| v[ch]).collect();
        gaussian_blur(&mut plane, grid.width, grid.height, grid.top_sigma_cells);
        for (v, b) in rgb.iter_mut().zip(plane) {
            v[ch] = b;
        }
    }
    PrintImage {
        width: grid.width,
        height: grid.height,
        cell_mm: grid.cell_mm,
        rgb,
    }
}

/// Prints `planes` on `sheet` on a grid of `options.grid_mm` cells —
/// coverage from the dots, the printer's defects, the blur of the light in
/// the n2 and n3 clear layers, spectral mixing — and hands the reflectance
/// spectra (0..1 per band) of each grid row, top to bottom, to `row(y,
/// spectra)`; returns the grid and what `row` returned, in row order.
///
/// The spectra are those before the n1 clear layers on top spread the
/// returning light sideways (Gaussian, `grid.top_sigma_cells`): light from
/// above is uniform, so that spread is a blur of the reflected light alone,
/// linear, and whoever observes the print applies it (a camera to its RGB,
/// a spectrophotometer to its aperture).
pub fn print_reflectance<R: Send>(
    sheet: &Sheet,
    planes: &LayerPlanes,
    options: &PrintPhotoOptions,
    row: impl Fn(usize, &[Spectrum]) -> R + Sync,
) -> (PrintGrid, Vec<R>) {
    let cell = options.grid_mm;
    let gw = (sheet.width_mm / cell).ceil() as usize;
    let gh = (sheet.height_mm / cell).ceil() as usize;
    let p = &options.printer;
    let d = &p.defects;
    let dpi = sheet.dpi;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(options.seed);
    let streak_rows: [Vec<usize>; 2] = std::array::from_fn(|_| {
        let count = (d.streaks_per_100mm * sheet.height_mm / 100.0).round() as usize;
        (0..count)
            .map(|_| rng.gen_range(0..planes.height))
            .collect()
    });
    let spec = &sheet.stack;
    let coverage: Vec<[Vec<f32>; 4]> = (0..2)
        .map(|layer| {
            let offset = if layer == 1 {
                d.registration_mm
            } else {
                [0.0, 0.0]
            };
            std::array::from_fn(|ink| {
                let mut map = coverage_grid(
                    &planes.dots[layer][ink],
                    planes.width,
                    planes.height,
                    dpi,
                    cell,
                    gw,
                    gh,
                    offset,
                    &streak_rows[layer],
                );
                apply_banding(&mut map, gw, cell, d.banding_amplitude, d.banding_period_mm);
                map
            })
        })
        .collect();
    let primaries = p.primaries();
    // Light spreads sideways in clear layers on its way down and on its way
    // back up (see the module docs of `printer`): the n2 layers blur both
    // passes between the ink layers and the n3 layers the round trip
    // between the hemoglobin layer and the white ink; the n1 layers on top
    // only the way up (left to the observer, see above).
    let spread = |n: f64| p.blur_per_clear_mm * n.sqrt() / cell;
    let between = gaussian_kernel(spread(spec.n2 as f64));
    let base = gaussian_kernel(spread(2.0 * spec.n3 as f64));
    let clear_pass = |n: u32| -> Spectrum {
        std::array::from_fn(|b| (-2.0 * p.clear_absorbance[b] * n as f64).exp())
    };
    let (above, below) = (clear_pass(spec.n1 + spec.n2), clear_pass(spec.n3));
    let white: Spectrum = std::array::from_fn(|b| {
        if spec.white {
            p.white_reflectance[b]
        } else {
            0.05
        }
    });
    // What the white and the n3 clear layers return, per band.
    let base_return: [f32; BANDS] = std::array::from_fn(|b| (white[b] * below[b]) as f32);
    let cov_at =
        |l: usize, i: usize| -> [f64; 4] { std::array::from_fn(|k| coverage[l][k][i] as f64) };
    let transmittance = |l: usize, i: usize| -> [f32; BANDS] {
        p.layer_transmittance(&primaries, cov_at(l, i))
            .map(|t| t as f32)
    };
    // Rows a tile needs beyond its own so that its three blurs are exact.
    let halo = 2 * (between.len() / 2) + base.len() / 2;
    let tiles: Vec<usize> = (0..gh).step_by(TILE_ROWS).collect();
    let rows: Vec<R> = tiles
        .par_iter()
        .flat_map_iter(|&y0| {
            let y1 = (y0 + TILE_ROWS).min(gh);
            let (h0, h1) = (y0.saturating_sub(halo), (y1 + halo).min(gh));
            let rows = h1 - h0;
            let melanin: Vec<[f32; BANDS]> =
                (h0 * gw..h1 * gw).map(|i| transmittance(0, i)).collect();
            let hemoglobin: Vec<[f32; BANDS]> =
                (h0 * gw..h1 * gw).map(|i| transmittance(1, i)).collect();
            // Down: through the melanin layer, spread by the n2 clear layers.
            let mut light = melanin.clone();
            blur_bands(&mut light, gw, rows, &between);
            // Through the hemoglobin layer, down to the white and back up
            // the n3 clear layers, through the hemoglobin layer again.
            multiply_bands(&mut light, &hemoglobin, Some(&base_return));
            blur_bands(&mut light, gw, rows, &base);
            multiply_bands(&mut light, &hemoglobin, None);
            // Up the n2 clear layers to the melanin layer.
            blur_bands(&mut light, gw, rows, &between);
            let row = &row;
            (y0..y1)
                .map(|y| {
                    let spectra: Vec<Spectrum> = (0..gw)
                        .map(|x| {
                            let i = (y - h0) * gw + x;
                            let (t, u) = (&melanin[i], &light[i]);
                            std::array::from_fn(|b| t[b] as f64 * above[b] * u[b] as f64)
                        })
                        .collect();
                    row(y, &spectra)
                })
                .collect::<Vec<_>>()
        })
        .collect();
    let grid = PrintGrid {
        width: gw,
        height: gh,
        cell_mm: cell,
        top_sigma_cells: spread(spec.n1 as f64),
    };
    (grid, rows)
}

/// Share of inked dots per grid cell, with the layer shifted by `offset_mm`
/// (registration error) and the streak rows printed empty. Each cell is
/// sampled on a sub-grid at least twice as fine as the dots in each
/// direction, so that cells smaller or larger than a dot both get their area
/// coverage.
#[allow(clippy::too_many_arguments)]
fn coverage_grid(
    dots: &[u8],
    width: usize,
    height: usize,
    dpi: [u32; 2],
    cell_mm: f64,
    gw: usize,
    gh: usize,
    offset_mm: [f64; 2],
    streak_rows: &[usize],
) -> Vec<f32> {
    let dot_mm = [25.4 / dpi[0] as f64, 25.4 / dpi[1] as f64];
    let sub = [0, 1].map(|k| ((2.0 * cell_mm / dot_mm[k]).ceil() as usize).clamp(1, 16));
    let mut streak = vec![false; height];
    for &r in streak_rows {
        streak[r] = true;
    }
    // Dot column (or none) of every sub-sample x position, and likewise rows.
    let index = |n_cells: usize, k: usize, n_dots: usize| -> Vec<Option<usize>> {
        (0..n_cells * sub[k])
            .map(|j| {
                let mm = (j as f64 + 0.5) * cell_mm / sub[k] as f64 - offset_mm[k];
                let d = (mm / dot_mm[k]).floor();
                (d >= 0.0 && (d as usize) < n_dots).then_some(d as usize)
            })
            .collect()
    };
    let (xs, ys) = (index(gw, 0, width), index(gh, 1, height));
    let per_cell = (sub[0] * sub[1]) as f32;
    let mut out = vec![0.0f32; gw * gh];
    out.par_chunks_mut(gw).enumerate().for_each(|(gy, row)| {
        for (gx, v) in row.iter_mut().enumerate() {
            let mut ink = 0u32;
            for sy in &ys[gy * sub[1]..(gy + 1) * sub[1]] {
                let Some(y) = *sy else { continue };
                if streak[y] {
                    continue;
                }
                let line = &dots[y * width..(y + 1) * width];
                for sx in xs[gx * sub[0]..(gx + 1) * sub[0]].iter().flatten() {
                    ink += line[*sx] as u32;
                }
            }
            *v = ink as f32 / per_cell;
        }
    });
    out
}

/// Coverage times `1 + a sin(2π y / period)`, clamped to 0..1: the periodic
/// density variation of a head's passes along the feed.
fn apply_banding(map: &mut [f32], gw: usize, cell_mm: f64, amplitude: f64, period_mm: f64) {
    if amplitude == 0.0 {
        return;
    }
    for (y, row) in map.chunks_mut(gw).enumerate() {
        let f = 1.0
            + amplitude
                * (2.0 * std::f64::consts::PI * (y as f64 + 0.5) * cell_mm / period_mm).sin();
        for v in row {
            *v = (*v * f as f32).clamp(0.0, 1.0);
        }
    }
}

/// Rows of the print grid handled per parallel tile.
const TILE_ROWS: usize = 64;

/// A normalised Gaussian kernel (radius 3 sigma); `[1]` for sigma < 0.05 cells.
pub(crate) fn gaussian_kernel(sigma: f64) -> Vec<f32> {
    if sigma < 0.05 {
        return vec![1.0];
    }
    let r = (3.0 * sigma).ceil() as isize;
    let k: Vec<f64> = (-r..=r)
        .map(|i| (-(i * i) as f64 / (2.0 * sigma * sigma)).exp())
        .collect();
    let sum: f64 = k.iter().sum();
    k.iter().map(|v| (v / sum) as f32).collect()
}

/// `field *= by` per band, and by `and` too when given.
fn multiply_bands(field: &mut [[f32; BANDS]], by: &[[f32; BANDS]], and: Option<&[f32; BANDS]>) {
    for (f, t) in field.iter_mut().zip(by) {
        for b in 0..BANDS {
            f[b] *= t[b] * and.map_or(1.0, |a| a[b]);
        }
    }
}

/// Separable blur of a field of spectra, in place, edges clamped.
fn blur_bands(field: &mut [[f32; BANDS]], w: usize, h: usize, kernel: &[f32]) {
    if kernel.len() == 1 {
        return;
    }
    let r = (kernel.len() / 2) as isize;
    let mut tmp = vec![[0.0f32; BANDS]; field.len()];
    let acc = |out: &mut [f32; BANDS], src: &[f32; BANDS], k: f32| {
        for b in 0..BANDS {
            out[b] += k * src[b];
        }
    };
    for y in 0..h {
        for x in 0..w {
            let out = &mut tmp[y * w + x];
            for (j, &k) in kernel.iter().enumerate() {
                let sx = (x as isize + j as isize - r).clamp(0, w as isize - 1) as usize;
                acc(out, &field[y * w + sx], k);
            }
        }
    }
    for y in 0..h {
        for x in 0..w {
            let mut out = [0.0f32; BANDS];
            for (j, &k) in kernel.iter().enumerate() {
                let sy = (y as isize + j as isize - r).clamp(0, h as isize - 1) as usize;
                acc(&mut out, &tmp[sy * w + x], k);
            }
            field[y * w + x] = out;
        }
    }
}

/// Separable Gaussian blur (sigma in cells), edges clamped; keeps the mean
/// of a field that is constant near the edges.
pub fn gaussian_blur(map: &mut [f32], w: usize, h: usize, sigma: f64) {
    if sigma < 0.05 {
        return;
    }
    let r = (3.0 * sigma).ceil() as isize;
    let mut kernel: Vec<f32> = (-r..=r)
        .map(|i| (-(i * i) as f64 / (2.0 * sigma * sigma)).exp() as f32)
        .collect();
    let sum: f32 = kernel.iter().sum();
    kernel.iter_mut().for_each(|k| *k /= sum);
    let mut tmp = vec![0.0f32; map.len()];
    tmp.par_chunks_mut(w).enumerate().for_each(|(y, out)| {
        let row = &map[y * w..(y + 1) * w];
        for x in 0..w {
            out[x] = (-r..=r)
                .map(|i| {
                    kernel[(i + r) as usize]
                        * row[(x as isize + i).clamp(0, w as isize - 1) as usize]
                })
                .sum();
        }
    });
    map.par_chunks_mut(w).enumerate().for_each(|(y, out)| {
        for x in 0..w {
            out[x] = (-r..=r)
                .map(|i| {
                    kernel[(i + r) as usize]
                        * tmp[(y as isize + i).clamp(0, h as isize - 1) as usize * w + x]
                })
                .sum();
        }
    });
}

/// Where a fiducial or patch landed in the photo.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PlacedShape {
    /// Fiducial name or patch id.
    pub name: String,
    /// Corners in photo pixels: top-left, top-right, bottom-right, bottom-left (chart orientation).
    pub corners_px: [[f64; 2]; 4],
    /// Centre in photo pixels.
    pub centre_px: [f64; 2],
}

/// One patch's truth.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PatchTruth {
    /// Patch id of the manifest.
    pub id: usize,
    /// Where it landed.
    pub placed: PlacedShape,
    /// True mean linear RGB of the inner 60 % of the patch as printed,
    /// relative to the white-reference reflector (what flat-fielding should give).
    pub linear_rgb: [f64; 3],
}

/// `truth.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PhotoTruth {
    /// Always `skincal.photo-truth`.
    pub format: String,
    /// Semver.
    pub schema_version: String,
    /// Chart mm to photo pixels.
    pub homography: Homography,
    /// The fiducials in the photo.
    pub fiducials: Vec<PlacedShape>,
    /// Every patch.
    pub patches: Vec<PatchTruth>,
    /// Reflectance of the white-reference reflector.
    pub reference_reflectance: f64,
    /// Everything the simulation used.
    pub settings: PrintPhotoOptions,
}

/// The three frames and the truth.
pub struct PrintPhoto {
    /// Frame width, pixels.
    pub width: usize,
    /// Frame height, pixels.
    pub height: usize,
    /// Photo of the chart, 16-bit RGB (12-bit data in the top bits).
    pub chart: Vec<u16>,
    /// Photo of the white reference.
    pub white: Vec<u16>,
    /// Dark frame.
    pub dark: Vec<u16>,
    /// Where everything is, and the true colours.
    pub truth: PhotoTruth,
}

/// Prints and photographs a chart.
pub fn print_and_photograph(
    manifest: &Manifest,
    planes: &LayerPlanes,
    options: &PrintPhotoOptions,
) -> PrintPhoto {
    let cam = &options.camera;
    let frame = (cam.width, cam.height);
    let h = Homography::place(
        manifest.chart.width_mm,
        manifest.chart.height_mm,
        frame,
        &options.placement,
    );
    // Millimetres per camera pixel at the chart centre; the print grid needs
    // no more than 1.5 cells per camera pixel.
    let (cx, cy) = (
        manifest.chart.width_mm / 2.0,
        manifest.chart.height_mm / 2.0,
    );
    let [u0, v0] = h.apply(cx, cy);
    let [u1, v1] = h.apply(cx + 1.0, cy);
    let mm_per_px = 1.0 / (u1 - u0).hypot(v1 - v0);
    let mut effective = options.clone();
    effective.grid_mm = options.grid_mm.max(mm_per_px / 1.5);
    let options = &effective;
    let printed = print(manifest, planes, options);
    let inv = h.inverse().expect("a placement homography is invertible");
    let backdrop = cam.rgb_of(&flat(BACKDROP_REFLECTANCE)).map(|v| v as f32);
    let (hot_x, hot_y, hot_r) = (
        0.35 * frame.0 as f64,
        0.4 * frame.1 as f64,
        0.12 * frame.0.min(frame.1) as f64,
    );
    let noise_seed = options.photo_seed.unwrap_or(options.seed);
    let chart = cam.capture(noise_seed.wrapping_add(1), |x, y| {
        let [mx, my] = inv.apply(x, y);
        let rgb = printed.sample(mx, my).unwrap_or(backdrop);
        let specular = (-((x - hot_x).powi(2) + (y - hot_y).powi(2)) / (2.0 * hot_r * hot_r)).exp();
        (rgb.map(f64::from), specular)
    });
    let reference = cam.rgb_of(&flat(REFERENCE_REFLECTANCE));
    let white = cam.capture(noise_seed.wrapping_add(2), |_, _| (reference, 0.0));
    let dark = {
        let mut dark_cam = cam.clone();
        dark_cam.exposure = 0.0;
        dark_cam.capture(noise_seed.wrapping_add(3), |_, _| ([0.0; 3], 0.0))
    };
    let place = |name: String, x: f64, y: f64, s: f64| {
        let corners = [[x, y], [x + s, y], [x + s, y + s], [x, y + s]].map(|[a, b]| h.apply(a, b));
        PlacedShape {
            name,
            corners_px: corners,
            centre_px: h.apply(x + s / 2.0, y + s / 2.0),
        }
    };
    let fiducials = manifest
        .fiducials
        .iter()
        .map(|f| place(f.name.clone(), f.x_mm, f.y_mm, f.size_mm))
        .collect();
    let patches = manifest
        .patches
        .iter()
        .map(|p| {
            let inset = 0.2 * p.size_mm;
            let rgb = printed.mean(
                p.x_mm + inset,
                p.y_mm + inset,
                p.x_mm + p.size_mm - inset,
                p.y_mm + p.size_mm - inset,
            );
            PatchTruth {
                id: p.id,
                placed: place(p.id.to_string(), p.x_mm, p.y_mm, p.size_mm),
                linear_rgb: std::array::from_fn(|k| rgb[k] / reference[k]),
            }
        })
        .collect();
    PrintPhoto {
        width: cam.width,
        height: cam.height,
        chart,
        white,
        dark,
        truth: PhotoTruth {
            format: "skincal.photo-truth".into(),
            schema_version: "1.0.0".into(),
            homography: h,
            fiducials,
            patches,
            reference_reflectance: REFERENCE_REFLECTANCE,
            settings: options.clone(),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blur_keeps_the_mean_and_spreads_an_edge() {
        let (w, h) = (40, 30);
        let mut map: Vec<f32> = (0..w * h)
            .map(|i| if (i % w) < 20 { 1.0 } else { 0.0 })
            .collect();
        let before: f32 = map.iter().sum();
        gaussian_blur(&mut map, w, h, 2.0);
        let after: f32 = map.iter().sum();
        assert!(
            (before - after).abs() / before < 1e-4,
            "{before} vs {after}"
        );
        // The edge is now a ramp.
        assert!(map[19] < 0.9 && map[20] > 0.1);
    }
}
