//! Return, crash rate, mean speed and decision rate of the planner on highway-v0, for
//! tuning its settings.
//!
//! `cargo run --release -p highway-planner --example planner_eval -- [preset=opd|checked]
//! [budget=100] [horizon=N] [discount=G] [check=N] [penalty=P] [expansion=best|opd]
//! [episodes=100] [first_seed=0] [threads=2]`: the preset (`PlannerConfig::with_budget`, or
//! `checked_best_first`) of the budget, then the settings given after it changed; episodes
//! from reset seeds `first_seed..`, split over the threads.

use std::time::Instant;

use env_highway::{HighwayConfig, HighwayEnv};
use highway_planner::{Expansion, Planner, PlannerConfig, PlannerStats};
use rl_core::Env;

/// The measures of one episode: return, crashed, sum of speeds, steps, reset seed.
type Episode = (f64, bool, f64, usize, u64);

fn episode(env: &mut HighwayEnv, planner: &mut Planner, seed: u64) -> Episode {
    env.reset(Some(seed));
    let (mut ret, mut speed, mut steps) = (0.0, 0.0, 0);
    loop {
        let action = planner.act(env);
        let Ok(s) = env.step(action) else {
            return (ret, true, speed, steps, seed);
        };
        ret += s.reward;
        speed += env.info().speed;
        steps += 1;
        if s.terminated || s.truncated {
            return (ret, env.info().crashed, speed, steps, seed);
        }
    }
}

fn main() {
    let mut config = PlannerConfig::default();
    let (mut episodes, mut first_seed, mut threads) = (100u64, 0u64, 2u64);
    for arg in std::env::args().skip(1) {
        let Some((key, value)) = arg.split_once('=') else {
            eprintln!("planner_eval: `{arg}` is not key=value");
            std::process::exit(2);
        };
        let number = || -> f64 {
            value.parse().unwrap_or_else(|_| {
                eprintln!("planner_eval: `{value}` of `{key}` is not a number");
                std::process::exit(2)
            })
        };
        match key {
            "preset" => {
                config = match value {
                    "opd" => PlannerConfig::with_budget(config.budget),
                    "checked" => PlannerConfig::checked_best_first(config.budget),
                    _ => {
                        eprintln!("planner_eval: preset `{value}`: use opd or checked");
                        std::process::exit(2);
                    }
                }
            }
            "budget" => config.budget = number() as usize,
            "horizon" => config.horizon = number() as usize,
            "discount" => config.discount = number(),
            "check" => config.check_steps = number() as usize,
            "penalty" => config.crash_penalty = number(),
            "expansion" => {
                config.expansion = match value {
                    "opd" => Expansion::Optimistic,
                    "best" => Expansion::BestFirst,
                    _ => {
                        eprintln!("planner_eval: expansion `{value}`: use best or opd");
                        std::process::exit(2);
                    }
                }
            }
            "episodes" => episodes = number() as u64,
            "first_seed" => first_seed = number() as u64,
            "threads" => threads = number().max(1.0) as u64,
            _ => {
                eprintln!("planner_eval: unknown key `{key}`");
                std::process::exit(2);
            }
        }
    }
    if let Err(e) = config.validate() {
        eprintln!("planner_eval: {e}");
        std::process::exit(2);
    }
    let started = Instant::now();
    let results: Vec<(Vec<Episode>, PlannerStats)> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                scope.spawn(move || {
                    let mut env =
                        HighwayEnv::new(HighwayConfig::highway_v0()).expect("the preset is valid");
                    let mut planner = Planner::new(config).expect("validated");
                    let runs: Vec<Episode> = (first_seed..first_seed + episodes)
                        .filter(|s| (s - first_seed) % threads == t)
                        .map(|s| episode(&mut env, &mut planner, s))
                        .collect();
                    (runs, planner.stats().clone())
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("no panics"))
            .collect()
    });
    let seconds = started.elapsed().as_secs_f64();
    let mut stats = PlannerStats::default();
    let mut runs = Vec::new();
    for (r, s) in results {
        runs.extend(r);
        stats.merge(&s);
    }
    let mut crashed: Vec<(u64, usize)> = runs.iter().filter(|r| r.1).map(|r| (r.4, r.3)).collect();
    crashed.sort();
    println!("crashed (seed, steps): {crashed:?}");
    let n = runs.len() as f64;
    let ret = runs.iter().map(|r| r.0).sum::<f64>() / n;
    let crashes = runs.iter().filter(|r| r.1).count() as f64 / n;
    let steps: usize = runs.iter().map(|r| r.3).sum();
    let speed = runs.iter().map(|r| r.2).sum::<f64>() / steps as f64;
    let per_decision = seconds * threads as f64 / stats.decisions as f64;
    println!(
        "{config:?}\n| {} | {ret:.2} | {crashes:.3} | {speed:.2} | {:.1} | {:.2} | {:.1} | {:.1} |",
        runs.len(),
        stats.env_steps_per_decision(),
        stats.mean_depth(),
        1.0 / per_decision,
        per_decision * 1e3
    );
}
