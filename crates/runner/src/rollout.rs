//! The runner's side of the one episode loop ([`rl_core::play_episode`]): episodes from the
//! runner's seeds, the GIFs, and the measures every evaluation table reports.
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
use env_highway::{Driving, HighwayEnv};
use rl_core::{Env, EnvPolicy, Episode, Rng, StepObserver};
use serde::{Deserialize, Serialize};

#[cfg(feature = "full")]
use crate::narrate::{Narrator, say};
use crate::seeds;

/// Plays `episodes` episodes of `policy`, resetting `env` from `first_seed`, `first_seed + 1`, ...
pub fn play<E, P, O>(
    env: &mut E,
    policy: &mut P,
    episodes: usize,
    first_seed: u64,
    rng: &mut Rng,
    observer: O,
) -> Result<Vec<Episode<O::Record>>>
where
    E: Env,
    P: EnvPolicy<E> + ?Sized,
    O: StepObserver<E>,
{
    let seeds = seeds::consecutive(first_seed, episodes);
    Ok(rl_core::play(env, policy, seeds, rng, observer)?)
}

#[cfg(feature = "full")]
/// Plays one highway episode from reset seed `seed` and writes every simulation frame into
/// an animated GIF played at real time, telling `narrator` where.
pub fn record_gif<P: EnvPolicy<HighwayEnv> + ?Sized>(
    env: &mut HighwayEnv,
    policy: &mut P,
    seed: u64,
    rng: &mut Rng,
    path: &Path,
    narrator: &dyn Narrator,
) -> Result<()> {
    use env_highway::render::GifRecorder;
    let obs = env.reset(Some(seed));
    let mut gif = GifRecorder::new();
    gif.capture(env);
    rl_core::play_episode_with(
        env,
        policy,
        obs,
        rng,
        usize::MAX,
        |env, action| env.step_with_frames(action, |e| gif.capture(e)),
        (),
    )?;
    let fps = f64::from(env.config().simulation_frequency);
    gif.save_gif(path, fps)
        .with_context(|| format!("writing {}", path.display()))?;
    say!(narrator, "wrote {} frames to {}", gif.len(), path.display());
    Ok(())
}

#[cfg(feature = "full")]
/// Plays one episode of a scenario env from reset seed `seed`, at most `cap` steps, and
/// writes every simulation frame into an animated GIF played at real time, telling
/// `narrator` where.
pub fn record_scenario_gif<P>(
    env: &mut env_highway::scenarios::any::AnyScenarioEnv,
    policy: &mut P,
    seed: u64,
    rng: &mut Rng,
    cap: usize,
    path: &Path,
    narrator: &dyn Narrator,
) -> Result<()>
where
    P: EnvPolicy<env_highway::scenarios::any::AnyScenarioEnv> + ?Sized,
{
    use env_highway::render::{GifRecorder, render_world};
    let obs = env.reset(Some(seed));
    let keys = env.common_keys().clone();
    let mut gif = GifRecorder::new();
    gif.push(env.render());
    rl_core::play_episode_with(
        env,
        policy,
        obs,
        rng,
        cap,
        |env, action| {
            env.step_with_frames(action, |world, ego| {
                gif.push(render_world(world, ego, &keys))
            })
        },
        (),
    )?;
    let fps = f64::from(keys.simulation_frequency);
    gif.save_gif(path, fps)
        .with_context(|| format!("writing {}", path.display()))?;
    say!(narrator, "wrote {} frames to {}", gif.len(), path.display());
    Ok(())
}

/// What the measures read of an episode's record: a crash and the summed speed, where the
/// env has them.
pub trait Measured {
    /// The episode ended in a crash.
    fn crashed(&self) -> bool;
    /// Sum of the speed over its steps \[m/s\].
    fn speed_sum(&self) -> f64;
}

/// Envs without crashes or speeds (Taxi, CartPole).
impl Measured for () {
    fn crashed(&self) -> bool {
        false
    }
    fn speed_sum(&self) -> f64 {
        0.0
    }
}

#[cfg(feature = "full")]
impl Measured for Driving {
    fn crashed(&self) -> bool {
        self.crashed
    }
    fn speed_sum(&self) -> f64 {
        self.speed_sum
    }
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
    pub fn of<R: Measured>(outcomes: &[Episode<R>]) -> Self {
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
            crash_rate: outcomes.iter().filter(|o| o.record.crashed()).count() as f64 / n,
            mean_speed: outcomes.iter().map(|o| o.record.speed_sum()).sum::<f64>()
                / steps.max(1) as f64,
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
    use rl_core::EpisodeEnd;

    fn episode(episode_return: f64, length: usize) -> Episode {
        Episode {
            episode_return,
            length,
            end: EpisodeEnd::Terminated,
            record: (),
        }
    }

    #[test]
    fn the_measures_of_episodes_without_crashes_or_speeds() {
        let m = Measures::of(&[episode(1.0, 2), episode(3.0, 4)]);
        assert_eq!((m.episodes, m.mean_return, m.std_return), (2, 2.0, 1.0));
        assert_eq!((m.mean_length, m.steps()), (3.0, 6.0));
        assert_eq!((m.crash_rate, m.mean_speed), (0.0, 0.0));
    }

    #[cfg(feature = "full")]
    #[test]
    fn the_mean_speed_is_over_steps_and_the_crash_rate_over_episodes() {
        let drive = |crashed, speed_sum, length| Episode {
            episode_return: 0.0,
            length,
            end: EpisodeEnd::Terminated,
            record: Driving { crashed, speed_sum },
        };
        let m = Measures::of(&[drive(true, 30.0, 1), drive(false, 60.0, 3)]);
        assert_eq!((m.crash_rate, m.mean_speed), (0.5, 22.5));
    }
}
