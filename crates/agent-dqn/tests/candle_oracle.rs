//! candle as the oracle: its autograd gives our backward pass's gradients, and it reads our weights files and writes the same tensors byte for byte.
//!
//! Built only with the `candle-oracle` feature (`cargo test -p agent-dqn
//! --features candle-oracle`), since candle takes minutes to build.

use agent_dqn::{EgoAttentionShape, Encoder, Init, NamedTensor, NetworkShape, QNetwork};
use candle_core::{Device, Tensor, Var};
use rl_core::rng_from_seed;
use std::collections::HashMap;

fn assert_close(got: &[f32], want: &[f32], tol: f32, what: &str) {
    assert_eq!(got.len(), want.len(), "{what}: lengths");
    for (g, w) in got.iter().zip(want) {
        assert!((g - w).abs() < tol, "{what}: got {got:?}, want {want:?}");
    }
}

fn network(dueling: bool) -> QNetwork {
    let shape = NetworkShape {
        obs_dim: 3,
        n_actions: 4,
        hidden_layers: vec![8, 5],
        dueling,
        encoder: Default::default(),
    };
    let mut rng = rng_from_seed(9);
    QNetwork::new(shape, Init::TorchDefault, &mut rng).unwrap()
}

fn to_candle(tensor: &NamedTensor) -> Tensor {
    Tensor::from_vec(tensor.values.clone(), tensor.shape.clone(), &Device::Cpu).unwrap()
}

/// candle's autograd on the same network gives the gradients of the explicit backward pass.
#[test]
fn backward_pass_matches_candle_autograd() {
    for dueling in [false, true] {
        let net = network(dueling);
        let rows = 6;
        let obs: Vec<f32> = (0..rows * 3)
            .map(|i| ((i * 7 % 11) as f32 - 5.0) / 3.0)
            .collect();
        let dq: Vec<f32> = (0..rows * 4)
            .map(|i| ((i * 5 % 9) as f32 - 4.0) / 4.0)
            .collect();
        let ours: HashMap<String, NamedTensor> = net
            .gradient_tensors(&obs, rows, &dq)
            .unwrap()
            .into_iter()
            .map(|t| (t.name.clone(), t))
            .collect();

        let device = Device::Cpu;
        let vars: HashMap<String, Var> = net
            .to_tensors()
            .iter()
            .map(|t| (t.name.clone(), Var::from_tensor(&to_candle(t)).unwrap()))
            .collect();
        let x = Tensor::from_vec(obs.clone(), (rows, 3), &device).unwrap();
        let tower = |name: &str| -> Tensor {
            let mut h = x.clone();
            for i in 0..3 {
                let w = vars[&format!("{name}.{i}.weight")].as_tensor();
                let b = vars[&format!("{name}.{i}.bias")].as_tensor();
                h = h.matmul(&w.t().unwrap()).unwrap().broadcast_add(b).unwrap();
                if i < 2 {
                    h = h.relu().unwrap();
                }
            }
            h
        };
        let q = if dueling {
            let a = tower("advantage");
            let v = tower("value");
            let mean = a.mean_keepdim(1).unwrap();
            a.broadcast_sub(&mean).unwrap().broadcast_add(&v).unwrap()
        } else {
            tower("q")
        };
        // The forward passes agree too.
        let q_ours = net.q_values_batch(&obs, rows).unwrap();
        let q_candle: Vec<f32> = q.flatten_all().unwrap().to_vec1().unwrap();
        assert_close(&q_ours, &q_candle, 1e-5, "forward");

        let dq_t = Tensor::from_vec(dq.clone(), (rows, 4), &device).unwrap();
        let objective = (q * dq_t).unwrap().sum_all().unwrap();
        let grads = objective.backward().unwrap();
        assert_eq!(ours.len(), vars.len());
        for (name, var) in &vars {
            let want: Vec<f32> = grads
                .get(var.as_tensor())
                .unwrap()
                .flatten_all()
                .unwrap()
                .to_vec1()
                .unwrap();
            assert_eq!(ours[name].shape, var.dims(), "{name}");
            assert_close(&ours[name].values, &want, 1e-4, name);
        }
    }
}

/// A safetensors file's header as JSON, and its data section.
fn header_and_data(bytes: &[u8]) -> (serde_json::Value, &[u8]) {
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let header = serde_json::from_slice(&bytes[8..8 + n]).unwrap();
    (header, &bytes[8 + n..])
}

