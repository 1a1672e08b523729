//! Checkpoints for resuming training: both networks, Adam's moments, the counters, the replay memory and the caller's generator.
//!
//! A checkpoint directory holds `checkpoint.safetensors` (flat tensors:
//! `online`, `target`, `adam.m`, `adam.v`, and `replay.*` for the stored
//! transitions) and `checkpoint.json` (config, network shape, counters,
//! epsilon, Adam's step count, the replay ring's position and priorities'
//! scalars, and the generator's seed, stream and word position). Both files
//! are written under temporary names and renamed into place.
//!
//! # Checksums
//! `checkpoint.safetensors` records one CRC-32C per tensor in its metadata, as a
//! model's weights do (see the `io` module). `checkpoint.json` records the CRC-32C of
//! the whole tensor file as `tensors_crc32c`, so that a tensor file of another save
//! (an interruption between the two writes) or a damaged one is refused before it is
//! parsed, and is itself sealed with [`rl_io::seal_json`]. Before anything is
//! allocated, the sizes the JSON declares are held to the agent's limits (the config
//! through [`Dqn::new`], the replay length against its capacity) and the tensor file's
//! length to what those sizes take. Every loaded weight, moment, observation and
//! reward must be finite, and Adam's second moments not negative. A checkpoint written
//! before checksums were recorded loads with a warning for each file.

use crate::agent::Replay;
use crate::io::{
    MAX_HEADER_BYTES, Raw, Tensors, finite_f32s, read_bounded, read_sealed_json, serialize,
    write_atomically,
};
use crate::network::NetworkShape;
use crate::{Dqn, DqnConfig, Error, Result};
use rand::SeedableRng;
use replay_buffer::{
    PrioritizedParts, PrioritizedReplayBuffer, PrioritySampling, ReplayBuffer, ReplayParts,
};
use rl_core::Rng;
use rl_io::Crc32c;
use safetensors::Dtype;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// File name of a checkpoint's tensors.
pub const CHECKPOINT_TENSORS: &str = "checkpoint.safetensors";
/// File name of a checkpoint's scalars.
pub const CHECKPOINT_STATE: &str = "checkpoint.json";
const FORMAT: &str = "agent-dqn/checkpoint-v1";

/// A generator's whole state, as a checkpoint's JSON records it.
#[derive(Debug, Serialize, Deserialize)]
pub(crate) struct RngState {
    seed: [u8; 32],
    stream: u64,
    /// A `u128`, as a decimal string (JSON numbers are not that wide).
    word_pos: String,
}

impl RngState {
    /// The state of `rng`.
    pub(crate) fn of(rng: &Rng) -> Self {
        RngState {
            seed: rng.get_seed(),
            stream: rng.get_stream(),
            word_pos: rng.get_word_pos().to_string(),
        }
    }

    /// The generator in this state; `path` names the file it was read from.
    pub(crate) fn to_rng(&self, path: &Path) -> Result<Rng> {
        let word_pos: u128 = self.word_pos.parse().map_err(|_| {
            format_err(
                path,
                format!("rng word_pos `{}` is not an integer", self.word_pos),
            )
        })?;
        let mut rng = Rng::from_seed(self.seed);
        rng.set_stream(self.stream);
        rng.set_word_pos(word_pos);
        Ok(rng)
    }
}

#[derive(Debug, Serialize, Deserialize)]
struct ReplayState {
    prioritized: bool,
    capacity: usize,
    position: usize,
    len: usize,
    max_priority: f64,
    alpha: f64,
    eps: f64,
    stratified: bool,
}

#[derive(Debug, Serialize, Deserialize)]
struct CheckpointState {
    format: String,
    config: DqnConfig,
    network: NetworkShape,
    steps: u64,
    updates: u64,
    target_updates: u64,
    epsilon: f64,
    adam_steps: u64,
    replay: ReplayState,
    rng: RngState,
    /// CRC-32C of `checkpoint.safetensors`, 8 hex digits; absent from checkpoints
    /// written before checksums were recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    tensors_crc32c: Option<String>,
}

pub(crate) fn format_err(path: &Path, message: String) -> Error {
    Error::Format {
        path: path.to_path_buf(),
        message,
    }
}

/// Reads one tensor of `dtype` and `len` elements, checked against its checksum, or says why not.
pub(crate) fn read_tensor<'a>(
    file: &Tensors<'a>,
    name: &str,
    dtype: Dtype,
    len: usize,
) -> Result<&'a [u8]> {
    let view = file.get(name, dtype)?;
    let elements: usize = view.shape().iter().product();
    if elements != len {
        return Err(Error::ShapeMismatch {
            name: name.into(),
            expected: vec![len],
            found: view.shape().to_vec(),
        });
    }
    Ok(view.data())
}

fn f64s(bytes: &[u8]) -> Vec<f64> {
    bytes
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes")))
        .collect()
}

