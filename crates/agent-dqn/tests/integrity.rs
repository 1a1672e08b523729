//! Integrity of saved files and limits of configs: a damaged, altered or non-finite file is refused with its name and both checksums, a file without checksums loads with a warning, and a config too large for the limits is refused with the sizes.

use agent_dqn::{
    CHECKPOINT_STATE, CHECKPOINT_TENSORS, CONFIG_FILE, Dqn, DqnConfig, Error, MAX_HIDDEN_LAYERS,
    MAX_NETWORK_PARAMS, MAX_ROUND_WORK, MAX_UPDATE_BYTES, NetworkShape, Transition, WEIGHTS_FILE,
};
use rl_core::rng_from_seed;
use rl_io::testing::{capture_warnings, warnings_about};
use rl_io::{Crc32c, IntegrityError};
use safetensors::{Dtype, SafeTensors};
use std::borrow::Cow;
use std::path::{Path, PathBuf};

fn scratch_dir(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("agent-dqn-integrity-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn small(prioritized_replay: bool) -> DqnConfig {
    DqnConfig {
        hidden_layers: vec![8, 6],
        dueling: false,
        learning_starts: 10,
        batch_size: 8,
        prioritized_replay,
        ..DqnConfig::stable_baselines2()
    }
}

fn trained_agent(config: DqnConfig) -> Dqn {
    let mut agent = Dqn::new(config, 4, 3).unwrap();
    let mut rng = rng_from_seed(1);
    for k in 0..40 {
        let obs: Vec<f32> = (0..4).map(|j| ((k + j) % 5) as f32 / 5.0).collect();
        agent
            .observe(
                Transition {
                    obs: &obs,
                    action: k % 3,
                    reward: 1.0,
                    next_obs: &obs,
                    terminated: k % 9 == 0,
                    truncated: false,
                },
                &mut rng,
            )
            .unwrap();
    }
    agent
}

/// Where the data of tensor `name` lies in the safetensors file `bytes`.
fn data_range(bytes: &[u8], name: &str) -> std::ops::Range<usize> {
    let file = SafeTensors::deserialize(bytes).unwrap();
    let data = file.tensor(name).unwrap().data();
    let start = data.as_ptr() as usize - bytes.as_ptr() as usize;
    start..start + data.len()
}

/// Each tensor of a safetensors file: name, dtype, shape, bytes, in file order.
fn tensors_of(bytes: &[u8]) -> Vec<(String, Dtype, Vec<usize>, Vec<u8>)> {
    let file = SafeTensors::deserialize(bytes).unwrap();
    let mut tensors: Vec<_> = file
        .tensors()
        .into_iter()
        .map(|(name, view)| {
            let start = view.data().as_ptr() as usize;
            (start, name, view)
        })
        .collect();
    tensors.sort_by_key(|t| t.0);
    tensors
        .into_iter()
        .map(|(_, name, v)| (name, v.dtype(), v.shape().to_vec(), v.data().to_vec()))
        .collect()
}

struct Raw<'a>(Dtype, &'a [usize], &'a [u8]);

impl safetensors::View for &Raw<'_> {
    fn dtype(&self) -> Dtype {
        self.0
    }
    fn shape(&self) -> &[usize] {
        self.1
    }
    fn data(&self) -> Cow<'_, [u8]> {
        Cow::Borrowed(self.2)
    }
    fn data_len(&self) -> usize {
        self.2.len()
    }
}

