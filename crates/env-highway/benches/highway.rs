//! Speed of highway-v0 and highway-fast-v0: one policy step (also with the
//! GrayscaleObservation), and scene creation;
//! and how both grow with the number of vehicles (`scale`).

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use env_highway::config::{GrayscaleConfig, ObservationConfig};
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
    // highway-env's CNN observation: four stacked 128 x 64 pictures.
    let grayscale = serde_json::json!({"observation": ObservationConfig::GrayscaleObservation(
        GrayscaleConfig::highway_env_docs(),
    )});
    let config = HighwayConfig::highway_fast_v0()
        .updated(&grayscale)
        .unwrap();
    steps(c, "highway-fast-v0 grayscale", config);
    let mut env = HighwayEnv::new(HighwayConfig::highway_v0()).unwrap();
    let mut seed = 0;
    c.bench_function("highway-v0 reset", |b| {
        b.iter(|| {
            seed += 1;
            black_box(env.reset(Some(seed)))
        })
    });
}

/// highway-v0 with `vehicles` vehicles on a road kept as full as highway-v0's: 4 lanes
/// up to 500 vehicles, then one lane per 125 vehicles, with the density that spaces
/// the vehicles of one lane about 80 m apart (highway-v0's spacing) over the 10 km road.
fn scaled(vehicles: usize) -> HighwayConfig {
    let lanes = (vehicles / 125).max(4);
    // Mean spawn gap (12 + 22.5 m/s) exp(-lanes / 8) / density, one lane in `lanes`.
    let density = if lanes == 4 {
        1.0
    } else {
        34.5 * (-(lanes as f64) / 8.0).exp() * lanes as f64 / 80.0
    };
    HighwayConfig {
        vehicles_count: vehicles,
        lanes_count: lanes,
        vehicles_density: density,
        ..HighwayConfig::highway_v0()
    }
}

/// highway-v0 with `vehicles` vehicles and nothing else changed: 4 lanes, so past
/// about 480 vehicles the traffic runs on beyond the 10 km lanes' end.
fn four_lanes(vehicles: usize) -> HighwayConfig {
    HighwayConfig {
        vehicles_count: vehicles,
        ..HighwayConfig::highway_v0()
    }
}

/// Reset and step times of `config(n)` for each number of vehicles `n`.
fn scale_group(c: &mut Criterion, name: &str, config: fn(usize) -> HighwayConfig) {
    let mut group = c.benchmark_group(name);
    group.sample_size(10);
    for vehicles in [50, 500, 5_000, 50_000] {
        let mut env = HighwayEnv::new(config(vehicles)).unwrap();
        group.throughput(Throughput::Elements(vehicles as u64));
        let mut seed = 0;
        group.bench_with_input(BenchmarkId::new("reset", vehicles), &vehicles, |b, _| {
            b.iter(|| {
                seed += 1;
                black_box(env.reset(Some(seed)))
            })
        });
        env.reset(Some(0));
        let mut t = 0;
        let actions = [1, 3, 1, 0, 1, 2, 4, 1];
        group.bench_with_input(BenchmarkId::new("step", vehicles), &vehicles, |b, _| {
            b.iter(|| {
                let s = env.step(black_box(actions[t % actions.len()])).unwrap();
                t += 1;
                if s.done() {
                    seed += 1;
                    env.reset(Some(seed));
                }
                black_box(s.reward)
            })
        });
    }
    group.finish();
}

fn scale(c: &mut Criterion) {
    scale_group(c, "scale", scaled);
    scale_group(c, "scale-4-lanes", four_lanes);
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30);
    targets = bench, scale
}
criterion_main!(benches);
