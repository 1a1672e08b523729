//! The one episode loop: a policy plays an env until the episode ends, and observers hear
//! every step.
//!
//! Evaluation, validation, baselines, recordings and the CartPole stop check all play
//! through [`play_episode`]; what each of them wants to know of an episode beyond its
//! return and length (a crash, the speed, Taxi's penalties, an arrival, one outcome per
//! controlled vehicle) is the [`StepObserver::Record`] of the observer it passes.

use crate::Rng;
use crate::env::{Env, Step};
use crate::error::Result;
use crate::policy::EnvPolicy;

/// How an episode ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum EpisodeEnd {
    /// The env reached a terminal state.
    Terminated,
    /// The env truncated it (a time limit).
    Truncated,
    /// The caller's step cap cut it before the env ended it.
    #[default]
    Cut,
}

/// One finished episode: what every episode has, and what its observer recorded.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Episode<R = ()> {
    /// Sum of the rewards.
    pub episode_return: f64,
    /// Steps taken.
    pub length: usize,
    /// How it ended.
    pub end: EpisodeEnd,
    /// What the observer kept of it.
    pub record: R,
}

impl<R> Episode<R> {
    /// Whether it reached a terminal state (not a truncation, not the step cap).
    pub fn terminated(&self) -> bool {
        self.end == EpisodeEnd::Terminated
    }
}

/// Hears the steps of episodes and keeps a record of each.
///
/// A record is what one episode told ([`Self::Record`]); state that spans episodes (a
/// running sum over many) lives in the observer itself.
pub trait StepObserver<E: Env> {
    /// What it keeps of one episode.
    type Record;

    /// A fresh record for an episode that starts in `env` (just reset or set).
    fn start(&mut self, env: &E) -> Self::Record;

    /// Hears one step: the action taken in `env` and what the env returned; `env` is the
    /// state after the step.
    fn after_step(
        &mut self,
        record: &mut Self::Record,
        env: &E,
        action: &E::Action,
        step: &Step<E::Obs>,
    );
}

/// Hears nothing and keeps nothing.
impl<E: Env> StepObserver<E> for () {
    type Record = ();

    fn start(&mut self, _env: &E) {}

    fn after_step(
        &mut self,
        _record: &mut (),
        _env: &E,
        _action: &E::Action,
        _step: &Step<E::Obs>,
    ) {
    }
}

/// An observer passed by reference is still the same observer.
impl<E: Env, O: StepObserver<E> + ?Sized> StepObserver<E> for &mut O {
    type Record = O::Record;

    fn start(&mut self, env: &E) -> O::Record {
        (**self).start(env)
    }

    fn after_step(
        &mut self,
        record: &mut O::Record,
        env: &E,
        action: &E::Action,
        step: &Step<E::Obs>,
    ) {
        (**self).after_step(record, env, action, step);
    }
}

/// Two observers hear the same steps; the record is both of theirs.
impl<E: Env, A: StepObserver<E>, B: StepObserver<E>> StepObserver<E> for (A, B) {
    type Record = (A::Record, B::Record);

    fn start(&mut self, env: &E) -> Self::Record {
        (self.0.start(env), self.1.start(env))
    }

    fn after_step(
        &mut self,
        record: &mut Self::Record,
        env: &E,
        action: &E::Action,
        step: &Step<E::Obs>,
    ) {
        self.0.after_step(&mut record.0, env, action, step);
        self.1.after_step(&mut record.1, env, action, step);
    }
}

/// Plays one episode from `env`'s current state, whose observation is `obs` (the env was
/// just reset or set), until the env ends it or `max_steps` steps are taken.
///
/// The policy hears [`EnvPolicy::episode_start_in`] first, so a policy with state of its
/// own (an action sequence, a planner's tree) starts afresh.
pub fn play_episode<E, P, O>(
    env: &mut E,
    policy: &mut P,
    obs: E::Obs,
    rng: &mut Rng,
    max_steps: usize,
    observer: O,
) -> Result<Episode<O::Record>>
where
    E: Env,
    P: EnvPolicy<E> + ?Sized,
    O: StepObserver<E>,
{
    play_episode_with(env, policy, obs, rng, max_steps, E::step, observer)
}

/// [`play_episode`] with the env stepped by `step` (`Env::step`, or a step that also
/// draws the frames it simulates).
pub fn play_episode_with<E, P, O>(
    env: &mut E,
    policy: &mut P,
    mut obs: E::Obs,
    rng: &mut Rng,
    max_steps: usize,
    mut step: impl FnMut(&mut E, E::Action) -> Result<Step<E::Obs>>,
    mut observer: O,
) -> Result<Episode<O::Record>>
where
    E: Env,
    P: EnvPolicy<E> + ?Sized,
    O: StepObserver<E>,
{
    policy.episode_start_in(env);
    let mut episode = Episode {
        episode_return: 0.0,
        length: 0,
        end: EpisodeEnd::Cut,
        record: observer.start(env),
    };
    while episode.length < max_steps {
        let action = policy.act_in(env, &obs, rng);
        let s = step(env, action)?;
        episode.episode_return += s.reward;
        episode.length += 1;
        observer.after_step(&mut episode.record, env, &action, &s);
        if s.terminated {
            episode.end = EpisodeEnd::Terminated;
            break;
        }
        if s.truncated {
            episode.end = EpisodeEnd::Truncated;
            break;
        }
        obs = s.obs;
    }
    Ok(episode)
}

