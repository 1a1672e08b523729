//! A vector env of highway envs against the same envs stepped one by one as Gymnasium's
//! `SyncVectorEnv` steps them, in every autoreset mode, with time limits, masked resets and
//! refused calls (the `vec_env_step` target's body on inputs written here).

use fuzz_harness::{Coverage, vec_env_compare};

/// Flags, three envs, a time limit of `limit` steps, six vehicles on two lanes, a seed,
/// then `steps` steps with a masked reset after the sixth and a full one after the tenth.
fn input(flags: u8, limit: u8, steps: u8) -> Vec<u8> {
    let mut input = vec![flags, 2, limit, 6, 1];
    input.extend_from_slice(&(u64::from(flags) * 7_919).to_le_bytes());
    for k in 0..steps {
        input.push(k);
        input.extend([k % 5, (k * 3 + flags) % 5, (k * 7 + 3) % 6]);
        if k == 5 {
            input.extend([u8::MAX, 0b001, 0x80 | 0b101, 9]);
        }
        if k == 9 {
            input.extend([u8::MAX, 0, 0]);
        }
    }
    input
}

fn add(a: Coverage, b: Coverage) -> Coverage {
    Coverage {
        steps: a.steps + b.steps,
        ends: a.ends + b.ends,
        masked_resets: a.masked_resets + b.masked_resets,
        refused: a.refused + b.refused,
        refused_ended: a.refused_ended + b.refused_ended,
    }
}

#[test]
fn every_autoreset_mode_matches_single_envs() {
    // flags % 3 is the mode; bits 2-3 the pool (none, 1, 2 or 3 threads); bit 4 highway-v0.
    let mut by_mode = [Coverage::default(); 3];
    for flags in 0..32u8 {
        for limit in [0, 3, 7] {
            let seen = vec_env_compare(&input(flags, limit, 16));
            let mode = usize::from(flags % 3);
            by_mode[mode] = add(by_mode[mode], seen);
        }
    }
    for (mode, seen) in by_mode.iter().enumerate() {
        assert!(seen.steps > 100, "mode {mode}: {seen:?}");
        assert!(seen.ends > 10, "mode {mode}: episodes must end: {seen:?}");
        assert!(seen.masked_resets > 10, "mode {mode}: {seen:?}");
        // Env 2's actions include 5, out of the 5 actions' range.
        assert!(seen.refused > 10, "mode {mode}: {seen:?}");
        // Only autoreset disabled refuses a step of an ended env.
        assert_eq!(seen.refused_ended > 0, mode == 2, "mode {mode}: {seen:?}");
    }
}
