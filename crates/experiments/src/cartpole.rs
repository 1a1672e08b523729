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
use rl_core::{Env, rng_from_seed};
use serde_json::json;

use crate::evaluate::{play, summarise};
use crate::plot::{Series, line_chart, moving_average};
use crate::report::{Expected, JsonLines, Summary, create_run_dir, write_json};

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

/// Options of `reproduce cartpole`.
#[derive(Debug, Clone)]
pub struct CartPoleArgs {
    /// The run folder.
    pub out: PathBuf,
    /// Seed of the run.
    pub seed: u64,
    /// Training episodes at most (the study's 1000 unless changed).
    pub episodes: Option<usize>,
    /// Final greedy evaluation episodes.
    pub eval_episodes: usize,
    /// `key=value` changes to the `study_cartpole()` preset.
    pub overrides: Vec<String>,
}

/// Trains until solved or out of episodes, evaluates on fresh seeds and writes the run folder.
pub fn run(args: &CartPoleArgs) -> Result<Summary> {
    let started = Instant::now();
    let expected = Expected::parse(EXPECTED, "cartpole")?;

    // Config and seeding.
    let mut config = DqnConfig::study_cartpole();
    config.seed = args.seed;
    let mut config: DqnConfig = crate::overrides::apply(&config, &args.overrides)?;
    let episodes = args.episodes.unwrap_or(STUDY_EPISODES);
    config.total_timesteps = (episodes * 500) as u64;
    config.validate()?;
    create_run_dir(&args.out)?;
    write_json(
        &args.out.join("config.json"),
        &json!({"experiment": "cartpole", "seed": args.seed, "episodes": episodes,
                "eval_episodes": args.eval_episodes, "env": {"id": "CartPole-v1", "max_episode_steps": 500},
                "dqn": config}),
    )?;
    let mut rng = rng_from_seed(args.seed);

    // Env and agent.
    let mut env = CartPole::new(CartPoleConfig::default());
    let mut agent = Dqn::new(config.clone(), 4, 2)?;

    // Training loop.
    println!(
        "CartPole-v1: training the study's DQN ({:?} hidden, batch {}, memory {}) for up to {episodes} episodes",
        config.hidden_layers, config.batch_size, config.buffer_size
    );
    let bar = crate::progress::bar(episodes as u64, "episodes");
    let mut metrics = JsonLines::create(&args.out.join("metrics.jsonl"))?;
    let mut returns: Vec<f64> = Vec::new();
    let mut solved_at = None;
    let mut stopped_at = None;
    let mut last_check = 0;
    let train_started = Instant::now();
    for episode in 0..episodes {
        let mut obs = env.reset(Some(
            args.seed.wrapping_mul(10_007).wrapping_add(episode as u64),
        ));
        let (mut episode_return, mut length, mut loss_sum, mut losses) =
            (0.0, 0usize, 0.0f64, 0usize);
        loop {
            let action = agent.act(&obs, &mut rng)?;
            let step = env.step(action)?;
            if let Some(stats) = agent.observe(
                &obs,
                action,
                step.reward as f32,
                &step.obs,
                step.terminated,
                step.truncated,
                &mut rng,
            )? {
                loss_sum += f64::from(stats.loss);
                losses += 1;
            }
            episode_return += step.reward;
            length += 1;
            obs = step.obs;
            if step.done() {
                break;
            }
        }
        returns.push(episode_return);
        metrics.write(&json!({
            "episode": episode + 1, "return": episode_return, "length": length, "epsilon": agent.epsilon(),
            "steps": agent.steps(), "updates": agent.updates(),
            "mean_loss": if losses > 0 { Some(loss_sum / losses as f64) } else { None }}))?;
        bar.set_position(episode as u64 + 1);
        bar.set_message(format!(
            "return {episode_return:.0}, epsilon {:.3}",
            agent.epsilon()
        ));

        // Early stop: a cheap trigger on the training returns, then Gymnasium's criterion on the greedy policy.
        let recent = &returns[returns.len().saturating_sub(CHECK_WINDOW)..];
        let recent_mean = recent.iter().sum::<f64>() / recent.len() as f64;
        if recent.len() == CHECK_WINDOW
            && recent_mean >= SOLVED_RETURN
            && episode + 1 >= last_check + CHECK_WINDOW
        {
            last_check = episode + 1;
            let check_seed = 1_000_000
                + args
                    .seed
                    .wrapping_mul(7_919)
                    .wrapping_add(episode as u64 * 1_000);
            let mut greedy = GreedyPolicy::new(agent.network().clone());
            let mut check_env = CartPole::new(CartPoleConfig::default());
            let outcomes = play(
                &mut check_env,
                &mut greedy,
                CHECK_EPISODES,
                check_seed,
                &mut rng,
                |_| (false, 0.0),
            )?;
            let mean =
                outcomes.iter().map(|o| o.episode_return).sum::<f64>() / outcomes.len() as f64;
            bar.println(format!(
                "episode {}: greedy check {mean:.1} over {CHECK_EPISODES} episodes",
                episode + 1
            ));
            if mean >= SOLVED_RETURN && solved_at.is_none() {
                solved_at = Some(episode + 1);
            }
            if mean >= STOP_RETURN {
                stopped_at = Some(episode + 1);
                break;
            }
        }
    }
    let train_seconds = train_started.elapsed().as_secs_f64();
    bar.finish_and_clear();
    metrics.finish()?;
    let updates_per_second = agent.updates() as f64 / train_seconds;
    println!(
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
    let mut greedy = GreedyPolicy::new(agent.network().clone());
    let eval_seed = 2_000_000_000 + args.seed.wrapping_mul(1_000_003);
    let eval_started = Instant::now();
    let outcomes = play(
        &mut env,
        &mut greedy,
        args.eval_episodes,
        eval_seed,
        &mut rng,
        |_| (false, 0.0),
    )?;
    let eval = summarise(
        "cartpole",
        "greedy",
        &outcomes,
        eval_started.elapsed().as_secs_f64(),
        false,
    );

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
    let metrics = json!({
        "eval_mean_return": eval.mean_return,
        "eval_std_return": eval.std_return,
        "eval_episodes": eval.episodes,
        "eval_mean_length": eval.mean_length,
        "train_episodes": returns.len(),
        "train_steps": agent.steps(),
        "train_updates": agent.updates(),
        "train_seconds": train_seconds,
        "solved_at_episode": solved_at,
        "stopped_at_episode": stopped_at,
        "updates_per_second": updates_per_second,
        "train_steps_per_second": agent.steps() as f64 / train_seconds,
        "final_epsilon": agent.epsilon(),
        "best_training_return": returns.iter().copied().fold(0.0, f64::max),
    });
    let summary = Summary::new(
        "cartpole",
        &expected,
        metrics,
        started.elapsed().as_secs_f64(),
    );
    write_json(&args.out.join("summary.json"), &summary)?;
    println!(
        "\ngreedy evaluation over {} fresh episodes: mean return {:.1} +- {:.1} (solved at >= {SOLVED_RETURN}; the study: \"high reward consistently after 300 episodes\")",
        eval.episodes, eval.mean_return, eval.std_return
    );
    summary.print_checks();
    println!("results in {}", args.out.display());
    Ok(summary)
}

fn points(values: &[f64]) -> Vec<(f64, f64)> {
    values
        .iter()
        .enumerate()
        .map(|(i, &v)| (i as f64 + 1.0, v))
        .collect()
}
