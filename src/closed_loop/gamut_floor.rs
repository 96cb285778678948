//! The gamut floor of a comparison: how close a print of the calibration's
//! design could come to the skin at all.
//!
//! A job carries the colours its calibration's chart printed, as measured
//! (`chart::reachable`): the sheet of colours the calibration reaches at
//! the job's stack. Each pixel of the reference (the original without its
//! shading, what the print is judged against) is replaced by the nearest
//! colour of that sheet (CIEDE2000 in the comparison's own colorimetry),
//! and the image of those colours is judged against the reference by the
//! comparison's own metric (S-CIELAB ΔE00 at its viewing distance). That is
//! the ΔE00 of a perfect calibration of this design: a print that misses by
//! no more is at the floor, and a skin whose floor is high lies beyond what
//! the design prints (design the chart where the skin lies, or accept it).
//!
//! The nearest colour is searched coarse to fine, by hand since no crate of
//! the stack offers a nearest-neighbour search under CIEDE2000: the
//! measured nodes by Euclidean CIELAB distance, then the sheet sampled
//! [`SHEET_SUBDIVISIONS`] times finer around the best node (both once per
//! [`SEARCH_BIN`] cube of CIELAB the pixels fall in), then for each pixel's
//! own colour the nearest within [`FINAL_REACH`] steps of that point, then
//! downhill in CIEDE2000 from neighbour to neighbour. A pixel whose nearest
//! colour lies in another basin than its nearest node's gets a floor a
//! little too high.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::appearance::{AppearanceSettings, JudgedReference};
use crate::chart::reachable::ReachableColours;
use crate::color::appearance::delta_e00;
use crate::color::colorimetry::lab_of_xyz;
use crate::stats::percentile;

/// Sampling steps per design cell of the sheet the nearest colour is
/// searched on: at 30 levels a step is 1/8 of a level, under 0.2 ΔE00
/// between neighbours on the demo's chart.
pub const SHEET_SUBDIVISIONS: usize = 8;

/// Width of the CIELAB bins (cubes) the coarse search runs once for, ΔE*ab.
/// A pixel's search then goes on from its bin's nearest point over the
/// sampled points within [`FINAL_REACH`] steps: at the demo's sheet a step
/// is about 0.1–0.2 ΔE*ab, so that reach covers the bin's half-diagonal
/// (0.43).
pub const SEARCH_BIN: f64 = 0.25;

/// Sampled points each way around a pixel's start its own search looks at
/// (a 9 × 9 patch of the sheet, by CIELAB distance; CIEDE2000, about 80 ns
/// each, only on the walk downhill from the best of them).
pub const FINAL_REACH: usize = 4;

/// The floor above which a pixel counts as beyond the design's reach,
/// ΔE00: the 50:50 perceptibility threshold of Paravina et al. (0.8) with
/// room for the metric's own floor.
pub const BEYOND_REACH_DELTA_E00: f64 = 1.0;

/// What [`GamutFloor::method`] says.
pub const GAMUT_FLOOR_METHOD: &str = "each reference pixel replaced by the nearest colour (CIEDE2000) the calibration's chart printed, measured and interpolated over its design; that image judged against the reference by the comparison's S-CIELAB CIEDE2000, over the pixels the print was judged on";

/// The appearance target of a mockup, S-CIELAB ΔE00: its mean at most
/// this, and its p95 at most [`TARGET_P95`] (the 50:50 acceptability
/// threshold of Paravina et al. is 1.8).
pub const TARGET_MEAN: f64 = 1.0;
/// See [`TARGET_MEAN`].
pub const TARGET_P95: f64 = 2.0;
/// The gamut floor's mean ΔE00 above which a mockup is judged against its
/// floor instead of [`TARGET_MEAN`]: a skin beyond the chart's colours.
pub const FLOOR_JUDGED_ABOVE: f64 = 0.7;
/// How far above its gamut floor's mean a mockup judged against it may lie.
pub const FLOOR_MARGIN: f64 = 0.3;

