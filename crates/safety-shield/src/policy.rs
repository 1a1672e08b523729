//! A shield around any policy, and an episode runner for evaluations.

use env_highway::HighwayEnv;
use rl_core::{Env, EnvPolicy, Policy, Rng};

use crate::error::Result;
use crate::shield::SafetyShield;

/// A policy whose every action passes through a [`SafetyShield`].
///
/// It is not an [`rl_core::Policy`] itself: the policy sees only the observation,
/// while the shield reads the scene (positions, speeds, lanes and the other drivers'
/// state, which the observation leaves out or clips) to simulate it forward, so
/// [`ShieldedPolicy::act`] takes the env as well.
#[derive(Debug, Clone)]
pub struct ShieldedPolicy<P> {
    /// The wrapped policy.
    pub policy: P,
    /// The shield, with its statistics.
    pub shield: SafetyShield,
}

impl<P: Policy<Vec<f32>, usize>> ShieldedPolicy<P> {
    /// `policy` behind `shield`.
    pub fn new(policy: P, shield: SafetyShield) -> Self {
        ShieldedPolicy { policy, shield }
    }

    /// The inner policy's action for `obs`, checked by the shield in `env`'s current scene.
    pub fn act(&mut self, env: &HighwayEnv, obs: &Vec<f32>, rng: &mut Rng) -> usize {
        let proposed = self.policy.act(obs, rng);
        self.shield.act(env, proposed)
    }
}

/// A rollout plays a shielded policy as any other: the inner policy hears each episode start.
impl<P: Policy<Vec<f32>, usize>> EnvPolicy<HighwayEnv> for ShieldedPolicy<P> {
    fn episode_start_in(&mut self, _env: &HighwayEnv) {
        self.policy.episode_start();
    }

    fn act_in(&mut self, env: &HighwayEnv, obs: &Vec<f32>, rng: &mut Rng) -> usize {
        ShieldedPolicy::act(self, env, obs, rng)
    }
}

/// How one episode went.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpisodeSummary {
    /// Policy steps taken.
    pub steps: usize,
    /// The episode ended in a crash.
    pub crashed: bool,
    /// Sum of the rewards.
    pub total_reward: f64,
    /// Mean ego speed over the steps \[m/s\].
    pub mean_speed: f64,
}

/// Run one episode from `env.reset(Some(seed))` to its end, the action of each step
/// chosen by `choose(env, obs, rng)` (a policy, shielded or not).
pub fn run_episode(
    env: &mut HighwayEnv,
    seed: u64,
    rng: &mut Rng,
    mut choose: impl FnMut(&HighwayEnv, &Vec<f32>, &mut Rng) -> usize,
) -> Result<EpisodeSummary> {
    let mut obs = env.reset(Some(seed));
    let mut summary = EpisodeSummary {
        steps: 0,
        crashed: false,
        total_reward: 0.0,
        mean_speed: 0.0,
    };
    let mut speed_sum = 0.0;
    loop {
        let action = choose(env, &obs, rng);
        let step = env.step(action)?;
        summary.steps += 1;
        summary.total_reward += step.reward;
        speed_sum += env.info().speed;
        obs = step.obs;
        if step.terminated || step.truncated {
            summary.crashed = env.info().crashed;
            break;
        }
    }
    summary.mean_speed = speed_sum / summary.steps as f64;
    Ok(summary)
}
