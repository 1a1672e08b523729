//! Saving and loading: weights as safetensors, the config and network shape as JSON, written atomically.
//!
//! A model directory holds `model.safetensors` (the online network, weights
//! in PyTorch's `[out, in]` layout under names like `q.0.weight`, so that
//! PyTorch or candle-nn's `linear` can read them) and `config.json`
//! (`{"format": ..., "config": DqnConfig, "network": NetworkShape}`). Each file
//! is written to a temporary name in the same directory, synced and renamed
//! into place, so a crash leaves either the old file or the new one.
//!
//! Checkpoints for resuming training live in the `checkpoint` module.

use crate::network::{NetworkShape, QNetwork};
use crate::{Dqn, DqnConfig, Error, Result};
use safetensors::Dtype;
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use std::path::Path;

/// File name of the weights in a model directory.
pub const WEIGHTS_FILE: &str = "model.safetensors";
/// File name of the config and network shape in a model directory.
pub const CONFIG_FILE: &str = "config.json";
/// Identifies `config.json` files this crate wrote.
const FORMAT: &str = "agent-dqn/model-v1";

#[derive(Debug, Serialize, Deserialize)]
struct SavedModel {
    format: String,
    config: DqnConfig,
    network: NetworkShape,
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
    move |source| Error::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Writes `bytes` to `path` atomically: a temporary file, `fsync`, rename ([`rl_io`]).
pub(crate) fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    Ok(rl_io::write_atomic(path, bytes)?)
}

/// One named `f32` tensor in a file's layout, as a safetensors file stores it.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedTensor {
    /// Name in the file, such as `q.0.weight`.
    pub name: String,
    /// PyTorch's shape: `[out, in]` for a weight, `[out]` for a bias.
    pub shape: Vec<usize>,
    /// The values, row-major.
    pub values: Vec<f32>,
}

/// One tensor's little-endian bytes for the safetensors writer.
pub(crate) struct Raw {
    dtype: Dtype,
    shape: Vec<usize>,
    bytes: Vec<u8>,
}

impl Raw {
    pub(crate) fn f32(values: &[f32], shape: Vec<usize>) -> Self {
        Raw {
            dtype: Dtype::F32,
            shape,
            bytes: values.iter().flat_map(|v| v.to_le_bytes()).collect(),
        }
    }
    pub(crate) fn f64(values: &[f64]) -> Self {
        Raw {
            dtype: Dtype::F64,
            shape: vec![values.len()],
            bytes: values.iter().flat_map(|v| v.to_le_bytes()).collect(),
        }
    }
    pub(crate) fn u64(values: impl Iterator<Item = u64>) -> Self {
        let bytes: Vec<u8> = values.flat_map(|v| v.to_le_bytes()).collect();
        Raw {
            dtype: Dtype::U64,
            shape: vec![bytes.len() / 8],
            bytes,
        }
    }
    pub(crate) fn flags(values: &[bool]) -> Self {
        Raw {
            dtype: Dtype::U8,
            shape: vec![values.len()],
            bytes: values.iter().map(|&b| u8::from(b)).collect(),
        }
    }
}

impl safetensors::View for &Raw {
    fn dtype(&self) -> Dtype {
        self.dtype
    }
    fn shape(&self) -> &[usize] {
        &self.shape
    }
    fn data(&self) -> Cow<'_, [u8]> {
        Cow::Borrowed(&self.bytes)
    }
    fn data_len(&self) -> usize {
        self.bytes.len()
    }
}

/// Serializes `tensors` as a safetensors file, without metadata.
pub(crate) fn serialize(tensors: &[(String, Raw)], path: &Path) -> Result<Vec<u8>> {
    safetensors::serialize(tensors.iter().map(|(k, v)| (k.as_str(), v)), None).map_err(|e| {
        Error::Format {
            path: path.to_path_buf(),
            message: e.to_string(),
        }
    })
}

impl QNetwork {
    /// The weights in PyTorch's layout (`[out, in]` weights), one tensor per
    /// weight and bias, as the safetensors file holds them.
    pub fn to_tensors(&self) -> Vec<NamedTensor> {
        self.tensor_specs()
            .into_iter()
            .map(|spec| NamedTensor {
                shape: spec.file_shape(),
                values: spec.read(self.params()),
                name: spec.name,
            })
            .collect()
    }

    /// Writes the weights to a safetensors file (atomically).
    ///
    /// The file has no metadata, F32 tensors in PyTorch's layout, and the
    /// bytes that candle's `safetensors::save` wrote for the same weights.
    pub fn save_safetensors(&self, path: &Path) -> Result<()> {
        let tensors: Vec<(String, Raw)> = self
            .to_tensors()
            .into_iter()
            .map(|t| (t.name, Raw::f32(&t.values, t.shape)))
            .collect();
        write_atomically(path, &serialize(&tensors, path)?)
    }

