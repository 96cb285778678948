//! A calibration refined from a photographed print of it: the damped
//! correction of its targets that `skincal refine` derives from a
//! `skincal compare` of a mockup, stored in the next version of the file.
//!
//! A correction is a shift of the concentrations asked of the printer,
//! `(c_m, c_h) ↦ (c_m, c_h) + δ(c_m, c_h)`, tabulated on a grid over the
//! concentrations the mockup's pixels asked for (bilinear between nodes,
//! the edge's value beyond them). A refined calibration predicts at the
//! shifted target: `predict(c) = models(c + δ_n(c) + …)`, the newest
//! correction applied first (each was measured through the ones before it),
//! and its baked table is baked through the shifts, so a reader of the
//! table prints what `predict` gives. How `δ` is measured: see
//! `closed_loop::refine`.

use serde::{Deserialize, Serialize};

use super::baked::{Axis, bilinear};
use crate::io::InputFile;

/// The largest shift a correction may hold, as a share of the calibrated
/// range of each pigment: a correction beyond it says the print does not
/// follow its targets, which a damped step must not chase.
pub const MAX_SHIFT_SHARE: f64 = 0.25;

/// The closed-loop figures of the comparison a correction came from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RefinedFrom {
    /// RMSE of the print's melanin map, % of the original's range.
    pub melanin_rmse_percent: f64,
    /// RMSE of the print's hemoglobin map, % of the original's range.
    pub hemoglobin_rmse_percent: f64,
    /// S-CIELAB CIEDE2000 mean over the interior (absent when the
    /// comparison had none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub delta_e00_mean: Option<f64>,
}

/// A target shift on a regular grid (the baked table's layout,
/// [`super::baked::BILINEAR_RULE`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TargetShift {
    pub c_m: Axis,
    pub c_h: Axis,
    /// `[Δc_m, Δc_h]` (density units) at node `(i, j)`: `values[j * c_m.count + i]`.
    pub values: Vec<[f64; 2]>,
}

impl TargetShift {
    /// The shift at `(c_m, c_h)`: bilinear, the edge's value outside the grid.
    pub fn at(&self, c_m: f64, c_h: f64) -> [f64; 2] {
        bilinear(self.c_m, self.c_h, &self.values, c_m, c_h)
    }

    /// The largest shift of each pigment, density units.
    pub fn largest(&self) -> [f64; 2] {
        let most = |k: usize| self.values.iter().map(|v| v[k].abs()).fold(0.0, f64::max);
        [most(0), most(1)]
    }

    /// Shapes, finite values, each shift within [`MAX_SHIFT_SHARE`] of the
    /// calibrated `range` width of its pigment.
    pub fn validate(&self, range: &super::Range) -> Result<(), String> {
        self.c_m.check("shift", "c_m")?;
        self.c_h.check("shift", "c_h")?;
        let n = self.c_m.count * self.c_h.count;
        if self.values.len() != n {
            return Err(format!(
                "shift has {} values, expected {n}",
                self.values.len()
            ));
        }
        let widths = [range.c_m[1] - range.c_m[0], range.c_h[1] - range.c_h[0]];
        let largest = self.largest();
        for (k, name) in ["c_m", "c_h"].iter().enumerate() {
            if !(largest[k].is_finite() && largest[k] <= MAX_SHIFT_SHARE * widths[k] + 1e-12) {
                return Err(format!(
                    "shift of {name} reaches {:.4}, more than {MAX_SHIFT_SHARE} of the calibrated range ({:.4})",
                    largest[k], widths[k]
                ));
            }
        }
        Ok(())
    }
}

/// One correction: where it came from and the shift.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Refinement {
    /// The version it refines, `NAME@VERSION`, and that file's checksum.
    pub refines: String,
    pub refines_checksum: String,
    /// The `comparison.json` it was measured from, and the print job and
    /// photo that comparison read (SHA-256 each).
    pub comparison: InputFile,
    pub job: InputFile,
    pub photo: InputFile,
    /// That comparison's figures.
    pub measured: RefinedFrom,
    /// Share of the measured correction applied, 0 < damping <= 1.
    pub damping: f64,
    /// Pixels the print's response was fitted on.
    pub pixels: usize,
    /// RMS residual of the fitted response, density units (melanin,
    /// hemoglobin, shading).
    pub response_rms: [f64; 3],
    /// The target shift.
    pub shift: TargetShift,
}

