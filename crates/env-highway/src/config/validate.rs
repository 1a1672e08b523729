//! Checks of a configuration against what the environment supports, and against the
//! budgets of memory and work of [`super::limits`].

use super::LANE_PERCEPTION_DISTANCE;
use super::limits::{self, bytes, count};
use super::{
    ActionConfig, Feature, FeatureRanges, HighwayConfig, IDM_VEHICLE_TYPE, ObservationConfig,
    OccupancyGridConfig,
};
use crate::error::{Error, Result};
use crate::road::{LANE_WIDTH, SPEED_LIMIT};
use crate::vehicle::{
    MAX_SPEED, SPAWN_GAP, SPAWN_JITTER, SPAWN_LANE_DECAY, TRAFFIC_SPEED_FRACTIONS, diagonal,
};

/// An error naming `key` unless `ok`.
pub(crate) fn ensure(ok: bool, key: &str, message: impl Into<String>) -> Result<()> {
    if ok {
        Ok(())
    } else {
        Err(Error::config(key, message))
    }
}

/// The observation budget, for messages.
fn observation_limit() -> String {
    format!(
        "the limit is {} values ({}) per observation",
        count(limits::MAX_OBSERVATION_VALUES as f64),
        bytes(4.0 * limits::MAX_OBSERVATION_VALUES as f64)
    )
}

/// A positive, finite number.
pub(crate) fn positive(x: f64) -> bool {
    x > 0.0 && x.is_finite()
}

