//! The environment: scene creation, the frame loop, rewards and episode ends
//! (`envs/highway_env.py`, `envs/common/abstract.py`, `envs/common/action.py`), for one
//! controlled vehicle or several (`MultiAgentAction`, `MultiAgentObservation`).

use rl_core::rand::RngExt;
use rl_core::{BoxSpace, Discrete, Env, Rng, Step, rng_from_seed};

use crate::behavior::DELTA_RANGE;
use crate::config::{ActionConfig, HighwayConfig, ObservationConfig};
use crate::error::{Error, Result};
use crate::observation::{self, FrameStack};
use crate::render::{self, Frame, Pictured, View};
use crate::road::{LaneIndex, RoadNetwork};
use crate::traffic::Road;
use crate::vehicle::{MetaAction, Vehicle, VehicleKind};

/// Speed of the ego at reset \[m/s\] (`HighwayEnv._create_vehicles`).
pub const EGO_INITIAL_SPEED: f64 = 25.0;
pub use crate::vehicle::{SPAWN_GAP, SPAWN_JITTER, SPAWN_LANE_DECAY, TRAFFIC_SPEED_FRACTIONS};

/// The reward terms of the last step (`HighwayEnv._rewards`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RewardComponents {
    /// 1 when the ego has crashed.
    pub collision_reward: f64,
    /// Target lane id over `lanes_count - 1`: 1 on the rightmost lane.
    pub right_lane_reward: f64,
    /// Forward speed mapped from `reward_speed_range` to [0, 1], clipped.
    pub high_speed_reward: f64,
    /// 1 when the ego is on its lane.
    pub on_road_reward: f64,
}

/// What the reference returns in `info`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Info {
    /// Ego speed \[m/s\].
    pub speed: f64,
    /// Ego crashed.
    pub crashed: bool,
    /// The action of the step (`None` after a reset).
    pub action: Option<usize>,
    /// The reward terms.
    pub rewards: RewardComponents,
}

/// What [`HighwayEnv::simulate_action`] reports about a look-ahead.
#[derive(Debug, Clone)]
pub struct Rollout {
    /// The environment at the end of the look-ahead.
    pub env: HighwayEnv,
    /// Policy steps simulated.
    pub steps: usize,
    /// The ego crashed during the look-ahead.
    pub crashed: bool,
    /// Sum of the rewards.
    pub total_reward: f64,
}

/// highway-v0 / highway-fast-v0.
///
/// With `controlled_vehicles` above 1 the reward, the episode's end and `info` are the
/// first controlled vehicle's, as in highway-env; [`HighwayEnv::agents_rewards`] and
/// [`HighwayEnv::agents_terminated`] give each one's (this project's addition).
#[derive(Debug, Clone)]
pub struct HighwayEnv {
    config: HighwayConfig,
    road: Road,
    /// Every controlled vehicle's place in `road.vehicles`, in their order: the first is
    /// the ego.
    controlled: Vec<usize>,
    /// The observation as observed: a MultiAgentObservation as the tuple of each
    /// controlled vehicle's.
    observed: ObservationConfig,
    rng: Rng,
    time: f64,
    steps: u64,
    observation_space: BoxSpace<Vec<f32>>,
    action_space: Discrete,
    actions: Vec<MetaAction>,
    info: Info,
    /// Each controlled vehicle's action of the last step with a `MultiAgentAction`
    /// (empty otherwise and after a reset).
    agents_actions: Vec<usize>,
    /// Each observation part's GrayscaleObservation pictures (empty for other types).
    frames: Vec<FrameStack>,
}

impl HighwayEnv {
    /// A new environment with a scene drawn from seed 0 (call `reset` to choose the seed).
    pub fn new(config: HighwayConfig) -> Result<Self> {
        config.validate()?;
        let mut rng = rng_from_seed(0);
        let (road, controlled) = create_road(&config, &mut rng);
        Ok(Self::assemble(config, road, controlled, rng))
    }

