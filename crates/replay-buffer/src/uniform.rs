//! The uniform ring buffer: transitions stored flat, one contiguous vector per field.

use crate::size::transition_bytes;
use crate::{Batch, Bytes, Error, MAX_BYTES, Result};
use rand::RngExt;
use rl_core::Rng;

/// A fixed-capacity ring buffer of transitions with uniform sampling.
///
/// Every field lives in its own contiguous vector (`obs` holds
/// `capacity * obs_dim` floats, row after row), so a sampled batch is a few
/// row copies straight into the layout a learner feeds to its network.
/// Once full, each push overwrites the oldest transition, as the replay
/// memories of the DQN papers and of Stable-Baselines do.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayBuffer {
    capacity: usize,
    obs_dim: usize,
    /// Next slot to write; equals `len` until the buffer is full.
    position: usize,
    len: usize,
    obs: Vec<f32>,
    next_obs: Vec<f32>,
    actions: Vec<usize>,
    rewards: Vec<f32>,
    terminated: Vec<bool>,
    truncated: Vec<bool>,
}

/// One transition, its observations borrowed: what [`ReplayBuffer::push`] stores and
/// [`ReplayBuffer::get`] returns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transition<'a> {
    /// Observation the action was taken in.
    pub obs: &'a [f32],
    /// Action taken.
    pub action: usize,
    /// Reward received.
    pub reward: f32,
    /// Observation reached.
    pub next_obs: &'a [f32],
    /// Whether `next_obs` is terminal (no bootstrapping from it).
    pub terminated: bool,
    /// Whether the episode was cut by a time limit at `next_obs`.
    pub truncated: bool,
}

/// The raw contents of a [`ReplayBuffer`], for checkpoints.
///
/// Rows are in storage order (slot 0 first), not in age order; `position`
/// is the next slot to be written, so the oldest transition of a full
/// buffer is at `position`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ReplayParts {
    /// Maximum number of transitions.
    pub capacity: usize,
    /// Length of one observation.
    pub obs_dim: usize,
    /// Next slot to write.
    pub position: usize,
    /// Observations, `len * obs_dim` floats.
    pub obs: Vec<f32>,
    /// Next observations, `len * obs_dim` floats.
    pub next_obs: Vec<f32>,
    /// Actions, `len` entries.
    pub actions: Vec<usize>,
    /// Rewards, `len` entries.
    pub rewards: Vec<f32>,
    /// Terminal flags, `len` entries.
    pub terminated: Vec<bool>,
    /// Truncation flags, `len` entries.
    pub truncated: Vec<bool>,
}

impl ReplayBuffer {
    /// An empty buffer for `capacity` transitions of observations of length `obs_dim`.
    ///
    /// Memory grows as transitions arrive, so a large capacity costs nothing
    /// until it is used; a capacity whose full buffer would take more than
    /// [`MAX_BYTES`] is refused all the same, before it fills the memory.
    pub fn new(capacity: usize, obs_dim: usize) -> Result<Self> {
        if capacity == 0 {
            return Err(Error::InvalidParameter {
                name: "capacity",
                value: capacity.to_string(),
                allowed: "integers >= 1",
            });
        }
        if obs_dim == 0 {
            return Err(Error::InvalidParameter {
                name: "obs_dim",
                value: obs_dim.to_string(),
                allowed: "integers >= 1",
            });
        }
        let needed = Self::bytes_when_full(capacity, obs_dim);
        if needed > MAX_BYTES {
            return Err(Error::TooLarge {
                capacity,
                obs_dim,
                extra: "",
                needed,
                limit: MAX_BYTES,
            });
        }
        Ok(ReplayBuffer {
            capacity,
            obs_dim,
            position: 0,
            len: 0,
            obs: Vec::new(),
            next_obs: Vec::new(),
            actions: Vec::new(),
            rewards: Vec::new(),
            terminated: Vec::new(),
            truncated: Vec::new(),
        })
    }

    /// The memory a buffer of `capacity` transitions of `obs_dim` floats takes when full.
    pub fn bytes_when_full(capacity: usize, obs_dim: usize) -> Bytes {
        Bytes((capacity as u128).saturating_mul(transition_bytes(obs_dim)))
    }

    /// Maximum number of transitions held.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Length of one observation.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// Number of transitions held.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether no transition is held.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Whether the next push overwrites the oldest transition.
    pub fn is_full(&self) -> bool {
        self.len == self.capacity
    }

    /// The slot the next push writes to.
    pub fn position(&self) -> usize {
        self.position
    }

    /// Stores a transition, overwriting the oldest one when full; returns its slot.
    ///
    /// The transition's slices are copied into the buffer's own rows, once.
    pub fn push(&mut self, transition: Transition<'_>) -> Result<usize> {
        let Transition {
            obs,
            action,
            reward,
            next_obs,
            terminated,
            truncated,
        } = transition;
        self.check_obs("obs", obs)?;
        self.check_obs("next_obs", next_obs)?;
        check_finite("obs", obs)?;
        check_finite("next_obs", next_obs)?;
        check_finite("reward", &[reward])?;
        let slot = self.position;
        if self.len < self.capacity {
            self.obs.extend_from_slice(obs);
            self.next_obs.extend_from_slice(next_obs);
            self.actions.push(action);
            self.rewards.push(reward);
            self.terminated.push(terminated);
            self.truncated.push(truncated);
            self.len += 1;
        } else {
            let row = slot * self.obs_dim..(slot + 1) * self.obs_dim;
            self.obs[row.clone()].copy_from_slice(obs);
            self.next_obs[row].copy_from_slice(next_obs);
            self.actions[slot] = action;
            self.rewards[slot] = reward;
            self.terminated[slot] = terminated;
            self.truncated[slot] = truncated;
        }
        self.position = (slot + 1) % self.capacity;
        Ok(slot)
    }

