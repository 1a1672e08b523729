//! Configuration: one struct with highway-env's key names and defaults, readable from a
//! highway-env config dict given as JSON (`HighwayEnv.default_config`, `AbstractEnv.default_config`).

use serde_json::{Map, Value};

use crate::error::{Error, Result};

#[cfg(test)]
mod tests;
mod validate;

/// The traffic model accepted for `other_vehicles_type` (the only one implemented).
pub const IDM_VEHICLE_TYPE: &str = "highway_env.vehicle.behavior.IDMVehicle";

/// A feature of a vehicle row in a Kinematics observation (`Vehicle.to_dict` keys).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Feature {
    /// 1 for an observed vehicle, 0 for a padding row.
    Presence,
    /// Longitudinal position \[m\].
    X,
    /// Lateral position \[m\].
    Y,
    /// Velocity along x \[m/s\].
    Vx,
    /// Velocity along y \[m/s\].
    Vy,
    /// Heading \[rad\].
    Heading,
    /// Cosine of the heading.
    CosH,
    /// Sine of the heading.
    SinH,
    /// Cosine of the direction to the destination (0 without a route).
    CosD,
    /// Sine of the direction to the destination (0 without a route).
    SinD,
    /// Longitudinal coordinate on the current lane \[m\].
    LongOff,
    /// Lateral offset from the current lane centre \[m\].
    LatOff,
    /// Heading relative to the current lane \[rad\].
    AngOff,
    /// OccupancyGrid only: the cell is on a lane.
    OnRoad,
}

impl Feature {
    /// The reference's name of the feature.
    pub fn name(self) -> &'static str {
        match self {
            Feature::Presence => "presence",
            Feature::X => "x",
            Feature::Y => "y",
            Feature::Vx => "vx",
            Feature::Vy => "vy",
            Feature::Heading => "heading",
            Feature::CosH => "cos_h",
            Feature::SinH => "sin_h",
            Feature::CosD => "cos_d",
            Feature::SinD => "sin_d",
            Feature::LongOff => "long_off",
            Feature::LatOff => "lat_off",
            Feature::AngOff => "ang_off",
            Feature::OnRoad => "on_road",
        }
    }

    const ALL: [Feature; 14] = [
        Feature::Presence,
        Feature::X,
        Feature::Y,
        Feature::Vx,
        Feature::Vy,
        Feature::Heading,
        Feature::CosH,
        Feature::SinH,
        Feature::CosD,
        Feature::SinD,
        Feature::LongOff,
        Feature::LatOff,
        Feature::AngOff,
        Feature::OnRoad,
    ];

    /// The feature of a name.
    pub fn from_name(name: &str) -> Option<Feature> {
        Feature::ALL.iter().copied().find(|f| f.name() == name)
    }
}

/// Normalisation ranges `[min, max]` per feature, in the order given.
pub type FeatureRanges = Vec<(Feature, [f64; 2])>;

/// Row order of a Kinematics observation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VehicleOrder {
    /// By distance to the ego along its lane.
    Sorted,
    /// Road order, then the non-ego rows shuffled with the env's generator.
    Shuffled,
}

/// `observation = {"type": "Kinematics", ...}` (`KinematicObservation`).
#[derive(Debug, Clone, PartialEq)]
pub struct KinematicsConfig {
    /// Columns of the observation, in order (default presence, x, y, vx, vy).
    pub features: Vec<Feature>,
    /// Rows of the observation, the ego included (default 5).
    pub vehicles_count: usize,
    /// Normalisation ranges `[min, max]` per feature; `None` derives them from the road
    /// (x +-5 MAX_SPEED, y +-4 lanes_count, vx and vy +-2 MAX_SPEED).
    pub features_range: Option<FeatureRanges>,
    /// Absolute coordinates for the other vehicles too (default false: relative to the ego).
    pub absolute: bool,
    /// Row order (default sorted).
    pub order: VehicleOrder,
    /// Map the ranged features to [-1, 1] (default true).
    pub normalize: bool,
    /// Clip normalised features to [-1, 1] (default true).
    pub clip: bool,
    /// Observe vehicles more than two lengths behind (default false).
    pub see_behind: bool,
    /// Observe destinations (no effect without routes; default false).
    pub observe_intentions: bool,
    /// Include road objects (there are none on the highway; default true).
    pub include_obstacles: bool,
}

