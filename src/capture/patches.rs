//! Reading the patches of a registered chart photo: robust statistics of
//! each patch's inner window, per-patch pigment separation, and quality flags.

use nalgebra::Vector3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::homography::PlaneHomography;
use crate::chart::manifest::ManifestPatch;
use crate::pigment::{Decomposer, DensitySource, PigmentBasis};
use crate::stats::median_of_sorted;

/// Tuning of [`read_patches`].
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ReadOptions {
    /// Side of the sampled window as a fraction of the patch side (default 0.6).
    pub window: f64,
    /// Share trimmed from each end for the trimmed mean (default 0.1).
    pub trim: f64,
    /// `nonuniform` when a patch's relative spread exceeds this many times the
    /// median relative spread of all patches (default 3). A share-of-stray-pixels
    /// rule was tried and dropped: where the camera resolves the halftone
    /// dots, a light patch's sparse dots are "strays" too. The stray share is
    /// still reported.
    pub spread_factor: f64,
    /// `clipped` when more than this share of the window's pixels is masked (default 0.02).
    pub clipped_share: f64,
    /// `dark` when the median of every channel is below this (relative to white, default 0.02).
    pub dark_level: f64,
    /// `outlier` when the patch is this many robust standard deviations from
    /// what its level-space neighbours predict (default 6).
    pub outlier_sigmas: f64,
    /// Which reading of the window becomes the patch's pigments (`melanin`,
    /// `hemoglobin`, `shading`). Files written before the choice existed
    /// read as [`PigmentEstimate::PerPixel`], what they did.
    #[serde(default = "PigmentEstimate::legacy")]
    pub pigments: PigmentEstimate,
}

/// How a patch's window becomes its pigment concentrations.
///
/// Light mixes linearly: a halftoned patch seen from afar (as the skin's
/// pixels are by the camera that photographs a mockup) has the colour of
/// its area-mean reflectance. Densities do not average that way: by
/// Jensen's inequality (−ln is convex) the mean of per-pixel densities
/// exceeds the density of the mean, so where the camera resolves the dots
/// the density-domain mean reads the patch darker than it looks. The
/// trimmed per-pixel mean errs the other way there: the dots are the dark
/// tail of the window's pixels and trimming drops them (measured on the
/// virtual lab, 0.04 mm pixels on 180 × 300 dpi dots, mean density over
/// R, G, B: density mean +0.030, trimmed −0.026 from the area mean's;
/// `tests/ingest_cli.rs`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum PigmentEstimate {
    /// Decompose the window's area-mean linear RGB (the light domain; the default).
    #[default]
    AreaMean,
    /// The trimmed mean ([`ReadOptions::trim`]) of every pixel's
    /// decomposition (density domain; robust to dust, biased light on
    /// resolved halftones). What ingest did before the light domain.
    PerPixel,
    /// The plain mean of every pixel's decomposition (density domain;
    /// biased dark on resolved halftones, by Jensen's inequality).
    DensityMean,
}

impl PigmentEstimate {
    /// What files without the field were read with.
    fn legacy() -> Self {
        PigmentEstimate::PerPixel
    }

    /// The name on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            PigmentEstimate::AreaMean => "area-mean",
            PigmentEstimate::PerPixel => "per-pixel",
            PigmentEstimate::DensityMean => "density-mean",
        }
    }
}

impl Default for ReadOptions {
    fn default() -> Self {
        Self {
            window: 0.6,
            trim: 0.1,
            spread_factor: 3.0,
            clipped_share: 0.02,
            dark_level: 0.02,
            outlier_sigmas: 6.0,
            pigments: PigmentEstimate::AreaMean,
        }
    }
}

/// Statistics of one channel over a window.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ChannelStats {
    /// Usable pixels.
    pub count: usize,
    /// Arithmetic mean.
    pub mean: f64,
    /// Median.
    pub median: f64,
    /// Mean after trimming [`ReadOptions::trim`] from each end (the default estimate).
    pub trimmed_mean: f64,
    /// Standard deviation.
    pub sd: f64,
    /// Median absolute deviation from the median (unscaled).
    pub mad: f64,
}

