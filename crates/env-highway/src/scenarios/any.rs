//! Any scenario env by its id, as `gym.make` builds one: for callers that pick the
//! scenario at run time (the Python binding, a command line).

use rl_core::{BoxSpace, Discrete, Env, Step};
use serde_json::Value;

use super::env::{Scenario, ScenarioEnv, ScenarioInfo};
use super::exit::Exit;
use super::golden;
use super::intersection_env::IntersectionEnv;
use super::intersection_golden;
use super::merge::{Merge, MergeGeneric};
use super::roundabout::{Roundabout, RoundaboutGeneric};
use super::two_way::TwoWay;
use super::u_turn::UTurn;
use crate::config::scenario::ScenarioKeys;
use crate::error::{Error, Result};
use crate::vehicle::MetaAction;
use crate::world::World;

/// The scenario env ids, as highway-env registers them.
pub const IDS: &[&str] = &[
    "exit-v0",
    "exit-v1",
    "merge-v0",
    "merge-v1",
    "merge-generic-v0",
    "merge-generic-v1",
    "roundabout-v0",
    "roundabout-v1",
    "roundabout-generic-v0",
    "roundabout-generic-v1",
    "two-way-v0",
    "u-turn-v0",
    "u-turn-v1",
    "intersection-v0",
    "intersection-v2",
    "intersection-multi-agent-v0",
    "intersection-multi-agent-v1",
    "intersection-multi-agent-v2",
];

/// The ids whose default config controls one vehicle (every id but the multi-agent
/// intersection's), for what plays one vehicle.
pub fn single_agent_ids() -> Vec<&'static str> {
    (IDS.iter().copied())
        .filter(|id| intersection_golden::scenario_of(id).is_none_or(|i| !i.is_multi_agent()))
        .collect()
}

/// A scenario env of any id.
#[derive(Debug, Clone)]
pub enum AnyScenarioEnv {
    /// exit-v0, exit-v1.
    Exit(ScenarioEnv<Exit>),
    /// merge-v0, merge-v1.
    Merge(ScenarioEnv<Merge>),
    /// merge-generic-v0, merge-generic-v1.
    MergeGeneric(ScenarioEnv<MergeGeneric>),
    /// roundabout-v0, roundabout-v1.
    Roundabout(ScenarioEnv<Roundabout>),
    /// roundabout-generic-v0, roundabout-generic-v1.
    RoundaboutGeneric(ScenarioEnv<RoundaboutGeneric>),
    /// two-way-v0.
    TwoWay(ScenarioEnv<TwoWay>),
    /// u-turn-v0, u-turn-v1.
    UTurn(ScenarioEnv<UTurn>),
    /// intersection-v0, intersection-v2 and the multi-agent ids (boxed: it keeps a
    /// second generator).
    Intersection(Box<IntersectionEnv>),
}

/// `$body` with `$env` bound to the inner env, whatever the scenario.
macro_rules! each {
    ($self:expr, $env:ident => $body:expr) => {
        match $self {
            AnyScenarioEnv::Exit($env) => $body,
            AnyScenarioEnv::Merge($env) => $body,
            AnyScenarioEnv::MergeGeneric($env) => $body,
            AnyScenarioEnv::Roundabout($env) => $body,
            AnyScenarioEnv::RoundaboutGeneric($env) => $body,
            AnyScenarioEnv::TwoWay($env) => $body,
            AnyScenarioEnv::UTurn($env) => $body,
            AnyScenarioEnv::Intersection($env) => $body,
        }
    };
}

