//! `reproduce highway-planner`: the planner of `highway-planner` over fresh highway-v0
//! evaluation episodes at several budgets, beside always-SLOWER: what exact prediction
//! of the simulator allows, and what each budget costs per decision.
//!
//! [`run`] reads top to bottom: config, seeds, env, the planner at each budget (the
//! episodes split over the cores), the baseline, the table and the checks.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use env_highway::{CrashAndSpeed, Driving, HighwayConfig, HighwayEnv, MetaAction};
use highway_planner::{Planner, PlannerConfig, PlannerStats};
use rl_core::{Env, Episode, FnPolicy, play_episode, rng_from_seed};
use serde::{Deserialize, Serialize};

use crate::highway::parallel::map_on_threads;
use crate::narrate::{Narrator, say};
use crate::report::{Expected, Summary, create_run_dir};
use crate::rollout::{Measures, play};
use crate::seeds;

const EXPECTED: &str = include_str!("../../../data/expected/highway-planner.json");

/// The budgets \[env steps per decision\] `reproduce highway-planner` plays by default: 100
/// env steps take about 8 ms on an idle core (18 ms on this project's loaded 2-core
/// machine), within the 20 ms per decision a planner may take; 200 doubles that.
pub const DEFAULT_BUDGETS: [usize; 3] = [25, 50, 100];

/// The most evaluation episodes per budget.
pub const MAX_EPISODES: u64 = 1_000_000;

/// The options of the planner's run (the command line's `reproduce highway-planner`).
/// [`run`] checks them.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannerOptions {
    /// The run folder.
    pub out: PathBuf,
    /// Seed of the run: the evaluation episodes start at its evaluation seed.
    pub seed: u64,
    /// Evaluation episodes per budget.
    pub episodes: u64,
    /// The budgets in env steps per decision, comma-separated (each 5 to 1,000,000).
    pub budgets: Vec<usize>,
}

impl PlannerOptions {
    /// The command line's defaults with the run folder `out`.
    pub fn new(out: PathBuf) -> Self {
        PlannerOptions {
            out,
            seed: 0,
            episodes: 300,
            budgets: DEFAULT_BUDGETS.to_vec(),
        }
    }
}

/// The planner at one budget over the evaluation episodes.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct BudgetMetrics {
    /// Env steps per decision allowed.
    pub budget: usize,
    /// Return, crash rate, speed, length.
    pub eval: Measures,
    /// Decisions taken.
    pub decisions: u64,
    /// Mean env steps per decision taken.
    pub env_steps_per_decision: f64,
    /// The most env steps one decision took.
    pub max_env_steps: u64,
    /// Decisions that took more env steps than the budget (0 by construction).
    pub decisions_over_budget: u64,
    /// Mean deepest tree level per decision.
    pub mean_depth: f64,
    /// Decisions per second on one core (decisions over the summed thread time).
    pub decisions_per_second: f64,
    /// Milliseconds per decision on one core.
    pub ms_per_decision: f64,
}

/// `metrics` of the run's `summary.json`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct PlannerMetrics {
    /// Evaluation episodes per budget.
    pub episodes: u64,
    /// The reset seed of the first.
    pub first_seed: u64,
    /// Threads the episodes were split over.
    pub threads: usize,
    /// Every budget, in the order given.
    pub budgets: Vec<BudgetMetrics>,
    /// The largest budget's figures (what the checks read).
    pub largest_budget: BudgetMetrics,
    /// Always SLOWER over the same episodes.
    pub always_slower: Measures,
}

/// Plays the episodes from `first_seed` on `threads` threads, each with its own env and a
/// fresh copy of `planner`; the outcomes come back in seed order, the planners' statistics
/// merged, and the summed thread time in seconds.
pub fn play_split(
    config: &HighwayConfig,
    planner: &Planner,
    episodes: u64,
    first_seed: u64,
    threads: usize,
) -> Result<(Vec<Episode<Driving>>, PlannerStats, f64)> {
    config.require_one_controlled("the planner")?;
    let threads = threads.max(1);
    // Job `t` plays episodes t, t + threads, t + 2 threads, ...
    let parts = map_on_threads(threads, threads, |t| {
        let started = Instant::now();
        let mut policy = planner.clone();
        let mut env = HighwayEnv::new(config.clone())?;
        let mut played = Vec::new();
        for k in (t as u64..episodes).step_by(threads) {
            let seed = seeds::nth(first_seed, k);
            let mut rng = rng_from_seed(seed);
            let obs = env.reset(Some(seed));
            let outcome = play_episode(
                &mut env,
                &mut policy,
                obs,
                &mut rng,
                usize::MAX,
                CrashAndSpeed,
            )?;
            played.push((k, outcome));
        }
        let seconds = started.elapsed().as_secs_f64();
        Ok((played, policy.stats().clone(), seconds))
    })?;
    let mut outcomes = Vec::new();
    let mut stats = PlannerStats::default();
    let mut seconds = 0.0;
    for (played, s, secs) in parts {
        outcomes.extend(played);
        stats.merge(&s);
        seconds += secs;
    }
    outcomes.sort_by_key(|(k, _)| *k);
    Ok((
        outcomes.into_iter().map(|(_, o)| o).collect(),
        stats,
        seconds,
    ))
}

