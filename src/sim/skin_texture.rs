//! Texture of the synthetic skin: isotropic multi-scale noise, freckles and
//! nevi, blood vessels, pores and creases, all seeded.
//!
//! Lengths are drawn in millimetres and converted with the photo's pixel
//! size ([`MM_PER_PIXEL`] unless told otherwise). Nothing here is aligned
//! with the pixel grid: the noise is Gaussian-filtered white noise (its
//! correlation is a radial Gaussian, so the field is statistically
//! isotropic), and the spots and lines are drawn as sums of Gaussians at
//! continuous positions.

use rand::Rng;
use rand_distr::{Distribution, Exp, LogNormal, StandardNormal};
use serde::Serialize;

use crate::filter::{Taps, gaussian_kernel, separable_valid};

/// Pixel size of the synthetic skin photos, mm per pixel: 0.1 mm (254 dpi),
/// so a 640 x 480 photo shows 64 x 48 mm of skin.
pub const MM_PER_PIXEL: f64 = 0.1;

/// Unit-variance Gaussian-filtered white noise: N(0, 1) white noise
/// convolved with a Gaussian of standard deviation `sigma` pixels, so its
/// autocorrelation is `exp(-r² / (4 sigma²))` in every direction.
///
/// For `sigma` ≥ 6 px the white noise is drawn on a coarser lattice (spacing
/// `s = floor(sigma / 3)` px; the same field statistically) and the filtered
/// field, at least 3 lattice cells wide and so band-limited far below the
/// lattice's Nyquist frequency (its power there is e^-44 of the peak), is
/// interpolated with Catmull–Rom cubics (C¹), which leaves no trace of the
/// lattice.
pub fn smooth_noise<R: Rng>(rng: &mut R, w: usize, h: usize, sigma: f32) -> Vec<f32> {
    let sigma = sigma.max(0.5);
    let step = (sigma / 3.0).floor().max(1.0) as usize;
    let kernel = gaussian_kernel((sigma / step as f32) as f64, Taps::F32);
    let r = kernel.len() / 2;
    // Lattice nodes 0..cw map to pixels -step.. (one node of margin before,
    // two after, for the cubic).
    let (cw, ch) = (w.div_ceil(step) + 3, h.div_ceil(step) + 3);
    let (pw, ph) = (cw + 2 * r, ch + 2 * r);
    let white: Vec<f32> = (0..pw * ph).map(|_| rng.sample(StandardNormal)).collect();
    // Filtered white noise has variance (Σ k²)² for a separable unit-sum kernel.
    let norm = 1.0 / kernel.iter().map(|k| k * k).sum::<f32>();
    let lattice: Vec<f32> = separable_valid(&white, pw, ph, &kernel)
        .into_iter()
        .map(|s| s * norm)
        .collect();
    if step == 1 {
        return (0..w * h)
            .map(|i| lattice[(i / w + 1) * cw + i % w + 1])
            .collect();
    }
    let taps = |n: usize| -> Vec<(usize, [f32; 4])> {
        (0..n)
            .map(|p| {
                let u = p as f32 / step as f32 + 1.0;
                let (i, t) = (u.floor() as usize, u.fract());
                (i - 1, catmull_rom(t))
            })
            .collect()
    };
    let (tx, ty) = (taps(w), taps(h));
    let mut across = vec![0.0f32; w * ch];
    for y in 0..ch {
        for (x, (i, wt)) in tx.iter().enumerate() {
            across[y * w + x] = dot(&lattice[y * cw + i..y * cw + i + 4], wt);
        }
    }
    let mut out = vec![0.0f32; w * h];
    for (y, (j, wt)) in ty.iter().enumerate() {
        for x in 0..w {
            out[y * w + x] = (0..4).map(|k| across[(j + k) * w + x] * wt[k]).sum();
        }
    }
    out
}