    /// An environment starting from a given scene (for example a reference scene loaded
    /// with [`crate::scene::vehicles_from_json`]). The controlled vehicles are the scene's
    /// `MDPVehicle`s, in its order (the first is the ego); there must be
    /// `controlled_vehicles` of them.
    pub fn from_scene(config: HighwayConfig, vehicles: Vec<Vehicle>) -> Result<Self> {
        config.validate()?;
        let controlled: Vec<usize> = (vehicles.iter().enumerate())
            .filter(|(_, v)| v.kind == VehicleKind::Mdp)
            .map(|(i, _)| i)
            .collect();
        if controlled.is_empty() {
            return Err(Error::Scene("the scene has no MDPVehicle (ego)".into()));
        }
        if controlled.len() != config.controlled_vehicles {
            return Err(Error::Scene(format!(
                "the scene has {} MDPVehicles and the config controls {} \
                 (controlled_vehicles): each controlled vehicle is one MDPVehicle",
                controlled.len(),
                config.controlled_vehicles
            )));
        }
        for &i in &controlled {
            let ts = &vehicles[i].target_speeds;
            if ts.len() < 2
                || !ts.windows(2).all(|w| w[0] < w[1])
                || vehicles[i].speed_index >= ts.len()
            {
                return Err(Error::Scene(format!(
                    "vehicle {i} (controlled) needs at least two increasing target_speeds and a speed_index among them"
                )));
            }
        }
        for (i, v) in vehicles.iter().enumerate() {
            if v.lane_index.0 >= config.lanes_count || v.target_lane_index.0 >= config.lanes_count {
                return Err(Error::Scene(format!(
                    "vehicle {i} is on a lane beyond lanes_count = {}",
                    config.lanes_count
                )));
            }
        }
        let road = Road::new(RoadNetwork::highway(config.lanes_count), vehicles);
        Ok(Self::assemble(config, road, controlled, rng_from_seed(0)))
    }

    fn assemble(config: HighwayConfig, road: Road, controlled: Vec<usize>, rng: Rng) -> Self {
        let observation_space = observation::space(&config);
        let actions = action_table(&config.action);
        let action_space = Discrete::new(actions.len());
        let mut env = HighwayEnv {
            observed: config.observation.for_agents(config.controlled_vehicles),
            config,
            road,
            controlled,
            rng,
            time: 0.0,
            steps: 0,
            observation_space,
            action_space,
            actions,
            info: Info::default(),
            agents_actions: Vec::new(),
            frames: Vec::new(),
        };
        env.frames = FrameStack::for_parts(&env.observed);
        env.info = env.make_info(None);
        env
    }

    /// Update the configuration with a highway-env config dict (`env.configure(dict)`).
    /// The spaces change at once; the scene, its lanes and vehicles, at the next reset.
    pub fn configure(&mut self, value: &serde_json::Value) -> Result<()> {
        let config = self.config.clone().updated(value)?;
        self.observation_space = observation::space(&config);
        self.actions = action_table(&config.action);
        self.action_space = Discrete::new(self.actions.len());
        self.observed = config.observation.for_agents(config.controlled_vehicles);
        self.config = config;
        self.frames = FrameStack::for_parts(&self.observed);
        Ok(())
    }

    /// The configuration.
    pub fn config(&self) -> &HighwayConfig {
        &self.config
    }
    /// The road and its vehicles.
    pub fn road(&self) -> &Road {
        &self.road
    }
    /// The road, mutably (call [`Road::reindex`] after moving vehicles).
    pub fn road_mut(&mut self) -> &mut Road {
        &mut self.road
    }
    /// The index of the ego in `road().vehicles`.
    pub fn ego_index(&self) -> usize {
        self.controlled[0]
    }
    /// The ego vehicle.
    pub fn ego(&self) -> &Vehicle {
        &self.road.vehicles[self.ego_index()]
    }
    /// The controlled vehicles' places in `road().vehicles`, the ego first.
    pub fn controlled(&self) -> &[usize] {
        &self.controlled
    }
    /// Whether each controlled vehicle takes its own action (`MultiAgentAction`).
    pub fn multi_agent(&self) -> bool {
        self.config.action.multi_agent
    }
    /// How many actions a step takes ([`HighwayEnv::step_agents`]): one per controlled
    /// vehicle with a `MultiAgentAction`, else one.
    pub fn agent_count(&self) -> usize {
        if self.multi_agent() {
            self.controlled.len()
        } else {
            1
        }
    }
    /// Each controlled vehicle's action of the last step, with a `MultiAgentAction`
    /// (empty otherwise, and after a reset).
    pub fn agents_actions(&self) -> &[usize] {
        &self.agents_actions
    }
    /// Simulated time since the reset \[s\].
    pub fn time(&self) -> f64 {
        self.time
    }
    /// The info of the last step or reset.
    pub fn info(&self) -> &Info {
        &self.info
    }
    /// The meta-action of an action index.
    pub fn meta_action(&self, action: usize) -> Option<MetaAction> {
        self.actions.get(action).copied()
    }
    /// The action index of a meta-action, if the action space has it.
    pub fn action_index(&self, action: MetaAction) -> Option<usize> {
        self.actions.iter().position(|&a| a == action)
    }

