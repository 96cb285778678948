//! The virtual printer's CMYK characterisation chart, as a printer vendor
//! prints one to build the printer's ICC profile: a fixed set of CMYK
//! patches on one sheet, printed as one CMYK layer on the white ink with the
//! stack of the conventional one-layer print (`render::render_conventional`
//! in the melanin layer's place, clear n2 = n3 = 0, the default chart's n1
//! and white), Floyd–Steinberg halftoned at the printer's resolution, so the
//! dot gain and the inks' interactions are the printer's own.
//!
//! The patch set is a factorial grid in the manner of ISO 12642-2
//! (IT8.7/4): a CMY cube at each of six K levels, finest without black and
//! coarser where K hides more, plus single-ink ramps in 5 % steps and four
//! paper-white patches (ArgyllCMS's `targen` also prints four). It is not
//! the ISO set; [`patch_set`] lists it exactly.

use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;

use super::print_photo::{LayerPlanes, Sheet};
use crate::chart::layout::row_letters;
use crate::chart::raster::MM_PER_INCH;
use crate::chart::spec::{ChartSpec, StackSpec};
use crate::halftone::{Scan, diffuse};

/// CMY levels (%) of the cube printed at each K level (%).
const CUBES: [(f64, &[f64]); 6] = [
    (0.0, &[0.0, 10.0, 20.0, 30.0, 40.0, 55.0, 70.0, 85.0, 100.0]),
    (20.0, &[0.0, 20.0, 40.0, 70.0, 100.0]),
    (40.0, &[0.0, 20.0, 40.0, 70.0, 100.0]),
    (60.0, &[0.0, 40.0, 70.0, 100.0]),
    (80.0, &[0.0, 40.0, 100.0]),
    (100.0, &[0.0, 100.0]),
];
/// Step of the single-ink ramps, %.
const RAMP_STEP: f64 = 5.0;
/// Paper-white patches in all.
const WHITE_PATCHES: usize = 4;

/// Side of a square patch, mm (patches abut, as on a strip reader's chart).
pub const PATCH_MM: f64 = 3.0;
/// Blank border around the patches, mm.
pub const MARGIN_MM: f64 = 3.0;
/// Seed of the fixed shuffle of patch positions (spreads the printer's
/// banding over the patch set, as ArgyllCMS's `printtarg` randomises).
const LAYOUT_SEED: u64 = 12642;

/// The chart's CMYK values (0..1 per ink), in SAMPLE_ID order: the CMY
/// cubes of [`CUBES`] from K = 0 up (C slowest, Y fastest), then the C, M,
/// Y and K ramps in 5 % steps where the cubes lack the value, then paper
/// white again until there are four. 1132 patches.
pub fn patch_set() -> Vec<[f64; 4]> {
    let mut set: Vec<[f64; 4]> = Vec::new();
    let push = |set: &mut Vec<[f64; 4]>, percent: [f64; 4]| {
        let cmyk = percent.map(|v| v / 100.0);
        if !set.contains(&cmyk) {
            set.push(cmyk);
        }
    };
    for (k, levels) in CUBES {
        for &c in levels {
            for &m in levels {
                for &y in levels {
                    push(&mut set, [c, m, y, k]);
                }
            }
        }
    }
    let steps = (100.0 / RAMP_STEP) as usize;
    for ink in 0..4 {
        for i in 1..steps {
            let mut percent = [0.0; 4];
            percent[ink] = i as f64 * RAMP_STEP;
            push(&mut set, percent);
        }
    }
    let whites = set.iter().filter(|c| **c == [0.0; 4]).count();
    set.extend(std::iter::repeat_n(
        [0.0; 4],
        WHITE_PATCHES.saturating_sub(whites),
    ));
    set
}

/// One patch of the chart.
#[derive(Debug, Clone, PartialEq)]
pub struct CmykPatch {
    /// 1-based, the order of [`patch_set`].
    pub id: usize,
    /// Where it is: row letters and column number, as ArgyllCMS names them (`A1`).
    pub location: String,
    /// Ink coverages, 0..1 (C, M, Y, K).
    pub cmyk: [f64; 4],
    /// Grid row, from 0 at the top.
    pub row: usize,
    /// Grid column, from 0 at the left.
    pub col: usize,
}

