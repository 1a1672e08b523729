//! A shield around any policy that plays the highway env.

use env_highway::HighwayEnv;
use rl_core::{EnvPolicy, Rng};

use crate::shield::SafetyShield;

/// A policy whose every action passes through a [`SafetyShield`].
///
/// The inner policy may read only the observation (every [`rl_core::Policy`] is an
/// [`EnvPolicy`]) or the env as well (a planner); the shield reads the scene (positions,
/// speeds, lanes and the other drivers' state, which the observation leaves out or clips)
/// to simulate it forward, so a shielded policy is an [`EnvPolicy`] and never a plain
/// [`rl_core::Policy`].
#[derive(Debug, Clone)]
pub struct ShieldedPolicy<P> {
    /// The wrapped policy.
    pub policy: P,
    /// The shield, with its statistics.
    pub shield: SafetyShield,
}

impl<P> ShieldedPolicy<P> {
    /// `policy` behind `shield`.
    pub fn new(policy: P, shield: SafetyShield) -> Self {
        ShieldedPolicy { policy, shield }
    }
}

/// The inner policy hears each episode start and proposes; the shield decides.
impl<P: EnvPolicy<HighwayEnv>> EnvPolicy<HighwayEnv> for ShieldedPolicy<P> {
    fn episode_start_in(&mut self, env: &HighwayEnv) {
        self.policy.episode_start_in(env);
    }

    fn act_in(&mut self, env: &HighwayEnv, obs: &Vec<f32>, rng: &mut Rng) -> usize {
        let proposed = self.policy.act_in(env, obs, rng);
        self.shield.act(env, proposed)
    }
}
