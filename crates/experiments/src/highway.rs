//! Experiment 3 of the study: DQN, then Double DQN, then a reshaped reward on highway-env's
//! highway-v0 (its Table 3.1 and Figure 3.3.1), evaluated also in its other traffic
//! configuration (appendix III.2) and against fixed policies.
//!
//! Reads top to bottom: the runs' configs, seeding, envs, agents trained one seed per
//! thread, evaluation, output.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use agent_dqn::{Dqn, DqnConfig, GreedyPolicy};
use anyhow::{Context, Result, bail};
use env_highway::{HighwayConfig, HighwayEnv, MetaAction};
use rl_core::{Discrete, Env, FnPolicy, Policy, RandomPolicy, Rng, rng_from_seed};
use safety_shield::{SafetyShield, ShieldConfig};
use serde::Serialize;
use serde_json::{Value, json};

use crate::evaluate::{EpisodeOutcome, play, play_with, summarise};
use crate::plot::{Series, line_chart};
use crate::progress::TrainProgress;
use crate::report::{Expected, JsonLines, Summary, create_run_dir, write_json};
use crate::tensorboard::EventWriter;
use crate::train::{CheckpointPlan, Outcome, TrainPlan, Trained, Validation, train};

/// Training steps per point of the reward curve.
const CURVE_WINDOW: u64 = 1_000;
/// The study's other configuration (appendix III.2) runs 1000 s episodes; evaluation
/// caps them here so that 100 episodes per seed stay within seconds.
pub const EVAL_CONFIG_DURATION: f64 = 200.0;

/// One highway run: the agent's preset, the env, the budget and the thresholds.
#[derive(Debug, Clone)]
pub struct Run {
    /// The experiment's name.
    pub name: &'static str,
    /// What it reproduces.
    pub about: &'static str,
    /// The agent's hyperparameters.
    pub dqn: DqnConfig,
    /// Changes to highway-v0's defaults for training and evaluation alike (lanes, observation),
    /// as a highway-env config dict.
    pub env_changes: Value,
    /// Further changes for training only (the reward); evaluation also reports the agent
    /// under highway-v0's default reward.
    pub reward_changes: Value,
    /// Training steps (the study's `learn(total_timesteps=...)`).
    pub steps: u64,
    /// Its thresholds (`data/expected/<name>.json`).
    pub expected: &'static str,
    /// Write a GIF of one evaluation episode with and one without the shield.
    pub gifs: bool,
    /// Train with the safety shield (see [`ShieldTraining`]).
    pub shield_training: Option<ShieldTraining>,
    /// Validate the greedy agent every this many steps on validation seeds and keep the
    /// best network, as Stable-Baselines' `EvalCallback` keeps `best_model`.
    pub validate_every: Option<u64>,
}

fn study_dqn(double_q: bool) -> DqnConfig {
    let mut dqn = DqnConfig::stable_baselines2();
    dqn.double_q = double_q;
    dqn
}

/// The study's three runs.
pub fn runs() -> Vec<Run> {
    vec![
        Run {
            name: "highway-dqn",
            expected: include_str!("../../../data/expected/highway-dqn.json"),
            about: "the DQN baseline: stable-baselines defaults (Table 3.1) without double Q, 50,000 steps",
            dqn: study_dqn(false),
            env_changes: json!({"lanes_count": 4}),
            reward_changes: json!({}),
            steps: 50_000,
            gifs: false,
            shield_training: None,
            validate_every: None,
        },
        Run {
            name: "highway-ddqn",
            expected: include_str!("../../../data/expected/highway-ddqn.json"),
            about: "Double DQN, 20,000 steps",
            dqn: study_dqn(true),
            env_changes: json!({"lanes_count": 4}),
            reward_changes: json!({}),
            steps: 20_000,
            gifs: false,
            shield_training: None,
            validate_every: None,
        },
        Run {
            name: "highway-reward",
            expected: include_str!("../../../data/expected/highway-reward.json"),
            about: "Double DQN with collision_reward -5 and reward_speed_range [15, 20], 10,000 steps",
            dqn: study_dqn(true),
            env_changes: json!({"lanes_count": 4}),
            reward_changes: json!({"collision_reward": -5.0, "reward_speed_range": [15.0, 20.0]}),
            steps: 10_000,
            gifs: false,
            shield_training: None,
            validate_every: None,
        },
    ]
}

