//! Environments whose dynamics are a known finite table, for planning (value iteration)
//! and for stepping the table in place of the env.

/// One outcome of taking an action in a state: Gymnasium's `P[s][a]` entries.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome {
    /// Probability of this outcome.
    pub probability: f64,
    /// The state reached.
    pub next_state: usize,
    /// The reward received.
    pub reward: f64,
    /// Whether the state reached is terminal.
    pub terminated: bool,
}

/// A finite MDP with its transition table exposed, as Gymnasium's toy-text `env.P`.
pub trait DiscreteModel {
    /// Number of states.
    fn num_states(&self) -> usize;
    /// Number of actions.
    fn num_actions(&self) -> usize;
    /// The outcomes of `action` in `state`; their probabilities sum to one.
    fn outcomes(&self, state: usize, action: usize) -> &[Outcome];
}

/// An environment whose `step` is nothing but its [`DiscreteModel`]: what lets
/// an agent step a copy of the table instead of the env and get the same episodes.
pub trait TabularEnv: crate::Env<Obs = usize, Action = usize> + DiscreteModel {
    /// `true` when, from the state it last returned, `step(action)` for an
    /// action in range returns one of `outcomes(state, action)` (its next state
    /// as the observation, its reward and `terminated`, never `truncated`),
    /// drawn with the listed probabilities, and depends on nothing else: no
    /// hidden state and, where the outcome is certain, no random draw. `reset`
    /// may draw from the env's own generator.
    fn steps_follow_model(&self) -> bool;
}
