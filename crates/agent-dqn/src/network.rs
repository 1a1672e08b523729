//! The Q-network: an MLP (ReLU hidden layers, linear output) with an optional dueling head,
//! optionally over an ego-attention encoder, its parameters in one flat buffer, and an
//! explicit backward pass.

use crate::attention::{EgoAttention, Encoder, EncoderActs, EncoderScratch, TensorOf};
use crate::linalg::{View, matmul};
use crate::{Error, Init, MAX_AGENT_BYTES, MAX_HIDDEN_LAYERS, MAX_NETWORK_PARAMS, Result};
use rand::RngExt;
use replay_buffer::Bytes;
use rl_core::Rng;
use serde::{Deserialize, Serialize};
use std::fmt;

/// The shape of a Q-network: what a saved model must match to be loaded.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct NetworkShape {
    /// Length of an observation.
    pub obs_dim: usize,
    /// Number of discrete actions.
    pub n_actions: usize,
    /// Widths of the hidden layers (each stream's, with dueling).
    pub hidden_layers: Vec<usize>,
    /// Separate value and advantage streams.
    pub dueling: bool,
    /// What the towers read: the observation ([`Encoder::Flat`], an MLP) or its
    /// ego-attention encoding. Files saved before encoders existed read as `Flat`.
    #[serde(default)]
    pub encoder: Encoder,
}

impl fmt::Display for NetworkShape {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.obs_dim)?;
        for h in &self.hidden_layers {
            write!(f, "-{h}")?;
        }
        write!(f, "-{}", self.n_actions)?;
        if self.dueling {
            write!(f, " (dueling)")?;
        }
        if let Encoder::EgoAttention(a) = &self.encoder {
            write!(
                f,
                " over ego attention (rows of {}, embeddings {:?}, {} heads)",
                a.features, a.embedding_layers, a.heads
            )?;
        }
        Ok(())
    }
}

impl NetworkShape {
    /// The widths of each tower's layers, from the observation to its outputs: one tower
    /// of `n_actions` outputs, or with `dueling` an advantage tower and a value tower of one.
    fn tower_widths(&self) -> Vec<(&'static str, Vec<usize>)> {
        let widths = |outputs: usize| {
            let mut widths = vec![self.tower_input()];
            widths.extend(&self.hidden_layers);
            widths.push(outputs);
            widths
        };
        if self.dueling {
            vec![("advantage", widths(self.n_actions)), ("value", widths(1))]
        } else {
            vec![("q", widths(self.n_actions))]
        }
    }

    /// The width of what the towers read: the observation, or the encoder's feature size.
    fn tower_input(&self) -> usize {
        match &self.encoder {
            Encoder::Flat => self.obs_dim,
            Encoder::EgoAttention(a) => a.feature_size(),
        }
    }

    /// Number of parameters (weights and biases), without overflow for any widths.
    pub fn num_params(&self) -> u128 {
        let towers = self
            .tower_widths()
            .iter()
            .flat_map(|(_, w)| w.windows(2).map(|l| (l[0] as u128 + 1) * l[1] as u128))
            .fold(0, u128::saturating_add);
        match &self.encoder {
            Encoder::Flat => towers,
            Encoder::EgoAttention(a) => towers.saturating_add(a.num_params()),
        }
    }

    /// About the multiply-adds of one observation through the network: its parameters for
    /// an MLP; with an encoder, the embeddings run once per row of the observation.
    pub(crate) fn work_per_row(&self) -> u128 {
        match &self.encoder {
            Encoder::Flat => self.num_params(),
            Encoder::EgoAttention(a) => {
                let towers = self.num_params().saturating_sub(a.num_params());
                towers.saturating_add(a.work_per_row(self.obs_dim))
            }
        }
    }