/// How a mockup's appearance stands against the target.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AppearanceVerdict {
    /// Mean ≤ [`TARGET_MEAN`] and p95 ≤ [`TARGET_P95`].
    Met,
    /// Missed, but the gamut floor's mean exceeds [`FLOOR_JUDGED_ABOVE`]
    /// and the mockup lies within [`FLOOR_MARGIN`] of it: the calibration
    /// prints as near as its chart's colours allow, and the chart's design
    /// is what misses the skin. This floor is the chart's, not the
    /// printer's (other ink mixtures reach other colours), so it is no
    /// excuse for the print: it says where to work.
    AtChartFloor,
    /// Neither.
    Missed,
}

impl AppearanceVerdict {
    /// `met`, `at its chart's floor` or `missed`.
    pub fn name(self) -> &'static str {
        match self {
            AppearanceVerdict::Met => "met",
            AppearanceVerdict::AtChartFloor => "at its chart's floor",
            AppearanceVerdict::Missed => "missed",
        }
    }
}

/// The verdict on a mockup's appearance with its gamut floor (if any).
pub fn appearance_verdict(
    appearance: &super::maps::AppearanceDifference,
    floor: Option<&GamutFloor>,
) -> AppearanceVerdict {
    if appearance.mean <= TARGET_MEAN && appearance.p95 <= TARGET_P95 {
        return AppearanceVerdict::Met;
    }
    match floor {
        Some(f) if f.mean > FLOOR_JUDGED_ABOVE && appearance.mean <= f.mean + FLOOR_MARGIN => {
            AppearanceVerdict::AtChartFloor
        }
        _ => AppearanceVerdict::Missed,
    }
}

/// The gamut floor of one comparison.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GamutFloor {
    /// Mean S-CIELAB ΔE00 of the nearest reachable colours.
    pub mean: f64,
    /// Its 95th percentile.
    pub p95: f64,
    /// Share (0..1) of the pixels whose floor exceeds `beyond_delta_e00`.
    pub share_beyond: f64,
    /// See [`BEYOND_REACH_DELTA_E00`].
    pub beyond_delta_e00: f64,
    /// Pixels summarised: those the print's appearance was judged on.
    pub pixels: usize,
    /// How it was computed ([`GAMUT_FLOOR_METHOD`]).
    pub method: String,
}

impl GamutFloor {
    /// Mean, p95 and share finite and in range, pixels > 0.
    pub fn check(&self) -> Result<(), String> {
        let ok = self.mean.is_finite()
            && self.mean >= 0.0
            && self.p95.is_finite()
            && self.p95 >= 0.0
            && (0.0..=1.0).contains(&self.share_beyond)
            && self.pixels > 0;
        if ok {
            Ok(())
        } else {
            Err(format!("gamut_floor is not possible: {self:?}"))
        }
    }
}

/// The sheet in CIELAB, with each point's reading.
struct LabSheet {
    subdivisions: usize,
    size: [usize; 2],
    /// `(linear RGB, CIELAB)` per sampled point, `None` outside the cells.
    points: Vec<Option<([f32; 3], [f64; 3])>>,
    /// The measured nodes' indices into `points` and their CIELAB.
    nodes: Vec<(usize, [f64; 3])>,
}

impl LabSheet {
    fn new(sheet: &ReachableColours, settings: &AppearanceSettings) -> Self {
        let sampled = sheet.sampled(SHEET_SUBDIVISIONS);
        let colorimetry = &settings.colorimetry;
        let white = colorimetry.white();
        let points: Vec<Option<([f32; 3], [f64; 3])>> = sampled
            .rgb
            .par_iter()
            .map(|c| {
                c.map(|c| {
                    let rgb = c.map(|v| v as f32);
                    (rgb, lab_of_xyz(colorimetry.xyz(rgb), white))
                })
            })
            .collect();
        let s = sampled.subdivisions;
        let nodes = (0..sampled.size[0])
            .step_by(s)
            .flat_map(|a| {
                (0..sampled.size[1])
                    .step_by(s)
                    .map(move |b| a * sampled.size[1] + b)
            })
            .filter_map(|i| points[i].map(|(_, lab)| (i, lab)))
            .collect();
        LabSheet {
            subdivisions: s,
            size: sampled.size,
            points,
            nodes,
        }
    }