impl CmykPatch {
    /// The patch on the sheet, mm: `[x0, y0, x1, y1]`.
    pub fn rect_mm(&self) -> [f64; 4] {
        let (x, y) = (
            MARGIN_MM + self.col as f64 * PATCH_MM,
            MARGIN_MM + self.row as f64 * PATCH_MM,
        );
        [x, y, x + PATCH_MM, y + PATCH_MM]
    }
}

/// The chart on its sheet.
#[derive(Debug, Clone)]
pub struct CmykChart {
    /// The sheet, its resolution and stack.
    pub sheet: Sheet,
    /// Patch grid, columns and rows.
    pub cols: usize,
    /// See `cols`.
    pub rows: usize,
    /// Every patch, in id order.
    pub patches: Vec<CmykPatch>,
}

/// The stack of the conventional print: one CMYK layer (printed in the
/// melanin layer's place) on white under the default chart's top clear
/// layers, no clear layers below it (n2 = n3 = 0).
pub fn conventional_stack() -> StackSpec {
    StackSpec {
        n2: 0,
        n3: 0,
        ..ChartSpec::default_spec().stack
    }
}

impl CmykChart {
    /// The patches of `cmyk` (0..1) laid out on a near-square grid at the
    /// default chart's resolution (the printer's, 720 × 1200 dpi) and the
    /// conventional print's stack.
    pub fn new(cmyk: &[[f64; 4]]) -> Self {
        let cols = (cmyk.len() as f64).sqrt().ceil().max(1.0) as usize;
        let rows = cmyk.len().div_ceil(cols).max(1);
        let mut cells: Vec<usize> = (0..rows * cols).collect();
        cells.shuffle(&mut Xoshiro256PlusPlus::seed_from_u64(LAYOUT_SEED));
        let patches = cmyk
            .iter()
            .zip(cells)
            .enumerate()
            .map(|(i, (&cmyk, cell))| {
                let (row, col) = (cell / cols, cell % cols);
                CmykPatch {
                    id: i + 1,
                    location: format!("{}{}", row_letters(row), col + 1),
                    cmyk,
                    row,
                    col,
                }
            })
            .collect();
        Self {
            sheet: Sheet {
                width_mm: 2.0 * MARGIN_MM + cols as f64 * PATCH_MM,
                height_mm: 2.0 * MARGIN_MM + rows as f64 * PATCH_MM,
                dpi: ChartSpec::default_spec().layout.dpi,
                stack: conventional_stack(),
            },
            cols,
            rows,
            patches,
        }
    }

