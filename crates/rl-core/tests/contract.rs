//! Public behaviour of the wrappers and the env checker on small test environments.

use rl_core::rand::RngExt;
use rl_core::{
    Discrete, Env, Error, RecordEpisodeStatistics, Result, Rng, Space, Step, TimeLimit, check_env,
    rng_from_seed,
};

/// A counter that terminates at 10 and lets action 1 add 2 instead of 1.
#[derive(Debug)]
struct Counter {
    obs_space: Discrete,
    act_space: Discrete,
    state: usize,
    rng: Rng,
}

impl Counter {
    fn new() -> Self {
        Counter {
            obs_space: Discrete::new(12),
            act_space: Discrete::new(2),
            state: 0,
            rng: rng_from_seed(0),
        }
    }
}

impl Env for Counter {
    type Obs = usize;
    type Action = usize;
    type ObsSpace = Discrete;
    type ActSpace = Discrete;
    fn observation_space(&self) -> &Discrete {
        &self.obs_space
    }
    fn action_space(&self) -> &Discrete {
        &self.act_space
    }
    fn reset(&mut self, seed: Option<u64>) -> usize {
        if let Some(s) = seed {
            self.rng = rng_from_seed(s);
        }
        self.state = self.rng.random_range(0..3);
        self.state
    }
    fn step(&mut self, action: usize) -> Result<Step<usize>> {
        if !self.act_space.contains(&action) {
            return Err(Error::InvalidAction {
                action: action.to_string(),
                space: self.act_space.to_string(),
            });
        }
        self.state = (self.state + 1 + action).min(11);
        Ok(Step {
            obs: self.state,
            reward: 1.0,
            terminated: self.state >= 10,
            truncated: false,
        })
    }
}

#[test]
fn time_limit_truncates_at_the_limit_and_resets_its_count() {
    let mut env = TimeLimit::new(Counter::new(), 3);
    env.reset(Some(1));
    assert!(!env.step(0).unwrap().truncated);
    assert!(!env.step(0).unwrap().truncated);
    let third = env.step(0).unwrap();
    assert!(third.truncated && !third.terminated);
    env.reset(None);
    assert_eq!(env.elapsed_steps(), 0);
    assert!(!env.step(0).unwrap().truncated);
}

#[test]
fn episode_statistics_record_return_and_length() {
    let mut env = RecordEpisodeStatistics::new(Counter::new());
    let start = env.reset(Some(4));
    let mut steps = 0;
    while !env.step(0).unwrap().done() {
        steps += 1;
    }
    let stats = env.last_episode().unwrap();
    assert_eq!(stats.length, steps + 1);
    assert_eq!(stats.length, 10 - start);
    assert_eq!(stats.episode_return, stats.length as f64);
    assert_eq!(env.episodes(), 1);
}

#[test]
fn invalid_action_is_an_error_naming_the_space() {
    let mut env = Counter::new();
    env.reset(Some(0));
    let err = env.step(7).unwrap_err();
    assert_eq!(
        err.to_string(),
        "invalid action 7: the action space is Discrete(2)"
    );
}

#[test]
fn checker_accepts_a_lawful_env() {
    let report = check_env(Counter::new, 3, 4, 50).unwrap();
    assert_eq!(report.episodes, 4);
    assert!(report.steps > 4);
}

/// Breaks step determinism through a counter shared between instances.
#[derive(Debug)]
struct Leaky(Counter, std::rc::Rc<std::cell::Cell<u32>>);

impl Env for Leaky {
    type Obs = usize;
    type Action = usize;
    type ObsSpace = Discrete;
    type ActSpace = Discrete;
    fn observation_space(&self) -> &Discrete {
        self.0.observation_space()
    }
    fn action_space(&self) -> &Discrete {
        self.0.action_space()
    }
    fn reset(&mut self, seed: Option<u64>) -> usize {
        self.0.reset(seed)
    }
    fn step(&mut self, action: usize) -> Result<Step<usize>> {
        let mut step = self.0.step(action)?;
        self.1.set(self.1.get() + 1);
        step.reward = f64::from(self.1.get());
        Ok(step)
    }
}

#[test]
fn checker_rejects_a_nondeterministic_env() {
    let shared = std::rc::Rc::new(std::cell::Cell::new(0));
    let err = check_env(|| Leaky(Counter::new(), shared.clone()), 3, 2, 20).unwrap_err();
    assert!(err.to_string().contains("different step"), "{err}");
}

/// Reports observations outside its declared space.
#[derive(Debug)]
struct OutOfSpace(Counter);

impl Env for OutOfSpace {
    type Obs = usize;
    type Action = usize;
    type ObsSpace = Discrete;
    type ActSpace = Discrete;
    fn observation_space(&self) -> &Discrete {
        &self.0.act_space
    }
    fn action_space(&self) -> &Discrete {
        self.0.action_space()
    }
    fn reset(&mut self, seed: Option<u64>) -> usize {
        self.0.reset(seed)
    }
    fn step(&mut self, action: usize) -> Result<Step<usize>> {
        self.0.step(action)
    }
}

#[test]
fn checker_rejects_observations_outside_the_space() {
    let err = check_env(|| OutOfSpace(Counter::new()), 3, 2, 20).unwrap_err();
    assert!(err.to_string().contains("outside the space"), "{err}");
}
