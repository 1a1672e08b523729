//! `evaluate`: play a fixed policy or a saved agent on an environment and summarise it as JSON.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use env_highway::{CrashAndSpeed, HighwayEnv};
use highway_planner::{Planner, PlannerConfig};
use rl_core::{Discrete, Env, EnvPolicy, Policy, Rng, Space, StepObserver, rng_from_seed};
use safety_shield::{SafetyShield, ShieldedPolicy};
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

use crate::narrate::Narrator;
use crate::report::read_sealed_json;
use crate::rollout::{Measured, Measures, play, record_gif};

/// The environments `evaluate` can run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EnvId {
    /// Taxi-v3.
    Taxi,
    /// CartPole-v1.
    Cartpole,
    /// highway-env's highway-v0.
    HighwayV0,
    /// highway-env's highway-fast-v0.
    HighwayFastV0,
    /// One of highway-env's other scenarios, by its id
    /// (`env_highway::scenarios::any::IDS`).
    Scenario(&'static str),
}

impl EnvId {
    /// Every one, in the order `--help` lists them.
    pub fn all() -> Vec<EnvId> {
        let mut all = vec![
            EnvId::Taxi,
            EnvId::Cartpole,
            EnvId::HighwayV0,
            EnvId::HighwayFastV0,
        ];
        all.extend(
            env_highway::scenarios::any::IDS
                .iter()
                .map(|id| EnvId::Scenario(id)),
        );
        all
    }

    /// The name as written on the command line.
    pub fn name(self) -> &'static str {
        match self {
            EnvId::Taxi => "taxi",
            EnvId::Cartpole => "cartpole",
            EnvId::HighwayV0 => "highway-v0",
            EnvId::HighwayFastV0 => "highway-fast-v0",
            EnvId::Scenario(id) => id,
        }
    }

    fn is_highway(self) -> bool {
        matches!(self, EnvId::HighwayV0 | EnvId::HighwayFastV0)
    }
}

impl std::str::FromStr for EnvId {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        let all = EnvId::all();
        all.iter().copied().find(|e| e.name() == s).ok_or_else(|| {
            let names: Vec<&str> = all.iter().map(|e| e.name()).collect();
            format!("unknown env `{s}`: one of {}", names.join(", "))
        })
    }
}

/// A built-in policy, as written on the command line.
#[derive(Debug, Clone, PartialEq)]
pub enum FixedPolicy {
    /// Uniformly random actions.
    Random,
    /// The environment's do-nothing action (highway's IDLE).
    Idle,
    /// This sequence of action indices, the last one repeated; restarted every episode.
    Actions(Vec<usize>),
    /// The tree-search planner of `highway-planner` on copies of the env (highway and scenario envs),
    /// with this budget of env steps per decision, or [`DEFAULT_PLANNER_BUDGET`].
    Planner(Option<usize>),
}

/// The planner's budget \[env steps per decision\] when `planner` names none.
pub const DEFAULT_PLANNER_BUDGET: usize = 100;

impl std::fmt::Display for FixedPolicy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FixedPolicy::Random => f.write_str("random"),
            FixedPolicy::Idle => f.write_str("idle"),
            FixedPolicy::Actions(list) => {
                let list: Vec<String> = list.iter().map(usize::to_string).collect();
                write!(f, "actions:{}", list.join(","))
            }
            FixedPolicy::Planner(None) => f.write_str("planner"),
            FixedPolicy::Planner(Some(budget)) => write!(f, "planner:{budget}"),
        }
    }
}

