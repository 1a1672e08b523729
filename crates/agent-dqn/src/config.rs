//! Every DQN hyperparameter in one struct, with the study's and Stable-Baselines' presets.

use crate::attention::Encoder;
use crate::network::NetworkShape;
use crate::{Error, Result};
use replay_buffer::{Bytes, PrioritizedReplayBuffer, ReplayBuffer};
use serde::{Deserialize, Serialize};

/// The most memory one agent may take: 1 GiB, its replay memory, networks, optimiser
/// and update buffers together, so that several seeds train side by side on an ordinary
/// machine and a fuzzer loading checkpoints stays under libFuzzer's 2 GB. It is split
/// into [`replay_buffer::MAX_BYTES`] (512 MiB) for the replay memory when full, five
/// arrays of [`MAX_NETWORK_PARAMS`] `f32`s (320 MiB) and [`MAX_UPDATE_BYTES`] (64 MiB).
pub const MAX_AGENT_BYTES: Bytes = Bytes(1 << 30);

/// The most parameters a Q-network may have: 2^24 (16.8 million, 64 MiB of `f32`).
/// The agent holds five arrays of this size (the online and the target network, the
/// gradient, Adam's two moments), 320 MiB; the study's largest network has 150,000.
pub const MAX_NETWORK_PARAMS: u128 = 1 << 24;

/// The most hidden layers a network may have: 64. Plain ReLU stacks this deep no longer
/// train without residual connections or normalisation, which these networks have not;
/// each layer also costs a few allocations per pass.
pub const MAX_HIDDEN_LAYERS: usize = 64;

/// The most memory the buffers of one update may take: 64 MiB for the sampled batch and
/// every layer's activations of it, forward and backward (at batch 64, the study's
/// networks take about 1 MiB).
pub const MAX_UPDATE_BYTES: Bytes = Bytes(64 << 20);

/// The most work of one training round, `gradient_steps` updates of `batch_size` rows
/// through the network's parameters: 2^38 parameter-rows. An update runs at about
/// 1.1e10 parameter-rows per second on one core here (64 rows through 150,000
/// parameters in 0.9 ms), so a round takes at most about 25 s, between two environment
/// steps the caller cannot interrupt.
///
/// `train_freq`, `learning_starts`, `target_update_interval` and `total_timesteps`
/// size neither memory nor a round's time: they say when training happens, not how
/// much of it (a large `train_freq` trains less), so they have no limit.
pub const MAX_ROUND_WORK: u128 = 1 << 38;

const _: () = assert!(
    replay_buffer::MAX_BYTES.0 + 5 * 4 * MAX_NETWORK_PARAMS + MAX_UPDATE_BYTES.0
        <= MAX_AGENT_BYTES.0
);

/// The regression loss on the temporal-difference error `delta = Q(s, a) - y`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Loss {
    /// Mean of `delta^2` over the batch (PyTorch's `mse_loss`).
    ///
    /// Keras' `mse` on the whole output vector, as the study's code fits it
    /// (the other actions' targets equal their predictions), is this divided
    /// by the number of actions; Adam is invariant to that constant factor.
    Mse,
    /// Mean of the Huber loss with delta 1 (`smooth_l1_loss`; Stable-Baselines'
    /// `huber_loss`): `delta^2 / 2` for `|delta| < 1`, else `|delta| - 1/2`.
    Huber,
}

/// How the exploration rate epsilon evolves.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Exploration {
    /// Starts at `start`; after every gradient step `epsilon = max(end, epsilon * decay)`,
    /// as the study's CartPole code does after every replay.
    Multiplicative {
        /// Initial epsilon.
        start: f64,
        /// Floor.
        end: f64,
        /// Factor applied after each gradient step, in (0, 1].
        decay: f64,
    },
    /// Linear from `start` to `end` over the first `fraction * total_timesteps`
    /// environment steps, then constant (Stable-Baselines' `LinearSchedule`).
    Linear {
        /// Initial epsilon.
        start: f64,
        /// Final epsilon.
        end: f64,
        /// Fraction of `total_timesteps` over which epsilon falls, in (0, 1].
        fraction: f64,
    },
}

