//! Environments whose dynamics are a known finite table, for planning (value iteration).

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
