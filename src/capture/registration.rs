//! Finding the chart in a photo: the four solid corner fiducials and the
//! half-size orientation mark beside the top-left one (see `chart::layout`)
//! are the darkest compact blobs on the chart; their centres give a
//! homography from chart millimetres to photo pixels at any rotation.
//!
//! Detection: after a 3 x 3 box filter, pixels darker than 4 % of the bright
//! level (the 95th percentile of the flat-fielded luminance) form
//! connected components (4-neighbourhood); components touching the frame
//! border (the backdrop) or not compact are dropped; the four largest of
//! similar area are the corners and a component of about a quarter of their
//! area next to one of them is the orientation mark. That corner is the
//! top-left; the mark points along the top edge to the top-right. Where
//! that set fails the layout (a chart's darkest patches, larger than its
//! fiducials), the next set of four similar squares is tried.

use super::homography::PlaneHomography;
use crate::chart::layout::Fiducial;
use crate::stats::percentile;

/// Why the chart was not found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RegistrationError {
    /// Too few fiducial-like blobs.
    #[error(
        "found {found} of the 4 corner fiducials in the photo: is the whole chart or job in the frame and lit?"
    )]
    FiducialsNotFound {
        /// How many were found.
        found: usize,
    },
    /// No orientation mark next to any corner.
    #[error(
        "found the 4 corner fiducials but no orientation mark beside any of them: is this a skincal chart or print job?"
    )]
    NoOrientationMark,
    /// The fiducials do not fit the chart's geometry.
    #[error(
        "the fiducials found do not match the manifest's layout (reprojection residual {residual_px:.1} px): the photo may be of another chart or job; check the manifest given"
    )]
    LayoutMismatch {
        /// Largest fiducial residual, pixels.
        residual_px: f64,
    },
}

/// A dark connected blob.
#[derive(Debug, Clone, Copy)]
struct Blob {
    area: usize,
    cx: f64,
    cy: f64,
    bbox: [usize; 4],
}

/// The registration result.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Registration {
    /// Chart millimetres to photo pixels.
    pub homography: PlaneHomography,
    /// Detected centre (photo pixels) of each fiducial, in the manifest's order.
    pub fiducial_centres_px: Vec<[f64; 2]>,
    /// Reprojection residual of each fiducial centre, pixels.
    pub residuals_px: Vec<f64>,
}

/// Mean linear value relative to white (`exp(-d)` averaged over the
/// unmasked channels of R, G, B) of every pixel of a `width`-wide image.
/// A pixel masked in every channel takes the mean of its unmasked
/// neighbours ([`fill_masked`]): a hole at the density floor inside a dark
/// fiducial stays dark, a saturated highlight stays bright.
pub fn luminance<S: crate::pigment::DensitySource + ?Sized>(
    densities: &S,
    width: usize,
) -> Vec<f32> {
    luminance_with(densities.len(), width, |i| {
        densities.density(i).map(|d| (-d).exp())
    })
}

/// [`luminance`] of an image already in linear light relative to white
/// (NaN where masked).
pub fn luminance_of_light(light: &[[f32; 3]], width: usize) -> Vec<f32> {
    luminance_with(light.len(), width, |i| light[i])
}

/// The mean of the finite channels of `light(i)` for every pixel, masked
/// pixels filled from their neighbours ([`fill_masked`]).
fn luminance_with(len: usize, width: usize, light: impl Fn(usize) -> [f32; 3] + Sync) -> Vec<f32> {
    use rayon::prelude::*;
    let mut v: Vec<f32> = (0..len)
        .into_par_iter()
        .map(|i| {
            let (sum, n) = light(i)
                .iter()
                .filter(|x| x.is_finite())
                .fold((0.0f32, 0u32), |(s, n), x| (s + x, n + 1));
            if n > 0 { sum / n as f32 } else { f32::NAN }
        })
        .collect();
    fill_masked(&mut v, width);
    v
}

