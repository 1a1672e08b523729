//! A planner for the highway environment and highway-env's other scenarios: a budgeted
//! tree search over action sequences on copies of [`env_highway::HighwayEnv`] or of a
//! scenario env (any [`Plannable`]), the reference of what exact prediction of the
//! simulator allows a driver to score.
//!
//! # What it knows
//! Once a scene is drawn its dynamics are deterministic, so a copy of the env
//! predicts the future exactly, and the planner searches on copies. It therefore
//! knows far more than the observation shows (five rows of position and speed, the
//! far ones clipped, nothing more than 10 m behind):
//! - every vehicle of the scene, not the five nearest;
//! - the other drivers' parameters: the IDM exponent `delta` drawn for each vehicle
//!   at its creation (uniform in [`env_highway::behavior::DELTA_RANGE`]), with which it
//!   brakes and accelerates, and the IDM and MOBIL constants shared by all of them
//!   (desired gap and time headway, politeness, the braking MOBIL may impose);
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
//! sequences share their prefixes. Values are discounted sums of the rewards along a
//! sequence; a crash ends the episode and so loses every later reward (and
//! [`PlannerConfig::crash_penalty`] more, 0 in the presets), and nothing is valued
//! beyond the episode's time limit (read from the env's `time` and `duration`,
//! [`steps_left`]).
//!
//! The default, [`PlannerConfig::with_budget`], is optimistic planning (OPD,
//! [`Expansion::Optimistic`], the search of rl-agents' `DeterministicPlannerAgent`):
//! while the budget allows, it expands the leaf whose upper bound, its sum plus the
//! largest reward (1) at every later step to the episode's end, is highest (older
//! leaves first on ties). An expanded node's value is the best of its children's; a
//! leaf's is its estimate, its sum plus its last reward held to the end. The decision
//! is the root action of the best value; ties go to the first available action in the
//! env's order. Highway rewards lie close to 1, so the bound of a fast, safe sequence
//! hardly falls: the tree dives along it (13 levels on average at 100 env steps) and
//! widens where rewards drop or a crash ends a sequence.
//!
//! The alternative, [`PlannerConfig::checked_best_first`], expands the leaf of the
//! highest estimate instead and checks every new node by holding SLOWER (then IDLE,
//! when SLOWER crashes) for [`PlannerConfig::check_steps`] more steps; a node whose
//! checks both crash is valued by what they collect until the crash.
//!
//! Every env step of a copy counts against [`PlannerConfig::budget`], and the budget is
//! never exceeded: an expansion starts only when its children and their checks fit
//! (the root's children are always created, at most 5 steps). The search draws no
//! random numbers, so the same scene gives the same action.
//!
//! # Measured
//! highway-v0 defaults, 300 episodes from reset seeds 0 to 299 per row, from
//! `cargo run --release -p highway-planner --example planner_eval` on a shared 2-core
//! machine (other work running, so the times are high and vary by up to twice):
//!
//! | settings | budget | return | crash rate | speed \[m/s\] | env steps/decision | ms/decision |
//! |---|---|---|---|---|---|---|
//! | `with_budget` (OPD) | 25 | 38.84 | 0.030 | 29.77 | 22.9 | 4.4 |
//! | `with_budget` (OPD) | 50 | 39.40 | 0.000 | 29.84 | 46.6 | 9.0 |
//! | `with_budget` (OPD) | 100 | 39.45 | 0.000 | 29.87 | 92.9 | 14.5 |
//! | `with_budget` (OPD) | 200 | 39.50 | 0.000 | 29.91 | 184.3 | 33.8 |
//! | `checked_best_first` | 100 | 38.85 | 0.000 | 29.43 | 77.1 | 14.7 |
//! | `checked_best_first` | 200 | 39.10 | 0.000 | 29.70 | 168.1 | 29.1 |
//! | always SLOWER | - | 27.8 | 0.010 | 20.0 | - | - |
//!
//! An env step of highway-v0 costs about 80 us on an idle core, so 100 env steps is
//! about 8 ms and 200 about 16 ms per decision. The checks cost budget (up to
//! `check_steps` steps per node) that OPD spends on a deeper tree instead. An earlier
//! version valued every node of a subtree by its own estimate, also after its
//! children were known, so a node whose children all crash kept a safe-looking value:
//! OPD then crashed in 93% of episodes and the checked search in 1 to 6% (checks of 3
//! steps: 3.7% to 6.3% from 200 down to 25 env steps; of 8 steps: 1.0% to 2.3%); a
//! crash penalty (5 or 20) changed nothing, since those crashes were not chosen but
//! unseen. Backing values up from the children fixed both.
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
pub use planner::{Plan, Plannable, Planner, PlannerStats, UNLIMITED_STEPS, steps_left};
