//! The reusable batch a buffer samples into, laid out for the learner.

/// A sampled minibatch, stored flat and reused from update to update.
///
/// `obs` and `next_obs` are row-major `[len, obs_dim]` matrices, ready to be
/// the left operand of a network's first matrix product. `dones` is 1.0
/// where the stored transition is terminal (the learner does not bootstrap
/// from it) and 0.0 otherwise; `weights` are the importance-sampling
/// weights (all 1.0 for uniform sampling); `indices` are the buffer slots,
/// to hand back to `update_priorities`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Batch {
    /// Length of one observation.
    pub obs_dim: usize,
    /// Observations, `len * obs_dim` floats.
    pub obs: Vec<f32>,
    /// Actions, one per row.
    pub actions: Vec<usize>,
    /// Rewards, one per row.
    pub rewards: Vec<f32>,
    /// Next observations, `len * obs_dim` floats.
    pub next_obs: Vec<f32>,
    /// 1.0 where the transition is terminal, else 0.0.
    pub dones: Vec<f32>,
    /// Buffer slots the rows came from.
    pub indices: Vec<usize>,
    /// Importance-sampling weights, normalised so that the largest possible is 1.
    pub weights: Vec<f32>,
}

impl Batch {
    /// An empty batch with room for `batch_size` rows of `obs_dim` floats.
    pub fn new(batch_size: usize, obs_dim: usize) -> Self {
        Batch {
            obs_dim,
            obs: Vec::with_capacity(batch_size * obs_dim),
            actions: Vec::with_capacity(batch_size),
            rewards: Vec::with_capacity(batch_size),
            next_obs: Vec::with_capacity(batch_size * obs_dim),
            dones: Vec::with_capacity(batch_size),
            indices: Vec::with_capacity(batch_size),
            weights: Vec::with_capacity(batch_size),
        }
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.actions.len()
    }

    /// Whether the batch has no rows.
    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
    }

    /// Clears the rows, keeping the allocations, before a new sample.
    pub(crate) fn begin(&mut self, batch_size: usize, obs_dim: usize) {
        self.obs_dim = obs_dim;
        self.obs.clear();
        self.next_obs.clear();
        self.actions.clear();
        self.rewards.clear();
        self.dones.clear();
        self.indices.clear();
        self.weights.clear();
        self.obs.reserve(batch_size * obs_dim);
        self.next_obs.reserve(batch_size * obs_dim);
        self.actions.reserve(batch_size);
        self.rewards.reserve(batch_size);
        self.dones.reserve(batch_size);
        self.indices.reserve(batch_size);
        self.weights.reserve(batch_size);
    }
}
