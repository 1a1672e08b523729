//! The env of a scenario on the general network (`envs/common/abstract.py`'s `AbstractEnv`
//! with a scenario's `_reset`, `_rewards`, `_reward`, `_is_terminated`, `_is_truncated`):
//! the frame loop, the DiscreteMetaAction of the ego, the Kinematics and TimeToCollision
//! observations, `info`.
//!
//! A [`Scenario`] says what differs: its road and vehicles, its reward terms and how they
//! combine, its episode ends. [`ScenarioEnv`] does the rest, as the reference's base class.

use rl_core::{BoxSpace, Discrete, Env, Rng, Step, rng_from_seed};
use serde_json::Value;

use crate::config::{CommonKeys, Feature, ObservationConfig, ScenarioConfig, ScenarioKeys};
use crate::env::action_table;
use crate::error::Result;
use crate::geometry::Lanes;
use crate::observation::{self, FrameStack};
use crate::render::{self, Frame};
use crate::vehicle::MetaAction;
use crate::world::{NetVehicle, World};

/// The reward terms of a step by name, in the reference's order (`info["rewards"]`).
pub type Rewards = Vec<(&'static str, f64)>;

/// What a scenario env says beyond the observation and reward (`AbstractEnv._info`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ScenarioInfo {
    /// Ego speed \[m/s\].
    pub speed: f64,
    /// Ego crashed.
    pub crashed: bool,
    /// The action of the step (`None` after a reset).
    pub action: Option<usize>,
    /// The reward terms.
    pub rewards: Rewards,
    /// Whether the task is done (`info["is_success"]` of the scenarios that say, after a
    /// step).
    pub is_success: Option<bool>,
    /// Each controlled vehicle's action of the step with a `MultiAgentAction`
    /// (`info["action"]`, a tuple there; empty otherwise).
    pub agents_actions: Vec<usize>,
    /// Each controlled vehicle's reward (`info["agents_rewards"]` of the intersection;
    /// empty for the scenarios without).
    pub agents_rewards: Vec<f64>,
    /// Whether each controlled vehicle is done (`info["agents_terminated"]`; empty for the
    /// scenarios without).
    pub agents_terminated: Vec<bool>,
}

/// One of highway-env's scenarios: what its env does that the base env does not.
pub trait Scenario: Clone + std::fmt::Debug + PartialEq {
    /// Its own config keys.
    type Keys: ScenarioKeys;

    /// The env id (`merge-v0`, ...).
    fn id(&self) -> &'static str;
    /// The id's default configuration (`default_config`).
    fn default_config(&self) -> ScenarioConfig<Self::Keys>;
    /// The scenario's road with its objects and no vehicles (`_make_road`).
    fn empty_world(&self, config: &ScenarioConfig<Self::Keys>) -> World;
    /// A new scene (`_reset`: `_make_road`, `_make_vehicles`): the world and the index of
    /// the ego among its vehicles.
    fn create(&self, config: &ScenarioConfig<Self::Keys>, rng: &mut Rng) -> (World, usize);
    /// The reward terms (`_rewards`) after `action` (`None` at a reset).
    fn rewards(
        &self,
        config: &ScenarioConfig<Self::Keys>,
        world: &World,
        ego: usize,
        action: Option<usize>,
    ) -> Rewards;
    /// Whether the task is done, for the scenarios whose `step` says so in
    /// `info["is_success"]` (exit); `None` for the others.
    fn success(
        &self,
        _config: &ScenarioConfig<Self::Keys>,
        _world: &World,
        _ego: usize,
    ) -> Option<bool> {
        None
    }
    /// The scalar reward from the terms (`_reward`).
    fn reward(&self, config: &ScenarioConfig<Self::Keys>, rewards: &Rewards) -> f64;
    /// Whether the episode reached a terminal state (`_is_terminated`).
    fn terminated(&self, config: &ScenarioConfig<Self::Keys>, world: &World, ego: usize) -> bool;
    /// Whether the episode is cut short (`_is_truncated`, and the registry's
    /// `max_episode_steps` where it sets one); `time` is the simulated time \[s\] and
    /// `steps` the policy steps since the reset.
    fn truncated(
        &self,
        config: &ScenarioConfig<Self::Keys>,
        world: &World,
        time: f64,
        steps: u64,
    ) -> bool;
}