impl std::str::FromStr for FixedPolicy {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "random" => Ok(FixedPolicy::Random),
            "idle" => Ok(FixedPolicy::Idle),
            "planner" => Ok(FixedPolicy::Planner(None)),
            _ => {
                if let Some(budget) = s.strip_prefix("planner:") {
                    let (lo, hi) = (highway_planner::MIN_BUDGET, highway_planner::MAX_BUDGET);
                    return match budget.trim().parse::<usize>() {
                        Ok(b) if (lo..=hi).contains(&b) => Ok(FixedPolicy::Planner(Some(b))),
                        _ => Err(format!(
                            "`{budget}` in `{s}` is not a planner budget: give env steps per \
                             decision, a whole number from {lo} to {hi}"
                        )),
                    };
                }
                let Some(list) = s.strip_prefix("actions:") else {
                    return Err(format!(
                        "unknown policy `{s}`: use random, idle, actions:A,B,C (action indices) \
                         or planner[:BUDGET] (highway and the scenarios)"
                    ));
                };
                let actions = list
                    .split(',')
                    .map(|a| {
                        a.trim()
                            .parse::<usize>()
                            .map_err(|_| format!("`{a}` in `{s}` is not an action index"))
                    })
                    .collect::<std::result::Result<Vec<_>, _>>()?;
                if actions.is_empty() {
                    return Err("actions: needs at least one action index".into());
                }
                Ok(FixedPolicy::Actions(actions))
            }
        }
    }
}

/// What plays the evaluation episodes.
#[derive(Debug, Clone, PartialEq)]
pub enum EvalPolicy {
    /// A built-in policy.
    Fixed(FixedPolicy),
    /// A saved DQN agent (a `model_seed*` folder of a run), played greedily.
    Agent(PathBuf),
}

/// The most policy steps of one scenario episode in an evaluation: merge has no time limit,
/// and with a target speed of 0 an episode need never end; a capped episode is truncated
/// (it counts in `mean_length` at this many steps).
pub const SCENARIO_EPISODE_CAP: usize = 1_000;

/// The most episodes one evaluation plays.
pub const MAX_EVAL_EPISODES: u64 = 100_000_000;

/// What an evaluation plays, where and how often (the command line's `evaluate`).
#[derive(Debug, Clone, PartialEq)]
pub struct EvaluateOptions {
    /// The environment.
    pub env: EnvId,
    /// The policy.
    pub policy: EvalPolicy,
    /// Pass every action through the safety shield (highway envs).
    pub shield: bool,
    /// Episodes to play, 1 to [`MAX_EVAL_EPISODES`].
    pub episodes: u64,
    /// Seed of the first episode and of the policy's generator.
    pub seed: u64,
    /// An environment config as a JSON object (a highway-env config dict for highway).
    pub config: Option<PathBuf>,
    /// Write an animated GIF of the first episode (highway and scenario envs).
    pub gif: Option<PathBuf>,
}

impl EvaluateOptions {
    /// The policy as the summary names it: as given, or `agent:<folder>`, with `+shield`.
    pub fn policy_text(&self) -> String {
        let text = match &self.policy {
            EvalPolicy::Agent(dir) => format!("agent:{}", dir.display()),
            EvalPolicy::Fixed(p) => p.to_string(),
        };
        if self.shield {
            format!("{text}+shield")
        } else {
            text
        }
    }
}

/// The JSON summary `evaluate` writes.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct EvalSummary {
    /// Environment name.
    pub env: String,
    /// Policy, as given (or `agent:<folder>`, with `+shield` when shielded).
    pub policy: String,
    /// Episodes played.
    pub episodes: usize,
    /// Mean return.
    pub mean_return: f64,
    /// Standard deviation of the return (population).
    pub std_return: f64,
    /// Mean episode length in steps.
    pub mean_length: f64,
    /// Share of episodes that ended in a crash (environments that have crashes).
    pub crash_rate: Option<f64>,
    /// Mean speed over all steps \[m/s\] (environments with a speed).
    pub mean_speed: Option<f64>,
    /// Environment steps per second of wall time, one thread.
    pub steps_per_second: f64,
    /// Share of decisions the safety shield changed (with `--shield`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shield_intervention_rate: Option<f64>,
    /// The planner's mean env steps per decision (with `--policy planner`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub planner_env_steps_per_decision: Option<f64>,
}