    /// An upper estimate of the `f32`s one row of a batch takes in an update: the
    /// sampled observation and next observation, the stacked pair of Double DQN, and
    /// every layer's outputs in the online pass on both, the target pass and the
    /// backward pass.
    pub(crate) fn update_floats_per_row(&self) -> u128 {
        let outputs: u128 = self
            .tower_widths()
            .iter()
            .flat_map(|(_, w)| w[1..].iter().map(|&x| x as u128))
            .fold(0, u128::saturating_add);
        let encoder = match &self.encoder {
            Encoder::Flat => 0,
            Encoder::EgoAttention(a) => a.floats_per_row(self.obs_dim),
        };
        (4 * self.obs_dim as u128 + 8)
            .saturating_add(outputs.saturating_mul(4))
            .saturating_add(encoder.saturating_mul(3))
    }

    /// Refuses a shape with more than [`MAX_HIDDEN_LAYERS`] hidden layers or
    /// [`MAX_NETWORK_PARAMS`] parameters, with the size it would need.
    pub fn check_size(&self) -> Result<()> {
        if let Encoder::EgoAttention(a) = &self.encoder {
            if let Some(problem) = a.problem(self.obs_dim) {
                return Err(Error::Config {
                    field: "encoder",
                    value: format!("{a:?}"),
                    allowed: problem,
                });
            }
            if a.embedding_layers.len() > MAX_HIDDEN_LAYERS {
                return Err(Error::Limit {
                    field: "network shape",
                    need: format!("{} embedding layers", a.embedding_layers.len()),
                    limit: MAX_HIDDEN_LAYERS.to_string(),
                });
            }
        }
        if self.hidden_layers.len() > MAX_HIDDEN_LAYERS {
            return Err(Error::Limit {
                field: "network shape",
                need: format!("{} hidden layers", self.hidden_layers.len()),
                limit: MAX_HIDDEN_LAYERS.to_string(),
            });
        }
        let params = self.num_params();
        if params > MAX_NETWORK_PARAMS {
            return Err(Error::Limit {
                field: "network shape",
                need: format!(
                    "a {self} network would have {params} parameters, {} of f32",
                    replay_buffer::Bytes(params.saturating_mul(4))
                ),
                limit: format!("{MAX_NETWORK_PARAMS} parameters"),
            });
        }
        Ok(())
    }
}

/// One fully connected layer: where its weight and bias live in the parameter buffer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Dense {
    pub(crate) fan_in: usize,
    pub(crate) fan_out: usize,
    /// Offset of the weight, stored `[fan_in, fan_out]` row-major (`x * W`,
    /// the layout the forward product reads fastest).
    pub(crate) weight: usize,
    /// Offset of the bias, `fan_out` floats.
    pub(crate) bias: usize,
}

impl Dense {
    /// The weight's range in the parameters.
    pub(crate) fn weight_range(&self) -> std::ops::Range<usize> {
        self.weight..self.weight + self.fan_in * self.fan_out
    }

    /// `out = input W + b` for `rows` rows (`input` is `[rows, fan_in]`), then the ReLU
    /// where `relu` says.
    pub(crate) fn forward(
        &self,
        params: &[f32],
        input: &[f32],
        rows: usize,
        out: &mut Vec<f32>,
        relu: bool,
    ) {
        out.resize(rows * self.fan_out, 0.0);
        let bias = &params[self.bias..self.bias + self.fan_out];
        for row in out.chunks_exact_mut(self.fan_out) {
            row.copy_from_slice(bias);
        }
        matmul(
            out,
            true,
            View::row_major(input, rows, self.fan_in),
            View::row_major(&params[self.weight_range()], self.fan_in, self.fan_out),
        );
        if relu {
            for v in out.iter_mut() {
                *v = v.max(0.0);
            }
        }
    }

