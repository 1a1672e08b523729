//! The vector-env target: a `vec_env::VecEnv` of highway envs against the same envs stepped
//! one by one as Gymnasium's `SyncVectorEnv` steps them, under arbitrary modes, time
//! limits, seeds, reset masks and actions.

use env_highway::{HighwayConfig, HighwayEnv};
use rl_core::{Discrete, Env};
use vec_env::{AutoresetMode, BatchEnv, VecEnv, VecOptions};

use crate::Bytes;

/// The most envs of one input.
const MAX_ENVS: usize = 4;
/// The most calls (resets and steps) of one input.
const MAX_CALLS: usize = 40;
/// The most vehicles of the target's scenes, so that one input stays fast.
const MAX_VEHICLES: usize = 12;

/// N single envs driven as Gymnasium 1.4.0's `SyncVectorEnv` drives its envs (each in
/// a `TimeLimit`), written out plainly: the reference the vector env is held to.
#[derive(Debug)]
pub struct SyncReference<E: BatchEnv> {
    envs: Vec<E>,
    mode: AutoresetMode,
    limit: Option<u64>,
    elapsed: Vec<u64>,
    /// `SyncVectorEnv._autoreset_envs`: the last step ended the env's episode.
    autoreset: Vec<bool>,
    /// Per env: observation, reward, terminated, truncated, info, and the final
    /// observation and info when a `SAME_STEP` step reset it.
    pub results: Vec<EnvResult<E>>,
}

/// What one env returned in the last call of a [`SyncReference`].
#[derive(Debug, Clone)]
pub struct EnvResult<E: BatchEnv> {
    /// The observation, as the vector env writes it into a row.
    pub obs: Vec<f32>,
    /// The reward.
    pub reward: f64,
    /// The episode terminated.
    pub terminated: bool,
    /// The episode was truncated.
    pub truncated: bool,
    /// The info of the step or of the reset.
    pub info: E::Info,
    /// `SAME_STEP`: the final observation and info of the episode that ended.
    pub last: Option<(Vec<f32>, E::Info)>,
}

fn row<E: BatchEnv>(env: &E, obs: &E::Obs) -> Vec<f32> {
    let mut row = vec![0.0; env.obs_layout().row_len()];
    E::write_obs(obs, &mut row);
    row
}

impl<E: BatchEnv> SyncReference<E> {
    /// `num_envs` copies of `env`.
    pub fn new(env: E, num_envs: usize, mode: AutoresetMode, limit: Option<u64>) -> Self {
        let results = (0..num_envs)
            .map(|_| EnvResult {
                obs: Vec::new(),
                reward: 0.0,
                terminated: false,
                truncated: false,
                info: E::Info::default(),
                last: None,
            })
            .collect();
        SyncReference {
            envs: vec![env; num_envs],
            mode,
            limit,
            elapsed: vec![0; num_envs],
            autoreset: vec![false; num_envs],
            results,
        }
    }

    fn reset_one(&mut self, i: usize, seed: Option<u64>) -> (Vec<f32>, E::Info) {
        let obs = self.envs[i].reset(seed);
        self.elapsed[i] = 0;
        (row(&self.envs[i], &obs), self.envs[i].info())
    }

    /// `SyncVectorEnv.reset(seed=seeds, options={"reset_mask": mask})`.
    pub fn reset(&mut self, seeds: &[Option<u64>], mask: &[bool]) {
        for i in 0..self.envs.len() {
            if mask[i] {
                self.autoreset[i] = false;
                let (obs, info) = self.reset_one(i, seeds[i]);
                self.results[i] = EnvResult {
                    obs,
                    reward: 0.0,
                    terminated: false,
                    truncated: false,
                    info,
                    last: None,
                };
            }
        }
    }

