//! From code values to optical density relative to white:
//! `v = (I - D) / (W - D)` (dark frame `D`, white reference `W`, both through
//! the same transfer curve), then `d = -ln(v)` with dark, non-positive and
//! saturated pixels masked (NaN), never clamped.

use rayon::prelude::*;

use super::CaptureError;
use super::image_file::{RgbImage, Samples};
use super::region::Region;
use crate::color::{DEFAULT_DENSITY_EPS, DensityLut, Transfer, optical_density};
use crate::pigment::{Decomposer, DensitySource, PigmentMaps};

/// Share of the white reference's pixels that may be saturated or no brighter
/// than the dark frame before it is refused (1 %).
const MAX_BAD_WHITE_FRACTION: f64 = 0.01;
/// Darkest usable mean white reference, linear fraction of full scale (2 %).
const MIN_WHITE_LEVEL: f64 = 0.02;

/// What the image is divided by.
#[derive(Debug, Clone)]
pub enum WhiteReference {
    /// The linear value of white in each channel (R, G, B), as a fraction of
    /// full scale (0 < w ≤ 1, typically 1).
    Level([f32; 3]),
    /// A photo of a uniform diffuse white reflector, same camera and light.
    Image(RgbImage),
}

/// How code values become densities.
#[derive(Debug, Clone)]
pub struct Radiometry {
    /// Transfer curve of the image (and of the references).
    pub transfer: Transfer,
    /// White reference.
    pub white: WhiteReference,
    /// Optional dark frame, subtracted from the image and the white reference.
    pub dark: Option<RgbImage>,
    /// Code values at or above this fraction of full scale are saturated (0..1, default 0.999).
    pub saturation: f32,
    /// Lower bound on `v`, see [`DEFAULT_DENSITY_EPS`].
    pub eps: f32,
    /// Reflectance factor of the white reference (0..1], default 1: `v` is
    /// multiplied by it, so results are relative to a perfect white.
    pub white_reflectance: f32,
}

impl Radiometry {
    /// Linear input, scalar white of 1 in every channel, no dark frame.
    pub fn new(transfer: Transfer) -> Self {
        Self {
            transfer,
            white: WhiteReference::Level([1.0; 3]),
            dark: None,
            saturation: 0.999,
            eps: DEFAULT_DENSITY_EPS,
            white_reflectance: 1.0,
        }
    }
}

/// The box filter of [`box_filter`] over any RGB source: `value(x, y, c)`
/// is channel `c` of pixel `(x, y)` of a `w × h` image (`w`, `h` ≥ 1);
/// returns the filtered samples, interleaved.
pub fn box_filter_rgb(
    w: usize,
    h: usize,
    r: usize,
    value: impl Fn(usize, usize, usize) -> f32 + Sync,
) -> Vec<f32> {
    let norm = 1.0 / (2 * r + 1) as f64;
    let ri = r as isize;
    let clamp = |k: isize, n: usize| k.clamp(0, n as isize - 1) as usize;
    // Along x, one row: a running sum per channel.
    let along_x = |y: usize, out: &mut [f32]| {
        let at = |x: isize, c: usize| value(clamp(x, w), y, c) as f64;
        for c in 0..3 {
            let mut sum: f64 = (-ri..=ri).map(|k| at(k, c)).sum();
            for x in 0..w {
                out[x * 3 + c] = (sum * norm) as f32;
                let x = x as isize;
                sum += at(x + ri + 1, c) - at(x - ri, c);
            }
        }
    };
    // Along y, in bands of rows in parallel: each band filters along x the
    // rows it reaches (its own and r on either side, edges clamped) into a
    // buffer of its own, then starts its running sums over the 2r + 1 rows
    // around its first row. No image-sized intermediate: a 20 Mpx white
    // reference used to need a 240 MB one.
    let band = (8 * r).max(64);
    let mut smoothed = vec![0.0f32; w * h * 3];
    smoothed
        .par_chunks_mut(band * w * 3)
        .enumerate()
        .for_each(|(b, out)| {
            let y0 = b * band;
            let rows = out.len() / (w * 3);
            // Rows y0 - r ..= y0 + rows + r, clamped to the image.
            let reach = rows + 2 * r + 1;
            let mut filtered = vec![0.0f32; reach * w * 3];
            for (k, line) in filtered.chunks_mut(w * 3).enumerate() {
                along_x(clamp(y0 as isize - ri + k as isize, h), line);
            }
            let row = |y: isize| {
                let k = (y - (y0 as isize - ri)) as usize;
                &filtered[k * w * 3..(k + 1) * w * 3]
            };
            let mut sum = vec![0.0f64; w * 3];
            for k in -ri..=ri {
                for (s, v) in sum.iter_mut().zip(row(y0 as isize + k)) {
                    *s += *v as f64;
                }
            }
            for (i, out_row) in out.chunks_mut(w * 3).enumerate() {
                let y = (y0 + i) as isize;
                for (o, s) in out_row.iter_mut().zip(&sum) {
                    *o = (s * norm) as f32;
                }
                for ((s, add), sub) in sum.iter_mut().zip(row(y + ri + 1)).zip(row(y - ri)) {
                    *s += *add as f64 - *sub as f64;
                }
            }
        });
    smoothed
}

