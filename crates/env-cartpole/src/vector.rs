//! `CartPoleVec`: N independent CartPole-v1 envs stepped together, as Gymnasium's `SyncVectorEnv`.
//!
//! The state is kept as a structure of arrays and every lane goes through the
//! same physics, termination and reward functions as [`CartPole`](crate::CartPole),
//! so each lane's numbers are bit for bit those of a single env fed the same
//! actions. Stepping the lanes in one loop lets the processor overlap their
//! independent dependency chains (the two divisions of a step and the sine
//! and cosine of the new angle), which one env alone cannot do.

use rl_core::{Discrete, Rng, rng_from_seed};

use crate::env::{
    DEFAULT_SEED, draw_state, dynamics, force_of, is_terminated, live_reward, observe, sin_cos,
};
use crate::{CartPoleConfig, Error, KinematicsIntegrator, RESET_HIGH, RESET_LOW, Result};

/// Bytes one env takes in a [`CartPoleVec`]: its state, generator, step count and flag,
/// its reset observation, and its entries of three sets of step results (the
/// [`VecStep`], and what a caller copies them into and keeps of the final ones).
pub const BYTES_PER_ENV: u64 = (6 * size_of::<f64>()
    + size_of::<usize>()
    + size_of::<bool>()
    + size_of::<Rng>()
    + size_of::<[f32; 4]>()
    + 3 * (size_of::<[f32; 4]>() + size_of::<f64>() + 2 * size_of::<bool>()))
    as u64;

/// The results of one [`CartPoleVec::step`], one entry per env, reused from step to step.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VecStep {
    obs: Vec<[f32; 4]>,
    rewards: Vec<f64>,
    terminated: Vec<bool>,
    truncated: Vec<bool>,
}

impl VecStep {
    /// Buffers for `num_envs` envs (a step resizes them anyway if they do not fit).
    pub fn new(num_envs: usize) -> Self {
        VecStep {
            obs: vec![[0.0; 4]; num_envs],
            rewards: vec![0.0; num_envs],
            terminated: vec![false; num_envs],
            truncated: vec![false; num_envs],
        }
    }

    /// The number of envs the buffers hold.
    pub fn len(&self) -> usize {
        self.rewards.len()
    }

    /// No envs at all (a fresh `VecStep::default()`).
    pub fn is_empty(&self) -> bool {
        self.rewards.is_empty()
    }

    /// The observation of each env.
    pub fn obs(&self) -> &[[f32; 4]] {
        &self.obs
    }

    /// The observations as one flat row-major `[f32]` of `4 * len()` values.
    pub fn obs_flat(&self) -> &[f32] {
        self.obs.as_flattened()
    }

    /// The reward of each env (float64, as Gymnasium's vector envs return).
    pub fn rewards(&self) -> &[f64] {
        &self.rewards
    }

    /// Whether each env's episode terminated on this step.
    pub fn terminated(&self) -> &[bool] {
        &self.terminated
    }

    /// Whether each env's episode was truncated (hit the time limit) on this step.
    pub fn truncated(&self) -> &[bool] {
        &self.truncated
    }

    fn fit(&mut self, n: usize) {
        if self.rewards.len() != n {
            *self = VecStep::new(n);
        }
    }
}

