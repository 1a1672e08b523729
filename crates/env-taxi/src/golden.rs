//! Replay of Taxi golden tables recorded from Gymnasium: every transition,
//! the initial-state set, decodes, ANSI renders and action masks.
//!
//! The shape (see `data/golden/taxi_v3_table.json`):
//! `transitions[s][a]` is `[next_state, reward, terminated]` for a certain
//! outcome, or a list of `[probability, next_state, reward, terminated]` in
//! Gymnasium's `P` order for a stochastic one; `initial_states` is the set
//! `reset` draws from; `decode_examples`, `ansi_render` and `action_mask` map a
//! state (as a string key) to `[row, col, pass_loc, dest]`, the render right
//! after reset, and the 0/1 mask. An optional `config` object carries
//! `is_rainy` and `fickle_passenger` (both `false` when absent).

use rl_core::golden::{Comparer, close};
use rl_core::{DiscreteModel, Outcome};
use serde_json::{Map, Value, json};

use crate::map::{NUM_ACTIONS, NUM_STATES};
use crate::{Error, Result, Taxi, TaxiConfig, action_mask, decode, render_ansi};

/// Tolerance on a recorded probability (they are sums of a few float64 terms).
const PROBABILITY_TOLERANCE: f64 = 1e-12;

/// The result of replaying one golden document (the shared shape, with a JSON document).
pub type Replay = rl_core::golden::Replay<Value>;

/// Whether `doc` is a Taxi table: it has a `transitions` list and an `initial_states` list.
pub fn recognises(doc: &Value) -> bool {
    doc.get("transitions").is_some_and(Value::is_array)
        && doc.get("initial_states").is_some_and(Value::is_array)
}

fn malformed(what: impl Into<String>) -> Error {
    Error::Golden(what.into())
}

fn config_of(doc: &Value) -> Result<TaxiConfig> {
    let mut config = TaxiConfig::default();
    let Some(raw) = doc.get("config") else {
        return Ok(config);
    };
    let raw = raw
        .as_object()
        .ok_or_else(|| malformed("`config` is not an object"))?;
    let flag = |key: &str| -> Result<bool> {
        match raw.get(key) {
            None => Ok(false),
            Some(v) => v
                .as_bool()
                .ok_or_else(|| malformed(format!("config.{key} is not a boolean"))),
        }
    };
    config.is_rainy = flag("is_rainy")?;
    config.fickle_passenger = flag("fickle_passenger")?;
    for (key, default) in [("rainy_probability", 0.8), ("fickle_probability", 0.3)] {
        if let Some(v) = raw.get(key)
            && v.as_f64() != Some(default)
        {
            return Err(malformed(format!(
                "config.{key} = {v}: only Gymnasium's default {default} is supported"
            )));
        }
    }
    Ok(config)
}

/// One recorded outcome.
struct Recorded {
    probability: f64,
    next_state: u64,
    reward: f64,
    terminated: bool,
}

fn parse_outcome(v: &Value, with_probability: bool, at: &str) -> Result<Recorded> {
    let items = v
        .as_array()
        .ok_or_else(|| malformed(format!("{at}: not a list")))?;
    let offset = usize::from(with_probability);
    if items.len() != 3 + offset {
        return Err(malformed(format!(
            "{at}: expected {}[next_state, reward, terminated], got {v}",
            if with_probability {
                "probability, "
            } else {
                ""
            }
        )));
    }
    let number = |i: usize, name: &str| {
        items[i]
            .as_f64()
            .ok_or_else(|| malformed(format!("{at}: {name} is not a number")))
    };
    Ok(Recorded {
        probability: if with_probability {
            number(0, "probability")?
        } else {
            1.0
        },
        next_state: items[offset]
            .as_u64()
            .ok_or_else(|| malformed(format!("{at}: next_state is not a non-negative integer")))?,
        reward: number(offset + 1, "reward")?,
        terminated: items[offset + 2]
            .as_bool()
            .ok_or_else(|| malformed(format!("{at}: terminated is not a boolean")))?,
    })
}

fn emit_outcomes(outcomes: &[Outcome], certain_form: bool) -> Value {
    if certain_form && outcomes.len() == 1 {
        let o = outcomes[0];
        json!([o.next_state, o.reward, o.terminated])
    } else {
        Value::Array(
            outcomes
                .iter()
                .map(|o| json!([o.probability, o.next_state, o.reward, o.terminated]))
                .collect(),
        )
    }
}

