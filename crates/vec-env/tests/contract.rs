//! The vector-env contract on small envs whose every number is known: Gymnasium's three
//! autoreset modes, the time limit, reset masks, the refusals, the thread split, the budget,
//! and a Tuple observation with float actions.

use std::fmt;
use std::marker::PhantomData;

use rl_core::rand::Rng;
use rl_core::{Discrete, Env, Space, Step};
use vec_env::{AutoresetMode, BatchEnv, Error, ObsLayout, VecEnv, VecOptions};

/// Every value of `T`: the observation space of the envs here, which a vector env does
/// not read (it reads `obs_layout`).
#[derive(Debug, Clone)]
struct Unbounded<T>(PhantomData<T>);

impl<T: Default + fmt::Debug> Space for Unbounded<T> {
    type Item = T;
    fn sample<R: Rng + ?Sized>(&self, _rng: &mut R) -> T {
        T::default()
    }
    fn contains(&self, _x: &T) -> bool {
        true
    }
}

/// Counts: its observation is `{"seed": [seed], "progress": [episode, t, 0...]}`, action 2
/// ends the episode, the reward is the action plus the step count.
#[derive(Debug, Clone)]
struct Counter {
    seed: u64,
    episode: u64,
    t: u64,
    space: Discrete,
    obs_space: Unbounded<Vec<f32>>,
    /// What `step_cost` says, to steer the thread split.
    cost: u64,
    /// Zeros after `[episode, t]` in `progress`, to change the layout by `configure`.
    padding: usize,
}

impl Counter {
    fn new(cost: u64) -> Self {
        Counter {
            seed: 0,
            episode: 0,
            t: 0,
            space: Discrete::new(3),
            obs_space: Unbounded(PhantomData),
            cost,
            padding: 0,
        }
    }

    fn obs(&self) -> Vec<f32> {
        [self.seed, self.episode, self.t]
            .iter()
            .map(|&x| x as f32)
            .chain(std::iter::repeat_n(0.0, self.padding))
            .collect()
    }
}

#[derive(Debug, thiserror::Error)]
#[error("padding must be at least 1")]
struct NoPadding;

impl Env for Counter {
    type Obs = Vec<f32>;
    type Action = usize;
    type ObsSpace = Unbounded<Vec<f32>>;
    type ActSpace = Discrete;

    fn observation_space(&self) -> &Self::ObsSpace {
        &self.obs_space
    }
    fn action_space(&self) -> &Discrete {
        &self.space
    }
    fn reset(&mut self, seed: Option<u64>) -> Vec<f32> {
        match seed {
            Some(s) => (self.seed, self.episode) = (s, 0),
            None => self.episode += 1,
        }
        self.t = 0;
        self.obs()
    }
    fn step(&mut self, action: usize) -> rl_core::Result<Step<Vec<f32>>> {
        self.t += 1;
        Ok(Step {
            obs: self.obs(),
            reward: action as f64 + self.t as f64,
            terminated: action == 2,
            truncated: false,
        })
    }
}

impl BatchEnv for Counter {
    type Info = (u64, u64);

    fn obs_layout(&self) -> ObsLayout {
        ObsLayout::Dict(vec![
            ("seed".into(), vec![1]),
            ("progress".into(), vec![2 + self.padding]),
        ])
    }
    fn write_obs(obs: &Vec<f32>, row: &mut [f32]) {
        row.copy_from_slice(obs);
    }
    fn info(&self) -> (u64, u64) {
        (self.episode, self.t)
    }
    fn step_cost(&self) -> u64 {
        self.cost
    }
    fn memory_bytes(&self) -> u64 {
        (std::mem::size_of::<Self>() + 4 * self.padding) as u64
    }
}

fn vector(n: usize, mode: AutoresetMode, limit: Option<u64>) -> VecEnv<Counter> {
    let options = VecOptions {
        mode,
        max_episode_steps: limit,
        num_threads: None,
    };
    VecEnv::new(Counter::new(1), n, options).unwrap()
}

/// Env `i`'s row: `[seed, episode, t]`.
fn row(v: &VecEnv<Counter>, i: usize) -> [f32; 3] {
    v.obs()[3 * i..3 * i + 3].try_into().unwrap()
}

fn final_row(v: &VecEnv<Counter>, i: usize) -> [f32; 3] {
    v.final_obs()[3 * i..3 * i + 3].try_into().unwrap()
}

fn seeded(n: u64) -> Vec<Option<u64>> {
    (0..n).map(|i| Some(10 * (i + 1))).collect()
}

