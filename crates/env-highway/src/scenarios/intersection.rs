//! intersection-v0 (`envs/intersection_env.py`): its road (`_make_road`), a four-way
//! crossing of two two-way roads, each approach with its right turn, left turn and
//! straight lane across, and lane priorities that give the horizontal road the right of
//! way; the IDM parameters of its traffic; its config keys; the traffic that comes and goes
//! (`_make_vehicles`, `_spawn_vehicle`, `_clear_vehicles`); arrival, rewards and ends. The
//! env that runs it is [`super::intersection_env`].

use rl_core::golden::Comparer;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::behavior::{DELTA_RANGE, acceleration, desired_gap};
use crate::config::ensure;
use crate::config::scenario::finite;
use crate::config::{
    ActionConfig, CommonKeys, Feature, KinematicsConfig, MultiAgentConfig, ObservationConfig,
    ScenarioConfig, ScenarioKeys,
};
use crate::draws::Draws;
use crate::error::Error;
use crate::geometry::{IdmParams, Lanes};
use crate::lanes::{DEFAULT_WIDTH, Lane, LaneSides, LineType};
use crate::network::{LaneId, NodeId, RoadNetwork};
use crate::observation::lmap;
use crate::regulation::Regulation;
use crate::vehicle::{LENGTH, Vehicle, VehicleKind, clip};
use crate::world::{Entity, World};

use super::env::Rewards;
use super::golden::vehicle_from_json;
use super::{C, N, S, deg2rad, idm_on_lane};

/// Radius of a right turn \[m\] (`lane_width + 5`).
pub const RIGHT_TURN_RADIUS: f64 = DEFAULT_WIDTH + 5.0;
/// Radius of a left turn \[m\] (`right_turn_radius + lane_width`).
pub const LEFT_TURN_RADIUS: f64 = RIGHT_TURN_RADIUS + DEFAULT_WIDTH;
/// Distance from the centre to where an approach ends \[m\].
pub const OUTER_DISTANCE: f64 = RIGHT_TURN_RADIUS + DEFAULT_WIDTH / 2.0;
/// Length of an approach and of an exit \[m\] (`50 + 50`).
pub const ACCESS_LENGTH: f64 = 50.0 + 50.0;
/// Speed limit of every lane \[m/s\].
pub const SPEED_LIMIT: f64 = 10.0;

/// A rotation by `angle` about the origin, applied as the reference's `rotation @ v`.
#[derive(Debug, Clone, Copy)]
struct Rotation {
    cos: f64,
    sin: f64,
}

impl Rotation {
    fn new(angle: f64) -> Self {
        Rotation {
            cos: angle.cos(),
            sin: angle.sin(),
        }
    }

    fn apply(self, v: [f64; 2]) -> [f64; 2] {
        [
            self.cos * v[0] + -self.sin * v[1],
            self.sin * v[0] + self.cos * v[1],
        ]
    }
}

fn sides(left: LineType, right: LineType, priority: i64) -> LaneSides {
    LaneSides {
        line_types: [left, right],
        priority,
        speed_limit: SPEED_LIMIT,
        ..LaneSides::default()
    }
}

