//! Push and sample costs of the replay buffers at batch 64, for CartPole (dim 4) and highway (dim 25) observations.

use criterion::{Criterion, criterion_group, criterion_main};
use replay_buffer::{Batch, PrioritizedReplayBuffer, ReplayBuffer, Transition};
use rl_core::rng_from_seed;
use std::hint::black_box;

const CAPACITY: usize = 50_000;
const BATCH: usize = 64;

fn benches(c: &mut Criterion) {
    for dim in [4usize, 25] {
        let obs: Vec<f32> = (0..dim).map(|j| j as f32).collect();
        let mut buffer = ReplayBuffer::new(CAPACITY, dim).unwrap();
        let mut prioritized = PrioritizedReplayBuffer::new(CAPACITY, dim, 0.6, 1e-6).unwrap();
        for k in 0..CAPACITY {
            buffer
                .push(Transition {
                    obs: &obs,
                    action: k % 2,
                    reward: 1.0,
                    next_obs: &obs,
                    terminated: false,
                    truncated: false,
                })
                .unwrap();
            prioritized
                .push(Transition {
                    obs: &obs,
                    action: k % 2,
                    reward: 1.0,
                    next_obs: &obs,
                    terminated: false,
                    truncated: false,
                })
                .unwrap();
        }
        c.bench_function(&format!("uniform push dim {dim}"), |b| {
            b.iter(|| {
                buffer
                    .push(Transition {
                        obs: black_box(&obs),
                        action: 1,
                        reward: 1.0,
                        next_obs: &obs,
                        terminated: false,
                        truncated: false,
                    })
                    .unwrap()
            })
        });
        let mut batch = Batch::new(BATCH, dim);
        let mut rng = rng_from_seed(0);
        c.bench_function(
            &format!("uniform sample_into batch {BATCH} dim {dim}"),
            |b| b.iter(|| buffer.sample_into(&mut batch, BATCH, &mut rng).unwrap()),
        );
        c.bench_function(&format!("prioritized push dim {dim}"), |b| {
            b.iter(|| {
                prioritized
                    .push(Transition {
                        obs: black_box(&obs),
                        action: 1,
                        reward: 1.0,
                        next_obs: &obs,
                        terminated: false,
                        truncated: false,
                    })
                    .unwrap()
            })
        });
        let errors = vec![0.5f32; BATCH];
        c.bench_function(
            &format!("prioritized sample_into + update batch {BATCH} dim {dim}"),
            |b| {
                b.iter(|| {
                    prioritized
                        .sample_into(&mut batch, BATCH, 0.4, &mut rng)
                        .unwrap();
                    prioritized
                        .update_priorities(&batch.indices, &errors)
                        .unwrap();
                })
            },
        );
    }
}

criterion_group!(name = group; config = Criterion::default().sample_size(20); targets = benches);
criterion_main!(group);
