//! `mlp`: the paper's network (5.3) — fully connected 3 → 20 → 30 → 20 → 4,
//! ReLU, trained with Adam (Kingma & Ba 2015: lr 1e-3, β₁ 0.9, β₂ 0.999,
//! ε 1e-8) on the mean squared error, batch 32, 30 epochs, inputs
//! standardised with the training statistics, seeded initialisation and
//! shuffling. Built with burn on its CPU backend (flex).
//!
//! Cross-validation trains every fold's network at once as a batched
//! ensemble ([`ensemble`]), so leave-one-out costs one batched training
//! instead of 900.

pub mod ensemble;

use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use super::FitError;
use super::data::{LayerData, PatchInputs};
use super::folds::Folds;
use super::method::{CvPredictions, Method, MethodName, Predictor, Progress};
use ensemble::{Member, NetWeights};

/// The most training epochs: the bound of `fit --epochs` and of a
/// summary's or model's stated configuration.
pub const MAX_EPOCHS: usize = 10_000;

/// The network and its training schedule.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MlpConfig {
    /// Hidden layer widths (each 1..=512).
    pub hidden: Vec<usize>,
    /// Passes over the training patches (1..=[`MAX_EPOCHS`]).
    pub epochs: usize,
    /// Patches per Adam step (1..=4096).
    pub batch: usize,
    /// Adam's learning rate (0 < lr <= 1).
    pub learning_rate: f64,
    /// Seeds the initial weights and the batch order.
    pub seed: u64,
    /// Share of patches held out for the validation curve (0 < share < 1).
    pub validation_share: f64,
}

impl Default for MlpConfig {
    fn default() -> Self {
        Self {
            hidden: vec![20, 30, 20],
            epochs: 30,
            batch: 32,
            learning_rate: 1e-3,
            seed: 1,
            validation_share: 0.1,
        }
    }
}

impl MlpConfig {
    /// Checks every parameter before any training.
    pub fn validate(&self) -> Result<(), FitError> {
        let bad = |m: String| Err(FitError::Params(m));
        if self.hidden.is_empty() || self.hidden.iter().any(|&h| !(1..=512).contains(&h)) {
            return bad(format!(
                "mlp hidden widths must be 1..=512 each, not {:?}",
                self.hidden
            ));
        }
        if !(1..=MAX_EPOCHS).contains(&self.epochs) {
            return bad(format!(
                "mlp epochs must be 1..={MAX_EPOCHS}, not {}",
                self.epochs
            ));
        }
        if !(1..=4096).contains(&self.batch) {
            return bad(format!(
                "mlp batch size must be 1..=4096, not {}",
                self.batch
            ));
        }
        if !(self.learning_rate > 0.0 && self.learning_rate <= 1.0) {
            return bad(format!(
                "mlp learning rate must be in (0, 1], not {}",
                self.learning_rate
            ));
        }
        if !(self.validation_share > 0.0 && self.validation_share < 1.0) {
            return bad(format!(
                "mlp validation share must be in (0, 1), not {}",
                self.validation_share
            ));
        }
        Ok(())
    }
}

/// A trained network for one layer.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MlpModel {
    pub config: MlpConfig,
    pub net: NetWeights,
}

impl MlpModel {
    /// Predicted CMYK per input (the network's raw output, not clamped).
    pub fn predict(&self, inputs: &[PatchInputs]) -> Vec<[f64; 4]> {
        let own: Vec<[f64; 3]> = inputs.iter().map(|x| x.own).collect();
        ensemble::predict(&self.net, &own)
            .into_iter()
            .map(|p| p.map(f64::from))
            .collect()
    }
}

/// The Fig. 8 style curve: RMSE (4 channels) on the training and on a seeded
/// validation hold-out after every epoch.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ValidationCurve {
    pub train_rmse: Vec<f64>,
    pub validation_rmse: Vec<f64>,
    /// Patches (data rows) held out.
    pub validation_rows: Vec<usize>,
}

/// `mlp`.
#[derive(Clone, Debug, Default)]
pub struct Mlp {
    pub config: MlpConfig,
}

fn own_inputs(data: &LayerData) -> Vec<[f64; 3]> {
    data.inputs.iter().map(|x| x.own).collect()
}