impl EvalSummary {
    /// The summary of episodes measured as `m`, played in `seconds`; crash rate and speed
    /// only where the env has them.
    pub fn new(env: &str, policy: &str, m: Measures, seconds: f64, has_crashes: bool) -> Self {
        EvalSummary {
            env: env.into(),
            policy: policy.into(),
            episodes: m.episodes,
            mean_return: m.mean_return,
            std_return: m.std_return,
            mean_length: m.mean_length,
            crash_rate: has_crashes.then_some(m.crash_rate),
            mean_speed: has_crashes.then_some(m.mean_speed),
            steps_per_second: m.steps() / seconds.max(1e-12),
            shield_intervention_rate: None,
            planner_env_steps_per_decision: None,
        }
    }
}

/// A fixed policy over a discrete action space.
#[derive(Debug, Clone)]
struct Fixed<S> {
    policy: FixedPolicy,
    space: S,
    idle: Option<usize>,
    /// Steps since the episode started: the index into an action sequence.
    t: usize,
}

impl<O, S: Space<Item = usize>> Policy<O, usize> for Fixed<S> {
    fn act(&mut self, _obs: &O, rng: &mut Rng) -> usize {
        let a = match &self.policy {
            FixedPolicy::Random => self.space.sample(rng),
            FixedPolicy::Idle => self.idle.expect("checked before the run"),
            FixedPolicy::Actions(list) => list[self.t.min(list.len() - 1)],
            FixedPolicy::Planner(_) => unreachable!("refused by `fixed`"),
        };
        self.t += 1;
        a
    }

    fn episode_start(&mut self) {
        self.t = 0;
    }
}

/// A fixed policy for an env of `space`, refused where it means nothing (or names an
/// action the env does not have).
fn fixed<S: Space<Item = usize>>(
    policy: &FixedPolicy,
    space: S,
    n_actions: usize,
    idle: Option<usize>,
    env: &str,
) -> Result<Fixed<S>> {
    if let FixedPolicy::Planner(_) = policy {
        bail!(
            "policy `planner` searches on copies of the highway env; it is not defined for {env}"
        );
    }
    if *policy == FixedPolicy::Idle && idle.is_none() {
        bail!(
            "policy `idle` is not defined for {env}: it has no do-nothing action; use random or actions:..."
        );
    }
    if let FixedPolicy::Actions(list) = policy
        && let Some(bad) = list.iter().find(|&&a| a >= n_actions)
    {
        bail!(
            "action {bad} does not exist in {env}: its actions are 0 to {}",
            n_actions - 1
        );
    }
    Ok(Fixed {
        policy: policy.clone(),
        space,
        idle,
        t: 0,
    })
}

/// Reads an optional JSON config file as an object.
fn read_config(path: Option<&Path>) -> Result<Map<String, Value>> {
    let Some(path) = path else {
        return Ok(Map::new());
    };
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    match serde_json::from_str(&text).with_context(|| format!("{} is not JSON", path.display()))? {
        Value::Object(map) => Ok(map),
        _ => bail!("{}: the config must be a JSON object", path.display()),
    }
}

/// Plays `episodes` episodes and times only them; returns their measures and the time.
fn timed_play<E, P, O>(
    env: &mut E,
    policy: &mut P,
    args: &EvaluateOptions,
    rng: &mut Rng,
    observer: O,
) -> Result<(Measures, f64)>
where
    E: Env,
    P: EnvPolicy<E> + ?Sized,
    O: StepObserver<E, Record: Measured>,
{
    let started = Instant::now();
    let episodes = play(
        env,
        policy,
        args.episodes as usize,
        args.seed,
        rng,
        observer,
    )?;
    Ok((Measures::of(&episodes), started.elapsed().as_secs_f64()))
}

/// What drives on the highway in `evaluate`: a fixed policy, a saved agent or the planner.
#[derive(Debug, Clone)]
enum Driver {
    Fixed(Fixed<Discrete>),
    Agent(agent_dqn::GreedyPolicy),
    Planner(Box<Planner>),
}

