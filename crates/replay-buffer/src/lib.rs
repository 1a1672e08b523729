//! Uniform and prioritized experience replay, stored flat.
//!
//! [`ReplayBuffer`] is the replay memory of DQN (Mnih et al. 2015): a ring
//! of the last `capacity` transitions, sampled uniformly with replacement.
//! [`PrioritizedReplayBuffer`] is proportional prioritized replay (Schaul et
//! al. 2016) on a [`SumTree`] and a [`MinTree`], with the defaults of
//! Stable-Baselines 2 ([`DEFAULT_ALPHA`], [`DEFAULT_BETA0`], [`DEFAULT_EPS`]).
//!
//! Both sample into a reusable [`Batch`] without allocating once it has
//! grown to the batch size.
//!
//! ```
//! use replay_buffer::{Batch, ReplayBuffer, Transition};
//! let mut buffer = ReplayBuffer::new(100, 2).unwrap();
//! buffer
//!     .push(Transition {
//!         obs: &[0.0, 1.0],
//!         action: 1,
//!         reward: 0.5,
//!         next_obs: &[1.0, 1.0],
//!         terminated: false,
//!         truncated: false,
//!     })
//!     .unwrap();
//! let mut batch = Batch::new(4, 2);
//! let mut rng = rl_core::rng_from_seed(0);
//! buffer.sample_into(&mut batch, 4, &mut rng).unwrap();
//! assert_eq!(batch.obs, [0.0, 1.0].repeat(4));
//! ```

mod batch;
mod error;
mod prioritized;
mod size;
mod tree;
mod uniform;

pub use batch::Batch;
pub use error::{Error, Result};
pub use prioritized::{
    DEFAULT_ALPHA, DEFAULT_BETA0, DEFAULT_EPS, PrioritizedParts, PrioritizedReplayBuffer,
    PrioritySampling,
};
pub use size::{Bytes, MAX_BYTES};
pub use tree::{MinTree, SumTree};
pub use uniform::{ReplayBuffer, ReplayParts, Transition};
