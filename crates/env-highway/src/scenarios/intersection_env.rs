//! The intersection's env (`IntersectionEnv` on `AbstractEnv`): the frame loop on the
//! regulated road, the speed-only DiscreteMetaAction of the first controlled vehicle (or
//! of each, `MultiAgentAction`), its observation (or each one's, `MultiAgentObservation`),
//! the rewards averaged over the controlled vehicles, and after every step the traffic
//! that leaves and the vehicle that may enter.
//!
//! Its draws come from a [`Source`]: the env's ChaCha8 generator, or a recording of the
//! reference's draws that a replay hands back in order ([`IntersectionEnv::replaying`]).

use rl_core::{BoxSpace, Discrete, Env, Rng, Step, rng_from_seed};
use serde_json::Value;

use crate::config::{Feature, ObservationConfig, ScenarioConfig};
use crate::draws::{Source, Tape};
use crate::env::action_table;
use crate::error::Result;
use crate::observation::{self, FrameStack};
use crate::regulation::Regulation;
use crate::render::{self, Frame};
use crate::vehicle::MetaAction;
use crate::world::{NetVehicle, World};

use super::env::{Part, ScenarioInfo, available_actions, kinematics_ranges, part_space};
use super::intersection::{
    Intersection, IntersectionKeys, Spawn, agent_reward, agent_rewards, agent_terminal,
    clear_vehicles, make_vehicles, mean_rewards, spawn_vehicle, terminated,
};

/// The observation of `config` as observed: a MultiAgentObservation as the tuple of
/// each controlled vehicle's.
fn observed(config: &ScenarioConfig<IntersectionKeys>) -> ObservationConfig {
    config
        .observation
        .for_agents(config.keys.controlled_vehicles)
}

/// An intersection env.
#[derive(Debug, Clone)]
pub struct IntersectionEnv {
    scenario: Intersection,
    config: ScenarioConfig<IntersectionKeys>,
    world: World,
    regulation: Regulation,
    /// The controlled vehicles' places among the world's vehicles; the first is observed
    /// and takes the actions.
    controlled: Vec<usize>,
    draws: Source,
    /// The observation's own draws (a shuffled order) when the scene's come from a tape.
    spare: Rng,
    time: f64,
    steps: u64,
    policy_steps: u64,
    ranges: Vec<Vec<(Feature, [f64; 2])>>,
    /// The observation as observed: a MultiAgentObservation as the tuple of each
    /// controlled vehicle's.
    observed: ObservationConfig,
    actions: Vec<MetaAction>,
    action_space: Discrete,
    observation_space: BoxSpace<Vec<f32>>,
    info: ScenarioInfo,
    frames: Vec<FrameStack>,
}

impl IntersectionEnv {
    /// Replaces the generator the env draws from as it runs (the vehicles it spawns and
    /// their routes) with a fresh one from `seed`, the scene left as it is: a copy with
    /// another future, for a planner that must not count on the one the env will draw. An
    /// env replaying recorded draws goes on to draw from the generator.
    pub fn reseed_draws(&mut self, seed: u64) {
        self.draws = Source::Seeded(rng_from_seed(seed));
    }

    /// The env of an intersection id with its defaults updated by a highway-env config
    /// dict, reset with `seed`.
    pub fn new(scenario: Intersection, config: &Value, seed: u64) -> Result<Self> {
        let config = scenario.default_config().updated(config)?;
        Self::make(scenario, config, Source::Seeded(rng_from_seed(seed)), seed)
    }

    /// The env with `config`, its scene and spawns drawn from a recording of the
    /// reference's draws (`tools/record_intersection.py`), in order: the reset's first,
    /// then each step's. Past the recording, the draws are neutral and
    /// [`IntersectionEnv::draw_problem`] says so. The recording is one episode's: the
    /// next reset draws from the generator (seed 0 unless given one).
    pub fn replaying(
        scenario: Intersection,
        config: ScenarioConfig<IntersectionKeys>,
        tape: Tape,
    ) -> Result<Self> {
        Self::make(scenario, config, Source::Recorded(tape), 0)
    }