fn replay_transitions(env: &Taxi, transitions: &[Value], checker: &mut Comparer) -> Result<Value> {
    checker.check(
        transitions.len() == NUM_STATES,
        || "transitions".into(),
        || "len".into(),
        transitions.len(),
        NUM_STATES,
    );
    let mut emitted = Vec::with_capacity(NUM_STATES);
    for (state, row) in transitions.iter().enumerate().take(NUM_STATES) {
        let actions = row
            .as_array()
            .ok_or_else(|| malformed(format!("transitions[{state}] is not a list")))?;
        checker.check(
            actions.len() == NUM_ACTIONS,
            || format!("state {state}"),
            || "len".into(),
            actions.len(),
            NUM_ACTIONS,
        );
        let mut emitted_row = Vec::with_capacity(NUM_ACTIONS);
        for (action, entry) in actions.iter().enumerate().take(NUM_ACTIONS) {
            let at = format!("transitions[{state}][{action}]");
            // A flat triple is one certain outcome; a list of lists is a distribution.
            let certain_form = entry
                .as_array()
                .and_then(|items| items.first())
                .is_some_and(|first| !first.is_array());
            let recorded: Vec<Recorded> = if certain_form {
                vec![parse_outcome(entry, false, &at)?]
            } else {
                entry
                    .as_array()
                    .ok_or_else(|| malformed(format!("{at}: not a list")))?
                    .iter()
                    .enumerate()
                    .map(|(i, o)| parse_outcome(o, true, &format!("{at}[{i}]")))
                    .collect::<Result<_>>()?
            };
            let ours = env.outcomes(state, action);
            let location = || format!("state {state}, action {action}");
            checker.check(
                recorded.len() == ours.len(),
                location,
                || "outcomes".into(),
                recorded.len(),
                ours.len(),
            );
            for (i, (rec, got)) in recorded.iter().zip(ours).enumerate() {
                let field = |name: &str| {
                    if certain_form {
                        name.to_string()
                    } else {
                        format!("outcomes[{i}].{name}")
                    }
                };
                if !certain_form {
                    checker.check(
                        close(got.probability, rec.probability, PROBABILITY_TOLERANCE, 0.0),
                        location,
                        || field("probability"),
                        rec.probability,
                        got.probability,
                    );
                }
                checker.check(
                    rec.next_state == got.next_state as u64,
                    location,
                    || field("next_state"),
                    rec.next_state,
                    got.next_state,
                );
                checker.check(
                    rec.reward == got.reward,
                    location,
                    || field("reward"),
                    rec.reward,
                    got.reward,
                );
                checker.check(
                    rec.terminated == got.terminated,
                    location,
                    || field("terminated"),
                    rec.terminated,
                    got.terminated,
                );
            }
            emitted_row.push(emit_outcomes(ours, certain_form));
        }
        emitted.push(Value::Array(emitted_row));
    }
    Ok(Value::Array(emitted))
}

fn replay_initial_states(env: &Taxi, recorded: &[Value], checker: &mut Comparer) -> Result<Value> {
    let mut expected = recorded
        .iter()
        .enumerate()
        .map(|(i, v)| {
            v.as_u64().ok_or_else(|| {
                malformed(format!("initial_states[{i}] is not a non-negative integer"))
            })
        })
        .collect::<Result<Vec<u64>>>()?;
    // A set: compare in ascending order.
    expected.sort_unstable();
    let ours = env.initial_states();
    checker.check(
        expected.len() == ours.len(),
        || "initial_states".into(),
        || "len".into(),
        expected.len(),
        ours.len(),
    );
    for (i, (&e, &g)) in expected.iter().zip(ours).enumerate() {
        checker.check(
            e == g as u64,
            || "initial_states (ascending)".into(),
            || format!("[{i}]"),
            e,
            g,
        );
    }
    Ok(json!(ours))
}

/// Parse the state keys of one of the per-state example maps.
fn state_entries<'a>(doc: &'a Value, key: &str) -> Result<Vec<(usize, &'a Value)>> {
    let Some(map) = doc.get(key) else {
        return Ok(Vec::new());
    };
    let map = map
        .as_object()
        .ok_or_else(|| malformed(format!("`{key}` is not an object")))?;
    map.iter()
        .map(|(k, v)| {
            k.parse::<usize>()
                .map(|s| (s, v))
                .map_err(|_| malformed(format!("{key}: key {k:?} is not a state index")))
        })
        .collect()
}

