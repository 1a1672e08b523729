//! Saved files checked on load: a damaged model is refused with its file and both checksums, and one written before checksums plays with a warning on standard error.

use crate::support::{Scratch, refusal, runner, stderr, trained_highway};

/// A copy of the trained run's first saved agent in `scratch`.
fn copy_of_saved_agent(scratch: &Scratch) -> std::path::PathBuf {
    let agent = scratch.join("agent");
    std::fs::create_dir_all(&agent).unwrap();
    for file in ["model.safetensors", "config.json"] {
        std::fs::copy(
            trained_highway().join("model_seed0").join(file),
            agent.join(file),
        )
        .unwrap();
    }
    agent
}

fn evaluate(agent: &std::path::Path) -> std::process::Output {
    runner()
        .args([
            "evaluate",
            "--env",
            "highway-fast-v0",
            "--episodes",
            "1",
            "--agent",
        ])
        .arg(agent)
        .output()
        .unwrap()
}

#[test]
fn a_saved_agent_without_checksums_plays_with_a_warning_naming_the_file() {
    let scratch = Scratch::new("integrity-legacy").created();
    let agent = copy_of_saved_agent(&scratch);
    let config = agent.join("config.json");
    let sealed = std::fs::read_to_string(&config).unwrap();
    assert!(sealed.starts_with("{\"crc32c\":\""), "{sealed}");
    let unsealed = rl_io::open_json(&config, sealed).unwrap().text;
    std::fs::write(&config, unsealed).unwrap();

    let result = evaluate(&agent);
    assert!(result.status.success(), "{result:?}");
    let stderr = stderr(&result);
    assert!(
        stderr.contains(&format!(
            "warning: {} carries no checksum",
            config.display()
        )),
        "{stderr}"
    );
}

#[test]
fn a_damaged_saved_agent_is_refused_with_the_file_and_both_checksums() {
    let scratch = Scratch::new("integrity-damaged").created();
    let agent = copy_of_saved_agent(&scratch);
    let weights = agent.join("model.safetensors");
    let mut bytes = std::fs::read(&weights).unwrap();
    // The last bytes are the data of the last tensor: one bit of its last value flipped.
    let last = bytes.len() - 1;
    bytes[last] ^= 0x04;
    std::fs::write(&weights, &bytes).unwrap();

    let stderr = refusal(&evaluate(&agent));
    assert!(
        stderr.contains("model.safetensors: tensor `")
            && stderr.contains("does not match its recorded checksum: expected CRC-32C "),
        "{stderr}"
    );
}

#[test]
fn an_edited_env_file_beside_a_saved_agent_is_refused_naming_it() {
    let scratch = Scratch::new("integrity-env").created();
    let agent = copy_of_saved_agent(&scratch);
    let env_file = agent.join("env.json");
    let sealed =
        std::fs::read_to_string(trained_highway().join("model_seed0").join("env.json")).unwrap();
    assert!(sealed.starts_with("{\"crc32c\":\""), "{sealed}");
    std::fs::write(&env_file, &sealed).unwrap();
    let result = evaluate(&agent);
    assert!(result.status.success(), "as written, it loads: {result:?}");

    std::fs::write(
        &env_file,
        sealed.replace("\"lanes_count\": 4", "\"lanes_count\": 3"),
    )
    .unwrap();

    let stderr = refusal(&evaluate(&agent));
    assert!(
        stderr.contains("env.json: the file does not match its recorded checksum"),
        "{stderr}"
    );
}
