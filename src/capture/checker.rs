//! Finding a ColorChecker Classic in a flat-fielded photo and reading its
//! 24 patches.
//!
//! The chart is found as the largest connected region darker than half the
//! photo's background (its black surround, with the darkest patches that
//! touch it), so it must lie on a lighter surface — a grey card or white
//! paper. The region's convex hull gives the four corners (the farthest
//! hull point from the centroid, the farthest from that, and the farthest
//! on either side of the line through both); a homography from the chart's
//! millimetres maps them. Of the four ways the chart can be turned, the one
//! whose patch colours correlate best with the reference is kept, so any
//! rotation and moderate perspective is found. Each patch is read as the
//! mean of the pixels in its central half (20 × 20 mm of 40 × 40 mm).
//!
//! Hand-written: no crate finds colour checkers; the image work is a
//! threshold, a flood fill and a convex hull.

use super::homography::PlaneHomography;
use crate::color::checker::{self, PATCH_MM, PATCHES};

/// Share of the patch side left out on each side of the read window.
const WINDOW_INSET: f64 = 0.25;
/// Most a patch window may hold of masked (saturated) pixels.
const MAX_MASKED_SHARE: f64 = 0.005;
/// Longest side of the working image used to find the chart, pixels.
const SEARCH_PX: usize = 1200;
/// Least correlation of the patches' RGB with the reference for a chart to count as found.
const MIN_CORRELATION: f64 = 0.8;

/// One patch as read.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PatchReading {
    /// Mean linear RGB relative to white over the window.
    pub rgb: [f64; 3],
    /// Pixels averaged.
    pub pixels: usize,
    /// Standard deviation of the window's mean channel over its mean
    /// (0 for a perfectly even patch; glare or a misplaced window shows here).
    pub relative_std: f64,
}

/// A found chart.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CheckerReading {
    /// Photo pixels of the chart's corners: top left (beside "dark skin"),
    /// top right, bottom right, bottom left (beside "black").
    pub corners_px: [[f64; 2]; 4],
    /// Correlation of the patches' RGB with the reference's (linear sRGB of
    /// its CIELAB): how sure the orientation is (1 = perfectly).
    pub correlation: f64,
    /// The 24 patches, row-major from "dark skin".
    pub patches: Vec<PatchReading>,
}

/// Why no chart could be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CheckerError {
    /// No chart found.
    #[error("no ColorChecker Classic found in the photo: {0}")]
    NotFound(String),
    /// A patch has too many saturated (masked) pixels.
    #[error(
        "patch {label} ({name}) is saturated in {share:.1} % of its window: retake the checker photo with less exposure"
    )]
    Saturated {
        /// Its label (A1..D6).
        label: String,
        /// Its name.
        name: &'static str,
        /// Masked share of its window, percent.
        share: f64,
    },
}

/// Finds the chart in `rgb` (linear RGB relative to white, row-major,
/// `width × height`, NaN where masked) — or takes its `corners` as given, in
/// [`CheckerReading::corners_px`]'s order — and reads its patches.
/// `reference_lab` (D50) decides the orientation.
pub fn read_checker(
    rgb: &[[f32; 3]],
    width: usize,
    height: usize,
    corners: Option<[[f64; 2]; 4]>,
    reference_lab: &[[f64; 3]; PATCHES],
) -> Result<CheckerReading, CheckerError> {
    let expected = reference_rgb(reference_lab);
    let corners_px = match corners {
        Some(c) => c,
        None => {
            let quad = find_quadrilateral(rgb, width, height)?;
            best_orientation(rgb, width, height, &quad, &expected)?
        }
    };
    let h = chart_to_photo(&corners_px)
        .ok_or_else(|| CheckerError::NotFound("the chart's corners are degenerate".into()))?;
    let correlation = correlation(&sample_patches(rgb, width, height, &h), &expected);
    if correlation < MIN_CORRELATION {
        let hint = if corners.is_some() {
            "check that --corners start at A1 (dark skin) and go clockwise"
        } else {
            "give its corners with --corners"
        };
        return Err(CheckerError::NotFound(format!(
            "the region does not hold a ColorChecker's colours (correlation {correlation:.2} with the reference, at least {MIN_CORRELATION} needed); {hint}"
        )));
    }
    let back = PlaneHomography::fit(&corners_px, &chart_corners_mm())
        .ok_or_else(|| CheckerError::NotFound("the chart's corners are degenerate".into()))?;
    let patches = (0..PATCHES)
        .map(|i| read_window(rgb, width, height, &h, &back, i))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(CheckerReading {
        corners_px,
        correlation,
        patches,
    })
}

