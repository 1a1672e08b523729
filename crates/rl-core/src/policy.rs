//! The policy traits: [`Policy`] maps an observation to an action; [`EnvPolicy`] may also
//! read the environment (a safety shield, a planner on copies of the env).
//!
//! Their methods have different names (`act` and `act_in`), so a type that is both never
//! makes a call ambiguous.

use crate::{Env, Rng, Space};

/// Maps an observation to an action: a greedy agent, a random agent, a
/// trained network, a fixed controller or a safety shield around another policy.
///
/// The generator is passed in so that stochastic policies stay reproducible.
pub trait Policy<O, A> {
    /// Choose an action for `obs`.
    fn act(&mut self, obs: &O, rng: &mut Rng) -> A;

    /// Hears that a new episode starts, before its first [`Policy::act`]: a policy with
    /// per-episode state (an action sequence, a recurrent state, a plan) resets it here.
    /// Stable-Baselines3 passes the same signal as `predict(..., episode_start=...)`.
    /// Whoever plays a policy calls it at every reset; the default does nothing.
    fn episode_start(&mut self) {}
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
    fn episode_start(&mut self) {
        (**self).episode_start();
    }
}

impl<O, A, P: Policy<O, A> + ?Sized> Policy<O, A> for Box<P> {
    fn act(&mut self, obs: &O, rng: &mut Rng) -> A {
        (**self).act(obs, rng)
    }
    fn episode_start(&mut self) {
        (**self).episode_start();
    }
}

/// A policy that may read the environment's state as well as the observation: a safety
/// shield that simulates the scene forward, a planner that searches on copies of the env.
///
/// Every [`Policy`] is one (it ignores the env), so a rollout that takes an `EnvPolicy`
/// plays both kinds. Its episode hook sees the first state of the episode.
pub trait EnvPolicy<E: Env> {
    /// Hears that a new episode starts in `env` (just reset), before its first
    /// [`EnvPolicy::act_in`]; the default does nothing.
    fn episode_start_in(&mut self, env: &E) {
        let _ = env;
    }

    /// Choose an action for `obs`, the observation of `env`'s current state.
    fn act_in(&mut self, env: &E, obs: &E::Obs, rng: &mut Rng) -> E::Action;
}

impl<E: Env, P: Policy<E::Obs, E::Action> + ?Sized> EnvPolicy<E> for P {
    fn episode_start_in(&mut self, _env: &E) {
        Policy::episode_start(self);
    }

    fn act_in(&mut self, _env: &E, obs: &E::Obs, rng: &mut Rng) -> E::Action {
        Policy::act(self, obs, rng)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Discrete, Result, Step, rng_from_seed};

    /// Counts the episodes it heard of and the actions it took since the last one.
    #[derive(Debug, Default)]
    struct Counting {
        episodes: usize,
        since_start: usize,
    }

    impl Policy<usize, usize> for Counting {
        fn act(&mut self, _obs: &usize, _rng: &mut Rng) -> usize {
            self.since_start += 1;
            self.since_start
        }
        fn episode_start(&mut self) {
            self.episodes += 1;
            self.since_start = 0;
        }
    }

    #[derive(Debug)]
    struct Still(Discrete);

    impl Env for Still {
        type Obs = usize;
        type Action = usize;
        type ObsSpace = Discrete;
        type ActSpace = Discrete;
        fn observation_space(&self) -> &Discrete {
            &self.0
        }
        fn action_space(&self) -> &Discrete {
            &self.0
        }
        fn reset(&mut self, _seed: Option<u64>) -> usize {
            0
        }
        fn step(&mut self, _action: usize) -> Result<Step<usize>> {
            Ok(Step {
                obs: 0,
                reward: 0.0,
                terminated: false,
                truncated: false,
            })
        }
    }

    #[test]
    fn the_episode_hook_reaches_the_policy_through_references_boxes_and_env_policies() {
        let mut rng = rng_from_seed(0);
        let mut policy = Counting::default();
        assert_eq!(Policy::act(&mut policy, &0, &mut rng), 1);
        assert_eq!(Policy::act(&mut policy, &0, &mut rng), 2);
        Policy::episode_start(&mut &mut policy);
        assert_eq!((policy.episodes, policy.since_start), (1, 0));

        let mut boxed: Box<dyn Policy<usize, usize>> = Box::new(Counting::default());
        boxed.act(&0, &mut rng);
        boxed.episode_start();
        assert_eq!(boxed.act(&0, &mut rng), 1, "the box forwards the hook");

        let env = Still(Discrete::new(3));
        let mut as_env_policy = Counting::default();
        EnvPolicy::act_in(&mut as_env_policy, &env, &0, &mut rng);
        EnvPolicy::episode_start_in(&mut as_env_policy, &env);
        assert_eq!(as_env_policy.episodes, 1);
        assert_eq!(EnvPolicy::act_in(&mut as_env_policy, &env, &0, &mut rng), 1);
    }
}
