//! What the models learn from: per patch, the measured component colours of
//! both pigments (inputs) and the CMYK that printed each layer (targets), read
//! from ingest's measurement table.

use serde::{Deserialize, Serialize};

use super::FitError;
use crate::table::MeasurementTable;

/// Fewest usable patches a fit accepts: LOO, a 10 % validation hold-out and
/// the regression's 4..10 coefficients all need a margin above the parameters.
pub const MIN_PATCHES: usize = 12;

/// The two printed pigment layers; one model per layer and method.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Layer {
    /// The upper ("epidermis") layer, printed from the melanin concentration.
    Melanin,
    /// The lower ("dermis") layer, printed from the hemoglobin concentration.
    Hemoglobin,
}

impl Layer {
    /// Both layers, melanin first.
    pub const BOTH: [Layer; 2] = [Layer::Melanin, Layer::Hemoglobin];

    /// `melanin` or `hemoglobin`.
    pub fn name(self) -> &'static str {
        match self {
            Layer::Melanin => "melanin",
            Layer::Hemoglobin => "hemoglobin",
        }
    }
}

/// A model's input for one patch or pixel: the component colours
/// `exp(-c s)` of both pigments, linear RGB relative to white (0..1].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PatchInputs {
    /// Component colour of the layer's own pigment.
    pub own: [f64; 3],
    /// Component colour of the other layer's pigment (used by `regression-joint`).
    pub other: [f64; 3],
}

/// One layer's training set: inputs and target CMYK (0..1) per usable patch.
#[derive(Clone, Debug)]
pub struct LayerData {
    pub layer: Layer,
    pub inputs: Vec<PatchInputs>,
    pub targets: Vec<[f64; 4]>,
    /// The CMYK (0..1) the other layer was printed with, per patch (what
    /// `joint-inversion`'s forward model sees besides `targets`); empty
    /// where no method needs it.
    pub other_targets: Vec<[f64; 4]>,
}

impl LayerData {
    /// Number of patches.
    pub fn len(&self) -> usize {
        self.inputs.len()
    }

    /// True when there are no patches.
    pub fn is_empty(&self) -> bool {
        self.inputs.is_empty()
    }

    /// The patches at `rows`, in that order.
    pub fn subset(&self, rows: &[usize]) -> LayerData {
        LayerData {
            layer: self.layer,
            inputs: rows.iter().map(|&i| self.inputs[i]).collect(),
            targets: rows.iter().map(|&i| self.targets[i]).collect(),
            other_targets: if self.other_targets.is_empty() {
                Vec::new()
            } else {
                rows.iter().map(|&i| self.other_targets[i]).collect()
            },
        }
    }
}

/// A patch left out of the fit and why.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Excluded {
    pub id: i64,
    /// The flags that excluded it (`missing` is always excluded).
    pub reasons: Vec<String>,
}

/// Design position of a usable patch, carried through to the LOO table.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PatchKey {
    pub id: i64,
    pub melanin_index: i64,
    pub hemoglobin_index: i64,
}

/// The fit's view of a measurement table.
#[derive(Clone, Debug)]
pub struct FitData {
    /// The usable patches in table order.
    pub keys: Vec<PatchKey>,
    /// Training data per layer, rows aligned with `keys`.
    pub melanin: LayerData,
    pub hemoglobin: LayerData,
    /// Measured `[c_m, c_h]` per usable patch (density units), the range a
    /// calibration is valid over.
    pub concentrations: Vec<[f64; 2]>,
    /// Patches left out.
    pub excluded: Vec<Excluded>,
}

impl FitData {
    /// The training data of one layer.
    pub fn layer(&self, layer: Layer) -> &LayerData {
        match layer {
            Layer::Melanin => &self.melanin,
            Layer::Hemoglobin => &self.hemoglobin,
        }
    }

    /// Number of usable patches.
    pub fn len(&self) -> usize {
        self.keys.len()
    }

    /// True when no patch is usable.
    pub fn is_empty(&self) -> bool {
        self.keys.is_empty()
    }

    /// `[min, max]` of the measured concentration of a layer's pigment.
    pub fn measured_range(&self, layer: Layer) -> [f64; 2] {
        let k = match layer {
            Layer::Melanin => 0,
            Layer::Hemoglobin => 1,
        };
        self.concentrations
            .iter()
            .fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], c| {
                [lo.min(c[k]), hi.max(c[k])]
            })
    }
}