/// Bytes of the tensors of a checkpoint with `params` parameters per array and `len`
/// stored transitions of `obs_dim` floats, priorities if `prioritized`: what its
/// tensor file holds besides the header.
fn tensor_bytes(params: usize, len: usize, obs_dim: usize, prioritized: bool) -> u128 {
    let (params, len, obs_dim) = (params as u128, len as u128, obs_dim as u128);
    let priorities = if prioritized { 8 } else { 0 };
    4 * 4 * params + len * (2 * 4 * obs_dim + 8 + 4 + 2 + priorities)
}

impl Dqn {
    /// Saves everything needed to resume training exactly: networks, optimizer,
    /// counters, replay memory, and the state of `rng` (the caller's generator).
    pub fn save_checkpoint(&self, dir: &Path, rng: &Rng) -> Result<()> {
        std::fs::create_dir_all(dir).map_err(|source| Error::Io {
            path: dir.to_path_buf(),
            source,
        })?;
        let n = self.online.num_params();
        let (parts, priorities, replay) = match &self.replay {
            Replay::Uniform(b) => {
                let parts = b.to_parts();
                let state = ReplayState {
                    prioritized: false,
                    capacity: parts.capacity,
                    position: parts.position,
                    len: parts.actions.len(),
                    max_priority: 1.0,
                    alpha: 0.0,
                    eps: 0.0,
                    stratified: false,
                };
                (parts, Vec::new(), state)
            }
            Replay::Prioritized(b) => {
                let p = b.to_parts();
                let state = ReplayState {
                    prioritized: true,
                    capacity: p.buffer.capacity,
                    position: p.buffer.position,
                    len: p.buffer.actions.len(),
                    max_priority: p.max_priority,
                    alpha: p.alpha,
                    eps: p.eps,
                    stratified: p.sampling == PrioritySampling::Stratified,
                };
                (p.buffer, p.priorities, state)
            }
        };
        let dim = parts.obs_dim;
        let len = parts.actions.len();
        let tensors = vec![
            (
                "online".to_string(),
                Raw::f32(self.online.params(), vec![n]),
            ),
            (
                "target".to_string(),
                Raw::f32(self.target.params(), vec![n]),
            ),
            ("adam.m".to_string(), Raw::f32(&self.optimizer.m, vec![n])),
            ("adam.v".to_string(), Raw::f32(&self.optimizer.v, vec![n])),
            (
                "replay.obs".to_string(),
                Raw::f32(&parts.obs, vec![len, dim]),
            ),
            (
                "replay.next_obs".to_string(),
                Raw::f32(&parts.next_obs, vec![len, dim]),
            ),
            (
                "replay.actions".to_string(),
                Raw::u64(parts.actions.iter().map(|&a| a as u64)),
            ),
            (
                "replay.rewards".to_string(),
                Raw::f32(&parts.rewards, vec![len]),
            ),
            (
                "replay.terminated".to_string(),
                Raw::flags(&parts.terminated),
            ),
            ("replay.truncated".to_string(), Raw::flags(&parts.truncated)),
            ("replay.priorities".to_string(), Raw::f64(&priorities)),
        ];
        let tensors_path = dir.join(CHECKPOINT_TENSORS);
        let bytes = serialize(&tensors, &tensors_path)?;
        write_atomically(&tensors_path, &bytes)?;
        let tensors_crc32c = Some(Crc32c::of(&bytes).to_string());

        let state = CheckpointState {
            format: FORMAT.into(),
            config: self.config.clone(),
            network: self.online.shape().clone(),
            steps: self.steps,
            updates: self.updates,
            target_updates: self.target_updates,
            epsilon: self.epsilon,
            adam_steps: self.optimizer.t,
            replay,
            rng: RngState::of(rng),
            tensors_crc32c,
        };
        let state_path = dir.join(CHECKPOINT_STATE);
        let json = serde_json::to_string_pretty(&state)
            .map_err(|e| format_err(&state_path, e.to_string()))?;
        write_atomically(&state_path, rl_io::seal_json(&json).as_bytes())
    }