/// The road of `_make_road`. Nodes are `o` (outer) or `ir` / `il` (inner right / left)
/// with the corner: 0 south, 1 west, 2 north, 3 east. Priorities: 3 on the horizontal
/// road's straight lanes and right turns, 2 on its left turns, 1 and 0 on the vertical
/// road's.
pub fn road() -> crate::Result<RoadNetwork> {
    let w = DEFAULT_WIDTH;
    let mut net = RoadNetwork::new();
    for corner in 0..4usize {
        let angle = deg2rad(90.0 * corner as f64);
        let priority = if corner % 2 == 1 { 3 } else { 1 };
        let rotation = Rotation::new(angle);
        let (before, after, across) = ((corner + 3) % 4, (corner + 1) % 4, (corner + 2) % 4);
        let (o, ir) = (format!("o{corner}"), format!("ir{corner}"));
        // Incoming.
        net.add_lane(
            &o,
            &ir,
            Lane::straight(
                rotation.apply([w / 2.0, ACCESS_LENGTH + OUTER_DISTANCE]),
                rotation.apply([w / 2.0, OUTER_DISTANCE]),
                sides(S, C, priority),
            ),
        )?;
        // Right turn.
        net.add_lane(
            &ir,
            &format!("il{before}"),
            Lane::circular(
                rotation.apply([OUTER_DISTANCE, OUTER_DISTANCE]),
                RIGHT_TURN_RADIUS,
                angle + deg2rad(180.0),
                angle + deg2rad(270.0),
                true,
                sides(N, C, priority),
            ),
        )?;
        // Left turn.
        net.add_lane(
            &ir,
            &format!("il{after}"),
            Lane::circular(
                rotation.apply([-LEFT_TURN_RADIUS + w / 2.0, LEFT_TURN_RADIUS - w / 2.0]),
                LEFT_TURN_RADIUS,
                angle + deg2rad(0.0),
                angle + deg2rad(-90.0),
                false,
                sides(N, N, priority - 1),
            ),
        )?;
        // Straight across.
        net.add_lane(
            &ir,
            &format!("il{across}"),
            Lane::straight(
                rotation.apply([w / 2.0, OUTER_DISTANCE]),
                rotation.apply([w / 2.0, -OUTER_DISTANCE]),
                sides(S, N, priority),
            ),
        )?;
        // Exit, towards the outer node of the corner before.
        let start = rotation.apply([ACCESS_LENGTH + OUTER_DISTANCE, w / 2.0]);
        let end = rotation.apply([OUTER_DISTANCE, w / 2.0]);
        net.add_lane(
            &format!("il{before}"),
            &format!("o{before}"),
            Lane::straight(end, start, sides(N, C, priority)),
        )?;
    }
    Ok(net)
}

/// The IDM parameters intersection-v0 gives its traffic (`_make_vehicles`: a low jam
/// distance, `DISTANCE_WANTED = 7`, `COMFORT_ACC_MAX = 6`, `COMFORT_ACC_MIN = -3`). The
/// reference writes them onto the `IDMVehicle` class, so that they also hold in every env
/// made later in the same process; here they are the intersection road's alone.
pub const IDM: IdmParams = IdmParams {
    comfort_acc_max: 6.0,
    comfort_acc_min: -3.0,
    distance_wanted: 7.0,
};

/// Whether a document is an IDM golden file (`tools/record_idm.py`).
pub fn recognises_idm(doc: &Value) -> bool {
    doc.get("kind").and_then(Value::as_str) == Some("idm")
        && doc.get("scenes").is_some_and(Value::is_array)
}

