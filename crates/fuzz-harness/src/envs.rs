//! Targets that drive the environments: a highway config from JSON, the golden-trace
//! readers, and each env stepped with arbitrary seeds, options and actions.

use env_cartpole::{CartPole, CartPoleConfig, CartPoleVec, KinematicsIntegrator, VecStep};
use env_highway::{HighwayConfig, HighwayEnv};
use env_taxi::TaxiConfig;
use rl_core::{Discrete, Env, Space, Step};
use serde_json::Value;

use crate::Bytes;

/// The most vehicles a target builds a scene with. Larger legal counts are checked by
/// the config's validation (the target parses them) but simulated with fewer vehicles,
/// so that one input stays fast.
const MAX_VEHICLES: usize = 120;
/// The most simulation frames per policy step a target simulates, for the same reason.
const MAX_FRAMES_PER_ACTION: u32 = 30;
/// The most steps one input plays.
const MAX_STEPS: usize = 400;
/// The most highway steps one input plays: a step simulates every vehicle for a
/// second of traffic, and 60 steps are one and a half highway-v0 episodes.
const MAX_HIGHWAY_STEPS: usize = 60;
/// The most steps a scenario input plays (each one of up to 15 frames of a few vehicles).
const MAX_SCENARIO_STEPS: usize = 60;
/// The most vehicles of the highway step target's scenes.
const MAX_STEP_VEHICLES: usize = 40;

/// One step's result, as compared between two plays of the same input.
type Trace = Vec<(Vec<f64>, u64, bool, bool)>;

fn record<O>(step: &Step<O>, values: fn(&O) -> Vec<f64>) -> (Vec<f64>, u64, bool, bool) {
    (
        values(&step.obs),
        step.reward.to_bits(),
        step.terminated,
        step.truncated,
    )
}

/// Whether `obs` lies in `env`'s observation space.
fn in_space<E: Env>(env: &E, obs: &E::Obs) -> bool {
    env.observation_space().contains(obs)
}

/// Resets `env` and checks that its first observation lies in its space.
fn reset_in_space<E: Env>(env: &mut E, seed: Option<u64>) {
    reset_inside(env, seed, in_space::<E>);
}

/// Resets `env` and checks that its first observation passes `inside`.
fn reset_inside<E: Env>(env: &mut E, seed: Option<u64>, inside: fn(&E, &E::Obs) -> bool) {
    let obs = env.reset(seed);
    assert!(inside(env, &obs), "reset left the space");
}

/// Steps `env` at most `max_steps` times with the actions the bytes give, checking
/// what every env promises: an action outside the action space is refused, an accepted
/// one returns an observation inside the observation space (until the episode ends)
/// and a finite reward. A step that ends the episode is followed by a reset unless the
/// next byte asks to step on. Returns what it saw.
fn play<E>(
    env: &mut E,
    max_steps: usize,
    b: &mut Bytes<'_>,
    values: fn(&E::Obs) -> Vec<f64>,
    inside: fn(&E, &E::Obs) -> bool,
) -> Trace
where
    E: Env<Action = usize, ActSpace = Discrete>,
{
    let n_actions = env.action_space().n;
    let mut trace = Trace::new();
    // The episode has ended and has not been reset since.
    let mut over = false;
    let seed = b.u64();
    let mut started = b.u8() & 1 == 0;
    if started {
        reset_inside(env, Some(seed), inside);
    }
    for _ in 0..max_steps {
        if b.is_empty() {
            break;
        }
        let byte = b.u8();
        if byte == u8::MAX {
            reset_inside(env, None, inside);
            (started, over) = (true, false);
            continue;
        }
        // Mostly legal actions, and now and then one past the end.
        let action = byte as usize % (n_actions + 2);
        match env.step(action) {
            Ok(step) => {
                assert!(
                    action < n_actions,
                    "action {action} of {n_actions} accepted"
                );
                // Stepped on past its end, an episode may leave the space, as in
                // Gymnasium (CartPole's cart runs off its bounds).
                assert!(inside(env, &step.obs) || over, "obs left the space");
                assert!(step.reward.is_finite(), "reward {}", step.reward);
                over |= step.done();
                trace.push(record(&step, values));
                if over && b.u8() & 1 == 0 {
                    reset_inside(env, None, inside);
                    over = false;
                }
            }
            Err(rl_core::Error::InvalidAction { .. }) if action >= n_actions => {}
            // Stepping before the first reset is refused, as Gymnasium's `OrderEnforcing`.
            Err(rl_core::Error::NotReset) if !started => {}
            Err(e) => panic!("action {action} of {n_actions} refused: {e}"),
        }
    }
    trace
}