/// Sum of `octaves` [`smooth_noise`] fields of σ = `sigma0` · 2^k pixels, each
/// weighted by σ^`hurst` (a fractal, 1/f-like spectrum), scaled to unit variance.
pub fn fractal_noise<R: Rng>(
    rng: &mut R,
    w: usize,
    h: usize,
    sigma0: f32,
    octaves: u32,
    hurst: f32,
) -> Vec<f32> {
    let mut out = vec![0.0f32; w * h];
    let mut var = 0.0;
    for k in 0..octaves {
        let sigma = sigma0 * 2f32.powi(k as i32);
        let a = (sigma / sigma0).powf(hurst);
        var += a * a;
        for (o, n) in out.iter_mut().zip(smooth_noise(rng, w, h, sigma)) {
            *o += a * n;
        }
    }
    let s = 1.0 / var.sqrt();
    out.iter_mut().for_each(|o| *o *= s);
    out
}

/// A pigmented spot (freckle or naevus) of the melanin map.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spot {
    /// Centre, pixels.
    pub x: f64,
    /// Centre, pixels.
    pub y: f64,
    /// Diameter, mm: the full width at half maximum along the geometric mean
    /// of the two axes.
    pub diameter_mm: f64,
    /// Long axis over short axis (1..1.5).
    pub aspect: f64,
    /// Direction of the long axis, radians.
    pub angle: f64,
    /// Added melanin concentration at the centre (model units).
    pub peak: f64,
}

/// Freckle and naevus sizes: log-normal diameters, median 0.8 mm, σ of
/// ln(diameter) 0.55, redrawn outside 0.3..3 mm (ephelides are typically 1–2 mm;
/// small acquired nevi up to a few mm).
pub const SPOT_MEDIAN_MM: f64 = 0.8;
/// See [`SPOT_MEDIAN_MM`].
pub const SPOT_SIGMA_LN: f64 = 0.55;
/// Smallest and largest spot diameter, mm.
pub const SPOT_RANGE_MM: (f64, f64) = (0.3, 3.0);
/// Spots per mm² of skin (0.065: about 200 on a 640 x 480 photo at 0.1 mm).
pub const SPOTS_PER_MM2: f64 = 0.065;

/// Draws the spots of a `w` x `h` photo of `mm_per_px`: Poisson-like count
/// [`SPOTS_PER_MM2`] per mm², uniform positions, log-normal diameters (see
/// [`SPOT_MEDIAN_MM`]), aspect 1..1.5, any orientation, peak melanin
/// exponentially distributed with mean 0.25 (sparse and skewed, as ICA needs).
pub fn draw_spots<R: Rng>(rng: &mut R, w: usize, h: usize, mm_per_px: f64) -> Vec<Spot> {
    let area = w as f64 * h as f64 * mm_per_px * mm_per_px;
    let count = (area * SPOTS_PER_MM2).round() as usize;
    let size = LogNormal::new(SPOT_MEDIAN_MM.ln(), SPOT_SIGMA_LN).expect("σ > 0");
    let peak = Exp::new(4.0).expect("rate > 0");
    (0..count)
        .map(|_| {
            let diameter_mm = loop {
                let d: f64 = size.sample(rng);
                if (SPOT_RANGE_MM.0..=SPOT_RANGE_MM.1).contains(&d) {
                    break d;
                }
            };
            Spot {
                x: rng.gen_range(0.0..w as f64),
                y: rng.gen_range(0.0..h as f64),
                diameter_mm,
                aspect: rng.gen_range(1.0..1.5),
                angle: rng.gen_range(0.0..std::f64::consts::PI),
                peak: peak.sample(rng),
            }
        })
        .collect()
}

/// Adds the spots to `map`: a soft disc `1 / (1 + (r/R)⁴)` (half maximum at
/// r = R, so the diameter is 2R), elliptical, cut off smoothly at 3.15 R.
pub fn paint_spots(map: &mut [f32], w: usize, h: usize, spots: &[Spot], mm_per_px: f64) {
    for s in spots {
        let radius = s.diameter_mm / 2.0 / mm_per_px;
        let (a, b) = (radius * s.aspect.sqrt(), radius / s.aspect.sqrt());
        let (c, sn) = (s.angle.cos(), s.angle.sin());
        let reach = 3.15 * a;
        let (x0, x1) = clip(s.x - reach, s.x + reach, w);
        let (y0, y1) = clip(s.y - reach, s.y + reach, h);
        for y in y0..y1 {
            for x in x0..x1 {
                let (dx, dy) = (x as f64 + 0.5 - s.x, y as f64 + 0.5 - s.y);
                let (u, v) = ((c * dx + sn * dy) / a, (-sn * dx + c * dy) / b);
                let q = (u * u + v * v).powi(2);
                let p = (1.0 / (1.0 + q) - 0.01) / 0.99;
                if p > 0.0 {
                    map[y * w + x] += (s.peak * p) as f32;
                }
            }
        }
    }
}

