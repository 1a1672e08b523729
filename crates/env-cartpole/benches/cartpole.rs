//! Steps per second of the CartPole env and of the vector env, with and without episode resets; actions come from precomputed lists.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use env_cartpole::{CartPole, CartPoleConfig, CartPoleVec, VecStep};
use rl_core::rand::RngExt;
use rl_core::{Env, rng_from_seed};

/// Steps per measured iteration.
const STEPS: usize = 100_000;

/// A bang-bang controller on a linear mix of the state, which keeps the pole
/// up and the cart near the centre indefinitely.
fn balancing_action(obs: &[f32; 4]) -> usize {
    usize::from(0.1 * obs[0] + 0.3 * obs[1] + obs[2] + 0.5 * obs[3] > 0.0)
}

fn bench_steps(c: &mut Criterion) {
    let mut group = c.benchmark_group("cartpole");
    group.throughput(Throughput::Elements(STEPS as u64));
    group.sample_size(20);

    // Random actions: episodes last about 22 steps, so this measures a step
    // plus a twenty-second of a reset (four ChaCha8 uniforms, a sine and a
    // cosine) and of a mispredicted end-of-episode branch.
    let mut rng = rng_from_seed(0);
    let actions: Vec<usize> = (0..STEPS).map(|_| rng.random_range(0..2)).collect();
    let mut env = CartPole::default();
    env.reset(Some(1));
    group.bench_function("random_steps", |b| {
        b.iter(|| {
            let mut total = 0.0;
            for &action in &actions {
                let step = env.step(black_box(action)).expect("valid action");
                total += step.reward + f64::from(step.obs[0]);
                if step.terminated | step.truncated {
                    env.reset(None);
                }
            }
            black_box(total)
        })
    });

    // The step alone: one unbroken balanced episode (no time limit) from a
    // fixed start, its actions recorded beforehand and replayed each iteration.
    let config = CartPoleConfig {
        max_episode_steps: None,
        ..CartPoleConfig::default()
    };
    let mut env = CartPole::new(config);
    let mut obs = env.reset(Some(1));
    let balanced: Vec<usize> = (0..STEPS)
        .map(|_| {
            let action = balancing_action(&obs);
            let step = env.step(action).expect("valid action");
            assert!(!step.terminated, "the controller keeps the pole up");
            obs = step.obs;
            action
        })
        .collect();
    group.bench_function("balanced_steps", |b| {
        b.iter(|| {
            env.reset(Some(1));
            let mut total = 0.0;
            for &action in &balanced {
                let step = env.step(black_box(action)).expect("valid action");
                total += step.reward + f64::from(step.obs[0]);
            }
            black_box(total)
        })
    });

    // A reset alone (the draws and the sine and cosine of the angle).
    let mut env = CartPole::default();
    env.reset(Some(2));
    group.bench_function("resets", |b| {
        b.iter(|| {
            let mut total = 0.0f32;
            for _ in 0..STEPS {
                total += env.reset(None)[2];
            }
            black_box(total)
        })
    });
    group.finish();
}

/// Env-steps per second of the vector env for a few widths, random actions
/// (episodes of about 22 steps, so autoresets included, as `random_steps`).
fn bench_vector_steps(c: &mut Criterion) {
    let mut group = c.benchmark_group("vector_steps");
    group.sample_size(20);
    for num_envs in [8usize, 64] {
        // About STEPS env-steps per iteration.
        let steps = STEPS / num_envs;
        group.throughput(Throughput::Elements((num_envs * steps) as u64));
        let mut rng = rng_from_seed(0);
        let actions: Vec<usize> = (0..num_envs * steps)
            .map(|_| rng.random_range(0..2))
            .collect();
        let mut env = CartPoleVec::new(num_envs, CartPoleConfig::default()).expect("envs");
        env.reset(Some(1));
        let mut out = VecStep::new(num_envs);
        group.bench_function(format!("random/{num_envs}"), |b| {
            b.iter(|| {
                let mut total = 0.0;
                for chunk in actions.chunks_exact(num_envs) {
                    env.step(black_box(chunk), &mut out).expect("valid actions");
                    total += out.rewards()[0] + f64::from(out.obs()[num_envs - 1][0]);
                }
                black_box(total)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_steps, bench_vector_steps);
criterion_main!(benches);
