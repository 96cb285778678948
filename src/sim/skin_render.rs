//! Synthetic skin photos rendered with the spectral skin model
//! ([`super::skin_model`]): the tones, the dermis's lateral light transport
//! and the photograph.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::camera::Camera;
use super::skin::SkinMaps;
use super::skin_model::SkinModel;
use super::spectral::{BANDS, Spectrum};
use crate::filter::{Edge, Taps, gaussian_kernel, separable};

/// Skin tones of the synthetic skin photos: they differ in melanin (the
/// maps' concentration between the spots and the epidermis's melanosome
/// fraction per concentration). Melanosome fractions at the base
/// concentration: light 0.7 %, medium 3 %, dark 19 %; with the freckles
/// mean about 1.3 %, 3.6 % and 20 % (Jacques 1998 gives
/// 1.3–6.3 % for light-skinned adults, 11–16 % moderately and 18–43 %
/// darkly pigmented).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SkinTone {
    /// Melanin 0.05, melanosome fraction 0.002 + 0.10 per unit.
    Light,
    /// The default model: melanin 0.20, melanosome fraction 0.01 + 0.10 per unit.
    #[default]
    Medium,
    /// Melanin 0.60, melanosome fraction 0.10 + 0.15 per unit.
    Dark,
}

impl SkinTone {
    /// All tones, lightest first.
    pub const ALL: [SkinTone; 3] = [SkinTone::Light, SkinTone::Medium, SkinTone::Dark];

    /// The skin model of this tone.
    pub fn model(self) -> SkinModel {
        let m = SkinModel::default();
        match self {
            SkinTone::Light => SkinModel {
                melanin_fraction_base: 0.002,
                ..m
            },
            SkinTone::Medium => m,
            SkinTone::Dark => SkinModel {
                melanin_fraction_base: 0.10,
                melanin_fraction_per_unit: 0.15,
                ..m
            },
        }
    }

    /// Melanin concentration of the skin between the spots (model units).
    pub fn melanin_base(self) -> f32 {
        match self {
            SkinTone::Light => 0.05,
            SkinTone::Medium => 0.20,
            SkinTone::Dark => 0.60,
        }
    }

    /// Its name, as `simulate skin --tone` takes it.
    pub fn name(self) -> &'static str {
        match self {
            SkinTone::Light => "light",
            SkinTone::Medium => "medium",
            SkinTone::Dark => "dark",
        }
    }
}

/// A photographed synthetic skin: the photo, its references and the truth.
pub struct SkinPhoto {
    /// Width, pixels.
    pub width: usize,
    /// Height, pixels.
    pub height: usize,
    /// The polarised skin photo, 16-bit RGB (12-bit data).
    pub skin: Vec<u16>,
    /// White reference (the reflector of [`crate::sim::print_photo::REFERENCE_REFLECTANCE`]).
    pub white: Vec<u16>,
    /// Dark frame.
    pub dark: Vec<u16>,
    /// The maps it was rendered from.
    pub maps: SkinMaps,
    /// The skin model it was rendered with.
    pub model: SkinModel,
    /// The tone it was made as, where it was made by [`simulate_skin_tone`].
    pub tone: Option<SkinTone>,
    /// The dermis's point-spread per band, σ in mm (see [`SkinModel::dermis_psf_sigma_mm`]).
    pub dermis_psf_sigma_mm: Spectrum,
}

/// The noise-free linear camera RGB (relative to white, 0..1, no shading)
/// of `maps` (`w` x `h`, row-major), with the dermis's lateral light
/// transport: per band, `R(x) = T(x) · [G_σ * (T R_derm)](x)`, light
/// entering through the epidermis (`T`, one way) at x', spread in the dermis
/// by the Gaussian `G_σ` of [`SkinModel::dermis_psf_sigma_mm`] (σ at the
/// maps' mean hemoglobin, in pixels of `maps.mm_per_pixel`; mirrored at the
/// image edges) and leaving through the epidermis at x. A uniform patch
/// gives [`SkinModel::reflectance`]. Returns the RGB and the σ used (mm).
pub fn skin_rgb(
    maps: &SkinMaps,
    w: usize,
    h: usize,
    model: &SkinModel,
    camera: &Camera,
) -> (Vec<[f32; 3]>, Spectrum) {
    let n = w * h;
    let sp = model.spectra();
    let mean_h = maps.hemoglobin.iter().map(|&v| v as f64).sum::<f64>() / n.max(1) as f64;
    let sigma_mm = model.dermis_psf_sigma_mm(&sp, mean_h);
    // The camera integrates linearly: its RGB is a weighted sum of the bands.
    let weights: Vec<[f64; 3]> = (0..BANDS)
        .map(|b| {
            let mut e = [0.0; BANDS];
            e[b] = 1.0;
            camera.rgb_of(&e)
        })
        .collect();
    let fractions: Vec<(f64, f64)> = (0..n)
        .map(|i| {
            (
                model.melanin_fraction(maps.melanin[i] as f64),
                model.blood_fraction(maps.hemoglobin[i] as f64),
            )
        })
        .collect();
    let mut rgb = vec![[0.0f32; 3]; n];
    let (mut t, mut q) = (vec![0.0f32; n], vec![0.0f32; n]);
    for b in 0..BANDS {
        t.par_iter_mut()
            .zip(q.par_iter_mut())
            .zip(fractions.par_iter())
            .for_each(|((t, q), &(f, bl))| {
                let (tb, rd) = model.layers(&sp, b, f, bl);
                *t = tb as f32;
                *q = (tb * rd) as f32;
            });
        let q = blur(
            &q,
            w,
            h,
            &dermis_psf_kernel(sigma_mm[b] / maps.mm_per_pixel),
        );
        let wt = weights[b].map(|v| v as f32);
        rgb.par_iter_mut()
            .zip(t.par_iter().zip(q.par_iter()))
            .for_each(|(px, (&t, &q))| {
                for c in 0..3 {
                    px[c] += wt[c] * t * q;
                }
            });
    }
    (rgb, sigma_mm)
}

