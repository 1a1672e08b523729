//! The `observation` dict: Kinematics and OccupancyGrid settings and their features.

use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use serde_json::Value;

use super::read;
use crate::error::{Error, Result};

/// How far the `on_road` layer samples each lane ahead of and behind the ego \[m\]
/// (`OccupancyGridObservation.fill_road_layer_by_lanes`: `lane_perception_distance = 100`).
pub const LANE_PERCEPTION_DISTANCE: f64 = 100.0;

/// A feature of a vehicle row in a Kinematics observation (`Vehicle.to_dict` keys),
/// written in a config dict by its reference name ([`Feature::name`]).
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

    pub(crate) const ALL: [Feature; 14] = [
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

/// Row order of a Kinematics observation: `"sorted"` or `"shuffled"` in a config dict.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum VehicleOrder {
    /// By distance to the ego along its lane.
    Sorted,
    /// Road order, then the non-ego rows shuffled with the env's generator.
    Shuffled,
}

/// `observation = {"type": "Kinematics", ...}` (`KinematicObservation`).
///
/// Its serde form is the dict's keys without `type` (which [`ObservationConfig`] adds);
/// missing keys take the defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct KinematicsConfig {
    /// Columns of the observation, in order (default presence, x, y, vx, vy).
    pub features: Vec<Feature>,
    /// Rows of the observation, the ego included (default 5).
    #[serde(deserialize_with = "read::whole")]
    pub vehicles_count: usize,
    /// Normalisation ranges `[min, max]` per feature; `None` derives them from the road
    /// (x +-5 MAX_SPEED, y +-4 lanes_count, vx and vy +-2 MAX_SPEED).
    #[serde(with = "ranges")]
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
    /// Accepted and kept, with no effect: the intersection's config sets it, and
    /// highway-env 1.12.1's `KinematicObservation` takes it among its unused keyword
    /// arguments (absent unless given).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub flatten: Option<bool>,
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
            flatten: None,
        }
    }
}

/// `observation = {"type": "OccupancyGrid", ...}` (`OccupancyGridObservation`).
///
/// Its serde form is the dict's keys without `type` (which [`ObservationConfig`] adds);
/// missing keys take the defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OccupancyGridConfig {
    /// Layers of the grid (default presence, vx, vy, on_road).
    pub features: Vec<Feature>,
    /// World extent `[[min_x, max_x], [min_y, max_y]]` around the ego \[m\] (default +-27.5).
    pub grid_size: [[f64; 2]; 2],
    /// Cell size `[step_x, step_y]` \[m\] (default 5 x 5).
    pub grid_step: [f64; 2],
    /// Normalisation ranges; `None` means vx and vy in +-2 MAX_SPEED.
    #[serde(with = "ranges")]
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

/// TimeToCollision settings (`TimeToCollisionObservation`): the grid of predicted times to
/// collision, for each target speed and lane, over `horizon` seconds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TimeToCollisionConfig {
    /// Seconds ahead (default 10).
    pub horizon: f64,
}

impl Default for TimeToCollisionConfig {
    fn default() -> Self {
        TimeToCollisionConfig { horizon: 10.0 }
    }
}

impl TimeToCollisionConfig {
    /// Time cells of the grid, `int(horizon / (1 / policy_frequency))` as the reference
    /// computes them.
    pub fn time_cells(&self, policy_frequency: u32) -> usize {
        let cells = self.horizon / (1.0 / f64::from(policy_frequency));
        if cells.is_finite() && cells > 0.0 {
            cells as usize
        } else {
            0
        }
    }
}

/// `observation = {"type": "GrayscaleObservation", ...}` (`GrayscaleObservation`): the
/// last `stack_size` pictures of the scene, drawn as `rgb_array` frames are but at this
/// size and scale, in gray levels.
///
/// `observation_shape`, `stack_size` and `weights` have no defaults, as in the reference
/// (which takes `observation_shape` as a tuple only; a list is accepted here too).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GrayscaleConfig {
    /// `[width, height]` of a picture \[px\].
    pub observation_shape: [u32; 2],
    /// Pictures in the stack, the newest last.
    #[serde(deserialize_with = "read::whole")]
    pub stack_size: usize,
    /// Weights of red, green and blue in a gray level.
    pub weights: [f64; 3],
    /// Pixels per metre; `null` or 0 take the env's `scaling`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scaling: Option<f64>,
    /// Where the ego sits in the picture; `null` takes the env's `centering_position`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub centering_position: Option<[f64; 2]>,
}