/// Parameters of a family of curvy lines drawn as persistent random walks.
#[derive(Debug, Clone, Copy)]
pub struct Lines {
    /// Walks per mm² of skin.
    pub per_mm2: f64,
    /// At least this many walks, however small the photo.
    pub at_least: usize,
    /// Length of a first-generation walk, mm (drawn uniformly in this range).
    pub length_mm: (f64, f64),
    /// Line width (FWHM of its Gaussian profile), mm, at the start of a
    /// first-generation walk (drawn uniformly in this range).
    pub width_mm: (f64, f64),
    /// Heading diffusion, radians per √mm (0 = straight).
    pub tortuosity: f64,
    /// Mean distance between branchings, mm (infinite = no branches).
    pub branch_every_mm: f64,
    /// Generations of branches below the first walk.
    pub generations: u32,
    /// Value added on the line's centre (at full width).
    pub amplitude: f64,
}

/// Vessel-like lines: branching, curvy random walks 0.2–0.4 mm wide
/// (dermal venules and telangiectasia are 0.1–1 mm wide and visible over
/// centimetres), 0.25 hemoglobin at their centre.
pub const VESSELS: Lines = Lines {
    per_mm2: 1.0 / 300.0,
    at_least: 1,
    length_mm: (6.0, 20.0),
    width_mm: (0.2, 0.4),
    tortuosity: 0.45,
    branch_every_mm: 5.0,
    generations: 2,
    amplitude: 0.25,
};

/// Skin creases (the major folds of a palm or a knuckle): long, gently
/// curved, 0.6–1.2 mm wide, now and then forking.
pub const CREASES: Lines = Lines {
    per_mm2: 1.0 / 1000.0,
    at_least: 3,
    length_mm: (25.0, 70.0),
    width_mm: (0.6, 1.2),
    tortuosity: 0.12,
    branch_every_mm: 12.0,
    generations: 1,
    amplitude: 1.0,
};

/// A map of `lines` of `w` x `h` pixels of `mm_per_px`: each walk starts at a
/// uniform position and heading, steps 0.25 px, turns by N(0, tortuosity² ·
/// step) radians a step, narrows to 60 % of its width at its end, and spawns
/// a branch (±0.35..0.9 rad, 75 % of the width, 60 % of the length) every
/// `branch_every_mm` on average. The line is a sum of Gaussian dots at
/// continuous positions, scaled so a straight line's centre value is the
/// amplitude times its width over the first walk's width.
pub fn draw_lines<R: Rng>(
    rng: &mut R,
    w: usize,
    h: usize,
    mm_per_px: f64,
    lines: &Lines,
) -> Vec<f32> {
    let mut map = vec![0.0f32; w * h];
    let area = w as f64 * h as f64 * mm_per_px * mm_per_px;
    let count = ((area * lines.per_mm2).round() as usize).max(lines.at_least);
    let step_px = 0.25;
    let step_mm = step_px * mm_per_px;
    for _ in 0..count {
        // (x, y, heading, width mm, length mm, generation)
        let width = rng.gen_range(lines.width_mm.0..lines.width_mm.1);
        let mut stack = vec![(
            rng.gen_range(0.0..w as f64),
            rng.gen_range(0.0..h as f64),
            rng.gen_range(0.0..std::f64::consts::TAU),
            width,
            rng.gen_range(lines.length_mm.0..lines.length_mm.1),
            0u32,
        )];
        while let Some((mut x, mut y, mut heading, w0, length, gen_)) = stack.pop() {
            let steps = (length / step_mm).ceil() as usize;
            for k in 0..steps {
                let t = k as f64 / steps as f64;
                let width_mm = w0 * (1.0 - 0.4 * t);
                let sigma = (width_mm / mm_per_px / 2.3548).max(MIN_SIGMA_PX);
                // A dot of weight step / (σ √(2π)) per step gives a line of centre height 1.
                let amp = lines.amplitude * (w0 / width) * step_px
                    / (sigma * (2.0 * std::f64::consts::PI).sqrt());
                splat(&mut map, w, h, x, y, sigma, amp as f32);
                heading += lines.tortuosity * step_mm.sqrt() * rng.sample::<f64, _>(StandardNormal);
                x += step_px * heading.cos();
                y += step_px * heading.sin();
                if gen_ < lines.generations
                    && rng.gen_bool((step_mm / lines.branch_every_mm).min(1.0))
                {
                    let turn =
                        rng.gen_range(0.35..0.9) * if rng.gen_bool(0.5) { 1.0 } else { -1.0 };
                    stack.push((
                        x,
                        y,
                        heading + turn,
                        width_mm * 0.75,
                        length * 0.6,
                        gen_ + 1,
                    ));
                }
            }
        }
    }
    map
}