    /// The index of the sampled point nearest to `lab` in CIELAB: the
    /// nearest measured node, then the points within one design cell of it.
    fn nearest_euclidean(&self, lab: [f64; 3]) -> usize {
        let squared = |p: [f64; 3]| (0..3).map(|k| (p[k] - lab[k]).powi(2)).sum::<f64>();
        let node = self
            .nodes
            .iter()
            .min_by(|a, b| squared(a.1).total_cmp(&squared(b.1)))
            .map(|n| n.0)
            .expect("a checked sheet has a measured cell");
        self.best_around(node, self.subdivisions, squared)
            .unwrap_or(node)
    }

    /// The reading of the sheet's colour nearest to `lab`: the nearest
    /// point in CIELAB within [`FINAL_REACH`] steps of point `start`, then
    /// the CIEDE2000 minimum downhill from it.
    fn nearest_from(&self, start: usize, lab: [f64; 3]) -> [f32; 3] {
        let squared = |p: [f64; 3]| (0..3).map(|k| (p[k] - lab[k]).powi(2)).sum::<f64>();
        let euclidean = self
            .best_around(start, FINAL_REACH, squared)
            .unwrap_or(start);
        // CIEDE2000 weighs chroma and hue less than CIELAB does, so its
        // nearest point can lie steps away from the Euclidean one (for a
        // colour far off the sheet): walk downhill until no neighbour is
        // nearer.
        // Each point's CIEDE2000 is computed once (a step's neighbourhood
        // shares three to six points with the last one's): measured on the
        // demo's skin, 2.2 neighbourhoods a pixel.
        let mut known: Vec<(usize, f64)> = Vec::with_capacity(32);
        let mut distance = |j: usize, p: [f64; 3]| match known.iter().find(|k| k.0 == j) {
            Some(&(_, d)) => d,
            None => {
                let d = delta_e00(lab, p);
                known.push((j, d));
                d
            }
        };
        let mut best = euclidean;
        for _ in 0..self.size[0] + self.size[1] {
            let next = self
                .around(best, 1)
                .filter_map(|j| self.points[j].map(|(_, p)| (j, distance(j, p))))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map_or(best, |(j, _)| j);
            if next == best {
                break;
            }
            best = next;
        }
        self.points[best].expect("a sampled point").0
    }

    /// The point within `reach` steps of `i` with the least `distance`.
    fn best_around(
        &self,
        i: usize,
        reach: usize,
        distance: impl Fn([f64; 3]) -> f64,
    ) -> Option<usize> {
        self.around(i, reach)
            .filter_map(|j| self.points[j].map(|(_, p)| (j, distance(p))))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(j, _)| j)
    }

    /// The points within `reach` grid steps of point `i` along each axis.
    fn around(&self, i: usize, reach: usize) -> impl Iterator<Item = usize> + use<> {
        let [nm, nh] = self.size;
        let (a, b) = (i / nh, i % nh);
        let rows = a.saturating_sub(reach)..(a + reach + 1).min(nm);
        let cols = b.saturating_sub(reach)..(b + reach + 1).min(nh);
        rows.flat_map(move |r| cols.clone().map(move |c| r * nh + c))
    }
}

/// Each pixel of `reference` (linear camera RGB relative to white, NaN
/// where unknown) replaced by the nearest colour of `sheet` under
/// `settings`' colorimetry (NaN stays NaN).
pub fn nearest_reachable(
    reference: &[[f32; 3]],
    sheet: &ReachableColours,
    settings: &AppearanceSettings,
) -> Vec<[f32; 3]> {
    let lab_sheet = LabSheet::new(sheet, settings);
    let colorimetry = &settings.colorimetry;
    let white = colorimetry.white();
    let labs: Vec<Option<[f64; 3]>> = reference
        .par_iter()
        .map(|c| {
            c.iter()
                .all(|v| v.is_finite())
                .then(|| lab_of_xyz(colorimetry.xyz(*c), white))
        })
        .collect();
    // The coarse search once per CIELAB bin of SEARCH_BIN: a skin photo
    // holds far fewer bins than pixels (noise included).
    let bin = |lab: [f64; 3]| lab.map(|v| (v / SEARCH_BIN).round() as i32);
    let mut bins: Vec<[i32; 3]> = labs.iter().flatten().map(|&l| bin(l)).collect();
    bins.par_sort_unstable();
    bins.dedup();
    let starts: std::collections::HashMap<[i32; 3], usize> = bins
        .par_iter()
        .map(|&b| {
            (
                b,
                lab_sheet.nearest_euclidean(b.map(|v| v as f64 * SEARCH_BIN)),
            )
        })
        .collect();
    labs.par_iter()
        .map(|lab| match lab {
            Some(lab) => lab_sheet.nearest_from(starts[&bin(*lab)], *lab),
            None => [f32::NAN; 3],
        })
        .collect()
}

