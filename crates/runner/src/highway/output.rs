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

/// The attention picture's file in a run folder.
pub const ATTENTION_PICTURE: &str = "attention.png";
/// Decisions played before the attention picture is taken, so that traffic surrounds the ego.
const ATTENTION_PICTURE_STEP: usize = 8;
/// The colours of the attention's heads in its picture (then again from the first).
const HEAD_COLOURS: [[u8; 3]; 4] = [[255, 40, 40], [40, 90, 255], [250, 170, 0], [170, 0, 220]];

/// Where the greedy network looks, drawn on one frame: after [`ATTENTION_PICTURE_STEP`]
/// decisions of the evaluation episode from `seed` (or its last, if it ends before), a
/// line from the ego to each vehicle it observes, one colour per head (the heads 3 px
/// apart), as thick as the weight the head gives that vehicle (12 px for all of it),
/// written to `path`
/// ([`ATTENTION_PICTURE`] in a run folder); `Ok(false)` (nothing written) for a network
/// without an ego attention or an observation that is not relative Kinematics positions.
pub fn write_attention_picture(
    path: &Path,
    config: &HighwayConfig,
    network: &agent_dqn::QNetwork,
    seed: u64,
) -> Result<bool> {
    let Some(frame) = attention_picture(config, network, seed)? else {
        return Ok(false);
    };
    frame.save_png(path)?;
    Ok(true)
}

/// The frame [`write_attention_picture`] writes, `None` where it writes nothing.
pub fn attention_picture(
    config: &HighwayConfig,
    network: &agent_dqn::QNetwork,
    seed: u64,
) -> Result<Option<env_highway::render::Frame>> {
    let env_highway::ObservationConfig::Kinematics(kin) = &config.observation else {
        return Ok(None);
    };
    let mut env = HighwayEnv::new(config.clone())?;
    let Some(obs) = attention_moment(&mut env, network, seed)? else {
        return Ok(None);
    };
    let ranges = kin
        .features_range
        .clone()
        .unwrap_or_else(|| env_highway::observation::default_kinematics_ranges(config.lanes_count));
    let frame = env_highway::render::render(&env);
    draw_attention(frame, &env.view(), kin, &ranges, network, &obs)
}

/// The attention picture of a scenario env `id` with `config` (its observation relative
/// Kinematics with ranges), as [`attention_picture`] draws highway-v0's.
pub fn scenario_attention_picture(
    id: &str,
    config: &serde_json::Value,
    network: &agent_dqn::QNetwork,
    seed: u64,
) -> Result<Option<env_highway::render::Frame>> {
    let mut env = env_highway::scenarios::any::AnyScenarioEnv::new(id, config, seed)?;
    let env_highway::ObservationConfig::Kinematics(kin) = env.observation_config().clone() else {
        return Ok(None);
    };
    let Some(ranges) = kin.features_range.clone() else {
        return Ok(None);
    };
    let Some(obs) = attention_moment(&mut env, network, seed)? else {
        return Ok(None);
    };
    let view = env_highway::render::View::of_keys(env.common_keys());
    draw_attention(env.render(), &view, &kin, &ranges, network, &obs)
}

/// The observation after [`ATTENTION_PICTURE_STEP`] greedy decisions of the episode from
/// `seed` (or its last, if it ends before), the env left in that state.
fn attention_moment<E>(
    env: &mut E,
    network: &agent_dqn::QNetwork,
    seed: u64,
) -> Result<Option<Vec<f32>>>
where
    E: rl_core::Env<Obs = Vec<f32>, Action = usize>,
{
    use rl_core::Policy;
    if !matches!(network.shape().encoder, agent_dqn::Encoder::EgoAttention(_)) {
        return Ok(None);
    }
    let mut rng = rng_from_seed(seed);
    let mut greedy = GreedyPolicy::new(network.clone());
    let mut obs = env.reset(Some(seed));
    for _ in 0..ATTENTION_PICTURE_STEP {
        let step = env.step(greedy.act(&obs, &mut rng))?;
        if step.terminated || step.truncated {
            break;
        }
        obs = step.obs;
    }
    Ok(Some(obs))
}

