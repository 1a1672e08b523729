//! Speed of the scenario envs: one policy step of each (the same cycle of
//! actions as highway-v0's bench, reset at each episode's end), and a reset; and a
//! step of merge and roundabout with the GrayscaleObservation; and the intersection's
//! step (on the regulated road, with the vehicle that may enter after it; two agents' on
//! intersection-multi-agent-v0) and reset (its three seconds of warm-up).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use env_highway::config::{GrayscaleConfig, ObservationConfig};
use env_highway::scenarios::env::{Scenario, ScenarioEnv};
use env_highway::scenarios::exit::Exit;
use env_highway::scenarios::intersection::Intersection;
use env_highway::scenarios::intersection_env::IntersectionEnv;
use env_highway::scenarios::merge::{Merge, MergeGeneric};
use env_highway::scenarios::roundabout::{Roundabout, RoundaboutGeneric};
use env_highway::scenarios::two_way::TwoWay;
use env_highway::scenarios::u_turn::UTurn;
use rl_core::Env;

fn steps<S: Scenario>(c: &mut Criterion, scenario: S) {
    steps_with(c, scenario, "", &serde_json::json!({}));
}

fn steps_with<S: Scenario>(
    c: &mut Criterion,
    scenario: S,
    label: &str,
    config: &serde_json::Value,
) {
    let name = format!("{}{label}", scenario.id());
    let mut env = ScenarioEnv::new(scenario, config, 0).unwrap();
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
    let mut seed = 0;
    c.bench_function(&format!("{name} reset"), |b| {
        b.iter(|| {
            seed += 1;
            black_box(env.reset(Some(seed)))
        })
    });
}

fn intersection(c: &mut Criterion, scenario: Intersection) {
    let mut env = IntersectionEnv::new(scenario, &serde_json::json!({}), 0).unwrap();
    let (mut episode, mut t) = (0, 0);
    // SLOWER, IDLE, FASTER: IDLE-heavy as the others' cycle.
    let actions = [1, 2, 1, 0, 1, 2, 0, 1];
    let agents = env.agent_count();
    c.bench_function(&format!("{} step (IDLE-heavy cycle)", scenario.id()), |b| {
        b.iter(|| {
            // Each agent its own action of the cycle, on the multi-agent ids.
            let each: Vec<usize> = (0..agents)
                .map(|k| actions[(t + 3 * k) % actions.len()])
                .collect();
            let s = env.step_agents(black_box(&each)).unwrap();
            t += 1;
            if s.done() {
                episode += 1;
                env.reset(Some(episode));
            }
            black_box(s.reward)
        })
    });
    let mut seed = 0;
    c.bench_function(&format!("{} reset", scenario.id()), |b| {
        b.iter(|| {
            seed += 1;
            black_box(env.reset(Some(seed)))
        })
    });
}

fn bench(c: &mut Criterion) {
    intersection(c, Intersection::V0);
    intersection(c, Intersection::V2);
    intersection(c, Intersection::MultiAgentV0);
    steps(c, Exit::V0);
    steps(c, Exit::V1);
    steps(c, Merge::V0);
    steps(c, Merge::V1);
    steps(c, Roundabout::V0);
    steps(c, Roundabout::V1);
    steps(c, MergeGeneric::V0);
    steps(c, RoundaboutGeneric::V0);
    steps(c, TwoWay);
    steps(c, UTurn::V0);
    steps(c, UTurn::V1);
    // highway-env's CNN observation: four stacked 128 x 64 pictures.
    let grayscale = serde_json::json!({"observation": ObservationConfig::GrayscaleObservation(
        GrayscaleConfig::highway_env_docs(),
    )});
    steps_with(c, Merge::V0, " grayscale", &grayscale);
    steps_with(c, Roundabout::V0, " grayscale", &grayscale);
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30);
    targets = bench
}
criterion_main!(benches);