/// `highway-best`: this project's recommended settings (see `docs/reproduction.md`).
pub fn best() -> Run {
    Run {
        name: "highway-best",
        expected: include_str!("../../../data/expected/highway-best.json"),
        about: "recommended settings: Double DQN, dueling, prioritized replay, discount 0.99, \
                15 vehicles seen front and back with their headings, the shield as a teacher, \
                the best of 8 validations, 40,000 steps",
        dqn: DqnConfig::highway_recommended(),
        env_changes: json!({"lanes_count": 4, "observation": {
            "type": "Kinematics", "vehicles_count": 15, "see_behind": true,
            "features": ["presence", "x", "y", "vx", "vy", "cos_h", "sin_h"]}}),
        reward_changes: json!({}),
        steps: 40_000,
        gifs: true,
        shield_training: Some(ShieldTraining {
            guard: false,
            veto_reward: 0.0,
        }),
        validate_every: Some(VALIDATE_EVERY),
    }
}

/// The safety shield during training.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShieldTraining {
    /// Execute the shield's replacement (`true`), or only judge the agent's proposal
    /// and execute it anyway, as a teacher (`false`).
    pub guard: bool,
    /// Each proposal the shield judges unsafe is also stored as a failing transition
    /// with this reward.
    pub veto_reward: f32,
}

/// Options of `reproduce highway-*`.
#[derive(Debug, Clone)]
pub struct HighwayArgs {
    /// The run folder.
    pub out: PathBuf,
    /// Seed of the first training seed; the others follow it.
    pub seed: u64,
    /// Number of training seeds.
    pub seeds: usize,
    /// Training steps instead of the run's number (for quick runs).
    pub steps: Option<u64>,
    /// Evaluation episodes per seed.
    pub eval_episodes: usize,
    /// `key=value` changes to the agent's preset.
    pub overrides: Vec<String>,
    /// `key=value` changes to the training env's config (highway-env keys, JSON values).
    pub env_overrides: Vec<String>,
    /// Checkpoint every this many steps (0: never).
    pub checkpoint_every: u64,
    /// Continue from the checkpoints in the run folder.
    pub resume: bool,
    /// Stop each seed at its first checkpoint at or after this step, as if interrupted.
    pub stop_after: Option<u64>,
    /// Train with the shield (overrides the run's).
    pub shield_training: Option<ShieldTraining>,
    /// Validate every this many steps and keep the best network (overrides the run's; 0 never).
    pub validate_every: Option<u64>,
}

impl HighwayArgs {
    /// The defaults of the command line for a run folder.
    pub fn new(out: PathBuf) -> Self {
        HighwayArgs {
            out,
            seed: 0,
            seeds: 3,
            steps: None,
            eval_episodes: 100,
            overrides: Vec::new(),
            env_overrides: Vec::new(),
            checkpoint_every: DEFAULT_CHECKPOINT_EVERY,
            resume: false,
            stop_after: None,
            shield_training: None,
            validate_every: None,
        }
    }
}

/// Steps between validations of `highway-best`.
pub const VALIDATE_EVERY: u64 = 5_000;
/// Greedy episodes per validation.
pub const VALIDATION_EPISODES: usize = 30;

/// Steps between checkpoints unless told otherwise.
pub const DEFAULT_CHECKPOINT_EVERY: u64 = 10_000;

/// The evaluation measures of one policy in one configuration.
#[derive(Debug, Clone, Serialize)]
pub struct EvalEntry {
    /// Episodes over all seeds.
    pub episodes: usize,
    /// Mean return.
    pub mean_return: f64,
    /// Standard deviation of the return.
    pub std_return: f64,
    /// Share of episodes ending in a crash.
    pub crash_rate: f64,
    /// Mean speed over all steps [m/s].
    pub mean_speed: f64,
    /// Mean episode length [policy steps].
    pub mean_length: f64,
}

fn entry(outcomes: &[EpisodeOutcome]) -> EvalEntry {
    let s = summarise("", "", outcomes, 1.0, true);
    EvalEntry {
        episodes: s.episodes,
        mean_return: s.mean_return,
        std_return: s.std_return,
        crash_rate: s.crash_rate.unwrap_or_default(),
        mean_speed: s.mean_speed.unwrap_or_default(),
        mean_length: s.mean_length,
    }
}