    /// The actions that change something now (`DiscreteMetaAction.get_available_actions`):
    /// IDLE, lane changes to existing reachable lanes, FASTER below the top speed index,
    /// SLOWER above the lowest; in the reference's order.
    pub fn get_available_actions(&self) -> Vec<usize> {
        self.available_actions_at(self.ego_index())
    }

    /// [`HighwayEnv::get_available_actions`] for controlled vehicle `agent` (in the order
    /// of [`HighwayEnv::controlled`]); `None` past the last.
    pub fn available_actions_of(&self, agent: usize) -> Option<Vec<usize>> {
        let &i = self.controlled.get(agent)?;
        Some(self.available_actions_at(i))
    }

    fn available_actions_at(&self, vehicle: usize) -> Vec<usize> {
        let v = &self.road.vehicles[vehicle];
        let net = &self.road.network;
        let mut out = Vec::new();
        let idx = |a| self.action_index(a);
        out.extend(idx(MetaAction::Idle));
        for lane in net.side_lanes(v.lane_index) {
            let reachable = net.lane(lane).is_reachable_from(v.position);
            if lane.0 < v.lane_index.0 && reachable {
                out.extend(idx(MetaAction::LaneLeft));
            }
            if lane.0 > v.lane_index.0 && reachable {
                out.extend(idx(MetaAction::LaneRight));
            }
        }
        if v.speed_index + 1 < v.target_speeds.len() {
            out.extend(idx(MetaAction::Faster));
        }
        if v.speed_index > 0 {
            out.extend(idx(MetaAction::Slower));
        }
        out
    }

    /// The observation of the current state (a tuple's parts' one after the other): the
    /// ego's, or with a MultiAgentObservation each controlled vehicle's in turn.
    pub fn observe(&mut self) -> Vec<f32> {
        let HighwayEnv {
            config,
            road,
            controlled,
            observed,
            rng,
            frames,
            ..
        } = self;
        observation::observe_parts(observed, frames, |k, leaf, stack| {
            let observer = config.observation.observer(k, controlled);
            observe_leaf(leaf, config, road, observer, rng, stack)
        })
    }

    /// How an observation splits into its parts' arrays (a MultiAgentObservation into
    /// each controlled vehicle's).
    pub fn observation_layout(&self) -> observation::Layout {
        observation::Layout::of(&self.observed, &|part| {
            observation::space_of(&self.config, part)
        })
    }

    /// The window of this env's `rgb_array` frames.
    pub fn view(&self) -> View {
        let c = &self.config;
        View {
            width: c.screen_width,
            height: c.screen_height,
            scaling: c.scaling,
            centering_position: c.centering_position,
        }
    }

    /// The reward terms of the current state.
    pub fn rewards(&self) -> RewardComponents {
        self.rewards_of(self.ego_index())
    }

    /// The reward terms of vehicle `vehicle` (a place in `road().vehicles`), as
    /// `HighwayEnv._rewards` computes them for the ego.
    fn rewards_of(&self, vehicle: usize) -> RewardComponents {
        let v = &self.road.vehicles[vehicle];
        let c = &self.config;
        let lanes = self.road.network.lanes_count();
        let forward_speed = v.speed * v.heading.cos();
        let scaled = observation::lmap(forward_speed, c.reward_speed_range, [0.0, 1.0]);
        RewardComponents {
            collision_reward: if v.crashed { 1.0 } else { 0.0 },
            right_lane_reward: v.target_lane_index.0 as f64
                / (lanes.saturating_sub(1).max(1)) as f64,
            high_speed_reward: crate::vehicle::clip(scaled, 0.0, 1.0),
            on_road_reward: if v.on_road(&self.road.network) {
                1.0
            } else {
                0.0
            },
        }
    }

    /// The scalar reward of the current state (`HighwayEnv._reward`).
    pub fn reward(&self) -> f64 {
        self.reward_of(self.ego_index())
    }

