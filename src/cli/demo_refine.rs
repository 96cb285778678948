//! The demo's refinement rounds, the commands a user runs after comparing
//! a mockup: `skincal refine` of the last comparison (publishing the
//! calibration's next version), `render` with it, and the new mockup
//! printed, photographed and compared — [`REFINEMENT_ROUNDS`] times, so the
//! demo shows the figures after 0, 1 and 2 refinements.

use std::path::Path;

use skincal::closed_loop::file::RefinedComparison;

use super::Failure;
use super::demo_loop::{DEMO_CALIBRATION, photograph_and_compare, render_args, s, stage};
use super::failure::USER_ERROR;
use super::progress::Ui;

/// Refinements the demo makes.
pub const REFINEMENT_ROUNDS: usize = 2;

/// The camera noise's seed of the photo after refinement `round` (each
/// photo its own noise, none the first mockup's).
fn photo_seed(seed: u64, round: usize) -> u64 {
    seed.wrapping_add(1000 + round as u64)
}

/// Refines the demo's calibration from `DIR/mockup-compare`, then from each
/// refined mockup's comparison (`DIR/mockup-refined-K{,-photo,-compare}`):
/// the comparisons after each refinement. A refinement that `refine`
/// refuses (exit code 2: the skin lies beyond the calibrated range, say)
/// ends the rounds with a warning naming why; the demo goes on.
pub fn refinement_rounds(
    dir: &Path,
    seed: u64,
    ui: &Ui,
) -> Result<Vec<RefinedComparison>, Failure> {
    let registry = s(&dir.join("registry"));
    let mut compared = dir.join("mockup-compare");
    let mut rounds = Vec::new();
    for round in 1..=REFINEMENT_ROUNDS {
        let refine: Vec<String> = [
            "refine",
            &s(&compared),
            "--calibration",
            DEMO_CALIBRATION,
            "--registry",
            &registry,
        ]
        .map(String::from)
        .to_vec();
        match stage(ui, "refine", &refine) {
            Ok(()) => {}
            Err(f) if f.code == USER_ERROR => {
                ui.warn(&format!(
                    "refinement {round} refused, the rounds end here: {:#}",
                    f.error
                ));
                break;
            }
            Err(f) => return Err(f),
        }
        let name = format!("mockup-refined-{round}");
        stage(ui, "render", &render_args(dir, &dir.join(&name), false))?;
        let comparison =
            photograph_and_compare(dir, &name, seed, Some(photo_seed(seed, round)), ui)?;
        compared = dir.join(format!("{name}-compare"));
        let file = skincal::closed_loop::ComparisonFile::read(&compared.join("comparison.json"))?;
        rounds.push(RefinedComparison {
            calibration: file.print.calibration,
            comparison,
        });
    }
    Ok(rounds)
}