/// How gradient clipping measures the norm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ClipScope {
    /// One norm over all parameters (`torch.nn.utils.clip_grad_norm_`, Stable-Baselines3).
    Global,
    /// Each weight and bias tensor clipped to the norm on its own
    /// (`tf.clip_by_norm` per variable, Stable-Baselines 2).
    PerTensor,
}

/// How the weights are initialised (biases per scheme).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Init {
    /// Weights and biases `U(-1/sqrt(fan_in), 1/sqrt(fan_in))`: PyTorch's `nn.Linear` default (Stable-Baselines3).
    TorchDefault,
    /// Weights `U(-sqrt(6/(fan_in+fan_out)), +sqrt(6/(fan_in+fan_out)))`, biases 0:
    /// Keras' `Dense` and TensorFlow's `fully_connected` default (the study, Stable-Baselines 2).
    GlorotUniform,
}

/// Every hyperparameter of a DQN run.
///
/// Step counts are environment steps (transitions observed), as in
/// Stable-Baselines. `Default` is [`DqnConfig::stable_baselines3`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DqnConfig {
    /// Widths of the hidden layers (ReLU), input to output. With `dueling`,
    /// the advantage and the value stream each get their own layers of these widths.
    pub hidden_layers: Vec<usize>,
    /// Dueling head: `Q = V + A - mean(A)` (Wang et al. 2016), with separate
    /// value and advantage towers over the observation, as Stable-Baselines 2 builds it.
    pub dueling: bool,
    /// What the towers read: the observation itself (`Flat`, an MLP) or its ego-attention
    /// encoding (`{"EgoAttention": {"features": 7, "embedding_layers": [64, 64], "heads":
    /// 2, "presence_feature": 0}}`, rl-agents' [`crate::EgoAttentionShape::rl_agents`]). Configs
    /// saved before encoders existed read as `Flat`.
    #[serde(default)]
    pub encoder: Encoder,
    /// Double DQN targets (van Hasselt et al. 2016): the online network picks
    /// the next action, the target network evaluates it.
    pub double_q: bool,
    /// Weight initialisation.
    pub init: Init,
    /// Regression loss on the TD error.
    pub loss: Loss,
    /// Clip the gradient to this norm before the optimiser step; `None` for no clipping.
    pub max_grad_norm: Option<f32>,
    /// Whether `max_grad_norm` applies to all parameters together or to each tensor.
    pub clip_scope: ClipScope,
    /// Adam step size.
    pub learning_rate: f64,
    /// Adam's first-moment decay.
    pub adam_beta1: f64,
    /// Adam's second-moment decay.
    pub adam_beta2: f64,
    /// Adam's denominator offset. Plain Adam: no weight decay (candle's
    /// `ParamsAdamW` would default to 0.01; this optimiser has none).
    pub adam_eps: f64,
    /// No gradient step until more than this many transitions have been observed.
    pub learning_starts: u64,
    /// Train every this many environment steps.
    pub train_freq: u64,
    /// Gradient steps per training round.
    pub gradient_steps: usize,
    /// Update the target network every this many environment steps.
    pub target_update_interval: u64,
    /// Target update `target = tau * online + (1 - tau) * target`; 1 is a hard copy.
    pub tau: f64,
    /// Transitions per gradient step.
    pub batch_size: usize,
    /// Discount factor.
    pub gamma: f64,
    /// Replay memory capacity (transitions).
    pub buffer_size: usize,
    /// Proportional prioritized replay (Schaul et al. 2016) instead of uniform.
    pub prioritized_replay: bool,
    /// Priority exponent of prioritized replay.
    pub prioritized_replay_alpha: f64,
    /// Initial importance-sampling exponent, annealed linearly to 1 over `total_timesteps`.
    pub prioritized_replay_beta0: f64,
    /// Offset added to |TD error| to form a priority.
    pub prioritized_replay_eps: f64,
    /// Exploration schedule.
    pub exploration: Exploration,
    /// Planned length of training in environment steps: the horizon of the
    /// linear exploration schedule and of the beta annealing. Experiments set
    /// it to their run length (see `Dqn::set_total_timesteps`).
    pub total_timesteps: u64,
    /// Store a time-limit end (truncation) as terminal, so no bootstrapping
    /// through it, as Stable-Baselines 2 did; `false` bootstraps through it.
    pub terminal_on_truncation: bool,
    /// Replace the reward of a terminal (failing) step by this value; a
    /// truncation is not a failure. The study's CartPole code uses -100.
    pub failure_reward: Option<f32>,
    /// Seed of the network initialisation.
    pub seed: u64,
}

