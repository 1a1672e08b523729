//! Property tests of the replay buffers: ring semantics, sampling support, sum-tree totals, priority frequencies.

use proptest::prelude::*;
use replay_buffer::{
    Batch, Error, PrioritizedReplayBuffer, PrioritySampling, ReplayBuffer, ReplayParts, SumTree,
    Transition,
};
use rl_core::rng_from_seed;

/// The observation of the `k`-th pushed transition: it encodes `k`, so a row tells which push it came from.
fn obs_of(k: usize, dim: usize) -> Vec<f32> {
    (0..dim).map(|j| (k * dim + j) as f32).collect()
}

fn fill(buffer: &mut ReplayBuffer, pushes: usize) {
    let dim = buffer.obs_dim();
    for k in 0..pushes {
        let next = obs_of(k + 1, dim);
        buffer
            .push(Transition {
                obs: &obs_of(k, dim),
                action: k % 3,
                reward: k as f32,
                next_obs: &next,
                terminated: k % 5 == 0,
                truncated: k % 7 == 0,
            })
            .unwrap();
    }
}

proptest! {
    #[test]
    fn ring_keeps_the_newest_capacity_items(capacity in 1usize..40, dim in 1usize..6, pushes in 0usize..150) {
        let mut buffer = ReplayBuffer::new(capacity, dim).unwrap();
        fill(&mut buffer, pushes);
        prop_assert_eq!(buffer.len(), pushes.min(capacity));
        prop_assert_eq!(buffer.capacity(), capacity);
        // Exactly the last min(pushes, capacity) pushes are stored, each once, in slot k % capacity.
        let first_kept = pushes.saturating_sub(capacity);
        for k in first_kept..pushes {
            let t = buffer.get(k % capacity).unwrap();
            prop_assert_eq!(t.obs, &obs_of(k, dim)[..]);
            prop_assert_eq!(t.next_obs, &obs_of(k + 1, dim)[..]);
            prop_assert_eq!(t.reward, k as f32);
            prop_assert_eq!(t.action, k % 3);
            prop_assert_eq!(t.terminated, k % 5 == 0);
            prop_assert_eq!(t.truncated, k % 7 == 0);
        }
        prop_assert!(buffer.get(buffer.len()).is_none());
    }

    #[test]
    fn uniform_samples_only_stored_items(capacity in 1usize..40, dim in 1usize..6, pushes in 1usize..150, batch_size in 1usize..70, seed in any::<u64>()) {
        let mut buffer = ReplayBuffer::new(capacity, dim).unwrap();
        fill(&mut buffer, pushes);
        let mut batch = Batch::new(batch_size, dim);
        let mut rng = rng_from_seed(seed);
        buffer.sample_into(&mut batch, batch_size, &mut rng).unwrap();
        prop_assert_eq!(batch.len(), batch_size);
        prop_assert_eq!(batch.obs.len(), batch_size * dim);
        let first_kept = pushes.saturating_sub(capacity);
        for (row, &slot) in batch.indices.iter().enumerate() {
            let k = batch.obs[row * dim] as usize / dim;
            prop_assert!(k >= first_kept && k < pushes, "row {} came from push {} not stored", row, k);
            prop_assert_eq!(k % capacity, slot);
            prop_assert_eq!(&batch.next_obs[row * dim..(row + 1) * dim], &obs_of(k + 1, dim)[..]);
            prop_assert_eq!(batch.rewards[row], k as f32);
            prop_assert_eq!(batch.dones[row], if k.is_multiple_of(5) { 1.0 } else { 0.0 });
            prop_assert_eq!(batch.weights[row], 1.0);
        }
    }

    #[test]
    fn prioritized_samples_only_stored_items(capacity in 1usize..40, pushes in 1usize..150, seed in any::<u64>(), stratified in any::<bool>()) {
        let dim = 2;
        let sampling = if stratified { PrioritySampling::Stratified } else { PrioritySampling::Independent };
        let mut buffer = PrioritizedReplayBuffer::new(capacity, dim, 0.6, 1e-6).unwrap().with_sampling(sampling);
        let mut rng = rng_from_seed(seed);
        let mut batch = Batch::new(16, dim);
        for k in 0..pushes {
            let (obs, next_obs) = (obs_of(k, dim), obs_of(k + 1, dim));
            let transition = Transition { obs: &obs, action: 0, reward: k as f32, next_obs: &next_obs, terminated: false, truncated: false };
            buffer.push(transition).unwrap();
            if k % 4 == 3 {
                buffer.sample_into(&mut batch, 16, 0.4, &mut rng).unwrap();
                let errors: Vec<f32> = batch.indices.iter().map(|&i| (i % 7) as f32 - 3.0).collect();
                let indices = batch.indices.clone();
                buffer.update_priorities(&indices, &errors).unwrap();
            }
        }
        buffer.sample_into(&mut batch, 16, 1.0, &mut rng).unwrap();
        let first_kept = pushes.saturating_sub(capacity);
        for (row, &slot) in batch.indices.iter().enumerate() {
            let k = batch.rewards[row] as usize;
            prop_assert!(k >= first_kept && k < pushes);
            prop_assert_eq!(slot, k % capacity);
            prop_assert!(buffer.scaled_priority(slot) > 0.0);
            prop_assert!(batch.weights[row] > 0.0 && batch.weights[row] <= 1.0 + 1e-6);
        }
    }

    #[test]
    fn sum_tree_total_is_the_sum_of_leaves(capacity in 1usize..100, updates in prop::collection::vec((0usize..100, 0.0f64..10.0), 0..300)) {
        let mut tree = SumTree::new(capacity);
        let mut leaves = vec![0.0; capacity];
        for (index, value) in updates {
            let index = index % capacity;
            tree.set(index, value);
            leaves[index] = value;
        }
        let expected: f64 = leaves.iter().sum();
        prop_assert!((tree.total() - expected).abs() <= 1e-9 * (1.0 + expected));
        for (i, &v) in leaves.iter().enumerate() {
            prop_assert_eq!(tree.get(i), v);
        }
    }

    #[test]
    fn prioritized_totals_track_updates(capacity in 1usize..60, errors in prop::collection::vec(-5.0f32..5.0, 1..200)) {
        let mut buffer = PrioritizedReplayBuffer::new(capacity, 1, 0.6, 1e-6).unwrap();
        for k in 0..capacity.min(errors.len()) {
            let transition = Transition { obs: &[k as f32], action: 0, reward: 0.0, next_obs: &[0.0], terminated: false, truncated: false };
            buffer.push(transition).unwrap();
        }
        let n = buffer.len();
        let indices: Vec<usize> = (0..errors.len()).map(|i| i % n).collect();
        buffer.update_priorities(&indices, &errors).unwrap();
        let mut expected = vec![1.0f64; n];
        for (&i, &e) in indices.iter().zip(&errors) {
            expected[i] = (f64::from(e.abs()) + 1e-6).powf(0.6);
        }
        let total: f64 = expected.iter().sum();
        let min = expected.iter().cloned().fold(f64::INFINITY, f64::min);
        prop_assert!((buffer.total_priority() - total).abs() <= 1e-9 * (1.0 + total));
        prop_assert!((buffer.min_priority() - min).abs() <= 1e-12);
    }

    #[test]
    fn parts_round_trip(capacity in 1usize..30, pushes in 0usize..80) {
        let mut buffer = ReplayBuffer::new(capacity, 3).unwrap();
        fill(&mut buffer, pushes);
        let rebuilt = ReplayBuffer::from_parts(buffer.to_parts()).unwrap();
        prop_assert_eq!(rebuilt, buffer);
    }
}

