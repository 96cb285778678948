//! Per-pixel decomposition `[c_m, c_h, k] = M^-1 (d - e)`, `M = [s_m s_h (1,1,1)]`
//! (Tsumura et al. 2003, eq. 3), and the component images of Fig. 1 of the
//! paper: `exp(-c_m s_m)`, `exp(-c_h s_h)` and `exp(-k)`, relative to white.

use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;

use super::basis::PigmentBasis;

/// Pixels per parallel work item: large enough to amortise scheduling, small
/// enough to balance two to sixteen cores.
const CHUNK: usize = 1 << 15;

/// Pixels whose densities are gathered before they are solved: three
/// channel planes of this many f32 stay in L1, and the solve over them
/// vectorises (measured on 12 Mpx: 3x faster than solving per pixel).
const BLOCK: usize = 512;

/// A source of per-pixel optical densities (R, G, B, natural-log units).
///
/// A NaN in any channel marks the pixel as masked; it then decomposes to NaN.
pub trait DensitySource: Sync {
    /// Number of pixels.
    fn len(&self) -> usize;
    /// True when there are no pixels.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Density of pixel `index` (row-major), NaN where masked.
    fn density(&self, index: usize) -> [f32; 3];
    /// Densities of pixels `start..start + n` (n = each plane's length), one
    /// plane per channel. Sources with a faster loop than per-pixel calls
    /// override it.
    fn densities_into(&self, start: usize, planes: [&mut [f32]; 3]) {
        let [r, g, b] = planes;
        for (i, ((r, g), b)) in r.iter_mut().zip(g).zip(b).enumerate() {
            [*r, *g, *b] = self.density(start + i);
        }
    }
}

impl DensitySource for [[f32; 3]] {
    fn len(&self) -> usize {
        <[[f32; 3]]>::len(self)
    }
    #[inline]
    fn density(&self, index: usize) -> [f32; 3] {
        self[index]
    }
}

impl DensitySource for Vec<[f32; 3]> {
    fn len(&self) -> usize {
        <[[f32; 3]]>::len(self)
    }
    #[inline]
    fn density(&self, index: usize) -> [f32; 3] {
        self[index]
    }
}

/// Concentration maps of an image, row-major, NaN where masked.
#[derive(Debug, Clone)]
pub struct PigmentMaps {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Melanin concentration `c_m`, density units along the unit vector.
    pub melanin: Vec<f32>,
    /// Hemoglobin concentration `c_h`, density units along the unit vector.
    pub hemoglobin: Vec<f32>,
    /// Shading `k`, density units (positive = darker than the origin).
    pub shading: Vec<f32>,
}

/// One of the three component images.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Component {
    /// `exp(-c_m s_m)`: the melanin-only colour.
    Melanin,
    /// `exp(-c_h s_h)`: the hemoglobin-only colour.
    Hemoglobin,
    /// `exp(-k)`: shading as grey.
    Shading,
}

impl PigmentMaps {
    /// The rectangle `roi` of the maps; `None` when it is not inside them.
    pub fn crop(&self, roi: &crate::roi::Roi) -> Option<PigmentMaps> {
        roi.fits(self.width, self.height).then(|| PigmentMaps {
            width: roi.w,
            height: roi.h,
            melanin: roi.cut(&self.melanin, self.width),
            hemoglobin: roi.cut(&self.hemoglobin, self.width),
            shading: roi.cut(&self.shading, self.width),
        })
    }

    /// Number of masked (NaN) pixels.
    pub fn masked_count(&self) -> usize {
        self.melanin.par_iter().filter(|v| v.is_nan()).count()
    }

    /// Linear RGB (relative to white, 0..∞, 1 = white) of a component image,
    /// row-major; masked pixels are NaN.
    pub fn component_image(&self, basis: &PigmentBasis, which: Component) -> Vec<[f32; 3]> {
        let (map, vector) = match which {
            Component::Melanin => (&self.melanin, basis.melanin),
            Component::Hemoglobin => (&self.hemoglobin, basis.hemoglobin),
            Component::Shading => (&self.shading, [1.0; 3]),
        };
        let s = vector.map(|x| x as f32);
        map.par_iter()
            .map(|&c| [0, 1, 2].map(|k| (-c * s[k]).exp()))
            .collect()
    }
}

