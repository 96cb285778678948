//! Many independent trainings of the same network as one batched burn model.
//!
//! Member `e` has its own weights (`[E, in, out]` tensors, one slice per
//! member), its own input standardisation, and its own training mask; all
//! members share the initial weights (drawn once from the seed) and the
//! batch order (one seeded shuffle per epoch). The loss is the *sum* over
//! members of each member's masked mean squared error, so each member's
//! gradient is exactly its own, and Adam (elementwise) updates each member as
//! if it trained alone: an ensemble of one is an ordinary training. A
//! held-out patch is masked out of its member's loss, which is how 900
//! leave-one-out trainings run as one.

use burn::module::{Module, Param};
use burn::optim::{AdamConfig, GradientsParams};
use burn::tensor::activation::relu;
use burn::tensor::{Device, Tensor, TensorData};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_distr::{Distribution, Uniform};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use super::MlpConfig;

/// One dense layer's weights: `w` row-major `[inputs][outputs]`, `b` per output.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Dense {
    pub inputs: usize,
    pub outputs: usize,
    pub w: Vec<f32>,
    pub b: Vec<f32>,
}

/// A trained network: input standardisation and dense layers (ReLU between
/// them, none after the last).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NetWeights {
    /// Training mean of each input (linear RGB).
    pub input_mean: [f32; 3],
    /// Training standard deviation of each input (1 where it was 0).
    pub input_sd: [f32; 3],
    pub layers: Vec<Dense>,
}

/// One training of the ensemble: the patches it must not see.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Member {
    /// Rows left out of this member's loss and predicted after every epoch.
    pub held_out: Vec<usize>,
}

/// What an ensemble training produced.
#[derive(Clone, Debug)]
pub struct EnsembleOutcome {
    /// Final weights per member.
    pub nets: Vec<NetWeights>,
    /// `held_out[epoch][member]`: predictions of the member's held-out rows
    /// (in `Member::held_out` order) after that epoch.
    pub held_out: Vec<Vec<Vec<[f32; 4]>>>,
    /// `training_rmse[epoch][member]` when requested: RMSE over the member's
    /// training rows and 4 channels after that epoch.
    pub training_rmse: Vec<Vec<f64>>,
}

#[derive(Module, Debug)]
struct EnsembleNet {
    /// `[E, inputs, outputs]` per layer.
    weights: Vec<Param<Tensor<3>>>,
    /// `[E, 1, outputs]` per layer.
    biases: Vec<Param<Tensor<3>>>,
}

impl EnsembleNet {
    fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        let last = self.weights.len() - 1;
        let mut h = x;
        for (l, (w, b)) in self.weights.iter().zip(&self.biases).enumerate() {
            h = h.matmul(w.val()) + b.val();
            if l < last {
                h = relu(h);
            }
        }
        h
    }
}

/// Layer sizes: 3 inputs, the hidden widths, 4 outputs.
fn sizes(config: &MlpConfig) -> Vec<usize> {
    let mut s = vec![3];
    s.extend(&config.hidden);
    s.push(4);
    s
}

/// Initial weights of one network, PyTorch's `nn.Linear` default: weights and
/// biases uniform in `±1/√fan_in` (He et al. 2015, Kaiming-uniform with a = √5).
fn initial_layers(config: &MlpConfig) -> Vec<Dense> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(config.seed);
    sizes(config)
        .windows(2)
        .map(|io| {
            let (inputs, outputs) = (io[0], io[1]);
            let bound = 1.0 / (inputs as f32).sqrt();
            let u = Uniform::new_inclusive(-bound, bound);
            Dense {
                inputs,
                outputs,
                w: (0..inputs * outputs).map(|_| u.sample(&mut rng)).collect(),
                b: (0..outputs).map(|_| u.sample(&mut rng)).collect(),
            }
        })
        .collect()
}

fn build(per_member: &[Vec<Dense>], device: &Device) -> EnsembleNet {
    let e = per_member.len();
    let layers = per_member[0].len();
    let mut weights = Vec::new();
    let mut biases = Vec::new();
    for l in 0..layers {
        let (i, o) = (per_member[0][l].inputs, per_member[0][l].outputs);
        let w: Vec<f32> = per_member.iter().flat_map(|m| m[l].w.clone()).collect();
        let b: Vec<f32> = per_member.iter().flat_map(|m| m[l].b.clone()).collect();
        weights.push(Param::from_tensor(Tensor::from_data(
            TensorData::new(w, [e, i, o]),
            device,
        )));
        biases.push(Param::from_tensor(Tensor::from_data(
            TensorData::new(b, [e, 1, o]),
            device,
        )));
    }
    EnsembleNet { weights, biases }
}

