//! Targets that load saved files: a DQN agent folder, a DQN checkpoint folder and a Q-table.
//!
//! The loaders read paths, so each input is written to a scratch folder of the thread's
//! own first. An input for a folder of two files packs them as [`crate::bytes::pack`] does.

use std::cell::RefCell;
use std::path::{Path, PathBuf};

use agent_dqn::{CHECKPOINT_STATE, CHECKPOINT_TENSORS, CONFIG_FILE, Dqn, WEIGHTS_FILE};
use agent_tabular::QTable;

use crate::bytes::split;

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

/// A saved agent folder: `config.json`, then `model.safetensors`.
pub fn saved_agent(data: &[u8]) {
    let (config, weights) = split(data);
    with_files(&[(CONFIG_FILE, config), (WEIGHTS_FILE, weights)], |dir| {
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
    let (state, tensors) = split(data);
    with_files(
        &[(CHECKPOINT_STATE, state), (CHECKPOINT_TENSORS, tensors)],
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
    with_files(&[("q_table.json", data)], |dir| {
        if let Ok(table) = QTable::load(&dir.join("q_table.json"), "Taxi-v3", 500, 6) {
            for state in 0..table.num_states() {
                assert!(table.greedy_action(state) < 6);
            }
        }
    });
}
