//! Tabular Q-learning with the study's epsilon-greedy schedule (its Eq. 1.2).

use rl_core::rand::RngExt;
use rl_core::{Env, Rng, TabularEnv};

use crate::stepped::Transition;
use crate::table::{Greedy, argmax, max_of};
use crate::{Error, QLearningConfig, QTable, Result, TableStepped};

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

/// The constants of one episode on a table.
#[derive(Debug, Clone, Copy)]
struct TableStep {
    alpha: f64,
    /// `1 - alpha`.
    keep: f64,
    gamma: f64,
    epsilon: f64,
}

/// The loop of [`QLearning::train_episode_on_table`] from state `start` to the end of
/// the episode, on `n`-wide rows: returns the summary and the state it ended in.
/// Inlined into each caller so that a constant `n` specialises it.
///
/// # Safety
///
/// With `num_states = greedy.len()`: `q` and `transitions` hold `num_states * n`
/// entries, `start < num_states`, every transition's `next < num_states`, and
/// every `greedy` entry's `action < n`. These make every index below in range;
/// the loop keeps them (it writes `greedy` only with `Greedy::of` an `n`-wide row).
#[inline(always)]
unsafe fn play_on_table(
    n: usize,
    q: &mut [f64],
    greedy: &mut [Greedy],
    transitions: &[Transition],
    start: usize,
    p: TableStep,
    rng: &mut Rng,
) -> (EpisodeSummary, usize) {
    debug_assert!(q.len() == greedy.len() * n && transitions.len() == q.len());
    debug_assert!(start < greedy.len());
    let mut summary = EpisodeSummary {
        episode_return: 0.0,
        length: 0,
        max_delta: 0.0,
        epsilon: p.epsilon,
    };
    let mut state = start;
    loop {
        let row = state * n;
        let action = if rng.random::<f64>() < p.epsilon {
            let action = rng.random_range(0..n);
            // Memory safety must not rest on another crate's sampler.
            assert!(action < n, "a random action out of range");
            action
        } else {
            // SAFETY: `state < num_states` (the start, then a transition's `next`).
            unsafe { greedy.get_unchecked(state) }.action as usize
        };
        // SAFETY: `state < num_states` and `action < n`, so `row + action < num_states * n`.
        let t = unsafe { *transitions.get_unchecked(row + action) };
        let next = t.next as usize;
        // Read before the update, as `train_episode` scans the next row before it.
        // SAFETY: every transition's `next < num_states`.
        let best_next = unsafe { greedy.get_unchecked(next) }.value;
        let future = if t.terminated { 0.0 } else { best_next };
        // SAFETY: as for `t`, `q` has as many entries as `transitions`.
        let cell = unsafe { q.get_unchecked_mut(row + action) };
        let old = *cell;
        let new = p.keep * old + p.alpha * (t.reward + p.gamma * future);
        *cell = new;
        // SAFETY: `state < num_states`.
        let g = unsafe { greedy.get_unchecked_mut(state) };
        if !g.keeps(action, new) {
            // SAFETY: `row + n <= num_states * n`.
            *g = Greedy::of(unsafe { q.get_unchecked(row..row + n) });
        }
        let delta = (new - old).abs();
        summary.max_delta = if delta > summary.max_delta {
            delta
        } else {
            summary.max_delta
        };
        summary.episode_return += t.reward;
        summary.length += 1;
        state = next;
        if t.terminated {
            return (summary, state);
        }
    }
}

/// A Q-learning agent: a table, its hyperparameters and its exploration state.
#[derive(Debug, Clone)]
pub struct QLearning {
    config: QLearningConfig,
    table: QTable,
    epsilon: f64,
    episodes_done: usize,
    steps_done: u64,
    /// `Greedy::of` of every row while [`QLearning::train_episode_on_table`]
    /// keeps it up to date; empty when it has to be rebuilt.
    greedy: Vec<Greedy>,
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
            greedy: Vec::new(),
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
        // This loop does not keep the greedy rows of the table path.
        self.greedy.clear();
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