fn export(net: &EnsembleNet, members: usize) -> Vec<Vec<Dense>> {
    let mut out = vec![Vec::new(); members];
    for (w, b) in net.weights.iter().zip(&net.biases) {
        let [_, i, o] = w.val().dims();
        let wv: Vec<f32> = w.val().into_data().try_to_vec().expect("f32 weights");
        let bv: Vec<f32> = b.val().into_data().try_to_vec().expect("f32 biases");
        for (m, layers) in out.iter_mut().enumerate() {
            layers.push(Dense {
                inputs: i,
                outputs: o,
                w: wv[m * i * o..(m + 1) * i * o].to_vec(),
                b: bv[m * o..(m + 1) * o].to_vec(),
            });
        }
    }
    out
}

/// Mean and standard deviation (population) of the training rows' inputs.
fn standardisation(inputs: &[[f64; 3]], train: &[bool]) -> ([f32; 3], [f32; 3]) {
    let rows: Vec<&[f64; 3]> = inputs
        .iter()
        .zip(train)
        .filter(|(_, t)| **t)
        .map(|(x, _)| x)
        .collect();
    let n = rows.len().max(1) as f64;
    let mean: [f64; 3] = std::array::from_fn(|c| rows.iter().map(|x| x[c]).sum::<f64>() / n);
    let sd: [f64; 3] = std::array::from_fn(|c| {
        let v = rows.iter().map(|x| (x[c] - mean[c]).powi(2)).sum::<f64>() / n;
        if v > 0.0 { v.sqrt() } else { 1.0 }
    });
    (mean.map(|v| v as f32), sd.map(|v| v as f32))
}

/// Standardised inputs `[rows][3]` of one member.
fn standardise(inputs: &[[f64; 3]], mean: &[f32; 3], sd: &[f32; 3]) -> Vec<[f32; 3]> {
    inputs
        .iter()
        .map(|x| std::array::from_fn(|c| (x[c] as f32 - mean[c]) / sd[c]))
        .collect()
}

/// Members per batched model: measured on 2 cores (900 members, release),
/// ~120 per chunk trains fastest — tensors of that size stay in cache, and
/// burn's element-wise and autodiff work, single-threaded per op, runs on
/// every core through the chunks.
const MAX_CHUNK: usize = 128;

/// Trains one network per member (see the module docs) and reports the
/// held-out predictions after every epoch; `progress(epoch)` after each
/// (from the first chunk). Members are split into chunks trained in
/// parallel (rayon); a member's result does not depend on its chunk.
pub fn train(
    config: &MlpConfig,
    inputs: &[[f64; 3]],
    targets: &[[f64; 4]],
    members: &[Member],
    track_training: bool,
    progress: &(dyn Fn(usize) + Sync),
) -> EnsembleOutcome {
    use rayon::prelude::*;
    let threads = rayon::current_num_threads().max(1);
    let chunk = members.len().div_ceil(4 * threads).clamp(16, MAX_CHUNK);
    let parts: Vec<EnsembleOutcome> = members
        .par_chunks(chunk.max(1))
        .enumerate()
        .map(|(k, part)| {
            let report = |epoch: usize| {
                if k == 0 {
                    progress(epoch)
                }
            };
            train_chunk(config, inputs, targets, part, track_training, &report)
        })
        .collect();
    let mut parts = parts.into_iter();
    let mut out = parts.next().unwrap_or(EnsembleOutcome {
        nets: Vec::new(),
        held_out: Vec::new(),
        training_rmse: Vec::new(),
    });
    for p in parts {
        out.nets.extend(p.nets);
        for (a, b) in out.held_out.iter_mut().zip(p.held_out) {
            a.extend(b);
        }
        for (a, b) in out.training_rmse.iter_mut().zip(p.training_rmse) {
            a.extend(b);
        }
    }
    out
}

