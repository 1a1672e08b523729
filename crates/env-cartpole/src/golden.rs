//! Replay of CartPole golden traces recorded from Gymnasium.
//!
//! The shape (see `data/golden/cartpole_v1_traces.json`): `episodes[]`, each
//! with `initial_state` (the float64 state right after reset) and `steps[]`
//! of `action`, `obs` (float32 widened), `state` (float64 after the step),
//! `reward`, `terminated`, `truncated`. An optional `config` object, at the
//! top or in an episode (which wins), carries `sutton_barto_reward`,
//! `kinematics_integrator` and `max_episode_steps` (`null` for none);
//! absent keys take CartPole-v1's defaults.
//!
//! Each episode starts from a reset whose state is overwritten with
//! `initial_state`, then the recorded actions are replayed on the Rust
//! dynamics (not re-synchronised to the recorded states), so a difference
//! shows where it first arises.
//!
//! Open-loop replay of the upright pole is chaotic: a difference of one unit
//! in the last place at the start grows to order one within 500 steps (it
//! does for three of the four long recorded episodes). The replay therefore
//! only passes when the float64 arithmetic is the reference's to the bit,
//! which it is: same operations in the same order, and the platform's
//! `sin`/`cos`, which agree with numpy's here. For the same reason the crate
//! turns on serde_json's `float_roundtrip`: the default parser may be one
//! unit in the last place off.

use rl_core::Env;
use rl_core::golden::{Comparer, close};
use serde_json::{Value, json};

use crate::{CartPole, CartPoleConfig, Error, KinematicsIntegrator, Result};

/// Absolute tolerance on a float32 observation.
pub const OBS_TOLERANCE: f64 = 1e-6;
/// Relative tolerance on the float64 state and the reward.
pub const STATE_RELATIVE_TOLERANCE: f64 = 1e-9;
/// Absolute floor under the relative state tolerance, for components that pass near zero.
pub const STATE_ABSOLUTE_FLOOR: f64 = 1e-12;

/// The result of replaying one golden document (the shared shape, with a JSON document).
pub type Replay = rl_core::golden::Replay<Value>;

/// Whether `doc` holds CartPole traces: a list `episodes` whose entries have
/// a four-number `initial_state` and a `steps` list.
pub fn recognises(doc: &Value) -> bool {
    doc.get("episodes")
        .and_then(Value::as_array)
        .is_some_and(|episodes| {
            episodes.iter().all(|e| {
                e.get("initial_state")
                    .and_then(Value::as_array)
                    .is_some_and(|s| s.len() == 4 && s.iter().all(Value::is_number))
                    && e.get("steps").is_some_and(Value::is_array)
            })
        })
}

fn malformed(what: impl Into<String>) -> Error {
    Error::Golden(what.into())
}

fn apply_config(
    mut config: CartPoleConfig,
    raw: Option<&Value>,
    at: &str,
) -> Result<CartPoleConfig> {
    let Some(raw) = raw else {
        return Ok(config);
    };
    let raw = raw
        .as_object()
        .ok_or_else(|| malformed(format!("{at}config is not an object")))?;
    if let Some(v) = raw.get("sutton_barto_reward") {
        config.sutton_barto_reward = v
            .as_bool()
            .ok_or_else(|| malformed(format!("{at}config.sutton_barto_reward is not a boolean")))?;
    }
    if let Some(v) = raw.get("kinematics_integrator") {
        let name = v.as_str().ok_or_else(|| {
            malformed(format!("{at}config.kinematics_integrator is not a string"))
        })?;
        config.kinematics_integrator = name.parse::<KinematicsIntegrator>()?;
    }
    if let Some(v) = raw.get("max_episode_steps") {
        config.max_episode_steps = if v.is_null() {
            None
        } else {
            Some(v.as_u64().ok_or_else(|| {
                malformed(format!(
                    "{at}config.max_episode_steps is not a non-negative integer or null"
                ))
            })? as usize)
        };
    }
    Ok(config)
}

fn floats<const N: usize>(v: Option<&Value>, at: &str) -> Result<[f64; N]> {
    let items = v
        .ok_or_else(|| malformed(format!("{at}: missing")))?
        .as_array()
        .ok_or_else(|| malformed(format!("{at}: not a list")))?;
    if items.len() != N {
        return Err(malformed(format!(
            "{at}: {} numbers, expected {N}",
            items.len()
        )));
    }
    let mut out = [0.0; N];
    for (o, item) in out.iter_mut().zip(items) {
        *o = item
            .as_f64()
            .ok_or_else(|| malformed(format!("{at}: {item} is not a number")))?;
    }
    Ok(out)
}

