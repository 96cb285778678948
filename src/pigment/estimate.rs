//! Estimation of the pigment basis from the densities of a skin region.
//!
//! The steps follow Tsumura, Haneishi & Miyake (1999) and Tsumura et al.
//! (2003, section 3):
//!
//! 1. **PCA** of the densities `d` (3-D): the two leading principal axes span
//!    the skin-colour plane, the third is its normal. The eigen-decomposition
//!    of the 3×3 covariance is done with nalgebra: linfa-reduction's PCA
//!    picks a wrong 2-D subspace for 3 features (measured, see
//!    `shared/DEPENDENCIES.md`).
//! 2. **Shading removal**: every density is projected along the shading
//!    direction (1,1,1) onto the plane, `q = d - (n·(d-μ) / n·1) 1`.
//! 3. **FastICA** (linfa-ica) on the 2-D plane coordinates of `q`: the two
//!    columns of the mixing matrix are the pigment directions in the plane,
//!    mapped back to 3-D through the plane's axes.
//! 4. **Refinement** (on by default, beyond the papers): shading variance
//!    tilts the PCA plane towards (1,1,1), and so tilts the directions of
//!    step 3 along (1,1,1). Their chromatic parts (orthogonal to (1,1,1)) and
//!    the ICA sources are exact whatever the tilt, because projection along
//!    (1,1,1) removes shading onto *any* plane; so only the grey part of each
//!    vector is re-estimated, by least-squares regression of the grey density
//!    on the two sources. Shading independent of the pigments then adds
//!    noise, not bias (see [`refine_grey_components`]).
//! 5. **Signs and names**: each vector is oriented so that density grows with
//!    concentration (positive sum over RGB); melanin is the one with the larger
//!    `B - G` (melanin absorbs more in B than in G, hemoglobin G ≥ B).
//! 6. **Origin**: the pixels are decomposed with the new vectors; the origin
//!    is placed at the `origin_percentile` (default 1st) of each concentration
//!    and at the median shading, so concentrations in the region start at
//!    zero and a few outlier pixels cannot move it.

use nalgebra::{Matrix2, Matrix3, SymmetricEigen, Vector3};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use super::PigmentError;
use super::basis::PigmentBasis;
use super::ica::fast_ica_2d;
use crate::stats::percentile;

/// Tuning of [`estimate_basis`]. The defaults suit a region of 10^4..10^7 pixels.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct EstimationOptions {
    /// Fewest usable pixels accepted (default 500).
    pub min_pixels: usize,
    /// Percentile (0..50) of each concentration that becomes zero (default 1).
    pub origin_percentile: f64,
    /// FastICA runs on at most this many pixels, a seeded random subset
    /// (default 200 000; the directions' sampling error is then ~0.1°).
    pub ica_max_samples: usize,
    /// FastICA iteration limit (default 1000).
    pub ica_max_iter: usize,
    /// FastICA convergence tolerance on `| |w+ . w| - 1 |` (default 1e-8).
    pub ica_tol: f64,
    /// Smallest accepted non-Gaussianity z-score of the more non-Gaussian
    /// source (default 8; Gaussian noise gives about 0..4).
    pub min_non_gaussianity_z: f64,
    /// Re-estimate the vectors by regression on the ICA sources (default true).
    pub refine: bool,
    /// Seed for the ICA subset and start (default 0).
    pub seed: u64,
}

impl Default for EstimationOptions {
    fn default() -> Self {
        Self {
            min_pixels: 500,
            origin_percentile: 1.0,
            ica_max_samples: 200_000,
            ica_max_iter: 1000,
            ica_tol: 1e-8,
            min_non_gaussianity_z: 8.0,
            refine: true,
            seed: 0,
        }
    }
}

/// Which plane the shading projection used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ProjectionPlane {
    /// The PCA skin-colour plane (the papers' method).
    #[default]
    Pca,
    /// The plane orthogonal to (1,1,1), because the PCA plane contained it.
    Chromatic,
}

