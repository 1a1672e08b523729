//! `--set key=value` and `--env-set key=value`: change single keys of a preset from the
//! command line.
//!
//! The preset is turned into a JSON object, the key must exist in it (or in one of several:
//! [`route`]), the value is parsed as JSON (a bare word is taken as a string), and the
//! object is read back, so a wrong type is refused by the config's own deserialiser. From
//! Python the changes come as one JSON object instead ([`items_from_json`]).

use anyhow::{Context, Result, bail};
use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::{Map, Value};

/// Applies `key=value` overrides to `config`.
pub fn apply<C: Serialize + DeserializeOwned>(config: &C, overrides: &[String]) -> Result<C> {
    let mut map = object(config)?;
    let [changes] = route("--set", overrides, [("", &map)])?;
    map.extend(changes);
    read(map)
}

/// Applies `key=value` overrides to two configs at once: a key of `extra` (called
/// `extra_name` in errors) changes it, any other key changes `main`; a key neither has is
/// refused with the keys of both.
pub fn apply_pair<A, B>(
    main: &A,
    extra: &B,
    extra_name: &str,
    overrides: &[String],
) -> Result<(A, B)>
where
    A: Serialize + DeserializeOwned,
    B: Serialize + DeserializeOwned,
{
    let (mut main_map, mut extra_map) = (object(main)?, object(extra)?);
    let [main_changes, extra_changes] = route(
        "--set",
        overrides,
        [("", &main_map), (extra_name, &extra_map)],
    )?;
    main_map.extend(main_changes);
    extra_map.extend(extra_changes);
    Ok((read(main_map)?, read(extra_map)?))
}

/// The changes of a JSON object (`{"batch_size": 32}`, as Python's `set` and `env_set`
/// cross into Rust) as `key=value` items, each value its JSON text; `option` names the
/// object in errors. A key that an item cannot hold (one with `=`) is refused.
pub fn items_from_json(option: &str, text: &str) -> Result<Vec<String>> {
    let map = match serde_json::from_str(text) {
        Ok(Value::Object(map)) => map,
        Ok(other) => bail!("{option} must be a JSON object of key: value, got {other}"),
        Err(e) => bail!("{option} is not a JSON object of key: value: {e}"),
    };
    map.into_iter()
        .map(|(key, value)| {
            if key.contains('=') {
                bail!("{option}: `{key}` is not a config key: a key has no `=`");
            }
            Ok(format!("{key}={value}"))
        })
        .collect()
}

/// Sorts the `key=value` items of the option `flag` by the config whose keys hold their
/// key, the configs given as `(name, keys)` with the main one first: a key several hold
/// goes to the last of them (the most specific), and a key none holds is refused with the
/// keys of each. Returns each config's changes, in the order of `configs`; the values are
/// parsed, not checked, which is the config's own reader's part.
pub fn route<const N: usize>(
    flag: &str,
    items: &[String],
    configs: [(&str, &Map<String, Value>); N],
) -> Result<[Map<String, Value>; N]> {
    let mut changes = std::array::from_fn(|_| Map::new());
    for item in items {
        let (key, value) = parse(flag, item)?;
        let Some(target) = configs.iter().rposition(|(_, keys)| keys.contains_key(key)) else {
            let known: Vec<String> = configs
                .iter()
                .enumerate()
                .map(|(i, (name, keys))| match i {
                    0 => format!("the keys are: {}", self::keys(keys)),
                    _ => format!("and of the {name}: {}", self::keys(keys)),
                })
                .collect();
            bail!("unknown config key `{key}`; {}", known.join("; "));
        };
        changes[target].insert(key.to_string(), value);
    }
    Ok(changes)
}

/// The config as a JSON object.
fn object<C: Serialize>(config: &C) -> Result<Map<String, Value>> {
    match serde_json::to_value(config).context("serialising the config")? {
        Value::Object(map) => Ok(map),
        _ => bail!("the config is not an object"),
    }
}

/// The key of `key=value`, an item of the option `flag`, and its value, parsed as JSON (a
/// bare word as a string).
fn parse<'a>(flag: &str, item: &'a str) -> Result<(&'a str, Value)> {
    let Some((key, raw)) = item.split_once('=') else {
        bail!("`{flag} {item}`: expected key=value");
    };
    let value =
        serde_json::from_str(raw.trim()).unwrap_or_else(|_| Value::String(raw.trim().into()));
    Ok((key.trim(), value))
}

/// The keys of `map`, sorted, comma-separated.
fn keys(map: &Map<String, Value>) -> String {
    let mut keys: Vec<&str> = map.keys().map(String::as_str).collect();
    keys.sort_unstable();
    keys.join(", ")
}

