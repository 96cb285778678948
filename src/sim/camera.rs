//! The virtual camera: illuminant, RGB sensitivities, exposure, lighting
//! fall-off, glare, sensor noise, and where the scene lands in the frame.

use nalgebra::{Matrix3, Vector3};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::noise::SensorNoise;
use super::spectral::{D65, Spectrum, add, gaussian};

/// A camera and its light.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Camera {
    /// Frame width, pixels.
    pub width: usize,
    /// Frame height, pixels.
    pub height: usize,
    /// Illuminant spectral power (relative).
    pub illuminant: Spectrum,
    /// R, G, B spectral sensitivities (relative).
    pub sensitivities: [Spectrum; 3],
    /// Linear camera value of a perfect white reflector at the frame centre,
    /// fraction of full scale (0..1).
    pub exposure: f64,
    /// Relative fall-off at the frame corners, `1 - v r²` (r = 1 at the corner), e.g. 0.25.
    pub vignetting: f64,
    /// Relative left-to-right lighting gradient, e.g. 0.08 (the light is to one side).
    pub lighting_gradient: f64,
    /// Cross-polarisers on lens and lights remove the specular surface reflection.
    pub cross_polarised: bool,
    /// Specular reflectance of the print surface seen without polarisers.
    pub glare_strength: f64,
    /// Dark level added to every frame, fraction of full scale.
    pub black_level: f64,
    /// Sensor noise and bit depth.
    pub noise: SensorNoise,
    /// The lens's point spread: Gaussian standard deviation, pixels (a
    /// sharp lens stopped down with the demosaicing's own blur, about half
    /// a pixel). Each pixel also integrates the image over its whole
    /// footprint (fill factor 1).
    #[serde(default = "default_lens_blur_px")]
    pub lens_blur_px: f64,
}

fn default_lens_blur_px() -> f64 {
    0.5
}

impl Camera {
    /// A 20 Mpx industrial camera (5472 x 3648) under D65-like light with
    /// smooth overlapping RGB sensitivities (peaks 615, 535, 455 nm, widths
    /// typical of CMOS Bayer filters), cross-polarised.
    pub fn industrial_20mp() -> Self {
        Self {
            width: 5472,
            height: 3648,
            illuminant: D65,
            sensitivities: [
                add(&gaussian(615.0, 25.0, 1.0), &gaussian(450.0, 25.0, 0.02)),
                add(&gaussian(535.0, 38.0, 1.0), &gaussian(610.0, 30.0, 0.08)),
                add(&gaussian(455.0, 30.0, 1.0), &gaussian(530.0, 30.0, 0.08)),
            ],
            exposure: 0.85,
            vignetting: 0.25,
            lighting_gradient: 0.08,
            cross_polarised: true,
            glare_strength: 0.04,
            black_level: 0.004,
            noise: SensorNoise::industrial_12bit(),
            lens_blur_px: default_lens_blur_px(),
        }
    }

    /// Camera RGB of a spectral reflectance relative to a perfect white
    /// reflector: `Σ E S_c R / Σ E S_c` per channel (0..1).
    pub fn rgb_of(&self, reflectance: &Spectrum) -> [f64; 3] {
        self.band_weights().rgb_of(reflectance)
    }

    /// The weights `E S_c / Σ E S_c` of [`Self::rgb_of`], computed once for
    /// many spectra.
    pub fn band_weights(&self) -> BandWeights {
        BandWeights(std::array::from_fn(|c| {
            let w: Spectrum =
                std::array::from_fn(|b| self.illuminant[b] * self.sensitivities[c][b]);
            let sum: f64 = w.iter().sum();
            w.map(|v| v / sum)
        }))
    }

    /// Relative irradiance at pixel (x, y): vignetting and the lighting gradient.
    pub fn illumination(&self, x: f64, y: f64) -> f64 {
        let (cx, cy) = (self.width as f64 / 2.0, self.height as f64 / 2.0);
        let r2 = ((x - cx).powi(2) + (y - cy).powi(2)) / (cx * cx + cy * cy);
        (1.0 - self.vignetting * r2)
            * (1.0 + self.lighting_gradient * (x / self.width as f64 - 0.5))
    }

    /// Takes a frame of a scene: `scene(x, y)` gives the linear RGB relative
    /// to white (0..1) and the specular share (0..1) at the pixel centre. The
    /// camera applies illumination, exposure, glare (without polarisers),
    /// the black level, noise and quantisation. Rows are seeded from `seed`
    /// and the row index, so the frame is the same whatever the thread count.
    pub fn capture<F>(&self, seed: u64, scene: F) -> Vec<u16>
    where
        F: Fn(f64, f64) -> ([f64; 3], f64) + Sync,
    {
        let mut out = vec![0u16; self.width * self.height * 3];
        out.par_chunks_mut(self.width * 3)
            .enumerate()
            .for_each(|(y, row)| {
                let mut rng = Xoshiro256PlusPlus::seed_from_u64(
                    seed ^ (y as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15),
                );
                for x in 0..self.width {
                    let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                    let (rgb, specular) = scene(px, py);
                    let light = self.illumination(px, py) * self.exposure;
                    let glare = if self.cross_polarised {
                        0.0
                    } else {
                        self.glare_strength * specular
                    };
                    for c in 0..3 {
                        let signal = light * (rgb[c] + glare) + self.black_level;
                        row[3 * x + c] = self.noise.capture(&mut rng, signal as f32);
                    }
                }
            });
        out
    }
}

/// Per channel, each band's share of a camera's response to a perfect white.
#[derive(Debug, Clone, Copy)]
pub struct BandWeights(pub [Spectrum; 3]);

