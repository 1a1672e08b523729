//! roundabout-v0 and roundabout-generic-v0 (`envs/roundabout_env.py`): a ring of circular
//! lanes with four entries and four exits, each a straight road and a sine into or out of
//! the ring. Nodes: (s)outh, (e)ast, (n)orth, (w)est, each with an (e)ntry and an e(x)it,
//! and their (r)oad and (s)ine ends.

use std::f64::consts::PI;

use crate::lanes::Lane;
use crate::network::RoadNetwork;

use super::{C, N, S, deg2rad, lines};

/// Radius of the inner ring lane \[m\] (roundabout-v0).
pub const RADIUS: f64 = 20.0;
/// Half the angle each entry or exit takes of the ring \[deg\].
pub const ALPHA: f64 = 24.0;
/// The ring's nodes in order, back to the first.
const NODES: [&str; 9] = ["se", "ex", "ee", "nx", "ne", "wx", "we", "sx", "se"];

/// The phases \[deg\] of the ring's eight arcs, from node `i` to node `i + 1`.
fn arcs() -> [(f64, f64); 8] {
    let a = ALPHA;
    [
        (90.0 - a, a),
        (a, -a),
        (-a, -90.0 + a),
        (-90.0 + a, -90.0 - a),
        (-90.0 - a, -180.0 + a),
        (-180.0 + a, -180.0 - a),
        (180.0 - a, 90.0 + a),
        (90.0 + a, 90.0 - a),
    ]
}

/// roundabout-v0's road (`RoundaboutEnv._make_road`): two ring lanes of radius 20 and 24,
/// and the access roads of 170 m with sines of 85 m swing 5 m.
pub fn road() -> crate::Result<RoadNetwork> {
    let center = [0.0, 0.0];
    let mut net = RoadNetwork::new();
    let radii = [RADIUS, RADIUS + 4.0];
    let line = [lines(C, S), lines(N, C)];
    for lane in 0..2 {
        for (i, (start, end)) in arcs().into_iter().enumerate() {
            net.add_lane(
                NODES[i],
                NODES[i + 1],
                Lane::circular(
                    center,
                    radii[lane],
                    deg2rad(start),
                    deg2rad(end),
                    false,
                    line[lane].clone(),
                ),
            )?;
        }
    }
    let access = 170.0;
    let dev = 85.0;
    let a = 5.0;
    let delta_st = 0.2 * dev;
    let delta_en = dev - delta_st;
    let w = 2.0 * PI / dev;
    let (sc, cc, nc) = (lines(S, C), lines(C, C), lines(N, C));
    let mut add = |from: &str, to: &str, lane: Lane| net.add_lane(from, to, lane).map(drop);
    add(
        "ser",
        "ses",
        Lane::straight([2.0, access], [2.0, dev / 2.0], sc.clone()),
    )?;
    add(
        "ses",
        "se",
        Lane::sine(
            [2.0 + a, dev / 2.0],
            [2.0 + a, dev / 2.0 - delta_st],
            a,
            w,
            -PI / 2.0,
            cc.clone(),
        ),
    )?;
    add(
        "sx",
        "sxs",
        Lane::sine(
            [-2.0 - a, -dev / 2.0 + delta_en],
            [-2.0 - a, dev / 2.0],
            a,
            w,
            -PI / 2.0 + w * delta_en,
            cc.clone(),
        ),
    )?;
    add(
        "sxs",
        "sxr",
        Lane::straight([-2.0, dev / 2.0], [-2.0, access], nc.clone()),
    )?;

    add(
        "eer",
        "ees",
        Lane::straight([access, -2.0], [dev / 2.0, -2.0], sc.clone()),
    )?;
    add(
        "ees",
        "ee",
        Lane::sine(
            [dev / 2.0, -2.0 - a],
            [dev / 2.0 - delta_st, -2.0 - a],
            a,
            w,
            -PI / 2.0,
            cc.clone(),
        ),
    )?;
    add(
        "ex",
        "exs",
        Lane::sine(
            [-dev / 2.0 + delta_en, 2.0 + a],
            [dev / 2.0, 2.0 + a],
            a,
            w,
            -PI / 2.0 + w * delta_en,
            cc.clone(),
        ),
    )?;
    add(
        "exs",
        "exr",
        Lane::straight([dev / 2.0, 2.0], [access, 2.0], nc.clone()),
    )?;

    add(
        "ner",
        "nes",
        Lane::straight([-2.0, -access], [-2.0, -dev / 2.0], sc.clone()),
    )?;
    add(
        "nes",
        "ne",
        Lane::sine(
            [-2.0 - a, -dev / 2.0],
            [-2.0 - a, -dev / 2.0 + delta_st],
            a,
            w,
            -PI / 2.0,
            cc.clone(),
        ),
    )?;
    add(
        "nx",
        "nxs",
        Lane::sine(
            [2.0 + a, dev / 2.0 - delta_en],
            [2.0 + a, -dev / 2.0],
            a,
            w,
            -PI / 2.0 + w * delta_en,
            cc.clone(),
        ),
    )?;
    add(
        "nxs",
        "nxr",
        Lane::straight([2.0, -dev / 2.0], [2.0, -access], nc.clone()),
    )?;

    add(
        "wer",
        "wes",
        Lane::straight([-access, 2.0], [-dev / 2.0, 2.0], sc),
    )?;
    add(
        "wes",
        "we",
        Lane::sine(
            [-dev / 2.0, 2.0 + a],
            [-dev / 2.0 + delta_st, 2.0 + a],
            a,
            w,
            -PI / 2.0,
            cc.clone(),
        ),
    )?;
    add(
        "wx",
        "wxs",
        Lane::sine(
            [dev / 2.0 - delta_en, -2.0 - a],
            [-dev / 2.0, -2.0 - a],
            a,
            w,
            -PI / 2.0 + w * delta_en,
            cc,
        ),
    )?;
    add(
        "wxs",
        "wxr",
        Lane::straight([-dev / 2.0, -2.0], [-access, -2.0], nc),
    )?;
    Ok(net)
}

