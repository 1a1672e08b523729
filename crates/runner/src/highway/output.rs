//! What a highway run draws and prints: the learning curves, the GIFs, the tables.

use std::path::Path;

use agent_dqn::{Dqn, GreedyPolicy};
use anyhow::Result;
use env_highway::{HighwayConfig, HighwayEnv};
use rl_core::rng_from_seed;
use safety_shield::{SafetyShield, ShieldConfig, ShieldedPolicy};

use super::metrics::HighwayMetrics;
use crate::narrate::{Narrator, say};
use crate::plot::{Series, line_chart};
use crate::rollout::{Measures, play, record_gif};
use crate::seeds;
use crate::train::Trained;

/// Training steps per point of the reward curve.
pub const CURVE_WINDOW: u64 = 1_000;
/// Evaluation episodes searched for one in which the shield changes an action.
const GIF_SEARCH_EPISODES: usize = 100;

/// One evaluation episode of the greedy agent, without and with the shield, as GIFs: the
/// first of the evaluation seeds from `seed` in which the shield changes an action (so
/// the two differ), or the first one if it never does.
pub fn write_gifs(
    out: &Path,
    config: &HighwayConfig,
    agent: &Dqn,
    seed: u64,
    narrator: &dyn Narrator,
) -> Result<()> {
    let greedy = GreedyPolicy::new(agent.network().clone());
    let mut env = HighwayEnv::new(config.clone())?;
    // The greedy policy and the shield draw nothing from the generator.
    let mut rng = rng_from_seed(seed);
    let mut chosen = seed;
    for s in seeds::consecutive(seed, GIF_SEARCH_EPISODES) {
        let mut shielded =
            ShieldedPolicy::new(greedy.clone(), SafetyShield::new(ShieldConfig::default())?);
        play(&mut env, &mut shielded, 1, s, &mut rng, ())?;
        if shielded.shield.stats().interventions > 0 {
            chosen = s;
            break;
        }
    }
    say!(
        narrator,
        "drawing evaluation episode {chosen} with and without the shield"
    );
    record_gif(
        &mut env,
        &mut greedy.clone(),
        chosen,
        &mut rng,
        &out.join("episode.gif"),
        narrator,
    )?;
    let mut shielded = ShieldedPolicy::new(greedy, SafetyShield::new(ShieldConfig::default())?);
    record_gif(
        &mut env,
        &mut shielded,
        chosen,
        &mut rng,
        &out.join("episode_shielded.gif"),
        narrator,
    )
}

/// Per seed, the mean training return of the episodes ending in each window of steps.
pub fn learning_curves(trained: &[Trained], steps: u64) -> Vec<Vec<(f64, f64)>> {
    trained
        .iter()
        .map(|r| {
            (0..steps.div_ceil(CURVE_WINDOW))
                .filter_map(|w| {
                    let (lo, hi) = (w * CURVE_WINDOW, (w + 1) * CURVE_WINDOW);
                    let inside: Vec<f64> = r
                        .episodes
                        .iter()
                        .filter(|e| e.step > lo && e.step <= hi)
                        .map(|e| e.ret)
                        .collect();
                    (!inside.is_empty()).then(|| {
                        (
                            hi.min(steps) as f64,
                            inside.iter().sum::<f64>() / inside.len() as f64,
                        )
                    })
                })
                .collect()
        })
        .collect()
}

/// The mean over seeds of the first and the last point of each curve.
pub fn curve_ends(curves: &[Vec<(f64, f64)>]) -> (f64, f64) {
    let n = curves.len().max(1) as f64;
    let first = curves
        .iter()
        .filter_map(|c| c.first())
        .map(|p| p.1)
        .sum::<f64>()
        / n;
    let last = curves
        .iter()
        .filter_map(|c| c.last())
        .map(|p| p.1)
        .sum::<f64>()
        / n;
    (first, last)
}

/// Draws each seed's curve faintly and the mean over seeds with its band.
pub fn draw_curves(path: &Path, name: &str, curves: &[Vec<(f64, f64)>]) -> Result<()> {
    let mut series: Vec<Series> = curves
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let mut s = Series::line(format!("seed {i}"), c.clone(), 0);
            s.faint = true;
            s
        })
        .collect();
    let mean = mean_curve(curves);
    let mut line = Series::line(
        "mean over seeds",
        mean.iter().map(|&(x, m, _, _)| (x, m)).collect(),
        0,
    );
    line.band = mean.iter().map(|&(x, _, lo, hi)| (x, lo, hi)).collect();
    series.push(line);
    line_chart(
        path,
        &format!("{name}: training return per episode (mean per {CURVE_WINDOW} steps)"),
        "training step",
        "episode return",
        &series,
    )
}