impl HighwayConfig {
    /// Check every value against what the environment supports, and the keys that
    /// size memory or work against the budgets of [`super::limits`] (an error then
    /// gives the size the configuration would need and the limit).
    pub fn validate(&self) -> Result<()> {
        ensure(self.lanes_count > 0, "lanes_count", "must be at least 1")?;
        ensure(
            (1..=limits::MAX_CONTROLLED_VEHICLES).contains(&self.controlled_vehicles),
            "controlled_vehicles",
            format!("allowed: 1 to {}", limits::MAX_CONTROLLED_VEHICLES),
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
        validate_common(&Common {
            simulation_frequency: self.simulation_frequency,
            policy_frequency: self.policy_frequency,
            other_vehicles_type: &self.other_vehicles_type,
            screen: [self.screen_width, self.screen_height],
            scaling: self.scaling,
            centering_position: self.centering_position,
            manual_control: self.manual_control,
        })?;
        ensure(
            !self
                .observation
                .any_leaf(|o| matches!(o, ObservationConfig::ExitObservation(_))),
            "observation.type",
            "`ExitObservation` is exit-v0's (it measures along the exit lane); highway-v0 \
             observes Kinematics, OccupancyGrid or TimeToCollision",
        )?;
        self.validate_observation()?;
        self.validate_action()?;
        self.validate_budgets()
    }

    /// Check the keys that size memory or work against [`super::limits`], in f64 so
    /// that no product overflows.
    fn validate_budgets(&self) -> Result<()> {
        let vehicles = self.vehicles_count as f64;
        let lanes = self.lanes_count as f64;
        let road_bytes = |n: f64| (limits::ROAD_COPIES * limits::BYTES_PER_VEHICLE) as f64 * n;
        ensure(
            self.vehicles_count <= limits::MAX_VEHICLES,
            "vehicles_count",
            format!(
                "{} vehicles would need {} ({} B each, {} copies of the road); the limit is {} vehicles ({})",
                count(vehicles),
                bytes(road_bytes(vehicles)),
                limits::BYTES_PER_VEHICLE,
                limits::ROAD_COPIES,
                count(limits::MAX_VEHICLES as f64),
                bytes(road_bytes(limits::MAX_VEHICLES as f64)),
            ),
        )?;
        ensure(
            self.lanes_count <= limits::MAX_LANES,
            "lanes_count",
            format!(
                "{} lanes would make a road {} m wide; the limit is {} lanes",
                count(lanes),
                count(lanes * LANE_WIDTH),
                count(limits::MAX_LANES as f64)
            ),
        )?;
        let steps = self.duration * f64::from(self.policy_frequency);
        ensure(
            steps <= limits::MAX_EPISODE_STEPS,
            "duration",
            format!(
                "{} s x {} steps per second (policy_frequency) = {} steps per episode; the limit is {} steps",
                self.duration,
                self.policy_frequency,
                count(steps.ceil()),
                count(limits::MAX_EPISODE_STEPS)
            ),
        )?;
        let frames = f64::from(self.frames_per_action());
        let controlled = self.controlled_vehicles as f64;
        let frame_work = frames * (vehicles + controlled + lanes);
        ensure(
            frame_work <= limits::MAX_VEHICLE_FRAMES_PER_STEP as f64,
            "simulation_frequency",
            format!(
                "{} frames per step (simulation_frequency / policy_frequency) x ({} vehicles + {} controlled + {} lanes) = {} vehicle-frames per step; the limit is {} (about a second of work)",
                count(frames),
                count(vehicles),
                count(controlled),
                count(lanes),
                count(frame_work),
                count(limits::MAX_VEHICLE_FRAMES_PER_STEP as f64)
            ),
        )?;
        self.validate_broad_phase(frames)?;
        let pixels = u64::from(self.screen_width) * u64::from(self.screen_height);
        ensure(
            pixels <= limits::MAX_SCREEN_PIXELS,
            "screen_width",
            format!(
                "{} x {} pixels = {} pixels ({} per rendered frame); the limit is {} pixels (3840 x 2160)",
                self.screen_width,
                self.screen_height,
                count(pixels as f64),
                bytes((pixels * limits::BYTES_PER_PIXEL) as f64),
                count(limits::MAX_SCREEN_PIXELS as f64)
            ),
        )?;
        // Every controlled vehicle's observations together.
        validate_observation_size(
            &self.observation.for_agents(self.controlled_vehicles),
            self.policy_frequency,
        )?;
        // A MultiAgentObservation's grids are observed once per controlled vehicle.
        let observers = match self.observation.per_agent() {
            Some(_) => self.controlled_vehicles as f64,
            None => 1.0,
        };
        for leaf in self.observation.leaves() {
            if let ObservationConfig::OccupancyGrid(g) = leaf {
                self.validate_grid_budget(g, observers)?;
            }
        }
        Ok(())
    }

    /// The collision broad phase's work, estimated from the smallest spawn gap:
    /// how many vehicles can be within collision reach of one another.
    fn validate_broad_phase(&self, frames: f64) -> Result<()> {
        let vehicles = (self.vehicles_count + self.controlled_vehicles) as f64;
        let lanes = self.lanes_count as f64;
        let slowest = TRAFFIC_SPEED_FRACTIONS[0] * SPEED_LIMIT;
        let smallest_gap = (SPAWN_GAP[0] + SPAWN_GAP[1] * slowest)
            * (SPAWN_LANE_DECAY * lanes).exp()
            * SPAWN_JITTER[0]
            / self.vehicles_density;
        // The reach of a traffic vehicle: its diagonal, a frame at the top speed, the margin.
        let reach = diagonal() + MAX_SPEED / f64::from(self.simulation_frequency) + 1.0;
        let within_reach = (2.0 * reach / smallest_gap + 1.0).min(vehicles);
        let visits = frames * vehicles * within_reach;
        let lanes_in_reach = ((2.0 * reach / LANE_WIDTH + 1.0) / lanes).min(1.0);
        let close_pairs = visits / 2.0 * lanes_in_reach;
        let gap = if smallest_gap >= 1e-3 {
            format!("{smallest_gap:.3}")
        } else {
            format!("{smallest_gap:.3e}")
        };
        let spawn = format!(
            "traffic spawned as little as {gap} m apart (vehicles_density {}, {} lanes) puts up to {} vehicles within {reach:.1} m of each other",
            if (1e-3..1e6).contains(&self.vehicles_density) {
                format!("{}", self.vehicles_density)
            } else {
                format!("{:e}", self.vehicles_density)
            },
            count(lanes),
            count(within_reach.ceil()),
        );
        ensure(
            visits <= limits::MAX_BROAD_PHASE_VISITS_PER_STEP,
            "vehicles_density",
            format!(
                "{spawn}: about {} collision look-ups per step ({} frames x {} vehicles); the limit is {} (about half a second of work)",
                count(visits),
                count(frames),
                count(vehicles),
                count(limits::MAX_BROAD_PHASE_VISITS_PER_STEP)
            ),
        )?;
        ensure(
            close_pairs <= limits::MAX_CLOSE_PAIRS_PER_STEP,
            "vehicles_density",
            format!(
                "{spawn}: about {} rectangle tests per step; the limit is {} (about 0.75 s of work)",
                count(close_pairs),
                count(limits::MAX_CLOSE_PAIRS_PER_STEP)
            ),
        )
    }

    /// The size of the grid and the work of one grid observation.
    fn validate_grid_budget(&self, g: &OccupancyGridConfig, observers: f64) -> Result<()> {
        let cells = |k: usize| ((g.grid_size[k][1] - g.grid_size[k][0]) / g.grid_step[k]).floor();
        let (nx, ny) = (cells(0), cells(1));
        let layers = g.features.len() as f64;
        let values = nx * ny * layers;
        ensure(
            values <= limits::MAX_OBSERVATION_VALUES as f64,
            "observation.grid_step",
            format!(
                "the grid would have {} x {} cells x {} layers = {} values ({} of f32); {}",
                count(nx),
                count(ny),
                count(layers),
                count(values),
                bytes(4.0 * values),
                observation_limit()
            ),
        )?;
        let road_layers = g.features.iter().filter(|&&f| f == Feature::OnRoad).count() as f64;
        let spacing = g.grid_step[0].min(g.grid_step[1]);
        let samples = (2.0 * LANE_PERCEPTION_DISTANCE / spacing).ceil();
        let all = (self.vehicles_count + self.controlled_vehicles) as f64;
        let vehicle_visits = (layers - road_layers) * all;
        let road_visits = road_layers * self.lanes_count as f64 * samples;
        let work = (vehicle_visits + road_visits) * observers;
        ensure(
            work <= limits::MAX_GRID_WORK,
            "observation.features",
            format!(
                "({} vehicle layers x {} vehicles + {} on_road layers x {} lanes x {} samples) x {} observing vehicles = {} visits per observation; the limit is {}",
                count(layers - road_layers),
                count(all),
                count(road_layers),
                count(self.lanes_count as f64),
                count(samples),
                count(observers),
                count(work),
                count(limits::MAX_GRID_WORK)
            ),
        )
    }

    fn validate_observation(&self) -> Result<()> {
        validate_observation(&self.observation, self.policy_frequency)
    }

    fn validate_action(&self) -> Result<()> {
        validate_action(&self.action)
    }
}

/// Checks the size of a Kinematics, ExitObservation or TimeToCollision observation against
/// [`limits::MAX_OBSERVATION_VALUES`] (an OccupancyGrid's is the road's, checked apart).
pub(crate) fn validate_observation_size(
    observation: &ObservationConfig,
    policy_frequency: u32,
) -> Result<()> {
    match observation {
        ObservationConfig::MultiAgentObservation(m) => {
            validate_observation_size(&m.observation_config, policy_frequency)
        }
        ObservationConfig::TupleObservation(t) => {
            for part in &t.observation_configs {
                validate_observation_size(part, policy_frequency)?;
            }
            // Each part within the limit, and all of them together too.
            let values = observation_values(observation, policy_frequency);
            ensure(
                values <= limits::MAX_OBSERVATION_VALUES as f64,
                "observation.observation_configs",
                format!(
                    "the parts would have {} values together ({} of f32); {}",
                    count(values),
                    bytes(4.0 * values),
                    observation_limit()
                ),
            )
        }
        ObservationConfig::Kinematics(k) | ObservationConfig::ExitObservation(k) => {
            let values = k.vehicles_count as f64 * k.features.len() as f64;
            ensure(
                values <= limits::MAX_OBSERVATION_VALUES as f64,
                "observation.vehicles_count",
                format!(
                    "the observation would have {} rows x {} features = {} values ({} of f32); {}",
                    count(k.vehicles_count as f64),
                    k.features.len(),
                    count(values),
                    bytes(4.0 * values),
                    observation_limit()
                ),
            )
        }
        ObservationConfig::OccupancyGrid(_) => Ok(()),
        ObservationConfig::GrayscaleObservation(g) => {
            let [w, h] = g.observation_shape.map(f64::from);
            let pixels = w * h;
            ensure(
                pixels <= limits::MAX_SCREEN_PIXELS as f64,
                "observation.observation_shape",
                format!(
                    "{w} x {h} pixels = {} pixels per picture; the limit is {} pixels (3840 x 2160)",
                    count(pixels),
                    count(limits::MAX_SCREEN_PIXELS as f64)
                ),
            )?;
            let values = g.stack_size as f64 * pixels;
            ensure(
                values <= limits::MAX_OBSERVATION_VALUES as f64,
                "observation.stack_size",
                format!(
                    "the observation would have {} pictures of {w} x {h} = {} values ({} of f32); {}",
                    count(g.stack_size as f64),
                    count(values),
                    bytes(4.0 * values),
                    observation_limit()
                ),
            )
        }
        ObservationConfig::TimeToCollision(t) => {
            let cells = t.time_cells(policy_frequency) as f64;
            let values = 9.0 * cells;
            ensure(
                values <= limits::MAX_OBSERVATION_VALUES as f64,
                "observation.horizon",
                format!(
                    "the observation would have 3 x 3 x {} time cells = {} values ({} of f32); {}",
                    count(cells),
                    count(values),
                    bytes(4.0 * values),
                    observation_limit()
                ),
            )
        }
    }
}

/// The most values an observation can have (a TimeToCollision grid counted with three
/// speed rows; a tuple, its parts').
fn observation_values(observation: &ObservationConfig, policy_frequency: u32) -> f64 {
    match observation {
        ObservationConfig::Kinematics(k) | ObservationConfig::ExitObservation(k) => {
            k.vehicles_count as f64 * k.features.len() as f64
        }
        ObservationConfig::OccupancyGrid(g) => {
            let [nx, ny] = g.grid_shape();
            g.features.len() as f64 * nx as f64 * ny as f64
        }
        ObservationConfig::TimeToCollision(t) => 9.0 * t.time_cells(policy_frequency) as f64,
        ObservationConfig::GrayscaleObservation(g) => {
            g.stack_size as f64 * g.picture_values() as f64
        }
        ObservationConfig::TupleObservation(t) => t
            .observation_configs
            .iter()
            .map(|part| observation_values(part, policy_frequency))
            .sum(),
        // One vehicle's; the env checks the tuple of all of them.
        ObservationConfig::MultiAgentObservation(m) => {
            observation_values(&m.observation_config, policy_frequency)
        }
    }
}

/// The keys every highway-env env has (`AbstractEnv.default_config`), as checked.
pub(crate) struct Common<'a> {
    pub simulation_frequency: u32,
    pub policy_frequency: u32,
    pub other_vehicles_type: &'a str,
    pub screen: [u32; 2],
    pub scaling: f64,
    pub centering_position: [f64; 2],
    pub manual_control: bool,
}

