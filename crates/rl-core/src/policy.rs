//! The policy trait: anything that maps an observation to an action.

use crate::{Rng, Space};

/// Maps an observation to an action: a greedy agent, a random agent, a
/// trained network, a fixed controller or a safety shield around another policy.
///
/// The generator is passed in so that stochastic policies stay reproducible.
pub trait Policy<O, A> {
    /// Choose an action for `obs`.
    fn act(&mut self, obs: &O, rng: &mut Rng) -> A;
}

/// Draws every action uniformly from an action space.
#[derive(Debug, Clone)]
pub struct RandomPolicy<S> {
    space: S,
}

impl<S> RandomPolicy<S> {
    /// A random policy over `space`.
    pub fn new(space: S) -> Self {
        RandomPolicy { space }
    }
}

impl<O, S: Space> Policy<O, S::Item> for RandomPolicy<S> {
    fn act(&mut self, _obs: &O, rng: &mut Rng) -> S::Item {
        self.space.sample(rng)
    }
}

/// A policy from a closure, for fixed controllers and tests.
pub struct FnPolicy<F>(pub F);

impl<F> std::fmt::Debug for FnPolicy<F> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("FnPolicy")
    }
}

impl<O, A, F: FnMut(&O) -> A> Policy<O, A> for FnPolicy<F> {
    fn act(&mut self, obs: &O, _rng: &mut Rng) -> A {
        (self.0)(obs)
    }
}

impl<O, A, P: Policy<O, A> + ?Sized> Policy<O, A> for &mut P {
    fn act(&mut self, obs: &O, rng: &mut Rng) -> A {
        (**self).act(obs, rng)
    }
}
