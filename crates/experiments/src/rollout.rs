//! One episode loop for every place a policy plays: evaluation, validation, baselines,
//! the CartPole stop check, Taxi's trips and the GIFs.
//!
//! The loop hears the policy's [`EnvPolicy::episode_start_in`] after every reset, so a
//! policy with per-episode state (an action sequence, a planner) starts afresh, and a
//! shield around a policy ([`safety_shield::ShieldedPolicy`]) plays as any other policy.

#[cfg(feature = "full")]
use std::path::Path;

#[cfg(feature = "full")]
use anyhow::Context;
use anyhow::Result;
#[cfg(feature = "full")]
use env_highway::HighwayEnv;
use rl_core::{Env, EnvPolicy, Rng, Step};
use serde::{Deserialize, Serialize};

use crate::seeds;

/// One finished episode and what the environment said about it.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EpisodeOutcome {
    /// Sum of rewards.
    pub episode_return: f64,
    /// Steps.
    pub length: usize,
    /// Whether it ended in a crash.
    pub crashed: bool,
    /// Sum of the speed over its steps (divided by the length for a mean).
    pub speed_sum: f64,
    /// Whether it reached a terminal state (not a truncation or the step cap).
    pub terminated: bool,
}

/// What a rollout reads after each step: the crash flag and the speed (highway), or nothing.
pub trait Measure<E: Env> {
    /// The crash flag and the speed after `step`.
    fn after_step(&mut self, env: &E, step: &Step<E::Obs>) -> (bool, f64);
}

/// Reads nothing: environments without crashes or speeds.
#[derive(Debug, Clone, Copy)]
pub struct NoMeasure;

impl<E: Env> Measure<E> for NoMeasure {
    fn after_step(&mut self, _env: &E, _step: &Step<E::Obs>) -> (bool, f64) {
        (false, 0.0)
    }
}

/// The highway env's crash flag and ego speed.
#[cfg(feature = "full")]
#[derive(Debug, Clone, Copy)]
pub struct CrashAndSpeed;

#[cfg(feature = "full")]
impl Measure<HighwayEnv> for CrashAndSpeed {
    fn after_step(&mut self, env: &HighwayEnv, _step: &Step<Vec<f32>>) -> (bool, f64) {
        (env.info().crashed, env.info().speed)
    }
}

impl<E: Env, F: FnMut(&E, &Step<E::Obs>) -> (bool, f64)> Measure<E> for F {
    fn after_step(&mut self, env: &E, step: &Step<E::Obs>) -> (bool, f64) {
        self(env, step)
    }
}

/// Plays one episode from `env`'s current state, whose observation is `obs` (the env was
/// just reset or set), until it ends or `max_steps` steps are taken; `step` takes one
/// step (`Env::step`, or a step that also draws its frames).
pub fn play_episode<E: Env, P: EnvPolicy<E> + ?Sized>(
    env: &mut E,
    policy: &mut P,
    mut obs: E::Obs,
    rng: &mut Rng,
    max_steps: usize,
    mut step: impl FnMut(&mut E, E::Action) -> rl_core::Result<Step<E::Obs>>,
    measure: &mut impl Measure<E>,
) -> Result<EpisodeOutcome> {
    policy.episode_start_in(env);
    let mut out = EpisodeOutcome::default();
    while out.length < max_steps {
        let action = policy.act_in(env, &obs, rng);
        let s = step(env, action)?;
        out.episode_return += s.reward;
        out.length += 1;
        let (crashed, speed) = measure.after_step(env, &s);
        out.crashed |= crashed;
        out.speed_sum += speed;
        if s.done() {
            out.terminated = s.terminated;
            break;
        }
        obs = s.obs;
    }
    Ok(out)
}

/// Plays `episodes` episodes of `policy`, resetting `env` from `first_seed`, `first_seed + 1`, ...
pub fn play<E: Env, P: EnvPolicy<E> + ?Sized>(
    env: &mut E,
    policy: &mut P,
    episodes: usize,
    first_seed: u64,
    rng: &mut Rng,
    mut measure: impl Measure<E>,
) -> Result<Vec<EpisodeOutcome>> {
    seeds::consecutive(first_seed, episodes)
        .map(|seed| {
            let obs = env.reset(Some(seed));
            play_episode(env, policy, obs, rng, usize::MAX, E::step, &mut measure)
        })
        .collect()
}

