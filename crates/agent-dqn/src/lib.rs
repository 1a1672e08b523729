//! DQN, Double DQN and dueling networks whose arithmetic gives the same bits on every CPU, with the study's and stable-baselines' presets.
//!
//! - [`DqnConfig`]: every hyperparameter, with presets
//!   [`DqnConfig::study_cartpole`], [`DqnConfig::stable_baselines2`] and
//!   [`DqnConfig::stable_baselines3`], and [`DqnConfig::validate`].
//! - [`Dqn`]: the agent of Mnih et al. (2015, Algorithm 1): epsilon-greedy
//!   [`Dqn::act`], [`Dqn::observe`] (store a transition and train on
//!   schedule), [`Dqn::update`] (one gradient step), a target network copied
//!   or Polyak-averaged, Double DQN targets, a dueling head, prioritized
//!   replay from the `replay-buffer` crate; [`Dqn::save`] / [`Dqn::load`]
//!   for models, [`Dqn::save_checkpoint`] / [`Dqn::load_checkpoint`] to resume training.
//! - [`Supervised`]: the same network fitted to a teacher's values or actions (imitation).
//! - [`QNetwork`]: the MLP, with an explicit backward pass, over the flat
//!   observation or over its ego-attention encoding ([`Encoder`],
//!   [`EgoAttentionShape`]: rows of vehicles read as a set, as rl-agents'
//!   `EgoAttentionNetwork`); [`GreedyPolicy`] wraps one as an
//!   `rl_core::Policy` for evaluation.
//!
//! The agent knows no environment: observations are `&[f32]`, actions are
//! `usize` in `0..n_actions`, and every random draw comes from the
//! `rl_core::Rng` passed in.
//!
//! # How an update is computed
//! Parameters live in one flat `f32` buffer per network. The forward and
//! backward passes are written out layer by layer (`x W + b`, ReLU, and
//! their transposed products) on this crate's matrix kernels, with no
//! autograd graph and no allocation per update; Adam is one fused in-place
//! pass. [`QNetwork::to_tensors`] gives the weights in PyTorch's layout, as
//! the safetensors file holds them. candle is only a test oracle: with the
//! `candle-oracle` feature, `tests/candle_oracle.rs` checks the backward pass
//! against candle's autograd and reads the saved files with candle.
//!
//! # The same bits on every CPU
//! Each element of a matrix product is one chain of fused multiply-adds in
//! the order of the inner index, and the kernels ([`Kernel`]: AVX-512, AVX2,
//! portable) vectorise across outputs, never along a sum, so all of them
//! give the same bits; the element-wise passes (Adam, ReLU, the losses) are
//! the same operations at every width. A training run is therefore the same
//! on every x86-64 CPU with AVX2 and FMA, AVX-512 ones included, and on other
//! CPUs through the portable kernel. `RL_DRIVING_KERNEL=avx2` forces the
//! narrower kernel on a wide CPU, and `tests/same_bits.rs` pins the bits.
//!
//! # Speed
//! `cargo bench -p agent-dqn --bench update` on one thread of this
//! workspace's 2-core AVX-512 machine (medians of six interleaved runs on
//! 2026-12-25; the machine is shared, so they roughly double when it is
//! busy): a gradient step of the study's 4-512-256-64-2 network at batch 64
//! takes 0.67 ms (about 1,480 updates/s; Stable-Baselines3 with torch does
//! 277/s, candle's autograd with `AdamW` about 160/s) and 1.35 ms on the AVX2
//! kernel; Stable-Baselines 2's dueling, double-Q [64, 64] network on 25
//! inputs at batch 32 takes 57 us. A greedy action at batch 1 takes 6.3 us
//! and 1 us. Each is faster than the gemm-f32 kernels this crate used before,
//! at the same width (docs/benchmarks.md, "The learners' kernels"). A Double
//! DQN update of rl-agents' ego-attention network on 15 vehicles at batch 64
//! takes 1.9 ms, against 8.0 ms for rl-agents' module in PyTorch on one thread.
//!
//! ```
//! use agent_dqn::{Dqn, DqnConfig, Transition};
//! let mut config = DqnConfig::study_cartpole();
//! config.hidden_layers = vec![16];
//! config.learning_starts = 8;
//! config.batch_size = 8;
//! let mut agent = Dqn::new(config, 4, 2).unwrap();
//! let mut rng = rl_core::rng_from_seed(0);
//! let obs = [0.0f32; 4];
//! for _ in 0..16 {
//!     let action = agent.act(&obs, &mut rng).unwrap();
//!     let transition = Transition {
//!         obs: &obs,
//!         action,
//!         reward: 1.0,
//!         next_obs: &obs,
//!         terminated: false,
//!         truncated: false,
//!     };
//!     agent.observe(transition, &mut rng).unwrap();
//! }
//! assert!(agent.updates() > 0);
//! ```

mod adam;
mod agent;
mod attention;
mod checkpoint;
mod config;
mod error;
mod io;
mod linalg;
mod network;
mod policy;
mod supervised;
mod supervised_checkpoint;

pub use adam::Adam;
pub use agent::{Dqn, Replay, UpdateStats, loss_and_grad, q_targets};
pub use attention::{EgoAttentionShape, Encoder};
pub use checkpoint::{CHECKPOINT_STATE, CHECKPOINT_TENSORS};
pub use config::{
    ClipScope, DqnConfig, Exploration, Init, Loss, MAX_AGENT_BYTES, MAX_HIDDEN_LAYERS,
    MAX_NETWORK_PARAMS, MAX_ROUND_WORK, MAX_UPDATE_BYTES,
};
pub use error::{Error, Result};
pub use io::{CONFIG_FILE, NamedTensor, WEIGHTS_FILE, load_network, read_config};
pub use linalg::{KERNEL_VARIABLE, Kernel};
pub use network::{NetworkShape, QNetwork};
pub use policy::GreedyPolicy;
/// A transition as [`Dqn::observe`] takes it (the replay memory's own type).
pub use replay_buffer::Transition;
pub use supervised::{FitStats, Supervised, Targets};
pub use supervised_checkpoint::{LabelSet, MAX_LABEL_BYTES, SUPERVISED_STATE, SUPERVISED_TENSORS};
