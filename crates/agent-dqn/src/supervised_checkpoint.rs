//! Checkpoints of supervised fitting: the network, Adam's moments and step count, the
//! labelled data set it draws from, and the caller's generator, so that fitting resumes
//! bit for bit.
//!
//! A checkpoint directory holds `supervised.safetensors` (flat tensors: `network`,
//! `adam.m`, `adam.v`, `labels.obs`, `labels.values`, `labels.actions`) and
//! `supervised.json` (the network's shape, the optimiser's settings and steps, the number
//! of labels, the generator, and the CRC-32C of the tensor file), sealed with its own
//! checksum as every file written for reloading is. The sizes the JSON declares are held
//! to [`MAX_LABEL_BYTES`] and the network's limits before anything is allocated.

use std::path::Path;

use rl_core::Rng;
use rl_io::Crc32c;
use safetensors::Dtype;
use serde::{Deserialize, Serialize};

use crate::checkpoint::{RngState, format_err, read_tensor};
use crate::io::{
    MAX_HEADER_BYTES, Raw, Tensors, finite_f32s, read_bounded, read_sealed_json, serialize,
    write_atomically,
};
use crate::network::{NetworkShape, QNetwork};
use crate::{Error, Init, MAX_AGENT_BYTES, Result, Supervised};

/// File name of a supervised checkpoint's tensors.
pub const SUPERVISED_TENSORS: &str = "supervised.safetensors";
/// File name of a supervised checkpoint's scalars.
pub const SUPERVISED_STATE: &str = "supervised.json";
const FORMAT: &str = "agent-dqn/supervised-v1";
/// The most bytes a checkpoint's labelled data set may take in memory, as an agent's
/// replay memory and networks together may ([`MAX_AGENT_BYTES`]).
pub const MAX_LABEL_BYTES: u128 = MAX_AGENT_BYTES.0;

/// Labelled observations: what a supervised fit draws its batches from, one row per label.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LabelSet {
    /// The observations, `[rows, obs_dim]`.
    pub obs: Vec<f32>,
    /// Every action's target value, `[rows, n_actions]`.
    pub values: Vec<f32>,
    /// The target action of each row.
    pub actions: Vec<usize>,
}

impl LabelSet {
    /// Rows.
    pub fn len(&self) -> usize {
        self.actions.len()
    }

    /// No rows.
    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
    }
}

#[derive(Debug, Serialize, Deserialize)]
struct SupervisedState {
    format: String,
    network: NetworkShape,
    learning_rate: f32,
    max_grad_norm: Option<f32>,
    adam_steps: u64,
    labels: usize,
    rng: RngState,
    tensors_crc32c: String,
}

/// Bytes of the tensors of a checkpoint of a network of `params` parameters and `labels`
/// rows of `obs_dim` observations and `n_actions` values.
fn tensor_bytes(params: usize, labels: usize, obs_dim: usize, n_actions: usize) -> u128 {
    let (params, labels) = (params as u128, labels as u128);
    3 * 4 * params + labels * (4 * obs_dim as u128 + 4 * n_actions as u128 + 8)
}

