//! Gymnasium's vector-env contract in Rust: N copies of one env stepped together.
//!
//! [`VecEnv`] holds N envs of one type and steps them as Gymnasium 1.4.0's
//! `SyncVectorEnv` does, in each of its three [`AutoresetMode`]s, with Gymnasium's
//! `TimeLimit` per env (`max_episode_steps`), checking every action before any env moves.
//! It writes observations, rewards, flags and infos into buffers allocated once, which a
//! caller (the Python binding) hands on as they are. Batches of enough work step on a
//! rayon pool, each env writing only its own slice; small ones step on the calling thread.
//!
//! An env takes part by implementing [`BatchEnv`]: how its observation lies in the
//! buffers ([`ObsLayout`]: one Box, or a Dict or Tuple of them), its info, what a step
//! costs (for the thread split) and what an env takes in memory (for the budget). Actions
//! are the env's own type, so discrete (`usize`) and continuous (`[f32; 2]`) envs are
//! stepped alike.
//!
//! Every size is checked before it is allocated: the envs and their buffers together
//! against [`MAX_BYTES`], a pool's threads against [`MAX_THREADS`].

mod error;
mod layout;
mod vector;

use std::fmt;
use std::str::FromStr;

use rl_core::Env;

pub use error::{Error, Result};
pub use layout::ObsLayout;
pub use vector::{Lane, VecEnv, VecOptions};

/// The most memory the envs of one vector env and their buffers may take together:
/// 4 GiB. Four times what one highway env may take at its config's limits
/// (`env_highway::config::limits::MAX_ENV_BYTES`), beside an agent's 1 GiB, so that a
/// mistyped `num_envs` is refused at once instead of filling the machine's memory (or
/// aborting the process when the allocation fails).
pub const MAX_BYTES: u64 = 4 << 30;

/// The most threads a vector env's own pool may have: 1,024. More than any machine it
/// runs on has cores; the pool starts them all at once, each with its stack.
pub const MAX_THREADS: usize = 1024;

/// When an env whose episode ended is reset (Gymnasium's `AutoresetMode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AutoresetMode {
    /// On the next step, which returns the reset's observation and info, reward 0 and
    /// both flags false, and ignores the env's action (Gymnasium's default).
    #[default]
    NextStep,
    /// Within the step that ended it: the step returns the reset's observation and
    /// info, and the final observation and info beside them.
    SameStep,
    /// Never: the caller resets the envs it chooses (a reset mask); stepping an ended
    /// env before that is an error.
    Disabled,
}

impl FromStr for AutoresetMode {
    type Err = Error;

    /// Gymnasium's values (`next_step`) or its member names (`NextStep`).
    fn from_str(name: &str) -> Result<Self> {
        match name {
            "next_step" | "NextStep" => Ok(AutoresetMode::NextStep),
            "same_step" | "SameStep" => Ok(AutoresetMode::SameStep),
            "disabled" | "Disabled" => Ok(AutoresetMode::Disabled),
            other => Err(Error::UnknownMode(other.to_string())),
        }
    }
}

impl fmt::Display for AutoresetMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            AutoresetMode::NextStep => "next_step",
            AutoresetMode::SameStep => "same_step",
            AutoresetMode::Disabled => "disabled",
        })
    }
}

/// An env that a [`VecEnv`] can step: what it adds to [`Env`].
pub trait BatchEnv: Env + Clone + Send {
    /// What the env reports after a reset or a step besides the observation (Gymnasium's
    /// `info`), kept per env.
    type Info: Clone + Default + Send + fmt::Debug;

    /// Where one observation lies in a row of the buffers.
    fn obs_layout(&self) -> ObsLayout;

    /// Writes `obs` into `row`, of [`ObsLayout::row_len`] values, field after field.
    fn write_obs(obs: &Self::Obs, row: &mut [f32]);

    /// The info of the last reset or step.
    fn info(&self) -> Self::Info;

    /// About how long one step takes \[ns\], for the thread split (an estimate from the
    /// configuration: only its order of magnitude matters).
    fn step_cost(&self) -> u64;

    /// The most memory one env takes \[bytes\], itself and what it holds, for the budget.
    fn memory_bytes(&self) -> u64;
}

/// Bytes in binary units, for messages (`4.0 GiB`).
pub(crate) fn bytes(n: u128) -> String {
    const UNITS: [&str; 7] = ["KiB", "MiB", "GiB", "TiB", "PiB", "EiB", "ZiB"];
    if n < 1024 {
        return format!("{n} bytes");
    }
    let mut value = n as f64 / 1024.0;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    format!("{value:.1} {}", UNITS[unit])
}

/// Checks that `num_envs` envs of `per_env` bytes each (buffers included) fit in
/// [`MAX_BYTES`], before anything of theirs is allocated; also for vector envs of
/// their own layout (`env_cartpole::CartPoleVec`).
pub fn check_memory(num_envs: usize, per_env: u64) -> Result<()> {
    if num_envs == 0 {
        return Err(Error::NoEnvs);
    }
    let needed = num_envs as u128 * u128::from(per_env);
    if needed > u128::from(MAX_BYTES) {
        return Err(Error::TooLarge {
            what: "num_envs",
            num_envs,
            per_env,
            needed: bytes(needed),
            limit: bytes(u128::from(MAX_BYTES)),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn modes_read_gymnasium_names_and_refuse_others() {
        for mode in [
            AutoresetMode::NextStep,
            AutoresetMode::SameStep,
            AutoresetMode::Disabled,
        ] {
            assert_eq!(mode.to_string().parse::<AutoresetMode>().unwrap(), mode);
        }
        assert_eq!(
            "SameStep".parse::<AutoresetMode>().unwrap(),
            AutoresetMode::SameStep
        );
        let e = "next".parse::<AutoresetMode>().unwrap_err();
        assert_eq!(
            e.to_string(),
            "unknown autoreset_mode `next`; allowed: next_step, same_step, disabled"
        );
    }

    #[test]
    fn the_memory_budget_names_the_count_and_the_limit() {
        check_memory(1 << 20, 4096).unwrap();
        let e = check_memory(1_000_000_000, 42_272).unwrap_err();
        assert_eq!(
            e.to_string(),
            "num_envs 1000000000 would need 38.4 TiB (42272 bytes per env); the limit is 4.0 GiB in all"
        );
        assert!(check_memory(usize::MAX, u64::MAX).is_err());
        assert!(matches!(check_memory(0, 1), Err(Error::NoEnvs)));
        assert_eq!(bytes(1000), "1000 bytes");
    }
}
