//! Lookup-table methods: `lut`, the nearest training patch (paper 5.1), and
//! `lut-idw`, inverse-distance weighting over the k nearest (Shepard, "A
//! two-dimensional interpolation function for irregularly-spaced data",
//! ACM 1968), the smoothness the paper found the plain LUT lacks.
//!
//! The search is exact and by hand: with 900 patches and 3 features a brute
//! force scan costs microseconds, and unlike a k-d tree (linfa-nn) it breaks
//! distance ties by a documented rule — the earliest training patch wins — so
//! predictions and their leave-one-out twins agree exactly.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::FitError;
use super::data::{LayerData, PatchInputs};
use super::folds::Folds;
use super::method::{CvPredictions, Method, MethodName, Predictor, Progress};

/// Euclidean distance between two component colours (linear RGB).
fn distance(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// The `k` candidates nearest to `query`, nearest first; equal distances
/// keep the earlier candidate first.
fn k_nearest(
    query: &[f64; 3],
    candidates: impl Iterator<Item = (usize, [f64; 3])>,
    k: usize,
) -> Vec<(usize, f64)> {
    let mut best: Vec<(usize, f64)> = Vec::with_capacity(k + 1);
    for (index, feature) in candidates {
        let d = distance(query, &feature);
        if best.len() == k && d >= best[k - 1].1 {
            continue;
        }
        // Insert after every entry with distance <= d (earlier index wins ties).
        let at = best.partition_point(|&(_, bd)| bd <= d);
        best.insert(at, (index, d));
        best.truncate(k);
    }
    best
}

/// Inverse-distance weighted mean of the neighbours' targets (power `p`);
/// neighbours at distance 0 take all the weight.
fn idw_mean(neighbours: &[(usize, f64)], targets: &[[f64; 4]], power: f64) -> [f64; 4] {
    let exact: Vec<usize> = neighbours
        .iter()
        .filter(|(_, d)| *d <= f64::EPSILON)
        .map(|(i, _)| *i)
        .collect();
    let weighted: Vec<(usize, f64)> = if exact.is_empty() {
        neighbours
            .iter()
            .map(|&(i, d)| (i, d.powf(-power)))
            .collect()
    } else {
        exact.into_iter().map(|i| (i, 1.0)).collect()
    };
    let total: f64 = weighted.iter().map(|(_, w)| w).sum();
    let mut out = [0.0; 4];
    for (i, w) in weighted {
        for (o, t) in out.iter_mut().zip(targets[i]) {
            *o += w * t / total;
        }
    }
    out
}

/// A fitted nearest-neighbour table: every training patch's features and CMYK.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LutModel {
    /// Component colour of the layer's pigment per training patch (linear RGB).
    pub features: Vec<[f64; 3]>,
    /// CMYK (0..1) that printed each training patch.
    pub targets: Vec<[f64; 4]>,
}

impl LutModel {
    /// The CMYK of the nearest training patch, per input.
    pub fn predict(&self, inputs: &[PatchInputs]) -> Vec<[f64; 4]> {
        inputs
            .par_iter()
            .map(|x| {
                let nearest = k_nearest(&x.own, self.features.iter().copied().enumerate(), 1);
                self.targets[nearest[0].0]
            })
            .collect()
    }
}

/// A fitted inverse-distance interpolator.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IdwModel {
    /// Neighbours used per prediction.
    pub k: usize,
    /// Weight = distance^-power.
    pub power: f64,
    pub features: Vec<[f64; 3]>,
    pub targets: Vec<[f64; 4]>,
}

impl IdwModel {
    /// Inverse-distance weighted CMYK of the `k` nearest training patches.
    pub fn predict(&self, inputs: &[PatchInputs]) -> Vec<[f64; 4]> {
        inputs
            .par_iter()
            .map(|x| {
                let n = k_nearest(&x.own, self.features.iter().copied().enumerate(), self.k);
                idw_mean(&n, &self.targets, self.power)
            })
            .collect()
    }
}

/// `lut`: the nearest training patch's CMYK.
#[derive(Clone, Copy, Debug, Default)]
pub struct Lut;

/// `lut-idw`: inverse-distance weighting over the `k` nearest patches.
#[derive(Clone, Copy, Debug)]
pub struct LutIdw {
    /// Neighbours per prediction (1..=64).
    pub k: usize,
    /// Distance exponent (0.5..=8).
    pub power: f64,
}

impl Default for LutIdw {
    fn default() -> Self {
        Self { k: 8, power: 2.0 }
    }
}

impl LutIdw {
    /// Checks the parameters before any fitting.
    pub fn validate(&self) -> Result<(), FitError> {
        if !(1..=64).contains(&self.k) {
            return Err(FitError::Params(format!(
                "lut-idw needs 1..=64 neighbours, not {}",
                self.k
            )));
        }
        if !(0.5..=8.0).contains(&self.power) {
            return Err(FitError::Params(format!(
                "lut-idw needs a distance power in 0.5..=8, not {}",
                self.power
            )));
        }
        Ok(())
    }
}

fn features(data: &LayerData) -> Vec<[f64; 3]> {
    data.inputs.iter().map(|x| x.own).collect()
}