impl Supervised {
    /// Saves what resuming the fit needs: the network, Adam's state, `labels` (the data
    /// set the fit draws from) and the state of `rng` (the caller's generator).
    pub fn save_checkpoint(&self, dir: &Path, labels: &LabelSet, rng: &Rng) -> Result<()> {
        let shape = self.network.shape().clone();
        let rows = labels.len();
        let state_path = dir.join(SUPERVISED_STATE);
        if labels.obs.len() != rows * shape.obs_dim || labels.values.len() != rows * shape.n_actions
        {
            return Err(format_err(
                &state_path,
                format!(
                    "{rows} labels need {} observation and {} value floats, not {} and {}",
                    rows * shape.obs_dim,
                    rows * shape.n_actions,
                    labels.obs.len(),
                    labels.values.len()
                ),
            ));
        }
        std::fs::create_dir_all(dir).map_err(|source| Error::Io {
            path: dir.to_path_buf(),
            source,
        })?;
        let n = self.network.num_params();
        let tensors = vec![
            (
                "network".to_string(),
                Raw::f32(self.network.params(), vec![n]),
            ),
            ("adam.m".to_string(), Raw::f32(&self.optimizer.m, vec![n])),
            ("adam.v".to_string(), Raw::f32(&self.optimizer.v, vec![n])),
            (
                "labels.obs".to_string(),
                Raw::f32(&labels.obs, vec![rows, shape.obs_dim]),
            ),
            (
                "labels.values".to_string(),
                Raw::f32(&labels.values, vec![rows, shape.n_actions]),
            ),
            (
                "labels.actions".to_string(),
                Raw::u64(labels.actions.iter().map(|&a| a as u64)),
            ),
        ];
        let tensors_path = dir.join(SUPERVISED_TENSORS);
        let bytes = serialize(&tensors, &tensors_path)?;
        write_atomically(&tensors_path, &bytes)?;
        let state = SupervisedState {
            format: FORMAT.into(),
            network: shape,
            learning_rate: self.optimizer.learning_rate,
            max_grad_norm: self.max_grad_norm,
            adam_steps: self.optimizer.t,
            labels: rows,
            rng: RngState::of(rng),
            tensors_crc32c: Crc32c::of(&bytes).to_string(),
        };
        let json = serde_json::to_string_pretty(&state)
            .map_err(|e| format_err(&state_path, e.to_string()))?;
        write_atomically(&state_path, rl_io::seal_json(&json).as_bytes())
    }

