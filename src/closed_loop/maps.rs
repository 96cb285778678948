//! Closed-loop comparison of two sets of pigment maps (the maps of a skin
//! photo and the maps separated from a photo of its printed mockup) and of
//! their appearance (S-CIELAB CIEDE2000, see [`super::appearance`]).

use serde::{Deserialize, Serialize};

use super::regions::RegionColour;
use crate::pigment::PigmentMaps;
use crate::stats::{pearson, percentile};

/// Agreement of one pigment's maps.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MapAgreement {
    /// RMSE of mockup − original as a percentage of the original's range
    /// (its 99th minus its 1st percentile).
    pub rmse_percent_of_range: f64,
    /// Mean of mockup − original, density units.
    pub mean_difference: f64,
    /// Pearson correlation over the compared pixels.
    pub correlation: f64,
    /// RMSE of mockup − original within each decile of the original's
    /// values (lowest first), as a percentage of the original's range:
    /// where along the pigment's scale the print misses (`null` for a
    /// decile without pixels). Empty in files before schema 1.2.0.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub decile_rmse_percent: Vec<Option<f64>>,
}

/// Agreement of both pigments.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MapComparison {
    pub melanin: MapAgreement,
    pub hemoglobin: MapAgreement,
    /// Original pixels compared (unmasked in both, outside the rim).
    pub pixels: usize,
    /// Width of the rim left out along each edge of the original, pixels:
    /// where the print's averaging box reaches past the printed image (and
    /// would mix in what surrounds it). Absent in files before schema 1.2.0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rim_px: Option<usize>,
}

/// CIEDE2000 between an original's and a mockup's appearance (mean, p95,
/// max over `pixels` interior pixels).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AppearanceDifference {
    pub mean: f64,
    pub p95: f64,
    pub max: f64,
    pub pixels: usize,
    /// How the difference was computed (absent in files of schema 1.0.0:
    /// per-pixel ΔE00 after a box average, the reference with its shading).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub method: Option<String>,
    /// The viewing distance the S-CIELAB filter was made for, mm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub viewing_distance_mm: Option<f64>,
    /// Area-mean colours of the original and the print in a grid of
    /// regions of the interior (absent in files of comparison schema
    /// 1.0.0 and closed-loop schema 1.2.0 and before).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub regions: Vec<RegionColour>,
}

/// One printed mockup against the original: pigment maps and appearance.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MockupComparison {
    pub maps: MapComparison,
    /// `None` when no pixel of the mockup overlaps the original unmasked.
    pub appearance: Option<AppearanceDifference>,
    /// What a perfect calibration of the job's design would reach
    /// (`super::gamut_floor`): absent for a job that carries no measured
    /// chart colours, a comparison with a second photo, and files before
    /// comparison schema 1.4.0 / closed-loop schema 1.5.0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamut_floor: Option<super::gamut_floor::GamutFloor>,
}

impl MapAgreement {
    /// RMSE non-negative, mean finite, correlation in -1..1.
    fn check(&self) -> Result<(), String> {
        let r = self.rmse_percent_of_range;
        if !(r.is_finite() && r >= 0.0) {
            return Err(format!("rmse_percent_of_range is {r}, expected >= 0"));
        }
        if self
            .decile_rmse_percent
            .iter()
            .flatten()
            .any(|d| d.is_nan() || *d < 0.0)
        {
            return Err("decile_rmse_percent holds a negative RMSE".into());
        }
        if !self.mean_difference.is_finite() {
            return Err("mean_difference is not finite".into());
        }
        let c = self.correlation;
        if !(-1.0..=1.0).contains(&c) {
            return Err(format!("correlation is {c}, expected -1..1"));
        }
        Ok(())
    }
}