/// `sum(config.get(name, 0) * value)`: the terms weighted by the config keys of their names
/// (a term without a key weighs 0).
pub fn weighted_sum<K: ScenarioKeys>(config: &ScenarioConfig<K>, rewards: &Rewards) -> f64 {
    rewards
        .iter()
        .map(|(name, value)| config.keys.reward_weight(name) * value)
        .sum()
}

/// The value of the reward term `name` (0 when there is none).
pub fn term(rewards: &Rewards, name: &str) -> f64 {
    rewards
        .iter()
        .find(|(n, _)| *n == name)
        .map_or(0.0, |r| r.1)
}

/// A scenario's env.
#[derive(Debug, Clone)]
pub struct ScenarioEnv<S: Scenario> {
    scenario: S,
    config: ScenarioConfig<S::Keys>,
    world: World,
    ego: usize,
    rng: Rng,
    time: f64,
    steps: u64,
    policy_steps: u64,
    /// Each observation part's Kinematics ranges (empty for other types).
    ranges: Vec<Vec<(Feature, [f64; 2])>>,
    actions: Vec<MetaAction>,
    action_space: Discrete,
    observation_space: BoxSpace<Vec<f32>>,
    info: ScenarioInfo,
    /// Each observation part's GrayscaleObservation pictures (empty for other types).
    frames: Vec<FrameStack>,
}

impl<S: Scenario> ScenarioEnv<S> {
    /// Replaces the generator the env draws from as it runs (the vehicles it spawns, the
    /// routes they take at a lane's end) with a fresh one from `seed`, the scene left as
    /// it is: a copy with another future, for a planner that must not count on the one
    /// the env will draw.
    pub fn reseed_draws(&mut self, seed: u64) {
        self.rng = rng_from_seed(seed);
    }

    /// The scenario's env with its default configuration updated by a highway-env config
    /// dict, reset with `seed`.
    pub fn new(scenario: S, config: &Value, seed: u64) -> Result<Self> {
        let config = scenario.default_config().updated(config)?;
        let mut rng = rng_from_seed(seed);
        let (world, ego) = scenario.create(&config, &mut rng);
        let mut env = Self::assemble(scenario, config, world, ego, rng);
        env.start();
        Ok(env)
    }

    /// The env on a given scene (a recorded one, to replay), with `config`.
    pub fn from_world(
        scenario: S,
        config: ScenarioConfig<S::Keys>,
        world: World,
        ego: usize,
        seed: u64,
    ) -> Self {
        let mut env = Self::assemble(scenario, config, world, ego, rng_from_seed(seed));
        env.start();
        env
    }

    /// This env's configuration updated with a highway-env config dict (`configure`): the
    /// spaces change at once, the scene at the next reset. A bad key or value is an error
    /// naming it, and changes nothing.
    pub fn configure(&mut self, value: &Value) -> Result<()> {
        let config = self.config.clone().updated(value)?;
        self.observation_space = Self::space_of(&config);
        self.actions = action_table(&config.action);
        self.action_space = Discrete::new(self.actions.len());
        self.config = config;
        self.frames = FrameStack::for_parts(&self.config.observation);
        Ok(())
    }

    fn space_of(config: &ScenarioConfig<S::Keys>) -> BoxSpace<Vec<f32>> {
        part_space(config, &config.observation)
    }

    /// How an observation splits into its parts' arrays.
    pub fn observation_layout(&self) -> observation::Layout {
        observation::Layout::of(&self.config.observation, &|part| {
            part_space(&self.config, part)
        })
    }