#[test]
fn next_step_resets_an_ended_env_on_the_next_step_ignoring_its_action() {
    let mut v = vector(2, AutoresetMode::NextStep, None);
    v.reset(&seeded(2), None).unwrap();
    assert_eq!(
        (row(&v, 0), row(&v, 1)),
        ([10.0, 0.0, 0.0], [20.0, 0.0, 0.0])
    );
    v.step(&[2, 1]).unwrap();
    let lanes = v.lanes();
    assert_eq!((lanes[0].terminated, lanes[0].reward), (true, 3.0));
    assert_eq!(
        row(&v, 0),
        [10.0, 0.0, 1.0],
        "the final observation, not reset yet"
    );
    assert!(!v.any_ended());
    // Env 0's action 2 is ignored: the step is its reset.
    v.step(&[2, 1]).unwrap();
    let lanes = v.lanes();
    assert_eq!(row(&v, 0), [10.0, 1.0, 0.0]);
    assert_eq!(
        (lanes[0].reward, lanes[0].terminated, lanes[0].truncated),
        (0.0, false, false)
    );
    assert_eq!(lanes[0].info, (1, 0));
    assert_eq!((row(&v, 1), lanes[1].reward), ([20.0, 0.0, 2.0], 3.0));
    v.step(&[0, 0]).unwrap();
    assert_eq!(row(&v, 0), [10.0, 1.0, 1.0]);
}

#[test]
fn same_step_resets_within_the_step_and_keeps_the_final_observation() {
    let mut v = vector(2, AutoresetMode::SameStep, None);
    v.reset(&seeded(2), None).unwrap();
    v.step(&[0, 2]).unwrap();
    let lanes = v.lanes();
    assert!(v.any_ended());
    assert_eq!((lanes[0].ended, lanes[1].ended), (false, true));
    assert_eq!((lanes[1].terminated, lanes[1].reward), (true, 3.0));
    assert_eq!(row(&v, 1), [20.0, 1.0, 0.0], "the reset's observation");
    assert_eq!(final_row(&v, 1), [20.0, 0.0, 1.0]);
    assert_eq!((lanes[1].info, lanes[1].final_info), ((1, 0), (0, 1)));
    // The next step steps the new episode.
    v.step(&[0, 0]).unwrap();
    assert_eq!(row(&v, 1), [20.0, 1.0, 1.0]);
    assert!(!v.any_ended());
}

#[test]
fn disabled_refuses_a_step_of_an_ended_env_until_a_mask_resets_it() {
    let mut v = vector(3, AutoresetMode::Disabled, None);
    v.reset(&seeded(3), None).unwrap();
    v.step(&[0, 2, 0]).unwrap();
    let before = v.obs().to_vec();
    let e = v.step(&[0, 0, 0]).unwrap_err();
    assert!(matches!(e, Error::EpisodeEnded { index: 1 }), "{e}");
    assert_eq!(v.obs(), before, "no env moved");
    v.reset(&[None, Some(7), None], Some(&[false, true, false]))
        .unwrap();
    assert_eq!(row(&v, 1), [7.0, 0.0, 0.0]);
    assert_eq!(
        row(&v, 0),
        [10.0, 0.0, 1.0],
        "an env left out keeps its state"
    );
    assert_eq!(v.lanes()[0].reward, 1.0, "... and its results");
    v.step(&[0, 0, 0]).unwrap();
    assert_eq!(
        (row(&v, 0), row(&v, 1)),
        ([10.0, 0.0, 2.0], [7.0, 0.0, 1.0])
    );
}

#[test]
fn a_masked_reset_clears_a_pending_autoreset_of_the_envs_it_resets_only() {
    let mut v = vector(2, AutoresetMode::NextStep, None);
    v.reset(&seeded(2), None).unwrap();
    v.step(&[2, 2]).unwrap();
    v.reset(&[None, None], Some(&[true, false])).unwrap();
    assert_eq!(row(&v, 0), [10.0, 1.0, 0.0]);
    v.step(&[0, 0]).unwrap();
    assert_eq!(
        row(&v, 0),
        [10.0, 1.0, 1.0],
        "env 0 steps: the mask reset it"
    );
    assert_eq!(row(&v, 1), [20.0, 1.0, 0.0], "env 1 autoresets");
}

#[test]
fn the_time_limit_truncates_in_every_mode() {
    for mode in [
        AutoresetMode::NextStep,
        AutoresetMode::SameStep,
        AutoresetMode::Disabled,
    ] {
        let mut v = vector(2, mode, Some(3));
        v.reset(&seeded(2), None).unwrap();
        let mut flags = Vec::new();
        for _ in 0..3 {
            v.step(&[0, 1]).unwrap();
            flags.push([v.lanes()[0].truncated, v.lanes()[1].truncated]);
        }
        assert_eq!(flags, [[false; 2], [false; 2], [true; 2]], "{mode}");
        assert!(v.lanes().iter().all(|l| !l.terminated));
        match mode {
            AutoresetMode::NextStep => {
                v.step(&[0, 1]).unwrap();
                assert_eq!(row(&v, 0), [10.0, 1.0, 0.0]);
                v.step(&[0, 1]).unwrap();
                v.step(&[0, 1]).unwrap();
                assert!(
                    !v.lanes()[0].truncated,
                    "the count starts again at the reset"
                );
            }
            AutoresetMode::SameStep => {
                assert_eq!(final_row(&v, 0), [10.0, 0.0, 3.0]);
                assert_eq!(row(&v, 0), [10.0, 1.0, 0.0]);
            }
            AutoresetMode::Disabled => {
                assert!(matches!(
                    v.step(&[0, 1]),
                    Err(Error::EpisodeEnded { index: 0 })
                ));
                v.reset(&[None, None], None).unwrap();
                v.step(&[0, 1]).unwrap();
                assert!(!v.lanes()[0].truncated);
            }
        }
    }
}

