//! S-CIELAB: CIELAB after the eye's spatial blur (Zhang & Wandell, "A
//! spatial extension of CIELAB for digital color-image reproduction",
//! SID Symposium Digest 27, 1996; J. SID 5(1), 1997).
//!
//! The image goes to CIE XYZ, then to the opponent space of Poirson &
//! Wandell (1993): luminance, red–green, blue–yellow. Each opponent plane is
//! convolved with that channel's spatial response, a weighted sum of two or
//! three Gaussians whose widths are angles of the visual field, so the
//! filter depends on the viewing distance; then back to XYZ and CIELAB. A
//! halftone that the eye cannot resolve at that distance filters to its mean
//! colour, which is what a print is to be judged by.
//!
//! As in Zhang's reference code, each Gaussian is truncated to one degree of
//! visual angle and normalised to sum 1 there, and the weights sum to 1, so
//! each channel's kernel sums to 1 and a uniform image is unchanged. The
//! widths are full widths at half maximum; the reference samples its
//! Gaussians with a discrete variant of that definition.
//!
//! Hand-written: no crate implements S-CIELAB; the convolutions are
//! separable (`crate::filter`) and run on rayon.

use rayon::prelude::*;

use super::camera_model::CameraColorimetry;
use super::colorimetry::lab_of_xyz;
use crate::filter::{Edge, separable};

/// XYZ → opponent (luminance, red–green, blue–yellow), Poirson & Wandell
/// (1993) as tabulated in Zhang's S-CIELAB code.
const XYZ_TO_OPPONENT: [[f64; 3]; 3] = [
    [0.2787336, 0.7218031, -0.1065520],
    [-0.4487736, 0.2898056, 0.0771569],
    [0.0859513, -0.5899859, 0.5011089],
];

/// Each channel's spatial response: (full width at half maximum in degrees
/// of visual angle, weight) per Gaussian, weights normalised to sum 1
/// (Zhang & Wandell 1996, Table 1).
const RESPONSES: [&[(f64, f64)]; 3] = [
    &[(0.05, 1.00327), (0.225, 0.114416), (7.0, -0.117686)],
    &[(0.0685, 0.616725), (0.826, 0.383275)],
    &[(0.0920, 0.567885), (0.6451, 0.432115)],
];

/// The support of every kernel: one degree of visual angle.
const SUPPORT_DEGREES: f64 = 1.0;

/// Millimetres that one degree of visual angle spans at `distance_mm`.
pub fn mm_per_degree(distance_mm: f64) -> f64 {
    2.0 * distance_mm * (0.5f64).to_radians().tan()
}

/// One separable Gaussian of a channel's response: a 1-D kernel (odd
/// length, sums to 1) and its weight.
#[derive(Debug, Clone)]
struct Component {
    kernel: Vec<f64>,
    weight: f64,
}

/// The S-CIELAB filter for one sampling: pixels per degree of visual angle.
#[derive(Debug, Clone)]
pub struct Scielab {
    channels: [Vec<Component>; 3],
    /// Half the kernels' length, pixels.
    radius: usize,
}

impl Scielab {
    /// The filter for images sampled at `pixels_per_degree` (pixels per
    /// degree of visual angle, > 0: e.g. `mm_per_degree(400.0) / mm_per_px`).
    pub fn new(pixels_per_degree: f64) -> Self {
        let radius = ((SUPPORT_DEGREES * pixels_per_degree / 2.0).ceil() as usize).max(1);
        let channels = RESPONSES.map(|response| {
            response
                .iter()
                .map(|&(fwhm_degrees, weight)| Component {
                    kernel: gaussian(fwhm_degrees * pixels_per_degree, radius),
                    weight,
                })
                .collect()
        });
        Self { channels, radius }
    }

    /// Half the kernels' length, pixels: the rim the filter cannot fill.
    pub fn radius(&self) -> usize {
        self.radius
    }

