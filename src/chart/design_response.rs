//! How a printed chart's measured concentrations follow the design levels
//! it was printed with, so that the next chart's levels are chosen from
//! what the printer did rather than from the colour conversion's promise.
//!
//! A chart's design level `d` is a density above the printer's white that
//! the layer colour is asked to carry; the colour conversion (an ICC
//! profile's black generation, its gamut mapping) and the stack decide what
//! the photo then measures. Measured on the demo's skin through the virtual
//! printer's vendor profile, a chart designed as `measured = white + d`
//! measured melanin 0.67 per unit of design from −1.12 and hemoglobin 0.36
//! from −0.27: its hemoglobin levels spanned −0.20 … −0.02 against the
//! skin's 0 … 0.40. The response of one printed chart, a plane in both
//! design levels, is nearly exact (RMS 0.010 and 0.007 over 900 patches):
//!
//! ```text
//! measured_p = a_p + b_pm · d_m + b_ph · d_h        (p = melanin, hemoglobin)
//! ```
//!
//! fitted by least squares over the chart's unflagged patches, and inverted
//! per skin pixel, `d = B⁻¹ (c − a)`: the design the pixel's concentrations
//! `c` need. `target --levels-from --measured-chart` takes the next chart's
//! levels from those design maps.

use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};
use serde::{Deserialize, Serialize};

use crate::io::InputFile;

/// The smallest measured gain per unit of design a pigment may show: below
/// it the measured chart barely responds to its design, and inverting it
/// would ask for designs far beyond anything printed.
pub const MIN_DESIGN_GAIN: f64 = 0.05;

/// Fewest unflagged patches a response is fitted on.
pub const MIN_DESIGN_PATCHES: usize = 9;

/// A measured chart's response to its design levels.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DesignResponse {
    /// The measurement table it was fitted on (`skincal ingest`'s, SHA-256).
    pub measurements: InputFile,
    /// Per measured pigment (melanin, hemoglobin): `[a, b_m, b_h]`, the
    /// intercept and the gain per unit of design melanin and hemoglobin
    /// (density units).
    pub coefficients: [[f64; 3]; 2],
    /// Patches fitted.
    pub patches: usize,
    /// RMS residual per measured pigment, density units.
    pub rms: [f64; 2],
}

impl DesignResponse {
    /// Fits the response to `(design [d_m, d_h], measured [c_m, c_h])`
    /// pairs of one chart read from `measurements`. `Err` names why the
    /// chart cannot design another: too few patches, one level of a
    /// pigment, a pigment that does not follow its design.
    pub fn fit(pairs: &[([f64; 2], [f64; 2])], measurements: InputFile) -> Result<Self, String> {
        let used: Vec<&([f64; 2], [f64; 2])> = pairs
            .iter()
            .filter(|(d, c)| d.iter().chain(c).all(|v| v.is_finite()))
            .collect();
        let n = used.len();
        if n < MIN_DESIGN_PATCHES {
            return Err(format!(
                "{n} usable patches, at least {MIN_DESIGN_PATCHES} are needed"
            ));
        }
        for (k, name) in ["melanin", "hemoglobin"].iter().enumerate() {
            let first = used[0].0[k];
            if used.iter().all(|(d, _)| (d[k] - first).abs() < 1e-9) {
                return Err(format!("the chart prints one {name} level only"));
            }
        }
        let row = |d: &[f64; 2]| Vector3::new(1.0, d[0], d[1]);
        let normal: Matrix3<f64> = used.iter().map(|(d, _)| row(d) * row(d).transpose()).sum();
        let inverse = normal
            .try_inverse()
            .ok_or("the chart's two design levels vary together (they lie on a line)")?;
        let mut coefficients = [[0.0; 3]; 2];
        let mut rms = [0.0; 2];
        for k in 0..2 {
            let rhs: Vector3<f64> = used.iter().map(|(d, c)| row(d) * c[k]).sum();
            let beta = inverse * rhs;
            let sq: f64 = used
                .iter()
                .map(|(d, c)| (beta.dot(&row(d)) - c[k]).powi(2))
                .sum();
            rms[k] = (sq / n as f64).sqrt();
            coefficients[k] = [beta[0], beta[1], beta[2]];
        }
        let response = DesignResponse {
            measurements,
            coefficients,
            patches: n,
            rms,
        };
        response.validate()?;
        Ok(response)
    }

    /// The gain matrix `B` (rows: measured melanin, hemoglobin; columns:
    /// design melanin, hemoglobin).
    fn gain(&self) -> Matrix2<f64> {
        let c = &self.coefficients;
        Matrix2::new(c[0][1], c[0][2], c[1][1], c[1][2])
    }