/// The mean curve with its lowest and highest seed at each step present in every seed.
pub fn mean_curve(curves: &[Vec<(f64, f64)>]) -> Vec<(f64, f64, f64, f64)> {
    let Some(first) = curves.first() else {
        return Vec::new();
    };
    first
        .iter()
        .filter_map(|&(x, _)| {
            let ys: Vec<f64> = curves
                .iter()
                .filter_map(|c| c.iter().find(|p| p.0 == x).map(|p| p.1))
                .collect();
            (ys.len() == curves.len()).then(|| {
                let mean = ys.iter().sum::<f64>() / ys.len() as f64;
                (
                    x,
                    mean,
                    ys.iter().copied().fold(f64::INFINITY, f64::min),
                    ys.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                )
            })
        })
        .collect()
}

/// Tells the run's evaluation table.
pub fn say_table(m: &HighwayMetrics, narrator: &dyn Narrator) {
    say!(
        narrator,
        "\n{:<38} {:>9} {:>8} {:>8} {:>10} {:>8}",
        "policy / configuration",
        "episodes",
        "return",
        "crash",
        "speed m/s",
        "length"
    );
    let row = |name: &str, e: &Measures| {
        say!(
            narrator,
            "{name:<38} {:>9} {:>8.2} {:>8.3} {:>10.2} {:>8.1}",
            e.episodes,
            e.mean_return,
            e.crash_rate,
            e.mean_speed,
            e.mean_length
        )
    };
    row("agent, training config", &m.eval);
    row("agent with the safety shield", &m.eval_shielded);
    row("agent, highway-v0 default reward", &m.eval_default_reward);
    row(
        "agent, 3 lanes / 50 vehicles / 200 s",
        &m.eval_configs.study_appendix_iii_2,
    );
    if let Some(e) = &m.eval_configs.highway_fast_v0 {
        row("agent, highway-fast-v0", e);
    }
    if let Some(e) = &m.eval_configs.dense {
        row("agent, vehicles_density 1.5", e);
    }
    row("random policy", &m.baselines.random);
    row("always IDLE", &m.baselines.idle);
    if let Some(e) = &m.baselines.slower {
        row("always SLOWER", e);
    }
}

/// One Markdown row per training seed: the step of the network evaluated (with
/// validation) and its greedy evaluation in the training config.
pub fn per_seed_table(m: &HighwayMetrics) -> String {
    let mut table = String::from(
        "| seed | network of step | episodes | return | crash rate | mean speed [m/s] |\n| --- | --- | --- | --- | --- | --- |\n",
    );
    for (i, (seed, e)) in m.seeds.iter().zip(&m.eval_per_seed).enumerate() {
        let step = m
            .selected_steps
            .get(i)
            .map_or_else(|| "last".to_string(), |s| s.to_string());
        table.push_str(&format!(
            "| {seed} | {step} | {} | {:.2} | {:.3} | {:.2} |\n",
            e.episodes, e.mean_return, e.crash_rate, e.mean_speed
        ));
    }
    table
}

/// The measures the study's runs share, one Markdown row per run: own and default-reward
/// return, crash rate, speed, crash rate with the shield and in the other traffic.
pub fn common_measures_table(runs: &[(&str, &HighwayMetrics)]) -> String {
    let mut table = String::from(
        "| run | steps | return (own reward) | return (default reward) | crash rate | mean speed [m/s] | crash rate with shield | 3 lanes, 50 vehicles: crash rate |\n| --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for (name, m) in runs {
        table.push_str(&format!(
            "| {name} | {} | {:.2} | {:.2} | {:.3} | {:.2} | {:.3} | {:.3} |\n",
            m.train_steps,
            m.eval.mean_return,
            m.eval_default_reward.mean_return,
            m.eval.crash_rate,
            m.eval.mean_speed,
            m.eval_shielded.crash_rate,
            m.eval_configs.study_appendix_iii_2.crash_rate,
        ));
    }
    table
}
