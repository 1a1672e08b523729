//! Writes the seed corpus of every fuzz target into `fuzz/seeds/<target>/`:
//! `cargo run -p fuzz-harness --example write_seeds`. Run it again when a file format changes.

use std::path::{Path, PathBuf};

use agent_dqn::{
    CHECKPOINT_STATE, CHECKPOINT_TENSORS, CONFIG_FILE, Dqn, DqnConfig, Transition, WEIGHTS_FILE,
};
use agent_tabular::QTable;
use serde_json::{Value, json};

fn seeds_dir(target: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fuzz/seeds")
        .join(target)
}

fn write(target: &str, name: &str, bytes: &[u8]) {
    let dir = seeds_dir(target);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join(name), bytes).unwrap();
}

/// The golden files whose shortened copies seed the `golden` target: each env, and
/// highway traces of each observation and action kind (every highway file's config
/// seeds `highway_config`).
const GOLDEN_SEEDS: &[&str] = &[
    "taxi_v3",
    "taxi_v4",
    "cartpole",
    "grid_image",
    "grid_custom",
    "kin_custom",
    "lateral_only",
    "longitudinal",
    "pf5",
    "v0_seed0",
    "dense",
    "ma2_seed70",
];

/// Keeps the first three entries of the long lists of a golden file.
fn shortened(mut doc: Value) -> Value {
    fn shorten(v: &mut Value) {
        match v {
            Value::Object(map) => {
                for (key, x) in map.iter_mut() {
                    if let (
                        "steps" | "episodes" | "transitions" | "initial_states",
                        Value::Array(a),
                    ) = (key.as_str(), &mut *x)
                    {
                        a.truncate(3);
                    }
                    shorten(x);
                }
            }
            Value::Array(a) => a.iter_mut().for_each(shorten),
            _ => {}
        }
    }
    shorten(&mut doc);
    doc
}

