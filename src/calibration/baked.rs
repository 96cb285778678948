//! The baked table: both layers' CMYK on a regular grid over the calibrated
//! `(c_m, c_h)` range, for tools that do not want to evaluate models.

use serde::{Deserialize, Serialize};

/// The interpolation rule stated in every calibration file.
pub const BILINEAR_RULE: &str = "bilinear in (c_m, c_h) between the four surrounding grid nodes; \
    node (i, j) is at c_m = c_m_min + i (c_m_max - c_m_min) / (count - 1) and likewise c_h; \
    values[j * count + i] (c_m varies fastest); inputs outside the range are clamped to it";

/// Grid points per axis in a published calibration.
pub const DEFAULT_GRID: usize = 65;
/// The most grid points per axis a baked table may have (what `publish`
/// bakes at most; a file's axes are checked against it before any lookup).
pub const MAX_GRID: usize = 513;

/// One grid axis.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    pub min: f64,
    pub max: f64,
    pub count: usize,
}

impl Axis {
    /// The value of node `i`.
    pub fn node(&self, i: usize) -> f64 {
        self.min + (self.max - self.min) * i as f64 / (self.count - 1) as f64
    }

    /// 2..=[`MAX_GRID`] nodes over a finite, non-empty range; `Err` names
    /// the `table` and the axis `name`.
    pub fn check(&self, table: &str, name: &str) -> Result<(), String> {
        let ok = (2..=MAX_GRID).contains(&self.count)
            && self.min.is_finite()
            && self.max.is_finite()
            && self.max > self.min;
        if ok {
            Ok(())
        } else {
            Err(format!("{table} axis {name} is invalid ({self:?})"))
        }
    }

    /// The cell index and the fraction within it of `v` (clamped to the range).
    fn locate(&self, v: f64) -> (usize, f64) {
        let t = ((v - self.min) / (self.max - self.min)).clamp(0.0, 1.0) * (self.count - 1) as f64;
        let i = (t.floor() as usize).min(self.count - 2);
        (i, t - i as f64)
    }
}

/// Bilinear interpolation at `(c_m, c_h)` (clamped to the axes' range) of
/// `values` on the grid `c_m × c_h` ([`BILINEAR_RULE`]'s order: `c_m`
/// varies fastest); `values` holds `c_m.count · c_h.count` nodes.
pub fn bilinear<const N: usize>(
    c_m_axis: Axis,
    c_h_axis: Axis,
    values: &[[f64; N]],
    c_m: f64,
    c_h: f64,
) -> [f64; N] {
    let (i, fx) = c_m_axis.locate(c_m);
    let (j, fy) = c_h_axis.locate(c_h);
    let n = c_m_axis.count;
    let (a, b) = (values[j * n + i], values[j * n + i + 1]);
    let (c, d) = (values[(j + 1) * n + i], values[(j + 1) * n + i + 1]);
    std::array::from_fn(|k| {
        let top = a[k] + (b[k] - a[k]) * fx;
        let bottom = c[k] + (d[k] - c[k]) * fx;
        top + (bottom - top) * fy
    })
}

/// CMYK (0..1) of both layers on a `(c_m, c_h)` grid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BakedTable {
    pub c_m: Axis,
    pub c_h: Axis,
    /// How to read between the nodes (see [`BILINEAR_RULE`]).
    pub interpolation: String,
    /// `values[j * c_m.count + i]` for `c_m` node `i`, `c_h` node `j`.
    pub melanin: Vec<[f64; 4]>,
    pub hemoglobin: Vec<[f64; 4]>,
}

impl BakedTable {
    /// Evaluates `f(c_m, c_h) -> (melanin CMYK, hemoglobin CMYK)` at every node.
    pub fn bake(
        c_m: Axis,
        c_h: Axis,
        f: impl Fn(&[(f64, f64)]) -> Vec<([f64; 4], [f64; 4])>,
    ) -> Self {
        let nodes: Vec<(f64, f64)> = (0..c_h.count)
            .flat_map(|j| (0..c_m.count).map(move |i| (c_m.node(i), c_h.node(j))))
            .collect();
        let values = f(&nodes);
        Self {
            c_m,
            c_h,
            interpolation: BILINEAR_RULE.into(),
            melanin: values.iter().map(|v| v.0).collect(),
            hemoglobin: values.iter().map(|v| v.1).collect(),
        }
    }

    /// The largest difference (CMYK 0..1) between the table and what
    /// `f` gives at its nodes (as [`bake`](Self::bake) calls it).
    pub fn largest_difference(
        &self,
        f: impl Fn(&[(f64, f64)]) -> Vec<([f64; 4], [f64; 4])>,
    ) -> f64 {
        let fresh = Self::bake(self.c_m, self.c_h, f);
        let pairs = |a: &[[f64; 4]], b: &[[f64; 4]]| -> f64 {
            a.iter()
                .flatten()
                .zip(b.iter().flatten())
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max)
        };
        pairs(&self.melanin, &fresh.melanin).max(pairs(&self.hemoglobin, &fresh.hemoglobin))
    }

    /// Bilinear interpolation of both layers at `(c_m, c_h)`, clamped to the range.
    pub fn lookup(&self, c_m: f64, c_h: f64) -> ([f64; 4], [f64; 4]) {
        let at = |table: &[[f64; 4]]| bilinear(self.c_m, self.c_h, table, c_m, c_h);
        (at(&self.melanin), at(&self.hemoglobin))
    }

    /// Shapes and values are what a reader may rely on.
    pub fn validate(&self) -> Result<(), String> {
        self.c_m.check("baked table", "c_m")?;
        self.c_h.check("baked table", "c_h")?;
        let n = self.c_m.count * self.c_h.count;
        for (name, v) in [("melanin", &self.melanin), ("hemoglobin", &self.hemoglobin)] {
            if v.len() != n {
                return Err(format!(
                    "baked table {name} has {} values, expected {n}",
                    v.len()
                ));
            }
            if v.iter().flatten().any(|x| !(0.0..=1.0).contains(x)) {
                return Err(format!("baked table {name} has CMYK outside 0..1"));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bilinear_is_exact_on_bilinear_functions_and_clamps() {
        let axis = |min, max| Axis { min, max, count: 5 };
        let f = |cm: f64, ch: f64| {
            [
                0.1 * cm + 0.2 * ch + 0.05 * cm * ch,
                cm / 4.0,
                ch / 4.0,
                0.0,
            ]
        };
        let t = BakedTable::bake(axis(0.0, 2.0), axis(0.5, 1.5), |nodes| {
            nodes.iter().map(|&(m, h)| (f(m, h), f(h, m))).collect()
        });
        let (mel, _) = t.lookup(0.73, 1.11);
        for (a, b) in mel.iter().zip(f(0.73, 1.11)) {
            assert!((a - b).abs() < 1e-12);
        }
        // Outside: clamped to the nearest edge.
        assert_eq!(t.lookup(-1.0, 9.0).0, t.lookup(0.0, 1.5).0);
        assert!(t.validate().is_ok());
    }

    #[test]
    fn axes_beyond_the_grid_bound_are_refused_before_any_lookup() {
        // 2^32 nodes on each axis: the product wraps to 0 in a release
        // build, which would pass an empty table.
        let huge = Axis {
            min: 0.0,
            max: 1.0,
            count: 1 << 32,
        };
        let t = BakedTable {
            c_m: huge,
            c_h: huge,
            interpolation: BILINEAR_RULE.into(),
            melanin: Vec::new(),
            hemoglobin: Vec::new(),
        };
        let e = t.validate().unwrap_err();
        assert!(e.contains("axis c_m"), "{e}");
    }
}