/// Box-filters an image (radius `r`, edges clamped), per channel; integer
/// samples are rounded back. Separable running sums: O(pixels) for any `r`.
pub fn box_filter(image: &RgbImage, r: usize) -> RgbImage {
    let (w, h) = (image.width, image.height);
    if r == 0 || w == 0 || h == 0 {
        return image.clone();
    }
    let smoothed = box_filter_rgb(w, h, r, |x, y, c| image.normalised((y * w + x) * 3 + c));
    let samples = match &image.samples {
        Samples::U16 { file_bits, .. } => Samples::U16 {
            // Rounded half up (what `round` does for these non-negative
            // values) without a libm call per sample, in parallel: 60 M
            // samples for a 20 Mpx white reference.
            data: smoothed
                .par_iter()
                .map(|v| (v * 65535.0 + 0.5).clamp(0.0, 65535.0) as u16)
                .collect(),
            file_bits: *file_bits,
        },
        Samples::F32(_) => Samples::F32(smoothed),
    };
    RgbImage {
        width: w,
        height: h,
        samples,
    }
}

/// One sample of [`linear_light`]: `white_reflectance · (level − dark) /
/// (white − dark)` of a decoded `level`, NaN where it or the white
/// (`None`) is saturated, where the white is not above the dark, and where
/// the result is not above `eps`.
fn flat_field(level: f32, saturated: bool, white: Option<f32>, dark: f32, r: &Radiometry) -> f32 {
    match white {
        Some(w) if !saturated && w - dark > 0.0 => {
            let v = r.white_reflectance * (level - dark) / (w - dark);
            if v > r.eps && v.is_finite() {
                v
            } else {
                f32::NAN
            }
        }
        _ => f32::NAN,
    }
}

/// [`linear_light`] of 16-bit codes with a 16-bit white reference and
/// dark frame (or none), the camera's usual files: the same arithmetic,
/// with the per-sample choices of file kind taken once, so that the
/// 60 M samples of a 20 Mpx photo take a third of the time.
/// `table[code]` is a code's decoded level and whether it is saturated.
fn linear_light_u16(
    image: &[u16],
    white: &[u16],
    dark: Option<&[u16]>,
    table: &[(f32, bool)],
    r: &Radiometry,
) -> Vec<[f32; 3]> {
    let mut out = vec![[0.0f32; 3]; image.len() / 3];
    const CHUNK: usize = 1 << 14;
    out.par_chunks_mut(CHUNK)
        .enumerate()
        .for_each(|(chunk, pixels)| {
            let first = 3 * chunk * CHUNK;
            for (p, pixel) in pixels.iter_mut().enumerate() {
                for (c, v) in pixel.iter_mut().enumerate() {
                    let i = first + 3 * p + c;
                    let (level, saturated) = table[image[i] as usize];
                    let (w, white_saturated) = table[white[i] as usize];
                    let d = dark.map_or(0.0, |d| table[d[i] as usize].0);
                    *v = flat_field(level, saturated, (!white_saturated).then_some(w), d, r);
                }
            }
        });
    out
}