    /// CIELAB (L* 100 = white, against `colorimetry`'s white) of every
    /// pixel after the filter, with `None` where the kernel's support
    /// reaches a pixel that is not `valid` or lies outside the image. `rgb`
    /// is camera linear RGB relative to white, row-major, taken to XYZ by
    /// `colorimetry`.
    pub fn lab(
        &self,
        rgb: &[[f32; 3]],
        valid: &[bool],
        width: usize,
        height: usize,
        colorimetry: &CameraColorimetry,
    ) -> Vec<Option<[f64; 3]>> {
        let n = width * height;
        debug_assert!(rgb.len() == n && valid.len() == n);
        let opponent: Vec<[f64; 3]> = rgb
            .par_iter()
            .zip(valid)
            .map(|(c, &ok)| {
                if !ok {
                    return [0.0; 3];
                }
                mul(&XYZ_TO_OPPONENT, colorimetry.xyz(*c))
            })
            .collect();
        let filtered: [Vec<f64>; 3] = std::array::from_fn(|c| {
            let plane: Vec<f64> = opponent.iter().map(|o| o[c]).collect();
            let mut sum = vec![0.0; n];
            for component in &self.channels[c] {
                let blurred = convolve_separable(&plane, width, height, &component.kernel);
                for (s, b) in sum.iter_mut().zip(blurred) {
                    *s += component.weight * b;
                }
            }
            sum
        });
        let interior = interior(valid, width, height, self.radius);
        let to_xyz = inverse(&XYZ_TO_OPPONENT);
        let white = colorimetry.white();
        (0..n)
            .into_par_iter()
            .map(|i| {
                interior[i].then(|| {
                    let xyz = mul(&to_xyz, [filtered[0][i], filtered[1][i], filtered[2][i]]);
                    lab_of_xyz(xyz, white)
                })
            })
            .collect()
    }
}

/// A Gaussian of the given full width at half maximum (pixels) sampled at
/// `-radius..=radius` and normalised to sum 1.
fn gaussian(fwhm_px: f64, radius: usize) -> Vec<f64> {
    let sigma = (fwhm_px / (2.0 * (2.0 * std::f64::consts::LN_2).sqrt())).max(1e-6);
    let r = radius as isize;
    let mut k: Vec<f64> = (-r..=r)
        .map(|x| (-0.5 * (x as f64 / sigma).powi(2)).exp())
        .collect();
    let total: f64 = k.iter().sum();
    k.iter_mut().for_each(|v| *v /= total);
    k
}

/// Rows then columns, zero outside the image (such pixels are outside the
/// interior anyway).
fn convolve_separable(plane: &[f64], width: usize, height: usize, kernel: &[f64]) -> Vec<f64> {
    separable(plane, width, height, kernel, Edge::Zero)
}

/// Pixels whose whole `(2r + 1)²` window lies inside the image and is valid
/// (a summed-area table of the invalid pixels).
fn interior(valid: &[bool], width: usize, height: usize, r: usize) -> Vec<bool> {
    let stride = width + 1;
    let mut table = vec![0u32; stride * (height + 1)];
    for y in 0..height {
        for x in 0..width {
            table[(y + 1) * stride + x + 1] = u32::from(!valid[y * width + x])
                + table[y * stride + x + 1]
                + table[(y + 1) * stride + x]
                - table[y * stride + x];
        }
    }
    (0..width * height)
        .map(|i| {
            let (x, y) = (i % width, i / width);
            if x < r || y < r || x + r >= width || y + r >= height {
                return false;
            }
            let (x0, y0, x1, y1) = (x - r, y - r, x + r + 1, y + r + 1);
            table[y1 * stride + x1] + table[y0 * stride + x0]
                == table[y0 * stride + x1] + table[y1 * stride + x0]
        })
        .collect()
}

fn mul(m: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|r| m[r][0] * v[0] + m[r][1] * v[1] + m[r][2] * v[2])
}

