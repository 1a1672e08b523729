"""Read-only views of a highway scene, named as highway-env names them.

highway-env scripts read ``env.unwrapped.vehicle`` (the ego), ``env.unwrapped.road.vehicles``,
``env.unwrapped.controlled_vehicles`` and ``env.unwrapped.road.network`` for custom rewards,
logging and planners. The scene lives in Rust; these are snapshots of it taken when read:
read ``env.unwrapped.vehicle`` again after a step for the new state. Setting an attribute is
an error (the simulation would not see it).
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

LaneIndex = tuple[str, str, int]


class _ReadOnly:
    __slots__ = ()

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(
            f"{type(self).__name__}.{name} is read-only: it is a snapshot of the scene in Rust"
        )


def _index(value: list) -> LaneIndex:
    return (str(value[0]), str(value[1]), int(value[2]))


class LaneView(_ReadOnly):
    """A straight lane (highway-env's ``StraightLane``): its geometry and its sides."""

    __slots__ = (
        "direction",
        "direction_lateral",
        "end",
        "forbidden",
        "heading",
        "length",
        "line_types",
        "priority",
        "speed_limit",
        "start",
        "width",
    )

    DEFAULT_WIDTH = 4.0
    VEHICLE_LENGTH = 5.0

    def __init__(self, data: dict[str, Any]):
        start = np.array(data["start"], dtype=float)
        end = np.array(data["end"], dtype=float)
        length = float(np.linalg.norm(end - start))
        direction = (end - start) / length
        for name, value in (
            ("start", start),
            ("end", end),
            ("width", float(data["width"])),
            ("line_types", list(data["line_types"])),
            ("speed_limit", float(data["speed_limit"])),
            ("forbidden", bool(data["forbidden"])),
            ("priority", int(data["priority"])),
            ("length", length),
            ("heading", float(np.arctan2(end[1] - start[1], end[0] - start[0]))),
            ("direction", direction),
            ("direction_lateral", np.array([-direction[1], direction[0]])),
        ):
            if isinstance(value, np.ndarray):
                value.setflags(write=False)
            object.__setattr__(self, name, value)

    def position(self, longitudinal: float, lateral: float) -> np.ndarray:
        """The world position of lane coordinates [m]."""
        return self.start + longitudinal * self.direction + lateral * self.direction_lateral

    def local_coordinates(self, position: Any) -> tuple[float, float]:
        """The (longitudinal, lateral) lane coordinates of a world position [m]."""
        delta = np.asarray(position, dtype=float) - self.start
        return float(np.dot(delta, self.direction)), float(np.dot(delta, self.direction_lateral))

    def heading_at(self, longitudinal: float) -> float:
        """The lane's heading [rad]."""
        return self.heading

    def width_at(self, longitudinal: float) -> float:
        """The lane's width [m]."""
        return self.width

    def on_lane(self, position: Any, longitudinal=None, lateral=None, margin: float = 0) -> bool:
        """Whether a world position is on the lane (within ``margin`` more than half its width)."""
        if longitudinal is None or lateral is None:
            longitudinal, lateral = self.local_coordinates(position)
        return bool(
            abs(lateral) <= self.width / 2 + margin
            and -self.VEHICLE_LENGTH <= longitudinal < self.length + self.VEHICLE_LENGTH
        )

    def __repr__(self) -> str:
        return f"LaneView(start={self.start.tolist()}, end={self.end.tolist()})"


class NetworkView(_ReadOnly):
    """The road network: ``graph[from][to]`` is the list of lanes of the road ``from -> to``."""

    __slots__ = ("graph",)

    def __init__(self, lanes: list[dict[str, Any]]):
        graph: dict[str, dict[str, list[LaneView]]] = {}
        for lane in lanes:
            start, end, _ = _index(lane["index"])
            graph.setdefault(start, {}).setdefault(end, []).append(LaneView(lane))
        object.__setattr__(self, "graph", graph)

    def get_lane(self, index: LaneIndex) -> LaneView:
        """The lane of a ``(from, to, id)`` index."""
        start, end, lane_id = index
        if lane_id is None and len(self.graph[start][end]) == 1:
            lane_id = 0
        return self.graph[start][end][lane_id]

    def lanes_list(self) -> list[LaneView]:
        """Every lane, road by road."""
        return [lane for roads in self.graph.values() for lanes in roads.values() for lane in lanes]

    def all_side_lanes(self, index: LaneIndex) -> list[LaneIndex]:
        """Every lane of the road of ``index``."""
        return [(index[0], index[1], i) for i in range(len(self.graph[index[0]][index[1]]))]


class VehicleView(_ReadOnly):
    """A vehicle of the scene: the ego (highway-env's ``MDPVehicle``) or an ``IDMVehicle``."""

    __slots__ = (
        "check_collisions",
        "crashed",
        "extra",
        "heading",
        "kind",
        "lane_index",
        "on_road",
        "position",
        "route",
        "speed",
        "target_lane_index",
        "target_speed",
    )

    LENGTH = 5.0
    WIDTH = 2.0

    def __init__(self, data: dict[str, Any]):
        position = np.array(data["position"], dtype=float)
        position.setflags(write=False)
        known = {
            "kind",
            "position",
            "heading",
            "speed",
            "lane_index",
            "target_lane_index",
            "target_speed",
            "crashed",
            "on_road",
            "check_collisions",
        }
        for name, value in (
            ("kind", str(data["kind"])),
            ("position", position),
            ("heading", float(data["heading"])),
            ("speed", float(data["speed"])),
            ("lane_index", _index(data["lane_index"])),
            ("target_lane_index", _index(data["target_lane_index"])),
            ("target_speed", float(data["target_speed"])),
            ("crashed", bool(data["crashed"])),
            ("on_road", bool(data["on_road"])),
            ("check_collisions", bool(data["check_collisions"])),
            # No vehicle of highway-v0 follows a route (highway-env's is None there too).
            ("route", None),
            ("extra", {k: v for k, v in data.items() if k not in known}),
        ):
            object.__setattr__(self, name, value)

    @property
    def direction(self) -> np.ndarray:
        """The unit vector of the heading."""
        return np.array([np.cos(self.heading), np.sin(self.heading)])

    @property
    def velocity(self) -> np.ndarray:
        """Speed times direction [m/s]."""
        return self.speed * self.direction

    @property
    def speed_index(self) -> int:
        """The ego's index among its target speeds (``MDPVehicle.speed_index``)."""
        return int(self._extra("speed_index"))

    @property
    def target_speeds(self) -> np.ndarray:
        """The ego's target speeds [m/s] (``MDPVehicle.target_speeds``)."""
        return np.array(self._extra("target_speeds"), dtype=float)

    @property
    def timer(self) -> float:
        """Time since the last lane-change decision [s] (``IDMVehicle.timer``)."""
        return float(self._extra("timer"))

    @property
    def DELTA(self) -> float:
        """The IDM exponent of this vehicle (highway-env randomises it per vehicle)."""
        return float(self._extra("delta"))

    @property
    def enable_lane_change(self) -> bool:
        """Whether this IDM vehicle changes lanes."""
        return bool(self._extra("enable_lane_change"))

    def _extra(self, key: str) -> Any:
        if key not in self.extra:
            raise AttributeError(f"a {self.kind} vehicle has no {key}")
        return self.extra[key]

    def __repr__(self) -> str:
        return (
            f"VehicleView({self.kind}, position={self.position.tolist()}, speed={self.speed}, "
            f"lane_index={self.lane_index})"
        )


class RoadView(_ReadOnly):
    """The road: its ``network`` and its ``vehicles`` in road order."""

    __slots__ = ("network", "objects", "vehicles")

    def __init__(self, network: NetworkView, vehicles: list[VehicleView]):
        object.__setattr__(self, "network", network)
        object.__setattr__(self, "vehicles", vehicles)
        object.__setattr__(self, "objects", [])


class SceneViews:
    """One snapshot of the scene: the road with its vehicles, and the ego among them."""

    def __init__(self, text: str):
        data = json.loads(text)
        vehicles = [VehicleView(v) for v in data["vehicles"]]
        self.road = RoadView(NetworkView(data["lanes"]), vehicles)
        self.vehicle = vehicles[data["ego"]]
        self.controlled_vehicles = [self.vehicle]


class ActionTypeView(_ReadOnly):
    """The env's ``DiscreteMetaAction``: which index is which meta-action."""

    __slots__ = ("actions", "actions_indexes", "lateral", "longitudinal", "target_speeds")

    def __init__(self, labels: list[str], config: dict[str, Any], target_speeds: Any):
        for name, value in (
            ("actions", dict(enumerate(labels))),
            ("actions_indexes", {label: i for i, label in enumerate(labels)}),
            ("lateral", bool(config.get("lateral", True))),
            ("longitudinal", bool(config.get("longitudinal", True))),
            ("target_speeds", np.array(target_speeds, dtype=float)),
        ):
            object.__setattr__(self, name, value)

    def space(self):
        """The action space, ``Discrete(len(actions))``."""
        from gymnasium import spaces

        return spaces.Discrete(len(self.actions))
