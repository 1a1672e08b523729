//! Targets that load saved files: a DQN agent folder, a DQN checkpoint folder and a Q-table.
//!
//! The loaders read paths, so each input is written to a scratch folder of the thread's
//! own first. An input starts with a mode byte; a folder of two files packs them after it
//! as [`crate::bytes::pack`] does. The files carry checksums, which nearly every mutation
//! breaks, so that a loader would refuse it before reading on: with the mode's low bit
//! set, the target seals the mutated files anew first ([`reseal_json`],
//! [`reseal_safetensors`]), so that the code behind the checks is fuzzed too.

use std::cell::RefCell;
use std::path::{Path, PathBuf};

use agent_dqn::{CHECKPOINT_STATE, CHECKPOINT_TENSORS, CONFIG_FILE, Dqn, WEIGHTS_FILE};
use agent_tabular::QTable;

use crate::Bytes;
use rl_io::{CHECKSUM_KEY, Crc32c};

/// A folder of the thread's own, removed when the thread ends.
struct Scratch(PathBuf);

impl Scratch {
    fn new() -> Self {
        let name = format!(
            "fuzz-harness-{}-{:?}",
            std::process::id(),
            std::thread::current().id()
        )
        .replace(['(', ')'], "");
        let dir = std::env::temp_dir().join(name);
        std::fs::create_dir_all(&dir).expect("a scratch folder in the temp dir");
        Scratch(dir)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

thread_local! {
    static SCRATCH: RefCell<Option<Scratch>> = const { RefCell::new(None) };
}

/// Writes `files` into the thread's scratch folder (emptied first) and calls `f` on it.
fn with_files(files: &[(&str, &[u8])], f: impl FnOnce(&Path)) {
    SCRATCH.with(|cell| {
        let mut cell = cell.borrow_mut();
        let dir = &cell.get_or_insert_with(Scratch::new).0;
        for entry in std::fs::read_dir(dir).expect("the scratch folder") {
            let path = entry.expect("a scratch entry").path();
            let _ = std::fs::remove_file(&path).or_else(|_| std::fs::remove_dir_all(&path));
        }
        for (name, bytes) in files {
            std::fs::write(dir.join(name), bytes).expect("a scratch file");
        }
        f(dir);
    });
}

/// A loaded agent acts on a zero observation with an action in range.
fn acts(agent: &Dqn) {
    let obs = vec![0.0; agent.obs_dim()];
    let action = agent
        .greedy(&obs)
        .expect("an observation of the agent's size");
    assert!(
        action < agent.n_actions(),
        "action {action} of {}",
        agent.n_actions()
    );
}

/// The mode byte, then two packed files; the files sealed anew when the mode says so.
fn two_files(data: &[u8]) -> (bool, Vec<u8>, Vec<u8>) {
    let mut b = Bytes::new(data);
    let reseal = b.u8() & 1 == 1;
    let first = b.part().to_vec();
    (reseal, first, b.rest().to_vec())
}

/// A saved agent folder: `config.json`, then `model.safetensors`.
pub fn saved_agent(data: &[u8]) {
    let (reseal, mut config, mut weights) = two_files(data);
    if reseal {
        config = reseal_json(&config);
        weights = reseal_safetensors(&weights);
    }
    with_files(&[(CONFIG_FILE, &config), (WEIGHTS_FILE, &weights)], |dir| {
        if let Ok(agent) = Dqn::load(dir) {
            acts(&agent);
        }
        if let Ok(network) = agent_dqn::load_network(dir) {
            let obs = vec![0.0; network.shape().obs_dim];
            let q = network
                .q_values(&obs)
                .expect("an observation of the network's size");
            assert_eq!(q.len(), network.shape().n_actions);
        }
    });
}

/// A checkpoint folder: `checkpoint.json`, then `checkpoint.safetensors`. A checkpoint
/// that loads must act, and train one update if its memory holds a batch.
pub fn checkpoint(data: &[u8]) {
    let (reseal, mut state, mut tensors) = two_files(data);
    if reseal {
        tensors = reseal_safetensors(&tensors);
        state = reseal_json(&with_tensor_checksum(&state, Crc32c::of(&tensors)));
    }
    with_files(
        &[(CHECKPOINT_STATE, &state), (CHECKPOINT_TENSORS, &tensors)],
        |dir| {
            if let Ok((mut agent, mut rng)) = Dqn::load_checkpoint(dir) {
                acts(&agent);
                if agent.replay().len() >= agent.config().batch_size {
                    agent
                        .update(&mut rng)
                        .expect("an update on a loaded checkpoint");
                }
            }
        },
    );
}

/// A Q-table file for Taxi-v3 (500 states, 6 actions).
pub fn q_table(data: &[u8]) {
    let mut b = Bytes::new(data);
    let reseal = b.u8() & 1 == 1;
    let mut file = b.rest().to_vec();
    if reseal {
        file = reseal_json(&file);
    }
    with_files(&[("q_table.json", &file)], |dir| {
        if let Ok(table) = QTable::load(&dir.join("q_table.json"), "Taxi-v3", 500, 6) {
            for state in 0..table.num_states() {
                assert!(table.greedy_action(state) < 6);
            }
        }
    });
}

/// The text a JSON file was sealed from: without its leading checksum member, if it has one.
fn unsealed(text: &str) -> String {
    let start = format!("{{\"{CHECKSUM_KEY}\":\"");
    match text.strip_prefix(&start).and_then(|after| after.get(9..)) {
        Some(rest) => format!("{{{}", rest.strip_prefix(',').unwrap_or(rest)),
        None => text.to_string(),
    }
}

/// A JSON file sealed anew (`rl_io::seal_json`) over its text as mutated; a file that is
/// not a JSON object's text is left as it is.
pub fn reseal_json(bytes: &[u8]) -> Vec<u8> {
    match std::str::from_utf8(bytes).map(unsealed) {
        Ok(text) if text.starts_with('{') => rl_io::seal_json(&text).into_bytes(),
        _ => bytes.to_vec(),
    }
}

/// `checkpoint.json`'s text with its `tensors_crc32c` set to `crc`, where it has one.
fn with_tensor_checksum(state: &[u8], crc: Crc32c) -> Vec<u8> {
    let key = b"\"tensors_crc32c\"";
    let mut out = state.to_vec();
    let Some(at) = state.windows(key.len()).position(|w| w == key) else {
        return out;
    };
    // Past the key, the colon, any spaces and the value's opening quote.
    let mut digits = at + key.len();
    while out.get(digits).is_some_and(|b| b" \n\t:".contains(b)) {
        digits += 1;
    }
    if out.get(digits) == Some(&b'"')
        && let Some(slot) = out.get_mut(digits + 1..digits + 9)
    {
        slot.copy_from_slice(crc.to_string().as_bytes());
    }
    out
}

/// A safetensors file whose metadata records anew the CRC-32C of each tensor's bytes
/// as they are now, in the form `agent-dqn` writes; a file whose header does not parse
/// is left as it is.
pub fn reseal_safetensors(bytes: &[u8]) -> Vec<u8> {
    let Some((len, rest)) = bytes.split_first_chunk::<8>() else {
        return bytes.to_vec();
    };
    let len = u64::from_le_bytes(*len);
    let Some(header) = usize::try_from(len).ok().and_then(|n| rest.get(..n)) else {
        return bytes.to_vec();
    };
    let data = &rest[header.len()..];
    let Ok(serde_json::Value::Object(mut header)) = serde_json::from_slice(header) else {
        return bytes.to_vec();
    };
    let mut checksums = Vec::new();
    for (name, entry) in &header {
        let offsets = entry.get("data_offsets").and_then(|o| o.as_array());
        let range = offsets.and_then(|o| Some((o.first()?.as_u64()?, o.get(1)?.as_u64()?)));
        if let Some((start, end)) = range
            && let Some(slice) = data.get(start as usize..end as usize)
        {
            checksums.push(format!("{name}:{}", Crc32c::of(slice)));
        }
    }
    let metadata = serde_json::json!({ CHECKSUM_KEY: checksums.join(",") });
    header.insert("__metadata__".into(), metadata);
    let mut text = serde_json::Value::Object(header).to_string().into_bytes();
    // The reader wants the data to start on an 8-byte boundary, as the writer pads it.
    while !text.len().is_multiple_of(8) {
        text.push(b' ');
    }
    let mut out = (text.len() as u64).to_le_bytes().to_vec();
    out.extend_from_slice(&text);
    out.extend_from_slice(data);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sealed_json_sealed_anew_is_unchanged() {
        let sealed = rl_io::seal_json("{\"a\":1}");
        assert_eq!(reseal_json(sealed.as_bytes()), sealed.as_bytes());
        let empty = rl_io::seal_json("{}");
        assert_eq!(reseal_json(empty.as_bytes()), empty.as_bytes());
        let edited = sealed.replace('1', "2");
        assert_eq!(
            reseal_json(edited.as_bytes()),
            rl_io::seal_json("{\"a\":2}").as_bytes()
        );
    }

    #[test]
    fn a_sealed_seed_sealed_anew_loads_as_before() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/seeds/saved_agent");
        let seed = std::fs::read(dir.join("cartpole_small.bin")).unwrap();
        let (_, config, weights) = two_files(&seed);
        assert_eq!(reseal_json(&config), config);
        let resealed = reseal_safetensors(&weights);
        with_files(&[(CONFIG_FILE, &config), (WEIGHTS_FILE, &resealed)], |d| {
            Dqn::load(d).expect("a resealed copy of a saved agent loads");
        });
        let mut flipped = weights.clone();
        let last = flipped.len() - 1;
        flipped[last] ^= 1;
        with_files(&[(CONFIG_FILE, &config), (WEIGHTS_FILE, &flipped)], |d| {
            assert!(Dqn::load(d).is_err(), "a flipped bit must be refused");
        });
        let resealed = reseal_safetensors(&flipped);
        with_files(&[(CONFIG_FILE, &config), (WEIGHTS_FILE, &resealed)], |d| {
            Dqn::load(d).expect("sealed anew, the flipped bit passes the check");
        });
    }

    #[test]
    fn a_checkpoint_sealed_anew_after_a_change_loads() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/seeds/checkpoint");
        let seed = std::fs::read(dir.join("cartpole_small.bin")).unwrap();
        let (_, state, mut tensors) = two_files(&seed);
        let last = tensors.len() - 1;
        tensors[last] ^= 1;
        let load = |state: &[u8], tensors: &[u8]| {
            let mut ok = false;
            with_files(
                &[(CHECKPOINT_STATE, state), (CHECKPOINT_TENSORS, tensors)],
                |d| ok = Dqn::load_checkpoint(d).is_ok(),
            );
            ok
        };
        assert!(
            !load(&state, &tensors),
            "a changed tensor file must be refused"
        );
        let resealed = reseal_safetensors(&tensors);
        let state = reseal_json(&with_tensor_checksum(&state, Crc32c::of(&resealed)));
        assert!(load(&state, &resealed), "sealed anew, the checkpoint loads");
    }
}
