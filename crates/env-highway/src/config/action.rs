//! The `action` dict: the settings of `DiscreteMetaAction`, the one action type, alone or
//! as every controlled vehicle's (`MultiAgentAction`).

use serde::{Deserialize, Deserializer, Serialize};
use serde_json::Value;

use super::read;
use crate::error::Result;

/// `action = {"type": "DiscreteMetaAction", ...}` (`DiscreteMetaAction`).
///
/// Its serde form is the dict's keys without `type` (which [`super::HighwayConfig`]
/// adds); missing keys take the defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ActionConfig {
    /// Include FASTER and SLOWER (default true).
    pub longitudinal: bool,
    /// Include LANE_LEFT and LANE_RIGHT (default true).
    pub lateral: bool,
    /// The ego's discrete target speeds, uniform and increasing \[m/s\] (default 20, 25, 30;
    /// `null` in a dict means the default, as in the reference).
    #[serde(deserialize_with = "speeds_or_default")]
    pub target_speeds: Vec<f64>,
    /// Each controlled vehicle takes an action of its own of these settings
    /// (`{"type": "MultiAgentAction", "action_config": {...}}`); default false, one action
    /// for the first controlled vehicle.
    #[serde(skip)]
    pub multi_agent: bool,
}

impl Default for ActionConfig {
    fn default() -> Self {
        ActionConfig {
            longitudinal: true,
            lateral: true,
            target_speeds: crate::vehicle::DEFAULT_TARGET_SPEEDS.to_vec(),
            multi_agent: false,
        }
    }
}

impl ActionConfig {
    /// Reads an `action` dict: its `type`, then that type's keys.
    pub(crate) fn from_value(value: &Value) -> Result<Self> {
        let kinds = ["DiscreteMetaAction", "MultiAgentAction"];
        let (kind, mut keys) = read::split_tag("action", value, &kinds)?;
        if kind == "MultiAgentAction" {
            let inner = keys.remove("action_config").ok_or_else(|| {
                crate::Error::config(
                    "action.action_config",
                    "is missing: each agent's action dict",
                )
            })?;
            if let Some(key) = keys.keys().next() {
                return Err(crate::Error::config(
                    format!("action.{key}"),
                    "unknown key; allowed: action_config",
                ));
            }
            let (_, keys) = read::split_tag("action.action_config", &inner, &kinds[..1])?;
            let mut config: ActionConfig =
                read::parse("action.action_config", &Value::Object(keys))?;
            config.multi_agent = true;
            return Ok(config);
        }
        read::parse("action", &Value::Object(keys))
    }
}

fn speeds_or_default<'de, D: Deserializer<'de>>(d: D) -> std::result::Result<Vec<f64>, D::Error> {
    let speeds = Option::<Vec<f64>>::deserialize(d)?;
    Ok(speeds.unwrap_or_else(|| ActionConfig::default().target_speeds))
}

/// serde for `HighwayConfig::action`: the dict with its `type`.
pub(super) mod tagged {
    use serde::de::Error as _;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};
    use serde_json::Value;

    use super::ActionConfig;

    #[derive(Serialize)]
    #[serde(tag = "type")]
    enum Tagged<'a> {
        DiscreteMetaAction(&'a ActionConfig),
        MultiAgentAction { action_config: Box<Tagged<'a>> },
    }

    pub(in crate::config) fn serialize<S: Serializer>(
        action: &ActionConfig,
        s: S,
    ) -> Result<S::Ok, S::Error> {
        let one = Tagged::DiscreteMetaAction(action);
        if action.multi_agent {
            Tagged::MultiAgentAction {
                action_config: Box::new(one),
            }
            .serialize(s)
        } else {
            one.serialize(s)
        }
    }

    /// Reads the tagged dict; an error's message names the nested key.
    pub(in crate::config) fn deserialize<'de, D: Deserializer<'de>>(
        d: D,
    ) -> Result<ActionConfig, D::Error> {
        ActionConfig::from_value(&Value::deserialize(d)?).map_err(D::Error::custom)
    }
}