/// Densities of every pixel of an image, NaN where masked.
pub enum Densities<'a> {
    /// 16-bit codes looked up per channel (scalar white, no dark frame): the fast path.
    Lookup {
        /// Interleaved RGB codes.
        rgb: &'a [u16],
        /// One table per channel.
        luts: Box<[DensityLut; 3]>,
    },
    /// 16-bit codes and a 16-bit white image, no dark frame:
    /// `d = L[I] - L[W]` with `L[x] = -ln(transfer(x))`, looked up per channel.
    FlatField {
        /// Interleaved RGB codes of the image.
        rgb: &'a [u16],
        /// Interleaved RGB codes of the white reference (same size).
        white: &'a [u16],
        /// `-ln(transfer(code))`, NaN at saturation and at or below `eps`.
        lut: Box<DensityLut>,
        /// Densities at or above `-ln(eps)` are masked.
        max_density: f32,
        /// `-ln(white reflectance)`, added to every density.
        offset: f32,
    },
    /// Densities computed per pixel (dark frame, or float input).
    Computed(Vec<[f32; 3]>),
}

impl DensitySource for Densities<'_> {
    fn len(&self) -> usize {
        match self {
            Densities::Lookup { rgb, .. } | Densities::FlatField { rgb, .. } => rgb.len() / 3,
            Densities::Computed(v) => v.len(),
        }
    }

    #[inline]
    fn density(&self, index: usize) -> [f32; 3] {
        match self {
            Densities::Lookup { rgb, luts } => LookupSource { rgb, luts }.density(index),
            Densities::FlatField {
                rgb,
                white,
                lut,
                max_density,
                offset,
            } => FlatFieldSource {
                rgb,
                white,
                lut,
                max_density: *max_density,
                offset: *offset,
            }
            .density(index),
            Densities::Computed(v) => v[index],
        }
    }
}

/// A pixel source with the lookup path monomorphised (no per-pixel dispatch).
struct LookupSource<'a> {
    rgb: &'a [u16],
    luts: &'a [DensityLut; 3],
}

impl DensitySource for LookupSource<'_> {
    fn len(&self) -> usize {
        self.rgb.len() / 3
    }
    #[inline(always)]
    fn density(&self, index: usize) -> [f32; 3] {
        let p = &self.rgb[3 * index..3 * index + 3];
        [
            self.luts[0].get(p[0]),
            self.luts[1].get(p[1]),
            self.luts[2].get(p[2]),
        ]
    }

    fn densities_into(&self, start: usize, [r, g, b]: [&mut [f32]; 3]) {
        let codes = &self.rgb[3 * start..3 * (start + r.len())];
        let [lr, lg, lb] = self.luts;
        for (((p, r), g), b) in codes.chunks_exact(3).zip(r).zip(g).zip(b) {
            *r = lr.get(p[0]);
            *g = lg.get(p[1]);
            *b = lb.get(p[2]);
        }
    }
}

/// The flat-field lookup path monomorphised.
struct FlatFieldSource<'a> {
    rgb: &'a [u16],
    white: &'a [u16],
    lut: &'a DensityLut,
    max_density: f32,
    offset: f32,
}

impl DensitySource for FlatFieldSource<'_> {
    fn len(&self) -> usize {
        self.rgb.len() / 3
    }
    #[inline(always)]
    fn density(&self, index: usize) -> [f32; 3] {
        [0, 1, 2].map(|c| {
            let i = 3 * index + c;
            let d = self.lut.get(self.rgb[i]) - self.lut.get(self.white[i]) + self.offset;
            // NaN (masked input or reference) fails the comparison too.
            if d < self.max_density { d } else { f32::NAN }
        })
    }

    fn densities_into(&self, start: usize, planes: [&mut [f32]; 3]) {
        let range = 3 * start..3 * (start + planes[0].len());
        let (codes, white) = (&self.rgb[range.clone()], &self.white[range]);
        for (c, plane) in planes.into_iter().enumerate() {
            let pixels = codes.chunks_exact(3).zip(white.chunks_exact(3));
            for (d, (p, w)) in plane.iter_mut().zip(pixels) {
                let v = self.lut.get(p[c]) - self.lut.get(w[c]) + self.offset;
                *d = if v < self.max_density { v } else { f32::NAN };
            }
        }
    }
}