#[test]
fn bad_input_is_refused_before_any_env_moves() {
    let mut v = vector(2, AutoresetMode::NextStep, None);
    assert!(matches!(v.step(&[0, 0]), Err(Error::NotReset)));
    let e = v.reset(&[None, None], Some(&[true, false])).unwrap_err();
    assert_eq!(
        e.to_string(),
        "the first reset must reset every env (no reset_mask)"
    );
    let e = v.reset(&[None], None).unwrap_err();
    assert_eq!(e.to_string(), "expected one seed per env (2), got 1");
    v.reset(&seeded(2), None).unwrap();
    let e = v.reset(&[None, None], Some(&[true])).unwrap_err();
    assert_eq!(
        e.to_string(),
        "reset_mask must have one entry per env (2), got 1"
    );
    assert!(matches!(
        v.reset(&[None, None], Some(&[false, false])),
        Err(Error::EmptyMask)
    ));
    let before = v.obs().to_vec();
    let e = v.step(&[0]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "expected one action per env (2), got 1 actions"
    );
    let e = v.step(&[1, 3]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "invalid action 3 for env 1: the action space is Discrete(3)"
    );
    assert_eq!(v.obs(), before);
}

#[test]
fn sizes_are_checked_before_anything_is_allocated() {
    let options = VecOptions::default();
    let e = VecEnv::new(Counter::new(1), 1 << 40, options).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("num_envs 1099511627776 would need"),
        "{e}"
    );
    assert!(
        e.to_string().ends_with("the limit is 4.0 GiB in all"),
        "{e}"
    );
    assert!(matches!(
        VecEnv::new(Counter::new(1), 0, options),
        Err(Error::NoEnvs)
    ));
    let threads = |t| VecOptions {
        num_threads: Some(t),
        ..options
    };
    assert!(matches!(
        VecEnv::new(Counter::new(1), 2, threads(0)),
        Err(Error::NoThreads)
    ));
    let e = VecEnv::new(Counter::new(1), 2, threads(1 << 30)).unwrap_err();
    assert_eq!(
        e.to_string(),
        "num_threads 1073741824 is more than the limit of 1024 threads"
    );
    let limit = VecOptions {
        max_episode_steps: Some(0),
        ..options
    };
    assert!(matches!(
        VecEnv::new(Counter::new(1), 2, limit),
        Err(Error::ZeroTimeLimit)
    ));
}

#[test]
fn configure_applies_to_every_env_or_to_none_and_needs_a_full_reset() {
    let mut v = vector(2, AutoresetMode::NextStep, None);
    v.reset(&seeded(2), None).unwrap();
    let e = v
        .configure(|env| {
            if env.padding == 0 {
                Err(NoPadding)
            } else {
                Ok(())
            }
        })
        .unwrap_err();
    assert_eq!(e.to_string(), "padding must be at least 1");
    v.step(&[0, 0]).unwrap();
    v.configure(|env| {
        env.padding = 2;
        Ok::<(), NoPadding>(())
    })
    .unwrap();
    assert_eq!(v.layout().row_len(), 5);
    assert!(matches!(v.step(&[0, 0]), Err(Error::NotReset)));
    assert!(matches!(
        v.reset(&[None, None], Some(&[true, false])),
        Err(Error::FirstResetMasked)
    ));
    v.reset(&[None, None], None).unwrap();
    // Each env kept its own state: episode 1 of its seed.
    assert_eq!(&v.obs()[5..10], [20.0, 1.0, 0.0, 0.0, 0.0]);
    let e = v
        .configure(|env| {
            env.padding = 1 << 40;
            Ok::<(), NoPadding>(())
        })
        .unwrap_err();
    assert!(matches!(e, Error::TooLarge { .. }), "{e}");
    assert_eq!(v.layout().row_len(), 5, "refused: nothing changed");
}

