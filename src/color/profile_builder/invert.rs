//! Numerical inversion of a sampled CMYK → Lab table: for each Lab the CMYK
//! (0..1 per ink) with the stated black generation and total ink limit that
//! prints it, or, outside the gamut, the in-gamut colour nearest to it in
//! CIELAB (ΔE*ab).
//!
//! The forward model the inversion works on is the A2B table itself,
//! interpolated as LittleCMS interpolates a four-input table (linear in the
//! first input, tetrahedral in the other three, `Eval4Inputs` in
//! `cmsintrp.c`), so that a CMYK → Lab → CMYK → Lab round trip through the
//! written profile meets the same forward colours the inversion solved for.
//!
//! Per Lab node, two damped Gauss–Newton (Levenberg–Marquardt) solves on the
//! feasible set `{x ∈ [0,1]⁴ : Σx ≤ ink limit}` (each step projected onto it):
//! 1. all four inks, minimising `|Lab(x) − target|² + W_K² (K − K_pref)²`,
//!    started from the two nearest of a coarse set of printable grid nodes:
//!    the small K term picks, among the CMYK that print the target, the one
//!    whose K is nearest the black generation's `K_pref`, and lets K leave
//!    `K_pref` where the target cannot be reached with it;
//! 2. K held at stage 1's value, C, M, Y alone minimising `|Lab(x) − target|²`,
//!    which removes the small Lab bias the K term leaves.
//!
//! Out of gamut the same solves end at a local minimum of the CIELAB distance
//! on the feasible set: minimum-ΔE*ab clipping to the printable gamut (with
//! the black generation's K where that costs no colour).

use super::BlackGeneration;

/// Weight of the K preference, ΔE*ab per unit of K: deviating from `K_pref`
/// by 0.1 costs as much as 0.3 ΔE*ab of colour in stage 1.
const K_WEIGHT: f64 = 3.0;
/// Step of the forward-difference Jacobian, in ink (0..1).
const JACOBIAN_STEP: f64 = 1e-4;
/// Most iterations of one solve.
const MAX_ITERATIONS: usize = 60;

/// Lab (media-relative, D50) at each node of an `n`⁴ CMYK grid (nodes at
/// `i / (n − 1)`), C varying slowest and K fastest, as an ICC CLUT is laid out.
pub(super) struct ForwardGrid {
    n: usize,
    lab: Vec<[f64; 3]>,
}

impl ForwardGrid {
    /// The grid from its `n⁴` node values.
    pub(super) fn new(n: usize, lab: Vec<[f64; 3]>) -> Self {
        assert!(n >= 2 && lab.len() == n.pow(4));
        Self { n, lab }
    }

    fn node(&self, c: usize, m: usize, y: usize, k: usize) -> [f64; 3] {
        let n = self.n;
        self.lab[((c * n + m) * n + y) * n + k]
    }

    /// Grid cell and fraction of a coordinate in 0..1.
    fn cell(&self, v: f64) -> (usize, f64) {
        let f = v.clamp(0.0, 1.0) * (self.n - 1) as f64;
        let i = (f.floor() as usize).min(self.n - 2);
        (i, f - i as f64)
    }

    /// Lab at `cmyk` (0..1): linear in C between two tetrahedral
    /// interpolations in (M, Y, K), as LittleCMS evaluates the table.
    pub(super) fn lab(&self, cmyk: [f64; 4]) -> [f64; 3] {
        let (c0, rc) = self.cell(cmyk[0]);
        let cells = [self.cell(cmyk[1]), self.cell(cmyk[2]), self.cell(cmyk[3])];
        let base = cells.map(|(i, _)| i);
        let r = cells.map(|(_, f)| f);
        let mut order = [0usize, 1, 2];
        order.sort_by(|&a, &b| r[b].total_cmp(&r[a]));
        let tetra = |c: usize| {
            let mut at = base;
            let mut v = self.node(c, at[0], at[1], at[2]);
            let mut out = v;
            for &axis in &order {
                at[axis] += 1;
                let w = self.node(c, at[0], at[1], at[2]);
                for ch in 0..3 {
                    out[ch] += (w[ch] - v[ch]) * r[axis];
                }
                v = w;
            }
            out
        };
        let (lo, hi) = (tetra(c0), tetra(c0 + 1));
        std::array::from_fn(|ch| lo[ch] + rc * (hi[ch] - lo[ch]))
    }