impl Default for DqnConfig {
    fn default() -> Self {
        DqnConfig::stable_baselines3()
    }
}

impl DqnConfig {
    /// The study's CartPole DQN (Table 2.1 and its code).
    ///
    /// Layers 512-256-64, discount 0.95, epsilon 1.0 -> 0.001 multiplied by
    /// 0.995 after every replay, batch 64, memory 2000, replay starting at
    /// 1000 transitions, Adam with learning rate 0.001 (Keras defaults:
    /// betas 0.9/0.999, epsilon 1e-7, Glorot-uniform weights), MSE loss, one
    /// gradient step per environment step, reward -100 on a failing terminal
    /// step. The study copies "the target network every few iterations"
    /// without a number; this preset copies it every 100 environment steps
    /// (about 100 gradient steps once training runs). No clipping, no double
    /// Q, no dueling, no prioritized replay. The 500-step truncation is not a
    /// failure and is bootstrapped through.
    pub fn study_cartpole() -> Self {
        DqnConfig {
            hidden_layers: vec![512, 256, 64],
            dueling: false,
            encoder: Encoder::Flat,
            double_q: false,
            init: Init::GlorotUniform,
            loss: Loss::Mse,
            max_grad_norm: None,
            clip_scope: ClipScope::Global,
            learning_rate: 1e-3,
            adam_beta1: 0.9,
            adam_beta2: 0.999,
            adam_eps: 1e-7,
            learning_starts: 1000,
            train_freq: 1,
            gradient_steps: 1,
            target_update_interval: 100,
            tau: 1.0,
            batch_size: 64,
            gamma: 0.95,
            buffer_size: 2000,
            prioritized_replay: false,
            prioritized_replay_alpha: replay_buffer::DEFAULT_ALPHA,
            prioritized_replay_beta0: replay_buffer::DEFAULT_BETA0,
            prioritized_replay_eps: replay_buffer::DEFAULT_EPS,
            exploration: Exploration::Multiplicative {
                start: 1.0,
                end: 0.001,
                decay: 0.995,
            },
            total_timesteps: 100_000,
            terminal_on_truncation: false,
            failure_reward: Some(-100.0),
            seed: 0,
        }
    }

    /// The defaults of the original Stable-Baselines (2.10, TensorFlow) `DQN`,
    /// which the study's highway experiments used (Table 3.1).
    ///
    /// gamma 0.99, learning rate 5e-4, buffer 50,000, epsilon linear 1.0 ->
    /// 0.02 over the first 10% of steps, batch 32, train every step, learning
    /// starts after 1000 steps, hard target update every 500 steps, Huber
    /// loss, Adam (TensorFlow defaults: betas 0.9/0.999, epsilon 1e-8), each
    /// gradient tensor clipped to norm 10 (`grad_norm_clipping=10`),
    /// `FeedForwardPolicy` MLP [64, 64] with a dueling head, `double_q=True`,
    /// prioritized replay off (alpha 0.6, beta0 0.4, eps 1e-6 if switched on),
    /// time-limit ends stored as terminal (a single `done` flag). Weights
    /// Glorot-uniform, biases zero (`tf.contrib.layers.fully_connected`).
    /// `total_timesteps` is the study's 50,000-step DQN baseline run.
    pub fn stable_baselines2() -> Self {
        DqnConfig {
            hidden_layers: vec![64, 64],
            dueling: true,
            encoder: Encoder::Flat,
            double_q: true,
            init: Init::GlorotUniform,
            loss: Loss::Huber,
            max_grad_norm: Some(10.0),
            clip_scope: ClipScope::PerTensor,
            learning_rate: 5e-4,
            adam_beta1: 0.9,
            adam_beta2: 0.999,
            adam_eps: 1e-8,
            learning_starts: 1000,
            train_freq: 1,
            gradient_steps: 1,
            target_update_interval: 500,
            tau: 1.0,
            batch_size: 32,
            gamma: 0.99,
            buffer_size: 50_000,
            prioritized_replay: false,
            prioritized_replay_alpha: replay_buffer::DEFAULT_ALPHA,
            prioritized_replay_beta0: replay_buffer::DEFAULT_BETA0,
            prioritized_replay_eps: replay_buffer::DEFAULT_EPS,
            exploration: Exploration::Linear {
                start: 1.0,
                end: 0.02,
                fraction: 0.1,
            },
            total_timesteps: 50_000,
            terminal_on_truncation: true,
            failure_reward: None,
            seed: 0,
        }
    }