impl ChannelStats {
    /// Statistics of the finite values; all NaN when there are none.
    pub fn of(values: &mut [f64], trim: f64) -> Self {
        let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
        let n = v.len();
        if n == 0 {
            return Self {
                count: 0,
                mean: f64::NAN,
                median: f64::NAN,
                trimmed_mean: f64::NAN,
                sd: f64::NAN,
                mad: f64::NAN,
            };
        }
        v.sort_unstable_by(f64::total_cmp);
        let median = median_of_sorted(&v);
        let mean = v.iter().sum::<f64>() / n as f64;
        let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
        let cut = ((n as f64) * trim.clamp(0.0, 0.49)).floor() as usize;
        let kept = &v[cut..n - cut];
        let trimmed_mean = kept.iter().sum::<f64>() / kept.len() as f64;
        let mut dev: Vec<f64> = v.iter().map(|x| (x - median).abs()).collect();
        dev.sort_unstable_by(f64::total_cmp);
        Self {
            count: n,
            mean,
            median,
            trimmed_mean,
            sd,
            mad: median_of_sorted(&dev),
        }
    }
}

/// Quality flags of a patch.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct PatchFlags {
    /// Dust, a scratch or a streak: a compact region darker than the
    /// patch's own texture ([`super::dust`]), or a spread well above the
    /// typical patch's.
    pub nonuniform: bool,
    /// Too many saturated or masked pixels.
    pub clipped: bool,
    /// Every channel is very dark.
    pub dark: bool,
    /// Far from what its neighbours in level space predict.
    pub outlier: bool,
    /// The window is (partly) outside the photo.
    pub missing: bool,
}

impl PatchFlags {
    /// True when any flag is set.
    pub fn any(&self) -> bool {
        self.nonuniform || self.clipped || self.dark || self.outlier || self.missing
    }
}

/// What one patch measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PatchReading {
    /// Patch id of the manifest.
    pub id: usize,
    /// Window corners in photo pixels.
    pub window_px: [[f64; 2]; 4],
    /// Linear RGB relative to white, per channel.
    pub rgb: [ChannelStats; 3],
    /// Share of the window's pixels that were masked (saturated or too dark).
    pub clipped_share: f64,
    /// Largest relative robust spread (1.4826 MAD / median) over the channels.
    pub spread: f64,
    /// Largest share of stray pixels (over 5 robust sd from the median) over the channels.
    pub stray_share: f64,
    /// Melanin concentration `c_m` by [`ReadOptions::pigments`], density units.
    pub melanin: f64,
    /// Hemoglobin concentration `c_h`, density units.
    pub hemoglobin: f64,
    /// Shading `k`, density units.
    pub shading: f64,
    /// `c_m`, `c_h`, `k` of the window's area-mean linear RGB (light domain).
    pub area_mean_pigments: [f64; 3],
    /// `c_m`, `c_h`, `k` as the trimmed mean of every pixel's (density domain).
    pub per_pixel_pigments: [f64; 3],
    /// `c_m`, `c_h`, `k` as the plain mean of every pixel's (density domain).
    pub density_mean_pigments: [f64; 3],
    /// Melanin component colour `exp(-c_m s_m)` (linear RGB relative to white).
    pub melanin_rgb: [f64; 3],
    /// Hemoglobin component colour `exp(-c_h s_h)`.
    pub hemoglobin_rgb: [f64; 3],
    /// Quality flags.
    pub flags: PatchFlags,
}

/// Reads every patch: the inner window (mapped through `homography`) of each
/// patch, its RGB statistics, its pigments and its flags.
pub fn read_patches<S: DensitySource + ?Sized>(
    densities: &S,
    width: usize,
    height: usize,
    homography: &PlaneHomography,
    patches: &[ManifestPatch],
    basis: &PigmentBasis,
    options: &ReadOptions,
) -> Vec<PatchReading> {
    let decomposer = Decomposer::new(basis);
    let mut readings: Vec<PatchReading> = patches
        .par_iter()
        .map(|p| {
            read_one(
                densities,
                width,
                height,
                homography,
                p,
                basis,
                &decomposer,
                options,
            )
        })
        .collect();
    flag_outliers(&mut readings, patches, options.outlier_sigmas);
    flag_wide_spread(&mut readings, options.spread_factor);
    readings
}