/// Replaces each NaN of a row-major image by the mean of its finite
/// 8-neighbours, growing inward pass by pass (a region masked whole takes
/// the value of its rim); what no pass reaches (an image masked whole)
/// becomes 1, bright, so it can never look like a fiducial.
pub fn fill_masked(v: &mut [f32], width: usize) {
    if width == 0 {
        return;
    }
    let height = v.len() / width;
    let mut holes: Vec<usize> = (0..v.len()).filter(|&i| v[i].is_nan()).collect();
    while !holes.is_empty() {
        let filled: Vec<(usize, f32)> = holes
            .iter()
            .filter_map(|&i| {
                let (x, y) = (i % width, i / width);
                let (mut sum, mut n) = (0.0f32, 0u32);
                for ny in y.saturating_sub(1)..=(y + 1).min(height - 1) {
                    for nx in x.saturating_sub(1)..=(x + 1).min(width - 1) {
                        let u = v[ny * width + nx];
                        if u.is_finite() {
                            sum += u;
                            n += 1;
                        }
                    }
                }
                (n > 0).then(|| (i, sum / n as f32))
            })
            .collect();
        if filled.is_empty() {
            break;
        }
        for &(i, value) in &filled {
            v[i] = value;
        }
        holes.retain(|&i| v[i].is_nan());
    }
    for x in v.iter_mut().filter(|x| x.is_nan()) {
        *x = 1.0;
    }
}

/// Largest accepted fiducial residual before the layout is called a mismatch, pixels.
pub const MAX_RESIDUAL_PX: f64 = 3.0;

/// Finds the chart in a flat-fielded luminance image (`v`, 1 = white,
/// row-major `width x height`) given the manifest's fiducials (four corners
/// `top-left`, `top-right`, `bottom-left`, `bottom-right`, then `orientation`).
pub fn register(
    luminance: &[f32],
    width: usize,
    height: usize,
    fiducials: &[Fiducial],
) -> Result<Registration, RegistrationError> {
    let bright = percentile(luminance, 95.0).unwrap_or(1.0) as f32;
    let smooth = box3(luminance, width, height);
    let blobs = dark_blobs(&smooth, width, height, DARK_FRACTION * bright);
    let mut squares: Vec<Blob> = blobs
        .into_iter()
        .filter(|b| {
            let bw = b.bbox[1] - b.bbox[0];
            let bh = b.bbox[3] - b.bbox[2];
            let fill = b.area as f64 / (bw * bh).max(1) as f64;
            b.area >= 12
                && fill > 0.4
                && (bw as f64 / bh.max(1) as f64) < 2.5
                && (bh as f64 / bw.max(1) as f64) < 2.5
        })
        .collect();
    squares.sort_by_key(|b| std::cmp::Reverse(b.area));
    // The corners are the largest set of four similar squares that the
    // rest of the layout confirms (an orientation mark beside one of them,
    // every mark where the layout puts it). A chart's darkest patches can
    // be larger than its fiducials and as dark: their sets fail that
    // check, and the next smaller set is tried.
    let candidates = corner_candidates(&squares);
    let first_error = RegistrationError::FiducialsNotFound {
        found: squares.len().min(3),
    };
    let mut error = None;
    // The unsmoothed blobs of the small-mark search, found once for all
    // candidate sets (only where a set needs them).
    let raw_blobs = std::cell::OnceCell::new();
    let raw = || -> &Vec<Blob> {
        raw_blobs.get_or_init(|| {
            dark_blobs(luminance, width, height, MARK_DARK_FRACTION * bright)
                .into_iter()
                .filter(|b| {
                    let bw = b.bbox[1] - b.bbox[0];
                    let bh = b.bbox[3] - b.bbox[2];
                    b.area >= 3 && bw.max(bh) <= 3 * bw.min(bh).max(1)
                })
                .collect()
        })
    };
    for corners in candidates.into_iter().take(MAX_CORNER_SETS) {
        match register_corners(corners, &squares, &raw, fiducials) {
            Ok(r) => return Ok(r),
            Err(e) => {
                error.get_or_insert(e);
            }
        }
    }
    Err(error.unwrap_or(first_error))
}

/// Most candidate corner sets [`register`] tries: the registration stays
/// bounded on a photo full of dark squares.
const MAX_CORNER_SETS: usize = 32;