/// The chart's corners, mm, in [`CheckerReading::corners_px`]'s order.
fn chart_corners_mm() -> [[f64; 2]; 4] {
    let (w, h) = (checker::width_mm(), checker::height_mm());
    [[0.0, 0.0], [w, 0.0], [w, h], [0.0, h]]
}

fn chart_to_photo(corners_px: &[[f64; 2]; 4]) -> Option<PlaneHomography> {
    PlaneHomography::fit(&chart_corners_mm(), corners_px)
}

/// The reference as linear sRGB (the reference's XYZ D50 read as if D65,
/// which is close enough to tell patches apart).
fn reference_rgb(lab: &[[f64; 3]; PATCHES]) -> Vec<[f64; 3]> {
    use crate::color::colorimetry::{LabWhite, xyz_of_lab};
    const XYZ_TO_SRGB: [[f64; 3]; 3] = [
        [3.2406, -1.5372, -0.4986],
        [-0.9689, 1.8758, 0.0415],
        [0.0557, -0.2040, 1.0570],
    ];
    lab.iter()
        .map(|&l| {
            let xyz = xyz_of_lab(l, LabWhite::D50);
            std::array::from_fn(|r| (0..3).map(|c| XYZ_TO_SRGB[r][c] * xyz[c]).sum())
        })
        .collect()
}

/// Pearson correlation of measured and expected RGB over all patches and channels.
fn correlation(measured: &[[f64; 3]], expected: &[[f64; 3]]) -> f64 {
    // Patches read as NaN (outside the photo, or masked) are left out; a
    // saturated patch is reported when it is read, not here.
    let known: Vec<usize> = (0..measured.len())
        .filter(|&i| measured[i].iter().all(|v| v.is_finite()))
        .collect();
    if known.len() < measured.len() / 2 {
        return f64::NEG_INFINITY;
    }
    let a: Vec<f64> = known.iter().flat_map(|&i| measured[i]).collect();
    let b: Vec<f64> = known.iter().flat_map(|&i| expected[i]).collect();
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(&b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma).powi(2);
        sbb += (y - mb).powi(2);
    }
    if saa <= 0.0 || sbb <= 0.0 {
        return 0.0;
    }
    sab / (saa * sbb).sqrt()
}

/// Quick patch colours: nearest pixels on an 8 × 8 grid inside each window.
fn sample_patches(
    rgb: &[[f32; 3]],
    width: usize,
    height: usize,
    h: &PlaneHomography,
) -> Vec<[f64; 3]> {
    (0..PATCHES)
        .map(|i| {
            let [x0, y0] = checker::patch_origin_mm(i);
            let (mut sum, mut n) = ([0.0f64; 3], 0usize);
            for a in 0..8 {
                for b in 0..8 {
                    let f = |k: usize| {
                        WINDOW_INSET + (1.0 - 2.0 * WINDOW_INSET) * (k as f64 + 0.5) / 8.0
                    };
                    let [u, v] = h.apply([x0 + f(a) * PATCH_MM, y0 + f(b) * PATCH_MM]);
                    if u < 0.0 || v < 0.0 || u >= width as f64 || v >= height as f64 {
                        continue;
                    }
                    let p = rgb[v as usize * width + u as usize];
                    if p.iter().all(|c| c.is_finite()) {
                        for c in 0..3 {
                            sum[c] += p[c] as f64;
                        }
                        n += 1;
                    }
                }
            }
            if n == 0 {
                [f64::NAN; 3]
            } else {
                sum.map(|s| s / n as f64)
            }
        })
        .collect()
}