    /// Reads weights from a safetensors file into this network.
    ///
    /// Refused, with the network left unchanged, if the file is not valid
    /// safetensors, a tensor is missing, has another dtype than F32, or has
    /// another shape than this network's (the error gives both shapes).
    pub fn load_safetensors(&mut self, path: &Path) -> Result<()> {
        let bytes = std::fs::read(path).map_err(io_err(path))?;
        let file = safetensors::SafeTensors::deserialize(&bytes).map_err(|e| Error::Format {
            path: path.to_path_buf(),
            message: format!("not a valid safetensors file ({e})"),
        })?;
        let mut params = self.params().to_vec();
        for spec in self.tensor_specs() {
            let view = file.tensor(&spec.name).map_err(|_| Error::MissingTensor {
                name: spec.name.clone(),
                path: path.to_path_buf(),
            })?;
            if view.dtype() != safetensors::Dtype::F32 {
                return Err(Error::Format {
                    path: path.to_path_buf(),
                    message: format!(
                        "tensor `{}` has dtype {:?}, expected F32",
                        spec.name,
                        view.dtype()
                    ),
                });
            }
            let expected = spec.file_shape();
            if view.shape() != expected.as_slice() {
                return Err(Error::ShapeMismatch {
                    name: spec.name.clone(),
                    expected,
                    found: view.shape().to_vec(),
                });
            }
            let values: Vec<f32> = view
                .data()
                .chunks_exact(4)
                .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                .collect();
            spec.write(&values, &mut params);
        }
        self.params_mut().copy_from_slice(&params);
        Ok(())
    }
}

impl Dqn {
    /// Saves the online network and the config to `dir` (created if needed).
    pub fn save(&self, dir: &Path) -> Result<()> {
        std::fs::create_dir_all(dir).map_err(io_err(dir))?;
        self.network().save_safetensors(&dir.join(WEIGHTS_FILE))?;
        let saved = SavedModel {
            format: FORMAT.into(),
            config: self.config().clone(),
            network: self.network().shape().clone(),
        };
        let json = serde_json::to_string_pretty(&saved).map_err(|e| Error::Format {
            path: dir.join(CONFIG_FILE),
            message: e.to_string(),
        })?;
        write_atomically(&dir.join(CONFIG_FILE), json.as_bytes())
    }

    /// Loads an agent saved with [`Dqn::save`]: its config, and its weights
    /// into both the online and the target network. Replay memory, optimizer
    /// state and counters start fresh.
    pub fn load(dir: &Path) -> Result<Dqn> {
        let (config, shape) = read_config(dir)?;
        let mut agent = Dqn::new(config, shape.obs_dim, shape.n_actions)?;
        agent.load_weights(dir)?;
        Ok(agent)
    }

    /// Loads the weights saved in `dir` into this agent's networks; refused
    /// if the saved network has another shape.
    pub fn load_weights(&mut self, dir: &Path) -> Result<()> {
        let (_, shape) = read_config(dir)?;
        if &shape != self.network().shape() {
            return Err(Error::NetworkShape {
                expected: self.network().shape().to_string(),
                found: shape.to_string(),
            });
        }
        let mut network = self.network().clone();
        network.load_safetensors(&dir.join(WEIGHTS_FILE))?;
        self.replace_networks(network);
        Ok(())
    }
}

/// The config and network shape stored in a model directory.
pub fn read_config(dir: &Path) -> Result<(DqnConfig, NetworkShape)> {
    let path = dir.join(CONFIG_FILE);
    let text = std::fs::read_to_string(&path).map_err(io_err(&path))?;
    let saved: SavedModel = serde_json::from_str(&text).map_err(|e| Error::Format {
        path: path.clone(),
        message: format!("not a saved DQN config ({e})"),
    })?;
    if saved.format != FORMAT {
        return Err(Error::Format {
            path,
            message: format!("format `{}`, expected `{FORMAT}`", saved.format),
        });
    }
    saved.config.validate()?;
    Ok((saved.config, saved.network))
}

/// Loads just the network saved in `dir`, for evaluation.
pub fn load_network(dir: &Path) -> Result<QNetwork> {
    let (config, shape) = read_config(dir)?;
    let mut rng = rl_core::rng_from_seed(config.seed);
    let mut network = QNetwork::new(shape, config.init, &mut rng)?;
    network.load_safetensors(&dir.join(WEIGHTS_FILE))?;
    Ok(network)
}