    fn make(
        scenario: Intersection,
        config: ScenarioConfig<IntersectionKeys>,
        mut draws: Source,
        seed: u64,
    ) -> Result<Self> {
        Regulation::new(config.common.simulation_frequency)?;
        let (world, regulation, controlled) = make_vehicles(&config, &mut draws);
        let actions = action_table(&config.action);
        let observed = observed(&config);
        let mut env = IntersectionEnv {
            scenario,
            observation_space: part_space(&config, &observed),
            observed,
            action_space: Discrete::new(actions.len()),
            actions,
            config,
            world,
            regulation,
            controlled,
            draws,
            spare: rng_from_seed(seed),
            time: 0.0,
            steps: 0,
            policy_steps: 0,
            ranges: Vec::new(),
            info: ScenarioInfo::default(),
            frames: Vec::new(),
        };
        env.start();
        Ok(env)
    }

    /// This env's configuration updated with a highway-env config dict (`configure`): the
    /// spaces change at once, the scene at the next reset. A bad key or value is an error
    /// naming it, and changes nothing.
    pub fn configure(&mut self, value: &Value) -> Result<()> {
        let config = self.config.clone().updated(value)?;
        Regulation::new(config.common.simulation_frequency)?;
        self.observed = observed(&config);
        self.observation_space = part_space(&config, &self.observed);
        self.actions = action_table(&config.action);
        self.action_space = Discrete::new(self.actions.len());
        self.config = config;
        self.frames = FrameStack::for_parts(&self.observed);
        Ok(())
    }

    fn start(&mut self) {
        self.time = 0.0;
        self.steps = 0;
        self.policy_steps = 0;
        let leaves = self.observed.leaves().len();
        self.ranges = (0..leaves)
            .map(|k| {
                let observer = self.observer(k);
                let leaf = self.observed.leaves()[k].clone();
                kinematics_ranges(&leaf, &self.world, observer).remove(0)
            })
            .collect();
        self.frames = FrameStack::for_parts(&self.observed);
        self.info = self.make_info(None);
    }

    /// The scenario.
    pub fn scenario(&self) -> &Intersection {
        &self.scenario
    }
    /// The configuration.
    pub fn config(&self) -> &ScenarioConfig<IntersectionKeys> {
        &self.config
    }
    /// The road, its vehicles and objects.
    pub fn world(&self) -> &World {
        &self.world
    }
    /// The controlled vehicles' places among `world().vehicles`.
    pub fn controlled(&self) -> &[usize] {
        &self.controlled
    }
    /// The place of the first controlled vehicle, the observed one.
    pub fn ego_index(&self) -> usize {
        self.controlled[0]
    }
    /// The first controlled vehicle.
    pub fn ego(&self) -> &NetVehicle {
        &self.world.vehicles[self.ego_index()]
    }
    /// The regulation of the road (its frame count).
    pub fn regulation(&self) -> &Regulation {
        &self.regulation
    }
    /// Simulated time since the reset \[s\].
    pub fn time(&self) -> f64 {
        self.time
    }
    /// The info of the last step or reset.
    pub fn info(&self) -> &ScenarioInfo {
        &self.info
    }
    /// Where a replay's draws diverged from their recording, if they did.
    pub fn draw_problem(&self) -> Option<&str> {
        self.draws.problem()
    }
    /// Recorded draws not handed back yet (0 when drawing from the generator).
    pub fn draws_left(&self) -> usize {
        self.draws.remaining()
    }
    /// Hands more recorded draws to a replaying env (the next step's); an error on an env
    /// that draws from its generator.
    pub fn extend_tape(&mut self, more: Tape) -> Result<()> {
        match &mut self.draws {
            Source::Recorded(t) => {
                t.extend(more.into_draws());
                Ok(())
            }
            Source::Seeded(_) => Err(crate::Error::Golden(
                "this env draws from its generator, not from a recording".into(),
            )),
        }
    }
    /// The meta-action of an action index.
    pub fn meta_action(&self, action: usize) -> Option<MetaAction> {
        self.actions.get(action).copied()
    }
    /// The action index of a meta-action, if the action type has it.
    pub fn action_index(&self, meta: MetaAction) -> Option<usize> {
        self.actions.iter().position(|&m| m == meta)
    }
    /// The actions that change something now (`get_available_actions`), in the
    /// reference's order.
    pub fn get_available_actions(&self) -> Vec<usize> {
        available_actions(&self.actions, &self.world, self.ego_index())
    }
    /// The actions that change something now for controlled vehicle `agent` (in the
    /// order of `controlled()`), in the reference's order; `None` past the last.
    pub fn available_actions_of(&self, agent: usize) -> Option<Vec<usize>> {
        let &i = self.controlled.get(agent)?;
        Some(available_actions(&self.actions, &self.world, i))
    }
    /// How an observation splits into its parts' arrays (a MultiAgentObservation into
    /// each controlled vehicle's).
    pub fn observation_layout(&self) -> observation::Layout {
        observation::Layout::of(&self.observed, &|part| part_space(&self.config, part))
    }

