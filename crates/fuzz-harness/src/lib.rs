//! The bodies of the fuzz targets: each takes arbitrary bytes, drives one reader or one
//! env with them, and panics only on a defect.
//!
//! A reader may refuse its input (that is its job); what it must not do is panic, hang,
//! allocate without bound, or accept something that breaks the value it returns. An env
//! must turn an out-of-range action into an error, keep its observations inside its
//! observation space and its rewards finite, and give the same results for the same seed
//! and actions. The targets in `fuzz/` (cargo-fuzz, nightly) call these functions, and so
//! do this crate's tests on stable, which replay the seed corpus and every input a fuzzer
//! ever found a defect with (`fuzz/seeds/<target>/`, `fuzz/regressions/<target>/`).

mod bytes;
mod envs;
mod files;
mod vector;

pub use bytes::{Bytes, pack};
pub use files::{reseal_json, reseal_safetensors};
pub use vector::{Coverage, EnvResult, SyncReference, assert_same, vec_env_compare};

/// One fuzz target: its name (the file in `fuzz/fuzz_targets/`) and its body.
#[derive(Debug, Clone, Copy)]
pub struct Target {
    /// The target's name.
    pub name: &'static str,
    /// What it drives.
    pub about: &'static str,
    /// Its body.
    pub run: fn(&[u8]),
}

/// Every target.
pub const TARGETS: &[Target] = &[
    Target {
        name: "highway_config",
        about: "a highway config from JSON, then the env built, reset and stepped",
        run: envs::highway_config,
    },
    Target {
        name: "scenario_config",
        about: "a scenario env (merge, roundabout, exit, two-way, u-turn) from a JSON config, built, reset and stepped",
        run: envs::scenario_config,
    },
    Target {
        name: "scenario_step",
        about: "a scenario env (any id, varied frames and observation) stepped with arbitrary seeds and actions, twice",
        run: envs::scenario_step,
    },
    Target {
        name: "golden",
        about: "the golden-trace readers of the three envs",
        run: envs::golden,
    },
    Target {
        name: "saved_agent",
        about: "a saved DQN agent folder (config.json and model.safetensors)",
        run: files::saved_agent,
    },
    Target {
        name: "checkpoint",
        about: "a DQN checkpoint folder (checkpoint.json and checkpoint.safetensors)",
        run: files::checkpoint,
    },
    Target {
        name: "q_table",
        about: "a saved Taxi Q-table",
        run: files::q_table,
    },
    Target {
        name: "taxi_step",
        about: "Taxi-v3 stepped with arbitrary seeds, options and actions",
        run: envs::taxi_step,
    },
    Target {
        name: "cartpole_step",
        about: "CartPole-v1 and its vector env stepped with arbitrary seeds, options and actions",
        run: envs::cartpole_step,
    },
    Target {
        name: "highway_step",
        about: "highway-v0 stepped with arbitrary seeds, presets and actions",
        run: envs::highway_step,
    },
    Target {
        name: "vec_env_step",
        about: "a vector env of highway envs against the envs one by one, in every autoreset mode",
        run: vector::vec_env_step,
    },
];

/// The target called `name`.
pub fn target(name: &str) -> Option<&'static Target> {
    TARGETS.iter().find(|t| t.name == name)
}

/// Runs the target called `name` on `data`: what each cargo-fuzz target calls.
///
/// # Panics
/// If there is no such target (a test checks every file in `fuzz/` names one), or
/// where the target finds a defect.
pub fn run(name: &str, data: &[u8]) {
    let target = target(name).unwrap_or_else(|| panic!("no fuzz target `{name}`"));
    (target.run)(data)
}
