//! The study's experiments as library functions, shared by the runner binary and the end-to-end tests.
//!
//! Only this crate knows both the environments and the agents: it composes
//! them into experiments, replays golden files and evaluates fixed policies.

pub mod all;
pub mod cartpole;
pub mod cli;
pub mod evaluate;
pub mod golden;
pub mod highway;
pub mod overrides;
pub mod plot;
pub mod progress;
pub mod report;
pub mod rollout;
pub mod seeds;
pub mod taxi;
pub mod tensorboard;
pub mod train;

/// The README's library example, compiled and run as a doctest so it stays true.
#[doc = include_str!("../../../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;
