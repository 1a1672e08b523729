//! `reproduce intersection-best`: a network that reads intersection-v0's vehicles as a set
//! (the ego-attention encoder), taught by the planner (DAgger, [`crate::highway::imitation`]),
//! judged on fresh episodes of the env's default dynamics and reward beside the planner,
//! uniform random actions and always IDLE: arrival rate, crash rate, return, speed.
//!
//! [`run`] reads top to bottom: checks, the plan, then per seed the imitation and the
//! saved model (the first seed's with a GIF of an episode and a picture of where it
//! looks), its evaluation, then the fixed policies, the table and the checks.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use agent_dqn::{Dqn, DqnConfig, EgoAttentionShape, Encoder, GreedyPolicy};
use anyhow::{Context, Result, bail};
use env_highway::scenarios::any::{AnyScenarioEnv, default_config};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::highway::imitation::{self, Imitation, ImitationPlan, Labels};
use crate::highway::output::{ATTENTION_PICTURE, scenario_attention_picture};
use crate::highway::runs::best_network;
use crate::narrate::{Narrator, say};
use crate::report::{Expected, Summary, create_run_dir, write_sealed_json};
use crate::scenarios::{PolicyMetrics, fixed_policies, play_network};
use crate::seeds;
use crate::train::EpisodeRecord;

const EXPECTED: &str = include_str!("../../../data/expected/intersection-best.json");

/// The scenario id the run trains and evaluates on.
pub const ID: &str = "intersection-v0";

/// Labels (policy steps of collection) per seed by default.
pub const DEFAULT_LABELS: u64 = 48_000;

/// Fresh evaluation episodes per seed by default (the issue's 3 seeds x 300).
pub const DEFAULT_EVAL_EPISODES: u64 = 300;

/// The most labels per seed.
pub const MAX_LABELS: u64 = 10_000_000;

/// The options of the run (the command line's `reproduce intersection-best`); [`run`]
/// checks them.
#[derive(Debug, Clone, PartialEq)]
pub struct IntersectionOptions {
    /// The run folder.
    pub out: PathBuf,
    /// The first training seed; the seeds are consecutive from it.
    pub seed: u64,
    /// Training seeds.
    pub seeds: u64,
    /// Labels per seed.
    pub labels: u64,
    /// Fresh evaluation episodes per seed, and of each fixed policy.
    pub eval_episodes: u64,
    /// Threads (the collection's episodes and the evaluations are split over them); the
    /// result does not depend on it. All the CPU's by default.
    pub threads: Option<usize>,
    /// `key=value` changes of the network's config or, for a key of [`Imitation`], of the
    /// imitation (as `reproduce highway-best --set`).
    pub overrides: Vec<String>,
    /// `key=value` changes of the env config the network trains and is evaluated on (an
    /// observation of its own; the fixed policies play the default config).
    pub env_overrides: Vec<String>,
    /// Env steps of DQN after the imitation, from the imitated network ([`finetuning`]);
    /// 0 for none.
    pub finetune_steps: u64,
}

impl IntersectionOptions {
    /// The command line's defaults with the run folder `out`.
    pub fn new(out: PathBuf) -> Self {
        IntersectionOptions {
            out,
            seed: 0,
            seeds: 3,
            labels: DEFAULT_LABELS,
            eval_episodes: DEFAULT_EVAL_EPISODES,
            threads: None,
            overrides: Vec::new(),
            env_overrides: Vec::new(),
            finetune_steps: 0,
        }
    }
}

/// The imitation of `intersection-best`: the planner at 100 env steps per decision (the
/// budget of `reproduce scenarios`, 4% crashes and 91% arrivals there) labels the value of
/// every action; it drives a step of round `k` with probability 0.8^k. The safety shield
/// reads highway-v0's road only, so the teacher keeps no margins here.
pub fn imitation() -> Imitation {
    Imitation {
        rounds: 8,
        teacher_budget: 100,
        teacher_share: 0.8,
        updates_per_round: 2_000,
        learning_rate: 5e-4,
        labels: Labels::Values,
        margin_gap: 0.0,
        margin_ttc: 0.0,
        unsafe_penalty: 0.0,
        futures: 1,
    }
}