/// The most ring lanes roundabout-generic-v0 takes (`roundabout_lanes`).
pub const MAX_LANES: usize = 16;
/// The largest ring radius it takes (`roundabout_radius`) \[m\].
pub const MAX_RADIUS: f64 = 10_000.0;

/// roundabout-generic-v0's road (`RoundaboutGenericEnv._make_road`): `lanes` ring lanes
/// from `radius`, 4 m apart, and access roads whose sines meet the outer ring exactly,
/// longer for a large ring.
pub fn generic_road(radius: f64, lanes: usize) -> crate::Result<RoadNetwork> {
    if !(1..=MAX_LANES).contains(&lanes) {
        return Err(crate::Error::config(
            "roundabout_lanes",
            format!("must be 1 to {MAX_LANES}, got {lanes}"),
        ));
    }
    if !(radius > 0.0 && radius <= MAX_RADIUS) {
        return Err(crate::Error::config(
            "roundabout_radius",
            format!("must be > 0 and at most {MAX_RADIUS}, got {radius}"),
        ));
    }
    let center = [0.0, 0.0];
    let mut net = RoadNetwork::new();
    let radii: Vec<f64> = (0..lanes).map(|i| radius + (4 * i) as f64).collect();
    for (lane, &r) in radii.iter().enumerate() {
        let sides = if lanes == 1 {
            lines(C, C)
        } else if lane == 0 {
            lines(C, S)
        } else if lane == lanes - 1 {
            lines(N, C)
        } else {
            lines(N, S)
        };
        for (i, (start, end)) in arcs().into_iter().enumerate() {
            net.add_lane(
                NODES[i],
                NODES[i + 1],
                Lane::circular(
                    center,
                    r,
                    deg2rad(start),
                    deg2rad(end),
                    false,
                    sides.clone(),
                ),
            )?;
        }
    }
    let outer = radii[lanes - 1];
    let pt = |deg: f64| {
        let rad = deg2rad(deg);
        [outer * rad.cos(), outer * rad.sin()]
    };
    let a = ALPHA;
    let (p_se, p_ex, p_ee, p_nx) = (pt(90.0 - a), pt(a), pt(-a), pt(-90.0 + a));
    let (p_ne, p_wx, p_we, p_sx) = (pt(-90.0 - a), pt(-180.0 + a), pt(180.0 - a), pt(90.0 + a));
    let dev = f64::max(100.0, 2.0 * outer + 40.0);
    let access = dev + 40.0;
    let (sc, cc, nc) = (lines(S, C), lines(C, C), lines(N, C));
    let h = -PI / 2.0;
    let mut add = |from: &str, to: &str, lane: Lane| net.add_lane(from, to, lane).map(drop);

    // South entry and exit.
    let (dy, a) = (dev / 2.0 - p_se[1], (p_se[0] - 2.0) / 2.0);
    add(
        "ser",
        "ses",
        Lane::straight([2.0, access], [2.0, dev / 2.0], sc.clone()),
    )?;
    add(
        "ses",
        "se",
        Lane::sine(
            [2.0 + a, dev / 2.0],
            [2.0 + a, p_se[1]],
            a,
            PI / dy,
            h,
            cc.clone(),
        ),
    )?;
    let (dy, a) = (dev / 2.0 - p_sx[1], (p_sx[0] + 2.0) / 2.0);
    add(
        "sx",
        "sxs",
        Lane::sine(
            [p_sx[0] - a, p_sx[1]],
            [p_sx[0] - a, dev / 2.0],
            a,
            PI / dy,
            h,
            cc.clone(),
        ),
    )?;
    add(
        "sxs",
        "sxr",
        Lane::straight([-2.0, dev / 2.0], [-2.0, access], nc.clone()),
    )?;

    // East.
    let (dx, a) = (dev / 2.0 - p_ee[0], (-2.0 - p_ee[1]) / 2.0);
    add(
        "eer",
        "ees",
        Lane::straight([access, -2.0], [dev / 2.0, -2.0], sc.clone()),
    )?;
    add(
        "ees",
        "ee",
        Lane::sine(
            [dev / 2.0, -2.0 - a],
            [p_ee[0], -2.0 - a],
            a,
            PI / dx,
            h,
            cc.clone(),
        ),
    )?;
    let (dx, a) = (dev / 2.0 - p_ex[0], (2.0 - p_ex[1]) / 2.0);
    add(
        "ex",
        "exs",
        Lane::sine(
            [p_ex[0], p_ex[1] + a],
            [dev / 2.0, p_ex[1] + a],
            a,
            PI / dx,
            h,
            cc.clone(),
        ),
    )?;
    add(
        "exs",
        "exr",
        Lane::straight([dev / 2.0, 2.0], [access, 2.0], nc.clone()),
    )?;

    // North.
    let (dy, a) = (p_ne[1] - (-dev / 2.0), (-2.0 - p_ne[0]) / 2.0);
    add(
        "ner",
        "nes",
        Lane::straight([-2.0, -access], [-2.0, -dev / 2.0], sc.clone()),
    )?;
    add(
        "nes",
        "ne",
        Lane::sine(
            [-2.0 - a, -dev / 2.0],
            [-2.0 - a, p_ne[1]],
            a,
            PI / dy,
            h,
            cc.clone(),
        ),
    )?;
    let (dy, a) = (p_nx[1] - (-dev / 2.0), (2.0 - p_nx[0]) / 2.0);
    add(
        "nx",
        "nxs",
        Lane::sine(
            [p_nx[0] + a, p_nx[1]],
            [p_nx[0] + a, -dev / 2.0],
            a,
            PI / dy,
            h,
            cc.clone(),
        ),
    )?;
    add(
        "nxs",
        "nxr",
        Lane::straight([2.0, -dev / 2.0], [2.0, -access], nc.clone()),
    )?;

    // West.
    let (dx, a) = (p_we[0] - (-dev / 2.0), (p_we[1] - 2.0) / 2.0);
    add(
        "wer",
        "wes",
        Lane::straight([-access, 2.0], [-dev / 2.0, 2.0], sc),
    )?;
    add(
        "wes",
        "we",
        Lane::sine(
            [-dev / 2.0, 2.0 + a],
            [p_we[0], 2.0 + a],
            a,
            PI / dx,
            h,
            cc.clone(),
        ),
    )?;
    let (dx, a) = (p_wx[0] - (-dev / 2.0), (p_wx[1] + 2.0) / 2.0);
    add(
        "wx",
        "wxs",
        Lane::sine(
            [p_wx[0], p_wx[1] - a],
            [-dev / 2.0, p_wx[1] - a],
            a,
            PI / dx,
            h,
            cc,
        ),
    )?;
    add(
        "wxs",
        "wxr",
        Lane::straight([-dev / 2.0, -2.0], [-access, -2.0], nc),
    )?;
    Ok(net)
}
