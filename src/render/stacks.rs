//! Which of a calibration's models print a clear stack: the one policy of
//! `skincal render --clear` and the clear-layer study.

use super::RenderError;
use crate::calibration::Calibration;

/// What prints a stack the calibration holds no models for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MissingStack {
    /// Refused, naming the stacks the calibration holds (`render --clear`).
    Refuse,
    /// The calibration's first stack's models: an uncalibrated comparison,
    /// whose colour differs from the prediction (`render --any-stack`, the
    /// study's samples at stacks it was not fitted at).
    FirstStack,
}

/// The calibration that prints clear stack `clear` (n1, n2, n3): that
/// stack's own models where the calibration holds them
/// ([`Calibration::for_stack`]); else, by `missing`, refused or the whole
/// calibration (its first stack's models at the top level). The flag is
/// true when the stack's own models print it.
pub fn calibration_for_stack(
    calibration: &Calibration,
    clear: [u32; 3],
    missing: MissingStack,
) -> Result<(Calibration, bool), RenderError> {
    match calibration.for_stack(clear) {
        Ok(own) => Ok((own, true)),
        Err(_) if missing == MissingStack::FirstStack => Ok((calibration.clone(), false)),
        Err(e) => Err(e.into()),
    }
}
