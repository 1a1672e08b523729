//! Cost of one DQN gradient step and of one greedy action, for the study's CartPole net, the SB2 highway net, the recommended highway net and rl-agents' ego-attention net.
//!
//! Stable-Baselines3 with torch on one thread does about 277 updates per
//! second on the study's 4-512-256-64-2 network at batch 64 (3.6 ms each).
//! `python/bench/attention_update.py` times the ego-attention update in PyTorch.

use agent_dqn::{Dqn, DqnConfig, EgoAttentionShape, Encoder, Loss, Transition};
use criterion::{Criterion, criterion_group, criterion_main};
use rl_core::rng_from_seed;
use std::hint::black_box;

/// An agent of `config` whose replay memory holds `fill` pseudo-random transitions.
fn filled_agent(config: DqnConfig, obs_dim: usize, n_actions: usize, fill: usize) -> Dqn {
    let config = DqnConfig {
        learning_starts: u64::MAX - 1,
        ..config
    };
    let mut agent = Dqn::new(config, obs_dim, n_actions).unwrap();
    let mut rng = rng_from_seed(0);
    for k in 0..fill {
        let obs: Vec<f32> = (0..obs_dim)
            .map(|j| ((k * 31 + j * 7) % 19) as f32 / 19.0 - 0.5)
            .collect();
        let next: Vec<f32> = obs.iter().map(|v| v + 0.01).collect();
        agent
            .observe(
                Transition {
                    obs: &obs,
                    action: k % n_actions,
                    reward: 1.0,
                    next_obs: &next,
                    terminated: k % 50 == 49,
                    truncated: false,
                },
                &mut rng,
            )
            .unwrap();
    }
    agent
}

/// rl-agents' ego-attention DQN on highway-env: embeddings [64, 64], 2 heads, decoder
/// [64, 64], double Q, no dueling, mean squared error, Adam at 5e-4, batch 64, a memory of
/// 15,000.
fn ego_attention() -> DqnConfig {
    DqnConfig {
        hidden_layers: vec![64, 64],
        dueling: false,
        double_q: true,
        encoder: Encoder::EgoAttention(EgoAttentionShape::rl_agents(7)),
        loss: Loss::Mse,
        max_grad_norm: None,
        learning_rate: 5e-4,
        batch_size: 64,
        buffer_size: 15_000,
        ..DqnConfig::stable_baselines3()
    }
}

fn benches(c: &mut Criterion) {
    let cases = [
        (
            "study_cartpole 4-512-256-64-2 batch 64",
            DqnConfig::study_cartpole(),
            4,
            2,
        ),
        (
            "stable_baselines2 25-[64,64]x2 dueling double batch 32",
            DqnConfig::stable_baselines2(),
            25,
            5,
        ),
        (
            "highway_recommended 105-[256,256]x2 dueling double prioritized batch 64",
            DqnConfig::highway_recommended(),
            105,
            5,
        ),
        (
            "ego_attention 15x7 rl-agents [64,64] 2 heads double batch 64",
            ego_attention(),
            105,
            5,
        ),
    ];
    for (name, config, obs_dim, n_actions) in cases {
        let mut agent = filled_agent(config, obs_dim, n_actions, 2000);
        let mut rng = rng_from_seed(1);
        c.bench_function(&format!("update {name}"), |b| {
            b.iter(|| agent.update(&mut rng).unwrap())
        });
        let obs = vec![0.1f32; obs_dim];
        c.bench_function(&format!("greedy batch 1 {name}"), |b| {
            b.iter(|| agent.greedy(black_box(&obs)).unwrap())
        });
    }
}

criterion_group!(name = group; config = Criterion::default().sample_size(30); targets = benches);
criterion_main!(group);
