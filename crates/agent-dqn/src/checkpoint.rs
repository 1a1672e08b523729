//! Checkpoints for resuming training: both networks, Adam's moments, the counters, the replay memory and the caller's generator.
//!
//! A checkpoint directory holds `checkpoint.safetensors` (flat tensors:
//! `online`, `target`, `adam.m`, `adam.v`, and `replay.*` for the stored
//! transitions) and `checkpoint.json` (config, network shape, counters,
//! epsilon, Adam's step count, the replay ring's position and priorities'
//! scalars, and the generator's seed, stream and word position). Both files
//! are written under temporary names and renamed into place.

use crate::agent::Replay;
use crate::io::{Raw, serialize, write_atomically};
use crate::network::{NetworkShape, QNetwork};
use crate::{Dqn, DqnConfig, Error, Result};
use rand::SeedableRng;
use replay_buffer::{
    PrioritizedParts, PrioritizedReplayBuffer, PrioritySampling, ReplayBuffer, ReplayParts,
};
use rl_core::Rng;
use safetensors::Dtype;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// File name of a checkpoint's tensors.
pub const CHECKPOINT_TENSORS: &str = "checkpoint.safetensors";
/// File name of a checkpoint's scalars.
pub const CHECKPOINT_STATE: &str = "checkpoint.json";
const FORMAT: &str = "agent-dqn/checkpoint-v1";

#[derive(Debug, Serialize, Deserialize)]
struct RngState {
    seed: [u8; 32],
    stream: u64,
    /// A `u128`, as a decimal string (JSON numbers are not that wide).
    word_pos: String,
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
}

fn format_err(path: &Path, message: String) -> Error {
    Error::Format {
        path: path.to_path_buf(),
        message,
    }
}

/// Reads one tensor of `dtype` and `len` elements, or says why not.
fn read_tensor<'a>(
    file: &'a safetensors::SafeTensors<'a>,
    path: &Path,
    name: &str,
    dtype: Dtype,
    len: usize,
) -> Result<&'a [u8]> {
    let view = file.tensor(name).map_err(|_| Error::MissingTensor {
        name: name.into(),
        path: path.to_path_buf(),
    })?;
    if view.dtype() != dtype {
        return Err(format_err(
            path,
            format!(
                "tensor `{name}` has dtype {:?}, expected {dtype:?}",
                view.dtype()
            ),
        ));
    }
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

fn f32s(bytes: &[u8]) -> Vec<f32> {
    bytes
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect()
}

fn f64s(bytes: &[u8]) -> Vec<f64> {
    bytes
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes")))
        .collect()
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
            rng: RngState {
                seed: rng.get_seed(),
                stream: rng.get_stream(),
                word_pos: rng.get_word_pos().to_string(),
            },
        };
        let state_path = dir.join(CHECKPOINT_STATE);
        let json = serde_json::to_string_pretty(&state)
            .map_err(|e| format_err(&state_path, e.to_string()))?;
        write_atomically(&state_path, json.as_bytes())
    }

    /// Restores an agent and the caller's generator from [`Dqn::save_checkpoint`].
    pub fn load_checkpoint(dir: &Path) -> Result<(Dqn, Rng)> {
        let state_path = dir.join(CHECKPOINT_STATE);
        let text = std::fs::read_to_string(&state_path).map_err(|source| Error::Io {
            path: state_path.clone(),
            source,
        })?;
        let state: CheckpointState = serde_json::from_str(&text)
            .map_err(|e| format_err(&state_path, format!("not a DQN checkpoint ({e})")))?;
        if state.format != FORMAT {
            return Err(format_err(
                &state_path,
                format!("format `{}`, expected `{FORMAT}`", state.format),
            ));
        }
        let tensors_path = dir.join(CHECKPOINT_TENSORS);
        let bytes = std::fs::read(&tensors_path).map_err(|source| Error::Io {
            path: tensors_path.clone(),
            source,
        })?;
        let file = safetensors::SafeTensors::deserialize(&bytes).map_err(|e| {
            format_err(&tensors_path, format!("not a valid safetensors file ({e})"))
        })?;

        let mut agent = Dqn::new(state.config, state.network.obs_dim, state.network.n_actions)?;
        if agent.online.shape() != &state.network {
            return Err(Error::NetworkShape {
                expected: agent.online.shape().to_string(),
                found: state.network.to_string(),
            });
        }
        let n = agent.online.num_params();
        let read = |name: &str, dtype: Dtype, len: usize| {
            read_tensor(&file, &tensors_path, name, dtype, len)
        };
        let load_net = |net: &mut QNetwork, name: &str| -> Result<()> {
            net.params_mut()
                .copy_from_slice(&f32s(read(name, Dtype::F32, n)?));
            Ok(())
        };
        load_net(&mut agent.online, "online")?;
        load_net(&mut agent.target, "target")?;
        agent.optimizer.m = f32s(read("adam.m", Dtype::F32, n)?);
        agent.optimizer.v = f32s(read("adam.v", Dtype::F32, n)?);
        agent.optimizer.t = state.adam_steps;

        let r = &state.replay;
        let dim = state.network.obs_dim;
        let parts = ReplayParts {
            capacity: r.capacity,
            obs_dim: dim,
            position: r.position,
            obs: f32s(read("replay.obs", Dtype::F32, r.len * dim)?),
            next_obs: f32s(read("replay.next_obs", Dtype::F32, r.len * dim)?),
            actions: read("replay.actions", Dtype::U64, r.len)?
                .chunks_exact(8)
                .map(|b| u64::from_le_bytes(b.try_into().expect("8 bytes")) as usize)
                .collect(),
            rewards: f32s(read("replay.rewards", Dtype::F32, r.len)?),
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

        let word_pos: u128 = state.rng.word_pos.parse().map_err(|_| {
            format_err(
                &state_path,
                format!("rng word_pos `{}` is not an integer", state.rng.word_pos),
            )
        })?;
        let mut rng = Rng::from_seed(state.rng.seed);
        rng.set_stream(state.rng.stream);
        rng.set_word_pos(word_pos);
        Ok((agent, rng))
    }
}