/// Replays an IDM golden file: the recorded parameters are [`IDM`]'s, and in every scene
/// on the intersection's road each vehicle has the reference's vehicle ahead on its lane
/// and, for traffic, its IDM acceleration and desired gap, bit for bit.
pub fn replay_idm(doc: &Value) -> crate::Result<rl_core::golden::Replay<Value>> {
    let bad = |m: String| Error::Golden(m);
    if !recognises_idm(doc) || doc.get("env_id").and_then(Value::as_str) != Some("intersection-v0")
    {
        return Err(bad(
            "not an intersection IDM file: needs `kind` \"idm\", `env_id` \"intersection-v0\" and `scenes`".into(),
        ));
    }
    let mut cmp = Comparer::new();
    let mut emitted = doc.clone();
    let params = &doc["params"];
    for (key, ours) in [
        ("comfort_acc_max", IDM.comfort_acc_max),
        ("comfort_acc_min", IDM.comfort_acc_min),
        ("distance_wanted", IDM.distance_wanted),
    ] {
        cmp.check(
            params[key].as_f64() == Some(ours),
            || "params".to_string(),
            || key.to_string(),
            &params[key],
            json!(ours),
        );
    }
    let mut network = road()?;
    network.set_idm_params(IDM);
    for (k, scene) in doc["scenes"].as_array().into_iter().flatten().enumerate() {
        let at = format!("scene {k}");
        let vehicles = scene["vehicles"]
            .as_array()
            .ok_or_else(|| bad(format!("{at}: `vehicles` is not a list")))?
            .iter()
            .enumerate()
            .map(|(i, v)| vehicle_from_json(&network, v, &format!("{at}, vehicle {i}")))
            .collect::<crate::Result<Vec<_>>>()?;
        let world = World::new(network.clone(), vehicles, Vec::new(), false);
        let rows = scene["idm"]
            .as_array()
            .filter(|r| r.len() == world.vehicles.len())
            .ok_or_else(|| bad(format!("{at}: `idm` has a row per vehicle")))?;
        for (i, (row, v)) in rows.iter().zip(&world.vehicles).enumerate() {
            let place = format!("{at}, vehicle {i}");
            let front = match world.neighbour_vehicles(i, v.lane_index).0 {
                Some(Entity::Vehicle(f)) => Some(f),
                _ => None,
            };
            let got_front = json!(front);
            cmp.check(
                row["front"] == got_front,
                || place.clone(),
                || "front".to_string(),
                &row["front"],
                &got_front,
            );
            let out = &mut emitted["scenes"][k]["idm"][i];
            out["front"] = got_front;
            if v.kind != VehicleKind::Idm {
                continue;
            }
            let ahead = front.map(|f| &world.vehicles[f]);
            let acc = acceleration(&world.network, v.delta, Some(v), ahead);
            let mut exact = |key: &str, got: f64| {
                cmp.check(
                    row[key].as_f64() == Some(got),
                    || place.clone(),
                    || key.to_string(),
                    &row[key],
                    json!(got),
                );
            };
            exact("acceleration", acc);
            out["acceleration"] = json!(acc);
            if let Some(f) = ahead {
                let gap = desired_gap(&world.network, v, f);
                exact("desired_gap", gap);
                out["desired_gap"] = json!(gap);
            }
        }
    }
    Ok(cmp.finish(emitted))
}

/// intersection-v0's own config keys and their defaults (`IntersectionEnv.default_config`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IntersectionKeys {
    /// Episode duration before truncation \[s\] (default 13).
    pub duration: f64,
    /// Where the controlled vehicles go, a node of the road (default `"o1"`, the west
    /// exit, a left turn for the first); `null` draws one of `o1`, `o2`, `o3` for each.
    pub destination: Option<String>,
    /// Controlled vehicles (default 1): the first takes the actions and is observed; the
    /// others keep their speeds. Entries by number modulo 4: south, west, north, east.
    #[serde(deserialize_with = "crate::config::read::whole")]
    pub controlled_vehicles: usize,
    /// Traffic placed before the warm-up, of which one less is tried (default 10).
    #[serde(deserialize_with = "crate::config::read::whole")]
    pub initial_vehicle_count: usize,
    /// Probability that a vehicle enters after each step (default 0.6).
    pub spawn_probability: f64,
    /// Reward weight of a collision (default -5).
    pub collision_reward: f64,
    /// Reward weight of the speed mapped from `reward_speed_range`, clipped (default 1).
    pub high_speed_reward: f64,
    /// The reward of a step on which the vehicle has arrived (default 1).
    pub arrived_reward: f64,
    /// Speeds mapped to 0 and 1 by the speed term \[m/s\] (default [7, 9]).
    pub reward_speed_range: [f64; 2],
    /// Map each vehicle's reward from `[collision_reward, arrived_reward]` to [0, 1]
    /// (default false).
    pub normalize_reward: bool,
    /// End the episode when the first controlled vehicle leaves the road (default false).
    pub offroad_terminal: bool,
}

impl Default for IntersectionKeys {
    fn default() -> Self {
        IntersectionKeys {
            duration: 13.0,
            destination: Some("o1".into()),
            controlled_vehicles: 1,
            initial_vehicle_count: 10,
            spawn_probability: 0.6,
            collision_reward: -5.0,
            high_speed_reward: 1.0,
            arrived_reward: 1.0,
            reward_speed_range: [7.0, 9.0],
            normalize_reward: false,
            offroad_terminal: false,
        }
    }
}