impl Densities<'_> {
    /// Decomposes every pixel into pigment maps.
    pub fn decompose(&self, decomposer: &Decomposer, width: usize, height: usize) -> PigmentMaps {
        match self {
            Densities::Lookup { rgb, luts } => {
                decomposer.decompose(width, height, &LookupSource { rgb, luts })
            }
            Densities::FlatField {
                rgb,
                white,
                lut,
                max_density,
                offset,
            } => {
                let source = FlatFieldSource {
                    rgb,
                    white,
                    lut,
                    max_density: *max_density,
                    offset: *offset,
                };
                decomposer.decompose(width, height, &source)
            }
            Densities::Computed(v) => decomposer.decompose(width, height, v),
        }
    }

    /// The unmasked densities of the pixels in a region (row-major order).
    pub fn sample(&self, region: &Region) -> Vec<[f32; 3]> {
        region
            .indices()
            .map(|i| self.density(i))
            .filter(|d| d.iter().all(|x| x.is_finite()))
            .collect()
    }
}

/// Computes the densities of `image` under `radiometry`, checking that the
/// references match the image and are usable.
pub fn densities<'a>(
    image: &'a RgbImage,
    radiometry: &'a Radiometry,
) -> Result<Densities<'a>, CaptureError> {
    if let Some(dark) = &radiometry.dark {
        check_same_size(image, dark, "the dark frame")?;
    }
    if let WhiteReference::Image(white) = &radiometry.white {
        check_same_size(image, white, "the white reference")?;
    }
    let saturation_code = (radiometry.saturation.clamp(0.0, 1.0) * 65535.0).round() as u16;
    match (&image.samples, &radiometry.white, &radiometry.dark) {
        (Samples::U16 { data, .. }, WhiteReference::Level(white), None) => {
            check_white_level(white)?;
            let luts = Box::new([0, 1, 2].map(|c| {
                DensityLut::new(
                    radiometry.transfer,
                    white[c] / radiometry.white_reflectance,
                    saturation_code,
                    radiometry.eps,
                )
            }));
            Ok(Densities::Lookup { rgb: data, luts })
        }
        (Samples::U16 { data, .. }, WhiteReference::Image(white), None) => {
            check_white_image(white, radiometry)?;
            let Samples::U16 {
                data: white_codes, ..
            } = &white.samples
            else {
                return computed(image, radiometry).map(Densities::Computed);
            };
            // Absolute densities of both; their difference is the density
            // relative to white. Codes at or below eps of full scale carry no
            // signal in either image.
            let lut = Box::new(DensityLut::new(
                radiometry.transfer,
                1.0,
                saturation_code,
                radiometry.eps,
            ));
            Ok(Densities::FlatField {
                rgb: data,
                white: white_codes,
                lut,
                max_density: -radiometry.eps.ln(),
                offset: -radiometry.white_reflectance.ln(),
            })
        }
        _ => computed(image, radiometry).map(Densities::Computed),
    }
}

fn check_same_size(
    image: &RgbImage,
    other: &RgbImage,
    what: &'static str,
) -> Result<(), CaptureError> {
    if (other.width, other.height) != (image.width, image.height) {
        return Err(CaptureError::SizeMismatch {
            what,
            found_w: other.width,
            found_h: other.height,
            want_w: image.width,
            want_h: image.height,
        });
    }
    Ok(())
}

fn check_white_level(white: &[f32; 3]) -> Result<(), CaptureError> {
    if white
        .iter()
        .any(|w| !(w.is_finite() && *w > 0.0 && *w <= 1.0))
    {
        return Err(CaptureError::Reference(format!(
            "white level {white:?} is invalid: give each channel as a fraction of full scale, 0 < level <= 1"
        )));
    }
    Ok(())
}

/// Samples of a white reference that are saturated or not above the dark
/// frame, and the sum of its linear levels over all samples.
fn white_stats(w: &RgbImage, r: &Radiometry) -> (usize, f64) {
    let t = r.transfer;
    (0..w.pixel_count() * 3)
        .into_par_iter()
        .map(|i| {
            let raw = w.normalised(i);
            let d = r
                .dark
                .as_ref()
                .map_or(0.0, |d| t.to_linear(d.normalised(i)));
            let level = t.to_linear(raw) - d;
            (
                usize::from(raw >= r.saturation || level <= 0.0),
                level as f64,
            )
        })
        .reduce(|| (0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1))
}