#[cfg(feature = "full")]
/// Plays one highway episode from reset seed `seed` and writes every simulation frame into
/// an animated GIF played at real time.
pub fn record_gif<P: EnvPolicy<HighwayEnv> + ?Sized>(
    env: &mut HighwayEnv,
    policy: &mut P,
    seed: u64,
    rng: &mut Rng,
    path: &Path,
) -> Result<()> {
    use env_highway::render::GifRecorder;
    let obs = env.reset(Some(seed));
    let mut gif = GifRecorder::new();
    gif.capture(env);
    play_episode(
        env,
        policy,
        obs,
        rng,
        usize::MAX,
        |env, action| env.step_with_frames(action, |e| gif.capture(e)),
        &mut NoMeasure,
    )?;
    let fps = f64::from(env.config().simulation_frequency);
    gif.save_gif(path, fps)
        .with_context(|| format!("writing {}", path.display()))?;
    println!("wrote {} frames to {}", gif.len(), path.display());
    Ok(())
}

/// The measures of a set of episodes: what every evaluation table reports.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Measures {
    /// Episodes.
    pub episodes: usize,
    /// Mean return.
    pub mean_return: f64,
    /// Standard deviation of the return (population).
    pub std_return: f64,
    /// Share of episodes ending in a crash (0 where there are none).
    pub crash_rate: f64,
    /// Mean speed over all steps \[m/s\] (0 where there is none).
    pub mean_speed: f64,
    /// Mean episode length \[steps\].
    pub mean_length: f64,
}

impl Measures {
    /// The measures of `outcomes`.
    pub fn of(outcomes: &[EpisodeOutcome]) -> Self {
        let n = outcomes.len().max(1) as f64;
        let mean_return = outcomes.iter().map(|o| o.episode_return).sum::<f64>() / n;
        let var = outcomes
            .iter()
            .map(|o| (o.episode_return - mean_return).powi(2))
            .sum::<f64>()
            / n;
        let steps: usize = outcomes.iter().map(|o| o.length).sum();
        Measures {
            episodes: outcomes.len(),
            mean_return,
            std_return: var.sqrt(),
            crash_rate: outcomes.iter().filter(|o| o.crashed).count() as f64 / n,
            mean_speed: outcomes.iter().map(|o| o.speed_sum).sum::<f64>() / steps.max(1) as f64,
            mean_length: steps as f64 / n,
        }
    }

    /// Total steps of the episodes measured.
    pub fn steps(&self) -> f64 {
        self.mean_length * self.episodes as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rl_core::{Discrete, Policy, rng_from_seed};

    /// Plays `0, 1, 2, ...` from each episode's start: it needs to hear the episode start.
    #[derive(Debug, Default)]
    struct Counter(usize);

    impl Policy<usize, usize> for Counter {
        fn act(&mut self, _obs: &usize, _rng: &mut Rng) -> usize {
            self.0 += 1;
            self.0 - 1
        }
        fn episode_start(&mut self) {
            self.0 = 0;
        }
    }

    /// Ends after three steps; the reward is the action.
    #[derive(Debug)]
    struct Three {
        space: Discrete,
        t: usize,
    }

    impl Env for Three {
        type Obs = usize;
        type Action = usize;
        type ObsSpace = Discrete;
        type ActSpace = Discrete;
        fn observation_space(&self) -> &Discrete {
            &self.space
        }
        fn action_space(&self) -> &Discrete {
            &self.space
        }
        fn reset(&mut self, _seed: Option<u64>) -> usize {
            self.t = 0;
            0
        }
        fn step(&mut self, action: usize) -> rl_core::Result<Step<usize>> {
            self.t += 1;
            Ok(Step {
                obs: self.t,
                reward: action as f64,
                terminated: self.t == 3,
                truncated: false,
            })
        }
    }

    #[test]
    fn every_episode_restarts_the_policy_and_is_measured() {
        let mut env = Three {
            space: Discrete::new(10),
            t: 0,
        };
        let mut rng = rng_from_seed(0);
        let outcomes = play(&mut env, &mut Counter::default(), 3, 0, &mut rng, NoMeasure).unwrap();
        for o in &outcomes {
            assert_eq!((o.episode_return, o.length, o.terminated), (3.0, 3, true));
        }
        let m = Measures::of(&outcomes);
        assert_eq!((m.episodes, m.mean_return, m.std_return), (3, 3.0, 0.0));
        assert_eq!((m.mean_length, m.steps()), (3.0, 9.0));
    }

    #[test]
    fn a_step_cap_cuts_the_episode_without_a_terminal() {
        let mut env = Three {
            space: Discrete::new(10),
            t: 0,
        };
        let mut rng = rng_from_seed(0);
        let obs = env.reset(Some(0));
        let mut crashes = |_: &Three, s: &Step<usize>| (s.obs == 2, 1.0);
        let out = play_episode(
            &mut env,
            &mut Counter::default(),
            obs,
            &mut rng,
            2,
            Three::step,
            &mut crashes,
        )
        .unwrap();
        assert_eq!(
            (out.length, out.terminated, out.crashed, out.speed_sum),
            (2, false, true, 2.0)
        );
    }
}
