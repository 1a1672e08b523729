//! A faithful, fast Rust port of highway-env 1.12.1's highway-v0 and highway-fast-v0.
//!
//! # Description
//! The ego vehicle drives on a straight multi-lane highway among traffic driven
//! by the Intelligent Driver Model (longitudinal) and MOBIL (lane changes). It is
//! rewarded for driving fast, on the rightmost lanes, and without collisions.
//! highway-env's other scenarios stand on [`lanes`] (every lane kind they build) and
//! [`network`] (its road network of named nodes), replayed against the reference by
//! [`network_golden`]; [`world`] is the road with its vehicles and [`objects`] on such a
//! network, and [`scenarios`] has their roads and envs (merge, merge-generic, roundabout,
//! roundabout-generic, exit, two-way and u-turn, in [`scenarios::env::ScenarioEnv`], and
//! by id in [`scenarios::any::AnyScenarioEnv`]). [`geometry`]'s traits let one vehicle
//! model drive both kinds of road.
//!
//! The code follows the reference's split, each module built on those before it:
//! [`road`] (lanes, network), [`vehicle`] (kinematics and controllers), [`behavior`]
//! (IDM, MOBIL), [`traffic`] (the road with its vehicles: one simulation frame,
//! neighbour search, the behaviour applied, collisions) and [`mod@env`] (scene creation,
//! observation, action, reward, episode ends).
//!
//! # Action Space
//! `Discrete(5)`, `DiscreteMetaAction`: 0 LANE_LEFT, 1 IDLE, 2 LANE_RIGHT, 3 FASTER,
//! 4 SLOWER. A lane change off the road keeps the lane; FASTER and SLOWER move
//! from the index of the current speed among `target_speeds` (20, 25, 30 m/s)
//! and saturate. [`HighwayEnv::get_available_actions`] lists the useful ones.
//!
//! # Observation Space
//! Kinematics (default): `vehicles_count` (5) rows of `[presence, x, y, vx, vy]`,
//! flat row-major `Vec<f32>`; the ego row is absolute, the others relative to
//! the ego, sorted by distance; vehicles more than 10 m behind are not seen;
//! x, y, vx, vy are mapped from +-200 m, +-4 lanes_count m, +-80 m/s to [-1, 1]
//! and clipped. OccupancyGrid: presence/vx/vy/on_road layers on an 11 x 11 grid
//! of 5 m cells around the ego. TimeToCollision: `3 x 3 x (horizon x policy_frequency)`,
//! for the ego's target speed and those either side, its lane and those either side, the
//! time cells in which it would meet a vehicle (1, or 0.5 half a car length off).
//!
//! # Rewards
//! `collision_reward * crashed + right_lane_reward * lane / (lanes - 1) +
//! high_speed_reward * clip(lmap(v cos(heading), reward_speed_range, [0, 1]))`,
//! mapped from `[collision_reward, high_speed_reward + right_lane_reward]` to
//! [0, 1] when `normalize_reward`, times on_road.
//!
//! # Starting State
//! The ego at 25 m/s on a random (or `initial_lane_id`) lane, then
//! `vehicles_count` IDM vehicles placed one after the other at gaps
//! `spacing * (12 + v) * exp(-5/40 lanes) * U(0.9, 1.1)`, speeds U(21, 24) m/s,
//! IDM exponents U(3.5, 4.5). Drawn from the env's ChaCha8 generator: the same
//! distribution as the reference, not the same numbers.
//!
//! # Episode End
//! Terminated when the ego crashes (or leaves the road with `offroad_terminal`);
//! truncated when the time reaches `duration` seconds.
//!
//! # Arguments
//! [`HighwayConfig`], readable from a highway-env config dict in JSON
//! ([`HighwayConfig::from_json`]); presets [`HighwayConfig::highway_v0`] and
//! [`HighwayConfig::highway_fast_v0`].
//!
//! # Version History
//! - v0 (highway-env 1.12.1): the version ported here.
//!
//! # Fidelity
//! Given a scene, the simulation reproduces the reference: [`golden::replay`]
//! rebuilds a recorded scene ([`scene::vehicles_from_json`]), replays its actions
//! and compares every observation, reward, flag and vehicle state (1e-6).
//! Differences from the reference, all outside the dynamics:
//! - scenes come from ChaCha8, not numpy: same distribution, other numbers;
//! - `info.action` is `None` after a reset (the reference samples an action);
//! - only one controlled vehicle, only IDM traffic, no manual control;
//! - a Kinematics `vehicles_count` of 1 observes only the ego (the reference's
//!   slicing would then return every close vehicle).
//!
//! # Limits
//! A configuration is checked against budgets of memory and work before anything is
//! allocated ([`config::limits`]): observation values, vehicles, lanes, episode steps,
//! frames and collision tests per step, grid work, screen pixels. What would exceed
//! one is refused with the size it would need and the limit; a legal configuration
//! needs under 1 GiB and does at most about a second of work per `step`. The presets
//! use a tiny fraction of each, and 100,000 vehicles or hundreds of lanes stay legal.
//!
//! # Speed
//! Vehicles keep the reference's road order (it decides tie-breaks and which
//! collision pair is tested first) while [`traffic::Road`] keeps them indexed by
//! longitudinal position, per lane: neighbour search and collision tests look
//! only at nearby vehicles, so scene creation and a step grow linearly with the number
//! of vehicles (docs/benchmarks.md). [`HighwayEnv`] is `Clone`, and
//! [`HighwayEnv::simulate_action`] looks ahead on a copy (for a safety shield).
//! It is a `vec_env::BatchEnv`, so `vec_env::VecEnv` steps N of them together, on a
//! thread pool when the batch is large enough ([`NANOS_PER_VEHICLE_FRAME`]).
//!
//! # Pictures
//! [`render::render`] draws the reference's `rgb_array` frame pixel for pixel (pygame's
//! drawing as [`canvas`] performs it, checked on recorded frames by `tests/frames.rs`);
//! with the default `render` feature, frames are written as PNG and
//! [`render::GifRecorder`] writes an episode as a GIF.
//!
//! ```
//! use env_highway::{HighwayConfig, HighwayEnv};
//! use rl_core::{Env, Space};
//! let mut env = HighwayEnv::new(HighwayConfig::highway_fast_v0()).unwrap();
//! let obs = env.reset(Some(3));
//! assert_eq!(obs.len(), 25);
//! let step = env.step(1).unwrap();
//! assert!(env.observation_space().contains(&step.obs));
//! ```

mod batch;
pub mod behavior;
pub mod canvas;
pub mod collision;
pub mod config;
pub mod draws;
pub mod env;
mod error;
pub mod geometry;
pub mod golden;
pub mod lanes;
mod measure;
pub mod network;
pub mod network_golden;
pub mod objects;
pub mod observation;
pub mod regulation;
pub mod render;
pub mod road;
pub mod scenarios;
pub mod scene;
pub mod traffic;
pub mod vehicle;
pub mod world;

pub use batch::NANOS_PER_VEHICLE_FRAME;
pub use config::{
    ActionConfig, Feature, HighwayConfig, KinematicsConfig, ObservationConfig, OccupancyGridConfig,
};
pub use env::{HighwayEnv, Info, RewardComponents, Rollout};
pub use error::{Error, Result};
pub use measure::{CrashAndSpeed, Driving};
pub use road::{LaneIndex, RoadNetwork};
pub use traffic::Road;
pub use vehicle::{MetaAction, Vehicle, VehicleKind};