/// Flags patches whose spread is well above the typical patch's (the
/// halftone texture and the sensor noise set what is typical).
fn flag_wide_spread(readings: &mut [PatchReading], factor: f64) {
    let mut spreads: Vec<f64> = readings
        .iter()
        .filter(|r| !r.flags.missing)
        .map(|r| r.spread)
        .collect();
    if spreads.is_empty() {
        return;
    }
    spreads.sort_unstable_by(f64::total_cmp);
    let typical = median_of_sorted(&spreads);
    for r in readings.iter_mut() {
        if r.spread > factor * typical {
            r.flags.nonuniform = true;
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn read_one<S: DensitySource + ?Sized>(
    densities: &S,
    width: usize,
    height: usize,
    homography: &PlaneHomography,
    p: &ManifestPatch,
    basis: &PigmentBasis,
    decomposer: &Decomposer,
    options: &ReadOptions,
) -> PatchReading {
    let inset = 0.5 * (1.0 - options.window.clamp(0.05, 1.0)) * p.size_mm;
    let (x0, y0, x1, y1) = (
        p.x_mm + inset,
        p.y_mm + inset,
        p.x_mm + p.size_mm - inset,
        p.y_mm + p.size_mm - inset,
    );
    let corners = [[x0, y0], [x1, y0], [x1, y1], [x0, y1]].map(|c| homography.apply(c));
    let inside_frame = corners
        .iter()
        .all(|c| c[0] >= 0.0 && c[1] >= 0.0 && c[0] < width as f64 && c[1] < height as f64);
    let (mut rgb, mut conc): ([Vec<f64>; 3], [Vec<f64>; 3]) = Default::default();
    let mut masked = 0usize;
    // The window's bounding box of luminance (NaN outside it), for the dust test.
    let mut window_lum: (Vec<f64>, usize, usize) = (Vec::new(), 0, 0);
    if inside_frame {
        let (bx0, bx1) = (
            corners.iter().map(|c| c[0]).fold(f64::MAX, f64::min),
            corners.iter().map(|c| c[0]).fold(0.0, f64::max),
        );
        let (by0, by1) = (
            corners.iter().map(|c| c[1]).fold(f64::MAX, f64::min),
            corners.iter().map(|c| c[1]).fold(0.0, f64::max),
        );
        let (xs, ys) = (
            bx0.floor() as usize..(bx1.ceil() as usize).min(width),
            by0.floor() as usize..(by1.ceil() as usize).min(height),
        );
        window_lum = (vec![f64::NAN; xs.len() * ys.len()], xs.len(), ys.len());
        for y in ys.clone() {
            for x in xs.clone() {
                if !inside_convex(&corners, [x as f64 + 0.5, y as f64 + 0.5]) {
                    continue;
                }
                let d = densities.density(y * width + x);
                if d.iter().any(|v| !v.is_finite()) {
                    masked += 1;
                    continue;
                }
                let linear = d.map(|v| (-v as f64).exp());
                window_lum.0[(y - ys.start) * xs.len() + (x - xs.start)] =
                    linear.iter().sum::<f64>() / 3.0;
                let c = decomposer.concentrations(d);
                for k in 0..3 {
                    rgb[k].push(linear[k]);
                    conc[k].push(c[k] as f64);
                }
            }
        }
    }
    let stats: [ChannelStats; 3] =
        std::array::from_fn(|k| ChannelStats::of(&mut rgb[k], options.trim));
    let stray_share = (0..3)
        .map(|k| {
            let limit = 5.0 * 1.4826 * stats[k].mad;
            let stray = rgb[k]
                .iter()
                .filter(|v| (*v - stats[k].median).abs() > limit)
                .count();
            stray as f64 / rgb[k].len().max(1) as f64
        })
        .fold(0.0, f64::max);
    let spread = stats
        .iter()
        .map(|s| 1.4826 * s.mad / s.median.abs().max(1e-6))
        .fold(0.0, f64::max);
    let pixel_stats = conc.map(|mut v| ChannelStats::of(&mut v, options.trim));
    let per_pixel = pixel_stats.map(|s| s.trimmed_mean);
    let density_mean = pixel_stats.map(|s| s.mean);
    let area_mean = area_mean_pigments(&stats, decomposer);
    let c = match options.pigments {
        PigmentEstimate::AreaMean => area_mean,
        PigmentEstimate::PerPixel => per_pixel,
        PigmentEstimate::DensityMean => density_mean,
    };
    let total = stats[0].count + masked;
    let clipped_share = if total > 0 {
        masked as f64 / total as f64
    } else {
        0.0
    };
    let component = |v: [f64; 3], conc: f64| (Vector3::from(v) * -conc).map(f64::exp).into();
    let flags = PatchFlags {
        missing: !inside_frame || stats[0].count == 0,
        clipped: clipped_share > options.clipped_share,
        dark: stats.iter().all(|s| s.median < options.dark_level),
        // Also set by `flag_wide_spread`, against all patches.
        nonuniform: super::dust::has_dust(&window_lum.0, window_lum.1, window_lum.2),
        outlier: false,
    };
    PatchReading {
        id: p.id,
        window_px: corners,
        rgb: stats,
        clipped_share,
        spread,
        stray_share,
        melanin: c[0],
        hemoglobin: c[1],
        shading: c[2],
        area_mean_pigments: area_mean,
        per_pixel_pigments: per_pixel,
        density_mean_pigments: density_mean,
        melanin_rgb: component(basis.melanin, c[0]),
        hemoglobin_rgb: component(basis.hemoglobin, c[1]),
        flags,
    }
}

/// The pigments of the window's area-mean linear RGB (NaN when a channel's
/// mean is not positive).
fn area_mean_pigments(stats: &[ChannelStats; 3], decomposer: &Decomposer) -> [f64; 3] {
    if stats.iter().any(|s| s.mean.is_nan() || s.mean <= 0.0) {
        return [f64::NAN; 3];
    }
    decomposer.concentrations_f64(stats.map(|s| -s.mean.ln()))
}

/// True when `p` is inside the convex quadrilateral `q` (either winding).
fn inside_convex(q: &[[f64; 2]; 4], p: [f64; 2]) -> bool {
    let mut sign = 0.0f64;
    for i in 0..4 {
        let (a, b) = (q[i], q[(i + 1) % 4]);
        let cross = (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]);
        if cross != 0.0 {
            if sign == 0.0 {
                sign = cross.signum();
            } else if cross.signum() != sign {
                return false;
            }
        }
    }
    true
}

/// Flags patches whose RGB is far from the mean of their neighbours in level
/// space (melanin index ± 1, hemoglobin index ± 1): the residual of each
/// channel, divided by a robust scale of all residuals (1.4826 MAD).
/// Neighbours already flagged by the patch's own checks (missing, clipped,
/// dark, dust) predict nothing: a speck of dust on one patch would
/// otherwise flag its clean neighbours too.
fn flag_outliers(readings: &mut [PatchReading], patches: &[ManifestPatch], sigmas: f64) {
    use std::collections::HashMap;
    let at: HashMap<(usize, usize), usize> = patches
        .iter()
        .enumerate()
        .map(|(i, p)| ((p.melanin_index, p.hemoglobin_index), i))
        .collect();
    let value = |i: usize, k: usize| readings[i].rgb[k].trimmed_mean;
    let residuals: Vec<[f64; 3]> = patches
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let (m, h) = (p.melanin_index as isize, p.hemoglobin_index as isize);
            let neighbours: Vec<usize> = [(m - 1, h), (m + 1, h), (m, h - 1), (m, h + 1)]
                .iter()
                .filter(|(a, b)| *a >= 0 && *b >= 0)
                .filter_map(|(a, b)| at.get(&(*a as usize, *b as usize)).copied())
                .filter(|&j| !readings[j].flags.any())
                .collect();
            std::array::from_fn(|k| {
                if neighbours.len() < 2 || readings[i].flags.missing {
                    return f64::NAN;
                }
                let predicted =
                    neighbours.iter().map(|&j| value(j, k)).sum::<f64>() / neighbours.len() as f64;
                value(i, k) - predicted
            })
        })
        .collect();
    for k in 0..3 {
        let mut r: Vec<f64> = residuals
            .iter()
            .map(|r| r[k])
            .filter(|v| v.is_finite())
            .collect();
        if r.len() < 8 {
            continue;
        }
        r.sort_unstable_by(f64::total_cmp);
        let med = median_of_sorted(&r);
        let mut dev: Vec<f64> = r.iter().map(|v| (v - med).abs()).collect();
        dev.sort_unstable_by(f64::total_cmp);
        let scale = 1.4826 * median_of_sorted(&dev);
        if scale <= 0.0 {
            continue;
        }
        for (reading, res) in readings.iter_mut().zip(&residuals) {
            if ((res[k] - med) / scale).abs() > sigmas {
                reading.flags.outlier = true;
            }
        }
    }
}

