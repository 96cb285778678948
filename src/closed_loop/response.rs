//! What a print does when its targets move: the measured response `m(t)`
//! of a photographed mockup — the melanin, hemoglobin and shading its photo
//! separates to at each pixel — to the concentrations `t` the pixel asked
//! for, and the target shift that inverts it: the correction `skincal
//! refine` stores.
//!
//! The response is a quadratic in both targets, fitted by least squares
//! over the mockup's pixels. A quadratic, not a per-bin table: a skin's
//! pixels fill a narrow band of the `(c_m, c_h)` plane, and a quadratic
//! carries the offsets, gains, cross-talk and curvature the print shows
//! there while extrapolating gently to the band's corners.
//!
//! The correction at a grid node `a` is the target `s` whose predicted
//! pigments are `a`, `m̂(s) = a`, found by the box-bounded least squares of
//! [`crate::least_squares::minimise`] (a flat response ends at the box
//! rather than running away), damped: `δ(a) = damping · (s − a)`.
//!
//! The shading `k` the print shows (0 = the skin's lightness without its
//! shading, what `compare` judges appearance against) is fitted and
//! reported but not corrected: a target has two degrees of freedom, and
//! spending them on lightness spoils the maps. Measured on the demo's brown
//! skin (shading −0.034, the print 0.75 L* too light): matching the colour
//! in density instead took the mockup's ΔE00 from 0.85 to 0.68 and then
//! 0.72, its hemoglobin RMSE from 6.6 % to 10.9 % and 12.9 %. Lightness is
//! the grey balance's (`fit::grey_balance`).

use nalgebra::{DMatrix, DVector};

use crate::calibration::Range;
use crate::calibration::baked::Axis;
use crate::calibration::refinement::{MAX_SHIFT_SHARE, TargetShift};
use crate::least_squares::{Problem, minimise};
use crate::stats::percentile;

/// Nodes per axis of a correction's grid.
pub const SHIFT_GRID: usize = 17;

/// Fewest pixels a response is fitted on.
pub const MIN_RESPONSE_PIXELS: usize = 1000;

/// Terms of the quadratic response: 1, u_m, u_h, u_m², u_m u_h, u_h².
const TERMS: usize = 6;

/// A print's fitted response to its targets.
#[derive(Clone, Debug)]
pub struct Response {
    /// Mean target (c_m, c_h) of the pixels, density units.
    centre: [f64; 2],
    /// Standard deviation of the targets per pigment (the fit's unit).
    scale: [f64; 2],
    /// Coefficients per output (printed c_m, c_h, shading k), [`TERMS`] each.
    coefficients: [[f64; TERMS]; 3],
    /// RMS residual per output (c_m, c_h, k), density units.
    pub rms: [f64; 3],
    /// Pixels fitted.
    pub pixels: usize,
    /// The 1st and 99th percentile of the targets per pigment.
    pub span: [[f64; 2]; 2],
}

fn terms([u, v]: [f64; 2]) -> [f64; TERMS] {
    [1.0, u, v, u * u, u * v, v * v]
}

impl Response {
    /// Fits the response to `pairs` of target `[c_m, c_h]` and printed
    /// `[c_m, c_h, k]`; pairs with a value that is not finite are left out.
    /// `Err` names why no response can be fitted.
    pub fn fit(pairs: &[([f64; 2], [f64; 3])]) -> Result<Self, String> {
        let used: Vec<&([f64; 2], [f64; 3])> = pairs
            .iter()
            .filter(|(t, p)| t.iter().chain(p).all(|v| v.is_finite()))
            .collect();
        let n = used.len();
        if n < MIN_RESPONSE_PIXELS {
            return Err(format!(
                "only {n} pixels of the print can be compared with targets inside the calibrated range, at least {MIN_RESPONSE_PIXELS} are needed: the skin lies at or beyond the range's ends, which a correction of the targets cannot reach; calibrate with a chart whose levels come from this skin (`skincal target --levels-from`)"
            ));
        }
        let mean = |k: usize| used.iter().map(|(t, _)| t[k]).sum::<f64>() / n as f64;
        let centre = [mean(0), mean(1)];
        let sd = |k: usize| {
            (used
                .iter()
                .map(|(t, _)| (t[k] - centre[k]).powi(2))
                .sum::<f64>()
                / n as f64)
                .sqrt()
        };
        let scale = [sd(0), sd(1)];
        if scale.iter().any(|s| s.is_nan() || *s <= 1e-9) {
            return Err(
                "the print's targets do not vary (a flat image): its response cannot be measured"
                    .into(),
            );
        }
        let unit = |t: &[f64; 2]| [(t[0] - centre[0]) / scale[0], (t[1] - centre[1]) / scale[1]];
        let design = DMatrix::from_fn(n, TERMS, |i, j| terms(unit(&used[i].0))[j]);
        let normal = design.transpose() * &design;
        let cholesky = normal
            .cholesky()
            .ok_or("the print's targets lie on a curve: a quadratic response cannot be fitted")?;
        let mut coefficients = [[0.0; TERMS]; 3];
        let mut rms = [0.0; 3];
        for k in 0..3 {
            let y = DVector::from_iterator(n, used.iter().map(|(_, p)| p[k]));
            let beta = cholesky.solve(&(design.transpose() * &y));
            let residual = &design * &beta - &y;
            rms[k] = (residual.norm_squared() / n as f64).sqrt();
            coefficients[k].copy_from_slice(beta.as_slice());
        }
        let targets = |k: usize| -> Vec<f32> { used.iter().map(|(t, _)| t[k] as f32).collect() };
        let span = [0, 1].map(|k| {
            let t = targets(k);
            [
                percentile(&t, 1.0).unwrap_or(centre[k]),
                percentile(&t, 99.0).unwrap_or(centre[k]),
            ]
        });
        Ok(Response {
            centre,
            scale,
            coefficients,
            rms,
            pixels: n,
            span,
        })
    }

