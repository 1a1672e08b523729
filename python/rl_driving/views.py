"""Read-only views of a highway or scenario scene, named as highway-env names them.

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


def _route(value: list | None) -> list[tuple[str, str, int | None]] | None:
    if value is None:
        return None
    return [(str(f), str(t), None if i is None else int(i)) for f, t, i in value]


def _wrap_to_pi(x: float) -> float:
    return float(((x + np.pi) % (2 * np.pi)) - np.pi)


class LaneView(_ReadOnly):
    """A straight lane (highway-env's ``StraightLane``): its geometry and its sides.

    :class:`SineLaneView` and :class:`CircularLaneView` are the other kinds the scenarios
    build, with highway-env's attributes and methods of ``SineLane`` and ``CircularLane``.
    """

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
        self._set_sides(data, length)
        for name, value in (
            ("start", start),
            ("end", end),
            ("heading", float(np.arctan2(end[1] - start[1], end[0] - start[0]))),
            ("direction", direction),
            ("direction_lateral", np.array([-direction[1], direction[0]])),
        ):
            self._set(name, value)

    def _set(self, name: str, value: Any) -> None:
        if isinstance(value, np.ndarray):
            value.setflags(write=False)
        object.__setattr__(self, name, value)

    def _set_sides(self, data: dict[str, Any], length: float) -> None:
        for name, value in (
            ("width", float(data["width"])),
            ("line_types", list(data["line_types"])),
            ("speed_limit", float(data["speed_limit"])),
            ("forbidden", bool(data["forbidden"])),
            ("priority", int(data["priority"])),
            ("length", length),
        ):
            self._set(name, value)

    def position(self, longitudinal: float, lateral: float) -> np.ndarray:
        """The world position of lane coordinates [m]."""
        return self.start + longitudinal * self.direction + lateral * self.direction_lateral

    def local_coordinates(self, position: Any) -> tuple[float, float]:
        """The (longitudinal, lateral) lane coordinates of a world position [m]."""
        delta = np.asarray(position, dtype=float) - self.start
        return float(np.dot(delta, self.direction)), float(np.dot(delta, self.direction_lateral))

    def heading_at(self, longitudinal: float) -> float:
        """The lane's heading at a longitudinal coordinate [rad]."""
        return self.heading

    def width_at(self, longitudinal: float) -> float:
        """The lane's width [m]."""
        return self.width

    def on_lane(self, position: Any, longitudinal=None, lateral=None, margin: float = 0) -> bool:
        """Whether a world position is on the lane (within ``margin`` more than half its width)."""
        if longitudinal is None or lateral is None:
            longitudinal, lateral = self.local_coordinates(position)
        return bool(
            abs(lateral) <= self.width_at(longitudinal) / 2 + margin
            and -self.VEHICLE_LENGTH <= longitudinal < self.length + self.VEHICLE_LENGTH
        )

    def is_reachable_from(self, position: Any) -> bool:
        """Whether a vehicle at ``position`` may change into this lane."""
        if self.forbidden:
            return False
        longitudinal, lateral = self.local_coordinates(position)
        return bool(
            abs(lateral) <= 2 * self.width_at(longitudinal)
            and 0 <= longitudinal < self.length + self.VEHICLE_LENGTH
        )

    def after_end(self, position: Any, longitudinal=None, lateral=None) -> bool:
        """Whether a position is past the lane's end, less half a vehicle."""
        if not longitudinal:
            longitudinal, _ = self.local_coordinates(position)
        return bool(longitudinal > self.length - self.VEHICLE_LENGTH / 2)

    def distance(self, position: Any) -> float:
        """The L1 distance from a position to the lane [m]."""
        s, r = self.local_coordinates(position)
        return float(abs(r) + max(s - self.length, 0) + max(0 - s, 0))

    def local_angle(self, heading: float, long_offset: float) -> float:
        """The angle of ``heading`` to the lane's at ``long_offset``, in [-pi, pi)."""
        return _wrap_to_pi(heading - self.heading_at(long_offset))

    def __repr__(self) -> str:
        return f"LaneView(start={self.start.tolist()}, end={self.end.tolist()})"


class SineLaneView(LaneView):
    """A sinusoidal lane about a straight line (highway-env's ``SineLane``)."""

    __slots__ = ("amplitude", "phase", "pulsation")

    def __init__(self, data: dict[str, Any]):
        super().__init__(data)
        for name in ("amplitude", "pulsation", "phase"):
            self._set(name, float(data[name]))

    def position(self, longitudinal: float, lateral: float) -> np.ndarray:
        """The world position of lane coordinates [m]."""
        offset = self.amplitude * np.sin(self.pulsation * longitudinal + self.phase)
        return super().position(longitudinal, lateral + offset)

    def heading_at(self, longitudinal: float) -> float:
        """The lane's heading at a longitudinal coordinate [rad]."""
        slope = self.amplitude * self.pulsation * np.cos(self.pulsation * longitudinal + self.phase)
        return float(super().heading_at(longitudinal) + np.arctan(slope))

    def local_coordinates(self, position: Any) -> tuple[float, float]:
        """The (longitudinal, lateral) lane coordinates of a world position [m]."""
        longitudinal, lateral = super().local_coordinates(position)
        offset = self.amplitude * np.sin(self.pulsation * longitudinal + self.phase)
        return longitudinal, float(lateral - offset)

    def __repr__(self) -> str:
        return f"SineLaneView(start={self.start.tolist()}, end={self.end.tolist()})"


class CircularLaneView(LaneView):
    """An arc of a circle (highway-env's ``CircularLane``).

    ``direction`` is 1 when the phase grows along the lane (``clockwise``), else -1.
    """

    __slots__ = ("center", "clockwise", "end_phase", "radius", "start_phase")

    def __init__(self, data: dict[str, Any]):
        clockwise = bool(data["clockwise"])
        radius = float(data["radius"])
        start_phase, end_phase = float(data["start_phase"]), float(data["end_phase"])
        direction = 1 if clockwise else -1
        self._set_sides(data, radius * (end_phase - start_phase) * direction)
        for name, value in (
            ("center", np.array(data["center"], dtype=float)),
            ("radius", radius),
            ("start_phase", start_phase),
            ("end_phase", end_phase),
            ("clockwise", clockwise),
            ("direction", direction),
        ):
            self._set(name, value)
        self._set("start", self.position(0, 0))
        self._set("end", self.position(self.length, 0))
        self._set("heading", self.heading_at(0))
        self._set("direction_lateral", None)

    def position(self, longitudinal: float, lateral: float) -> np.ndarray:
        """The world position of lane coordinates [m]."""
        phi = self.direction * longitudinal / self.radius + self.start_phase
        radius = self.radius - lateral * self.direction
        return self.center + radius * np.array([np.cos(phi), np.sin(phi)])

    def heading_at(self, longitudinal: float) -> float:
        """The lane's heading at a longitudinal coordinate [rad]."""
        phi = self.direction * longitudinal / self.radius + self.start_phase
        return float(phi + np.pi / 2 * self.direction)

    def local_coordinates(self, position: Any) -> tuple[float, float]:
        """The (longitudinal, lateral) lane coordinates of a world position [m]."""
        delta = np.asarray(position, dtype=float) - self.center
        phi = float(np.arctan2(delta[1], delta[0]))
        phi = self.start_phase + _wrap_to_pi(phi - self.start_phase)
        r = float(np.linalg.norm(delta))
        longitudinal = self.direction * (phi - self.start_phase) * self.radius
        return float(longitudinal), float(self.direction * (self.radius - r))

    def __repr__(self) -> str:
        return (
            f"CircularLaneView(center={self.center.tolist()}, radius={self.radius}, "
            f"phases=[{self.start_phase}, {self.end_phase}])"
        )


def _lane(data: dict[str, Any]) -> LaneView:
    kind = data.get("kind", "straight")
    return {"straight": LaneView, "sine": SineLaneView, "circular": CircularLaneView}[kind](data)


class NetworkView(_ReadOnly):
    """The road network: ``graph[from][to]`` is the list of lanes of the road ``from -> to``."""

    __slots__ = ("graph",)

    def __init__(self, lanes: list[dict[str, Any]]):
        graph: dict[str, dict[str, list[LaneView]]] = {}
        for lane in lanes:
            start, end, _ = _index(lane["index"])
            graph.setdefault(start, {}).setdefault(end, []).append(_lane(lane))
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
            "route",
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
            # No vehicle of highway-v0 follows a route (highway-env's is None there too);
            # a route step names a road and, or not, a lane: (from, to, id or None).
            ("route", _route(data.get("route"))),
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


class ObjectView(_ReadOnly):
    """A static object of the road.

    An ``Obstacle`` is solid (merge's ramp end); a ``Landmark`` is hit, not crashed into.
    """

    __slots__ = ("crashed", "heading", "hit", "kind", "lane_index", "position", "speed")

    LENGTH = 2.0
    WIDTH = 2.0

    def __init__(self, data: dict[str, Any]):
        position = np.array(data["position"], dtype=float)
        position.setflags(write=False)
        for name, value in (
            ("kind", str(data["kind"])),
            ("position", position),
            ("heading", float(data["heading"])),
            ("speed", float(data["speed"])),
            ("lane_index", _index(data["lane_index"])),
            ("crashed", bool(data["crashed"])),
            ("hit", bool(data["hit"])),
        ):
            object.__setattr__(self, name, value)

    def __repr__(self) -> str:
        return f"ObjectView({self.kind}, position={self.position.tolist()})"


class RoadView(_ReadOnly):
    """The road: its ``network``, its ``vehicles`` in road order and its ``objects``."""

    __slots__ = ("network", "objects", "vehicles")

    def __init__(
        self,
        network: NetworkView,
        vehicles: list[VehicleView],
        objects: list[ObjectView] | None = None,
    ):
        object.__setattr__(self, "network", network)
        object.__setattr__(self, "vehicles", vehicles)
        object.__setattr__(self, "objects", list(objects or []))


class SceneViews:
    """One snapshot of the scene: the road with its vehicles, and the ego among them."""

    def __init__(self, text: str):
        data = json.loads(text)
        vehicles = [VehicleView(v) for v in data["vehicles"]]
        objects = [ObjectView(o) for o in data.get("objects", [])]
        self.road = RoadView(NetworkView(data["lanes"]), vehicles, objects)
        self.vehicle = vehicles[data["ego"]]
        self.controlled_vehicles = [vehicles[k] for k in data.get("controlled", [data["ego"]])]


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