/// Pearson's chi-square statistic of observed counts against expected probabilities.
fn chi_square(counts: &[usize], probabilities: &[f64]) -> f64 {
    let n: usize = counts.iter().sum();
    counts
        .iter()
        .zip(probabilities)
        .map(|(&c, &p)| {
            let e = p * n as f64;
            (c as f64 - e).powi(2) / e
        })
        .sum()
}

/// Sampling frequencies follow `p^alpha / sum p^alpha`: a chi-square test at
/// a generous threshold (7 degrees of freedom, the 0.999 quantile is 24.3);
/// the check against uniform frequencies shows that the test can fail.
#[test]
fn priorities_set_sampling_frequencies() {
    let td_errors = [0.1f32, 0.5, 1.0, 2.0, 3.0, 4.0, 6.0, 8.0];
    for sampling in [PrioritySampling::Independent, PrioritySampling::Stratified] {
        let mut buffer = PrioritizedReplayBuffer::new(8, 1, 0.6, 1e-6)
            .unwrap()
            .with_sampling(sampling);
        for k in 0..8 {
            buffer
                .push(Transition {
                    obs: &[k as f32],
                    action: 0,
                    reward: 0.0,
                    next_obs: &[0.0],
                    terminated: false,
                    truncated: false,
                })
                .unwrap();
        }
        let indices: Vec<usize> = (0..8).collect();
        buffer.update_priorities(&indices, &td_errors).unwrap();
        let scaled: Vec<f64> = td_errors
            .iter()
            .map(|&e| (f64::from(e) + 1e-6).powf(0.6))
            .collect();
        let total: f64 = scaled.iter().sum();
        let probabilities: Vec<f64> = scaled.iter().map(|s| s / total).collect();

        let mut counts = [0usize; 8];
        let mut rng = rng_from_seed(11);
        let mut batch = Batch::new(32, 1);
        for _ in 0..1000 {
            buffer.sample_into(&mut batch, 32, 0.4, &mut rng).unwrap();
            for &i in &batch.indices {
                counts[i] += 1;
            }
        }
        let fit = chi_square(&counts, &probabilities);
        assert!(
            fit < 24.3,
            "{sampling:?}: chi-square {fit} for counts {counts:?}"
        );
        let uniform = chi_square(&counts, &[0.125; 8]);
        assert!(
            uniform > 24.3,
            "uniform frequencies should not fit: {uniform}"
        );
    }
}