/// The inverse mixing matrix of a basis, ready for the per-pixel solve.
#[derive(Debug, Clone, Copy)]
pub struct Decomposer {
    /// Rows of `M^-1`. The hot loop computes in double precision: the rows of
    /// `M^-1` have entries up to ~10, which would amplify single-precision
    /// rounding past 1e-6, and the loop is memory-bound either way.
    inverse: [[f64; 3]; 3],
    /// `M^-1 e`, subtracted after the product.
    offset: [f64; 3],
    inverse_f64: Matrix3<f64>,
    origin: Vector3<f64>,
}

impl Decomposer {
    /// Precomputes `M^-1` for a validated basis (its condition number is
    /// bounded by validation, so the inverse exists).
    pub fn new(basis: &PigmentBasis) -> Self {
        let inv = basis
            .mixing_matrix()
            .try_inverse()
            .unwrap_or_else(Matrix3::identity);
        let origin = Vector3::from(basis.origin);
        let off = inv * origin;
        Self {
            inverse: [0, 1, 2].map(|r| [0, 1, 2].map(|c| inv[(r, c)])),
            offset: [0, 1, 2].map(|r| off[r]),
            inverse_f64: inv,
            origin,
        }
    }

    /// `[c_m, c_h, k]` of one density (NaN in, NaN out).
    #[inline(always)]
    pub fn concentrations(&self, d: [f32; 3]) -> [f32; 3] {
        let m = &self.inverse;
        let d = d.map(f64::from);
        [0, 1, 2]
            .map(|r| (m[r][0] * d[0] + m[r][1] * d[1] + m[r][2] * d[2] - self.offset[r]) as f32)
    }

    /// `[c_m, c_h, k]` of one density in double precision.
    pub fn concentrations_f64(&self, d: [f64; 3]) -> [f64; 3] {
        (self.inverse_f64 * (Vector3::from(d) - self.origin)).into()
    }

    /// Decomposes every pixel of an image, in parallel.
    ///
    /// `width * height` must equal `source.len()`; a mismatch is a bug in the
    /// caller and is reported by a panic in debug builds only.
    pub fn decompose<S: DensitySource + ?Sized>(
        &self,
        width: usize,
        height: usize,
        source: &S,
    ) -> PigmentMaps {
        let n = source.len();
        debug_assert_eq!(width * height, n);
        let mut maps = PigmentMaps {
            width,
            height,
            melanin: vec![0.0; n],
            hemoglobin: vec![0.0; n],
            shading: vec![0.0; n],
        };
        let (m, o) = (&self.inverse, &self.offset);
        maps.melanin
            .par_chunks_mut(CHUNK)
            .zip(maps.hemoglobin.par_chunks_mut(CHUNK))
            .zip(maps.shading.par_chunks_mut(CHUNK))
            .enumerate()
            .for_each(|(chunk, ((mel, hem), sha))| {
                let mut planes = [[0.0f32; BLOCK]; 3];
                let blocks = mel
                    .chunks_mut(BLOCK)
                    .zip(hem.chunks_mut(BLOCK))
                    .zip(sha.chunks_mut(BLOCK));
                for (block, ((mel, hem), sha)) in blocks.enumerate() {
                    let n = mel.len();
                    let [r, g, b] = &mut planes;
                    source.densities_into(
                        chunk * CHUNK + block * BLOCK,
                        [&mut r[..n], &mut g[..n], &mut b[..n]],
                    );
                    // The same arithmetic as `concentrations`, over planes.
                    for i in 0..n {
                        let d = [r[i], g[i], b[i]].map(f64::from);
                        let c = |row: usize| {
                            (m[row][0] * d[0] + m[row][1] * d[1] + m[row][2] * d[2] - o[row]) as f32
                        };
                        mel[i] = c(0);
                        hem[i] = c(1);
                        sha[i] = c(2);
                    }
                }
            });
        maps
    }
}