/// The mean of every pixel whose centre falls in patch `i`'s window.
fn read_window(
    rgb: &[[f32; 3]],
    width: usize,
    height: usize,
    to_photo: &PlaneHomography,
    to_chart: &PlaneHomography,
    i: usize,
) -> Result<PatchReading, CheckerError> {
    let [x0, y0] = checker::patch_origin_mm(i);
    let (a, b) = (
        x0 + WINDOW_INSET * PATCH_MM,
        x0 + (1.0 - WINDOW_INSET) * PATCH_MM,
    );
    let (c, d) = (
        y0 + WINDOW_INSET * PATCH_MM,
        y0 + (1.0 - WINDOW_INSET) * PATCH_MM,
    );
    let corners = [[a, c], [b, c], [b, d], [a, d]].map(|p| to_photo.apply(p));
    // The window's pixel span along axis `k` (0 = x, 1 = y) of an `n`-pixel side.
    let span = |k: usize, n: usize| {
        let (lo, hi) = corners
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p[k]), b.max(p[k]))
            });
        let clip = |v: f64| v.clamp(0.0, n as f64) as usize;
        clip(lo.floor())..clip(hi.ceil())
    };
    let (mut sum, mut greys, mut masked) = ([0.0f64; 3], Vec::new(), 0usize);
    for y in span(1, height) {
        for x in span(0, width) {
            let [u, v] = to_chart.apply([x as f64 + 0.5, y as f64 + 0.5]);
            if u < a || u >= b || v < c || v >= d {
                continue;
            }
            let p = rgb[y * width + x];
            if p.iter().any(|v| !v.is_finite()) {
                masked += 1;
                continue;
            }
            for k in 0..3 {
                sum[k] += p[k] as f64;
            }
            greys.push((p[0] + p[1] + p[2]) as f64 / 3.0);
        }
    }
    let n = greys.len();
    let total = n + masked;
    if total == 0 {
        return Err(CheckerError::NotFound(format!(
            "patch {} lies outside the photo",
            checker::label(i)
        )));
    }
    if masked as f64 > MAX_MASKED_SHARE * total as f64 || n == 0 {
        return Err(CheckerError::Saturated {
            label: checker::label(i),
            name: checker::NAMES[i],
            share: 100.0 * masked as f64 / total as f64,
        });
    }
    let mean = sum.map(|s| s / n as f64);
    let grey = (mean[0] + mean[1] + mean[2]) / 3.0;
    let variance = greys.iter().map(|g| (g - grey).powi(2)).sum::<f64>() / n as f64;
    Ok(PatchReading {
        rgb: mean,
        pixels: n,
        relative_std: if grey > 0.0 {
            variance.sqrt() / grey
        } else {
            0.0
        },
    })
}

/// Tries the four turns of the chart on the found quadrilateral (corners in
/// clockwise order) and keeps the best correlated.
fn best_orientation(
    rgb: &[[f32; 3]],
    width: usize,
    height: usize,
    quad: &[[f64; 2]; 4],
    expected: &[[f64; 3]],
) -> Result<[[f64; 2]; 4], CheckerError> {
    (0..4)
        .filter_map(|turn| {
            let c: [[f64; 2]; 4] = std::array::from_fn(|k| quad[(k + turn) % 4]);
            let h = chart_to_photo(&c)?;
            Some((
                c,
                correlation(&sample_patches(rgb, width, height, &h), expected),
            ))
        })
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(c, _)| c)
        .ok_or_else(|| {
            CheckerError::NotFound("the dark region found is not a quadrilateral".into())
        })
}