/// Importance weights by hand: two transitions with priorities 1 and 3, alpha 1, beta 1.
#[test]
fn importance_weights_by_hand() {
    let mut buffer = PrioritizedReplayBuffer::new(2, 1, 1.0, 1e-6).unwrap();
    buffer
        .push(Transition {
            obs: &[0.0],
            action: 0,
            reward: 0.0,
            next_obs: &[0.0],
            terminated: false,
            truncated: false,
        })
        .unwrap();
    buffer
        .push(Transition {
            obs: &[1.0],
            action: 0,
            reward: 0.0,
            next_obs: &[0.0],
            terminated: false,
            truncated: false,
        })
        .unwrap();
    buffer
        .update_priorities(&[0, 1], &[1.0 - 1e-6, 3.0 - 1e-6])
        .unwrap();
    // P = [1/4, 3/4]; (N P)^-1 = [2, 2/3]; normalised by the max weight 2: [1, 1/3].
    let mut batch = Batch::new(64, 1);
    let mut rng = rng_from_seed(3);
    buffer.sample_into(&mut batch, 64, 1.0, &mut rng).unwrap();
    for (&i, &w) in batch.indices.iter().zip(&batch.weights) {
        let expected = if i == 0 { 1.0 } else { 1.0 / 3.0 };
        assert!((w - expected).abs() < 1e-5, "slot {i}: weight {w}");
    }
    assert!(batch.indices.contains(&0) && batch.indices.contains(&1));
    assert!((buffer.max_priority() - 3.0).abs() < 1e-5);
}

#[test]
fn new_transitions_get_the_max_priority() {
    let mut buffer = PrioritizedReplayBuffer::new(4, 1, 0.6, 1e-6).unwrap();
    buffer
        .push(Transition {
            obs: &[0.0],
            action: 0,
            reward: 0.0,
            next_obs: &[0.0],
            terminated: false,
            truncated: false,
        })
        .unwrap();
    buffer.update_priorities(&[0], &[5.0]).unwrap();
    let slot = buffer
        .push(Transition {
            obs: &[1.0],
            action: 0,
            reward: 0.0,
            next_obs: &[0.0],
            terminated: false,
            truncated: false,
        })
        .unwrap();
    let expected = (5.0f64 + 1e-6).powf(0.6);
    assert!((buffer.scaled_priority(slot) - expected).abs() < 1e-9);
}