    /// The gradients of the weight (`input^T g`) and the bias (the column sums of `g`)
    /// from `g`, dLoss/d the layer's output before any activation, written into `grads`.
    pub(crate) fn param_grads(&self, input: &[f32], g: &[f32], rows: usize, grads: &mut [f32]) {
        matmul(
            &mut grads[self.weight_range()],
            false,
            View::row_major(input, rows, self.fan_in).t(),
            View::row_major(g, rows, self.fan_out),
        );
        let db = &mut grads[self.bias..self.bias + self.fan_out];
        db.fill(0.0);
        for row in g.chunks_exact(self.fan_out) {
            for (d, v) in db.iter_mut().zip(row) {
                *d += v;
            }
        }
    }

    /// dLoss/d the layer's input, `g W^T`, into `d_input[..rows * fan_in]` (added to
    /// what is there with `accumulate`).
    pub(crate) fn input_grad(
        &self,
        params: &[f32],
        g: &[f32],
        rows: usize,
        d_input: &mut [f32],
        accumulate: bool,
    ) {
        matmul(
            &mut d_input[..rows * self.fan_in],
            accumulate,
            View::row_major(g, rows, self.fan_out),
            View::row_major(&params[self.weight_range()], self.fan_in, self.fan_out).t(),
        );
    }
}

/// A stack of layers from the observation to an output: hidden layers with ReLU, then linear.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Tower {
    /// Tensor-name prefix in saved files (`q`, `advantage` or `value`).
    pub(crate) name: &'static str,
    pub(crate) layers: Vec<Dense>,
}

/// An MLP Q-network with its parameters in one contiguous `f32` buffer.
///
/// Without `dueling` there is one tower `obs -> hidden... -> n_actions`.
/// With `dueling`, as Stable-Baselines 2's `FeedForwardPolicy` builds it for
/// DQN, the observation feeds two towers with the same hidden widths: the
/// advantage stream ends in `n_actions` outputs, the value stream in one, and
/// `Q = V + A - mean(A)`. There is no shared trunk for MLP features.
#[derive(Debug, Clone, PartialEq)]
pub struct QNetwork {
    shape: NetworkShape,
    encoder: Option<Box<EgoAttention>>,
    towers: Vec<Tower>,
    params: Vec<f32>,
}

/// Reusable buffers of one forward pass: every layer's output for every row.
#[derive(Debug, Clone, Default)]
pub(crate) struct Activations {
    pub(crate) rows: usize,
    /// `outputs[tower][layer]`: `[rows, fan_out]`, after ReLU for hidden layers.
    pub(crate) outputs: Vec<Vec<Vec<f32>>>,
    /// Q-values, `[rows, n_actions]`.
    pub(crate) q: Vec<f32>,
    /// The encoder's pass, when there is one.
    encoder: EncoderActs,
}

/// Reusable buffers of one backward pass.
#[derive(Debug, Clone, Default)]
pub(crate) struct BackwardScratch {
    upstream: Vec<f32>,
    downstream: Vec<f32>,
    tower_grad: Vec<f32>,
    /// dLoss/d the encoding, summed over the towers.
    d_encoded: Vec<f32>,
    encoder: EncoderScratch,
}

