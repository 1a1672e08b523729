//! Tabular Q-learning with the study's epsilon-greedy schedule (its Eq. 1.2).

use rl_core::rand::RngExt;
use rl_core::{Env, Rng};

use crate::table::{argmax, max_of};
use crate::{QLearningConfig, QTable, Result};

/// What one training episode did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpisodeSummary {
    /// Sum of rewards.
    pub episode_return: f64,
    /// Number of steps.
    pub length: usize,
    /// The largest absolute change of any table entry during the episode,
    /// the convergence measure the study prints.
    pub max_delta: f64,
    /// Exploration rate the episode was played with.
    pub epsilon: f64,
}

/// A Q-learning agent: a table, its hyperparameters and its exploration state.
#[derive(Debug, Clone)]
pub struct QLearning {
    config: QLearningConfig,
    table: QTable,
    epsilon: f64,
    episodes_done: usize,
    steps_done: u64,
}

impl QLearning {
    /// A learner starting from `table` (zeros, in the study).
    pub fn new(config: QLearningConfig, table: QTable) -> Self {
        QLearning {
            epsilon: config.epsilon_start,
            config,
            table,
            episodes_done: 0,
            steps_done: 0,
        }
    }

    /// The current exploration rate.
    pub fn epsilon(&self) -> f64 {
        self.epsilon
    }
    /// The learned table.
    pub fn table(&self) -> &QTable {
        &self.table
    }
    /// Consumes the learner, returning the table.
    pub fn into_table(self) -> QTable {
        self.table
    }
    /// The hyperparameters.
    pub fn config(&self) -> &QLearningConfig {
        &self.config
    }
    /// Episodes trained so far.
    pub fn episodes_done(&self) -> usize {
        self.episodes_done
    }
    /// Environment steps taken so far.
    pub fn steps_done(&self) -> u64 {
        self.steps_done
    }

    /// Plays one episode to its end (terminated or truncated), updating the table after
    /// every step with `Q(s,a) <- (1 - alpha) Q(s,a) + alpha (r + gamma max_a' Q(s',a'))`
    /// (no bootstrap from a terminal state), then decays epsilon as the study does.
    ///
    /// Exploration: with probability epsilon a uniformly random action, otherwise the
    /// first greedy one. Every draw comes from `rng`; `seed` is passed to `reset`.
    pub fn train_episode<E>(
        &mut self,
        env: &mut E,
        seed: Option<u64>,
        rng: &mut Rng,
    ) -> Result<EpisodeSummary>
    where
        E: Env<Obs = usize, Action = usize>,
    {
        let alpha = self.config.learning_rate;
        let gamma = self.config.gamma;
        let epsilon = self.epsilon;
        let n = self.table.num_actions();
        let q = self.table.as_slice_mut();

        let mut state = env.reset(seed);
        let mut summary = EpisodeSummary {
            episode_return: 0.0,
            length: 0,
            max_delta: 0.0,
            epsilon,
        };
        loop {
            let row = state * n;
            let action = if rng.random::<f64>() < epsilon {
                rng.random_range(0..n)
            } else {
                argmax(&q[row..row + n])
            };
            let step = env.step(action)?;
            let next = step.obs * n;
            let future = if step.terminated {
                0.0
            } else {
                max_of(&q[next..next + n])
            };
            let old = q[row + action];
            let new = (1.0 - alpha) * old + alpha * (step.reward + gamma * future);
            q[row + action] = new;
            let delta = (new - old).abs();
            if delta > summary.max_delta {
                summary.max_delta = delta;
            }
            summary.episode_return += step.reward;
            summary.length += 1;
            state = step.obs;
            if step.terminated || step.truncated {
                break;
            }
        }

        self.steps_done += summary.length as u64;
        self.episodes_done += 1;
        if self.episodes_done > self.config.decay_after_episode {
            self.epsilon = (self.epsilon * self.config.epsilon_decay).max(self.config.epsilon_end);
        }
        Ok(summary)
    }
}