    /// The predicted print `[c_m, c_h, k]` of target `t`.
    pub fn predict(&self, t: [f64; 2]) -> [f64; 3] {
        let u = [
            (t[0] - self.centre[0]) / self.scale[0],
            (t[1] - self.centre[1]) / self.scale[1],
        ];
        let z = terms(u);
        self.coefficients
            .map(|c| c.iter().zip(&z).map(|(a, b)| a * b).sum())
    }

    /// `∂ printed / ∂ target` at the pixels' mean target: row `k` is
    /// printed melanin, hemoglobin, shading; column the target moved. A
    /// calibration that prints what it is asked has the identity over a
    /// zero row.
    pub fn gain_at_centre(&self) -> [[f64; 2]; 3] {
        // At u = 0 only the linear terms remain.
        self.coefficients
            .map(|c| [c[1] / self.scale[0], c[2] / self.scale[1]])
    }

    /// The predicted print at the pixels' mean target, `[c_m, c_h, k]`.
    pub fn at_centre(&self) -> [f64; 3] {
        self.predict(self.centre)
    }

    /// The mean target `[c_m, c_h]` of the pixels fitted.
    pub fn centre(&self) -> [f64; 2] {
        self.centre
    }

    /// The damped correction that brings the predicted pigments onto their
    /// targets, on a [`SHIFT_GRID`]² grid over the pixels' 1st–99th
    /// percentile box: at each node `a`, `damping · (s − a)` with `s` the
    /// target whose predicted pigments are nearest `a`, `s − a` bounded so
    /// the shift stays within [`MAX_SHIFT_SHARE`] of `range`. Returns the
    /// shift and how many nodes met that bound.
    pub fn correction(&self, range: &Range, damping: f64) -> (TargetShift, usize) {
        let axis = |k: usize| {
            let [lo, hi] = self.span[k];
            let half = ((hi - lo) / 2.0).max(1e-3);
            let mid = (lo + hi) / 2.0;
            Axis {
                min: mid - half,
                max: mid + half,
                count: SHIFT_GRID,
            }
        };
        let (c_m, c_h) = (axis(0), axis(1));
        let widths = [range.c_m[1] - range.c_m[0], range.c_h[1] - range.c_h[0]];
        let reach = widths.map(|w| MAX_SHIFT_SHARE * w / damping);
        let mut bounded = 0;
        let values = (0..SHIFT_GRID)
            .flat_map(|j| (0..SHIFT_GRID).map(move |i| [c_m.node(i), c_h.node(j)]))
            .map(|a| {
                let lower = [a[0] - reach[0], a[1] - reach[1]];
                let upper = [a[0] + reach[0], a[1] + reach[1]];
                let problem = Problem {
                    lower: &lower,
                    upper: &upper,
                    max_iterations: 100,
                    jacobian_step: 1e-7,
                };
                let solved = minimise(&problem, &a, 2, |s, r| {
                    let p = self.predict([s[0], s[1]]);
                    r[0] = p[0] - a[0];
                    r[1] = p[1] - a[1];
                });
                let at_bound = (0..2).any(|k| {
                    let x = solved.x[k];
                    (x - lower[k]).abs() < 1e-9 * reach[k] || (upper[k] - x).abs() < 1e-9 * reach[k]
                });
                bounded += usize::from(at_bound);
                [0, 1].map(|k| damping * (solved.x[k] - a[k]))
            })
            .collect();
        (TargetShift { c_m, c_h, values }, bounded)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Targets on a jittered grid over `[0.5, 1.5] × [0.2, 0.8]`.
    fn targets() -> Vec<[f64; 2]> {
        let mut t = Vec::new();
        for j in 0..60 {
            for i in 0..60 {
                let jitter = ((i * 7 + j * 13) % 11) as f64 / 110.0;
                t.push([0.5 + i as f64 / 59.0, 0.2 + (j as f64 + jitter) / 98.3]);
            }
        }
        t
    }

    const RANGE: Range = Range {
        c_m: [0.0, 3.0],
        c_h: [0.0, 2.0],
    };

    #[test]
    fn a_print_with_offset_gain_and_cross_talk_is_inverted_exactly_at_full_damping() {
        // The print: melanin 10 % short plus 0.05, and 0.2 of the
        // hemoglobin target leaking into it; hemoglobin slightly curved.
        let print = |t: [f64; 2]| {
            [
                0.9 * t[0] + 0.2 * t[1] + 0.05,
                t[1] - 0.1 * (t[1] - 0.5).powi(2),
                0.0,
            ]
        };
        let pairs: Vec<_> = targets().into_iter().map(|t| (t, print(t))).collect();
        let response = Response::fit(&pairs).unwrap();
        assert!(
            response.rms.iter().all(|r| *r < 1e-12),
            "{:?}",
            response.rms
        );
        let g = response.gain_at_centre();
        assert!(
            (g[0][0] - 0.9).abs() < 1e-9 && (g[0][1] - 0.2).abs() < 1e-9,
            "{g:?}"
        );
        let (shift, bounded) = response.correction(&RANGE, 1.0);
        assert_eq!(bounded, 0);
        // Asking for a + δ(a) prints a, at nodes and between them.
        for a in [[0.6, 0.3], [1.0, 0.5], [1.37, 0.71]] {
            let [dm, dh] = shift.at(a[0], a[1]);
            let printed = print([a[0] + dm, a[1] + dh]);
            assert!((printed[0] - a[0]).abs() < 2e-3, "{a:?}: {printed:?}");
            assert!((printed[1] - a[1]).abs() < 2e-3, "{a:?}: {printed:?}");
        }
        // Half damping: half the shift.
        let (half, _) = response.correction(&RANGE, 0.5);
        let (full, halved) = (shift.at(1.0, 0.5), half.at(1.0, 0.5));
        assert!(
            (halved[0] - 0.5 * full[0]).abs() < 1e-9,
            "{full:?} {halved:?}"
        );
    }

    #[test]
    fn a_print_too_light_is_reported_not_corrected() {
        // The pigments print as asked but 0.03 too light along the grey axis.
        let pairs: Vec<_> = targets()
            .into_iter()
            .map(|t| (t, [t[0], t[1], -0.03]))
            .collect();
        let response = Response::fit(&pairs).unwrap();
        assert!((response.at_centre()[2] + 0.03).abs() < 1e-12);
        let (shift, _) = response.correction(&RANGE, 1.0);
        assert!(
            shift.largest().iter().all(|d| *d < 1e-6),
            "{:?}",
            shift.largest()
        );
    }

    #[test]
    fn a_print_that_ignores_its_targets_is_bounded_not_chased() {
        // Melanin prints 0.01 of what it is asked for: the inverse would
        // shift by 100×; the bound holds it to a quarter of the range.
        let pairs: Vec<_> = targets()
            .into_iter()
            .map(|t| (t, [0.01 * t[0], t[1], 0.0]))
            .collect();
        let response = Response::fit(&pairs).unwrap();
        let (shift, bounded) = response.correction(&RANGE, 0.7);
        assert!(bounded > 0);
        assert!(
            shift.largest()[0] <= MAX_SHIFT_SHARE * 3.0 + 1e-9,
            "{:?}",
            shift.largest()
        );
        assert!(shift.validate(&RANGE).is_ok());
    }

    #[test]
    fn too_few_or_flat_targets_are_refused() {
        let few: Vec<_> = targets()[..500]
            .iter()
            .map(|&t| (t, [t[0], t[1], 0.0]))
            .collect();
        assert!(Response::fit(&few).unwrap_err().contains("500 pixels"));
        let flat: Vec<_> = (0..2000).map(|_| ([1.0, 0.5], [1.0, 0.5, 0.0])).collect();
        assert!(Response::fit(&flat).unwrap_err().contains("do not vary"));
    }
}