    fn check_obs(&self, field: &'static str, obs: &[f32]) -> Result<()> {
        if obs.len() == self.obs_dim {
            Ok(())
        } else {
            Err(Error::ObsLength {
                field,
                expected: self.obs_dim,
                got: obs.len(),
            })
        }
    }

    /// The transition in `slot`, if one is stored there.
    pub fn get(&self, slot: usize) -> Option<Transition<'_>> {
        if slot >= self.len {
            return None;
        }
        let row = slot * self.obs_dim..(slot + 1) * self.obs_dim;
        Some(Transition {
            obs: &self.obs[row.clone()],
            action: self.actions[slot],
            reward: self.rewards[slot],
            next_obs: &self.next_obs[row],
            terminated: self.terminated[slot],
            truncated: self.truncated[slot],
        })
    }

    /// Draws `batch_size` transitions uniformly with replacement into `batch`.
    ///
    /// Each index is `uniform(0, len)`, as Stable-Baselines 2 and 3 draw them.
    /// All weights are 1. `batch` keeps its allocations from call to call.
    pub fn sample_into(&self, batch: &mut Batch, batch_size: usize, rng: &mut Rng) -> Result<()> {
        self.check_sample(batch_size)?;
        batch.begin(batch_size, self.obs_dim);
        for _ in 0..batch_size {
            let slot = rng.random_range(0..self.len);
            self.copy_row_into(batch, slot, 1.0);
        }
        Ok(())
    }

    pub(crate) fn check_sample(&self, batch_size: usize) -> Result<()> {
        if self.len == 0 {
            return Err(Error::Empty);
        }
        if batch_size == 0 {
            return Err(Error::InvalidParameter {
                name: "batch_size",
                value: batch_size.to_string(),
                allowed: "integers >= 1",
            });
        }
        Ok(())
    }

    /// Appends the transition in `slot` to `batch`.
    pub(crate) fn copy_row_into(&self, batch: &mut Batch, slot: usize, weight: f32) {
        let row = slot * self.obs_dim..(slot + 1) * self.obs_dim;
        batch.obs.extend_from_slice(&self.obs[row.clone()]);
        batch.next_obs.extend_from_slice(&self.next_obs[row]);
        batch.actions.push(self.actions[slot]);
        batch.rewards.push(self.rewards[slot]);
        batch
            .dones
            .push(if self.terminated[slot] { 1.0 } else { 0.0 });
        batch.indices.push(slot);
        batch.weights.push(weight);
    }

    /// The raw contents, for a checkpoint.
    pub fn to_parts(&self) -> ReplayParts {
        ReplayParts {
            capacity: self.capacity,
            obs_dim: self.obs_dim,
            position: self.position,
            obs: self.obs.clone(),
            next_obs: self.next_obs.clone(),
            actions: self.actions.clone(),
            rewards: self.rewards.clone(),
            terminated: self.terminated.clone(),
            truncated: self.truncated.clone(),
        }
    }

    /// Rebuilds a buffer from [`ReplayBuffer::to_parts`], checking that every field agrees.
    pub fn from_parts(parts: ReplayParts) -> Result<Self> {
        let mut empty = ReplayBuffer::new(parts.capacity, parts.obs_dim)?;
        let len = parts.actions.len();
        let fail = |what: String| Err(Error::Parts(what));
        if len > parts.capacity {
            return fail(format!(
                "{len} actions exceed the capacity {}",
                parts.capacity
            ));
        }
        for (name, got) in [("obs", parts.obs.len()), ("next_obs", parts.next_obs.len())] {
            if got != len * parts.obs_dim {
                return fail(format!(
                    "{name} has {got} floats, expected {len} rows of {} = {}",
                    parts.obs_dim,
                    len * parts.obs_dim
                ));
            }
        }
        for (name, got) in [
            ("rewards", parts.rewards.len()),
            ("terminated", parts.terminated.len()),
            ("truncated", parts.truncated.len()),
        ] {
            if got != len {
                return fail(format!("{name} has {got} entries, expected {len}"));
            }
        }
        for (name, values) in [
            ("obs", &parts.obs),
            ("next_obs", &parts.next_obs),
            ("rewards", &parts.rewards),
        ] {
            if let Some((i, v)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return fail(format!("{name}[{i}] = {v} is not finite"));
            }
        }
        let expected_position = if len < parts.capacity {
            len
        } else {
            parts.position
        };
        if parts.position != expected_position || parts.position >= parts.capacity {
            return fail(format!(
                "position {} is inconsistent with {len} stored transitions and capacity {}",
                parts.position, parts.capacity
            ));
        }
        empty.position = parts.position;
        empty.len = len;
        empty.obs = parts.obs;
        empty.next_obs = parts.next_obs;
        empty.actions = parts.actions;
        empty.rewards = parts.rewards;
        empty.terminated = parts.terminated;
        empty.truncated = parts.truncated;
        Ok(empty)
    }
}

/// Refuses a NaN or infinite entry of `values`: one would make every batch that draws
/// it, and then the whole network, NaN.
fn check_finite(field: &'static str, values: &[f32]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(index) => Err(Error::NonFinite {
            field,
            index,
            value: values[index],
        }),
    }
}