impl Default for KinematicsConfig {
    fn default() -> Self {
        KinematicsConfig {
            features: vec![
                Feature::Presence,
                Feature::X,
                Feature::Y,
                Feature::Vx,
                Feature::Vy,
            ],
            vehicles_count: 5,
            features_range: None,
            absolute: false,
            order: VehicleOrder::Sorted,
            normalize: true,
            clip: true,
            see_behind: false,
            observe_intentions: false,
            include_obstacles: true,
        }
    }
}

/// `observation = {"type": "OccupancyGrid", ...}` (`OccupancyGridObservation`).
#[derive(Debug, Clone, PartialEq)]
pub struct OccupancyGridConfig {
    /// Layers of the grid (default presence, vx, vy, on_road).
    pub features: Vec<Feature>,
    /// World extent `[[min_x, max_x], [min_y, max_y]]` around the ego \[m\] (default +-27.5).
    pub grid_size: [[f64; 2]; 2],
    /// Cell size `[step_x, step_y]` \[m\] (default 5 x 5).
    pub grid_step: [f64; 2],
    /// Normalisation ranges; `None` means vx and vy in +-2 MAX_SPEED.
    pub features_range: Option<FeatureRanges>,
    /// Align the grid with the ego's heading instead of the world axes (default false).
    pub align_to_vehicle_axes: bool,
    /// Clip values to [-1, 1] (default true).
    pub clip: bool,
    /// Return values mapped to 0..255 (default false).
    pub as_image: bool,
}

impl Default for OccupancyGridConfig {
    fn default() -> Self {
        OccupancyGridConfig {
            features: vec![Feature::Presence, Feature::Vx, Feature::Vy, Feature::OnRoad],
            grid_size: [[-5.5 * 5.0, 5.5 * 5.0], [-5.5 * 5.0, 5.5 * 5.0]],
            grid_step: [5.0, 5.0],
            features_range: None,
            align_to_vehicle_axes: false,
            clip: true,
            as_image: false,
        }
    }
}

impl OccupancyGridConfig {
    /// Cells along x and y: `floor((max - min) / step)`.
    pub fn grid_shape(&self) -> [usize; 2] {
        let n = |k: usize| {
            ((self.grid_size[k][1] - self.grid_size[k][0]) / self.grid_step[k]).floor() as usize
        };
        [n(0), n(1)]
    }
}

/// The observation type and its settings.
#[derive(Debug, Clone, PartialEq)]
pub enum ObservationConfig {
    /// Kinematics of the nearest vehicles.
    Kinematics(KinematicsConfig),
    /// Bird's-eye occupancy grid.
    OccupancyGrid(OccupancyGridConfig),
}

impl Default for ObservationConfig {
    fn default() -> Self {
        ObservationConfig::Kinematics(KinematicsConfig::default())
    }
}