/// [`white_stats`] of 16-bit codes without a dark frame: the level and the
/// verdict of each code are looked up (the same arithmetic, 65536 times
/// instead of once per sample).
fn white_stats_u16(codes: &[u16], r: &Radiometry) -> (usize, f64) {
    let levels: Vec<f32> = (0..=u16::MAX)
        .map(|c| r.transfer.to_linear(c as f32 / 65535.0))
        .collect();
    let bad: Vec<bool> = (0..=u16::MAX)
        .map(|c| c as f32 / 65535.0 >= r.saturation || levels[c as usize] <= 0.0)
        .collect();
    codes
        .par_chunks(1 << 16)
        .map(|chunk| {
            let mut count = 0usize;
            // Four partial sums: the additions need not wait for each other.
            let mut sums = [0.0f64; 4];
            for quad in chunk.chunks(4) {
                for (s, &c) in sums.iter_mut().zip(quad) {
                    count += usize::from(bad[c as usize]);
                    *s += levels[c as usize] as f64;
                }
            }
            (count, sums.iter().sum::<f64>())
        })
        .reduce(|| (0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1))
}

/// The general path: linear values, dark subtraction, division by the white
/// reference and `ln`, per pixel and channel.
fn computed(image: &RgbImage, r: &Radiometry) -> Result<Vec<[f32; 3]>, CaptureError> {
    let t = r.transfer;
    let sat = r.saturation;
    let linear = |img: &RgbImage, i: usize| t.to_linear(img.normalised(i));
    let dark = |i: usize| r.dark.as_ref().map_or(0.0, |d| linear(d, i));
    if let WhiteReference::Image(w) = &r.white {
        check_white_image(w, r)?;
    }
    let white = |i: usize| -> Option<f32> {
        match &r.white {
            WhiteReference::Level(level) => Some(level[i % 3]),
            WhiteReference::Image(w) if w.normalised(i) >= sat => None,
            WhiteReference::Image(w) => Some(linear(w, i)),
        }
    };
    if let WhiteReference::Level(level) = &r.white {
        check_white_level(level)?;
    }
    Ok((0..image.pixel_count())
        .into_par_iter()
        .map(|p| {
            [0, 1, 2].map(|c| {
                let i = 3 * p + c;
                if image.normalised(i) >= sat {
                    return f32::NAN;
                }
                let d = dark(i);
                let v = match white(i) {
                    Some(w) if w - d > 0.0 => {
                        r.white_reflectance * (linear(image, i) - d) / (w - d)
                    }
                    _ => return f32::NAN,
                };
                optical_density(v, r.eps).unwrap_or(f32::NAN)
            })
        })
        .collect())
}

/// Linear light relative to white of every sample of `image`, NaN where
/// masked: what `exp(-density)` of [`densities`] is, computed directly (a
/// table lookup and a division per sample instead of a logarithm and an
/// exponential): `v = white_reflectance · (I − D) / (W − D)` from the
/// transfer-decoded image `I`, dark frame `D` and white `W`; NaN where the
/// image or the white is saturated, where `W ≤ D`, and where `v ≤ eps`, as
/// [`densities`] masks them.
pub fn linear_light(image: &RgbImage, r: &Radiometry) -> Result<Vec<[f32; 3]>, CaptureError> {
    if let Some(dark) = &r.dark {
        check_same_size(image, dark, "the dark frame")?;
    }
    match &r.white {
        WhiteReference::Image(w) => {
            check_same_size(image, w, "the white reference")?;
            check_white_image(w, r)?;
        }
        WhiteReference::Level(level) => check_white_level(level)?,
    }
    // Per 16-bit code: the decoded level and whether it is saturated, with
    // the same arithmetic as `RgbImage::normalised` and `Transfer::to_linear`.
    let table: Vec<(f32, bool)> = (0..=u16::MAX)
        .map(|c| {
            let x = c as f32 / 65535.0;
            (r.transfer.to_linear(x), x >= r.saturation)
        })
        .collect();
    if let (Samples::U16 { data, .. }, WhiteReference::Image(w)) = (&image.samples, &r.white)
        && let Samples::U16 { data: white, .. } = &w.samples
    {
        let dark = match r.dark.as_ref().map(|d| &d.samples) {
            None => Some(None),
            Some(Samples::U16 { data, .. }) => Some(Some(data.as_slice())),
            Some(Samples::F32(_)) => None,
        };
        if let Some(dark) = dark {
            return Ok(linear_light_u16(data, white, dark, &table, r));
        }
    }
    let sample = |img: &RgbImage, i: usize| -> (f32, bool) {
        match &img.samples {
            Samples::U16 { data, .. } => table[data[i] as usize],
            Samples::F32(data) => (r.transfer.to_linear(data[i]), data[i] >= r.saturation),
        }
    };
    let dark = |i: usize| r.dark.as_ref().map_or(0.0, |d| sample(d, i).0);
    let white = |i: usize| -> Option<f32> {
        match &r.white {
            WhiteReference::Level(level) => Some(level[i % 3]),
            WhiteReference::Image(w) => match sample(w, i) {
                (_, true) => None,
                (v, false) => Some(v),
            },
        }
    };
    Ok((0..image.pixel_count())
        .into_par_iter()
        .map(|p| {
            [0, 1, 2].map(|c| {
                let i = 3 * p + c;
                let (level, saturated) = sample(image, i);
                flat_field(level, saturated, white(i), dark(i), r)
            })
        })
        .collect())
}

