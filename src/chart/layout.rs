//! Where everything goes on the printer bed: the patch grid (optionally
//! scrambled), four corner fiducials and an orientation mark. Millimetres,
//! origin at the chart's top-left corner, x to the right, y down (the feed).

use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use super::ChartError;
use super::spec::LayoutSpec;

/// One patch: which levels it carries and where it is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PatchPlace {
    /// 1-based id, in level order: `melanin_index * hemoglobin_count + hemoglobin_index + 1`.
    pub id: usize,
    /// Index of the melanin level (0-based).
    pub melanin_index: usize,
    /// Index of the hemoglobin level (0-based).
    pub hemoglobin_index: usize,
    /// Grid row (0-based, top = 0).
    pub row: usize,
    /// Grid column (0-based, left = 0).
    pub col: usize,
    /// Location label as ArgyllCMS writes it: row letters (A..Z, AA..) and 1-based column.
    pub location: String,
    /// Top-left corner, mm.
    pub x_mm: f64,
    /// Top-left corner, mm.
    pub y_mm: f64,
    /// Side, mm.
    pub size_mm: f64,
}

/// A solid black square used to register photos of the chart.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fiducial {
    /// `top-left`, `top-right`, `bottom-left`, `bottom-right` or `orientation`.
    pub name: String,
    /// Top-left corner, mm.
    pub x_mm: f64,
    /// Top-left corner, mm.
    pub y_mm: f64,
    /// Side, mm.
    pub size_mm: f64,
}

/// The chart's geometry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Layout {
    /// Chart width, mm.
    pub width_mm: f64,
    /// Chart height, mm.
    pub height_mm: f64,
    /// Grid rows (= melanin levels).
    pub rows: usize,
    /// Grid columns (= hemoglobin levels).
    pub cols: usize,
    /// Distance between patch origins, mm.
    pub pitch_mm: f64,
    /// Top-left corner of the first patch cell, mm (x = y).
    pub grid_origin_mm: f64,
    /// The patches, in id order.
    pub patches: Vec<PatchPlace>,
    /// Four corner fiducials, then the orientation mark: a half-size square
    /// beside the top-left fiducial, on the top edge, which makes a rotation
    /// of 0, 90, 180 or 270° unambiguous.
    pub fiducials: Vec<Fiducial>,
    /// The chart's identity code along its bottom edge (`chart::identity`),
    /// set by `build_chart` from what the chart prints.
    #[serde(default)]
    pub identity: Option<super::identity::IdentityMark>,
}

/// The registration marks of a `width × height` mm sheet: four solid
/// `size`-mm squares `margin` mm in from its corners (`top-left`,
/// `top-right`, `bottom-left`, `bottom-right`), then the orientation mark, a
/// half-size square on the top edge beside the top-left one, which makes a
/// rotation of 0, 90, 180 or 270° unambiguous. Shared by the chart and the
/// print jobs of `skincal render`, so `capture::registration` finds both.
pub fn corner_fiducials(width: f64, height: f64, margin: f64, size: f64) -> Vec<Fiducial> {
    let (m, f) = (margin, size);
    let square = |name: &str, x: f64, y: f64, size: f64| Fiducial {
        name: name.into(),
        x_mm: x,
        y_mm: y,
        size_mm: size,
    };
    vec![
        square("top-left", m, m, f),
        square("top-right", width - m - f, m, f),
        square("bottom-left", m, height - m - f, f),
        square("bottom-right", width - m - f, height - m - f, f),
        square("orientation", m + 1.5 * f, m, 0.5 * f),
    ]
}

impl Layout {
    /// Lays out `melanin_count x hemoglobin_count` patches; fails when the
    /// chart does not fit on the bed, saying the size it needs.
    pub fn new(
        spec: &LayoutSpec,
        melanin_count: usize,
        hemoglobin_count: usize,
    ) -> Result<Self, ChartError> {
        let (rows, cols) = (melanin_count, hemoglobin_count);
        let pitch = spec.patch_mm + spec.gap_mm;
        let origin = spec.margin_mm + spec.fiducial_mm + spec.gap_mm.max(1.0);
        let width = 2.0 * origin + cols as f64 * pitch - spec.gap_mm;
        let height = 2.0 * origin + rows as f64 * pitch - spec.gap_mm;
        let [bed_x, bed_y] = spec.bed_mm;
        if width > bed_x || height > bed_y {
            return Err(ChartError::DoesNotFit {
                width_mm: width,
                height_mm: height,
                bed_x_mm: bed_x,
                bed_y_mm: bed_y,
            });
        }
        let cells = cell_order(rows * cols, spec.scramble, spec.seed);
        let patches = (0..rows * cols)
            .map(|i| {
                let cell = cells[i];
                let (row, col) = (cell / cols, cell % cols);
                PatchPlace {
                    id: i + 1,
                    melanin_index: i / cols,
                    hemoglobin_index: i % cols,
                    row,
                    col,
                    location: format!("{}{}", row_letters(row), col + 1),
                    x_mm: origin + col as f64 * pitch,
                    y_mm: origin + row as f64 * pitch,
                    size_mm: spec.patch_mm,
                }
            })
            .collect();
        let fiducials = corner_fiducials(width, height, spec.margin_mm, spec.fiducial_mm);
        Ok(Self {
            width_mm: width,
            height_mm: height,
            rows,
            cols,
            pitch_mm: pitch,
            grid_origin_mm: origin,
            patches,
            fiducials,
            identity: None,
        })
    }