/// The network: `highway-best`'s, rl-agents' ego attention (embeddings [64, 64], 2 heads,
/// a dueling [64, 64] decoder) over the 9 features per vehicle of [`env_config`]'s
/// observation.
pub fn network() -> DqnConfig {
    DqnConfig {
        encoder: Encoder::EgoAttention(EgoAttentionShape::rl_agents(FEATURES.len())),
        ..best_network()
    }
}

/// The features per vehicle the network reads: intersection-v0's default seven and the
/// direction to the destination (`cos_d`, `sin_d`; the ego's own route, and with
/// `observe_intentions` the others').
pub const FEATURES: [&str; 9] = [
    "presence", "x", "y", "vx", "vy", "cos_h", "sin_h", "cos_d", "sin_d",
];

/// The DQN that fine-tunes the imitated network `network` on the env's own reward: its
/// layers, with the planner's discount (0.8, so that the imitated values are already on
/// the scale of its targets), Double DQN with a Huber loss and prioritized replay, a
/// target network copied every 500 steps, a constant exploration of 5% after 1,000 steps
/// of data.
pub fn finetuning(network: &DqnConfig, steps: u64) -> DqnConfig {
    DqnConfig {
        gamma: 0.8,
        learning_rate: 5e-5,
        learning_starts: 1_000,
        target_update_interval: 500,
        buffer_size: 50_000,
        exploration: agent_dqn::Exploration::Linear {
            start: 0.05,
            end: 0.05,
            fraction: 1.0,
        },
        total_timesteps: steps.max(1),
        ..network.clone()
    }
}

/// The run's changes of intersection-v0's config: its default Kinematics of 15 vehicles
/// (ranges of 100 m and 20 m/s) with [`FEATURES`], the others relative to the ego
/// (`absolute` false) and their intentions observed. In trials of about 6,000 labels
/// (1 seed, 100 episodes) the default observation crashed in 26% of episodes, this one
/// in 14% (`docs/reproduction.md`). The dynamics and the reward are the default.
pub fn env_config() -> Value {
    json!({"observation": {
        "type": "Kinematics", "vehicles_count": 15, "features": FEATURES,
        "features_range": {"x": [-100, 100], "y": [-100, 100], "vx": [-20, 20], "vy": [-20, 20]},
        "absolute": false, "observe_intentions": true, "flatten": false,
    }})
}

/// The env config the network plays: the run's changes, then those of `overrides`
/// (`--env-set`), each key one of the id's config (refused otherwise, with the keys).
fn env_changes(overrides: &[String]) -> Result<Value> {
    let Value::Object(defaults) = default_config(ID)? else {
        bail!("{ID}'s config is not an object")
    };
    let [changes] = crate::overrides::route("--env-set", overrides, [("", &defaults)])?;
    let Value::Object(mut config) = env_config() else {
        bail!("the run's env changes are not an object")
    };
    config.extend(changes);
    Ok(Value::Object(config))
}

/// One seed's training and evaluation.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SeedMetrics {
    /// The training seed.
    pub seed: u64,
    /// Labels gathered.
    pub labels: u64,
    /// The labels at the best validation, whose network is kept.
    pub best_at: u64,
    /// Its mean validation return.
    pub best_validation_return: f64,
    /// Wall time of its training \[s\].
    pub train_seconds: f64,
    /// The kept network on the fresh episodes.
    pub eval: PolicyMetrics,
}

/// `metrics` of the run's `summary.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct IntersectionMetrics {
    /// The scenario id.
    pub id: String,
    /// Its config as played (changes from the default).
    pub env_changes: Value,
    /// The network's config and the imitation, with the run's changes.
    pub dqn: DqnConfig,
    /// See `dqn`.
    pub imitation: Imitation,
    /// Fresh evaluation episodes per seed, from the reset seed `first_eval_seed`.
    pub eval_episodes: u64,
    /// See `eval_episodes`.
    pub first_eval_seed: u64,
    /// Every seed.
    pub per_seed: Vec<SeedMetrics>,
    /// The networks of every seed, their episodes together.
    pub eval: PolicyMetrics,
    /// The network's arrival rate over the planner's.
    pub arrival_share_of_planner: f64,
    /// The fixed policies and the teacher on the same episodes (each seed's).
    pub random: PolicyMetrics,
    /// See `random`.
    pub idle: PolicyMetrics,
    /// See `random`.
    pub planner: PolicyMetrics,
    /// Wall time of all seeds' training \[s\].
    pub train_seconds: f64,
    /// Threads used.
    pub threads: usize,
}

