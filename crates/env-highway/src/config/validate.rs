//! Checks of a configuration against what the environment supports.

use super::{Feature, FeatureRanges, HighwayConfig, IDM_VEHICLE_TYPE, ObservationConfig};
use crate::error::{Error, Result};

impl HighwayConfig {
    /// Check every value against what the environment supports.
    pub fn validate(&self) -> Result<()> {
        let bad = |key: &str, msg: &str| Err(Error::config(key, msg));
        if self.lanes_count == 0 {
            return bad("lanes_count", "must be at least 1");
        }
        if self.controlled_vehicles != 1 {
            return bad(
                "controlled_vehicles",
                "only 1 controlled vehicle is supported",
            );
        }
        if let Some(id) = self.initial_lane_id
            && id >= self.lanes_count
        {
            return bad(
                "initial_lane_id",
                &format!(
                    "must be null or a lane id below lanes_count ({})",
                    self.lanes_count
                ),
            );
        }
        if !(self.duration > 0.0 && self.duration.is_finite()) {
            return bad("duration", "must be a positive number of seconds");
        }
        if !(self.ego_spacing > 0.0 && self.ego_spacing.is_finite()) {
            return bad("ego_spacing", "must be a positive number");
        }
        if !(self.vehicles_density > 0.0 && self.vehicles_density.is_finite()) {
            return bad("vehicles_density", "must be a positive number");
        }
        for (key, value) in [
            ("collision_reward", self.collision_reward),
            ("right_lane_reward", self.right_lane_reward),
            ("high_speed_reward", self.high_speed_reward),
            ("lane_change_reward", self.lane_change_reward),
        ] {
            if !value.is_finite() {
                return bad(key, "must be a finite number");
            }
        }
        let [lo, hi] = self.reward_speed_range;
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return bad("reward_speed_range", "must be [min, max] with min < max");
        }
        if self.normalize_reward
            && self.collision_reward == self.high_speed_reward + self.right_lane_reward
        {
            return bad(
                "collision_reward",
                "must differ from high_speed_reward + right_lane_reward when normalize_reward is true",
            );
        }
        if self.simulation_frequency == 0 {
            return bad("simulation_frequency", "must be a positive integer [Hz]");
        }
        if self.policy_frequency == 0 {
            return bad("policy_frequency", "must be a positive integer [Hz]");
        }
        if !self
            .simulation_frequency
            .is_multiple_of(self.policy_frequency)
        {
            return bad(
                "simulation_frequency",
                &format!(
                    "must be a multiple of policy_frequency ({})",
                    self.policy_frequency
                ),
            );
        }
        if self.other_vehicles_type != IDM_VEHICLE_TYPE {
            return bad(
                "other_vehicles_type",
                &format!("only `{IDM_VEHICLE_TYPE}` is implemented"),
            );
        }
        if self.screen_width == 0 || self.screen_height == 0 {
            return bad(
                "screen_width",
                "screen_width and screen_height must be positive",
            );
        }
        if !(self.scaling > 0.0 && self.scaling.is_finite()) {
            return bad("scaling", "must be a positive number of pixels per metre");
        }
        if !self.centering_position.iter().all(|c| c.is_finite()) {
            return bad("centering_position", "must be two finite numbers");
        }
        if self.manual_control {
            return bad(
                "manual_control",
                "manual control is not supported; use false",
            );
        }
        self.validate_observation()?;
        self.validate_action()
    }

    fn validate_observation(&self) -> Result<()> {
        let check_ranges = |ranges: &Option<FeatureRanges>| -> Result<()> {
            for (f, [lo, hi]) in ranges.iter().flatten() {
                if !(lo.is_finite() && hi.is_finite() && lo != hi) {
                    return Err(Error::config(
                        format!("observation.features_range.{}", f.name()),
                        "must be [min, max] with finite, distinct bounds",
                    ));
                }
            }
            Ok(())
        };
        match &self.observation {
            ObservationConfig::Kinematics(k) => {
                if k.vehicles_count == 0 {
                    return Err(Error::config(
                        "observation.vehicles_count",
                        "must be at least 1",
                    ));
                }
                if k.features.is_empty() {
                    return Err(Error::config(
                        "observation.features",
                        "must name at least one feature",
                    ));
                }
                if k.features.contains(&Feature::OnRoad) {
                    return Err(Error::config(
                        "observation.features",
                        "`on_road` is an OccupancyGrid layer, not a Kinematics feature",
                    ));
                }
                check_ranges(&k.features_range)
            }
            ObservationConfig::OccupancyGrid(g) => {
                for k in 0..2 {
                    if !(g.grid_step[k] > 0.0 && g.grid_step[k].is_finite()) {
                        return Err(Error::config(
                            "observation.grid_step",
                            "steps must be positive",
                        ));
                    }
                    let ordered = g.grid_size[k][0] < g.grid_size[k][1];
                    if !ordered {
                        return Err(Error::config(
                            "observation.grid_size",
                            "must be [[min_x, max_x], [min_y, max_y]] with min < max",
                        ));
                    }
                }
                if g.grid_shape().contains(&0) {
                    return Err(Error::config(
                        "observation.grid_step",
                        "must be at most the grid size",
                    ));
                }
                if g.features.is_empty() {
                    return Err(Error::config(
                        "observation.features",
                        "must name at least one layer",
                    ));
                }
                check_ranges(&g.features_range)
            }
        }
    }

    fn validate_action(&self) -> Result<()> {
        let a = &self.action;
        if !a.longitudinal && !a.lateral {
            return Err(Error::config(
                "action.longitudinal",
                "at least longitudinal or lateral actions must be included",
            ));
        }
        let ts = &a.target_speeds;
        if ts.len() < 2 || !ts.iter().all(|s| s.is_finite()) || !ts.windows(2).all(|w| w[0] < w[1])
        {
            return Err(Error::config(
                "action.target_speeds",
                "must be at least two finite, increasing speeds",
            ));
        }
        Ok(())
    }
}