/// A safetensors file of `tensors`, written through the safetensors crate: with each
/// tensor's checksum in the metadata as this crate writes it, or with no metadata.
fn write_tensors(
    tensors: &[(String, Dtype, Vec<usize>, Vec<u8>)],
    with_checksums: bool,
) -> Vec<u8> {
    let raws: Vec<(String, Raw<'_>)> = tensors
        .iter()
        .map(|(n, d, s, b)| (n.clone(), Raw(*d, s, b)))
        .collect();
    let metadata = with_checksums.then(|| {
        let list: Vec<String> = tensors
            .iter()
            .map(|(n, _, _, b)| format!("{n}:{}", Crc32c::of(b)))
            .collect();
        // The map type is the safetensors crate's (std's or hashbrown's, by its features).
        [("crc32c".to_string(), list.join(","))]
            .into_iter()
            .collect()
    });
    safetensors::serialize(raws.iter().map(|(n, r)| (n.as_str(), r)), metadata).unwrap()
}

fn assert_mismatch(err: &Error, path: &Path, part: &str, expected: Crc32c, found: Crc32c) {
    match err {
        Error::Integrity(IntegrityError::Mismatch {
            path: p,
            part: q,
            expected: e,
            found: f,
        }) => {
            assert_eq!((p.as_path(), q.as_str()), (path, part));
            assert_eq!((*e, *f), (expected, found));
        }
        other => panic!("expected a checksum mismatch, got {other}"),
    }
    let message = err.to_string();
    assert!(
        message.contains(&path.display().to_string())
            && message.contains(&format!("expected CRC-32C {expected}, found {found}")),
        "{message}"
    );
}

#[test]
fn damaged_weights_are_refused_with_the_file_the_tensor_and_both_checksums() {
    let dir = scratch_dir("damaged-weights");
    trained_agent(small(false)).save(&dir).unwrap();
    let path = dir.join(WEIGHTS_FILE);
    let original = std::fs::read(&path).unwrap();
    let range = data_range(&original, "q.1.weight");
    let expected = Crc32c::of(&original[range.clone()]);

    // The first weight overwritten with NaN, then one bit of another flipped.
    let mut nan = original.clone();
    nan[range.start..range.start + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    let mut flipped = original.clone();
    flipped[range.start + 9] ^= 0x10;
    for damaged in [nan, flipped] {
        std::fs::write(&path, &damaged).unwrap();
        let found = Crc32c::of(&damaged[range.clone()]);
        assert_ne!(found, expected);
        let err = Dqn::load(&dir).unwrap_err();
        assert_mismatch(&err, &path, "tensor `q.1.weight`", expected, found);
        let err = agent_dqn::load_network(&dir).unwrap_err();
        assert_mismatch(&err, &path, "tensor `q.1.weight`", expected, found);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_nan_weight_with_a_correct_checksum_is_refused_with_the_tensor() {
    let dir = scratch_dir("nan-weight");
    trained_agent(small(false)).save(&dir).unwrap();
    let path = dir.join(WEIGHTS_FILE);
    for bad in [f32::NAN, f32::NEG_INFINITY] {
        let mut tensors = tensors_of(&std::fs::read(&path).unwrap());
        let bias = tensors.iter_mut().find(|t| t.0 == "q.2.bias").unwrap();
        bias.3[4..8].copy_from_slice(&bad.to_le_bytes());
        std::fs::write(&path, write_tensors(&tensors, true)).unwrap();
        let err = Dqn::load(&dir).unwrap_err();
        assert!(
            matches!(&err, Error::NonFinite { name, index: 1, .. } if name == "q.2.bias"),
            "{err}"
        );
        let message = err.to_string();
        assert!(
            message.contains("model.safetensors: tensor `q.2.bias` holds")
                && message.contains("but its values are finite numbers"),
            "{message}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_edited_config_is_refused_and_an_unsealed_one_loads_with_a_warning() {
    capture_warnings();
    let dir = scratch_dir("config-seal");
    let agent = trained_agent(small(false));
    agent.save(&dir).unwrap();
    let path = dir.join(CONFIG_FILE);
    let sealed = std::fs::read_to_string(&path).unwrap();
    assert!(sealed.starts_with("{\"crc32c\":\""), "{sealed}");
    std::fs::write(&path, sealed.replace("\"gamma\": 0.99", "\"gamma\": 0.5")).unwrap();
    let err = Dqn::load(&dir).unwrap_err();
    assert!(
        matches!(err, Error::Integrity(IntegrityError::Mismatch { .. })),
        "{err}"
    );
    assert!(
        err.to_string()
            .contains("config.json: the file does not match"),
        "{err}"
    );

    let unsealed = rl_io::open_json(&path, sealed).unwrap().text;
    std::fs::write(&path, unsealed).unwrap();
    let loaded = Dqn::load(&dir).unwrap();
    assert_eq!(loaded.network().params(), agent.network().params());
    let warnings = warnings_about(&path);
    assert!(
        warnings.len() == 1 && warnings[0].contains("carries no checksum"),
        "{warnings:?}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn weights_written_before_checksums_load_with_a_warning_naming_the_file() {
    capture_warnings();
    let dir = scratch_dir("legacy-weights");
    let agent = trained_agent(small(true));
    agent.save(&dir).unwrap();
    let path = dir.join(WEIGHTS_FILE);
    let tensors = tensors_of(&std::fs::read(&path).unwrap());
    std::fs::write(&path, write_tensors(&tensors, false)).unwrap();
    assert!(warnings_about(&path).is_empty());

    let loaded = Dqn::load(&dir).unwrap();
    assert_eq!(loaded.network().params(), agent.network().params());
    let warnings = warnings_about(&path);
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(
        warnings[0].contains("model.safetensors carries no checksum"),
        "{warnings:?}"
    );
    // Without checksums the finiteness check still holds.
    let mut tensors = tensors;
    tensors[0].3[0..4].copy_from_slice(&f32::NAN.to_le_bytes());
    std::fs::write(&path, write_tensors(&tensors, false)).unwrap();
    assert!(matches!(Dqn::load(&dir), Err(Error::NonFinite { .. })));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The text of a checkpoint's JSON without its seal, as a value.
fn checkpoint_json(dir: &Path) -> serde_json::Value {
    let path = dir.join(CHECKPOINT_STATE);
    let text = std::fs::read_to_string(&path).unwrap();
    serde_json::from_str(&rl_io::open_json(&path, text).unwrap().text).unwrap()
}

fn write_checkpoint_json(dir: &Path, state: &serde_json::Value, sealed: bool) {
    let text = serde_json::to_string_pretty(state).unwrap();
    let text = if sealed {
        rl_io::seal_json(&text)
    } else {
        text
    };
    std::fs::write(dir.join(CHECKPOINT_STATE), text).unwrap();
}

#[test]
fn a_damaged_checkpoint_is_refused_with_the_file_and_both_checksums() {
    let dir = scratch_dir("damaged-checkpoint");
    let agent = trained_agent(small(true));
    agent.save_checkpoint(&dir, &rng_from_seed(3)).unwrap();
    let path = dir.join(CHECKPOINT_TENSORS);
    let original = std::fs::read(&path).unwrap();
    let expected = Crc32c::of(&original);
    let recorded = checkpoint_json(&dir)["tensors_crc32c"].clone();
    assert_eq!(recorded, expected.to_string());

    let range = data_range(&original, "adam.v");
    let mut nan = original.clone();
    nan[range.start..range.start + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    let mut flipped = original.clone();
    flipped[data_range(&original, "replay.obs").start + 2] ^= 0x01;
    for damaged in [nan, flipped] {
        std::fs::write(&path, &damaged).unwrap();
        let err = Dqn::load_checkpoint(&dir).unwrap_err();
        assert_mismatch(&err, &path, "the file", expected, Crc32c::of(&damaged));
    }

    // An altered checkpoint.json is refused too.
    std::fs::write(&path, &original).unwrap();
    let state_path = dir.join(CHECKPOINT_STATE);
    let sealed = std::fs::read_to_string(&state_path).unwrap();
    let edited = sealed.replacen("\"steps\": 40", "\"steps\": 41", 1);
    assert_ne!(edited, sealed);
    std::fs::write(&state_path, edited).unwrap();
    let err = Dqn::load_checkpoint(&dir).unwrap_err().to_string();
    assert!(
        err.contains("checkpoint.json: the file does not match its recorded checksum"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn non_finite_checkpoint_values_with_correct_checksums_are_refused_with_the_tensor() {
    let dir = scratch_dir("nan-checkpoint");
    trained_agent(small(true))
        .save_checkpoint(&dir, &rng_from_seed(3))
        .unwrap();
    let path = dir.join(CHECKPOINT_TENSORS);
    let original = tensors_of(&std::fs::read(&path).unwrap());
    for (name, value, why) in [
        ("online", f32::NAN, "holds NaN at index 2"),
        ("target", f32::INFINITY, "holds inf at index 2"),
        ("adam.m", f32::NAN, "holds NaN at index 2"),
        ("adam.v", -1.0, "second moments are >= 0"),
        ("replay.obs", f32::NAN, "holds NaN at index 2"),
        (
            "replay.next_obs",
            f32::NEG_INFINITY,
            "holds -inf at index 2",
        ),
        ("replay.rewards", f32::NAN, "holds NaN at index 2"),
    ] {
        let mut tensors = original.clone();
        let tensor = tensors.iter_mut().find(|t| t.0 == name).unwrap();
        tensor.3[8..12].copy_from_slice(&value.to_le_bytes());
        let bytes = write_tensors(&tensors, true);
        std::fs::write(&path, &bytes).unwrap();
        let mut state = checkpoint_json(&dir);
        state["tensors_crc32c"] = Crc32c::of(&bytes).to_string().into();
        write_checkpoint_json(&dir, &state, true);
        let err = Dqn::load_checkpoint(&dir).unwrap_err().to_string();
        assert!(
            err.contains(&format!("checkpoint.safetensors: tensor `{name}`")) && err.contains(why),
            "{name}: {err}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_checkpoint_written_before_checksums_loads_with_a_warning_for_each_file() {
    capture_warnings();
    let dir = scratch_dir("legacy-checkpoint");
    let mut agent = trained_agent(small(true));
    let mut rng = rng_from_seed(3);
    agent.save_checkpoint(&dir, &rng).unwrap();
    let path = dir.join(CHECKPOINT_TENSORS);
    let tensors = tensors_of(&std::fs::read(&path).unwrap());
    std::fs::write(&path, write_tensors(&tensors, false)).unwrap();
    let mut state = checkpoint_json(&dir);
    state.as_object_mut().unwrap().remove("tensors_crc32c");
    write_checkpoint_json(&dir, &state, false);

    let (mut resumed, mut resumed_rng) = Dqn::load_checkpoint(&dir).unwrap();
    for file in [&path, &dir.join(CHECKPOINT_STATE)] {
        let warnings = warnings_about(file);
        assert!(
            warnings.iter().any(|w| w.contains("carries no checksum")),
            "{}: {warnings:?}",
            file.display()
        );
    }
    // And it resumes exactly.
    let obs = [0.3, 0.1, -0.2, 0.5];
    for _ in 0..10 {
        let a = agent.act(&obs, &mut rng).unwrap();
        assert_eq!(resumed.act(&obs, &mut resumed_rng).unwrap(), a);
        agent
            .observe(
                Transition {
                    obs: &obs,
                    action: a,
                    reward: 0.5,
                    next_obs: &obs,
                    terminated: false,
                    truncated: false,
                },
                &mut rng,
            )
            .unwrap();
        resumed
            .observe(
                Transition {
                    obs: &obs,
                    action: a,
                    reward: 0.5,
                    next_obs: &obs,
                    terminated: false,
                    truncated: false,
                },
                &mut resumed_rng,
            )
            .unwrap();
    }
    assert_eq!(resumed.network().params(), agent.network().params());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_checkpoint_declaring_too_much_is_refused_before_allocating() {
    let dir = scratch_dir("declared-sizes");
    trained_agent(small(false))
        .save_checkpoint(&dir, &rng_from_seed(3))
        .unwrap();
    let original = checkpoint_json(&dir);

    // A capacity beyond the replay limit, declared consistently.
    let mut state = original.clone();
    state["config"]["buffer_size"] = 1_000_000_000_000u64.into();
    state["replay"]["capacity"] = 1_000_000_000_000u64.into();
    write_checkpoint_json(&dir, &state, true);
    let err = Dqn::load_checkpoint(&dir).unwrap_err().to_string();
    assert!(
        err.starts_with("buffer_size: 1000000000000 transitions of 2 x 4 f32 would need 41.8 TiB")
            && err.ends_with("the limit is 512 MiB"),
        "{err}"
    );

    // A replay length over the capacity.
    let mut state = original.clone();
    state["replay"]["len"] = 60_000.into();
    write_checkpoint_json(&dir, &state, true);
    let err = Dqn::load_checkpoint(&dir).unwrap_err().to_string();
    assert!(
        err.contains("60000 transitions in a capacity of 50000"),
        "{err}"
    );

    // A tensor file longer than the declared sizes and a header take is refused unread.
    write_checkpoint_json(&dir, &original, true);
    let path = dir.join(CHECKPOINT_TENSORS);
    let mut bytes = std::fs::read(&path).unwrap();
    let data = bytes.len() as u64;
    bytes.resize(bytes.len() + (2 << 20), 0);
    std::fs::write(&path, &bytes).unwrap();
    let err = Dqn::load_checkpoint(&dir).unwrap_err().to_string();
    assert!(
        err.contains(&format!("checkpoint.safetensors: it is {} bytes long, but the checkpoint its checkpoint.json describes takes at most", bytes.len())),
        "{err}"
    );
    bytes.truncate(data as usize);
    std::fs::write(&path, &bytes).unwrap();
    assert!(Dqn::load_checkpoint(&dir).is_ok());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The stable-baselines 3 config with the given hidden layers, as small as its checks allow otherwise.
fn sized(hidden_layers: Vec<usize>) -> DqnConfig {
    DqnConfig {
        hidden_layers,
        buffer_size: 1000,
        ..DqnConfig::stable_baselines3()
    }
}

#[test]
fn each_limit_refuses_just_above_it_with_the_sizes() {
    // Replay memory: 2 x 25 f32, an action, a reward and two flags per transition.
    let limit = replay_buffer::MAX_BYTES.0;
    let largest = (limit / (8 * 25 + 14)) as usize;
    let config = |buffer_size| DqnConfig {
        buffer_size,
        ..sized(vec![64, 64])
    };
    config(largest).validate_for(25, 5).unwrap();
    let err = config(largest + 1).validate_for(25, 5).unwrap_err();
    assert_eq!(
        err.to_string(),
        format!(
            "buffer_size: {} transitions of 2 x 25 f32 would need 512.0 MiB ({} bytes); the limit is 512 MiB",
            largest + 1,
            (largest as u128 + 1) * 214
        )
    );
    // The observation-free check takes the smallest observation, one float.
    assert!(config(largest + 1).validate().is_ok());
    let err = config((limit / 22) as usize + 1).validate().unwrap_err();
    assert!(
        err.to_string()
            .contains("transitions of 2 x 1 f32 would need 512.0 MiB")
            && err.to_string().contains(
                "bytes), even with the smallest observation (one float); the limit is 512 MiB"
            ),
        "{err}"
    );

    // Parameters: 4096 -> w -> 1 has 4097 w + (w + 1) of them.
    let widest = ((MAX_NETWORK_PARAMS - 1) / 4098) as usize;
    sized(vec![widest]).validate_for(4096, 1).unwrap();
    let err = sized(vec![widest + 1]).validate_for(4096, 1).unwrap_err();
    let params = 4098 * (widest as u128 + 1) + 1;
    assert_eq!(
        err.to_string(),
        format!(
            "hidden_layers: a 4096-{}-1 network would have {params} parameters, 64.0 MiB ({} bytes) of f32; the limit is {MAX_NETWORK_PARAMS} parameters",
            widest + 1,
            4 * params,
        )
    );
    let shape = NetworkShape {
        obs_dim: 4096,
        n_actions: 1,
        hidden_layers: vec![widest + 1],
        dueling: false,
        encoder: Default::default(),
    };
    let err = agent_dqn::QNetwork::new(shape, agent_dqn::Init::TorchDefault, &mut rng_from_seed(0))
        .unwrap_err();
    assert!(
        err.to_string().starts_with("network shape: a 4096-"),
        "{err}"
    );
    // An absurd width is refused, not overflowed.
    assert!(sized(vec![usize::MAX, usize::MAX]).validate().is_err());

    // Layers.
    sized(vec![2; MAX_HIDDEN_LAYERS])
        .validate_for(4, 2)
        .unwrap();
    let err = sized(vec![2; MAX_HIDDEN_LAYERS + 1])
        .validate_for(4, 2)
        .unwrap_err();
    assert_eq!(
        err.to_string(),
        format!(
            "hidden_layers: {} hidden layers; the limit is {MAX_HIDDEN_LAYERS}",
            MAX_HIDDEN_LAYERS + 1
        )
    );

    // Update buffers: per row 4 x 4 + 8 floats, and 4 per layer output (64 + 64 + 2).
    let per_row = (4 * 4 + 8 + 4 * 130) * 4;
    let largest = (MAX_UPDATE_BYTES.0 / per_row) as usize;
    let config = |batch_size| DqnConfig {
        batch_size,
        ..sized(vec![64, 64])
    };
    config(largest).validate_for(4, 2).unwrap();
    let err = config(largest + 1).validate_for(4, 2).unwrap_err();
    assert!(
        err.to_string().starts_with(&format!(
            "batch_size: batches of {} rows through a 4-64-64-2 network would need 64.0 MiB (",
            largest + 1
        )) && err.to_string().ends_with("; the limit is 64 MiB"),
        "{err}"
    );

    // A training round's work: gradient steps x batch x parameters.
    let params = (4 + 1) * 64 + (64 + 1) * 64 + (64 + 1) * 2;
    let most = (MAX_ROUND_WORK / (32 * params)) as usize;
    let config = |gradient_steps| DqnConfig {
        gradient_steps,
        ..sized(vec![64, 64])
    };
    config(most).validate_for(4, 2).unwrap();
    let err = config(most + 1).validate_for(4, 2).unwrap_err();
    assert_eq!(
        err.to_string(),
        format!(
            "gradient_steps: {} gradient steps of 32 rows through {params} parameters per training round would be {} parameter-rows of work; the limit is {MAX_ROUND_WORK} (about 25 s of one core)",
            most + 1,
            (most as u128 + 1) * 32 * params
        )
    );
    // Dqn::new checks before it allocates.
    assert!(matches!(
        Dqn::new(config(most + 1), 4, 2),
        Err(Error::Limit {
            field: "gradient_steps",
            ..
        })
    ));
}

/// Every number a checkpoint.json declares, set to extreme values with a valid seal, is
/// loaded or refused, never a panic or an allocation beyond the limits: what a fuzzer
/// that gets past the checksums would try first.
#[test]
fn extreme_declared_values_are_refused_without_a_panic() {
    for prioritized in [false, true] {
        let dir = scratch_dir(&format!("extremes-{prioritized}"));
        trained_agent(small(prioritized))
            .save_checkpoint(&dir, &rng_from_seed(3))
            .unwrap();
        let original = checkpoint_json(&dir);
        let mut numbers = Vec::new();
        collect_numbers(&original, String::new(), &mut numbers);
        assert!(numbers.len() > 40, "{numbers:?}");
        let extremes: [serde_json::Value; 6] = [
            0.into(),
            1.into(),
            (1u64 << 40).into(),
            u64::MAX.into(),
            (-1).into(),
            1e300.into(),
        ];
        let mut refused = 0;
        for pointer in &numbers {
            for value in &extremes {
                let mut state = original.clone();
                *state.pointer_mut(pointer).unwrap() = value.clone();
                write_checkpoint_json(&dir, &state, true);
                let outcome = std::panic::catch_unwind(|| Dqn::load_checkpoint(&dir).is_err());
                match outcome {
                    Ok(is_err) => refused += usize::from(is_err),
                    Err(_) => panic!("{pointer} = {value} panicked"),
                }
            }
        }
        assert!(refused > numbers.len(), "{refused} refusals");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

/// The JSON pointers of every number in `value`.
fn collect_numbers(value: &serde_json::Value, at: String, out: &mut Vec<String>) {
    match value {
        serde_json::Value::Number(_) => out.push(at),
        serde_json::Value::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                collect_numbers(item, format!("{at}/{i}"), out);
            }
        }
        serde_json::Value::Object(map) => {
            for (key, item) in map {
                collect_numbers(item, format!("{at}/{key}"), out);
            }
        }
        _ => {}
    }
}