#[test]
fn every_thread_split_gives_the_same_numbers() {
    // Costly enough per env that 16 envs go to a pool of two threads or more.
    let run = |threads: Option<usize>| {
        let options = VecOptions {
            mode: AutoresetMode::SameStep,
            max_episode_steps: Some(5),
            num_threads: threads,
        };
        let mut v = VecEnv::new(Counter::new(50_000), 16, options).unwrap();
        v.reset(&seeded(16), None).unwrap();
        let mut trace = Vec::new();
        for t in 0..12usize {
            let actions: Vec<usize> = (0..16).map(|i| (i * 7 + t * 3) % 3).collect();
            v.step(&actions).unwrap();
            trace.push((
                v.obs().to_vec(),
                v.final_obs().to_vec(),
                v.lanes()
                    .iter()
                    .map(|l| (l.reward, l.terminated, l.truncated, l.info, l.ended))
                    .collect::<Vec<_>>(),
            ));
        }
        trace
    };
    let serial = run(Some(1));
    assert!(
        serial.iter().any(|(_, _, lanes)| lanes.iter().any(|l| l.4)),
        "episodes end"
    );
    assert_eq!(run(Some(2)), serial);
    assert_eq!(run(Some(3)), serial);
    assert_eq!(run(None), serial);
}

/// A continuous action: `[f32; 2]` in `[-1, 1]^2`.
#[derive(Debug, Clone)]
struct Square;

impl fmt::Display for Square {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("Box(-1.0, 1.0, (2,), float32)")
    }
}

impl Space for Square {
    type Item = [f32; 2];
    fn sample<R: Rng + ?Sized>(&self, _rng: &mut R) -> [f32; 2] {
        [0.0; 2]
    }
    fn contains(&self, x: &[f32; 2]) -> bool {
        x.iter().all(|v| (-1.0..=1.0).contains(v))
    }
}

/// Steers: its observation is a Tuple of the last action and the position it added up to.
#[derive(Debug, Clone)]
struct Steer {
    position: [f32; 2],
    last: [f32; 2],
    space: Unbounded<([f32; 2], [f32; 2])>,
}

impl Steer {
    fn new() -> Self {
        Steer {
            position: [0.0; 2],
            last: [0.0; 2],
            space: Unbounded(PhantomData),
        }
    }
}

impl Env for Steer {
    type Obs = ([f32; 2], [f32; 2]);
    type Action = [f32; 2];
    type ObsSpace = Unbounded<([f32; 2], [f32; 2])>;
    type ActSpace = Square;

    fn observation_space(&self) -> &Self::ObsSpace {
        &self.space
    }
    fn action_space(&self) -> &Square {
        &Square
    }
    fn reset(&mut self, _seed: Option<u64>) -> Self::Obs {
        *self = Steer::new();
        (self.last, self.position)
    }
    fn step(&mut self, action: [f32; 2]) -> rl_core::Result<Step<Self::Obs>> {
        self.last = action;
        self.position = [self.position[0] + action[0], self.position[1] + action[1]];
        Ok(Step {
            obs: (self.last, self.position),
            reward: -f64::from(self.position[0].abs()),
            terminated: self.position[0] >= 2.0,
            truncated: false,
        })
    }
}

impl BatchEnv for Steer {
    type Info = ();

    fn obs_layout(&self) -> ObsLayout {
        ObsLayout::Tuple(vec![vec![2], vec![2]])
    }
    fn write_obs(obs: &Self::Obs, row: &mut [f32]) {
        row[..2].copy_from_slice(&obs.0);
        row[2..].copy_from_slice(&obs.1);
    }
    fn info(&self) {}
    fn step_cost(&self) -> u64 {
        10
    }
    fn memory_bytes(&self) -> u64 {
        std::mem::size_of::<Self>() as u64
    }
}

#[test]
fn float_actions_and_tuple_observations_are_stepped_alike() {
    let options = VecOptions {
        mode: AutoresetMode::SameStep,
        ..VecOptions::default()
    };
    let mut v = VecEnv::new(Steer::new(), 2, options).unwrap();
    v.reset(&[None, None], None).unwrap();
    let e = v.step(&[[0.5, 0.0], [0.0, 1.5]]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "invalid action [0.0, 1.5] for env 1: the action space is Box(-1.0, 1.0, (2,), float32)"
    );
    v.step(&[[1.0, 0.25], [-1.0, 0.0]]).unwrap();
    assert_eq!(v.obs(), [1.0, 0.25, 1.0, 0.25, -1.0, 0.0, -1.0, 0.0]);
    v.step(&[[1.0, 0.25], [0.5, 0.0]]).unwrap();
    assert!(v.lanes()[0].terminated && v.lanes()[0].ended);
    assert_eq!(&v.final_obs()[..4], [1.0, 0.25, 2.0, 0.5]);
    assert_eq!(&v.obs()[..4], [0.0; 4], "reset within the step");
    assert_eq!(v.layout().spans(), [(0, 2), (2, 2)]);
}
