//! One imitation trial on highway-v0 (training seed 0), then greedy evaluation episodes of the
//! best-validated and the last network, alone and behind the default shield: the trials of
//! `docs/reproduction.md`, section 4.
//!
//! `cargo run --release -p runner --example imitation_trial -- BUDGET ROUNDS EPISODES
//! UPDATES LABELS HIDDEN SHARE EVAL_EPISODES GAP TTC OBS PENALTY`, for example
//! `... -- 50 8 100 3000 values 256 0.5 300 6 2 grid 5` (LABELS: values or actions; GAP 0
//! turns the margins off; OBS: grid, kin (15 vehicles with headings) or kin5 (the default)).
use agent_dqn::{GreedyPolicy, Init, NetworkShape, QNetwork};
use env_highway::CrashAndSpeed;
use env_highway::{HighwayConfig, HighwayEnv};
use highway_planner::PlannerConfig;
use rl_core::{Env, rng_from_seed};
use runner::highway::imitation::{ImitationPlan, Labels, imitate};
use runner::rollout::{Measures, play};
use safety_shield::{SafetyShield, ShieldConfig, ShieldedPolicy};
use serde_json::json;

fn arg(i: usize, d: &str) -> String {
    std::env::args().nth(i).unwrap_or_else(|| d.to_string())
}

fn main() -> anyhow::Result<()> {
    let budget: usize = arg(1, "100").parse()?;
    let rounds: usize = arg(2, "6").parse()?;
    let eps: usize = arg(3, "40").parse()?;
    let updates: usize = arg(4, "2000").parse()?;
    let labels = if arg(5, "values") == "values" {
        Labels::Values
    } else {
        Labels::Actions
    };
    let hidden: usize = arg(6, "256").parse()?;
    let share: f64 = arg(7, "0.5").parse()?;
    let eval_eps: usize = arg(8, "300").parse()?;
    let gap: f64 = arg(9, "0").parse()?;
    let ttc: f64 = arg(10, "1").parse()?;
    let obs_cfg = match arg(11, "kin").as_str() {
        "grid" => json!({"type": "OccupancyGrid", "features": ["presence", "vx", "vy", "on_road"],
            "grid_size": [[-50, 50], [-10, 10]], "grid_step": [5, 4], "absolute": false}),
        "grida" => json!({"type": "OccupancyGrid", "features": ["presence", "vx", "vy", "on_road"],
            "grid_size": [[-50, 50], [-10, 10]], "grid_step": [5, 4], "absolute": true}),
        "kin5" => json!({"type": "Kinematics"}),
        _ => json!({"type": "Kinematics", "vehicles_count": 15, "see_behind": true,
            "features": ["presence", "x", "y", "vx", "vy", "cos_h", "sin_h"]}),
    };
    let cfg = HighwayConfig::highway_v0().updated(&json!({"observation": obs_cfg}))?;
    let probe = HighwayEnv::new(cfg.clone())?;
    let dim = probe.observation_space().shape().iter().product::<usize>();
    let shape = NetworkShape {
        obs_dim: dim,
        n_actions: 5,
        hidden_layers: vec![hidden, hidden],
        dueling: true,
        encoder: Default::default(),
    };
    let net = QNetwork::new(shape, Init::GlorotUniform, &mut rng_from_seed(0))?;
    let plan = ImitationPlan {
        rounds,
        episodes_per_round: eps,
        teacher: PlannerConfig::with_budget(budget),

        labels,
        teacher_share: share,
        updates_per_round: updates,
        batch_size: 64,
        learning_rate: 5e-4,
        validation_episodes: 30,
        margins: (gap > 0.0).then(|| ShieldConfig {
            min_gap: gap,
            min_ttc: ttc,
            ..Default::default()
        }),
        unsafe_penalty: arg(12, "2").parse()?,
        futures: 1,
    };
    let make_env = || Ok(env_highway::HighwayEnv::new(cfg.clone())?);
    let out = imitate(net, make_env, &plan, 0, 2, None, |r, _, m, t| {
        println!(
            "round {r}: val return {:.2} crash {:.3} speed {:.2}  t={t:.0}s",
            m.mean_return, m.crash_rate, m.mean_speed
        );
        Ok(())
    })?;
    println!(
        "labels {} in {:.0}s (collect {:.0}s); best at {} ({:.2})",
        out.labels, out.seconds, out.collect_seconds, out.best.step, out.best.score
    );
    for (r, chunk) in out.episodes.chunks(eps).enumerate() {
        let crashes = chunk.iter().filter(|e| e.crashed).count();
        let ret = chunk.iter().map(|e| e.ret).sum::<f64>() / chunk.len() as f64;
        println!(
            "collected round {r}: return {ret:.2} crashes {crashes}/{}",
            chunk.len()
        );
    }
    for (name, net) in [
        ("best", out.best.network.clone()),
        ("last", out.last.clone()),
    ] {
        let mut env = HighwayEnv::new(cfg.clone())?;
        let s = runner::seeds::highway_eval(0);
        let mut g = GreedyPolicy::new(net.clone());
        let m = Measures::of(&play(
            &mut env,
            &mut g,
            eval_eps,
            s,
            &mut rng_from_seed(s),
            CrashAndSpeed,
        )?);
        println!(
            "{name} eval: return {:.2} crash {:.3} speed {:.2}",
            m.mean_return, m.crash_rate, m.mean_speed
        );
        let mut sh = ShieldedPolicy::new(
            GreedyPolicy::new(net),
            SafetyShield::new(ShieldConfig::default())?,
        );
        let m = Measures::of(&play(
            &mut env,
            &mut sh,
            eval_eps,
            s,
            &mut rng_from_seed(s),
            CrashAndSpeed,
        )?);
        println!(
            "{name} shielded: return {:.2} crash {:.3} speed {:.2}",
            m.mean_return, m.crash_rate, m.mean_speed
        );
    }
    Ok(())
}
