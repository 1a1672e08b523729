//! The ego-attention encoder: the observation read as a set of vehicles, the ego's query attending to all of them.
//!
//! The architecture of Leurent and Mercat (2019, "Social Attention for Autonomous
//! Decision-Making in Dense Traffic") as rl-agents builds it (`EgoAttentionNetwork` and
//! `EgoAttention` in `rl_agents/agents/common/models.py`):
//!
//! 1. The observation is `entities` rows of `features`, the ego first (highway-env's
//!    Kinematics). The ego's row goes through its own embedding MLP, every other row
//!    through a shared one (ReLU after every layer, the last width being the feature size
//!    `E`).
//! 2. Keys and values are linear maps (no bias) of every embedding, the ego's included;
//!    the query is one of the ego's. Each of `heads` heads takes `E / heads` of them.
//! 3. Per head, the scores are `q . k / sqrt(E / heads)`; a row whose presence feature is
//!    below 0.5 (the ego's own included) gets the score -1e9 instead; the softmax of the
//!    scores weighs the values.
//! 4. The heads side by side go through a last linear map (no bias), averaged with the
//!    ego's embedding: `(combine(att) + ego) / 2`, the `E` features the Q-network's towers
//!    read.
//!
//! The products run on this crate's kernels; the rest (the dot products of a head, the
//! softmax, its exponential) is scalar code in a fixed order, with an exponential of its
//! own ([`exp`]) rather than the platform's, so the bits are the same on every CPU.

use crate::linalg::{View, matmul};
use crate::network::Dense;
use serde::{Deserialize, Serialize};

/// The score of a masked entity, as rl-agents' `masked_fill(mask, -1e9)`.
const MASKED_SCORE: f32 = -1e9;

/// What the Q-network's towers read: the observation itself, or its ego-attention encoding.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Encoder {
    /// The observation, flat, as the towers' input (an MLP).
    #[default]
    Flat,
    /// The ego-attention encoder over rows of the observation.
    EgoAttention(EgoAttentionShape),
}

/// The shape of an ego-attention encoder.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct EgoAttentionShape {
    /// Features of one entity (one row of the observation); the observation's length is a
    /// multiple of it, and the first row is the ego's.
    pub features: usize,
    /// Widths of the two embedding MLPs (ReLU after every layer); the last one is the
    /// attention's feature size.
    pub embedding_layers: Vec<usize>,
    /// Attention heads; the feature size is a multiple of it.
    pub heads: usize,
    /// The column of the presence feature: a row whose value there is below 0.5 is masked.
    pub presence_feature: usize,
}

impl EgoAttentionShape {
    /// rl-agents' ego-attention DQN on highway-env
    /// (`scripts/configs/HighwayEnv/agents/DQNAgent/ego_attention.json`): embeddings
    /// [64, 64] for the ego and for the others, 2 heads of 32 features, the presence
    /// feature first; its decoder, `output_layer` [64, 64], is the towers'
    /// `hidden_layers`.
    pub fn rl_agents(features: usize) -> Self {
        EgoAttentionShape {
            features,
            embedding_layers: vec![64, 64],
            heads: 2,
            presence_feature: 0,
        }
    }

    /// The attention's feature size: the last embedding width.
    pub fn feature_size(&self) -> usize {
        self.embedding_layers.last().copied().unwrap_or(0)
    }

    /// Why this encoder cannot read observations of `obs_dim` floats, if it cannot: what
    /// would be allowed, in words.
    pub(crate) fn problem(&self, obs_dim: usize) -> Option<String> {
        let e = self.feature_size();
        if self.features == 0 || !obs_dim.is_multiple_of(self.features) {
            return Some(format!(
                "a number of features that divides the observation's length {obs_dim} (rows \
                 of features, the ego's first), not {}",
                self.features
            ));
        }
        if self.presence_feature >= self.features {
            return Some(format!(
                "a presence_feature below the {} features, not {}",
                self.features, self.presence_feature
            ));
        }
        if self.embedding_layers.is_empty() || self.embedding_layers.contains(&0) {
            return Some(format!(
                "embedding_layers of one or more widths >= 1, not {:?}",
                self.embedding_layers
            ));
        }
        if self.heads == 0 || !e.is_multiple_of(self.heads) {
            return Some(format!(
                "a number of heads that divides the feature size {e} (the last embedding \
                 width), not {}",
                self.heads
            ));
        }
        None
    }