/// Plays one whole episode from each reset seed of `seeds`, in order.
pub fn play<E, P, O>(
    env: &mut E,
    policy: &mut P,
    seeds: impl IntoIterator<Item = u64>,
    rng: &mut Rng,
    mut observer: O,
) -> Result<Vec<Episode<O::Record>>>
where
    E: Env,
    P: EnvPolicy<E> + ?Sized,
    O: StepObserver<E>,
{
    seeds
        .into_iter()
        .map(|seed| {
            let obs = env.reset(Some(seed));
            play_episode(env, policy, obs, rng, usize::MAX, &mut observer)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Discrete, Policy, rng_from_seed};

    /// Plays `0, 1, 2, ...` from each episode's start: it needs to hear the episode start.
    #[derive(Debug, Default)]
    struct Counter(usize);

    impl Policy<usize, usize> for Counter {
        fn act(&mut self, _obs: &usize, _rng: &mut Rng) -> usize {
            self.0 += 1;
            self.0 - 1
        }
        fn episode_start(&mut self) {
            self.0 = 0;
        }
    }

    /// Ends after three steps, truncated when `truncate`; the reward is the action.
    #[derive(Debug)]
    struct Three {
        space: Discrete,
        t: usize,
        truncate: bool,
    }

    impl Three {
        fn new(truncate: bool) -> Self {
            Three {
                space: Discrete::new(10),
                t: 0,
                truncate,
            }
        }
    }

    impl Env for Three {
        type Obs = usize;
        type Action = usize;
        type ObsSpace = Discrete;
        type ActSpace = Discrete;
        fn observation_space(&self) -> &Discrete {
            &self.space
        }
        fn action_space(&self) -> &Discrete {
            &self.space
        }
        fn reset(&mut self, _seed: Option<u64>) -> usize {
            self.t = 0;
            0
        }
        fn step(&mut self, action: usize) -> Result<Step<usize>> {
            self.t += 1;
            Ok(Step {
                obs: self.t,
                reward: action as f64,
                terminated: self.t == 3 && !self.truncate,
                truncated: self.t == 3 && self.truncate,
            })
        }
    }

    /// Keeps the actions of an episode, and counts the steps of all of them.
    #[derive(Debug, Default)]
    struct Actions {
        steps: usize,
    }

    impl StepObserver<Three> for Actions {
        type Record = Vec<usize>;
        fn start(&mut self, env: &Three) -> Vec<usize> {
            assert_eq!(env.t, 0, "the record starts before the first step");
            Vec::new()
        }
        fn after_step(&mut self, record: &mut Vec<usize>, env: &Three, a: &usize, s: &Step<usize>) {
            assert_eq!((env.t, s.obs), (record.len() + 1, env.t));
            record.push(*a);
            self.steps += 1;
        }
    }

    #[test]
    fn every_episode_restarts_the_policy_and_its_record() {
        let mut env = Three::new(false);
        let mut rng = rng_from_seed(0);
        let mut actions = Actions::default();
        let played = play(
            &mut env,
            &mut Counter::default(),
            0..3,
            &mut rng,
            &mut actions,
        )
        .unwrap();
        assert_eq!(played.len(), 3);
        for e in &played {
            assert_eq!(
                (e.episode_return, e.length, e.end),
                (3.0, 3, EpisodeEnd::Terminated)
            );
            assert_eq!(e.record, vec![0, 1, 2]);
            assert!(e.terminated());
        }
        // The observer's own state spans the episodes.
        assert_eq!(actions.steps, 9);
    }

    #[test]
    fn a_truncation_and_a_step_cap_are_told_apart_from_a_terminal() {
        let mut rng = rng_from_seed(0);
        let mut env = Three::new(true);
        let obs = env.reset(Some(0));
        let e = play_episode(&mut env, &mut Counter::default(), obs, &mut rng, 9, ()).unwrap();
        assert_eq!(
            (e.length, e.end, e.terminated()),
            (3, EpisodeEnd::Truncated, false)
        );

        let mut env = Three::new(false);
        let obs = env.reset(Some(0));
        let both = (Actions::default(), ());
        let e = play_episode(&mut env, &mut Counter::default(), obs, &mut rng, 2, both).unwrap();
        assert_eq!(
            (e.length, e.end, e.episode_return),
            (2, EpisodeEnd::Cut, 1.0)
        );
        assert_eq!(e.record, (vec![0, 1], ()));
    }

    #[test]
    fn the_step_function_is_the_callers() {
        let mut rng = rng_from_seed(0);
        let mut env = Three::new(false);
        let obs = env.reset(Some(0));
        let mut calls = 0;
        let step = |env: &mut Three, a: usize| {
            calls += 1;
            env.step(a + 1)
        };
        let e = play_episode_with(
            &mut env,
            &mut Counter::default(),
            obs,
            &mut rng,
            9,
            step,
            (),
        )
        .unwrap();
        assert_eq!((calls, e.episode_return), (3, 6.0));
    }
}
