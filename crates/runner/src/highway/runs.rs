//! The highway runs: the study's three (Table 3.1) and this project's recommended one, each
//! with its agent preset, env changes, budget and thresholds.

use agent_dqn::{DqnConfig, EgoAttentionShape, Encoder};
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
                label) with margins of 7 m and 2.25 s kept, the 15 nearest vehicles with their \
                headings read as a set by an ego-attention network (rl-agents' shape, a dueling \
                [64, 64] decoder), 8 rounds, 30,000 labels, the best of 8 validations",
        dqn: best_network(),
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
            margin_gap: 7.0,
            margin_ttc: 2.25,
            unsafe_penalty: 5.0,
            futures: 1,
        }),
        eval_episodes: 300,
    }
}

/// `highway-best`'s network: rl-agents' ego attention on highway-env (embeddings [64, 64],
/// 2 heads; [`EgoAttentionShape::rl_agents`]) over 7 features per vehicle, its decoder the
/// towers of a dueling [64, 64] head, with the recommended DQN's other settings (Glorot
/// initialisation, batch 64).
pub fn best_network() -> DqnConfig {
    DqnConfig {
        hidden_layers: vec![64, 64],
        encoder: Encoder::EgoAttention(EgoAttentionShape::rl_agents(7)),
        ..DqnConfig::highway_recommended()
    }
}

/// `highway-best`'s observation: highway-env's Kinematics of the 15 nearest vehicles,
/// behind the ego as well as ahead, each with its presence, position, velocity and heading
/// (`cos_h`, `sin_h`, so that a lane change under way shows). The ego-attention network
/// reads the rows as a set, so their order (by distance) does not have to be learned.
pub fn best_observation() -> Value {
    json!({"type": "Kinematics", "vehicles_count": 15, "see_behind": true,
           "features": ["presence", "x", "y", "vx", "vy", "cos_h", "sin_h"]})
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