    /// Rows of an observation of `obs_dim` floats.
    pub fn entities(&self, obs_dim: usize) -> usize {
        obs_dim / self.features.max(1)
    }

    /// Widths of the embedding MLPs, input first.
    fn embedding_widths(&self) -> Vec<usize> {
        let mut w = vec![self.features];
        w.extend(&self.embedding_layers);
        w
    }

    /// Parameters of one embedding MLP (weights and biases), without overflow.
    fn embedding_params(&self) -> u128 {
        self.embedding_widths()
            .windows(2)
            .map(|l| (l[0] as u128 + 1) * l[1] as u128)
            .fold(0, u128::saturating_add)
    }

    /// Parameters of the encoder: two embedding MLPs and four `E x E` maps.
    pub(crate) fn num_params(&self) -> u128 {
        let e = self.feature_size() as u128;
        self.embedding_params()
            .saturating_mul(2)
            .saturating_add(e.saturating_mul(e).saturating_mul(4))
    }

    /// About the multiply-adds of one observation through the encoder: each embedding MLP
    /// once per row, the keys and values of every row, the query, the heads, the combine.
    pub(crate) fn work_per_row(&self, obs_dim: usize) -> u128 {
        let n = self.entities(obs_dim) as u128;
        let e = self.feature_size() as u128;
        n.saturating_mul(self.embedding_params())
            .saturating_add((2 * n + 2).saturating_mul(e.saturating_mul(e)))
            .saturating_add((2 * n).saturating_mul(e))
    }

    /// An upper estimate of the `f32`s one observation keeps through a forward and a
    /// backward pass of the encoder.
    pub(crate) fn floats_per_row(&self, obs_dim: usize) -> u128 {
        let n = self.entities(obs_dim) as u128;
        let widths: u128 = self.embedding_layers.iter().map(|&w| w as u128).sum();
        let e = self.feature_size() as u128;
        let h = self.heads as u128;
        (2 * obs_dim as u128)
            .saturating_add(n.saturating_mul(widths).saturating_mul(2))
            .saturating_add(n.saturating_mul(e).saturating_mul(8))
            .saturating_add(n.saturating_mul(h).saturating_mul(2))
            .saturating_add(e.saturating_mul(8))
    }
}

/// An `E x E` linear map without bias, stored `[in, out]` row-major at `weight`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Projection {
    pub(crate) size: usize,
    pub(crate) weight: usize,
}

impl Projection {
    pub(crate) fn range(&self) -> std::ops::Range<usize> {
        self.weight..self.weight + self.size * self.size
    }
}

/// Where an ego-attention encoder's parameters live in the network's buffer.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct EgoAttention {
    pub(crate) shape: EgoAttentionShape,
    /// Rows of the observation.
    pub(crate) entities: usize,
    pub(crate) ego: Vec<Dense>,
    pub(crate) others: Vec<Dense>,
    pub(crate) query: Projection,
    pub(crate) key: Projection,
    pub(crate) value: Projection,
    pub(crate) combine: Projection,
}

/// The encoder's intermediate values of one forward pass, kept for the backward pass.
#[derive(Debug, Clone, Default)]
pub(crate) struct EncoderActs {
    /// The ego's rows, `[rows, features]`, and the others', `[rows * (n - 1), features]`.
    ego_in: Vec<f32>,
    others_in: Vec<f32>,
    /// Each embedding layer's output after ReLU.
    ego_layers: Vec<Vec<f32>>,
    others_layers: Vec<Vec<f32>>,
    /// Every embedding, the ego's first in each observation, `[rows * n, E]`.
    all: Vec<f32>,
    query: Vec<f32>,
    key: Vec<f32>,
    value: Vec<f32>,
    /// Which rows are masked, `[rows * n]`.
    masked: Vec<bool>,
    /// The attention weights, `[rows, heads, n]`.
    pub(crate) weights: Vec<f32>,
    /// The heads side by side, `[rows, E]`.
    heads: Vec<f32>,
    /// What the towers read, `[rows, E]`.
    pub(crate) encoded: Vec<f32>,
}

/// Reusable buffers of the encoder's backward pass.
#[derive(Debug, Clone, Default)]
pub(crate) struct EncoderScratch {
    d_ego: Vec<f32>,
    d_others: Vec<f32>,
    d_combined: Vec<f32>,
    d_heads: Vec<f32>,
    d_query: Vec<f32>,
    d_key: Vec<f32>,
    d_value: Vec<f32>,
    d_all: Vec<f32>,
    d_score: Vec<f32>,
    upstream: Vec<f32>,
    downstream: Vec<f32>,
}