/// RMSE over (prediction, target) pairs and their 4 channels.
fn rmse(pairs: impl Iterator<Item = ([f64; 4], [f64; 4])>) -> f64 {
    let (mut sum, mut count) = (0.0, 0usize);
    for (p, t) in pairs {
        sum += p.iter().zip(&t).map(|(a, b)| (a - b).powi(2)).sum::<f64>();
        count += 4;
    }
    (sum / count.max(1) as f64).sqrt()
}

impl Mlp {
    /// Trains once with a seeded `validation_share` hold-out and records the
    /// training and validation RMSE per epoch.
    pub fn validation_curve(&self, data: &LayerData) -> Result<ValidationCurve, FitError> {
        self.config.validate()?;
        let mut rows: Vec<usize> = (0..data.len()).collect();
        rows.shuffle(&mut Xoshiro256PlusPlus::seed_from_u64(
            self.config.seed.wrapping_add(10),
        ));
        let count = ((data.len() as f64 * self.config.validation_share).round() as usize)
            .clamp(1, data.len() - 1);
        let mut held = rows[..count].to_vec();
        held.sort_unstable();
        let member = Member {
            held_out: held.clone(),
        };
        let out = ensemble::train(
            &self.config,
            &own_inputs(data),
            &data.targets,
            &[member],
            true,
            &|_| {},
        );
        let validation_rmse = out
            .held_out
            .iter()
            .map(|epoch| {
                rmse(
                    epoch[0]
                        .iter()
                        .map(|p| p.map(f64::from))
                        .zip(held.iter().map(|&i| data.targets[i])),
                )
            })
            .collect();
        Ok(ValidationCurve {
            train_rmse: out.training_rmse.iter().map(|e| e[0]).collect(),
            validation_rmse,
            validation_rows: held,
        })
    }
}

impl Predictor for MlpModel {
    fn predict_cmyk(&self, inputs: &[PatchInputs]) -> Vec<[f64; 4]> {
        self.predict(inputs)
    }
}

impl Method for Mlp {
    type Model = MlpModel;

    fn name(&self) -> MethodName {
        MethodName::Mlp
    }

    fn fit(&self, data: &LayerData) -> Result<MlpModel, FitError> {
        self.config.validate()?;
        let out = ensemble::train(
            &self.config,
            &own_inputs(data),
            &data.targets,
            &[Member::default()],
            false,
            &|_| {},
        );
        Ok(MlpModel {
            config: self.config.clone(),
            net: out.nets.into_iter().next().expect("one member"),
        })
    }

