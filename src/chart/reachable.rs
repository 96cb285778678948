//! The colours a chart's design printed, as the camera measured them: the
//! forward model of a calibration's design that `compare` judges a skin
//! against (its gamut floor, `closed_loop::gamut_floor`).
//!
//! A chart prints one patch per (melanin level, hemoglobin level) of its
//! design, and ingest measures each patch's linear camera RGB relative to
//! white (the 10 % trimmed mean). Between patches the model interpolates
//! bilinearly over the two level indices in optical density `−ln v`, where
//! pigments add (the skin model of Tsumura et al., DESIGN.md). A calibration
//! fitted on the chart prints, per pixel, a point of this design at the
//! chart's stack and grey balance: the sheet of colours it can reach. It is
//! a floor for calibrations of this design, not of the printer: other ink
//! mixtures than the design's reach other colours.

use serde::{Deserialize, Serialize};

/// What [`ReachableColours::description`] says of a sheet built from a
/// measured chart.
pub const REACHABLE_DESCRIPTION: &str = "the calibration's chart as measured: linear camera RGB relative to white (10 % trimmed mean) per design node, melanin index major, interpolated bilinearly in optical density between nodes";

/// Largest camera reading relative to white a patch may have: a print
/// reflects no more than the white reference, and 1.5 leaves room for a
/// reference whose reflectance factor is below 1 and for noise.
pub const MAX_RELATIVE_READING: f64 = 1.5;

/// The measured colours of a chart's design grid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReachableColours {
    /// What the colours are and how they are interpolated.
    pub description: String,
    /// Levels of the design, `[melanin, hemoglobin]`, at least 2 each.
    pub levels: [usize; 2],
    /// Linear camera RGB relative to white, (0, [`MAX_RELATIVE_READING`]],
    /// per design node `i_m · levels[1] + i_h`; `null` where the patch was
    /// flagged or not measured.
    pub rgb: Vec<Option<[f64; 3]>>,
}

impl ReachableColours {
    /// The sheet of a `levels` design from its measured patches: each with
    /// its level indices `[i_m, i_h]` and its reading (`None` when flagged).
    /// Refused when an index lies outside the design, a node is given twice
    /// or the sheet is not possible ([`Self::check`]).
    pub fn from_patches(
        levels: [usize; 2],
        patches: impl IntoIterator<Item = ([usize; 2], Option<[f64; 3]>)>,
    ) -> Result<Self, String> {
        let mut rgb = vec![None; levels[0].saturating_mul(levels[1])];
        let mut seen = vec![false; rgb.len()];
        for ([m, h], reading) in patches {
            if m >= levels[0] || h >= levels[1] {
                return Err(format!(
                    "a patch has level indices ({m}, {h}) outside the {}x{} design",
                    levels[0], levels[1]
                ));
            }
            let node = m * levels[1] + h;
            if std::mem::replace(&mut seen[node], true) {
                return Err(format!("two patches have level indices ({m}, {h})"));
            }
            rgb[node] = reading;
        }
        let sheet = ReachableColours {
            description: REACHABLE_DESCRIPTION.into(),
            levels,
            rgb,
        };
        sheet.check()?;
        Ok(sheet)
    }

    /// The sheet is possible: at least 2 levels per pigment, one reading
    /// per node, every reading finite in (0, [`MAX_RELATIVE_READING`]], and
    /// at least one cell measured at all four corners.
    pub fn check(&self) -> Result<(), String> {
        let [nm, nh] = self.levels;
        if nm < 2 || nh < 2 {
            return Err(format!(
                "the reachable colours need at least 2 levels per pigment, not {nm}x{nh}"
            ));
        }
        if self.rgb.len() != nm * nh {
            return Err(format!(
                "the reachable colours hold {} nodes for a {nm}x{nh} design",
                self.rgb.len()
            ));
        }
        for (node, c) in self.rgb.iter().enumerate() {
            if let Some(c) = c
                && !c
                    .iter()
                    .all(|v| v.is_finite() && *v > 0.0 && *v <= MAX_RELATIVE_READING)
            {
                return Err(format!(
                    "the reachable colour of node {node} is {c:?}: a reading relative to white must lie in (0, {MAX_RELATIVE_READING}]"
                ));
            }
        }
        if self.cells().next().is_none() {
            return Err("no cell of the design has all four corners measured".into());
        }
        Ok(())
    }

