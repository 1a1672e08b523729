//! An env checker in the spirit of Gymnasium's `check_env`.

use std::fmt::Debug;

use crate::{Env, Error, Result, Space, rng_from_seed};

/// One recorded step: observation, reward, terminated, truncated.
type Record<O> = (O, f64, bool, bool);

/// What [`check_env`] exercised.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckReport {
    /// Episodes played per run.
    pub episodes: usize,
    /// Steps taken in the first run.
    pub steps: usize,
}

/// Checks the contract every environment must keep:
///
/// * the first observation and every later one lie in the observation space;
/// * `reset(Some(seed))` is reproducible, also on a fresh instance;
/// * the same seed and the same actions give the same trajectory, step for step;
/// * an action sampled from the action space is accepted;
/// * after `terminated` or `truncated` a reset starts a new episode.
///
/// `make` builds a fresh environment; `episodes` episodes of at most
/// `max_steps` random steps are played twice from `seed` and compared.
pub fn check_env<E, F>(make: F, seed: u64, episodes: usize, max_steps: usize) -> Result<CheckReport>
where
    E: Env,
    E::Obs: PartialEq + Debug,
    E::Action: Debug,
    F: Fn() -> E,
{
    let mut a = make();
    let mut b = make();
    let first_a = a.reset(Some(seed));
    let first_b = b.reset(Some(seed));
    if first_a != first_b {
        return Err(Error::Check(format!(
            "reset({seed}) differs between two fresh envs: {first_a:?} vs {first_b:?}"
        )));
    }
    let again = a.reset(Some(seed));
    if again != first_a {
        return Err(Error::Check(format!(
            "reset({seed}) twice on one env differs: {first_a:?} vs {again:?}"
        )));
    }

    let run = |env: &mut E| -> Result<Vec<Record<E::Obs>>> {
        let mut rng = rng_from_seed(seed ^ 0x9E37_79B9_7F4A_7C15);
        let mut trace = Vec::new();
        for episode in 0..episodes {
            let obs = env.reset(if episode == 0 { Some(seed) } else { None });
            if !env.observation_space().contains(&obs) {
                return Err(Error::Check(format!(
                    "reset observation outside the space: {obs:?}"
                )));
            }
            trace.push((obs, 0.0, false, false));
            for _ in 0..max_steps {
                let action = env.action_space().sample(&mut rng);
                if !env.action_space().contains(&action) {
                    return Err(Error::Check(format!(
                        "sampled action {action:?} not contained in its space"
                    )));
                }
                let step = env.step(action)?;
                if !env.observation_space().contains(&step.obs) {
                    return Err(Error::Check(format!(
                        "observation outside the space: {:?}",
                        step.obs
                    )));
                }
                if !step.reward.is_finite() {
                    return Err(Error::Check(format!(
                        "reward is not finite: {}",
                        step.reward
                    )));
                }
                let done = step.done();
                trace.push((step.obs, step.reward, step.terminated, step.truncated));
                if done {
                    break;
                }
            }
        }
        Ok(trace)
    };

    let trace_a = run(&mut a)?;
    let trace_b = run(&mut b)?;
    if let Some(i) = (0..trace_a.len().min(trace_b.len())).find(|&i| trace_a[i] != trace_b[i]) {
        return Err(Error::Check(format!(
            "same seed and actions, different step {i}: {:?} vs {:?}",
            trace_a[i], trace_b[i]
        )));
    }
    if trace_a.len() != trace_b.len() {
        return Err(Error::Check(
            "same seed and actions, different episode lengths".into(),
        ));
    }
    Ok(CheckReport {
        episodes,
        steps: trace_a.len(),
    })
}
