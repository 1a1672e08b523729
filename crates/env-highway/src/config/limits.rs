//! Budgets of memory and time that a configuration may ask for, each with its reason.
//!
//! [`HighwayConfig::validate`](super::HighwayConfig::validate) checks every key that
//! sizes memory or work against them before anything is allocated, and refuses what
//! would exceed one with a message giving the size it would need and the limit. With
//! every budget at its limit an environment needs less than [`MAX_ENV_BYTES`] (a test
//! adds them up), and one `step` does at most about a second of work on one core of
//! the project's machine (the work budgets below, from the `scale` benchmark of
//! `benches/highway.rs`). The reference's presets use a tiny fraction of each.

/// Memory one environment may need at most, every budget below at its limit, added
/// up \[bytes\]: 1 GiB, half of libFuzzer's default `-rss_limit_mb=2048`, so that a
/// fuzz target building environments from arbitrary configs never runs out of memory
/// because of a legal one.
pub const MAX_ENV_BYTES: u64 = 1 << 30;

/// Values in one observation: 4 Mi (16 MiB as f32); Kinematics rows x features, or
/// OccupancyGrid cells x layers. highway-v0 observes 25 values, its default grid 484;
/// a 1024 x 1024 grid of 4 layers still fits.
pub const MAX_OBSERVATION_VALUES: u64 = 1 << 22;
/// Memory per observation value \[bytes\]: the f64 it is computed in (8), the f32
/// returned (4), the low and high bounds of the space (8), the caller's copy (4), and
/// a space built by `configure` beside the old one (8).
pub const OBSERVATION_BYTES_PER_VALUE: u64 = 32;

/// Traffic vehicles (`vehicles_count`): 100,000, 2,000 times highway-v0's 50. At 15
/// frames per step their step stays within [`MAX_VEHICLE_FRAMES_PER_STEP`].
pub const MAX_VEHICLES: usize = 100_000;
/// Memory per vehicle \[bytes\]: the `Vehicle` (176) and its entries in the road's index (88),
/// twice for the vectors' spare capacity, rounded up (a test checks the sizes fit).
pub const BYTES_PER_VEHICLE: u64 = 640;
/// Roads an environment can hold at once: its own, the next one while `reset`
/// builds it, and a copy for a look-ahead (`simulate_action`).
pub const ROAD_COPIES: u64 = 3;

/// Controlled vehicles (`controlled_vehicles`): 16, eight times the multi-agent
/// intersection's 2. Each observes and is rewarded apart, so an observation of every
/// one of them is at most 16 times a vehicle's.
pub const MAX_CONTROLLED_VEHICLES: usize = 16;

/// Lanes (`lanes_count`): 1,000, a road 4 km wide; "dozens of lanes" stay far below.
pub const MAX_LANES: usize = 1_000;
/// Memory per lane \[bytes\]: the lane (64) and its member list in the index (24),
/// rounded up.
pub const BYTES_PER_LANE: u64 = 128;

/// Pixels of a rendered frame (`screen_width` x `screen_height`): a 4K UHD frame,
/// 3840 x 2160; highway-v0 renders 600 x 150.
pub const MAX_SCREEN_PIXELS: u64 = 3840 * 2160;
/// Memory per pixel \[bytes\]: the RGB frame (3) and its encoding (a PNG or a GIF
/// frame: at most as large again).
pub const BYTES_PER_PIXEL: u64 = 6;

/// Work of the frames of one step: frames per step (`simulation_frequency /
/// policy_frequency`) x (vehicles + ego + lanes), 2,000,000 vehicle-frames. The
/// `scale` benchmark measured 0.15-0.4 us per vehicle-frame (quiet to loaded
/// machine), so at most about 0.8 s; highway-v0 does 15 x 55 = 825.
pub const MAX_VEHICLE_FRAMES_PER_STEP: u64 = 2_000_000;

/// Work of the collision broad phase in one step, estimated from the spawn spacing:
/// frames per step x vehicles x the vehicles within collision reach in x, both ways
/// (2 x reach / smallest spawn gap + 1, at most every vehicle): 100,000,000 look-ups
/// of about 5 ns (the 50,000-vehicle `scale` bench does 75 M in its 0.7 s step).
pub const MAX_BROAD_PHASE_VISITS_PER_STEP: f64 = 1e8;

