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
use super::optics::{self, Kernel};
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
#[derive(Clone)]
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
}

/// Prints the chart: coverage from the dots, defects, light transport,
/// spectral mixing; as camera RGB relative to a perfect white, noise-free.
pub fn print(manifest: &Manifest, planes: &LayerPlanes, options: &PrintPhotoOptions) -> PrintImage {
    let camera = options.camera.band_weights();
    let (grid, rows) = print_reflectance(&Sheet::of(manifest), planes, options, |_, row| {
        row.iter()
            .map(|r| camera.rgb_of(r).map(|v| v as f32))
            .collect::<Vec<_>>()
    });
    PrintImage {
        width: grid.width,
        height: grid.height,
        cell_mm: grid.cell_mm,
        rgb: rows.into_iter().flatten().collect(),
    }
}

/// The lateral spreads of one stack on one printer's grid (see
/// [`super::optics`] and the module docs of [`super::printer`]).
pub struct StackOptics {
    /// Down and up the n2 clear layers between the pigment layers.
    pub between: Kernel,
    /// Down the n3 clear layers, in the white ink and back up: their convolution.
    pub base: Kernel,
    /// Up the n1 clear layers on top.
    pub top: Kernel,
    /// The light trapped by internal reflection at the top surface, on the
    /// grid of [`TRAPPED_POOL`] × [`TRAPPED_POOL`] cells.
    pub trapped: Kernel,
}

/// Share of the base's composed spread (clear, white, clear) left out of
/// its far tail (see [`optics::trimmed`]).
const COMPOSED_TAIL_LEFT_OUT: f64 = 0.01;

/// Cells per side of the coarse grid on which the light trapped by
/// internal reflection is spread: its spread is a few tenths of a
/// millimetre, so a 0.2 mm grid resolves it.
pub const TRAPPED_POOL: usize = 4;

impl StackOptics {
    /// The spreads of `stack` printed by `printer`.
    pub fn new(printer: &VirtualPrinter, stack: &crate::chart::spec::StackSpec) -> Self {
        let cell = printer.cell_mm;
        let slab = |n: u32| optics::slab_kernel(n as f64 * printer.clear_layer_mm, cell);
        let white = optics::gaussian_kernel_mm(printer.white_ink.scatter_sigma_mm, cell);
        let below = slab(stack.n3);
        // Trapped light goes down the whole stack to the white and back up.
        let depth = (stack.n1 + stack.n2 + stack.n3) as f64 * printer.clear_layer_mm
            + 2.0 * optics::INK_LAYER_MM;
        Self {
            between: slab(stack.n2),
            base: optics::trimmed(
                &optics::convolve(&optics::convolve(&below, &white), &below),
                COMPOSED_TAIL_LEFT_OUT,
            ),
            top: slab(stack.n1),
            trapped: optics::slab_kernel(2.0 * depth, cell * TRAPPED_POOL as f64),
        }
    }

    /// Rows a tile needs beyond its own so that its spreads are exact.
    fn halo(&self) -> usize {
        2 * optics::radius(&self.between) + optics::radius(&self.base) + optics::radius(&self.top)
    }
}

