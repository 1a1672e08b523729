//! Wrappers that change an episode's boundaries or watch it: `TimeLimit`, `RecordEpisodeStatistics`.

use crate::{Env, Result, Step};

/// Truncates episodes after `max_episode_steps` steps, as Gymnasium's `TimeLimit`.
///
/// This is the only source of `truncated` for environments that have no time
/// limit of their own. A step that terminates and reaches the limit at once
/// reports both flags, as Gymnasium does.
#[derive(Debug, Clone)]
pub struct TimeLimit<E> {
    env: E,
    max_episode_steps: usize,
    elapsed: usize,
}

impl<E> TimeLimit<E> {
    /// Wrap `env` with a limit of `max_episode_steps` steps per episode.
    pub fn new(env: E, max_episode_steps: usize) -> Self {
        TimeLimit {
            env,
            max_episode_steps,
            elapsed: 0,
        }
    }
    /// Steps taken in the current episode.
    pub fn elapsed_steps(&self) -> usize {
        self.elapsed
    }
    /// The limit.
    pub fn max_episode_steps(&self) -> usize {
        self.max_episode_steps
    }
    /// The wrapped environment.
    pub fn inner(&self) -> &E {
        &self.env
    }
    /// The wrapped environment, mutably.
    pub fn inner_mut(&mut self) -> &mut E {
        &mut self.env
    }
    /// Unwrap.
    pub fn into_inner(self) -> E {
        self.env
    }
}

impl<E: Env> Env for TimeLimit<E> {
    type Obs = E::Obs;
    type Action = E::Action;
    type ObsSpace = E::ObsSpace;
    type ActSpace = E::ActSpace;

    fn observation_space(&self) -> &Self::ObsSpace {
        self.env.observation_space()
    }
    fn action_space(&self) -> &Self::ActSpace {
        self.env.action_space()
    }
    fn reset(&mut self, seed: Option<u64>) -> Self::Obs {
        self.elapsed = 0;
        self.env.reset(seed)
    }
    fn step(&mut self, action: Self::Action) -> Result<Step<Self::Obs>> {
        let mut step = self.env.step(action)?;
        self.elapsed += 1;
        if self.elapsed >= self.max_episode_steps {
            step.truncated = true;
        }
        Ok(step)
    }
}

/// Return and length of one finished episode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpisodeStats {
    /// Sum of rewards.
    pub episode_return: f64,
    /// Number of steps.
    pub length: usize,
}

/// Keeps the running return and length, and the statistics of the last finished episode,
/// as Gymnasium's `RecordEpisodeStatistics`.
#[derive(Debug, Clone)]
pub struct RecordEpisodeStatistics<E> {
    env: E,
    running_return: f64,
    running_length: usize,
    last: Option<EpisodeStats>,
    episodes: usize,
}

impl<E> RecordEpisodeStatistics<E> {
    /// Wrap `env`.
    pub fn new(env: E) -> Self {
        RecordEpisodeStatistics {
            env,
            running_return: 0.0,
            running_length: 0,
            last: None,
            episodes: 0,
        }
    }
    /// Statistics of the most recently finished episode.
    pub fn last_episode(&self) -> Option<EpisodeStats> {
        self.last
    }
    /// Number of finished episodes.
    pub fn episodes(&self) -> usize {
        self.episodes
    }
    /// The wrapped environment.
    pub fn inner(&self) -> &E {
        &self.env
    }
    /// The wrapped environment, mutably.
    pub fn inner_mut(&mut self) -> &mut E {
        &mut self.env
    }
}

impl<E: Env> Env for RecordEpisodeStatistics<E> {
    type Obs = E::Obs;
    type Action = E::Action;
    type ObsSpace = E::ObsSpace;
    type ActSpace = E::ActSpace;

    fn observation_space(&self) -> &Self::ObsSpace {
        self.env.observation_space()
    }
    fn action_space(&self) -> &Self::ActSpace {
        self.env.action_space()
    }
    fn reset(&mut self, seed: Option<u64>) -> Self::Obs {
        self.running_return = 0.0;
        self.running_length = 0;
        self.env.reset(seed)
    }
    fn step(&mut self, action: Self::Action) -> Result<Step<Self::Obs>> {
        let step = self.env.step(action)?;
        self.running_return += step.reward;
        self.running_length += 1;
        if step.done() {
            self.last = Some(EpisodeStats {
                episode_return: self.running_return,
                length: self.running_length,
            });
            self.episodes += 1;
        }
        Ok(step)
    }
}