/// Pairs of vehicles close enough for the rectangle test in one step, estimated from
/// the spawn spacing: the look-ups of [`MAX_BROAD_PHASE_VISITS_PER_STEP`], halved, on
/// the lanes within reach in y: 5,000,000 tests of 100-150 ns, at most about 0.75 s.
/// A traffic density that spawns every vehicle on a few metres (a pile-up that every
/// frame tests pair by pair) is refused by this one.
pub const MAX_CLOSE_PAIRS_PER_STEP: f64 = 5e6;

/// Work of one OccupancyGrid observation: every vehicle for each vehicle layer,
/// every lane's samples (one per `min(grid_step)` over 200 m) for each `on_road`
/// layer: 10,000,000 visits of at most 30 ns, 0.3 s; the default grid does 3 x 51 + 4 x 40.
pub const MAX_GRID_WORK: f64 = 1e7;

/// Policy steps per episode (`duration` x `policy_frequency`): 100,000. An episode
/// played to its end (an evaluation, a recording, a fuzz target) ends, and what is
/// kept per step stays small; the 10 km road is driven to its end in about 400 s.
pub const MAX_EPISODE_STEPS: f64 = 1e5;

/// Magnitude of a target speed of the ego (`action.target_speeds`) \[m/s\]: ten
/// times `Vehicle.MAX_SPEED` (40 m/s), which caps the speed the vehicle keeps; a
/// farther target only makes the ego overshoot by its whole gap in one frame, which
/// widens its collision and lane-change searches to the whole road.
pub const MAX_TARGET_SPEED: f64 = 10.0 * crate::vehicle::MAX_SPEED;

/// A count for a message: grouped digits, or scientific notation when huge.
pub(crate) fn count(x: f64) -> String {
    if !(x.is_finite() && x.abs() < 1e15) {
        return format!("{x:.3e}");
    }
    let digits = format!("{:.0}", x.abs());
    let mut out = String::new();
    for (k, c) in digits.chars().enumerate() {
        if k > 0 && (digits.len() - k).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    if x < 0.0 { format!("-{out}") } else { out }
}

/// A size in bytes for a message, in binary units.
pub(crate) fn bytes(x: f64) -> String {
    const UNITS: [&str; 7] = ["B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    let mut value = x;
    for (k, unit) in UNITS.iter().enumerate() {
        if value < 1024.0 || k + 1 == UNITS.len() {
            return if k == 0 {
                format!("{value:.0} {unit}")
            } else if value.is_finite() && value < 1e6 {
                format!("{value:.1} {unit}")
            } else {
                format!("{x:.3e} B")
            };
        }
        value /= 1024.0;
    }
    unreachable!("the last unit returns")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_budgets_add_up_to_less_than_the_memory_limit() {
        let observation = MAX_OBSERVATION_VALUES * OBSERVATION_BYTES_PER_VALUE;
        let roads = ROAD_COPIES
            * (MAX_VEHICLES as u64 * BYTES_PER_VEHICLE + MAX_LANES as u64 * BYTES_PER_LANE);
        let frame = MAX_SCREEN_PIXELS * BYTES_PER_PIXEL;
        let total = observation + roads + frame;
        assert!(total < MAX_ENV_BYTES / 2, "{}", bytes(total as f64));
    }

    #[test]
    fn a_vehicle_and_a_lane_fit_their_budgets() {
        use crate::road::StraightLane;
        use crate::vehicle::Vehicle;
        use std::mem::size_of;
        // The index: (x, index) in the order and in up to two lanes' members, the
        // indexed position, the rank in the order and in the own lane's members.
        let index = 3 * size_of::<(f64, usize)>()
            + size_of::<[f64; 2]>()
            + size_of::<usize>()
            + size_of::<Option<usize>>();
        // Twice for the vectors' spare capacity.
        let vehicle = 2 * (size_of::<Vehicle>() + index);
        assert!(vehicle as u64 <= BYTES_PER_VEHICLE, "{vehicle}");
        let lane = size_of::<StraightLane>() + size_of::<Vec<(f64, usize)>>();
        assert!(lane as u64 <= BYTES_PER_LANE, "{lane}");
    }

    #[test]
    fn sizes_read_in_messages() {
        assert_eq!(count(4_194_304.0), "4,194,304");
        assert_eq!(count(999.0), "999");
        assert_eq!(count(5e15), "5.000e15");
        assert_eq!(bytes(16.0 * 1024.0 * 1024.0), "16.0 MiB");
        assert_eq!(bytes(100.0), "100 B");
        assert_eq!(bytes(25.2e9), "23.5 GiB");
    }
}
