//! The replay of a road-network golden file (`data/golden/road_network.json`,
//! recorded by `tools/record_road_network.py` from highway-env 1.12.1): every lane built
//! from its config and asked what the reference was asked, every scenario's network built
//! from its roads and asked its closest lanes, next lanes, side lanes, routes and
//! connections. Floats compare to [`crate::golden::ABS_TOL`] and `REL_TOL`, as the scenes do; lane
//! indexes, paths and flags exactly.

use rl_core::golden::{Comparer, Replay, close};
use serde_json::{Value, json};

use crate::error::{Error, Result};
use crate::golden::{ABS_TOL, REL_TOL};
use crate::lanes::Lane;
use crate::network::{LaneId, NodeId, RoadNetwork, RouteStep};

/// The deepest connection query a file may ask (the search grows exponentially with it).
pub const MAX_DEPTH: u64 = 8;

/// Whether a document is a road-network golden file.
pub fn recognises(doc: &Value) -> bool {
    doc.get("kind").and_then(Value::as_str) == Some("road_network")
        && doc.get("lanes").is_some_and(Value::is_array)
        && doc.get("networks").is_some_and(Value::is_array)
}

fn bad(message: impl Into<String>) -> Error {
    Error::Golden(message.into())
}

fn get<'a>(v: &'a Value, key: &str, what: &str) -> Result<&'a Value> {
    v.get(key)
        .ok_or_else(|| bad(format!("{what}: missing `{key}`")))
}

fn number(v: &Value, key: &str, what: &str) -> Result<f64> {
    get(v, key, what)?
        .as_f64()
        .ok_or_else(|| bad(format!("{what}: `{key}` is not a number")))
}

fn point(v: &Value, key: &str, what: &str) -> Result<[f64; 2]> {
    match get(v, key, what)?.as_array().map(Vec::as_slice) {
        Some([x, y]) => match (x.as_f64(), y.as_f64()) {
            (Some(x), Some(y)) => Ok([x, y]),
            _ => Err(bad(format!("{what}: `{key}` is not two numbers"))),
        },
        _ => Err(bad(format!("{what}: `{key}` is not [x, y]"))),
    }
}

fn flag(v: &Value, key: &str, what: &str) -> Result<bool> {
    get(v, key, what)?
        .as_bool()
        .ok_or_else(|| bad(format!("{what}: `{key}` is not true or false")))
}

/// One comparison of a float, written into the emitted document.
fn float(cmp: &mut Comparer, out: &mut Value, key: &str, expected: f64, got: f64, at: &str) {
    cmp.check(
        close(got, expected, ABS_TOL, REL_TOL),
        || at.to_string(),
        || key.to_string(),
        expected,
        got,
    );
    out[key] = json!(got);
}

/// One exact comparison, written into the emitted document.
fn exact(cmp: &mut Comparer, out: &mut Value, key: &str, expected: &Value, got: Value, at: &str) {
    cmp.check(
        *expected == got,
        || at.to_string(),
        || key.to_string(),
        expected,
        &got,
    );
    out[key] = got;
}

/// Replays a road-network golden document.
pub fn replay(doc: &Value) -> Result<Replay<Value>> {
    if !recognises(doc) {
        return Err(bad(
            "not a road-network file: needs `kind` \"road_network\", `lanes` and `networks`",
        ));
    }
    let mut cmp = Comparer::new();
    let mut emitted = doc.clone();
    for (i, entry) in doc["lanes"].as_array().into_iter().flatten().enumerate() {
        let what = format!("lane {i}");
        let lane = Lane::from_config(get(entry, "lane", &what)?)?;
        let queries = get(entry, "queries", &what)?
            .as_array()
            .ok_or_else(|| bad(format!("{what}: `queries` is not a list")))?;
        for (k, q) in queries.iter().enumerate() {
            let at = format!("lane {i}, query {k}");
            let out = &mut emitted["lanes"][i]["queries"][k];
            replay_lane_query(&lane, q, out, &mut cmp, &at)?;
        }
    }
    for (n, entry) in doc["networks"].as_array().into_iter().flatten().enumerate() {
        let name = entry.get("env").and_then(Value::as_str).unwrap_or("?");
        let what = format!("network {n} ({name})");
        let net = RoadNetwork::from_roads(get(entry, "roads", &what)?)?;
        let queries = get(entry, "queries", &what)?;
        let out = &mut emitted["networks"][n]["queries"];
        replay_network(&net, queries, out, &mut cmp, &what)?;
    }
    Ok(cmp.finish(emitted))
}