/// Plays the input twice on two fresh envs and checks both plays agree (same seed, same results).
fn play_twice<E>(
    make: impl Fn() -> E,
    max_steps: usize,
    data: &[u8],
    values: fn(&E::Obs) -> Vec<f64>,
) where
    E: Env<Action = usize, ActSpace = Discrete>,
{
    play_twice_inside(make, max_steps, data, values, in_space::<E>);
}

/// [`play_twice`] with its own test of an observation.
fn play_twice_inside<E>(
    make: impl Fn() -> E,
    max_steps: usize,
    data: &[u8],
    values: fn(&E::Obs) -> Vec<f64>,
    inside: fn(&E, &E::Obs) -> bool,
) where
    E: Env<Action = usize, ActSpace = Discrete>,
{
    let first = play(
        &mut make(),
        max_steps,
        &mut Bytes::new(data),
        values,
        inside,
    );
    let second = play(
        &mut make(),
        max_steps,
        &mut Bytes::new(data),
        values,
        inside,
    );
    assert_eq!(first, second, "the same input played twice gave two traces");
}

/// Taxi under its options, stepped through [`env_taxi::make`]'s time limit.
pub fn taxi_step(data: &[u8]) {
    let mut b = Bytes::new(data);
    let flags = b.u8();
    let config = TaxiConfig {
        is_rainy: flags & 1 != 0,
        fickle_passenger: flags & 2 != 0,
    };
    let rest = b.rest();
    play_twice(
        || env_taxi::make(config),
        MAX_STEPS,
        rest,
        |&s| vec![s as f64],
    );
}

fn cartpole_config(flags: u8) -> CartPoleConfig {
    CartPoleConfig {
        sutton_barto_reward: flags & 1 != 0,
        max_episode_steps: (flags & 2 == 0).then_some(500),
        kinematics_integrator: if flags & 4 == 0 {
            KinematicsIntegrator::Euler
        } else {
            KinematicsIntegrator::SemiImplicitEuler
        },
    }
}

/// CartPole under its options; with the 8 flag, its vector env against single envs.
pub fn cartpole_step(data: &[u8]) {
    let mut b = Bytes::new(data);
    let flags = b.u8();
    let config = cartpole_config(flags);
    if flags & 8 == 0 {
        play_twice(
            || CartPole::new(config),
            MAX_STEPS,
            b.rest(),
            |a| a.iter().map(|&x| f64::from(x)).collect(),
        );
    } else {
        vector_matches_single_envs(config, &mut b);
    }
}

/// A vector env of up to eight CartPoles gives what each CartPole alone gives.
fn vector_matches_single_envs(config: CartPoleConfig, b: &mut Bytes<'_>) {
    let n = 1 + (b.u8() % 8) as usize;
    let seed = b.u64();
    let mut vector = CartPoleVec::new(n, config).expect("one to eight envs");
    let mut singles: Vec<CartPole> = (0..n).map(|_| CartPole::new(config)).collect();
    let mut ended = vec![false; n];
    let mut out = VecStep::new(n);
    vector.reset(Some(seed));
    for (i, env) in singles.iter_mut().enumerate() {
        env.reset(Some(seed.wrapping_add(i as u64)));
    }
    for _ in 0..MAX_STEPS / n {
        if b.is_empty() {
            break;
        }
        let actions: Vec<usize> = (0..n).map(|_| (b.u8() % 3) as usize).collect();
        if vector.step(&actions, &mut out).is_err() {
            assert!(
                actions.iter().any(|&a| a > 1),
                "legal actions {actions:?} refused"
            );
            continue;
        }
        assert!(
            actions.iter().all(|&a| a < 2),
            "actions {actions:?} accepted"
        );
        for (i, env) in singles.iter_mut().enumerate() {
            if ended[i] {
                // The vector env resets an env whose episode ended, ignoring its action.
                let obs = env.reset(None);
                assert_eq!(out.obs()[i], obs, "env {i} after its autoreset");
                ended[i] = false;
                continue;
            }
            let step = env.step(actions[i]).expect("a legal action");
            assert_eq!(out.obs()[i], step.obs, "env {i}");
            assert_eq!(out.rewards()[i].to_bits(), step.reward.to_bits(), "env {i}");
            assert_eq!(out.terminated()[i], step.terminated, "env {i}");
            assert_eq!(out.truncated()[i], step.truncated, "env {i}");
            ended[i] = step.done();
        }
    }
}