impl IntersectionMetrics {
    /// Labels gathered per second of training, over all seeds.
    pub fn labels_per_second(&self) -> f64 {
        let labels: u64 = self.per_seed.iter().map(|s| s.labels).sum();
        labels as f64 / self.train_seconds.max(1e-9)
    }
}

/// The table of the network beside the fixed policies.
pub fn table(m: &IntersectionMetrics) -> String {
    let rate = |r: Option<f64>| r.map_or("-".into(), |r| format!("{r:.3}"));
    let mut t = format!(
        "{} x {} fresh episodes of {} per row (the network's: each seed's on the same \
         episodes).\n\n\
         | policy | arrival rate | crash rate | mean return | mean speed [m/s] | mean length |\n\
         | --- | --- | --- | --- | --- | --- |\n",
        m.per_seed.len(),
        m.eval_episodes,
        m.id
    );
    let mut row = |name: &str, p: &PolicyMetrics| {
        let _ = writeln!(
            t,
            "| {name} | {} | {:.3} | {:.2} | {:.2} | {:.1} |",
            rate(p.arrival_rate),
            p.eval.crash_rate,
            p.eval.mean_return,
            p.eval.mean_speed,
            p.eval.mean_length
        );
    };
    row("network", &m.eval);
    for s in &m.per_seed {
        row(&format!("network, seed {}", s.seed), &s.eval);
    }
    row("planner (teacher)", &m.planner);
    row("random", &m.random);
    row("IDLE", &m.idle);
    t
}