fn replay_lane_query(
    lane: &Lane,
    q: &Value,
    out: &mut Value,
    cmp: &mut Comparer,
    at: &str,
) -> Result<()> {
    let (s, r) = (number(q, "s", at)?, number(q, "r", at)?);
    let p = point(q, "point", at)?;
    let pos = lane.position(s, r);
    let expected = point(q, "position", at)?;
    float(cmp, out, "position[0]", expected[0], pos[0], at);
    float(cmp, out, "position[1]", expected[1], pos[1], at);
    out["position"] = json!(pos);
    let (long, lat) = lane.local_coordinates(p);
    let expected = point(q, "local", at)?;
    float(cmp, out, "local[0]", expected[0], long, at);
    float(cmp, out, "local[1]", expected[1], lat, at);
    out["local"] = json!([long, lat]);
    let heading = lane.heading_at(s);
    float(
        cmp,
        out,
        "heading_at",
        number(q, "heading_at", at)?,
        heading,
        at,
    );
    let width = lane.width_at(s);
    float(cmp, out, "width_at", number(q, "width_at", at)?, width, at);
    let margin = number(q, "margin", at)?;
    for (key, got) in [
        ("on_lane", lane.on_lane(p, 0.0)),
        ("on_lane_margin", lane.on_lane(p, margin)),
        ("reachable", lane.is_reachable_from(p)),
        ("after_end", lane.after_end(p, None)),
    ] {
        exact(cmp, out, key, &json!(flag(q, key, at)?), json!(got), at);
    }
    float(
        cmp,
        out,
        "distance",
        number(q, "distance", at)?,
        lane.distance(p),
        at,
    );
    let got = lane.distance_with_heading(p, Some(number(q, "heading", at)?), 1.0);
    let expected = number(q, "distance_with_heading", at)?;
    float(cmp, out, "distance_with_heading", expected, got, at);
    for key in ["position[0]", "position[1]", "local[0]", "local[1]"] {
        if let Some(map) = out.as_object_mut() {
            map.remove(key);
        }
    }
    Ok(())
}

/// A node named in a file, which the network must have.
fn node(net: &RoadNetwork, v: &Value, at: &str) -> Result<NodeId> {
    let name = v
        .as_str()
        .ok_or_else(|| bad(format!("{at}: a node is a name, got {v}")))?;
    net.node(name)
        .ok_or_else(|| bad(format!("{at}: no node `{name}` in the network")))
}

/// A `[from, to, id]` of a file; `id` may be null.
fn step(net: &RoadNetwork, v: &Value, at: &str) -> Result<RouteStep> {
    match v.as_array().map(Vec::as_slice) {
        Some([from, to, id]) => Ok(RouteStep {
            from: node(net, from, at)?,
            to: node(net, to, at)?,
            id: match id {
                Value::Null => None,
                v => Some(
                    v.as_u64()
                        .ok_or_else(|| bad(format!("{at}: a lane id is a whole number, got {v}")))?
                        as usize,
                ),
            },
        }),
        _ => Err(bad(format!(
            "{at}: a lane index is [from, to, id], got {v}"
        ))),
    }
}

fn lane_id(net: &RoadNetwork, v: &Value, at: &str) -> Result<LaneId> {
    let s = step(net, v, at)?;
    let id =
        s.id.ok_or_else(|| bad(format!("{at}: this lane index needs its id, got {v}")))?;
    Ok(LaneId {
        from: s.from,
        to: s.to,
        id,
    })
}

fn index_json(net: &RoadNetwork, l: LaneId) -> Value {
    json!([net.name(l.from), net.name(l.to), l.id])
}

fn path_json(net: &RoadNetwork, path: &[NodeId]) -> Value {
    json!(path.iter().map(|n| net.name(*n)).collect::<Vec<_>>())
}

fn route(net: &RoadNetwork, v: &Value, at: &str) -> Result<Vec<RouteStep>> {
    v.as_array()
        .ok_or_else(|| bad(format!("{at}: a route is a list of lane indexes")))?
        .iter()
        .map(|s| step(net, s, at))
        .collect()
}

fn list<'a>(v: &'a Value, key: &str, what: &str) -> Result<&'a Vec<Value>> {
    get(v, key, what)?
        .as_array()
        .ok_or_else(|| bad(format!("{what}: `{key}` is not a list")))
}

