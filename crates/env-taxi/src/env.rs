//! The Taxi environment: configuration, `reset`, `step`, and the transition table it exposes.

use std::fmt;

use rand::RngExt;
use rl_core::{
    Discrete, DiscreteModel, Env, Outcome, Rng, Step, TabularEnv, TimeLimit, rng_from_seed,
};

use crate::map::{
    NUM_ACTIONS, NUM_DESTINATIONS, NUM_STATES, action_mask, decode_unchecked, encode_unchecked,
};
use crate::table::{FICKLE_PROBABILITY, Table};

/// The step limit `gym.make("Taxi-v4")` wraps the env in.
pub const MAX_EPISODE_STEPS: usize = 200;

/// Seed of the generator a fresh env holds until its first seeded reset.
const DEFAULT_SEED: u64 = 0;

/// The options of Gymnasium's Taxi-v4 (`gym.make("Taxi-v4", is_rainy=..., fickle_passenger=...)`).
///
/// Both off is Taxi-v3's deterministic dynamics, the ones the study uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct TaxiConfig {
    /// Moves go the intended way with probability 0.8 and slip to either side
    /// with 0.1 each; pickup and dropoff stay certain.
    pub is_rainy: bool,
    /// In 30% of the episodes (decided at reset) the passenger picks a new
    /// destination, uniformly among the other three, on the first move that
    /// changes the taxi's square after they boarded.
    pub fickle_passenger: bool,
}

/// What Gymnasium's Taxi returns in `info`: the probability of the outcome
/// drawn and the action mask of the current state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaxiInfo {
    /// `info["prob"]`: 1 after reset, else the probability of the outcome the last step drew.
    pub prob: f64,
    /// `info["action_mask"]`: which actions change the current state.
    pub action_mask: [bool; NUM_ACTIONS],
}

/// Taxi-v3 as Gymnasium 1.4.0 has it (`Taxi-v4` with the two options), without a time limit.
///
/// Observations are state indices in `0..500`, actions in `0..6`. See the crate docs.
#[derive(Clone)]
pub struct Taxi {
    config: TaxiConfig,
    table: &'static Table,
    state: Option<usize>,
    last_action: Option<usize>,
    last_prob: f64,
    /// This episode's passenger will change their mind on the next move with them aboard.
    fickle_step: bool,
    rng: Rng,
    observation_space: Discrete,
    action_space: Discrete,
}

impl fmt::Debug for Taxi {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Taxi")
            .field("config", &self.config)
            .field("state", &self.state)
            .field("last_action", &self.last_action)
            .field("fickle_step", &self.fickle_step)
            .finish_non_exhaustive()
    }
}

impl Default for Taxi {
    fn default() -> Self {
        Taxi::new(TaxiConfig::default())
    }
}

/// Taxi with Gymnasium's 200-step limit, as `gym.make("Taxi-v4", ...)` builds it.
pub fn make(config: TaxiConfig) -> TimeLimit<Taxi> {
    TimeLimit::new(Taxi::new(config), MAX_EPISODE_STEPS)
}

#[cold]
#[inline(never)]
fn invalid_action(action: usize) -> rl_core::Error {
    rl_core::Error::InvalidAction {
        action: action.to_string(),
        space: Discrete::new(NUM_ACTIONS).to_string(),
    }
}

impl Taxi {
    /// A new env; call [`Env::reset`] before stepping.
    pub fn new(config: TaxiConfig) -> Self {
        Taxi {
            config,
            table: Table::get(config.is_rainy),
            state: None,
            last_action: None,
            last_prob: 1.0,
            fickle_step: false,
            rng: rng_from_seed(DEFAULT_SEED),
            observation_space: Discrete::new(NUM_STATES),
            action_space: Discrete::new(NUM_ACTIONS),
        }
    }

    /// The configuration the env was built with.
    pub fn config(&self) -> TaxiConfig {
        self.config
    }

    /// The current state, `None` before the first reset.
    pub fn state(&self) -> Option<usize> {
        self.state
    }

    /// Put the taxi in `state` (for planning, tests and replays); the last
    /// action is forgotten and the episode's fickleness is kept.
    pub fn set_state(&mut self, state: usize) -> crate::Result<()> {
        crate::decode(state)?;
        self.state = Some(state);
        self.last_action = None;
        self.last_prob = 1.0;
        Ok(())
    }

    /// The last action taken, `None` right after a reset.
    pub fn last_action(&self) -> Option<usize> {
        self.last_action
    }

