//! The ego-attention network: its mask, its reading of the others as a set, its limits, its files and its learning.

use agent_dqn::{
    Dqn, DqnConfig, EgoAttentionShape, Encoder, Error, Init, NetworkShape, QNetwork, Supervised,
    Targets,
};
use rl_core::rng_from_seed;

const F: usize = 4;
const N: usize = 6;

fn shape(dueling: bool) -> NetworkShape {
    NetworkShape {
        obs_dim: N * F,
        n_actions: 3,
        hidden_layers: vec![16],
        dueling,
        encoder: Encoder::EgoAttention(EgoAttentionShape {
            features: F,
            embedding_layers: vec![12, 8],
            heads: 2,
            presence_feature: 0,
        }),
    }
}

fn network(dueling: bool) -> QNetwork {
    QNetwork::new(shape(dueling), Init::GlorotUniform, &mut rng_from_seed(2)).unwrap()
}

/// An observation: the ego, then `present` others, then absent rows of leftover values.
fn observation(k: usize, present: usize) -> Vec<f32> {
    let mut obs = Vec::new();
    for j in 0..N {
        obs.push(if j <= present { 1.0 } else { 0.0 });
        for i in 1..F {
            obs.push(((k * 31 + j * 7 + i * 3) % 17) as f32 / 8.0 - 1.0);
        }
    }
    obs
}

#[test]
fn absent_vehicles_change_nothing() {
    for dueling in [false, true] {
        let net = network(dueling);
        let obs = observation(1, 3);
        let mut other = obs.clone();
        for row in other.chunks_mut(F).skip(4) {
            for v in &mut row[1..] {
                *v = 9.5 - *v;
            }
        }
        // Rows 4 and 5 are absent: whatever they hold, the values keep every bit.
        assert_eq!(
            net.q_values(&obs).unwrap(),
            net.q_values(&other).unwrap(),
            "dueling {dueling}"
        );
        // A present row's change does change them.
        let mut moved = obs.clone();
        moved[2 * F + 1] += 0.5;
        assert_ne!(net.q_values(&obs).unwrap(), net.q_values(&moved).unwrap());
    }
}

#[test]
fn the_attention_weights_are_a_distribution_over_present_rows() {
    let net = network(false);
    let obs = observation(3, 2);
    let w = net.attention_weights(&obs).unwrap().unwrap();
    assert_eq!(w.len(), 2 * N);
    for head in w.chunks(N) {
        assert!((head.iter().sum::<f32>() - 1.0).abs() < 1e-6, "{head:?}");
        // Rows 3 to 5 are absent.
        assert_eq!(&head[3..], &[0.0; 3]);
        assert!(head[..3].iter().all(|&p| p > 0.0), "{head:?}");
    }
    let flat = QNetwork::new(
        NetworkShape {
            encoder: Encoder::Flat,
            ..shape(false)
        },
        Init::GlorotUniform,
        &mut rng_from_seed(0),
    )
    .unwrap();
    assert_eq!(flat.attention_weights(&obs).unwrap(), None);
    assert!(net.attention_weights(&obs[1..]).is_err());
}

#[test]
fn the_others_are_read_as_a_set() {
    let net = network(true);
    let obs = observation(2, 5);
    let mut swapped = obs.clone();
    // Exchange the rows of vehicles 1 and 4, and of 2 and 5.
    for (a, b) in [(1, 4), (2, 5)] {
        for i in 0..F {
            swapped.swap(a * F + i, b * F + i);
        }
    }
    let (q, q_swapped) = (net.q_values(&obs).unwrap(), net.q_values(&swapped).unwrap());
    for (x, y) in q.iter().zip(&q_swapped) {
        assert!((x - y).abs() < 1e-6, "{q:?} against {q_swapped:?}");
    }
    // The ego's row is not one of the set.
    let mut ego_swapped = obs.clone();
    for i in 0..F {
        ego_swapped.swap(i, F + i);
    }
    assert_ne!(q, net.q_values(&ego_swapped).unwrap());
}

#[test]
fn a_batch_gives_each_row_its_own_values() {
    let net = network(false);
    let rows: Vec<Vec<f32>> = (0..5).map(|k| observation(k, k)).collect();
    let batch: Vec<f32> = rows.concat();
    let q = net.q_values_batch(&batch, 5).unwrap();
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(&q[k * 3..k * 3 + 3], net.q_values(row).unwrap().as_slice());
    }
}