impl EnvPolicy<HighwayEnv> for Driver {
    fn episode_start_in(&mut self, env: &HighwayEnv) {
        match self {
            Driver::Fixed(p) => EnvPolicy::<HighwayEnv>::episode_start_in(p, env),
            Driver::Agent(p) => EnvPolicy::<HighwayEnv>::episode_start_in(p, env),
            Driver::Planner(p) => p.episode_start_in(env),
        }
    }

    fn act_in(&mut self, env: &HighwayEnv, obs: &Vec<f32>, rng: &mut Rng) -> usize {
        match self {
            Driver::Fixed(p) => p.act(obs, rng),
            Driver::Agent(p) => p.act(obs, rng),
            Driver::Planner(p) => p.act_in(env, obs, rng),
        }
    }
}

/// What drives in a scenario in `evaluate`: a fixed policy, the planner or a saved agent.
#[derive(Debug, Clone)]
enum ScenarioDriver {
    Fixed(Fixed<Discrete>),
    Planner(Box<Planner>),
    Agent(agent_dqn::GreedyPolicy),
}

type CappedScenario = rl_core::TimeLimit<env_highway::scenarios::any::AnyScenarioEnv>;

/// The driver plays in a capped env (the evaluation) and in a bare one (the GIF's episode).
macro_rules! drives_in {
    ($($env:ty),*) => {$(
        impl EnvPolicy<$env> for ScenarioDriver {
            fn episode_start_in(&mut self, env: &$env) {
                match self {
                    ScenarioDriver::Fixed(p) => EnvPolicy::<$env>::episode_start_in(p, env),
                    ScenarioDriver::Planner(p) => p.episode_start_in(env),
                    ScenarioDriver::Agent(p) => EnvPolicy::<$env>::episode_start_in(p, env),
                }
            }

            fn act_in(&mut self, env: &$env, obs: &Vec<f32>, rng: &mut Rng) -> usize {
                match self {
                    ScenarioDriver::Fixed(p) => p.act(obs, rng),
                    ScenarioDriver::Planner(p) => p.act_in(env, obs, rng),
                    ScenarioDriver::Agent(p) => p.act(obs, rng),
                }
            }
        }
    )*};
}

drives_in!(CappedScenario, env_highway::scenarios::any::AnyScenarioEnv);

impl Driver {
    /// The planner's mean env steps per decision, for the planner.
    fn planner_steps(&self) -> Option<f64> {
        match self {
            Driver::Planner(p) => Some(p.stats().env_steps_per_decision()),
            _ => None,
        }
    }
}

/// Draws the GIF, if asked for, then plays and times the evaluation episodes; returns
/// their measures and time, and the policy with its statistics.
fn record_and_play<P: EnvPolicy<HighwayEnv> + Clone>(
    env: &mut HighwayEnv,
    mut policy: P,
    args: &EvaluateOptions,
    rng: &mut Rng,
    narrator: &dyn Narrator,
) -> Result<(Measures, f64, P)> {
    if let Some(path) = &args.gif {
        // A copy of the fresh policy with a generator of its own plays the GIF's episode,
        // so that the evaluation is the same with and without it.
        let mut gif_rng = rng_from_seed(args.seed);
        record_gif(
            env,
            &mut policy.clone(),
            args.seed,
            &mut gif_rng,
            path,
            narrator,
        )?;
    }
    let (measures, seconds) = timed_play(env, &mut policy, args, rng, CrashAndSpeed)?;
    Ok((measures, seconds, policy))
}