/// Prints `planes` on `sheet` on the printer's grid (`printer.cell_mm`) —
/// coverage from the dots, the printer's defects, the light's lateral
/// transport in the clear layers and the white ink, spectral mixing, the
/// light trapped by internal reflection at the top surface — and hands the
/// reflectance spectra (0..1 per band, as seen from above) of each grid
/// row, top to bottom, to `row(y, spectra)`; returns the grid and what
/// `row` returned, in row order.
///
/// The grid is the printer's: every print is the same whatever observes
/// it (a camera integrates it over its pixels, a spectrophotometer over
/// its aperture).
pub fn print_reflectance<R: Send>(
    sheet: &Sheet,
    planes: &LayerPlanes,
    options: &PrintPhotoOptions,
    row: impl Fn(usize, &[Spectrum]) -> R + Sync,
) -> (PrintGrid, Vec<R>) {
    let p = &options.printer;
    let cell = p.cell_mm;
    let gw = (sheet.width_mm / cell).ceil() as usize;
    let gh = (sheet.height_mm / cell).ceil() as usize;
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
    let optics = StackOptics::new(p, spec);
    let clear_pass = |n: u32| -> Spectrum {
        std::array::from_fn(|b| (-2.0 * p.clear_absorbance[b] * n as f64).exp())
    };
    let (above, below) = (clear_pass(spec.n1 + spec.n2), clear_pass(spec.n3));
    let white = p.base_under_the_surface(spec.white);
    // What the white and the n3 clear layers return, per band.
    let base_return: [f32; BANDS] = std::array::from_fn(|b| (white[b] * below[b]) as f32);
    let above: [f32; BANDS] = above.map(|v| v as f32);
    let cov_at =
        |l: usize, i: usize| -> [f64; 4] { std::array::from_fn(|k| coverage[l][k][i] as f64) };
    let transmittance = |l: usize, i: usize| -> [f32; BANDS] {
        p.layer_transmittance(&primaries, cov_at(l, i))
            .map(|t| t as f32)
    };
    let halo = optics.halo();
    // The reflectance under the top surface of rows y0..y1 (one tile).
    let under_the_surface = |y0: usize| -> Vec<[f32; BANDS]> {
        let y1 = (y0 + TILE_ROWS).min(gh);
        let (h0, h1) = (y0.saturating_sub(halo), (y1 + halo).min(gh));
        let rows = h1 - h0;
        let melanin: Vec<[f32; BANDS]> = (h0 * gw..h1 * gw).map(|i| transmittance(0, i)).collect();
        let hemoglobin: Vec<[f32; BANDS]> =
            (h0 * gw..h1 * gw).map(|i| transmittance(1, i)).collect();
        // Down: through the melanin layer, spread by the n2 clear layers.
        let mut light = melanin.clone();
        blur_bands(&mut light, gw, rows, &optics.between);
        // Through the hemoglobin layer, down the n3 clear layers, into the
        // white and back up, through the hemoglobin layer again.
        multiply_bands(&mut light, &hemoglobin, Some(&base_return));
        blur_bands(&mut light, gw, rows, &optics.base);
        multiply_bands(&mut light, &hemoglobin, None);
        // Up the n2 clear layers, through the melanin layer, up the n1.
        blur_bands(&mut light, gw, rows, &optics.between);
        multiply_bands(&mut light, &melanin, Some(&above));
        blur_bands(&mut light, gw, rows, &optics.top);
        light.drain(..(y0 - h0) * gw);
        light.truncate((y1 - y0) * gw);
        light
    };
    let mut trapped = TrappedLight::new(gw, gh, &optics.trapped, p.surface);
    let mut out: Vec<R> = Vec::with_capacity(gh);
    let tiles: Vec<usize> = (0..gh).step_by(TILE_ROWS).collect();
    let batch = rayon::current_num_threads().max(1);
    for starts in tiles.chunks(batch) {
        let fields: Vec<Vec<[f32; BANDS]>> =
            starts.par_iter().map(|&y0| under_the_surface(y0)).collect();
        for (&y0, field) in starts.iter().zip(fields) {
            trapped.add_rows(y0, field);
        }
        out.extend(trapped.finish_ready_rows(&row));
    }
    debug_assert_eq!(out.len(), gh);
    let grid = PrintGrid {
        width: gw,
        height: gh,
        cell_mm: cell,
    };
    (grid, out)
}

