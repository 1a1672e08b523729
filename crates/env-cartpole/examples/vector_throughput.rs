//! Runs a fixed number of env-steps of the single or the vector env on precomputed random actions, for `perf stat -e task-clock`.
//!
//! `cargo run --release -p env-cartpole --example vector_throughput -- <num_envs> <million env-steps>`;
//! `num_envs` 0 means one plain `CartPole`. Prints the steps taken and a checksum.

use std::hint::black_box;

use env_cartpole::{CartPole, CartPoleConfig, CartPoleVec, VecStep};
use rl_core::rand::RngExt;
use rl_core::{Env, rng_from_seed};

/// Precomputed random actions, replayed cyclically (a multiple of every width used).
const ACTIONS: usize = 1 << 16;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let num_envs: usize = args.first().map_or(64, |a| a.parse().expect("num_envs"));
    let millions: usize = args
        .get(1)
        .map_or(100, |a| a.parse().expect("million steps"));
    let total = millions * 1_000_000;
    let mut rng = rng_from_seed(0);
    let actions: Vec<usize> = (0..ACTIONS).map(|_| rng.random_range(0..2)).collect();
    let mut checksum = 0.0;
    let mut steps = 0;
    if num_envs == 0 {
        let mut env = CartPole::default();
        env.reset(Some(1));
        while steps < total {
            for &action in &actions {
                let step = env.step(black_box(action)).expect("valid action");
                checksum += step.reward + f64::from(step.obs[0]);
                if step.terminated | step.truncated {
                    env.reset(None);
                }
            }
            steps += actions.len();
        }
    } else {
        let mut env = CartPoleVec::new(num_envs, CartPoleConfig::default()).expect("envs");
        env.reset(Some(1));
        let mut out = VecStep::new(num_envs);
        while steps < total {
            for chunk in actions.chunks_exact(num_envs) {
                env.step(black_box(chunk), &mut out).expect("valid actions");
                checksum += out.rewards()[0] + f64::from(out.obs()[num_envs - 1][0]);
                steps += num_envs;
            }
        }
    }
    println!("{steps} env-steps, checksum {checksum}");
}
