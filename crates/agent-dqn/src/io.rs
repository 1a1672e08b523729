//! Saving and loading: weights as safetensors, the config and network shape as JSON, written atomically and checksummed.
//!
//! A model directory holds `model.safetensors` (the online network, weights
//! in PyTorch's `[out, in]` layout under names like `q.0.weight`, so that
//! PyTorch or candle-nn's `linear` can read them) and `config.json`
//! (`{"format": ..., "config": DqnConfig, "network": NetworkShape}`). Each file
//! is written to a temporary name in the same directory, synced and renamed
//! into place, so a crash leaves either the old file or the new one.
//!
//! # Checksums
//! safetensors has no checksum of its own, so every safetensors file this crate
//! writes records one CRC-32C per tensor in its `__metadata__`, under the single key
//! `crc32c`: `"q.0.weight:1a2b3c4d,q.0.bias:..."`, in the file's tensor order (one
//! key, because the header's metadata map has no fixed order and the files are to be
//! the same bytes for the same weights). Each tensor's data is checked against its
//! checksum when it is read, so a damaged byte or swapped offsets are refused with the
//! tensor's name and both checksums; the loader also refuses a weight that is NaN or
//! infinite. `config.json` is sealed with [`rl_io::seal_json`]. A file written before
//! checksums were recorded loads with a warning through the `log` facade.
//!
//! Checkpoints for resuming training live in the `checkpoint` module.

use crate::network::{NetworkShape, QNetwork};
use crate::{Dqn, DqnConfig, Error, Result};
use rl_io::{CHECKSUM_KEY, Crc32c};
use safetensors::Dtype;
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use std::collections::HashMap;
use std::io::Read;
use std::path::Path;

/// File name of the weights in a model directory.
pub const WEIGHTS_FILE: &str = "model.safetensors";
/// File name of the config and network shape in a model directory.
pub const CONFIG_FILE: &str = "config.json";
/// Identifies `config.json` files this crate wrote.
const FORMAT: &str = "agent-dqn/model-v1";
/// The most a `config.json` (or a checkpoint's JSON) is read from: a config and a
/// network shape of at most [`crate::MAX_HIDDEN_LAYERS`] widths take a few kilobytes.
pub(crate) const MAX_JSON_BYTES: u64 = 1 << 20;
/// Room allowed for a safetensors file's header beyond its tensors' data: the header
/// names each tensor with its dtype, shape and offsets (about 100 bytes each), and the
/// checksums (about 30 bytes each); a network of [`crate::MAX_HIDDEN_LAYERS`] layers has
/// a few hundred tensors.
pub(crate) const MAX_HEADER_BYTES: u64 = 1 << 20;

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

/// The contents of the file at `path`, refused unread if it is longer than `max` bytes
/// (so that a damaged or foreign file cannot make the loader allocate without bound);
/// `what` says what the file should hold, for the refusal.
pub(crate) fn read_bounded(path: &Path, max: u64, what: &str) -> Result<Vec<u8>> {
    let file = std::fs::File::open(path).map_err(io_err(path))?;
    let len = file.metadata().map_err(io_err(path))?.len();
    let too_long = |len: u64| Error::Format {
        path: path.to_path_buf(),
        message: format!("it is {len} bytes long, but {what} takes at most {max}"),
    };
    if len > max {
        return Err(too_long(len));
    }
    let mut bytes = Vec::with_capacity(len as usize);
    // `take` also bounds a file that grows while it is read.
    file.take(max + 1)
        .read_to_end(&mut bytes)
        .map_err(io_err(path))?;
    if bytes.len() as u64 > max {
        return Err(too_long(bytes.len() as u64));
    }
    Ok(bytes)
}

/// The text of the JSON file at `path` (at most [`MAX_JSON_BYTES`]), its checksum
/// verified and removed ([`rl_io::open_json`]).
pub(crate) fn read_sealed_json(path: &Path, what: &str) -> Result<String> {
    let bytes = read_bounded(path, MAX_JSON_BYTES, what)?;
    let text = String::from_utf8(bytes).map_err(|e| Error::Format {
        path: path.to_path_buf(),
        message: format!("not UTF-8 text ({e})"),
    })?;
    Ok(rl_io::open_json(path, text)?.text)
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

/// Serializes `tensors` as a safetensors file whose metadata holds each tensor's
/// CRC-32C (see the module's docs).
pub(crate) fn serialize(tensors: &[(String, Raw)], path: &Path) -> Result<Vec<u8>> {
    let checksums = tensors
        .iter()
        .map(|(name, raw)| format!("{name}:{}", Crc32c::of(&raw.bytes)))
        .collect::<Vec<_>>()
        .join(",");
    let metadata = [(CHECKSUM_KEY.to_string(), checksums)]
        .into_iter()
        .collect();
    safetensors::serialize(tensors.iter().map(|(k, v)| (k.as_str(), v)), Some(metadata)).map_err(
        |e| Error::Format {
            path: path.to_path_buf(),
            message: e.to_string(),
        },
    )
}

/// A safetensors file being read: each tensor checked against the checksum its
/// metadata records, as it is taken out.
pub(crate) struct Tensors<'a> {
    file: safetensors::SafeTensors<'a>,
    path: &'a Path,
    /// Each tensor's recorded checksum; `None` for a file written before they were.
    checksums: Option<HashMap<String, Crc32c>>,
}

