//! Experiment 2 of the study: a DQN with experience replay and a target network on
//! CartPole-v1 (its Table 2.1, Algorithm 1 and Figure 2.3.1).
//!
//! Reads top to bottom: config, seeding, env, agent, training loop (with an early stop
//! once the greedy policy is solved), evaluation, output.

use std::path::PathBuf;
use std::time::Instant;

use agent_dqn::{Dqn, DqnConfig, GreedyPolicy};
use anyhow::{Context, Result};
use env_cartpole::{CartPole, CartPoleConfig};
use rl_core::{Episode, rng_from_seed};
use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::narrate::{Narrator, Progress, say};
use crate::plot::{Series, line_chart, moving_average};
use crate::report::{Expected, JsonLines, Summary, create_run_dir, write_json};
use crate::rollout::{Measures, play};
use crate::seeds::{self, TrainSeeds};
use crate::train::{
    self, EpisodeEnd, EpisodeRecord, Hooks, NoGuard, Outcome, StopRule, TrainObserver, TrainPlan,
};

const EXPECTED: &str = include_str!("../../../data/expected/cartpole.json");

/// Gymnasium's reward threshold of CartPole-v1: solved at a mean return of 475 over 100 episodes.
pub const SOLVED_RETURN: f64 = 475.0;
/// The study trained 1000 episodes.
pub const STUDY_EPISODES: usize = 1000;
/// The early-stop check runs when the last this many training episodes averaged
/// at least the solved return, and at most once every this many episodes.
const CHECK_WINDOW: usize = 10;
/// Episodes of each early-stop check (Gymnasium's "solved" is over 100 episodes).
const CHECK_EPISODES: usize = 100;
/// Training stops when a check's mean return reaches this. It is above the solved
/// return on purpose: a policy picked because its 100-episode check passed scores
/// lower on fresh episodes (selection on a noisy estimate), and a run that stopped
/// at the first check of 475 was measured at 474.4 on the final evaluation.
const STOP_RETURN: f64 = 490.0;

pub use crate::MAX_EVAL_EPISODES;

/// The options of a CartPole run (the command line's `reproduce cartpole`).
#[derive(Debug, Clone, PartialEq)]
pub struct CartPoleOptions {
    /// The run folder.
    pub out: PathBuf,
    /// Seed of the run.
    pub seed: u64,
    /// Training episodes at most (the study's 1000 unless changed).
    pub episodes: Option<usize>,
    /// Final greedy evaluation episodes, 1 to [`MAX_EVAL_EPISODES`].
    pub eval_episodes: usize,
    /// Change one hyperparameter of the `study_cartpole()` preset (`--set batch_size=32`); repeatable.
    pub overrides: Vec<String>,
}

impl CartPoleOptions {
    /// The command line's defaults with the run folder `out`.
    pub fn new(out: PathBuf) -> Self {
        CartPoleOptions {
            out,
            seed: 0,
            episodes: None,
            eval_episodes: 100,
            overrides: Vec::new(),
        }
    }
}

/// `metrics` of the CartPole run's `summary.json`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct CartPoleMetrics {
    /// Mean greedy return over the evaluation episodes.
    pub eval_mean_return: f64,
    /// Its standard deviation.
    pub eval_std_return: f64,
    /// Evaluation episodes.
    pub eval_episodes: usize,
    /// Mean evaluation episode length.
    pub eval_mean_length: f64,
    /// Training episodes played.
    pub train_episodes: usize,
    /// Training steps.
    pub train_steps: u64,
    /// Gradient updates.
    pub train_updates: u64,
    /// Wall time of training \[s\].
    pub train_seconds: f64,
    /// The first episode after which a greedy check reached the solved return.
    pub solved_at_episode: Option<usize>,
    /// The episode after which training stopped early.
    pub stopped_at_episode: Option<usize>,
    /// Gradient updates per second.
    pub updates_per_second: f64,
    /// Training steps per second.
    pub train_steps_per_second: f64,
    /// Epsilon at the end of training.
    pub final_epsilon: f64,
    /// The best training return.
    pub best_training_return: f64,
}

/// One line of the CartPole run's `metrics.jsonl`: a training episode (keys in
/// alphabetical order, as the file has always had them).
#[derive(Debug, Clone, Serialize, Deserialize)]
struct EpisodeLine {
    episode: usize,
    epsilon: f64,
    length: u64,
    mean_loss: Option<f64>,
    #[serde(rename = "return")]
    ret: f64,
    steps: u64,
    updates: u64,
}