    /// `SyncVectorEnv.step(actions)`; every action legal.
    pub fn step(&mut self, actions: &[E::Action]) {
        for (i, &action) in actions.iter().enumerate() {
            if self.mode == AutoresetMode::NextStep && self.autoreset[i] {
                let (obs, info) = self.reset_one(i, None);
                self.results[i] = EnvResult {
                    obs,
                    reward: 0.0,
                    terminated: false,
                    truncated: false,
                    info,
                    last: None,
                };
                // Its flags are now false, so `_autoreset_envs` is too.
                self.autoreset[i] = false;
                continue;
            }
            let step = self.envs[i].step(action).expect("a legal action");
            // Gymnasium's `TimeLimit`.
            self.elapsed[i] += 1;
            let truncated = step.truncated || self.limit.is_some_and(|l| self.elapsed[i] >= l);
            let mut result = EnvResult {
                obs: row(&self.envs[i], &step.obs),
                reward: step.reward,
                terminated: step.terminated,
                truncated,
                info: self.envs[i].info(),
                last: None,
            };
            if self.mode == AutoresetMode::SameStep && (step.terminated || truncated) {
                let (obs, info) = self.reset_one(i, None);
                let last_obs = std::mem::replace(&mut result.obs, obs);
                let last_info = std::mem::replace(&mut result.info, info);
                result.last = Some((last_obs, last_info));
            }
            self.autoreset[i] = result.terminated || result.truncated;
            self.results[i] = result;
        }
    }

    /// The envs whose last step ended their episode (`_autoreset_envs`).
    pub fn autoreset(&self) -> &[bool] {
        &self.autoreset
    }
}

/// Asserts that the vector env's buffers hold what the reference's envs returned.
pub fn assert_same<E>(vector: &VecEnv<E>, reference: &SyncReference<E>, call: usize)
where
    E: BatchEnv<Action = usize, ActSpace = Discrete>,
    E::Info: PartialEq,
{
    let row_len = vector.layout().row_len();
    for (i, (lane, want)) in vector.lanes().iter().zip(&reference.results).enumerate() {
        let at = i * row_len..(i + 1) * row_len;
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            bits(&vector.obs()[at.clone()]),
            bits(&want.obs),
            "call {call}, env {i}: obs"
        );
        assert_eq!(
            lane.reward.to_bits(),
            want.reward.to_bits(),
            "call {call}, env {i}: reward"
        );
        assert_eq!(
            lane.terminated, want.terminated,
            "call {call}, env {i}: terminated"
        );
        assert_eq!(
            lane.truncated, want.truncated,
            "call {call}, env {i}: truncated"
        );
        assert_eq!(lane.info, want.info, "call {call}, env {i}: info");
        assert_eq!(
            lane.ended,
            want.last.is_some(),
            "call {call}, env {i}: ended"
        );
        if let Some((obs, info)) = &want.last {
            assert_eq!(
                bits(&vector.final_obs()[at]),
                bits(obs),
                "call {call}, env {i}: final obs"
            );
            assert_eq!(&lane.final_info, info, "call {call}, env {i}: final info");
        }
    }
}

/// What one input of [`vec_env_compare`] went through, so that a test can see it reached
/// episode ends, masked resets and refusals.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Coverage {
    /// Steps taken by both.
    pub steps: usize,
    /// Episode ends among them, over all envs.
    pub ends: usize,
    /// Resets of some envs only.
    pub masked_resets: usize,
    /// Calls the vector env refused for an illegal action or an empty mask (each
    /// refusal checked to be the right one).
    pub refused: usize,
    /// Steps it refused because an ended env was not reset (autoreset disabled).
    pub refused_ended: usize,
}

/// The body of the `vec_env_step` target; see [`vec_env_compare`].
pub fn vec_env_step(data: &[u8]) {
    vec_env_compare(data);
}