/// Plays `episodes` episodes of `policy` in `config` from the seeds after `seed`.
fn evaluate_in(
    config: &HighwayConfig,
    policy: &mut impl Policy<Vec<f32>, usize>,
    episodes: usize,
    seed: u64,
) -> Result<Vec<EpisodeOutcome>> {
    let mut env = HighwayEnv::new(config.clone())?;
    let mut rng = rng_from_seed(seed);
    play(&mut env, policy, episodes, seed, &mut rng, crash_and_speed)
}

/// Like [`evaluate_in`], with every action passed through a safety shield first;
/// also returns the share of decisions the shield changed.
fn evaluate_shielded(
    config: &HighwayConfig,
    policy: &mut impl Policy<Vec<f32>, usize>,
    episodes: usize,
    seed: u64,
) -> Result<(Vec<EpisodeOutcome>, f64)> {
    let mut env = HighwayEnv::new(config.clone())?;
    let mut shield = SafetyShield::new(ShieldConfig::default())?;
    let mut rng = rng_from_seed(seed);
    let choose =
        |env: &HighwayEnv, obs: &Vec<f32>, rng: &mut Rng| shield.act(env, policy.act(obs, rng));
    let outcomes = play_with(&mut env, choose, episodes, seed, &mut rng, crash_and_speed)?;
    Ok((outcomes, shield.stats().intervention_rate()))
}

/// The crash flag and the ego's speed after a step.
pub fn crash_and_speed(env: &HighwayEnv) -> (bool, f64) {
    (env.info().crashed, env.info().speed)
}

/// The highway-env config keys that define the reward.
pub const REWARD_KEYS: &[&str] = &[
    "collision_reward",
    "right_lane_reward",
    "high_speed_reward",
    "lane_change_reward",
    "reward_speed_range",
    "normalize_reward",
];

/// Applies `key=value` changes (values as JSON, a bare word as a string) to an env config.
pub fn apply_env_overrides(config: HighwayConfig, overrides: &[String]) -> Result<HighwayConfig> {
    let mut changes = serde_json::Map::new();
    for item in overrides {
        let Some((key, raw)) = item.split_once('=') else {
            bail!("`--env-set {item}`: expected key=value");
        };
        let value =
            serde_json::from_str(raw.trim()).unwrap_or_else(|_| Value::String(raw.trim().into()));
        changes.insert(key.trim().to_string(), value);
    }
    Ok(config.updated(&Value::Object(changes))?)
}