/// `e^x` in `f32`, from `f64` arithmetic in a fixed order (no fused operations, no
/// platform library): `x = k ln 2 + r` with `|r| <= ln 2 / 2`, `e^r` by its Taylor
/// polynomial to degree 11 (error below 1e-13, far under an `f32`'s half ulp of 3e-8
/// except for results within that of a rounding boundary), times `2^k` built from its
/// bits. Below about -103.3 (a subnormal `f32` or less) it returns 0, above 88.7 infinity.
pub(crate) fn exp(x: f32) -> f32 {
    if x.is_nan() {
        return x;
    }
    if x > 88.8 {
        return f32::INFINITY;
    }
    if x < -103.3 {
        return 0.0;
    }
    let x = f64::from(x);
    let k = (x * std::f64::consts::LOG2_E).round();
    // ln 2 split so that k * LN2_HI is exact for |k| < 2^11.
    const LN2_HI: f64 = 0.693_147_180_369_123_8;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    let mut p = 1.0 / 39_916_800.0;
    for d in [
        1.0 / 3_628_800.0,
        1.0 / 362_880.0,
        1.0 / 40_320.0,
        1.0 / 5_040.0,
        1.0 / 720.0,
        1.0 / 120.0,
        1.0 / 24.0,
        1.0 / 6.0,
        0.5,
        1.0,
        1.0,
    ] {
        p = p * r + d;
    }
    // 2^k for k in [-150, 128], through two factors so that neither leaves f64's range.
    let k = k as i64;
    let (k1, k2) = (k / 2, k - k / 2);
    let scale = |k: i64| f64::from_bits(((k + 1023) as u64) << 52);
    (p * scale(k1) * scale(k2)) as f32
}

impl EgoAttention {
    /// The layout of `shape` over observations of `obs_dim` floats, its parameters from
    /// `*offset` on (advanced past them). The shape has been checked.
    pub(crate) fn layout(shape: &EgoAttentionShape, obs_dim: usize, offset: &mut usize) -> Self {
        let mut mlp = || -> Vec<Dense> {
            shape
                .embedding_widths()
                .windows(2)
                .map(|w| {
                    let layer = Dense {
                        fan_in: w[0],
                        fan_out: w[1],
                        weight: *offset,
                        bias: *offset + w[0] * w[1],
                    };
                    *offset += w[0] * w[1] + w[1];
                    layer
                })
                .collect()
        };
        let ego = mlp();
        let others = mlp();
        let e = shape.feature_size();
        let mut projection = || {
            let p = Projection {
                size: e,
                weight: *offset,
            };
            *offset += e * e;
            p
        };
        EgoAttention {
            shape: shape.clone(),
            entities: shape.entities(obs_dim),
            ego,
            others,
            // rl-agents' order of definition: value, key, query, combine.
            value: projection(),
            key: projection(),
            query: projection(),
            combine: projection(),
        }
    }

    /// The tensors' names as rl-agents' `state_dict` gives them.
    pub(crate) fn tensor_names(&self) -> Vec<(String, TensorOf)> {
        let mut names = Vec::new();
        for (prefix, layers) in [
            ("ego_embedding", &self.ego),
            ("others_embedding", &self.others),
        ] {
            for (i, layer) in layers.iter().enumerate() {
                names.push((
                    format!("{prefix}.layers.{i}.weight"),
                    TensorOf::Weight(*layer),
                ));
                names.push((format!("{prefix}.layers.{i}.bias"), TensorOf::Bias(*layer)));
            }
        }
        for (name, p) in [
            ("value_all", self.value),
            ("key_all", self.key),
            ("query_ego", self.query),
            ("attention_combine", self.combine),
        ] {
            names.push((
                format!("attention_layer.{name}.weight"),
                TensorOf::Projection(p),
            ));
        }
        names
    }