impl QNetwork {
    /// A freshly initialised network of `shape`.
    pub fn new(shape: NetworkShape, init: Init, rng: &mut Rng) -> Result<Self> {
        if shape.obs_dim == 0 || shape.n_actions == 0 {
            return Err(Error::Config {
                field: "network shape",
                value: shape.to_string(),
                allowed: "obs_dim >= 1 and n_actions >= 1".into(),
            });
        }
        shape.check_size()?;
        crate::Kernel::active()?;
        let mut offset = 0;
        let encoder = match &shape.encoder {
            Encoder::Flat => None,
            Encoder::EgoAttention(a) => Some(Box::new(EgoAttention::layout(
                a,
                shape.obs_dim,
                &mut offset,
            ))),
        };
        let mut tower = |name: &'static str, widths: &[usize]| {
            let layers = widths
                .windows(2)
                .map(|w| {
                    let layer = Dense {
                        fan_in: w[0],
                        fan_out: w[1],
                        weight: offset,
                        bias: offset + w[0] * w[1],
                    };
                    offset += w[0] * w[1] + w[1];
                    layer
                })
                .collect();
            Tower { name, layers }
        };
        let towers = shape
            .tower_widths()
            .iter()
            .map(|(name, widths)| tower(name, widths))
            .collect::<Vec<_>>();
        let mut params = vec![0.0; offset];
        // The encoder's tensors in the order of its names, then the towers' layers.
        let mut blocks: Vec<(usize, usize, usize, Option<usize>)> = Vec::new();
        if let Some(enc) = &encoder {
            for (_, of) in enc.tensor_names() {
                match of {
                    TensorOf::Weight(l) => {
                        blocks.push((l.fan_in, l.fan_out, l.weight, Some(l.bias)))
                    }
                    TensorOf::Projection(p) => blocks.push((p.size, p.size, p.weight, None)),
                    TensorOf::Bias(_) => {}
                }
            }
        }
        for layer in towers.iter().flat_map(|t| &t.layers) {
            blocks.push((layer.fan_in, layer.fan_out, layer.weight, Some(layer.bias)));
        }
        for (fan_in, fan_out, weight, bias) in blocks {
            let (w_bound, b_bound) = match init {
                Init::TorchDefault => (1.0 / (fan_in as f32).sqrt(), 1.0 / (fan_in as f32).sqrt()),
                Init::GlorotUniform => ((6.0 / (fan_in as f32 + fan_out as f32)).sqrt(), 0.0),
            };
            for p in &mut params[weight..weight + fan_in * fan_out] {
                *p = rng.random_range(-w_bound..=w_bound);
            }
            if let Some(bias) = bias
                && b_bound > 0.0
            {
                for p in &mut params[bias..bias + fan_out] {
                    *p = rng.random_range(-b_bound..=b_bound);
                }
            }
        }
        Ok(QNetwork {
            shape,
            encoder,
            towers,
            params,
        })
    }

    /// The network's shape.
    pub fn shape(&self) -> &NetworkShape {
        &self.shape
    }

    /// Number of scalar parameters.
    pub fn num_params(&self) -> usize {
        self.params.len()
    }

    /// All parameters, flat.
    pub fn params(&self) -> &[f32] {
        &self.params
    }

    pub(crate) fn params_mut(&mut self) -> &mut [f32] {
        &mut self.params
    }

    /// Every weight and bias as `(name, shape, ranges)`: weights are reported in
    /// PyTorch's `[out, in]` layout (`q.0.weight`, `q.0.bias`, ...), the encoder's first
    /// under rl-agents' names (`ego_embedding.layers.0.weight`, ...).
    pub(crate) fn tensor_specs(&self) -> Vec<TensorSpec> {
        let mut specs = Vec::new();
        if let Some(enc) = &self.encoder {
            specs.extend(
                enc.tensor_names()
                    .into_iter()
                    .map(|(name, of)| TensorSpec { name, of }),
            );
        }
        for tower in &self.towers {
            for (i, layer) in tower.layers.iter().enumerate() {
                specs.push(TensorSpec {
                    name: format!("{}.{i}.weight", tower.name),
                    of: TensorOf::Weight(*layer),
                });
                specs.push(TensorSpec {
                    name: format!("{}.{i}.bias", tower.name),
                    of: TensorOf::Bias(*layer),
                });
            }
        }
        specs
    }

    /// The range of every weight and bias in the parameter buffer, in the order of
    /// [`QNetwork::tensor_specs`], without naming them.
    pub(crate) fn tensor_ranges(&self) -> impl Iterator<Item = std::ops::Range<usize>> + '_ {
        let encoder = self.encoder.iter().flat_map(|enc| enc.tensor_ranges());
        let towers = self.towers.iter().flat_map(|t| &t.layers).flat_map(|l| {
            [
                l.weight..l.weight + l.fan_in * l.fan_out,
                l.bias..l.bias + l.fan_out,
            ]
        });
        encoder.chain(towers)
    }

    /// Q-values of one observation.
    pub fn q_values(&self, obs: &[f32]) -> Result<Vec<f32>> {
        self.check_obs(obs)?;
        let mut acts = Activations::default();
        self.forward(obs, 1, &mut acts);
        Ok(acts.q)
    }

    /// The weights the ego's query gives each row of one observation, `[heads, rows]` row
    /// after row (each head's sum to 1; an absent row's is 0), or `None` for a network
    /// without an ego-attention encoder.
    pub fn attention_weights(&self, obs: &[f32]) -> Result<Option<Vec<f32>>> {
        self.check_obs(obs)?;
        if self.encoder.is_none() {
            return Ok(None);
        }
        let mut acts = Activations::default();
        self.forward(obs, 1, &mut acts);
        Ok(Some(acts.encoder.weights))
    }

    /// Checks that a batch of `rows` observations fits [`MAX_AGENT_BYTES`] through the
    /// network: a copy of the observations, every layer's output, the Q-values and the
    /// actions, `f32`s and `usize`s. A caller checks it before copying observations in.
    pub fn check_batch(&self, rows: usize) -> Result<()> {
        let outputs: usize = self
            .towers
            .iter()
            .flat_map(|t| &t.layers)
            .map(|l| l.fan_out)
            .sum();
        let encoder = match &self.shape.encoder {
            Encoder::Flat => 0,
            Encoder::EgoAttention(a) => a.floats_per_row(self.shape.obs_dim),
        };
        let per_row =
            4 * ((self.shape.obs_dim + outputs + self.shape.n_actions) as u128 + encoder) + 8;
        let need = Bytes((rows as u128).saturating_mul(per_row));
        if need > MAX_AGENT_BYTES {
            return Err(Error::Limit {
                field: "batch",
                need: format!("{rows} observations would need {need} through the network"),
                limit: MAX_AGENT_BYTES.to_string(),
            });
        }
        Ok(())
    }

    /// Q-values of `rows` observations stored row after row, `[rows, n_actions]`; a batch
    /// over [`QNetwork::check_batch`]'s budget is refused.
    pub fn q_values_batch(&self, obs: &[f32], rows: usize) -> Result<Vec<f32>> {
        self.check_batch(rows)?;
        if obs.len() != rows * self.shape.obs_dim {
            return Err(Error::ObsLength {
                expected: rows * self.shape.obs_dim,
                got: obs.len(),
            });
        }
        let mut acts = Activations::default();
        self.forward(obs, rows, &mut acts);
        Ok(acts.q)
    }

    /// The greedy action of one observation (the first of tied maxima).
    pub fn greedy(&self, obs: &[f32]) -> Result<usize> {
        Ok(argmax(&self.q_values(obs)?))
    }

    /// The greedy action of each of `rows` observations stored row after row (the first
    /// of tied maxima).
    pub fn greedy_batch(&self, obs: &[f32], rows: usize) -> Result<Vec<usize>> {
        let q = self.q_values_batch(obs, rows)?;
        Ok(q.chunks_exact(self.shape.n_actions).map(argmax).collect())
    }

    pub(crate) fn check_obs(&self, obs: &[f32]) -> Result<()> {
        if obs.len() == self.shape.obs_dim {
            Ok(())
        } else {
            Err(Error::ObsLength {
                expected: self.shape.obs_dim,
                got: obs.len(),
            })
        }
    }

    /// Forward pass of `rows` observations (`x` is `[rows, obs_dim]`), keeping every layer's output.
    pub(crate) fn forward(&self, x: &[f32], rows: usize, acts: &mut Activations) {
        acts.rows = rows;
        acts.outputs.resize_with(self.towers.len(), Vec::new);
        let x: &[f32] = match &self.encoder {
            None => x,
            Some(enc) => {
                enc.forward(&self.params, x, rows, &mut acts.encoder);
                &acts.encoder.encoded
            }
        };
        for (tower, outputs) in self.towers.iter().zip(&mut acts.outputs) {
            outputs.resize_with(tower.layers.len(), Vec::new);
            let last = tower.layers.len() - 1;
            for (l, layer) in tower.layers.iter().enumerate() {
                let (done, rest) = outputs.split_at_mut(l);
                let input: &[f32] = if l == 0 { x } else { &done[l - 1] };
                layer.forward(&self.params, input, rows, &mut rest[0], l < last);
            }
        }
        let n = self.shape.n_actions;
        acts.q.resize(rows * n, 0.0);
        let q_out = acts.outputs[0].last().expect("a tower has an output layer");
        if self.shape.dueling {
            let v_out = acts.outputs[1].last().expect("a tower has an output layer");
            for r in 0..rows {
                let adv = &q_out[r * n..(r + 1) * n];
                let mean = adv.iter().sum::<f32>() / n as f32;
                for (q, a) in acts.q[r * n..(r + 1) * n].iter_mut().zip(adv) {
                    *q = v_out[r] + a - mean;
                }
            }
        } else {
            acts.q.copy_from_slice(&q_out[..rows * n]);
        }
    }

    /// Gradient of the loss with respect to every parameter, written into `grads`.
    ///
    /// `x` and `acts` are the input and the forward pass of at least `rows`
    /// rows; only the first `rows` take part. `dq` is dLoss/dQ, `[rows, n_actions]`.
    pub(crate) fn backward(
        &self,
        x: &[f32],
        rows: usize,
        acts: &Activations,
        dq: &[f32],
        grads: &mut [f32],
        scratch: &mut BackwardScratch,
    ) {
        let n = self.shape.n_actions;
        let (x, mut d_input) = match &self.encoder {
            None => (x, None),
            Some(_) => {
                let mut d = std::mem::take(&mut scratch.d_encoded);
                d.clear();
                d.resize(rows * self.shape.tower_input(), 0.0);
                (&acts.encoder.encoded[..], Some(d))
            }
        };
        if self.shape.dueling {
            // dQ_j/dA_k = [j == k] - 1/n and dQ_j/dV = 1.
            scratch.tower_grad.clear();
            for r in 0..rows {
                let g = &dq[r * n..(r + 1) * n];
                let mean = g.iter().sum::<f32>() / n as f32;
                scratch.tower_grad.extend(g.iter().map(|v| v - mean));
            }
            let advantage_grad = std::mem::take(&mut scratch.tower_grad);
            self.backward_tower(
                0,
                x,
                rows,
                acts,
                &advantage_grad,
                grads,
                scratch,
                d_input.as_mut(),
            );
            let mut value_grad = advantage_grad;
            value_grad.clear();
            value_grad.extend((0..rows).map(|r| dq[r * n..(r + 1) * n].iter().sum::<f32>()));
            self.backward_tower(
                1,
                x,
                rows,
                acts,
                &value_grad,
                grads,
                scratch,
                d_input.as_mut(),
            );
            scratch.tower_grad = value_grad;
        } else {
            self.backward_tower(
                0,
                x,
                rows,
                acts,
                &dq[..rows * n],
                grads,
                scratch,
                d_input.as_mut(),
            );
        }
        if let (Some(enc), Some(d)) = (&self.encoder, d_input) {
            enc.backward(
                &self.params,
                rows,
                &acts.encoder,
                &d,
                grads,
                &mut scratch.encoder,
            );
            scratch.d_encoded = d;
        }
    }

    /// The gradients of tower `t`'s parameters from `d_out`; with `d_input`, dLoss/d its
    /// input is added there too.
    #[allow(clippy::too_many_arguments)]
    fn backward_tower(
        &self,
        t: usize,
        x: &[f32],
        rows: usize,
        acts: &Activations,
        d_out: &[f32],
        grads: &mut [f32],
        scratch: &mut BackwardScratch,
        d_input: Option<&mut Vec<f32>>,
    ) {
        let tower = &self.towers[t];
        let outputs = &acts.outputs[t];
        scratch.upstream.clear();
        scratch.upstream.extend_from_slice(d_out);
        for (l, layer) in tower.layers.iter().enumerate().rev() {
            let input: &[f32] = if l == 0 { x } else { &outputs[l - 1] };
            let g = &scratch.upstream[..rows * layer.fan_out];
            layer.param_grads(input, g, rows, grads);
            if l > 0 {
                // d input = g W^T, then through the ReLU of the layer below.
                scratch.downstream.resize(rows * layer.fan_in, 0.0);
                layer.input_grad(&self.params, g, rows, &mut scratch.downstream, false);
                for (d, &a) in scratch
                    .downstream
                    .iter_mut()
                    .zip(&input[..rows * layer.fan_in])
                {
                    if a <= 0.0 {
                        *d = 0.0;
                    }
                }
                std::mem::swap(&mut scratch.upstream, &mut scratch.downstream);
            } else if let Some(d_input) = d_input {
                // The encoding has no activation of its own: g W^T as it is.
                layer.input_grad(&self.params, g, rows, d_input, true);
                return;
            }
        }
    }

    /// Copies `other`'s parameters (`tau = 1`) or moves towards them:
    /// `self = tau * other + (1 - tau) * self`.
    pub(crate) fn blend_from(&mut self, other: &QNetwork, tau: f32) {
        if tau >= 1.0 {
            self.params.copy_from_slice(&other.params);
        } else {
            for (p, &o) in self.params.iter_mut().zip(&other.params) {
                *p += tau * (o - *p);
            }
        }
    }
}

