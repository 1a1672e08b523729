//! A deterministic tabular env stepped on a flat copy of its transition table.

use rl_core::{Env, Step, TabularEnv};

use crate::{Error, Result};

/// One certain outcome of the table, packed for the training loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Transition {
    /// The reward received.
    pub(crate) reward: f64,
    /// The state reached.
    pub(crate) next: u32,
    /// Whether the state reached is terminal.
    pub(crate) terminated: bool,
}

/// A [`TabularEnv`] whose every step is certain, stepped on a flat copy of its
/// [`rl_core::DiscreteModel`] instead of through its own `step`.
///
/// `reset` is the wrapped env's (its draws, from its own generator); `step`
/// looks the outcome up. Both give exactly what the wrapped env gives, which
/// [`TableStepped::new`] checks it can promise: the env says its steps follow
/// its model ([`TabularEnv::steps_follow_model`]) and every `(state, action)`
/// has one outcome of probability 1. Actions are `0..num_actions` of the
/// model. The wrapped env is only reset, never stepped: its own state is the
/// start of the current episode.
///
/// [`crate::QLearning::train_episode_on_table`] trains on it with no call
/// into the env between resets.
#[derive(Debug, Clone)]
pub struct TableStepped<E> {
    env: E,
    transitions: Vec<Transition>,
    num_states: usize,
    num_actions: usize,
    state: Option<usize>,
}

impl<E: TabularEnv> TableStepped<E> {
    /// Copies the table of `env`; an error names why the env cannot be
    /// stepped on its table (its steps do not follow it, an outcome is not
    /// certain, a next state is out of range).
    pub fn new(env: E) -> Result<Self> {
        let refuse = |reason: String| Err(Error::NotTabular { reason });
        if !env.steps_follow_model() {
            return refuse("its steps do not follow its table".into());
        }
        let (num_states, num_actions) = (env.num_states(), env.num_actions());
        if num_states == 0 || num_actions == 0 {
            return refuse(format!(
                "its table has {num_states} states x {num_actions} actions"
            ));
        }
        if u32::try_from(num_states).is_err() {
            return refuse(format!("{num_states} states do not fit in 32 bits"));
        }
        let mut transitions = Vec::with_capacity(num_states * num_actions);
        for state in 0..num_states {
            for action in 0..num_actions {
                let outcome = match env.outcomes(state, action) {
                    [only] if only.probability == 1.0 => only,
                    [only] => {
                        return refuse(format!(
                            "action {action} in state {state} has its only outcome at probability {}, not 1",
                            only.probability
                        ));
                    }
                    outcomes => {
                        return refuse(format!(
                            "action {action} in state {state} has {} outcomes, not one certain one",
                            outcomes.len()
                        ));
                    }
                };
                if outcome.next_state >= num_states {
                    return refuse(format!(
                        "action {action} in state {state} leads to state {}, out of range",
                        outcome.next_state
                    ));
                }
                transitions.push(Transition {
                    reward: outcome.reward,
                    next: outcome.next_state as u32,
                    terminated: outcome.terminated,
                });
            }
        }
        Ok(TableStepped {
            env,
            transitions,
            num_states,
            num_actions,
            state: None,
        })
    }
}

impl<E> TableStepped<E> {
    /// The wrapped env (reset by this wrapper, never stepped).
    pub fn inner(&self) -> &E {
        &self.env
    }
    /// Unwrap.
    pub fn into_inner(self) -> E {
        self.env
    }
    /// Number of states of the table.
    pub fn num_states(&self) -> usize {
        self.num_states
    }
    /// Number of actions of the table.
    pub fn num_actions(&self) -> usize {
        self.num_actions
    }
    /// The current state, `None` before the first reset.
    pub fn state(&self) -> Option<usize> {
        self.state
    }

    /// The outcomes, `transitions[state * num_actions + action]`.
    pub(crate) fn transitions(&self) -> &[Transition] {
        &self.transitions
    }
    /// Records where an episode played on [`TableStepped::transitions`] stands.
    pub(crate) fn set_state(&mut self, state: usize) {
        self.state = Some(state);
    }
}

impl<E: TabularEnv> TableStepped<E> {
    /// Resets the wrapped env and returns its first state.
    pub(crate) fn reset_state(&mut self, seed: Option<u64>) -> usize {
        let state = self.env.reset(seed);
        assert!(
            state < self.num_states,
            "reset returned state {state}, outside the table's {}",
            self.num_states
        );
        self.state = Some(state);
        state
    }
}

impl<E: TabularEnv> Env for TableStepped<E> {
    type Obs = usize;
    type Action = usize;
    type ObsSpace = E::ObsSpace;
    type ActSpace = E::ActSpace;

    fn observation_space(&self) -> &Self::ObsSpace {
        self.env.observation_space()
    }
    fn action_space(&self) -> &Self::ActSpace {
        self.env.action_space()
    }
    fn reset(&mut self, seed: Option<u64>) -> usize {
        self.reset_state(seed)
    }
    fn step(&mut self, action: usize) -> rl_core::Result<Step<usize>> {
        if action >= self.num_actions {
            return Err(rl_core::Error::InvalidAction {
                action: action.to_string(),
                space: rl_core::Discrete::new(self.num_actions).to_string(),
            });
        }
        let state = self.state.ok_or(rl_core::Error::NotReset)?;
        let t = self.transitions[state * self.num_actions + action];
        let next = t.next as usize;
        self.state = Some(next);
        Ok(Step {
            obs: next,
            reward: t.reward,
            terminated: t.terminated,
            truncated: false,
        })
    }
}
