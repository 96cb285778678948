//! Checks of a fitted model read from a file: the shapes its `predict`
//! indexes by and the finiteness of every number, so that a damaged or
//! hand-edited calibration is refused on loading instead of panicking (or
//! predicting nonsense) in production.

use super::fitted::FittedModel;
use super::joint::{FORWARD_FEATURES, JointModel, MAX_CURVE_LEVELS};
use super::lut::{IdwModel, LutModel};
use super::mlp::MlpModel;
use super::regression::RegressionModel;

/// The most training patches a table model may hold (the chart's 900 and
/// room for merged charts).
pub const MAX_TABLE_ROWS: usize = 100_000;

/// Why a model is unusable, naming the field.
pub type Problem = String;

fn finite(name: &str, values: impl IntoIterator<Item = f64>) -> Result<(), Problem> {
    match values.into_iter().position(|v| !v.is_finite()) {
        Some(i) => Err(format!("{name}[{i}] is not a finite number")),
        None => Ok(()),
    }
}

fn table(features: &[[f64; 3]], targets: &[[f64; 4]]) -> Result<(), Problem> {
    if features.is_empty() || features.len() > MAX_TABLE_ROWS {
        return Err(format!(
            "features has {} rows, expected 1..={MAX_TABLE_ROWS}",
            features.len()
        ));
    }
    if features.len() != targets.len() {
        return Err(format!(
            "features has {} rows but targets has {}",
            features.len(),
            targets.len()
        ));
    }
    finite("features", features.iter().flatten().copied())?;
    match targets
        .iter()
        .flatten()
        .position(|v| !(0.0..=1.0).contains(v))
    {
        Some(i) => Err(format!(
            "targets[{}] holds a CMYK value outside 0..1",
            i / 4
        )),
        None => Ok(()),
    }
}

fn lut(m: &LutModel) -> Result<(), Problem> {
    table(&m.features, &m.targets)
}

fn idw(m: &IdwModel) -> Result<(), Problem> {
    table(&m.features, &m.targets)?;
    if m.k == 0 || m.k > m.features.len() {
        return Err(format!(
            "k is {}, expected 1..={} (the rows held)",
            m.k,
            m.features.len()
        ));
    }
    if !(m.power.is_finite() && m.power > 0.0 && m.power <= 16.0) {
        return Err(format!("power is {}, expected in (0, 16]", m.power));
    }
    Ok(())
}

fn regression(m: &RegressionModel) -> Result<(), Problem> {
    let expected = m.feature_set.names();
    if m.feature_names != expected {
        return Err(format!(
            "feature_names {:?} do not match the feature set's {:?}",
            m.feature_names
                .iter()
                .map(|n| crate::format::clip_to(n, 40))
                .take(12)
                .collect::<Vec<_>>(),
            expected
        ));
    }
    for (c, slopes) in m.slopes.iter().enumerate() {
        if slopes.len() != expected.len() {
            return Err(format!(
                "slopes[{c}] has {} values, expected {} (one per feature)",
                slopes.len(),
                expected.len()
            ));
        }
        finite(&format!("slopes[{c}]"), slopes.iter().copied())?;
    }
    finite("intercepts", m.intercepts)
}

fn mlp(m: &MlpModel) -> Result<(), Problem> {
    let net = &m.net;
    finite("input_mean", net.input_mean.map(f64::from))?;
    if net.input_sd.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
        return Err(format!(
            "input_sd {:?} must be positive and finite",
            net.input_sd
        ));
    }
    if net.layers.is_empty() || net.layers.len() > 16 {
        return Err(format!(
            "the network has {} layers, expected 1..=16",
            net.layers.len()
        ));
    }
    let mut width = 3;
    for (i, layer) in net.layers.iter().enumerate() {
        if layer.inputs != width || !(1..=4096).contains(&layer.outputs) {
            return Err(format!(
                "layers[{i}] maps {} to {} values, but the previous layer gives {width}",
                layer.inputs, layer.outputs
            ));
        }
        if layer.w.len() != layer.inputs * layer.outputs || layer.b.len() != layer.outputs {
            return Err(format!(
                "layers[{i}] has {} weights and {} biases, expected {} and {}",
                layer.w.len(),
                layer.b.len(),
                layer.inputs * layer.outputs,
                layer.outputs
            ));
        }
        finite(
            &format!("layers[{i}].w"),
            layer.w.iter().map(|&v| f64::from(v)),
        )?;
        finite(
            &format!("layers[{i}].b"),
            layer.b.iter().map(|&v| f64::from(v)),
        )?;
        width = layer.outputs;
    }
    if width != 4 {
        return Err(format!(
            "the last layer gives {width} values, expected 4 (CMYK)"
        ));
    }
    Ok(())
}

fn joint(m: &JointModel) -> Result<(), Problem> {
    let m = &m.inversion;
    for (c, coefficients) in m.coefficients.iter().enumerate() {
        if coefficients.len() != FORWARD_FEATURES {
            return Err(format!(
                "coefficients[{c}] has {} values, expected {FORWARD_FEATURES} (one per term)",
                coefficients.len()
            ));
        }
        finite(&format!("coefficients[{c}]"), coefficients.iter().copied())?;
    }
    for (name, curve) in [("own_curve", &m.own_curve), ("other_curve", &m.other_curve)] {
        if !(2..=MAX_CURVE_LEVELS).contains(&curve.len()) {
            return Err(format!(
                "{name} has {} levels, expected 2..={MAX_CURVE_LEVELS}",
                curve.len()
            ));
        }
        if let Some(i) = curve
            .iter()
            .position(|c| c.iter().any(|v| !(0.0..=1.0).contains(v)))
        {
            return Err(format!("{name}[{i}] holds a CMYK value outside 0..1"));
        }
    }
    Ok(())
}

impl FittedModel {
    /// Checks the model's shapes and numbers (see the module docs).
    pub fn validate(&self) -> Result<(), Problem> {
        match self {
            FittedModel::Lut(m) => lut(m),
            FittedModel::LutIdw(m) => idw(m),
            FittedModel::Regression(m) | FittedModel::RegressionJoint(m) => regression(m),
            FittedModel::Mlp(m) => mlp(m),
            FittedModel::JointInversion(m) => joint(m),
        }
    }
}