/// Builds the training data from a measurement table.
///
/// Patches flagged `missing` are always left out (nothing was measured);
/// with `exclude_flagged` every flagged patch is. Every remaining value must
/// be finite and every component colour positive, else the offending patch
/// ids are named.
pub fn fit_data(table: &MeasurementTable, exclude_flagged: bool) -> Result<FitData, FitError> {
    let rows_in = &table.rows;
    let mut seen = std::collections::HashSet::new();
    if let Some(dup) = rows_in.iter().find(|r| !seen.insert(r.id)) {
        return Err(FitError::Input(format!(
            "patch id {} appears more than once in the measurement table: one row per patch, as `skincal ingest` writes it",
            dup.id
        )));
    }
    let ids: Vec<i64> = rows_in.iter().map(|r| r.id).collect();
    let mel_rgb: Vec<[f64; 3]> = rows_in.iter().map(|r| r.melanin_rgb).collect();
    let hem_rgb: Vec<[f64; 3]> = rows_in.iter().map(|r| r.hemoglobin_rgb).collect();
    let mel_cmyk: Vec<[f64; 4]> = rows_in.iter().map(|r| r.melanin_cmyk).collect();
    let hem_cmyk: Vec<[f64; 4]> = rows_in.iter().map(|r| r.hemoglobin_cmyk).collect();
    let (c_m, c_h): (Vec<f64>, Vec<f64>) =
        rows_in.iter().map(|r| (r.melanin, r.hemoglobin)).unzip();

    let mut keys = Vec::new();
    let mut excluded = Vec::new();
    let mut bad_rows = Vec::new();
    let mut bad_targets = Vec::new();
    let mut rows = Vec::new();
    for (i, row) in rows_in.iter().enumerate() {
        let raised = crate::table::measurement::raised_flags(&row.flags);
        let is_missing = row.flags.missing;
        if is_missing || (exclude_flagged && !raised.is_empty()) {
            excluded.push(Excluded {
                id: ids[i],
                reasons: raised,
            });
            continue;
        }
        let inputs_ok = mel_rgb[i]
            .iter()
            .chain(&hem_rgb[i])
            .all(|v| v.is_finite() && *v > 0.0)
            && c_m[i].is_finite()
            && c_h[i].is_finite();
        let targets_ok = mel_cmyk[i]
            .iter()
            .chain(&hem_cmyk[i])
            .all(|v| v.is_finite() && (0.0..=1.0).contains(v));
        if !inputs_ok {
            bad_rows.push(ids[i]);
        }
        if !targets_ok {
            bad_targets.push(ids[i]);
        }
        keys.push(PatchKey {
            id: ids[i],
            melanin_index: row.melanin_index,
            hemoglobin_index: row.hemoglobin_index,
        });
        rows.push(i);
    }
    if !bad_rows.is_empty() {
        return Err(FitError::Input(format!(
            "{} patch(es) have NaN, infinite or non-positive component colours (ids {}): re-run ingest, or pass --exclude-flagged if they are flagged",
            bad_rows.len(),
            id_list(&bad_rows)
        )));
    }
    if !bad_targets.is_empty() {
        return Err(FitError::Input(format!(
            "{} patch(es) have CMYK outside 0..1 or NaN (ids {}): the table's design columns are damaged",
            bad_targets.len(),
            id_list(&bad_targets)
        )));
    }
    if rows.len() < MIN_PATCHES {
        let all_flagged = !ids.is_empty() && rows.is_empty() && exclude_flagged;
        return Err(FitError::Input(if all_flagged {
            format!(
                "all {} patches are flagged, so --exclude-flagged leaves nothing to fit: look at the ingest overlay, or fit without --exclude-flagged",
                ids.len()
            )
        } else {
            format!(
                "only {} usable patch(es) of {} in the table; a fit needs at least {MIN_PATCHES}",
                rows.len(),
                ids.len()
            )
        }));
    }
    let layer = |layer: Layer,
                 own: &[[f64; 3]],
                 other: &[[f64; 3]],
                 t: &[[f64; 4]],
                 t_other: &[[f64; 4]]| LayerData {
        layer,
        inputs: rows
            .iter()
            .map(|&i| PatchInputs {
                own: own[i],
                other: other[i],
            })
            .collect(),
        targets: rows.iter().map(|&i| t[i]).collect(),
        other_targets: rows.iter().map(|&i| t_other[i]).collect(),
    };
    Ok(FitData {
        melanin: layer(Layer::Melanin, &mel_rgb, &hem_rgb, &mel_cmyk, &hem_cmyk),
        hemoglobin: layer(Layer::Hemoglobin, &hem_rgb, &mel_rgb, &hem_cmyk, &mel_cmyk),
        concentrations: rows.iter().map(|&i| [c_m[i], c_h[i]]).collect(),
        keys,
        excluded,
    })
}

/// At most 20 ids, then a count.
fn id_list(ids: &[i64]) -> String {
    let shown: Vec<String> = ids.iter().take(20).map(|i| i.to_string()).collect();
    if ids.len() > 20 {
        format!("{} and {} more", shown.join(", "), ids.len() - 20)
    } else {
        shown.join(", ")
    }
}