/// Pores: small dark dots of the shading, 0.08–0.2 mm across (FWHM),
/// `per_mm2` of them per mm² at uniform positions, each adding up to `depth`
/// (uniform 0.5..1 of it) of shading density at its centre.
pub fn draw_pores<R: Rng>(
    rng: &mut R,
    w: usize,
    h: usize,
    mm_per_px: f64,
    per_mm2: f64,
    depth: f64,
) -> Vec<f32> {
    let mut map = vec![0.0f32; w * h];
    let count = (w as f64 * h as f64 * mm_per_px * mm_per_px * per_mm2).round() as usize;
    for _ in 0..count {
        let (x, y) = (rng.gen_range(0.0..w as f64), rng.gen_range(0.0..h as f64));
        let sigma = (rng.gen_range(0.08..0.2) / mm_per_px / 2.3548).max(MIN_SIGMA_PX);
        let d = depth * rng.gen_range(0.5..1.0);
        splat(&mut map, w, h, x, y, sigma, d as f32);
    }
    map
}

/// Fine furrows of the skin's microrelief: the lines where an isotropic
/// noise field of σ `sigma_mm` crosses zero, `width_mm` wide (FWHM), value
/// 1 on the line (distance to the zero set estimated as |n| / |∇n|).
pub fn furrows<R: Rng>(
    rng: &mut R,
    w: usize,
    h: usize,
    mm_per_px: f64,
    sigma_mm: f64,
    width_mm: f64,
) -> Vec<f32> {
    let n = smooth_noise(rng, w, h, (sigma_mm / mm_per_px) as f32);
    let s = (width_mm / mm_per_px / 2.3548).max(MIN_SIGMA_PX) as f32;
    (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            let gx = (n[y * w + (x + 1).min(w - 1)] - n[y * w + x.saturating_sub(1)]) / 2.0;
            let gy = (n[(y + 1).min(h - 1) * w + x] - n[y.saturating_sub(1) * w + x]) / 2.0;
            let d = n[i].abs() / (gx * gx + gy * gy).sqrt().max(1e-6);
            (-d * d / (2.0 * s * s)).exp()
        })
        .collect()
}

/// The narrowest line or dot drawn, σ in pixels (FWHM 1.9 px): thinner ones
/// would alias (their look would depend on their angle to the pixel grid).
pub const MIN_SIGMA_PX: f64 = 0.8;