    /// Restores a fit, its data set and the caller's generator from
    /// [`Supervised::save_checkpoint`].
    ///
    /// Refused, with the reason and the file, if either file does not match its checksum,
    /// the declared sizes pass the limits or disagree with the tensor file, a tensor is
    /// missing or of another shape, a weight, moment or label is not finite, a second
    /// moment is negative, or a label's action is not one of the network's.
    pub fn load_checkpoint(dir: &Path) -> Result<(Supervised, LabelSet, Rng)> {
        let state_path = dir.join(SUPERVISED_STATE);
        let text = read_sealed_json(&state_path, "a supervised checkpoint's state")?;
        let state: SupervisedState = serde_json::from_str(&text)
            .map_err(|e| format_err(&state_path, format!("not a supervised checkpoint ({e})")))?;
        if state.format != FORMAT {
            return Err(format_err(
                &state_path,
                format!("format `{}`, expected `{FORMAT}`", state.format),
            ));
        }
        let recorded = Crc32c::parse(&state.tensors_crc32c).ok_or_else(|| {
            format_err(
                &state_path,
                format!(
                    "tensors_crc32c `{}` is not 8 hex digits",
                    state.tensors_crc32c
                ),
            )
        })?;
        let shape = &state.network;
        let (dim, n_actions, rows) = (shape.obs_dim, shape.n_actions, state.labels);
        let label_bytes = tensor_bytes(0, rows, dim, n_actions);
        if label_bytes > MAX_LABEL_BYTES {
            return Err(Error::Limit {
                field: "labels",
                need: format!("{rows} labels of {dim} observation and {n_actions} value floats"),
                limit: format!("{MAX_LABEL_BYTES} bytes"),
            });
        }
        // The shape within the network's limits before its parameters are allocated.
        let mut network = QNetwork::new(
            shape.clone(),
            Init::TorchDefault,
            &mut rl_core::rng_from_seed(0),
        )?;
        let n = network.num_params();
        let tensors_path = dir.join(SUPERVISED_TENSORS);
        let max = tensor_bytes(n, rows, dim, n_actions) + u128::from(MAX_HEADER_BYTES);
        let bytes = read_bounded(
            &tensors_path,
            u64::try_from(max).unwrap_or(u64::MAX),
            "the checkpoint its supervised.json describes",
        )?;
        rl_io::verify(&tensors_path, "", &bytes, recorded)?;
        let file = Tensors::parse(&bytes, &tensors_path)?;
        let read = |name: &str, dtype: Dtype, len: usize| read_tensor(&file, name, dtype, len);
        let finite = |name: &str, len: usize| -> Result<Vec<f32>> {
            finite_f32s(read(name, Dtype::F32, len)?, &tensors_path, name)
        };
        network.params_mut().copy_from_slice(&finite("network", n)?);
        let mut fit = Supervised::new(network, state.learning_rate, state.max_grad_norm)?;
        fit.optimizer.m = finite("adam.m", n)?;
        fit.optimizer.v = finite("adam.v", n)?;
        if let Some((index, value)) = fit.optimizer.v.iter().enumerate().find(|(_, v)| **v < 0.0) {
            return Err(format_err(
                &tensors_path,
                format!(
                    "tensor `adam.v` holds {value} at index {index}, but second moments are >= 0"
                ),
            ));
        }
        fit.optimizer.t = state.adam_steps;
        let labels = LabelSet {
            obs: finite("labels.obs", rows * dim)?,
            values: finite("labels.values", rows * n_actions)?,
            actions: read("labels.actions", Dtype::U64, rows)?
                .chunks_exact(8)
                .map(|b| u64::from_le_bytes(b.try_into().expect("8 bytes")) as usize)
                .collect(),
        };
        if let Some(&bad) = labels.actions.iter().find(|&&a| a >= n_actions) {
            return Err(format_err(
                &tensors_path,
                format!("label action {bad} is not one of the network's {n_actions}"),
            ));
        }
        let rng = state.rng.to_rng(&state_path)?;
        Ok((fit, labels, rng))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Targets;
    use rl_core::rand::RngExt;

    fn fitted(dir: &Path) -> (Supervised, LabelSet, Rng) {
        let shape = NetworkShape {
            obs_dim: 3,
            n_actions: 2,
            hidden_layers: vec![8],
            dueling: false,
            encoder: Default::default(),
        };
        let mut rng = rl_core::rng_from_seed(5);
        let net = QNetwork::new(shape, Init::GlorotUniform, &mut rng).unwrap();
        let mut fit = Supervised::new(net, 1e-2, Some(10.0)).unwrap();
        let labels = LabelSet {
            obs: (0..12).map(|i| i as f32 / 10.0).collect(),
            values: (0..8).map(|i| (i % 3) as f32).collect(),
            actions: vec![0, 1, 1, 0],
        };
        for _ in 0..3 {
            fit.fit(&labels.obs, 4, Targets::Values(&labels.values))
                .unwrap();
        }
        let _: u32 = rng.random();
        fit.save_checkpoint(dir, &labels, &rng).unwrap();
        (fit, labels, rng)
    }

    fn scratch(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!(
            "agent-dqn-supervised-{name}-{}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    #[test]
    fn a_resumed_fit_goes_on_as_the_uninterrupted_one() {
        let dir = scratch("resume");
        let (mut whole, labels, mut rng) = fitted(&dir);
        let (mut resumed, loaded, mut loaded_rng) = Supervised::load_checkpoint(&dir).unwrap();
        assert_eq!(loaded, labels);
        assert_eq!(loaded_rng.random::<u64>(), rng.random::<u64>());
        assert_eq!(resumed.steps(), whole.steps());
        for _ in 0..3 {
            let a = whole.fit(&labels.obs, 4, Targets::Actions(&labels.actions));
            let b = resumed.fit(&loaded.obs, 4, Targets::Actions(&loaded.actions));
            assert_eq!(a.unwrap(), b.unwrap());
        }
        assert_eq!(whole.network().params(), resumed.network().params());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_damaged_or_oversized_checkpoint_is_refused_with_the_reason() {
        let dir = scratch("damaged");
        fitted(&dir);
        let tensors = dir.join(SUPERVISED_TENSORS);
        let mut bytes = std::fs::read(&tensors).unwrap();
        let last = bytes.len() - 1;
        bytes[last] ^= 1;
        std::fs::write(&tensors, &bytes).unwrap();
        let err = Supervised::load_checkpoint(&dir).unwrap_err().to_string();
        assert!(err.contains("supervised.safetensors"), "{err}");
        bytes[last] ^= 1;
        std::fs::write(&tensors, &bytes).unwrap();
        assert!(Supervised::load_checkpoint(&dir).is_ok());

        // A state that declares more labels than the limit, resealed so that only its
        // size is wrong: refused before anything is allocated.
        let state_path = dir.join(SUPERVISED_STATE);
        let text = read_sealed_json(&state_path, "state").unwrap();
        let mut state: serde_json::Value = serde_json::from_str(&text).unwrap();
        state["labels"] = serde_json::json!(1u64 << 40);
        std::fs::write(&state_path, rl_io::seal_json(&state.to_string())).unwrap();
        let err = Supervised::load_checkpoint(&dir).unwrap_err().to_string();
        assert!(err.contains("labels") && err.contains("limit"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
