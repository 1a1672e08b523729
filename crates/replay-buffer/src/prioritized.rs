//! Proportional prioritized replay (Schaul et al. 2016), as Stable-Baselines 2 offered it.

use crate::size::trees_bytes;
use crate::tree::{MinTree, SumTree};
use crate::{Batch, Bytes, Error, MAX_BYTES, ReplayBuffer, ReplayParts, Result, Transition};
use rand::RngExt;
use rl_core::Rng;

/// Stable-Baselines 2's `prioritized_replay_alpha`: how strongly priorities skew sampling.
pub const DEFAULT_ALPHA: f64 = 0.6;
/// Stable-Baselines 2's `prioritized_replay_beta0`: the importance-sampling exponent at the start.
pub const DEFAULT_BETA0: f64 = 0.4;
/// Stable-Baselines 2's `prioritized_replay_eps`: added to |TD error| so no priority is zero.
pub const DEFAULT_EPS: f64 = 1e-6;

/// How the `batch_size` prefix-sum masses of one batch are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PrioritySampling {
    /// Each mass independently uniform in `[0, total)`: what Stable-Baselines 2.10
    /// (`PrioritizedReplayBuffer._sample_proportional`) and OpenAI baselines do.
    #[default]
    Independent,
    /// The total split into `batch_size` equal segments, one mass uniform in each:
    /// `mass_i = (i + u_i) * total / batch_size`, the scheme of Schaul et al.
    /// (2016, appendix B.2.1) and of earlier forks of the baselines code.
    Stratified,
}

/// A ring buffer whose samples are drawn in proportion to `priority^alpha`.
///
/// The scheme, as in Stable-Baselines 2 (`stable_baselines/common/buffers.py`):
/// - a new transition gets the largest priority seen so far (1.0 at first), so
///   that it is replayed at least about once;
/// - sampling finds, for each of the batch's masses (see [`PrioritySampling`]),
///   the leaf of the sum tree where the running sum of `p^alpha` first exceeds
///   the mass: slot `i` is drawn with probability `P(i) = p_i^alpha / sum_k p_k^alpha`;
/// - the importance-sampling weight of a draw is `(N * P(i))^(-beta)`,
///   divided by the largest weight any stored transition could get,
///   `(N * P_min)^(-beta)`, which the min tree gives; `N` is the number stored;
/// - after a gradient step the learner calls [`PrioritizedReplayBuffer::update_priorities`]
///   with the TD errors; the new priority is `|delta| + eps`.
///
/// `beta` is passed to each sample: the learner anneals it linearly from
/// `beta0` to 1 over training, as Stable-Baselines 2 does with a
/// `LinearSchedule` over `total_timesteps`.
///
/// One deliberate difference: Stable-Baselines 2 takes the total mass as
/// `sum(0, len - 1)` with an exclusive end, which leaves the highest stored
/// slot out of every draw. Here the total covers every stored transition.
#[derive(Debug, Clone, PartialEq)]
pub struct PrioritizedReplayBuffer {
    buffer: ReplayBuffer,
    alpha: f64,
    eps: f64,
    max_priority: f64,
    sampling: PrioritySampling,
    sum_tree: SumTree,
    min_tree: MinTree,
}

/// The raw contents of a [`PrioritizedReplayBuffer`], for checkpoints.
#[derive(Debug, Clone, PartialEq)]
pub struct PrioritizedParts {
    /// The transitions.
    pub buffer: ReplayParts,
    /// Priorities before the `alpha` exponent, one per stored transition.
    pub priorities: Vec<f64>,
    /// The largest priority seen so far.
    pub max_priority: f64,
    /// Priority exponent.
    pub alpha: f64,
    /// Priority offset.
    pub eps: f64,
    /// Sampling scheme.
    pub sampling: PrioritySampling,
}