/// Gradient energy of `map` whose direction lies within 10° of the image
/// axes, and that within 10° of the diagonals (directions folded modulo
/// 90°). The gradient is Scharr's 3 x 3 operator (Scharr 2000, "Optimale
/// Operatoren in der digitalen Bildverarbeitung"), tuned for rotation
/// invariance: plain central differences under-weight axis-aligned
/// gradients of pixel-scale detail (by sin²(k)/k² against 2 sin²(k/√2)/k²),
/// which would read as a diagonal bias of thin lines.
pub fn gradient_energy_axes_diagonals(map: &[f32], w: usize, h: usize) -> (f64, f64) {
    let (mut axis, mut diag) = (0.0f64, 0.0f64);
    let at = |x: usize, y: usize| map[y * w + x] as f64;
    for y in 1..h.saturating_sub(1) {
        for x in 1..w.saturating_sub(1) {
            let gx = 3.0 * (at(x + 1, y - 1) - at(x - 1, y - 1))
                + 10.0 * (at(x + 1, y) - at(x - 1, y))
                + 3.0 * (at(x + 1, y + 1) - at(x - 1, y + 1));
            let gy = 3.0 * (at(x - 1, y + 1) - at(x - 1, y - 1))
                + 10.0 * (at(x, y + 1) - at(x, y - 1))
                + 3.0 * (at(x + 1, y + 1) - at(x + 1, y - 1));
            let e = gx * gx + gy * gy;
            if e == 0.0 {
                continue;
            }
            let a = gy.atan2(gx).to_degrees().rem_euclid(90.0);
            if !(10.0..=80.0).contains(&a) {
                axis += e;
            } else if (35.0..=55.0).contains(&a) {
                diag += e;
            }
        }
    }
    (axis, diag)
}

/// [`gradient_energy_axes_diagonals`] as a ratio, axes over diagonals: 1 for
/// an isotropic map, above 1 where it has grid-aligned structure. One
/// image's ratio scatters by ± 10–30 % for features tens of pixels across
/// (few of them fit); pool several images to test for a grid.
pub fn axis_diagonal_ratio(map: &[f32], w: usize, h: usize) -> f64 {
    let (a, d) = gradient_energy_axes_diagonals(map, w, h);
    a / d
}

