//! Crash rate and mean speed of the random and IDLE policies, with and without the shield.
//!
//! `cargo run --release -p safety-shield --example shield_eval -- [fast_episodes] [v0_episodes]`
//! (defaults 100 and 20; seeds 0..n, the policies' generator seeded from the episode seed).

use env_highway::{CrashAndSpeed, Driving, HighwayConfig, HighwayEnv, MetaAction};
use rl_core::{Discrete, Env, Episode, Policy, RandomPolicy, Rng, play_episode, rng_from_seed};
use safety_shield::{Result, SafetyShield, ShieldCheck, ShieldConfig, ShieldedPolicy};

/// The two policies the shield is tried around.
#[derive(Debug, Clone)]
enum Baseline {
    Random(RandomPolicy<Discrete>),
    Idle(usize),
}

impl Policy<Vec<f32>, usize> for Baseline {
    fn act(&mut self, obs: &Vec<f32>, rng: &mut Rng) -> usize {
        match self {
            Baseline::Random(random) => random.act(obs, rng),
            Baseline::Idle(idle) => *idle,
        }
    }
}

/// The crash rate and the mean over episodes of each one's mean speed.
fn summarise(runs: &[Episode<Driving>]) -> (f64, f64) {
    let n = runs.len() as f64;
    let crashes = runs.iter().filter(|r| r.record.crashed).count() as f64;
    let speed = runs
        .iter()
        .map(|r| r.record.speed_sum / r.length as f64)
        .sum::<f64>()
        / n;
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
                let shield = SafetyShield::new(ShieldConfig {
                    check: check.unwrap_or_default(),
                    ..ShieldConfig::default()
                })?;
                let inner = if policy_name == "random" {
                    Baseline::Random(RandomPolicy::new(space))
                } else {
                    Baseline::Idle(idle)
                };
                let mut policy = ShieldedPolicy::new(inner, shield);
                let mut runs = Vec::with_capacity(episodes);
                for seed in 0..episodes as u64 {
                    let mut rng = rng_from_seed(seed);
                    let obs = env.reset(Some(seed));
                    runs.push(if shielded {
                        play_episode(
                            &mut env,
                            &mut policy,
                            obs,
                            &mut rng,
                            usize::MAX,
                            CrashAndSpeed,
                        )?
                    } else {
                        play_episode(
                            &mut env,
                            &mut policy.policy,
                            obs,
                            &mut rng,
                            usize::MAX,
                            CrashAndSpeed,
                        )?
                    });
                }
                let shield = policy.shield;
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
