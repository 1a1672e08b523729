//! Mean return, crash rate and episode length of fixed policies (random, always IDLE)
//! on highway-fast-v0 and highway-v0, to compare with the reference's.
//!
//! `cargo run --release -p env-highway --example fixed_policy_stats -- [episodes] [seed] [env_id]`
//! (with an env id, only that environment's fixed-policy cells).

use env_highway::{HighwayConfig, HighwayEnv};
use rl_core::rand::RngExt;
use rl_core::{Env, rng_from_seed};

struct Stats {
    steps_per_second: f64,
    returns: Vec<f64>,
    lengths: Vec<f64>,
    crashes: Vec<f64>,
}

fn mean_se(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt())
}

fn run(config: HighwayConfig, random: bool, episodes: usize, seed: u64) -> Stats {
    let mut env = HighwayEnv::new(config).expect("a valid preset");
    let mut rng = rng_from_seed(seed ^ 0x5EED);
    let start = std::time::Instant::now();
    let mut s = Stats {
        steps_per_second: 0.0,
        returns: Vec::new(),
        lengths: Vec::new(),
        crashes: Vec::new(),
    };
    for ep in 0..episodes {
        env.reset(Some(seed + ep as u64));
        let (mut ret, mut len) = (0.0, 0);
        loop {
            let action = if random { rng.random_range(0..5) } else { 1 };
            let step = env.step(action).expect("a valid action");
            ret += step.reward;
            len += 1;
            if step.done() {
                break;
            }
        }
        s.returns.push(ret);
        s.lengths.push(len as f64);
        s.crashes.push(if env.info().crashed { 1.0 } else { 0.0 });
    }
    s.steps_per_second = s.lengths.iter().sum::<f64>() / start.elapsed().as_secs_f64();
    s
}

/// Means (and standard errors) of scene features at reset, over `n` seeds.
fn scene_stats(config: HighwayConfig, n: usize, seed: u64) {
    let mut env = HighwayEnv::new(config).expect("a valid preset");
    let names = [
        "ego_x",
        "ego_lane",
        "last_x",
        "gap_front",
        "speed",
        "delta",
        "timer",
    ];
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    for k in 0..n {
        env.reset(Some(seed + k as u64));
        let vs = &env.road().vehicles;
        let traffic = &vs[1..];
        let mean = |f: &dyn Fn(&env_highway::Vehicle) -> f64| {
            traffic.iter().map(f).sum::<f64>() / traffic.len() as f64
        };
        let row = [
            vs[0].position[0],
            vs[0].lane_index.0 as f64,
            vs[vs.len() - 1].position[0],
            vs[1].position[0] - vs[0].position[0],
            mean(&|v| v.speed),
            mean(&|v| v.delta),
            mean(&|v| v.timer),
        ];
        for (c, x) in cols.iter_mut().zip(row) {
            c.push(x);
        }
    }
    for (name, c) in names.iter().zip(&cols) {
        let (m, se) = mean_se(c);
        println!("  {name}: {m:.4} ± {se:.4}");
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let episodes: usize = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(2000);
    let seed: u64 = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(0);
    let only: Option<&str> = args.get(3).map(String::as_str);
    for (name, config) in [
        ("highway-v0", HighwayConfig::highway_v0()),
        ("highway-fast-v0", HighwayConfig::highway_fast_v0()),
    ] {
        if only.is_some() {
            break;
        }
        println!("scene at reset, {name}, {episodes} seeds:");
        scene_stats(config, episodes, seed);
    }
    println!(
        "| env | policy | episodes | mean return | crash rate | mean length | share of episodes <= 7 steps | policy steps/s (wall, resets included) |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- | --- |");
    for (name, config) in [
        ("highway-fast-v0", HighwayConfig::highway_fast_v0()),
        ("highway-v0", HighwayConfig::highway_v0()),
    ] {
        if only.is_some_and(|o| o != name) {
            continue;
        }
        for (policy, random) in [("idle", false), ("random", true)] {
            let s = run(config.clone(), random, episodes, seed);
            let (r, rse) = mean_se(&s.returns);
            let (c, cse) = mean_se(&s.crashes);
            let (l, lse) = mean_se(&s.lengths);
            let short = s.lengths.iter().filter(|&&l| l <= 7.0).count() as f64 / episodes as f64;
            println!(
                "| {name} | {policy} | {episodes} | {r:.3} ± {rse:.3} | {c:.3} ± {cse:.3} | {l:.2} ± {lse:.2} | {short:.3} | {:.0} |",
                s.steps_per_second
            );
        }
    }
}
