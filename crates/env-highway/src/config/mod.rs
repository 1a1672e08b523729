//! Configuration: one struct per highway-env config dict, with the reference's key names
//! and defaults (`HighwayEnv.default_config`, `AbstractEnv.default_config`), read from and
//! written to JSON with serde.
//!
//! Each key is written once, as a field; each default once, in a preset or a `Default`.
//! `traffic_check_collisions` is a key of ours, not highway-env's.

mod action;
pub mod limits;
mod observation;
pub(crate) mod read;
pub mod scenario;
#[cfg(test)]
mod tests;
mod validate;

use serde::{Deserialize, Serialize};
use serde_json::Value;

pub use action::ActionConfig;
pub use observation::{
    Feature, FeatureRanges, GrayscaleConfig, KinematicsConfig, LANE_PERCEPTION_DISTANCE,
    MultiAgentConfig, ObservationConfig, OccupancyGridConfig, TimeToCollisionConfig, TupleConfig,
    VehicleOrder,
};
pub use scenario::{CommonKeys, ScenarioConfig, ScenarioKeys};
pub(crate) use validate::ensure;

use crate::error::{Error, Result};

/// The traffic model accepted for `other_vehicles_type` (the only one implemented).
pub const IDM_VEHICLE_TYPE: &str = "highway_env.vehicle.behavior.IDMVehicle";

/// Configuration of highway-v0 and highway-fast-v0, with the reference's key names.
///
/// Its serde form is the highway-env config dict of [`HighwayConfig::to_json`]; deserialising
/// it takes highway-v0's defaults for missing keys but does not validate: read dicts with
/// [`HighwayConfig::from_json`] or [`HighwayConfig::updated`], whose errors also name nested keys.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HighwayConfig {
    /// Observation type and settings (`observation`).
    pub observation: ObservationConfig,
    /// Action type and settings (`action`).
    #[serde(with = "action::tagged")]
    pub action: ActionConfig,
    /// Number of lanes (highway-v0 4, highway-fast-v0 3).
    #[serde(deserialize_with = "read::whole")]
    pub lanes_count: usize,
    /// Number of traffic vehicles (highway-v0 50, highway-fast-v0 20).
    #[serde(deserialize_with = "read::whole")]
    pub vehicles_count: usize,
    /// Number of controlled vehicles (default 1, at most
    /// [`limits::MAX_CONTROLLED_VEHICLES`]): the first is rewarded and ends the episode;
    /// with a MultiAgentAction and a MultiAgentObservation each acts and observes.
    #[serde(deserialize_with = "read::whole")]
    pub controlled_vehicles: usize,
    /// Lane of the ego at reset; `None` draws it uniformly.
    #[serde(deserialize_with = "read::whole_or_null")]
    pub initial_lane_id: Option<usize>,
    /// Episode duration before truncation \[s\] (highway-v0 40, highway-fast-v0 30).
    pub duration: f64,
    /// Spacing factor in front of the ego at reset (highway-v0 2, highway-fast-v0 1.5).
    pub ego_spacing: f64,
    /// Traffic density; the spawn spacing factor is its inverse (default 1).
    pub vehicles_density: f64,
    /// Reward weight of a collision (default -1).
    pub collision_reward: f64,
    /// Reward weight of driving on the rightmost lane (default 0.1).
    pub right_lane_reward: f64,
    /// Reward weight of driving at full speed (default 0.4).
    pub high_speed_reward: f64,
    /// Read by no reward term in the reference (default 0); kept for compatibility.
    pub lane_change_reward: f64,
    /// Forward speeds mapped to 0 and 1 by the speed reward \[m/s\] (default [20, 30]).
    pub reward_speed_range: [f64; 2],
    /// Map the reward from `[collision_reward, high_speed_reward + right_lane_reward]` to [0, 1] (default true).
    pub normalize_reward: bool,
    /// End the episode when the ego leaves the road (default false).
    pub offroad_terminal: bool,
    /// Simulation frames per second \[Hz\] (highway-v0 15, highway-fast-v0 5).
    #[serde(deserialize_with = "read::whole")]
    pub simulation_frequency: u32,
    /// Decisions per second \[Hz\] (default 1); must divide `simulation_frequency`.
    #[serde(deserialize_with = "read::whole")]
    pub policy_frequency: u32,
    /// Traffic model; only `highway_env.vehicle.behavior.IDMVehicle`.
    pub other_vehicles_type: String,
    /// Search connected lane segments for neighbours (no effect on a single straight road).
    pub neighbour_vehicles_connected_lanes: bool,
    /// Rendering: image width \[px\] (default 600).
    #[serde(deserialize_with = "read::whole")]
    pub screen_width: u32,
    /// Rendering: image height \[px\] (default 150).
    #[serde(deserialize_with = "read::whole")]
    pub screen_height: u32,
    /// Rendering: where the ego sits in the image, as fractions of width and height (default [0.3, 0.5]).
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
    /// A key of ours, not highway-env's: whether traffic vehicles check their own collisions
    /// (true in highway-v0; highway-fast-v0 only checks the controlled vehicle's). Written
    /// by [`HighwayConfig::to_json`] so that the dict reads back as the same configuration.
    pub traffic_check_collisions: bool,
}