/// N independent CartPole-v1 envs with next-step autoreset, as Gymnasium
/// 1.4.0's `SyncVectorEnv` with its default `autoreset_mode=NEXT_STEP`.
///
/// * [`reset(Some(seed))`](CartPoleVec::reset) reseeds env `i` from `seed + i`
///   and resets every env; `reset(None)` resets every env from its own
///   generator. Before the first seeded reset env `i`'s generator is seeded
///   with `i`, as after `reset(Some(0))`.
/// * [`step`](CartPoleVec::step) steps each env with its action. An env whose
///   previous step terminated or truncated is instead reset from its own
///   generator (its action is ignored): its observation is the new starting
///   state, its reward 0 and both flags false.
///
/// Env `i` gives bit for bit what a [`CartPole`](crate::CartPole) with the same
/// configuration gives when reset with `seed + i`, stepped with the same
/// actions and reset (`reset(None)`) after each episode end.
#[derive(Debug, Clone)]
pub struct CartPoleVec {
    config: CartPoleConfig,
    /// `max_episode_steps`, with `usize::MAX` for none.
    limit: usize,
    x: Vec<f64>,
    x_dot: Vec<f64>,
    theta: Vec<f64>,
    theta_dot: Vec<f64>,
    /// `sin theta` and `cos theta` of each env's current angle.
    sin: Vec<f64>,
    cos: Vec<f64>,
    /// Steps since each env's last reset.
    elapsed: Vec<usize>,
    /// The env's last step ended its episode: the next step resets it.
    autoreset: Vec<bool>,
    rngs: Vec<Rng>,
    /// The observations of the last `reset`.
    reset_obs: Vec<[f32; 4]>,
    /// The envs have been reset at least once.
    ready: bool,
}

impl CartPoleVec {
    /// `num_envs` envs with one configuration; call [`CartPoleVec::reset`]
    /// before stepping. Zero envs is an error, and so are more than
    /// [`vec_env::MAX_BYTES`] hold ([`BYTES_PER_ENV`] each), checked before allocating.
    pub fn new(num_envs: usize, config: CartPoleConfig) -> Result<Self> {
        if num_envs == 0 {
            return Err(Error::NoEnvs);
        }
        vec_env::check_memory(num_envs, BYTES_PER_ENV)
            .map_err(|e| Error::TooLarge(e.to_string()))?;
        Ok(CartPoleVec {
            config,
            limit: config.max_episode_steps.unwrap_or(usize::MAX),
            x: vec![0.0; num_envs],
            x_dot: vec![0.0; num_envs],
            theta: vec![0.0; num_envs],
            theta_dot: vec![0.0; num_envs],
            sin: vec![0.0; num_envs],
            cos: vec![1.0; num_envs],
            elapsed: vec![0; num_envs],
            autoreset: vec![false; num_envs],
            rngs: (0..num_envs)
                .map(|i| rng_from_seed(DEFAULT_SEED.wrapping_add(i as u64)))
                .collect(),
            reset_obs: vec![[0.0; 4]; num_envs],
            ready: false,
        })
    }

    /// The number of envs.
    pub fn num_envs(&self) -> usize {
        self.x.len()
    }

    /// The configuration every env was built with.
    pub fn config(&self) -> CartPoleConfig {
        self.config
    }

    /// The action space of one env, `Discrete(2)`.
    pub fn single_action_space(&self) -> Discrete {
        Discrete::new(2)
    }

    /// Env `i`'s float64 state `(x, x_dot, theta, theta_dot)`; `None` before
    /// the first reset or for `i` out of range.
    pub fn state(&self, i: usize) -> Option<[f64; 4]> {
        (self.ready && i < self.num_envs())
            .then(|| [self.x[i], self.x_dot[i], self.theta[i], self.theta_dot[i]])
    }

    /// Steps since env `i`'s last reset (0 for `i` out of range).
    pub fn elapsed_steps(&self, i: usize) -> usize {
        self.elapsed.get(i).copied().unwrap_or(0)
    }

    /// Reset every env: with `Some(seed)` env `i` is reseeded from
    /// `seed + i` (wrapping) first, as Gymnasium's vector envs seed. Returns
    /// the starting observation of each env; no env is pending an autoreset
    /// afterwards.
    pub fn reset(&mut self, seed: Option<u64>) -> &[[f32; 4]] {
        for i in 0..self.num_envs() {
            if let Some(seed) = seed {
                self.rngs[i] = rng_from_seed(seed.wrapping_add(i as u64));
            }
            self.reset_obs[i] = self.reset_lane(i);
            self.autoreset[i] = false;
        }
        self.ready = true;
        &self.reset_obs
    }

    /// Draw env `i`'s starting state from its generator, as `CartPole::reset(None)`.
    #[inline]
    fn reset_lane(&mut self, i: usize) -> [f32; 4] {
        let state = draw_state(&mut self.rngs[i], RESET_LOW, RESET_HIGH);
        self.store(i, state);
        self.elapsed[i] = 0;
        observe(&state)
    }

