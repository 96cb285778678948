//! The evaluation in the layout of the paper's results (Nagasawa et al.
//! 2022, §7.2): Table 3 (evaluation value per clear-layer stack) and the
//! one-layer vs two-layer comparison, each beside the paper's figures.

use super::clear::{SampleKind, StudyFile};
use super::evaluate::RatingEvaluation;

/// Table 3 of the paper: (n2, n3, evaluation value) of samples 1–9.
pub const PAPER_TABLE_3: [(u32, u32, f64); 9] = [
    (2, 2, 0.9428),
    (2, 4, 1.5186),
    (2, 6, 0.6254),
    (4, 2, -0.5796),
    (4, 4, 0.9439),
    (4, 6, 1.3705),
    (6, 2, -0.0477),
    (6, 4, 1.3850),
    (6, 6, 1.4106),
];
/// The paper's skin-ness value of the conventional one-layer print.
pub const PAPER_CONVENTIONAL: f64 = -2.37;
/// The paper's skin-ness value of the two-layer print with single clear layers.
pub const PAPER_TWO_LAYER: f64 = 0.06;

/// The id `study clear` gives the two-layer sample with single clear layers.
const SINGLE_CLEAR_ID: &str = "single-clear";
/// The id `study clear` gives the conventional one-layer sample.
const CONVENTIONAL_ID: &str = "conventional";

/// One row of Table 3.
#[derive(Debug, Clone, PartialEq)]
pub struct Table3Row {
    /// Sample number (1-based, ordered by n2 then n3, as the paper's Table 1).
    pub number: usize,
    pub sample: String,
    /// Clear layers between the pigment layers.
    pub n2: u32,
    /// Clear layers under the hemoglobin layer.
    pub n3: u32,
    /// The evaluation value (skin-ness, SD scale −5..+5).
    pub value: f64,
    /// The paper's value for the same stack, when it has one.
    pub paper: Option<f64>,
}

/// The clear-layer stack of a rated sample: from the study when given, else
/// from an id of the form `n2-A-n3-B`; `None` for the comparison samples.
fn stack_of(sample: &str, study: Option<&StudyFile>) -> Option<(u32, u32)> {
    if let Some(study) = study {
        let s = study.samples.iter().find(|s| s.id == sample)?;
        return (s.kind == SampleKind::TwoLayer && s.id != SINGLE_CLEAR_ID)
            .then_some((s.stack.n2, s.stack.n3));
    }
    let rest = sample.strip_prefix("n2-")?;
    let (a, b) = rest.split_once("-n3-")?;
    Some((a.parse().ok()?, b.parse().ok()?))
}

/// Table 3: every rated clear-layer sample with its stack and value.
pub fn table3(e: &RatingEvaluation, study: Option<&StudyFile>) -> Vec<Table3Row> {
    let mut rows: Vec<Table3Row> = e
        .sample_results
        .iter()
        .filter_map(|r| {
            let (n2, n3) = stack_of(&r.sample, study)?;
            Some(Table3Row {
                number: 0,
                sample: r.sample.clone(),
                n2,
                n3,
                value: r.value,
                paper: PAPER_TABLE_3
                    .iter()
                    .find(|(a, b, _)| (*a, *b) == (n2, n3))
                    .map(|t| t.2),
            })
        })
        .collect();
    rows.sort_by_key(|r| (r.n2, r.n3));
    for (i, row) in rows.iter_mut().enumerate() {
        row.number = i + 1;
    }
    rows
}

/// `table3.csv` in the paper's layout (and the paper's value beside it).
pub fn table3_csv(rows: &[Table3Row]) -> String {
    let mut csv = String::from(
        "Sample No.,Number of 2nd Clear Layers,Number of 3rd Clear Layers,Evaluation Value,Paper's Evaluation Value\n",
    );
    for r in rows {
        let paper = r.paper.map_or(String::new(), |v| format!("{v:.4}"));
        csv.push_str(&format!(
            "{},{},{},{:.4},{paper}\n",
            r.number, r.n2, r.n3, r.value
        ));
    }
    csv
}

/// The conventional one-layer print against the two-layer print with
/// single clear layers (the paper's −2.37 vs 0.06), where both were rated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LayerComparison {
    pub conventional: Option<f64>,
    pub two_layer: Option<f64>,
}

/// The values of the two comparison samples, found by kind in the study or
/// by `study clear`'s ids (`conventional`, `single-clear`).
pub fn layer_comparison(e: &RatingEvaluation, study: Option<&StudyFile>) -> LayerComparison {
    let value = |id: &str| {
        e.sample_results
            .iter()
            .find(|r| r.sample == id)
            .map(|r| r.value)
    };
    let conventional = study
        .and_then(|s| {
            s.samples
                .iter()
                .find(|x| x.kind == SampleKind::Conventional)
        })
        .map_or(CONVENTIONAL_ID, |x| x.id.as_str());
    LayerComparison {
        conventional: value(conventional),
        two_layer: value(SINGLE_CLEAR_ID),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stacks_come_from_the_study_or_the_ids() {
        assert_eq!(stack_of("n2-4-n3-6", None), Some((4, 6)));
        assert_eq!(stack_of("single-clear", None), None);
        assert_eq!(stack_of("conventional", None), None);
        assert_eq!(stack_of("n2-x-n3-6", None), None);
    }

    #[test]
    fn the_csv_has_the_papers_columns() {
        let rows = [Table3Row {
            number: 1,
            sample: "n2-2-n3-4".into(),
            n2: 2,
            n3: 4,
            value: 1.23456,
            paper: Some(1.5186),
        }];
        let csv = table3_csv(&rows);
        let mut lines = csv.lines();
        assert!(lines.next().unwrap().starts_with(
            "Sample No.,Number of 2nd Clear Layers,Number of 3rd Clear Layers,Evaluation Value"
        ));
        assert_eq!(lines.next().unwrap(), "1,2,4,1.2346,1.5186");
    }
}
