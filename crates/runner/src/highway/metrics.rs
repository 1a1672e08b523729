//! The typed `metrics` of a highway run's `summary.json`.

use serde::{Deserialize, Serialize};

use crate::rollout::Measures;

/// `metrics` of a highway run: training, evaluation in each configuration, and baselines.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct HighwayMetrics {
    /// The mean training curve over seeds: `[step, mean, lowest seed, highest seed]`.
    pub mean_curve: Vec<[f64; 4]>,
    /// Training steps per seed.
    pub train_steps: u64,
    /// The training seeds.
    pub seeds: Vec<u64>,
    /// Wall time of training, all seeds together \[s\].
    pub train_seconds: f64,
    /// Training steps per second over all threads.
    pub train_steps_per_second: f64,
    /// Training episodes over all seeds.
    pub train_episodes: usize,
    /// Per seed, every validation: (step, mean greedy return).
    pub validations: Vec<Vec<(u64, f64)>>,
    /// Per seed (with validation), the step of the network evaluated.
    pub selected_steps: Vec<u64>,
    /// Mean over seeds of the first point of each curve.
    pub first_window_mean_return: f64,
    /// Mean over seeds of the last point of each curve.
    pub last_window_mean_return: f64,
    /// Last minus first.
    pub learning_gain: f64,
    /// The greedy agent in its training config, all seeds.
    pub eval: Measures,
    /// The same, per seed.
    pub eval_per_seed: Vec<Measures>,
    /// The greedy agent behind the safety shield.
    pub eval_shielded: Measures,
    /// The mean share of decisions the shield changed.
    pub shield_intervention_rate: f64,
    /// The greedy agent under highway-v0's default reward.
    pub eval_default_reward: Measures,
    /// The same behind the shield.
    pub eval_default_reward_shielded: Measures,
    /// Mean speed without the shield minus with it, under the default reward \[m/s\].
    pub shielded_speed_drop: f64,
    /// The study's other traffic configurations.
    pub eval_configs: EvalConfigs,
    /// Agent minus random policy, mean return.
    pub eval_minus_random_return: f64,
    /// Agent minus always-IDLE, mean return.
    pub eval_minus_idle_return: f64,
    /// The fixed policies in the training config.
    pub baselines: Baselines,
}

impl HighwayMetrics {
    /// The serialised paths of the metrics, as `data/expected/` addresses them
    /// ([`crate::report::lookup`]), the optional parts included: what a reader of
    /// `summary.json`'s `metrics` (the Python sweep) may read.
    pub fn paths() -> Vec<String> {
        let mut every_part = HighwayMetrics::default();
        every_part.eval_configs.highway_fast_v0 = Some(Measures::default());
        every_part.eval_configs.dense = Some(Measures::default());
        every_part.baselines.slower = Some(Measures::default());
        let value = serde_json::to_value(every_part).expect("the metrics serialise to JSON");
        crate::report::paths(&value)
    }
}

/// The agent in the study's other traffic.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct EvalConfigs {
    /// Appendix III.2: 3 lanes, 50 vehicles, density 1 (episodes capped at 200 s).
    pub study_appendix_iii_2: Measures,
    /// highway-fast-v0 with the run's observation (imitation runs).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub highway_fast_v0: Option<Measures>,
    /// The training config with `vehicles_density` 1.5 (imitation runs).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dense: Option<Measures>,
}

/// The fixed policies a learned agent must beat.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Baselines {
    /// Uniformly random actions from the env's action space.
    pub random: Measures,
    /// Always IDLE.
    pub idle: Measures,
    /// Always SLOWER (imitation runs).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slower: Option<Measures>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::Expected;

    #[test]
    fn every_path_the_highway_thresholds_check_is_a_metric_path() {
        let paths = HighwayMetrics::paths();
        for run in crate::highway::runs::all_runs() {
            let expected = Expected::parse(run.expected, run.name).unwrap();
            for check in &expected.checks {
                assert!(
                    paths.contains(&check.metric),
                    "{}: {}",
                    run.name,
                    check.metric
                );
            }
        }
        for optional in [
            "eval_configs.dense.crash_rate",
            "baselines.slower.mean_speed",
        ] {
            assert!(paths.iter().any(|p| p == optional), "{optional}");
        }
        assert!(paths.iter().any(|p| p == "mean_curve"));
        assert!(!paths.iter().any(|p| p.starts_with("mean_curve.")));
    }
}
