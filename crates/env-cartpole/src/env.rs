//! The CartPole environment: constants, configuration, dynamics, `reset` and `step`.

use std::f64::consts::PI;
use std::fmt;
use std::str::FromStr;

use rand::RngExt;
use rl_core::{BoxSpace, Discrete, Env, Rng, Step, rng_from_seed};

use crate::{Error, Result};

// Physical constants of gymnasium/envs/classic_control/cartpole.py (Gymnasium 1.4.0).
/// Gravitational acceleration (m/s^2).
pub const GRAVITY: f64 = 9.8;
/// Mass of the cart (kg).
pub const MASS_CART: f64 = 1.0;
/// Mass of the pole (kg).
pub const MASS_POLE: f64 = 0.1;
/// Cart plus pole (kg).
pub const TOTAL_MASS: f64 = MASS_POLE + MASS_CART;
/// Half the pole's length (m) (Gymnasium calls it `length`).
pub const LENGTH: f64 = 0.5;
/// Pole mass times half-length (kg m).
pub const POLEMASS_LENGTH: f64 = MASS_POLE * LENGTH;
/// Magnitude of the push on the cart (N).
pub const FORCE_MAG: f64 = 10.0;
/// Time between state updates (s).
pub const TAU: f64 = 0.02;
/// The episode terminates when the pole leans further than this (rad) (12 degrees).
pub const THETA_THRESHOLD_RADIANS: f64 = 12.0 * 2.0 * PI / 360.0;
/// The episode terminates when the cart is further than this from the centre (m).
pub const X_THRESHOLD: f64 = 2.4;
/// CartPole-v1's time limit (steps).
pub const MAX_EPISODE_STEPS: usize = 500;
/// Bounds of the uniform draw of every state component at reset.
pub const RESET_LOW: f64 = -0.05;
/// See [`RESET_LOW`].
pub const RESET_HIGH: f64 = 0.05;

/// Seed of the generator a fresh env holds until its first seeded reset.
pub(crate) const DEFAULT_SEED: u64 = 0;

/// How a step integrates the accelerations (Gymnasium's `kinematics_integrator`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum KinematicsIntegrator {
    /// Explicit Euler: positions advance with the old velocities (`"euler"`, the default).
    #[default]
    Euler,
    /// Semi-implicit Euler: velocities first, positions with the new velocities
    /// (`"semi-implicit euler"`; Gymnasium takes any other name this way).
    SemiImplicitEuler,
}

impl KinematicsIntegrator {
    /// The name Gymnasium uses.
    pub fn as_str(self) -> &'static str {
        match self {
            KinematicsIntegrator::Euler => "euler",
            KinematicsIntegrator::SemiImplicitEuler => "semi-implicit euler",
        }
    }
}

impl fmt::Display for KinematicsIntegrator {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for KinematicsIntegrator {
    type Err = Error;

    /// `"euler"`, or `"semi-implicit euler"` (also spelt `semi_implicit_euler`).
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "euler" => Ok(KinematicsIntegrator::Euler),
            "semi-implicit euler" | "semi_implicit_euler" | "semi-implicit-euler" => {
                Ok(KinematicsIntegrator::SemiImplicitEuler)
            }
            other => Err(Error::UnknownIntegrator(other.to_string())),
        }
    }
}

/// The options of `gym.make("CartPole-v1", ...)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CartPoleConfig {
    /// Reward 0 per step and -1 on (and after) termination, as Sutton and
    /// Barto's original, instead of +1 per step. Default `false`.
    pub sutton_barto_reward: bool,
    /// Truncate after this many steps (`truncated = true`); `None` never
    /// truncates. Default `Some(500)`, CartPole-v1's `max_episode_steps`.
    pub max_episode_steps: Option<usize>,
    /// How the step integrates. Default Euler.
    pub kinematics_integrator: KinematicsIntegrator,
}

impl Default for CartPoleConfig {
    fn default() -> Self {
        CartPoleConfig {
            sutton_barto_reward: false,
            max_episode_steps: Some(MAX_EPISODE_STEPS),
            kinematics_integrator: KinematicsIntegrator::Euler,
        }
    }
}