/// `$make` applied to the scenario of an id, wrapped in its variant.
macro_rules! by_id {
    ($id:expr, $scenario:ident => $make:expr) => {
        match $id {
            "exit-v0" => {
                let $scenario = Exit::V0;
                AnyScenarioEnv::Exit($make)
            }
            "exit-v1" => {
                let $scenario = Exit::V1;
                AnyScenarioEnv::Exit($make)
            }
            "merge-v0" => {
                let $scenario = Merge::V0;
                AnyScenarioEnv::Merge($make)
            }
            "merge-v1" => {
                let $scenario = Merge::V1;
                AnyScenarioEnv::Merge($make)
            }
            "merge-generic-v0" => {
                let $scenario = MergeGeneric::V0;
                AnyScenarioEnv::MergeGeneric($make)
            }
            "merge-generic-v1" => {
                let $scenario = MergeGeneric::V1;
                AnyScenarioEnv::MergeGeneric($make)
            }
            "roundabout-v0" => {
                let $scenario = Roundabout::V0;
                AnyScenarioEnv::Roundabout($make)
            }
            "roundabout-v1" => {
                let $scenario = Roundabout::V1;
                AnyScenarioEnv::Roundabout($make)
            }
            "roundabout-generic-v0" => {
                let $scenario = RoundaboutGeneric::V0;
                AnyScenarioEnv::RoundaboutGeneric($make)
            }
            "roundabout-generic-v1" => {
                let $scenario = RoundaboutGeneric::V1;
                AnyScenarioEnv::RoundaboutGeneric($make)
            }
            "two-way-v0" => {
                let $scenario = TwoWay;
                AnyScenarioEnv::TwoWay($make)
            }
            "u-turn-v0" => {
                let $scenario = UTurn::V0;
                AnyScenarioEnv::UTurn($make)
            }
            "u-turn-v1" => {
                let $scenario = UTurn::V1;
                AnyScenarioEnv::UTurn($make)
            }
            other => return Err(unknown(other)),
        }
    };
}

fn unknown(id: &str) -> Error {
    Error::config(
        "env_id",
        format!("unknown scenario `{id}`; allowed: {}", IDS.join(", ")),
    )
}

/// The default configuration of an id as a highway-env config dict.
pub fn default_config(id: &str) -> Result<Value> {
    Ok(match id {
        "exit-v0" => Exit::V0.default_config().to_json(),
        "exit-v1" => Exit::V1.default_config().to_json(),
        "merge-v0" => Merge::V0.default_config().to_json(),
        "merge-v1" => Merge::V1.default_config().to_json(),
        "merge-generic-v0" => MergeGeneric::V0.default_config().to_json(),
        "merge-generic-v1" => MergeGeneric::V1.default_config().to_json(),
        "roundabout-v0" => Roundabout::V0.default_config().to_json(),
        "roundabout-v1" => Roundabout::V1.default_config().to_json(),
        "roundabout-generic-v0" => RoundaboutGeneric::V0.default_config().to_json(),
        "roundabout-generic-v1" => RoundaboutGeneric::V1.default_config().to_json(),
        "two-way-v0" => TwoWay.default_config().to_json(),
        "u-turn-v0" => UTurn::V0.default_config().to_json(),
        "u-turn-v1" => UTurn::V1.default_config().to_json(),
        other => match intersection_golden::scenario_of(other) {
            Some(i) => i.default_config().to_json(),
            None => return Err(unknown(other)),
        },
    })
}

impl AnyScenarioEnv {
    /// The env of `id` with its defaults updated by a config dict, reset with `seed`.
    pub fn new(id: &str, config: &Value, seed: u64) -> Result<Self> {
        if let Some(i) = intersection_golden::scenario_of(id) {
            return Ok(AnyScenarioEnv::Intersection(Box::new(
                IntersectionEnv::new(i, config, seed)?,
            )));
        }
        Ok(by_id!(id, s => ScenarioEnv::new(s, config, seed)?))
    }