impl MockupComparison {
    /// The figures' ranges (see [`MapAgreement`]; ΔE00 `0 <= mean, p95 <= max`).
    pub fn check(&self) -> Result<(), String> {
        self.maps
            .melanin
            .check()
            .map_err(|m| format!("maps.melanin.{m}"))?;
        self.maps
            .hemoglobin
            .check()
            .map_err(|m| format!("maps.hemoglobin.{m}"))?;
        if let Some(f) = &self.gamut_floor {
            f.check()?;
        }
        if let Some(a) = &self.appearance {
            let ordered = a.mean >= 0.0 && a.p95 >= 0.0 && a.mean <= a.max && a.p95 <= a.max;
            if !(a.max.is_finite() && ordered) {
                return Err(format!(
                    "appearance ΔE00 mean {}, p95 {}, max {}: expected 0 <= mean, p95 <= max",
                    a.mean, a.p95, a.max
                ));
            }
            if let Some(d) = a.viewing_distance_mm
                && !(d.is_finite() && d > 0.0)
            {
                return Err(format!(
                    "appearance viewing_distance_mm {d}: expected a distance > 0"
                ));
            }
            if let Some(r) = a
                .regions
                .iter()
                .find(|r| !(r.delta_e00.is_finite() && r.delta_e00 >= 0.0))
            {
                return Err(format!(
                    "appearance region {} ΔE00 {}: expected a finite value >= 0",
                    r.label, r.delta_e00
                ));
            }
        }
        Ok(())
    }
}

/// Bilinear sample of a map at `(x, y)` (pixel centres at integers); `None`
/// outside the map or where a neighbour is masked.
fn sample(map: &[f32], w: usize, h: usize, x: f64, y: f64) -> Option<f64> {
    sample_with(w, h, |i| map[i], x, y)
}

/// [`sample`] over any indexed image.
pub(super) fn sample_with(
    w: usize,
    h: usize,
    at: impl Fn(usize) -> f32,
    x: f64,
    y: f64,
) -> Option<f64> {
    sample_n(w, h, |i| [at(i)], x, y).map(|[v]| v)
}

/// Bilinear sample of the `N` values of an indexed `w × h` image at
/// `(x, y)` (pixel centres at integers); `None` outside it or where a
/// neighbour has a value that is not finite.
pub(super) fn sample_n<const N: usize>(
    w: usize,
    h: usize,
    at: impl Fn(usize) -> [f32; N],
    x: f64,
    y: f64,
) -> Option<[f64; N]> {
    if !(x >= 0.0 && y >= 0.0 && x <= (w - 1) as f64 && y <= (h - 1) as f64) {
        return None;
    }
    let (x0, y0) = (x.floor() as usize, y.floor() as usize);
    let (x1, y1) = ((x0 + 1).min(w - 1), (y0 + 1).min(h - 1));
    let (fx, fy) = (x - x0 as f64, y - y0 as f64);
    let v = [y0 * w + x0, y0 * w + x1, y1 * w + x0, y1 * w + x1].map(&at);
    if v.iter().flatten().any(|v| !v.is_finite()) {
        return None;
    }
    Some(std::array::from_fn(|k| {
        let c = v.map(|p| f64::from(p[k]));
        let top = c[0] + (c[1] - c[0]) * fx;
        let bottom = c[2] + (c[3] - c[2]) * fx;
        top + (bottom - top) * fy
    }))
}

fn agreement(original: &[f32], mockup: &[f32]) -> MapAgreement {
    let range = match (percentile(original, 99.0), percentile(original, 1.0)) {
        (Some(hi), Some(lo)) if hi > lo => hi - lo,
        _ => f64::NAN,
    };
    let n = original.len().max(1) as f64;
    let diff: Vec<f64> = original
        .iter()
        .zip(mockup)
        .map(|(a, b)| (b - a) as f64)
        .collect();
    let rmse = (diff.iter().map(|d| d * d).sum::<f64>() / n).sqrt();
    MapAgreement {
        rmse_percent_of_range: 100.0 * rmse / range,
        mean_difference: diff.iter().sum::<f64>() / n,
        correlation: pearson(original, mockup).unwrap_or(f64::NAN),
        decile_rmse_percent: decile_rmse(original, &diff)
            .into_iter()
            .map(|r| r.map(|r| 100.0 * r / range).filter(|r| r.is_finite()))
            .collect(),
    }
}

