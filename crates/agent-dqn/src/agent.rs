//! The DQN agent: epsilon-greedy acting, experience replay, a target network and the update schedule.

use crate::network::{Activations, BackwardScratch, NetworkShape, QNetwork, argmax};
use crate::{Adam, ClipScope, DqnConfig, Error, Exploration, Loss, Result};
use rand::RngExt;
use replay_buffer::{Batch, PrioritizedReplayBuffer, ReplayBuffer, Transition};
use rl_core::Rng;

/// What one gradient step measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UpdateStats {
    /// The (importance-weighted) mean loss of the batch.
    pub loss: f32,
    /// Mean of `Q(s, a)` over the batch, before the step.
    pub mean_q: f32,
    /// Mean of `|Q(s, a) - y|` over the batch.
    pub mean_abs_td: f32,
    /// Global norm of the gradient before clipping.
    pub grad_norm: f32,
    /// Epsilon after the step.
    pub epsilon: f64,
    /// Gradient steps taken so far, this one included.
    pub updates: u64,
}

/// The replay memory, uniform or prioritized.
#[derive(Debug, Clone)]
pub enum Replay {
    /// Uniform sampling.
    Uniform(ReplayBuffer),
    /// Proportional prioritized sampling.
    Prioritized(PrioritizedReplayBuffer),
}

impl Replay {
    /// Number of transitions held.
    pub fn len(&self) -> usize {
        match self {
            Replay::Uniform(b) => b.len(),
            Replay::Prioritized(b) => b.len(),
        }
    }

    /// Whether no transition is held.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Buffers an update reuses, so that it allocates nothing.
#[derive(Debug, Clone, Default)]
struct Workspace {
    batch: Batch,
    /// `[obs; next_obs]` stacked, for the online pass of Double DQN.
    stacked: Vec<f32>,
    online: Activations,
    target: Activations,
    targets: Vec<f32>,
    td: Vec<f32>,
    dq: Vec<f32>,
    grads: Vec<f32>,
    scratch: BackwardScratch,
}

/// A DQN agent (Mnih et al. 2015, Algorithm 1) with the Double DQN, dueling
/// and prioritized-replay options of Stable-Baselines.
///
/// Drive it with [`Dqn::act`] and [`Dqn::observe`]: `observe` stores the
/// transition and runs the training schedule (learning starts, train
/// frequency, gradient steps, target updates, epsilon).
#[derive(Debug, Clone)]
pub struct Dqn {
    pub(crate) config: DqnConfig,
    pub(crate) online: QNetwork,
    pub(crate) target: QNetwork,
    pub(crate) optimizer: Adam,
    pub(crate) replay: Replay,
    pub(crate) epsilon: f64,
    pub(crate) steps: u64,
    pub(crate) updates: u64,
    pub(crate) target_updates: u64,
    work: Workspace,
}

/// The targets `y = r + gamma (1 - done) Q_target(s', a*)` of a batch.
///
/// `a*` is the argmax of `target_next_q` (DQN) or, given `online_next_q`,
/// of the online network's values (Double DQN: the online network picks, the
/// target network evaluates). Q arrays are `[rows, n_actions]`.
pub fn q_targets(
    target_next_q: &[f32],
    online_next_q: Option<&[f32]>,
    rewards: &[f32],
    dones: &[f32],
    gamma: f32,
    n_actions: usize,
    out: &mut Vec<f32>,
) {
    out.clear();
    for (r, (&reward, &done)) in rewards.iter().zip(dones).enumerate() {
        let row = &target_next_q[r * n_actions..(r + 1) * n_actions];
        let next = match online_next_q {
            Some(online) => row[argmax(&online[r * n_actions..(r + 1) * n_actions])],
            None => row.iter().copied().fold(f32::NEG_INFINITY, f32::max),
        };
        out.push(reward + gamma * (1.0 - done) * next);
    }
}

/// The loss of one TD error `delta` and its derivative d loss / d delta.
pub fn loss_and_grad(loss: Loss, delta: f32) -> (f32, f32) {
    match loss {
        Loss::Mse => (delta * delta, 2.0 * delta),
        Loss::Huber => {
            if delta.abs() < 1.0 {
                (0.5 * delta * delta, delta)
            } else {
                (delta.abs() - 0.5, delta.signum())
            }
        }
    }
}

impl Dqn {
    /// A new agent for observations of length `obs_dim` and `n_actions` actions.
    ///
    /// Refused, before anything is allocated, if the config is invalid or the agent
    /// would take more memory or time than its limits ([`DqnConfig::validate_for`]).
    pub fn new(config: DqnConfig, obs_dim: usize, n_actions: usize) -> Result<Self> {
        config.validate_for(obs_dim, n_actions)?;
        let shape = NetworkShape {
            obs_dim,
            n_actions,
            hidden_layers: config.hidden_layers.clone(),
            dueling: config.dueling,
            encoder: config.encoder.clone(),
        };
        let mut init_rng = rl_core::rng_from_seed(config.seed);
        let online = QNetwork::new(shape, config.init, &mut init_rng)?;
        Self::with_network(config, online)
    }