    /// Restores an agent and the caller's generator from [`Dqn::save_checkpoint`].
    ///
    /// Refused, with the reason and the file, if either file does not match its
    /// checksum (the error gives both), the declared sizes exceed the agent's limits or
    /// disagree with the tensor file's length, a tensor is missing or of another shape,
    /// or a weight, moment, observation or reward is not finite.
    pub fn load_checkpoint(dir: &Path) -> Result<(Dqn, Rng)> {
        let state_path = dir.join(CHECKPOINT_STATE);
        let text = read_sealed_json(&state_path, "a DQN checkpoint's state")?;
        let state: CheckpointState = serde_json::from_str(&text)
            .map_err(|e| format_err(&state_path, format!("not a DQN checkpoint ({e})")))?;
        if state.format != FORMAT {
            return Err(format_err(
                &state_path,
                format!("format `{}`, expected `{FORMAT}`", state.format),
            ));
        }
        if !(0.0..=1.0).contains(&state.epsilon) {
            return Err(format_err(
                &state_path,
                format!("epsilon {} is not in [0, 1]", state.epsilon),
            ));
        }
        let recorded = match &state.tensors_crc32c {
            None => None,
            Some(hex) => Some(Crc32c::parse(hex).ok_or_else(|| {
                format_err(
                    &state_path,
                    format!("tensors_crc32c `{hex}` is not 8 hex digits"),
                )
            })?),
        };
        let r = &state.replay;
        if r.capacity != state.config.buffer_size || r.len > r.capacity {
            return Err(format_err(
                &state_path,
                format!(
                    "a replay memory of {} transitions in a capacity of {} does not fit buffer_size {}",
                    r.len, r.capacity, state.config.buffer_size
                ),
            ));
        }

        // The config, and so the capacity and the network, within the limits before
        // anything is allocated; then the tensor file no longer than they take.
        let mut agent = Dqn::new(
            state.config.clone(),
            state.network.obs_dim,
            state.network.n_actions,
        )?;
        if agent.online.shape() != &state.network {
            return Err(Error::NetworkShape {
                expected: agent.online.shape().to_string(),
                found: state.network.to_string(),
            });
        }
        let n = agent.online.num_params();
        let tensors_path = dir.join(CHECKPOINT_TENSORS);
        let max = tensor_bytes(n, r.len, state.network.obs_dim, r.prioritized)
            + u128::from(MAX_HEADER_BYTES);
        let bytes = read_bounded(
            &tensors_path,
            u64::try_from(max).unwrap_or(u64::MAX),
            "the checkpoint its checkpoint.json describes",
        )?;
        // Without the file's checksum (a checkpoint written before they were recorded),
        // its tensors' own are still checked if it has them, and it is warned about if not.
        if let Some(expected) = recorded {
            rl_io::verify(&tensors_path, "", &bytes, expected)?;
        }
        let file = Tensors::parse(&bytes, &tensors_path)?;
        let read = |name: &str, dtype: Dtype, len: usize| read_tensor(&file, name, dtype, len);
        let finite = |name: &str, len: usize| -> Result<Vec<f32>> {
            finite_f32s(read(name, Dtype::F32, len)?, &tensors_path, name)
        };
        agent
            .online
            .params_mut()
            .copy_from_slice(&finite("online", n)?);
        agent
            .target
            .params_mut()
            .copy_from_slice(&finite("target", n)?);
        agent.optimizer.m = finite("adam.m", n)?;
        agent.optimizer.v = finite("adam.v", n)?;
        if let Some((index, &value)) = agent
            .optimizer
            .v
            .iter()
            .enumerate()
            .find(|(_, v)| **v < 0.0)
        {
            return Err(format_err(
                &tensors_path,
                format!(
                    "tensor `adam.v` holds {value} at index {index}, but second moments are >= 0"
                ),
            ));
        }
        agent.optimizer.t = state.adam_steps;

        let r = &state.replay;
        let dim = state.network.obs_dim;
        let parts = ReplayParts {
            capacity: r.capacity,
            obs_dim: dim,
            position: r.position,
            obs: finite("replay.obs", r.len * dim)?,
            next_obs: finite("replay.next_obs", r.len * dim)?,
            actions: read("replay.actions", Dtype::U64, r.len)?
                .chunks_exact(8)
                .map(|b| u64::from_le_bytes(b.try_into().expect("8 bytes")) as usize)
                .collect(),
            rewards: finite("replay.rewards", r.len)?,
            terminated: read("replay.terminated", Dtype::U8, r.len)?
                .iter()
                .map(|&b| b != 0)
                .collect(),
            truncated: read("replay.truncated", Dtype::U8, r.len)?
                .iter()
                .map(|&b| b != 0)
                .collect(),
        };
        if let Some(&bad) = parts
            .actions
            .iter()
            .find(|&&a| a >= state.network.n_actions)
        {
            return Err(format_err(
                &tensors_path,
                format!("stored action {bad} is out of range"),
            ));
        }
        agent.replay = if r.prioritized {
            let sampling = if r.stratified {
                PrioritySampling::Stratified
            } else {
                PrioritySampling::Independent
            };
            Replay::Prioritized(PrioritizedReplayBuffer::from_parts(PrioritizedParts {
                buffer: parts,
                priorities: f64s(read("replay.priorities", Dtype::F64, r.len)?),
                max_priority: r.max_priority,
                alpha: r.alpha,
                eps: r.eps,
                sampling,
            })?)
        } else {
            Replay::Uniform(ReplayBuffer::from_parts(parts)?)
        };
        agent.steps = state.steps;
        agent.updates = state.updates;
        agent.target_updates = state.target_updates;
        agent.epsilon = state.epsilon;

        let rng = state.rng.to_rng(&state_path)?;
        Ok((agent, rng))
    }
}
