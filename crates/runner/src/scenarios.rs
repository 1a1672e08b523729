//! `reproduce scenarios`: uniform random actions, always IDLE and the planner of
//! `highway-planner` on each of highway-env's scenarios beyond highway-v0 (merge,
//! roundabout, exit, two-way, u-turn, the generic ones and the intersection), over the
//! same fresh episodes: return, crash rate, success where the env defines one, arrival on
//! the intersection, speed, length and the cost of a decision. A table highway-env itself has never published.
//!
//! [`run`] reads top to bottom: checks, seeds, then per id the three policies (the
//! planner's episodes split over the cores), the table and the checks.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use env_highway::MetaAction;
use env_highway::scenarios::any::{AnyScenarioEnv, IDS, single_agent_ids};
use highway_planner::{Planner, PlannerConfig, PlannerStats};
use rl_core::{
    Discrete, Env, EnvPolicy, Episode, EpisodeEnd, FnPolicy, Rng, Space, Step, StepObserver,
    TimeLimit, play_episode, rng_from_seed,
};
use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::evaluate::SCENARIO_EPISODE_CAP;
use crate::highway::parallel::map_on_threads;
use crate::narrate::{Narrator, say};
use crate::report::{Expected, Summary, create_run_dir};
use crate::rollout::{Measured, Measures};
use crate::seeds;

const EXPECTED: &str = include_str!("../../../data/expected/scenarios.json");

/// Episodes per id and policy by default, as many as `reproduce highway-planner` plays.
pub const DEFAULT_EPISODES: u64 = 300;

/// The planner's budget by default \[env steps per decision\].
pub const DEFAULT_BUDGET: usize = 100;

/// The most episodes per id and policy.
pub const MAX_EPISODES: u64 = 1_000_000;

/// The options of the run (the command line's `reproduce scenarios`); [`run`] checks them.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenariosOptions {
    /// The run folder.
    pub out: PathBuf,
    /// Seed of the run: the episodes start at its evaluation seed.
    pub seed: u64,
    /// Episodes per id and policy.
    pub episodes: u64,
    /// The planner's budget \[env steps per decision\].
    pub budget: usize,
    /// The ids to play, in order; every scenario id when empty.
    pub ids: Vec<String>,
}

impl ScenariosOptions {
    /// The command line's defaults with the run folder `out`.
    pub fn new(out: PathBuf) -> Self {
        ScenariosOptions {
            out,
            seed: 0,
            episodes: DEFAULT_EPISODES,
            budget: DEFAULT_BUDGET,
            ids: Vec::new(),
        }
    }
}

/// One policy on one id over the run's episodes.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct PolicyMetrics {
    /// Return, crash rate, speed, length.
    pub eval: Measures,
    /// Share of episodes whose last step's `info["is_success"]` holds, where the env
    /// reports one (exit).
    pub success_rate: Option<f64>,
    /// Share of episodes in which the ego arrived (a step's `arrived_reward` term set),
    /// where the env has that term (the intersection).
    pub arrival_rate: Option<f64>,
    /// Episodes cut at the evaluation's cap of [`SCENARIO_EPISODE_CAP`] steps.
    pub capped: usize,
    /// Milliseconds per decision on one core, the env's own step included.
    pub ms_per_decision: f64,
    /// The planner's mean env steps per decision (the planner only).
    pub env_steps_per_decision: Option<f64>,
    /// Decisions that took more env steps than the budget (the planner only; 0 by
    /// construction).
    pub decisions_over_budget: Option<u64>,
}

/// The three policies on one id.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct ScenarioMetrics {
    /// The id.
    pub id: String,
    /// Uniform random actions.
    pub random: PolicyMetrics,
    /// Always IDLE.
    pub idle: PolicyMetrics,
    /// The planner at the run's budget.
    pub planner: PolicyMetrics,
}

/// `metrics` of the run's `summary.json`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct ScenariosMetrics {
    /// Episodes per id and policy.
    pub episodes: u64,
    /// The reset seed of the first.
    pub first_seed: u64,
    /// The planner's budget.
    pub budget: usize,
    /// Threads the planner's episodes were split over.
    pub threads: usize,
    /// Every id, in the order played.
    pub scenarios: Vec<ScenarioMetrics>,
    /// What the checks read: over the ids, the planner's highest crash rate ...
    pub planner_worst_crash_rate: f64,
    /// ... its smallest lead in mean return over the better of random and IDLE ...
    pub planner_least_return_lead: f64,
    /// ... and its decisions over budget, summed.
    pub planner_decisions_over_budget: u64,
}