    /// The plates: each ink of the CMYK layer Floyd–Steinberg halftoned
    /// (raster scan, as `render_conventional`) at the sheet's resolution,
    /// coverage rounded to 16 bits as the print job's planes are; the other
    /// layer empty.
    pub fn plates(&self) -> LayerPlanes {
        let dpi = self.sheet.dpi;
        let dots = |mm: f64, d: u32| (mm / MM_PER_INCH * d as f64).ceil() as usize;
        let (width, height) = (
            dots(self.sheet.width_mm, dpi[0]),
            dots(self.sheet.height_mm, dpi[1]),
        );
        // Grid cell of every dot column and row (dot centres), or none.
        let cell_of = |n: usize, d: u32, cells: usize| -> Vec<Option<usize>> {
            (0..n)
                .map(|i| {
                    let mm = (i as f64 + 0.5) / d as f64 * MM_PER_INCH - MARGIN_MM;
                    let c = (mm / PATCH_MM).floor();
                    (mm >= 0.0 && c < cells as f64).then_some(c as usize)
                })
                .collect()
        };
        let (col_of_x, row_of_y) = (
            cell_of(width, dpi[0], self.cols),
            cell_of(height, dpi[1], self.rows),
        );
        let mut coverage = vec![[0u16; 4]; self.cols * self.rows];
        for p in &self.patches {
            coverage[p.row * self.cols + p.col] =
                p.cmyk.map(|v| (v.clamp(0.0, 1.0) * 65535.0).round() as u16);
        }
        let melanin: Vec<Vec<u8>> = (0..4)
            .into_par_iter()
            .map(|ink| {
                let plane = diffuse(width, height, Scan::Raster, |y, row| match row_of_y[y] {
                    None => row.fill(0),
                    Some(r) => {
                        for (v, c) in row.iter_mut().zip(&col_of_x) {
                            *v = c.map_or(0, |c| coverage[r * self.cols + c][ink]);
                        }
                    }
                });
                let mut dots = vec![0u8; width * height];
                dots.par_chunks_mut(width).enumerate().for_each(|(y, row)| {
                    for (x, d) in row.iter_mut().enumerate() {
                        *d = u8::from(plane.get(x, y));
                    }
                });
                dots
            })
            .collect();
        let mut melanin = melanin.into_iter();
        LayerPlanes {
            width,
            height,
            dots: [
                std::array::from_fn(|_| melanin.next().expect("four inks")),
                std::array::from_fn(|_| vec![0u8; width * height]),
            ],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_patch_set_is_the_documented_grid() {
        let set = patch_set();
        assert_eq!(set.len(), 1132);
        assert_eq!(set.iter().filter(|c| **c == [0.0; 4]).count(), 4);
        let unique: std::collections::BTreeSet<[u64; 4]> = set
            .iter()
            .map(|c| c.map(|v| (v * 1000.0).round() as u64))
            .collect();
        assert_eq!(unique.len(), 1132 - 3);
        // Every solid overprint is there, and the 5 % ramps of each ink.
        for bits in 0..16 {
            let solid: [f64; 4] = std::array::from_fn(|k| f64::from((bits >> k) & 1));
            assert!(set.contains(&solid), "{solid:?}");
        }
        for ink in 0..4 {
            for step in 1..20 {
                let mut c = [0.0; 4];
                c[ink] = step as f64 * 0.05;
                assert!(
                    set.iter()
                        .any(|s| (0..4).all(|k| (s[k] - c[k]).abs() < 1e-12)),
                    "{c:?}"
                );
            }
        }
    }

    #[test]
    fn plates_keep_each_patch_tone() {
        let cmyk = [
            [0.1, 0.0, 0.0, 0.0],
            [0.0, 0.45, 0.0, 0.0],
            [0.0, 0.0, 0.7, 0.2],
            [1.0, 1.0, 1.0, 1.0],
        ];
        let chart = CmykChart::new(&cmyk);
        assert_eq!((chart.cols, chart.rows), (2, 2));
        let plates = chart.plates();
        let dpi = chart.sheet.dpi;
        for p in &chart.patches {
            let px = |mm: f64, d: u32| (mm / MM_PER_INCH * d as f64) as usize;
            let [x0, y0, x1, y1] = p.rect_mm();
            let inset = 0.5;
            let (x0, x1) = (px(x0 + inset, dpi[0]), px(x1 - inset, dpi[0]));
            let (y0, y1) = (px(y0 + inset, dpi[1]), px(y1 - inset, dpi[1]));
            for ink in 0..4 {
                let plane = &plates.dots[0][ink];
                let mut on = 0usize;
                for y in y0..y1 {
                    on += plane[y * plates.width + x0..y * plates.width + x1]
                        .iter()
                        .map(|&d| d as usize)
                        .sum::<usize>();
                }
                let got = on as f64 / ((x1 - x0) * (y1 - y0)) as f64;
                assert!(
                    (got - p.cmyk[ink]).abs() < 0.005,
                    "patch {} ink {ink}: {got} vs {}",
                    p.id,
                    p.cmyk[ink]
                );
            }
        }
        assert!(plates.dots[1].iter().all(|p| p.iter().all(|&d| d == 0)));
        // The margin carries no ink.
        assert!(plates.dots[0][3][..plates.width].iter().all(|&d| d == 0));
    }
}