fn dot(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Catmull–Rom weights of the nodes i-1, i, i+1, i+2 at fraction `t` past i.
fn catmull_rom(t: f32) -> [f32; 4] {
    let (t2, t3) = (t * t, t * t * t);
    [
        0.5 * (-t3 + 2.0 * t2 - t),
        0.5 * (3.0 * t3 - 5.0 * t2 + 2.0),
        0.5 * (-3.0 * t3 + 4.0 * t2 + t),
        0.5 * (t3 - t2),
    ]
}

/// Pixel range [lo, hi) of a span of continuous coordinates, clipped to 0..n.
fn clip(lo: f64, hi: f64, n: usize) -> (usize, usize) {
    let a = lo.floor().max(0.0) as usize;
    let b = (hi.ceil().max(0.0) as usize).min(n);
    (a.min(b), b)
}

/// Adds `amp · exp(-r² / 2σ²)` around (x, y) (pixel centres at +0.5), out to 3σ.
fn splat(map: &mut [f32], w: usize, h: usize, x: f64, y: f64, sigma: f64, amp: f32) {
    let reach = 3.0 * sigma;
    let (x0, x1) = clip(x - reach, x + reach, w);
    let (y0, y1) = clip(y - reach, y + reach, h);
    let inv = 1.0 / (2.0 * sigma * sigma);
    for py in y0..y1 {
        let dy = py as f64 + 0.5 - y;
        for px in x0..x1 {
            let dx = px as f64 + 0.5 - x;
            let r2 = dx * dx + dy * dy;
            if r2 < reach * reach {
                map[py * w + px] += amp * (-r2 * inv).exp() as f32;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn rng(seed: u64) -> Xoshiro256PlusPlus {
        Xoshiro256PlusPlus::seed_from_u64(seed)
    }

    #[test]
    fn smooth_noise_has_unit_variance_and_no_lattice() {
        // σ up to 5.9 px is filtered at full resolution, above on a lattice.
        for sigma in [1.5f32, 4.0, 9.0, 20.0] {
            let (w, h) = (320, 240);
            let (mut axes, mut diagonals) = (0.0, 0.0);
            for seed in 3..6 {
                let n = smooth_noise(&mut rng(seed), w, h, sigma);
                let mean = n.iter().sum::<f32>() / n.len() as f32;
                let var = n.iter().map(|v| (v - mean).powi(2)).sum::<f32>() / n.len() as f32;
                // Few independent features at large σ: the sample variance spreads.
                assert!(var > 0.5 && var < 1.5, "σ {sigma}: variance {var}");
                let (a, d) = gradient_energy_axes_diagonals(&n, w, h);
                axes += a;
                diagonals += d;
            }
            let ratio = axes / diagonals;
            eprintln!("smooth_noise σ {sigma}: axes / diagonals {ratio:.3} (3 maps pooled)");
            assert!(ratio > 0.85 && ratio < 1.18, "σ {sigma}: {ratio}");
        }
    }

    #[test]
    fn the_old_square_lattice_noise_fails_the_isotropy_measure() {
        // The measure can fail: value noise on a square lattice (the old
        // generator) has gradients concentrated along the axes.
        let (w, h) = (320, 240);
        let n = crate::sim::noise::value_noise(&mut rng(3), w, h, 4.0);
        let ratio = axis_diagonal_ratio(&n, w, h);
        eprintln!("value noise, cell 4: axis/diagonal {ratio:.3}");
        assert!(ratio > 1.5, "{ratio}");
    }

    #[test]
    fn spots_have_the_stated_sizes() {
        let spots = draw_spots(&mut rng(5), 640, 480, MM_PER_PIXEL);
        let d: Vec<f64> = spots.iter().map(|s| s.diameter_mm).collect();
        let n = d.len() as f64;
        assert!((150..=250).contains(&d.len()), "{} spots", d.len());
        assert!(d.iter().all(|&v| (0.3..=3.0).contains(&v)));
        let mut sorted = d.clone();
        sorted.sort_by(f64::total_cmp);
        let median = sorted[d.len() / 2];
        let mean_ln = d.iter().map(|v| v.ln()).sum::<f64>() / n;
        let sd_ln = (d.iter().map(|v| (v.ln() - mean_ln).powi(2)).sum::<f64>() / n).sqrt();
        eprintln!(
            "{} spots: diameter min {:.2} median {median:.2} max {:.2} mm, sd of ln {sd_ln:.2}",
            d.len(),
            sorted[0],
            sorted[d.len() - 1]
        );
        assert!((median - SPOT_MEDIAN_MM).abs() < 0.15, "{median}");
        // Truncation narrows the log-normal a little.
        assert!(sd_ln > 0.35 && sd_ln < 0.6, "{sd_ln}");
        assert!(sorted[0] < 0.45 && sorted[d.len() - 1] > 2.0);
    }

    #[test]
    fn a_painted_spot_is_as_wide_as_stated() {
        let (w, h) = (101, 101);
        let mut map = vec![0.0f32; w * h];
        let spot = Spot {
            x: 50.5,
            y: 50.5,
            diameter_mm: 2.0,
            aspect: 1.0,
            angle: 0.0,
            peak: 1.0,
        };
        paint_spots(&mut map, w, h, &[spot], 0.1);
        let row = &map[50 * w..51 * w];
        let above_half = row.iter().filter(|&&v| v >= 0.5).count();
        assert!(
            (19..=21).contains(&above_half),
            "{above_half} px above half"
        );
        assert!((row[50] - 1.0).abs() < 0.01 && row[0] == 0.0);
    }

    #[test]
    fn lines_are_thin_and_branch() {
        let (w, h) = (320, 240);
        let map = draw_lines(&mut rng(7), w, h, 0.1, &VESSELS);
        let max = map.iter().fold(0.0f32, |m, &v| m.max(v));
        let a = VESSELS.amplitude as f32;
        let covered = map.iter().filter(|&&v| v > 0.2 * a).count() as f64 / (w * h) as f64;
        eprintln!(
            "vessels: max {max:.3}, {:.1} % of the pixels",
            100.0 * covered
        );
        // Thin lines: a few per cent of the area, centre values near the amplitude.
        assert!(covered > 0.005 && covered < 0.08, "{covered}");
        // Crossings and forks add up.
        assert!(max > 0.7 * a && max < 3.0 * a, "{max}");
    }
}
