//! A safety shield for the highway environment: it vetoes actions whose short
//! look-ahead ends unsafe and puts the safest available action in their place.
//!
//! The study combines reinforcement learning with "safety check constraints (safety
//! controllers)". [`SafetyShield`] is that controller for [`env_highway::HighwayEnv`]:
//! before each step it judges the action a policy proposes and, when it is unsafe,
//! replaces it. [`ShieldedPolicy`] puts it around any [`rl_core::EnvPolicy`]: a
//! network, a fixed controller or a planner.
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
//! From `cargo run --release -p safety-shield --example shield_eval -- 100 20` (default
//! [`ShieldConfig`]; seeds 0..n; crash rate over episodes, mean ego speed per step
//! averaged over episodes, share of decisions the shield changed):
//!
//! | env | episodes | policy | shield | crash rate | mean speed \[m/s\] | interventions | rollouts/decision |
//! |---|---|---|---|---|---|---|---|
//! | highway-fast-v0 | 100 | random | no | 0.99 | 24.30 | - | - |
//! | highway-fast-v0 | 100 | random | rollout | 0.06 | 23.02 | 18.4% | 1.9 |
//! | highway-fast-v0 | 100 | IDLE | no | 0.95 | 24.26 | - | - |
//! | highway-fast-v0 | 100 | IDLE | rollout | 0.03 | 22.11 | 4.5% | 1.3 |
//! | highway-v0 | 20 | random | no | 1.00 | 24.04 | - | - |
//! | highway-v0 | 20 | random | rollout | 0.00 | 23.23 | 14.1% | 1.7 |
//! | highway-v0 | 20 | IDLE | no | 0.90 | 24.19 | - | - |
//! | highway-v0 | 20 | IDLE | rollout | 0.00 | 21.87 | 2.6% | 1.2 |
//!
//! Unshielded, both policies almost always crash within the episode: the ego starts
//! behind the traffic at 25 m/s and IDLE never brakes for the slower cars ahead
//! (21 to 24 m/s). Shielded, every remaining crash follows a decision where no
//! available action was safe: the first policy step of a rollout is the real step
//! (the simulation is deterministic), so an action judged safe cannot crash during
//! its own step; those are the scenes of the limits above (a danger that appeared
//! beyond the previous horizon, or one no continuation escapes). The shield costs about 1 to 2 m/s
//! of mean speed. The pre-check mode gives the same table: in these dense scenes it
//! settles only a few percent of the assessments (49 of about 4,000 decisions of the
//! shielded random policy on highway-fast-v0), so it saves little.
//!
//! # Cost
//! Median of one [`SafetyShield::decide`] over 40 scenes met by a shielded IDLE
//! driver, from `cargo bench -p safety-shield --bench shield -- --warm-up-time 1
//! --measurement-time 3` on a shared 2-core machine (load about 3.6): highway-v0
//! 0.24 ms for an IDLE proposal and 0.46 ms for FASTER (more often vetoed, so every
//! available action is assessed); highway-fast-v0 0.042 ms and 0.068 ms. The
//! pre-check mode measures the same within noise. An earlier run under heavier load
//! gave about 1.8 times these figures.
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
pub use policy::ShieldedPolicy;
pub use shield::{
    Assessment, CONTINUATIONS, Decision, FALLBACK_ORDER, Margins, SafetyShield, ShieldStats,
    clearly_safe, step_margins,
};