    /// The range of each tensor in the parameter buffer, in the order of its names.
    pub(crate) fn tensor_ranges(&self) -> impl Iterator<Item = std::ops::Range<usize>> + '_ {
        let layers = self.ego.iter().chain(&self.others).flat_map(|l| {
            [
                l.weight..l.weight + l.fan_in * l.fan_out,
                l.bias..l.bias + l.fan_out,
            ]
        });
        let maps = [self.value, self.key, self.query, self.combine].map(|p| p.range());
        layers.chain(maps)
    }

    fn feature_size(&self) -> usize {
        self.query.size
    }

    /// Forward pass of `rows` observations `x` (`[rows, entities * features]`).
    pub(crate) fn forward(&self, params: &[f32], x: &[f32], rows: usize, acts: &mut EncoderActs) {
        let (n, f, e) = (self.entities, self.shape.features, self.feature_size());
        let heads = self.shape.heads;
        let d = e / heads;
        acts.ego_in.clear();
        acts.others_in.clear();
        acts.masked.clear();
        for obs in x[..rows * n * f].chunks_exact(n * f) {
            acts.ego_in.extend_from_slice(&obs[..f]);
            acts.others_in.extend_from_slice(&obs[f..]);
            acts.masked.extend(
                obs.chunks_exact(f)
                    .map(|row| row[self.shape.presence_feature] < 0.5),
            );
        }
        mlp_forward(params, &self.ego, &acts.ego_in, rows, &mut acts.ego_layers);
        mlp_forward(
            params,
            &self.others,
            &acts.others_in,
            rows * (n - 1),
            &mut acts.others_layers,
        );
        let ego_emb = acts.ego_layers.last().expect("an embedding has a layer");
        let others_emb = acts.others_layers.last().expect("an embedding has a layer");
        acts.all.clear();
        for b in 0..rows {
            acts.all.extend_from_slice(&ego_emb[b * e..(b + 1) * e]);
            acts.all
                .extend_from_slice(&others_emb[b * (n - 1) * e..(b + 1) * (n - 1) * e]);
        }
        project(params, self.query, ego_emb, rows, &mut acts.query);
        project(params, self.key, &acts.all, rows * n, &mut acts.key);
        project(params, self.value, &acts.all, rows * n, &mut acts.value);

        let scale = (d as f32).sqrt();
        acts.weights.resize(rows * heads * n, 0.0);
        acts.heads.clear();
        acts.heads.resize(rows * e, 0.0);
        for b in 0..rows {
            let masked = &acts.masked[b * n..(b + 1) * n];
            for h in 0..heads {
                let q = &acts.query[b * e + h * d..b * e + (h + 1) * d];
                let w = &mut acts.weights[(b * heads + h) * n..(b * heads + h + 1) * n];
                for (j, s) in w.iter_mut().enumerate() {
                    *s = if masked[j] {
                        MASKED_SCORE
                    } else {
                        let k = &acts.key[(b * n + j) * e + h * d..][..d];
                        dot(q, k) / scale
                    };
                }
                softmax(w);
                let out = &mut acts.heads[b * e + h * d..b * e + (h + 1) * d];
                for (j, &p) in w.iter().enumerate() {
                    let v = &acts.value[(b * n + j) * e + h * d..][..d];
                    for (o, &v) in out.iter_mut().zip(v) {
                        *o += p * v;
                    }
                }
            }
        }
        project(params, self.combine, &acts.heads, rows, &mut acts.encoded);
        for (out, &ego) in acts.encoded.iter_mut().zip(&ego_emb[..rows * e]) {
            *out = (*out + ego) * 0.5;
        }
    }

    /// Gradients of the encoder's parameters into `grads`, from `d_encoded` (dLoss/d the
    /// encoding, `[rows, E]`) and the forward pass of at least `rows` rows.
    pub(crate) fn backward(
        &self,
        params: &[f32],
        rows: usize,
        acts: &EncoderActs,
        d_encoded: &[f32],
        grads: &mut [f32],
        s: &mut EncoderScratch,
    ) {
        let (n, e) = (self.entities, self.feature_size());
        let heads = self.shape.heads;
        let d = e / heads;
        let ego_emb = acts.ego_layers.last().expect("an embedding has a layer");
        // encoded = (combined + ego) / 2.
        s.d_combined.clear();
        s.d_combined
            .extend(d_encoded[..rows * e].iter().map(|g| g * 0.5));
        s.d_ego.clear();
        s.d_ego.extend_from_slice(&s.d_combined);
        project_backward(
            params,
            self.combine,
            &acts.heads,
            rows,
            &s.d_combined,
            grads,
            &mut s.d_heads,
        );

        // The heads.
        let scale = (d as f32).sqrt();
        s.d_query.clear();
        s.d_query.resize(rows * e, 0.0);
        s.d_key.clear();
        s.d_key.resize(rows * n * e, 0.0);
        s.d_value.clear();
        s.d_value.resize(rows * n * e, 0.0);
        let mut d_score = std::mem::take(&mut s.d_score);
        d_score.clear();
        d_score.resize(n, 0.0);
        for b in 0..rows {
            let masked = &acts.masked[b * n..(b + 1) * n];
            for h in 0..heads {
                let w = &acts.weights[(b * heads + h) * n..(b * heads + h + 1) * n];
                let g = &s.d_heads[b * e + h * d..b * e + (h + 1) * d];
                // out = sum_j p_j v_j: dp_j = g . v_j, dv_j = p_j g.
                let mut weighted = 0.0f32;
                for (j, &p) in w.iter().enumerate() {
                    let at = (b * n + j) * e + h * d;
                    let dp = dot(g, &acts.value[at..at + d]);
                    d_score[j] = dp;
                    weighted += p * dp;
                    for (dv, &gi) in s.d_value[at..at + d].iter_mut().zip(g) {
                        *dv = p * gi;
                    }
                }
                // Softmax: ds_j = p_j (dp_j - sum_i p_i dp_i); a masked score is a constant.
                for (j, &p) in w.iter().enumerate() {
                    d_score[j] = if masked[j] {
                        0.0
                    } else {
                        p * (d_score[j] - weighted) / scale
                    };
                }
                // s_j = q . k_j / scale: dq = sum_j ds_j k_j, dk_j = ds_j q.
                let q_at = b * e + h * d;
                for (j, &ds) in d_score.iter().enumerate() {
                    let at = (b * n + j) * e + h * d;
                    for i in 0..d {
                        s.d_query[q_at + i] += ds * acts.key[at + i];
                        s.d_key[at + i] = ds * acts.query[q_at + i];
                    }
                }
            }
        }

        s.d_score = d_score;

        // query = ego W_q; key = all W_k; value = all W_v.
        project_backward(
            params,
            self.query,
            ego_emb,
            rows,
            &s.d_query,
            grads,
            &mut s.downstream,
        );
        for (g, &v) in s.d_ego.iter_mut().zip(&s.downstream) {
            *g += v;
        }
        project_backward(
            params,
            self.key,
            &acts.all,
            rows * n,
            &s.d_key,
            grads,
            &mut s.d_all,
        );
        project_backward(
            params,
            self.value,
            &acts.all,
            rows * n,
            &s.d_value,
            grads,
            &mut s.downstream,
        );
        for (g, &v) in s.d_all.iter_mut().zip(&s.downstream) {
            *g += v;
        }
        s.d_others.clear();
        for b in 0..rows {
            let at = b * n * e;
            for (g, &v) in s.d_ego[b * e..(b + 1) * e]
                .iter_mut()
                .zip(&s.d_all[at..at + e])
            {
                *g += v;
            }
            s.d_others.extend_from_slice(&s.d_all[at + e..at + n * e]);
        }

        mlp_backward(
            params,
            &self.ego,
            &acts.ego_in,
            &acts.ego_layers,
            rows,
            &s.d_ego,
            grads,
            &mut s.upstream,
            &mut s.downstream,
        );
        mlp_backward(
            params,
            &self.others,
            &acts.others_in,
            &acts.others_layers,
            rows * (n - 1),
            &s.d_others,
            grads,
            &mut s.upstream,
            &mut s.downstream,
        );
    }
}

