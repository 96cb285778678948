//! FastICA on 2-D plane coordinates (linfa-ica), plus the two diagnostics
//! linfa does not report: whether the fixed-point iteration converged, and
//! whether the sources are non-Gaussian enough for their directions to mean
//! anything.
//!
//! FastICA: Hyvärinen & Oja (2000), "Independent component analysis:
//! algorithms and applications", Neural Networks 13; the symmetric
//! (parallel) fixed-point update with `G(u) = log cosh u`, `g = tanh`.

use linfa::DatasetBase;
use linfa::traits::{Fit, Predict};
use linfa_ica::fast_ica::{FastIca, GFunc};
use nalgebra::{Matrix2, Vector2};
use ndarray::Array2;

use super::PigmentError;

/// The result of FastICA on 2-D data.
pub(crate) struct IcaResult {
    /// Mixing matrix: column `j` is the direction of source `j` in the input
    /// coordinates (`x - mean = A u`, with `u` of unit variance).
    pub mixing: Matrix2<f64>,
    /// Unmixing matrix `A^-1`.
    pub unmixing: Matrix2<f64>,
    /// Mean of the input rows.
    pub mean: Vector2<f64>,
    /// Fixed-point residual `max_i | |w_i+ . w_i| - 1 |` of one more FastICA step.
    pub residual: f64,
    /// Non-Gaussianity z-score of each source (see [`negentropy_z`]).
    pub non_gaussianity_z: [f64; 2],
}

/// Runs FastICA (logcosh, symmetric) on `points` with a seeded start.
pub(crate) fn fast_ica_2d(
    points: &[[f64; 2]],
    max_iter: usize,
    tol: f64,
    seed: u64,
) -> Result<IcaResult, PigmentError> {
    let n = points.len();
    let x = Array2::from_shape_fn((n, 2), |(i, j)| points[i][j]);
    let model = FastIca::params()
        .ncomponents(2)
        .gfunc(GFunc::Logcosh(1.0))
        .max_iter(max_iter)
        .tol(tol)
        .random_state(seed as usize)
        .fit(&DatasetBase::from(x.clone()))
        .map_err(|e| PigmentError::Ica(e.to_string()))?;

    // linfa keeps the unmixing matrix private; predict() is affine,
    // y = (x - mean) W^T, so W^T's rows are predict(e_i) - predict(0).
    let probe = Array2::from_shape_vec((3, 2), vec![1.0, 0.0, 0.0, 1.0, 0.0, 0.0]).expect("3x2");
    let p = model.predict(&probe);
    let w_raw = Matrix2::new(
        p[[0, 0]] - p[[2, 0]],
        p[[1, 0]] - p[[2, 0]],
        p[[0, 1]] - p[[2, 1]],
        p[[1, 1]] - p[[2, 1]],
    );
    let mean = Vector2::new(
        points.iter().map(|q| q[0]).sum::<f64>() / n as f64,
        points.iter().map(|q| q[1]).sum::<f64>() / n as f64,
    );
    // Rescale each row so the sources have unit variance.
    let mut sources: Vec<[f64; 2]> = points
        .iter()
        .map(|q| {
            let s = w_raw * (Vector2::new(q[0], q[1]) - mean);
            [s[0], s[1]]
        })
        .collect();
    let mut unmixing = w_raw;
    for j in 0..2 {
        let sd = (sources.iter().map(|s| s[j] * s[j]).sum::<f64>() / n as f64).sqrt();
        if !(sd > 0.0 && sd.is_finite()) {
            return Err(PigmentError::Ica("a source has zero variance".into()));
        }
        for s in &mut sources {
            s[j] /= sd;
        }
        unmixing.row_mut(j).scale_mut(1.0 / sd);
    }
    let mixing = unmixing
        .try_inverse()
        .ok_or_else(|| PigmentError::Ica("the unmixing matrix is singular".into()))?;
    Ok(IcaResult {
        mixing,
        unmixing,
        mean,
        residual: fixed_point_residual(&sources),
        non_gaussianity_z: [negentropy_z(&sources, 0), negentropy_z(&sources, 1)],
    })
}

/// One more symmetric FastICA step from the converged solution, measured the
/// way linfa's stopping rule measures it. In source coordinates the current
/// unmixing is the identity, and the update (Hyvärinen & Oja 2000, eq. 45) is
/// `G_ij = E[u_j g(u_i)] - δ_ij E[g'(u_i)]`, followed by `G <- (G G^T)^-1/2 G`.
fn fixed_point_residual(sources: &[[f64; 2]]) -> f64 {
    let n = sources.len() as f64;
    let mut g = Matrix2::zeros();
    for s in sources {
        for i in 0..2 {
            let t = s[i].tanh();
            for j in 0..2 {
                g[(i, j)] += s[j] * t;
            }
            g[(i, i)] -= 1.0 - t * t;
        }
    }
    g /= n;
    let eig = (g * g.transpose()).symmetric_eigen();
    let inv_sqrt = eig.eigenvectors
        * Matrix2::from_diagonal(&eig.eigenvalues.map(|l| 1.0 / l.max(1e-300).sqrt()))
        * eig.eigenvectors.transpose();
    let w_new = inv_sqrt * g;
    (0..2)
        .map(|i| (w_new[(i, i)].abs() - 1.0).abs())
        .fold(0.0, f64::max)
}