    /// A new agent around an existing online network (the target starts as its copy).
    pub fn with_network(config: DqnConfig, online: QNetwork) -> Result<Self> {
        let shape = online.shape();
        config.validate_for(shape.obs_dim, shape.n_actions)?;
        if shape.hidden_layers != config.hidden_layers
            || shape.dueling != config.dueling
            || shape.encoder != config.encoder
        {
            return Err(Error::NetworkShape {
                expected: format!(
                    "hidden layers {:?}, dueling {}, encoder {:?} (from the config)",
                    config.hidden_layers, config.dueling, config.encoder
                ),
                found: shape.to_string(),
            });
        }
        let obs_dim = shape.obs_dim;
        let replay = if config.prioritized_replay {
            Replay::Prioritized(PrioritizedReplayBuffer::new(
                config.buffer_size,
                obs_dim,
                config.prioritized_replay_alpha,
                config.prioritized_replay_eps,
            )?)
        } else {
            Replay::Uniform(ReplayBuffer::new(config.buffer_size, obs_dim)?)
        };
        let optimizer = Adam::new(
            online.num_params(),
            config.learning_rate as f32,
            config.adam_beta1 as f32,
            config.adam_beta2 as f32,
            config.adam_eps as f32,
        );
        let epsilon = match config.exploration {
            Exploration::Multiplicative { start, .. } | Exploration::Linear { start, .. } => start,
        };
        let work = Workspace {
            batch: Batch::new(config.batch_size, obs_dim),
            grads: vec![0.0; online.num_params()],
            ..Workspace::default()
        };
        Ok(Dqn {
            target: online.clone(),
            online,
            optimizer,
            replay,
            epsilon,
            steps: 0,
            updates: 0,
            target_updates: 0,
            work,
            config,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &DqnConfig {
        &self.config
    }

    /// The online network.
    pub fn network(&self) -> &QNetwork {
        &self.online
    }

    /// The target network.
    pub fn target_network(&self) -> &QNetwork {
        &self.target
    }

    /// The replay memory.
    pub fn replay(&self) -> &Replay {
        &self.replay
    }

    /// Observation length.
    pub fn obs_dim(&self) -> usize {
        self.online.shape().obs_dim
    }

    /// Number of actions.
    pub fn n_actions(&self) -> usize {
        self.online.shape().n_actions
    }

    /// Current exploration rate.
    pub fn epsilon(&self) -> f64 {
        self.epsilon
    }

    /// Transitions observed.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Gradient steps taken.
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// Target-network updates made.
    pub fn target_updates(&self) -> u64 {
        self.target_updates
    }

    /// Sets the planned run length (the horizon of linear exploration and of beta annealing).
    pub fn set_total_timesteps(&mut self, total_timesteps: u64) -> Result<()> {
        if total_timesteps == 0 {
            return Err(Error::Config {
                field: "total_timesteps",
                value: "0".into(),
                allowed: "integers >= 1".into(),
            });
        }
        self.config.total_timesteps = total_timesteps;
        self.refresh_linear_epsilon();
        Ok(())
    }

    /// Epsilon-greedy action: uniform with probability epsilon, else greedy.
    pub fn act(&mut self, obs: &[f32], rng: &mut Rng) -> Result<usize> {
        self.online.check_obs(obs)?;
        if rng.random::<f64>() < self.epsilon {
            Ok(rng.random_range(0..self.n_actions()))
        } else {
            self.greedy(obs)
        }
    }

    /// The action of largest Q-value (the first of ties).
    pub fn greedy(&self, obs: &[f32]) -> Result<usize> {
        self.online.greedy(obs)
    }

    /// The online network's Q-values of one observation.
    pub fn q_values(&self, obs: &[f32]) -> Result<Vec<f32>> {
        self.online.q_values(obs)
    }

    /// Stores a transition and runs whatever the schedule asks for now;
    /// returns the statistics of the last gradient step taken, if any.
    ///
    /// The stored reward is `failure_reward` on a terminal step when the
    /// config sets one. A truncation is stored as terminal only with
    /// `terminal_on_truncation`; otherwise the target bootstraps through it.
    /// Training runs when more than `learning_starts` transitions have been
    /// observed, every `train_freq` steps, `gradient_steps` times; the target
    /// network is updated every `target_update_interval` steps.
    pub fn observe(
        &mut self,
        transition: Transition<'_>,
        rng: &mut Rng,
    ) -> Result<Option<UpdateStats>> {
        let reward = match self.config.failure_reward {
            Some(failure) if transition.terminated => failure,
            _ => transition.reward,
        };
        let done =
            transition.terminated || (transition.truncated && self.config.terminal_on_truncation);
        self.store(Transition {
            reward,
            terminated: done,
            ..transition
        })?;
        self.steps += 1;
        self.refresh_linear_epsilon();

        let mut stats = None;
        if self.steps > self.config.learning_starts
            && self.steps.is_multiple_of(self.config.train_freq)
            && self.replay.len() >= self.config.batch_size
        {
            for _ in 0..self.config.gradient_steps {
                stats = Some(self.update(rng)?);
            }
        }
        if self
            .steps
            .is_multiple_of(self.config.target_update_interval)
        {
            self.update_target();
        }
        Ok(stats)
    }

    /// Stores a transition the env did not produce, without counting a step or
    /// training: for example an action a safety shield vetoed, with the outcome its
    /// look-ahead predicted. Refused like [`Dqn::observe`] for a wrong shape or action.
    pub fn remember(
        &mut self,
        obs: &[f32],
        action: usize,
        reward: f32,
        next_obs: &[f32],
        terminated: bool,
    ) -> Result<()> {
        self.store(Transition {
            obs,
            action,
            reward,
            next_obs,
            terminated,
            truncated: false,
        })
    }

    /// Checks a transition's shapes and action, then pushes it into the replay memory as
    /// it is (its `terminated` is whether the target bootstraps from `next_obs`).
    fn store(&mut self, transition: Transition<'_>) -> Result<()> {
        self.online.check_obs(transition.obs)?;
        self.online.check_obs(transition.next_obs)?;
        if transition.action >= self.n_actions() {
            return Err(Error::InvalidAction {
                action: transition.action,
                n_actions: self.n_actions(),
            });
        }
        match &mut self.replay {
            Replay::Uniform(b) => b.push(transition)?,
            Replay::Prioritized(b) => b.push(transition)?,
        };
        Ok(())
    }

    fn refresh_linear_epsilon(&mut self) {
        if let Exploration::Linear {
            start,
            end,
            fraction,
        } = self.config.exploration
        {
            self.epsilon = DqnConfig::linear_epsilon(
                start,
                end,
                fraction,
                self.steps,
                self.config.total_timesteps,
            );
        }
    }

    /// Importance-sampling exponent now: linear from beta0 to 1 over `total_timesteps`.
    pub fn beta(&self) -> f64 {
        let beta0 = self.config.prioritized_replay_beta0;
        let progress = (self.steps as f64 / self.config.total_timesteps as f64).min(1.0);
        beta0 + progress * (1.0 - beta0)
    }

    /// Moves the target network to the online one (`tau = 1`: a copy).
    pub fn update_target(&mut self) {
        self.target.blend_from(&self.online, self.config.tau as f32);
        self.target_updates += 1;
    }

    /// One gradient step on a sampled batch: target pass, online pass, loss,
    /// backward pass, clipping, Adam step (and new priorities with prioritized replay).
    pub fn update(&mut self, rng: &mut Rng) -> Result<UpdateStats> {
        let batch_size = self.config.batch_size;
        let beta = self.beta();
        match &self.replay {
            Replay::Uniform(b) => b.sample_into(&mut self.work.batch, batch_size, rng)?,
            Replay::Prioritized(b) => b.sample_into(&mut self.work.batch, batch_size, beta, rng)?,
        }
        let stats = self.train_on_batch();
        if let Replay::Prioritized(b) = &mut self.replay {
            b.update_priorities(&self.work.batch.indices, &self.work.td)?;
        }
        Ok(stats)
    }

    /// The TD targets of the batch last sampled (for inspection and tests).
    pub fn batch_targets(&self) -> &[f32] {
        &self.work.targets
    }

    fn train_on_batch(&mut self) -> UpdateStats {
        let n = self.n_actions();
        let work = &mut self.work;
        let rows = work.batch.len();

        // Target network on s'.
        self.target
            .forward(&work.batch.next_obs, rows, &mut work.target);
        // Online network on s (and on s' for Double DQN, in the same pass).
        let online_next = if self.config.double_q {
            work.stacked.clear();
            work.stacked.extend_from_slice(&work.batch.obs);
            work.stacked.extend_from_slice(&work.batch.next_obs);
            self.online
                .forward(&work.stacked, 2 * rows, &mut work.online);
            Some(&work.online.q[rows * n..])
        } else {
            self.online.forward(&work.batch.obs, rows, &mut work.online);
            None
        };
        q_targets(
            &work.target.q,
            online_next,
            &work.batch.rewards,
            &work.batch.dones,
            self.config.gamma as f32,
            n,
            &mut work.targets,
        );

        // Loss and dLoss/dQ: only the taken action's output carries gradient.
        work.dq.clear();
        work.dq.resize(rows * n, 0.0);
        work.td.clear();
        let (mut loss, mut sum_q, mut sum_abs_td) = (0.0f32, 0.0f32, 0.0f32);
        let scale = 1.0 / rows as f32;
        for r in 0..rows {
            let a = work.batch.actions[r];
            let q = work.online.q[r * n + a];
            let delta = q - work.targets[r];
            let w = work.batch.weights[r];
            let (l, dl) = loss_and_grad(self.config.loss, delta);
            loss += w * l * scale;
            work.dq[r * n + a] = w * dl * scale;
            work.td.push(delta);
            sum_q += q;
            sum_abs_td += delta.abs();
        }

        self.online.backward(
            if self.config.double_q {
                &work.stacked
            } else {
                &work.batch.obs
            },
            rows,
            &work.online,
            &work.dq,
            &mut work.grads,
            &mut work.scratch,
        );
        let grad_norm = sum_of_squares(&work.grads).sqrt();
        if let Some(max_norm) = self.config.max_grad_norm {
            clip_gradients(
                &self.online,
                &mut work.grads,
                max_norm,
                self.config.clip_scope,
                grad_norm,
            );
        }
        self.optimizer.step(self.online.params_mut(), &work.grads);
        self.updates += 1;
        if let Exploration::Multiplicative { end, decay, .. } = self.config.exploration {
            self.epsilon = (self.epsilon * decay).max(end);
        }
        UpdateStats {
            loss,
            mean_q: sum_q * scale,
            mean_abs_td: sum_abs_td * scale,
            grad_norm,
            epsilon: self.epsilon,
            updates: self.updates,
        }
    }
}

/// Scales the gradient down to `max_norm`: all of it at once (PyTorch's
/// `clip_grad_norm_`, which divides by `norm + 1e-6`) or each weight and
/// bias tensor on its own (`tf.clip_by_norm`).
fn clip_gradients(
    net: &QNetwork,
    grads: &mut [f32],
    max_norm: f32,
    scope: ClipScope,
    global_norm: f32,
) {
    match scope {
        ClipScope::Global => {
            let factor = max_norm / (global_norm + 1e-6);
            if factor < 1.0 {
                for g in grads.iter_mut() {
                    *g *= factor;
                }
            }
        }
        ClipScope::PerTensor => {
            for range in net.tensor_ranges() {
                let tensor = &mut grads[range];
                let norm = sum_of_squares(tensor).sqrt();
                if norm > max_norm {
                    let factor = max_norm / norm;
                    for g in tensor.iter_mut() {
                        *g *= factor;
                    }
                }
            }
        }
    }
}

impl Dqn {
    /// Puts `network` in place of both the online and the target network.
    pub(crate) fn replace_networks(&mut self, network: QNetwork) {
        self.target = network.clone();
        self.online = network;
    }

    /// Puts `network` (for example an earlier copy kept by a validation) in place of
    /// both the online and the target network; refused if its shape differs.
    pub fn set_networks(&mut self, network: QNetwork) -> Result<()> {
        if network.shape() != self.online.shape() {
            return Err(Error::NetworkShape {
                expected: self.online.shape().to_string(),
                found: network.shape().to_string(),
            });
        }
        self.replace_networks(network);
        Ok(())
    }
}

/// `sum(x^2)` in sixteen independent lanes, so that it vectorises (a single
/// running `f32` sum is a chain of dependent additions, 0.2 ms for the
/// study network's 150,000 gradients).
fn sum_of_squares(values: &[f32]) -> f32 {
    const LANES: usize = 16;
    let mut lanes = [0.0f32; LANES];
    let chunks = values.chunks_exact(LANES);
    let tail: f32 = chunks.remainder().iter().map(|v| v * v).sum();
    for chunk in chunks {
        for (lane, v) in lanes.iter_mut().zip(chunk) {
            *lane += v * v;
        }
    }
    lanes.iter().sum::<f32>() + tail
}