    fn assemble(
        scenario: S,
        config: ScenarioConfig<S::Keys>,
        world: World,
        ego: usize,
        rng: Rng,
    ) -> Self {
        let observation_space = Self::space_of(&config);
        let actions = action_table(&config.action);
        let action_space = Discrete::new(actions.len());
        ScenarioEnv {
            scenario,
            config,
            world,
            ego,
            rng,
            time: 0.0,
            steps: 0,
            policy_steps: 0,
            ranges: Vec::new(),
            actions,
            action_space,
            observation_space,
            info: ScenarioInfo::default(),
            frames: Vec::new(),
        }
    }

    /// The start of an episode on the current scene: time 0, the observation's ranges
    /// fixed from the ego's road, the reset's info.
    fn start(&mut self) {
        self.time = 0.0;
        self.steps = 0;
        self.policy_steps = 0;
        self.world.connected_lanes = self.config.common.neighbour_vehicles_connected_lanes;
        self.ranges = kinematics_ranges(&self.config.observation, &self.world, self.ego);
        self.frames = FrameStack::for_parts(&self.config.observation);
        self.info = self.make_info(None);
    }

    /// The scenario.
    pub fn scenario(&self) -> &S {
        &self.scenario
    }
    /// The configuration.
    pub fn config(&self) -> &ScenarioConfig<S::Keys> {
        &self.config
    }
    /// The road, its vehicles and objects.
    pub fn world(&self) -> &World {
        &self.world
    }
    /// The index of the ego in `world().vehicles`.
    pub fn ego_index(&self) -> usize {
        self.ego
    }
    /// The ego vehicle.
    pub fn ego(&self) -> &NetVehicle {
        &self.world.vehicles[self.ego]
    }
    /// Simulated time since the reset \[s\].
    pub fn time(&self) -> f64 {
        self.time
    }
    /// The info of the last step or reset.
    pub fn info(&self) -> &ScenarioInfo {
        &self.info
    }
    /// The meta-action of an action index.
    pub fn meta_action(&self, action: usize) -> Option<MetaAction> {
        self.actions.get(action).copied()
    }

    /// The action index of a meta-action, if the action type has it.
    pub fn action_index(&self, meta: MetaAction) -> Option<usize> {
        self.actions.iter().position(|&m| m == meta)
    }

    /// Policy steps until the episode's time limit: the number of steps after which it
    /// is truncated, looking at most `cap` steps ahead (`None` beyond: merge has no
    /// limit). Time advances as [`Env::step`] advances it.
    pub fn steps_left(&self, cap: usize) -> Option<usize> {
        let dt = 1.0 / f64::from(self.config.common.policy_frequency);
        let (mut time, mut steps) = (self.time, self.policy_steps);
        for k in 1..=cap {
            time += dt;
            steps += 1;
            if self
                .scenario
                .truncated(&self.config, &self.world, time, steps)
            {
                return Some(k);
            }
        }
        None
    }

    /// The actions that change something now (`DiscreteMetaAction.get_available_actions`),
    /// in the reference's order.
    pub fn get_available_actions(&self) -> Vec<usize> {
        available_actions(&self.actions, &self.world, self.ego)
    }

    /// The observation of the current state (a tuple's parts' one after the other).
    pub fn observe(&mut self) -> Vec<f32> {
        let rng = &mut self.rng;
        observation::observe_parts(
            &self.config.observation,
            &mut self.frames,
            |k, leaf, stack| {
                let part = Part {
                    world: &self.world,
                    ego: self.ego,
                    common: &self.config.common,
                    ranges: &self.ranges[k],
                };
                part.observe(leaf, rng, stack)
            },
        )
    }

    /// The current picture, as highway-env's `render()` in `rgb_array` mode, with the
    /// config's screen, scaling and centring.
    pub fn render(&self) -> Frame {
        render::render_world(&self.world, self.ego, &self.config.common)
    }