    #[inline(always)]
    fn store(&mut self, i: usize, state: [f64; 4]) {
        let [x, x_dot, theta, theta_dot] = state;
        self.x[i] = x;
        self.x_dot[i] = x_dot;
        self.theta[i] = theta;
        self.theta_dot[i] = theta_dot;
        (self.sin[i], self.cos[i]) = sin_cos(theta);
    }

    /// Step every env with its action (0 pushes left, 1 right), writing the
    /// results into `out` (resized to the number of envs if it does not fit).
    ///
    /// Errors, checked before any env moves: a step before the first reset,
    /// `actions` of the wrong length, or an action other than 0 or 1.
    pub fn step(&mut self, actions: &[usize], out: &mut VecStep) -> Result<()> {
        let n = self.num_envs();
        if !self.ready {
            return Err(Error::Env(rl_core::Error::NotReset));
        }
        if actions.len() != n {
            return Err(Error::ActionCount {
                expected: n,
                got: actions.len(),
            });
        }
        if let Some(index) = actions.iter().position(|&a| a > 1) {
            return Err(Error::InvalidVecAction {
                index,
                action: actions[index],
                space: self.single_action_space().to_string(),
            });
        }
        out.fit(n);
        // One copy of the loop per integrator, each with its integrator a constant.
        match self.config.kinematics_integrator {
            KinematicsIntegrator::Euler => {
                self.step_lanes(actions, out, KinematicsIntegrator::Euler)
            }
            KinematicsIntegrator::SemiImplicitEuler => {
                self.step_lanes(actions, out, KinematicsIntegrator::SemiImplicitEuler)
            }
        }
        Ok(())
    }

    /// Reset at once every env whose last step ended its episode, writing its
    /// starting observation over its final one in `out` (Gymnasium's
    /// `AutoresetMode.SAME_STEP`: the final observation must be read from `out`
    /// before this call). Rewards and flags in `out` stay those of the step
    /// that ended; the next `step` then steps these envs instead of resetting them.
    /// Returns how many envs were reset. `out` must be the buffers of the last step.
    pub fn reset_finished(&mut self, out: &mut VecStep) -> Result<usize> {
        let n = self.num_envs();
        if out.len() != n {
            return Err(Error::BufferSize {
                expected: n,
                got: out.len(),
            });
        }
        let mut count = 0;
        for i in 0..n {
            if self.autoreset[i] {
                out.obs[i] = self.reset_lane(i);
                self.autoreset[i] = false;
                count += 1;
            }
        }
        Ok(count)
    }

    /// The loop of `step` over the lanes, on validated input.
    #[inline(always)]
    fn step_lanes(
        &mut self,
        actions: &[usize],
        out: &mut VecStep,
        integrator: KinematicsIntegrator,
    ) {
        let sutton_barto = self.config.sutton_barto_reward;
        let n = self.num_envs();
        let actions = &actions[..n];
        let (obs, rewards) = (&mut out.obs[..n], &mut out.rewards[..n]);
        let (terminated, truncated) = (&mut out.terminated[..n], &mut out.truncated[..n]);
        for i in 0..n {
            if self.autoreset[i] {
                obs[i] = self.reset_lane(i);
                rewards[i] = 0.0;
                terminated[i] = false;
                truncated[i] = false;
                self.autoreset[i] = false;
                continue;
            }
            let state = [self.x[i], self.x_dot[i], self.theta[i], self.theta_dot[i]];
            let state = dynamics(
                state,
                (self.sin[i], self.cos[i]),
                force_of(actions[i]),
                integrator,
            );
            self.store(i, state);
            let done = is_terminated(&state);
            let elapsed = self.elapsed[i] + 1;
            self.elapsed[i] = elapsed;
            let cut = elapsed >= self.limit;
            obs[i] = observe(&state);
            rewards[i] = live_reward(sutton_barto, done);
            terminated[i] = done;
            truncated[i] = cut;
            self.autoreset[i] = done | cut;
        }
    }
}
