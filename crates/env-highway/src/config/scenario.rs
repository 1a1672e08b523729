//! The configuration of a scenario env: the keys every highway-env env has
//! (`AbstractEnv.default_config`), in [`CommonKeys`], and the scenario's own, in a struct
//! of its own (`MergeKeys`, ...), read from one highway-env config dict.

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

use super::validate::{self, Common, ensure};
use super::{ActionConfig, IDM_VEHICLE_TYPE, ObservationConfig, read};
use crate::error::{Error, Result};

/// The keys of `AbstractEnv.default_config` besides `observation` and `action`, with its
/// defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CommonKeys {
    /// Simulation frames per second \[Hz\] (default 15).
    #[serde(deserialize_with = "read::whole")]
    pub simulation_frequency: u32,
    /// Decisions per second \[Hz\] (default 1); must divide `simulation_frequency`.
    #[serde(deserialize_with = "read::whole")]
    pub policy_frequency: u32,
    /// Traffic model; only `highway_env.vehicle.behavior.IDMVehicle`.
    pub other_vehicles_type: String,
    /// Rendering: image width \[px\] (default 600).
    #[serde(deserialize_with = "read::whole")]
    pub screen_width: u32,
    /// Rendering: image height \[px\] (default 150).
    #[serde(deserialize_with = "read::whole")]
    pub screen_height: u32,
    /// Rendering: where the ego sits in the image, as fractions (default [0.3, 0.5]).
    pub centering_position: [f64; 2],
    /// Rendering: pixels per metre (default 5.5).
    pub scaling: f64,
    /// Rendering: draw past positions (accepted, not drawn).
    pub show_trajectories: bool,
    /// Rendering: draw the ego (default true).
    pub render_agent: bool,
    /// Rendering: accepted for compatibility (`None` or a flag).
    pub offscreen_rendering: Option<bool>,
    /// Accepted for compatibility: a manual controller would replace the policy's actions.
    pub manual_control: bool,
    /// Accepted for compatibility: no effect.
    pub real_time_rendering: bool,
    /// Search connected lane segments for neighbours (false; true in the `*-v1` ids).
    pub neighbour_vehicles_connected_lanes: bool,
}

impl Default for CommonKeys {
    fn default() -> Self {
        CommonKeys {
            simulation_frequency: 15,
            policy_frequency: 1,
            other_vehicles_type: IDM_VEHICLE_TYPE.to_string(),
            screen_width: 600,
            screen_height: 150,
            centering_position: [0.3, 0.5],
            scaling: 5.5,
            show_trajectories: false,
            render_agent: true,
            offscreen_rendering: None,
            manual_control: false,
            real_time_rendering: false,
            neighbour_vehicles_connected_lanes: false,
        }
    }
}

impl CommonKeys {
    /// Simulation frames per policy step.
    pub fn frames_per_action(&self) -> u32 {
        self.simulation_frequency / self.policy_frequency
    }

    fn validate(&self) -> Result<()> {
        validate::validate_common(&Common {
            simulation_frequency: self.simulation_frequency,
            policy_frequency: self.policy_frequency,
            other_vehicles_type: &self.other_vehicles_type,
            screen: [self.screen_width, self.screen_height],
            scaling: self.scaling,
            centering_position: self.centering_position,
            manual_control: self.manual_control,
        })
    }
}

/// A scenario's own keys: a serde struct whose fields are the keys, with the scenario's
/// defaults as its `Default`.
pub trait ScenarioKeys:
    Serialize + DeserializeOwned + Default + Clone + PartialEq + std::fmt::Debug
{
    /// Checks the values, once read.
    fn validate(&self) -> Result<()>;
    /// How many vehicles the agents control, for the scenarios with a
    /// `controlled_vehicles` key (the others control one and take no
    /// MultiAgentObservation or MultiAgentAction).
    fn controlled_vehicles(&self) -> Option<usize> {
        None
    }
    /// Checks the values against the common keys (frequencies), once both are read.
    fn validate_with(&self, _common: &CommonKeys) -> Result<()> {
        Ok(())
    }
    /// The most vehicles a scene of these keys holds at once, for the work budget of a
    /// step (`common` gives the frequencies, for scenarios whose traffic grows each step).
    fn max_vehicles(&self, _common: &CommonKeys) -> usize {
        DEFAULT_MAX_VEHICLES
    }
    /// The weight of the reward term `name` (highway-env's `config.get(name, 0)`): the
    /// number under that key, 0 when there is none or it is not a number. This reads the
    /// keys' JSON; a scenario whose reward is computed at every step names its numbers
    /// instead (`tests/reward_weights.rs` checks they agree).
    fn reward_weight(&self, name: &str) -> f64 {
        json_reward_weight(self, name)
    }
}

/// [`ScenarioKeys::reward_weight`] of keys that list their numbers: the `f64` fields, the
/// whole ones (`usize`) and the optional whole ones (`Option<usize>`, null weighing 0);
/// any other name weighs 0, as in the JSON.
macro_rules! reward_weights {
    ($keys:expr, $name:expr, f64: [$($f:ident),*], whole: [$($w:ident),*], optional: [$($o:ident),*]) => {{
        let (keys, name) = ($keys, $name);
        $(if name == stringify!($f) { return keys.$f; })*
        $(if name == stringify!($w) { return keys.$w as f64; })*
        $(if name == stringify!($o) { return keys.$o.map_or(0.0, |x| x as f64); })*
        0.0
    }};
}
pub(crate) use reward_weights;

/// [`ScenarioKeys::reward_weight`] read from the keys' JSON.
pub fn json_reward_weight<K: Serialize>(keys: &K, name: &str) -> f64 {
    let keys = serde_json::to_value(keys).expect("config keys serialise");
    keys.get(name).and_then(Value::as_f64).unwrap_or(0.0)
}

