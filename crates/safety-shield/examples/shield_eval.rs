//! Crash rate and mean speed of the random and IDLE policies, with and without the shield.
//!
//! `cargo run --release -p safety-shield --example shield_eval -- [fast_episodes] [v0_episodes]`
//! (defaults 100 and 20; seeds 0..n, the policies' generator seeded from the episode seed).

use env_highway::{HighwayConfig, HighwayEnv, MetaAction};
use rl_core::{Env, Policy, RandomPolicy, rng_from_seed};
use safety_shield::{EpisodeSummary, Result, SafetyShield, ShieldCheck, ShieldConfig, run_episode};

fn summarise(runs: &[EpisodeSummary]) -> (f64, f64) {
    let n = runs.len() as f64;
    let crashes = runs.iter().filter(|r| r.crashed).count() as f64;
    let speed = runs.iter().map(|r| r.mean_speed).sum::<f64>() / n;
    (crashes / n, speed)
}

fn main() -> Result<()> {
    let mut args = Vec::new();
    for a in std::env::args().skip(1) {
        match a.parse::<usize>() {
            Ok(n) => args.push(n),
            Err(_) => {
                eprintln!(
                    "shield_eval: `{a}` is not an episode count; usage: shield_eval [fast_episodes] [v0_episodes]"
                );
                std::process::exit(2);
            }
        }
    }
    let fast_episodes = args.first().copied().unwrap_or(100);
    let v0_episodes = args.get(1).copied().unwrap_or(20);
    println!(
        "| env | episodes | policy | shield | crash rate | mean speed [m/s] | interventions | rollouts/decision |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for (name, config, episodes) in [
        (
            "highway-fast-v0",
            HighwayConfig::highway_fast_v0(),
            fast_episodes,
        ),
        ("highway-v0", HighwayConfig::highway_v0(), v0_episodes),
    ] {
        if episodes == 0 {
            continue;
        }
        let mut env = HighwayEnv::new(config).expect("a preset config is valid");
        let idle = env
            .action_index(MetaAction::Idle)
            .expect("the default action space has IDLE");
        let space = *env.action_space();
        for policy_name in ["random", "IDLE"] {
            for check in [
                None,
                Some(ShieldCheck::Rollout),
                Some(ShieldCheck::PreCheckThenRollout),
            ] {
                let shielded = check.is_some();
                let mut shield = SafetyShield::new(ShieldConfig {
                    check: check.unwrap_or_default(),
                    ..ShieldConfig::default()
                })?;
                let mut random = RandomPolicy::new(space);
                let mut runs = Vec::with_capacity(episodes);
                for seed in 0..episodes as u64 {
                    let mut rng = rng_from_seed(seed);
                    runs.push(run_episode(&mut env, seed, &mut rng, |env, obs, rng| {
                        let proposed = if policy_name == "random" {
                            random.act(obs, rng)
                        } else {
                            idle
                        };
                        if shielded {
                            shield.act(env, proposed)
                        } else {
                            proposed
                        }
                    })?);
                }
                let (crash_rate, speed) = summarise(&runs);
                let st = shield.stats();
                let interventions = if shielded {
                    format!("{:.1}%", 100.0 * st.intervention_rate())
                } else {
                    "-".to_string()
                };
                let rollouts = if shielded {
                    format!(
                        "{:.2} ({} pre-check passes)",
                        st.rollouts as f64 / st.decisions as f64,
                        st.prechecks_passed
                    )
                } else {
                    "-".to_string()
                };
                let shield_name = match check {
                    None => "no",
                    Some(ShieldCheck::Rollout) => "rollout",
                    Some(ShieldCheck::PreCheckThenRollout) => "pre-check + rollout",
                };
                println!(
                    "| {name} | {episodes} | {policy_name} | {shield_name} | {crash_rate:.2} | {speed:.2} | {interventions} | {rollouts} |"
                );
            }
        }
    }
    Ok(())
}