    /// The controlled vehicle that observes leaf `k` of the observation: with a
    /// MultiAgentObservation the one whose part it is, else the first.
    fn observer(&self, k: usize) -> usize {
        self.config.observation.observer(k, &self.controlled)
    }

    /// Whether each controlled vehicle takes its own action (`MultiAgentAction`).
    pub fn multi_agent(&self) -> bool {
        self.config.action.multi_agent
    }

    /// How many actions a step takes: one per controlled vehicle with a
    /// `MultiAgentAction`, else one.
    pub fn agent_count(&self) -> usize {
        if self.multi_agent() {
            self.controlled.len()
        } else {
            1
        }
    }

    /// Policy steps until the time limit, at most `cap` ahead (`None` beyond).
    pub fn steps_left(&self, cap: usize) -> Option<usize> {
        let dt = 1.0 / f64::from(self.config.common.policy_frequency);
        let mut time = self.time;
        for k in 1..=cap {
            time += dt;
            if time >= self.config.keys.duration {
                return Some(k);
            }
        }
        None
    }

    /// The observation of the current state: the first controlled vehicle's, or with a
    /// MultiAgentObservation each one's after the other.
    pub fn observe(&mut self) -> Vec<f32> {
        let observers: Vec<usize> = (0..self.ranges.len()).map(|k| self.observer(k)).collect();
        let rng = match self.draws.generator() {
            Some(rng) => rng,
            None => &mut self.spare,
        };
        observation::observe_parts(&self.observed, &mut self.frames, |k, leaf, stack| {
            let part = Part {
                world: &self.world,
                ego: observers[k],
                common: &self.config.common,
                ranges: &self.ranges[k],
            };
            part.observe(leaf, rng, stack)
        })
    }

    /// The current picture, as highway-env's `render()` in `rgb_array` mode.
    pub fn render(&self) -> Frame {
        render::render_world(&self.world, self.ego_index(), &self.config.common)
    }

    fn make_info(&self, action: Option<usize>) -> ScenarioInfo {
        let per_agent: Vec<_> = (self.controlled.iter())
            .map(|&i| agent_rewards(&self.config, &self.world, i))
            .collect();
        let v = self.ego();
        ScenarioInfo {
            speed: v.speed,
            crashed: v.crashed,
            action,
            rewards: mean_rewards(&per_agent),
            is_success: None,
            agents_rewards: (per_agent.iter())
                .map(|r| agent_reward(&self.config, r))
                .collect(),
            agents_terminated: (self.controlled.iter())
                .map(|&i| agent_terminal(&self.world, i))
                .collect(),
            agents_actions: Vec::new(),
        }
    }