    fn make_info(&self, action: Option<usize>) -> ScenarioInfo {
        let v = self.ego();
        ScenarioInfo {
            speed: v.speed,
            crashed: v.crashed,
            action,
            rewards: self
                .scenario
                .rewards(&self.config, &self.world, self.ego, action),
            is_success: action
                .and_then(|_| self.scenario.success(&self.config, &self.world, self.ego)),
            ..ScenarioInfo::default()
        }
    }

    /// One policy step of `simulation_frequency / policy_frequency` frames, the action
    /// applied on the first (`AbstractEnv._simulate`).
    fn simulate(&mut self, action: MetaAction, each_frame: &mut impl FnMut(&World, usize)) {
        let frames = u64::from(self.config.common.frames_per_action());
        let dt = 1.0 / f64::from(self.config.common.simulation_frequency);
        for _ in 0..frames {
            if self.steps.is_multiple_of(frames) {
                let network = &self.world.network;
                self.world.vehicles[self.ego].apply_meta_action(network, action);
            }
            self.world.act();
            self.world.step(dt);
            self.steps += 1;
            each_frame(&self.world, self.ego);
        }
    }

    /// [`Env::step`], calling `each_frame` with the world and the ego's index after every
    /// simulation frame (to draw each frame of a GIF).
    pub fn step_with_frames(
        &mut self,
        action: usize,
        mut each_frame: impl FnMut(&World, usize),
    ) -> rl_core::Result<Step<Vec<f32>>> {
        let meta = self
            .meta_action(action)
            .ok_or_else(|| rl_core::Error::InvalidAction {
                action: action.to_string(),
                space: self.action_space.to_string(),
            })?;
        self.time += 1.0 / f64::from(self.config.common.policy_frequency);
        self.policy_steps += 1;
        self.simulate(meta, &mut each_frame);
        let obs = self.observe();
        self.info = self.make_info(Some(action));
        let reward = self.scenario.reward(&self.config, &self.info.rewards);
        let terminated = self
            .scenario
            .terminated(&self.config, &self.world, self.ego);
        let truncated =
            self.scenario
                .truncated(&self.config, &self.world, self.time, self.policy_steps);
        Ok(Step {
            obs,
            reward,
            terminated,
            truncated,
        })
    }
}

impl<S: Scenario> Env for ScenarioEnv<S> {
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
        let (world, ego) = self.scenario.create(&self.config, &mut self.rng);
        self.world = world;
        self.ego = ego;
        self.start();
        self.observe()
    }

    fn step(&mut self, action: usize) -> rl_core::Result<Step<Vec<f32>>> {
        self.step_with_frames(action, |_, _| {})
    }
}

/// The space of one observation part (of the whole observation for a tuple) of a scenario.
pub(super) fn part_space<K: ScenarioKeys>(
    config: &ScenarioConfig<K>,
    observation: &ObservationConfig,
) -> BoxSpace<Vec<f32>> {
    match observation {
        ObservationConfig::TupleObservation(t) => observation::joined(
            t.observation_configs
                .iter()
                .map(|part| part_space(config, part)),
        ),
        ObservationConfig::MultiAgentObservation(_) => {
            let agents = config.keys.controlled_vehicles().unwrap_or(1);
            part_space(config, &observation.for_agents(agents))
        }
        ObservationConfig::Kinematics(k) | ObservationConfig::ExitObservation(k) => {
            BoxSpace::uniform(
                f32::NEG_INFINITY,
                f32::INFINITY,
                vec![k.vehicles_count, k.features.len()],
            )
        }
        ObservationConfig::TimeToCollision(t) => {
            let rows = observation::ttc_speed_rows(config.action.target_speeds.len());
            let cells = t.time_cells(config.common.policy_frequency);
            BoxSpace::uniform(0.0, 1.0, vec![rows, observation::TTC_LANES, cells])
        }
        ObservationConfig::GrayscaleObservation(g) => observation::grayscale_space(g),
        ObservationConfig::OccupancyGrid(_) => {
            unreachable!("a scenario config is checked not to observe OccupancyGrid")
        }
    }
}