    /// The nodes whose every ink is on the even sub-grid (every other node,
    /// both ends kept) and whose total ink is within `limit`: the starting
    /// points of the inversion.
    fn seeds(&self, limit: f64) -> Vec<([f64; 4], [f64; 3])> {
        let n = self.n;
        let mut levels: Vec<usize> = (0..n).step_by(2).collect();
        if levels.last() != Some(&(n - 1)) {
            levels.push(n - 1);
        }
        let at = |i: usize| i as f64 / (n - 1) as f64;
        let mut seeds = Vec::new();
        for &c in &levels {
            for &m in &levels {
                for &y in &levels {
                    for &k in &levels {
                        let x = [at(c), at(m), at(y), at(k)];
                        if x.iter().sum::<f64>() <= limit + 1e-9 {
                            seeds.push((x, self.node(c, m, y, k)));
                        }
                    }
                }
            }
        }
        seeds
    }
}

/// The projection of `x` onto `{x ∈ [0,1]⁴ : Σx ≤ limit}`, K held at
/// `fixed_k` when given (then C + M + Y ≤ limit − K).
fn project(mut x: [f64; 4], limit: f64, fixed_k: Option<f64>) -> [f64; 4] {
    let free = if let Some(k) = fixed_k {
        x[3] = k;
        3
    } else {
        4
    };
    let budget = limit - fixed_k.unwrap_or(0.0);
    for v in x.iter_mut().take(free) {
        *v = v.clamp(0.0, 1.0);
    }
    let total = |x: &[f64; 4], tau: f64| -> f64 {
        x[..free].iter().map(|v| (v - tau).clamp(0.0, 1.0)).sum()
    };
    if total(&x, 0.0) <= budget {
        return x;
    }
    // Σ clamp(x − τ) is continuous and decreasing in τ: bisect for the budget.
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..50 {
        let mid = 0.5 * (lo + hi);
        if total(&x, mid) > budget {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    for v in x.iter_mut().take(free) {
        *v = (*v - hi).clamp(0.0, 1.0);
    }
    x
}

/// Solves the `n`×`n` system `a x = b` (n ≤ 4) by Gaussian elimination with
/// partial pivoting; `None` when singular.
fn solve(mut a: [[f64; 4]; 4], mut b: [f64; 4], n: usize) -> Option<[f64; 4]> {
    for col in 0..n {
        let pivot = (col..n).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[pivot][col].abs() < 1e-300 {
            return None;
        }
        a.swap(col, pivot);
        b.swap(col, pivot);
        for row in col + 1..n {
            let f = a[row][col] / a[col][col];
            let pivot_row = a[col];
            for (v, p) in a[row][col..n].iter_mut().zip(&pivot_row[col..n]) {
                *v -= f * p;
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = [0.0; 4];
    for row in (0..n).rev() {
        let s: f64 = (row + 1..n).map(|k| a[row][k] * x[k]).sum();
        x[row] = (b[row] - s) / a[row][row];
    }
    Some(x)
}

/// One projected Levenberg–Marquardt solve from `start`; returns the CMYK
/// and its cost.
fn minimise(
    grid: &ForwardGrid,
    target: [f64; 3],
    start: [f64; 4],
    limit: f64,
    k_pref: f64,
    fixed_k: Option<f64>,
) -> ([f64; 4], f64) {
    let free = if fixed_k.is_some() { 3 } else { 4 };
    let residual = |x: [f64; 4]| -> [f64; 4] {
        let lab = grid.lab(x);
        let k = if fixed_k.is_some() {
            0.0
        } else {
            K_WEIGHT * (x[3] - k_pref)
        };
        [
            lab[0] - target[0],
            lab[1] - target[1],
            lab[2] - target[2],
            k,
        ]
    };
    let cost = |r: &[f64; 4]| r.iter().map(|v| v * v).sum::<f64>();
    let mut x = project(start, limit, fixed_k);
    let mut r = residual(x);
    let mut c = cost(&r);
    let mut mu = 1e-3;
    for _ in 0..MAX_ITERATIONS {
        if c < 1e-12 {
            break;
        }
        let mut jac = [[0.0; 4]; 4]; // jac[row][variable]
        for j in 0..free {
            let h = if x[j] + JACOBIAN_STEP <= 1.0 {
                JACOBIAN_STEP
            } else {
                -JACOBIAN_STEP
            };
            let mut xp = x;
            xp[j] += h;
            let rp = residual(xp);
            for i in 0..4 {
                jac[i][j] = (rp[i] - r[i]) / h;
            }
        }
        let mut jtj = [[0.0; 4]; 4];
        let mut jtr = [0.0; 4];
        for a in 0..free {
            for b in 0..free {
                jtj[a][b] = (0..4).map(|i| jac[i][a] * jac[i][b]).sum();
            }
            jtr[a] = -(0..4).map(|i| jac[i][a] * r[i]).sum::<f64>();
        }
        let mut improved = false;
        while mu < 1e8 {
            let mut damped = jtj;
            for (a, row) in damped.iter_mut().enumerate().take(free) {
                row[a] += mu * jtj[a][a].max(1e-6) + 1e-12;
            }
            let Some(step) = solve(damped, jtr, free) else {
                mu *= 10.0;
                continue;
            };
            let mut xn = x;
            for j in 0..free {
                xn[j] += step[j];
            }
            let xn = project(xn, limit, fixed_k);
            let rn = residual(xn);
            let cn = cost(&rn);
            if cn < c {
                let gain = c - cn;
                x = xn;
                r = rn;
                c = cn;
                mu = (mu * 0.3).max(1e-9);
                improved = gain > 1e-12 * (1.0 + c);
                break;
            }
            mu *= 10.0;
        }
        if !improved {
            break;
        }
    }
    (x, c)
}

/// The CMYK of one Lab target and its remaining ΔE*ab (against the grid).
pub(super) struct Inverse {
    /// CMYK, 0..1 per ink, total within the ink limit.
    pub cmyk: [f64; 4],
    /// ΔE*ab between the target and the colour the CMYK prints (0 in gamut).
    pub delta_e: f64,
}

/// The inverse of `grid` at every Lab in `targets` (media-relative).
pub(super) fn invert(
    grid: &ForwardGrid,
    targets: &[[f64; 3]],
    limit: f64,
    black: &BlackGeneration,
    black_l: f64,
) -> Vec<Inverse> {
    use rayon::prelude::*;
    let seeds = grid.seeds(limit);
    targets
        .par_iter()
        .map(|&t| {
            let k_pref = black.k(t, black_l);
            let score = |(x, lab): &([f64; 4], [f64; 3])| {
                let d: f64 = (0..3).map(|i| (lab[i] - t[i]).powi(2)).sum();
                d + (K_WEIGHT * (x[3] - k_pref)).powi(2)
            };
            // The two best starting points.
            let (mut best, mut second) = ((f64::INFINITY, 0), (f64::INFINITY, 0));
            for (i, s) in seeds.iter().enumerate() {
                let v = score(s);
                if v < best.0 {
                    second = best;
                    best = (v, i);
                } else if v < second.0 {
                    second = (v, i);
                }
            }
            let mut found = minimise(grid, t, seeds[best.1].0, limit, k_pref, None);
            if second.0.is_finite() {
                let other = minimise(grid, t, seeds[second.1].0, limit, k_pref, None);
                if other.1 < found.1 {
                    found = other;
                }
            }
            let x = found.0;
            let (x, _) = minimise(grid, t, x, limit, k_pref, Some(x[3]));
            let lab = grid.lab(x);
            let delta_e = (0..3).map(|i| (lab[i] - t[i]).powi(2)).sum::<f64>().sqrt();
            Inverse { cmyk: x, delta_e }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_projection_keeps_the_ink_limit_and_the_box() {
        let x = project([0.9, 1.2, 0.95, 0.8], 3.0, None);
        assert!((x.iter().sum::<f64>() - 3.0).abs() < 1e-9, "{x:?}");
        assert!(x.iter().all(|v| (0.0..=1.0).contains(v)));
        let y = project([0.2, 0.3, -0.1, 0.5], 3.0, None);
        assert_eq!(y, [0.2, 0.3, 0.0, 0.5]);
        let z = project([1.0, 1.0, 1.0, 0.2], 2.5, Some(0.7));
        assert_eq!(z[3], 0.7);
        assert!((z[..3].iter().sum::<f64>() - 1.8).abs() < 1e-9, "{z:?}");
    }

    #[test]
    fn the_grid_interpolates_a_multilinear_function_exactly() {
        // A function linear in each input is reproduced by the tetrahedral
        // scheme only where it is affine; an affine one must come back exactly.
        let n = 5;
        let f = |x: [f64; 4]| [100.0 - 20.0 * x[0] - 30.0 * x[3], 10.0 * x[1], -5.0 * x[2]];
        let at = |i: usize| i as f64 / (n - 1) as f64;
        let mut lab = Vec::new();
        for c in 0..n {
            for m in 0..n {
                for y in 0..n {
                    for k in 0..n {
                        lab.push(f([at(c), at(m), at(y), at(k)]));
                    }
                }
            }
        }
        let grid = ForwardGrid::new(n, lab);
        for x in [[0.13, 0.77, 0.5, 0.31], [1.0, 0.0, 1.0, 0.99], [0.5; 4]] {
            let (got, want) = (grid.lab(x), f(x));
            for i in 0..3 {
                assert!(
                    (got[i] - want[i]).abs() < 1e-9,
                    "{x:?}: {got:?} vs {want:?}"
                );
            }
        }
    }
}
