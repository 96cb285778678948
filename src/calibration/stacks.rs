//! One calibration file for several clear stacks (schema 2.2.0).
//!
//! The clear layers between and under the pigment layers change what a
//! patch looks like (the paper's §6.2 prints nine stacks; deeper stacks
//! showed up to +0.14 more melanin than the 2/4 models predict), so each
//! stack is calibrated from a chart printed with it. The file's top level is
//! the first stack published (`device.stack`, `models`, `baked`, ...), as
//! in every earlier schema; [`StackCalibration`]s in `stacks` hold the
//! others. Everything else — printer, inks, dpi, profile, basis, transfer —
//! is one for the whole file and must agree between the charts.
//!
//! [`Calibration::for_stack`] is how a reader takes one stack: a
//! calibration with that stack's fields at the top level, so the rest of
//! the workbench (render, predict, the baked table) needs no stack logic.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::baked::BakedTable;
use super::{
    Calibration, CalibrationError, GreyCalibration, LayerModels, Range, Validation, invalid,
};
use crate::chart::spec::StackSpec;
use crate::fit::MethodName;
use crate::fit::summary::InputFile;

/// The calibration of one more clear stack: the stack-dependent fields of a
/// [`Calibration`], fitted from a chart printed with `stack`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StackCalibration {
    pub stack: StackSpec,
    pub range: Range,
    pub selected_method: MethodName,
    pub models: BTreeMap<MethodName, LayerModels>,
    pub baked: BakedTable,
    pub validation: Validation,
    pub provenance: BTreeMap<String, InputFile>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grey: Option<GreyCalibration>,
    /// The colours this stack's chart printed (see [`Calibration::reachable`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reachable: Option<crate::chart::reachable::ReachableColours>,
}

/// The clear counts of a stack as `N1,N2,N3` (how `render --clear` takes them).
pub fn clear_label(stack: &StackSpec) -> String {
    format!("{},{},{}", stack.n1, stack.n2, stack.n3)
}

fn same_clear(a: &StackSpec, b: [u32; 3]) -> bool {
    [a.n1, a.n2, a.n3] == b
}

impl Calibration {
    /// Every stack the file holds models for, the top level's first.
    pub fn stacks_held(&self) -> Vec<StackSpec> {
        std::iter::once(self.device.stack)
            .chain(self.stacks.iter().map(|s| s.stack))
            .collect()
    }

    /// Whether the file holds models for clear counts `clear` (n1, n2, n3).
    pub fn holds_stack(&self, clear: [u32; 3]) -> bool {
        self.stacks_held().iter().any(|s| same_clear(s, clear))
    }

    /// The calibration of the stack with clear counts `clear` (n1, n2, n3):
    /// that stack's models, range, baked table, validation, provenance and
    /// grey at the top level, no other stacks. Refused, naming the stacks
    /// the file holds, when it has none fitted at `clear`.
    pub fn for_stack(&self, clear: [u32; 3]) -> Result<Calibration, CalibrationError> {
        if same_clear(&self.device.stack, clear) {
            return Ok(Calibration {
                stacks: Vec::new(),
                ..self.clone()
            });
        }
        let Some(s) = self.stacks.iter().find(|s| same_clear(&s.stack, clear)) else {
            let held: Vec<String> = self.stacks_held().iter().map(clear_label).collect();
            return Err(invalid(format!(
                "{} holds no models for clear stack {},{},{} (n1,n2,n3); it holds {}: print and fit a chart with that stack (`skincal target --clear N1,N2,N3`) and publish it with the others",
                self.id(),
                clear[0],
                clear[1],
                clear[2],
                held.join(" and ")
            )));
        };
        Ok(self.with_stack(s))
    }