/// Each observation part's Kinematics ranges, fixed at the start of an episode: the
/// config's `features_range`, else the ranges of the observer's road (empty for parts of
/// other types).
pub(super) fn kinematics_ranges(
    observation: &ObservationConfig,
    world: &World,
    observer: usize,
) -> Vec<Vec<(Feature, [f64; 2])>> {
    (observation.leaves().into_iter())
        .map(|leaf| match leaf {
            ObservationConfig::Kinematics(k) | ObservationConfig::ExitObservation(k) => {
                match &k.features_range {
                    Some(r) => r.clone(),
                    None => observation::world_kinematics_ranges(world, observer),
                }
            }
            _ => Vec::new(),
        })
        .collect()
}

/// The actions that change something now (`DiscreteMetaAction.get_available_actions`):
/// IDLE, a lane change to a reachable side lane of the vehicle's road, FASTER below the
/// top speed index, SLOWER above the lowest; in the reference's order.
pub(super) fn available_actions(actions: &[MetaAction], world: &World, ego: usize) -> Vec<usize> {
    let v = &world.vehicles[ego];
    let net = &world.network;
    let index = |a: MetaAction| actions.iter().position(|&m| m == a);
    let mut out: Vec<usize> = index(MetaAction::Idle).into_iter().collect();
    for lane in net.side_lanes(v.lane_index) {
        let reachable = net.lane_at(lane).is_reachable_from(v.position);
        if lane.id < v.lane_index.id && reachable {
            out.extend(index(MetaAction::LaneLeft));
        }
        if lane.id > v.lane_index.id && reachable {
            out.extend(index(MetaAction::LaneRight));
        }
    }
    if v.speed_index + 1 < v.target_speeds.len() {
        out.extend(index(MetaAction::Faster));
    }
    if v.speed_index > 0 {
        out.extend(index(MetaAction::Slower));
    }
    out
}

/// What one observation part reads of a scenario env.
pub(super) struct Part<'a> {
    pub(super) world: &'a World,
    pub(super) ego: usize,
    pub(super) common: &'a CommonKeys,
    pub(super) ranges: &'a [(Feature, [f64; 2])],
}

impl Part<'_> {
    /// One observation that is not a tuple.
    pub(super) fn observe(
        &self,
        leaf: &ObservationConfig,
        rng: &mut Rng,
        frames: &mut FrameStack,
    ) -> Vec<f32> {
        let (world, ego) = (self.world, self.ego);
        match leaf {
            ObservationConfig::Kinematics(k) => {
                observation::world_kinematics(world, ego, k, self.ranges, rng)
            }
            ObservationConfig::ExitObservation(k) => {
                observation::world_exit_kinematics(world, ego, k, self.ranges, rng)
            }
            ObservationConfig::TimeToCollision(t) => {
                observation::world_time_to_collision(world, ego, t, self.common.policy_frequency)
            }
            ObservationConfig::GrayscaleObservation(g) => {
                let c = self.common;
                let view = observation::grayscale_view(g, c.scaling, c.centering_position);
                let picture = render::render_world_gray(world, ego, &view, g.weights);
                frames.push(|out| render::transpose_into(&picture, out))
            }
            ObservationConfig::OccupancyGrid(_) => {
                unreachable!("a scenario config is checked not to observe OccupancyGrid")
            }
            ObservationConfig::TupleObservation(_) => {
                unreachable!("`leaves` gives a tuple's parts, never a tuple")
            }
            ObservationConfig::MultiAgentObservation(_) => {
                unreachable!("`leaves` gives a vehicle's parts, never theirs together")
            }
        }
    }
}