/// Recomposes a density from concentrations: `d = c_m s_m + c_h s_h + k 1 + e`.
pub fn recompose(basis: &PigmentBasis, c: [f64; 3]) -> [f64; 3] {
    (basis.mixing_matrix() * Vector3::from(c) + Vector3::from(basis.origin)).into()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pigment::basis::tests::reference_basis as basis;

    #[test]
    fn decompose_then_recompose_returns_the_densities() {
        let b = basis();
        let dec = Decomposer::new(&b);
        for d in [
            [0.5, 0.7, 1.1],
            [0.1, 0.2, 0.3],
            [2.0, 1.0, 0.5],
            [-0.3, 0.0, 0.4],
        ] {
            let c = dec.concentrations_f64(d);
            let back = recompose(&b, c);
            for k in 0..3 {
                assert!((back[k] - d[k]).abs() < 1e-12, "{d:?} -> {c:?} -> {back:?}");
            }
        }
    }

    #[test]
    fn known_concentrations_are_recovered_in_single_precision() {
        let b = basis();
        let dec = Decomposer::new(&b);
        let truth = [[0.3, 0.1, 0.05], [0.0, 0.0, 0.0], [1.2, 0.7, -0.2]];
        let densities: Vec<[f32; 3]> = truth
            .iter()
            .map(|&c| recompose(&b, c).map(|x| x as f32))
            .collect();
        let maps = dec.decompose(3, 1, &densities);
        for (i, c) in truth.iter().enumerate() {
            assert!((maps.melanin[i] as f64 - c[0]).abs() < 1e-5);
            assert!((maps.hemoglobin[i] as f64 - c[1]).abs() < 1e-5);
            assert!((maps.shading[i] as f64 - c[2]).abs() < 1e-5);
        }
    }

    #[test]
    fn added_shading_leaves_the_pigment_maps_unchanged() {
        let b = basis();
        let dec = Decomposer::new(&b);
        let truth: Vec<[f64; 3]> = (0..1000)
            .map(|i| {
                [
                    0.001 * i as f64,
                    0.8 - 0.0007 * i as f64,
                    0.3 * ((i as f64) * 0.1).sin(),
                ]
            })
            .collect();
        let plain: Vec<[f32; 3]> = truth
            .iter()
            .map(|&c| recompose(&b, c).map(|x| x as f32))
            .collect();
        let shaded: Vec<[f32; 3]> = truth
            .iter()
            .enumerate()
            .map(|(i, &c)| recompose(&b, c).map(|x| (x + 0.4 * (i as f64 / 1000.0)) as f32))
            .collect();
        let a = dec.decompose(1000, 1, &plain);
        let s = dec.decompose(1000, 1, &shaded);
        let worst = (0..1000)
            .map(|i| {
                (a.melanin[i] - s.melanin[i])
                    .abs()
                    .max((a.hemoglobin[i] - s.hemoglobin[i]).abs())
            })
            .fold(0.0f32, f32::max);
        assert!(worst < 1e-6, "pigment maps moved by {worst}");
        assert!((s.shading[999] - a.shading[999] - 0.3996).abs() < 1e-5);
    }

    #[test]
    fn masked_pixels_stay_masked_and_are_counted() {
        let dec = Decomposer::new(&basis());
        let densities = vec![[0.5, 0.5, 0.5], [f32::NAN, 0.5, 0.5], [0.4, 0.6, 0.8]];
        let maps = dec.decompose(3, 1, &densities);
        assert!(
            maps.melanin[1].is_nan() && maps.hemoglobin[1].is_nan() && maps.shading[1].is_nan()
        );
        assert_eq!(maps.masked_count(), 1);
    }

    #[test]
    fn component_images_are_white_at_zero_concentration() {
        let b = basis();
        let maps = PigmentMaps {
            width: 2,
            height: 1,
            melanin: vec![0.0, 1.0],
            hemoglobin: vec![0.0, 0.0],
            shading: vec![0.0, 0.0],
        };
        let mel = maps.component_image(&b, Component::Melanin);
        assert_eq!(mel[0], [1.0, 1.0, 1.0]);
        // Melanin absorbs blue most: the pigmented pixel is darkest in B.
        assert!(mel[1][2] < mel[1][1] && mel[1][2] < mel[1][0]);
    }
}
