//! `evaluate`: run a fixed policy on an environment and summarise it as JSON.

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use rl_core::{Discrete, Env, Policy, Rng, Space, rng_from_seed};
use serde::Serialize;
use serde_json::{Map, Value};

/// The environments `evaluate` can run.
pub const ENVS: &[&str] = &["taxi", "cartpole", "highway-v0", "highway-fast-v0"];

/// A fixed policy, as written on the command line.
#[derive(Debug, Clone, PartialEq)]
pub enum FixedPolicy {
    /// Uniformly random actions.
    Random,
    /// The environment's do-nothing action (highway's IDLE).
    Idle,
    /// This sequence of action indices, the last one repeated; restarted every episode.
    Actions(Vec<usize>),
}

impl std::str::FromStr for FixedPolicy {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "random" => Ok(FixedPolicy::Random),
            "idle" => Ok(FixedPolicy::Idle),
            _ => {
                let Some(list) = s.strip_prefix("actions:") else {
                    return Err(format!(
                        "unknown policy `{s}`: use random, idle or actions:A,B,C (action indices)"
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

/// The JSON summary `evaluate` writes.
#[derive(Debug, Clone, Serialize)]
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
    /// Mean speed over all steps [m/s] (environments with a speed).
    pub mean_speed: Option<f64>,
    /// Environment steps per second of wall time, one thread.
    pub steps_per_second: f64,
    /// Share of decisions the safety shield changed (with `--shield`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shield_intervention_rate: Option<f64>,
}

/// One finished episode and what the environment said about it.
#[derive(Debug, Clone, Copy, Default)]
pub struct EpisodeOutcome {
    /// Sum of rewards.
    pub episode_return: f64,
    /// Steps.
    pub length: usize,
    /// Whether it ended in a crash.
    pub crashed: bool,
    /// Sum of the speed over its steps (divided by the length for a mean).
    pub speed_sum: f64,
}

/// Plays `episodes` episodes of `policy` on `env`, resetting with `seed`, `seed + 1`, ...;
/// `observe` reads the crash flag and speed after every step (or nothing).
pub fn play<E, P>(
    env: &mut E,
    policy: &mut P,
    episodes: usize,
    seed: u64,
    rng: &mut Rng,
    observe: impl FnMut(&E) -> (bool, f64),
) -> Result<Vec<EpisodeOutcome>>
where
    E: Env,
    P: Policy<E::Obs, E::Action>,
{
    play_with(
        env,
        |_, obs, rng| policy.act(obs, rng),
        episodes,
        seed,
        rng,
        observe,
    )
}

/// [`play`] with the action chosen from the env as well as the observation, for
/// controllers that read the scene (a safety shield around a policy).
pub fn play_with<E: Env>(
    env: &mut E,
    mut choose: impl FnMut(&E, &E::Obs, &mut Rng) -> E::Action,
    episodes: usize,
    seed: u64,
    rng: &mut Rng,
    mut observe: impl FnMut(&E) -> (bool, f64),
) -> Result<Vec<EpisodeOutcome>> {
    (0..episodes as u64)
        .map(|i| {
            let mut obs = env.reset(Some(seed.wrapping_add(i)));
            let mut out = EpisodeOutcome::default();
            loop {
                let action = choose(env, &obs, rng);
                let step = env.step(action)?;
                out.episode_return += step.reward;
                out.length += 1;
                let (crashed, speed) = observe(env);
                out.crashed |= crashed;
                out.speed_sum += speed;
                if step.done() {
                    return Ok(out);
                }
                obs = step.obs;
            }
        })
        .collect()
}

/// Aggregates episodes into the summary.
pub fn summarise(
    env: &str,
    policy: &str,
    outcomes: &[EpisodeOutcome],
    seconds: f64,
    has_crashes: bool,
) -> EvalSummary {
    let n = outcomes.len().max(1) as f64;
    let mean_return = outcomes.iter().map(|o| o.episode_return).sum::<f64>() / n;
    let var = outcomes
        .iter()
        .map(|o| (o.episode_return - mean_return).powi(2))
        .sum::<f64>()
        / n;
    let steps: usize = outcomes.iter().map(|o| o.length).sum();
    EvalSummary {
        env: env.into(),
        policy: policy.into(),
        episodes: outcomes.len(),
        mean_return,
        std_return: var.sqrt(),
        mean_length: steps as f64 / n,
        crash_rate: has_crashes.then(|| outcomes.iter().filter(|o| o.crashed).count() as f64 / n),
        mean_speed: has_crashes
            .then(|| outcomes.iter().map(|o| o.speed_sum).sum::<f64>() / steps.max(1) as f64),
        steps_per_second: steps as f64 / seconds.max(1e-12),
        shield_intervention_rate: None,
    }
}

/// A fixed policy over a discrete action space of `n` actions.
#[derive(Debug)]
struct Fixed<S> {
    policy: FixedPolicy,
    space: S,
    idle: Option<usize>,
    t: usize,
}

impl<O, S: Space<Item = usize>> Policy<O, usize> for Fixed<S> {
    fn act(&mut self, _obs: &O, rng: &mut Rng) -> usize {
        let a = match &self.policy {
            FixedPolicy::Random => self.space.sample(rng),
            FixedPolicy::Idle => self.idle.expect("checked before the run"),
            FixedPolicy::Actions(list) => list[self.t.min(list.len() - 1)],
        };
        self.t += 1;
        a
    }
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

/// Options of `evaluate`.
#[derive(Debug, Clone)]
pub struct EvaluateArgs {
    /// Environment name.
    pub env: String,
    /// The policy.
    pub policy: FixedPolicy,
    /// The policy as written.
    pub policy_text: String,
    /// Episodes.
    pub episodes: usize,
    /// Seed of the first episode and of the policy's generator.
    pub seed: u64,
    /// Optional environment config file.
    pub config: Option<std::path::PathBuf>,
    /// Write an animated GIF of the first episode here (highway only).
    pub gif: Option<std::path::PathBuf>,
    /// A saved DQN agent (a model folder) to play greedily instead of the fixed policy.
    pub agent: Option<std::path::PathBuf>,
    /// Pass every action through the safety shield first (highway only).
    pub shield: bool,
}

/// Runs `evaluate` and returns the summary.
pub fn run(args: &EvaluateArgs) -> Result<EvalSummary> {
    if args.episodes == 0 {
        bail!("--episodes must be at least 1");
    }
    let config = read_config(args.config.as_deref())?;
    let mut rng = rng_from_seed(args.seed);
    if args.gif.is_some() && !args.env.starts_with("highway") {
        bail!("--gif draws highway scenes only, not {}", args.env);
    }
    if args.shield && !args.env.starts_with("highway") {
        bail!(
            "--shield guards highway agents only; {} has no shield",
            args.env
        );
    }
    if args.agent.is_some() && args.env == "taxi" {
        bail!("--agent loads DQN agents (highway, cartpole); a taxi agent is a Q-table");
    }
    let mut shield_rate = None;
    // Only the evaluation episodes are timed: not building the env, not drawing a GIF.
    let ((outcomes, seconds), has_crashes) = match args.env.as_str() {
        "taxi" => {
            let taxi = env_taxi::TaxiConfig {
                is_rainy: take_bool(&config, "is_rainy")?,
                fickle_passenger: take_bool(&config, "fickle_passenger")?,
            };
            reject_unknown(&config, &["is_rainy", "fickle_passenger"], "taxi")?;
            let mut env = env_taxi::make(taxi);
            let mut policy = fixed(&args.policy, *env.action_space(), None, "taxi")?;
            (
                timed(|| {
                    play(
                        &mut env,
                        &mut policy,
                        args.episodes,
                        args.seed,
                        &mut rng,
                        |_| (false, 0.0),
                    )
                })?,
                false,
            )
        }
        "cartpole" => {
            let cartpole = env_cartpole::CartPoleConfig {
                sutton_barto_reward: take_bool(&config, "sutton_barto_reward")?,
                ..Default::default()
            };
            reject_unknown(&config, &["sutton_barto_reward"], "cartpole")?;
            let mut env = env_cartpole::CartPole::new(cartpole);
            let mut policy: Box<dyn Policy<[f32; 4], usize>> = match &args.agent {
                Some(dir) => Box::new(agent_policy(dir, 4, env.action_space().n, &args.env)?),
                None => Box::new(fixed(&args.policy, *env.action_space(), None, "cartpole")?),
            };
            (
                timed(|| {
                    play(
                        &mut env,
                        &mut &mut *policy,
                        args.episodes,
                        args.seed,
                        &mut rng,
                        |_| (false, 0.0),
                    )
                })?,
                false,
            )
        }
        id @ ("highway-v0" | "highway-fast-v0") => {
            let mut highway = env_highway::HighwayConfig::for_env_id(id)?;
            if let Some(dir) = &args.agent {
                highway = with_agent_interface(highway, dir)?;
            }
            let highway = highway.updated(&Value::Object(config))?;
            let mut env = env_highway::HighwayEnv::new(highway)?;
            let idle = env.action_index(env_highway::MetaAction::Idle);
            let (obs_dim, n) = (env.observation_space().flat_dim(), env.action_space().n);
            let make_policy = || -> Result<Box<dyn Policy<Vec<f32>, usize>>> {
                Ok(match &args.agent {
                    Some(dir) => Box::new(agent_policy(dir, obs_dim, n, id)?),
                    None => Box::new(fixed(&args.policy, Discrete::new(n), idle, id)?),
                })
            };
            let mut policy = make_policy()?;
            let mut shield = safety_shield::SafetyShield::new(Default::default())?;
            if let Some(path) = &args.gif {
                let mut gif_policy = make_policy()?;
                let mut gif_shield = safety_shield::SafetyShield::new(Default::default())?;
                let mut gif_rng = rng_from_seed(args.seed);
                record_gif(&mut env, path, args.seed, |env, obs| {
                    let proposed = gif_policy.act(obs, &mut gif_rng);
                    Ok(if args.shield {
                        gif_shield.act(env, proposed)
                    } else {
                        proposed
                    })
                })?;
            }
            let observe = crate::highway::crash_and_speed;
            let played = timed(|| {
                play_with(
                    &mut env,
                    |env, obs, rng| {
                        let proposed = policy.act(obs, rng);
                        if args.shield {
                            shield.act(env, proposed)
                        } else {
                            proposed
                        }
                    },
                    args.episodes,
                    args.seed,
                    &mut rng,
                    observe,
                )
            })?;
            if args.shield {
                shield_rate = Some(shield.stats().intervention_rate());
            }
            (played, true)
        }
        other => bail!("unknown env `{other}`; the envs are: {}", ENVS.join(", ")),
    };
    let mut summary = summarise(
        &args.env,
        &args.policy_text,
        &outcomes,
        seconds,
        has_crashes,
    );
    summary.shield_intervention_rate = shield_rate;
    Ok(summary)
}

/// The file beside a saved agent that records the env config it was trained on.
pub const AGENT_ENV_FILE: &str = "env.json";

/// Takes the observation and action settings (what the network's inputs and outputs
/// depend on) from the env config saved beside the agent, if there is one.
fn with_agent_interface(
    config: env_highway::HighwayConfig,
    dir: &Path,
) -> Result<env_highway::HighwayConfig> {
    let path = dir.join(AGENT_ENV_FILE);
    if !path.exists() {
        return Ok(config);
    }
    let saved = read_config(Some(&path))?;
    let interface: Map<String, Value> = saved
        .into_iter()
        .filter(|(k, _)| k == "observation" || k == "action")
        .collect();
    config
        .updated(&Value::Object(interface))
        .with_context(|| format!("reading the observation and action of {}", path.display()))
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

/// Runs `f` and measures its wall time in seconds.
fn timed<T>(f: impl FnOnce() -> Result<T>) -> Result<(T, f64)> {
    let started = Instant::now();
    let value = f()?;
    Ok((value, started.elapsed().as_secs_f64()))
}

/// Plays one episode from reset seed `seed`, choosing each action with `choose`, and
/// writes every simulation frame into an animated GIF played at real time.
pub fn record_gif(
    env: &mut env_highway::HighwayEnv,
    path: &Path,
    seed: u64,
    mut choose: impl FnMut(&env_highway::HighwayEnv, &Vec<f32>) -> Result<usize>,
) -> Result<()> {
    use env_highway::render::GifRecorder;
    let mut obs = env.reset(Some(seed));
    let mut gif = GifRecorder::new();
    gif.capture(env);
    loop {
        let action = choose(env, &obs)?;
        let step = env.step_with_frames(action, |e| gif.capture(e))?;
        if step.done() {
            break;
        }
        obs = step.obs;
    }
    let fps = f64::from(env.config().simulation_frequency);
    gif.save_gif(path, fps)
        .with_context(|| format!("writing {}", path.display()))?;
    println!("wrote {} frames to {}", gif.len(), path.display());
    Ok(())
}

fn fixed<S: Space<Item = usize>>(
    policy: &FixedPolicy,
    space: S,
    idle: Option<usize>,
    env: &str,
) -> Result<Fixed<S>> {
    if *policy == FixedPolicy::Idle && idle.is_none() {
        bail!(
            "policy `idle` is not defined for {env}: it has no do-nothing action; use random or actions:..."
        );
    }
    Ok(Fixed {
        policy: policy.clone(),
        space,
        idle,
        t: 0,
    })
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
}
