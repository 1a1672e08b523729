//! Cost of one shield decision on highway-v0 and highway-fast-v0, over a fixed set of scenes.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use env_highway::{HighwayConfig, HighwayEnv, MetaAction};
use rl_core::Env;
use safety_shield::{SafetyShield, ShieldCheck, ShieldConfig};

/// Scenes met by a shielded IDLE driver: every policy step of episodes from seeds 0, 1, ...
fn scenes(config: HighwayConfig, count: usize) -> Vec<HighwayEnv> {
    let mut env = HighwayEnv::new(config).unwrap();
    let mut shield = SafetyShield::new(ShieldConfig::default()).unwrap();
    let idle = env.action_index(MetaAction::Idle).unwrap();
    let mut out = Vec::with_capacity(count);
    let mut seed = 0;
    env.reset(Some(seed));
    while out.len() < count {
        out.push(env.clone());
        let a = shield.act(&env, idle);
        let s = env.step(a).unwrap();
        if s.terminated || s.truncated {
            seed += 1;
            env.reset(Some(seed));
        }
    }
    out
}

fn decisions(c: &mut Criterion, name: &str, config: HighwayConfig) {
    let scenes = scenes(config, 40);
    for (label, check) in [
        ("rollout", ShieldCheck::Rollout),
        ("pre-check", ShieldCheck::PreCheckThenRollout),
    ] {
        let shield = SafetyShield::new(ShieldConfig {
            check,
            ..ShieldConfig::default()
        })
        .unwrap();
        for proposal in [MetaAction::Idle, MetaAction::Faster] {
            let mut k = 0;
            c.bench_function(
                &format!("{name} decision, {label}, {} proposed", proposal.label()),
                |b| {
                    b.iter(|| {
                        let env = &scenes[k % scenes.len()];
                        k += 1;
                        let a = env.action_index(proposal).unwrap();
                        black_box(shield.decide(env, black_box(a)).chosen)
                    })
                },
            );
        }
    }
}

fn bench(c: &mut Criterion) {
    decisions(c, "highway-v0", HighwayConfig::highway_v0());
    decisions(c, "highway-fast-v0", HighwayConfig::highway_fast_v0());
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench
}
criterion_main!(benches);