/// Which part of the parameters a named tensor is.
#[derive(Debug, Clone, Copy)]
pub(crate) enum TensorOf {
    Weight(Dense),
    Bias(Dense),
    Projection(Projection),
}

/// `a . b`, summed left to right.
fn dot(a: &[f32], b: &[f32]) -> f32 {
    let mut sum = 0.0f32;
    for (x, y) in a.iter().zip(b) {
        sum += x * y;
    }
    sum
}

/// The softmax of `scores` in place: `e^(s - max)` normalised by its sum.
fn softmax(scores: &mut [f32]) {
    let max = scores.iter().fold(f32::NEG_INFINITY, |m, &s| m.max(s));
    let mut total = 0.0f32;
    for s in scores.iter_mut() {
        *s = exp(*s - max);
        total += *s;
    }
    for s in scores.iter_mut() {
        *s /= total;
    }
}

/// `out = x W` for a projection, `x` `[rows, E]`.
fn project(params: &[f32], p: Projection, x: &[f32], rows: usize, out: &mut Vec<f32>) {
    out.clear();
    out.resize(rows * p.size, 0.0);
    matmul(
        out,
        false,
        View::row_major(x, rows, p.size),
        View::row_major(&params[p.range()], p.size, p.size),
    );
}

/// The gradients of `out = x W`: `dW = x^T g` into `grads`, and `dx = g W^T` into `dx`.
fn project_backward(
    params: &[f32],
    p: Projection,
    x: &[f32],
    rows: usize,
    g: &[f32],
    grads: &mut [f32],
    dx: &mut Vec<f32>,
) {
    matmul(
        &mut grads[p.range()],
        false,
        View::row_major(x, rows, p.size).t(),
        View::row_major(g, rows, p.size),
    );
    dx.clear();
    dx.resize(rows * p.size, 0.0);
    matmul(
        dx,
        false,
        View::row_major(g, rows, p.size),
        View::row_major(&params[p.range()], p.size, p.size).t(),
    );
}