    /// The cells `[i_m, i_h]` (lower corner) whose four corners were measured.
    pub fn cells(&self) -> impl Iterator<Item = [usize; 2]> + '_ {
        let [nm, nh] = self.levels;
        (0..nm.saturating_sub(1))
            .flat_map(move |m| (0..nh.saturating_sub(1)).map(move |h| [m, h]))
            .filter(move |&[m, h]| {
                [[m, h], [m + 1, h], [m, h + 1], [m + 1, h + 1]]
                    .iter()
                    .all(|&[a, b]| self.rgb[a * nh + b].is_some())
            })
    }

    /// The sheet sampled `subdivisions` (≥ 1) steps per cell along each
    /// index: a `((nm − 1)·s + 1) × ((nh − 1)·s + 1)` grid, melanin major,
    /// of the interpolated readings (`None` outside every measured cell).
    pub fn sampled(&self, subdivisions: usize) -> SampledSheet {
        let s = subdivisions.max(1);
        let [nm, nh] = self.levels;
        let size = [(nm - 1) * s + 1, (nh - 1) * s + 1];
        let mut rgb = vec![None; size[0] * size[1]];
        let density = |m: usize, h: usize| {
            self.rgb[m * nh + h]
                .map(|c| c.map(|v| -v.ln()))
                .expect("a measured corner")
        };
        for [m, h] in self.cells() {
            let corners = [
                density(m, h),
                density(m + 1, h),
                density(m, h + 1),
                density(m + 1, h + 1),
            ];
            for a in 0..=s {
                for b in 0..=s {
                    let (fm, fh) = (a as f64 / s as f64, b as f64 / s as f64);
                    let c: [f64; 3] = std::array::from_fn(|k| {
                        let low = corners[0][k] + (corners[1][k] - corners[0][k]) * fm;
                        let high = corners[2][k] + (corners[3][k] - corners[2][k]) * fm;
                        (-(low + (high - low) * fh)).exp()
                    });
                    rgb[(m * s + a) * size[1] + h * s + b] = Some(c);
                }
            }
        }
        SampledSheet {
            subdivisions: s,
            size,
            rgb,
        }
    }
}

/// [`ReachableColours`] on a finer grid.
#[derive(Clone, Debug, PartialEq)]
pub struct SampledSheet {
    /// Grid steps per design cell.
    pub subdivisions: usize,
    /// Grid points per axis, `[melanin, hemoglobin]`.
    pub size: [usize; 2],
    /// Linear camera RGB relative to white per point, melanin major;
    /// `None` outside every measured cell.
    pub rgb: Vec<Option<[f64; 3]>>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_by_two() -> ReachableColours {
        ReachableColours::from_patches(
            [2, 2],
            [
                ([0, 0], Some([0.8, 0.7, 0.6])),
                ([0, 1], Some([0.8, 0.5, 0.6])),
                ([1, 0], Some([0.4, 0.7, 0.6])),
                ([1, 1], Some([0.4, 0.5, 0.6])),
            ],
        )
        .expect("a possible sheet")
    }

    #[test]
    fn the_sheet_interpolates_in_density_between_nodes() {
        let s = two_by_two().sampled(2);
        assert_eq!(s.size, [3, 3]);
        // The cell's centre: the geometric mean of the corners.
        let centre = s.rgb[4].expect("inside the cell");
        assert!(
            (centre[0] - (0.8f64 * 0.4).sqrt()).abs() < 1e-12,
            "{centre:?}"
        );
        assert!((centre[1] - (0.7f64 * 0.5).sqrt()).abs() < 1e-12);
        assert!((centre[2] - 0.6).abs() < 1e-12);
        assert_eq!(s.rgb[0], Some([0.8, 0.7, 0.6]));
    }

    #[test]
    fn impossible_sheets_are_refused() {
        let mut s = two_by_two();
        s.rgb[3] = Some([0.4, f64::NAN, 0.6]);
        assert!(s.check().unwrap_err().contains("node 3"));
        let mut s = two_by_two();
        s.rgb[1] = None;
        assert!(s.check().unwrap_err().contains("four corners"));
        let mut s = two_by_two();
        s.rgb.pop();
        assert!(s.check().unwrap_err().contains("3 nodes"));
        assert!(
            ReachableColours::from_patches([2, 2], [([2, 0], Some([0.5; 3]))])
                .unwrap_err()
                .contains("outside")
        );
        assert!(
            ReachableColours::from_patches(
                [2, 2],
                [([0, 0], Some([0.5; 3])), ([0, 0], Some([0.5; 3]))]
            )
            .unwrap_err()
            .contains("two patches")
        );
    }

    #[test]
    fn a_flagged_corner_leaves_its_cells_out() {
        let patches = (0..3)
            .flat_map(|m| (0..3).map(move |h| ([m, h], ((m, h) != (2, 2)).then_some([0.5; 3]))));
        let sheet = ReachableColours::from_patches([3, 3], patches).unwrap();
        assert_eq!(sheet.cells().count(), 3);
        let s = sheet.sampled(1);
        assert!(s.rgb[8].is_none());
        assert!(s.rgb[7].is_some());
    }
}