    /// The defaults of Stable-Baselines3 2.x `DQN`.
    ///
    /// Learning rate 1e-4, buffer 1,000,000, learning starts after 100 steps,
    /// batch 32, tau 1.0, gamma 0.99, train every 4 steps with 1 gradient
    /// step, target update every 10,000 steps, epsilon linear 1.0 -> 0.05 over
    /// the first 10% of steps, global gradient-norm clip 10, Huber
    /// (`smooth_l1_loss`), Adam (PyTorch defaults: betas 0.9/0.999, epsilon
    /// 1e-8), `net_arch` [64, 64], PyTorch's default initialisation, no double
    /// Q, no dueling; truncations are bootstrapped through (its timeout
    /// handling). `total_timesteps` has no library default; 100,000 here.
    pub fn stable_baselines3() -> Self {
        DqnConfig {
            hidden_layers: vec![64, 64],
            dueling: false,
            encoder: Encoder::Flat,
            double_q: false,
            init: Init::TorchDefault,
            loss: Loss::Huber,
            max_grad_norm: Some(10.0),
            clip_scope: ClipScope::Global,
            learning_rate: 1e-4,
            adam_beta1: 0.9,
            adam_beta2: 0.999,
            adam_eps: 1e-8,
            learning_starts: 100,
            train_freq: 4,
            gradient_steps: 1,
            target_update_interval: 10_000,
            tau: 1.0,
            batch_size: 32,
            gamma: 0.99,
            buffer_size: 1_000_000,
            prioritized_replay: false,
            prioritized_replay_alpha: replay_buffer::DEFAULT_ALPHA,
            prioritized_replay_beta0: replay_buffer::DEFAULT_BETA0,
            prioritized_replay_eps: replay_buffer::DEFAULT_EPS,
            exploration: Exploration::Linear {
                start: 1.0,
                end: 0.05,
                fraction: 0.1,
            },
            total_timesteps: 100_000,
            terminal_on_truncation: false,
            failure_reward: None,
            seed: 0,
        }
    }

    /// This project's recommended settings for highway-v0 (`reproduce highway-best`),
    /// chosen by the measurements in `docs/reproduction.md`.
    ///
    /// Starting from [`DqnConfig::stable_baselines2`] (the study's): a wider network
    /// [256, 256] with the dueling head and Double DQN targets; discount 0.99, so that a
    /// crash costs the whole rest of the 40-step episode (0.95 crashed more often);
    /// Adam at 1e-4 (5e-4 learned as fast but degraded late in the run); batch 64; the
    /// target network copied every 1,000 steps; epsilon linear from 1.0 to 0.05 over the
    /// first 30% of the budget; a replay memory holding the whole run, with proportional
    /// prioritized replay so the rare failing transitions are replayed more often;
    /// time-limit ends bootstrapped through (they are not failures); global gradient
    /// clipping at 10.
    pub fn highway_recommended() -> Self {
        DqnConfig {
            hidden_layers: vec![256, 256],
            dueling: true,
            encoder: Encoder::Flat,
            double_q: true,
            init: Init::GlorotUniform,
            loss: Loss::Huber,
            max_grad_norm: Some(10.0),
            clip_scope: ClipScope::Global,
            learning_rate: 1e-4,
            adam_beta1: 0.9,
            adam_beta2: 0.999,
            adam_eps: 1e-8,
            learning_starts: 1000,
            train_freq: 1,
            gradient_steps: 1,
            target_update_interval: 1000,
            tau: 1.0,
            batch_size: 64,
            gamma: 0.99,
            buffer_size: 100_000,
            prioritized_replay: true,
            prioritized_replay_alpha: replay_buffer::DEFAULT_ALPHA,
            prioritized_replay_beta0: replay_buffer::DEFAULT_BETA0,
            prioritized_replay_eps: replay_buffer::DEFAULT_EPS,
            exploration: Exploration::Linear {
                start: 1.0,
                end: 0.05,
                fraction: 0.3,
            },
            total_timesteps: 100_000,
            terminal_on_truncation: false,
            failure_reward: None,
            seed: 0,
        }
    }