/// What FastICA did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IcaReport {
    /// Pixels FastICA ran on.
    pub samples: usize,
    /// Fixed-point residual of one more iteration (0 = exactly converged).
    pub residual: f64,
    /// The tolerance it was asked for.
    pub tolerance: f64,
    /// `residual <= 10 * tolerance`.
    pub converged: bool,
    /// Non-Gaussianity z-score of the melanin and hemoglobin sources.
    pub non_gaussianity_z: [f64; 2],
}

/// Diagnostics of one estimation, written into `basis.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EstimationReport {
    /// Usable pixels in the region.
    pub pixels: usize,
    /// Eigenvalues of the density covariance, descending (density² units).
    pub eigenvalues: [f64; 3],
    /// Share of the variance in the skin-colour plane (0..1).
    pub plane_explained_variance: f64,
    /// Unit normal of the PCA skin-colour plane.
    pub plane_normal: [f64; 3],
    /// The plane the densities were projected onto along (1,1,1).
    #[serde(default)]
    pub projection_plane: ProjectionPlane,
    /// FastICA diagnostics.
    pub ica: IcaReport,
    /// Angle (degrees) each vector moved in the refinement step (melanin, hemoglobin).
    pub refinement_shift_deg: [f64; 2],
    /// Angle between the two vectors (degrees).
    pub angle_deg: f64,
    /// True when the B-vs-G naming rule did not hold cleanly for both vectors.
    pub naming_ambiguous: bool,
}

