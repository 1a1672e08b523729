//! Saving and loading: weights as safetensors, the config and network shape as JSON, written atomically.
//!
//! A model directory holds `model.safetensors` (the online network, weights
//! in PyTorch's `[out, in]` layout under names like `q.0.weight`, so that
//! candle-nn's `linear` or PyTorch can read them) and `config.json`
//! (`{"format": ..., "config": DqnConfig, "network": NetworkShape}`). Each file
//! is written to a temporary name in the same directory and renamed into
//! place, so a crash leaves either the old file or the new one.
//!
//! Checkpoints for resuming training live in the `checkpoint` module.

use crate::network::{NetworkShape, QNetwork};
use crate::{Dqn, DqnConfig, Error, Result};
use candle_core::{Device, Tensor};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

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

/// `path` with `.tmp` appended: the name a file is written under before its rename.
fn temporary_path(path: &Path) -> PathBuf {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    PathBuf::from(tmp)
}

/// Writes `bytes` to `path` through a temporary file in the same directory and a rename.
fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = temporary_path(path);
    std::fs::write(&tmp, bytes).map_err(io_err(&tmp))?;
    std::fs::rename(&tmp, path).map_err(io_err(path))
}

impl QNetwork {
    /// The weights as candle tensors in PyTorch's layout (`[out, in]` weights), by name.
    pub fn to_tensors(&self) -> Result<HashMap<String, Tensor>> {
        let mut tensors = HashMap::new();
        for spec in self.tensor_specs() {
            let values = spec.read(self.params());
            let tensor = Tensor::from_vec(values, spec.file_shape(), &Device::Cpu)?;
            tensors.insert(spec.name, tensor);
        }
        Ok(tensors)
    }

    /// Writes the weights to a safetensors file (atomically), through candle's writer.
    pub fn save_safetensors(&self, path: &Path) -> Result<()> {
        let tensors = self.to_tensors()?;
        let tmp = temporary_path(path);
        candle_core::safetensors::save(&tensors, &tmp)?;
        std::fs::rename(&tmp, path).map_err(io_err(path))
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
