//! Tabular reinforcement learning for discrete environments: Q-learning, greedy and
//! random policies, and value iteration for an exact optimum.
//!
//! The learner is generic over any [`rl_core::Env`] whose observations and
//! actions are indices (`Obs = usize`, `Action = usize`); it never knows which
//! environment it is training on. An env that is its own transition table
//! ([`rl_core::TabularEnv`], every step certain) can be wrapped in a
//! [`TableStepped`] and trained with [`QLearning::train_episode_on_table`]:
//! the same episodes, draws and table bit for bit, without a call into the env
//! between resets.
//!
//! ```
//! use agent_tabular::{QLearning, QLearningConfig, QTable};
//! let config = QLearningConfig::study_taxi();
//! let learner = QLearning::new(config, QTable::zeros(500, 6, "Taxi-v3"));
//! assert_eq!(learner.epsilon(), 1.0);
//! ```

mod config;
mod error;
mod planning;
mod policy;
mod q_learning;
mod stepped;
mod table;

pub use config::QLearningConfig;
pub use error::{Error, Result};
pub use planning::{ValueIteration, value_iteration};
pub use policy::GreedyPolicy;
pub use q_learning::{EpisodeSummary, QLearning};
pub use stepped::TableStepped;
pub use table::QTable;
