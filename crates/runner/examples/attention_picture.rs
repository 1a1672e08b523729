//! Where a saved ego-attention agent looks: one frame of an evaluation episode with a line to each vehicle per head.
//!
//! `cargo run --release -p runner --example attention_picture -- AGENT_DIR OUT.png [SEED]`:
//! the agent's network and its `env.json` (highway-v0 with the agent's observation), the
//! picture `highway-best` writes as `attention.png` (`runner::highway::output`).
use anyhow::{Context, bail};
use env_highway::HighwayConfig;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let (Some(dir), Some(out)) = (args.get(1), args.get(2)) else {
        bail!("usage: attention_picture AGENT_DIR OUT.png [SEED]");
    };
    let seed: u64 = match args.get(3) {
        Some(s) => s.parse().with_context(|| format!("seed `{s}`"))?,
        None => runner::seeds::highway_eval(0),
    };
    let dir = std::path::Path::new(dir);
    let network = agent_dqn::load_network(dir)?;
    let config = runner::evaluate::with_agent_interface(HighwayConfig::highway_v0(), dir)?;
    let drawn = runner::highway::output::write_attention_picture(
        std::path::Path::new(out),
        &config,
        &network,
        seed,
    )?;
    if !drawn {
        bail!(
            "{}: not an ego-attention agent on a Kinematics observation",
            dir.display()
        );
    }
    println!("wrote {out}");
    Ok(())
}