/// The registration from one candidate set of four corner blobs.
/// `raw` gives the unsmoothed blobs of the small-mark search.
fn register_corners<'a>(
    corners: [Blob; 4],
    squares: &[Blob],
    raw: &dyn Fn() -> &'a Vec<Blob>,
    fiducials: &[Fiducial],
) -> Result<Registration, RegistrationError> {
    let corner_area = corners.iter().map(|b| b.area).sum::<usize>() as f64 / 4.0;
    // The orientation mark: about a quarter of a corner's area, near a
    // corner. Where the chart fills little of the frame the mark is a few
    // pixels wide and the 3 x 3 smoothing washes it out; then the
    // unsmoothed blobs are searched, at a lighter threshold: the lens's
    // blur and each pixel's own area leave a mark three or four pixels wide
    // only a pixel or two as dark as a corner's core.
    let corner_side = corner_area.sqrt();
    let nearest_mark = |candidates: &[Blob], min_share: f64, corner_area: f64| {
        candidates
            .iter()
            .filter(|b| (min_share..0.45).contains(&(b.area as f64 / corner_area)))
            .filter(|b| {
                !corners
                    .iter()
                    .any(|c| (c.cx - b.cx).hypot(c.cy - b.cy) < 0.5 * corner_side)
            })
            .map(|b| {
                let (i, d) = corners
                    .iter()
                    .enumerate()
                    .map(|(i, c)| (i, (c.cx - b.cx).hypot(c.cy - b.cy)))
                    .min_by(|x, y| x.1.total_cmp(&y.1))
                    .expect("four corners");
                (*b, i, d)
            })
            .filter(|(_, _, d)| *d < 3.0 * corner_side)
            .min_by(|x, y| x.2.total_cmp(&y.2))
    };
    let mark = match nearest_mark(squares, 0.12, corner_area) {
        Some(m) => m,
        None => {
            let raw = raw();
            // The corners' own area at this threshold, for the mark's share.
            let raw_corner_area = corners
                .iter()
                .filter_map(|c| {
                    raw.iter()
                        .min_by(|a, b| {
                            (a.cx - c.cx)
                                .hypot(a.cy - c.cy)
                                .total_cmp(&(b.cx - c.cx).hypot(b.cy - c.cy))
                        })
                        .map(|b| b.area as f64)
                })
                .sum::<f64>()
                / 4.0;
            nearest_mark(raw, 0.06, raw_corner_area.max(corner_area))
                .ok_or(RegistrationError::NoOrientationMark)?
        }
    };
    let (mark_blob, tl_index, _) = mark;
    let tl = corners[tl_index];
    let others: Vec<Blob> = corners
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != tl_index)
        .map(|(_, b)| *b)
        .collect();
    // Top-right: the other corner most in the direction of the mark; bottom-right: the farthest.
    let dir = (mark_blob.cx - tl.cx, mark_blob.cy - tl.cy);
    let along = |b: &Blob| {
        let v = (b.cx - tl.cx, b.cy - tl.cy);
        (v.0 * dir.0 + v.1 * dir.1) / (v.0.hypot(v.1) * dir.0.hypot(dir.1)).max(1e-12)
    };
    let br = *others
        .iter()
        .max_by(|a, b| {
            (a.cx - tl.cx)
                .hypot(a.cy - tl.cy)
                .total_cmp(&(b.cx - tl.cx).hypot(b.cy - tl.cy))
        })
        .expect("three corners");
    let rest: Vec<Blob> = others
        .iter()
        .filter(|b| b.cx != br.cx || b.cy != br.cy)
        .copied()
        .collect();
    let (tr, bl) = if along(&rest[0]) >= along(&rest[1]) {
        (rest[0], rest[1])
    } else {
        (rest[1], rest[0])
    };

    let by_name = |name: &str| -> Option<Blob> {
        match name {
            "top-left" => Some(tl),
            "top-right" => Some(tr),
            "bottom-left" => Some(bl),
            "bottom-right" => Some(br),
            "orientation" => Some(mark_blob),
            _ => None,
        }
    };
    let mut plane = Vec::new();
    let mut image = Vec::new();
    for f in fiducials {
        if let Some(b) = by_name(&f.name) {
            plane.push([f.x_mm + f.size_mm / 2.0, f.y_mm + f.size_mm / 2.0]);
            image.push([b.cx, b.cy]);
        }
    }
    let homography =
        PlaneHomography::fit(&plane, &image).ok_or(RegistrationError::LayoutMismatch {
            residual_px: f64::INFINITY,
        })?;
    let residuals = homography.residuals(&plane, &image);
    let worst = residuals.iter().copied().fold(0.0, f64::max);
    if worst > MAX_RESIDUAL_PX {
        return Err(RegistrationError::LayoutMismatch { residual_px: worst });
    }
    Ok(Registration {
        homography,
        fiducial_centres_px: image,
        residuals_px: residuals,
    })
}

