//! Plane-to-image homographies: normalised DLT and least-squares refinement
//! (Hartley & Zisserman 2004, "Multiple View Geometry", algorithms 4.2 and
//! 4.3: the normalised direct linear transform, then minimising the
//! reprojection error with Gauss–Newton).

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

/// A homography `[u v w]^T = H [x y 1]^T`, image point `(u/w, v/w)`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PlaneHomography {
    /// Row-major 3x3 matrix, normalised so that `H[2][2] = 1`.
    pub matrix: [[f64; 3]; 3],
}

impl PlaneHomography {
    fn from_matrix(m: &Matrix3<f64>) -> Option<Self> {
        let s = m[(2, 2)];
        if !s.is_finite() || s.abs() < 1e-12 {
            return None;
        }
        let m = m / s;
        Some(Self {
            matrix: std::array::from_fn(|r| std::array::from_fn(|c| m[(r, c)])),
        })
    }

    fn as_matrix(&self) -> Matrix3<f64> {
        Matrix3::from_fn(|r, c| self.matrix[r][c])
    }

    /// Maps a plane point to the image.
    pub fn apply(&self, p: [f64; 2]) -> [f64; 2] {
        let v = self.as_matrix() * Vector3::new(p[0], p[1], 1.0);
        [v[0] / v[2], v[1] / v[2]]
    }

    /// Fits `H` to at least 4 correspondences `plane[i] -> image[i]`: the
    /// normalised DLT, then Gauss–Newton on the reprojection error.
    /// `None` when the points are degenerate (collinear, repeated).
    pub fn fit(plane: &[[f64; 2]], image: &[[f64; 2]]) -> Option<Self> {
        if plane.len() < 4 || plane.len() != image.len() {
            return None;
        }
        let dlt = normalised_dlt(plane, image)?;
        Some(refine(dlt, plane, image))
    }

    /// Distance (pixels) between each image point and its mapped plane point.
    pub fn residuals(&self, plane: &[[f64; 2]], image: &[[f64; 2]]) -> Vec<f64> {
        plane
            .iter()
            .zip(image)
            .map(|(p, q)| {
                let m = self.apply(*p);
                (m[0] - q[0]).hypot(m[1] - q[1])
            })
            .collect()
    }
}

/// Similarity that moves the points' centroid to the origin and their mean
/// distance from it to √2 (Hartley's normalisation).
fn normalising_transform(points: &[[f64; 2]]) -> Option<Matrix3<f64>> {
    let n = points.len() as f64;
    let (cx, cy) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p[0], b + p[1]));
    let (cx, cy) = (cx / n, cy / n);
    let mean_dist = points
        .iter()
        .map(|p| (p[0] - cx).hypot(p[1] - cy))
        .sum::<f64>()
        / n;
    if mean_dist < 1e-12 {
        return None;
    }
    let s = std::f64::consts::SQRT_2 / mean_dist;
    Some(Matrix3::new(
        s,
        0.0,
        -s * cx,
        0.0,
        s,
        -s * cy,
        0.0,
        0.0,
        1.0,
    ))
}

fn normalised_dlt(plane: &[[f64; 2]], image: &[[f64; 2]]) -> Option<PlaneHomography> {
    let (tp, ti) = (normalising_transform(plane)?, normalising_transform(image)?);
    let norm = |t: &Matrix3<f64>, p: &[f64; 2]| {
        let v = t * Vector3::new(p[0], p[1], 1.0);
        [v[0], v[1]]
    };
    let mut a = DMatrix::zeros(2 * plane.len().max(5), 9);
    for (i, (p, q)) in plane.iter().zip(image).enumerate() {
        let ([x, y], [u, v]) = (norm(&tp, p), norm(&ti, q));
        let rows = [
            [-x, -y, -1.0, 0.0, 0.0, 0.0, u * x, u * y, u],
            [0.0, 0.0, 0.0, -x, -y, -1.0, v * x, v * y, v],
        ];
        for (k, row) in rows.iter().enumerate() {
            for (c, value) in row.iter().enumerate() {
                a[(2 * i + k, c)] = *value;
            }
        }
    }
    // The solution is the right singular vector of the smallest singular value.
    let svd = a.svd(false, true);
    let v_t = svd.v_t?;
    let (min_index, _) = svd
        .singular_values
        .iter()
        .enumerate()
        .min_by(|x, y| x.1.total_cmp(y.1))?;
    let h = v_t.row(min_index);
    let hn = Matrix3::from_fn(|r, c| h[3 * r + c]);
    let h = ti.try_inverse()? * hn * tp;
    PlaneHomography::from_matrix(&h)
}

