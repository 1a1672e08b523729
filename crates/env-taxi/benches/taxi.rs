//! Steps per second of the Taxi env: random actions from a precomputed list, resets on termination.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use env_taxi::{Taxi, TaxiConfig};
use rl_core::rand::RngExt;
use rl_core::{Env, rng_from_seed};

/// Steps per measured iteration.
const STEPS: usize = 100_000;

fn bench_steps(c: &mut Criterion) {
    let mut rng = rng_from_seed(0);
    let actions: Vec<usize> = (0..STEPS).map(|_| rng.random_range(0..6)).collect();
    let mut group = c.benchmark_group("taxi");
    group.throughput(Throughput::Elements(STEPS as u64));
    group.sample_size(20);
    for (name, config) in [
        ("random_steps", TaxiConfig::default()),
        (
            "random_steps_rainy_fickle",
            TaxiConfig {
                is_rainy: true,
                fickle_passenger: true,
            },
        ),
    ] {
        let mut env = Taxi::new(config);
        env.reset(Some(1));
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut total = 0.0;
                for &action in &actions {
                    let step = env.step(black_box(action)).expect("valid action");
                    total += step.reward;
                    if step.terminated {
                        env.reset(None);
                    }
                }
                black_box(total)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_steps);
criterion_main!(benches);
