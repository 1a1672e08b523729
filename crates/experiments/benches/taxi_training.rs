//! Training speed of the study's Taxi loop: Q-learning steps per second (env step plus update),
//! in its two phases and over the whole 100,000-episode run of `reproduce taxi`.

use std::hint::black_box;
use std::time::{Duration, Instant};

use agent_tabular::{QLearning, QLearningConfig, QTable};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use env_taxi::{Taxi, TaxiConfig};
use rl_core::rng_from_seed;

/// Steps per measured iteration of a phase (episodes are played whole, so each
/// iteration overshoots by less than one episode: well under 1% once the agent has learned).
const STEPS: u64 = 100_000;

/// A learner with the study's preset, `warm_up_episodes` into its schedule;
/// with none, epsilon stays at 1 (the exploring phase).
fn learner_in_phase(warm_up_episodes: usize) -> (QLearning, Taxi, rl_core::Rng) {
    let mut env = Taxi::new(TaxiConfig::default());
    let mut rng = rng_from_seed(0);
    let mut config = QLearningConfig::study_taxi();
    config.decay_after_episode = if warm_up_episodes == 0 {
        usize::MAX
    } else {
        200
    };
    let mut learner = QLearning::new(config, QTable::zeros(500, 6, "Taxi-v3"));
    for _ in 0..warm_up_episodes {
        learner.train_episode(&mut env, None, &mut rng).unwrap();
    }
    (learner, env, rng)
}

/// The whole study run as `reproduce taxi` trains it: seed 0, 100,000 episodes from zeros.
/// Returns the steps taken.
fn whole_run() -> u64 {
    let mut env = Taxi::new(TaxiConfig::default());
    let mut rng = rng_from_seed(0);
    let config = QLearningConfig::study_taxi();
    let episodes = config.episodes;
    let mut learner = QLearning::new(config, QTable::zeros(500, 6, "Taxi-v3"));
    for episode in 0..episodes {
        let seed = (episode == 0).then_some(0);
        black_box(learner.train_episode(&mut env, seed, &mut rng).unwrap());
    }
    learner.steps_done()
}

fn bench_phases(c: &mut Criterion) {
    let mut group = c.benchmark_group("taxi_q_learning");
    group.throughput(Throughput::Elements(STEPS));
    group.sample_size(20);
    // Two phases of the study's run: exploring (epsilon 1, long random episodes)
    // and after the schedule reached its floor (epsilon 0.1, short trips).
    for (name, warm_up_episodes) in [("exploring", 0), ("converged", 5_000)] {
        let (mut learner, mut env, mut rng) = learner_in_phase(warm_up_episodes);
        group.bench_function(name, |b| {
            b.iter_custom(|iters| {
                let mut elapsed = Duration::ZERO;
                for _ in 0..iters {
                    let start = Instant::now();
                    let target = learner.steps_done() + STEPS;
                    while learner.steps_done() < target {
                        black_box(learner.train_episode(&mut env, None, &mut rng).unwrap());
                    }
                    elapsed += start.elapsed();
                }
                elapsed
            })
        });
    }
    group.finish();
}

fn bench_whole_run(c: &mut Criterion) {
    let mut group = c.benchmark_group("taxi_q_learning_run");
    group.throughput(Throughput::Elements(whole_run()));
    group.sample_size(10);
    group.bench_function("study_100k_episodes", |b| b.iter(whole_run));
    group.finish();
}

criterion_group!(benches, bench_phases, bench_whole_run);
criterion_main!(benches);