/// RMSE of `diff` within each decile of `original` (ten bins split at its
/// 10th…90th percentiles, lowest first; `None` for a bin without pixels).
fn decile_rmse(original: &[f32], diff: &[f64]) -> Vec<Option<f64>> {
    let edges: Vec<f64> = (1..10)
        .map(|k| percentile(original, 10.0 * k as f64).unwrap_or(f64::NAN))
        .collect();
    let mut sums = [(0.0f64, 0usize); 10];
    for (&o, d) in original.iter().zip(diff) {
        let bin = edges.partition_point(|&e| e <= o as f64);
        sums[bin].0 += d * d;
        sums[bin].1 += 1;
    }
    sums.iter()
        .map(|&(s, n)| (n > 0).then(|| (s / n as f64).sqrt()))
        .collect()
}

/// Compares `original` with `mockup` over the original's pixels at least
/// `rim` pixels in from its edges, where `to_mockup(x, y)` maps an original
/// pixel centre to mockup-map pixel coordinates.
pub fn compare_maps(
    original: &PigmentMaps,
    mockup: &PigmentMaps,
    rim: usize,
    to_mockup: impl Fn(f64, f64) -> [f64; 2],
) -> Option<MapComparison> {
    let mut pairs: [(Vec<f32>, Vec<f32>); 2] = Default::default();
    let (w, h) = (original.width, original.height);
    for y in rim..h.saturating_sub(rim) {
        for x in rim..w.saturating_sub(rim) {
            let i = y * original.width + x;
            let (om, oh) = (original.melanin[i], original.hemoglobin[i]);
            if !(om.is_finite() && oh.is_finite()) {
                continue;
            }
            let [mx, my] = to_mockup(x as f64, y as f64);
            let at = |m: &[f32]| sample(m, mockup.width, mockup.height, mx, my);
            if let (Some(mm), Some(mh)) = (at(&mockup.melanin), at(&mockup.hemoglobin)) {
                pairs[0].0.push(om);
                pairs[0].1.push(mm as f32);
                pairs[1].0.push(oh);
                pairs[1].1.push(mh as f32);
            }
        }
    }
    let pixels = pairs[0].0.len();
    (pixels >= 2).then(|| MapComparison {
        melanin: agreement(&pairs[0].0, &pairs[0].1),
        hemoglobin: agreement(&pairs[1].0, &pairs[1].1),
        pixels,
        rim_px: Some(rim),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn maps(w: usize, h: usize, f: impl Fn(usize, usize) -> (f32, f32)) -> PigmentMaps {
        let (mut m, mut c) = (Vec::new(), Vec::new());
        for y in 0..h {
            for x in 0..w {
                let (a, b) = f(x, y);
                m.push(a);
                c.push(b);
            }
        }
        PigmentMaps {
            width: w,
            height: h,
            melanin: m,
            hemoglobin: c,
            shading: vec![0.0; w * h],
        }
    }

    #[test]
    fn identical_maps_at_double_scale_agree_and_offsets_show() {
        let orig = maps(20, 10, |x, y| (x as f32 * 0.1, y as f32 * 0.05));
        // The mockup photographed at twice the scale, melanin 0.05 too high.
        let mock = maps(40, 20, |x, y| {
            (x as f32 * 0.05 + 0.025, y as f32 * 0.025 - 0.0125)
        });
        let r = compare_maps(&orig, &mock, 0, |x, y| [2.0 * x + 0.5, 2.0 * y + 0.5]).unwrap();
        assert!(r.pixels >= 180);
        let inner = compare_maps(&orig, &mock, 2, |x, y| [2.0 * x + 0.5, 2.0 * y + 0.5]).unwrap();
        assert_eq!(inner.pixels, 16 * 6);
        assert_eq!(inner.rim_px, Some(2));
        assert!((r.melanin.mean_difference - 0.05).abs() < 1e-4, "{r:?}");
        assert!(r.melanin.correlation > 0.999 && r.hemoglobin.correlation > 0.999);
        assert!(r.hemoglobin.rmse_percent_of_range < 1.0, "{r:?}");
    }
}