/// highway-v0 or highway-fast-v0 with one of several observation and action settings, one
/// controlled vehicle or two (the first acting, or each with its action and observation,
/// played through `EachAgent`).
pub fn highway_step(data: &[u8]) {
    let mut b = Bytes::new(data);
    let flags = b.u8();
    let mut config = if flags & 1 == 0 {
        HighwayConfig::highway_fast_v0()
    } else {
        HighwayConfig::highway_v0()
    };
    let mut changes = serde_json::Map::new();
    if flags & 2 != 0 {
        changes.insert(
            "observation".into(),
            serde_json::json!({"type": "OccupancyGrid"}),
        );
    }
    if flags & 128 != 0 {
        changes.insert("observation".into(), small_grayscale(b.u8()));
    }
    if flags & 4 != 0 {
        let (lateral, longitudinal) = [(true, false), (false, true)][(flags as usize >> 3) & 1];
        changes.insert(
            "action".into(),
            serde_json::json!({"type": "DiscreteMetaAction", "lateral": lateral, "longitudinal": longitudinal}),
        );
    }
    let road = b.u8();
    config.lanes_count = 1 + (road % 6) as usize;
    // One controlled vehicle, two with the first acting, or two each acting and observing.
    let agents = road / 6 % 3;
    config.controlled_vehicles = 1 + usize::from(agents > 0);
    if agents == 2 {
        let mut one = |key: &str, default: Value| changes.remove(key).unwrap_or(default);
        let observation = one("observation", serde_json::json!({"type": "Kinematics"}));
        let action = one("action", serde_json::json!({"type": "DiscreteMetaAction"}));
        changes.insert(
            "observation".into(),
            serde_json::json!({"type": "MultiAgentObservation", "observation_config": observation}),
        );
        changes.insert(
            "action".into(),
            serde_json::json!({"type": "MultiAgentAction", "action_config": action}),
        );
    }
    config.vehicles_count = (b.u8() as usize) % (MAX_STEP_VEHICLES + 1);
    config.traffic_check_collisions = flags & 16 != 0;
    config.normalize_reward = flags & 32 == 0;
    config.offroad_terminal = flags & 64 != 0;
    let config = config
        .updated(&Value::Object(changes))
        .expect("a preset with a known observation and action type");
    let rest = b.rest();
    play_twice(
        || EachAgent::new(HighwayEnv::new(config.clone()).expect("a preset builds")),
        MAX_HIGHWAY_STEPS,
        rest,
        |v| v.iter().map(|&x| f64::from(x)).collect(),
    );
}

/// A highway config from JSON: parse it (any size the validation accepts), check that it
/// reads back from its own JSON unchanged, then build the env, reset it and step it a few
/// times. The vehicle count and the frames per step are clamped to the target's caps
/// first (they cost time, not memory); every other size is built as validated, so a
/// size the validation lets through but the machine cannot hold fails the target.
pub fn highway_config(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(value) = serde_json::from_str::<Value>(text) else {
        return;
    };
    let Ok(mut config) = HighwayConfig::from_json(&value) else {
        return;
    };
    let back = HighwayConfig::from_json(&config.to_json()).expect("a config's own JSON reads back");
    assert_eq!(back, config, "the config changed on its way through JSON");
    clamp(&mut config);
    let mut env = HighwayEnv::new(config).expect("a validated config, clamped, builds");
    let n_actions = env.action_space().n;
    reset_in_space(&mut env, Some(text.len() as u64));
    for k in 0..4 {
        let actions = vec![k % n_actions; env.agent_count()];
        let step = env.step_agents(&actions).expect("a legal action");
        assert!(
            env.observation_space().contains(&step.obs),
            "obs left the space"
        );
        assert!(step.reward.is_finite(), "reward {}", step.reward);
        if step.done() {
            break;
        }
    }
    assert!(
        env.step_agents(&vec![n_actions; env.agent_count()])
            .is_err(),
        "an action past the end was accepted"
    );
    assert!(
        env.step_agents(&vec![0; env.agent_count() + 1]).is_err(),
        "an action too many was accepted"
    );
}

/// Brings the vehicle count and the frames per policy step within the target's caps.
fn clamp(config: &mut HighwayConfig) {
    config.vehicles_count = config.vehicles_count.min(MAX_VEHICLES);
    if config.frames_per_action() > MAX_FRAMES_PER_ACTION {
        config.simulation_frequency = config.policy_frequency * MAX_FRAMES_PER_ACTION;
    }
}

