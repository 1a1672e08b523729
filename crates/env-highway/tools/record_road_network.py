"""Records highway-env's lane geometry and road-network queries as a golden file.

Run in a virtual environment outside the repository with the reference installed::

    python -m venv /tmp/hwenv && /tmp/hwenv/bin/pip install highway-env==1.12.1 gymnasium==1.4.0
    /tmp/hwenv/bin/python crates/env-highway/tools/record_road_network.py \
        data/golden/road_network.json

The file holds two parts. ``lanes``: lanes of each kind (StraightLane in any direction,
SineLane, CircularLane both ways) drawn from a seeded generator, each with what the
reference answers at points near it (``position``, ``local_coordinates``, ``heading_at``,
``width_at``, ``on_lane``, ``is_reachable_from``, ``after_end``, ``distance``,
``distance_with_heading``). ``networks``: the road network each scenario builds
(its ``graph`` as a list of ``[from, to, [lane.to_config(), ...]]``, in order), with its closest-lane, next-lane, side-lane, route and
connectivity answers. The replay builds each lane and network from its config alone.
"""

from __future__ import annotations

import json
import sys

import gymnasium as gym
import highway_env  # noqa: F401  (registers the ids)
import numpy as np
from highway_env.road.lane import CircularLane, LineType, SineLane, StraightLane
from highway_env.road.road import RoadNetwork

SEED = 20261218
POINTS_PER_LANE = 24


def f(x) -> float:
    return float(x)


def lane_queries(lane, rng: np.random.Generator) -> list[dict]:
    out = []
    width = lane.width_at(0.0)
    for k in range(POINTS_PER_LANE):
        # Mostly near the lane, some far, a few exactly at its start (s = 0).
        s = 0.0 if k == 0 else f(rng.uniform(-15.0, lane.length + 15.0))
        r = f(rng.uniform(-3.0 * width, 3.0 * width))
        if k % 6 == 5:
            s, r = f(rng.uniform(-200.0, 200.0)), f(rng.uniform(-50.0, 50.0))
        p = lane.position(s, r)
        if k % 3 == 1:
            p = p + rng.normal(0.0, 0.5, size=2)
        p = [f(p[0]), f(p[1])]
        heading = f(rng.uniform(-4.0, 4.0))
        margin = f(rng.uniform(0.0, 2.0))
        long, lat = lane.local_coordinates(np.array(p))
        pos = lane.position(s, r)
        out.append(
            {
                "s": s,
                "r": r,
                "position": [f(pos[0]), f(pos[1])],
                "point": p,
                "local": [f(long), f(lat)],
                "heading_at": f(lane.heading_at(s)),
                "width_at": f(lane.width_at(s)),
                "on_lane": bool(lane.on_lane(np.array(p))),
                "margin": margin,
                "on_lane_margin": bool(lane.on_lane(np.array(p), margin=margin)),
                "reachable": bool(lane.is_reachable_from(np.array(p))),
                "after_end": bool(lane.after_end(np.array(p))),
                "distance": f(lane.distance(np.array(p))),
                "heading": heading,
                "distance_with_heading": f(
                    lane.distance_with_heading(np.array(p), heading)
                ),
            }
        )
    return out