/// What an episode's observer keeps: crash and speed as every driving env, and the last
/// step's success.
#[derive(Debug, Clone, Copy, Default)]
pub struct Outcome {
    crashed: bool,
    speed_sum: f64,
    success: Option<bool>,
    arrived: Option<bool>,
}

impl Measured for Outcome {
    fn crashed(&self) -> bool {
        self.crashed
    }
    fn speed_sum(&self) -> f64 {
        self.speed_sum
    }
}

#[derive(Debug, Clone, Copy)]
struct Observe;

type Capped = TimeLimit<AnyScenarioEnv>;

impl StepObserver<Capped> for Observe {
    type Record = Outcome;

    fn start(&mut self, _env: &Capped) -> Outcome {
        Outcome::default()
    }

    fn after_step(&mut self, record: &mut Outcome, env: &Capped, _: &usize, _: &Step<Vec<f32>>) {
        let info = env.inner().info();
        record.crashed |= info.crashed;
        record.speed_sum += info.speed;
        record.success = info.is_success;
        if let Some(&(_, term)) = info.rewards.iter().find(|r| r.0 == "arrived_reward") {
            record.arrived = Some(record.arrived.unwrap_or(false) || term > 0.0);
        }
    }
}

/// The metrics of `outcomes`, played in `seconds` of one core.
pub(crate) fn metrics(outcomes: &[Episode<Outcome>], seconds: f64) -> PolicyMetrics {
    let n = outcomes.len().max(1) as f64;
    let successes: Vec<bool> = outcomes.iter().filter_map(|o| o.record.success).collect();
    let arrivals: Vec<bool> = outcomes.iter().filter_map(|o| o.record.arrived).collect();
    let decisions: usize = outcomes.iter().map(|o| o.length).sum();
    PolicyMetrics {
        eval: Measures::of(outcomes),
        success_rate: (!successes.is_empty())
            .then(|| successes.iter().filter(|&&s| s).count() as f64 / n),
        arrival_rate: (!arrivals.is_empty())
            .then(|| arrivals.iter().filter(|&&a| a).count() as f64 / n),
        capped: outcomes
            .iter()
            .filter(|o| o.end == EpisodeEnd::Truncated && o.length >= SCENARIO_EPISODE_CAP)
            .count(),
        ms_per_decision: seconds / decisions.max(1) as f64 * 1e3,
        env_steps_per_decision: None,
        decisions_over_budget: None,
    }
}

/// Plays episodes `k` of `0..episodes` with `k % threads == t` on thread `t`, each with its
/// own capped env of `id` with `config` and a fresh policy from `make`; the outcomes in
/// seed order, the policies, and the summed thread time in seconds.
fn play_split<P: EnvPolicy<Capped> + Send>(
    id: &str,
    config: &serde_json::Value,
    episodes: u64,
    first_seed: u64,
    threads: usize,
    make: impl Fn(&AnyScenarioEnv) -> Result<P> + Sync,
) -> Result<(Vec<Episode<Outcome>>, Vec<P>, f64)> {
    let threads = threads.max(1);
    let parts = map_on_threads(threads, threads, |t| {
        let started = Instant::now();
        let inner = AnyScenarioEnv::new(id, config, first_seed)?;
        let mut policy = make(&inner)?;
        let mut env = TimeLimit::new(inner, SCENARIO_EPISODE_CAP);
        let mut played = Vec::new();
        for k in (t as u64..episodes).step_by(threads) {
            let seed = seeds::nth(first_seed, k);
            // The policy's own draws (random's) come from a generator of the episode.
            let mut rng = rng_from_seed(seed ^ 0x5ce7_a210);
            let obs = env.reset(Some(seed));
            let outcome = play_episode(&mut env, &mut policy, obs, &mut rng, usize::MAX, Observe)?;
            played.push((k, outcome));
        }
        Ok((played, policy, started.elapsed().as_secs_f64()))
    })?;
    let mut outcomes = Vec::new();
    let mut policies = Vec::new();
    let mut seconds = 0.0;
    for (played, policy, secs) in parts {
        outcomes.extend(played);
        policies.push(policy);
        seconds += secs;
    }
    outcomes.sort_by_key(|(k, _)| *k);
    Ok((
        outcomes.into_iter().map(|(_, o)| o).collect(),
        policies,
        seconds,
    ))
}

/// Uniform random actions over the env's action space.
#[derive(Debug, Clone)]
struct Random(Discrete);

impl EnvPolicy<Capped> for Random {
    fn act_in(&mut self, _env: &Capped, _obs: &Vec<f32>, rng: &mut Rng) -> usize {
        self.0.sample(rng)
    }
}