/// Each env's golden-trace reader on a JSON document: it may refuse the document,
/// never panic. A highway trace or an intersection episode is replayed only within the
/// target's caps.
pub fn golden(data: &[u8]) {
    let Ok(doc) = serde_json::from_slice::<Value>(data) else {
        return;
    };
    if env_taxi::golden::recognises(&doc) {
        let _ = env_taxi::golden::replay(&doc);
    }
    if env_highway::network_golden::recognises(&doc) {
        let _ = env_highway::network_golden::replay(&doc);
    }
    if env_highway::scenarios::golden::recognises(&doc) {
        let _ = env_highway::scenarios::golden::replay(&doc);
    }
    if env_highway::scenarios::intersection_golden::recognises(&doc) {
        // Within the target's caps on frames per step, as a highway trace.
        let hz = |key: &str| doc["config"][key].as_u64().unwrap_or(1).max(1);
        if hz("simulation_frequency") / hz("policy_frequency") <= u64::from(MAX_FRAMES_PER_ACTION) {
            let _ = env_highway::scenarios::intersection_golden::replay(&doc);
        }
    }
    if env_cartpole::golden::recognises(&doc) {
        let _ = env_cartpole::golden::replay(&doc);
    }
    if env_highway::golden::recognises(&doc) {
        // A trace's scene holds its own vehicles; only its frames per step cost time.
        let within = env_highway::golden::config_of(&doc)
            .is_ok_and(|c| c.frames_per_action() <= MAX_FRAMES_PER_ACTION);
        if within {
            let _ = env_highway::golden::replay(&doc);
        }
    }
}

/// Whether an observation has the space's size and every value within the space's bounds
/// or NaN (what highway-env's pandas gives for a feature a road object does not have).
fn within_or_nan(space: &rl_core::BoxSpace<Vec<f32>>, obs: &[f32]) -> bool {
    obs.len() == space.low().len()
        && obs
            .iter()
            .zip(space.low().iter().zip(space.high()))
            .all(|(x, (lo, hi))| x.is_nan() || (lo <= x && x <= hi))
}

/// A small GrayscaleObservation whose scale and centring a byte varies (some views see
/// nothing of the road, some see the ego at the picture's edge).
fn small_grayscale(byte: u8) -> Value {
    serde_json::json!({
        "type": "GrayscaleObservation",
        "observation_shape": [32, 16],
        "stack_size": 2,
        "weights": [0.2989, 0.587, 0.114],
        "scaling": f64::from(byte % 16) * 0.75,
        "centering_position": [f64::from(byte / 16) / 8.0 - 0.5, 0.5],
    })
}

/// A scenario env (the first byte picks the id; flags of the second: 3 frames per step,
/// a Kinematics observation that sees behind in absolute coordinates, shuffled, or a
/// small GrayscaleObservation) stepped
/// with the actions the rest gives (on the multi-agent ids each number every agent's,
/// through `EachAgent`), twice: observations in the space (NaN where a road
/// object lacks a feature, as highway-env's pandas), finite rewards, an action past the
/// end refused, and the same trace both times.
pub fn scenario_step(data: &[u8]) {
    use env_highway::scenarios::any::{AnyScenarioEnv, IDS};
    let mut b = Bytes::new(data);
    let id = IDS[usize::from(b.u8()) % IDS.len()];
    let flags = b.u8();
    let mut config = serde_json::Map::new();
    if flags & 1 != 0 {
        config.insert("policy_frequency".into(), serde_json::json!(5));
    }
    if flags & 2 != 0 {
        config.insert(
            "observation".into(),
            serde_json::json!({"type": "Kinematics", "absolute": true, "see_behind": true,
                "order": "shuffled", "features": ["presence", "x", "y", "vx", "vy", "heading"]}),
        );
    }
    if flags & 4 != 0 {
        config.insert("observation".into(), small_grayscale(b.u8()));
    }
    let config = Value::Object(config);
    play_twice_inside(
        || {
            EachAgent::new(
                AnyScenarioEnv::new(id, &config, 0).expect("a scenario's defaults, varied, build"),
            )
        },
        MAX_SCENARIO_STEPS,
        b.rest(),
        |v| v.iter().map(|&x| f64::from(x.to_bits())).collect(),
        |env, obs| within_or_nan(env.env.observation_space(), obs),
    );
}

/// An env that takes an action per agent (`MultiAgentAction`).
trait Agents: Env<Obs = Vec<f32>, ObsSpace = rl_core::BoxSpace<Vec<f32>>> {
    /// Actions of one agent.
    fn actions_each(&self) -> usize;
    /// Actions a step takes.
    fn agents(&self) -> usize;
    /// One step with an action per agent.
    fn step_each(&mut self, actions: &[usize]) -> rl_core::Result<Step<Vec<f32>>>;
}