fn replay_network(
    net: &RoadNetwork,
    queries: &Value,
    out: &mut Value,
    cmp: &mut Comparer,
    what: &str,
) -> Result<()> {
    for (k, q) in list(queries, "closest", what)?.iter().enumerate() {
        let at = format!("{what}, closest {k}");
        let heading = get(q, "heading", &at)?.as_f64();
        let got = net
            .closest_lane_index(point(q, "point", &at)?, heading)
            .map(|l| index_json(net, l))
            .unwrap_or(Value::Null);
        exact(
            cmp,
            &mut out["closest"][k],
            "index",
            get(q, "index", &at)?,
            got,
            &at,
        );
    }
    for (k, q) in list(queries, "next_lane", what)?.iter().enumerate() {
        let at = format!("{what}, next_lane {k}");
        let current = lane_id(net, get(q, "index", &at)?, &at)?;
        let next = net.next_lane(current, None, point(q, "point", &at)?)?;
        let got = index_json(net, next);
        exact(
            cmp,
            &mut out["next_lane"][k],
            "next",
            get(q, "next", &at)?,
            got,
            &at,
        );
    }
    for (k, q) in list(queries, "paths", what)?.iter().enumerate() {
        let at = format!("{what}, paths {k}");
        let (a, b) = (
            node(net, get(q, "from", &at)?, &at)?,
            node(net, get(q, "to", &at)?, &at)?,
        );
        let o = &mut out["paths"][k];
        exact(
            cmp,
            o,
            "shortest",
            get(q, "shortest", &at)?,
            path_json(net, &net.shortest_path(a, b)),
            &at,
        );
        let expected = list(q, "bfs", &at)?;
        if net.has_roads_from(a) {
            let got: Vec<Value> = net
                .bfs_paths(a, b, 8)
                .iter()
                .map(|p| path_json(net, p))
                .collect();
            exact(cmp, o, "bfs", &json!(expected), json!(got), &at);
        }
    }
    for (k, q) in list(queries, "routed", what)?.iter().enumerate() {
        let at = format!("{what}, routed {k}");
        let mut r = route(net, get(q, "route", &at)?, &at)?;
        let given = r.clone();
        let current = lane_id(net, get(q, "index", &at)?, &at)?;
        let next = net.next_lane(current, Some(&mut r), point(q, "point", &at)?)?;
        let o = &mut out["routed"][k];
        exact(
            cmp,
            o,
            "next",
            get(q, "next", &at)?,
            index_json(net, next),
            &at,
        );
        for (j, a) in list(q, "along", &at)?.iter().enumerate() {
            let at = format!("{at}, along {j}");
            let got = net.position_heading_along_route(
                &given,
                number(a, "longitudinal", &at)?,
                number(a, "lateral", &at)?,
                current,
            );
            let o = &mut o["along"][j];
            match (a.get("error"), got) {
                (Some(_), Err(_)) => {
                    cmp.check(true, || at.clone(), || "error".into(), "error", "error")
                }
                (Some(_), Ok(_)) => cmp.check(
                    false,
                    || at.clone(),
                    || "error".into(),
                    "an error",
                    "a position",
                ),
                (None, Err(e)) => {
                    cmp.check(false, || at.clone(), || "position".into(), "a position", e)
                }
                (None, Ok((p, h))) => {
                    let expected = point(a, "position", &at)?;
                    float(cmp, o, "x", expected[0], p[0], &at);
                    float(cmp, o, "y", expected[1], p[1], &at);
                    float(cmp, o, "heading", number(a, "heading", &at)?, h, &at);
                    if let Some(map) = o.as_object_mut() {
                        map.remove("x");
                        map.remove("y");
                    }
                    o["position"] = json!(p);
                }
            }
        }
    }
    for (k, q) in list(queries, "connected", what)?.iter().enumerate() {
        let at = format!("{what}, connected {k}");
        let a = step(net, get(q, "a", &at)?, &at)?;
        let b = step(net, get(q, "b", &at)?, &at)?;
        let r = match get(q, "route", &at)? {
            Value::Null => Vec::new(),
            v => route(net, v, &at)?,
        };
        let depth = get(q, "depth", &at)?
            .as_u64()
            .filter(|&d| d <= MAX_DEPTH)
            .ok_or_else(|| bad(format!("{at}: `depth` is a whole number up to {MAX_DEPTH}")))?
            as usize;
        let got = net.is_connected_road(a, b, &r, flag(q, "same_lane", &at)?, depth);
        exact(
            cmp,
            &mut out["connected"][k],
            "connected",
            get(q, "connected", &at)?,
            json!(got),
            &at,
        );
    }
    for (k, q) in list(queries, "sides", what)?.iter().enumerate() {
        let at = format!("{what}, sides {k}");
        let l = lane_id(net, get(q, "index", &at)?, &at)?;
        let side: Vec<Value> = net
            .side_lanes(l)
            .into_iter()
            .map(|i| index_json(net, i))
            .collect();
        let all: Vec<Value> = net
            .all_side_lanes(l)
            .into_iter()
            .map(|i| index_json(net, i))
            .collect();
        let o = &mut out["sides"][k];
        exact(cmp, o, "side", get(q, "side", &at)?, json!(side), &at);
        exact(cmp, o, "all", get(q, "all", &at)?, json!(all), &at);
    }
    Ok(())
}