/// The light trapped under the top surface by internal reflection, across
/// the print: receives the reflectance under the surface row by row (in
/// order), keeps the rows until the spread of the trapped light over them
/// is known, and gives them out as seen from above (see [`super::optics`]:
/// `R = (1 - r_s)(1 - r_i) R_b / (1 - r_i R̄_b)`, `R̄_b` the mean of `R_b`
/// under the trapped light's spread, on a grid of [`TRAPPED_POOL`] cells).
struct TrappedLight<'k> {
    gw: usize,
    gh: usize,
    kernel: &'k [f32],
    surface: optics::Surface,
    /// Coarse grid width and height.
    cw: usize,
    ch: usize,
    /// Sum of the reflectance under the surface per coarse cell, and its
    /// cell count.
    coarse_sum: Vec<[f32; BANDS]>,
    coarse_count: Vec<u32>,
    /// Coarse rows spread along x, once complete (`None` before, and
    /// again once no row still to come needs them); the first
    /// `spread_x_done` have been computed.
    spread_x: Vec<Option<Vec<[f32; BANDS]>>>,
    spread_x_done: usize,
    /// Coarse rows spread along x and y, once their neighbours are
    /// complete; the first `spread_done` have been computed.
    spread: Vec<Option<Vec<[f32; BANDS]>>>,
    spread_done: usize,
    /// Fine rows received and not yet given out: first row, rows.
    pending_first: usize,
    pending: std::collections::VecDeque<Vec<[f32; BANDS]>>,
    received: usize,
}

impl<'k> TrappedLight<'k> {
    fn new(gw: usize, gh: usize, kernel: &'k [f32], surface: optics::Surface) -> Self {
        let (cw, ch) = (gw.div_ceil(TRAPPED_POOL), gh.div_ceil(TRAPPED_POOL));
        Self {
            gw,
            gh,
            kernel,
            surface,
            cw,
            ch,
            coarse_sum: vec![[0.0; BANDS]; cw * ch],
            coarse_count: vec![0; cw * ch],
            spread_x: vec![None; ch],
            spread_x_done: 0,
            spread: vec![None; ch],
            spread_done: 0,
            pending_first: 0,
            pending: Default::default(),
            received: 0,
        }
    }

    /// Takes fine rows `y0..` (the next ones in order), `gw` spectra each.
    fn add_rows(&mut self, y0: usize, field: Vec<[f32; BANDS]>) {
        debug_assert_eq!(y0, self.received);
        let rows = field.len() / self.gw;
        // Each coarse row sums its own fine rows, in parallel.
        let (gw, cw) = (self.gw, self.cw);
        let (first, last) = (y0 / TRAPPED_POOL, (y0 + rows - 1) / TRAPPED_POOL);
        let sums = &mut self.coarse_sum[first * cw..(last + 1) * cw];
        let counts = &mut self.coarse_count[first * cw..(last + 1) * cw];
        sums.par_chunks_mut(cw)
            .zip(counts.par_chunks_mut(cw))
            .enumerate()
            .for_each(|(k, (sum, count))| {
                let cy = first + k;
                let fine = (cy * TRAPPED_POOL).max(y0)..((cy + 1) * TRAPPED_POOL).min(y0 + rows);
                for y in fine {
                    let row = &field[(y - y0) * gw..(y - y0 + 1) * gw];
                    for (x, s) in row.iter().enumerate() {
                        let c = x / TRAPPED_POOL;
                        for b in 0..BANDS {
                            sum[c][b] += s[b];
                        }
                        count[c] += 1;
                    }
                }
            });
        self.pending.extend(field.chunks(gw).map(<[_]>::to_vec));
        self.received = y0 + field.len() / self.gw;
        let complete = if self.received == self.gh {
            self.ch
        } else {
            self.received / TRAPPED_POOL
        };
        let r = optics::radius(self.kernel);
        while self.spread_x_done < complete {
            let cy = self.spread_x_done;
            let mut row: Vec<[f32; BANDS]> = (0..self.cw)
                .map(|cx| {
                    let c = cy * self.cw + cx;
                    let n = self.coarse_count[c].max(1) as f32;
                    self.coarse_sum[c].map(|v| v / n)
                })
                .collect();
            blur_bands(&mut row, self.cw, 1, self.kernel);
            self.spread_x[cy] = Some(row);
            self.spread_x_done += 1;
        }
        // Coarse row cy spread along y needs rows up to cy + r (clamped).
        while self.spread_done < self.ch && (self.spread_done + r + 1).min(self.ch) <= complete {
            let cy = self.spread_done;
            let mut acc = vec![[0.0f32; BANDS]; self.cw];
            for (j, &k) in self.kernel.iter().enumerate() {
                let sy = (cy as isize + j as isize - r as isize).clamp(0, self.ch as isize - 1);
                let src = self.spread_x[sy as usize]
                    .as_ref()
                    .expect("rows up to cy + r are spread along x and kept");
                for (a, s) in acc.iter_mut().zip(src) {
                    for b in 0..BANDS {
                        a[b] += k * s[b];
                    }
                }
            }
            self.spread[cy] = Some(acc);
            self.spread_done += 1;
        }
    }

