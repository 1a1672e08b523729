//! Checks of a configuration against what the environment supports.

use super::{Feature, FeatureRanges, HighwayConfig, IDM_VEHICLE_TYPE, ObservationConfig};
use crate::error::{Error, Result};

/// An error naming `key` unless `ok`.
fn ensure(ok: bool, key: &str, message: impl Into<String>) -> Result<()> {
    if ok {
        Ok(())
    } else {
        Err(Error::config(key, message))
    }
}

/// A positive, finite number.
fn positive(x: f64) -> bool {
    x > 0.0 && x.is_finite()
}

impl HighwayConfig {
    /// Check every value against what the environment supports.
    pub fn validate(&self) -> Result<()> {
        ensure(self.lanes_count > 0, "lanes_count", "must be at least 1")?;
        let only_one = "only 1 controlled vehicle is supported";
        ensure(
            self.controlled_vehicles == 1,
            "controlled_vehicles",
            only_one,
        )?;
        ensure(
            self.initial_lane_id.is_none_or(|id| id < self.lanes_count),
            "initial_lane_id",
            format!(
                "must be null or a lane id below lanes_count ({})",
                self.lanes_count
            ),
        )?;
        let seconds = "must be a positive number of seconds";
        ensure(positive(self.duration), "duration", seconds)?;
        ensure(
            positive(self.ego_spacing),
            "ego_spacing",
            "must be a positive number",
        )?;
        let density = positive(self.vehicles_density);
        ensure(density, "vehicles_density", "must be a positive number")?;
        for (key, value) in [
            ("collision_reward", self.collision_reward),
            ("right_lane_reward", self.right_lane_reward),
            ("high_speed_reward", self.high_speed_reward),
            ("lane_change_reward", self.lane_change_reward),
        ] {
            ensure(value.is_finite(), key, "must be a finite number")?;
        }
        let [lo, hi] = self.reward_speed_range;
        let ordered = lo.is_finite() && hi.is_finite() && lo < hi;
        ensure(
            ordered,
            "reward_speed_range",
            "must be [min, max] with min < max",
        )?;
        ensure(
            !(self.normalize_reward
                && self.collision_reward == self.high_speed_reward + self.right_lane_reward),
            "collision_reward",
            "must differ from high_speed_reward + right_lane_reward when normalize_reward is true",
        )?;
        let hz = "must be a positive integer [Hz]";
        ensure(self.simulation_frequency > 0, "simulation_frequency", hz)?;
        ensure(self.policy_frequency > 0, "policy_frequency", hz)?;
        ensure(
            self.simulation_frequency
                .is_multiple_of(self.policy_frequency),
            "simulation_frequency",
            format!(
                "must be a multiple of policy_frequency ({})",
                self.policy_frequency
            ),
        )?;
        ensure(
            self.other_vehicles_type == IDM_VEHICLE_TYPE,
            "other_vehicles_type",
            format!("only `{IDM_VEHICLE_TYPE}` is implemented"),
        )?;
        ensure(
            self.screen_width > 0 && self.screen_height > 0,
            "screen_width",
            "screen_width and screen_height must be positive",
        )?;
        let pixels = "must be a positive number of pixels per metre";
        ensure(positive(self.scaling), "scaling", pixels)?;
        let finite = self.centering_position.iter().all(|c| c.is_finite());
        ensure(finite, "centering_position", "must be two finite numbers")?;
        let manual = "manual control is not supported; use false";
        ensure(!self.manual_control, "manual_control", manual)?;
        self.validate_observation()?;
        self.validate_action()
    }

    fn validate_observation(&self) -> Result<()> {
        let check_ranges = |ranges: &Option<FeatureRanges>| {
            ranges.iter().flatten().try_for_each(|(f, [lo, hi])| {
                ensure(
                    lo.is_finite() && hi.is_finite() && lo != hi,
                    &format!("observation.features_range.{}", f.name()),
                    "must be [min, max] with finite, distinct bounds",
                )
            })
        };
        match &self.observation {
            ObservationConfig::Kinematics(k) => {
                let rows = "must be at least 1";
                ensure(k.vehicles_count > 0, "observation.vehicles_count", rows)?;
                let one = "must name at least one feature";
                ensure(!k.features.is_empty(), "observation.features", one)?;
                ensure(
                    !k.features.contains(&Feature::OnRoad),
                    "observation.features",
                    "`on_road` is an OccupancyGrid layer, not a Kinematics feature",
                )?;
                check_ranges(&k.features_range)
            }
            ObservationConfig::OccupancyGrid(g) => {
                for k in 0..2 {
                    let step = "steps must be positive";
                    ensure(positive(g.grid_step[k]), "observation.grid_step", step)?;
                    ensure(
                        g.grid_size[k][0] < g.grid_size[k][1],
                        "observation.grid_size",
                        "must be [[min_x, max_x], [min_y, max_y]] with min < max",
                    )?;
                }
                let cells = "must be at most the grid size";
                ensure(!g.grid_shape().contains(&0), "observation.grid_step", cells)?;
                let one = "must name at least one layer";
                ensure(!g.features.is_empty(), "observation.features", one)?;
                check_ranges(&g.features_range)
            }
        }
    }

    fn validate_action(&self) -> Result<()> {
        let a = &self.action;
        ensure(
            a.longitudinal || a.lateral,
            "action.longitudinal",
            "at least longitudinal or lateral actions must be included",
        )?;
        let ts = &a.target_speeds;
        ensure(
            ts.len() >= 2 && ts.iter().all(|s| s.is_finite()) && ts.windows(2).all(|w| w[0] < w[1]),
            "action.target_speeds",
            "must be at least two finite, increasing speeds",
        )
    }
}
