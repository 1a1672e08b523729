//! The `action` dict: the settings of `DiscreteMetaAction`, the one action type.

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
}

impl Default for ActionConfig {
    fn default() -> Self {
        ActionConfig {
            longitudinal: true,
            lateral: true,
            target_speeds: crate::vehicle::DEFAULT_TARGET_SPEEDS.to_vec(),
        }
    }
}

impl ActionConfig {
    /// Reads an `action` dict: its `type`, then that type's keys.
    pub(crate) fn from_value(value: &Value) -> Result<Self> {
        let (_, keys) = read::split_tag("action", value, &["DiscreteMetaAction"])?;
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
    }

    pub(in crate::config) fn serialize<S: Serializer>(
        action: &ActionConfig,
        s: S,
    ) -> Result<S::Ok, S::Error> {
        Tagged::DiscreteMetaAction(action).serialize(s)
    }

    /// Reads the tagged dict; an error's message names the nested key.
    pub(in crate::config) fn deserialize<'de, D: Deserializer<'de>>(
        d: D,
    ) -> Result<ActionConfig, D::Error> {
        ActionConfig::from_value(&Value::deserialize(d)?).map_err(D::Error::custom)
    }
}