    /// The env of a recorded scene of `id` (the shape `tools/record_scenario.py` writes:
    /// `ego`, `vehicles`, `objects`, and the `config` it was recorded with, if any); for
    /// the intersection, of a recorded episode (`tools/record_intersection.py`), whose
    /// draws it replays.
    pub fn from_scene(id: &str, doc: &Value) -> Result<Self> {
        if intersection_golden::scenario_of(id).is_some() {
            if doc.get("env_id").and_then(Value::as_str) != Some(id) {
                return Err(Error::Golden(format!(
                    "the recording is of {:?}, not of {id}",
                    doc.get("env_id")
                )));
            }
            return Ok(AnyScenarioEnv::Intersection(Box::new(
                intersection_golden::recorded_env(doc)?,
            )));
        }
        Ok(by_id!(id, s => golden::scene_env(s, doc)?))
    }

    /// Its id.
    pub fn id(&self) -> &'static str {
        each!(self, e => e.scenario().id())
    }
    /// Its configuration as a highway-env config dict.
    pub fn config_json(&self) -> Value {
        each!(self, e => e.config().to_json())
    }
    /// Updates the configuration (`configure`): the spaces at once, the scene at the next
    /// reset.
    pub fn configure(&mut self, value: &Value) -> Result<()> {
        each!(self, e => e.configure(value))
    }
    /// The observation space.
    pub fn observation_space(&self) -> &BoxSpace<Vec<f32>> {
        each!(self, e => e.observation_space())
    }
    /// The number of actions.
    pub fn action_count(&self) -> usize {
        each!(self, e => e.action_space().n)
    }
    /// The label of each action (`DiscreteMetaAction.actions`).
    pub fn action_labels(&self) -> Vec<&'static str> {
        (0..self.action_count())
            .filter_map(|a| each!(self, e => e.meta_action(a)))
            .map(|m| m.label())
            .collect()
    }
    /// The actions that change something now (`get_available_actions`).
    pub fn get_available_actions(&self) -> Vec<usize> {
        each!(self, e => e.get_available_actions())
    }
    /// The action index of a meta-action, if the action type has it.
    pub fn action_index(&self, meta: MetaAction) -> Option<usize> {
        each!(self, e => e.action_index(meta))
    }
    /// The actions that change something now for each agent
    /// ([`AnyScenarioEnv::agent_count`] lists; one, the ego's, without a
    /// `MultiAgentAction`).
    pub fn available_actions_per_agent(&self) -> Vec<Vec<usize>> {
        match self {
            AnyScenarioEnv::Intersection(e) if e.multi_agent() => (0..e.agent_count())
                .filter_map(|k| e.available_actions_of(k))
                .collect(),
            other => vec![other.get_available_actions()],
        }
    }
    /// Another future for the same scene ([`ScenarioEnv::reseed_draws`]).
    pub fn reseed_draws(&mut self, seed: u64) {
        each!(self, e => e.reseed_draws(seed))
    }
    /// Policy steps until the time limit, at most `cap` ahead
    /// ([`ScenarioEnv::steps_left`]).
    pub fn steps_left(&self, cap: usize) -> Option<usize> {
        each!(self, e => e.steps_left(cap))
    }
    /// The ego's discrete target speeds \[m/s\].
    pub fn target_speeds(&self) -> &[f64] {
        each!(self, e => &e.ego().target_speeds)
    }
    /// A new episode; `Some(seed)` reseeds.
    pub fn reset(&mut self, seed: Option<u64>) -> Vec<f32> {
        each!(self, e => e.reset(seed))
    }
    /// The observation of the current state.
    pub fn observe(&mut self) -> Vec<f32> {
        each!(self, e => e.observe())
    }
    /// One policy step.
    pub fn step(&mut self, action: usize) -> rl_core::Result<Step<Vec<f32>>> {
        each!(self, e => e.step(action))
    }
    /// How many actions a step takes: one per controlled vehicle with a
    /// `MultiAgentAction` (the intersection's), else one.
    pub fn agent_count(&self) -> usize {
        match self {
            AnyScenarioEnv::Intersection(e) => e.agent_count(),
            _ => 1,
        }
    }
    /// One policy step with an action per agent ([`AnyScenarioEnv::agent_count`] of
    /// them); one action is [`AnyScenarioEnv::step`]'s.
    pub fn step_agents(&mut self, actions: &[usize]) -> rl_core::Result<Step<Vec<f32>>> {
        match (self, actions) {
            (AnyScenarioEnv::Intersection(e), _) if e.multi_agent() => e.step_agents(actions),
            (env, &[action]) => env.step(action),
            (env, _) => Err(rl_core::Error::InvalidAction {
                action: format!("{actions:?}"),
                space: env.action_space().to_string(),
            }),
        }
    }
    /// One policy step, calling `each_frame` after every simulation frame
    /// ([`ScenarioEnv::step_with_frames`]).
    pub fn step_with_frames(
        &mut self,
        action: usize,
        each_frame: impl FnMut(&World, usize),
    ) -> rl_core::Result<Step<Vec<f32>>> {
        each!(self, e => e.step_with_frames(action, each_frame))
    }
    /// Where a replayed intersection episode's draws left their recording, if they did
    /// (never for the other scenarios, whose scenes are recorded whole).
    pub fn draw_problem(&self) -> Option<&str> {
        match self {
            AnyScenarioEnv::Intersection(e) => e.draw_problem(),
            _ => None,
        }
    }
    /// The common keys of its configuration (frequencies, screen, scaling).
    pub fn common_keys(&self) -> &crate::config::scenario::CommonKeys {
        each!(self, e => &e.config().common)
    }
    /// The info of the last step or reset.
    pub fn info(&self) -> &ScenarioInfo {
        each!(self, e => e.info())
    }
    /// Simulated time since the reset \[s\].
    pub fn time(&self) -> f64 {
        each!(self, e => e.time())
    }
    /// The road, its vehicles and objects.
    pub fn world(&self) -> &World {
        each!(self, e => e.world())
    }
    /// How an observation splits into its parts' arrays.
    pub fn observation_layout(&self) -> crate::observation::Layout {
        each!(self, e => e.observation_layout())
    }
    /// The observation type and its settings.
    pub fn observation_config(&self) -> &crate::config::ObservationConfig {
        each!(self, e => &e.config().observation)
    }
    /// The controlled vehicles' places among the vehicles, the ego first.
    pub fn controlled(&self) -> Vec<usize> {
        match self {
            AnyScenarioEnv::Intersection(e) => e.controlled().to_vec(),
            other => vec![other.ego_index()],
        }
    }
    /// An error naming `what` when the configuration controls several vehicles
    /// ([`crate::config::require_one_controlled`]).
    pub fn require_one_controlled(&self, what: &str) -> Result<()> {
        let n = match self {
            AnyScenarioEnv::Intersection(e) => e.config().keys.controlled_vehicles,
            _ => 1,
        };
        crate::config::require_one_controlled(n, what)
    }
    /// The ego's index among the vehicles.
    pub fn ego_index(&self) -> usize {
        each!(self, e => e.ego_index())
    }
    /// The current picture, as highway-env's `render()` in `rgb_array` mode, with the
    /// config's screen, scaling and centring.
    pub fn render(&self) -> crate::render::Frame {
        each!(self, e => e.render())
    }
    /// Simulation frames per policy step.
    pub fn frames_per_action(&self) -> u32 {
        each!(self, e => e.config().common.frames_per_action())
    }
    /// The most vehicles a scene of its configuration holds.
    pub fn max_vehicles(&self) -> usize {
        each!(self, e => e.config().keys.max_vehicles(&e.config().common))
    }
}

