//! The intersection's env (`IntersectionEnv` on `AbstractEnv`): the frame loop on the
//! regulated road, the speed-only DiscreteMetaAction of the first controlled vehicle, its
//! observation, the rewards averaged over the controlled vehicles, and after every step
//! the traffic that leaves and the vehicle that may enter.
//!
//! Its draws come from a [`Source`]: the env's ChaCha8 generator, or a recording of the
//! reference's draws that a replay hands back in order ([`IntersectionEnv::replaying`]).

use rl_core::{BoxSpace, Discrete, Env, Rng, Step, rng_from_seed};
use serde_json::Value;

use crate::config::{Feature, ScenarioConfig};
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
    actions: Vec<MetaAction>,
    action_space: Discrete,
    observation_space: BoxSpace<Vec<f32>>,
    info: ScenarioInfo,
    frames: Vec<FrameStack>,
}

impl IntersectionEnv {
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
        let mut env = IntersectionEnv {
            scenario,
            observation_space: part_space(&config, &config.observation),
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
        self.observation_space = part_space(&config, &config.observation);
        self.actions = action_table(&config.action);
        self.action_space = Discrete::new(self.actions.len());
        self.config = config;
        self.frames = FrameStack::for_parts(&self.config.observation);
        Ok(())
    }

    fn start(&mut self) {
        self.time = 0.0;
        self.steps = 0;
        self.policy_steps = 0;
        self.ranges = kinematics_ranges(&self.config.observation, &self.world, self.ego_index());
        self.frames = FrameStack::for_parts(&self.config.observation);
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
    /// How an observation splits into its parts' arrays.
    pub fn observation_layout(&self) -> observation::Layout {
        observation::Layout::of(&self.config.observation, &|part| {
            part_space(&self.config, part)
        })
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

    /// The observation of the current state, the first controlled vehicle's.
    pub fn observe(&mut self) -> Vec<f32> {
        let ego = self.ego_index();
        let rng = match self.draws.generator() {
            Some(rng) => rng,
            None => &mut self.spare,
        };
        observation::observe_parts(
            &self.config.observation,
            &mut self.frames,
            |k, leaf, stack| {
                let part = Part {
                    world: &self.world,
                    ego,
                    common: &self.config.common,
                    ranges: &self.ranges[k],
                };
                part.observe(leaf, rng, stack)
            },
        )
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
        }
    }

    /// One policy step of `simulation_frequency / policy_frequency` frames on the
    /// regulated road, the action applied to the first controlled vehicle on the first.
    fn simulate(&mut self, action: MetaAction, each_frame: &mut impl FnMut(&World, usize)) {
        let frames = u64::from(self.config.common.frames_per_action());
        let dt = 1.0 / f64::from(self.config.common.simulation_frequency);
        let ego = self.ego_index();
        for _ in 0..frames {
            if self.steps.is_multiple_of(frames) {
                let network = &self.world.network;
                self.world.vehicles[ego].apply_meta_action(network, action);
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