/// One batched model over `members` (all of them in one burn module).
fn train_chunk(
    config: &MlpConfig,
    inputs: &[[f64; 3]],
    targets: &[[f64; 4]],
    members: &[Member],
    track_training: bool,
    progress: &dyn Fn(usize),
) -> EnsembleOutcome {
    let n = inputs.len();
    let e = members.len();
    let device = Device::flex().autodiff();
    let eval_device = Device::flex();
    let train_mask: Vec<Vec<bool>> = members
        .iter()
        .map(|m| {
            let mut t = vec![true; n];
            for &i in &m.held_out {
                t[i] = false;
            }
            t
        })
        .collect();
    let stats: Vec<([f32; 3], [f32; 3])> = train_mask
        .iter()
        .map(|t| standardisation(inputs, t))
        .collect();
    let x_std: Vec<Vec<[f32; 3]>> = stats
        .iter()
        .map(|(mean, sd)| standardise(inputs, mean, sd))
        .collect();
    let initial = initial_layers(config);
    let mut net = build(&vec![initial; e], &device);
    let mut optim = AdamConfig::new()
        .with_beta_1(0.9)
        .with_beta_2(0.999)
        .with_epsilon(1e-8)
        .init();
    // The shuffle has its own stream, so changing the architecture does not
    // change the batch order.
    let mut shuffle_rng = Xoshiro256PlusPlus::seed_from_u64(config.seed ^ 0x5348_5546_464c_4521);
    let mut order: Vec<usize> = (0..n).collect();

    let held_max = members.iter().map(|m| m.held_out.len()).max().unwrap_or(0);
    let held_inputs: Option<Tensor<3>> = (held_max > 0).then(|| {
        let mut v = Vec::with_capacity(e * held_max * 3);
        for (m, member) in members.iter().enumerate() {
            for k in 0..held_max {
                let row = member.held_out.get(k).copied().unwrap_or(0);
                v.extend(x_std[m][row]);
            }
        }
        Tensor::from_data(TensorData::new(v, [e, held_max, 3]), &eval_device)
    });
    let all_inputs: Option<Tensor<3>> = track_training.then(|| {
        let v: Vec<f32> = x_std.iter().flatten().flatten().copied().collect();
        Tensor::from_data(TensorData::new(v, [e, n, 3]), &eval_device)
    });

    let mut outcome = EnsembleOutcome {
        nets: Vec::new(),
        held_out: Vec::new(),
        training_rmse: Vec::new(),
    };
    for epoch in 0..config.epochs {
        order.shuffle(&mut shuffle_rng);
        for batch in order.chunks(config.batch) {
            let b = batch.len();
            let mut xb = Vec::with_capacity(e * b * 3);
            let mut wb = Vec::with_capacity(e * b);
            for m in 0..e {
                let used = batch.iter().filter(|&&i| train_mask[m][i]).count().max(1);
                for &i in batch {
                    xb.extend(x_std[m][i]);
                    let keep = if train_mask[m][i] { 1.0 } else { 0.0 };
                    wb.push(keep / (4 * used) as f32);
                }
            }
            let yb: Vec<f32> = batch
                .iter()
                .flat_map(|&i| targets[i].map(|v| v as f32))
                .collect();
            let x = Tensor::<3>::from_data(TensorData::new(xb, [e, b, 3]), &device);
            let w = Tensor::<3>::from_data(TensorData::new(wb, [e, b, 1]), &device);
            let y = Tensor::<3>::from_data(TensorData::new(yb, [1, b, 4]), &device);
            let loss = ((net.forward(x) - y).square() * w).sum();
            let grads = GradientsParams::from_grads(loss.backward(), &net);
            net = optim.step(config.learning_rate, net, grads);
        }
        let valid = net.valid();
        if held_inputs.is_none() {
            outcome.held_out.push(vec![Vec::new(); e]);
        }
        if let Some(h) = &held_inputs {
            let out: Vec<f32> = valid
                .forward(h.clone())
                .into_data()
                .try_to_vec()
                .expect("f32");
            outcome.held_out.push(
                members
                    .iter()
                    .enumerate()
                    .map(|(m, member)| {
                        (0..member.held_out.len())
                            .map(|k| {
                                let at = (m * held_max + k) * 4;
                                [out[at], out[at + 1], out[at + 2], out[at + 3]]
                            })
                            .collect()
                    })
                    .collect(),
            );
        }
        if let Some(all) = &all_inputs {
            let out: Vec<f32> = valid
                .forward(all.clone())
                .into_data()
                .try_to_vec()
                .expect("f32");
            outcome.training_rmse.push(
                (0..e)
                    .map(|m| {
                        let mut sum = 0.0;
                        let mut count = 0usize;
                        for i in (0..n).filter(|&i| train_mask[m][i]) {
                            for c in 0..4 {
                                sum += (out[(m * n + i) * 4 + c] as f64 - targets[i][c]).powi(2);
                            }
                            count += 4;
                        }
                        (sum / count.max(1) as f64).sqrt()
                    })
                    .collect(),
            );
        }
        progress(epoch + 1);
    }
    outcome.nets = export(&net, e)
        .into_iter()
        .zip(stats)
        .map(|(layers, (input_mean, input_sd))| NetWeights {
            input_mean,
            input_sd,
            layers,
        })
        .collect();
    outcome
}

/// Predicts with a trained network through burn (the same kernels that
/// trained it, so a reloaded model predicts bit-identically).
pub fn predict(net: &NetWeights, inputs: &[[f64; 3]]) -> Vec<[f32; 4]> {
    if inputs.is_empty() {
        return Vec::new();
    }
    let device = Device::flex();
    let model = build(std::slice::from_ref(&net.layers), &device);
    let x: Vec<f32> = standardise(inputs, &net.input_mean, &net.input_sd)
        .into_iter()
        .flatten()
        .collect();
    let x = Tensor::<3>::from_data(TensorData::new(x, [1, inputs.len(), 3]), &device);
    let out: Vec<f32> = model.forward(x).into_data().try_to_vec().expect("f32");
    out.chunks_exact(4)
        .map(|c| [c[0], c[1], c[2], c[3]])
        .collect()
}