/// Runs `reproduce intersection-best`.
pub fn run(
    args: &IntersectionOptions,
    narrator: &dyn Narrator,
) -> Result<Summary<IntersectionMetrics>> {
    let started = Instant::now();
    let expected = Expected::parse(EXPECTED, "intersection-best")?;
    crate::count_within("seeds", args.seeds, crate::highway::MAX_SEEDS)?;
    crate::count_within("labels", args.labels, MAX_LABELS)?;
    if args.finetune_steps > 0 {
        crate::count_within("finetune_steps", args.finetune_steps, MAX_LABELS)?;
    }
    crate::count_within(
        "eval_episodes",
        args.eval_episodes,
        crate::MAX_EVAL_EPISODES as u64,
    )?;
    if let Some(n) = args.threads {
        crate::count_within("threads", n, crate::highway::MAX_THREADS)?;
    }
    let (dqn, im) =
        crate::overrides::apply_pair(&network(), &imitation(), "imitation", &args.overrides)?;
    dqn.validate()?;
    let config = env_changes(&args.env_overrides)?;
    let make_env = || AnyScenarioEnv::new(ID, &config, 0);
    let probe = make_env()?;
    let obs_dim: usize = probe.observation_space().shape().iter().product();
    let n_actions = probe.action_count();
    // A network that cannot read the observation is refused before anything is written.
    Dqn::new(dqn.clone(), obs_dim, n_actions)?;
    let episode_steps = imitation::episode_steps(probe.clone());
    let mut plan = ImitationPlan::new(&im, &dqn, args.labels, episode_steps)?;
    plan.margins = None;
    let threads = args.threads.unwrap_or_else(|| {
        std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
    });
    let _lock = create_run_dir(&args.out)?;
    say!(
        narrator,
        "intersection-best: {} seeds, {} labels each ({} rounds of {} episodes), the planner at \
         {} env steps per label, on {threads} threads",
        args.seeds,
        args.labels,
        plan.rounds,
        plan.episodes_per_round,
        im.teacher_budget
    );

    let first_eval_seed = seeds::highway_eval(args.seed);
    let mut per_seed = Vec::new();
    let mut all_eval = Vec::new();
    let mut train_seconds = 0.0;
    for seed in seeds::consecutive(args.seed, args.seeds as usize) {
        let agent = Dqn::new(dqn.clone(), obs_dim, n_actions)?;
        let out = imitation::imitate(
            agent.network().clone(),
            || Ok(make_env()?),
            &plan,
            seed,
            threads,
            None,
            |round, labels, m, secs| {
                say!(
                    narrator,
                    "  seed {seed}, round {}/{}, {labels} labels: validation return {:.2}, \
                     crashes {:.1}% ({secs:.0} s)",
                    round + 1,
                    plan.rounds,
                    m.mean_return,
                    100.0 * m.crash_rate
                );
                Ok(())
            },
        )?;
        let mut kept = out.best.clone();
        let mut seconds = out.seconds;
        if args.finetune_steps > 0 {
            let tuned = finetune(&dqn, &make_env, &kept.network, seed, args.finetune_steps)?;
            seconds += tuned.seconds;
            say!(
                narrator,
                "  seed {seed}, fine-tuned for {} steps: best validation return {:.2} \
                 (imitated: {:.2})",
                args.finetune_steps,
                tuned.best.as_ref().map_or(f64::NAN, |b| b.score),
                kept.score
            );
            if let Some(best) = tuned.best.filter(|b| b.score > kept.score) {
                kept = best;
            }
        }
        train_seconds += seconds;
        let mut agent = agent;
        agent.set_networks(kept.network.clone())?;
        let model_dir = args.out.join(format!("model_seed{seed}"));
        agent.save(&model_dir).context("saving a model")?;
        write_sealed_json(
            &model_dir.join(crate::evaluate::AGENT_ENV_FILE),
            &probe.config_json(),
        )?;
        write_episodes(&args.out, seed, &out.episodes, &out.validations)?;
        if seed == args.seed {
            write_pictures(&args.out, &config, &kept.network, first_eval_seed, narrator)?;
        }
        let (outcomes, eval) = play_network(
            ID,
            &config,
            args.eval_episodes,
            first_eval_seed,
            threads,
            &GreedyPolicy::new(kept.network.clone()),
        )?;
        all_eval.extend(outcomes);
        say!(
            narrator,
            "  seed {seed}: arrivals {:.1}%, crashes {:.1}% over {} fresh episodes",
            100.0 * eval.arrival_rate.unwrap_or(0.0),
            100.0 * eval.eval.crash_rate,
            args.eval_episodes
        );
        per_seed.push(SeedMetrics {
            seed,
            labels: out.labels,
            best_at: kept.step,
            best_validation_return: kept.score,
            train_seconds: seconds,
            eval,
        });
    }
    let eval = crate::scenarios::metrics(&all_eval, 0.0);
    let fixed = fixed_policies(
        ID,
        args.eval_episodes,
        first_eval_seed,
        threads,
        im.teacher_budget,
    )?;
    let share = match (eval.arrival_rate, fixed.planner.arrival_rate) {
        (Some(a), Some(p)) if p > 0.0 => a / p,
        _ => 0.0,
    };
    let metrics = IntersectionMetrics {
        id: ID.into(),
        env_changes: config,
        dqn,
        imitation: im,
        eval_episodes: args.eval_episodes,
        first_eval_seed,
        per_seed,
        eval,
        arrival_share_of_planner: share,
        random: fixed.random,
        idle: fixed.idle,
        planner: fixed.planner,
        train_seconds,
        threads,
    };
    let table = table(&metrics);
    crate::report::conclude(
        &args.out,
        "intersection-best",
        &expected,
        metrics,
        &table,
        started,
        narrator,
    )
}

/// DQN from the imitated `network` for `steps` env steps, validated every 5,000 steps on
/// the imitation's validation episodes (so their scores compare).
fn finetune(
    dqn: &DqnConfig,
    make_env: &(impl Fn() -> env_highway::Result<AnyScenarioEnv> + Sync),
    network: &agent_dqn::QNetwork,
    seed: u64,
    steps: u64,
) -> Result<crate::train::Trained> {
    let plan = crate::train::TrainPlan {
        seeds: seeds::TrainSeeds::highway(seed),
        steps,
        max_episodes: None,
        checkpoint: None,
        context: json!({"experiment": "intersection-best", "finetune": steps}),
        veto_reward: None,
        validation: Some(crate::train::Validation {
            every: 5_000,
            episodes: imitation::ROUND_VALIDATION_EPISODES,
            first_seed: seeds::highway_validation(seed),
        }),
        start_from: Some(network.clone()),
    };
    let hooks = crate::train::Hooks {
        guard: crate::train::NoGuard,
        measure: env_highway::scenarios::any::ScenarioDriving,
        stop: crate::train::NoStop,
    };
    match crate::train::train(
        &finetuning(dqn, steps),
        || Ok(make_env()?),
        &plan,
        hooks,
        &mut crate::train::Unobserved,
    )? {
        crate::train::Outcome::Finished(t) => Ok(*t),
        crate::train::Outcome::Stopped { at } => bail!("fine-tuning stopped at step {at}"),
    }
}

