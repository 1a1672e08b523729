//! merge-v0 and merge-generic-v0 (`envs/merge_env.py`): a highway joined by a ramp that
//! swings in as a sine, runs beside it and ends at an obstacle.

use std::f64::consts::PI;

use crate::lanes::{DEFAULT_WIDTH, Lane, LaneSides};
use crate::network::RoadNetwork;

use super::{CL, N, S, lines, straight_road_network};

/// Amplitude of the ramp's swing \[m\].
pub const AMPLITUDE: f64 = 3.25;

/// A merge road and where its ramp ends, where the reference puts an `Obstacle`.
#[derive(Debug, Clone, PartialEq)]
pub struct MergeRoad {
    /// The lanes.
    pub network: RoadNetwork,
    /// The obstacle at the end of the ramp's parallel lane \[m\].
    pub obstacle: [f64; 2],
}

fn forbidden(sides: LaneSides) -> LaneSides {
    LaneSides {
        forbidden: true,
        ..sides
    }
}

/// merge-v0's road (`MergeEnv._make_road`): two highway lanes `a -> b -> c -> d` of 150,
/// 80, 80 and 150 m, and the ramp `j -> k -> b`, whose lane beside the highway `b -> c`
/// ends at the obstacle.
pub fn road() -> crate::Result<MergeRoad> {
    let mut net = RoadNetwork::new();
    let ends = [150.0, 80.0, 80.0, 150.0];
    let y = [0.0, DEFAULT_WIDTH];
    let line_type = [lines(CL, S), lines(N, CL)];
    let line_type_merge = [lines(CL, S), lines(N, S)];
    let (two, three, all) = (
        ends[0] + ends[1],
        ends[0] + ends[1] + ends[2],
        ends[0] + ends[1] + ends[2] + ends[3],
    );
    for i in 0..2 {
        net.add_lane(
            "a",
            "b",
            Lane::straight([0.0, y[i]], [two, y[i]], line_type[i].clone()),
        )?;
        net.add_lane(
            "b",
            "c",
            Lane::straight([two, y[i]], [three, y[i]], line_type_merge[i].clone()),
        )?;
        net.add_lane(
            "c",
            "d",
            Lane::straight([three, y[i]], [all, y[i]], line_type[i].clone()),
        )?;
    }
    let ljk = Lane::straight(
        [0.0, 6.5 + 4.0 + 4.0],
        [ends[0], 6.5 + 4.0 + 4.0],
        forbidden(lines(CL, CL)),
    );
    let lkb = Lane::sine(
        ljk.position(ends[0], -AMPLITUDE),
        ljk.position(two, -AMPLITUDE),
        AMPLITUDE,
        2.0 * PI / (2.0 * ends[1]),
        PI / 2.0,
        forbidden(lines(CL, CL)),
    );
    let start = lkb.position(ends[1], 0.0);
    let lbc = Lane::straight(
        start,
        [start[0] + ends[2], start[1] + 0.0],
        forbidden(lines(N, CL)),
    );
    let obstacle = lbc.position(ends[2], 0.0);
    net.add_lane("j", "k", ljk)?;
    net.add_lane("k", "b", lkb)?;
    net.add_lane("b", "c", lbc)?;
    Ok(MergeRoad {
        network: net,
        obstacle,
    })
}

/// The lengths of merge-generic-v0's road (its config keys).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MergeLengths {
    /// Highway lanes (`lanes_count`).
    pub lanes: usize,
    /// The ramp before it swings in (`before_merge_length`) \[m\].
    pub before: f64,
    /// The swing (`converge_merge_length`) \[m\].
    pub converge: f64,
    /// The ramp beside the highway (`parallel_merge_length`) \[m\].
    pub parallel: f64,
    /// The highway after the ramp (`after_merge_length`, at least 90) \[m\].
    pub after: f64,
}

impl Default for MergeLengths {
    /// merge-generic-v0's defaults.
    fn default() -> Self {
        MergeLengths {
            lanes: 2,
            before: 150.0,
            converge: 80.0,
            parallel: 80.0,
            after: 150.0,
        }
    }
}

/// merge-generic-v0's road (`MergeGenericEnv._make_road`): `lanes` highway lanes of speed
/// limit 30 on `a -> b -> c -> d`, and the ramp `j -> k -> b` beside the last of them.
pub fn generic_road(l: MergeLengths) -> crate::Result<MergeRoad> {
    if !(l.before > 0.0 && l.converge > 0.0 && l.parallel > 0.0) {
        return Err(crate::Error::config(
            "before_merge_length",
            "every road segment must have a positive length",
        ));
    }
    if l.after.is_nan() || l.after < 90.0 {
        return Err(crate::Error::config(
            "after_merge_length",
            format!("must be at least 90, got {}", l.after),
        ));
    }
    let mut net = RoadNetwork::new();
    let (b, c) = (l.before + l.converge, l.before + l.converge + l.parallel);
    straight_road_network(&mut net, l.lanes, 0.0, b, 30.0, ("a", "b"))?;
    straight_road_network(&mut net, l.lanes, b, l.parallel, 30.0, ("b", "c"))?;
    straight_road_network(&mut net, l.lanes, c, l.after, 30.0, ("c", "d"))?;
    let y_parallel = l.lanes as f64 * DEFAULT_WIDTH;
    let y_approach = y_parallel + 2.0 * AMPLITUDE;
    let ramp = |left, right| LaneSides {
        speed_limit: 30.0,
        ..forbidden(lines(left, right))
    };
    let ljk = Lane::straight([0.0, y_approach], [l.before, y_approach], ramp(CL, CL));
    let lkb = Lane::sine(
        [l.before, y_parallel + AMPLITUDE],
        [b, y_parallel + AMPLITUDE],
        AMPLITUDE,
        2.0 * PI / (2.0 * l.converge),
        PI / 2.0,
        ramp(CL, CL),
    );
    let lbc = Lane::straight([b, y_parallel], [c, y_parallel], ramp(S, CL));
    let obstacle = lbc.position(l.parallel, 0.0);
    net.add_lane("j", "k", ljk)?;
    net.add_lane("k", "b", lkb)?;
    net.add_lane("b", "c", lbc)?;
    Ok(MergeRoad {
        network: net,
        obstacle,
    })
}
