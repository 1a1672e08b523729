//! Writes the small saved agent the Python tests load (`python/tests/data/agent/`): a
//! freshly initialised dueling [16] network for highway-fast-v0's default observation,
//! saved as the runner saves its agents. Run it again when the agent format changes:
//! `cargo run -p rl-driving-py --example write_test_agent`.

use std::path::Path;

use agent_dqn::{Dqn, DqnConfig};
use env_highway::HighwayConfig;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../python/tests/data/agent");
    let config = DqnConfig {
        hidden_layers: vec![16],
        dueling: true,
        seed: 7,
        ..DqnConfig::highway_recommended()
    };
    let agent = Dqn::new(config, 25, 5)?;
    agent.save(&dir)?;
    let env = serde_json::to_string_pretty(&HighwayConfig::highway_fast_v0().to_json())?;
    rl_io::write_atomic(&dir.join("env.json"), rl_io::seal_json(&env).as_bytes())?;
    println!("wrote {}", dir.display());
    Ok(())
}