/// Draws on `frame` (seen through `view`) a line from the ego to each vehicle of `obs`
/// (Kinematics `kin` with `ranges`) per head of `network`'s attention; `None` where the
/// observation has no relative positions or the network no attention.
fn draw_attention(
    mut frame: env_highway::render::Frame,
    view: &env_highway::render::View,
    kin: &env_highway::KinematicsConfig,
    ranges: &[(env_highway::Feature, [f64; 2])],
    network: &agent_dqn::QNetwork,
    obs: &[f32],
) -> Result<Option<env_highway::render::Frame>> {
    use env_highway::Feature;
    let agent_dqn::Encoder::EgoAttention(shape) = &network.shape().encoder else {
        return Ok(None);
    };
    let column = |f: Feature| kin.features.iter().position(|&g| g == f);
    let (Some(presence), Some(x), Some(y)) = (
        column(Feature::Presence),
        column(Feature::X),
        column(Feature::Y),
    ) else {
        return Ok(None);
    };
    if kin.absolute {
        return Ok(None);
    }
    let Some(weights) = network.attention_weights(obs)? else {
        return Ok(None);
    };
    let metres = |f: Feature, v: f32| -> f64 {
        let v = f64::from(v);
        match ranges.iter().find(|(g, _)| *g == f) {
            Some((_, [lo, hi])) if kin.normalize => lo + (v + 1.0) / 2.0 * (hi - lo),
            _ => v,
        }
    };
    let ego = view.pixel_of_offset([0.0, 0.0]);
    let (rows, heads) = (shape.entities(obs.len()), shape.heads);
    for (h, head) in weights.chunks(rows).enumerate() {
        let colour = HEAD_COLOURS[h % HEAD_COLOURS.len()];
        for (j, &w) in head.iter().enumerate().skip(1) {
            let row = &obs[j * shape.features..(j + 1) * shape.features];
            let width = (w * 12.0).round() as i32;
            if row[presence] < 0.5 || width < 1 {
                continue;
            }
            let at = view.pixel_of_offset([metres(Feature::X, row[x]), metres(Feature::Y, row[y])]);
            // The heads side by side, 3 px apart, so that none hides another.
            let shift = 3 * (2 * h as i32 - heads as i32 + 1) / 2;
            frame.line(
                [ego[0], ego[1] + shift],
                [at[0], at[1] + shift],
                colour,
                width,
            );
        }
    }
    Ok(Some(frame))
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

#[cfg(test)]
mod tests {
    use super::*;
    use agent_dqn::{EgoAttentionShape, Encoder, Init, NetworkShape, QNetwork};
    use serde_json::json;

    fn network(obs_dim: usize, encoder: Encoder) -> QNetwork {
        let shape = NetworkShape {
            obs_dim,
            n_actions: 5,
            hidden_layers: vec![8],
            dueling: false,
            encoder,
        };
        QNetwork::new(shape, Init::GlorotUniform, &mut rng_from_seed(0)).unwrap()
    }

    fn count(frame: &env_highway::render::Frame, colour: [u8; 3]) -> usize {
        frame
            .pixels
            .chunks_exact(3)
            .filter(|p| *p == colour.as_slice())
            .count()
    }

    #[test]
    fn the_attention_picture_draws_each_head_over_the_frame() {
        let config = HighwayConfig::highway_v0()
            .updated(
                &json!({"observation": {"type": "Kinematics", "vehicles_count": 15,
                "see_behind": true,
                "features": ["presence", "x", "y", "vx", "vy", "cos_h", "sin_h"]}}),
            )
            .unwrap();
        let net = network(105, Encoder::EgoAttention(EgoAttentionShape::rl_agents(7)));
        let frame = attention_picture(&config, &net, 11).unwrap().unwrap();
        // A fresh network spreads each head's weight, so both draw lines.
        assert!(count(&frame, HEAD_COLOURS[0]) > 20);
        assert!(count(&frame, HEAD_COLOURS[1]) > 20);
        let mut env = HighwayEnv::new(config.clone()).unwrap();
        rl_core::Env::reset(&mut env, Some(11));
        let plain = env_highway::render::render(&env);
        assert_eq!((plain.width, plain.height), (frame.width, frame.height));
        assert_eq!(count(&plain, HEAD_COLOURS[0]), 0);
        // Nothing to draw for an MLP, or over a grid.
        let flat = network(105, Encoder::Flat);
        assert!(attention_picture(&config, &flat, 11).unwrap().is_none());
        let small = network(25, Encoder::EgoAttention(EgoAttentionShape::rl_agents(5)));
        let grid = HighwayConfig::highway_v0()
            .updated(&json!({"observation": {"type": "OccupancyGrid"}}))
            .unwrap();
        assert!(attention_picture(&grid, &small, 11).unwrap().is_none());
        // highway-v0's own Kinematics (5 vehicles, 5 features) is drawn.
        let default = HighwayConfig::highway_v0();
        assert!(attention_picture(&default, &small, 11).unwrap().is_some());
    }
}