/// The gamut floor of `reference`, judged as
/// [`compare_appearance`](super::appearance::compare_appearance) judges a print:
/// the floor's ΔE00 map (NaN where the print was not judged) and its
/// summary over the pixels where `print_delta` (the print's ΔE00 map) is
/// finite; `None` without such a pixel.
pub fn gamut_floor(
    reference: &JudgedReference,
    sheet: &ReachableColours,
    print_delta: &[f32],
) -> (Vec<f32>, Option<GamutFloor>) {
    let best = nearest_reachable(reference.reference(), sheet, reference.settings());
    let (delta, _) = reference.judge(&best);
    let delta: Vec<f32> = delta
        .iter()
        .zip(print_delta)
        .map(|(&d, p)| if p.is_finite() { d } else { f32::NAN })
        .collect();
    let valid: Vec<f32> = delta.iter().copied().filter(|v| v.is_finite()).collect();
    if valid.is_empty() {
        return (delta, None);
    }
    let beyond = valid
        .iter()
        .filter(|&&v| f64::from(v) > BEYOND_REACH_DELTA_E00)
        .count();
    let floor = GamutFloor {
        mean: valid.iter().map(|&v| f64::from(v)).sum::<f64>() / valid.len() as f64,
        p95: percentile(&valid, 95.0).unwrap_or(f64::NAN),
        share_beyond: beyond as f64 / valid.len() as f64,
        beyond_delta_e00: BEYOND_REACH_DELTA_E00,
        pixels: valid.len(),
        method: GAMUT_FLOOR_METHOD.into(),
    };
    (delta, Some(floor))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 6 × 6 design whose readings fall in density along both indices,
    /// red with melanin, green with hemoglobin.
    fn sheet() -> ReachableColours {
        let patches = (0..6).flat_map(|m| {
            (0..6).map(move |h| {
                let (dm, dh) = (0.15 * m as f64, 0.12 * h as f64);
                (
                    [m, h],
                    Some([
                        (-0.2 - dm).exp(),
                        (-0.4 - 0.5 * dm - dh).exp(),
                        (-0.5 - 0.8 * dm - 0.3 * dh).exp(),
                    ]),
                )
            })
        });
        ReachableColours::from_patches([6, 6], patches).unwrap()
    }

    fn reading(dm: f64, dh: f64, extra_blue: f64) -> [f32; 3] {
        [
            (-0.2 - dm).exp() as f32,
            (-0.4 - 0.5 * dm - dh).exp() as f32,
            (-0.5 - 0.8 * dm - 0.3 * dh - extra_blue).exp() as f32,
        ]
    }

    #[test]
    fn a_colour_of_the_sheet_is_its_own_nearest() {
        // Between nodes, on a sampled point: (2.5, 1.25) levels.
        let c = reading(0.15 * 2.5, 0.12 * 1.25, 0.0);
        let got = nearest_reachable(&[c], &sheet(), &AppearanceSettings::default())[0];
        let lab = |c: [f32; 3]| crate::color::appearance::lab_of_linear_rgb(c);
        assert!(delta_e00(lab(c), lab(got)) < 0.05, "{c:?} -> {got:?}");
    }

    #[test]
    fn the_search_finds_what_an_exhaustive_one_finds() {
        use rand::{Rng, SeedableRng};
        let settings = AppearanceSettings::default();
        let reachable = sheet();
        let lab_sheet = LabSheet::new(&reachable, &settings);
        let lab = |c: [f32; 3]| crate::color::appearance::lab_of_linear_rgb(c);
        // Colours over the sheet and up to 3 ΔE*ab-ish off it (extra blue).
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
        let pixels: Vec<[f32; 3]> = (0..400)
            .map(|_| {
                reading(
                    rng.gen_range(-0.1..0.85),
                    rng.gen_range(-0.1..0.7),
                    rng.gen_range(-0.1..0.15),
                )
            })
            .collect();
        let found = nearest_reachable(&pixels, &reachable, &settings);
        let mut excess = Vec::new();
        for (p, f) in pixels.iter().zip(&found) {
            let exhaustive = lab_sheet
                .points
                .iter()
                .flatten()
                .map(|(_, q)| delta_e00(lab(*p), *q))
                .fold(f64::INFINITY, f64::min);
            excess.push(delta_e00(lab(*p), lab(*f)) - exhaustive);
        }
        let worst = excess.iter().copied().fold(0.0, f64::max);
        let mean = excess.iter().sum::<f64>() / excess.len() as f64;
        // Ties between sampled points aside, the same point: before the
        // downhill walk the Euclidean search alone missed by up to 0.59
        // (mean 0.010) on colours 2-6 off the sheet.
        assert!(worst < 0.02 && mean < 0.002, "worst {worst}, mean {mean}");
    }

    #[test]
    fn a_colour_off_the_sheet_has_a_floor_and_one_on_it_none() {
        let (w, h) = (90, 90);
        let on: Vec<[f32; 3]> = (0..w * h)
            .map(|i| {
                reading(
                    0.3 + 0.002 * (i % w) as f64,
                    0.2 + 0.002 * (i / w) as f64,
                    0.0,
                )
            })
            .collect();
        let off: Vec<[f32; 3]> = (0..w * h)
            .map(|i| reading(0.3 + 0.002 * (i % w) as f64, 0.2, 0.25))
            .collect();
        let all_judged = vec![0.0f32; w * h];
        let settings = AppearanceSettings::default();
        let judged = |img: &[[f32; 3]]| {
            gamut_floor(
                &JudgedReference::new(img, [w, h], 0.1, &settings),
                &sheet(),
                &all_judged,
            )
        };
        let (_, floor_on) = judged(&on);
        let floor_on = floor_on.unwrap();
        floor_on.check().unwrap();
        assert!(floor_on.mean < 0.1, "{floor_on:?}");
        assert_eq!(floor_on.share_beyond, 0.0);
        let (_, floor_off) = judged(&off);
        let floor_off = floor_off.unwrap();
        assert!(floor_off.mean > 3.0, "{floor_off:?}");
        assert_eq!(floor_off.share_beyond, 1.0);
        assert_eq!(floor_off.pixels, floor_on.pixels);
    }

    #[test]
    fn a_mockup_beyond_the_chart_is_judged_against_its_floor() {
        let appearance = |mean: f64, p95: f64| super::super::maps::AppearanceDifference {
            mean,
            p95,
            max: p95,
            pixels: 1,
            method: None,
            viewing_distance_mm: None,
            regions: Vec::new(),
        };
        let floor = |mean: f64| GamutFloor {
            mean,
            p95: mean,
            share_beyond: 0.0,
            beyond_delta_e00: BEYOND_REACH_DELTA_E00,
            pixels: 1,
            method: String::new(),
        };
        use AppearanceVerdict::*;
        assert_eq!(appearance_verdict(&appearance(0.9, 1.9), None), Met);
        assert_eq!(
            appearance_verdict(&appearance(0.9, 2.1), Some(&floor(0.5))),
            Missed
        );
        assert_eq!(
            appearance_verdict(&appearance(6.6, 8.0), Some(&floor(6.34))),
            AtChartFloor
        );
        assert_eq!(
            appearance_verdict(&appearance(6.89, 8.0), Some(&floor(6.34))),
            Missed
        );
        assert_eq!(appearance_verdict(&appearance(1.1, 1.5), None), Missed);
    }

    #[test]
    fn the_floor_is_summarised_where_the_print_was_judged() {
        let (w, h) = (90, 90);
        let on: Vec<[f32; 3]> = vec![reading(0.3, 0.2, 0.0); w * h];
        let mut judged = vec![f32::NAN; w * h];
        judged[45 * w + 45] = 0.5;
        let settings = AppearanceSettings::default();
        let reference = JudgedReference::new(&on, [w, h], 0.1, &settings);
        let (delta, floor) = gamut_floor(&reference, &sheet(), &judged);
        assert_eq!(floor.unwrap().pixels, 1);
        assert!(delta[0].is_nan());
        assert!(
            gamut_floor(&reference, &sheet(), &vec![f32::NAN; w * h])
                .1
                .is_none()
        );
    }
}