/// The dermis's point-spread along one axis, σ `sigma_px` pixels: a sampled
/// Gaussian out to ⌈3σ⌉ that sums to 1 (so the 2-D kernel, its square,
/// sums to 1 too and the blur keeps the remitted energy); one tap for σ < 0.2 px.
pub fn dermis_psf_kernel(sigma_px: f64) -> Vec<f32> {
    if sigma_px < 0.2 {
        return vec![1.0];
    }
    gaussian_kernel((sigma_px as f32) as f64, Taps::F32)
}

/// Separable convolution of a `w` x `h` plane with `kernel` along both axes,
/// mirrored at the edges.
fn blur(plane: &[f32], w: usize, h: usize, kernel: &[f32]) -> Vec<f32> {
    if kernel.len() == 1 {
        return plane.to_vec();
    }
    separable(plane, w, h, kernel, Edge::Mirror)
}

/// Renders `maps` with the spectral model (see [`skin_rgb`]) and
/// photographs it (cross-polarised).
pub fn photograph_skin(
    maps: SkinMaps,
    w: usize,
    h: usize,
    model: &SkinModel,
    camera: &Camera,
    seed: u64,
) -> SkinPhoto {
    let mut cam = camera.clone();
    cam.width = w;
    cam.height = h;
    cam.cross_polarised = true;
    let (rgb, dermis_psf_sigma_mm) = skin_rgb(&maps, w, h, model, &cam);
    let pixel = |x: f64, y: f64| (y as usize).min(h - 1) * w + (x as usize).min(w - 1);
    let skin = cam.capture(seed.wrapping_add(1), |x, y| {
        let i = pixel(x, y);
        let shade = (-(maps.shading[i] as f64)).exp();
        (rgb[i].map(|v| v as f64 * shade), 0.0)
    });
    let reference = cam.rgb_of(&crate::sim::spectral::flat(
        crate::sim::print_photo::REFERENCE_REFLECTANCE,
    ));
    let white = cam.capture(seed.wrapping_add(2), |_, _| (reference, 0.0));
    let mut dark_cam = cam.clone();
    dark_cam.exposure = 0.0;
    let dark = dark_cam.capture(seed.wrapping_add(3), |_, _| ([0.0; 3], 0.0));
    SkinPhoto {
        width: w,
        height: h,
        skin,
        white,
        dark,
        maps,
        model: model.clone(),
        tone: None,
        dermis_psf_sigma_mm,
    }
}

/// The default synthetic skin photo: [`simulate_skin_tone`] of the medium tone.
pub fn simulate_skin(width: usize, height: usize, seed: u64) -> SkinPhoto {
    simulate_skin_tone(width, height, seed, SkinTone::Medium)
}

/// The maps of [`simulate_skin_tone`]: palm-like (see
/// [`crate::sim::skin::skin_maps_with`]; 0.1 mm per pixel, shading 0.25 at
/// the corners, redness 0.35) with the tone's melanin.
pub fn tone_maps(width: usize, height: usize, seed: u64, tone: SkinTone) -> SkinMaps {
    let mut rng = <rand_xoshiro::Xoshiro256PlusPlus as rand::SeedableRng>::seed_from_u64(seed);
    super::skin::skin_maps_with(
        &mut rng,
        width,
        height,
        &super::skin::MapOptions {
            mm_per_pixel: super::skin_texture::MM_PER_PIXEL,
            melanin_base: tone.melanin_base(),
            shading: 0.25,
            redness: 0.35,
        },
    )
}

