//! The clear-layer study (Nagasawa et al. 2022, J. Imaging 8(3):73, §6.2):
//! the same skin printed with different numbers of clear layers between the
//! melanin and hemoglobin layers (n2) and under the hemoglobin layer (n3),
//! beside the paper's comparisons, for subjects to rate.

use serde::{Deserialize, Serialize};

use crate::capture::edge::EdgeSpread;
use crate::chart::spec::StackSpec;
use crate::closed_loop::MockupComparison;

/// The format name of `study.json`.
pub const STUDY_FORMAT: &str = "skincal.study";
/// Version of the `study.json` schema.
pub const STUDY_SCHEMA_VERSION: &str = "1.0.0";
/// `study.json`'s format, for [`crate::format`]'s check.
pub const STUDY: crate::format::FileFormat = crate::format::FileFormat {
    name: STUDY_FORMAT,
    version: STUDY_SCHEMA_VERSION,
    file: "study.json",
    written_by: "`skincal study clear`",
};
/// The paper's clear-layer counts for n2 and n3.
pub const PAPER_CLEAR_COUNTS: [u32; 3] = [2, 4, 6];

/// How a sample is printed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SampleKind {
    /// Two pigment layers from the calibration, with the sample's clear layers.
    TwoLayer,
    /// The photo's sRGB through the ICC profile into one CMYK layer (no calibration).
    Conventional,
}

/// One printed sample of the study.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StudySample {
    /// Short id used in the rating sheet and file names, e.g. `n2-4-n3-6`.
    pub id: String,
    /// For people.
    pub label: String,
    pub kind: SampleKind,
    /// Clear layers and white.
    pub stack: StackSpec,
    /// Directory of its print job, relative to the study directory.
    pub dir: String,
}

/// What the virtual lab measured on a sample's print.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObjectiveMeasures {
    pub sample: String,
    /// The photographed sample against the source photo (maps and CIEDE2000).
    pub closed_loop: MockupComparison,
    /// 10–90 % width (mm) of a printed solid hemoglobin-layer edge with the
    /// sample's stack (`render::render_edge_test`), photographed: larger =
    /// more light spread sideways (more translucent).
    pub edge_spread: Option<EdgeSpread>,
}

/// `study.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StudyFile {
    pub format: String,
    pub schema_version: String,
    pub created: String,
    pub producer: String,
    /// The skin photo every sample prints.
    pub source: String,
    /// The calibration the two-layer samples use (`name@vN` or a path).
    pub calibration: String,
    /// Printed width of every sample, mm.
    pub width_mm: f64,
    pub samples: Vec<StudySample>,
    /// Adjective pair ids of the rating sheet, in order.
    pub pairs: Vec<String>,
    /// Present when the virtual lab printed and photographed the samples.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub objective: Vec<ObjectiveMeasures>,
}

impl StudyFile {
    /// Reads and checks a `study.json`.
    pub fn read(path: &std::path::Path) -> Result<Self, crate::format::FormatError> {
        STUDY.read_json(path)
    }
}

/// The samples of a study: every (n2, n3) combination, then the paper's two
/// comparisons — the two-layer print with single clear layers and the
/// conventional single-layer print. `base` supplies n1 and white.
pub fn plan(n2: &[u32], n3: &[u32], base: StackSpec) -> Vec<StudySample> {
    let two_layer = |id: String, label: String, n2: u32, n3: u32| StudySample {
        dir: format!("samples/{id}"),
        id,
        label,
        kind: SampleKind::TwoLayer,
        stack: StackSpec { n2, n3, ..base },
    };
    let mut samples = Vec::new();
    for &a in n2 {
        for &b in n3 {
            samples.push(two_layer(
                format!("n2-{a}-n3-{b}"),
                format!("two layers, {a} clear between, {b} clear under"),
                a,
                b,
            ));
        }
    }
    if !(n2.contains(&1) && n3.contains(&1)) {
        samples.push(two_layer(
            "single-clear".into(),
            "two layers, single clear layers (n2 = n3 = 1)".into(),
            1,
            1,
        ));
    }
    samples.push(StudySample {
        id: "conventional".into(),
        label: "conventional: the photo's sRGB through the ICC profile into one CMYK layer".into(),
        kind: SampleKind::Conventional,
        stack: StackSpec {
            n2: 0,
            n3: 0,
            ..base
        },
        dir: "samples/conventional".into(),
    });
    samples
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_plan_has_nine_samples_and_two_comparisons() {
        let base = StackSpec {
            n1: 1,
            n2: 2,
            n3: 4,
            white: true,
        };
        let s = plan(&PAPER_CLEAR_COUNTS, &PAPER_CLEAR_COUNTS, base);
        assert_eq!(s.len(), 11);
        assert_eq!(s[0].id, "n2-2-n3-2");
        assert_eq!((s[5].stack.n2, s[5].stack.n3), (4, 6));
        assert_eq!(s[9].id, "single-clear");
        assert_eq!(s[10].kind, SampleKind::Conventional);
        assert!(s.iter().all(|x| x.stack.n1 == 1 && x.stack.white));
        let ids: std::collections::BTreeSet<_> = s.iter().map(|x| &x.id).collect();
        assert_eq!(ids.len(), s.len(), "ids are unique");
        // With n = 1 already in the grid there is no separate single-clear sample.
        assert_eq!(plan(&[1, 2], &[1], base).len(), 3);
    }
}