/// The most vehicles of a scenario whose keys do not say (the fixed scenes hold at most 7).
pub const DEFAULT_MAX_VEHICLES: usize = 8;

/// The most pairs of vehicles one policy step may look at (frames x vehicles^2, the world's
/// neighbour search and collisions): about a second of work.
pub const MAX_PAIR_VISITS_PER_STEP: f64 = 1e8;

/// A scenario env's configuration: observation, action, the common keys and its own.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioConfig<K: ScenarioKeys> {
    /// Observation type and settings (`observation`): Kinematics or TimeToCollision.
    pub observation: ObservationConfig,
    /// Action type and settings (`action`).
    pub action: ActionConfig,
    /// The keys every env has.
    pub common: CommonKeys,
    /// The scenario's keys.
    pub keys: K,
}

impl<K: ScenarioKeys> Default for ScenarioConfig<K> {
    fn default() -> Self {
        ScenarioConfig {
            observation: ObservationConfig::default(),
            action: ActionConfig::default(),
            common: CommonKeys::default(),
            keys: K::default(),
        }
    }
}

/// The keys of a struct's JSON object.
fn object(value: Value) -> Map<String, Value> {
    match value {
        Value::Object(map) => map,
        _ => unreachable!("a config struct serialises to a JSON object"),
    }
}

impl<K: ScenarioKeys> ScenarioConfig<K> {
    /// This configuration updated with the keys of a highway-env config dict (as
    /// `env.configure(dict)`): nested `observation` and `action` dicts replace the current
    /// ones; an unknown key or a bad value is an error naming the key and what is allowed.
    pub fn updated(self, value: &Value) -> Result<Self> {
        let changes = value
            .as_object()
            .ok_or_else(|| Error::config("<root>", "the configuration must be a JSON object"))?;
        let mut common = object(serde_json::to_value(&self.common).expect("serialises"));
        let mut keys = object(serde_json::to_value(&self.keys).expect("serialises"));
        let (mut observation, mut action) = (self.observation, self.action);
        for (key, v) in changes {
            match key.as_str() {
                "observation" => observation = ObservationConfig::from_value(v)?,
                "action" => action = ActionConfig::from_value(v)?,
                k if common.contains_key(k) => {
                    common.insert(key.clone(), v.clone());
                }
                k if keys.contains_key(k) => {
                    keys.insert(key.clone(), v.clone());
                }
                _ => {
                    let mut allowed: Vec<&str> = ["observation", "action"]
                        .into_iter()
                        .chain(common.keys().map(String::as_str))
                        .chain(keys.keys().map(String::as_str))
                        .collect();
                    allowed.sort_unstable();
                    return Err(Error::config(
                        key,
                        format!("unknown key; allowed: {}", allowed.join(", ")),
                    ));
                }
            }
        }
        let config = ScenarioConfig {
            observation,
            action,
            common: read::parse("", &Value::Object(common))?,
            keys: read::parse("", &Value::Object(keys))?,
        };
        config.validate()?;
        Ok(config)
    }

    /// Checks every value.
    pub fn validate(&self) -> Result<()> {
        self.common.validate()?;
        ensure(
            !self
                .observation
                .any_leaf(|o| matches!(o, ObservationConfig::OccupancyGrid(_))),
            "observation.type",
            "the scenarios observe `Kinematics`, `TimeToCollision`, `ExitObservation`, \
             `GrayscaleObservation` or a `TupleObservation` of those so far",
        )?;
        validate::validate_observation(&self.observation, self.common.policy_frequency)?;
        let multi = self.observation.per_agent().is_some() || self.action.multi_agent;
        let agents = match self.keys.controlled_vehicles() {
            Some(n) => n,
            None => {
                let only = "is one vehicle's in this scenario: MultiAgentObservation and \
                            MultiAgentAction are the intersection's and the highway's";
                ensure(!multi, "observation.type", only)?;
                1
            }
        };
        // Every vehicle's observations together.
        validate::validate_observation_size(
            &self.observation.for_agents(agents),
            self.common.policy_frequency,
        )?;
        validate::validate_action(&self.action)?;
        self.keys.validate()?;
        self.keys.validate_with(&self.common)?;
        let frames = f64::from(self.common.frames_per_action());
        let vehicles = self.keys.max_vehicles(&self.common) as f64;
        let visits = frames * vehicles * vehicles;
        ensure(
            visits <= MAX_PAIR_VISITS_PER_STEP,
            "simulation_frequency",
            format!(
                "{frames} frames per step (simulation_frequency / policy_frequency) x {vehicles} \
                 vehicles squared = {visits:e} pair visits per step; the limit is \
                 {MAX_PAIR_VISITS_PER_STEP:e} (about a second of work)"
            ),
        )
    }

    /// The configuration as a highway-env config dict (reads back with
    /// [`ScenarioConfig::updated`]).
    pub fn to_json(&self) -> Value {
        let mut out = object(serde_json::to_value(&self.common).expect("serialises"));
        out.extend(object(
            serde_json::to_value(&self.keys).expect("serialises"),
        ));
        let mut highway = object(
            super::HighwayConfig {
                observation: self.observation.clone(),
                action: self.action.clone(),
                ..Default::default()
            }
            .to_json(),
        );
        for key in ["observation", "action"] {
            out.insert(
                key.into(),
                highway.remove(key).expect("a highway config key"),
            );
        }
        Value::Object(out)
    }
}

/// A finite number, else an error naming `key`.
pub(crate) fn finite(key: &str, value: f64) -> Result<()> {
    ensure(value.is_finite(), key, "must be a finite number")
}
