//! Experiment 1 of the study: tabular Q-learning on Taxi-v3 against a random agent
//! (its Tables 1.1 to 1.3 and Figure 1.3.1).
//!
//! Reads top to bottom: config, seeding, env, agent, training loop, evaluation, output.

use std::path::PathBuf;
use std::time::Instant;

use agent_tabular::{
    GreedyPolicy, QLearning, QLearningConfig, QTable, TableStepped, value_iteration,
};
use anyhow::{Context, Result};
use env_taxi::{Taxi, TaxiConfig};
use rl_core::{
    Discrete, Env, Policy, RandomPolicy, Rng, Step, StepObserver, play_episode, rng_from_seed,
};
use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::narrate::{Narrator, say};
use crate::plot::{Series, line_chart, moving_average};
use crate::report::{Expected, JsonLines, Summary, create_run_dir, write_json};
use crate::seeds;

/// The study's Table 1.2: Q-values of state 328 after its training.
pub const STUDY_Q_VALUES_STATE_328: [f64; 6] = [-2.30, -1.97, -2.30, -2.20, -10.36, -8.56];
/// The state of Table 1.2: `encode(3, 1, 2, 0)`, the taxi at row 3, column 1, the passenger
/// waiting at Y (location 2), the destination R (location 0).
pub const STATE_328: usize = 328;
/// The study's Table 1.3, Q-learning agent: penalties per episode, timesteps per trip, reward per move.
pub const STUDY_Q_AGENT: [f64; 3] = [0.0, 12.38, 0.69];
/// The study's Table 1.3, random agent.
pub const STUDY_RANDOM_AGENT: [f64; 3] = [920.45, 2848.14, -3.91];
/// The reward Taxi gives for an illegal pickup or dropoff: what the study counts as a penalty.
const PENALTY_REWARD: f64 = -10.0;
/// Greedy evaluation episodes are cut here (the env has no time limit, as in the study);
/// an optimal trip takes at most 20 steps, so a cut means the policy loops.
const GREEDY_STEP_CAP: usize = 10_000;
/// Random-agent episodes are cut here; the mean trip is about 2,400 steps.
const RANDOM_STEP_CAP: usize = 1_000_000;
/// Episodes per aggregate line of the reward curve and of `metrics.jsonl`.
const BLOCK: usize = 100;

const EXPECTED: &str = include_str!("../../../data/expected/taxi.json");

pub use crate::MAX_EVAL_EPISODES;

/// The options of a Taxi run (the command line's `reproduce taxi`).
#[derive(Debug, Clone, PartialEq)]
pub struct TaxiOptions {
    /// The run folder.
    pub out: PathBuf,
    /// Seed of the training run; evaluation uses seeds derived from it.
    pub seed: u64,
    /// Training episodes (the study's 100,000 unless changed, for smoke runs).
    pub episodes: Option<usize>,
    /// Evaluation episodes per agent (the study's 100), 1 to [`MAX_EVAL_EPISODES`].
    pub eval_episodes: usize,
}

impl TaxiOptions {
    /// The command line's defaults with the run folder `out`.
    pub fn new(out: PathBuf) -> Self {
        TaxiOptions {
            out,
            seed: 0,
            episodes: None,
            eval_episodes: 100,
        }
    }
}

/// `metrics` of the Taxi run's `summary.json`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct TaxiMetrics {
    /// Table 1.3, the trained agent over the evaluation episodes.
    pub q_agent: TripMeasures,
    /// Table 1.3, the random agent over the same episodes.
    pub random_agent: TripMeasures,
    /// The trained agent from every one of the 300 start states.
    pub greedy_all_starts: TripMeasures,
    /// The exact optimum (value iteration) from every start state.
    pub optimal_all_starts: TripMeasures,
    /// Table 1.2: the trained Q-values of state 328.
    pub q_values_state_328: Vec<f64>,
    /// The optimal Q-values of state 328.
    pub optimal_q_values_state_328: Vec<f64>,
    /// The study's Q-values of state 328.
    pub study_q_values_state_328: [f64; 6],
    /// The trained greedy action of state 328.
    pub greedy_action_state_328: usize,
    /// The optimal greedy action of state 328.
    pub optimal_greedy_action_state_328: usize,
    /// The largest gap between trained and optimal Q-values of state 328.
    pub max_abs_error_state_328: f64,
    /// Optimal minus trained mean return over all starts.
    pub greedy_return_gap_to_optimum: f64,
    /// The episode where the reward curve reaches its top.
    pub plateau_episode: usize,
    /// Training episodes.
    pub episodes_trained: usize,
    /// Training steps.
    pub train_steps: u64,
    /// Wall time of training \[s\].
    pub train_seconds: f64,
    /// Training steps per second.
    pub train_steps_per_second: f64,
}