/// CartPole-v1 as Gymnasium 1.4.0 has it, with the 500-step limit built in.
///
/// The state is float64 `(x, x_dot, theta, theta_dot)`; the observation is
/// that state rounded to float32. See the crate docs.
#[derive(Debug, Clone)]
pub struct CartPole {
    config: CartPoleConfig,
    state: [f64; 4],
    /// `(sin, cos)` of `state[2]`, kept with the state: each step computes
    /// the pair of the angle it reaches, for the next step to use.
    trig: (f64, f64),
    /// A state exists (after a reset or `set_state`).
    ready: bool,
    /// Steps taken since the episode first terminated (Gymnasium's
    /// `steps_beyond_terminated`), `None` before it does.
    steps_beyond_terminated: Option<usize>,
    /// Steps since the last reset.
    elapsed: usize,
    /// `max_episode_steps`, with `usize::MAX` for none.
    limit: usize,
    rng: Rng,
    observation_space: BoxSpace<[f32; 4]>,
    action_space: Discrete,
}

impl Default for CartPole {
    fn default() -> Self {
        CartPole::new(CartPoleConfig::default())
    }
}

/// Gymnasium's observation bounds: `x` within twice its threshold, `theta`
/// within twice its threshold (so a failing observation still lies inside),
/// velocities unbounded (`np.inf` in Gymnasium 1.4.0), all as float32.
pub fn observation_space() -> BoxSpace<[f32; 4]> {
    let high = [
        (X_THRESHOLD * 2.0) as f32,
        f32::INFINITY,
        (THETA_THRESHOLD_RADIANS * 2.0) as f32,
        f32::INFINITY,
    ];
    BoxSpace::new(high.map(|h| -h).to_vec(), high.to_vec(), vec![4])
}

/// Gymnasium's termination test on a state: the cart beyond [`X_THRESHOLD`]
/// or the pole beyond [`THETA_THRESHOLD_RADIANS`].
#[inline(always)]
pub(crate) fn is_terminated(state: &[f64; 4]) -> bool {
    let [x, _, theta, _] = *state;
    // |v| > t is exactly v < -t or v > t, NaN included (false), without branches.
    (x.abs() > X_THRESHOLD) | (theta.abs() > THETA_THRESHOLD_RADIANS)
}

/// The push (N) of an action known to be 0 or 1.
#[inline(always)]
pub(crate) fn force_of(action: usize) -> f64 {
    if action == 1 { FORCE_MAG } else { -FORCE_MAG }
}

/// The reward of a step taken before the episode has terminated (the
/// terminating step included): +1, or with the Sutton-Barto reward 0, and -1
/// on the terminating step.
#[inline(always)]
pub(crate) fn live_reward(sutton_barto: bool, terminated: bool) -> f64 {
    match (sutton_barto, terminated) {
        (false, _) => 1.0,
        (true, false) => 0.0,
        (true, true) => -1.0,
    }
}

/// A starting state: each component `low + (high - low) * u` with `u` a
/// uniform `[0, 1)` float64 from `rng`, in state order.
#[inline]
pub(crate) fn draw_state(rng: &mut Rng, low: f64, high: f64) -> [f64; 4] {
    let span = high - low;
    let mut state = [0.0; 4];
    for v in &mut state {
        *v = low + span * rng.random::<f64>();
    }
    state
}

#[cold]
#[inline(never)]
pub(crate) fn step_error(ready: bool, action: usize) -> rl_core::Error {
    if action > 1 {
        rl_core::Error::InvalidAction {
            action: action.to_string(),
            space: Discrete::new(2).to_string(),
        }
    } else {
        debug_assert!(!ready);
        rl_core::Error::NotReset
    }
}

/// The float32 observation of a float64 state (round to nearest, as numpy's cast).
#[inline]
pub(crate) fn observe(state: &[f64; 4]) -> [f32; 4] {
    state.map(|v| v as f32)
}

/// `(sin theta, cos theta)`, bit for bit what Gymnasium's `math.sin` and
/// `math.cos` return (the C library's `sin` and `cos`).
///
/// On glibc the pair comes from one `sincos` call, which shares the argument
/// reduction and saves a call, and with it the spills of every live float
/// around a second call (a step is about 5% faster). glibc's `sincos` runs the
/// same kernels as its `sin` and `cos`, so the values are identical; the tests
/// check this bit for bit over millions of arguments and replay the golden
/// traces through it. Elsewhere the two functions are called separately.
#[inline(always)]
pub(crate) fn sin_cos(theta: f64) -> (f64, f64) {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        glibc::sincos(theta)
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    {
        (theta.sin(), theta.cos())
    }
}