/// Gauss–Newton on the 8 free entries, numerical Jacobian, 20 iterations at most.
fn refine(start: PlaneHomography, plane: &[[f64; 2]], image: &[[f64; 2]]) -> PlaneHomography {
    let to_params =
        |h: &PlaneHomography| DVector::from_iterator(8, (0..8).map(|k| h.matrix[k / 3][k % 3]));
    let from_params = |p: &DVector<f64>| PlaneHomography {
        matrix: std::array::from_fn(|r| {
            std::array::from_fn(|c| if r == 2 && c == 2 { 1.0 } else { p[3 * r + c] })
        }),
    };
    let residual_vector = |h: &PlaneHomography| {
        DVector::from_iterator(
            2 * plane.len(),
            plane.iter().zip(image).flat_map(|(p, q)| {
                let m = h.apply(*p);
                [m[0] - q[0], m[1] - q[1]]
            }),
        )
    };
    let mut params = to_params(&start);
    let mut current = residual_vector(&start).norm_squared();
    for _ in 0..20 {
        let h = from_params(&params);
        let r = residual_vector(&h);
        let mut j = DMatrix::zeros(r.len(), 8);
        for k in 0..8 {
            let step = 1e-7 * params[k].abs().max(1e-3);
            let mut p = params.clone();
            p[k] += step;
            let col = (residual_vector(&from_params(&p)) - &r) / step;
            j.set_column(k, &col);
        }
        let jt = j.transpose();
        let Some(delta) = (&jt * &j).lu().solve(&(-(&jt * &r))) else {
            break;
        };
        let candidate = &params + &delta;
        let cost = residual_vector(&from_params(&candidate)).norm_squared();
        if cost.is_nan() || cost >= current {
            break;
        }
        let converged = current - cost < 1e-12 * current.max(1e-30);
        params = candidate;
        current = cost;
        if converged {
            break;
        }
    }
    from_params(&params)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_a_known_homography_from_noisy_points() {
        let truth = PlaneHomography {
            matrix: [[12.0, 2.5, 800.0], [-2.0, 11.5, 400.0], [1e-4, 2e-4, 1.0]],
        };
        let plane: Vec<[f64; 2]> = [
            [0.0, 0.0],
            [199.0, 0.0],
            [0.0, 199.0],
            [199.0, 199.0],
            [11.0, 5.0],
            [100.0, 60.0],
        ]
        .to_vec();
        let exact: Vec<[f64; 2]> = plane.iter().map(|p| truth.apply(*p)).collect();
        let fit = PlaneHomography::fit(&plane, &exact).unwrap();
        for p in [[50.0, 50.0], [150.0, 20.0], [199.0, 100.0]] {
            let (a, b) = (truth.apply(p), fit.apply(p));
            assert!((a[0] - b[0]).hypot(a[1] - b[1]) < 1e-6, "{a:?} vs {b:?}");
        }
        // With a 0.3 px error on one point the fit stays within a pixel.
        let mut noisy = exact.clone();
        noisy[4][0] += 0.3;
        let fit = PlaneHomography::fit(&plane, &noisy).unwrap();
        assert!(fit.residuals(&plane, &noisy).iter().all(|&r| r < 0.5));
    }

    #[test]
    fn degenerate_points_are_refused() {
        assert!(
            PlaneHomography::fit(
                &[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
                &[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]
            )
            .is_none()
        );
        assert!(PlaneHomography::fit(&[[2.0, 2.0]; 4], &[[5.0, 5.0]; 4]).is_none());
    }
}