/// `action = {"type": "DiscreteMetaAction", ...}` (`DiscreteMetaAction`).
#[derive(Debug, Clone, PartialEq)]
pub struct ActionConfig {
    /// Include FASTER and SLOWER (default true).
    pub longitudinal: bool,
    /// Include LANE_LEFT and LANE_RIGHT (default true).
    pub lateral: bool,
    /// The ego's discrete target speeds, uniform and increasing \[m/s\] (default 20, 25, 30).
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

/// Configuration of highway-v0 and highway-fast-v0, with the reference's key names.
#[derive(Debug, Clone, PartialEq)]
pub struct HighwayConfig {
    /// Observation type and settings (`observation`).
    pub observation: ObservationConfig,
    /// Action type and settings (`action`).
    pub action: ActionConfig,
    /// Number of lanes (highway-v0 4, highway-fast-v0 3).
    pub lanes_count: usize,
    /// Number of traffic vehicles (highway-v0 50, highway-fast-v0 20).
    pub vehicles_count: usize,
    /// Number of controlled vehicles; only 1 is supported.
    pub controlled_vehicles: usize,
    /// Lane of the ego at reset; `None` draws it uniformly.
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
    pub simulation_frequency: u32,
    /// Decisions per second \[Hz\] (default 1); must divide `simulation_frequency`.
    pub policy_frequency: u32,
    /// Traffic model; only `highway_env.vehicle.behavior.IDMVehicle`.
    pub other_vehicles_type: String,
    /// Search connected lane segments for neighbours (no effect on a single straight road).
    pub neighbour_vehicles_connected_lanes: bool,
    /// Rendering: image width \[px\] (default 600).
    pub screen_width: u32,
    /// Rendering: image height \[px\] (default 150).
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

impl HighwayConfig {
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
    pub fn updated(mut self, value: &Value) -> Result<Self> {
        let map = value
            .as_object()
            .ok_or_else(|| Error::config("<root>", "the configuration must be a JSON object"))?;
        for (key, v) in map {
            let k = key.as_str();
            match k {
                "observation" => self.observation = parse_observation(v)?,
                "action" => self.action = parse_action(v)?,
                "lanes_count" => self.lanes_count = get_usize(k, v)?,
                "vehicles_count" => self.vehicles_count = get_usize(k, v)?,
                "controlled_vehicles" => self.controlled_vehicles = get_usize(k, v)?,
                "initial_lane_id" => {
                    self.initial_lane_id = if v.is_null() {
                        None
                    } else {
                        Some(get_usize(k, v)?)
                    }
                }
                "duration" => self.duration = get_f64(k, v)?,
                "ego_spacing" => self.ego_spacing = get_f64(k, v)?,
                "vehicles_density" => self.vehicles_density = get_f64(k, v)?,
                "collision_reward" => self.collision_reward = get_f64(k, v)?,
                "right_lane_reward" => self.right_lane_reward = get_f64(k, v)?,
                "high_speed_reward" => self.high_speed_reward = get_f64(k, v)?,
                "lane_change_reward" => self.lane_change_reward = get_f64(k, v)?,
                "reward_speed_range" => self.reward_speed_range = get_pair(k, v)?,
                "normalize_reward" => self.normalize_reward = get_bool(k, v)?,
                "offroad_terminal" => self.offroad_terminal = get_bool(k, v)?,
                "simulation_frequency" => self.simulation_frequency = get_u32(k, v)?,
                "policy_frequency" => self.policy_frequency = get_u32(k, v)?,
                "other_vehicles_type" => self.other_vehicles_type = get_str(k, v)?.to_string(),
                "neighbour_vehicles_connected_lanes" => {
                    self.neighbour_vehicles_connected_lanes = get_bool(k, v)?
                }
                "screen_width" => self.screen_width = get_u32(k, v)?,
                "screen_height" => self.screen_height = get_u32(k, v)?,
                "centering_position" => self.centering_position = get_pair(k, v)?,
                "scaling" => self.scaling = get_f64(k, v)?,
                "show_trajectories" => self.show_trajectories = get_bool(k, v)?,
                "render_agent" => self.render_agent = get_bool(k, v)?,
                "offscreen_rendering" => {
                    self.offscreen_rendering = if v.is_null() {
                        None
                    } else {
                        Some(get_bool(k, v)?)
                    }
                }
                "manual_control" => self.manual_control = get_bool(k, v)?,
                "real_time_rendering" => self.real_time_rendering = get_bool(k, v)?,
                "traffic_check_collisions" => self.traffic_check_collisions = get_bool(k, v)?,
                other => {
                    return Err(Error::config(
                        other,
                        "unknown key for highway-v0 / highway-fast-v0",
                    ));
                }
            }
        }
        self.validate()?;
        Ok(self)
    }