    /// Hands the fine rows whose trapped light is known, as seen from
    /// above, to `row(y, spectra)`, in parallel; returns what it returned, in
    /// row order.
    fn finish_ready_rows<R: Send>(
        &mut self,
        row: &(impl Fn(usize, &[Spectrum]) -> R + Sync),
    ) -> Vec<R> {
        // The coarse rows a fine row interpolates between, and its weight.
        let ch = self.ch;
        let coarse_rows = |y: usize| -> (usize, usize, f32) {
            let fy = ((y as f64 + 0.5) / TRAPPED_POOL as f64 - 0.5).max(0.0);
            let c0 = fy.floor() as usize;
            (c0, (c0 + 1).min(ch - 1), (fy - c0 as f64) as f32)
        };
        let mut count = 0;
        while count < self.pending.len()
            && coarse_rows(self.pending_first + count).1 < self.spread_done
        {
            count += 1;
        }
        let ready: Vec<(usize, Vec<[f32; BANDS]>)> = (0..count)
            .map(|k| {
                (
                    self.pending_first + k,
                    self.pending.pop_front().expect("counted"),
                )
            })
            .collect();
        let (rs, ri) = (self.surface.specular as f32, self.surface.internal as f32);
        let gain = (1.0 - rs) * (1.0 - ri);
        let (spread, cw) = (&self.spread, self.cw);
        let out: Vec<R> = ready
            .into_par_iter()
            .map(|(y, under)| {
                let (c0, c1, ty) = coarse_rows(y);
                let (a, b) = (
                    spread[c0].as_ref().expect("known"),
                    spread[c1].as_ref().expect("known"),
                );
                let spectra: Vec<Spectrum> = under
                    .iter()
                    .enumerate()
                    .map(|(x, under)| {
                        let fx = ((x as f64 + 0.5) / TRAPPED_POOL as f64 - 0.5).max(0.0);
                        let x0 = fx.floor() as usize;
                        let x1 = (x0 + 1).min(cw - 1);
                        let tx = (fx - x0 as f64) as f32;
                        std::array::from_fn(|k| {
                            let top = a[x0][k] * (1.0 - tx) + a[x1][k] * tx;
                            let bottom = b[x0][k] * (1.0 - tx) + b[x1][k] * tx;
                            let mean = top * (1.0 - ty) + bottom * ty;
                            (gain * under[k] / (1.0 - ri * mean)) as f64
                        })
                    })
                    .collect();
                row(y, &spectra)
            })
            .collect();
        self.pending_first += count;
        // Coarse rows no row still to come needs are dropped: the next
        // fine row reads coarse rows from `first` on, and the coarse rows
        // not yet spread along y read from `first - r` on.
        let first = ((self.pending_first as f64 + 0.5) / TRAPPED_POOL as f64 - 0.5)
            .max(0.0)
            .floor() as usize;
        let r = optics::radius(self.kernel);
        for cy in 0..first.min(self.spread_done) {
            self.spread[cy] = None;
        }
        for cy in 0..first.saturating_sub(r + 1) {
            self.spread_x[cy] = None;
        }
        out
    }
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
const TILE_ROWS: usize = 128;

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
    use crate::filter::{Edge, Taps, gaussian_kernel, separable_in_place};
    separable_in_place(map, w, h, &gaussian_kernel(sigma, Taps::F64), Edge::Clamp);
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
    photograph(manifest, print(manifest, planes, options), options)
}

