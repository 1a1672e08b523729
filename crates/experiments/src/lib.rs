//! The study's experiments as library functions, shared by the runner binary and the end-to-end tests.
//!
//! Only this crate knows both the environments and the agents: it composes
//! them into experiments, replays golden files and evaluates fixed policies.

pub mod all;
pub mod cartpole;
pub mod evaluate;
pub mod golden;
pub mod highway;
pub mod overrides;
pub mod plot;
pub mod progress;
pub mod report;
pub mod taxi;
pub mod tensorboard;
pub mod train;

/// The experiments `reproduce` knows, with what each reproduces.
pub const EXPERIMENTS: &[(&str, &str)] = &[
    (
        "all",
        "every experiment below, then results/REPORT.md with the study's figures beside ours",
    ),
    (
        "taxi",
        "tabular Q-learning on Taxi-v3 against a random agent (Tables 1.1-1.3)",
    ),
    (
        "cartpole",
        "a DQN with replay and a target network on CartPole-v1 (Table 2.1)",
    ),
    (
        "highway-dqn",
        "DQN on highway-v0, stable-baselines defaults without double Q, 50,000 steps (Table 3.1)",
    ),
    ("highway-ddqn", "Double DQN on highway-v0, 20,000 steps"),
    (
        "highway-reward",
        "Double DQN with the reshaped reward on highway-v0, 10,000 steps",
    ),
    (
        "highway",
        "the three highway runs, one figure of their curves and a table of common measures",
    ),
    (
        "highway-best",
        "this project's recommended DQN settings on highway-v0, with and without the safety shield",
    ),
];

/// The README's library example, compiled and run as a doctest so it stays true.
#[doc = include_str!("../../../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;