/// The scenario env as any env of the episode loop.
impl Env for AnyScenarioEnv {
    type Obs = Vec<f32>;
    type Action = usize;
    type ObsSpace = BoxSpace<Vec<f32>>;
    type ActSpace = Discrete;

    fn observation_space(&self) -> &BoxSpace<Vec<f32>> {
        AnyScenarioEnv::observation_space(self)
    }
    fn action_space(&self) -> &Discrete {
        each!(self, e => e.action_space())
    }
    fn reset(&mut self, seed: Option<u64>) -> Vec<f32> {
        AnyScenarioEnv::reset(self, seed)
    }
    fn step(&mut self, action: usize) -> rl_core::Result<Step<Vec<f32>>> {
        AnyScenarioEnv::step(self, action)
    }
}

/// Keeps a [`crate::Driving`] record (crash, speed) of every scenario episode, from the
/// env's `info` after each step; through any wrapper that lends the env.
#[derive(Debug, Clone, Copy, Default)]
pub struct ScenarioDriving;

impl<E: Env + AsRef<AnyScenarioEnv>> rl_core::StepObserver<E> for ScenarioDriving {
    type Record = crate::Driving;

    fn start(&mut self, _env: &E) -> crate::Driving {
        crate::Driving::default()
    }

    fn after_step(
        &mut self,
        record: &mut crate::Driving,
        env: &E,
        _action: &E::Action,
        _step: &Step<E::Obs>,
    ) {
        let info = env.as_ref().info();
        record.crashed |= info.crashed;
        record.speed_sum += info.speed;
    }
}

