//! Steps per second of the CartPole env: random actions from a precomputed list, resets on episode end.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use env_cartpole::CartPole;
use rl_core::rand::RngExt;
use rl_core::{Env, rng_from_seed};

/// Steps per measured iteration.
const STEPS: usize = 100_000;

fn bench_steps(c: &mut Criterion) {
    let mut rng = rng_from_seed(0);
    let actions: Vec<usize> = (0..STEPS).map(|_| rng.random_range(0..2)).collect();
    let mut group = c.benchmark_group("cartpole");
    group.throughput(Throughput::Elements(STEPS as u64));
    group.sample_size(20);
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
    group.finish();
}

criterion_group!(benches, bench_steps);
criterion_main!(benches);