    /// Finite coefficients, each pigment's own gain at least
    /// [`MIN_DESIGN_GAIN`], and the gains not undone by the cross terms
    /// (`det B` at least `MIN_DESIGN_GAIN²`).
    pub fn validate(&self) -> Result<(), String> {
        if !self.coefficients.iter().flatten().all(|v| v.is_finite()) {
            return Err("a coefficient is not finite".into());
        }
        for (k, name) in ["melanin", "hemoglobin"].iter().enumerate() {
            let own = self.own_gains()[k];
            if own < MIN_DESIGN_GAIN {
                return Err(format!(
                    "the chart's measured {name} follows its design by {own:.3} per unit (at least {MIN_DESIGN_GAIN} is needed): it does not print that pigment"
                ));
            }
        }
        let det = self.gain().determinant();
        if det < MIN_DESIGN_GAIN * MIN_DESIGN_GAIN {
            return Err(format!(
                "the chart's cross-talk undoes its gains (det {det:.4}): one pigment's design moves the other as much as its own"
            ));
        }
        Ok(())
    }

    /// Each pigment's own gain, `[b_mm, b_hh]`: the measured melanin per
    /// unit of melanin design and the hemoglobin per unit of hemoglobin
    /// design.
    pub fn own_gains(&self) -> [f64; 2] {
        [self.coefficients[0][1], self.coefficients[1][2]]
    }

    /// The design `[d_m, d_h]` whose measured concentrations are `c` (`B⁻¹ (c − a)`).
    pub fn design_of(&self, c: [f64; 2]) -> [f64; 2] {
        let a = Vector2::new(self.coefficients[0][0], self.coefficients[1][0]);
        let inverse = self.gain().try_inverse().unwrap_or_else(Matrix2::identity);
        let d = inverse * (Vector2::new(c[0], c[1]) - a);
        [d[0], d[1]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file() -> InputFile {
        InputFile {
            path: "meas/measurements.parquet".into(),
            sha256: "0".repeat(64),
        }
    }

    /// A 6 × 6 chart over `[0.8, 2.6] × [0.2, 0.8]` measured through `f`.
    fn chart(f: impl Fn([f64; 2]) -> [f64; 2]) -> Vec<([f64; 2], [f64; 2])> {
        let mut v = Vec::new();
        for i in 0..6 {
            for j in 0..6 {
                let d = [0.8 + 0.36 * i as f64, 0.2 + 0.12 * j as f64];
                v.push((d, f(d)));
            }
        }
        v
    }

    #[test]
    fn a_plane_is_recovered_and_inverted() {
        // The vendor profile's response on the demo skin, rounded.
        let f = |d: [f64; 2]| {
            [
                -1.117 + 0.672 * d[0] + 0.069 * d[1],
                -0.27 - 0.01 * d[0] + 0.359 * d[1],
            ]
        };
        let r = DesignResponse::fit(&chart(f), file()).unwrap();
        assert_eq!(r.patches, 36);
        assert!(r.rms.iter().all(|v| *v < 1e-12), "{:?}", r.rms);
        assert!((r.coefficients[1][2] - 0.359).abs() < 1e-9);
        for c in [[0.0, 0.0], [1.2, 0.4], [-0.3, 0.9]] {
            let d = r.design_of(c);
            let back = f(d);
            assert!((back[0] - c[0]).abs() < 1e-9 && (back[1] - c[1]).abs() < 1e-9);
        }
    }

    #[test]
    fn a_chart_that_does_not_print_a_pigment_or_prints_one_level_is_refused() {
        let flat = |d: [f64; 2]| [0.7 * d[0], 0.01 * d[1]];
        let e = DesignResponse::fit(&chart(flat), file()).unwrap_err();
        assert!(e.contains("hemoglobin") && e.contains("0.010"), "{e}");
        let one: Vec<_> = chart(|d| d)
            .into_iter()
            .map(|(d, c)| ([d[0], 0.2], c))
            .collect();
        assert!(
            DesignResponse::fit(&one, file())
                .unwrap_err()
                .contains("one hemoglobin level")
        );
        let few: Vec<_> = chart(|d| d).into_iter().take(8).collect();
        assert!(
            DesignResponse::fit(&few, file())
                .unwrap_err()
                .contains("8 usable")
        );
        // Cross-talk as large as the gains: no design separates the pigments.
        let mixed = |d: [f64; 2]| {
            [
                0.5 * d[0] + 0.5 * d[1],
                0.5 * d[0] + 0.5 * d[1] + 0.001 * d[1],
            ]
        };
        assert!(
            DesignResponse::fit(&chart(mixed), file())
                .unwrap_err()
                .contains("cross-talk")
        );
    }
}
