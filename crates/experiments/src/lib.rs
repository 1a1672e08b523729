//! The study's experiments as library functions, shared by the runner binary and the end-to-end tests.
//!
//! Only this crate knows both the environments and the agents: it composes
//! them into experiments, replays golden files and evaluates fixed policies.
//! Without the default feature `full`, only Taxi is built (what `cargo xtask
//! reproduce taxi` compiles, so the quick experiment builds quickly).

#[cfg(feature = "full")]
pub mod all;
#[cfg(feature = "full")]
pub mod cartpole;
pub mod cli;
#[cfg(feature = "full")]
pub mod evaluate;
#[cfg(feature = "full")]
pub mod golden;
#[cfg(feature = "full")]
pub mod highway;
pub mod overrides;
#[cfg(feature = "full")]
pub mod planner;
pub mod plot;
pub mod progress;
pub mod report;
pub mod rollout;
pub mod seeds;
pub mod taxi;
pub mod tensorboard;
#[cfg(feature = "full")]
pub mod train;

/// The README's library example, compiled and run as a doctest so it stays true.
#[doc = include_str!("../../../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;