/// The most vehicles an intersection config may have on its road at once: the initial
/// traffic, the challenger, the controlled vehicles and one spawn per policy step of the
/// longest episode. A config whose worst case is larger is refused, never capped.
pub const MAX_VEHICLES: usize = 256;
/// The most controlled vehicles, as on the highway.
pub const MAX_CONTROLLED: usize = crate::config::limits::MAX_CONTROLLED_VEHICLES;

impl IntersectionKeys {
    /// The most vehicles alive in an episode: the initial traffic (one less than
    /// `initial_vehicle_count`), the challenger, the controlled vehicles, and a spawn
    /// after each of the `ceil(duration * policy_frequency)` steps.
    pub fn worst_case_vehicles(&self, policy_frequency: u32) -> f64 {
        let steps = (self.duration * f64::from(policy_frequency))
            .ceil()
            .max(0.0);
        self.initial_vehicle_count.saturating_sub(1) as f64
            + 1.0
            + self.controlled_vehicles as f64
            + steps
    }
}

impl ScenarioKeys for IntersectionKeys {
    fn validate(&self) -> crate::Result<()> {
        for (key, value) in [
            ("collision_reward", self.collision_reward),
            ("high_speed_reward", self.high_speed_reward),
            ("arrived_reward", self.arrived_reward),
            ("reward_speed_range", self.reward_speed_range[0]),
            ("reward_speed_range", self.reward_speed_range[1]),
        ] {
            finite(key, value)?;
        }
        let [low, high] = self.reward_speed_range;
        ensure(
            low < high,
            "reward_speed_range",
            "must be [low, high] with low < high",
        )?;
        ensure(
            self.duration.is_finite() && self.duration > 0.0,
            "duration",
            "must be a positive number of seconds",
        )?;
        ensure(
            (0.0..=1.0).contains(&self.spawn_probability),
            "spawn_probability",
            "must be a probability, 0 to 1",
        )?;
        ensure(
            (1..=MAX_CONTROLLED).contains(&self.controlled_vehicles),
            "controlled_vehicles",
            format!("allowed: 1 to {MAX_CONTROLLED}"),
        )?;
        if let Some(d) = &self.destination {
            let net = road()?;
            ensure(
                net.node(d).is_some(),
                "destination",
                format!(
                    "`{d}` is no node of the intersection; allowed: null or one of {}",
                    net.node_names().join(", ")
                ),
            )?;
        }
        Ok(())
    }

    fn max_vehicles(&self, common: &CommonKeys) -> usize {
        self.worst_case_vehicles(common.policy_frequency) as usize
    }

    fn controlled_vehicles(&self) -> Option<usize> {
        Some(self.controlled_vehicles)
    }

    fn reward_weight(&self, name: &str) -> f64 {
        crate::config::scenario::reward_weights!(
            self,
            name,
            f64: [
                duration, spawn_probability, collision_reward, high_speed_reward,
                arrived_reward
            ],
            whole: [controlled_vehicles, initial_vehicle_count],
            optional: []
        )
    }

    /// Refuses keys whose episodes could grow beyond [`MAX_VEHICLES`] vehicles.
    fn validate_with(&self, common: &CommonKeys) -> crate::Result<()> {
        let worst = self.worst_case_vehicles(common.policy_frequency);
        let initial = self.initial_vehicle_count.saturating_sub(1) as f64;
        ensure(
            worst <= MAX_VEHICLES as f64,
            "duration",
            format!(
                "initial_vehicle_count - 1 ({initial}) + the challenger + controlled_vehicles \
                 ({}) + a spawn per step (ceil(duration x policy_frequency) = {}) = {worst} \
                 vehicles at most; the limit is {MAX_VEHICLES}",
                self.controlled_vehicles,
                worst - initial - 1.0 - self.controlled_vehicles as f64,
            ),
        )
    }
}