impl<'a> Tensors<'a> {
    /// Parses `bytes`, the contents of the safetensors file at `path`; warns if the file
    /// records no checksums.
    pub(crate) fn parse(bytes: &'a [u8], path: &'a Path) -> Result<Self> {
        let invalid = |e: safetensors::SafeTensorError| Error::Format {
            path: path.to_path_buf(),
            message: format!("not a valid safetensors file ({e})"),
        };
        let (_, metadata) = safetensors::SafeTensors::read_metadata(bytes).map_err(invalid)?;
        let file = safetensors::SafeTensors::deserialize(bytes).map_err(invalid)?;
        let recorded = metadata
            .metadata()
            .as_ref()
            .and_then(|m| m.get(CHECKSUM_KEY));
        let checksums = match recorded {
            None => {
                rl_io::warn_no_checksum(path);
                None
            }
            Some(list) => {
                Some(
                    parse_checksums(list).ok_or_else(|| rl_io::IntegrityError::Malformed {
                        path: path.to_path_buf(),
                        reason: format!(
                            "its `{CHECKSUM_KEY}` metadata is not a list of `name:8 hex digits`"
                        ),
                    })?,
                )
            }
        };
        Ok(Tensors {
            file,
            path,
            checksums,
        })
    }

    /// The bytes of tensor `name`, which must be of `dtype` and match its checksum.
    pub(crate) fn get(
        &self,
        name: &str,
        dtype: Dtype,
    ) -> Result<safetensors::tensor::TensorView<'a>> {
        let path = self.path;
        let view = self.file.tensor(name).map_err(|_| Error::MissingTensor {
            name: name.into(),
            path: path.to_path_buf(),
        })?;
        if view.dtype() != dtype {
            return Err(Error::Format {
                path: path.to_path_buf(),
                message: format!(
                    "tensor `{name}` has dtype {:?}, expected {dtype:?}",
                    view.dtype()
                ),
            });
        }
        if let Some(checksums) = &self.checksums {
            let part = format!("tensor `{name}`");
            let Some(&expected) = checksums.get(name) else {
                return Err(rl_io::IntegrityError::Malformed {
                    path: path.to_path_buf(),
                    reason: format!("it records no checksum for {part}"),
                }
                .into());
            };
            rl_io::verify(path, &part, view.data(), expected)?;
        }
        Ok(view)
    }
}

/// The `name:hex` entries of a file's checksum metadata, or `None` if one is malformed.
fn parse_checksums(list: &str) -> Option<HashMap<String, Crc32c>> {
    list.split(',')
        .filter(|entry| !entry.is_empty())
        .map(|entry| {
            let (name, hex) = entry.rsplit_once(':')?;
            Some((name.to_string(), Crc32c::parse(hex)?))
        })
        .collect()
}

/// The little-endian `f32`s of tensor `name` in the file at `path`, refused if one is
/// NaN or infinite: no network weight, Adam moment or stored observation is.
pub(crate) fn finite_f32s(bytes: &[u8], path: &Path, name: &str) -> Result<Vec<f32>> {
    let values: Vec<f32> = bytes
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect();
    if let Some((index, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(Error::NonFinite {
            path: path.to_path_buf(),
            name: name.into(),
            index,
            value: value.into(),
        });
    }
    Ok(values)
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
    /// The file has F32 tensors in PyTorch's layout, byte for byte as candle's
    /// `safetensors::save` writes them, and one CRC-32C per tensor in its metadata.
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
    /// Refused, with the network left unchanged, if the file is longer than
    /// this network's weights and a header can be, is not valid safetensors, a
    /// tensor is missing, has another dtype than F32, has another shape than
    /// this network's (the error gives both shapes), does not match its recorded
    /// checksum (the error gives both), or holds a NaN or infinite weight. A file
    /// without checksums (written before they were recorded) loads with a warning.
    pub fn load_safetensors(&mut self, path: &Path) -> Result<()> {
        let max = self.num_params() as u64 * 4 + MAX_HEADER_BYTES;
        let bytes = read_bounded(path, max, "the weights of this network")?;
        let file = Tensors::parse(&bytes, path)?;
        let mut params = self.params().to_vec();
        for spec in self.tensor_specs() {
            let view = file.get(&spec.name, Dtype::F32)?;
            let expected = spec.file_shape();
            if view.shape() != expected.as_slice() {
                return Err(Error::ShapeMismatch {
                    name: spec.name.clone(),
                    expected,
                    found: view.shape().to_vec(),
                });
            }
            let values = finite_f32s(view.data(), path, &spec.name)?;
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
        write_atomically(&dir.join(CONFIG_FILE), rl_io::seal_json(&json).as_bytes())
    }

    /// Loads an agent saved with [`Dqn::save`]: its config, and its weights
    /// into both the online and the target network. Replay memory, optimizer
    /// state and counters start fresh.
    pub fn load(dir: &Path) -> Result<Dqn> {
        let (config, shape) = read_config(dir)?;
        let mut agent = Dqn::new(config, shape.obs_dim, shape.n_actions)?;
        agent.load_weights_of(&shape, dir)?;
        Ok(agent)
    }

    /// Loads the weights saved in `dir` into this agent's networks; refused
    /// if the saved network has another shape.
    pub fn load_weights(&mut self, dir: &Path) -> Result<()> {
        let (_, shape) = read_config(dir)?;
        self.load_weights_of(&shape, dir)
    }

    /// Loads the weights in `dir`, whose config declares `shape`.
    fn load_weights_of(&mut self, shape: &NetworkShape, dir: &Path) -> Result<()> {
        if shape != self.network().shape() {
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
    let text = read_sealed_json(&path, "a saved DQN config")?;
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