    fn with_stack(&self, s: &StackCalibration) -> Calibration {
        // The refinements were measured on prints of the first stack.
        let mut c = Calibration {
            stacks: Vec::new(),
            refinements: Vec::new(),
            ..self.clone()
        };
        c.device.stack = s.stack;
        c.range = s.range;
        c.selected_method = s.selected_method;
        c.models = s.models.clone();
        c.baked = s.baked.clone();
        c.validation = s.validation.clone();
        c.provenance = s.provenance.clone();
        c.grey = s.grey.clone();
        c.reachable = s.reachable.clone();
        c
    }

    /// One file of `self` (its stack at the top level) and the other
    /// calibrations' stacks, each built from a chart printed with its own
    /// stack. The printer set-up, basis and transfer must be the same.
    pub fn merge(mut self, others: Vec<Calibration>) -> Result<Calibration, CalibrationError> {
        for other in others {
            let differs = |what: &str| {
                invalid(format!(
                    "the fits for stacks {} and {} differ in their {what}: a calibration's stacks must come from charts printed and measured alike (same printer, dpi, profile, basis and transfer)",
                    clear_label(&self.device.stack),
                    clear_label(&other.device.stack)
                ))
            };
            let (a, b) = (&self.device, &other.device);
            if a.dpi != b.dpi {
                return Err(differs("dpi"));
            }
            if a.profile.sha256 != b.profile.sha256 {
                return Err(differs("ICC profile"));
            }
            if a.stack.white != b.stack.white {
                return Err(differs("white layer"));
            }
            if self.basis != other.basis {
                return Err(differs("pigment basis"));
            }
            if self.transfer != other.transfer {
                return Err(differs("input transfer"));
            }
            let clear = [
                other.device.stack.n1,
                other.device.stack.n2,
                other.device.stack.n3,
            ];
            if self.holds_stack(clear) {
                return Err(invalid(format!(
                    "two fits are for the same clear stack {}: give each stack once",
                    clear_label(&other.device.stack)
                )));
            }
            self.accepted_modified.extend(other.accepted_modified);
            self.stacks.push(StackCalibration {
                stack: other.device.stack,
                range: other.range,
                selected_method: other.selected_method,
                models: other.models,
                baked: other.baked,
                validation: other.validation,
                provenance: other.provenance,
                grey: other.grey,
                reachable: other.reachable,
            });
        }
        self.validate()?;
        Ok(self)
    }

    /// Every further stack's fields pass the checks of the top level's, and
    /// no stack appears twice.
    pub(super) fn validate_stacks(&self) -> Result<(), CalibrationError> {
        let held = self.stacks_held();
        for (i, s) in held.iter().enumerate() {
            if held[..i].iter().any(|t| same_clear(t, [s.n1, s.n2, s.n3])) {
                return Err(invalid(format!(
                    "stack {} appears twice in the file",
                    clear_label(s)
                )));
            }
        }
        for (i, s) in self.stacks.iter().enumerate() {
            self.with_stack(s)
                .validate()
                .map_err(|e| invalid(format!("stacks[{i}] ({}): {e}", clear_label(&s.stack))))?;
        }
        Ok(())
    }

    /// Problems of each stack's baked table: the largest difference
    /// between a node's CMYK and what the stack's selected models predict
    /// there must stay under `tolerance` (CMYK 0..1). What `skincal verify`
    /// adds to loading (it evaluates every model at every node).
    pub fn baked_problems(&self, tolerance: f64) -> Vec<String> {
        let mut problems = Vec::new();
        for stack in self.stacks_held() {
            let c = self
                .for_stack([stack.n1, stack.n2, stack.n3])
                .expect("a stack the file holds");
            let worst = c.baked.largest_difference(|nodes| {
                let p = c.predict(nodes);
                p.melanin.into_iter().zip(p.hemoglobin).collect()
            });
            // NaN (a model that no longer evaluates) is a problem too.
            if worst.is_nan() || worst > tolerance {
                problems.push(format!(
                    "stack {}: the baked table differs from its {} models by up to {worst:.2e} (more than {tolerance:e}): the table or the models were changed",
                    clear_label(&stack),
                    c.selected_method
                ));
            }
        }
        problems
    }
}