    /// Each controlled vehicle's reward, in their order: `HighwayEnv._reward` of that
    /// vehicle as if it were the ego (an addition to highway-env, whose reward is the
    /// first vehicle's).
    pub fn agents_rewards(&self) -> Vec<f64> {
        self.controlled.iter().map(|&i| self.reward_of(i)).collect()
    }

    /// Each controlled vehicle's end, in their order: crashed, or off the road when
    /// `offroad_terminal` (the ego's `_is_terminated` of that vehicle; an addition).
    pub fn agents_terminated(&self) -> Vec<bool> {
        self.controlled.iter().map(|&i| self.terminal(i)).collect()
    }

    fn reward_of(&self, vehicle: usize) -> f64 {
        let r = self.rewards_of(vehicle);
        let c = &self.config;
        let mut reward = c.collision_reward * r.collision_reward
            + c.right_lane_reward * r.right_lane_reward
            + c.high_speed_reward * r.high_speed_reward;
        if c.normalize_reward {
            reward = observation::lmap(
                reward,
                [
                    c.collision_reward,
                    c.high_speed_reward + c.right_lane_reward,
                ],
                [0.0, 1.0],
            );
        }
        reward * r.on_road_reward
    }

    fn make_info(&self, action: Option<usize>) -> Info {
        let v = self.ego();
        Info {
            speed: v.speed,
            crashed: v.crashed,
            action,
            rewards: self.rewards(),
        }
    }

    /// Whether the episode reached a terminal state (crash, or off-road when `offroad_terminal`).
    pub fn is_terminated(&self) -> bool {
        self.terminal(self.ego_index())
    }

    fn terminal(&self, vehicle: usize) -> bool {
        let v = &self.road.vehicles[vehicle];
        v.crashed || (self.config.offroad_terminal && !v.on_road(&self.road.network))
    }

    /// Whether the time limit is reached.
    pub fn is_truncated(&self) -> bool {
        self.time >= self.config.duration
    }

    /// Run one policy step of `simulation_frequency / policy_frequency` frames, the
    /// actions applied on the first (`AbstractEnv._simulate`), each to its controlled
    /// vehicle in their order (`MultiAgentAction.act`).
    fn simulate(&mut self, actions: &[MetaAction], on_frame: &mut dyn FnMut(&HighwayEnv)) {
        let frames = self.config.frames_per_action() as u64;
        let dt = 1.0 / self.config.simulation_frequency as f64;
        for _ in 0..frames {
            if self.steps.is_multiple_of(frames) {
                for (k, &action) in actions.iter().enumerate() {
                    self.road.apply_meta_action(self.controlled[k], action);
                }
            }
            self.road.act();
            self.road.step(dt);
            self.steps += 1;
            on_frame(self);
        }
    }

    /// [`Env::step`], calling `on_frame` after every simulation frame (for example to
    /// record a video at the simulation frequency, as the reference's video recorder).
    pub fn step_with_frames(
        &mut self,
        action: usize,
        mut on_frame: impl FnMut(&HighwayEnv),
    ) -> rl_core::Result<Step<Vec<f32>>> {
        if self.multi_agent() {
            return Err(self.bad_action(action.to_string()));
        }
        let meta = self.check_action(action)?;
        self.advance(&[meta], &mut on_frame);
        self.info = self.make_info(Some(action));
        Ok(self.outcome())
    }

    /// One policy step with an action for each controlled vehicle, in their order
    /// (`MultiAgentAction`): [`HighwayEnv::agent_count`] actions. Without a
    /// `MultiAgentAction`, one action, the ego's.
    pub fn step_agents(&mut self, actions: &[usize]) -> rl_core::Result<Step<Vec<f32>>> {
        if !self.multi_agent() {
            return match actions {
                &[action] => self.step(action),
                _ => Err(self.bad_action(format!("{actions:?}"))),
            };
        }
        let metas: Vec<MetaAction> = (actions.len() == self.agent_count())
            .then(|| actions.iter().map(|&a| self.meta_action(a)).collect())
            .flatten()
            .ok_or_else(|| self.bad_action(format!("{actions:?}")))?;
        self.advance(&metas, &mut |_| {});
        self.info = self.make_info(Some(actions[0]));
        self.agents_actions = actions.to_vec();
        Ok(self.outcome())
    }