/// The chart's outline in photo pixels: the four corners, clockwise (y down).
fn find_quadrilateral(
    rgb: &[[f32; 3]],
    width: usize,
    height: usize,
) -> Result<[[f64; 2]; 4], CheckerError> {
    if width < 16 || height < 16 || rgb.len() != width * height {
        return Err(CheckerError::NotFound("the photo is too small".into()));
    }
    let step = width.max(height).div_ceil(SEARCH_PX).max(1);
    let (sw, sh) = (width / step, height / step);
    // Block-mean luminance of the working image; masked pixels count as bright.
    let lum: Vec<f32> = (0..sw * sh)
        .map(|i| {
            let (bx, by) = (i % sw, i / sw);
            let mut s = 0.0f32;
            for y in by * step..(by + 1) * step {
                for x in bx * step..(bx + 1) * step {
                    let p = rgb[y * width + x];
                    s += if p.iter().all(|v| v.is_finite()) {
                        (p[0] + p[1] + p[2]) / 3.0
                    } else {
                        1.0
                    };
                }
            }
            s / (step * step) as f32
        })
        .collect();
    let background = border_median(&lum, sw, sh);
    if background < 0.06 {
        return Err(CheckerError::NotFound(format!(
            "the photo's edges are dark (reflectance {background:.3}), as dark as the chart's black surround: lay the checker on a lighter surface (a grey card or white paper) and retake it"
        )));
    }
    let dark: Vec<bool> = lum.iter().map(|&v| v < 0.5 * background).collect();
    let region = largest_region(&dark, sw, sh);
    if region.len() < sw * sh / 50 {
        return Err(CheckerError::NotFound(
            "no dark-framed region covers 2 % of the photo".into(),
        ));
    }
    // Each row's leftmost and rightmost pixel suffice for the hull.
    let mut extremes: Vec<Option<(usize, usize)>> = vec![None; sh];
    for &i in &region {
        let (x, y) = (i % sw, i / sw);
        let e = extremes[y].get_or_insert((x, x));
        e.0 = e.0.min(x);
        e.1 = e.1.max(x);
    }
    let scale = |x: usize, y: usize| {
        [
            (x as f64 + 0.5) * step as f64,
            (y as f64 + 0.5) * step as f64,
        ]
    };
    let points: Vec<[f64; 2]> = extremes
        .iter()
        .enumerate()
        .filter_map(|(y, e)| e.map(|(a, b)| [scale(a, y), scale(b, y)]))
        .flatten()
        .collect();
    quadrilateral_of(&convex_hull(points)).ok_or_else(|| {
        CheckerError::NotFound("the dark region found is not a quadrilateral".into())
    })
}

/// Median of the outer 3 % band of the working image.
fn border_median(lum: &[f32], w: usize, h: usize) -> f32 {
    let band = (w.min(h) * 3 / 100).max(1);
    let mut v: Vec<f32> = (0..w * h)
        .filter(|&i| {
            let (x, y) = (i % w, i / w);
            x < band || y < band || x >= w - band || y >= h - band
        })
        .map(|i| lum[i])
        .collect();
    let mid = v.len() / 2;
    *v.select_nth_unstable_by(mid, f32::total_cmp).1
}

/// Indices of the largest 4-connected region of `mask`.
fn largest_region(mask: &[bool], w: usize, h: usize) -> Vec<usize> {
    let mut best = Vec::new();
    super::components::for_each_component(mask, w, h, |pixels| {
        if pixels.len() > best.len() {
            best = pixels.to_vec();
        }
    });
    best
}