/// Writes each training episode to `metrics.jsonl` and tells the progress.
struct Lines<'a> {
    metrics: JsonLines,
    progress: &'a dyn Progress,
    episodes: usize,
}

impl TrainObserver for Lines<'_> {
    fn episode(&mut self, end: &EpisodeEnd<'_>) -> Result<()> {
        self.episodes += 1;
        self.metrics.write(&EpisodeLine {
            episode: self.episodes,
            ret: end.record.ret,
            length: end.record.length,
            epsilon: end.agent.epsilon(),
            steps: end.agent.steps(),
            updates: end.agent.updates(),
            mean_loss: end.mean_loss,
        })?;
        self.progress.advance(1);
        self.progress.note(&format!(
            "return {:.0}, epsilon {:.3}",
            end.record.ret,
            end.agent.epsilon()
        ));
        Ok(())
    }
}

/// The early stop: a cheap trigger on the training returns, then Gymnasium's criterion on
/// the greedy policy.
struct SolvedCheck<'a> {
    seed: u64,
    narrator: &'a dyn Narrator,
    last_check: usize,
    solved_at: Option<usize>,
    stopped_at: Option<usize>,
}

impl StopRule for SolvedCheck<'_> {
    fn stop(&mut self, episodes: &[EpisodeRecord], agent: &Dqn) -> Result<bool> {
        let done = episodes.len();
        let recent = &episodes[done.saturating_sub(CHECK_WINDOW)..];
        let recent_mean = recent.iter().map(|e| e.ret).sum::<f64>() / recent.len() as f64;
        if recent.len() < CHECK_WINDOW
            || recent_mean < SOLVED_RETURN
            || done < self.last_check + CHECK_WINDOW
        {
            return Ok(false);
        }
        self.last_check = done;
        let first = seeds::cartpole_check(self.seed, done as u64 - 1);
        let outcomes = greedy_episodes(agent, CHECK_EPISODES, first)?;
        let mean = outcomes.iter().map(|o| o.episode_return).sum::<f64>() / outcomes.len() as f64;
        say!(
            self.narrator,
            "episode {done}: greedy check {mean:.1} over {CHECK_EPISODES} episodes"
        );
        if mean >= SOLVED_RETURN && self.solved_at.is_none() {
            self.solved_at = Some(done);
        }
        if mean >= STOP_RETURN {
            self.stopped_at = Some(done);
            return Ok(true);
        }
        Ok(false)
    }
}

/// Greedy episodes of `agent`'s network on CartPole-v1, reset from `first`, `first + 1`, ...
fn greedy_episodes(agent: &Dqn, episodes: usize, first: u64) -> Result<Vec<Episode>> {
    let mut greedy = GreedyPolicy::new(agent.network().clone());
    let mut env = CartPole::new(CartPoleConfig::default());
    // The greedy policy draws nothing from the generator.
    let mut unused = rng_from_seed(0);
    play(&mut env, &mut greedy, episodes, first, &mut unused, ())
}