/// A network's greedy policy on `episodes` fresh episodes of `id` with `config` from
/// `first_seed`: the outcomes in seed order and their metrics.
pub(crate) fn play_network(
    id: &str,
    config: &serde_json::Value,
    episodes: u64,
    first_seed: u64,
    threads: usize,
    policy: &agent_dqn::GreedyPolicy,
) -> Result<(Vec<Episode<Outcome>>, PolicyMetrics)> {
    let (outcomes, _, seconds) = play_split(id, config, episodes, first_seed, threads, |_| {
        Ok(policy.clone())
    })?;
    let m = metrics(&outcomes, seconds);
    Ok((outcomes, m))
}

/// The three policies on `id`'s default config, the planner at `budget`.
pub(crate) fn fixed_policies(
    id: &str,
    episodes: u64,
    first_seed: u64,
    threads: usize,
    budget: usize,
) -> Result<ScenarioMetrics> {
    let config = json!({});
    let (outcomes, _, seconds) = play_split(id, &config, episodes, first_seed, threads, |env| {
        Ok(Random(Discrete::new(env.action_count())))
    })?;
    let random = metrics(&outcomes, seconds);
    let (outcomes, _, seconds) = play_split(id, &config, episodes, first_seed, threads, |env| {
        let idle = env
            .action_index(MetaAction::Idle)
            .with_context(|| format!("{id} has no IDLE action"))?;
        Ok(FnPolicy(move |_: &Vec<f32>| idle))
    })?;
    let idle = metrics(&outcomes, seconds);
    let planner_config = PlannerConfig::with_budget(budget);
    let (outcomes, planners, seconds) =
        play_split(id, &config, episodes, first_seed, threads, |_| {
            Ok(Planner::new(planner_config)?)
        })?;
    let mut stats = PlannerStats::default();
    for p in &planners {
        stats.merge(p.stats());
    }
    let mut planner = metrics(&outcomes, seconds);
    planner.env_steps_per_decision = Some(stats.env_steps_per_decision());
    planner.decisions_over_budget = Some(stats.over_budget);
    Ok(ScenarioMetrics {
        id: id.to_string(),
        random,
        idle,
        planner,
    })
}

/// The table of the run, markdown.
pub fn table(m: &ScenariosMetrics) -> String {
    let mut t = format!(
        "Each id with its default config, {} fresh episodes per row from seed {} (the same \
         for every policy), capped at {} steps; the planner at a budget of {} env steps per \
         decision. Milliseconds per decision on one core, the env's step included; success \
         where the env reports it (`info[\"is_success\"]`, exit); arrival where it has an \
         `arrived_reward` term (the intersection).\n\n\
         | id | policy | mean return | crash rate | success rate | arrival rate | mean speed [m/s] | mean length | ms/decision |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
        m.episodes, m.first_seed, SCENARIO_EPISODE_CAP, m.budget
    );
    for s in &m.scenarios {
        for (name, p) in [
            ("random", &s.random),
            ("IDLE", &s.idle),
            ("planner", &s.planner),
        ] {
            let rate = |r: Option<f64>| r.map_or("-".into(), |r| format!("{r:.3}"));
            let (success, arrival) = (rate(p.success_rate), rate(p.arrival_rate));
            let _ = writeln!(
                t,
                "| {} | {name} | {:.2} | {:.3} | {success} | {arrival} | {:.2} | {:.1} | {:.3} |",
                s.id,
                p.eval.mean_return,
                p.eval.crash_rate,
                p.eval.mean_speed,
                p.eval.mean_length,
                p.ms_per_decision
            );
        }
    }
    t
}

