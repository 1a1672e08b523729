//! The study's experiments as a library: each takes plain options (the highway runs a
//! resolved, checked [`highway::HighwayPlan`]), trains, evaluates and writes its run folder,
//! and returns a typed summary. It parses no command line and prints nothing: its account
//! and progress go to the [`narrate::Narrator`] the caller passes, a seed's training to a
//! [`train::TrainObserver`]. The command line (`experiments`) and the Python binding
//! (`rl-driving-py`) are its two callers.
//!
//! Only this crate and its callers know both the environments and the agents. Without the
//! default feature `full`, only Taxi is built (what `cargo xtask reproduce taxi` compiles,
//! so the quick experiment builds quickly).

#[cfg(feature = "full")]
pub mod cartpole;
#[cfg(feature = "full")]
pub mod evaluate;
#[cfg(feature = "full")]
pub mod golden;
#[cfg(feature = "full")]
pub mod highway;
#[cfg(feature = "full")]
pub mod intersection;
pub mod narrate;
pub mod overrides;
#[cfg(feature = "full")]
pub mod planner;
pub mod plot;
pub mod report;
pub mod rollout;
#[cfg(feature = "full")]
pub mod scenarios;
pub mod seeds;
pub mod taxi;
pub mod tensorboard;
#[cfg(feature = "full")]
pub mod train;

/// The most evaluation episodes per agent (per seed, for the highway runs) a run plays.
pub const MAX_EVAL_EPISODES: usize = 100_000;

/// Refuses a count outside `1..=max` with the one message every bound of the runner gives,
/// `"{name} = {value}: allowed: 1 to {max}"`, `name` being the option as its callers spell it.
pub(crate) fn count_within<T>(name: &str, value: T, max: T) -> anyhow::Result<()>
where
    T: PartialOrd + From<u8> + std::fmt::Display,
{
    if value < T::from(1) || value > max {
        anyhow::bail!("{name} = {value}: allowed: 1 to {max}");
    }
    Ok(())
}

/// The README's library example, compiled and run as a doctest so it stays true.
#[doc = include_str!("../../../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;