/// Andrew's monotone chain; the hull counter-clockwise in y-up terms.
fn convex_hull(mut p: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut hull: Vec<[f64; 2]> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = hull.len();
        let points: Box<dyn Iterator<Item = &[f64; 2]>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &q in points {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0
            {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
    }
    hull
}

/// Four corners of a convex outline, clockwise in the image (y down),
/// starting anywhere.
fn quadrilateral_of(hull: &[[f64; 2]]) -> Option<[[f64; 2]; 4]> {
    if hull.len() < 4 {
        return None;
    }
    let n = hull.len() as f64;
    let centre = [
        hull.iter().map(|p| p[0]).sum::<f64>() / n,
        hull.iter().map(|p| p[1]).sum::<f64>() / n,
    ];
    let dist = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]);
    let farthest = |from: [f64; 2]| {
        *hull
            .iter()
            .max_by(|a, b| dist(**a, from).total_cmp(&dist(**b, from)))
            .expect("a hull")
    };
    let p1 = farthest(centre);
    let p2 = farthest(p1);
    let side = |q: [f64; 2]| (p2[0] - p1[0]) * (q[1] - p1[1]) - (p2[1] - p1[1]) * (q[0] - p1[0]);
    let p3 = *hull.iter().max_by(|a, b| side(**a).total_cmp(&side(**b)))?;
    let p4 = *hull.iter().min_by(|a, b| side(**a).total_cmp(&side(**b)))?;
    if side(p3) <= 0.0 || side(p4) >= 0.0 {
        return None;
    }
    let mut corners = [p1, p2, p3, p4];
    // Clockwise on screen (y down) is increasing angle of atan2(dy, dx).
    corners.sort_by(|a, b| {
        (a[1] - centre[1])
            .atan2(a[0] - centre[0])
            .total_cmp(&(b[1] - centre[1]).atan2(b[0] - centre[0]))
    });
    Some(corners)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::color::checker::{builtin_reference_lab, patch_at};

    /// A synthetic photo: the chart (reference colours as linear sRGB) on a
    /// grey card, mapped by `h` (mm → px).
    fn photo(w: usize, h: usize, to_photo: &PlaneHomography) -> Vec<[f32; 3]> {
        let lab = builtin_reference_lab();
        let rgb = reference_rgb(&lab);
        let back = PlaneHomography::fit(
            &[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]].map(|p| to_photo.apply(p)),
            &[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]],
        )
        .unwrap();
        (0..w * h)
            .map(|i| {
                let [u, v] = back.apply([(i % w) as f64 + 0.5, (i / w) as f64 + 0.5]);
                if u < 0.0 || v < 0.0 || u > checker::width_mm() || v > checker::height_mm() {
                    [0.18; 3]
                } else {
                    match patch_at(u, v) {
                        Some(k) => rgb[k].map(|c| c.max(0.0) as f32),
                        None => [0.035; 3],
                    }
                }
            })
            .collect()
    }

    fn placed(turn_deg: f64, w: usize, h: usize) -> PlaneHomography {
        let (s, c) = turn_deg.to_radians().sin_cos();
        let scale = 1.6;
        let (cx, cy) = (checker::width_mm() / 2.0, checker::height_mm() / 2.0);
        let plane = chart_corners_mm();
        let image = plane.map(|[x, y]| {
            let (dx, dy) = ((x - cx) * scale, (y - cy) * scale);
            // A little keystone: the bottom edge wider than the top.
            let k = 1.0 + 0.04 * (y / checker::height_mm() - 0.5);
            [
                w as f64 / 2.0 + k * (c * dx - s * dy),
                h as f64 / 2.0 + (s * dx + c * dy),
            ]
        });
        PlaneHomography::fit(&plane, &image).unwrap()
    }

    #[test]
    fn finds_the_chart_at_any_turn() {
        let (w, h) = (700, 700);
        let lab = builtin_reference_lab();
        let want = reference_rgb(&lab);
        for turn in [0.0, 90.0, 180.0, 243.0, 17.0] {
            let truth = placed(turn, w, h);
            let img = photo(w, h, &truth);
            let r = read_checker(&img, w, h, None, &lab).unwrap_or_else(|e| panic!("{turn}°: {e}"));
            for (k, c) in r.corners_px.iter().enumerate() {
                let t = truth.apply(chart_corners_mm()[k]);
                assert!(
                    (c[0] - t[0]).hypot(c[1] - t[1]) < 3.0,
                    "{turn}°: corner {k} {c:?} vs {t:?}"
                );
            }
            for (p, e) in r.patches.iter().zip(&want) {
                for (got, want) in p.rgb.iter().zip(e) {
                    assert!((got - want.max(0.0)).abs() < 1e-6, "{turn}°");
                }
                assert!(p.relative_std < 1e-6);
            }
            assert!(r.correlation > 0.999);
        }
    }

    #[test]
    fn refuses_a_photo_without_a_chart_and_a_saturated_patch() {
        let (w, h) = (400, 300);
        let lab = builtin_reference_lab();
        let grey = vec![[0.3f32; 3]; w * h];
        assert!(matches!(
            read_checker(&grey, w, h, None, &lab),
            Err(CheckerError::NotFound(_))
        ));
        let dark = vec![[0.03f32; 3]; w * h];
        assert!(matches!(
            read_checker(&dark, w, h, None, &lab),
            Err(CheckerError::NotFound(m)) if m.contains("lighter surface")
        ));
        let (w, h) = (700, 700);
        let truth = placed(0.0, w, h);
        let mut img = photo(w, h, &truth);
        // Saturate the white patch (masked NaN).
        let back = PlaneHomography::fit(
            &chart_corners_mm().map(|p| truth.apply(p)),
            &chart_corners_mm(),
        )
        .unwrap();
        for (i, p) in img.iter_mut().enumerate() {
            let [u, v] = back.apply([(i % w) as f64 + 0.5, (i / w) as f64 + 0.5]);
            if patch_at(u, v) == Some(18) {
                *p = [f32::NAN; 3];
            }
        }
        let e = read_checker(&img, w, h, None, &lab).unwrap_err();
        assert!(
            matches!(&e, CheckerError::Saturated { label, .. } if label == "D1"),
            "{e}"
        );
    }
}