/// Trains until solved or out of episodes, evaluates on fresh seeds and writes the run folder.
pub fn run(args: &CartPoleOptions, narrator: &dyn Narrator) -> Result<Summary<CartPoleMetrics>> {
    let started = Instant::now();
    let expected = Expected::parse(EXPECTED, "cartpole")?;

    // Config and seeding.
    let mut config = DqnConfig::study_cartpole();
    config.seed = args.seed;
    let mut config: DqnConfig = crate::overrides::apply(&config, &args.overrides)?;
    let episodes = args.episodes.unwrap_or(STUDY_EPISODES);
    config.total_timesteps = (episodes * 500) as u64;
    config.validate()?;
    crate::count_within("eval_episodes", args.eval_episodes, MAX_EVAL_EPISODES)?;
    let _lock = create_run_dir(&args.out)?;
    write_json(
        &args.out.join("config.json"),
        &json!({"experiment": "cartpole", "seed": args.seed, "episodes": episodes,
                "eval_episodes": args.eval_episodes, "env": {"id": "CartPole-v1", "max_episode_steps": 500},
                "dqn": config}),
    )?;

    // Training: the shared DQN loop, stopped early once the greedy policy is solved.
    say!(
        narrator,
        "CartPole-v1: training the study's DQN ({:?} hidden, batch {}, memory {}) for up to {episodes} episodes",
        config.hidden_layers,
        config.batch_size,
        config.buffer_size
    );
    let progress = narrator.progress(episodes as u64, "episodes");
    let plan = TrainPlan {
        seeds: TrainSeeds::cartpole(args.seed),
        steps: config.total_timesteps,
        max_episodes: Some(episodes as u64),
        checkpoint: None,
        context: json!({}),
        veto_reward: None,
        validation: None,
        start_from: None,
    };
    let mut check = SolvedCheck {
        seed: args.seed,
        narrator,
        last_check: 0,
        solved_at: None,
        stopped_at: None,
    };
    let mut lines = Lines {
        metrics: JsonLines::create(&args.out.join("metrics.jsonl"))?,
        progress: progress.as_ref(),
        episodes: 0,
    };
    let train_started = Instant::now();
    let outcome = train::train(
        &config,
        || Ok(CartPole::new(CartPoleConfig::default())),
        &plan,
        Hooks {
            guard: NoGuard,
            measure: (),
            stop: &mut check,
        },
        &mut lines,
    )?;
    let train_seconds = train_started.elapsed().as_secs_f64();
    progress.finish();
    lines.metrics.finish()?;
    let Outcome::Finished(trained) = outcome else {
        unreachable!("a run without checkpoints never stops at one")
    };
    let agent = trained.agent;
    let returns: Vec<f64> = trained.episodes.iter().map(|e| e.ret).collect();
    let (solved_at, stopped_at) = (check.solved_at, check.stopped_at);
    let updates_per_second = agent.updates() as f64 / train_seconds;
    say!(
        narrator,
        "trained {} episodes, {} steps, {} updates in {train_seconds:.1} s ({updates_per_second:.0} updates/s){}",
        returns.len(),
        agent.steps(),
        agent.updates(),
        solved_at.map_or(String::new(), |e| format!(
            "; greedy check first solved at episode {e}"
        ))
    );

    // Evaluation: greedy episodes on seeds the training never used.
    agent
        .save(&args.out.join("model"))
        .context("saving the model")?;
    let outcomes = greedy_episodes(&agent, args.eval_episodes, seeds::cartpole_eval(args.seed))?;
    let eval = Measures::of(&outcomes);

    // Output.
    let smooth = moving_average(&returns, 20);
    let mut raw = Series::line("return per episode", points(&returns), 0);
    raw.faint = true;
    line_chart(
        &args.out.join("reward_curve.svg"),
        "CartPole-v1 DQN (the study's network): return per training episode",
        "episode",
        "return",
        &[raw, Series::line("20-episode mean", points(&smooth), 0)],
    )?;
    let metrics = CartPoleMetrics {
        eval_mean_return: eval.mean_return,
        eval_std_return: eval.std_return,
        eval_episodes: eval.episodes,
        eval_mean_length: eval.mean_length,
        train_episodes: returns.len(),
        train_steps: agent.steps(),
        train_updates: agent.updates(),
        train_seconds,
        solved_at_episode: solved_at,
        stopped_at_episode: stopped_at,
        updates_per_second,
        train_steps_per_second: agent.steps() as f64 / train_seconds,
        final_epsilon: agent.epsilon(),
        best_training_return: returns.iter().copied().fold(0.0, f64::max),
    };
    let summary = Summary::new(
        "cartpole",
        &expected,
        metrics,
        started.elapsed().as_secs_f64(),
    )?;
    write_json(&args.out.join("summary.json"), &summary)?;
    say!(
        narrator,
        "\ngreedy evaluation over {} fresh episodes: mean return {:.1} +- {:.1} (solved at >= {SOLVED_RETURN}; the study: \"high reward consistently after 300 episodes\")",
        eval.episodes,
        eval.mean_return,
        eval.std_return
    );
    summary.say_checks(narrator);
    say!(narrator, "results in {}", args.out.display());
    Ok(summary)
}

fn points(values: &[f64]) -> Vec<(f64, f64)> {
    values
        .iter()
        .enumerate()
        .map(|(i, &v)| (i as f64 + 1.0, v))
        .collect()
}