/// One patch merged over several photos of the same chart.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MergedReading {
    /// The merged reading: every statistic and pigment value is the median of
    /// that value over the photos used; flags are those of the photos used.
    pub reading: PatchReading,
    /// Photos whose reading of this patch was used (unflagged ones if any).
    pub photos_used: usize,
    /// Largest minus smallest trimmed mean over the photos used, per channel.
    pub disagreement: [f64; 3],
}

/// Merges the readings of several photos (each in manifest patch order).
/// Per patch, photos that did not flag it are used; when all flagged it, all are.
pub fn merge_readings(photos: &[Vec<PatchReading>]) -> Vec<MergedReading> {
    let n = photos.first().map_or(0, Vec::len);
    (0..n)
        .map(|i| {
            let all: Vec<&PatchReading> = photos.iter().map(|p| &p[i]).collect();
            let clean: Vec<&PatchReading> =
                all.iter().copied().filter(|r| !r.flags.any()).collect();
            let used = if clean.is_empty() { all } else { clean };
            let med = |f: &dyn Fn(&PatchReading) -> f64| {
                let mut v: Vec<f64> = used
                    .iter()
                    .map(|r| f(r))
                    .filter(|x| x.is_finite())
                    .collect();
                v.sort_unstable_by(f64::total_cmp);
                if v.is_empty() {
                    f64::NAN
                } else {
                    median_of_sorted(&v)
                }
            };
            let mut merged = used[0].clone();
            for k in 0..3 {
                merged.rgb[k] = ChannelStats {
                    count: used.iter().map(|r| r.rgb[k].count).sum(),
                    mean: med(&|r| r.rgb[k].mean),
                    median: med(&|r| r.rgb[k].median),
                    trimmed_mean: med(&|r| r.rgb[k].trimmed_mean),
                    sd: med(&|r| r.rgb[k].sd),
                    mad: med(&|r| r.rgb[k].mad),
                };
                merged.melanin_rgb[k] = med(&|r| r.melanin_rgb[k]);
                merged.hemoglobin_rgb[k] = med(&|r| r.hemoglobin_rgb[k]);
            }
            merged.melanin = med(&|r| r.melanin);
            merged.hemoglobin = med(&|r| r.hemoglobin);
            merged.shading = med(&|r| r.shading);
            for k in 0..3 {
                merged.area_mean_pigments[k] = med(&|r| r.area_mean_pigments[k]);
                merged.per_pixel_pigments[k] = med(&|r| r.per_pixel_pigments[k]);
                merged.density_mean_pigments[k] = med(&|r| r.density_mean_pigments[k]);
            }
            merged.clipped_share = med(&|r| r.clipped_share);
            merged.spread = med(&|r| r.spread);
            merged.stray_share = med(&|r| r.stray_share);
            let disagreement = std::array::from_fn(|k| {
                let v: Vec<f64> = used.iter().map(|r| r.rgb[k].trimmed_mean).collect();
                v.iter().copied().fold(f64::MIN, f64::max)
                    - v.iter().copied().fold(f64::MAX, f64::min)
            });
            MergedReading {
                reading: merged,
                photos_used: used.len(),
                disagreement,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn merging_prefers_clean_photos_and_takes_medians() {
        let reading = |v: f64, flagged: bool| PatchReading {
            id: 1,
            window_px: [[0.0; 2]; 4],
            rgb: [ChannelStats::of(&mut [v, v, v], 0.0); 3],
            clipped_share: 0.0,
            spread: 0.0,
            stray_share: 0.0,
            melanin: v,
            hemoglobin: v,
            shading: 0.0,
            area_mean_pigments: [v; 3],
            per_pixel_pigments: [v; 3],
            density_mean_pigments: [v; 3],
            melanin_rgb: [v; 3],
            hemoglobin_rgb: [v; 3],
            flags: PatchFlags {
                nonuniform: flagged,
                ..Default::default()
            },
        };
        let photos = vec![
            vec![reading(0.5, false)],
            vec![reading(0.9, true)],
            vec![reading(0.52, false)],
            vec![reading(0.54, false)],
        ];
        let m = &merge_readings(&photos)[0];
        assert_eq!(m.photos_used, 3);
        assert!((m.reading.rgb[0].trimmed_mean - 0.52).abs() < 1e-12);
        assert!((m.disagreement[0] - 0.04).abs() < 1e-12);
        assert!(!m.reading.flags.any());
    }

    #[test]
    fn robust_statistics_of_a_known_sample() {
        let mut v = vec![1.0, 2.0, 3.0, 4.0, 100.0, f64::NAN];
        let s = ChannelStats::of(&mut v, 0.2);
        assert_eq!(s.count, 5);
        assert_eq!(s.median, 3.0);
        assert_eq!(s.trimmed_mean, 3.0); // 2, 3, 4
        assert_eq!(s.mad, 1.0);
        assert!((s.mean - 22.0).abs() < 1e-12);
    }

    #[test]
    fn point_in_quad_either_winding() {
        let q = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]];
        assert!(inside_convex(&q, [5.0, 5.0]));
        assert!(!inside_convex(&q, [11.0, 5.0]));
        let r = [q[3], q[2], q[1], q[0]];
        assert!(inside_convex(&r, [5.0, 5.0]) && !inside_convex(&r, [-1.0, 5.0]));
    }
}