/// Trains the run on every seed (one thread per core), evaluates and writes the run folder.
pub fn run(run: &Run, args: &HighwayArgs) -> Result<Summary> {
    let started = Instant::now();
    let expected = Expected::parse(run.expected, run.name)?;
    if args.seeds == 0 {
        bail!("--seeds must be at least 1");
    }

    // Configs.
    let dqn: DqnConfig = crate::overrides::apply(&run.dqn, &args.overrides)?;
    dqn.validate()?;
    let steps = args.steps.unwrap_or(run.steps);
    // `--env-set` reward keys change training only; the others (observation, traffic) also
    // the evaluation configs, which must show the agent what it was trained to read.
    let (reward_overrides, other_overrides): (Vec<String>, Vec<String>) =
        args.env_overrides.iter().cloned().partition(|item| {
            let key = item
                .split_once('=')
                .map_or(item.as_str(), |(k, _)| k)
                .trim();
            REWARD_KEYS.contains(&key)
        });
    let default_env = apply_env_overrides(
        HighwayConfig::highway_v0().updated(&run.env_changes)?,
        &other_overrides,
    )?;
    let train_env = apply_env_overrides(
        default_env.clone().updated(&run.reward_changes)?,
        &reward_overrides,
    )?;
    let other_env = default_env.clone().updated(&json!({
        "lanes_count": 3, "vehicles_count": 50, "vehicles_density": 1.0, "duration": EVAL_CONFIG_DURATION}))?;
    create_run_dir(&args.out)?;
    let seeds: Vec<u64> = (0..args.seeds as u64).map(|i| args.seed + i).collect();
    write_json(
        &args.out.join("config.json"),
        &json!({"experiment": run.name, "about": run.about, "seeds": seeds, "train_steps": steps,
                "eval_episodes_per_seed": args.eval_episodes, "env": train_env.to_json(),
                "eval_configs": {"default": default_env.to_json(), "study_appendix_iii_2": other_env.to_json()},
                "dqn": dqn, "shield_training": args.shield_training.or(run.shield_training).map(|s| json!({
                    "guard": s.guard, "veto_reward": s.veto_reward})),
                "validate_every": args.validate_every.or(run.validate_every)}),
    )?;

    // Training: the seeds share the cores, each deterministic on its own.
    println!(
        "{}: {} ({} seeds, {steps} steps each)",
        run.name,
        run.about,
        seeds.len()
    );
    let progress = TrainProgress::new(steps * seeds.len() as u64);
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(seeds.len());
    let queue = Mutex::new(seeds.clone());
    let results = Mutex::new(Vec::new());
    let shield_training = args.shield_training.or(run.shield_training);
    let context = json!({"experiment": run.name, "env": train_env.to_json(), "dqn": dqn,
                         "shield_training": shield_training.map(|s| format!("{s:?}"))});
    let plan = |seed: u64| TrainPlan {
        seed,
        steps,
        checkpoint: (args.checkpoint_every > 0).then(|| CheckpointPlan {
            dir: args.out.join("checkpoints").join(format!("seed{seed}")),
            every: args.checkpoint_every,
            resume: args.resume,
            stop_after: args.stop_after,
        }),
        context: context.clone(),
        veto_reward: shield_training.map(|s| s.veto_reward),
        validation: match args.validate_every {
            Some(0) => None,
            Some(every) => Some(every),
            None => run.validate_every,
        }
        .map(|every| Validation {
            every,
            episodes: VALIDATION_EPISODES,
            first_seed: 2_000_000_000 + seed * 10_000,
        }),
    };
    let shield = SafetyShield::new(ShieldConfig::default())?;
    let train_started = Instant::now();
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| {
                loop {
                    // The guard must drop before training: a `while let` on the lock
                    // would hold it through the loop body and run the seeds one by one.
                    let next = queue
                        .lock()
                        .expect("no panics while holding the lock")
                        .pop();
                    let Some(seed) = next else { break };
                    let plan = plan(seed);
                    let mut shield = shield.clone();
                    let result = train(
                        &dqn,
                        || Ok(HighwayEnv::new(train_env.clone())?),
                        |env: &HighwayEnv| env.info().crashed,
                        |env: &HighwayEnv, proposed| match shield_training {
                            None => (proposed, false),
                            Some(ShieldTraining { guard: true, .. }) => {
                                let executed = shield.act(env, proposed);
                                (executed, executed != proposed)
                            }
                            Some(ShieldTraining { guard: false, .. }) => {
                                (proposed, !shield.assess(env, proposed).safe)
                            }
                        },
                        &plan,
                        &progress,
                    );
                    results
                        .lock()
                        .expect("no panics while holding the lock")
                        .push(result);
                }
            });
        }
    });
    let train_seconds = train_started.elapsed().as_secs_f64();
    progress.finish();
    let mut trained = Vec::new();
    for outcome in results.into_inner().expect("threads joined") {
        match outcome? {
            Outcome::Finished(t) => trained.push(*t),
            Outcome::Stopped { at } => bail!(
                "stopped at the checkpoint of step {at}, as --stop-after asked; continue with --resume"
            ),
        }
    }
    trained.sort_by_key(|r| r.seed);
    // With validation, each seed is evaluated with its best-validated network.
    let mut selected_steps = Vec::new();
    for r in &mut trained {
        if let Some(best) = r.best.take() {
            selected_steps.push(best.step);
            r.agent.set_networks(best.network)?;
        }
    }
    let steps_here: u64 = trained.iter().map(|r| r.steps_here).sum();
    println!(
        "trained {} seeds x {steps} steps in {train_seconds:.1} s ({:.0} steps/s over all threads{})",
        trained.len(),
        steps_here as f64 / train_seconds,
        if trained.iter().any(|r| r.resumed_from.is_some()) {
            ", resumed from checkpoints"
        } else {
            ""
        }
    );

    // Evaluation on fresh seeds: the trained config, highway-v0's default reward as a common
    // measure, the study's other traffic configuration, and the fixed policies.
    let eval_seed = |seed: u64| 3_000_000_000 + seed * 100_000;
    let (mut eval, mut eval_default, mut eval_other, mut random, mut idle) =
        (vec![], vec![], vec![], vec![], vec![]);
    let mut eval_per_seed = Vec::new();
    let (mut eval_shielded, mut eval_default_shielded, mut interventions) =
        (vec![], vec![], vec![]);
    let idle_action = HighwayEnv::new(train_env.clone())?
        .action_index(MetaAction::Idle)
        .context("IDLE is always available")?;
    let mut metrics_lines = JsonLines::create(&args.out.join("metrics.jsonl"))?;
    let mut board = EventWriter::create(&args.out.join("tensorboard"), run.name)?;
    for r in &trained {
        for e in &r.episodes {
            let mut line = serde_json::to_value(e).context("serialising an episode")?;
            line["seed"] = json!(r.seed);
            metrics_lines.write(&line)?;
            board.scalar(&format!("seed{}/episode_return", r.seed), e.step, e.ret)?;
            board.scalar(
                &format!("seed{}/episode_length", r.seed),
                e.step,
                e.length as f64,
            )?;
        }
        for &(step, score) in &r.validations {
            board.scalar(&format!("seed{}/validation_return", r.seed), step, score)?;
        }
        let model_dir = args.out.join(format!("model_seed{}", r.seed));
        r.agent.save(&model_dir).context("saving a model")?;
        write_json(
            &model_dir.join(crate::evaluate::AGENT_ENV_FILE),
            &train_env.to_json(),
        )?;
        let mut greedy = GreedyPolicy::new(r.agent.network().clone());
        let s = eval_seed(r.seed);
        let own = evaluate_in(&train_env, &mut greedy, args.eval_episodes, s)?;
        eval_per_seed.push(entry(&own));
        eval.extend(own);
        let (shielded, rate) = evaluate_shielded(&train_env, &mut greedy, args.eval_episodes, s)?;
        eval_shielded.extend(shielded);
        interventions.push(rate);
        eval_default.extend(evaluate_in(
            &default_env,
            &mut greedy,
            args.eval_episodes,
            s,
        )?);
        eval_default_shielded
            .extend(evaluate_shielded(&default_env, &mut greedy, args.eval_episodes, s)?.0);
        eval_other.extend(evaluate_in(&other_env, &mut greedy, args.eval_episodes, s)?);
        random.extend(evaluate_in(
            &train_env,
            &mut RandomPolicy::new(Discrete::new(5)),
            args.eval_episodes,
            s,
        )?);
        idle.extend(evaluate_in(
            &train_env,
            &mut FnPolicy(|_: &Vec<f32>| idle_action),
            args.eval_episodes,
            s,
        )?);
    }
    metrics_lines.finish()?;
    board.finish()?;
    if run.gifs
        && let Some(r) = trained.first()
    {
        write_gifs(&args.out, &train_env, &r.agent, eval_seed(r.seed))?;
    }

    // Output.
    let curves = learning_curves(&trained, steps);
    draw_curves(&args.out.join("reward_curve.svg"), run.name, &curves)?;
    let (first, last) = curve_ends(&curves);
    let mean = mean_curve(&curves);
    let (eval, random, idle) = (entry(&eval), entry(&random), entry(&idle));
    let metrics = json!({
        "mean_curve": mean.iter().map(|&(x, m, lo, hi)| [x, m, lo, hi]).collect::<Vec<_>>(),
        "train_steps": steps,
        "seeds": seeds,
        "train_seconds": train_seconds,
        "train_steps_per_second": steps_here as f64 / train_seconds,
        "train_episodes": trained.iter().map(|r| r.episodes.len()).sum::<usize>(),
        "validations": trained.iter().map(|r| r.validations.clone()).collect::<Vec<_>>(),
        "selected_steps": selected_steps,
        "first_window_mean_return": first,
        "last_window_mean_return": last,
        "learning_gain": last - first,
        "eval": eval,
        "eval_per_seed": eval_per_seed,
        "eval_shielded": entry(&eval_shielded),
        "shield_intervention_rate": interventions.iter().sum::<f64>() / interventions.len() as f64,
        "eval_default_reward": entry(&eval_default),
        "eval_default_reward_shielded": entry(&eval_default_shielded),
        "eval_configs": {"study_appendix_iii_2": entry(&eval_other)},
        "eval_minus_random_return": eval.mean_return - random.mean_return,
        "eval_minus_idle_return": eval.mean_return - idle.mean_return,
        "baselines": {"random": random, "idle": idle},
    });
    let summary = Summary::new(
        run.name,
        &expected,
        metrics,
        started.elapsed().as_secs_f64(),
    );
    write_json(&args.out.join("summary.json"), &summary)?;
    print_table(&summary.metrics);
    summary.print_checks();
    println!("results in {}", args.out.display());
    Ok(summary)
}