/// Held-out predictions from one pass over the distance matrix: patch `i`
/// searches only the patches of other folds (the same candidates, in the
/// same order, that a refit without `i`'s fold would store).
fn cross_validate_neighbours(
    data: &LayerData,
    folds: &Folds,
    k: usize,
    combine: impl Fn(&[(usize, f64)]) -> [f64; 4] + Sync,
    progress: Progress<'_>,
) -> CvPredictions {
    let feats = features(data);
    let predictions = (0..data.len())
        .into_par_iter()
        .map(|i| {
            let fold = folds.fold_of(i);
            let candidates = feats
                .iter()
                .copied()
                .enumerate()
                .filter(|&(j, _)| folds.fold_of(j) != fold);
            combine(&k_nearest(&feats[i], candidates, k))
        })
        .collect();
    progress(1, 1);
    CvPredictions::new(predictions)
}

impl Predictor for LutModel {
    fn predict_cmyk(&self, inputs: &[PatchInputs]) -> Vec<[f64; 4]> {
        self.predict(inputs)
    }
}

impl Predictor for IdwModel {
    fn predict_cmyk(&self, inputs: &[PatchInputs]) -> Vec<[f64; 4]> {
        self.predict(inputs)
    }
}

impl Method for Lut {
    type Model = LutModel;

    fn name(&self) -> MethodName {
        MethodName::Lut
    }

    fn fit(&self, data: &LayerData) -> Result<LutModel, FitError> {
        Ok(LutModel {
            features: features(data),
            targets: data.targets.clone(),
        })
    }

    fn cross_validate(
        &self,
        data: &LayerData,
        folds: &Folds,
        progress: Progress<'_>,
    ) -> Result<CvPredictions, FitError> {
        Ok(cross_validate_neighbours(
            data,
            folds,
            1,
            |n| data.targets[n[0].0],
            progress,
        ))
    }
}

impl Method for LutIdw {
    type Model = IdwModel;

    fn name(&self) -> MethodName {
        MethodName::LutIdw
    }

    fn fit(&self, data: &LayerData) -> Result<IdwModel, FitError> {
        self.validate()?;
        Ok(IdwModel {
            k: self.k,
            power: self.power,
            features: features(data),
            targets: data.targets.clone(),
        })
    }

    fn cross_validate(
        &self,
        data: &LayerData,
        folds: &Folds,
        progress: Progress<'_>,
    ) -> Result<CvPredictions, FitError> {
        self.validate()?;
        let combine = |n: &[(usize, f64)]| idw_mean(n, &data.targets, self.power);
        Ok(cross_validate_neighbours(
            data, folds, self.k, combine, progress,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::data::Layer;
    use crate::fit::method::naive_cross_validation;

    fn data(points: &[[f64; 3]]) -> LayerData {
        LayerData {
            layer: Layer::Melanin,
            inputs: points
                .iter()
                .map(|&own| PatchInputs {
                    own,
                    other: [1.0; 3],
                })
                .collect(),
            targets: points
                .iter()
                .enumerate()
                .map(|(i, p)| [i as f64 / 10.0, p[0], p[1], p[2]])
                .collect(),
            other_targets: Vec::new(),
        }
    }

    #[test]
    fn nearest_breaks_ties_by_earliest_patch() {
        // Patches 1 and 2 are equally far from the query; 1 must win.
        let d = data(&[[0.9, 0.9, 0.9], [0.4, 0.5, 0.5], [0.6, 0.5, 0.5]]);
        let model = Lut.fit(&d).unwrap();
        let q = PatchInputs {
            own: [0.5, 0.5, 0.5],
            other: [1.0; 3],
        };
        assert_eq!(model.predict(&[q])[0], d.targets[1]);
    }

    #[test]
    fn idw_reproduces_training_points_and_interpolates_between() {
        let d = data(&[[0.2, 0.2, 0.2], [0.4, 0.4, 0.4]]);
        let model = LutIdw { k: 2, power: 2.0 }.fit(&d).unwrap();
        let at = |v: f64| PatchInputs {
            own: [v; 3],
            other: [1.0; 3],
        };
        let p = model.predict(&[at(0.2), at(0.3)]);
        assert_eq!(p[0], d.targets[0]);
        // Midway: equal weights.
        for (c, got) in p[1].iter().enumerate() {
            assert!((got - (d.targets[0][c] + d.targets[1][c]) / 2.0).abs() < 1e-12);
        }
    }

    #[test]
    fn distance_matrix_cv_equals_refitting() {
        let mut points = Vec::new();
        for i in 0..40 {
            let t = i as f64 / 40.0;
            // Some duplicated points make ties.
            let v = (t * 7.0).floor() / 7.0;
            points.push([v, (t * 3.1).sin().abs(), 0.5 + 0.1 * (i % 3) as f64]);
        }
        let d = data(&points);
        fn check<M: Method>(method: &M, d: &LayerData, folds: &Folds) {
            let none = |_: u64, _: u64| {};
            let fast = method.cross_validate(d, folds, &none).unwrap();
            let slow = naive_cross_validation(method, d, folds, &none).unwrap();
            assert_eq!(fast.predictions, slow.predictions, "{}", method.name());
        }
        for folds in [Folds::leave_one_out(40), Folds::k_fold(40, 6, 3)] {
            check(&Lut, &d, &folds);
            check(&LutIdw::default(), &d, &folds);
        }
    }

    #[test]
    fn bad_parameters_are_refused_before_fitting() {
        let d = data(&[[0.2; 3]]);
        assert!(matches!(
            LutIdw { k: 0, power: 2.0 }.fit(&d),
            Err(FitError::Params(_))
        ));
        assert!(LutIdw { k: 8, power: 20.0 }.validate().is_err());
    }
}
