//! The floor of the workspace: Gymnasium's environment contract in Rust.
//!
//! Every environment implements [`Env`], every agent (or fixed controller, or
//! safety shield) implements [`Policy`]. Nothing here does IO, and nothing
//! here knows a concrete environment or a learning algorithm.
//!
//! Randomness always flows through an explicit, seeded [`Rng`]
//! (`rand_chacha::ChaCha8Rng`); there is no global generator.
//!
//! ```
//! use rl_core::{Discrete, Space, rng_from_seed};
//! let space = Discrete::new(6);
//! let mut rng = rng_from_seed(7);
//! let a = space.sample(&mut rng);
//! assert!(space.contains(&a));
//! ```

mod check;
mod env;
mod episode;
mod error;
pub mod golden;
mod model;
mod policy;
mod space;
mod wrappers;

pub use check::{CheckReport, check_env};
pub use env::{Env, Step};
pub use episode::{Episode, EpisodeEnd, StepObserver, play, play_episode, play_episode_with};
pub use error::{Error, Result};
pub use model::{DiscreteModel, Outcome, TabularEnv};
pub use policy::{EnvPolicy, FnPolicy, Policy, RandomPolicy};
pub use space::{BoxSpace, Discrete, FloatArray, Space};
pub use wrappers::{EpisodeStats, RecordEpisodeStatistics, TimeLimit};

/// The random generator used throughout the workspace.
pub type Rng = rand_chacha::ChaCha8Rng;

/// A generator seeded from a `u64`, the way every seeded entry point builds one.
pub fn rng_from_seed(seed: u64) -> Rng {
    use rand::SeedableRng;
    Rng::seed_from_u64(seed)
}

/// Re-exported so that downstream crates draw numbers with the same `rand` version.
pub use rand;