/// Estimates the pigment basis from the densities of usable pixels (each
/// `[R, G, B]` in natural-log density units, all finite).
pub fn estimate_basis(
    densities: &[[f32; 3]],
    options: &EstimationOptions,
) -> Result<(PigmentBasis, EstimationReport), PigmentError> {
    let n = densities.len();
    if n < options.min_pixels.max(3) {
        return Err(PigmentError::TooFewPixels {
            found: n,
            needed: options.min_pixels.max(3),
        });
    }
    let points: Vec<Vector3<f64>> = densities
        .iter()
        .map(|d| Vector3::new(d[0] as f64, d[1] as f64, d[2] as f64))
        .collect();

    // 1. PCA.
    let pca = Pca::of(&points);
    let [l1, l2, l3] = pca.eigenvalues;
    if (l1 + l2).sqrt() < 1e-4 {
        return Err(PigmentError::UniformRegion {
            spread: (l1 + l2).sqrt(),
        });
    }

    // 2. Shading removal: project along (1,1,1) onto the plane. When the
    //    PCA plane (nearly) contains (1,1,1) — shading varies more than one
    //    of the pigments — the projection is undefined; with the refinement
    //    on, any plane not containing (1,1,1) serves as coordinates (see
    //    step 4), so the chromatic plane orthogonal to (1,1,1) is used.
    let ones = Vector3::new(1.0, 1.0, 1.0);
    let grey = ones / 3f64.sqrt();
    let pca_usable = pca.normal.dot(&grey).abs() >= 0.05;
    let (normal, axes, projection_plane) = if pca_usable {
        (pca.normal, pca.axes, ProjectionPlane::Pca)
    } else if options.refine {
        let a = (pca.axes[0] - grey * grey.dot(&pca.axes[0])).normalize();
        (grey, [a, grey.cross(&a)], ProjectionPlane::Chromatic)
    } else {
        return Err(PigmentError::ShadingInPlane);
    };
    let plane_coords: Vec<[f64; 2]> = points
        .iter()
        .map(|d| {
            let c = d - pca.mean;
            let q = c - ones * (normal.dot(&c) / normal.dot(&ones));
            [axes[0].dot(&q), axes[1].dot(&q)]
        })
        .collect();
    let spread_minor = minor_spread(&plane_coords);
    if spread_minor < 1e-5 {
        return Err(PigmentError::SingleDirection {
            spread: spread_minor,
        });
    }

    // 3. FastICA on a seeded subset.
    let subset = seeded_subset(&plane_coords, options.ica_max_samples, options.seed);
    let ica = fast_ica_2d(&subset, options.ica_max_iter, options.ica_tol, options.seed)?;
    let z_max = ica.non_gaussianity_z[0].max(ica.non_gaussianity_z[1]);
    if z_max.is_nan() || z_max < options.min_non_gaussianity_z {
        return Err(PigmentError::GaussianSources {
            z: z_max,
            needed: options.min_non_gaussianity_z,
        });
    }
    let mixing_3d: [Vector3<f64>; 2] = [0, 1].map(|j| {
        let a = ica.mixing.column(j);
        axes[0] * a[0] + axes[1] * a[1]
    });
    let in_plane = mixing_3d.map(|m| m.normalize());

    // 4. Refinement of the grey components by regression on the sources.
    let vectors = if options.refine {
        refine_grey_components(
            &points,
            &pca.mean,
            &plane_coords,
            &mixing_3d,
            &ica.unmixing,
            &ica.mean,
        )
    } else {
        in_plane
    };
    let shift = [0, 1].map(|j| {
        vectors[j]
            .dot(&in_plane[j])
            .abs()
            .clamp(0.0, 1.0)
            .acos()
            .to_degrees()
    });

    // 5. Signs and names.
    let oriented = vectors.map(|v| if v.sum() < 0.0 { -v } else { v });
    let blue_minus_green = |v: &Vector3<f64>| v[2] - v[1];
    let (mel, hem, order) = if blue_minus_green(&oriented[0]) >= blue_minus_green(&oriented[1]) {
        (oriented[0], oriented[1], [0, 1])
    } else {
        (oriented[1], oriented[0], [1, 0])
    };
    let naming_ambiguous = !(blue_minus_green(&mel) > 0.0 && blue_minus_green(&hem) <= 0.0);

    // 6. Origin at a low percentile of each concentration, median shading.
    let provisional = PigmentBasis::new(mel.into(), hem.into(), pca.mean.into())?;
    let origin = robust_origin(&points, &provisional, options.origin_percentile);
    let basis = PigmentBasis::new(mel.into(), hem.into(), origin.into())?;

    let total = l1 + l2 + l3;
    let report = EstimationReport {
        pixels: n,
        eigenvalues: pca.eigenvalues,
        plane_explained_variance: if total > 0.0 { (l1 + l2) / total } else { 0.0 },
        plane_normal: pca.normal.into(),
        projection_plane,
        ica: IcaReport {
            samples: subset.len(),
            residual: ica.residual,
            tolerance: options.ica_tol,
            converged: ica.residual <= 10.0 * options.ica_tol,
            non_gaussianity_z: order.map(|j| ica.non_gaussianity_z[j]),
        },
        refinement_shift_deg: order.map(|j| shift[j]),
        angle_deg: basis.angle_deg(),
        naming_ambiguous,
    };
    Ok((basis, report))
}

/// Mean, principal axes (descending variance) and plane normal of 3-D points.
struct Pca {
    mean: Vector3<f64>,
    axes: [Vector3<f64>; 2],
    normal: Vector3<f64>,
    eigenvalues: [f64; 3],
}

impl Pca {
    fn of(points: &[Vector3<f64>]) -> Self {
        let n = points.len() as f64;
        let mean = points.iter().sum::<Vector3<f64>>() / n;
        let cov = points.iter().fold(Matrix3::zeros(), |acc, p| {
            let c = p - mean;
            acc + c * c.transpose()
        }) / (n - 1.0);
        let eig = SymmetricEigen::new(cov);
        let mut order = [0usize, 1, 2];
        order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
        let axis = |k: usize| eig.eigenvectors.column(order[k]).into_owned();
        Self {
            mean,
            axes: [axis(0), axis(1)],
            normal: axis(2),
            eigenvalues: order.map(|k| eig.eigenvalues[k].max(0.0)),
        }
    }
}

