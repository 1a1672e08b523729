//! The environment trait and the value returned by one step.

use crate::{Result, Space};

/// What one call to [`Env::step`] returns, as in Gymnasium.
///
/// There is never a single `done`: `terminated` means the MDP reached a
/// terminal state (no bootstrapping), `truncated` means the episode was cut
/// short from outside, usually by a time limit (bootstrap through it).
#[derive(Debug, Clone, PartialEq)]
pub struct Step<O> {
    /// The observation after the step.
    pub obs: O,
    /// The reward for the transition.
    pub reward: f64,
    /// A terminal state of the MDP was reached.
    pub terminated: bool,
    /// The episode was cut short (time limit or similar).
    pub truncated: bool,
}

impl<O> Step<O> {
    /// The episode is over, for either reason.
    pub fn done(&self) -> bool {
        self.terminated || self.truncated
    }
}

/// A Gymnasium-style environment.
///
/// * `reset(Some(seed))` reseeds the env's own generator and is reproducible;
///   `reset(None)` continues from the generator's current state.
/// * `step` validates its action: an action outside [`Env::action_space`] is
///   an [`crate::Error::InvalidAction`], never a panic.
pub trait Env {
    /// What the agent observes.
    type Obs: Clone;
    /// What the agent does.
    type Action: Copy;
    /// The space observations lie in.
    type ObsSpace: Space<Item = Self::Obs>;
    /// The space actions lie in.
    type ActSpace: Space<Item = Self::Action>;

    /// The observation space.
    fn observation_space(&self) -> &Self::ObsSpace;
    /// The action space.
    fn action_space(&self) -> &Self::ActSpace;
    /// Start a new episode and return its first observation.
    fn reset(&mut self, seed: Option<u64>) -> Self::Obs;
    /// Advance the environment by one action.
    fn step(&mut self, action: Self::Action) -> Result<Step<Self::Obs>>;
}

impl<E: Env + ?Sized> Env for Box<E> {
    type Obs = E::Obs;
    type Action = E::Action;
    type ObsSpace = E::ObsSpace;
    type ActSpace = E::ActSpace;

    fn observation_space(&self) -> &Self::ObsSpace {
        (**self).observation_space()
    }
    fn action_space(&self) -> &Self::ActSpace {
        (**self).action_space()
    }
    fn reset(&mut self, seed: Option<u64>) -> Self::Obs {
        (**self).reset(seed)
    }
    fn step(&mut self, action: Self::Action) -> Result<Step<Self::Obs>> {
        (**self).step(action)
    }
}
