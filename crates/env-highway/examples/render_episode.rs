//! Writes PNGs of the first and last frames and an animated GIF of one IDLE episode of highway-v0,
//! every simulation frame (15 per second), played at real time.
//!
//! `cargo run --release -p env-highway --example render_episode -- [out_dir] [seed]`

use env_highway::render::{GifRecorder, render};
use env_highway::{HighwayConfig, HighwayEnv};
use rl_core::Env;

fn main() -> env_highway::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let out =
        std::path::PathBuf::from(args.get(1).map(String::as_str).unwrap_or("results/highway"));
    let seed: u64 = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(0);
    std::fs::create_dir_all(&out).map_err(|e| env_highway::Error::Io(e.to_string()))?;
    let mut env = HighwayEnv::new(HighwayConfig::highway_v0())?;
    env.reset(Some(seed));
    render(&env).save_png(out.join("highway_frame.png"))?;
    let mut gif = GifRecorder::new();
    gif.capture(&env);
    loop {
        let step = env.step_with_frames(1, |e| gif.capture(e))?;
        if step.done() {
            break;
        }
    }
    render(&env).save_png(out.join("highway_last_frame.png"))?;
    let fps = env.config().simulation_frequency as f64;
    gif.save_gif(out.join("highway_episode.gif"), fps)?;
    println!("wrote {} frames to {}", gif.len(), out.display());
    Ok(())
}