/// Runs `evaluate` and returns the summary.
pub fn run(args: &EvaluateOptions, narrator: &dyn Narrator) -> Result<EvalSummary> {
    let config = read_config(args.config.as_deref())?;
    let mut rng = rng_from_seed(args.seed);
    let env_name = args.env.name();
    if args.gif.is_some() && !(args.env.is_highway() || matches!(args.env, EnvId::Scenario(_))) {
        bail!("--gif draws the highway and scenario envs' scenes, not {env_name}'s");
    }
    if args.shield && !args.env.is_highway() {
        bail!(
            "--shield guards highway-v0 and highway-fast-v0 agents only: its look-ahead models \
             the straight highway's road and traffic, not {env_name}'s"
        );
    }
    crate::count_within("episodes", args.episodes, MAX_EVAL_EPISODES)?;
    if matches!(args.policy, EvalPolicy::Agent(_)) && args.env == EnvId::Taxi {
        bail!("--agent loads DQN agents (highway, cartpole); a taxi agent is a Q-table");
    }
    let mut shield_rate = None;
    let mut planner_steps = None;
    // Only the evaluation episodes are timed: not building the env, not drawing a GIF.
    let (measures, seconds) = match args.env {
        EnvId::Taxi => {
            let taxi = env_taxi::TaxiConfig {
                is_rainy: take_bool(&config, "is_rainy")?,
                fickle_passenger: take_bool(&config, "fickle_passenger")?,
            };
            reject_unknown(&config, &["is_rainy", "fickle_passenger"], env_name)?;
            let mut env = env_taxi::make(taxi);
            let space = *env.action_space();
            let EvalPolicy::Fixed(policy) = &args.policy else {
                bail!("--agent loads DQN agents (highway, cartpole); a taxi agent is a Q-table");
            };
            let mut policy = fixed(policy, space, space.n, None, env_name)?;
            timed_play(&mut env, &mut policy, args, &mut rng, ())?
        }
        EnvId::Cartpole => {
            let cartpole = env_cartpole::CartPoleConfig {
                sutton_barto_reward: take_bool(&config, "sutton_barto_reward")?,
                ..Default::default()
            };
            reject_unknown(&config, &["sutton_barto_reward"], env_name)?;
            let mut env = env_cartpole::CartPole::new(cartpole);
            let space = *env.action_space();
            let mut policy: Box<dyn Policy<[f32; 4], usize>> = match &args.policy {
                EvalPolicy::Agent(dir) => Box::new(agent_policy(dir, 4, space.n, env_name)?),
                EvalPolicy::Fixed(p) => Box::new(fixed(p, space, space.n, None, env_name)?),
            };
            timed_play(&mut env, &mut *policy, args, &mut rng, ())?
        }
        EnvId::Scenario(id) => {
            // An agent's observation and action come first, the config's keys over them.
            let config = match &args.policy {
                EvalPolicy::Agent(dir) => {
                    let mut with = agent_interface(dir)?;
                    with.extend(config);
                    with
                }
                EvalPolicy::Fixed(_) => config,
            };
            let env = env_highway::scenarios::any::AnyScenarioEnv::new(
                id,
                &Value::Object(config),
                args.seed,
            )?;
            if env.agent_count() > 1 {
                bail!(
                    "{id}'s config gives each of its {} controlled vehicles an action \
                     (MultiAgentAction); evaluate drives one",
                    env.agent_count()
                );
            }
            let idle = env.action_index(env_highway::MetaAction::Idle);
            let n = env.action_count();
            let mut driver = match &args.policy {
                EvalPolicy::Agent(dir) => {
                    env.require_one_controlled("--agent")?;
                    let obs_dim = env.observation_space().flat_dim();
                    ScenarioDriver::Agent(agent_policy(dir, obs_dim, n, env_name)?)
                }
                EvalPolicy::Fixed(FixedPolicy::Planner(budget)) => {
                    env.require_one_controlled("the planner")?;
                    let budget = budget.unwrap_or(DEFAULT_PLANNER_BUDGET);
                    ScenarioDriver::Planner(Box::new(Planner::new(PlannerConfig::with_budget(
                        budget,
                    ))?))
                }
                EvalPolicy::Fixed(p) => {
                    ScenarioDriver::Fixed(fixed(p, Discrete::new(n), n, idle, env_name)?)
                }
            };
            if let Some(path) = &args.gif {
                // A copy of the fresh driver and env, with a generator of its own, plays the
                // GIF's episode, so that the evaluation is the same with and without it.
                let mut gif_rng = rng_from_seed(args.seed);
                crate::rollout::record_scenario_gif(
                    &mut env.clone(),
                    &mut driver.clone(),
                    args.seed,
                    &mut gif_rng,
                    SCENARIO_EPISODE_CAP,
                    path,
                    narrator,
                )?;
            }
            // merge has no time limit, and a target speed of 0 can hold an episode forever:
            // an evaluation caps every episode.
            let mut env = rl_core::TimeLimit::new(env, SCENARIO_EPISODE_CAP);
            let observer = env_highway::scenarios::any::ScenarioDriving;
            let played = timed_play(&mut env, &mut driver, args, &mut rng, observer)?;
            if let ScenarioDriver::Planner(p) = &driver {
                planner_steps = Some(p.stats().env_steps_per_decision());
            }
            played
        }
        EnvId::HighwayV0 | EnvId::HighwayFastV0 => {
            let mut highway = env_highway::HighwayConfig::for_env_id(env_name)?;
            if let EvalPolicy::Agent(dir) = &args.policy {
                highway = with_agent_interface(highway, dir)?;
            }
            let highway = highway.updated(&Value::Object(config))?;
            if highway.action.multi_agent {
                bail!(
                    "{env_name}'s config gives each of its {} controlled vehicles an action \
                     (MultiAgentAction); evaluate drives one",
                    highway.controlled_vehicles
                );
            }
            match &args.policy {
                EvalPolicy::Agent(_) => highway.require_one_controlled("--agent")?,
                EvalPolicy::Fixed(FixedPolicy::Planner(_)) => {
                    highway.require_one_controlled("the planner")?
                }
                EvalPolicy::Fixed(_) => {}
            }
            if args.shield {
                highway.require_one_controlled("the shield")?;
            }
            let mut env = HighwayEnv::new(highway)?;
            let idle = env.action_index(env_highway::MetaAction::Idle);
            let (obs_dim, n) = (env.observation_space().flat_dim(), env.action_space().n);
            let driver = match &args.policy {
                EvalPolicy::Agent(dir) => Driver::Agent(agent_policy(dir, obs_dim, n, env_name)?),
                EvalPolicy::Fixed(FixedPolicy::Planner(budget)) => {
                    let budget = budget.unwrap_or(DEFAULT_PLANNER_BUDGET);
                    Driver::Planner(Box::new(Planner::new(PlannerConfig::with_budget(budget))?))
                }
                EvalPolicy::Fixed(p) => {
                    Driver::Fixed(fixed(p, Discrete::new(n), n, idle, env_name)?)
                }
            };
            if args.shield {
                let shielded = ShieldedPolicy::new(driver, SafetyShield::new(Default::default())?);
                let (measures, seconds, shielded) =
                    record_and_play(&mut env, shielded, args, &mut rng, narrator)?;
                shield_rate = Some(shielded.shield.stats().intervention_rate());
                planner_steps = shielded.policy.planner_steps();
                (measures, seconds)
            } else {
                let (measures, seconds, driver) =
                    record_and_play(&mut env, driver, args, &mut rng, narrator)?;
                planner_steps = driver.planner_steps();
                (measures, seconds)
            }
        }
    };
    let mut summary = EvalSummary::new(
        env_name,
        &args.policy_text(),
        measures,
        seconds,
        args.env.is_highway() || matches!(args.env, EnvId::Scenario(_)),
    );
    summary.shield_intervention_rate = shield_rate;
    summary.planner_env_steps_per_decision = planner_steps;
    Ok(summary)
}