/// Standard deviation along the weaker principal direction of 2-D points.
fn minor_spread(points: &[[f64; 2]]) -> f64 {
    let n = points.len() as f64;
    let (mx, my) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p[0], b + p[1]));
    let (mx, my) = (mx / n, my / n);
    let mut cov = Matrix2::zeros();
    for p in points {
        let (dx, dy) = (p[0] - mx, p[1] - my);
        cov += Matrix2::new(dx * dx, dx * dy, dx * dy, dy * dy);
    }
    (cov / n).symmetric_eigenvalues().min().max(0.0).sqrt()
}

/// At most `max` points, chosen uniformly without replacement with a seeded RNG.
fn seeded_subset(points: &[[f64; 2]], max: usize, seed: u64) -> Vec<[f64; 2]> {
    if points.len() <= max {
        return points.to_vec();
    }
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut idx = rand::seq::index::sample(&mut rng, points.len(), max).into_vec();
    idx.sort_unstable();
    idx.into_iter().map(|i| points[i]).collect()
}

/// Replaces the grey component (along `1̂ = (1,1,1)/√3`) of each in-plane
/// direction by its least-squares estimate from the ICA sources.
///
/// With `m_j` the 3-D mixing column of source `j` (unit-variance `u_j`) and
/// `P⊥` the projection onto the plane orthogonal to `1̂`, `P⊥ m_j = σ_j P⊥ s_j`
/// holds exactly whatever the tilt of the PCA plane, because projecting along
/// (1,1,1) keeps the chromatic part of every density. Only the grey part is
/// corrupted by the tilt. It is re-estimated by regressing the grey density
/// `g = 1̂·(d - μ)` on both sources: `E[g u_j] = σ_j 1̂·s_j`, since shading
/// independent of the pigments averages out. Camera noise does not bias it
/// either: the sources depend on `P⊥ d` only, and for noise of equal variance
/// in R, G and B the grey and chromatic parts of the noise are uncorrelated.
/// (Regressing all of `d` on the sources would be biased by that noise.)
fn refine_grey_components(
    points: &[Vector3<f64>],
    mean: &Vector3<f64>,
    plane_coords: &[[f64; 2]],
    mixing_3d: &[Vector3<f64>; 2],
    unmixing: &Matrix2<f64>,
    plane_mean: &nalgebra::Vector2<f64>,
) -> [Vector3<f64>; 2] {
    let grey = Vector3::new(1.0, 1.0, 1.0) / 3f64.sqrt();
    let mut utu = Matrix2::zeros();
    let mut utg = nalgebra::Vector2::zeros();
    for (p, q) in points.iter().zip(plane_coords) {
        let u = unmixing * (nalgebra::Vector2::new(q[0], q[1]) - plane_mean);
        utu += u * u.transpose();
        utg += u * grey.dot(&(p - mean));
    }
    // The sources are decorrelated with unit variance, so U^T U is close to
    // n I and always invertible here.
    let beta = utu.try_inverse().unwrap_or_else(Matrix2::identity) * utg;
    [0, 1].map(|j| {
        let chroma = mixing_3d[j] - grey * grey.dot(&mixing_3d[j]);
        (chroma + grey * beta[j]).normalize()
    })
}