def random_lanes(rng: np.random.Generator) -> list:
    kinds = [
        LineType.NONE,
        LineType.STRIPED,
        LineType.CONTINUOUS,
        LineType.CONTINUOUS_LINE,
    ]
    lanes = []
    for k in range(36):
        common = {
            "width": f(rng.choice([3.0, 4.0, 4.5, rng.uniform(2.0, 6.0)])),
            "line_types": [int(rng.choice(kinds)), int(rng.choice(kinds))],
            "forbidden": bool(rng.random() < 0.3),
            "speed_limit": f(rng.uniform(5.0, 40.0)),
            "priority": int(rng.integers(0, 4)),
        }
        start = rng.uniform(-300.0, 300.0, size=2)
        kind = k % 3
        if kind == 0:
            # Any direction, axis-aligned ones among them.
            angle = (
                [0.0, np.pi / 2, np.pi, -np.pi / 2][k % 4]
                if k < 12
                else rng.uniform(-np.pi, np.pi)
            )
            end = start + rng.uniform(5.0, 400.0) * np.array(
                [np.cos(angle), np.sin(angle)]
            )
            lanes.append(StraightLane(start, end, **common))
        elif kind == 1:
            angle = rng.uniform(-np.pi, np.pi)
            end = start + rng.uniform(20.0, 400.0) * np.array(
                [np.cos(angle), np.sin(angle)]
            )
            lanes.append(
                SineLane(
                    start,
                    end,
                    amplitude=f(rng.uniform(0.5, 8.0)),
                    pulsation=f(rng.uniform(0.005, 0.2)),
                    phase=f(rng.uniform(-np.pi, np.pi)),
                    **common,
                )
            )
        else:
            clockwise = bool(k % 2 == 0)
            start_phase = f(rng.uniform(-np.pi, np.pi))
            sweep = f(rng.uniform(0.2, 2.0 * np.pi))
            end_phase = start_phase + (sweep if clockwise else -sweep)
            lanes.append(
                CircularLane(
                    start,
                    radius=f(rng.uniform(5.0, 120.0)),
                    start_phase=start_phase,
                    end_phase=end_phase,
                    clockwise=clockwise,
                    **common,
                )
            )
    return lanes


def index(i) -> list:
    return [i[0], i[1], None if i[2] is None else int(i[2])]


def network_queries(net: RoadNetwork, rng: np.random.Generator) -> dict:
    lanes = net.lanes_dict()
    indexes = list(lanes.keys())
    points = np.array([lane.position(lane.length / 2, 0.0) for lane in lanes.values()])
    lo, hi = points.min(axis=0) - 30.0, points.max(axis=0) + 30.0
    closest = []
    for k in range(120):
        if k % 2 == 0:
            lane = lanes[indexes[int(rng.integers(len(indexes)))]]
            p = lane.position(
                f(rng.uniform(-5.0, lane.length + 5.0)), f(rng.uniform(-6.0, 6.0))
            )
        else:
            p = rng.uniform(lo, hi)
        p = [f(p[0]), f(p[1])]
        heading = None if k % 3 == 0 else f(rng.uniform(-np.pi, np.pi))
        closest.append(
            {
                "point": p,
                "heading": heading,
                "index": index(net.get_closest_lane_index(np.array(p), heading)),
            }
        )
    next_lanes = []
    for i in indexes:
        lane = net.get_lane(i)
        for s in (lane.length - 1.0, lane.length + 2.0):
            p = lane.position(s, f(rng.uniform(-2.0, 2.0)))
            next_lanes.append(
                {
                    "index": index(i),
                    "point": [f(p[0]), f(p[1])],
                    "next": index(net.next_lane(i, position=np.array(p))),
                }
            )
    nodes = sorted({n for i in indexes for n in i[:2]})
    paths = []
    for a in nodes:
        for b in nodes:
            if a != b:
                shortest = net.shortest_path(a, b)
                every = []
                if a in net.graph:
                    for path in net.bfs_paths(a, b):
                        every.append(path)
                        if len(every) == 8:
                            break
                paths.append({"from": a, "to": b, "shortest": shortest, "bfs": every})
    routed = []
    for q in paths:
        if len(q["shortest"]) >= 3:
            nodes_ = q["shortest"]
            route = [(nodes_[k], nodes_[k + 1], None) for k in range(len(nodes_) - 1)]
            first = (
                route[0][0],
                route[0][1],
                int(rng.integers(len(net.graph[route[0][0]][route[0][1]]))),
            )
            lane = net.get_lane(first)
            p = lane.position(lane.length - 0.5, 0.3)
            given = [list(r) for r in route]
            after = net.next_lane(first, route=[tuple(r) for r in route], position=p)
            total = sum(net.get_lane((a, b, 0)).length for a, b, _ in route)
            along = []
            for long in rng.uniform(-5.0, total + 5.0, size=3):
                try:
                    pos, heading = net.position_heading_along_route(
                        [tuple(r) for r in route], f(long), 0.5, first
                    )
                except IndexError:
                    # The reference keeps the current lane id on a road with fewer lanes.
                    along.append(
                        {"longitudinal": f(long), "lateral": 0.5, "error": True}
                    )
                    continue
                along.append(
                    {
                        "longitudinal": f(long),
                        "lateral": 0.5,
                        "position": [f(pos[0]), f(pos[1])],
                        "heading": f(heading),
                    }
                )
            routed.append(
                {
                    "route": [[a, b, None] for a, b, _ in given],
                    "index": index(first),
                    "point": [f(p[0]), f(p[1])],
                    "next": index(after),
                    "along": along,
                }
            )
            if len(routed) == 24:
                break
    connected = []
    for _ in range(150):
        a = indexes[int(rng.integers(len(indexes)))]
        b = indexes[int(rng.integers(len(indexes)))]
        same_lane = bool(rng.random() < 0.3)
        depth = int(rng.integers(0, 4))
        route = None
        if rng.random() < 0.4:
            path = net.shortest_path(a[1], indexes[int(rng.integers(len(indexes)))][1])
            route = [(a[0], a[1], None)] + [
                (path[k], path[k + 1], None) for k in range(len(path) - 1)
            ]
        connected.append(
            {
                "a": index(a),
                "b": index(b),
                "route": None if route is None else [[x, y, None] for x, y, _ in route],
                "same_lane": same_lane,
                "depth": depth,
                "connected": bool(net.is_connected_road(a, b, route, same_lane, depth)),
            }
        )
    sides = [
        {
            "index": index(i),
            "side": [index(j) for j in net.side_lanes(i)],
            "all": [index(j) for j in net.all_side_lanes(i)],
        }
        for i in indexes
    ]
    return {
        "closest": closest,
        "next_lane": next_lanes,
        "paths": paths,
        "routed": routed,
        "connected": connected,
        "sides": sides,
    }


