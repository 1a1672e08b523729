//! Training speed of the study's Taxi loop: Q-learning steps per second (env step plus update),
//! in its two phases and over the whole 100,000-episode run of `reproduce taxi`, through the
//! env (`train_episode`) and on its table (`train_episode_on_table`, what the run uses; the
//! `_table` names).

use std::hint::black_box;
use std::time::{Duration, Instant};

use agent_tabular::{EpisodeSummary, QLearning, QLearningConfig, QTable, TableStepped};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use env_taxi::{Taxi, TaxiConfig};
use rl_core::{Rng, rng_from_seed};

/// Steps per measured iteration of a phase (episodes are played whole, so each
/// iteration overshoots by less than one episode: well under 1% once the agent has learned).
const STEPS: u64 = 100_000;

/// Taxi, stepped through its own `step` or on its table.
enum Env {
    Taxi(Taxi),
    Table(TableStepped<Taxi>),
}

impl Env {
    fn new(on_table: bool) -> Self {
        let taxi = Taxi::new(TaxiConfig::default());
        if on_table {
            Env::Table(TableStepped::new(taxi).unwrap())
        } else {
            Env::Taxi(taxi)
        }
    }

    fn train(
        &mut self,
        learner: &mut QLearning,
        seed: Option<u64>,
        rng: &mut Rng,
    ) -> EpisodeSummary {
        match self {
            Env::Taxi(env) => learner.train_episode(env, seed, rng).unwrap(),
            Env::Table(env) => learner.train_episode_on_table(env, seed, rng).unwrap(),
        }
    }
}

/// A learner with the study's preset, `warm_up_episodes` into its schedule;
/// with none, epsilon stays at 1 (the exploring phase).
fn learner_in_phase(warm_up_episodes: usize, on_table: bool) -> (QLearning, Env, Rng) {
    let mut env = Env::new(on_table);
    let mut rng = rng_from_seed(0);
    let mut config = QLearningConfig::study_taxi();
    config.decay_after_episode = if warm_up_episodes == 0 {
        usize::MAX
    } else {
        200
    };
    let mut learner = QLearning::new(config, QTable::zeros(500, 6, "Taxi-v3"));
    for _ in 0..warm_up_episodes {
        env.train(&mut learner, None, &mut rng);
    }
    (learner, env, rng)
}

/// The whole study run as `reproduce taxi` trains it: seed 0, 100,000 episodes from zeros.
/// Returns the steps taken.
fn whole_run(on_table: bool) -> u64 {
    let mut env = Env::new(on_table);
    let mut rng = rng_from_seed(0);
    let config = QLearningConfig::study_taxi();
    let episodes = config.episodes;
    let mut learner = QLearning::new(config, QTable::zeros(500, 6, "Taxi-v3"));
    for episode in 0..episodes {
        let seed = (episode == 0).then_some(0);
        black_box(env.train(&mut learner, seed, &mut rng));
    }
    learner.steps_done()
}

/// The bench's name for a phase or run on the env or on its table.
fn name(base: &str, on_table: bool) -> String {
    if on_table {
        format!("{base}_table")
    } else {
        base.to_string()
    }
}

fn bench_phases(c: &mut Criterion) {
    let mut group = c.benchmark_group("taxi_q_learning");
    group.throughput(Throughput::Elements(STEPS));
    group.sample_size(20);
    // Two phases of the study's run: exploring (epsilon 1, long random episodes)
    // and after the schedule reached its floor (epsilon 0.1, short trips).
    for (phase, warm_up_episodes) in [("exploring", 0), ("converged", 5_000)] {
        for on_table in [false, true] {
            let (mut learner, mut env, mut rng) = learner_in_phase(warm_up_episodes, on_table);
            group.bench_function(name(phase, on_table), |b| {
                b.iter_custom(|iters| {
                    let mut elapsed = Duration::ZERO;
                    for _ in 0..iters {
                        let start = Instant::now();
                        let target = learner.steps_done() + STEPS;
                        while learner.steps_done() < target {
                            black_box(env.train(&mut learner, None, &mut rng));
                        }
                        elapsed += start.elapsed();
                    }
                    elapsed
                })
            });
        }
    }
    group.finish();
}

fn bench_whole_run(c: &mut Criterion) {
    let mut group = c.benchmark_group("taxi_q_learning_run");
    group.sample_size(10);
    for on_table in [false, true] {
        group.throughput(Throughput::Elements(whole_run(on_table)));
        group.bench_function(name("study_100k_episodes", on_table), |b| {
            b.iter(|| whole_run(on_table))
        });
    }
    group.finish();
}

criterion_group!(benches, bench_phases, bench_whole_run);
criterion_main!(benches);