/// Evaluation episodes searched for one in which the shield changes an action.
const GIF_SEARCH_EPISODES: u64 = 100;

/// One evaluation episode of the greedy agent, without and with the shield, as GIFs: the
/// first of the evaluation seeds from `seed` in which the shield changes an action (so
/// the two differ), or the first one if it never does.
fn write_gifs(out: &Path, config: &HighwayConfig, agent: &Dqn, seed: u64) -> Result<()> {
    let network = agent.network();
    let mut env = HighwayEnv::new(config.clone())?;
    let mut chosen = seed;
    for s in seed..seed + GIF_SEARCH_EPISODES {
        let mut shield = SafetyShield::new(ShieldConfig::default())?;
        let mut obs = env.reset(Some(s));
        loop {
            let step = env.step(shield.act(&env, network.greedy(&obs)?))?;
            if step.done() {
                break;
            }
            obs = step.obs;
        }
        if shield.stats().interventions > 0 {
            chosen = s;
            break;
        }
    }
    println!("drawing evaluation episode {chosen} with and without the shield");
    for shielded in [false, true] {
        let mut shield = SafetyShield::new(ShieldConfig::default())?;
        let path = out.join(if shielded {
            "episode_shielded.gif"
        } else {
            "episode.gif"
        });
        crate::evaluate::record_gif(&mut env, &path, chosen, |env, obs| {
            let proposed = network.greedy(obs)?;
            Ok(if shielded {
                shield.act(env, proposed)
            } else {
                proposed
            })
        })?;
    }
    Ok(())
}