/// Reads a mode, a number of envs, a time limit, a thread count and a highway setting,
/// then calls: a byte of 255 resets (per-env seeds or none, and a mask), any other steps
/// with one action byte per env (now and then one out of range). After each call the
/// vector env and the reference agree bit for bit, or the vector env refused exactly what
/// it must (an illegal action, a step of an ended env with autoreset disabled, an
/// empty mask), leaving every env as it was.
pub fn vec_env_compare(data: &[u8]) -> Coverage {
    let mut b = Bytes::new(data);
    let flags = b.u8();
    let mode = [
        AutoresetMode::NextStep,
        AutoresetMode::SameStep,
        AutoresetMode::Disabled,
    ][(flags % 3) as usize];
    let n = 1 + (b.u8() as usize) % MAX_ENVS;
    let limit = match b.u8() % 10 {
        0 => None,
        k => Some(u64::from(k)),
    };
    let threads = match (flags >> 2) & 3 {
        0 => None,
        k => Some(usize::from(k)),
    };
    let mut config = if flags & 16 == 0 {
        HighwayConfig::highway_fast_v0()
    } else {
        HighwayConfig::highway_v0()
    };
    config.vehicles_count = (b.u8() as usize) % (MAX_VEHICLES + 1);
    config.lanes_count = 1 + (b.u8() % 4) as usize;
    let env = HighwayEnv::new(config).expect("a preset with fewer vehicles builds");
    let options = VecOptions {
        mode,
        max_episode_steps: limit,
        num_threads: threads,
    };
    let mut vector = VecEnv::new(env.clone(), n, options).expect("a small vector env");
    let mut reference = SyncReference::new(env, n, mode, limit);
    let n_actions = vector.envs()[0].action_space().n;
    let mut coverage = Coverage::default();
    // The first reset is of every env, seeded.
    let seed = b.u64();
    let seeds: Vec<Option<u64>> = (0..n as u64).map(|i| Some(seed.wrapping_add(i))).collect();
    vector.reset(&seeds, None).expect("a full reset");
    reference.reset(&seeds, &vec![true; n]);
    assert_same(&vector, &reference, 0);
    for call in 1..=MAX_CALLS {
        if b.is_empty() {
            break;
        }
        let op = b.u8();
        if op == u8::MAX {
            let (seed_bits, mask_bits) = (b.u8(), b.u8());
            let seeds: Vec<Option<u64>> = (0..n)
                .map(|i| (seed_bits >> i & 1 == 1).then(|| u64::from(b.u8())))
                .collect();
            // Mostly every env, now and then some of them, or none.
            let mask: Vec<bool> = (0..n)
                .map(|i| mask_bits & 0x80 == 0 || mask_bits >> i & 1 == 1)
                .collect();
            let result = vector.reset(&seeds, Some(&mask));
            if !mask.contains(&true) {
                assert!(
                    matches!(result, Err(vec_env::Error::EmptyMask)),
                    "{result:?}"
                );
                coverage.refused += 1;
            } else {
                result.expect("a reset of some envs");
                reference.reset(&seeds, &mask);
                coverage.masked_resets += usize::from(!mask.iter().all(|&m| m));
            }
        } else {
            let actions: Vec<usize> = (0..n).map(|_| b.u8() as usize % (n_actions + 1)).collect();
            let illegal = actions.iter().position(|&a| a >= n_actions);
            let stuck = reference.autoreset().iter().position(|&e| e);
            match vector.step(&actions) {
                Err(vec_env::Error::InvalidAction { index, .. }) => {
                    assert_eq!(Some(index), illegal, "actions {actions:?}");
                    coverage.refused += 1;
                }
                Err(vec_env::Error::EpisodeEnded { index }) => {
                    assert_eq!(illegal, None, "an illegal action is refused first");
                    assert_eq!(mode, AutoresetMode::Disabled);
                    assert_eq!(Some(index), stuck);
                    coverage.refused_ended += 1;
                }
                Err(e) => panic!("call {call}: actions {actions:?} refused: {e}"),
                Ok(()) => {
                    assert_eq!(illegal, None, "actions {actions:?} accepted");
                    assert!(
                        mode != AutoresetMode::Disabled || stuck.is_none(),
                        "a step of an ended env accepted with autoreset disabled"
                    );
                    reference.step(&actions);
                    coverage.steps += 1;
                    coverage.ends += reference.autoreset().iter().filter(|&&e| e).count();
                }
            }
        }
        assert_same(&vector, &reference, call);
    }
    coverage
}