    /// The configuration as a highway-env config dict (reads back with [`HighwayConfig::updated`]).
    pub fn to_json(&self) -> Value {
        let ranges = |r: &Option<FeatureRanges>| match r {
            None => Value::Null,
            Some(r) => Value::Object(
                r.iter()
                    .map(|(f, range)| (f.name().to_string(), serde_json::json!(range)))
                    .collect(),
            ),
        };
        let names = |fs: &[Feature]| fs.iter().map(|f| f.name()).collect::<Vec<_>>();
        let observation = match &self.observation {
            ObservationConfig::Kinematics(k) => serde_json::json!({
                "type": "Kinematics",
                "features": names(&k.features),
                "vehicles_count": k.vehicles_count,
                "features_range": ranges(&k.features_range),
                "absolute": k.absolute,
                "order": match k.order { VehicleOrder::Sorted => "sorted", VehicleOrder::Shuffled => "shuffled" },
                "normalize": k.normalize,
                "clip": k.clip,
                "see_behind": k.see_behind,
                "observe_intentions": k.observe_intentions,
                "include_obstacles": k.include_obstacles,
            }),
            ObservationConfig::OccupancyGrid(g) => serde_json::json!({
                "type": "OccupancyGrid",
                "features": names(&g.features),
                "grid_size": g.grid_size,
                "grid_step": g.grid_step,
                "features_range": ranges(&g.features_range),
                "align_to_vehicle_axes": g.align_to_vehicle_axes,
                "clip": g.clip,
                "as_image": g.as_image,
            }),
        };
        serde_json::json!({
            "observation": observation,
            "action": {
                "type": "DiscreteMetaAction",
                "longitudinal": self.action.longitudinal,
                "lateral": self.action.lateral,
                "target_speeds": self.action.target_speeds,
            },
            "lanes_count": self.lanes_count,
            "vehicles_count": self.vehicles_count,
            "controlled_vehicles": self.controlled_vehicles,
            "initial_lane_id": self.initial_lane_id,
            "duration": self.duration,
            "ego_spacing": self.ego_spacing,
            "vehicles_density": self.vehicles_density,
            "collision_reward": self.collision_reward,
            "right_lane_reward": self.right_lane_reward,
            "high_speed_reward": self.high_speed_reward,
            "lane_change_reward": self.lane_change_reward,
            "reward_speed_range": self.reward_speed_range,
            "normalize_reward": self.normalize_reward,
            "offroad_terminal": self.offroad_terminal,
            "simulation_frequency": self.simulation_frequency,
            "policy_frequency": self.policy_frequency,
            "other_vehicles_type": self.other_vehicles_type,
            "neighbour_vehicles_connected_lanes": self.neighbour_vehicles_connected_lanes,
            "screen_width": self.screen_width,
            "screen_height": self.screen_height,
            "centering_position": self.centering_position,
            "scaling": self.scaling,
            "show_trajectories": self.show_trajectories,
            "render_agent": self.render_agent,
            "offscreen_rendering": self.offscreen_rendering,
            "manual_control": self.manual_control,
            "real_time_rendering": self.real_time_rendering,
            "traffic_check_collisions": self.traffic_check_collisions,
        })
    }
}

fn get_f64(key: &str, v: &Value) -> Result<f64> {
    v.as_f64()
        .ok_or_else(|| Error::config(key, format!("must be a number, got {v}")))
}

fn get_bool(key: &str, v: &Value) -> Result<bool> {
    v.as_bool()
        .ok_or_else(|| Error::config(key, format!("must be true or false, got {v}")))
}

fn get_str<'a>(key: &str, v: &'a Value) -> Result<&'a str> {
    v.as_str()
        .ok_or_else(|| Error::config(key, format!("must be a string, got {v}")))
}

fn get_usize(key: &str, v: &Value) -> Result<usize> {
    if let Some(u) = v.as_u64() {
        return Ok(u as usize);
    }
    match v.as_f64() {
        Some(f) if f >= 0.0 && f.fract() == 0.0 && f < 1e15 => Ok(f as usize),
        _ => Err(Error::config(
            key,
            format!("must be a non-negative integer, got {v}"),
        )),
    }
}

fn get_u32(key: &str, v: &Value) -> Result<u32> {
    let u = get_usize(key, v)?;
    u32::try_from(u).map_err(|_| Error::config(key, format!("is too large: {u}")))
}

fn get_pair(key: &str, v: &Value) -> Result<[f64; 2]> {
    match v.as_array().map(|a| a.as_slice()) {
        Some([a, b]) => Ok([get_f64(key, a)?, get_f64(key, b)?]),
        _ => Err(Error::config(
            key,
            format!("must be a list of two numbers, got {v}"),
        )),
    }
}

fn get_features(key: &str, v: &Value) -> Result<Vec<Feature>> {
    let arr = v
        .as_array()
        .ok_or_else(|| Error::config(key, "must be a list of feature names"))?;
    arr.iter()
        .map(|f| {
            let name = get_str(key, f)?;
            Feature::from_name(name).ok_or_else(|| {
                Error::config(
                    key,
                    format!(
                        "unknown feature `{name}`; allowed: {}",
                        Feature::ALL.map(|f| f.name()).join(", ")
                    ),
                )
            })
        })
        .collect()
}

fn get_ranges(key: &str, v: &Value) -> Result<Option<FeatureRanges>> {
    if v.is_null() {
        return Ok(None);
    }
    let map = v
        .as_object()
        .ok_or_else(|| Error::config(key, "must be a mapping from feature name to [min, max]"))?;
    let mut out = Vec::new();
    for (name, range) in map {
        let k = format!("{key}.{name}");
        let f =
            Feature::from_name(name).ok_or_else(|| Error::config(&k, "unknown feature name"))?;
        out.push((f, get_pair(&k, range)?));
    }
    Ok(Some(out))
}

fn type_of<'a>(section: &str, map: &'a Map<String, Value>) -> Result<&'a str> {
    let key = format!("{section}.type");
    let t = map
        .get("type")
        .ok_or_else(|| Error::config(&key, "is missing"))?;
    get_str(&key, t)
}