fn check_white_image(w: &RgbImage, r: &Radiometry) -> Result<(), CaptureError> {
    let n = w.pixel_count() * 3;
    let (bad, sum) = match (&w.samples, &r.dark) {
        (Samples::U16 { data, .. }, None) => white_stats_u16(data, r),
        _ => white_stats(w, r),
    };
    let bad_fraction = bad as f64 / n.max(1) as f64;
    if bad_fraction > MAX_BAD_WHITE_FRACTION {
        return Err(CaptureError::Reference(format!(
            "the white reference is saturated (or no brighter than the dark frame) in {:.1} % of its samples: retake it with less exposure",
            100.0 * bad_fraction
        )));
    }
    let mean = sum / n.max(1) as f64;
    if mean < MIN_WHITE_LEVEL {
        return Err(CaptureError::Reference(format!(
            "the white reference is too dark (mean {:.2} % of full scale, need at least {:.0} %): retake it with more exposure, or check that it is the right file",
            100.0 * mean,
            100.0 * MIN_WHITE_LEVEL
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn image(width: usize, height: usize, data: Vec<u16>) -> RgbImage {
        RgbImage {
            width,
            height,
            samples: Samples::U16 {
                data,
                file_bits: 16,
            },
        }
    }

    /// The block loops give what a per-pixel solve gives, bit for bit (NaN
    /// for NaN), across block and chunk boundaries, on every path.
    #[test]
    fn block_decomposition_equals_the_per_pixel_solve() {
        let (w, h) = (211, 160); // 33760 px: a partial chunk and partial blocks
        let codes = |seed: u32| -> Vec<u16> {
            let mut s = seed;
            (0..w * h * 3)
                .map(|i| {
                    s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                    match i % 997 {
                        0 => 65535, // saturated
                        1 => 0,     // below eps
                        _ => 2000 + (s >> 16) as u16 % 60000,
                    }
                })
                .collect()
        };
        let img = image(w, h, codes(1));
        let white_codes: Vec<u16> = codes(2).iter().map(|c| c / 4 + 45000).collect();
        let decomposer = Decomposer::new(&crate::pigment::basis::tests::reference_basis());
        let mut lookup = Radiometry::new(Transfer::Srgb);
        lookup.white = WhiteReference::Level([0.9, 0.8, 0.7]);
        let mut flat = Radiometry::new(Transfer::Linear);
        flat.white = WhiteReference::Image(image(w, h, white_codes));
        let mut dark = flat.clone();
        dark.dark = Some(image(w, h, vec![300; w * h * 3]));
        for (name, r) in [("lookup", lookup), ("flat field", flat), ("computed", dark)] {
            let dens = densities(&img, &r).unwrap();
            let maps = dens.decompose(&decomposer, w, h);
            for i in 0..w * h {
                let want = decomposer.concentrations(dens.density(i));
                let got = [maps.melanin[i], maps.hemoglobin[i], maps.shading[i]];
                for c in 0..3 {
                    assert_eq!(
                        got[c].to_bits(),
                        want[c].to_bits(),
                        "{name}: pixel {i} channel {c}"
                    );
                }
            }
            assert!(
                maps.masked_count() > 0,
                "{name}: the test has masked pixels"
            );
        }
    }

    /// The direct flat field is `exp(-density)` on every path, masked where
    /// the densities are.
    /// Over several bands of rows, the separable running sums equal the
    /// direct mean over each clamped box.
    #[test]
    fn the_box_filter_is_the_mean_over_each_clamped_box() {
        let (w, h, r) = (9usize, 150usize, 2usize);
        let value = |i: usize| ((i * 7919) % 1009) as f32 / 1009.0;
        let out = box_filter_rgb(w, h, r, |x, y, c| value((y * w + x) * 3 + c));
        let clamp = |k: isize, n: usize| k.clamp(0, n as isize - 1) as usize;
        for y in 0..h {
            for x in 0..w {
                for c in 0..3 {
                    let mut sum = 0.0f64;
                    for dy in -(r as isize)..=r as isize {
                        for dx in -(r as isize)..=r as isize {
                            let (u, v) = (clamp(x as isize + dx, w), clamp(y as isize + dy, h));
                            sum += value((v * w + u) * 3 + c) as f64;
                        }
                    }
                    let direct = sum / ((2 * r + 1) * (2 * r + 1)) as f64;
                    let got = out[(y * w + x) * 3 + c] as f64;
                    assert!(
                        (got - direct).abs() < 1e-5,
                        "({x}, {y}, {c}): {got} vs {direct}"
                    );
                }
            }
        }
    }

    #[test]
    fn linear_light_is_the_light_of_the_densities() {
        let (w, h) = (61, 40);
        let codes: Vec<u16> = (0..w * h * 3)
            .map(|i| match i % 499 {
                0 => 65535,
                1 => 0,
                _ => 1500 + (i * 7919 % 62000) as u16,
            })
            .collect();
        let img = image(w, h, codes.clone());
        let mut level = Radiometry::new(Transfer::Srgb);
        level.white = WhiteReference::Level([0.9, 0.8, 0.7]);
        let mut flat = Radiometry::new(Transfer::Linear);
        flat.white =
            WhiteReference::Image(image(w, h, codes.iter().map(|c| c / 5 + 50000).collect()));
        flat.white_reflectance = 0.99;
        let mut dark = flat.clone();
        dark.dark = Some(image(w, h, vec![400; w * h * 3]));
        let float = RgbImage {
            width: w,
            height: h,
            samples: Samples::F32(codes.iter().map(|&c| c as f32 / 65535.0).collect()),
        };
        for (name, img, r) in [
            ("level", &img, &level),
            ("flat field", &img, &flat),
            ("dark frame", &img, &dark),
            ("float image", &float, &dark),
        ] {
            let light = linear_light(img, r).unwrap();
            let dens = densities(img, r).unwrap();
            let mut masked = 0;
            for (i, v) in light.iter().enumerate() {
                let want = dens.density(i).map(|d| (-d).exp());
                for c in 0..3 {
                    assert_eq!(v[c].is_nan(), want[c].is_nan(), "{name}: {i}/{c}");
                    if v[c].is_nan() {
                        masked += 1;
                    } else {
                        assert!(
                            (v[c] / want[c] - 1.0).abs() < 2e-6,
                            "{name}: {} vs {}",
                            v[c],
                            want[c]
                        );
                    }
                }
            }
            assert!(masked > 0, "{name}: the test has masked samples");
        }
    }

    #[test]
    fn lookup_and_computed_paths_agree() {
        let data: Vec<u16> = (0..300).map(|i| (i * 217 % 65000) as u16).collect();
        let img = image(10, 10, data);
        let mut r = Radiometry::new(Transfer::Srgb);
        r.white = WhiteReference::Level([0.9, 0.8, 0.7]);
        let fast = densities(&img, &r).unwrap();
        assert!(matches!(fast, Densities::Lookup { .. }));
        let slow = computed(&img, &r).unwrap();
        for (i, s) in slow.iter().enumerate() {
            let f = fast.density(i);
            for c in 0..3 {
                assert!(f[c].is_nan() == s[c].is_nan(), "{i} {c}");
                if s[c].is_finite() {
                    assert!((f[c] - s[c]).abs() < 1e-5, "{i} {c}: {} vs {}", f[c], s[c]);
                }
            }
        }
    }

    #[test]
    fn flat_field_lookup_agrees_with_the_computed_path() {
        let img = image(
            10,
            10,
            (0..300).map(|i| (i * 211 % 60000) as u16 + 3).collect(),
        );
        let white = image(
            10,
            10,
            (0..300).map(|i| 50000 + (i * 37 % 9000) as u16).collect(),
        );
        let mut r = Radiometry::new(Transfer::Srgb);
        r.white = WhiteReference::Image(white);
        let fast = densities(&img, &r).unwrap();
        assert!(matches!(fast, Densities::FlatField { .. }));
        let slow = computed(&img, &r).unwrap();
        for (i, s) in slow.iter().enumerate() {
            let f = fast.density(i);
            for c in 0..3 {
                assert_eq!(
                    f[c].is_nan(),
                    s[c].is_nan(),
                    "{i} {c}: {} vs {}",
                    f[c],
                    s[c]
                );
                if s[c].is_finite() {
                    assert!((f[c] - s[c]).abs() < 1e-4, "{i} {c}: {} vs {}", f[c], s[c]);
                }
            }
        }
    }

    #[test]
    fn white_reflectance_and_smoothing() {
        let img = image(4, 4, vec![20000; 48]);
        let mut r = Radiometry::new(Transfer::Linear);
        r.white = WhiteReference::Image(image(4, 4, vec![40000; 48]));
        let d1 = densities(&img, &r).unwrap().density(5)[1];
        r.white_reflectance = 0.5;
        let d2 = densities(&img, &r).unwrap().density(5)[1];
        assert!((d2 - d1 - 2f32.ln()).abs() < 1e-5, "{d1} {d2}");
        // A box filter keeps a constant image and flattens a spike.
        let mut data = vec![30000u16; 7 * 7 * 3];
        data[(3 * 7 + 3) * 3] = 30000 + 49 * 100;
        let smooth = box_filter(&image(7, 7, data), 3);
        let Samples::U16 { data: out, .. } = smooth.samples else {
            panic!()
        };
        assert_eq!(out[1], 30000);
        assert!(
            (out[(3 * 7 + 3) * 3] as i32 - 30100).abs() <= 1,
            "{}",
            out[(3 * 7 + 3) * 3]
        );
    }

    #[test]
    fn flat_field_divides_by_white_after_dark() {
        // I = 0.3, W = 0.6, D = 0.1 of full scale: v = 0.2 / 0.5 = 0.4.
        let code = |x: f32| (x * 65535.0).round() as u16;
        let mut r = Radiometry::new(Transfer::Linear);
        r.white = WhiteReference::Image(image(2, 1, vec![code(0.6); 6]));
        r.dark = Some(image(2, 1, vec![code(0.1); 6]));
        let img = image(
            2,
            1,
            vec![
                code(0.3),
                code(0.3),
                code(0.3),
                65535,
                code(0.05),
                code(0.3),
            ],
        );
        let d = densities(&img, &r).unwrap();
        let want = -(0.4f32.ln());
        assert!((d.density(0)[0] - want).abs() < 1e-4);
        assert!(d.density(1)[0].is_nan(), "saturated pixel must be masked");
        assert!(
            d.density(1)[1].is_nan(),
            "darker than the dark frame must be masked"
        );
    }

    #[test]
    fn refuses_mismatched_or_unusable_references() {
        let img = image(2, 2, vec![1000; 12]);
        let mut r = Radiometry::new(Transfer::Linear);
        r.white = WhiteReference::Image(image(3, 2, vec![30000; 18]));
        assert!(matches!(
            densities(&img, &r),
            Err(CaptureError::SizeMismatch { .. })
        ));
        r.white = WhiteReference::Image(image(2, 2, vec![65535; 12]));
        assert!(
            matches!(densities(&img, &r), Err(CaptureError::Reference(m)) if m.contains("saturated"))
        );
        r.white = WhiteReference::Image(image(2, 2, vec![100; 12]));
        assert!(
            matches!(densities(&img, &r), Err(CaptureError::Reference(m)) if m.contains("too dark"))
        );
        r.white = WhiteReference::Level([1.5, 1.0, 1.0]);
        assert!(densities(&img, &r).is_err());
    }
}