/// An embedding MLP's forward pass, ReLU after every layer.
fn mlp_forward(
    params: &[f32],
    layers: &[Dense],
    x: &[f32],
    rows: usize,
    outputs: &mut Vec<Vec<f32>>,
) {
    outputs.resize_with(layers.len(), Vec::new);
    for (l, layer) in layers.iter().enumerate() {
        let (done, rest) = outputs.split_at_mut(l);
        let input: &[f32] = if l == 0 { x } else { &done[l - 1] };
        layer.forward(params, input, rows, &mut rest[0], true);
    }
}

/// An embedding MLP's backward pass from dLoss/d its output (before its last ReLU).
#[allow(clippy::too_many_arguments)]
fn mlp_backward(
    params: &[f32],
    layers: &[Dense],
    x: &[f32],
    outputs: &[Vec<f32>],
    rows: usize,
    d_out: &[f32],
    grads: &mut [f32],
    upstream: &mut Vec<f32>,
    downstream: &mut Vec<f32>,
) {
    upstream.clear();
    upstream.extend_from_slice(&d_out[..rows * layers[layers.len() - 1].fan_out]);
    for (l, layer) in layers.iter().enumerate().rev() {
        // Through this layer's ReLU.
        for (g, &a) in upstream.iter_mut().zip(&outputs[l]) {
            if a <= 0.0 {
                *g = 0.0;
            }
        }
        let input: &[f32] = if l == 0 { x } else { &outputs[l - 1] };
        layer.param_grads(input, upstream, rows, grads);
        if l > 0 {
            downstream.clear();
            downstream.resize(rows * layer.fan_in, 0.0);
            layer.input_grad(params, upstream, rows, downstream, false);
            std::mem::swap(upstream, downstream);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_exponential_is_within_an_ulp_of_f64s() {
        let mut worst = 0.0f64;
        let mut x = -103.0f32;
        while x < 88.0 {
            let want = f64::from(x).exp();
            let got = f64::from(exp(x));
            if want > f64::from(f32::MIN_POSITIVE) {
                let ulp = f64::from(f32::EPSILON) * want;
                worst = worst.max((got - want).abs() / ulp);
            }
            x += 0.001_7;
        }
        assert!(worst <= 0.5 + 1e-6, "worst error {worst} ulp");
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(-1e9), 0.0);
        assert_eq!(exp(100.0), f32::INFINITY);
        assert!(exp(f32::NAN).is_nan());
        // Subnormal results stay close.
        assert!((f64::from(exp(-100.0)) - (-100f64).exp()).abs() < 1e-45);
    }

    #[test]
    fn softmax_of_masked_scores_puts_no_weight_on_them() {
        let mut s = [1.0, MASKED_SCORE, 2.0, MASKED_SCORE];
        softmax(&mut s);
        assert_eq!(s[1], 0.0);
        assert_eq!(s[3], 0.0);
        assert!((s[0] + s[2] - 1.0).abs() < 1e-6);
        assert!((s[2] / s[0] - std::f32::consts::E).abs() < 1e-5);
        // Every score masked: uniform, as torch's softmax of equal scores.
        let mut all = [MASKED_SCORE; 4];
        softmax(&mut all);
        assert_eq!(all, [0.25; 4]);
    }
}