/// Where one saved tensor comes from.
#[derive(Debug, Clone)]
pub(crate) struct TensorSpec {
    pub(crate) name: String,
    pub(crate) of: TensorOf,
}

impl TensorSpec {
    /// The tensor's shape in files: `[out, in]` for a weight, `[out]` for a bias.
    pub(crate) fn file_shape(&self) -> Vec<usize> {
        match self.of {
            TensorOf::Weight(l) => vec![l.fan_out, l.fan_in],
            TensorOf::Bias(l) => vec![l.fan_out],
            TensorOf::Projection(p) => vec![p.size, p.size],
        }
    }

    /// Where the tensor is in the parameter buffer, as `(offset, fan_in, fan_out)`; a bias
    /// is one row.
    fn place(&self) -> (usize, usize, usize) {
        match self.of {
            TensorOf::Weight(l) => (l.weight, l.fan_in, l.fan_out),
            TensorOf::Bias(l) => (l.bias, 1, l.fan_out),
            TensorOf::Projection(p) => (p.weight, p.size, p.size),
        }
    }

    /// The tensor's range in the parameter buffer.
    #[cfg(test)]
    pub(crate) fn range(&self) -> std::ops::Range<usize> {
        let (at, fan_in, fan_out) = self.place();
        at..at + fan_in * fan_out
    }