        self.finish_episode(&summary);
        Ok(summary)
    }

    /// [`QLearning::train_episode`] on `env`'s table: the same episode, the same
    /// draws from `rng` in the same order, the same table and summary bit for bit,
    /// faster. Between resets it makes no call into the env: it looks each step up
    /// in the table, and keeps the greedy action and largest value of every row
    /// (computed with the same comparisons as `train_episode`'s) so that a step
    /// reads one entry instead of scanning two rows.
    ///
    /// The env's table must have the shape of the Q-table.
    pub fn train_episode_on_table<E: TabularEnv>(
        &mut self,
        env: &mut TableStepped<E>,
        seed: Option<u64>,
        rng: &mut Rng,
    ) -> Result<EpisodeSummary> {
        let (num_states, n) = (self.table.num_states(), self.table.num_actions());
        if (env.num_states(), env.num_actions()) != (num_states, n) {
            return Err(Error::NotTabular {
                reason: format!(
                    "its table has {} states x {} actions, the Q-table {num_states} x {n}",
                    env.num_states(),
                    env.num_actions()
                ),
            });
        }
        if self.greedy.len() != num_states {
            let table = &self.table;
            self.greedy = (0..num_states).map(|s| Greedy::of(table.row(s))).collect();
        }
        let step = TableStep {
            alpha: self.config.learning_rate,
            keep: 1.0 - self.config.learning_rate,
            gamma: self.config.gamma,
            epsilon: self.epsilon,
        };
        let q = self.table.as_slice_mut();
        let start = env.reset_state(seed);
        let transitions = env.transitions();
        let greedy = &mut self.greedy[..];
        // SAFETY: the Q-table and `env`'s table both have `num_states * n` entries
        // (same shape, checked above); `reset_state` returns a state below
        // `num_states`; `TableStepped::new` checked every `next`; `greedy` holds one
        // `Greedy::of` an `n`-wide row per state (rebuilt above if it did not).
        // Taxi's width gets its own copy of the loop, with the row length a constant.
        let (summary, state) = unsafe {
            match n {
                6 => play_on_table(6, q, greedy, transitions, start, step, rng),
                _ => play_on_table(n, q, greedy, transitions, start, step, rng),
            }
        };
        env.set_state(state);
        self.finish_episode(&summary);
        Ok(summary)
    }

    /// Counts a finished episode and decays epsilon as the study does.
    fn finish_episode(&mut self, summary: &EpisodeSummary) {
        self.steps_done += summary.length as u64;
        self.episodes_done += 1;
        if self.episodes_done > self.config.decay_after_episode {
            self.epsilon = (self.epsilon * self.config.epsilon_decay).max(self.config.epsilon_end);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rl_core::{Discrete, DiscreteModel, Outcome, Step, rng_from_seed};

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
        /// The same dynamics as a table, `outcomes[s * actions + a]`.
        outcomes: Vec<Outcome>,
        /// What [`TabularEnv::steps_follow_model`] answers.
        follows_model: bool,
    }

    impl Toy {
        fn new(states: usize, actions: usize) -> Self {
            let outcomes = (0..states)
                .flat_map(|s| (0..actions).map(move |a| Toy::transition(states, s, a)))
                .collect();
            Toy {
                states,
                state: 1,
                start: 0,
                obs_space: Discrete::new(states),
                act_space: Discrete::new(actions),
                outcomes,
                follows_model: true,
            }
        }

        fn transition(states: usize, s: usize, action: usize) -> Outcome {
            let next = (s * 7 + action * 3 + 1) % states;
            let reward = match (s + 2 * action) % 5 {
                0 => -10.0,
                1 | 2 => -1.0,
                3 => 0.5,
                _ => 2.0,
            };
            Outcome {
                probability: 1.0,
                next_state: next,
                reward,
                terminated: next == 0,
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
            let o = Toy::transition(self.states, self.state, action);
            self.state = o.next_state;
            Ok(Step {
                obs: o.next_state,
                reward: o.reward,
                terminated: o.terminated,
                truncated: false,
            })
        }
    }

    impl DiscreteModel for Toy {
        fn num_states(&self) -> usize {
            self.states
        }
        fn num_actions(&self) -> usize {
            self.act_space.n
        }
        fn outcomes(&self, state: usize, action: usize) -> &[Outcome] {
            std::slice::from_ref(&self.outcomes[state * self.act_space.n + action])
        }
    }

    impl TabularEnv for Toy {
        fn steps_follow_model(&self) -> bool {
            self.follows_model
        }
    }

    /// FNV-1a over the bits of every value, so that any change shows.
    fn fingerprint(values: &[f64]) -> u64 {
        values.iter().fold(0xcbf2_9ce4_8422_2325, |h, v| {
            (h ^ v.to_bits()).wrapping_mul(0x0100_0000_01b3)
        })
    }

    /// Which loop trains.
    #[derive(Debug, Clone, Copy, PartialEq)]
    enum Path {
        /// `train_episode` on the env.
        Env,
        /// `train_episode_on_table` on the env's table.
        Table,
        /// Both in turn, three episodes of each.
        Alternating,
    }

    fn train(states: usize, actions: usize, episodes: usize) -> (u64, f64, usize, f64) {
        train_on(Path::Env, states, actions, episodes)
    }

    fn train_on(
        path: Path,
        states: usize,
        actions: usize,
        episodes: usize,
    ) -> (u64, f64, usize, f64) {
        let mut env = Toy::new(states, actions);
        let mut table = TableStepped::new(Toy::new(states, actions)).unwrap();
        let mut rng = rng_from_seed(7);
        let mut config = QLearningConfig::study_taxi();
        config.decay_after_episode = 20;
        config.epsilon_decay = 0.97;
        let mut learner = QLearning::new(config, QTable::zeros(states, actions, "Toy"));
        let (mut returns, mut lengths, mut deltas) = (0.0, 0, 0.0);
        for episode in 0..episodes {
            let on_table = match path {
                Path::Env => false,
                Path::Table => true,
                Path::Alternating => episode / 3 % 2 == 1,
            };
            let s = if on_table {
                learner
                    .train_episode_on_table(&mut table, None, &mut rng)
                    .unwrap()
            } else {
                // Both envs start their episodes from the same cycle of states.
                table.reset(None);
                learner.train_episode(&mut env, None, &mut rng).unwrap()
            };
            if on_table {
                env.reset(None);
            }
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

    /// The table loop learns exactly what the env loop learns (pinned above), for
    /// the specialised width (6) and others, alone or taking turns with it.
    #[test]
    fn table_training_is_env_training_bit_for_bit() {
        for actions in [2, 3, 5, 6] {
            let env = train_on(Path::Env, 23, actions, 400);
            assert_eq!(train_on(Path::Table, 23, actions, 400), env, "{actions}");
            assert_eq!(
                train_on(Path::Alternating, 23, actions, 400),
                env,
                "{actions}"
            );
        }
    }

    #[test]
    fn the_table_path_refuses_what_it_cannot_step_exactly() {
        let mut toy = Toy::new(5, 2);
        toy.follows_model = false;
        let err = TableStepped::new(toy).unwrap_err().to_string();
        assert!(err.contains("its steps do not follow its table"), "{err}");

        let mut toy = Toy::new(5, 2);
        toy.outcomes[3].probability = 0.5;
        let err = TableStepped::new(toy).unwrap_err().to_string();
        assert!(
            err.contains("action 1 in state 1 has its only outcome at probability 0.5, not 1"),
            "{err}"
        );

        let mut toy = Toy::new(5, 2);
        toy.outcomes[4].next_state = 5;
        let err = TableStepped::new(toy).unwrap_err().to_string();
        assert!(
            err.contains("action 0 in state 2 leads to state 5, out of range"),
            "{err}"
        );

        let mut table = TableStepped::new(Toy::new(5, 2)).unwrap();
        let mut learner = QLearning::new(QLearningConfig::study_taxi(), QTable::zeros(5, 3, "Toy"));
        let err = learner
            .train_episode_on_table(&mut table, None, &mut rng_from_seed(0))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("5 states x 2 actions, the Q-table 5 x 3"),
            "{err}"
        );
    }

    #[test]
    fn the_table_steps_as_the_env() {
        let mut env = Toy::new(11, 3);
        let mut table = TableStepped::new(Toy::new(11, 3)).unwrap();
        assert_eq!(table.step(0), Err(rl_core::Error::NotReset));
        for episode in 0..20 {
            assert_eq!(env.reset(None), table.reset(None));
            for step in 0..30 {
                let action = (episode + step) % 3;
                assert_eq!(env.step(action).unwrap(), table.step(action).unwrap());
                assert_eq!(table.state(), Some(env.state));
            }
        }
        assert!(matches!(
            table.step(3),
            Err(rl_core::Error::InvalidAction { .. })
        ));
    }
}