/// The config `map` holds, refused by its own deserialiser if a value has the wrong type.
fn read<C: DeserializeOwned>(map: Map<String, Value>) -> Result<C> {
    serde_json::from_value(Value::Object(map))
        .context("a --set value has the wrong type for its key")
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Serialize, Deserialize, PartialEq)]
    struct Toy {
        batch_size: usize,
        gamma: f64,
    }

    #[test]
    fn overrides_change_known_keys_and_refuse_unknown_or_mistyped_ones() {
        let toy = Toy {
            batch_size: 64,
            gamma: 0.95,
        };
        let changed = apply(&toy, &["batch_size=32".into(), "gamma = 0.5".into()]).unwrap();
        assert_eq!(
            changed,
            Toy {
                batch_size: 32,
                gamma: 0.5
            }
        );
        let err = apply(&toy, &["batch=3".into()]).unwrap_err().to_string();
        assert!(
            err.contains("unknown config key `batch`") && err.contains("batch_size, gamma"),
            "{err}"
        );
        let err = format!("{:#}", apply(&toy, &["batch_size=big".into()]).unwrap_err());
        assert!(err.contains("wrong type"), "{err}");
        assert!(
            apply(&toy, &["gamma".into()])
                .unwrap_err()
                .to_string()
                .contains("key=value")
        );
    }

    #[test]
    fn a_json_object_s_changes_are_the_same_as_the_command_line_s() {
        let toy = Toy {
            batch_size: 64,
            gamma: 0.95,
        };
        let items = items_from_json("set", r#"{"batch_size": 32, "gamma": 0.1}"#).unwrap();
        assert_eq!(items, ["batch_size=32", "gamma=0.1"]);
        assert_eq!(
            apply(&toy, &items).unwrap(),
            Toy {
                batch_size: 32,
                gamma: 0.1
            }
        );
        // A string stays a string, even one that reads as JSON.
        let items = items_from_json("env_set", r#"{"a": "[1, 2]", "b": "word"}"#).unwrap();
        assert_eq!(items, [r#"a="[1, 2]""#, r#"b="word""#]);
        assert_eq!(
            parse("--env-set", &items[0]).unwrap(),
            ("a", Value::String("[1, 2]".into()))
        );
        assert_eq!(items_from_json("set", "{}").unwrap(), Vec::<String>::new());
        let err = items_from_json("set", r#"{"a=b": 1}"#).unwrap_err();
        assert_eq!(
            err.to_string(),
            "set: `a=b` is not a config key: a key has no `=`"
        );
        let err = items_from_json("env_set", "[1]").unwrap_err();
        assert_eq!(
            err.to_string(),
            "env_set must be a JSON object of key: value, got [1]"
        );
        assert!(
            items_from_json("set", "{")
                .unwrap_err()
                .to_string()
                .starts_with("set is not a JSON object")
        );
    }

    #[test]
    fn a_pair_s_keys_go_to_the_config_that_has_them_the_extra_one_first() {
        #[derive(Debug, Serialize, Deserialize, PartialEq)]
        struct Extra {
            gamma: f64,
            rounds: u32,
        }
        let toy = Toy {
            batch_size: 64,
            gamma: 0.95,
        };
        let extra = Extra {
            gamma: 0.9,
            rounds: 8,
        };
        let items = [
            "batch_size=32".into(),
            "gamma=0.5".into(),
            "rounds=2".into(),
        ];
        let (a, b) = apply_pair(&toy, &extra, "extra", &items).unwrap();
        assert_eq!((a.batch_size, a.gamma), (32, 0.95));
        assert_eq!(
            b,
            Extra {
                gamma: 0.5,
                rounds: 2
            }
        );
        let err = apply_pair(&toy, &extra, "extra", &["round=2".into()])
            .unwrap_err()
            .to_string();
        assert_eq!(
            err,
            "unknown config key `round`; the keys are: batch_size, gamma; and of the extra: gamma, rounds"
        );
        let err = format!(
            "{:#}",
            apply_pair(&toy, &extra, "extra", &["rounds=x".into()]).unwrap_err()
        );
        assert!(err.contains("wrong type"), "{err}");
    }

    #[test]
    fn routed_items_go_to_the_last_config_that_holds_their_key() {
        let keys = |names: &[&str]| -> Map<String, Value> {
            names.iter().map(|n| (n.to_string(), Value::Null)).collect()
        };
        let (main, middle, last) = (keys(&["a", "b"]), keys(&["b", "c"]), keys(&["c"]));
        let items = ["a=1".into(), "b=x".into(), "c=[2]".into()];
        let [to_main, to_middle, to_last] = route(
            "--flag",
            &items,
            [("", &main), ("middle", &middle), ("last", &last)],
        )
        .unwrap();
        assert_eq!(Value::Object(to_main), serde_json::json!({"a": 1}));
        assert_eq!(Value::Object(to_middle), serde_json::json!({"b": "x"}));
        assert_eq!(Value::Object(to_last), serde_json::json!({"c": [2]}));
        let err = route("--flag", &["d=1".into()], [("", &main), ("last", &last)])
            .unwrap_err()
            .to_string();
        assert_eq!(
            err,
            "unknown config key `d`; the keys are: a, b; and of the last: c"
        );
        let err = route("--flag", &["d".into()], [("", &main)])
            .unwrap_err()
            .to_string();
        assert_eq!(err, "`--flag d`: expected key=value");
    }
}