/// The first seed's network on the first evaluation episode: `episode.gif`, and where
/// it looks ([`ATTENTION_PICTURE`], after a few decisions).
fn write_pictures(
    out: &std::path::Path,
    config: &Value,
    network: &agent_dqn::QNetwork,
    seed: u64,
    narrator: &dyn Narrator,
) -> Result<()> {
    let mut env = AnyScenarioEnv::new(ID, config, seed)?;
    crate::rollout::record_scenario_gif(
        &mut env,
        &mut GreedyPolicy::new(network.clone()),
        seed,
        &mut rl_core::rng_from_seed(seed),
        crate::evaluate::SCENARIO_EPISODE_CAP,
        &out.join("episode.gif"),
        narrator,
    )?;
    if let Some(frame) = scenario_attention_picture(ID, config, network, seed)? {
        let path = out.join(ATTENTION_PICTURE);
        frame
            .save_png(&path)
            .with_context(|| format!("writing {}", path.display()))?;
        say!(narrator, "wrote {}", path.display());
    }
    Ok(())
}

/// Seed `seed`'s collected episodes and validations as JSON lines in
/// `metrics_seed<seed>.jsonl`.
fn write_episodes(
    out: &std::path::Path,
    seed: u64,
    episodes: &[EpisodeRecord],
    validations: &[(u64, f64)],
) -> Result<()> {
    let mut lines =
        crate::report::JsonLines::create(&out.join(format!("metrics_seed{seed}.jsonl")))?;
    for e in episodes {
        let mut line = serde_json::to_value(e).context("serialising an episode")?;
        line["seed"] = json!(seed);
        lines.write(&line)?;
    }
    for &(labels, score) in validations {
        lines.write(&json!({"seed": seed, "validation_at": labels, "validation_return": score}))?;
    }
    lines.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::narrate::Silent;

    fn short(dir: &std::path::Path) -> IntersectionOptions {
        IntersectionOptions {
            seeds: 2,
            labels: 40,
            eval_episodes: 3,
            threads: Some(2),
            overrides: vec![
                "rounds=2".into(),
                "teacher_budget=10".into(),
                "updates_per_round=4".into(),
                "hidden_layers=[16]".into(),
                r#"encoder={"EgoAttention":{"features":9,"embedding_layers":[16],"heads":2,"presence_feature":0}}"#.into(),
            ],
            // Small pictures: a debug build encodes a GIF slowly.
            env_overrides: vec!["screen_width=120".into(), "screen_height=120".into()],
            ..IntersectionOptions::new(dir.to_path_buf())
        }
    }

    #[test]
    fn a_short_run_trains_every_seed_saves_its_network_and_tables_it_beside_the_planner() {
        let dir = std::env::temp_dir().join(format!("intersection-run-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let summary = run(&short(&dir), &Silent).unwrap();
        let m = &summary.metrics;
        assert_eq!(
            m.per_seed.iter().map(|s| s.seed).collect::<Vec<_>>(),
            [0, 1]
        );
        for s in &m.per_seed {
            // Rounds of whole episodes, sized for about 40 labels.
            assert!((20..=80).contains(&s.labels), "{}", s.labels);
            assert!(s.best_at > 0 && s.best_at <= s.labels);
            assert_eq!(s.eval.eval.episodes, 3);
            assert!(s.eval.arrival_rate.is_some());
            let dir = dir.join(format!("model_seed{}", s.seed));
            let network = agent_dqn::load_network(&dir).unwrap();
            assert_eq!(network.shape().n_actions, 3, "SLOWER, IDLE, FASTER");
            let env = std::fs::read_to_string(dir.join(crate::evaluate::AGENT_ENV_FILE)).unwrap();
            assert!(env.contains("spawn_probability"), "the whole config: {env}");
        }
        let params = |seed: u64| {
            agent_dqn::load_network(&dir.join(format!("model_seed{seed}")))
                .unwrap()
                .params()
                .to_vec()
        };
        assert_ne!(params(0), params(1), "another seed, another network");
        assert_eq!(m.eval.eval.episodes, 6, "both seeds' episodes pooled");
        for p in [&m.planner, &m.random, &m.idle] {
            assert_eq!(p.eval.episodes, 3);
        }
        assert_eq!(m.dqn.hidden_layers, vec![16]);
        assert_eq!(m.imitation.rounds, 2);
        for picture in ["episode.gif", ATTENTION_PICTURE] {
            let bytes = std::fs::read(dir.join(picture)).unwrap();
            assert!(bytes.len() > 300, "{picture}: {} bytes", bytes.len());
        }
        let table = std::fs::read_to_string(dir.join("table.md")).unwrap();
        assert!(table.contains("| planner (teacher) |"), "{table}");
        assert!(table.contains("| network, seed 1 |"), "{table}");
        // Six episodes are too few for the checks' 900.
        assert!(!summary.passed);

        // `evaluate --agent` plays a saved network, its observation read from env.json
        // (135 values; the default observation has 105), the same as the run's episodes.
        let agent = |seed| crate::evaluate::EvaluateOptions {
            env: ID.parse().unwrap(),
            policy: crate::evaluate::EvalPolicy::Agent(dir.join("model_seed0")),
            shield: false,
            episodes: 3,
            seed,
            config: None,
            gif: None,
        };
        let played = crate::evaluate::run(&agent(m.first_eval_seed), &Silent).unwrap();
        assert_eq!(played.episodes, 3);
        assert_eq!(played.mean_return, m.per_seed[0].eval.eval.mean_return);
        assert_eq!(played.crash_rate, Some(m.per_seed[0].eval.eval.crash_rate));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn fine_tuning_starts_from_the_imitated_network() {
        let config = env_config();
        let make_env = || AnyScenarioEnv::new(ID, &config, 0);
        let dqn = DqnConfig {
            hidden_layers: vec![8],
            encoder: Encoder::Flat,
            ..network()
        };
        // Initialised from seed 0; the fine-tuning's own seed is 5.
        let imitated = Dqn::new(dqn.clone(), 135, 3).unwrap().network().clone();
        let before_updates = finetune(&dqn, &make_env, &imitated, 5, 30).unwrap();
        assert_eq!(before_updates.agent.network().params(), imitated.params());
        let updated = finetune(&dqn, &make_env, &imitated, 5, 1_050).unwrap();
        assert_ne!(updated.agent.network().params(), imitated.params());
        assert!(updated.best.is_some(), "validated at the end");
    }

    #[test]
    fn bad_options_are_refused_naming_the_option_and_what_is_allowed() {
        let dir = std::env::temp_dir().join(format!("intersection-bad-{}", std::process::id()));
        let with = |f: &dyn Fn(&mut IntersectionOptions)| {
            let mut o = short(&dir);
            f(&mut o);
            run(&o, &Silent).unwrap_err().to_string()
        };
        let e = with(&|o| o.seeds = 0);
        assert!(e.contains("seeds = 0") && e.contains("allowed"), "{e}");
        let e = with(&|o| o.labels = 0);
        assert!(e.contains("labels = 0"), "{e}");
        let e = with(&|o| o.overrides.push("teacher_budgt=3".into()));
        assert!(
            e.contains("teacher_budgt") && e.contains("teacher_budget"),
            "{e}"
        );
        let e = with(&|o| o.env_overrides.push("lanes_count=3".into()));
        assert!(
            e.contains("lanes_count") && e.contains("spawn_probability"),
            "{e}"
        );
        let e = with(&|o| {
            o.overrides.push(
                r#"encoder={"EgoAttention":{"features":8,"embedding_layers":[16],"heads":2,"presence_feature":0}}"#.into(),
            )
        });
        assert!(e.contains("135") && e.contains('8'), "{e}");
        assert!(
            !dir.exists(),
            "nothing is written before the options are checked"
        );
    }
}