impl Default for HighwayConfig {
    fn default() -> Self {
        Self::highway_v0()
    }
}

/// An error naming `what` when `controlled` vehicles are more than one: what plays one
/// vehicle (a planner, the shield, a single-agent learner, the vector env) would play the
/// first and leave the others to keep their lanes and speeds, unseen.
pub fn require_one_controlled(controlled: usize, what: &str) -> Result<()> {
    if controlled == 1 {
        return Ok(());
    }
    Err(Error::config(
        "controlled_vehicles",
        format!(
            "{what} plays one controlled vehicle and this config controls {controlled}: the \
             others would be left to keep their lanes and speeds; use controlled_vehicles 1"
        ),
    ))
}

impl HighwayConfig {
    /// An error naming `what` when this config controls several vehicles
    /// ([`require_one_controlled`]).
    pub fn require_one_controlled(&self, what: &str) -> Result<()> {
        require_one_controlled(self.controlled_vehicles, what)
    }

    /// The defaults of `highway-v0`.
    pub fn highway_v0() -> Self {
        HighwayConfig {
            observation: ObservationConfig::default(),
            action: ActionConfig::default(),
            lanes_count: 4,
            vehicles_count: 50,
            controlled_vehicles: 1,
            initial_lane_id: None,
            duration: 40.0,
            ego_spacing: 2.0,
            vehicles_density: 1.0,
            collision_reward: -1.0,
            right_lane_reward: 0.1,
            high_speed_reward: 0.4,
            lane_change_reward: 0.0,
            reward_speed_range: [20.0, 30.0],
            normalize_reward: true,
            offroad_terminal: false,
            simulation_frequency: 15,
            policy_frequency: 1,
            other_vehicles_type: IDM_VEHICLE_TYPE.to_string(),
            neighbour_vehicles_connected_lanes: false,
            screen_width: 600,
            screen_height: 150,
            centering_position: [0.3, 0.5],
            scaling: 5.5,
            show_trajectories: false,
            render_agent: true,
            offscreen_rendering: None,
            manual_control: false,
            real_time_rendering: false,
            traffic_check_collisions: true,
        }
    }

    /// The defaults of `highway-fast-v0`: 5 Hz, 3 lanes, 20 vehicles, 30 s, ego spacing 1.5,
    /// and only the controlled vehicle checks collisions.
    pub fn highway_fast_v0() -> Self {
        HighwayConfig {
            simulation_frequency: 5,
            lanes_count: 3,
            vehicles_count: 20,
            duration: 30.0,
            ego_spacing: 1.5,
            traffic_check_collisions: false,
            ..Self::highway_v0()
        }
    }

    /// The defaults of an environment id: `highway-v0` or `highway-fast-v0`.
    pub fn for_env_id(env_id: &str) -> Result<Self> {
        match env_id {
            "highway-v0" => Ok(Self::highway_v0()),
            "highway-fast-v0" => Ok(Self::highway_fast_v0()),
            other => Err(Error::config(
                "env_id",
                format!("unknown environment `{other}`; allowed: highway-v0, highway-fast-v0"),
            )),
        }
    }

    /// Policy steps per second as the time step of `time` \[s\].
    pub fn frames_per_action(&self) -> u32 {
        self.simulation_frequency / self.policy_frequency
    }

    /// The highway-v0 defaults updated with a highway-env config dict (as `env.configure(dict)`).
    pub fn from_json(value: &Value) -> Result<Self> {
        Self::highway_v0().updated(value)
    }

    /// This configuration updated with the keys of a highway-env config dict.
    ///
    /// Nested `observation` and `action` dicts replace the current ones, as in the
    /// reference (their missing keys take the type's defaults). An unknown key or
    /// a bad value is an error naming the key and what is allowed.
    pub fn updated(self, value: &Value) -> Result<Self> {
        let changes = value
            .as_object()
            .ok_or_else(|| Error::config("<root>", "the configuration must be a JSON object"))?;
        let Value::Object(mut keys) = self.to_json() else {
            unreachable!("a struct serialises to a JSON object")
        };
        let (mut observation, mut action) = (self.observation, self.action);
        // The nested dicts are read apart, so that their errors name the nested key.
        for (key, v) in changes {
            match key.as_str() {
                "observation" => observation = ObservationConfig::from_value(v)?,
                "action" => action = ActionConfig::from_value(v)?,
                _ => {
                    keys.insert(key.clone(), v.clone());
                }
            }
        }
        keys.remove("observation");
        keys.remove("action");
        let config = HighwayConfig {
            observation,
            action,
            ..read::parse("", &Value::Object(keys))?
        };
        config.validate()?;
        Ok(config)
    }

    /// The configuration as a highway-env config dict (reads back with [`HighwayConfig::updated`]),
    /// with `traffic_check_collisions` besides the reference's keys.
    pub fn to_json(&self) -> Value {
        serde_json::to_value(self).expect("a configuration serialises: its map keys are strings")
    }
}