/// Non-Gaussianity of source `j` as a z-score: the negentropy proxy
/// `E[G(u)] - E[G(ν)]` (Hyvärinen & Oja 2000, eq. 25, `G = log cosh`, `ν`
/// standard normal) divided by its standard error under Gaussianity. The
/// sources are whitened (sample variance exactly 1), which removes the part
/// of `G(ν)` explained by `ν²`; the standard error is therefore
/// `sqrt(Var G(ν) - Cov(G(ν), ν²)² / Var ν²) / sqrt(n)`, `Var ν² = 2`.
/// A Gaussian source gives |z| of order 1.
fn negentropy_z(sources: &[[f64; 2]], j: usize) -> f64 {
    let n = sources.len() as f64;
    let (gauss_mean, gauss_sd) = log_cosh_of_standard_normal();
    let mean = sources.iter().map(|s| log_cosh(s[j])).sum::<f64>() / n;
    (mean - gauss_mean).abs() / (gauss_sd / n.sqrt())
}

fn log_cosh(u: f64) -> f64 {
    // log cosh u = |u| + ln(1 + e^{-2|u|}) - ln 2, stable for large |u|.
    let a = u.abs();
    a + (-2.0 * a).exp().ln_1p() - std::f64::consts::LN_2
}

/// Mean of `log cosh ν`, ν ~ N(0, 1), and its standard deviation after the
/// part linear in `ν²` is removed (see [`negentropy_z`]), by the trapezoid
/// rule on [-12, 12] (the tails beyond carry < 1e-30 of the mass).
fn log_cosh_of_standard_normal() -> (f64, f64) {
    let steps = 4800;
    let h = 24.0 / steps as f64;
    let (mut m1, mut m2, mut m_g_u2) = (0.0, 0.0, 0.0);
    for i in 0..=steps {
        let u = -12.0 + i as f64 * h;
        let w = if i == 0 || i == steps { 0.5 } else { 1.0 };
        let pdf = (-0.5 * u * u).exp() / (2.0 * std::f64::consts::PI).sqrt();
        let g = log_cosh(u);
        m1 += w * h * pdf * g;
        m2 += w * h * pdf * g * g;
        m_g_u2 += w * h * pdf * g * u * u;
    }
    let cov_g_u2 = m_g_u2 - m1;
    (m1, (m2 - m1 * m1 - cov_g_u2 * cov_g_u2 / 2.0).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_distr::StandardNormal;
    use rand_xoshiro::Xoshiro256PlusPlus;

    #[test]
    fn gaussian_constants_match_known_value() {
        // E[log cosh ν] = 0.374567... (Hyvärinen's FastICA reference constant).
        let (m, sd) = log_cosh_of_standard_normal();
        assert!((m - 0.374_567).abs() < 1e-5, "{m}");
        assert!(sd > 0.0 && sd < 0.1, "{sd}");
    }

    #[test]
    fn separates_uniform_sources_and_flags_gaussian_ones() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let a = Matrix2::new(1.0, 0.6, 0.2, 0.9);
        let pts: Vec<[f64; 2]> = (0..20_000)
            .map(|_| {
                let s = Vector2::new(rng.r#gen::<f64>() - 0.5, rng.r#gen::<f64>().powi(3));
                let x = a * s;
                [x[0], x[1]]
            })
            .collect();
        let r = fast_ica_2d(&pts, 1000, 1e-8, 1).unwrap();
        assert!(r.residual < 1e-4, "{}", r.residual);
        // Each true column is parallel to one recovered column.
        for j in 0..2 {
            let t = a.column(j).normalize();
            let best = (0..2)
                .map(|k| r.mixing.column(k).normalize().dot(&t).abs())
                .fold(0.0, f64::max);
            assert!(best > 0.9995, "column {j}: {best}");
        }
        // Uniform is only mildly non-Gaussian for log cosh; the cubed uniform strongly.
        let mut z = r.non_gaussianity_z;
        z.sort_by(f64::total_cmp);
        assert!(z[0] > 4.0 && z[1] > 20.0, "{z:?}");

        for seed in 0..5 {
            let noise: Vec<[f64; 2]> = (0..20_000)
                .map(|_| [rng.sample(StandardNormal), rng.sample(StandardNormal)])
                .collect();
            let g = fast_ica_2d(&noise, 1000, 1e-8, seed).unwrap();
            assert!(
                g.non_gaussianity_z.iter().all(|&z| z < 5.0),
                "{:?}",
                g.non_gaussianity_z
            );
        }
    }
}
