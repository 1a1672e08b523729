//! A planner for the highway environment: a budgeted tree search over action
//! sequences on copies of [`env_highway::HighwayEnv`], the reference of what exact
//! prediction of the simulator allows a driver to score.
//!
//! # What it knows
//! Once a scene is drawn its dynamics are deterministic, so a copy of the env
//! predicts the future exactly, and the planner searches on copies. It therefore
//! knows far more than the observation shows (five rows of position and speed, the
//! far ones clipped, nothing more than 10 m behind):
//! - every vehicle of the scene, not the five nearest;
//! - the other drivers' parameters: the IDM exponent `delta` drawn for each vehicle
//!   at its creation (uniform in [`env_highway::behavior::DELTA_RANGE`]), with which it
//!   brakes and accelerates;
//! - their lane-change timing: MOBIL decides only when a vehicle's timer passes
//!   [`env_highway::behavior::LANE_CHANGE_DELAY`], a timer that started from a value
//!   set by the vehicle's initial position, and whether it changes lanes then;
//! - hence the exact future of the scene for any sequence of the ego's actions,
//!   including when the episode ends (its time limit).
//!
//! A learned agent sees none of this, so the planner's scores are an upper
//! reference, not a baseline an agent of the observation can be expected to reach.
//!
//! # The search
//! Each decision grows a tree from a copy of the current scene; a node is the scene
//! after an action sequence, and a node's children are its available actions
//! ([`env_highway::HighwayEnv::get_available_actions`]: useless ones, such as FASTER at
//! the top speed, are left out), each one env step from the parent's copy, so
//! sequences share their prefixes. Every new node gets a safety check: SLOWER held for
//! [`PlannerConfig::check_steps`] more steps, then IDLE if SLOWER crashed.
//!
//! A node's *estimate* is the discounted sum of the rewards along its sequence, plus
//! - when a check survives: the node's last reward held for every step left in the
//!   episode (discounted; nothing beyond the time limit, read from the env's
//!   `time` and `duration`);
//! - when both checks crash: the better check's rewards until its crash, and nothing
//!   after; a crash in the tree itself ends the sequence's value there. Either way a
//!   crash loses the rest of the episode, less [`PlannerConfig::crash_penalty`].
//!
//! The search expands, while the budget allows, the leaf of the highest estimate
//! ([`Expansion::BestFirst`]) or of the highest optimistic bound
//! ([`Expansion::Optimistic`], OPD), older leaves first on ties, down to
//! [`PlannerConfig::horizon`]. It takes the root action behind the best estimate
//! in the tree; ties go to the first available action in the env's order. Every
//! env step of a copy counts against [`PlannerConfig::budget`], and the budget is
//! never exceeded: an expansion starts only when its children and their checks fit
//! (the root's children are always created, at most 5 steps). The search draws no
//! random numbers, so the same scene gives the same action.
//!
//! [`Planner`] implements [`rl_core::EnvPolicy`], so a rollout plays it as any policy;
//! [`Planner::stats`] counts decisions and env steps for decisions per second.
//!
//! ```
//! use env_highway::{HighwayConfig, HighwayEnv};
//! use highway_planner::{Planner, PlannerConfig};
//! use rl_core::Env;
//! let mut env = HighwayEnv::new(HighwayConfig::highway_fast_v0()).unwrap();
//! env.reset(Some(1));
//! let mut planner = Planner::new(PlannerConfig::with_budget(40)).unwrap();
//! let action = planner.act(&env);
//! assert!(action < 5);
//! assert!(planner.stats().env_steps <= 40);
//! ```

mod config;
mod error;
mod planner;

pub use config::{
    Expansion, LONG_CHECK, LONG_CHECK_BUDGET, MAX_BUDGET, MAX_HORIZON, MIN_BUDGET, PlannerConfig,
    SHORT_CHECK,
};
pub use error::{Error, Result};
pub use planner::{Plan, Planner, PlannerStats, steps_left};
