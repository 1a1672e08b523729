//! A safety shield for the highway environment: it vetoes actions whose short
//! look-ahead ends unsafe and puts the safest available action in their place.
//!
//! The study combines reinforcement learning with "safety check constraints (safety
//! controllers)". [`SafetyShield`] is that controller for [`env_highway::HighwayEnv`]:
//! before each step it judges the action a policy proposes and, when it is unsafe,
//! replaces it. [`ShieldedPolicy`] puts it around any [`rl_core::Policy`].
//!
//! # The rule
//! The traffic of highway-env is deterministic given the scene (IDM and MOBIL read
//! only the vehicles' states), so the shield predicts by simulation: it clones the
//! env and steps the clone, as [`env_highway::HighwayEnv::simulate_action`] does.
//! The look-ahead's IDLE continuation alone would be too strict, since the safe way
//! out of a closing gap is often to brake, so the rule is existential:
//!
//! *an action is safe when, after it, some continuation among IDLE and SLOWER
//! ([`CONTINUATIONS`]), held for the remaining `horizon - 1` policy steps, keeps the
//! ego uncrashed with a gap of at least `min_gap` and a time-to-collision of at least
//! `min_ttc` to the vehicles directly ahead and behind on its lane and target lane,
//! at the end of every policy step* ([`step_margins`]).
//!
//! A safe proposal passes unchanged. An unsafe one is replaced by the best of the
//! available actions: safe ones first, and among those the closest to the proposal
//! ([`FALLBACK_ORDER`]: IDLE, SLOWER, LANE_RIGHT, LANE_LEFT, FASTER; so a vetoed
//! FASTER becomes IDLE or SLOWER before a lane change); when no action is safe, no
//! crash first, then the largest minimum gap, then the largest minimum TTC; ties go
//! to the proposal's intent, then to the smaller index. When nothing beats the
//! proposal it is kept (counted in [`ShieldStats::unsafe_kept`]).
//!
//! [`ShieldCheck::PreCheckThenRollout`] adds a cheap pre-check ([`clearly_safe`]):
//! when every vehicle near the lanes the action involves is out of reach within the
//! horizon (its gap exceeds `min_gap` plus what its closing speed, raised by
//! `precheck_speed_spread`, covers in the horizon), the action passes without rollouts.
//! It is a heuristic bound, so the default is the rollouts alone.
//!
//! # Limits
//! - It trusts the env's model of the other drivers. In this simulation that model
//!   is the traffic itself, so the prediction is exact; on a real road, or against
//!   drivers the model does not describe, it foresees only what it models.
//! - It looks `horizon` policy steps ahead and re-decides every step (a receding
//!   horizon). It is not a proof of safety for the whole episode: a scene can get
//!   worse just beyond the horizon, and the continuations are only IDLE and SLOWER
//!   (no aborting a lane change, no braking below the lowest target speed, 20 m/s by
//!   default); traffic from behind that will not brake in time cannot be escaped.
//! - A decision costs up to (1 + available actions) x 2 rollouts of `horizon` steps.
//!
//! # Measured effect
//! From `cargo run --release -p safety-shield --example shield_eval` (default
//! [`ShieldConfig`]; seeds 0..n; crash rate and mean ego speed per episode):
//!
//! MEASURED_TABLE
//!
//! ```
//! use env_highway::{HighwayConfig, HighwayEnv};
//! use rl_core::Env;
//! use safety_shield::{SafetyShield, ShieldConfig};
//! let mut env = HighwayEnv::new(HighwayConfig::highway_fast_v0()).unwrap();
//! env.reset(Some(1));
//! let mut shield = SafetyShield::new(ShieldConfig::default()).unwrap();
//! let action = shield.act(&env, 3); // FASTER, or a safer replacement
//! assert!(action < 5);
//! assert_eq!(shield.stats().decisions, 1);
//! ```

mod config;
mod error;
mod policy;
mod shield;

pub use config::{MAX_HORIZON, ShieldCheck, ShieldConfig};
pub use error::{Error, Result};
pub use policy::{EpisodeSummary, ShieldedPolicy, run_episode};
pub use shield::{
    Assessment, CONTINUATIONS, Decision, FALLBACK_ORDER, Margins, SafetyShield, ShieldStats,
    clearly_safe, step_margins,
};
