//! The highway runs: the study's three (Table 3.1) and this project's recommended one, each
//! with its agent preset, env changes, budget and thresholds.

use agent_dqn::DqnConfig;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

/// One highway run: the agent's preset, the env, the budget and the thresholds.
#[derive(Debug, Clone)]
pub struct Run {
    /// The experiment's name.
    pub name: &'static str,
    /// What it reproduces.
    pub about: &'static str,
    /// The agent's hyperparameters.
    pub dqn: DqnConfig,
    /// Changes to highway-v0's defaults for training and evaluation alike (lanes, observation),
    /// as a highway-env config dict.
    pub env_changes: Value,
    /// Further changes for training only (the reward); evaluation also reports the agent
    /// under highway-v0's default reward.
    pub reward_changes: Value,
    /// Training steps (the study's `learn(total_timesteps=...)`).
    pub steps: u64,
    /// Its thresholds (`data/expected/<name>.json`).
    pub expected: &'static str,
    /// Write a GIF of one evaluation episode with and one without the shield.
    pub gifs: bool,
    /// Train with the safety shield (see [`ShieldTraining`]).
    pub shield_training: Option<ShieldTraining>,
    /// Validate the greedy agent every this many steps on validation seeds and keep the
    /// best network, as Stable-Baselines' `EvalCallback` keeps `best_model`.
    pub validate_every: Option<u64>,
}

fn study_dqn(double_q: bool) -> DqnConfig {
    let mut dqn = DqnConfig::stable_baselines2();
    dqn.double_q = double_q;
    dqn
}

/// The study's three runs.
pub fn runs() -> Vec<Run> {
    vec![
        Run {
            name: "highway-dqn",
            expected: include_str!("../../../../data/expected/highway-dqn.json"),
            about: "the DQN baseline: stable-baselines defaults (Table 3.1) without double Q, 50,000 steps",
            dqn: study_dqn(false),
            env_changes: json!({"lanes_count": 4}),
            reward_changes: json!({}),
            steps: 50_000,
            gifs: false,
            shield_training: None,
            validate_every: None,
        },
        Run {
            name: "highway-ddqn",
            expected: include_str!("../../../../data/expected/highway-ddqn.json"),
            about: "Double DQN, 20,000 steps",
            dqn: study_dqn(true),
            env_changes: json!({"lanes_count": 4}),
            reward_changes: json!({}),
            steps: 20_000,
            gifs: false,
            shield_training: None,
            validate_every: None,
        },
        Run {
            name: "highway-reward",
            expected: include_str!("../../../../data/expected/highway-reward.json"),
            about: "Double DQN with collision_reward -5 and reward_speed_range [15, 20], 10,000 steps",
            dqn: study_dqn(true),
            env_changes: json!({"lanes_count": 4}),
            reward_changes: json!({"collision_reward": -5.0, "reward_speed_range": [15.0, 20.0]}),
            steps: 10_000,
            gifs: false,
            shield_training: None,
            validate_every: None,
        },
    ]
}

/// The runs `reproduce` knows by name: the study's three and `highway-best`.
pub fn all_runs() -> Vec<Run> {
    let mut all = runs();
    all.push(best());
    all
}

/// The run called `name`.
pub fn by_name(name: &str) -> Option<Run> {
    all_runs().into_iter().find(|r| r.name == name)
}

/// `highway-best`: this project's recommended settings (see `docs/reproduction.md`).
pub fn best() -> Run {
    Run {
        name: "highway-best",
        expected: include_str!("../../../../data/expected/highway-best.json"),
        about: "recommended settings: Double DQN, dueling, prioritized replay, discount 0.99, \
                15 vehicles seen front and back with their headings, the shield as a teacher, \
                the best of 8 validations, 40,000 steps",
        dqn: DqnConfig::highway_recommended(),
        env_changes: json!({"lanes_count": 4, "observation": {
            "type": "Kinematics", "vehicles_count": 15, "see_behind": true,
            "features": ["presence", "x", "y", "vx", "vy", "cos_h", "sin_h"]}}),
        reward_changes: json!({}),
        steps: 40_000,
        gifs: true,
        shield_training: Some(ShieldTraining {
            guard: false,
            veto_reward: 0.0,
        }),
        validate_every: Some(VALIDATE_EVERY),
    }
}

/// The safety shield during training.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ShieldTraining {
    /// Execute the shield's replacement (`true`), or only judge the agent's proposal
    /// and execute it anyway, as a teacher (`false`).
    pub guard: bool,
    /// Each proposal the shield judges unsafe is also stored as a failing transition
    /// with this reward.
    pub veto_reward: f32,
}

/// Steps between validations of `highway-best`.
pub const VALIDATE_EVERY: u64 = 5_000;
/// Greedy episodes per validation.
pub const VALIDATION_EPISODES: usize = 30;