fn int_list(v: &Value, at: &str) -> Result<Vec<u64>> {
    v.as_array()
        .ok_or_else(|| malformed(format!("{at} is not a list")))?
        .iter()
        .map(|x| {
            x.as_u64()
                .or_else(|| x.as_bool().map(u64::from))
                .ok_or_else(|| malformed(format!("{at}: {x} is not an integer")))
        })
        .collect()
}

fn compare_lists(checker: &mut Comparer, location: &str, expected: &[u64], got: &[u64]) {
    checker.check(
        expected.len() == got.len(),
        || location.to_string(),
        || "len".into(),
        expected.len(),
        got.len(),
    );
    for (i, (e, g)) in expected.iter().zip(got).enumerate() {
        checker.check(e == g, || location.to_string(), || format!("[{i}]"), e, g);
    }
}

fn replay_decodes(doc: &Value, checker: &mut Comparer) -> Result<Option<Value>> {
    if doc.get("decode_examples").is_none() {
        return Ok(None);
    }
    let mut out = Map::new();
    for (state, v) in state_entries(doc, "decode_examples")? {
        let expected = int_list(v, &format!("decode_examples[{state}]"))?;
        let location = format!("decode_examples, state {state}");
        match decode(state) {
            Ok((r, c, p, d)) => {
                let got = [r, c, p, d].map(|x| x as u64);
                compare_lists(checker, &location, &expected, &got);
                out.insert(state.to_string(), json!(got));
            }
            Err(e) => {
                checker.check(false, || location, || "decode".into(), v, &e);
                out.insert(state.to_string(), Value::Null);
            }
        }
    }
    Ok(Some(Value::Object(out)))
}

fn replay_renders(doc: &Value, checker: &mut Comparer) -> Result<Option<Value>> {
    if doc.get("ansi_render").is_none() {
        return Ok(None);
    }
    let mut out = Map::new();
    for (state, v) in state_entries(doc, "ansi_render")? {
        let expected = v
            .as_str()
            .ok_or_else(|| malformed(format!("ansi_render[{state}] is not a string")))?;
        let got = render_ansi(state, None).unwrap_or_else(|e| e.to_string());
        checker.check(
            expected == got,
            || format!("ansi_render, state {state}"),
            || "text".into(),
            format!("{expected:?}"),
            format!("{got:?}"),
        );
        out.insert(state.to_string(), Value::String(got));
    }
    Ok(Some(Value::Object(out)))
}

fn replay_masks(doc: &Value, checker: &mut Comparer) -> Result<Option<Value>> {
    if doc.get("action_mask").is_none() {
        return Ok(None);
    }
    let mut out = Map::new();
    for (state, v) in state_entries(doc, "action_mask")? {
        let expected = int_list(v, &format!("action_mask[{state}]"))?;
        let got = action_mask(state).map(u64::from);
        compare_lists(
            checker,
            &format!("action_mask, state {state}"),
            &expected,
            &got,
        );
        out.insert(state.to_string(), json!(got));
    }
    Ok(Some(Value::Object(out)))
}

/// Replay a Taxi table against the Rust env built from the document's `config`.
///
/// Every transition, the initial-state set (as a set), and each example are
/// compared; the first difference is reported with its state, action and
/// field. A document without `transitions` or `initial_states`, or with a
/// value of the wrong kind, is an error that says which.
pub fn replay(doc: &Value) -> Result<Replay> {
    let transitions = doc
        .get("transitions")
        .ok_or_else(|| malformed("missing `transitions`"))?
        .as_array()
        .ok_or_else(|| malformed("`transitions` is not a list"))?;
    let initial = doc
        .get("initial_states")
        .ok_or_else(|| malformed("missing `initial_states`"))?
        .as_array()
        .ok_or_else(|| malformed("`initial_states` is not a list"))?;
    let env = Taxi::new(config_of(doc)?);

    let mut checker = Comparer::new();
    let mut emitted = doc.clone();
    emitted["transitions"] = replay_transitions(&env, transitions, &mut checker)?;
    emitted["initial_states"] = replay_initial_states(&env, initial, &mut checker)?;
    if let Some(v) = replay_decodes(doc, &mut checker)? {
        emitted["decode_examples"] = v;
    }
    if let Some(v) = replay_renders(doc, &mut checker)? {
        emitted["ansi_render"] = v;
    }
    if let Some(v) = replay_masks(doc, &mut checker)? {
        emitted["action_mask"] = v;
    }
    Ok(checker.finish(emitted))
}
