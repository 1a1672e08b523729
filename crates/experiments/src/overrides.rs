//! `--set key=value`: change single hyperparameters of a preset from the command line.
//!
//! The preset is turned into a JSON object, the key must exist in it, the value
//! is parsed as JSON (a bare word is taken as a string), and the object is read
//! back, so a wrong type is refused by the config's own deserialiser.

use anyhow::{Context, Result, bail};
use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::Value;

/// Applies `key=value` overrides to `config`.
pub fn apply<C: Serialize + DeserializeOwned>(config: &C, overrides: &[String]) -> Result<C> {
    let mut value = serde_json::to_value(config).context("serialising the config")?;
    let Value::Object(map) = &mut value else {
        bail!("the config is not an object");
    };
    for item in overrides {
        let Some((key, raw)) = item.split_once('=') else {
            bail!("`--set {item}`: expected key=value");
        };
        let key = key.trim();
        if !map.contains_key(key) {
            let mut keys: Vec<&str> = map.keys().map(String::as_str).collect();
            keys.sort_unstable();
            bail!(
                "unknown config key `{key}`; the keys are: {}",
                keys.join(", ")
            );
        }
        let parsed =
            serde_json::from_str(raw.trim()).unwrap_or_else(|_| Value::String(raw.trim().into()));
        map.insert(key.to_string(), parsed);
    }
    serde_json::from_value(value).context("a --set value has the wrong type for its key")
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
}