fn inverse(m: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let inv = nalgebra::Matrix3::from_fn(|r, c| m[r][c])
        .try_inverse()
        .expect("the opponent transform is invertible");
    std::array::from_fn(|r| std::array::from_fn(|c| inv[(r, c)]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::color::appearance::{delta_e00, lab_of_linear_rgb};

    #[test]
    fn the_separable_convolution_is_the_direct_sum_with_edges_left_out() {
        let (w, h) = (13, 9);
        let plane: Vec<f64> = (0..w * h).map(|i| ((i * 37 % 23) as f64).sin()).collect();
        let kernel = [0.1, 0.2, 0.4, 0.2, 0.1];
        let r = 2isize;
        let out = convolve_separable(&plane, w, h, &kernel);
        for y in 0..h as isize {
            for x in 0..w as isize {
                let mut direct = 0.0;
                for dy in -r..=r {
                    for dx in -r..=r {
                        let (u, v) = (x + dx, y + dy);
                        if (0..w as isize).contains(&u) && (0..h as isize).contains(&v) {
                            direct += kernel[(dx + r) as usize]
                                * kernel[(dy + r) as usize]
                                * plane[v as usize * w + u as usize];
                        }
                    }
                }
                let got = out[y as usize * w + x as usize];
                assert!(
                    (got - direct).abs() < 1e-12,
                    "({x}, {y}): {got} vs {direct}"
                );
            }
        }
    }

    #[test]
    fn every_channel_kernel_sums_to_one() {
        for ppd in [20.0, 74.5, 224.0] {
            let f = Scielab::new(ppd);
            for (c, channel) in f.channels.iter().enumerate() {
                for component in channel {
                    let s: f64 = component.kernel.iter().sum();
                    assert!((s - 1.0).abs() < 1e-12, "{ppd} channel {c}: {s}");
                    assert_eq!(component.kernel.len(), 2 * f.radius + 1);
                }
                // The 2-D kernel of a channel: sum of weight × (1-D sum)².
                let total: f64 = channel.iter().map(|k| k.weight).sum();
                assert!((total - 1.0).abs() < 1e-5, "{ppd} channel {c}: {total}");
            }
        }
    }

    #[test]
    fn a_uniform_image_is_unchanged_and_the_rim_is_excluded() {
        let (w, h) = (60, 40);
        let colour = [0.55f32, 0.38, 0.30];
        let f = Scielab::new(20.0); // radius 10 px
        let lab = f.lab(
            &vec![colour; w * h],
            &vec![true; w * h],
            w,
            h,
            &CameraColorimetry::ApproximateSrgb,
        );
        let want = lab_of_linear_rgb(colour);
        let inside: Vec<[f64; 3]> = lab.iter().flatten().copied().collect();
        assert_eq!(inside.len(), (w - 20) * (h - 20));
        for got in inside {
            assert!(delta_e00(got, want) < 1e-4, "{got:?} vs {want:?}");
        }
        // An invalid pixel takes its window out of the interior.
        let mut valid = vec![true; w * h];
        valid[20 * w + 30] = false;
        let lab = f.lab(
            &vec![colour; w * h],
            &valid,
            w,
            h,
            &CameraColorimetry::ApproximateSrgb,
        );
        assert!(lab[20 * w + 30].is_none() && lab[25 * w + 35].is_none());
        assert!(lab[20 * w + 41].is_some());
    }

    #[test]
    fn a_halftone_too_fine_to_see_matches_its_mean_colour() {
        // A 1-pixel checkerboard of ink and paper at 224 px per degree (a
        // 0.03 mm dot at 40 cm) against a uniform patch of its mean.
        let (w, h) = (300, 300);
        let (ink, paper) = ([0.1f32, 0.08, 0.06], [0.9f32, 0.88, 0.85]);
        let mean = [0.5f32, 0.48, 0.455];
        let checker: Vec<[f32; 3]> = (0..w * h)
            .map(|i| if (i % w + i / w) % 2 == 0 { ink } else { paper })
            .collect();
        let f = Scielab::new(224.0);
        let a = f.lab(
            &checker,
            &vec![true; w * h],
            w,
            h,
            &CameraColorimetry::ApproximateSrgb,
        );
        let b = f.lab(
            &vec![mean; w * h],
            &vec![true; w * h],
            w,
            h,
            &CameraColorimetry::ApproximateSrgb,
        );
        let centre = 150 * w + 150;
        let filtered = delta_e00(a[centre].unwrap(), b[centre].unwrap());
        let unfiltered = delta_e00(lab_of_linear_rgb(ink), lab_of_linear_rgb(mean));
        assert!(filtered < 0.5, "filtered ΔE00 {filtered}");
        assert!(unfiltered > 20.0, "unfiltered ΔE00 {unfiltered}");
    }

    #[test]
    fn one_degree_at_forty_centimetres_is_about_seven_millimetres() {
        assert!((mm_per_degree(400.0) - 6.981).abs() < 1e-3);
    }
}