/// The table of the run, markdown.
pub fn table(m: &PlannerMetrics) -> String {
    let mut t = format!(
        "highway-v0 defaults, {} evaluation episodes from seed {} per row; decisions per second \
         and milliseconds per decision on one core.\n\n\
         | policy | budget [env steps] | mean return | crash rate | mean speed [m/s] | env steps/decision | mean depth | decisions/s | ms/decision |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
        m.episodes, m.first_seed
    );
    for b in &m.budgets {
        let _ = writeln!(
            t,
            "| planner | {} | {:.2} | {:.3} | {:.2} | {:.1} | {:.2} | {:.0} | {:.2} |",
            b.budget,
            b.eval.mean_return,
            b.eval.crash_rate,
            b.eval.mean_speed,
            b.env_steps_per_decision,
            b.mean_depth,
            b.decisions_per_second,
            b.ms_per_decision
        );
    }
    let s = &m.always_slower;
    let _ = writeln!(
        t,
        "| always SLOWER | - | {:.2} | {:.3} | {:.2} | 0 | - | - | - |",
        s.mean_return, s.crash_rate, s.mean_speed
    );
    t
}

/// Runs `reproduce highway-planner`.
pub fn run(args: &PlannerOptions, narrator: &dyn Narrator) -> Result<Summary<PlannerMetrics>> {
    let started = Instant::now();
    let expected = Expected::parse(EXPECTED, "highway-planner")?;
    crate::count_within("episodes", args.episodes, MAX_EPISODES)?;
    if args.budgets.is_empty() {
        bail!("--budgets needs at least one budget");
    }
    let configs = args
        .budgets
        .iter()
        .map(|&b| {
            let c = PlannerConfig::with_budget(b);
            c.validate().with_context(|| format!("--budgets {b}"))?;
            Ok(c)
        })
        .collect::<Result<Vec<_>>>()?;
    let _lock = create_run_dir(&args.out)?;
    let env_config = HighwayConfig::highway_v0();
    let first_seed = seeds::highway_eval(args.seed);
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    say!(
        narrator,
        "highway-planner: {} episodes per budget from seed {first_seed}, on {threads} threads",
        args.episodes
    );

    let mut budgets = Vec::new();
    for config in configs {
        let planner = Planner::new(config)?;
        let (outcomes, stats, seconds) =
            play_split(&env_config, &planner, args.episodes, first_seed, threads)?;
        let decisions = stats.decisions.max(1) as f64;
        let b = BudgetMetrics {
            budget: config.budget,
            eval: Measures::of(&outcomes),
            decisions: stats.decisions,
            env_steps_per_decision: stats.env_steps_per_decision(),
            max_env_steps: stats.max_env_steps,
            decisions_over_budget: stats.over_budget,
            mean_depth: stats.mean_depth(),
            decisions_per_second: decisions / seconds.max(1e-12),
            ms_per_decision: seconds / decisions * 1e3,
        };
        say!(
            narrator,
            "  budget {:>5}: return {:.2}, crash rate {:.3}, speed {:.2} m/s, {:.1} ms per decision",
            b.budget,
            b.eval.mean_return,
            b.eval.crash_rate,
            b.eval.mean_speed,
            b.ms_per_decision
        );
        budgets.push(b);
    }

    let mut env = HighwayEnv::new(env_config.clone())?;
    let slower = env
        .action_index(MetaAction::Slower)
        .context("highway-v0 has SLOWER")?;
    let mut rng = rng_from_seed(first_seed);
    let always_slower = Measures::of(&play(
        &mut env,
        &mut FnPolicy(|_: &Vec<f32>| slower),
        args.episodes as usize,
        first_seed,
        &mut rng,
        CrashAndSpeed,
    )?);

    let largest_budget = budgets
        .iter()
        .max_by_key(|b| b.budget)
        .cloned()
        .unwrap_or_default();
    let metrics = PlannerMetrics {
        episodes: args.episodes,
        first_seed,
        threads,
        budgets,
        largest_budget,
        always_slower,
    };
    let table = table(&metrics);
    crate::report::conclude(
        &args.out,
        "highway-planner",
        &expected,
        metrics,
        &table,
        started,
        narrator,
    )
}
