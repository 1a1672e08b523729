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

#[cfg(test)]
mod tests {
    use super::*;
    use rl_core::{Discrete, Step, rng_from_seed};

    /// A deterministic toy MDP with `actions` actions: a scrambled walk over
    /// `states` states with varied rewards, ending at state 0. Rewards of
    /// several sizes and frequent ties between actions exercise the greedy
    /// choice, its tie-breaking and the update.
    #[derive(Debug)]
    struct Toy {
        states: usize,
        state: usize,
        start: usize,
        obs_space: Discrete,
        act_space: Discrete,
    }

    impl Toy {
        fn new(states: usize, actions: usize) -> Self {
            Toy {
                states,
                state: 1,
                start: 0,
                obs_space: Discrete::new(states),
                act_space: Discrete::new(actions),
            }
        }
    }

    impl Env for Toy {
        type Obs = usize;
        type Action = usize;
        type ObsSpace = Discrete;
        type ActSpace = Discrete;
        fn observation_space(&self) -> &Discrete {
            &self.obs_space
        }
        fn action_space(&self) -> &Discrete {
            &self.act_space
        }
        fn reset(&mut self, _seed: Option<u64>) -> usize {
            // Cycle the start over every non-terminal state.
            self.start = self.start % (self.states - 1) + 1;
            self.state = self.start;
            self.state
        }
        fn step(&mut self, action: usize) -> rl_core::Result<Step<usize>> {
            let s = self.state;
            let next = (s * 7 + action * 3 + 1) % self.states;
            let reward = match (s + 2 * action) % 5 {
                0 => -10.0,
                1 | 2 => -1.0,
                3 => 0.5,
                _ => 2.0,
            };
            self.state = next;
            Ok(Step {
                obs: next,
                reward,
                terminated: next == 0,
                truncated: false,
            })
        }
    }

    /// FNV-1a over the bits of every value, so that any change shows.
    fn fingerprint(values: &[f64]) -> u64 {
        values.iter().fold(0xcbf2_9ce4_8422_2325, |h, v| {
            (h ^ v.to_bits()).wrapping_mul(0x0100_0000_01b3)
        })
    }

    fn train(states: usize, actions: usize, episodes: usize) -> (u64, f64, usize, f64) {
        let mut env = Toy::new(states, actions);
        let mut rng = rng_from_seed(7);
        let mut config = QLearningConfig::study_taxi();
        config.decay_after_episode = 20;
        config.epsilon_decay = 0.97;
        let mut learner = QLearning::new(config, QTable::zeros(states, actions, "Toy"));
        let (mut returns, mut lengths, mut deltas) = (0.0, 0, 0.0);
        for _ in 0..episodes {
            let s = learner.train_episode(&mut env, None, &mut rng).unwrap();
            returns += s.episode_return;
            lengths += s.length;
            deltas += s.max_delta;
        }
        let fp = fingerprint(learner.table().as_slice());
        (fp, returns, lengths, deltas)
    }

    /// The learned values are pinned bit for bit, for a table width with a
    /// specialised greedy step (6, Taxi's) and for others: any change to the
    /// draws, their order, the tie-breaking or the update's arithmetic shows.
    #[test]
    fn training_is_pinned_bit_for_bit() {
        let pinned = [
            (
                6,
                (
                    3_656_804_462_021_458_013,
                    133_826.0,
                    89_524,
                    622.302_310_988_514_8,
                ),
            ),
            (
                2,
                (
                    7_059_961_652_840_729_005,
                    2_871_222.0,
                    1_841_754,
                    325.590_104_160_522_5,
                ),
            ),
            (
                3,
                (
                    14_929_078_084_160_228_811,
                    475_822.5,
                    282_927,
                    368.601_145_493_983_27,
                ),
            ),
            (
                5,
                (
                    2_287_523_880_373_781_822,
                    146_902.5,
                    95_034,
                    562.481_771_805_354_8,
                ),
            ),
        ];
        for (actions, expected) in pinned {
            let got = train(23, actions, 400);
            assert_eq!(got, expected, "{actions} actions");
        }
    }
}