/// The intersection ids: `intersection-v0`, `intersection-v2` (which searches connected
/// lanes for neighbours), and the multi-agent ones, whose two controlled vehicles each
/// take an action and observe (`-v1` and `-v2` are the same env as `-v0` and its
/// connected-lane twin; highway-env wraps them so that `step` returns each one's reward
/// and end).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Intersection {
    /// `intersection-v0`.
    V0,
    /// `intersection-v2` (`ConnectedLaneIntersectionEnv`).
    V2,
    /// `intersection-multi-agent-v0` (`MultiAgentIntersectionEnv`).
    MultiAgentV0,
    /// `intersection-multi-agent-v1` (`MultiAgentIntersectionEnv` in `MultiAgentWrapper`).
    MultiAgentV1,
    /// `intersection-multi-agent-v2` (`ConnectedLaneMultiAgentIntersectionEnv` in
    /// `MultiAgentWrapper`).
    MultiAgentV2,
}

impl Intersection {
    /// Every intersection id's.
    pub const ALL: [Intersection; 5] = [
        Intersection::V0,
        Intersection::V2,
        Intersection::MultiAgentV0,
        Intersection::MultiAgentV1,
        Intersection::MultiAgentV2,
    ];

    /// The env id.
    pub fn id(&self) -> &'static str {
        match self {
            Intersection::V0 => "intersection-v0",
            Intersection::V2 => "intersection-v2",
            Intersection::MultiAgentV0 => "intersection-multi-agent-v0",
            Intersection::MultiAgentV1 => "intersection-multi-agent-v1",
            Intersection::MultiAgentV2 => "intersection-multi-agent-v2",
        }
    }

    /// The intersection of an id.
    pub fn of_id(id: &str) -> Option<Intersection> {
        Self::ALL.into_iter().find(|i| i.id() == id)
    }

    /// Whether its default config controls several vehicles, each with its action and
    /// observation.
    pub fn is_multi_agent(&self) -> bool {
        matches!(
            self,
            Intersection::MultiAgentV0 | Intersection::MultiAgentV1 | Intersection::MultiAgentV2
        )
    }

    /// Whether it searches connected lanes for neighbours.
    fn connected_lanes(&self) -> bool {
        matches!(self, Intersection::V2 | Intersection::MultiAgentV2)
    }

    /// The id's default configuration: the base env's keys with the intersection's
    /// observation (15 vehicles' absolute Kinematics with headings, ranges of 100 m and
    /// 20 m/s), speed-only actions (0, 4.5, 9 m/s), and a 600 x 600 view; the multi-agent
    /// ids wrap the observation and the action in MultiAgentObservation and
    /// MultiAgentAction and control two vehicles.
    pub fn default_config(&self) -> ScenarioConfig<IntersectionKeys> {
        let defaults = ScenarioConfig::<IntersectionKeys>::default();
        let features = vec![
            Feature::Presence,
            Feature::X,
            Feature::Y,
            Feature::Vx,
            Feature::Vy,
            Feature::CosH,
            Feature::SinH,
        ];
        let kinematics = ObservationConfig::Kinematics(KinematicsConfig {
            vehicles_count: 15,
            features,
            features_range: Some(vec![
                (Feature::X, [-100.0, 100.0]),
                (Feature::Y, [-100.0, 100.0]),
                (Feature::Vx, [-20.0, 20.0]),
                (Feature::Vy, [-20.0, 20.0]),
            ]),
            absolute: true,
            observe_intentions: false,
            flatten: Some(false),
            ..KinematicsConfig::default()
        });
        let multi = self.is_multi_agent();
        ScenarioConfig {
            observation: if multi {
                ObservationConfig::MultiAgentObservation(MultiAgentConfig {
                    observation_config: Box::new(kinematics),
                })
            } else {
                kinematics
            },
            action: ActionConfig {
                longitudinal: true,
                lateral: false,
                target_speeds: vec![0.0, 4.5, 9.0],
                multi_agent: multi,
            },
            common: CommonKeys {
                screen_width: 600,
                screen_height: 600,
                centering_position: [0.5, 0.6],
                scaling: 5.5 * 1.3,
                neighbour_vehicles_connected_lanes: self.connected_lanes(),
                ..defaults.common
            },
            keys: IntersectionKeys {
                controlled_vehicles: if multi { 2 } else { 1 },
                ..defaults.keys
            },
        }
    }
}