    /// Gymnasium's `info` for the current state; `Err(NotReset)` before the first reset.
    pub fn info(&self) -> rl_core::Result<TaxiInfo> {
        let state = self.state.ok_or(rl_core::Error::NotReset)?;
        Ok(TaxiInfo {
            prob: self.last_prob,
            action_mask: action_mask(state),
        })
    }

    /// The states `reset` draws from, uniformly: the 300 with the passenger
    /// waiting at a pad that is not their destination, ascending.
    pub fn initial_states(&self) -> &'static [usize] {
        &self.table.initial_states
    }

    /// Gymnasium's ANSI render of the current state, with the last action's
    /// name on the line below the map (an empty line right after reset);
    /// `Error::Env(NotReset)` before the first reset.
    pub fn render(&self) -> crate::Result<String> {
        let state = self.state.ok_or(rl_core::Error::NotReset)?;
        crate::render_ansi(state, self.last_action)
    }

    /// Draw one of `outcomes` as Gymnasium's `categorical_sample`: the first
    /// whose running sum of probabilities exceeds a uniform draw in `[0, 1)`.
    #[inline]
    fn sample(&mut self, outcomes: &'static [Outcome]) -> &'static Outcome {
        if outcomes.len() == 1 {
            return &outcomes[0];
        }
        let u: f64 = self.rng.random();
        let mut cumulative = 0.0;
        for outcome in outcomes {
            cumulative += outcome.probability;
            if cumulative > u {
                return outcome;
            }
        }
        // No running sum exceeded the draw (rounding): numpy's argmax of all-false is 0.
        &outcomes[0]
    }
}

impl Env for Taxi {
    type Obs = usize;
    type Action = usize;
    type ObsSpace = Discrete;
    type ActSpace = Discrete;

    fn observation_space(&self) -> &Discrete {
        &self.observation_space
    }

    fn action_space(&self) -> &Discrete {
        &self.action_space
    }

    fn reset(&mut self, seed: Option<u64>) -> usize {
        if let Some(seed) = seed {
            self.rng = rng_from_seed(seed);
        }
        let initial = &self.table.initial_states;
        let state = initial[self.rng.random_range(0..initial.len())];
        self.state = Some(state);
        self.last_action = None;
        self.last_prob = 1.0;
        // Drawn only when the option is on, as in Gymnasium.
        self.fickle_step =
            self.config.fickle_passenger && self.rng.random::<f64>() < FICKLE_PROBABILITY;
        state
    }

    #[inline]
    fn step(&mut self, action: usize) -> rl_core::Result<Step<usize>> {
        if action >= NUM_ACTIONS {
            return Err(invalid_action(action));
        }
        let Some(state) = self.state else {
            return Err(rl_core::Error::NotReset);
        };
        let table: &'static Table = self.table;
        let outcome = self.sample(table.outcomes(state, action));
        let mut next = outcome.next_state;
        if self.fickle_step {
            let (old_row, old_col, old_pass, old_dest) = decode_unchecked(state);
            let (row, col, pass_loc, _) = decode_unchecked(next);
            if old_pass == crate::IN_TAXI && (row, col) != (old_row, old_col) {
                self.fickle_step = false;
                // Uniform among the other three destinations, in index order.
                let k = self.rng.random_range(0..NUM_DESTINATIONS - 1);
                let dest = if k >= old_dest { k + 1 } else { k };
                next = encode_unchecked(row, col, pass_loc, dest);
            }
        }
        self.state = Some(next);
        self.last_action = Some(action);
        self.last_prob = outcome.probability;
        Ok(Step {
            obs: next,
            reward: outcome.reward,
            terminated: outcome.terminated,
            truncated: false,
        })
    }
}

impl DiscreteModel for Taxi {
    fn num_states(&self) -> usize {
        NUM_STATES
    }

    fn num_actions(&self) -> usize {
        NUM_ACTIONS
    }

    /// Gymnasium's `P[state][action]`. Rainy moves list three entries
    /// (intended, left, right) even where they coincide, as Gymnasium does.
    /// The fickle passenger is not part of the table, as in Gymnasium: it is
    /// an episode-level draw applied by `step`. Out of range gives no outcomes.
    fn outcomes(&self, state: usize, action: usize) -> &[Outcome] {
        if state >= NUM_STATES || action >= NUM_ACTIONS {
            return &[];
        }
        self.table.outcomes(state, action)
    }
}

impl TabularEnv for Taxi {
    /// Every step is the table's, rainy or not, unless the passenger may be
    /// fickle: their change of mind is not in the table (nor in Gymnasium's `P`).
    fn steps_follow_model(&self) -> bool {
        !self.config.fickle_passenger
    }
}