/// A synthetic skin photo of a tone: [`tone_maps`], the tone's model, the
/// industrial camera's optics and light with the studio sensor noise
/// ([`super::noise::SensorNoise::studio_14bit`]).
pub fn simulate_skin_tone(width: usize, height: usize, seed: u64, tone: SkinTone) -> SkinPhoto {
    let maps = tone_maps(width, height, seed, tone);
    let mut camera = Camera::industrial_20mp();
    camera.noise = super::noise::SensorNoise::studio_14bit();
    let mut photo = photograph_skin(maps, width, height, &tone.model(), &camera, seed);
    photo.tone = Some(tone);
    photo
}

#[cfg(test)]
mod tests {
    use super::*;

    fn uniform_maps(w: usize, h: usize, c_m: f32, c_h: f32) -> SkinMaps {
        SkinMaps {
            melanin: vec![c_m; w * h],
            hemoglobin: vec![c_h; w * h],
            shading: vec![0.0; w * h],
            mm_per_pixel: 0.1,
            spots: Vec::new(),
        }
    }

    #[test]
    fn lateral_transport_keeps_uniform_skin_and_blurs_red_edges_most() {
        let cam = Camera::industrial_20mp();
        let m = SkinModel::default();
        let (w, h) = (120, 4);
        // A uniform patch renders as the patch's reflectance.
        let (rgb, _) = skin_rgb(&uniform_maps(w, h, 0.3, 0.3), w, h, &m, &cam);
        let want = cam.rgb_of(&m.reflectance(&m.spectra(), 0.3, 0.3));
        for c in 0..3 {
            assert!(
                (rgb[2 * w + 60][c] as f64 - want[c]).abs() < 1e-4,
                "{rgb:?} {want:?}"
            );
        }
        // A hemoglobin step: the red edge is wider than the blue.
        let mut maps = uniform_maps(w, h, 0.3, 0.1);
        for y in 0..h {
            for x in w / 2..w {
                maps.hemoglobin[y * w + x] = 0.8;
            }
        }
        let (rgb, _) = skin_rgb(&maps, w, h, &m, &cam);
        let width = |c: usize| {
            let row: Vec<f64> = (0..w).map(|x| rgb[2 * w + x][c] as f64).collect();
            let (a, b) = (row[0], row[w - 1]);
            let frac = |v: f64| (v - a) / (b - a);
            row.iter()
                .filter(|&&v| (0.1..0.9).contains(&frac(v)))
                .count()
        };
        let (wr, wb) = (width(0), width(2));
        eprintln!("10-90 % edge width: red {wr} px, blue {wb} px");
        assert!(wr >= 2 * wb.max(1) && wr >= 6, "red {wr}, blue {wb}");
    }

    #[test]
    fn photos_are_deterministic_by_seed() {
        let (a, b, c) = (
            simulate_skin(48, 32, 5),
            simulate_skin(48, 32, 5),
            simulate_skin(48, 32, 6),
        );
        assert_eq!(a.skin, b.skin);
        assert_eq!(a.maps.melanin, b.maps.melanin);
        assert_ne!(a.skin, c.skin);
        assert_ne!(a.maps.hemoglobin, c.maps.hemoglobin);
    }

    #[test]
    fn tones_are_ordered_light_to_dark() {
        let cam = Camera::industrial_20mp();
        let (w, h) = (160, 120);
        let mut last = f64::INFINITY;
        for tone in SkinTone::ALL {
            let maps = tone_maps(w, h, 2026, tone);
            let (rgb, _) = skin_rgb(&maps, w, h, &tone.model(), &cam);
            let mean: [f64; 3] = std::array::from_fn(|c| {
                rgb.iter().map(|p| p[c] as f64).sum::<f64>() / rgb.len() as f64
            });
            // Relative luminance of the linear camera RGB (Rec. 709 weights);
            // L* is monotonic in it.
            let y = 0.2126 * mean[0] + 0.7152 * mean[1] + 0.0722 * mean[2];
            let lightness = 116.0 * y.cbrt() - 16.0;
            eprintln!(
                "{} skin: mean RGB {mean:.3?}, L* ≈ {lightness:.1}",
                tone.name()
            );
            assert!(
                lightness < last - 3.0,
                "{}: {lightness} vs {last}",
                tone.name()
            );
            assert!(mean[0] > mean[1] && mean[1] > mean[2], "{mean:?}");
            last = lightness;
        }
    }

    #[test]
    fn the_medium_tone_is_the_default_model() {
        let (d, m) = (SkinModel::default(), SkinTone::Medium.model());
        assert_eq!(
            serde_json::to_string(&d).ok(),
            serde_json::to_string(&m).ok()
        );
        assert_eq!(SkinTone::default(), SkinTone::Medium);
    }
}