/// The intersection's road with its IDM parameters and no vehicles.
pub fn empty_world(config: &ScenarioConfig<IntersectionKeys>) -> World {
    // The road is the same for every config and episode: built once, copied at each reset.
    static ROAD: std::sync::OnceLock<RoadNetwork> = std::sync::OnceLock::new();
    let network = ROAD.get_or_init(|| {
        let mut network = road().expect("the intersection's road is well formed");
        network.set_idm_params(IDM);
        network
    });
    World::new(
        network.clone(),
        Vec::new(),
        Vec::new(),
        config.common.neighbour_vehicles_connected_lanes,
    )
}

fn node(world: &World, name: &str) -> NodeId {
    world
        .network
        .node(name)
        .expect("a node of the intersection's road")
}

/// The entry lane of corner `k` (`("o{k}", "ir{k}", 0)`).
fn entry(world: &World, k: usize) -> LaneId {
    LaneId {
        from: node(world, &format!("o{k}")),
        to: node(world, &format!("ir{k}")),
        id: 0,
    }
}

/// How a vehicle enters (`_spawn_vehicle`'s arguments).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spawn {
    /// Along the entry lane \[m\], before the 5 m and the deviation are added.
    pub longitudinal: f64,
    /// Standard deviation of the position \[m\].
    pub position_deviation: f64,
    /// Standard deviation of the speed around 8 m/s \[m/s\].
    pub speed_deviation: f64,
    /// The probability that a vehicle comes at all.
    pub probability: f64,
    /// Go straight across rather than to the second drawn corner.
    pub go_straight: bool,
}

impl Spawn {
    /// `_spawn_vehicle`'s defaults at `longitudinal`, with `probability`.
    pub fn at(longitudinal: f64, probability: f64) -> Self {
        Spawn {
            longitudinal,
            position_deviation: 1.0,
            speed_deviation: 1.0,
            probability,
            go_straight: false,
        }
    }
}

/// A vehicle enters (`_spawn_vehicle`): with the probability, on a drawn entry, routed to
/// another drawn corner's exit, at a drawn position and speed, and with a drawn IDM
/// exponent; unless it would be within 15 m of a vehicle, where nothing enters (its
/// exponent is then not drawn). Whether one entered.
pub fn spawn_vehicle(world: &mut World, draws: &mut impl Draws, spawn: Spawn) -> bool {
    if draws.uniform(0.0, 1.0) > spawn.probability {
        return false;
    }
    let route = draws.choice_distinct(4, 2);
    let (from, to) = (
        route[0],
        if spawn.go_straight {
            (route[0] + 2) % 4
        } else {
            route[1]
        },
    );
    let longitudinal = spawn.longitudinal + 5.0 + draws.normal(0.0, 1.0) * spawn.position_deviation;
    let speed = 8.0 + draws.normal(0.0, 1.0) * spawn.speed_deviation;
    let vehicle = idm_on_lane(&world.network, entry(world, from), longitudinal, speed);
    let p = vehicle.position;
    if world.vehicles.iter().any(|v| {
        let d = [v.position[0] - p[0], v.position[1] - p[1]];
        (d[0] * d[0] + d[1] * d[1]).sqrt() < 15.0
    }) {
        return false;
    }
    world.vehicles.push(vehicle);
    let i = world.vehicles.len() - 1;
    let exit = node(world, &format!("o{to}"));
    world.plan_route_to(i, exit);
    world.vehicles[i].delta = draws.uniform(DELTA_RANGE[0], DELTA_RANGE[1]);
    true
}