/// Origin such that the `pct`-th percentile of each concentration is zero and
/// the median shading is zero.
fn robust_origin(points: &[Vector3<f64>], basis: &PigmentBasis, pct: f64) -> Vector3<f64> {
    let m_inv = basis
        .mixing_matrix()
        .try_inverse()
        .unwrap_or_else(Matrix3::identity);
    let mean = Vector3::from(basis.origin);
    let mut coords: [Vec<f32>; 3] = Default::default();
    for p in points {
        let c = m_inv * (p - mean);
        for k in 0..3 {
            coords[k].push(c[k] as f32);
        }
    }
    let pm = percentile(&coords[0], pct).unwrap_or(0.0);
    let ph = percentile(&coords[1], pct).unwrap_or(0.0);
    let pk = percentile(&coords[2], 50.0).unwrap_or(0.0);
    mean + basis.mixing_matrix() * Vector3::new(pm, ph, pk)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pigment::decompose::{Decomposer, recompose};
    use rand::Rng;
    use rand_distr::{Distribution, Exp, StandardNormal};

    const MELANIN: [f64; 3] = [0.4143, 0.3570, 0.8372];
    const HEMOGLOBIN: [f64; 3] = [0.2988, 0.6838, 0.6657];

    fn truth() -> PigmentBasis {
        PigmentBasis::new(MELANIN, HEMOGLOBIN, [0.05, 0.12, 0.2]).unwrap()
    }

    /// Concentrations: melanin exponential (skewed), hemoglobin uniform (flat),
    /// shading uniform; densities with optional Gaussian noise (sd, density units).
    fn mixture(n: usize, seed: u64, shading: f64, noise: f64) -> (Vec<[f64; 3]>, Vec<[f32; 3]>) {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let exp = Exp::new(5.0).unwrap();
        let b = truth();
        let conc: Vec<[f64; 3]> = (0..n)
            .map(|_| {
                [
                    exp.sample(&mut rng),
                    rng.gen_range(0.0..0.6),
                    rng.gen_range(-shading..=shading),
                ]
            })
            .collect();
        let dens = conc
            .iter()
            .map(|&c| {
                recompose(&b, c).map(|d| (d + noise * rng.sample::<f64, _>(StandardNormal)) as f32)
            })
            .collect();
        (conc, dens)
    }

    fn angle(a: [f64; 3], b: [f64; 3]) -> f64 {
        Vector3::from(a)
            .normalize()
            .dot(&Vector3::from(b).normalize())
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees()
    }

    fn correlation(a: &[f64], b: &[f64]) -> f64 {
        let n = a.len() as f64;
        let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
        let cov: f64 = a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum();
        let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
        let vb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
        cov / (va * vb).sqrt()
    }

    #[test]
    fn recovers_known_vectors_within_one_degree_for_any_ica_start() {
        let (_, dens) = mixture(60_000, 11, 0.1, 0.0);
        let t = truth();
        for seed in 0..6 {
            let opts = EstimationOptions {
                seed,
                ..Default::default()
            };
            let (b, report) = estimate_basis(&dens, &opts).unwrap();
            let (em, eh) = (
                angle(b.melanin, t.melanin),
                angle(b.hemoglobin, t.hemoglobin),
            );
            assert!(
                em < 1.0 && eh < 1.0,
                "seed {seed}: melanin off {em:.3}°, hemoglobin off {eh:.3}°"
            );
            assert!(report.ica.converged, "{:?}", report.ica);
            assert!(!report.naming_ambiguous);
        }
    }

    #[test]
    fn order_of_the_pigments_in_the_data_does_not_matter() {
        // Swap which pigment is skewed and which is flat: naming must follow B vs G.
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        let exp = Exp::new(5.0).unwrap();
        let t = truth();
        let dens: Vec<[f32; 3]> = (0..60_000)
            .map(|_| {
                let c = [
                    rng.gen_range(0.0..0.6),
                    exp.sample(&mut rng),
                    rng.gen_range(-0.1..0.1),
                ];
                recompose(&t, c).map(|d| d as f32)
            })
            .collect();
        let (b, _) = estimate_basis(&dens, &EstimationOptions::default()).unwrap();
        assert!(angle(b.melanin, t.melanin) < 1.0 && angle(b.hemoglobin, t.hemoglobin) < 1.0);
    }

    #[test]
    fn refinement_removes_the_tilt_that_shading_gives_the_pca_plane() {
        let (_, dens) = mixture(60_000, 3, 0.25, 0.0);
        let t = truth();
        let raw = EstimationOptions {
            refine: false,
            ..Default::default()
        };
        let (b_raw, _) = estimate_basis(&dens, &raw).unwrap();
        let (b, _) = estimate_basis(&dens, &EstimationOptions::default()).unwrap();
        let err =
            |b: &PigmentBasis| angle(b.melanin, t.melanin).max(angle(b.hemoglobin, t.hemoglobin));
        assert!(err(&b) < 0.5, "refined error {:.3}°", err(&b));
        assert!(
            err(&b_raw) > 2.0 * err(&b),
            "plain PCA plane {:.3}° vs refined {:.3}°",
            err(&b_raw),
            err(&b)
        );
    }

    #[test]
    fn origin_makes_concentrations_start_at_zero() {
        let (conc, dens) = mixture(40_000, 8, 0.1, 0.0);
        let (b, _) = estimate_basis(&dens, &EstimationOptions::default()).unwrap();
        // With the true vectors and the estimated origin, concentrations are the
        // truth shifted by a constant, to 1e-6 (noise-free).
        let with_true_vectors = PigmentBasis::new(MELANIN, HEMOGLOBIN, b.origin).unwrap();
        let dec = Decomposer::new(&with_true_vectors);
        let got: Vec<[f32; 3]> = dens.iter().map(|&d| dec.concentrations(d)).collect();
        for k in 0..3 {
            let shift = got[0][k] as f64 - conc[0][k];
            let worst = got
                .iter()
                .zip(&conc)
                .map(|(g, c)| (g[k] as f64 - c[k] - shift).abs())
                .fold(0.0, f64::max);
            assert!(worst < 1e-6, "component {k}: {worst}");
        }
        // With the estimated basis, the 1st percentile of each pigment is zero.
        let est = Decomposer::new(&b);
        let cm: Vec<f32> = dens.iter().map(|&d| est.concentrations(d)[0]).collect();
        assert!(percentile(&cm, 1.0).unwrap().abs() < 1e-4);
    }

    #[test]
    fn noisy_concentrations_correlate_with_the_truth() {
        // 0.005 density units per channel: a 12-bit camera averaging 4 frames.
        // The noise floor itself is that of the true basis, so the estimated
        // basis must come within 0.002 of the correlation the truth gives.
        let (conc, dens) = mixture(60_000, 21, 0.2, 0.005);
        let (b, _) = estimate_basis(&dens, &EstimationOptions::default()).unwrap();
        let r_of = |basis: &PigmentBasis, k: usize| {
            let dec = Decomposer::new(basis);
            let g: Vec<f64> = dens
                .iter()
                .map(|&d| dec.concentrations(d)[k] as f64)
                .collect();
            let t: Vec<f64> = conc.iter().map(|c| c[k]).collect();
            correlation(&g, &t)
        };
        for k in 0..3 {
            let (r, ideal) = (r_of(&b, k), r_of(&truth(), k));
            assert!(
                r > 0.99 && r > ideal - 0.002,
                "component {k}: r = {r:.5}, true basis gives {ideal:.5}"
            );
        }
    }

    #[test]
    fn refuses_regions_it_cannot_separate() {
        let t = truth();
        let few: Vec<[f32; 3]> = (0..100)
            .map(|i| recompose(&t, [i as f64 * 0.01, 0.0, 0.0]).map(|x| x as f32))
            .collect();
        assert!(matches!(
            estimate_basis(&few, &Default::default()),
            Err(PigmentError::TooFewPixels { .. })
        ));

        let uniform = vec![[0.3f32, 0.4, 0.5]; 5000];
        assert!(matches!(
            estimate_basis(&uniform, &Default::default()),
            Err(PigmentError::UniformRegion { .. })
        ));

        // Only melanin varies (plus shading): one direction after shading removal.
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let line: Vec<[f32; 3]> = (0..5000)
            .map(|_| recompose(&t, [rng.gen_range(0.0..0.5), 0.2, 0.0]).map(|x| x as f32))
            .collect();
        assert!(estimate_basis(&line, &Default::default()).is_err());

        // A uniform patch seen through Gaussian camera noise.
        let noise: Vec<[f32; 3]> = (0..50_000)
            .map(|_| {
                [0, 1, 2]
                    .map(|c| 0.3 + 0.1 * c as f32 + 0.01 * rng.sample::<f32, _>(StandardNormal))
            })
            .collect();
        assert!(
            matches!(
                estimate_basis(&noise, &Default::default()),
                Err(PigmentError::GaussianSources { .. })
            ),
            "{:?}",
            estimate_basis(&noise, &Default::default()).map(|r| r.1)
        );
    }
}