impl GrayscaleConfig {
    /// highway-env's documented CNN setup (docs, "Observations", GrayscaleObservation):
    /// four stacked 128 x 64 pictures at 1.75 px/m, weights 0.2989, 0.5870, 0.1140.
    pub fn highway_env_docs() -> Self {
        GrayscaleConfig {
            observation_shape: [128, 64],
            stack_size: 4,
            weights: [0.2989, 0.5870, 0.1140],
            scaling: Some(1.75),
            centering_position: None,
        }
    }

    /// The observation's shape: `[stack_size, width, height]`.
    pub fn shape(&self) -> [usize; 3] {
        [
            self.stack_size,
            self.observation_shape[0] as usize,
            self.observation_shape[1] as usize,
        ]
    }

    /// Values in one picture.
    pub fn picture_values(&self) -> usize {
        self.observation_shape[0] as usize * self.observation_shape[1] as usize
    }

    /// The scale of the pictures: its own, else the env's (`scaling or config["scaling"]`).
    pub fn scaling_or(&self, env_scaling: f64) -> f64 {
        match self.scaling {
            Some(s) if s != 0.0 => s,
            _ => env_scaling,
        }
    }
}

/// `observation = {"type": "TupleObservation", "observation_configs": [...]}`
/// (`TupleObservation`): several observations of the same state, in order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TupleConfig {
    /// The parts, each an `observation` dict of its own (a tuple among them too).
    pub observation_configs: Vec<ObservationConfig>,
}

/// `observation = {"type": "MultiAgentObservation", "observation_config": {...}}`
/// (`MultiAgentObservation`): the same observation from each controlled vehicle, in order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MultiAgentConfig {
    /// Each controlled vehicle's observation (not itself one of every vehicle's).
    pub observation_config: Box<ObservationConfig>,
}

/// The observation type and its settings: the `observation` dict, tagged by its `type`
/// (`"Kinematics"`, `"OccupancyGrid"`, `"TimeToCollision"`, `"ExitObservation"`,
/// `"GrayscaleObservation"` or `"TupleObservation"`), its missing keys taking that type's
/// defaults.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "type")]
pub enum ObservationConfig {
    /// Kinematics of the nearest vehicles.
    Kinematics(KinematicsConfig),
    /// Bird's-eye occupancy grid.
    OccupancyGrid(OccupancyGridConfig),
    /// Times to collision per target speed and lane.
    TimeToCollision(TimeToCollisionConfig),
    /// exit-v0's Kinematics, whose ego row has the distance along the exit lane for `x`
    /// (`ExitObservation`); the scenarios' only, the same keys as Kinematics.
    ExitObservation(KinematicsConfig),
    /// Stacked gray-level pictures of the scene.
    GrayscaleObservation(GrayscaleConfig),
    /// Several observations of the same state.
    TupleObservation(TupleConfig),
    /// One observation per controlled vehicle, each from that vehicle.
    MultiAgentObservation(MultiAgentConfig),
}

impl Default for ObservationConfig {
    fn default() -> Self {
        ObservationConfig::Kinematics(KinematicsConfig::default())
    }
}

impl ObservationConfig {
    /// Each vehicle's observation of a MultiAgentObservation; `None` for the others.
    pub fn per_agent(&self) -> Option<&ObservationConfig> {
        match self {
            ObservationConfig::MultiAgentObservation(m) => Some(&m.observation_config),
            _ => None,
        }
    }

    /// The place of the vehicle that observes leaf `k` (of [`ObservationConfig::leaves`] of
    /// [`ObservationConfig::for_agents`]): with a MultiAgentObservation the controlled
    /// vehicle whose part it is, else the first of `controlled`.
    pub fn observer(&self, k: usize, controlled: &[usize]) -> usize {
        match self.per_agent() {
            Some(one) => controlled[k / one.leaves().len()],
            None => controlled[0],
        }
    }

    /// This observation for `agents` controlled vehicles: a MultiAgentObservation as the
    /// tuple of each vehicle's, the others as they are.
    pub fn for_agents(&self, agents: usize) -> ObservationConfig {
        match self.per_agent() {
            Some(one) => ObservationConfig::TupleObservation(TupleConfig {
                observation_configs: vec![one.clone(); agents],
            }),
            None => self.clone(),
        }
    }

    /// The observations this one is made of, depth first: a tuple's parts' (their parts'
    /// for a tuple among them), else itself. Observing is observing each in turn, and
    /// the values are theirs one after the other.
    pub fn leaves(&self) -> Vec<&ObservationConfig> {
        let mut out = Vec::new();
        self.push_leaves(&mut out);
        out
    }

