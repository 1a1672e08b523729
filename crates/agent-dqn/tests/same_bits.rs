//! The learners give the same bits on every kernel, and the bits this file pins.
//!
//! Short trainings of the presets' networks (the study's CartPole net, Stable-Baselines
//! 2's dueling double net with the Huber loss, the recommended highway net with
//! prioritized replay, rl-agents' ego-attention net, and the supervised trainer with both
//! losses) run once on every
//! kernel this CPU has; each gives one hash of its weights, and the hashes must agree
//! across kernels and equal the ones below. Any change of arithmetic anywhere in the
//! learners (a reordered sum, a fused or split multiply-add, another kernel's order)
//! changes a hash: a change that is meant must update them, and say why in its commit.

use agent_dqn::{
    Dqn, DqnConfig, EgoAttentionShape, Encoder, Init, Kernel, NetworkShape, QNetwork, Supervised,
    Targets, Transition,
};
use rl_core::rng_from_seed;

/// FNV-1a over the bits of every value.
fn hash(values: &[f32]) -> u64 {
    values.iter().fold(0xcbf2_9ce4_8422_2325, |h, v| {
        v.to_bits()
            .to_le_bytes()
            .iter()
            .fold(h, |h, &b| (h ^ b as u64).wrapping_mul(0x0100_0000_01b3))
    })
}

/// A deterministic observation of `dim` values in [-1, 1).
fn obs(k: usize, dim: usize) -> Vec<f32> {
    (0..dim)
        .map(|j| ((k * 37 + j * 11) % 23) as f32 / 11.5 - 1.0)
        .collect()
}

/// `updates` gradient steps of `config` on transitions of a made-up task; the hash
/// of the online network's weights afterwards.
fn train(mut config: DqnConfig, obs_dim: usize, n_actions: usize, updates: u64) -> u64 {
    config.learning_starts = 64;
    config.train_freq = 1;
    config.gradient_steps = 1;
    let mut agent = Dqn::new(config, obs_dim, n_actions).unwrap();
    let mut rng = rng_from_seed(7);
    let mut k = 0;
    while agent.updates() < updates {
        let (now, next) = (obs(k, obs_dim), obs(k + 1, obs_dim));
        let action = agent.act(&now, &mut rng).unwrap();
        let reward = if action == k % n_actions { 1.0 } else { -0.5 };
        let transition = Transition {
            obs: &now,
            action,
            reward,
            next_obs: &next,
            terminated: k % 40 == 39,
            truncated: false,
        };
        agent.observe(transition, &mut rng).unwrap();
        k += 1;
    }
    hash(agent.network().params())
}

/// 60 supervised steps on values and 60 on classes; the hash of the weights.
fn fit() -> u64 {
    let shape = NetworkShape {
        obs_dim: 12,
        n_actions: 5,
        hidden_layers: vec![128, 64],
        dueling: false,
        encoder: Default::default(),
    };
    let net = QNetwork::new(shape, Init::TorchDefault, &mut rng_from_seed(3)).unwrap();
    let mut fit = Supervised::new(net, 1e-3, Some(10.0)).unwrap();
    let rows = 48;
    let x: Vec<f32> = (0..rows).flat_map(|r| obs(r, 12)).collect();
    let values: Vec<f32> = (0..rows * 5).map(|v| ((v * 7) % 9) as f32 / 4.0).collect();
    let classes: Vec<usize> = (0..rows).map(|r| (r * 3) % 5).collect();
    for _ in 0..60 {
        fit.fit(&x, rows, Targets::Values(&values)).unwrap();
    }
    for _ in 0..60 {
        fit.fit(&x, rows, Targets::Actions(&classes)).unwrap();
    }
    hash(fit.network().params())
}

/// rl-agents' ego-attention DQN shape (embeddings [64, 64], 2 heads, decoder [64, 64])
/// over 5 rows of 7 features.
fn ego_attention() -> DqnConfig {
    let mut config = DqnConfig::stable_baselines3();
    config.hidden_layers = vec![64, 64];
    config.encoder = Encoder::EgoAttention(EgoAttentionShape::rl_agents(7));
    config.batch_size = 64;
    config
}

/// Every learner's hash on the calling thread's kernel.
fn hashes() -> [(&'static str, u64); 5] {
    [
        (
            "study_cartpole",
            train(DqnConfig::study_cartpole(), 4, 2, 6),
        ),
        (
            "stable_baselines2",
            train(DqnConfig::stable_baselines2(), 25, 5, 60),
        ),
        (
            "highway_recommended",
            train(DqnConfig::highway_recommended(), 105, 5, 8),
        ),
        ("supervised", fit()),
        ("ego_attention", train(ego_attention(), 35, 5, 8)),
    ]
}

/// The hashes every kernel gives, pinned.
const PINNED: [(&str, u64); 5] = [
    ("study_cartpole", 0xc992_6ef8_f15d_0ff6),
    ("stable_baselines2", 0x9b56_df4b_2183_5172),
    ("highway_recommended", 0xdc72_d67d_c201_3818),
    ("supervised", 0x2b5c_5663_8e37_8d85),
    ("ego_attention", 0x1750_0bdc_acef_05ae),
];

#[test]
fn every_kernel_trains_to_the_pinned_bits() {
    let kernels: Vec<Kernel> = Kernel::ALL
        .into_iter()
        .filter(|k| k.is_supported())
        .collect();
    assert!(kernels.contains(&Kernel::Portable));
    for kernel in kernels {
        let got = kernel.run(hashes).unwrap();
        println!("{kernel:?}: {got:x?}");
        assert_eq!(got, PINNED, "{kernel:?}");
    }
}

#[test]
fn a_kernel_the_cpu_lacks_is_refused() {
    for kernel in Kernel::ALL {
        let ran = kernel.run(|| ());
        assert_eq!(ran.is_ok(), kernel.is_supported(), "{kernel:?}");
        if let Err(err) = ran {
            assert!(err.to_string().contains("this CPU cannot run it"), "{err}");
        }
    }
}