fn golden_and_configs(root: &Path) {
    let mut files: Vec<PathBuf> = std::fs::read_dir(root.join("data/golden"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    files.sort();
    for path in files {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let doc: Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
        if let Some(config) = doc.get("config").filter(|_| name.starts_with("highway")) {
            write("highway_config", &name, config.to_string().as_bytes());
        }
        if GOLDEN_SEEDS.iter().any(|k| name.contains(k)) {
            write("golden", &name, shortened(doc).to_string().as_bytes());
        }
    }
    for (name, config) in [
        ("empty.json", json!({})),
        (
            "grid.json",
            json!({"observation": {"type": "OccupancyGrid"}}),
        ),
        (
            "grid_image.json",
            json!({"observation": {"type": "OccupancyGrid", "as_image": true, "grid_step": [2.5, 2.5]}}),
        ),
        (
            "kinematics.json",
            json!({"observation": {"type": "Kinematics", "vehicles_count": 7, "absolute": true,
                   "features": ["presence", "x", "y", "vx", "vy", "heading", "cos_h", "sin_h"],
                   "order": "shuffled", "see_behind": true}, "lanes_count": 3, "vehicles_count": 20}),
        ),
        (
            "big.json",
            json!({"lanes_count": 8, "vehicles_count": 1000, "duration": 400}),
        ),
        (
            "tuple_grayscale.json",
            json!({"observation": {"type": "TupleObservation", "observation_configs": [
                {"type": "OccupancyGrid"},
                {"type": "GrayscaleObservation", "observation_shape": [40, 20],
                 "stack_size": 3, "weights": [0.3, 0.6, 0.1]},
            ]}}),
        ),
    ] {
        write("highway_config", name, config.to_string().as_bytes());
    }
}

fn agent_files() {
    let dir = std::env::temp_dir().join(format!("write-seeds-{}", std::process::id()));
    let config = DqnConfig {
        hidden_layers: vec![8],
        buffer_size: 64,
        batch_size: 4,
        learning_starts: 8,
        ..DqnConfig::study_cartpole()
    };
    let mut agent = Dqn::new(config, 4, 2).unwrap();
    let mut rng = rl_core::rng_from_seed(7);
    for t in 0..40 {
        let obs = [t as f32 * 0.01, -0.02, 0.03, 0.04];
        let action = agent.act(&obs, &mut rng).unwrap();
        let next = [obs[0] + 0.01, -0.01, 0.02, 0.05];
        agent
            .observe(
                Transition {
                    obs: &obs,
                    action,
                    reward: 1.0,
                    next_obs: &next,
                    terminated: t % 13 == 12,
                    truncated: false,
                },
                &mut rng,
            )
            .unwrap();
    }
    agent.save(&dir).unwrap();
    let read = |name: &str| std::fs::read(dir.join(name)).unwrap();
    // Mode 1: the target seals the mutated files anew; mode 0: as they are.
    let packed = fuzz_harness::pack(&read(CONFIG_FILE), &read(WEIGHTS_FILE));
    write(
        "saved_agent",
        "cartpole_small.bin",
        &[&[1], &packed[..]].concat(),
    );
    write(
        "saved_agent",
        "cartpole_small_raw.bin",
        &[&[0], &packed[..]].concat(),
    );
    agent.save_checkpoint(&dir, &rng).unwrap();
    let packed = fuzz_harness::pack(&read(CHECKPOINT_STATE), &read(CHECKPOINT_TENSORS));
    write(
        "checkpoint",
        "cartpole_small.bin",
        &[&[1], &packed[..]].concat(),
    );
    write(
        "checkpoint",
        "cartpole_small_raw.bin",
        &[&[0], &packed[..]].concat(),
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

fn q_table() {
    let mut table = QTable::zeros(500, 6, "Taxi-v3");
    for (k, v) in table.values_mut().iter_mut().enumerate() {
        *v = ((k * 37) % 101) as f64 / 10.0 - 5.0;
    }
    let path = std::env::temp_dir().join(format!("write-seeds-q-{}.json", std::process::id()));
    table.save(&path).unwrap();
    let file = std::fs::read(&path).unwrap();
    write("q_table", "taxi.bin", &[&[1], &file[..]].concat());
    write("q_table", "taxi_raw.bin", &[&[0], &file[..]].concat());
    std::fs::remove_file(&path).unwrap();
}

/// A few inputs of flags, seed and actions for the step targets.
/// Inputs of `scenario_step`: every id with a few sets of flags, a seed, then actions
/// (some past the end, a reset now and then).
fn scenario_step_inputs() {
    let ids = env_highway::scenarios::any::IDS;
    for (k, id) in ids.iter().enumerate() {
        for flags in [0u8, 3, 5] {
            let mut input = vec![k as u8, flags];
            if flags & 4 != 0 {
                // The GrayscaleObservation's scale and centring.
                input.push(0x47 + k as u8);
            }
            input.extend_from_slice(&(k as u64 * 6_700_417 + u64::from(flags)).to_le_bytes());
            input.push(0);
            input.extend((0..40u32).map(|t| {
                if t == 25 {
                    u8::MAX
                } else {
                    ((t * 7 + k as u32) % 6) as u8
                }
            }));
            write("scenario_step", &format!("{id}_flags{flags}.bin"), &input);
        }
    }
}

fn step_inputs() {
    let input = |flags: u8, second: u8| {
        let mut input = vec![flags, second, 40];
        input.extend_from_slice(&(u64::from(flags) * 7919).to_le_bytes());
        input.push(0);
        input.extend((0..60u32).map(|k| ((k * 31 + u32::from(flags)) % 7) as u8));
        input
    };
    for target in ["taxi_step", "cartpole_step", "highway_step"] {
        let grayscale = if target == "highway_step" {
            &[0x81u8][..]
        } else {
            &[]
        };
        for &flags in [0u8, 1, 6, 9, 0x2b].iter().chain(grayscale) {
            write(target, &format!("flags{flags:02x}.bin"), &input(flags, 3));
        }
    }
    // highway_step's road byte: 9 is four lanes and two controlled vehicles, the first
    // acting; 15 four lanes and two each acting and observing.
    for (flags, road) in [(0u8, 9u8), (1, 15), (0x2b, 15), (0x81, 15)] {
        let name = format!("flags{flags:02x}_road{road}.bin");
        write("highway_step", &name, &input(flags, road));
    }
}

/// Inputs of the vector-env target: each autoreset mode, on the calling thread and on a
/// pool, with a time limit that ends every episode, masked and full resets between steps.
fn vec_env_inputs() {
    for flags in [0u8, 1, 2, 0x05, 0x16, 0x1a] {
        // Three envs, a limit of four steps, six vehicles on two lanes, then the seed.
        let mut input = vec![flags, 2, 4, 6, 1];
        input.extend_from_slice(&(u64::from(flags) * 104_729).to_le_bytes());
        for k in 0..14u8 {
            input.push(k);
            input.extend([k % 5, (k * 3) % 6, (k + 2) % 5]);
            if k == 5 {
                // Reset envs 0 and 2, env 0 with seed 9.
                input.extend([u8::MAX, 0b001, 0x80 | 0b101, 9]);
            }
            if k == 9 {
                // Reset every env from its generator.
                input.extend([u8::MAX, 0, 0]);
            }
        }
        write("vec_env_step", &format!("flags{flags:02x}.bin"), &input);
    }
}

/// `scenario_config`: each scenario id's defaults (the first byte picks the id), and
/// configs of other observations, frequencies and sizes, a bad key and a misplaced
/// observation type.
fn scenario_configs() {
    let ids = env_highway::scenarios::any::IDS;
    let seed = |name: &str, id: &str, config: Value| {
        let pick = ids.iter().position(|i| *i == id).expect("a scenario id") as u8;
        let mut bytes = vec![pick];
        bytes.extend(config.to_string().as_bytes());
        write("scenario_config", name, &bytes);
    };
    for id in ids {
        seed(&format!("{id}_defaults.json"), id, json!({}));
    }
    seed(
        "merge_kinematics_features.json",
        "merge-v0",
        json!({"observation": {"type": "Kinematics", "vehicles_count": 8,
            "features": ["presence", "x", "heading", "cos_d", "long_off"],
            "observe_intentions": true, "see_behind": true}}),
    );
    seed(
        "u_turn_tuple.json",
        "u-turn-v0",
        json!({"observation": {"type": "TupleObservation", "observation_configs": [
            {"type": "TimeToCollision"},
            {"type": "TupleObservation", "observation_configs": [{"type": "Kinematics"}]},
            {"type": "GrayscaleObservation", "observation_shape": [24, 24], "stack_size": 2,
             "weights": [0.2989, 0.587, 0.114], "scaling": 2.5, "centering_position": [0.5, 0.5]},
        ]}}),
    );
    seed(
        "roundabout_ttc.json",
        "roundabout-v0",
        json!({"observation": {"type": "TimeToCollision", "horizon": 3},
            "incoming_vehicle_destination": 2}),
    );
    seed(
        "two_way_kinematics_fast.json",
        "two-way-v0",
        json!({"observation": {"type": "Kinematics", "order": "shuffled"},
            "policy_frequency": 5, "simulation_frequency": 15}),
    );
    seed(
        "exit_many_frames.json",
        "exit-v0",
        json!({"vehicles_count": 900, "simulation_frequency": 500, "lanes_count": 3}),
    );
    seed(
        "u_turn_bad_key.json",
        "u-turn-v0",
        json!({"lanes_count": 2}),
    );
    seed(
        "exit_observation_on_merge.json",
        "merge-v0",
        json!({"observation": {"type": "ExitObservation"}}),
    );
    seed(
        "intersection_crowded_two_controlled.json",
        "intersection-v0",
        json!({"initial_vehicle_count": 120, "controlled_vehicles": 2, "destination": null,
            "spawn_probability": 1.0, "normalize_reward": true}),
    );
    seed(
        "intersection_too_long.json",
        "intersection-v2",
        json!({"duration": 400, "policy_frequency": 2}),
    );
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    golden_and_configs(&root);
    agent_files();
    q_table();
    step_inputs();
    vec_env_inputs();
    scenario_configs();
    scenario_step_inputs();
    println!("wrote the seeds into {}", root.join("fuzz/seeds").display());
}