/// `np.linspace(0, 80, n)[t]`.
fn linspace_80(n: usize, t: usize) -> f64 {
    let step = 80.0 / (n - 1) as f64;
    t as f64 * step
}

/// A new scene (`_make_vehicles`): traffic tried along the entries, three simulated
/// seconds of warm-up on the regulated road, the challenger going straight, then the
/// controlled vehicles, each on its entry 60 m in (plus five times a normal deviate
/// around 1), routed to the destination, with the traffic within 20 m of it removed. The
/// world, its regulation (which counted the warm-up's frames) and the controlled
/// vehicles' places among its vehicles.
pub fn make_vehicles(
    config: &ScenarioConfig<IntersectionKeys>,
    draws: &mut impl Draws,
) -> (World, Regulation, Vec<usize>) {
    let mut world = empty_world(config);
    let mut regulation = Regulation::new(config.common.simulation_frequency)
        .expect("a config is checked to regulate at its simulation frequency");
    let n = config.keys.initial_vehicle_count;
    for t in 0..n.saturating_sub(1) {
        spawn_vehicle(&mut world, draws, Spawn::at(linspace_80(n, t), 0.6));
    }
    let frequency = config.common.simulation_frequency;
    let dt = 1.0 / f64::from(frequency);
    for _ in 0..3 * frequency {
        world.act();
        regulation.frame(&mut world);
        world.step(dt);
    }
    spawn_vehicle(
        &mut world,
        draws,
        Spawn {
            longitudinal: 60.0,
            position_deviation: 0.1,
            speed_deviation: 0.0,
            probability: 1.0,
            go_straight: true,
        },
    );
    let mut controlled: Vec<usize> = Vec::new();
    for ego_id in 0..config.keys.controlled_vehicles {
        let lane_index = entry(&world, ego_id % 4);
        let destination = match &config.keys.destination {
            Some(d) if !d.is_empty() => d.clone(),
            _ => format!("o{}", draws.integers(1, 4)),
        };
        let lane = world.network.lane_at(lane_index);
        let position = lane.position(60.0 + 5.0 * draws.normal(1.0, 1.0), 0.0);
        let (speed, heading) = (lane.sides.speed_limit, lane.heading_at(60.0));
        let ego = Vehicle::new_mdp(
            &world.network,
            position,
            heading,
            speed,
            &config.action.target_speeds,
        );
        world.vehicles.push(ego);
        let i = world.vehicles.len() - 1;
        let to = node(&world, &destination);
        world.plan_route_to(i, to);
        let v = &mut world.vehicles[i];
        v.speed_index = v.speed_to_index(speed);
        v.target_speed = v.target_speeds[v.speed_index];
        controlled.push(i);
        // Prevent early collisions.
        let p = world.vehicles[i].position;
        retain_vehicles(&mut world, &mut controlled, |w, k| {
            let d = [
                w.vehicles[k].position[0] - p[0],
                w.vehicles[k].position[1] - p[1],
            ];
            (d[0] * d[0] + d[1] * d[1]).sqrt() >= 20.0
        });
    }
    (world, regulation, controlled)
}

/// Keeps the controlled vehicles and the others that `keep` keeps, in order, and brings
/// the controlled vehicles' places up to date.
fn retain_vehicles(
    world: &mut World,
    controlled: &mut [usize],
    mut keep: impl FnMut(&World, usize) -> bool,
) {
    let n = world.vehicles.len();
    let Some(first) = (0..n).find(|&k| !controlled.contains(&k) && !keep(world, k)) else {
        return;
    };
    let mut kept: Vec<bool> = (0..n)
        .map(|k| k < first || (k > first && (controlled.contains(&k) || keep(world, k))))
        .collect();
    kept[first] = false;
    let mut place = vec![0; n];
    let mut next = 0;
    for k in 0..n {
        place[k] = next;
        next += usize::from(kept[k]);
    }
    for c in controlled.iter_mut() {
        *c = place[*c];
    }
    let mut k = 0;
    world.vehicles.retain(|_| {
        k += 1;
        kept[k - 1]
    });
}