    /// Checks every field; the error names the field and its allowed values, or the
    /// memory or time it would need and the limit. Sizes that depend on the observation
    /// are checked for the smallest one (one float, or one row of an encoder's features,
    /// and two actions); [`Dqn::new`] checks them for the real one
    /// ([`DqnConfig::validate_for`]).
    ///
    /// [`Dqn::new`]: crate::Dqn::new
    pub fn validate(&self) -> Result<()> {
        self.validate_fields()?;
        let smallest = match &self.encoder {
            Encoder::Flat => 1,
            Encoder::EgoAttention(a) => a.features.max(1),
        };
        self.check_sizes(smallest, 2).map_err(|e| match e {
            Error::Limit { field, need, limit } => Error::Limit {
                field,
                need: if smallest == 1 {
                    format!("{need}, even with the smallest observation (one float)")
                } else {
                    format!(
                        "{need}, even with the smallest observation (one row, {smallest} floats)"
                    )
                },
                limit,
            },
            other => other,
        })
    }

    /// [`DqnConfig::validate`], and the memory and time of an agent with observations
    /// of `obs_dim` floats and `n_actions` actions, before anything is allocated: the
    /// network's parameters, the replay memory when full, an update's buffers and a
    /// training round's work.
    pub fn validate_for(&self, obs_dim: usize, n_actions: usize) -> Result<()> {
        self.validate_fields()?;
        self.check_sizes(obs_dim, n_actions)
    }

    fn check_sizes(&self, obs_dim: usize, n_actions: usize) -> Result<()> {
        let shape = NetworkShape {
            obs_dim,
            n_actions,
            hidden_layers: self.hidden_layers.clone(),
            dueling: self.dueling,
            encoder: self.encoder.clone(),
        };
        shape.check_size().map_err(|e| match e {
            Error::Limit { need, limit, .. } => Error::Limit {
                field: "hidden_layers",
                need,
                limit,
            },
            other => other,
        })?;
        let (replay, extra) = if self.prioritized_replay {
            (
                PrioritizedReplayBuffer::bytes_when_full(self.buffer_size, obs_dim),
                " with priority trees",
            )
        } else {
            (ReplayBuffer::bytes_when_full(self.buffer_size, obs_dim), "")
        };
        if replay > replay_buffer::MAX_BYTES {
            return Err(Error::Limit {
                field: "buffer_size",
                need: format!(
                    "{} transitions of 2 x {obs_dim} f32{extra} would need {replay}",
                    self.buffer_size
                ),
                limit: replay_buffer::MAX_BYTES.to_string(),
            });
        }
        let update =
            Bytes((self.batch_size as u128).saturating_mul(shape.update_floats_per_row()) * 4);
        if update > MAX_UPDATE_BYTES {
            return Err(Error::Limit {
                field: "batch_size",
                need: format!(
                    "batches of {} rows through a {shape} network would need {update}",
                    self.batch_size
                ),
                limit: MAX_UPDATE_BYTES.to_string(),
            });
        }
        let work = (self.gradient_steps as u128)
            .saturating_mul(self.batch_size as u128)
            .saturating_mul(shape.work_per_row());
        if work > MAX_ROUND_WORK {
            let through = if shape.work_per_row() == shape.num_params() {
                format!("{} parameters", shape.num_params())
            } else {
                format!(
                    "{} parameters ({} multiply-adds a row)",
                    shape.num_params(),
                    shape.work_per_row()
                )
            };
            return Err(Error::Limit {
                field: "gradient_steps",
                need: format!(
                    "{} gradient steps of {} rows through {through} per training round \
                     would be {work} parameter-rows of work",
                    self.gradient_steps, self.batch_size,
                ),
                limit: format!("{MAX_ROUND_WORK} (about 25 s of one core)"),
            });
        }
        Ok(())
    }