/// Per seed, the mean training return of the episodes ending in each window of steps.
fn learning_curves(trained: &[Trained], steps: u64) -> Vec<Vec<(f64, f64)>> {
    trained
        .iter()
        .map(|r| {
            (0..steps.div_ceil(CURVE_WINDOW))
                .filter_map(|w| {
                    let (lo, hi) = (w * CURVE_WINDOW, (w + 1) * CURVE_WINDOW);
                    let inside: Vec<f64> = r
                        .episodes
                        .iter()
                        .filter(|e| e.step > lo && e.step <= hi)
                        .map(|e| e.ret)
                        .collect();
                    (!inside.is_empty()).then(|| {
                        (
                            hi.min(steps) as f64,
                            inside.iter().sum::<f64>() / inside.len() as f64,
                        )
                    })
                })
                .collect()
        })
        .collect()
}

/// The mean over seeds of the first and the last point of each curve.
fn curve_ends(curves: &[Vec<(f64, f64)>]) -> (f64, f64) {
    let n = curves.len().max(1) as f64;
    let first = curves
        .iter()
        .filter_map(|c| c.first())
        .map(|p| p.1)
        .sum::<f64>()
        / n;
    let last = curves
        .iter()
        .filter_map(|c| c.last())
        .map(|p| p.1)
        .sum::<f64>()
        / n;
    (first, last)
}

fn draw_curves(path: &Path, name: &str, curves: &[Vec<(f64, f64)>]) -> Result<()> {
    let mut series: Vec<Series> = curves
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let mut s = Series::line(format!("seed {i}"), c.clone(), 0);
            s.faint = true;
            s
        })
        .collect();
    let mean = mean_curve(curves);
    let mut line = Series::line(
        "mean over seeds",
        mean.iter().map(|&(x, m, _, _)| (x, m)).collect(),
        0,
    );
    line.band = mean.iter().map(|&(x, _, lo, hi)| (x, lo, hi)).collect();
    series.push(line);
    line_chart(
        path,
        &format!("{name}: training return per episode (mean per {CURVE_WINDOW} steps)"),
        "training step",
        "episode return",
        &series,
    )
}

/// The mean curve with its lowest and highest seed at each step present in every seed.
pub fn mean_curve(curves: &[Vec<(f64, f64)>]) -> Vec<(f64, f64, f64, f64)> {
    let Some(first) = curves.first() else {
        return Vec::new();
    };
    first
        .iter()
        .filter_map(|&(x, _)| {
            let ys: Vec<f64> = curves
                .iter()
                .filter_map(|c| c.iter().find(|p| p.0 == x).map(|p| p.1))
                .collect();
            (ys.len() == curves.len()).then(|| {
                let mean = ys.iter().sum::<f64>() / ys.len() as f64;
                (
                    x,
                    mean,
                    ys.iter().copied().fold(f64::INFINITY, f64::min),
                    ys.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                )
            })
        })
        .collect()
}