/// The file beside a saved agent that records the env config it was trained on.
pub const AGENT_ENV_FILE: &str = "env.json";

/// The observation and action settings (what the network's inputs and outputs depend on)
/// of the env config saved beside the agent in `dir`; none without one.
fn agent_interface(dir: &Path) -> Result<Map<String, Value>> {
    let path = dir.join(AGENT_ENV_FILE);
    if !path.exists() {
        return Ok(Map::new());
    }
    let saved: Map<String, Value> = serde_json::from_str(&read_sealed_json(&path)?)
        .with_context(|| format!("{} is not a JSON object", path.display()))?;
    Ok(saved
        .into_iter()
        .filter(|(k, _)| k == "observation" || k == "action")
        .collect())
}

/// Takes the observation and action settings (what the network's inputs and outputs
/// depend on) from the env config saved beside the agent, if there is one.
pub fn with_agent_interface(
    config: env_highway::HighwayConfig,
    dir: &Path,
) -> Result<env_highway::HighwayConfig> {
    config
        .updated(&Value::Object(agent_interface(dir)?))
        .with_context(|| {
            format!(
                "reading the observation and action of {}",
                dir.join(AGENT_ENV_FILE).display()
            )
        })
}

/// The greedy policy of the agent saved in `dir`, refused unless its network fits the env.
fn agent_policy(
    dir: &Path,
    obs_dim: usize,
    n_actions: usize,
    env: &str,
) -> Result<agent_dqn::GreedyPolicy> {
    let network = agent_dqn::load_network(dir)
        .with_context(|| format!("loading the agent in {}", dir.display()))?;
    let shape = network.shape();
    if shape.obs_dim != obs_dim || shape.n_actions != n_actions {
        bail!(
            "the agent in {} takes {} inputs and gives {} action values, but {env} with this config \
             has observations of {obs_dim} values and {n_actions} actions; pass the config it was \
             trained with (--config)",
            dir.display(),
            shape.obs_dim,
            shape.n_actions
        );
    }
    Ok(agent_dqn::GreedyPolicy::new(network))
}