/// One evaluation episode.
#[derive(Debug, Clone, Copy, Serialize)]
struct Trip {
    episode_return: f64,
    length: usize,
    penalties: usize,
    delivered: bool,
}

/// The study's three measures (Table 1.3) over a set of trips.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct TripMeasures {
    /// Mean number of -10 rewards (illegal pickup or dropoff) per episode.
    pub penalties_per_episode: f64,
    /// Mean episode length.
    pub timesteps_per_trip: f64,
    /// Mean over episodes of return / length.
    pub rewards_per_move: f64,
    /// Mean return.
    pub mean_return: f64,
    /// Episodes measured.
    pub episodes: usize,
    /// Episodes cut at the step cap without a delivery.
    pub undelivered: usize,
}

fn measures(trips: &[Trip]) -> TripMeasures {
    let n = trips.len() as f64;
    let mean = |f: &dyn Fn(&Trip) -> f64| trips.iter().map(f).sum::<f64>() / n;
    TripMeasures {
        penalties_per_episode: mean(&|t| t.penalties as f64),
        timesteps_per_trip: mean(&|t| t.length as f64),
        rewards_per_move: mean(&|t| t.episode_return / t.length as f64),
        mean_return: mean(&|t| t.episode_return),
        episodes: trips.len(),
        undelivered: trips.iter().filter(|t| !t.delivered).count(),
    }
}

/// Counts the penalised steps (an illegal pick-up or drop-off) of each episode.
#[derive(Debug)]
struct Penalties;

impl StepObserver<Taxi> for Penalties {
    type Record = usize;
    fn start(&mut self, _env: &Taxi) -> usize {
        0
    }
    fn after_step(&mut self, penalties: &mut usize, _: &Taxi, _: &usize, step: &Step<usize>) {
        *penalties += usize::from(step.reward == PENALTY_REWARD);
    }
}

/// Plays one trip from the env's current state (already reset or set), counting penalties.
fn play(
    env: &mut Taxi,
    first: usize,
    policy: &mut impl Policy<usize, usize>,
    rng: &mut Rng,
    cap: usize,
) -> Result<Trip> {
    let out = play_episode(env, policy, first, rng, cap, Penalties)?;
    Ok(Trip {
        episode_return: out.episode_return,
        length: out.length,
        penalties: out.record,
        delivered: out.terminated(),
    })
}

/// Evaluates `policy` over `episodes` episodes from `first_seed`, each reset with its own seed.
fn evaluate(
    policy: &mut impl Policy<usize, usize>,
    first_seed: u64,
    episodes: usize,
    rng: &mut Rng,
    cap: usize,
) -> Result<Vec<Trip>> {
    let mut env = Taxi::new(TaxiConfig::default());
    seeds::consecutive(first_seed, episodes)
        .map(|seed| {
            let first = env.reset(Some(seed));
            play(&mut env, first, policy, rng, cap)
        })
        .collect()
}

/// Evaluates `policy` once from every one of the 300 start states.
fn evaluate_all_starts(policy: &mut impl Policy<usize, usize>, rng: &mut Rng) -> Result<Vec<Trip>> {
    let mut env = Taxi::new(TaxiConfig::default());
    let starts = env.initial_states().to_vec();
    starts
        .into_iter()
        .map(|s| {
            env.set_state(s).context("setting a start state")?;
            play(&mut env, s, policy, rng, GREEDY_STEP_CAP)
        })
        .collect()
}