/// Checks the keys every env has: the frequencies, the traffic model, the rendering.
pub(crate) fn validate_common(c: &Common) -> Result<()> {
    let hz = "must be a positive integer [Hz]";
    ensure(c.simulation_frequency > 0, "simulation_frequency", hz)?;
    ensure(c.policy_frequency > 0, "policy_frequency", hz)?;
    ensure(
        c.simulation_frequency.is_multiple_of(c.policy_frequency),
        "simulation_frequency",
        format!(
            "must be a multiple of policy_frequency ({})",
            c.policy_frequency
        ),
    )?;
    ensure(
        c.other_vehicles_type == IDM_VEHICLE_TYPE,
        "other_vehicles_type",
        format!("only `{IDM_VEHICLE_TYPE}` is implemented"),
    )?;
    ensure(
        c.screen[0] > 0 && c.screen[1] > 0,
        "screen_width",
        "screen_width and screen_height must be positive",
    )?;
    let pixels = "must be a positive number of pixels per metre";
    ensure(positive(c.scaling), "scaling", pixels)?;
    let finite = c.centering_position.iter().all(|c| c.is_finite());
    ensure(finite, "centering_position", "must be two finite numbers")?;
    let manual = "manual control is not supported; use false";
    ensure(!c.manual_control, "manual_control", manual)
}