impl BandWeights {
    /// Camera RGB relative to a perfect white (0..1).
    pub fn rgb_of(&self, reflectance: &Spectrum) -> [f64; 3] {
        std::array::from_fn(|c| self.0[c].iter().zip(reflectance).map(|(w, r)| w * r).sum())
    }
}

/// A plane-to-image homography: chart millimetres to photo pixels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Homography {
    /// Row-major 3x3 matrix, `[u v w]^T = H [x_mm y_mm 1]^T`, pixel = (u/w, v/w).
    pub matrix: [[f64; 3]; 3],
}

/// How the chart is placed in the frame.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Placement {
    /// Rotation, degrees (any angle), counter-clockwise in the image.
    pub rotation_deg: f64,
    /// The chart's longer side as a fraction of the frame's shorter side (0.3..1).
    pub fill: f64,
    /// Perspective tilt: relative size difference between the chart's top and bottom edges (e.g. 0.03).
    pub tilt: f64,
    /// Offset of the chart centre from the frame centre, fraction of the frame's shorter side.
    pub offset: [f64; 2],
}

impl Default for Placement {
    fn default() -> Self {
        Self {
            rotation_deg: 7.0,
            fill: 0.85,
            tilt: 0.03,
            offset: [0.02, -0.015],
        }
    }
}

impl Homography {
    /// The homography that places a `width_mm x height_mm` chart in a frame.
    pub fn place(width_mm: f64, height_mm: f64, frame: (usize, usize), p: &Placement) -> Self {
        let short = frame.0.min(frame.1) as f64;
        let scale = p.fill * short / width_mm.max(height_mm);
        // Centre the chart at the origin, tilt (a projective keystone along y), scale, rotate, move.
        let centre = Matrix3::new(
            1.0,
            0.0,
            -width_mm / 2.0,
            0.0,
            1.0,
            -height_mm / 2.0,
            0.0,
            0.0,
            1.0,
        );
        let keystone = Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, p.tilt / height_mm, 1.0);
        let (s, c) = p.rotation_deg.to_radians().sin_cos();
        let similarity = Matrix3::new(
            scale * c,
            scale * s,
            frame.0 as f64 / 2.0 + p.offset[0] * short,
            -scale * s,
            scale * c,
            frame.1 as f64 / 2.0 + p.offset[1] * short,
            0.0,
            0.0,
            1.0,
        );
        let h = similarity * keystone * centre;
        Self {
            matrix: std::array::from_fn(|r| std::array::from_fn(|k| h[(r, k)])),
        }
    }

    fn as_matrix(&self) -> Matrix3<f64> {
        Matrix3::from_fn(|r, c| self.matrix[r][c])
    }

    /// Chart mm to photo pixels.
    pub fn apply(&self, x_mm: f64, y_mm: f64) -> [f64; 2] {
        let v = self.as_matrix() * Vector3::new(x_mm, y_mm, 1.0);
        [v[0] / v[2], v[1] / v[2]]
    }

    /// The inverse mapping (photo pixels to chart mm), or `None` when singular.
    pub fn inverse(&self) -> Option<Self> {
        let inv = self.as_matrix().try_inverse()?;
        Some(Self {
            matrix: std::array::from_fn(|r| std::array::from_fn(|k| inv[(r, k)])),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::spectral::flat;
    use super::*;

    #[test]
    fn white_reference_flat_fields_to_one() {
        let mut cam = Camera::industrial_20mp();
        cam.width = 200;
        cam.height = 150;
        let white = cam.rgb_of(&flat(0.95));
        let w = cam.capture(1, |_, _| (white, 0.0));
        let d = cam.capture(2, |_, _| ([0.0; 3], 0.0));
        let w2 = cam.capture(3, |_, _| (white, 0.0));
        // (W2 - D) / (W - D): ~1 everywhere within the noise (two frames).
        let ratios: Vec<f64> = (0..w.len())
            .map(|i| (w2[i] as f64 - d[i] as f64) / (w[i] as f64 - d[i] as f64))
            .collect();
        let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
        let sd =
            (ratios.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / ratios.len() as f64).sqrt();
        assert!((mean - 1.0).abs() < 0.002, "{mean}");
        assert!(sd < 0.02, "{sd}");
        // Vignetting is really there in the raw frame.
        let centre = w[(75 * 200 + 100) * 3 + 1] as f64;
        let corner = w[(200 + 1) * 3 + 1] as f64;
        assert!(corner < 0.85 * centre, "{corner} vs {centre}");
    }

    #[test]
    fn homography_round_trips_and_places_the_chart_in_frame() {
        let h = Homography::place(199.0, 199.0, (5472, 3648), &Placement::default());
        let inv = h.inverse().unwrap();
        for (x, y) in [(0.0, 0.0), (199.0, 0.0), (100.0, 50.0), (199.0, 199.0)] {
            let [u, v] = h.apply(x, y);
            assert!(
                (0.0..5472.0).contains(&u) && (0.0..3648.0).contains(&v),
                "({x},{y}) -> ({u},{v})"
            );
            let [bx, by] = inv.apply(u, v);
            assert!((bx - x).abs() < 1e-9 && (by - y).abs() < 1e-9);
        }
    }

    #[test]
    fn same_seed_same_frame() {
        let mut cam = Camera::industrial_20mp();
        cam.width = 50;
        cam.height = 40;
        let f = |_: f64, _: f64| ([0.5, 0.4, 0.3], 0.0);
        assert_eq!(cam.capture(9, f), cam.capture(9, f));
        assert_ne!(cam.capture(9, f), cam.capture(10, f));
    }
}