impl Refinement {
    /// The damping in range and the shift valid for `range`.
    pub fn validate(&self, range: &super::Range) -> Result<(), String> {
        if !(self.damping > 0.0 && self.damping <= 1.0) {
            return Err(format!("damping {} is not in (0, 1]", self.damping));
        }
        if !self.response_rms.iter().all(|v| v.is_finite() && *v >= 0.0) {
            return Err("response_rms must be finite and >= 0".into());
        }
        self.shift.validate(range)
    }
}

/// `(c_m, c_h)` through every correction of `refinements` (oldest first
/// in the slice), the newest applied first.
pub fn shifted_target(refinements: &[Refinement], c_m: f64, c_h: f64) -> (f64, f64) {
    refinements.iter().rev().fold((c_m, c_h), |(m, h), r| {
        let [dm, dh] = r.shift.at(m, h);
        (m + dm, h + dh)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shift(values: impl Fn(f64, f64) -> [f64; 2]) -> TargetShift {
        let axis = |min, max| Axis { min, max, count: 3 };
        let (c_m, c_h) = (axis(0.0, 1.0), axis(0.0, 2.0));
        let values = (0..3)
            .flat_map(|j| (0..3).map(move |i| (c_m.node(i), c_h.node(j))))
            .map(|(m, h)| values(m, h))
            .collect();
        TargetShift { c_m, c_h, values }
    }

    fn refinement(s: TargetShift) -> Refinement {
        let file = InputFile {
            path: "x".into(),
            sha256: "0".repeat(64),
        };
        Refinement {
            refines: "a@1".into(),
            refines_checksum: String::new(),
            comparison: file.clone(),
            job: file.clone(),
            photo: file,
            measured: RefinedFrom {
                melanin_rmse_percent: 1.0,
                hemoglobin_rmse_percent: 1.0,
                delta_e00_mean: None,
            },
            damping: 0.5,
            pixels: 10,
            response_rms: [0.0; 3],
            shift: s,
        }
    }

    #[test]
    fn the_newest_correction_applies_first_and_the_edge_holds_beyond_the_grid() {
        let older = refinement(shift(|m, _| [0.1 * m, 0.0]));
        let newer = refinement(shift(|_, _| [0.5, 0.25]));
        // Newer first: 0.4 → 0.9 (+0.5), then older at 0.9: +0.09.
        let (m, h) = shifted_target(&[older.clone(), newer], 0.4, 1.0);
        assert!(
            (m - 0.99).abs() < 1e-12 && (h - 1.25).abs() < 1e-12,
            "{m} {h}"
        );
        // Beyond the grid (c_m 3 > 1): the edge node's shift, 0.1.
        let (m, _) = shifted_target(&[older], 3.0, 1.0);
        assert!((m - 3.1).abs() < 1e-12, "{m}");
    }

    #[test]
    fn a_shift_beyond_a_quarter_of_the_range_or_a_bad_damping_is_refused() {
        let range = super::super::Range {
            c_m: [0.0, 1.0],
            c_h: [0.0, 2.0],
        };
        assert!(
            refinement(shift(|_, _| [0.25, 0.5]))
                .validate(&range)
                .is_ok()
        );
        let e = refinement(shift(|_, _| [0.3, 0.0]))
            .validate(&range)
            .unwrap_err();
        assert!(e.contains("c_m"), "{e}");
        let mut r = refinement(shift(|_, _| [0.0, 0.0]));
        r.damping = 0.0;
        assert!(r.validate(&range).unwrap_err().contains("damping"));
        r.damping = 1.0;
        r.shift.values.pop();
        assert!(r.validate(&range).unwrap_err().contains("values"));
    }
}