fn field<'a>(step: &'a Value, key: &str, at: &str) -> Result<&'a Value> {
    step.get(key)
        .ok_or_else(|| malformed(format!("{at}: missing `{key}`")))
}

fn flag(step: &Value, key: &str, at: &str) -> Result<bool> {
    field(step, key, at)?
        .as_bool()
        .ok_or_else(|| malformed(format!("{at}: `{key}` is not a boolean")))
}

/// Replay every episode of a CartPole trace document against the Rust env.
///
/// Observations are compared to [`OBS_TOLERANCE`] absolute, states and
/// rewards to [`STATE_RELATIVE_TOLERANCE`] relative (with
/// [`STATE_ABSOLUTE_FLOOR`]), flags exactly. A missing or ill-typed field,
/// or an action outside `{0, 1}`, is an error that says where.
pub fn replay(doc: &Value) -> Result<Replay> {
    let episodes = doc
        .get("episodes")
        .ok_or_else(|| malformed("missing `episodes`"))?
        .as_array()
        .ok_or_else(|| malformed("`episodes` is not a list"))?;
    let base = apply_config(CartPoleConfig::default(), doc.get("config"), "")?;
    let mut checker = Comparer::new();
    let mut emitted = doc.clone();

    for (e, episode) in episodes.iter().enumerate() {
        let at = format!("episodes[{e}]");
        let config = apply_config(base, episode.get("config"), &format!("{at}."))?;
        let initial = floats::<4>(episode.get("initial_state"), &format!("{at}.initial_state"))?;
        let steps = field(episode, "steps", &at)?
            .as_array()
            .ok_or_else(|| malformed(format!("{at}.steps is not a list")))?;

        let mut env = CartPole::new(config);
        env.reset(Some(0));
        env.set_state(initial);
        let mut emitted_steps = Vec::with_capacity(steps.len());
        for (i, recorded) in steps.iter().enumerate() {
            let at = format!("{at}.steps[{i}]");
            let action = field(recorded, "action", &at)?.as_u64().ok_or_else(|| {
                malformed(format!("{at}: `action` is not a non-negative integer"))
            })?;
            let obs = floats::<4>(recorded.get("obs"), &format!("{at}.obs"))?;
            let state = floats::<4>(recorded.get("state"), &format!("{at}.state"))?;
            let reward = field(recorded, "reward", &at)?
                .as_f64()
                .ok_or_else(|| malformed(format!("{at}: `reward` is not a number")))?;
            let terminated = flag(recorded, "terminated", &at)?;
            let truncated = flag(recorded, "truncated", &at)?;

            let step = env
                .step(usize::try_from(action).unwrap_or(usize::MAX))
                .map_err(|err| malformed(format!("{at}: {err}")))?;
            let got_state = env.state().unwrap_or_default();
            let location = || format!("episode {e}, step {i}");
            for (k, (&want, &got)) in obs.iter().zip(&step.obs).enumerate() {
                let got = f64::from(got);
                checker.check(
                    close(got, want, OBS_TOLERANCE, 0.0),
                    location,
                    || format!("obs[{k}]"),
                    want,
                    got,
                );
            }
            for (k, (&want, &got)) in state.iter().zip(&got_state).enumerate() {
                checker.check(
                    close(got, want, STATE_ABSOLUTE_FLOOR, STATE_RELATIVE_TOLERANCE),
                    location,
                    || format!("state[{k}]"),
                    want,
                    got,
                );
            }
            checker.check(
                close(
                    step.reward,
                    reward,
                    STATE_ABSOLUTE_FLOOR,
                    STATE_RELATIVE_TOLERANCE,
                ),
                location,
                || "reward".into(),
                reward,
                step.reward,
            );
            checker.check(
                terminated == step.terminated,
                location,
                || "terminated".into(),
                terminated,
                step.terminated,
            );
            checker.check(
                truncated == step.truncated,
                location,
                || "truncated".into(),
                truncated,
                step.truncated,
            );

            let mut out = recorded.clone();
            out["obs"] = json!(step.obs.map(f64::from));
            out["state"] = json!(got_state);
            out["reward"] = json!(step.reward);
            out["terminated"] = json!(step.terminated);
            out["truncated"] = json!(step.truncated);
            emitted_steps.push(out);
        }
        emitted["episodes"][e]["steps"] = Value::Array(emitted_steps);
    }
    Ok(checker.finish(emitted))
}