#[test]
fn bad_input_is_an_error() {
    let mut buffer = ReplayBuffer::new(4, 3).unwrap();
    let err = buffer
        .push(Transition {
            obs: &[0.0; 2],
            action: 0,
            reward: 0.0,
            next_obs: &[0.0; 3],
            terminated: false,
            truncated: false,
        })
        .unwrap_err();
    assert_eq!(
        err,
        Error::ObsLength {
            field: "obs",
            expected: 3,
            got: 2
        }
    );
    assert!(err.to_string().contains("dimension 3"));
    let mut batch = Batch::default();
    let mut rng = rng_from_seed(0);
    assert_eq!(
        buffer.sample_into(&mut batch, 4, &mut rng),
        Err(Error::Empty)
    );
    assert!(ReplayBuffer::new(0, 3).is_err());
    assert!(PrioritizedReplayBuffer::new(4, 3, -1.0, 1e-6).is_err());
    assert!(PrioritizedReplayBuffer::new(4, 3, 0.6, 0.0).is_err());

    let mut prioritized = PrioritizedReplayBuffer::new(4, 1, 0.6, 1e-6).unwrap();
    prioritized
        .push(Transition {
            obs: &[0.0],
            action: 0,
            reward: 0.0,
            next_obs: &[0.0],
            terminated: false,
            truncated: false,
        })
        .unwrap();
    assert_eq!(
        prioritized.update_priorities(&[1], &[1.0]),
        Err(Error::IndexOutOfRange { index: 1, len: 1 })
    );
    assert!(prioritized.update_priorities(&[0], &[f32::NAN]).is_err());
    assert!(prioritized.update_priorities(&[0, 0], &[1.0]).is_err());
    assert!(
        prioritized
            .sample_into(&mut batch, 2, 1.5, &mut rng)
            .is_err()
    );

    let broken = ReplayParts {
        capacity: 4,
        obs_dim: 1,
        position: 1,
        obs: vec![0.0],
        next_obs: vec![],
        actions: vec![0],
        rewards: vec![0.0],
        terminated: vec![false],
        truncated: vec![false],
    };
    let message = ReplayBuffer::from_parts(broken).unwrap_err().to_string();
    assert!(message.contains("next_obs"), "{message}");
}

#[test]
fn prioritized_parts_round_trip() {
    let mut buffer = PrioritizedReplayBuffer::new(5, 2, 0.6, 1e-6).unwrap();
    for k in 0..7 {
        buffer
            .push(Transition {
                obs: &obs_of(k, 2),
                action: k,
                reward: k as f32,
                next_obs: &obs_of(k + 1, 2),
                terminated: false,
                truncated: true,
            })
            .unwrap();
    }
    buffer.update_priorities(&[0, 3], &[2.0, 0.25]).unwrap();
    let rebuilt = PrioritizedReplayBuffer::from_parts(buffer.to_parts()).unwrap();
    assert_eq!(rebuilt.buffer(), buffer.buffer());
    for slot in 0..5 {
        assert!((rebuilt.scaled_priority(slot) - buffer.scaled_priority(slot)).abs() < 1e-12);
    }
    assert_eq!(rebuilt.max_priority(), buffer.max_priority());
}

/// A fixed seed gives fixed draws, so that a change in sampling is a visible decision.
#[test]
fn uniform_sampling_is_value_stable() {
    let mut buffer = ReplayBuffer::new(10, 1).unwrap();
    fill(&mut buffer, 10);
    let mut batch = Batch::new(6, 1);
    let mut rng = rng_from_seed(42);
    buffer.sample_into(&mut batch, 6, &mut rng).unwrap();
    let again = {
        let mut rng = rng_from_seed(42);
        let mut b = Batch::new(6, 1);
        buffer.sample_into(&mut b, 6, &mut rng).unwrap();
        b
    };
    assert_eq!(batch, again);
    assert_eq!(batch.indices, PINNED_INDICES);
}

/// The slots seed 42 draws from a buffer of 10 (ChaCha8, rand 0.10 `random_range`).
const PINNED_INDICES: [usize; 6] = [2, 6, 1, 9, 7, 4];