/// Runs `reproduce scenarios`.
pub fn run(args: &ScenariosOptions, narrator: &dyn Narrator) -> Result<Summary<ScenariosMetrics>> {
    let started = Instant::now();
    let expected = Expected::parse(EXPECTED, "scenarios")?;
    crate::count_within("episodes", args.episodes, MAX_EPISODES)?;
    PlannerConfig::with_budget(args.budget)
        .validate()
        .with_context(|| format!("--budget {}", args.budget))?;
    let single = single_agent_ids();
    let ids: Vec<&str> = if args.ids.is_empty() {
        single.clone()
    } else {
        args.ids.iter().map(String::as_str).collect()
    };
    for id in &ids {
        if !IDS.contains(id) {
            bail!("unknown scenario `{id}`: one of {}", single.join(", "));
        }
        if !single.contains(id) {
            bail!(
                "`{id}` gives each of its controlled vehicles an action; the policies here \
                 drive one: one of {}",
                single.join(", ")
            );
        }
    }
    let _lock = create_run_dir(&args.out)?;
    let first_seed = seeds::highway_eval(args.seed);
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    say!(
        narrator,
        "scenarios: {} ids, {} episodes per policy from seed {first_seed}, the planner at {} env \
         steps per decision on {threads} threads",
        ids.len(),
        args.episodes,
        args.budget
    );
    let mut scenarios = Vec::new();
    for id in ids {
        let s = fixed_policies(id, args.episodes, first_seed, threads, args.budget)?;
        say!(
            narrator,
            "  {id:<22} return random {:.2}, IDLE {:.2}, planner {:.2} (crash rate {:.3}, {:.1} \
             ms per decision)",
            s.random.eval.mean_return,
            s.idle.eval.mean_return,
            s.planner.eval.mean_return,
            s.planner.eval.crash_rate,
            s.planner.ms_per_decision
        );
        scenarios.push(s);
    }
    let worst_crash = scenarios
        .iter()
        .map(|s| s.planner.eval.crash_rate)
        .fold(0.0, f64::max);
    let least_lead = scenarios
        .iter()
        .map(|s| {
            s.planner.eval.mean_return - s.random.eval.mean_return.max(s.idle.eval.mean_return)
        })
        .fold(f64::INFINITY, f64::min);
    let over_budget = scenarios
        .iter()
        .filter_map(|s| s.planner.decisions_over_budget)
        .sum();
    let metrics = ScenariosMetrics {
        episodes: args.episodes,
        first_seed,
        budget: args.budget,
        threads,
        scenarios,
        planner_worst_crash_rate: worst_crash,
        planner_least_return_lead: least_lead,
        planner_decisions_over_budget: over_budget,
    };
    let table = table(&metrics);
    crate::report::conclude(
        &args.out,
        "scenarios",
        &expected,
        metrics,
        &table,
        started,
        narrator,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::narrate::Silent;

    #[test]
    fn a_short_run_plays_every_policy_on_the_ids_asked_and_tables_them() {
        let dir = std::env::temp_dir().join(format!("scenarios-run-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let args = ScenariosOptions {
            episodes: 2,
            budget: 20,
            ids: vec![
                "merge-v0".into(),
                "exit-v0".into(),
                "intersection-v0".into(),
            ],
            ..ScenariosOptions::new(dir.clone())
        };
        let summary = run(&args, &Silent).unwrap();
        let m = &summary.metrics;
        assert_eq!(m.scenarios.len(), 3);
        for s in &m.scenarios {
            for p in [&s.random, &s.idle, &s.planner] {
                assert_eq!(p.eval.episodes, 2, "{}", s.id);
                assert!(p.eval.mean_length >= 1.0 && p.ms_per_decision > 0.0);
            }
            assert_eq!(s.planner.decisions_over_budget, Some(0));
            assert!(s.planner.env_steps_per_decision.unwrap() <= 20.0);
            // Success is exit's alone, arrival the intersection's.
            assert_eq!(s.random.success_rate.is_some(), s.id == "exit-v0");
            assert_eq!(
                s.random.arrival_rate.is_some(),
                s.id.starts_with("intersection")
            );
        }
        let table = std::fs::read_to_string(dir.join("table.md")).unwrap();
        assert!(table.contains("| merge-v0 | planner |"), "{table}");
        assert!(table.contains("| exit-v0 | IDLE |"), "{table}");
        assert!(table.contains("| intersection-v0 | random |"), "{table}");
        // Two episodes are too few for the checks' 300.
        assert!(!summary.passed);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn an_unknown_id_or_a_bad_budget_is_refused_with_what_is_allowed() {
        let dir = std::env::temp_dir().join(format!("scenarios-bad-{}", std::process::id()));
        let args = ScenariosOptions {
            ids: vec!["intersection-v9".into()],
            ..ScenariosOptions::new(dir.clone())
        };
        let e = run(&args, &Silent).unwrap_err().to_string();
        assert!(
            e.contains("intersection-v9") && e.contains("roundabout-v0"),
            "{e}"
        );
        let two = ScenariosOptions {
            ids: vec!["intersection-multi-agent-v1".into()],
            ..ScenariosOptions::new(dir.clone())
        };
        let e = run(&two, &Silent).unwrap_err().to_string();
        assert!(e.contains("drive one"), "{e}");
        let args = ScenariosOptions {
            budget: 0,
            ..ScenariosOptions::new(dir.clone())
        };
        let e = format!("{:#}", run(&args, &Silent).unwrap_err());
        assert!(e.contains("--budget 0"), "{e}");
        assert!(!dir.exists());
    }
}