/// Checks an `observation` dict's values (`policy_frequency` sizes a TimeToCollision grid).
pub(crate) fn validate_observation(
    observation: &ObservationConfig,
    policy_frequency: u32,
) -> Result<()> {
    let check_ranges = |ranges: &Option<FeatureRanges>| {
        // A dict names each feature once; the observation looks each range up.
        let n = ranges.as_ref().map_or(0, Vec::len);
        ensure(
            n <= Feature::ALL.len(),
            "observation.features_range",
            format!(
                "{} ranges for {} features; the limit is one per feature",
                count(n as f64),
                Feature::ALL.len()
            ),
        )?;
        ranges.iter().flatten().try_for_each(|(f, [lo, hi])| {
            ensure(
                lo.is_finite() && hi.is_finite() && lo != hi,
                &format!("observation.features_range.{}", f.name()),
                "must be [min, max] with finite, distinct bounds",
            )
        })
    };
    match observation {
        ObservationConfig::MultiAgentObservation(m) => {
            validate_observation(&m.observation_config, policy_frequency)
        }
        ObservationConfig::TupleObservation(t) => {
            ensure(
                !t.observation_configs.is_empty(),
                "observation.observation_configs",
                "must list at least one observation dict",
            )?;
            t.observation_configs
                .iter()
                .try_for_each(|part| validate_observation(part, policy_frequency))
        }
        ObservationConfig::Kinematics(k) | ObservationConfig::ExitObservation(k) => {
            let rows = "must be at least 1";
            ensure(k.vehicles_count > 0, "observation.vehicles_count", rows)?;
            let one = "must name at least one feature";
            ensure(!k.features.is_empty(), "observation.features", one)?;
            ensure(
                !k.features.contains(&Feature::OnRoad),
                "observation.features",
                "`on_road` is an OccupancyGrid layer, not a Kinematics feature",
            )?;
            // highway-env selects the features from a table by name, so a name
            // listed twice selects its column twice over, twice: the observation
            // then has more columns than its space declares.
            let repeated = k
                .features
                .iter()
                .enumerate()
                .find(|(i, f)| k.features[..*i].contains(f));
            if let Some((_, f)) = repeated {
                return Err(Error::config(
                    "observation.features",
                    format!(
                        "lists `{}` twice; each feature may appear once (highway-env would \
                         return more columns than its observation space declares)",
                        f.name()
                    ),
                ));
            }
            check_ranges(&k.features_range)
        }
        ObservationConfig::GrayscaleObservation(g) => {
            ensure(
                g.observation_shape.iter().all(|&n| n > 0),
                "observation.observation_shape",
                "must be [width, height] with both positive",
            )?;
            ensure(
                g.stack_size > 0,
                "observation.stack_size",
                "must be at least 1",
            )?;
            ensure(
                g.weights.iter().all(|w| w.is_finite()),
                "observation.weights",
                "must be three finite numbers (red, green, blue)",
            )?;
            ensure(
                g.scaling.is_none_or(|s| s.is_finite() && s >= 0.0),
                "observation.scaling",
                "must be null, 0 (the env's scaling) or a positive number of pixels per metre",
            )?;
            ensure(
                g.centering_position
                    .is_none_or(|c| c.iter().all(|v| v.is_finite())),
                "observation.centering_position",
                "must be null or two finite fractions of the picture's width and height",
            )
        }
        ObservationConfig::TimeToCollision(t) => ensure(
            t.horizon.is_finite() && t.time_cells(policy_frequency) >= 1,
            "observation.horizon",
            format!(
                "must be a finite number of seconds giving at least one time cell of 1 / \
                 policy_frequency, got {}",
                t.horizon
            ),
        ),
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

/// Checks an `action` dict's values.
pub(crate) fn validate_action(a: &ActionConfig) -> Result<()> {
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
    )?;
    let fastest = ts.iter().fold(0.0_f64, |m, s| m.max(s.abs()));
    ensure(
        fastest <= limits::MAX_TARGET_SPEED,
        "action.target_speeds",
        format!(
            "a target speed of {fastest} m/s is beyond the vehicle's reach; the limit is {} m/s in magnitude",
            limits::MAX_TARGET_SPEED
        ),
    )
}