impl AsRef<AnyScenarioEnv> for AnyScenarioEnv {
    fn as_ref(&self) -> &AnyScenarioEnv {
        self
    }
}

impl AsRef<AnyScenarioEnv> for rl_core::TimeLimit<AnyScenarioEnv> {
    fn as_ref(&self) -> &AnyScenarioEnv {
        self.inner()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_reseeded_copy_keeps_the_scene_and_draws_another_future() {
        // The intersection spawns as it runs; u-turn's vehicles draw nothing after
        // the reset, so there a reseeded copy has the same future.
        for (id, draws) in [("intersection-v0", true), ("u-turn-v0", false)] {
            let mut env = AnyScenarioEnv::new(id, &serde_json::json!({}), 0).unwrap();
            env.reset(Some(4));
            let idle = env.action_index(MetaAction::Idle).unwrap();
            let future = |mut copy: AnyScenarioEnv| -> Vec<Vec<f32>> {
                (0..6).map(|_| copy.step(idle).unwrap().obs).collect()
            };
            let mut same = env.clone();
            same.reseed_draws(9);
            let mut again = env.clone();
            again.reseed_draws(9);
            let mut other = env.clone();
            other.reseed_draws(10);
            assert_eq!(same.observe(), env.observe(), "{id}: the same scene");
            assert_eq!(
                future(same.clone()),
                future(again),
                "{id}: a seed, a future"
            );
            assert_eq!(future(same) != future(other), draws, "{id}");
        }
    }

    #[test]
    fn every_id_makes_its_env_and_an_unknown_one_lists_the_known() {
        for id in IDS {
            let mut env = AnyScenarioEnv::new(id, &serde_json::json!({}), 0).unwrap();
            assert_eq!(env.id(), *id);
            assert_eq!(env.config_json(), default_config(id).unwrap());
            assert_eq!(env.action_labels().len(), env.action_count());
            let obs = env.reset(Some(1));
            assert_eq!(
                obs.len(),
                env.observation_space().shape().iter().product::<usize>()
            );
            // One action per agent: one, or each controlled vehicle's.
            env.step_agents(&vec![1; env.agent_count()]).unwrap();
        }
        let e = AnyScenarioEnv::new("parking-v0", &serde_json::json!({}), 0)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("parking-v0") && e.contains("intersection-v2"),
            "{e}"
        );
        let mut env = AnyScenarioEnv::new("merge-v0", &serde_json::json!({}), 0).unwrap();
        let bad = env.configure(&serde_json::json!({"merging_speed_reward": "fast"}));
        assert!(
            bad.unwrap_err()
                .to_string()
                .contains("merging_speed_reward")
        );
        env.configure(
            &serde_json::json!({"action": {"type": "DiscreteMetaAction", "lateral": false}}),
        )
        .unwrap();
        assert_eq!(env.action_labels(), ["SLOWER", "IDLE", "FASTER"]);
    }
}
