//! The verification section, laid out as DisplayCAL's and ArgyllCMS's
//! (`profcheck -v`) profile verifications are: per reading the reference
//! and the reproduced colour as swatches side by side with their CIEDE2000,
//! worst first, and per set a pass or fail against stated tolerances.
//!
//! The sets: the closed loop's area-mean regions of each print (the
//! original against its photographed print), the `--comparison` print's,
//! and with `--camera` the colour checker's patches (the reference against
//! the camera's reading through its characterisation).

use crate::closed_loop::regions::srgb_of_lab;
use crate::closed_loop::{MockupComparison, RegionColour};
use crate::color::colorimetry::LabWhite;
use crate::report::html::{Cell, Format, shown};
use crate::report::{Sources, Tolerances};

use super::Writer;

/// The id of the verification section.
pub const VERIFICATION_SECTION: &str = "verification";

/// One reading of a set: reference and reproduced colour.
struct Reading {
    label: String,
    reference_lab: [f64; 3],
    reproduced_lab: [f64; 3],
    reference_srgb: [u8; 3],
    reproduced_srgb: [u8; 3],
    delta_e00: f64,
}

/// A set of readings checked against the tolerances.
struct ReadingSet {
    /// Key in `data-key`s and the table's id.
    key: String,
    /// What it is, for people.
    title: String,
    /// What "reference" and "reproduced" are in this set.
    columns: (&'static str, &'static str),
    readings: Vec<Reading>,
}

impl ReadingSet {
    fn mean(&self) -> f64 {
        self.readings.iter().map(|r| r.delta_e00).sum::<f64>() / self.readings.len().max(1) as f64
    }

    fn max(&self) -> f64 {
        self.readings
            .iter()
            .map(|r| r.delta_e00)
            .fold(0.0, f64::max)
    }
}

fn region_readings(regions: &[RegionColour]) -> Vec<Reading> {
    regions
        .iter()
        .map(|r| Reading {
            label: r.label.clone(),
            reference_lab: r.reference_lab,
            reproduced_lab: r.print_lab,
            reference_srgb: r.reference_srgb,
            reproduced_srgb: r.print_srgb,
            delta_e00: r.delta_e00,
        })
        .collect()
}

/// The region set of one print, when its file has regions.
fn print_set(key: &str, title: &str, m: &MockupComparison) -> Option<ReadingSet> {
    let regions = &m.appearance.as_ref()?.regions;
    (!regions.is_empty()).then(|| ReadingSet {
        key: key.into(),
        title: title.into(),
        columns: ("original", "print"),
        readings: region_readings(regions),
    })
}

fn sets(sources: &Sources) -> Vec<ReadingSet> {
    let mut out = Vec::new();
    if let Some(cl) = &sources.closed_loop {
        let f = &cl.file;
        out.extend(print_set(
            "closed_loop/comparison",
            "Closed loop: the calibrated two-layer mockup against the original",
            &f.comparison,
        ));
        out.extend(print_set(
            "closed_loop/conventional",
            "Closed loop: the conventional single-layer print against the original",
            &f.conventional,
        ));
        if let Some(floor) = &f.floor {
            out.extend(print_set(
                "closed_loop/floor",
                "Closed loop floor: the mockup against a second photo of itself",
                floor,
            ));
        }
    }
    if let Some(c) = &sources.comparison {
        out.extend(print_set(
            "comparison",
            &format!("`skincal compare`: the print against {}", c.file.against),
            &c.file.comparison,
        ));
    }
    if let Some((camera, path)) = &sources.camera {
        out.push(ReadingSet {
            key: "camera".into(),
            title: format!(
                "Camera characterisation ({}): the checker's reference against the camera's reading through its {} transform (as fitted; its leave-one-out figures are in the file)",
                path.display(),
                camera.selected.name()
            ),
            columns: ("reference", "camera"),
            readings: camera
                .patches
                .iter()
                .map(|p| Reading {
                    label: format!("{} {}", p.label, p.name),
                    reference_lab: p.reference_lab,
                    reproduced_lab: p.fitted_lab,
                    reference_srgb: srgb_of_lab(p.reference_lab, LabWhite::D50),
                    reproduced_srgb: srgb_of_lab(p.fitted_lab, LabWhite::D50),
                    delta_e00: p.delta_e00,
                })
                .collect(),
        });
    }
    out
}

/// The verification section, when the report has readings to verify.
pub(super) fn verification(w: &mut Writer, sources: &Sources) {
    let sets = sets(sources);
    if sets.is_empty() {
        return;
    }
    let t: &Tolerances = &sources.tolerances;
    w.page.section(
        VERIFICATION_SECTION,
        "10. Verification",
        &format!(
            "Reference and reproduced colour side by side, worst first, with their CIEDE2000. A closed-loop print is read in {} × {} regions of its compared interior, each the area mean of its pixels (as a spectrophotometer's aperture reads). A set passes when its mean ΔE00 ≤ {} and its largest ≤ {} (the tolerances of DisplayCAL's profile verification; `skincal report --tolerance-mean --tolerance-max` sets them).",
            crate::closed_loop::REGION_COLUMNS,
            crate::closed_loop::REGION_ROWS,
            t.mean_delta_e00,
            t.max_delta_e00
        ),
    );
    let rows: Vec<Vec<Cell>> = sets
        .iter()
        .map(|s| {
            let k = |what: &str| format!("verification/{}/{what}", s.key);
            let (mean, max) = (s.mean(), s.max());
            vec![
                Cell::text(s.title.clone()),
                Cell::formatted(k("readings"), s.readings.len() as f64, Format::Integer),
                Cell::number(k("mean"), mean, 2),
                Cell::number(k("max"), max, 2),
                Cell::Verdict(mean <= t.mean_delta_e00 && max <= t.max_delta_e00),
            ]
        })
        .collect();
    w.page.table(
        "verification-summary",
        &["set", "readings", "mean ΔE00", "max ΔE00", "result"],
        &rows,
    );
    for s in &sets {
        w.page.heading(&s.title);
        let mut readings: Vec<&Reading> = s.readings.iter().collect();
        readings.sort_by(|a, b| b.delta_e00.total_cmp(&a.delta_e00));
        let lab = |l: &[f64; 3]| l.map(|v| shown(v, Format::Fixed(1))).join(", ");
        let rows: Vec<Vec<Cell>> = readings
            .iter()
            .map(|r| {
                vec![
                    Cell::text(r.label.clone()),
                    Cell::Swatch(r.reference_srgb),
                    Cell::Swatch(r.reproduced_srgb),
                    Cell::text(lab(&r.reference_lab)),
                    Cell::text(lab(&r.reproduced_lab)),
                    Cell::number(
                        format!("verification/{}/{}/delta_e00", s.key, r.label),
                        r.delta_e00,
                        2,
                    ),
                    Cell::Verdict(r.delta_e00 <= t.max_delta_e00),
                ]
            })
            .collect();
        let (reference, reproduced) = s.columns;
        w.page.table(
            &format!("verification-{}", s.key.replace('/', "-")),
            &[
                "reading",
                reference,
                reproduced,
                &format!("{reference} L*, a*, b*"),
                &format!("{reproduced} L*, a*, b*"),
                "ΔE00",
                &format!("≤ {}", t.max_delta_e00),
            ],
            &rows,
        );
    }
}