    /// One policy step of `simulation_frequency / policy_frequency` frames on the
    /// regulated road, the action applied to the first controlled vehicle on the first.
    fn simulate(&mut self, actions: &[MetaAction], each_frame: &mut impl FnMut(&World, usize)) {
        let frames = u64::from(self.config.common.frames_per_action());
        let dt = 1.0 / f64::from(self.config.common.simulation_frequency);
        let ego = self.ego_index();
        for _ in 0..frames {
            if self.steps.is_multiple_of(frames) {
                let network = &self.world.network;
                for (&i, &action) in self.controlled.iter().zip(actions) {
                    self.world.vehicles[i].apply_meta_action(network, action);
                }
            }
            self.world.act();
            self.regulation.frame(&mut self.world);
            self.world.step(dt);
            self.steps += 1;
            each_frame(&self.world, ego);
        }
    }

    /// [`Env::step`], calling `each_frame` with the world and the observed vehicle's place
    /// after every simulation frame.
    pub fn step_with_frames(
        &mut self,
        action: usize,
        each_frame: impl FnMut(&World, usize),
    ) -> rl_core::Result<Step<Vec<f32>>> {
        if self.multi_agent() {
            return Err(rl_core::Error::InvalidAction {
                action: action.to_string(),
                space: self.action_space_label(),
            });
        }
        self.step_agents_with_frames(&[action], each_frame)
    }

    /// One policy step with an action for each controlled vehicle (`MultiAgentAction`),
    /// in their order.
    pub fn step_agents(&mut self, actions: &[usize]) -> rl_core::Result<Step<Vec<f32>>> {
        self.step_agents_with_frames(actions, |_, _| {})
    }

    /// The action space as highway-env prints it: `Discrete(3)`, or with a
    /// `MultiAgentAction` `Tuple(Discrete(3), Discrete(3))`.
    pub fn action_space_label(&self) -> String {
        if self.multi_agent() {
            let one = self.action_space.to_string();
            format!("Tuple({})", vec![one; self.controlled.len()].join(", "))
        } else {
            self.action_space.to_string()
        }
    }

    fn step_agents_with_frames(
        &mut self,
        actions: &[usize],
        mut each_frame: impl FnMut(&World, usize),
    ) -> rl_core::Result<Step<Vec<f32>>> {
        let bad = || rl_core::Error::InvalidAction {
            action: format!("{actions:?}"),
            space: self.action_space_label(),
        };
        if actions.len() != self.agent_count() {
            return Err(bad());
        }
        let metas = (actions.iter())
            .map(|&a| self.meta_action(a))
            .collect::<Option<Vec<MetaAction>>>()
            .ok_or_else(bad)?;
        self.time += 1.0 / f64::from(self.config.common.policy_frequency);
        self.policy_steps += 1;
        self.simulate(&metas, &mut each_frame);
        let obs = self.observe();
        self.info = self.make_info(Some(actions[0]));
        if self.multi_agent() {
            self.info.agents_actions = actions.to_vec();
        }
        let n = self.info.agents_rewards.len() as f64;
        let reward = self.info.agents_rewards.iter().sum::<f64>() / n;
        let terminated = terminated(&self.config, &self.world, &self.controlled);
        let truncated = self.time >= self.config.keys.duration;
        clear_vehicles(&mut self.world, &mut self.controlled);
        let spawn = Spawn::at(0.0, self.config.keys.spawn_probability);
        spawn_vehicle(&mut self.world, &mut self.draws, spawn);
        Ok(Step {
            obs,
            reward,
            terminated,
            truncated,
        })
    }
}

impl Env for IntersectionEnv {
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
            self.draws = Source::Seeded(rng_from_seed(seed));
            self.spare = rng_from_seed(seed);
        } else if let Source::Recorded(_) = self.draws {
            // A recording is one episode's: the next draws from the generator.
            self.draws = Source::Seeded(self.spare.clone());
        }
        let (world, regulation, controlled) = make_vehicles(&self.config, &mut self.draws);
        self.world = world;
        self.regulation = regulation;
        self.controlled = controlled;
        self.start();
        self.observe()
    }

    fn step(&mut self, action: usize) -> rl_core::Result<Step<Vec<f32>>> {
        self.step_with_frames(action, |_, _| {})
    }
}