/// Fiducial pixels are darker than this fraction of the bright level: solid
/// K over white ink returns well under 1 % of white, a dark table or cloth
/// around the chart 5-10 %.
const DARK_FRACTION: f32 = 0.04;
/// The threshold of the search for a small orientation mark in the
/// unsmoothed photo, as a fraction of the bright level.
const MARK_DARK_FRACTION: f32 = 0.25;

/// 3 x 3 box filter (edges clamped): keeps sensor noise from splitting blobs.
fn box3(v: &[f32], w: usize, h: usize) -> Vec<f32> {
    use rayon::prelude::*;
    (0..w * h)
        .into_par_iter()
        .map(|i| {
            let (x, y) = ((i % w) as isize, (i / w) as isize);
            let mut acc = 0.0;
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let xx = (x + dx).clamp(0, w as isize - 1) as usize;
                    let yy = (y + dy).clamp(0, h as isize - 1) as usize;
                    acc += v[yy * w + xx];
                }
            }
            acc / 9.0
        })
        .collect()
}

/// The candidate corners, in the order tried: the first run of four
/// consecutive squares (sorted largest first) whose areas agree within a
/// factor 1.6; then, for each square, the outermost four of the squares of
/// its size (its area down to 1/1.6 of it): the largest quadrilateral on
/// their convex hull. The fiducials frame everything else a print or chart
/// has, so where a skin's dark spots are the fiducials' size and lie
/// between them in the area order, the hull still finds the corners; then
/// the other runs.
fn corner_candidates(squares: &[Blob]) -> Vec<[Blob; 4]> {
    let runs: Vec<[Blob; 4]> = squares
        .windows(4)
        .filter(|w| (w[0].area as f64 / w[3].area as f64) < 1.6)
        .map(|w| [w[0], w[1], w[2], w[3]])
        .collect();
    let mut out: Vec<[Blob; 4]> = runs.iter().take(1).copied().collect();
    for (i, top) in squares.iter().enumerate() {
        let group: Vec<Blob> = squares[i..]
            .iter()
            .take_while(|b| (top.area as f64 / b.area as f64) < 1.6)
            .copied()
            .collect();
        if group.len() > 4
            && let Some(quad) = outermost_four(&group)
        {
            out.push(quad);
        }
    }
    out.extend(runs.into_iter().skip(1));
    out
}

/// Most hull vertices [`outermost_four`] searches (the rest are dropped:
/// a frame's corners are four).
const MAX_HULL_VERTICES: usize = 16;