    fn advance(&mut self, actions: &[MetaAction], on_frame: &mut dyn FnMut(&HighwayEnv)) {
        self.time += 1.0 / self.config.policy_frequency as f64;
        self.agents_actions.clear();
        self.simulate(actions, on_frame);
    }

    fn outcome(&mut self) -> Step<Vec<f32>> {
        Step {
            obs: self.observe(),
            reward: self.reward(),
            terminated: self.is_terminated(),
            truncated: self.is_truncated(),
        }
    }

    /// The action space as highway-env prints it: `Discrete(5)`, or with a
    /// `MultiAgentAction` `Tuple(Discrete(5), Discrete(5))`.
    pub fn action_space_label(&self) -> String {
        let one = self.action_space.to_string();
        if self.multi_agent() {
            format!("Tuple({})", vec![one; self.controlled.len()].join(", "))
        } else {
            one
        }
    }

    fn bad_action(&self, action: String) -> rl_core::Error {
        rl_core::Error::InvalidAction {
            action,
            space: self.action_space_label(),
        }
    }

    /// Look ahead from a copy of the current state: `action` for one policy step,
    /// then IDLE (or the first action when IDLE is not in the space) for the rest
    /// of `policy_steps`, stopping at the end of the episode. The env itself is untouched.
    pub fn simulate_action(&self, action: usize, policy_steps: usize) -> Result<Rollout> {
        let mut env = self.clone();
        let follow_up = self.action_index(MetaAction::Idle).unwrap_or(0);
        let mut rollout_crashed = false;
        let mut total_reward = 0.0;
        let mut steps = 0;
        for k in 0..policy_steps {
            let s = env.step(if k == 0 { action } else { follow_up })?;
            steps += 1;
            total_reward += s.reward;
            rollout_crashed |= env.ego().crashed;
            if s.done() {
                break;
            }
        }
        Ok(Rollout {
            env,
            steps,
            crashed: rollout_crashed,
            total_reward,
        })
    }

    fn check_action(&self, action: usize) -> rl_core::Result<MetaAction> {
        self.meta_action(action)
            .ok_or_else(|| self.bad_action(action.to_string()))
    }
}

/// The action index table of `DiscreteMetaAction`.
pub(crate) fn action_table(action: &ActionConfig) -> Vec<MetaAction> {
    use MetaAction::*;
    match (action.longitudinal, action.lateral) {
        (true, true) => vec![LaneLeft, Idle, LaneRight, Faster, Slower],
        (true, false) => vec![Slower, Idle, Faster],
        _ => vec![LaneLeft, Idle, LaneRight],
    }
}

/// `create_random`'s longitudinal placement: past the furthest vehicle so far (the
/// largest x, `None` on an empty road) by
/// `spacing * (12 + speed) * exp(-5/40 * lanes) * U(0.9, 1.1)`, or three gaps from the start.
///
/// The reference takes the maximum over every vehicle for each new one; the caller keeps
/// it as a running maximum instead, the same number (`f64::max` is associative and
/// commutative), so that creating a scene is linear in the number of vehicles.
fn spawn_x(furthest: Option<f64>, spacing: f64, speed: f64, lanes: usize, rng: &mut Rng) -> f64 {
    let default_spacing = SPAWN_GAP[0] + SPAWN_GAP[1] * speed;
    let offset = spacing * default_spacing * (SPAWN_LANE_DECAY * lanes as f64).exp();
    let mut x0 = furthest.unwrap_or(3.0 * offset);
    x0 += offset * rng.random_range(SPAWN_JITTER[0]..SPAWN_JITTER[1]);
    x0
}

/// `utils.near_split(x, num_bins)`: `x` in `bins` whole parts that differ by at most
/// one, the larger first.
pub(crate) fn near_split(x: usize, bins: usize) -> Vec<usize> {
    let (quotient, remainder) = (x / bins, x % bins);
    (0..bins)
        .map(|k| quotient + usize::from(k < remainder))
        .collect()
}

/// A controlled vehicle at 25 m/s on lane `initial_lane_id` (or a uniformly drawn one),
/// past the furthest vehicle so far, spaced by `ego_spacing` (`create_random`).
fn place_ego(
    config: &HighwayConfig,
    network: &RoadNetwork,
    furthest: Option<f64>,
    rng: &mut Rng,
) -> Vehicle {
    let lanes = config.lanes_count;
    let lane_id = config
        .initial_lane_id
        .unwrap_or_else(|| rng.random_range(0..lanes));
    let lane = network.lane(LaneIndex(lane_id));
    let x0 = spawn_x(furthest, config.ego_spacing, EGO_INITIAL_SPEED, lanes, rng);
    Vehicle::new_mdp(
        network,
        lane.position(x0, 0.0),
        lane.heading_at(x0),
        EGO_INITIAL_SPEED,
        &config.action.target_speeds,
    )
}