SCENARIOS = [
    ("highway-v0", {}),
    ("merge-v0", {}),
    ("roundabout-v0", {}),
    ("exit-v0", {}),
    ("two-way-v0", {}),
    ("u-turn-v0", {}),
    ("intersection-v0", {}),
    ("racetrack-v0", {}),
    ("merge-generic-v0", {}),
    (
        "merge-generic-v0",
        {
            "lanes_count": 3,
            "before_merge_length": 120,
            "converge_merge_length": 60.5,
            "parallel_merge_length": 100,
            "after_merge_length": 200,
        },
    ),
    ("roundabout-generic-v0", {}),
    ("roundabout-generic-v0", {"roundabout_lanes": 1, "roundabout_radius": 35}),
    ("roundabout-generic-v0", {"roundabout_lanes": 3, "roundabout_radius": 61.5}),
    ("exit-v0", {"lanes_count": 4}),
]


def main(path: str) -> None:
    rng = np.random.default_rng(SEED)
    lanes = [
        {"lane": lane.to_config(), "queries": lane_queries(lane, rng)}
        for lane in random_lanes(rng)
    ]
    networks = []
    for env_id, config in SCENARIOS:
        env = gym.make(env_id, config=config)
        env.reset(seed=0)
        net = env.unwrapped.road.network
        networks.append(
            {
                "env": env_id,
                "config": config,
                # A list keeps the order of the roads, which decides ties.
                "roads": [
                    [f_, t_, [lane.to_config() for lane in lanes]]
                    for f_, ts in net.graph.items()
                    for t_, lanes in ts.items()
                ],
                "queries": network_queries(net, rng),
            }
        )
        env.close()
    doc = {
        "kind": "road_network",
        "source": "highway-env 1.12.1 (road/lane.py, road/road.py), recorded by "
        "crates/env-highway/tools/record_road_network.py",
        "seed": SEED,
        "lanes": lanes,
        "networks": networks,
    }
    with open(path, "w") as out:
        json.dump(doc, out, separators=(",", ":"))
        out.write("\n")


if __name__ == "__main__":
    main(sys.argv[1])