fn print_table(m: &Value) {
    println!(
        "\n{:<38} {:>9} {:>8} {:>8} {:>10} {:>8}",
        "policy / configuration", "episodes", "return", "crash", "speed m/s", "length"
    );
    let row = |name: &str, e: &Value| {
        println!(
            "{name:<38} {:>9} {:>8.2} {:>8.3} {:>10.2} {:>8.1}",
            e["episodes"].as_u64().unwrap_or(0),
            e["mean_return"].as_f64().unwrap_or(f64::NAN),
            e["crash_rate"].as_f64().unwrap_or(f64::NAN),
            e["mean_speed"].as_f64().unwrap_or(f64::NAN),
            e["mean_length"].as_f64().unwrap_or(f64::NAN)
        )
    };
    row("agent, training config", &m["eval"]);
    row("agent with the safety shield", &m["eval_shielded"]);
    row(
        "agent, highway-v0 default reward",
        &m["eval_default_reward"],
    );
    row(
        "agent, 3 lanes / 50 vehicles / 200 s",
        &m["eval_configs"]["study_appendix_iii_2"],
    );
    row("random policy", &m["baselines"]["random"]);
    row("always IDLE", &m["baselines"]["idle"]);
}

/// The measures the study's runs share, one Markdown row per run: own and default-reward
/// return, crash rate, speed, crash rate with the shield and in the other traffic.
pub fn common_measures_table(runs: &[(&str, &Value)]) -> String {
    let mut table = String::from(
        "| run | steps | return (own reward) | return (default reward) | crash rate | mean speed [m/s] | crash rate with shield | 3 lanes, 50 vehicles: crash rate |\n| --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for (name, m) in runs {
        let f = |path: &str| {
            crate::report::lookup(m, path)
                .and_then(Value::as_f64)
                .unwrap_or(f64::NAN)
        };
        table.push_str(&format!(
            "| {name} | {} | {:.2} | {:.2} | {:.3} | {:.2} | {:.3} | {:.3} |\n",
            m["train_steps"],
            f("eval.mean_return"),
            f("eval_default_reward.mean_return"),
            f("eval.crash_rate"),
            f("eval.mean_speed"),
            f("eval_shielded.crash_rate"),
            f("eval_configs.study_appendix_iii_2.crash_rate"),
        ));
    }
    table
}

/// `reproduce highway`: the three runs, each in `<out>/<run>/`, then one figure of their
/// training curves (like the study's Figure 3.3.1) and a table of the measures they share.
pub fn run_all(args: &HighwayArgs) -> Result<Summary> {
    let started = Instant::now();
    create_run_dir(&args.out)?;
    let mut summaries = Vec::new();
    for r in runs() {
        let sub = HighwayArgs {
            out: args.out.join(r.name),
            ..args.clone()
        };
        summaries.push((r.name, run(&r, &sub)?));
        println!();
    }

    let mut series = Vec::new();
    for (colour, (name, summary)) in summaries.iter().enumerate() {
        let curve: Vec<[f64; 4]> = serde_json::from_value(summary.metrics["mean_curve"].clone())
            .context("reading a mean curve")?;
        let mut line = Series::line(*name, curve.iter().map(|p| (p[0], p[1])).collect(), colour);
        line.band = curve.iter().map(|p| (p[0], p[2], p[3])).collect();
        series.push(line);
    }
    line_chart(
        &args.out.join("reward_curves.svg"),
        "highway-v0: training return per episode (mean over seeds, band from lowest to highest seed)",
        "training step",
        "episode return (each run's own reward)",
        &series,
    )?;

    let runs: Vec<(&str, &Value)> = summaries.iter().map(|(n, s)| (*n, &s.metrics)).collect();
    let table = common_measures_table(&runs);
    crate::report::write_atomic(&args.out.join("table.md"), table.as_bytes())?;
    println!("the three runs on a common measure:\n{table}");

    let summary = Summary::combine("highway", &summaries, started.elapsed().as_secs_f64());
    write_json(&args.out.join("summary.json"), &summary)?;
    println!(
        "{}: {} of 3 runs passed their checks; results in {}",
        if summary.passed { "PASSED" } else { "FAILED" },
        summaries.iter().filter(|(_, s)| s.passed).count(),
        args.out.display()
    );
    Ok(summary)
}
