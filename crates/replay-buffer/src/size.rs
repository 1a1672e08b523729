//! The memory a buffer takes once full, and the most it may take.

use std::fmt;

/// The most memory a replay buffer may take once full, priority trees included: 512 MiB.
///
/// Half of the 1 GiB a DQN agent may take in all (`agent_dqn::MAX_AGENT_BYTES`), so a
/// mistyped capacity is refused when the buffer is made, not hours into a run when it
/// fills the machine's memory. It holds Stable-Baselines3's default million transitions
/// of highway-v0's 25-float kinematics observations (214 MB, 247 MB with priorities).
pub const MAX_BYTES: Bytes = Bytes(512 << 20);

/// A size in bytes, displayed in binary units (`512 MiB`, or `1.5 GiB (1610612736 bytes)`
/// when the unit rounds it, so that a size just over a limit shows over it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct Bytes(pub u128);

impl fmt::Display for Bytes {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        const UNITS: [&str; 7] = ["KiB", "MiB", "GiB", "TiB", "PiB", "EiB", "ZiB"];
        if self.0 < 1024 {
            return write!(f, "{} bytes", self.0);
        }
        let mut value = self.0 as f64 / 1024.0;
        let mut unit = 0;
        while value >= 1024.0 && unit + 1 < UNITS.len() {
            value /= 1024.0;
            unit += 1;
        }
        if value.fract() == 0.0 {
            write!(f, "{value} {}", UNITS[unit])
        } else {
            write!(f, "{value:.1} {} ({} bytes)", UNITS[unit], self.0)
        }
    }
}

/// Bytes one stored transition takes: two observations of `obs_dim` `f32`s, the action
/// (`usize`), the reward (`f32`) and the two flags.
pub(crate) fn transition_bytes(obs_dim: usize) -> u128 {
    let obs = 2 * obs_dim as u128 * size_of::<f32>() as u128;
    obs + (size_of::<usize>() + size_of::<f32>() + 2 * size_of::<bool>()) as u128
}

/// Bytes the two priority trees of `capacity` leaves take: each `2 * leaves` `f64`s, the
/// leaves rounded up to a power of two.
pub(crate) fn trees_bytes(capacity: usize) -> u128 {
    let leaves = (capacity.max(1) as u128).next_power_of_two();
    2 * 2 * leaves * size_of::<f64>() as u128
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_read_in_binary_units() {
        assert_eq!(Bytes(1023).to_string(), "1023 bytes");
        assert_eq!(Bytes(1536).to_string(), "1.5 KiB (1536 bytes)");
        assert_eq!(MAX_BYTES.to_string(), "512 MiB");
        assert_eq!(Bytes(200 << 40).to_string(), "200 TiB");
        assert_eq!(
            Bytes((512 << 20) + 90).to_string(),
            "512.0 MiB (536871002 bytes)"
        );
    }
}