    fn validate_fields(&self) -> Result<()> {
        fn bad(field: &'static str, value: impl std::fmt::Debug, allowed: &str) -> Result<()> {
            Err(Error::Config {
                field,
                value: format!("{value:?}"),
                allowed: allowed.to_string(),
            })
        }
        let unit = |x: f64| (0.0..=1.0).contains(&x);
        if self.hidden_layers.contains(&0) {
            return bad(
                "hidden_layers",
                &self.hidden_layers,
                "a list of widths >= 1 (an empty list is a linear network)",
            );
        }
        if !(self.learning_rate.is_finite() && self.learning_rate > 0.0) {
            return bad("learning_rate", self.learning_rate, "finite numbers > 0");
        }
        if !(unit(self.adam_beta1) && self.adam_beta1 < 1.0) {
            return bad("adam_beta1", self.adam_beta1, "numbers in [0, 1)");
        }
        if !(unit(self.adam_beta2) && self.adam_beta2 < 1.0) {
            return bad("adam_beta2", self.adam_beta2, "numbers in [0, 1)");
        }
        if !(self.adam_eps.is_finite() && self.adam_eps > 0.0) {
            return bad("adam_eps", self.adam_eps, "finite numbers > 0");
        }
        if let Some(norm) = self.max_grad_norm
            && !(norm.is_finite() && norm > 0.0)
        {
            return bad("max_grad_norm", norm, "None or a finite number > 0");
        }
        if self.train_freq == 0 {
            return bad("train_freq", self.train_freq, "integers >= 1");
        }
        if self.gradient_steps == 0 {
            return bad("gradient_steps", self.gradient_steps, "integers >= 1");
        }
        if self.target_update_interval == 0 {
            return bad(
                "target_update_interval",
                self.target_update_interval,
                "integers >= 1",
            );
        }
        if !(unit(self.tau) && self.tau > 0.0) {
            return bad("tau", self.tau, "numbers in (0, 1] (1 is a hard copy)");
        }
        if self.batch_size == 0 {
            return bad("batch_size", self.batch_size, "integers >= 1");
        }
        if !unit(self.gamma) {
            return bad("gamma", self.gamma, "numbers in [0, 1]");
        }
        if self.buffer_size == 0 {
            return bad("buffer_size", self.buffer_size, "integers >= 1");
        }
        if !(self.prioritized_replay_alpha.is_finite() && self.prioritized_replay_alpha >= 0.0) {
            return bad(
                "prioritized_replay_alpha",
                self.prioritized_replay_alpha,
                "finite numbers >= 0",
            );
        }
        if !unit(self.prioritized_replay_beta0) {
            return bad(
                "prioritized_replay_beta0",
                self.prioritized_replay_beta0,
                "numbers in [0, 1]",
            );
        }
        if !(self.prioritized_replay_eps.is_finite() && self.prioritized_replay_eps > 0.0) {
            return bad(
                "prioritized_replay_eps",
                self.prioritized_replay_eps,
                "finite numbers > 0",
            );
        }
        match self.exploration {
            Exploration::Multiplicative { start, end, decay } => {
                if !(unit(start) && unit(end) && end <= start) {
                    return bad(
                        "exploration",
                        self.exploration,
                        "Multiplicative with 0 <= end <= start <= 1",
                    );
                }
                if !(decay > 0.0 && decay <= 1.0) {
                    return bad(
                        "exploration",
                        self.exploration,
                        "Multiplicative with decay in (0, 1]",
                    );
                }
            }
            Exploration::Linear {
                start,
                end,
                fraction,
            } => {
                if !(unit(start) && unit(end)) {
                    return bad(
                        "exploration",
                        self.exploration,
                        "Linear with start and end in [0, 1]",
                    );
                }
                if !(fraction > 0.0 && fraction <= 1.0) {
                    return bad(
                        "exploration",
                        self.exploration,
                        "Linear with fraction in (0, 1]",
                    );
                }
            }
        }
        if self.total_timesteps == 0 {
            return bad("total_timesteps", self.total_timesteps, "integers >= 1");
        }
        if let Some(r) = self.failure_reward
            && !r.is_finite()
        {
            return bad("failure_reward", r, "None or a finite number");
        }
        Ok(())
    }

    /// Epsilon of the linear schedule after `steps` environment steps (the
    /// multiplicative schedule has state and lives in the agent).
    pub(crate) fn linear_epsilon(
        start: f64,
        end: f64,
        fraction: f64,
        steps: u64,
        total: u64,
    ) -> f64 {
        let horizon = (fraction * total as f64).max(1.0);
        let progress = (steps as f64 / horizon).min(1.0);
        start + progress * (end - start)
    }
}