/// Trains, evaluates, compares with the study and writes the run folder.
pub fn run(args: &TaxiOptions, narrator: &dyn Narrator) -> Result<Summary<TaxiMetrics>> {
    let started = Instant::now();
    let expected = Expected::parse(EXPECTED, "taxi")?;

    // Config and seeding.
    let mut config = QLearningConfig::study_taxi();
    if let Some(episodes) = args.episodes {
        config.episodes = episodes;
    }
    config.validate()?;
    crate::count_within("eval_episodes", args.eval_episodes, MAX_EVAL_EPISODES)?;
    let _lock = create_run_dir(&args.out)?;
    write_json(
        &args.out.join("config.json"),
        &json!({"experiment": "taxi", "seed": args.seed, "eval_episodes": args.eval_episodes,
                "env": {"id": "Taxi-v3", "time_limit": null}, "q_learning": config}),
    )?;
    let (train_seed, eval_seed, first_eval_episode) = seeds::taxi(args.seed);
    let mut agent_rng = rng_from_seed(train_seed);
    let mut eval_rng = rng_from_seed(eval_seed);

    // Env (unwrapped: no 200-step limit, as the study's code) and agent.
    let mut env = TableStepped::new(Taxi::new(TaxiConfig::default()))?;
    let mut learner = QLearning::new(config.clone(), QTable::zeros(500, 6, "Taxi-v3"));

    // Training loop.
    say!(
        narrator,
        "Taxi-v3: training Q-learning for {} episodes (study: Table 1.1)",
        config.episodes
    );
    let progress = narrator.progress(config.episodes as u64, "episodes");
    let mut returns = Vec::with_capacity(config.episodes);
    let mut metrics = JsonLines::create(&args.out.join("metrics.jsonl"))?;
    let (mut block_return, mut block_length, mut block_delta) = (0.0, 0usize, 0f64);
    let train_started = Instant::now();
    for episode in 0..config.episodes {
        let seed = (episode == 0).then_some(args.seed);
        let s = learner.train_episode_on_table(&mut env, seed, &mut agent_rng)?;
        returns.push(s.episode_return);
        block_return += s.episode_return;
        block_length += s.length;
        block_delta = block_delta.max(s.max_delta);
        if (episode + 1) % BLOCK == 0 || episode + 1 == config.episodes {
            let n = (episode % BLOCK + 1) as f64;
            metrics.write(&json!({
                "episode": episode + 1, "mean_return": block_return / n, "mean_length": block_length as f64 / n,
                "epsilon": s.epsilon, "max_delta": block_delta, "steps": learner.steps_done()}))?;
            (block_return, block_length, block_delta) = (0.0, 0, 0.0);
            progress.advance((episode % BLOCK + 1) as u64);
        }
    }
    let train_seconds = train_started.elapsed().as_secs_f64();
    progress.finish();
    metrics.finish()?;
    let train_steps = learner.steps_done();
    let steps_per_second = train_steps as f64 / train_seconds;
    say!(
        narrator,
        "trained {} episodes, {train_steps} steps in {train_seconds:.3} s ({:.1} M steps/s)",
        config.episodes,
        steps_per_second / 1e6
    );

    // Evaluation: the study's 100 episodes per agent, on fresh seeds, then all 300 starts.
    let table = learner.into_table();
    table.save(&args.out.join("q_table.json"))?;
    let q_agent = measures(&evaluate(
        &mut GreedyPolicy::new(&table),
        first_eval_episode,
        args.eval_episodes,
        &mut eval_rng,
        GREEDY_STEP_CAP,
    )?);
    let mut random = RandomPolicy::new(Discrete::new(6));
    let random_agent = measures(&evaluate(
        &mut random,
        first_eval_episode,
        args.eval_episodes,
        &mut eval_rng,
        RANDOM_STEP_CAP,
    )?);
    let greedy_all = measures(&evaluate_all_starts(
        &mut GreedyPolicy::new(&table),
        &mut eval_rng,
    )?);

    let optimum = value_iteration(
        &Taxi::new(TaxiConfig::default()),
        config.gamma,
        1e-12,
        100_000,
        "Taxi-v3",
    )
    .q;
    let optimal_all = measures(&evaluate_all_starts(
        &mut GreedyPolicy::new(&optimum),
        &mut eval_rng,
    )?);

    let plateau = plateau_episode(&returns);
    let q328 = table.row(STATE_328).to_vec();
    let opt328 = optimum.row(STATE_328).to_vec();
    let max_abs_error_state_328 = q328
        .iter()
        .zip(&opt328)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let metrics = TaxiMetrics {
        greedy_return_gap_to_optimum: optimal_all.mean_return - greedy_all.mean_return,
        q_agent: q_agent.clone(),
        random_agent: random_agent.clone(),
        greedy_all_starts: greedy_all.clone(),
        optimal_all_starts: optimal_all.clone(),
        q_values_state_328: q328.clone(),
        optimal_q_values_state_328: opt328.clone(),
        study_q_values_state_328: STUDY_Q_VALUES_STATE_328,
        greedy_action_state_328: table.greedy_action(STATE_328),
        optimal_greedy_action_state_328: optimum.greedy_action(STATE_328),
        max_abs_error_state_328,
        plateau_episode: plateau,
        episodes_trained: config.episodes,
        train_steps,
        train_seconds,
        train_steps_per_second: steps_per_second,
    };

    // Output.
    let shown = returns.len().min(2_000);
    let raw: Vec<(f64, f64)> = returns[..shown]
        .iter()
        .enumerate()
        .map(|(i, &r)| (i as f64 + 1.0, r))
        .collect();
    let smooth = moving_average(&returns[..shown], 50);
    let mut faint = Series::line("return per episode", raw, 0);
    faint.faint = true;
    line_chart(
        &args.out.join("reward_curve.svg"),
        &format!(
            "Taxi-v3 Q-learning: return per episode (first {shown} of {} episodes)",
            returns.len()
        ),
        "episode",
        "return",
        &[
            faint,
            Series::line(
                "50-episode mean",
                smooth
                    .into_iter()
                    .enumerate()
                    .map(|(i, r)| (i as f64 + 1.0, r))
                    .collect(),
                0,
            ),
        ],
    )?;

    let summary = Summary::new("taxi", &expected, metrics, started.elapsed().as_secs_f64())?;
    write_json(&args.out.join("summary.json"), &summary)?;
    say!(
        narrator,
        "{}",
        tables(
            &q_agent,
            &random_agent,
            &greedy_all,
            &optimal_all,
            &q328,
            &opt328,
            plateau,
        )
    );
    summary.say_checks(narrator);
    say!(narrator, "results in {}", args.out.display());
    Ok(summary)
}

