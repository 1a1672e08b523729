//! The highway runs: the study's three (Table 3.1) and this project's recommended one, each
//! with its agent preset, env changes, budget and thresholds.

use agent_dqn::DqnConfig;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use super::imitation::{Imitation, Labels};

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
    /// How the network is trained.
    pub trainer: Trainer,
    /// Evaluation episodes per seed unless `--eval-episodes` says otherwise.
    pub eval_episodes: usize,
}

/// How a run trains its network: options that exclude each other, as one choice.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Trainer {
    /// DQN on the env's reward (the study's runs).
    Dqn {
        /// Train with the safety shield, if at all.
        shield_training: Option<ShieldTraining>,
        /// Validate the greedy agent every this many steps on validation seeds and keep
        /// the best network, as Stable-Baselines' `EvalCallback` keeps `best_model`;
        /// never when `None`.
        validate_every: Option<u64>,
    },
    /// Imitation of the planner ([`super::imitation`]); the run's steps are then labels.
    /// It validates after every round.
    Imitation(Imitation),
}

impl Trainer {
    /// DQN without the shield and without validation.
    pub const DQN: Trainer = Trainer::Dqn {
        shield_training: None,
        validate_every: None,
    };

    /// The imitation's settings, for an imitation run.
    pub fn imitation(&self) -> Option<&Imitation> {
        match self {
            Trainer::Imitation(im) => Some(im),
            Trainer::Dqn { .. } => None,
        }
    }

    /// The shield during DQN training, if any.
    pub fn shield_training(&self) -> Option<ShieldTraining> {
        match self {
            Trainer::Dqn {
                shield_training, ..
            } => *shield_training,
            Trainer::Imitation(_) => None,
        }
    }

    /// Steps between DQN validations, if it validates.
    pub fn validate_every(&self) -> Option<u64> {
        match self {
            Trainer::Dqn { validate_every, .. } => *validate_every,
            Trainer::Imitation(_) => None,
        }
    }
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
            trainer: Trainer::DQN,
            eval_episodes: STUDY_EVAL_EPISODES,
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
            trainer: Trainer::DQN,
            eval_episodes: STUDY_EVAL_EPISODES,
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
            trainer: Trainer::DQN,
            eval_episodes: STUDY_EVAL_EPISODES,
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
        about: "the planner as a teacher: DAgger on the planner's action values (50 env steps per \
                label) with margins of 6 m and 2 s kept, an occupancy grid of 100 m x 5 lanes as \
                the observation, a dueling [256, 256] network, 8 rounds, 30,000 labels, the best \
                of 8 validations",
        dqn: DqnConfig::highway_recommended(),
        env_changes: json!({"lanes_count": 4, "observation": best_observation()}),
        reward_changes: json!({}),
        steps: 30_000,
        gifs: true,
        trainer: Trainer::Imitation(Imitation {
            rounds: 8,
            teacher_budget: 50,
            teacher_share: 0.5,
            updates_per_round: 3_000,
            learning_rate: 5e-4,
            labels: Labels::Values,
            margin_gap: 6.0,
            margin_ttc: 2.0,
            unsafe_penalty: 5.0,
        }),
        eval_episodes: 300,
    }
}

/// `highway-best`'s observation: highway-env's OccupancyGrid, 50 m behind to 50 m ahead in
/// cells of 5 m, two lanes either side (4 m cells), with each cell's presence, speed
/// relative to the ego, and whether it is on the road. Unlike a list of the nearest
/// vehicles, each cell keeps its place, so a plain network reads it without sorting.
pub fn best_observation() -> Value {
    json!({"type": "OccupancyGrid", "features": ["presence", "vx", "vy", "on_road"],
           "grid_size": [[-50, 50], [-10, 10]], "grid_step": [5, 4], "absolute": false})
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

/// Evaluation episodes per seed of the study's runs.
pub const STUDY_EVAL_EPISODES: usize = 100;
/// Greedy episodes per validation of a DQN run: it validates every few thousand steps,
/// so fewer than the imitation's once-a-round validation
/// ([`super::imitation::ROUND_VALIDATION_EPISODES`]), which picks among fewer networks.
pub const DQN_VALIDATION_EPISODES: usize = 30;