/// The one foreign call of the crate.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
mod glibc {
    unsafe extern "C" {
        /// `void sincos(double x, double *sin, double *cos)` from libm (GNU extension).
        #[link_name = "sincos"]
        fn c_sincos(x: f64, sin: *mut f64, cos: *mut f64);
    }

    /// `(sin x, cos x)` from glibc's `sincos`.
    #[inline(always)]
    pub(super) fn sincos(x: f64) -> (f64, f64) {
        let (mut sin, mut cos) = (0.0, 0.0);
        // SAFETY: `sincos` reads `x` and writes one f64 through each pointer;
        // both point to live, aligned, writable locals that outlive the call.
        // Its only other effect is errno (EDOM for an infinite x), as the
        // separate `sin` and `cos` calls it replaces have.
        unsafe { c_sincos(x, &mut sin, &mut cos) };
        (sin, cos)
    }
}

/// One step of the dynamics from `state` under `force` (N), given
/// `(sin, cos)` of the state's angle; returns the new state (Florian,
/// "Correct equations for the dynamics of the cart-pole system", 2007, as
/// Gymnasium writes them; the operation order is kept so that the float64
/// results agree bit for bit).
#[inline(always)]
pub(crate) fn dynamics(
    state: [f64; 4],
    (sintheta, costheta): (f64, f64),
    force: f64,
    integrator: KinematicsIntegrator,
) -> [f64; 4] {
    let [x, x_dot, theta, theta_dot] = state;
    let accelerations = || {
        let temp = (force + POLEMASS_LENGTH * (theta_dot * theta_dot) * sintheta) / TOTAL_MASS;
        let thetaacc = (GRAVITY * sintheta - costheta * temp)
            / (LENGTH * (4.0 / 3.0 - MASS_POLE * (costheta * costheta) / TOTAL_MASS));
        let xacc = temp - POLEMASS_LENGTH * thetaacc * costheta / TOTAL_MASS;
        (xacc, thetaacc)
    };
    match integrator {
        KinematicsIntegrator::Euler => {
            let theta = theta + TAU * theta_dot;
            let (xacc, thetaacc) = accelerations();
            [
                x + TAU * x_dot,
                x_dot + TAU * xacc,
                theta,
                theta_dot + TAU * thetaacc,
            ]
        }
        KinematicsIntegrator::SemiImplicitEuler => {
            let (xacc, thetaacc) = accelerations();
            let x_dot = x_dot + TAU * xacc;
            let theta_dot = theta_dot + TAU * thetaacc;
            let theta = theta + TAU * theta_dot;
            [x + TAU * x_dot, x_dot, theta, theta_dot]
        }
    }
}

impl CartPole {
    /// A new env; call [`Env::reset`] (or [`CartPole::set_state`]) before stepping.
    pub fn new(config: CartPoleConfig) -> Self {
        CartPole {
            config,
            state: [0.0; 4],
            trig: (0.0, 1.0),
            ready: false,
            steps_beyond_terminated: None,
            elapsed: 0,
            limit: config.max_episode_steps.unwrap_or(usize::MAX),
            rng: rng_from_seed(DEFAULT_SEED),
            observation_space: observation_space(),
            action_space: Discrete::new(2),
        }
    }

    /// The configuration the env was built with.
    pub fn config(&self) -> CartPoleConfig {
        self.config
    }

    /// The float64 state `(x, x_dot, theta, theta_dot)`; `None` before the first reset.
    pub fn state(&self) -> Option<[f64; 4]> {
        self.ready.then_some(self.state)
    }

    /// Overwrite the float64 state, as `env.unwrapped.state = ...` in Gymnasium.
    ///
    /// The step count and the termination bookkeeping of the episode are left
    /// as they are: call [`Env::reset`] first to start a fresh episode from
    /// the given state.
    pub fn set_state(&mut self, state: [f64; 4]) {
        self.state = state;
        self.trig = sin_cos(state[2]);
        self.ready = true;
    }

    /// The current observation (the state as float32); `None` before the first reset.
    pub fn observation(&self) -> Option<[f32; 4]> {
        self.ready.then(|| observe(&self.state))
    }

    /// Steps taken since the last reset.
    pub fn elapsed_steps(&self) -> usize {
        self.elapsed
    }

