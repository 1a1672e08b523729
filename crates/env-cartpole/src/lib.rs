//! CartPole-v1 exactly as Gymnasium 1.4.0 has it, allocation-free and fast.
//!
//! This crate follows `gymnasium/envs/classic_control/cartpole.py` of
//! Gymnasium 1.4.0 number for number: float64 dynamics with the reference's
//! operation order, float32 observations, and the 500-step truncation of
//! `gym.make("CartPole-v1")` built in.
//!
//! ## Description
//!
//! A pole is hinged on a cart that moves without friction along a track
//! (Barto, Sutton and Anderson, "Neuronlike Adaptive Elements That Can Solve
//! Difficult Learning Control Problems", 1983). The pole starts nearly
//! upright; the agent keeps it up by pushing the cart left or right.
//!
//! ## Action Space
//!
//! `Discrete(2)`: 0 pushes the cart left, 1 right, with [`FORCE_MAG`] = 10 N
//! for [`TAU`] = 0.02 s. Any other action is an
//! [`rl_core::Error::InvalidAction`]; a step before the first reset is
//! [`rl_core::Error::NotReset`].
//!
//! ## Observation Space
//!
//! `[f32; 4]`: cart position, cart velocity, pole angle, pole angular
//! velocity, the float64 state rounded to float32. The box is `x` in
//! ±4.8, `theta` in ±0.41887903 (24 degrees, twice the termination angle so
//! that a failing observation still lies inside), velocities unbounded
//! (±inf, as Gymnasium 1.4.0 has it).
//!
//! ## Rewards
//!
//! +1 for every step, the terminating one included. A step after
//! termination without reset gets 0 (Gymnasium also warns; this crate does
//! not print). With `sutton_barto_reward` the reward is 0 per step and -1 on
//! the terminating step and every step after it.
//!
//! ## Starting State
//!
//! Each state component uniform in `[-0.05, 0.05)`, drawn from the env's own
//! seeded [`rl_core::Rng`] ([`CartPole::reset_with_bounds`] takes other
//! bounds, as Gymnasium's `options`). Gymnasium's numpy stream cannot be
//! reproduced; the golden traces carry their initial states.
//!
//! ## Episode End
//!
//! Terminated when the pole leans more than 12 degrees
//! ([`THETA_THRESHOLD_RADIANS`]) or the cart is more than 2.4 from the centre
//! ([`X_THRESHOLD`]); truncated after 500 steps ([`CartPoleConfig::max_episode_steps`]).
//!
//! ## Arguments
//!
//! [`CartPoleConfig`]: `sutton_barto_reward` (default `false`),
//! `max_episode_steps` (default `Some(500)`, `None` for no limit) and
//! `kinematics_integrator` (Euler, or Gymnasium's semi-implicit Euler).
//!
//! ## Vector env
//!
//! [`CartPoleVec`] steps N envs together with Gymnasium 1.4.0's
//! `SyncVectorEnv` semantics (env `i` seeded from `seed + i`, next-step
//! autoreset), each env bit for bit a [`CartPole`], several times faster per
//! env-step than one env alone.
//!
//! ## Version History
//!
//! * v1: `max_episode_steps` 500; `sutton_barto_reward` added in Gymnasium 1.0.0a2.
//! * v0: initial version, 200 steps.
//!
//! ```
//! use env_cartpole::CartPole;
//! use rl_core::Env;
//!
//! let mut env = CartPole::default();
//! let obs = env.reset(Some(0));
//! assert!(obs.iter().all(|v| v.abs() <= 0.05));
//! let step = env.step(1).unwrap();
//! assert_eq!(step.reward, 1.0);
//! ```

mod env;
mod error;
pub mod golden;
mod vector;

pub use env::{
    CartPole, CartPoleConfig, FORCE_MAG, GRAVITY, KinematicsIntegrator, LENGTH, MASS_CART,
    MASS_POLE, MAX_EPISODE_STEPS, POLEMASS_LENGTH, RESET_HIGH, RESET_LOW, TAU,
    THETA_THRESHOLD_RADIANS, TOTAL_MASS, X_THRESHOLD, observation_space,
};
pub use error::{Error, Result};
pub use vector::{BYTES_PER_ENV, CartPoleVec, VecStep};