fn parse_observation(v: &Value) -> Result<ObservationConfig> {
    let map = v
        .as_object()
        .ok_or_else(|| Error::config("observation", "must be a mapping with a `type`"))?;
    match type_of("observation", map)? {
        "Kinematics" => {
            let mut c = KinematicsConfig::default();
            for (key, v) in map {
                let k = format!("observation.{key}");
                match key.as_str() {
                    "type" => {}
                    "features" => c.features = get_features(&k, v)?,
                    "vehicles_count" => c.vehicles_count = get_usize(&k, v)?,
                    "features_range" => c.features_range = get_ranges(&k, v)?,
                    "absolute" => c.absolute = get_bool(&k, v)?,
                    "order" => {
                        c.order = match get_str(&k, v)? {
                            "sorted" => VehicleOrder::Sorted,
                            "shuffled" => VehicleOrder::Shuffled,
                            other => {
                                return Err(Error::config(
                                    &k,
                                    format!("unknown order `{other}`; allowed: sorted, shuffled"),
                                ));
                            }
                        }
                    }
                    "normalize" => c.normalize = get_bool(&k, v)?,
                    "clip" => c.clip = get_bool(&k, v)?,
                    "see_behind" => c.see_behind = get_bool(&k, v)?,
                    "observe_intentions" => c.observe_intentions = get_bool(&k, v)?,
                    "include_obstacles" => c.include_obstacles = get_bool(&k, v)?,
                    _ => {
                        return Err(Error::config(
                            &k,
                            "unknown key for a Kinematics observation",
                        ));
                    }
                }
            }
            Ok(ObservationConfig::Kinematics(c))
        }
        "OccupancyGrid" => {
            let mut c = OccupancyGridConfig::default();
            for (key, v) in map {
                let k = format!("observation.{key}");
                match key.as_str() {
                    "type" => {}
                    "features" => c.features = get_features(&k, v)?,
                    "grid_size" => {
                        let arr = v.as_array().map(|a| a.as_slice());
                        match arr {
                            Some([x, y]) => c.grid_size = [get_pair(&k, x)?, get_pair(&k, y)?],
                            _ => {
                                return Err(Error::config(
                                    &k,
                                    "must be [[min_x, max_x], [min_y, max_y]]",
                                ));
                            }
                        }
                    }
                    "grid_step" => c.grid_step = get_pair(&k, v)?,
                    "features_range" => c.features_range = get_ranges(&k, v)?,
                    "absolute" => {
                        if get_bool(&k, v)? {
                            return Err(Error::config(
                                &k,
                                "absolute grids are not implemented by the reference; use false",
                            ));
                        }
                    }
                    "align_to_vehicle_axes" => c.align_to_vehicle_axes = get_bool(&k, v)?,
                    "clip" => c.clip = get_bool(&k, v)?,
                    "as_image" => c.as_image = get_bool(&k, v)?,
                    _ => {
                        return Err(Error::config(
                            &k,
                            "unknown key for an OccupancyGrid observation",
                        ));
                    }
                }
            }
            Ok(ObservationConfig::OccupancyGrid(c))
        }
        other => Err(Error::config(
            "observation.type",
            format!("unsupported observation type `{other}`; allowed: Kinematics, OccupancyGrid"),
        )),
    }
}

fn parse_action(v: &Value) -> Result<ActionConfig> {
    let map = v
        .as_object()
        .ok_or_else(|| Error::config("action", "must be a mapping with a `type`"))?;
    match type_of("action", map)? {
        "DiscreteMetaAction" => {
            let mut c = ActionConfig::default();
            for (key, v) in map {
                let k = format!("action.{key}");
                match key.as_str() {
                    "type" => {}
                    "longitudinal" => c.longitudinal = get_bool(&k, v)?,
                    "lateral" => c.lateral = get_bool(&k, v)?,
                    "target_speeds" => {
                        if !v.is_null() {
                            let arr = v
                                .as_array()
                                .ok_or_else(|| Error::config(&k, "must be a list of speeds"))?;
                            c.target_speeds =
                                arr.iter().map(|s| get_f64(&k, s)).collect::<Result<_>>()?;
                        }
                    }
                    _ => return Err(Error::config(&k, "unknown key for DiscreteMetaAction")),
                }
            }
            Ok(c)
        }
        other => Err(Error::config(
            "action.type",
            format!("unsupported action type `{other}`; allowed: DiscreteMetaAction"),
        )),
    }
}