#[test]
fn shapes_it_cannot_read_are_refused_with_the_reason() {
    let bad = |change: &dyn Fn(&mut EgoAttentionShape), obs_dim: usize, says: &str| {
        let mut s = shape(false);
        s.obs_dim = obs_dim;
        let Encoder::EgoAttention(a) = &mut s.encoder else {
            unreachable!()
        };
        change(a);
        let err = QNetwork::new(s, Init::GlorotUniform, &mut rng_from_seed(0)).unwrap_err();
        assert!(
            matches!(
                err,
                Error::Config {
                    field: "encoder",
                    ..
                }
            ),
            "{err}"
        );
        assert!(err.to_string().contains(says), "{err}");
    };
    let length = "features that divides the observation's length";
    bad(
        &|_| {},
        N * F + 1,
        &format!("{length} 25 (rows of features, the ego's first), not 4"),
    );
    bad(&|a| a.features = 0, N * F, &format!("{length} 24"));
    bad(
        &|a| a.heads = 3,
        N * F,
        "heads that divides the feature size 8 (the last embedding width), not 3",
    );
    bad(
        &|a| a.heads = 0,
        N * F,
        "heads that divides the feature size 8",
    );
    bad(
        &|a| a.presence_feature = F,
        N * F,
        "a presence_feature below the 4 features, not 4",
    );
    bad(
        &|a| a.embedding_layers.clear(),
        N * F,
        "embedding_layers of one or more widths >= 1, not []",
    );
    bad(&|a| a.embedding_layers = vec![0, 8], N * F, "not [0, 8]");
    // The same reason from a DQN config, before anything is allocated.
    let mut config = DqnConfig::stable_baselines3();
    config.encoder = shape(false).encoder;
    let err = Dqn::new(config, N * F + 2, 3).unwrap_err();
    assert!(
        err.to_string().contains("invalid config field `encoder`"),
        "{err}"
    );
    assert!(err.to_string().contains(&format!("{length} 26")), "{err}");
}

#[test]
fn rl_agents_preset_has_its_parameter_count() {
    // rl-agents' highway ego-attention net on 15 vehicles of 7 features and 5 actions:
    // embeddings 7-64-64 twice (2 x 4,672), four 64 x 64 maps (16,384), decoder 64-64-64-5
    // (8,645): 34,373.
    let shape = NetworkShape {
        obs_dim: 15 * 7,
        n_actions: 5,
        hidden_layers: vec![64, 64],
        dueling: false,
        encoder: Encoder::EgoAttention(EgoAttentionShape::rl_agents(7)),
    };
    assert_eq!(shape.num_params(), 34_373);
    let net = QNetwork::new(shape, Init::GlorotUniform, &mut rng_from_seed(0)).unwrap();
    assert_eq!(net.num_params(), 34_373);
    let names: Vec<String> = net.to_tensors().into_iter().map(|t| t.name).collect();
    assert_eq!(
        names,
        [
            "ego_embedding.layers.0.weight",
            "ego_embedding.layers.0.bias",
            "ego_embedding.layers.1.weight",
            "ego_embedding.layers.1.bias",
            "others_embedding.layers.0.weight",
            "others_embedding.layers.0.bias",
            "others_embedding.layers.1.weight",
            "others_embedding.layers.1.bias",
            "attention_layer.value_all.weight",
            "attention_layer.key_all.weight",
            "attention_layer.query_ego.weight",
            "attention_layer.attention_combine.weight",
            "q.0.weight",
            "q.0.bias",
            "q.1.weight",
            "q.1.bias",
            "q.2.weight",
            "q.2.bias",
        ]
    );
}

#[test]
fn an_agent_saves_and_loads_with_its_encoder() {
    let dir = std::env::temp_dir().join(format!("agent-dqn-attention-{}", std::process::id()));
    let mut config = DqnConfig::stable_baselines3();
    config.hidden_layers = vec![16];
    config.encoder = shape(false).encoder;
    let agent = Dqn::new(config.clone(), N * F, 3).unwrap();
    agent.save(&dir).unwrap();
    let loaded = Dqn::load(&dir).unwrap();
    assert_eq!(loaded.network().params(), agent.network().params());
    assert_eq!(loaded.network().shape(), agent.network().shape());
    assert_eq!(loaded.config().encoder, config.encoder);
    // A flat network of the same sizes is another shape, refused by its name.
    let mut flat = config;
    flat.encoder = Encoder::Flat;
    let mut other = Dqn::new(flat, N * F, 3).unwrap();
    let err = other.load_weights(&dir).unwrap_err();
    assert!(err.to_string().contains("ego attention"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn it_learns_a_function_of_the_set() {
    // The values: the largest second feature among present others, the number of present
    // others over 5, and the ego's third feature: what a flat net must learn per slot.
    let rows = 64;
    let obs: Vec<Vec<f32>> = (0..rows).map(|k| observation(k * 5 + 3, k % 6)).collect();
    let targets: Vec<f32> = obs
        .iter()
        .flat_map(|o| {
            let present: Vec<&[f32]> = o.chunks(F).skip(1).filter(|r| r[0] > 0.5).collect();
            let max = present.iter().map(|r| r[1]).fold(-1.0f32, f32::max);
            [max, present.len() as f32 / 5.0, o[2]]
        })
        .collect();
    let x = obs.concat();
    let net = QNetwork::new(shape(false), Init::GlorotUniform, &mut rng_from_seed(5)).unwrap();
    let mut fit = Supervised::new(net, 3e-3, None).unwrap();
    let first = fit.fit(&x, rows, Targets::Values(&targets)).unwrap();
    let mut last = first;
    for _ in 0..1500 {
        last = fit.fit(&x, rows, Targets::Values(&targets)).unwrap();
    }
    assert!(last.loss < first.loss * 0.05, "{first:?} -> {last:?}");
}