    /// All folds' networks as one batched ensemble; the held-out predictions
    /// after the last epoch, and the cross-validated RMSE after every epoch.
    fn cross_validate(
        &self,
        data: &LayerData,
        folds: &Folds,
        progress: Progress<'_>,
    ) -> Result<CvPredictions, FitError> {
        self.config.validate()?;
        let members: Vec<Member> = (0..folds.count())
            .map(|f| Member {
                held_out: folds.held_out(f),
            })
            .collect();
        let epochs = self.config.epochs as u64;
        let out = ensemble::train(
            &self.config,
            &own_inputs(data),
            &data.targets,
            &members,
            false,
            &|epoch| progress(epoch as u64, epochs),
        );
        let per_epoch: Vec<Vec<[f64; 4]>> = out
            .held_out
            .iter()
            .map(|epoch| {
                let mut p = vec![[f64::NAN; 4]; data.len()];
                for (member, preds) in members.iter().zip(epoch) {
                    for (&i, v) in member.held_out.iter().zip(preds) {
                        p[i] = v.map(f64::from);
                    }
                }
                p
            })
            .collect();
        let rmse_per_epoch = per_epoch
            .iter()
            .map(|p| rmse(p.iter().copied().zip(data.targets.iter().copied())))
            .collect();
        Ok(CvPredictions {
            predictions: per_epoch.last().cloned().unwrap_or_default(),
            rmse_per_epoch,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::data::Layer;

    /// A smooth 3 → 4 mapping on component colours of one concentration.
    fn data(n: usize) -> LayerData {
        let s = [0.75, 0.55, 0.35];
        let inputs: Vec<PatchInputs> = (0..n)
            .map(|i| {
                let c = 0.05 + 1.5 * i as f64 / n as f64 + 0.01 * ((i * 7) % 5) as f64;
                PatchInputs {
                    own: s.map(|v| (-c * v).exp()),
                    other: [1.0; 3],
                }
            })
            .collect();
        let targets = inputs
            .iter()
            .map(|x| {
                let c = -x.own[0].ln() / 0.75;
                [0.1 + 0.3 * c, 0.4 * c * c / 2.3, 0.2 + 0.1 * c, 0.05]
            })
            .collect();
        LayerData {
            layer: Layer::Melanin,
            inputs,
            targets,
            other_targets: Vec::new(),
        }
    }

    fn small() -> MlpConfig {
        MlpConfig {
            epochs: 4,
            batch: 8,
            seed: 3,
            ..Default::default()
        }
    }

    #[test]
    fn ensemble_member_equals_a_separate_training() {
        let d = data(40);
        let config = small();
        let inputs = own_inputs(&d);
        // Leave-one-out over 40 patches (40 members, trained in several
        // chunks), one member holding out two patches and one holding out none.
        let mut members: Vec<Member> = (0..40).map(|i| Member { held_out: vec![i] }).collect();
        members.push(Member {
            held_out: vec![17, 18],
        });
        members.push(Member::default());
        let together = ensemble::train(&config, &inputs, &d.targets, &members, false, &|_| {});
        for m in [0, 5, 17, 39, 40, 41] {
            let member = &members[m];
            let alone = ensemble::train(
                &config,
                &inputs,
                &d.targets,
                std::slice::from_ref(member),
                false,
                &|_| {},
            );
            let (a, b) = (&together.nets[m], &alone.nets[0]);
            assert_eq!(a.input_mean, b.input_mean);
            for (la, lb) in a.layers.iter().zip(&b.layers) {
                for (x, y) in la.w.iter().chain(&la.b).zip(lb.w.iter().chain(&lb.b)) {
                    assert!(
                        (x - y).abs() <= 1e-5 * (1.0 + y.abs()),
                        "member {m}: {x} vs {y}"
                    );
                }
            }
            for (pa, pb) in together.held_out.last().unwrap()[m]
                .iter()
                .zip(&alone.held_out.last().unwrap()[0])
            {
                for c in 0..4 {
                    assert!((pa[c] - pb[c]).abs() < 1e-5, "member {m}");
                }
            }
        }
        // Members that hold out different patches really train differently.
        assert_ne!(together.nets[0].layers[0].w, together.nets[1].layers[0].w);
    }

    #[test]
    fn reloaded_model_predicts_bit_identically() {
        let d = data(30);
        // Through the form models/*.json hold.
        let model = crate::fit::FittedModel::from(Mlp { config: small() }.fit(&d).unwrap());
        let json = serde_json::to_string(&model).unwrap();
        let back: crate::fit::FittedModel = serde_json::from_str(&json).unwrap();
        assert_eq!(back, model);
        assert_eq!(back.predict(&d.inputs), model.predict(&d.inputs));
    }

    #[test]
    fn training_lowers_the_error_and_cv_tracks_every_epoch() {
        let d = data(64);
        let config = MlpConfig {
            epochs: 30,
            batch: 8,
            ..Default::default()
        };
        let mlp = Mlp { config };
        let curve = mlp.validation_curve(&d).unwrap();
        assert_eq!(curve.train_rmse.len(), 30);
        assert_eq!(curve.validation_rows.len(), 6);
        assert!(
            curve.train_rmse[29] < 0.5 * curve.train_rmse[0],
            "{:?}",
            curve.train_rmse
        );
        let folds = Folds::k_fold(64, 4, 1);
        let cv = mlp.cross_validate(&d, &folds, &|_, _| {}).unwrap();
        assert_eq!(cv.rmse_per_epoch.len(), 30);
        assert!(
            cv.predictions
                .iter()
                .all(|p| p.iter().all(|v| v.is_finite()))
        );
        assert!(cv.rmse_per_epoch[29] < cv.rmse_per_epoch[0]);
    }

    #[test]
    fn bad_parameters_are_refused() {
        for config in [
            MlpConfig {
                epochs: 0,
                ..Default::default()
            },
            MlpConfig {
                hidden: vec![],
                ..Default::default()
            },
            MlpConfig {
                learning_rate: 0.0,
                ..Default::default()
            },
            MlpConfig {
                validation_share: 1.0,
                ..Default::default()
            },
        ] {
            assert!(matches!(config.validate(), Err(FitError::Params(_))));
        }
    }
}