    /// Patch index (0-based id order) at each grid cell (row-major).
    pub fn patch_at_cell(&self) -> Vec<usize> {
        let mut at = vec![0; self.rows * self.cols];
        for (i, p) in self.patches.iter().enumerate() {
            at[p.row * self.cols + p.col] = i;
        }
        at
    }
}

/// Cell of each patch in id order: the identity, or a seeded shuffle.
fn cell_order(n: usize, scramble: bool, seed: u64) -> Vec<usize> {
    let mut cells: Vec<usize> = (0..n).collect();
    if scramble {
        cells.shuffle(&mut Xoshiro256PlusPlus::seed_from_u64(seed));
    }
    cells
}

/// Row label as ArgyllCMS uses: A..Z, then AA, AB, ... (`row` from 0).
pub fn row_letters(row: usize) -> String {
    let mut n = row + 1;
    let mut s = Vec::new();
    while n > 0 {
        let d = (n - 1) % 26;
        s.push(b'A' + d as u8);
        n = (n - 1) / 26;
    }
    s.reverse();
    String::from_utf8(s).expect("ASCII letters")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chart::spec::ChartSpec;

    fn layout(scramble: bool, seed: u64) -> Layout {
        let mut spec = ChartSpec::default_spec().layout;
        spec.scramble = scramble;
        spec.seed = seed;
        Layout::new(&spec, 30, 30).unwrap()
    }

    #[test]
    fn every_patch_once_and_inside_the_bed() {
        let l = layout(true, 1);
        assert_eq!(l.patches.len(), 900);
        let mut cells: Vec<usize> = l.patches.iter().map(|p| p.row * 30 + p.col).collect();
        cells.sort_unstable();
        assert_eq!(
            cells,
            (0..900).collect::<Vec<_>>(),
            "not a permutation of the cells"
        );
        let mut levels: Vec<(usize, usize)> = l
            .patches
            .iter()
            .map(|p| (p.melanin_index, p.hemoglobin_index))
            .collect();
        levels.dedup();
        assert_eq!(levels.len(), 900);
        let bed = ChartSpec::default_spec().layout.bed_mm;
        assert!(l.width_mm <= bed[0] && l.height_mm <= bed[1]);
        for p in &l.patches {
            assert!(p.x_mm >= 0.0 && p.y_mm >= 0.0);
            assert!(p.x_mm + p.size_mm <= l.width_mm && p.y_mm + p.size_mm <= l.height_mm);
        }
        // Fiducials do not overlap the patch grid.
        for f in &l.fiducials {
            assert!(
                f.x_mm + f.size_mm < l.grid_origin_mm
                    || f.y_mm + f.size_mm < l.grid_origin_mm
                    || f.x_mm > l.width_mm - l.grid_origin_mm
                    || f.y_mm > l.height_mm - l.grid_origin_mm,
                "{f:?}"
            );
        }
    }

    #[test]
    fn scramble_is_reproducible_and_seed_dependent() {
        assert_eq!(layout(true, 7), layout(true, 7));
        assert_ne!(layout(true, 7).patches, layout(true, 8).patches);
        let plain = layout(false, 7);
        assert!(
            plain
                .patches
                .iter()
                .all(|p| p.row == p.melanin_index && p.col == p.hemoglobin_index)
        );
    }

    #[test]
    fn locations_follow_argyll() {
        assert_eq!(row_letters(0), "A");
        assert_eq!(row_letters(25), "Z");
        assert_eq!(row_letters(26), "AA");
        assert_eq!(row_letters(29), "AD");
    }

    #[test]
    fn too_big_for_the_bed_says_the_size() {
        let mut spec = ChartSpec::default_spec().layout;
        spec.patch_mm = 20.0;
        let err = Layout::new(&spec, 30, 30).unwrap_err().to_string();
        assert!(
            err.contains("does not fit") && err.contains("649.0"),
            "{err}"
        );
    }
}