    /// Reset with every state component drawn uniformly from `[low, high)`,
    /// as Gymnasium's `reset(options={"low": ..., "high": ...})`.
    pub fn reset_with_bounds(
        &mut self,
        seed: Option<u64>,
        low: f64,
        high: f64,
    ) -> Result<[f32; 4]> {
        if !(low.is_finite() && high.is_finite() && low <= high) {
            return Err(Error::InvalidBounds { low, high });
        }
        Ok(self.reset_unchecked(seed, low, high))
    }

    /// `reset_with_bounds` for bounds known to be valid.
    fn reset_unchecked(&mut self, seed: Option<u64>, low: f64, high: f64) -> [f32; 4] {
        if let Some(seed) = seed {
            self.rng = rng_from_seed(seed);
        }
        self.state = draw_state(&mut self.rng, low, high);
        self.trig = sin_cos(self.state[2]);
        self.ready = true;
        self.steps_beyond_terminated = None;
        self.elapsed = 0;
        observe(&self.state)
    }

    /// The reward of a step, keeping Gymnasium's bookkeeping of steps taken
    /// after termination (+1, or 0 once past the terminating step; with the
    /// Sutton-Barto reward 0, and -1 from the terminating step on).
    #[inline]
    fn reward(&mut self, terminated: bool) -> f64 {
        let sutton_barto = self.config.sutton_barto_reward;
        if !terminated {
            return live_reward(sutton_barto, false);
        }
        match &mut self.steps_beyond_terminated {
            None => {
                self.steps_beyond_terminated = Some(0);
                live_reward(sutton_barto, true)
            }
            Some(beyond) => {
                // Gymnasium warns here that the episode is over; the numbers are what matter.
                *beyond += 1;
                if sutton_barto { -1.0 } else { 0.0 }
            }
        }
    }
}

impl Env for CartPole {
    type Obs = [f32; 4];
    type Action = usize;
    type ObsSpace = BoxSpace<[f32; 4]>;
    type ActSpace = Discrete;

    fn observation_space(&self) -> &BoxSpace<[f32; 4]> {
        &self.observation_space
    }

    fn action_space(&self) -> &Discrete {
        &self.action_space
    }

    fn reset(&mut self, seed: Option<u64>) -> [f32; 4] {
        self.reset_unchecked(seed, RESET_LOW, RESET_HIGH)
    }

    /// Push left (0) or right (1) for one step of 0.02 s.
    #[inline]
    fn step(&mut self, action: usize) -> rl_core::Result<Step<[f32; 4]>> {
        if action > 1 || !self.ready {
            return Err(step_error(self.ready, action));
        }
        self.state = dynamics(
            self.state,
            self.trig,
            force_of(action),
            self.config.kinematics_integrator,
        );
        // The pair for the next step, once the new state is stored.
        self.trig = sin_cos(self.state[2]);
        let terminated = is_terminated(&self.state);
        let reward = self.reward(terminated);
        self.elapsed += 1;
        Ok(Step {
            obs: observe(&self.state),
            reward,
            terminated,
            truncated: self.elapsed >= self.limit,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `sin_cos` is bit for bit the separate `sin` and `cos` (what Gymnasium
    /// calls), on angles a CartPole meets and far beyond: random uniforms at
    /// several scales, the special values, and a fine sweep around zero.
    #[test]
    fn sin_cos_is_bitwise_the_separate_calls() {
        // Kept apart by an opaque copy so that the compiler cannot fuse them.
        let separate = |x: f64| (x.sin(), std::hint::black_box(x).cos());
        let same = |x: f64| {
            let (s, c) = sin_cos(x);
            let (es, ec) = separate(x);
            assert_eq!(
                (s.to_bits(), c.to_bits()),
                (es.to_bits(), ec.to_bits()),
                "sin_cos({x:e}) = ({s:e}, {c:e}), expected ({es:e}, {ec:e})"
            );
        };
        let mut rng = rng_from_seed(2026);
        for scale in [1e-9, 1e-3, 0.05, 0.25, 1.0, 4.0, 100.0, 1e6] {
            for _ in 0..1_000_000 {
                let u: f64 = rng.random();
                same(scale * (2.0 * u - 1.0));
            }
        }
        for i in -500_000..=500_000 {
            same(f64::from(i) * 1e-6);
        }
        for x in [
            0.0,
            -0.0,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            THETA_THRESHOLD_RADIANS,
            -THETA_THRESHOLD_RADIANS,
            PI,
            f64::MAX,
            f64::MIN,
        ] {
            same(x);
        }
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let (s, c) = sin_cos(x);
            assert!(s.is_nan() && c.is_nan(), "{x}");
        }
    }
}