/// The vehicle's lane is an exit (from an `il` node to an `o` node) and it is at least
/// `distance` along it.
fn along_exit(world: &World, i: usize, distance: impl Fn(&Lane) -> f64) -> bool {
    let v = &world.vehicles[i];
    let net = &world.network;
    let (from, to) = (net.name(v.lane_index.from), net.name(v.lane_index.to));
    if !(from.contains("il") && to.contains('o')) {
        return false;
    }
    let lane = net.lane_at(v.lane_index);
    lane.local_coordinates(v.position).0 >= distance(lane)
}

/// Whether vehicle `i` has arrived: 25 m along an exit (`has_arrived`).
pub fn has_arrived(world: &World, i: usize) -> bool {
    along_exit(world, i, |_| 25.0)
}

/// Traffic leaves (`_clear_vehicles`): every vehicle but the controlled ones that is
/// within four lengths of an exit's end, or has no route.
pub fn clear_vehicles(world: &mut World, controlled: &mut [usize]) {
    retain_vehicles(world, controlled, |w, k| {
        let leaving = along_exit(w, k, |lane| lane.length() - 4.0 * LENGTH);
        !(leaving || w.vehicles[k].route.is_none())
    });
}

/// One vehicle's reward terms (`_agent_rewards`): crashed, its speed mapped from
/// `reward_speed_range` and clipped, arrived, on the road.
pub fn agent_rewards(
    config: &ScenarioConfig<IntersectionKeys>,
    world: &World,
    i: usize,
) -> Rewards {
    let v = &world.vehicles[i];
    let scaled = lmap(v.speed, config.keys.reward_speed_range, [0.0, 1.0]);
    vec![
        ("collision_reward", f64::from(u8::from(v.crashed))),
        ("high_speed_reward", clip(scaled, 0.0, 1.0)),
        ("arrived_reward", f64::from(u8::from(has_arrived(world, i)))),
        (
            "on_road_reward",
            f64::from(u8::from(v.on_road(&world.network))),
        ),
    ]
}

/// One vehicle's reward (`_agent_reward`): the weighted terms, or `arrived_reward` once
/// it has arrived; times on-road; mapped from `[collision_reward, arrived_reward]` to
/// [0, 1] with `normalize_reward`.
pub fn agent_reward(config: &ScenarioConfig<IntersectionKeys>, rewards: &Rewards) -> f64 {
    let k = &config.keys;
    let term = |name| super::env::term(rewards, name);
    let mut reward = super::env::weighted_sum(config, rewards);
    if term("arrived_reward") != 0.0 {
        reward = k.arrived_reward;
    }
    reward *= term("on_road_reward");
    if k.normalize_reward {
        reward = lmap(reward, [k.collision_reward, k.arrived_reward], [0.0, 1.0]);
    }
    reward
}

/// The terms averaged over the controlled vehicles (`_rewards`).
pub fn mean_rewards(per_agent: &[Rewards]) -> Rewards {
    let n = per_agent.len() as f64;
    per_agent[0]
        .iter()
        .enumerate()
        .map(|(k, &(name, _))| (name, per_agent.iter().map(|r| r[k].1).sum::<f64>() / n))
        .collect()
}

/// Whether the episode ends (`_is_terminated`): a controlled vehicle crashed, all have
/// arrived, or with `offroad_terminal` the first left the road.
pub fn terminated(
    config: &ScenarioConfig<IntersectionKeys>,
    world: &World,
    controlled: &[usize],
) -> bool {
    controlled.iter().any(|&i| world.vehicles[i].crashed)
        || controlled.iter().all(|&i| has_arrived(world, i))
        || (config.keys.offroad_terminal && !world.vehicles[controlled[0]].on_road(&world.network))
}

/// Whether one controlled vehicle is done (`_agent_is_terminal`): crashed or arrived.
pub fn agent_terminal(world: &World, i: usize) -> bool {
    world.vehicles[i].crashed || has_arrived(world, i)
}
