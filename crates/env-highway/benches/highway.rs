//! Speed of highway-v0 and highway-fast-v0: one policy step, and scene creation.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use env_highway::{HighwayConfig, HighwayEnv};
use rl_core::Env;

fn steps(c: &mut Criterion, name: &str, config: HighwayConfig) {
    let mut env = HighwayEnv::new(config).unwrap();
    env.reset(Some(0));
    let mut episode = 0;
    let actions = [1, 3, 1, 0, 1, 2, 4, 1];
    let mut t = 0;
    c.bench_function(&format!("{name} step (IDLE-heavy cycle)"), |b| {
        b.iter(|| {
            let s = env.step(black_box(actions[t % actions.len()])).unwrap();
            t += 1;
            if s.done() {
                episode += 1;
                env.reset(Some(episode));
            }
            black_box(s.reward)
        })
    });
}

fn bench(c: &mut Criterion) {
    steps(c, "highway-v0", HighwayConfig::highway_v0());
    steps(c, "highway-fast-v0", HighwayConfig::highway_fast_v0());
    let mut env = HighwayEnv::new(HighwayConfig::highway_v0()).unwrap();
    let mut seed = 0;
    c.bench_function("highway-v0 reset", |b| {
        b.iter(|| {
            seed += 1;
            black_box(env.reset(Some(seed)))
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30);
    targets = bench
}
criterion_main!(benches);