    fn push_leaves<'a>(&'a self, out: &mut Vec<&'a ObservationConfig>) {
        match self {
            ObservationConfig::TupleObservation(t) => {
                for part in &t.observation_configs {
                    part.push_leaves(out);
                }
            }
            // One vehicle's leaves: how many vehicles observe is the env's.
            ObservationConfig::MultiAgentObservation(m) => m.observation_config.push_leaves(out),
            leaf => out.push(leaf),
        }
    }

    /// Whether this observation or any part of it satisfies `f`.
    pub fn any_leaf(&self, f: impl Fn(&ObservationConfig) -> bool) -> bool {
        self.leaves().into_iter().any(f)
    }

    /// Reads an `observation` dict: its `type`, then that type's keys.
    pub(crate) fn from_value(value: &Value) -> Result<Self> {
        let kinds = [
            "Kinematics",
            "OccupancyGrid",
            "TimeToCollision",
            "ExitObservation",
            "GrayscaleObservation",
            "TupleObservation",
            "MultiAgentObservation",
        ];
        let (kind, mut keys) = read::split_tag("observation", value, &kinds)?;
        if kind == "MultiAgentObservation" {
            let config: MultiAgentConfig = read::parse("observation", &Value::Object(keys))?;
            if matches!(
                *config.observation_config,
                ObservationConfig::MultiAgentObservation(_)
            ) {
                return Err(Error::config(
                    "observation.observation_config.type",
                    "each vehicle's observation cannot itself be a MultiAgentObservation",
                ));
            }
            return Ok(Self::MultiAgentObservation(config));
        }
        if kind == "Kinematics" {
            return read::parse("observation", &Value::Object(keys)).map(Self::Kinematics);
        }
        if kind == "ExitObservation" {
            return read::parse("observation", &Value::Object(keys)).map(Self::ExitObservation);
        }
        if kind == "TupleObservation" {
            return read::parse("observation", &Value::Object(keys)).map(Self::TupleObservation);
        }
        if kind == "GrayscaleObservation" {
            return read::parse("observation", &Value::Object(keys))
                .map(Self::GrayscaleObservation);
        }
        if kind == "TimeToCollision" {
            return read::parse("observation", &Value::Object(keys)).map(Self::TimeToCollision);
        }
        // The reference reads OccupancyGrid's `absolute` but implements only false.
        if let Some(absolute) = keys.remove("absolute")
            && read::parse::<bool>("observation.absolute", &absolute)?
        {
            return Err(Error::config(
                "observation.absolute",
                "absolute grids are not implemented by the reference; use false",
            ));
        }
        read::parse("observation", &Value::Object(keys)).map(Self::OccupancyGrid)
    }
}

/// Reads the tagged dict; an error's message names the nested key.
impl<'de> Deserialize<'de> for ObservationConfig {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        Self::from_value(&Value::deserialize(d)?).map_err(D::Error::custom)
    }
}

impl Serialize for Feature {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> Deserialize<'de> for Feature {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        Feature::from_name(&name).ok_or_else(|| {
            let allowed = Feature::ALL.map(Feature::name).join(", ");
            D::Error::custom(format!("unknown feature `{name}`; allowed: {allowed}"))
        })
    }
}

/// serde for `features_range`: `null`, or a dict from feature name to `[min, max]`,
/// read in the dict's order.
mod ranges {
    use std::fmt;

    use serde::de::{MapAccess, Visitor};
    use serde::{Deserializer, Serializer};

    use super::FeatureRanges;

    pub(super) fn serialize<S: Serializer>(
        ranges: &Option<FeatureRanges>,
        s: S,
    ) -> Result<S::Ok, S::Error> {
        match ranges {
            None => s.serialize_none(),
            Some(r) => s.collect_map(r.iter().map(|(f, range)| (f, range))),
        }
    }

    pub(super) fn deserialize<'de, D: Deserializer<'de>>(
        d: D,
    ) -> Result<Option<FeatureRanges>, D::Error> {
        d.deserialize_option(Ranges)
    }

    struct Ranges;

    impl<'de> Visitor<'de> for Ranges {
        type Value = Option<FeatureRanges>;

        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("null or a mapping from feature name to [min, max]")
        }

        fn visit_none<E>(self) -> Result<Self::Value, E> {
            Ok(None)
        }

        fn visit_unit<E>(self) -> Result<Self::Value, E> {
            Ok(None)
        }

        fn visit_some<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
            d.deserialize_map(self)
        }

        fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
            let mut ranges = Vec::new();
            while let Some(entry) = map.next_entry()? {
                ranges.push(entry);
            }
            Ok(Some(ranges))
        }
    }
}