/// A traffic vehicle past the furthest so far: a uniformly drawn lane, a uniform speed in
/// [0.7, 0.8] of its speed limit, spaced by `1 / vehicles_density`, a random IDM exponent.
fn place_traffic(
    config: &HighwayConfig,
    network: &RoadNetwork,
    furthest: Option<f64>,
    rng: &mut Rng,
) -> Vehicle {
    let lanes = config.lanes_count;
    let lane = network.lane(LaneIndex(rng.random_range(0..lanes)));
    let speed = rng.random_range(
        TRAFFIC_SPEED_FRACTIONS[0] * lane.speed_limit
            ..TRAFFIC_SPEED_FRACTIONS[1] * lane.speed_limit,
    );
    let x0 = spawn_x(furthest, 1.0 / config.vehicles_density, speed, lanes, rng);
    let mut v = Vehicle::new_idm(network, lane.position(x0, 0.0), lane.heading_at(x0), speed);
    v.delta = rng.random_range(DELTA_RANGE[0]..DELTA_RANGE[1]);
    v.check_collisions = config.traffic_check_collisions;
    v
}

/// A new scene (`HighwayEnv._create_road` and `_create_vehicles`): `vehicles_count` split
/// among the controlled vehicles as `near_split` does; each controlled vehicle, then its
/// share of the traffic, each placed past the furthest so far. The places of the
/// controlled vehicles come with the road.
fn create_road(config: &HighwayConfig, rng: &mut Rng) -> (Road, Vec<usize>) {
    let network = RoadNetwork::highway(config.lanes_count);
    let mut vehicles: Vec<Vehicle> =
        Vec::with_capacity(config.vehicles_count + config.controlled_vehicles);
    let mut controlled = Vec::with_capacity(config.controlled_vehicles);
    // The reference's `max(v.position[0] for v in road.vehicles)`, kept as it grows.
    let mut furthest: Option<f64> = None;
    for others in near_split(config.vehicles_count, config.controlled_vehicles) {
        let ego = place_ego(config, &network, furthest, rng);
        furthest = Some(furthest.map_or(ego.position[0], |f| f.max(ego.position[0])));
        controlled.push(vehicles.len());
        vehicles.push(ego);
        for _ in 0..others {
            let v = place_traffic(config, &network, furthest, rng);
            furthest = furthest.map(|f| f.max(v.position[0]));
            vehicles.push(v);
        }
    }
    (Road::new(network, vehicles), controlled)
}

/// The reference's placement, the maximum taken over every vehicle for each new one
/// (quadratic): what [`create_road`]'s running maximum must reproduce.
#[cfg(test)]
fn create_road_by_full_scans(config: &HighwayConfig, rng: &mut Rng) -> Road {
    let network = RoadNetwork::highway(config.lanes_count);
    let furthest = |vehicles: &[Vehicle]| {
        (!vehicles.is_empty()).then(|| {
            vehicles
                .iter()
                .map(|v| v.position[0])
                .fold(f64::NEG_INFINITY, f64::max)
        })
    };
    let mut vehicles: Vec<Vehicle> = Vec::new();
    for others in near_split(config.vehicles_count, config.controlled_vehicles) {
        let ego = place_ego(config, &network, furthest(&vehicles), rng);
        vehicles.push(ego);
        for _ in 0..others {
            let v = place_traffic(config, &network, furthest(&vehicles), rng);
            vehicles.push(v);
        }
    }
    Road::new(network, vehicles)
}

impl Env for HighwayEnv {
    type Obs = Vec<f32>;
    type Action = usize;
    type ObsSpace = BoxSpace<Vec<f32>>;
    type ActSpace = Discrete;

    fn observation_space(&self) -> &Self::ObsSpace {
        &self.observation_space
    }

    fn action_space(&self) -> &Self::ActSpace {
        &self.action_space
    }