    /// The tensor's values in file layout (a weight `[in, out]` in the buffer is `[out, in]`
    /// in files).
    pub(crate) fn read(&self, params: &[f32]) -> Vec<f32> {
        let (at, fan_in, fan_out) = self.place();
        let w = &params[at..at + fan_in * fan_out];
        let mut out = Vec::with_capacity(fan_in * fan_out);
        for o in 0..fan_out {
            out.extend((0..fan_in).map(|i| w[i * fan_out + o]));
        }
        out
    }

    /// Writes values in file layout into the parameter buffer.
    pub(crate) fn write(&self, values: &[f32], params: &mut [f32]) {
        let (at, fan_in, fan_out) = self.place();
        for o in 0..fan_out {
            for i in 0..fan_in {
                params[at + i * fan_out + o] = values[o * fan_in + i];
            }
        }
    }
}

/// Index of the largest value, the first of ties (as `numpy.argmax`).
pub(crate) fn argmax(values: &[f32]) -> usize {
    let mut best = 0;
    for (i, &v) in values.iter().enumerate() {
        if v > values[best] {
            best = i;
        }
    }
    best
}

impl QNetwork {
    /// The vector-Jacobian product: the gradient of `sum(dq * Q(obs))` with
    /// respect to every parameter, named and laid out as [`QNetwork::to_tensors`].
    ///
    /// `obs` is `[rows, obs_dim]` and `dq` is `[rows, n_actions]`. This is the
    /// backward pass an update runs, exposed for checking it against autograd.
    pub fn gradient_tensors(
        &self,
        obs: &[f32],
        rows: usize,
        dq: &[f32],
    ) -> Result<Vec<crate::NamedTensor>> {
        if obs.len() != rows * self.shape.obs_dim {
            return Err(Error::ObsLength {
                expected: rows * self.shape.obs_dim,
                got: obs.len(),
            });
        }
        if dq.len() != rows * self.shape.n_actions {
            return Err(Error::ObsLength {
                expected: rows * self.shape.n_actions,
                got: dq.len(),
            });
        }
        let mut acts = Activations::default();
        self.forward(obs, rows, &mut acts);
        let mut grads = vec![0.0; self.params.len()];
        self.backward(
            obs,
            rows,
            &acts,
            dq,
            &mut grads,
            &mut BackwardScratch::default(),
        );
        Ok(self
            .tensor_specs()
            .into_iter()
            .map(|spec| crate::NamedTensor {
                shape: spec.file_shape(),
                values: spec.read(&grads),
                name: spec.name,
            })
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::EgoAttentionShape;

    #[test]
    fn the_tensor_ranges_are_the_named_tensors_and_cover_every_parameter() {
        for encoder in [
            Encoder::Flat,
            Encoder::EgoAttention(EgoAttentionShape {
                features: 3,
                embedding_layers: vec![5, 4],
                heads: 2,
                presence_feature: 1,
            }),
        ] {
            for dueling in [false, true] {
                let shape = NetworkShape {
                    obs_dim: 12,
                    n_actions: 3,
                    hidden_layers: vec![6, 5],
                    dueling,
                    encoder: encoder.clone(),
                };
                let net = QNetwork::new(shape, Init::TorchDefault, &mut rl_core::rng_from_seed(0))
                    .unwrap();
                let named: Vec<_> = net.tensor_specs().iter().map(TensorSpec::range).collect();
                let ranges: Vec<_> = net.tensor_ranges().collect();
                assert_eq!(ranges, named);
                let mut covered = vec![0u8; net.num_params()];
                for r in ranges {
                    for c in &mut covered[r] {
                        *c += 1;
                    }
                }
                assert!(covered.iter().all(|&c| c == 1), "{encoder:?}");
            }
        }
    }

    #[test]
    fn a_batch_past_the_agent_budget_is_refused_before_the_forward_pass() {
        let shape = NetworkShape {
            obs_dim: 25,
            n_actions: 5,
            hidden_layers: vec![256, 256],
            dueling: false,
            encoder: Default::default(),
        };
        let net = QNetwork::new(shape, Init::TorchDefault, &mut rl_core::rng_from_seed(0)).unwrap();
        // A row: 25 inputs, the layers' 256 + 256 + 5 outputs and the 5 Q-values (f32),
        // and an action (8 bytes).
        let per_row = 4 * (25 + 256 + 256 + 5 + 5) + 8;
        net.check_batch(MAX_AGENT_BYTES.0 as usize / per_row)
            .unwrap();
        let e = net
            .check_batch(MAX_AGENT_BYTES.0 as usize / per_row + 1)
            .unwrap_err();
        assert!(
            e.to_string()
                .starts_with("batch: 488954 observations would need"),
            "{e}"
        );
        // Refused before the observations' length is even looked at.
        assert!(matches!(
            net.q_values_batch(&[], 1 << 40),
            Err(Error::Limit { field: "batch", .. })
        ));
        assert_eq!(net.greedy_batch(&[0.0; 50], 2).unwrap().len(), 2);
    }
}
