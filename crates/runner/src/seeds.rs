//! Every seed the experiments derive, in one place, with wrapping arithmetic.
//!
//! A run is given one seed (`--seed`); training, validation and evaluation each draw
//! from seeds derived here, kept far apart so that no evaluation episode replays a
//! training one. All arithmetic wraps, so every `u64` is a valid `--seed` and a range
//! of seeds that passes `u64::MAX` continues from 0 instead of coming out empty. The
//! formulas are the ones the runs have always used, so the numbers stay as they were.

/// `count` consecutive seeds from `first`: `first`, `first + 1`, ... (wrapping).
pub fn consecutive(first: u64, count: usize) -> impl Iterator<Item = u64> + Clone {
    (0..count as u64).map(move |i| first.wrapping_add(i))
}

/// The reset seed of the `k`-th item of a sequence that starts at `first` (wrapping).
pub fn nth(first: u64, k: u64) -> u64 {
    first.wrapping_add(k)
}

/// Where one training run of a DQN draws from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TrainSeeds {
    /// The agent's seed: its network's initialisation and its own draws.
    pub agent: u64,
    /// The seed of the generator the training loop passes to the agent.
    pub generator: u64,
    /// Training episode `k` resets from `nth(first_episode, k)`.
    pub first_episode: u64,
}

impl TrainSeeds {
    /// A highway run's seed: the loop's generator from `seed + 0x5eed`, episodes from
    /// `seed * 1,000,003`.
    pub fn highway(seed: u64) -> Self {
        TrainSeeds {
            agent: seed,
            generator: seed.wrapping_add(0x5eed),
            first_episode: seed.wrapping_mul(1_000_003),
        }
    }

    /// The CartPole run's seed: the loop's generator from the seed itself, episodes from
    /// `seed * 10,007`.
    pub fn cartpole(seed: u64) -> Self {
        TrainSeeds {
            agent: seed,
            generator: seed,
            first_episode: seed.wrapping_mul(10_007),
        }
    }

    /// The reset seed of training episode `k`.
    pub fn episode(&self, k: u64) -> u64 {
        nth(self.first_episode, k)
    }

    /// The seed of the generator of training episode `k` where episodes are played on
    /// many threads at once, each with a generator of its own (imitation's collection):
    /// the loop's generator's seed plus `k * 0x9e37_79b9`.
    pub fn episode_generator(&self, k: u64) -> u64 {
        self.generator.wrapping_add(k.wrapping_mul(0x9e37_79b9))
    }
}

/// Taxi: the training generator, the evaluation generator and the first evaluation episode.
pub fn taxi(seed: u64) -> (u64, u64, u64) {
    (
        seed,
        seed.wrapping_add(1),
        seed.wrapping_mul(1_000_003).wrapping_add(1_000_000),
    )
}

/// CartPole: the first episode of the early-stop check made after training episode
/// `episode` (0-based).
pub fn cartpole_check(seed: u64, episode: u64) -> u64 {
    seed.wrapping_mul(7_919)
        .wrapping_add(episode.wrapping_mul(1_000))
        .wrapping_add(1_000_000)
}

/// CartPole: the first episode of the final greedy evaluation.
pub fn cartpole_eval(seed: u64) -> u64 {
    seed.wrapping_mul(1_000_003).wrapping_add(2_000_000_000)
}

/// Highway: the first validation episode of training seed `seed`.
pub fn highway_validation(seed: u64) -> u64 {
    seed.wrapping_mul(10_000).wrapping_add(2_000_000_000)
}

/// Highway: the first evaluation episode of training seed `seed` (also its generator's seed).
pub fn highway_eval(seed: u64) -> u64 {
    seed.wrapping_mul(100_000).wrapping_add(3_000_000_000)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_seeds_in_use_keep_their_values() {
        // The values every earlier run used: changing one changes every result.
        assert_eq!(TrainSeeds::highway(2).generator, 2 + 0x5eed);
        assert_eq!(TrainSeeds::highway(2).episode(7), 2 * 1_000_003 + 7);
        assert_eq!(
            TrainSeeds::highway(2).episode_generator(3),
            2 + 0x5eed + 3 * 0x9e37_79b9
        );
        assert_eq!(TrainSeeds::cartpole(3).episode(5), 3 * 10_007 + 5);
        assert_eq!(taxi(4), (4, 5, 4 * 1_000_003 + 1_000_000));
        assert_eq!(cartpole_check(1, 20), 1_000_000 + 7_919 + 20_000);
        assert_eq!(cartpole_eval(1), 2_000_000_000 + 1_000_003);
        assert_eq!(highway_validation(1), 2_000_010_000);
        assert_eq!(highway_eval(2), 3_000_200_000);
    }

    #[test]
    fn the_largest_seed_wraps_instead_of_overflowing_and_ranges_are_never_empty() {
        let max = u64::MAX;
        let seeds: Vec<u64> = consecutive(max, 3).collect();
        assert_eq!(seeds, vec![max, 0, 1]);
        assert_eq!(nth(max, 2), 1);
        for f in [cartpole_eval, highway_validation, highway_eval] {
            f(max);
        }
        cartpole_check(max, max);
        TrainSeeds::highway(max).episode(max);
        TrainSeeds::highway(max).episode_generator(max);
        TrainSeeds::cartpole(max).episode(max);
        assert_eq!(taxi(max).1, 0);
    }
}