impl PrioritizedReplayBuffer {
    /// An empty buffer; `alpha >= 0` and `eps > 0`. Its priority trees are allocated at
    /// once, so a capacity whose full buffer would take more than [`MAX_BYTES`] is
    /// refused before anything is allocated.
    pub fn new(capacity: usize, obs_dim: usize, alpha: f64, eps: f64) -> Result<Self> {
        let needed = Self::bytes_when_full(capacity, obs_dim);
        if needed > MAX_BYTES {
            return Err(Error::TooLarge {
                capacity,
                obs_dim,
                extra: " with priority trees",
                needed,
                limit: MAX_BYTES,
            });
        }
        let buffer = ReplayBuffer::new(capacity, obs_dim)?;
        if !(alpha.is_finite() && alpha >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "alpha",
                value: alpha.to_string(),
                allowed: "finite numbers >= 0",
            });
        }
        if !(eps.is_finite() && eps > 0.0) {
            return Err(Error::InvalidParameter {
                name: "eps",
                value: eps.to_string(),
                allowed: "finite numbers > 0",
            });
        }
        Ok(PrioritizedReplayBuffer {
            buffer,
            alpha,
            eps,
            max_priority: 1.0,
            sampling: PrioritySampling::default(),
            sum_tree: SumTree::new(capacity),
            min_tree: MinTree::new(capacity),
        })
    }

    /// The memory a buffer of `capacity` transitions of `obs_dim` floats takes when full,
    /// its priority trees included.
    pub fn bytes_when_full(capacity: usize, obs_dim: usize) -> Bytes {
        Bytes(
            ReplayBuffer::bytes_when_full(capacity, obs_dim)
                .0
                .saturating_add(trees_bytes(capacity)),
        )
    }

    /// The same buffer drawing its masses with `sampling`.
    pub fn with_sampling(mut self, sampling: PrioritySampling) -> Self {
        self.sampling = sampling;
        self
    }

    /// The transitions, for reading.
    pub fn buffer(&self) -> &ReplayBuffer {
        &self.buffer
    }

    /// Number of transitions held.
    pub fn len(&self) -> usize {
        self.buffer.len()
    }

    /// Whether no transition is held.
    pub fn is_empty(&self) -> bool {
        self.buffer.is_empty()
    }

    /// Maximum number of transitions held.
    pub fn capacity(&self) -> usize {
        self.buffer.capacity()
    }

    /// The priority exponent.
    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    /// The largest priority seen so far (new transitions get it).
    pub fn max_priority(&self) -> f64 {
        self.max_priority
    }

    /// `p^alpha` of the transition in `slot` (0 for an empty slot).
    pub fn scaled_priority(&self, slot: usize) -> f64 {
        if slot < self.sum_tree.leaves() {
            self.sum_tree.get(slot)
        } else {
            0.0
        }
    }

    /// The sum of `p^alpha` over the stored transitions.
    pub fn total_priority(&self) -> f64 {
        self.sum_tree.total()
    }

    /// The smallest `p^alpha` among the stored transitions (`+inf` when empty).
    pub fn min_priority(&self) -> f64 {
        self.min_tree.min()
    }

    /// Stores a transition with the largest priority so far; returns its slot.
    pub fn push(&mut self, transition: Transition<'_>) -> Result<usize> {
        let slot = self.buffer.push(transition)?;
        let scaled = self.max_priority.powf(self.alpha);
        self.sum_tree.set(slot, scaled);
        self.min_tree.set(slot, scaled);
        Ok(slot)
    }

    /// Draws `batch_size` transitions in proportion to their priorities, with
    /// importance-sampling exponent `beta` (in `[0, 1]`).
    pub fn sample_into(
        &self,
        batch: &mut Batch,
        batch_size: usize,
        beta: f64,
        rng: &mut Rng,
    ) -> Result<()> {
        self.buffer.check_sample(batch_size)?;
        if !(0.0..=1.0).contains(&beta) {
            return Err(Error::InvalidParameter {
                name: "beta",
                value: beta.to_string(),
                allowed: "numbers in [0, 1]",
            });
        }
        batch.begin(batch_size, self.buffer.obs_dim());
        let total = self.sum_tree.total();
        let n = self.buffer.len() as f64;
        let p_min = self.min_tree.min() / total;
        let max_weight = (p_min * n).powf(-beta);
        let segment = total / batch_size as f64;
        for i in 0..batch_size {
            let u: f64 = rng.random();
            let mass = match self.sampling {
                PrioritySampling::Independent => u * total,
                PrioritySampling::Stratified => (i as f64 + u) * segment,
            };
            let slot = self
                .sum_tree
                .find_prefix_sum(mass)
                .min(self.buffer.len() - 1);
            let p_sample = self.sum_tree.get(slot) / total;
            let weight = (p_sample * n).powf(-beta) / max_weight;
            self.buffer.copy_row_into(batch, slot, weight as f32);
        }
        Ok(())
    }

    /// Sets the priority of each slot in `indices` to `|td_error| + eps`.
    ///
    /// Nothing changes if any index or error is invalid.
    pub fn update_priorities(&mut self, indices: &[usize], td_errors: &[f32]) -> Result<()> {
        if indices.len() != td_errors.len() {
            return Err(Error::LengthMismatch {
                indices: indices.len(),
                td_errors: td_errors.len(),
            });
        }
        for (&index, &value) in indices.iter().zip(td_errors) {
            if index >= self.buffer.len() {
                return Err(Error::IndexOutOfRange {
                    index,
                    len: self.buffer.len(),
                });
            }
            if !value.is_finite() {
                return Err(Error::NonFiniteTdError { index, value });
            }
        }
        for (&index, &value) in indices.iter().zip(td_errors) {
            let priority = f64::from(value.abs()) + self.eps;
            let scaled = priority.powf(self.alpha);
            self.sum_tree.set(index, scaled);
            self.min_tree.set(index, scaled);
            self.max_priority = self.max_priority.max(priority);
        }
        Ok(())
    }

    /// The raw contents, for a checkpoint.
    pub fn to_parts(&self) -> PrioritizedParts {
        let inverse = if self.alpha == 0.0 {
            0.0
        } else {
            1.0 / self.alpha
        };
        PrioritizedParts {
            buffer: self.buffer.to_parts(),
            priorities: (0..self.buffer.len())
                .map(|slot| {
                    if self.alpha == 0.0 {
                        1.0
                    } else {
                        self.sum_tree.get(slot).powf(inverse)
                    }
                })
                .collect(),
            max_priority: self.max_priority,
            alpha: self.alpha,
            eps: self.eps,
            sampling: self.sampling,
        }
    }

    /// Rebuilds a buffer from [`PrioritizedReplayBuffer::to_parts`].
    pub fn from_parts(parts: PrioritizedParts) -> Result<Self> {
        let capacity = parts.buffer.capacity;
        let obs_dim = parts.buffer.obs_dim;
        let mut rebuilt = PrioritizedReplayBuffer::new(capacity, obs_dim, parts.alpha, parts.eps)?
            .with_sampling(parts.sampling);
        let buffer = ReplayBuffer::from_parts(parts.buffer)?;
        if parts.priorities.len() != buffer.len() {
            return Err(Error::Parts(format!(
                "{} priorities for {} transitions",
                parts.priorities.len(),
                buffer.len()
            )));
        }
        if let Some(bad) = parts
            .priorities
            .iter()
            .chain(std::iter::once(&parts.max_priority))
            .find(|p| !(p.is_finite() && **p > 0.0))
        {
            return Err(Error::Parts(format!(
                "priority {bad} is not a finite positive number"
            )));
        }
        for (slot, &p) in parts.priorities.iter().enumerate() {
            let scaled = p.powf(parts.alpha);
            rebuilt.sum_tree.set(slot, scaled);
            rebuilt.min_tree.set(slot, scaled);
        }
        rebuilt.buffer = buffer;
        rebuilt.max_priority = parts.max_priority;
        Ok(rebuilt)
    }
}