/// candle loads the weights file we write, and writes the same tensors byte for byte:
/// the same data section and the same header entries; our header adds the metadata
/// (the tensors' checksums), which candle does not write. Our loader reads candle's file
/// (one without checksums) to the same weights.
#[test]
fn candle_reads_our_weights_and_writes_the_same_bytes() {
    let dir = std::env::temp_dir().join(format!("agent-dqn-oracle-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for dueling in [false, true] {
        let net = network(dueling);
        let ours = dir.join(format!("ours-{dueling}.safetensors"));
        net.save_safetensors(&ours).unwrap();

        let loaded = candle_core::safetensors::load(&ours, &Device::Cpu).unwrap();
        let tensors = net.to_tensors();
        assert_eq!(loaded.len(), tensors.len());
        for t in &tensors {
            let got = &loaded[&t.name];
            assert_eq!(got.dims(), t.shape.as_slice(), "{}", t.name);
            let values: Vec<f32> = got.flatten_all().unwrap().to_vec1().unwrap();
            assert_eq!(values, t.values, "{}", t.name);
        }

        let theirs = dir.join(format!("candle-{dueling}.safetensors"));
        let by_name: HashMap<String, Tensor> = tensors
            .iter()
            .map(|t| (t.name.clone(), to_candle(t)))
            .collect();
        candle_core::safetensors::save(&by_name, &theirs).unwrap();
        let (ours_bytes, theirs_bytes) = (
            std::fs::read(&ours).unwrap(),
            std::fs::read(&theirs).unwrap(),
        );
        let (mut our_header, our_data) = header_and_data(&ours_bytes);
        let (their_header, their_data) = header_and_data(&theirs_bytes);
        assert!(
            our_data == their_data,
            "dueling {dueling}: candle writes other tensor bytes"
        );
        let metadata = our_header
            .as_object_mut()
            .unwrap()
            .remove("__metadata__")
            .unwrap();
        assert_eq!(
            metadata.as_object().unwrap().keys().collect::<Vec<_>>(),
            ["crc32c"]
        );
        assert_eq!(
            our_header, their_header,
            "dueling {dueling}: candle writes other header entries"
        );

        let mut fresh = QNetwork::new(
            net.shape().clone(),
            Init::GlorotUniform,
            &mut rng_from_seed(1),
        )
        .unwrap();
        assert_ne!(fresh.params(), net.params());
        fresh.load_safetensors(&theirs).unwrap();
        assert_eq!(fresh.params(), net.params(), "dueling {dueling}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// An ego-attention network over rows of 3 features (presence first), 5 entities.
fn attention_network(dueling: bool) -> QNetwork {
    let shape = NetworkShape {
        obs_dim: 15,
        n_actions: 4,
        hidden_layers: vec![6],
        dueling,
        encoder: Encoder::EgoAttention(EgoAttentionShape {
            features: 3,
            embedding_layers: vec![8, 6],
            heads: 2,
            presence_feature: 0,
        }),
    };
    QNetwork::new(shape, Init::TorchDefault, &mut rng_from_seed(4)).unwrap()
}

/// candle's autograd through the same ego attention (rl-agents' `EgoAttentionNetwork`,
/// written here with candle's operations) gives the gradients of the explicit backward
/// pass, masked entities included.
#[test]
fn ego_attention_backward_matches_candle_autograd() {
    let (rows, n, f, e, heads) = (4, 5, 3, 6, 2);
    let d = e / heads;
    let mut obs: Vec<f32> = (0..rows * n * f)
        .map(|i| ((i * 7 % 13) as f32 - 6.0) / 4.0)
        .collect();
    // Presence: the ego always; others absent in a pattern that leaves each row some.
    for b in 0..rows {
        for j in 0..n {
            obs[(b * n + j) * f] = if j == 0 || (b + j) % 3 != 0 { 1.0 } else { 0.0 };
        }
    }
    for dueling in [false, true] {
        let net = attention_network(dueling);
        let dq: Vec<f32> = (0..rows * 4)
            .map(|i| ((i * 5 % 9) as f32 - 4.0) / 4.0)
            .collect();
        let ours: HashMap<String, NamedTensor> = net
            .gradient_tensors(&obs, rows, &dq)
            .unwrap()
            .into_iter()
            .map(|t| (t.name.clone(), t))
            .collect();

        let device = Device::Cpu;
        let vars: HashMap<String, Var> = net
            .to_tensors()
            .iter()
            .map(|t| (t.name.clone(), Var::from_tensor(&to_candle(t)).unwrap()))
            .collect();
        let var = |name: &str| vars[name].as_tensor().clone();
        let x = Tensor::from_vec(obs.clone(), (rows, n, f), &device).unwrap();
        let mlp = |prefix: &str, input: Tensor, layers: usize, relu_last: bool| -> Tensor {
            let mut h = input;
            for i in 0..layers {
                let w = var(&format!("{prefix}.{i}.weight"));
                let b = var(&format!("{prefix}.{i}.bias"));
                h = h
                    .matmul(&w.t().unwrap())
                    .unwrap()
                    .broadcast_add(&b)
                    .unwrap();
                if i + 1 < layers || relu_last {
                    h = h.relu().unwrap();
                }
            }
            h
        };
        let ego_in = x.narrow(1, 0, 1).unwrap().reshape((rows, f)).unwrap();
        let others_in = x
            .narrow(1, 1, n - 1)
            .unwrap()
            .reshape((rows * (n - 1), f))
            .unwrap();
        let ego = mlp("ego_embedding.layers", ego_in, 2, true);
        let others = mlp("others_embedding.layers", others_in, 2, true);
        let all = Tensor::cat(
            &[
                ego.reshape((rows, 1, e)).unwrap(),
                others.reshape((rows, n - 1, e)).unwrap(),
            ],
            1,
        )
        .unwrap()
        .reshape((rows * n, e))
        .unwrap();
        let project = |name: &str, t: &Tensor, entities: usize| -> Tensor {
            t.matmul(&var(&format!("attention_layer.{name}.weight")).t().unwrap())
                .unwrap()
                .reshape((rows, entities, heads, d))
                .unwrap()
                .transpose(1, 2)
                .unwrap()
                .contiguous()
                .unwrap()
        };
        let key = project("key_all", &all, n);
        let value = project("value_all", &all, n);
        let query = project("query_ego", &ego, 1);
        let scores = (query
            .matmul(&key.transpose(2, 3).unwrap().contiguous().unwrap())
            .unwrap()
            / (d as f64).sqrt())
        .unwrap();
        let keep: Vec<f32> = (0..rows * n).map(|i| obs[i * f]).collect();
        let keep = Tensor::from_vec(keep, (rows, 1, 1, n), &device).unwrap();
        let masked = ((keep.ones_like().unwrap() - &keep).unwrap() * -1e9).unwrap();
        let scores = scores
            .broadcast_mul(&keep)
            .unwrap()
            .broadcast_add(&masked)
            .unwrap();
        let max = scores.max_keepdim(3).unwrap().detach();
        let exp = scores.broadcast_sub(&max).unwrap().exp().unwrap();
        let p = exp.broadcast_div(&exp.sum_keepdim(3).unwrap()).unwrap();
        let att = p
            .matmul(&value)
            .unwrap()
            .transpose(1, 2)
            .unwrap()
            .contiguous()
            .unwrap()
            .reshape((rows, e))
            .unwrap();
        let combined = att
            .matmul(&var("attention_layer.attention_combine.weight").t().unwrap())
            .unwrap();
        let encoded = ((combined + &ego).unwrap() * 0.5).unwrap();
        let q = if dueling {
            let a = mlp("advantage", encoded.clone(), 2, false);
            let v = mlp("value", encoded, 2, false);
            let mean = a.mean_keepdim(1).unwrap();
            a.broadcast_sub(&mean).unwrap().broadcast_add(&v).unwrap()
        } else {
            mlp("q", encoded, 2, false)
        };
        let q_ours = net.q_values_batch(&obs, rows).unwrap();
        let q_candle: Vec<f32> = q.flatten_all().unwrap().to_vec1().unwrap();
        assert_close(&q_ours, &q_candle, 1e-5, "forward");

        let dq_t = Tensor::from_vec(dq.clone(), (rows, 4), &device).unwrap();
        let objective = (q * dq_t).unwrap().sum_all().unwrap();
        let grads = objective.backward().unwrap();
        assert_eq!(ours.len(), vars.len());
        for (name, var) in &vars {
            let want: Vec<f32> = grads
                .get(var.as_tensor())
                .unwrap()
                .flatten_all()
                .unwrap()
                .to_vec1()
                .unwrap();
            assert_eq!(ours[name].shape, var.dims(), "{name}");
            assert_close(&ours[name].values, &want, 1e-4, name);
        }
    }
}
