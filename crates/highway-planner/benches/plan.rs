//! Speed of one planner decision on highway-v0 at the budgets `reproduce highway-planner`
//! plays, over scenes along one planner-driven episode; and the env steps it costs.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use env_highway::{HighwayConfig, HighwayEnv};
use highway_planner::{Planner, PlannerConfig};
use rl_core::Env;

fn bench(c: &mut Criterion) {
    // The scenes of the first 20 steps of a planner-driven episode, decided again and again.
    let mut env = HighwayEnv::new(HighwayConfig::highway_v0()).unwrap();
    env.reset(Some(0));
    let driver = Planner::new(PlannerConfig::with_budget(100)).unwrap();
    let mut scenes = Vec::new();
    for _ in 0..20 {
        scenes.push(env.clone());
        if env.step(driver.plan(&env).action).unwrap().done() {
            break;
        }
    }
    let mut group = c.benchmark_group("highway-v0 decision");
    for budget in [25, 50, 100] {
        let planner = Planner::new(PlannerConfig::with_budget(budget)).unwrap();
        group.throughput(Throughput::Elements(1));
        let mut k = 0;
        group.bench_with_input(BenchmarkId::from_parameter(budget), &budget, |b, _| {
            b.iter(|| {
                k += 1;
                black_box(planner.plan(&scenes[k % scenes.len()]).action)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