fn take_bool(config: &Map<String, Value>, key: &str) -> Result<bool> {
    match config.get(key) {
        None => Ok(false),
        Some(Value::Bool(b)) => Ok(*b),
        Some(v) => bail!("config key `{key}` must be true or false, not {v}"),
    }
}

fn reject_unknown(config: &Map<String, Value>, known: &[&str], env: &str) -> Result<()> {
    if let Some(key) = config.keys().find(|k| !known.contains(&k.as_str())) {
        bail!(
            "unknown config key `{key}` for {env}; the keys are: {}",
            known.join(", ")
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn policies_parse_and_bad_ones_say_why() {
        assert_eq!("random".parse(), Ok(FixedPolicy::Random));
        assert_eq!(
            "actions:1, 3,0".parse(),
            Ok(FixedPolicy::Actions(vec![1, 3, 0]))
        );
        let err = "actions:1,x".parse::<FixedPolicy>().unwrap_err();
        assert!(err.contains("`x`"), "{err}");
        assert!(
            "fast"
                .parse::<FixedPolicy>()
                .unwrap_err()
                .contains("unknown policy `fast`")
        );
    }

    #[test]
    fn the_planner_parses_with_or_without_a_budget_and_a_bad_budget_says_why() {
        assert_eq!("planner".parse(), Ok(FixedPolicy::Planner(None)));
        assert_eq!("planner:400".parse(), Ok(FixedPolicy::Planner(Some(400))));
        assert_eq!(FixedPolicy::Planner(Some(400)).to_string(), "planner:400");
        assert_eq!(FixedPolicy::Planner(None).to_string(), "planner");
        for bad in [
            "planner:",
            "planner:x",
            "planner:4",
            "planner:-5",
            "planner:2000000",
        ] {
            let err = bad.parse::<FixedPolicy>().unwrap_err();
            assert!(
                err.contains("is not a planner budget") && err.contains("5 to 1000000"),
                "{bad}: {err}"
            );
        }
        let mut env = env_taxi::make(env_taxi::TaxiConfig::default());
        let space = *env.action_space();
        env.reset(Some(0));
        let err = fixed(&FixedPolicy::Planner(None), space, space.n, None, "taxi").unwrap_err();
        assert!(err.to_string().contains("not defined for taxi"), "{err}");
    }
}