/// The largest capacity whose full buffer fits in `MAX_BYTES` is taken, the next one
/// refused with both sizes: two observations of `dim` floats, an action, a reward and
/// two flags per transition, and for prioritized replay two trees of `2 * leaves` floats.
#[test]
fn a_capacity_just_over_the_memory_limit_is_refused_with_the_sizes() {
    let limit = replay_buffer::MAX_BYTES.0;
    let dim = 25;
    let per_transition = 2 * dim as u128 * 4 + 8 + 4 + 2;
    let largest = (limit / per_transition) as usize;
    assert!(ReplayBuffer::new(largest, dim).is_ok());
    let err = ReplayBuffer::new(largest + 1, dim).unwrap_err();
    assert!(matches!(err, Error::TooLarge { .. }));
    let needed = (largest as u128 + 1) * per_transition;
    assert_eq!(
        err.to_string(),
        format!(
            "capacity: {} transitions of 2 x 25 f32 would need 512.0 MiB ({needed} bytes); the limit is 512 MiB",
            largest + 1
        )
    );

    let dim = 1000;
    let per_transition = 2 * dim as u128 * 4 + 8 + 4 + 2;
    let prioritized_bytes = |capacity: usize| {
        capacity as u128 * per_transition + 32 * (capacity as u128).next_power_of_two()
    };
    let largest = (1..)
        .map(|k| k * 1000)
        .take_while(|&c| prioritized_bytes(c) <= limit)
        .last()
        .unwrap();
    let largest = (largest..)
        .take_while(|&c| prioritized_bytes(c) <= limit)
        .last()
        .unwrap();
    assert!(PrioritizedReplayBuffer::new(largest, dim, 0.6, 1e-6).is_ok());
    let err = PrioritizedReplayBuffer::new(largest + 1, dim, 0.6, 1e-6)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains(&format!(
            "{} transitions of 2 x 1000 f32 with priority trees would need",
            largest + 1
        )) && err.contains(&format!("({} bytes)", prioritized_bytes(largest + 1)))
            && err.ends_with("the limit is 512 MiB"),
        "{err}"
    );
    // An absurd capacity is refused too, without overflowing.
    assert!(ReplayBuffer::new(usize::MAX, usize::MAX).is_err());
}

#[test]
fn a_nan_or_infinite_transition_is_refused_and_nothing_is_stored() {
    let mut buffer = ReplayBuffer::new(4, 2).unwrap();
    let err = buffer
        .push(Transition {
            obs: &[0.0, f32::NAN],
            action: 0,
            reward: 1.0,
            next_obs: &[0.0, 0.0],
            terminated: false,
            truncated: false,
        })
        .unwrap_err();
    assert_eq!(
        err.to_string(),
        "obs[1] = NaN is not finite: a replay buffer stores finite numbers"
    );
    let err = buffer
        .push(Transition {
            obs: &[0.0, 0.0],
            action: 0,
            reward: f32::INFINITY,
            next_obs: &[0.0, 0.0],
            terminated: false,
            truncated: false,
        })
        .unwrap_err();
    assert_eq!(
        err,
        Error::NonFinite {
            field: "reward",
            index: 0,
            value: f32::INFINITY
        }
    );
    assert!(
        buffer
            .push(Transition {
                obs: &[0.0, 0.0],
                action: 0,
                reward: 1.0,
                next_obs: &[f32::NEG_INFINITY, 0.0],
                terminated: false,
                truncated: false
            })
            .is_err()
    );
    assert!(buffer.is_empty());

    // Nor do parts holding one rebuild a buffer.
    buffer
        .push(Transition {
            obs: &[0.0, 0.0],
            action: 0,
            reward: 1.0,
            next_obs: &[0.0, 0.0],
            terminated: false,
            truncated: false,
        })
        .unwrap();
    let mut parts = buffer.to_parts();
    parts.next_obs[1] = f32::NAN;
    let err = ReplayBuffer::from_parts(parts).unwrap_err().to_string();
    assert!(err.contains("next_obs[1] = NaN is not finite"), "{err}");
}