impl Agents for env_highway::scenarios::any::AnyScenarioEnv {
    fn actions_each(&self) -> usize {
        self.action_count()
    }
    fn agents(&self) -> usize {
        self.agent_count()
    }
    fn step_each(&mut self, actions: &[usize]) -> rl_core::Result<Step<Vec<f32>>> {
        self.step_agents(actions)
    }
}

impl Agents for HighwayEnv {
    fn actions_each(&self) -> usize {
        self.action_space().n
    }
    fn agents(&self) -> usize {
        self.agent_count()
    }
    fn step_each(&mut self, actions: &[usize]) -> rl_core::Result<Step<Vec<f32>>> {
        self.step_agents(actions)
    }
}

/// An env whose one action is every agent's: a number whose digits in base `n` (the
/// env's actions) are the agents' actions, the first agent's the lowest; so that the step
/// targets play the multi-agent configs too.
#[derive(Debug, Clone)]
struct EachAgent<E> {
    env: E,
    space: rl_core::Discrete,
}

impl<E: Agents> EachAgent<E> {
    fn new(env: E) -> Self {
        let n = env.actions_each();
        let space = rl_core::Discrete::new(n.pow(env.agents() as u32));
        EachAgent { env, space }
    }
}

impl<E: Agents> Env for EachAgent<E> {
    type Obs = Vec<f32>;
    type Action = usize;
    type ObsSpace = rl_core::BoxSpace<Vec<f32>>;
    type ActSpace = rl_core::Discrete;

    fn observation_space(&self) -> &Self::ObsSpace {
        self.env.observation_space()
    }
    fn action_space(&self) -> &Self::ActSpace {
        &self.space
    }
    fn reset(&mut self, seed: Option<u64>) -> Vec<f32> {
        self.env.reset(seed)
    }
    fn step(&mut self, action: usize) -> rl_core::Result<rl_core::Step<Vec<f32>>> {
        if action >= self.space.n {
            return Err(rl_core::Error::InvalidAction {
                action: action.to_string(),
                space: self.space.to_string(),
            });
        }
        let n = self.env.actions_each();
        let actions: Vec<usize> = (0..self.env.agents() as u32)
            .map(|k| action / n.pow(k) % n)
            .collect();
        self.env.step_each(&actions)
    }
}

/// A scenario env (the first byte picks the id) from a JSON config (the rest), built,
/// read back through its own JSON, reset and stepped.
pub fn scenario_config(data: &[u8]) {
    use env_highway::scenarios::any::{AnyScenarioEnv, IDS};
    let Some((&pick, rest)) = data.split_first() else {
        return;
    };
    let id = IDS[usize::from(pick) % IDS.len()];
    let Ok(text) = std::str::from_utf8(rest) else {
        return;
    };
    let Ok(value) = serde_json::from_str::<Value>(text) else {
        return;
    };
    let Ok(mut env) = AnyScenarioEnv::new(id, &value, text.len() as u64) else {
        return;
    };
    let config = env.config_json();
    let again = AnyScenarioEnv::new(id, &config, 0).expect("a config's own JSON reads back");
    assert_eq!(
        again.config_json(),
        config,
        "the config changed on its way through JSON"
    );
    // The target's caps on work: frames per step, exit's and the intersection's traffic.
    let policy = config["policy_frequency"].as_u64().unwrap_or(1);
    let frames = config["simulation_frequency"].as_u64().unwrap_or(1) / policy.max(1);
    if frames > u64::from(MAX_FRAMES_PER_ACTION) {
        let hz = policy * u64::from(MAX_FRAMES_PER_ACTION);
        env.configure(&serde_json::json!({ "simulation_frequency": hz }))
            .expect("fewer frames per step is a valid config");
    }
    for key in ["vehicles_count", "initial_vehicle_count"] {
        if config[key].as_u64().is_some_and(|n| n > 50) {
            env.configure(&serde_json::json!({ key: 50 }))
                .expect("fewer vehicles is a valid config");
        }
    }
    let obs = env.reset(Some(text.len() as u64));
    assert!(
        within_or_nan(env.observation_space(), &obs),
        "reset left the space"
    );
    let n = env.action_count();
    for k in 0..4 {
        let step = (env.step_agents(&vec![k % n; env.agent_count()])).expect("a legal action");
        assert!(
            within_or_nan(env.observation_space(), &step.obs),
            "obs left the space"
        );
        if step.done() {
            break;
        }
    }
    assert!(env.step(n).is_err(), "an action past the end was accepted");
}