/// The first episode whose 100-episode mean return is within 0.5 of the mean of the
/// last 1,000 episodes: where the curve reaches its top.
fn plateau_episode(returns: &[f64]) -> usize {
    let tail = &returns[returns.len().saturating_sub(1_000)..];
    let top = tail.iter().sum::<f64>() / tail.len() as f64;
    moving_average(returns, 100)
        .iter()
        .enumerate()
        .skip(99)
        .find(|&(_, &m)| m >= top - 0.5)
        .map_or(returns.len(), |(i, _)| i + 1)
}

fn tables(
    q: &TripMeasures,
    random: &TripMeasures,
    greedy_all: &TripMeasures,
    optimal_all: &TripMeasures,
    q328: &[f64],
    opt328: &[f64],
    plateau: usize,
) -> String {
    let fmt6 = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:>7.2}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let row =
        |name: &str, p: f64, t: f64, r: f64| format!("  {name:<34} {p:>12.2} {t:>15.2} {r:>12.3}");
    let trips = |name: &str, m: &TripMeasures| {
        row(
            name,
            m.penalties_per_episode,
            m.timesteps_per_trip,
            m.rewards_per_move,
        )
    };
    let [p, t, r] = STUDY_Q_AGENT;
    let [rp, rt, rr] = STUDY_RANDOM_AGENT;
    [
        format!(
            "\nTable 1.2: Q-values of state {STATE_328}   [south   north    east    west  pickup dropoff]"
        ),
        format!(
            "  study                           {}",
            fmt6(&STUDY_Q_VALUES_STATE_328)
        ),
        format!("  ours                            {}", fmt6(q328)),
        format!("  exact optimum (gamma 0.95)      {}", fmt6(opt328)),
        format!(
            "\nTable 1.3: over {} episodes           penalties/ep  timesteps/trip  reward/move",
            q.episodes
        ),
        row("study, Q-learning agent", p, t, r),
        trips("ours, Q-learning agent", q),
        row("study, random agent", rp, rt, rr),
        trips("ours, random agent", random),
        format!("  over all {} start states:", greedy_all.episodes),
        trips("ours, Q-learning agent", greedy_all),
        trips("exact optimum", optimal_all),
        format!(
            "  mean return over all starts: ours {:.3}, optimum {:.3}",
            greedy_all.mean_return, optimal_all.mean_return
        ),
        format!("\nreward curve reaches its top at episode {plateau} (study: about 600)"),
    ]
    .join("\n")
}