/// Photographs `printed`, the [`print`] of `manifest` with the same
/// `options`: one print can be photographed many times (other placements,
/// another camera noise), as a real print is.
pub fn photograph(
    manifest: &Manifest,
    mut printed: PrintImage,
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
    // Millimetres per camera pixel at the chart centre.
    let (cx, cy) = (
        manifest.chart.width_mm / 2.0,
        manifest.chart.height_mm / 2.0,
    );
    let [u0, v0] = h.apply(cx, cy);
    let [u1, v1] = h.apply(cx + 1.0, cy);
    let mm_per_px = 1.0 / (u1 - u0).hypot(v1 - v0);
    // The truth: each patch's inner 60 % as printed, before the camera.
    let patch_means: Vec<[f64; 3]> = manifest
        .patches
        .iter()
        .map(|p| {
            let inset = 0.2 * p.size_mm;
            printed.mean(
                p.x_mm + inset,
                p.y_mm + inset,
                p.x_mm + p.size_mm - inset,
                p.y_mm + p.size_mm - inset,
            )
        })
        .collect();
    // The lens's point spread, on the print (its scale in mm at the chart
    // centre); the pixel aperture is integrated in the capture below.
    let lens_sigma_cells = cam.lens_blur_px * mm_per_px / printed.cell_mm;
    for ch in 0..3 {
        let mut plane: Vec<f32> = printed.rgb.iter().map(|v| v[ch]).collect();
        gaussian_blur(&mut plane, printed.width, printed.height, lens_sigma_cells);
        for (v, b) in printed.rgb.iter_mut().zip(plane) {
            v[ch] = b;
        }
    }
    // Sub-samples per pixel side: enough that each print cell in the
    // pixel's footprint is met (the footprint is a box, fill factor 1).
    let sub = ((mm_per_px / printed.cell_mm).ceil() as usize).clamp(1, 6);
    let inv = h.inverse().expect("a placement homography is invertible");
    let backdrop = cam.rgb_of(&flat(BACKDROP_REFLECTANCE)).map(|v| v as f32);
    let (hot_x, hot_y, hot_r) = (
        0.35 * frame.0 as f64,
        0.4 * frame.1 as f64,
        0.12 * frame.0.min(frame.1) as f64,
    );
    let noise_seed = options.photo_seed.unwrap_or(options.seed);
    let chart = cam.capture(noise_seed.wrapping_add(1), |x, y| {
        let mut rgb = [0.0f32; 3];
        for j in 0..sub {
            for i in 0..sub {
                let (sx, sy) = (
                    x + (i as f64 + 0.5) / sub as f64 - 0.5,
                    y + (j as f64 + 0.5) / sub as f64 - 0.5,
                );
                let [mx, my] = inv.apply(sx, sy);
                let v = printed.sample(mx, my).unwrap_or(backdrop);
                for k in 0..3 {
                    rgb[k] += v[k];
                }
            }
        }
        let rgb = rgb.map(|v| v / (sub * sub) as f32);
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
        .zip(&patch_means)
        .map(|(p, rgb)| PatchTruth {
            id: p.id,
            placed: place(p.id.to_string(), p.x_mm, p.y_mm, p.size_mm),
            linear_rgb: std::array::from_fn(|k| rgb[k] / reference[k]),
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

    use crate::chart::spec::StackSpec;
    use crate::halftone::{Scan, diffuse_f32};
    use crate::sim::printer::{PRINT_CELL_MM, PrinterDefects};

    const DPI: [u32; 2] = [720, 1200];

    fn stack(n1: u32, n2: u32, n3: u32) -> StackSpec {
        StackSpec {
            n1,
            n2,
            n3,
            ..crate::chart::ChartSpec::default_spec().stack
        }
    }

    /// Plates of a `w_mm × h_mm` sheet at the printer's resolution: each
    /// plate's dots from `dots(layer, ink, x, y)` (dot indices).
    fn plates(
        w_mm: f64,
        h_mm: f64,
        dots: impl Fn(usize, usize, usize, usize) -> u8,
    ) -> LayerPlanes {
        let (w, h) = (
            (w_mm * DPI[0] as f64 / 25.4).round() as usize,
            (h_mm * DPI[1] as f64 / 25.4).round() as usize,
        );
        let plate = |l: usize, k: usize| -> Vec<u8> {
            (0..w * h).map(|i| dots(l, k, i % w, i / w)).collect()
        };
        LayerPlanes {
            width: w,
            height: h,
            dots: std::array::from_fn(|l| std::array::from_fn(|k| plate(l, k))),
        }
    }

    /// An error-diffused (serpentine Floyd–Steinberg) plate of `coverage`.
    fn halftone(w: usize, h: usize, coverage: f32) -> Vec<u8> {
        let b = diffuse_f32(&vec![coverage; w * h], w, h, Scan::Serpentine);
        (0..w * h).map(|i| b.get(i % w, i / w) as u8).collect()
    }

    fn options(cell_mm: f64) -> PrintPhotoOptions {
        let mut o = PrintPhotoOptions::default();
        o.printer.defects = PrinterDefects::none();
        o.printer.cell_mm = cell_mm;
        o
    }

    /// The printed reflectance spectra, row-major, and the grid.
    fn printed(
        sheet: &Sheet,
        planes: &LayerPlanes,
        o: &PrintPhotoOptions,
    ) -> (PrintGrid, Vec<Spectrum>) {
        let (grid, rows) = print_reflectance(sheet, planes, o, |_, r| r.to_vec());
        (grid, rows.into_iter().flatten().collect())
    }

    /// Mean of band `b` over cells at least `border_mm` inside the sheet.
    fn inner_mean(grid: &PrintGrid, r: &[Spectrum], border_mm: f64, b: usize) -> f64 {
        let k = (border_mm / grid.cell_mm).round() as usize;
        let (mut sum, mut n) = (0.0, 0usize);
        for y in k..grid.height - k {
            for x in k..grid.width - k {
                sum += r[y * grid.width + x][b];
                n += 1;
            }
        }
        sum / n as f64
    }

    #[test]
    fn a_uniform_print_is_the_stack_model_and_blank_white_is_the_white_ink() {
        // Spreading light keeps a uniform area's mean, and the trapped
        // light's correction is Williams–Clapper's exactly: the print of a
        // solid or of nothing is the printer's uniform model, and a blank
        // sheet without clear layers is the white ink's measured reflectance.
        let o = options(PRINT_CELL_MM);
        let p = &o.printer;
        let prim = p.primaries();
        for (st, ink) in [
            (stack(0, 0, 0), None),
            (stack(1, 2, 4), None),
            (stack(1, 2, 4), Some(1)),
        ] {
            let planes = plates(3.0, 3.0, |l, k, _, _| (Some(k) == ink && l == 0) as u8);
            let sheet = Sheet {
                width_mm: 3.0,
                height_mm: 3.0,
                dpi: DPI,
                stack: st,
            };
            let (grid, r) = printed(&sheet, &planes, &o);
            let mut cov = [0.0; 4];
            if let Some(k) = ink {
                cov[k] = 1.0;
            }
            let model = p.stack_reflectance(
                &p.layer_transmittance(&prim, cov),
                &p.layer_transmittance(&prim, [0.0; 4]),
                st.n1 + st.n2 + st.n3,
                true,
            );
            for b in [0, 14, 30] {
                let got = inner_mean(&grid, &r, 1.0, b);
                assert!(
                    (got - model[b]).abs() < 2e-4,
                    "{st:?} ink {ink:?} band {b}: {got} vs {}",
                    model[b]
                );
                if st.n1 + st.n2 + st.n3 == 0 && ink.is_none() {
                    assert!((got - p.white_reflectance[b]).abs() < 2e-4);
                }
            }
        }
    }

    /// 10–90 % width, mm, of the reflectance (band 14, 540 nm) across a
    /// vertical edge of magenta in `layer` (left half inked) under `st`.
    fn edge_width_mm(st: StackSpec, layer: usize) -> f64 {
        let o = options(PRINT_CELL_MM);
        let (w_mm, h_mm) = (8.0, 2.0);
        let half = (w_mm / 2.0 * DPI[0] as f64 / 25.4) as usize;
        let planes = plates(w_mm, h_mm, |l, k, x, _| {
            (l == layer && k == 1 && x < half) as u8
        });
        let sheet = Sheet {
            width_mm: w_mm,
            height_mm: h_mm,
            dpi: DPI,
            stack: st,
        };
        let (grid, r) = printed(&sheet, &planes, &o);
        let y = grid.height / 2;
        let profile: Vec<f64> = (0..grid.width).map(|x| r[y * grid.width + x][14]).collect();
        let (dark, light) = (profile[10], profile[grid.width - 11]);
        let at = |level: f64| -> f64 {
            let v = dark + level * (light - dark);
            let i = profile
                .iter()
                .position(|&p| p >= v)
                .expect("the edge rises");
            let (a, b) = (profile[i - 1], profile[i]);
            (i as f64 - 1.0 + (v - a) / (b - a)) * grid.cell_mm
        };
        at(0.9) - at(0.1)
    }

    #[test]
    fn more_clear_layers_never_sharpen_an_edge_and_the_edge_widens_with_n2_and_n3() {
        let mut last = 0.0;
        for n3 in [0, 2, 4, 8, 12] {
            let w = edge_width_mm(stack(1, 2, n3), 1);
            assert!(w >= last - 1e-4, "n3 {n3}: {w} < {last}");
            last = w;
        }
        assert!(
            last > edge_width_mm(stack(1, 2, 0), 1) + 0.02,
            "n3 widens the hemoglobin layer's edge"
        );
        let mut last = 0.0;
        for n2 in [0, 2, 4, 8, 12] {
            let w = edge_width_mm(stack(1, n2, 4), 1);
            assert!(w >= last - 1e-4, "n2 {n2}: {w} < {last}");
            last = w;
        }
        assert!(
            last > edge_width_mm(stack(1, 0, 4), 1) + 0.02,
            "n2 widens the hemoglobin layer's edge"
        );
    }

    #[test]
    fn white_ink_alone_is_the_brightest_print() {
        let o = options(PRINT_CELL_MM);
        let sheet = Sheet {
            width_mm: 3.0,
            height_mm: 3.0,
            dpi: DPI,
            stack: stack(1, 2, 4),
        };
        let (w, h) = (
            plates(3.0, 3.0, |_, _, _, _| 0).width,
            plates(3.0, 3.0, |_, _, _, _| 0).height,
        );
        let (grid, blank) = printed(&sheet, &plates(3.0, 3.0, |_, _, _, _| 0), &o);
        for (layer, ink) in [(0, 0), (0, 1), (1, 2), (1, 3)] {
            let dots = halftone(w, h, 0.1);
            let planes = plates(3.0, 3.0, |l, k, x, y| {
                if l == layer && k == ink {
                    dots[y * w + x]
                } else {
                    0
                }
            });
            let (_, r) = printed(&sheet, &planes, &o);
            for b in 0..BANDS {
                assert!(inner_mean(&grid, &r, 0.5, b) < inner_mean(&grid, &blank, 0.5, b) + 1e-9);
            }
        }
    }

    #[test]
    fn the_printers_grid_prints_a_halftone_as_a_grid_ten_times_finer_does() {
        // The light's mixing within a 0.05 mm cell is taken as complete
        // (Yule–Nielsen n = 1): against a 0.005 mm grid, which resolves the
        // dots, the white ink's spread alone gives the same tone.
        let st = stack(0, 0, 0);
        let (w_mm, border) = (2.4, 0.4);
        let sheet = Sheet {
            width_mm: w_mm,
            height_mm: w_mm,
            dpi: DPI,
            stack: st,
        };
        let empty = plates(w_mm, w_mm, |_, _, _, _| 0);
        let (w, h) = (empty.width, empty.height);
        for coverage in [0.25, 0.5, 0.75] {
            let dots = halftone(w, h, coverage);
            let planes = plates(w_mm, w_mm, |l, k, x, y| {
                if l == 0 && k == 1 { dots[y * w + x] } else { 0 }
            });
            let tone = |cell: f64| {
                let (grid, r) = printed(&sheet, &planes, &options(cell));
                inner_mean(&grid, &r, border, 14)
            };
            let (coarse, fine) = (tone(PRINT_CELL_MM), tone(PRINT_CELL_MM / 10.0));
            assert!(
                (coarse - fine).abs() < 0.007,
                "{coverage}: {coarse} on the printer's grid, {fine} on a finer one"
            );
        }
    }

    #[test]
    fn a_patch_prints_the_same_in_a_chart_and_in_a_small_job() {
        // The same dots on a wide sheet among other tones and on a small
        // sheet alone: the print is a property of the printer, so the
        // patch's inner 60 % is the same within 0.002 in every channel.
        let (patch_mm, (w, h)) = (6.0, (170, 283));
        let dots = halftone(w, h, 0.4);
        let o = options(PRINT_CELL_MM);
        let cam = o.camera.band_weights();
        let mean_rgb = |sheet_mm: f64, at_mm: f64, background: f32| -> [f64; 3] {
            let full = plates(sheet_mm, sheet_mm, |_, _, _, _| 0);
            let (fw, fh) = (full.width, full.height);
            let around = halftone(fw, fh, background);
            let (ox, oy) = (
                (at_mm * DPI[0] as f64 / 25.4).round() as usize,
                (at_mm * DPI[1] as f64 / 25.4).round() as usize,
            );
            let planes = plates(sheet_mm, sheet_mm, |l, k, x, y| {
                let inside = (ox..ox + w).contains(&x) && (oy..oy + h).contains(&y);
                match (l, k, inside) {
                    (0, 1, true) | (1, 2, true) => dots[(y - oy) * w + (x - ox)],
                    (1, 0, false) => around[y * fw + x],
                    _ => 0,
                }
            });
            let sheet = Sheet {
                width_mm: sheet_mm,
                height_mm: sheet_mm,
                dpi: DPI,
                stack: stack(1, 2, 4),
            };
            let (grid, r) = printed(&sheet, &planes, &o);
            let c = |mm: f64| (mm / grid.cell_mm).round() as usize;
            let (x0, x1) = (c(at_mm + 0.2 * patch_mm), c(at_mm + 0.8 * patch_mm));
            let mut sum = [0.0; 3];
            for y in x0..x1 {
                for x in x0..x1 {
                    let v = cam.rgb_of(&r[y * grid.width + x]);
                    (0..3).for_each(|k| sum[k] += v[k]);
                }
            }
            sum.map(|v| v / ((x1 - x0) * (x1 - x0)) as f64)
        };
        let in_chart = mean_rgb(20.0, 7.0, 0.7);
        let alone = mean_rgb(7.0, 0.5, 0.0);
        for k in 0..3 {
            assert!(
                (in_chart[k] - alone[k]).abs() < 0.002,
                "{in_chart:?} vs {alone:?}"
            );
        }
    }
}
