//! Closed-loop comparison of two sets of pigment maps: the maps of a skin
//! photo and the maps separated from a photo of its printed mockup.

use serde::{Deserialize, Serialize};

use super::PigmentMaps;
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
}

/// Agreement of both pigments.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClosedLoop {
    pub melanin: MapAgreement,
    pub hemoglobin: MapAgreement,
    /// Original pixels compared (unmasked in both).
    pub pixels: usize,
}

/// Bilinear sample of a map at `(x, y)` (pixel centres at integers); `None`
/// outside the map or where a neighbour is masked.
fn sample(map: &[f32], w: usize, h: usize, x: f64, y: f64) -> Option<f64> {
    if !(x >= 0.0 && y >= 0.0 && x <= (w - 1) as f64 && y <= (h - 1) as f64) {
        return None;
    }
    let (x0, y0) = (x.floor() as usize, y.floor() as usize);
    let (x1, y1) = ((x0 + 1).min(w - 1), (y0 + 1).min(h - 1));
    let (fx, fy) = (x - x0 as f64, y - y0 as f64);
    let v = [
        map[y0 * w + x0],
        map[y0 * w + x1],
        map[y1 * w + x0],
        map[y1 * w + x1],
    ]
    .map(f64::from);
    if v.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let top = v[0] + (v[1] - v[0]) * fx;
    let bottom = v[2] + (v[3] - v[2]) * fx;
    Some(top + (bottom - top) * fy)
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
    }
}

/// Compares `original` with `mockup`, where `to_mockup(x, y)` maps an
/// original pixel centre to mockup-map pixel coordinates.
pub fn compare_maps(
    original: &PigmentMaps,
    mockup: &PigmentMaps,
    to_mockup: impl Fn(f64, f64) -> [f64; 2],
) -> Option<ClosedLoop> {
    let mut pairs: [(Vec<f32>, Vec<f32>); 2] = Default::default();
    for y in 0..original.height {
        for x in 0..original.width {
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
    (pixels >= 2).then(|| ClosedLoop {
        melanin: agreement(&pairs[0].0, &pairs[0].1),
        hemoglobin: agreement(&pairs[1].0, &pairs[1].1),
        pixels,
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
        let r = compare_maps(&orig, &mock, |x, y| [2.0 * x + 0.5, 2.0 * y + 0.5]).unwrap();
        assert!(r.pixels >= 180);
        assert!((r.melanin.mean_difference - 0.05).abs() < 1e-4, "{r:?}");
        assert!(r.melanin.correlation > 0.999 && r.hemoglobin.correlation > 0.999);
        assert!(r.hemoglobin.rmse_percent_of_range < 1.0, "{r:?}");
    }
}