    fn reset(&mut self, seed: Option<u64>) -> Vec<f32> {
        if let Some(seed) = seed {
            self.rng = rng_from_seed(seed);
        }
        self.time = 0.0;
        self.steps = 0;
        (self.road, self.controlled) = create_road(&self.config, &mut self.rng);
        self.agents_actions.clear();
        self.info = self.make_info(None);
        self.frames = FrameStack::for_parts(&self.observed);
        self.observe()
    }

    fn step(&mut self, action: usize) -> rl_core::Result<Step<Vec<f32>>> {
        self.step_with_frames(action, |_| {})
    }
}

/// One observation that is not a tuple, of vehicle `ego` on `road`.
fn observe_leaf(
    leaf: &ObservationConfig,
    config: &HighwayConfig,
    road: &Road,
    ego: usize,
    rng: &mut Rng,
    frames: &mut FrameStack,
) -> Vec<f32> {
    match leaf {
        ObservationConfig::Kinematics(k) | ObservationConfig::ExitObservation(k) => {
            observation::kinematics(road, ego, k, rng)
        }
        ObservationConfig::OccupancyGrid(g) => observation::occupancy_grid(road, ego, g),
        ObservationConfig::TimeToCollision(t) => {
            observation::time_to_collision(road, ego, t, config.policy_frequency)
        }
        ObservationConfig::GrayscaleObservation(g) => {
            let view = observation::grayscale_view(g, config.scaling, config.centering_position);
            let picture = render::render_road_gray(road, ego, &view, g.weights);
            frames.push(|out| render::transpose_into(&picture, out))
        }
        ObservationConfig::TupleObservation(_) => {
            unreachable!("`leaves` gives a tuple's parts, never a tuple")
        }
        ObservationConfig::MultiAgentObservation(_) => {
            unreachable!("`leaves` gives a vehicle's parts, never every vehicle's")
        }
    }
}

impl Pictured for HighwayEnv {
    fn picture(&self) -> Frame {
        render::render_road(&self.road, self.ego_index(), &self.view())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_running_maximum_places_vehicles_as_the_full_scans_do() {
        for (lanes, count, density, seed) in [(4, 50, 1.0, 0), (3, 300, 4.0, 1), (12, 200, 0.5, 2)]
        {
            let config = HighwayConfig {
                lanes_count: lanes,
                vehicles_count: count,
                vehicles_density: density,
                ..HighwayConfig::highway_v0()
            };
            let (fast, controlled) = create_road(&config, &mut rng_from_seed(seed));
            let reference = create_road_by_full_scans(&config, &mut rng_from_seed(seed));
            assert_eq!(fast.vehicles.len(), count + 1);
            assert_eq!(controlled, [0]);
            assert_eq!(fast, reference, "lanes {lanes}, {count} vehicles");
        }
    }

    #[test]
    fn near_split_gives_the_larger_parts_first() {
        assert_eq!(near_split(50, 1), [50]);
        assert_eq!(near_split(50, 3), [17, 17, 16]);
        assert_eq!(near_split(5, 2), [3, 2]);
        assert_eq!(near_split(1, 3), [1, 0, 0]);
        assert_eq!(near_split(0, 2), [0, 0]);
    }

    #[test]
    fn several_controlled_vehicles_each_lead_their_share_of_the_traffic() {
        for (controlled, count, seed) in [(2, 50, 3), (3, 7, 4), (4, 2, 5)] {
            let config = HighwayConfig {
                controlled_vehicles: controlled,
                vehicles_count: count,
                ..HighwayConfig::highway_v0()
            };
            let (road, places) = create_road(&config, &mut rng_from_seed(seed));
            let reference = create_road_by_full_scans(&config, &mut rng_from_seed(seed));
            assert_eq!(road, reference);
            assert_eq!(road.vehicles.len(), count + controlled);
            // Each controlled vehicle, then its near_split share of the traffic.
            let mut expected = Vec::new();
            let mut at = 0;
            for share in near_split(count, controlled) {
                expected.push(at);
                at += share + 1;
            }
            assert_eq!(places, expected);
            for (i, v) in road.vehicles.iter().enumerate() {
                assert_eq!(
                    v.kind == VehicleKind::Mdp,
                    places.contains(&i),
                    "vehicle {i}"
                );
            }
            // Every vehicle is placed past all those before it.
            for w in road.vehicles.windows(2) {
                assert!(w[1].position[0] > w[0].position[0]);
            }
        }
    }
}