/// The four blobs of `group` spanning the largest quadrilateral, among the
/// vertices of the centres' convex hull (Andrew's monotone chain).
fn outermost_four(group: &[Blob]) -> Option<[Blob; 4]> {
    let mut points: Vec<Blob> = group.to_vec();
    points.sort_by(|a, b| a.cx.total_cmp(&b.cx).then(a.cy.total_cmp(&b.cy)));
    let cross = |o: &Blob, a: &Blob, b: &Blob| {
        (a.cx - o.cx) * (b.cy - o.cy) - (a.cy - o.cy) * (b.cx - o.cx)
    };
    let mut hull: Vec<Blob> = Vec::new();
    for pass in 0..2 {
        let start = hull.len();
        let ordered: Vec<Blob> = if pass == 0 {
            points.clone()
        } else {
            points.iter().rev().copied().collect()
        };
        for p in ordered {
            while hull.len() >= start + 2
                && cross(&hull[hull.len() - 2], &hull[hull.len() - 1], &p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    if hull.len() < 4 {
        return None;
    }
    hull.truncate(MAX_HULL_VERTICES);
    let area = |q: [&Blob; 4]| {
        let (a, b, c, d) = (q[0], q[1], q[2], q[3]);
        0.5 * ((a.cx * b.cy - b.cx * a.cy)
            + (b.cx * c.cy - c.cx * b.cy)
            + (c.cx * d.cy - d.cx * c.cy)
            + (d.cx * a.cy - a.cx * d.cy))
            .abs()
    };
    let n = hull.len();
    let mut best: Option<([usize; 4], f64)> = None;
    for i in 0..n {
        for j in i + 1..n {
            for k in j + 1..n {
                for l in k + 1..n {
                    let a = area([&hull[i], &hull[j], &hull[k], &hull[l]]);
                    if best.is_none_or(|(_, b)| a > b) {
                        best = Some(([i, j, k, l], a));
                    }
                }
            }
        }
    }
    best.map(|(q, _)| q.map(|i| hull[i]))
}

/// Connected components (4-neighbourhood) of pixels below `threshold` that
/// do not touch the frame border, with area, centroid and bounding box.
fn dark_blobs(v: &[f32], w: usize, h: usize, threshold: f32) -> Vec<Blob> {
    let dark: Vec<bool> = v.iter().map(|&x| x < threshold).collect();
    let mut blobs = Vec::new();
    super::components::for_each_component(&dark, w, h, |pixels| {
        let (mut sx, mut sy, mut border) = (0.0f64, 0.0f64, false);
        let mut bbox = [usize::MAX, 0, usize::MAX, 0];
        for &i in pixels {
            let (x, y) = (i % w, i / w);
            sx += x as f64 + 0.5;
            sy += y as f64 + 0.5;
            bbox = [
                bbox[0].min(x),
                bbox[1].max(x + 1),
                bbox[2].min(y),
                bbox[3].max(y + 1),
            ];
            border |= x == 0 || y == 0 || x + 1 == w || y + 1 == h;
        }
        if !border {
            let area = pixels.len();
            blobs.push(Blob {
                area,
                cx: sx / area as f64,
                cy: sy / area as f64,
                bbox,
            });
        }
    });
    blobs
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chart::layout::corner_fiducials;

    /// A 100 × 100 mm chart at 4 px per mm on a mid-grey backdrop, its
    /// fiducials solid black, with `spots` (x, y, side in mm) as dark inside.
    fn photo(spots: &[(f64, f64, f64)]) -> (Vec<f32>, usize, usize, Vec<Fiducial>) {
        let (scale, offset) = (4.0, 40.0);
        let (w, h) = (480, 480);
        let fiducials = corner_fiducials(100.0, 100.0, 2.0, 3.0);
        let mut lum = vec![0.3f32; w * h];
        let mut fill = |x0: f64, y0: f64, side: f64, v: f32| {
            let px = |mm: f64| (offset + mm * scale) as usize;
            for y in px(y0)..px(y0 + side) {
                for x in px(x0)..px(x0 + side) {
                    lum[y * w + x] = v;
                }
            }
        };
        fill(0.0, 0.0, 100.0, 1.0);
        for f in &fiducials {
            fill(f.x_mm, f.y_mm, f.size_mm, 0.0);
        }
        for &(x, y, side) in spots {
            fill(x, y, side, 0.0);
        }
        (lum, w, h, fiducials)
    }

    #[test]
    fn finds_the_marks_past_larger_dark_patches_and_spots_of_their_size() {
        // Four dark 6 mm patches (larger than the 3 mm fiducials, as a
        // chart's darkest patches are) and three 3 mm spots (a skin's nevi).
        let spots = [
            (20.0, 20.0, 6.0),
            (40.0, 20.0, 6.0),
            (20.0, 40.0, 6.0),
            (40.0, 40.0, 6.0),
            (60.0, 70.0, 3.0),
            (70.0, 30.0, 3.1),
            (30.0, 80.0, 2.9),
        ];
        let (lum, w, h, fiducials) = photo(&spots);
        let r = register(&lum, w, h, &fiducials).expect("the marks are found");
        for (f, c) in fiducials.iter().zip(&r.fiducial_centres_px) {
            let want = [
                40.0 + 4.0 * (f.x_mm + f.size_mm / 2.0),
                40.0 + 4.0 * (f.y_mm + f.size_mm / 2.0),
            ];
            assert!(
                (c[0] - want[0]).hypot(c[1] - want[1]) < 1.0,
                "{}: {c:?} vs {want:?}",
                f.name
            );
        }
        // Without the spots, the same.
        let (lum, w, h, fiducials) = photo(&[]);
        assert!(register(&lum, w, h, &fiducials).is_ok());
    }
}
