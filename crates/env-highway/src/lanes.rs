//! Lanes of every kind highway-env's scenarios build (`road/lane.py`): straight in any
//! direction, sinusoidal, and circular arcs either way round, with their line types, width,
//! speed limit, `forbidden` and `priority`, and the geometry the reference computes on them.
//!
//! The arithmetic follows the reference term by term, in its order, so the answers match
//! its numbers: a position is `start + s * direction + r * lateral_direction`, evaluated
//! left to right; a dot product is `x0 * y0 + x1 * y1`. On the recorded golden file
//! (`data/golden/road_network.json`) every value matches bit for bit; the
//! reference takes its dot products and norms from BLAS, which on another CPU may fuse a
//! multiply and an add, a difference of an ulp at most, far inside the golden tolerance.
//!
//! The straight highway of highway-v0 keeps its own lane type ([`crate::road::StraightLane`],
//! along +x), whose arithmetic is this one's for the direction `(1, 0)`.

use serde_json::Value;

use crate::error::{Error, Result};
use crate::geometry::LaneGeometry;
pub use crate::road::LineType;
use crate::road::wrap_to_pi;

/// Default lane width \[m\] (`AbstractLane.DEFAULT_WIDTH`).
pub const DEFAULT_WIDTH: f64 = 4.0;
/// Vehicle length used by the lane geometry \[m\] (`AbstractLane.VEHICLE_LENGTH`).
pub const VEHICLE_LENGTH: f64 = 5.0;
/// Speed limit of a lane built without one \[m/s\] (the lane constructors' default).
pub const DEFAULT_SPEED_LIMIT: f64 = 20.0;
/// The largest coordinate, radius or length a lane config may give \[m\]: far beyond any
/// road, and small enough that every sum and product of the geometry stays finite.
pub const MAX_COORDINATE: f64 = 1e9;

/// What every lane has besides its centre line.
#[derive(Debug, Clone, PartialEq)]
pub struct LaneSides {
    /// Lane width \[m\].
    pub width: f64,
    /// Lines on the (left, right) side.
    pub line_types: [LineType; 2],
    /// Lane changes into this lane are forbidden.
    pub forbidden: bool,
    /// Speed limit \[m/s\].
    pub speed_limit: f64,
    /// Priority level, for right of way (higher goes first).
    pub priority: i64,
}

impl Default for LaneSides {
    fn default() -> Self {
        LaneSides {
            width: DEFAULT_WIDTH,
            line_types: [LineType::Striped, LineType::Striped],
            forbidden: false,
            speed_limit: DEFAULT_SPEED_LIMIT,
            priority: 0,
        }
    }
}

/// A straight lane from `start` to `end`, in any direction (`StraightLane`).
#[derive(Debug, Clone, PartialEq)]
pub struct Straight {
    /// Start of the centre line \[m\].
    pub start: [f64; 2],
    /// End of the centre line \[m\].
    pub end: [f64; 2],
    /// Heading of the lane \[rad\].
    pub heading: f64,
    /// Length \[m\].
    pub length: f64,
    /// Unit vector from start to end.
    pub direction: [f64; 2],
    /// `direction` turned a quarter to the left.
    pub direction_lateral: [f64; 2],
}

impl Straight {
    /// The lane from `start` to `end` (distinct points).
    pub fn new(start: [f64; 2], end: [f64; 2]) -> Self {
        let delta = [end[0] - start[0], end[1] - start[1]];
        let length = (delta[0] * delta[0] + delta[1] * delta[1]).sqrt();
        let direction = [delta[0] / length, delta[1] / length];
        Straight {
            start,
            end,
            heading: delta[1].atan2(delta[0]),
            length,
            direction,
            direction_lateral: [-direction[1], direction[0]],
        }
    }

    fn position(&self, longitudinal: f64, lateral: f64) -> [f64; 2] {
        let (d, l) = (self.direction, self.direction_lateral);
        [
            self.start[0] + longitudinal * d[0] + lateral * l[0],
            self.start[1] + longitudinal * d[1] + lateral * l[1],
        ]
    }

    #[inline]
    fn local_coordinates(&self, position: [f64; 2]) -> (f64, f64) {
        let delta = [position[0] - self.start[0], position[1] - self.start[1]];
        (
            delta[0] * self.direction[0] + delta[1] * self.direction[1],
            delta[0] * self.direction_lateral[0] + delta[1] * self.direction_lateral[1],
        )
    }
}

/// A straight lane whose centre line swings sideways as a sine (`SineLane`).
#[derive(Debug, Clone, PartialEq)]
pub struct Sine {
    /// The straight lane it swings about.
    pub base: Straight,
    /// Amplitude of the swing \[m\].
    pub amplitude: f64,
    /// Pulsation \[rad/m\].
    pub pulsation: f64,
    /// Phase at the start \[rad\].
    pub phase: f64,
}

impl Sine {
    fn offset(&self, longitudinal: f64) -> f64 {
        self.amplitude * (self.pulsation * longitudinal + self.phase).sin()
    }
}

/// An arc of a circle, clockwise (increasing phase) or not (`CircularLane`).
#[derive(Debug, Clone, PartialEq)]
pub struct Circular {
    /// Centre \[m\].
    pub center: [f64; 2],
    /// Radius \[m\].
    pub radius: f64,
    /// Phase of the start \[rad\].
    pub start_phase: f64,
    /// Phase of the end \[rad\].
    pub end_phase: f64,
    /// `true`: the phase grows along the lane (`direction` 1); `false`: it falls (-1).
    pub clockwise: bool,
    /// Length of the arc \[m\] (`radius * (end_phase - start_phase) * direction`).
    pub length: f64,
}

impl Circular {
    /// The arc from `start_phase` to `end_phase` about `center`.
    pub fn new(
        center: [f64; 2],
        radius: f64,
        start_phase: f64,
        end_phase: f64,
        clockwise: bool,
    ) -> Self {
        let direction = if clockwise { 1.0 } else { -1.0 };
        Circular {
            center,
            radius,
            start_phase,
            end_phase,
            clockwise,
            length: radius * (end_phase - start_phase) * direction,
        }
    }

    fn direction(&self) -> f64 {
        if self.clockwise { 1.0 } else { -1.0 }
    }

    fn phase_at(&self, longitudinal: f64) -> f64 {
        self.direction() * longitudinal / self.radius + self.start_phase
    }
}

impl Circular {
    /// The box of the arc from the start phase to the end phase: its ends and the points
    /// of the circle at a multiple of a quarter turn between them; the whole circle's box
    /// when the arc is not a sweep of at most a turn.
    fn arc_bounds(&self) -> [f64; 4] {
        use std::f64::consts::FRAC_PI_2;
        let at = |phi: f64| {
            [
                self.center[0] + self.radius * phi.cos(),
                self.center[1] + self.radius * phi.sin(),
            ]
        };
        let (lo, hi) = (
            self.start_phase.min(self.end_phase),
            self.start_phase.max(self.end_phase),
        );
        let one_sweep = self.length >= 0.0 && hi - lo <= 4.0 * FRAC_PI_2;
        if !one_sweep {
            let r = self.radius.abs();
            return [
                self.center[0] - r,
                self.center[1] - r,
                self.center[0] + r,
                self.center[1] + r,
            ];
        }
        let mut b = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        let mut take = |p: [f64; 2]| {
            b = [
                b[0].min(p[0]),
                b[1].min(p[1]),
                b[2].max(p[0]),
                b[3].max(p[1]),
            ];
        };
        take(at(self.start_phase));
        take(at(self.end_phase));
        let first = (lo / FRAC_PI_2).ceil() as i64;
        let last = (hi / FRAC_PI_2).floor() as i64;
        for k in first..=last {
            take(at(k as f64 * FRAC_PI_2));
        }
        b
    }
}

/// The centre line of a lane, one of the kinds the scenarios build.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// A straight line.
    Straight(Straight),
    /// A sine about a straight line.
    Sine(Sine),
    /// An arc of a circle.
    Circular(Circular),
}

/// A lane: its centre line and its sides.
#[derive(Debug, Clone, PartialEq)]
pub struct Lane {
    /// The centre line.
    pub shape: Shape,
    /// Width, lines, speed limit, `forbidden`, priority.
    pub sides: LaneSides,
}

impl Lane {
    /// A straight lane from `start` to `end`.
    pub fn straight(start: [f64; 2], end: [f64; 2], sides: LaneSides) -> Self {
        Lane {
            shape: Shape::Straight(Straight::new(start, end)),
            sides,
        }
    }

    /// A sinusoidal lane about the line from `start` to `end`.
    pub fn sine(
        start: [f64; 2],
        end: [f64; 2],
        amplitude: f64,
        pulsation: f64,
        phase: f64,
        sides: LaneSides,
    ) -> Self {
        Lane {
            shape: Shape::Sine(Sine {
                base: Straight::new(start, end),
                amplitude,
                pulsation,
                phase,
            }),
            sides,
        }
    }

    /// A circular lane.
    pub fn circular(
        center: [f64; 2],
        radius: f64,
        start_phase: f64,
        end_phase: f64,
        clockwise: bool,
        sides: LaneSides,
    ) -> Self {
        Lane {
            shape: Shape::Circular(Circular::new(
                center,
                radius,
                start_phase,
                end_phase,
                clockwise,
            )),
            sides,
        }
    }

    /// Length of the centre line \[m\].
    pub fn length(&self) -> f64 {
        match &self.shape {
            Shape::Straight(l) => l.length,
            Shape::Sine(l) => l.base.length,
            Shape::Circular(l) => l.length,
        }
    }

    /// World position of the local coordinates `(longitudinal, lateral)` \[m\].
    pub fn position(&self, longitudinal: f64, lateral: f64) -> [f64; 2] {
        match &self.shape {
            Shape::Straight(l) => l.position(longitudinal, lateral),
            Shape::Sine(l) => l
                .base
                .position(longitudinal, lateral + l.offset(longitudinal)),
            Shape::Circular(l) => {
                let phi = l.phase_at(longitudinal);
                let r = l.radius - lateral * l.direction();
                [l.center[0] + r * phi.cos(), l.center[1] + r * phi.sin()]
            }
        }
    }

    /// Local coordinates `(longitudinal, lateral)` of a world position \[m\].
    pub fn local_coordinates(&self, position: [f64; 2]) -> (f64, f64) {
        match &self.shape {
            Shape::Straight(l) => l.local_coordinates(position),
            Shape::Sine(l) => {
                let (longitudinal, lateral) = l.base.local_coordinates(position);
                (longitudinal, lateral - l.offset(longitudinal))
            }
            Shape::Circular(l) => {
                let delta = [position[0] - l.center[0], position[1] - l.center[1]];
                let phi = delta[1].atan2(delta[0]);
                let phi = l.start_phase + wrap_to_pi(phi - l.start_phase);
                let r = (delta[0] * delta[0] + delta[1] * delta[1]).sqrt();
                let d = l.direction();
                (d * (phi - l.start_phase) * l.radius, d * (l.radius - r))
            }
        }
    }

    /// Heading of the lane at a longitudinal coordinate \[rad\].
    pub fn heading_at(&self, longitudinal: f64) -> f64 {
        match &self.shape {
            Shape::Straight(l) => l.heading,
            Shape::Sine(l) => {
                let slope =
                    l.amplitude * l.pulsation * (l.pulsation * longitudinal + l.phase).cos();
                l.base.heading + slope.atan()
            }
            Shape::Circular(l) => {
                l.phase_at(longitudinal) + std::f64::consts::PI / 2.0 * l.direction()
            }
        }
    }

    /// An axis-aligned box no farther from any position than the lane's
    /// [`Lane::distance`] (which is at least the distance to the centre line's band: the
    /// segment of a straight lane, the segment widened by the amplitude of a sine, the arc of
    /// a circular lane), as `[min_x, min_y, max_x, max_y]`; `None` when the lane's
    /// arithmetic may give NaN for finite positions (a zero-length base) or is not finite.
    pub fn bounds(&self) -> Option<[f64; 4]> {
        let segment = |l: &Straight, widen: f64| -> Option<[f64; 4]> {
            let positive = l.length > 0.0;
            if !positive {
                return None;
            }
            let n = l.direction_lateral;
            let (wx, wy) = (widen * n[0].abs(), widen * n[1].abs());
            Some([
                l.start[0].min(l.end[0]) - wx,
                l.start[1].min(l.end[1]) - wy,
                l.start[0].max(l.end[0]) + wx,
                l.start[1].max(l.end[1]) + wy,
            ])
        };
        let b = match &self.shape {
            Shape::Straight(l) => segment(l, 0.0)?,
            Shape::Sine(l) => segment(&l.base, l.amplitude.abs())?,
            Shape::Circular(l) => l.arc_bounds(),
        };
        b.iter().all(|x| x.is_finite()).then_some(b)
    }

    /// Width at a longitudinal coordinate \[m\] (the same everywhere on these lanes).
    pub fn width_at(&self, _longitudinal: f64) -> f64 {
        self.sides.width
    }

    /// Whether a position is on the lane, within `margin` more than half its width
    /// (`on_lane`).
    pub fn on_lane(&self, position: [f64; 2], margin: f64) -> bool {
        let (longitudinal, lateral) = self.local_coordinates(position);
        self.on_lane_at(longitudinal, lateral, margin)
    }

    /// [`Lane::on_lane`] from known local coordinates.
    #[inline]
    pub fn on_lane_at(&self, longitudinal: f64, lateral: f64, margin: f64) -> bool {
        lateral.abs() <= self.width_at(longitudinal) / 2.0 + margin
            && -VEHICLE_LENGTH <= longitudinal
            && longitudinal < self.length() + VEHICLE_LENGTH
    }

    /// The local coordinates of a position if it is on the lane within `margin`
    /// ([`Lane::on_lane`]), else `None`. The same answer and coordinates as
    /// `local_coordinates` then `on_lane_at`; an arc first tests the lateral distance, which
    /// needs no angle, and measures the angle only for positions beside it.
    #[inline]
    pub fn on_lane_coordinates(&self, position: [f64; 2], margin: f64) -> Option<(f64, f64)> {
        // A straight lane's coordinates are two dot products: measured here, in line.
        if let Shape::Straight(l) = &self.shape {
            let (longitudinal, lateral) = l.local_coordinates(position);
            return self
                .on_lane_at(longitudinal, lateral, margin)
                .then_some((longitudinal, lateral));
        }
        if let Shape::Circular(l) = &self.shape {
            let delta = [position[0] - l.center[0], position[1] - l.center[1]];
            let r = (delta[0] * delta[0] + delta[1] * delta[1]).sqrt();
            let lateral = l.direction() * (l.radius - r);
            // The lateral test of `on_lane_at`, on the same number: width_at is constant.
            let beside = lateral.abs() <= self.width_at(0.0) / 2.0 + margin;
            if !beside {
                return None;
            }
        }
        let (longitudinal, lateral) = self.local_coordinates(position);
        self.on_lane_at(longitudinal, lateral, margin)
            .then_some((longitudinal, lateral))
    }

    /// Whether a vehicle at a position may change into this lane (`is_reachable_from`):
    /// never into a forbidden lane.
    pub fn is_reachable_from(&self, position: [f64; 2]) -> bool {
        if self.sides.forbidden {
            return false;
        }
        let (longitudinal, lateral) = self.local_coordinates(position);
        lateral.abs() <= 2.0 * self.width_at(longitudinal)
            && 0.0 <= longitudinal
            && longitudinal < self.length() + VEHICLE_LENGTH
    }

    /// Whether a position is past the lane's end, less half a vehicle (`after_end`). As the
    /// reference, a known longitudinal coordinate of exactly 0 is computed again from the
    /// position (its `if not longitudinal`).
    pub fn after_end(&self, position: [f64; 2], longitudinal: Option<f64>) -> bool {
        let longitudinal = match longitudinal {
            Some(s) if s != 0.0 => s,
            _ => self.local_coordinates(position).0,
        };
        longitudinal > self.length() - VEHICLE_LENGTH / 2.0
    }

    /// L1 distance from a position to the lane \[m\] (`distance`).
    pub fn distance(&self, position: [f64; 2]) -> f64 {
        let (s, r) = self.local_coordinates(position);
        r.abs() + py_max0(s - self.length()) + py_max0(0.0 - s)
    }

    /// [`Lane::distance`] plus `heading_weight` times the angle between `heading` and the
    /// lane's (`distance_with_heading`); the distance alone without a heading.
    pub fn distance_with_heading(
        &self,
        position: [f64; 2],
        heading: Option<f64>,
        heading_weight: f64,
    ) -> f64 {
        let (s, r) = self.local_coordinates(position);
        self.distance_with_heading_of(s, r, heading, heading_weight)
    }

    /// [`Lane::distance_with_heading`] of a position whose local coordinates are `(s, r)`.
    pub fn distance_with_heading_of(
        &self,
        s: f64,
        r: f64,
        heading: Option<f64>,
        heading_weight: f64,
    ) -> f64 {
        let distance = r.abs() + py_max0(s - self.length()) + py_max0(0.0 - s);
        let Some(heading) = heading else {
            return distance;
        };
        let angle = self.local_angle(heading, s).abs();
        distance + heading_weight * angle
    }

    /// Angle of `heading` to the lane at a longitudinal coordinate, in `[-pi, pi)`.
    pub fn local_angle(&self, heading: f64, longitudinal: f64) -> f64 {
        wrap_to_pi(heading - self.heading_at(longitudinal))
    }

    /// The lane of a highway-env lane config, `lane.to_config()`'s
    /// `{"class_path": ..., "config": {...}}`, with the constructors' defaults for keys
    /// it leaves out. Unknown classes and keys, and values out of range, are refused.
    pub fn from_config(config: &Value) -> Result<Self> {
        let bad = |message: String| Error::Network(format!("lane config: {message}"));
        let class = config
            .get("class_path")
            .and_then(Value::as_str)
            .ok_or_else(|| bad("expected a \"class_path\" string".into()))?;
        let params = config
            .get("config")
            .and_then(Value::as_object)
            .ok_or_else(|| bad("expected a \"config\" object".into()))?;
        let class = class.rsplit('.').next().unwrap_or(class);
        let allowed: &[&str] = match class {
            "StraightLane" => &["start", "end"],
            "SineLane" => &["start", "end", "amplitude", "pulsation", "phase"],
            "CircularLane" => &["center", "radius", "start_phase", "end_phase", "clockwise"],
            other => {
                return Err(bad(format!(
                    "unknown lane class `{other}`; known: StraightLane, SineLane, CircularLane"
                )));
            }
        };
        const SIDE_KEYS: [&str; 5] = [
            "width",
            "line_types",
            "forbidden",
            "speed_limit",
            "priority",
        ];
        if let Some(key) = params
            .keys()
            .find(|k| !allowed.contains(&k.as_str()) && !SIDE_KEYS.contains(&k.as_str()))
        {
            return Err(bad(format!(
                "unknown key `{key}` of {class}; known: {}, {}",
                allowed.join(", "),
                SIDE_KEYS.join(", ")
            )));
        }
        let number = |key: &str, default: Option<f64>| -> Result<f64> {
            match params.get(key) {
                None => default.ok_or_else(|| bad(format!("{class} needs `{key}`"))),
                Some(v) => v
                    .as_f64()
                    .filter(|x| x.is_finite() && x.abs() <= MAX_COORDINATE)
                    .ok_or_else(|| {
                        bad(format!(
                            "`{key}` of {class}: expected a number of magnitude at most {MAX_COORDINATE:e}, got {v}"
                        ))
                    }),
            }
        };
        let point = |key: &str| -> Result<[f64; 2]> {
            let v = params
                .get(key)
                .ok_or_else(|| bad(format!("{class} needs `{key}`")))?;
            let xs = v
                .as_array()
                .filter(|a| a.len() == 2)
                .ok_or_else(|| bad(format!("`{key}` of {class}: expected [x, y], got {v}")))?;
            let mut out = [0.0; 2];
            for (o, x) in out.iter_mut().zip(xs) {
                *o = x
                    .as_f64()
                    .filter(|x| x.is_finite() && x.abs() <= MAX_COORDINATE)
                    .ok_or_else(|| {
                        bad(format!(
                            "`{key}` of {class}: expected finite coordinates of magnitude at most {MAX_COORDINATE:e}, got {v}"
                        ))
                    })?;
            }
            Ok(out)
        };
        let flag = |key: &str, default: bool| -> Result<bool> {
            match params.get(key) {
                None => Ok(default),
                Some(v) => v.as_bool().ok_or_else(|| {
                    bad(format!(
                        "`{key}` of {class}: expected true or false, got {v}"
                    ))
                }),
            }
        };
        let width = number("width", Some(DEFAULT_WIDTH))?;
        if width <= 0.0 {
            return Err(bad(format!("`width` of {class}: must be > 0, got {width}")));
        }
        let line_types = match params.get("line_types") {
            None | Some(Value::Null) => [LineType::Striped, LineType::Striped],
            Some(v) => {
                let kinds = v.as_array().filter(|a| a.len() == 2).ok_or_else(|| {
                    bad(format!(
                        "`line_types` of {class}: expected two line types, got {v}"
                    ))
                })?;
                let kind = |k: &Value| -> Result<LineType> {
                    match k.as_u64() {
                        Some(0) => Ok(LineType::None),
                        Some(1) => Ok(LineType::Striped),
                        Some(2) => Ok(LineType::Continuous),
                        Some(3) => Ok(LineType::ContinuousLine),
                        _ => Err(bad(format!(
                            "`line_types` of {class}: a line type is 0 (none), 1 (striped), 2 (continuous) or 3 (continuous line), got {k}"
                        ))),
                    }
                };
                [kind(&kinds[0])?, kind(&kinds[1])?]
            }
        };
        let priority = match params.get("priority") {
            None => 0,
            Some(v) => v.as_i64().ok_or_else(|| {
                bad(format!(
                    "`priority` of {class}: expected an integer, got {v}"
                ))
            })?,
        };
        let sides = LaneSides {
            width,
            line_types,
            forbidden: flag("forbidden", false)?,
            speed_limit: number("speed_limit", Some(DEFAULT_SPEED_LIMIT))?,
            priority,
        };
        match class {
            "StraightLane" | "SineLane" => {
                let (start, end) = (point("start")?, point("end")?);
                if start == end {
                    return Err(bad(format!(
                        "{class} from {start:?} to itself: the start and end must differ"
                    )));
                }
                if class == "StraightLane" {
                    Ok(Lane::straight(start, end, sides))
                } else {
                    Ok(Lane::sine(
                        start,
                        end,
                        number("amplitude", None)?,
                        number("pulsation", None)?,
                        number("phase", None)?,
                        sides,
                    ))
                }
            }
            _ => {
                let radius = number("radius", None)?;
                if radius <= 0.0 {
                    return Err(bad(format!(
                        "`radius` of CircularLane: must be > 0, got {radius}"
                    )));
                }
                Ok(Lane::circular(
                    point("center")?,
                    radius,
                    number("start_phase", None)?,
                    number("end_phase", None)?,
                    flag("clockwise", true)?,
                    sides,
                ))
            }
        }
    }
}

/// Python's `max(x, 0)`: `x` unless `0 > x`.
#[inline]
fn py_max0(x: f64) -> f64 {
    if 0.0 > x { 0.0 } else { x }
}

impl LaneGeometry for Lane {
    fn local_coordinates(&self, position: [f64; 2]) -> (f64, f64) {
        Lane::local_coordinates(self, position)
    }
    fn heading_at(&self, longitudinal: f64) -> f64 {
        Lane::heading_at(self, longitudinal)
    }
    fn is_on_lane(&self, position: [f64; 2]) -> bool {
        self.on_lane(position, 0.0)
    }
    fn reachable_from(&self, position: [f64; 2]) -> bool {
        self.is_reachable_from(position)
    }
    fn is_after_end(&self, position: [f64; 2]) -> bool {
        self.after_end(position, None)
    }
    fn is_after_end_at(&self, position: [f64; 2], longitudinal: f64) -> bool {
        self.after_end(position, Some(longitudinal))
    }
    fn limit(&self) -> f64 {
        self.sides.speed_limit
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn a_straight_lane_along_x_gives_the_highway_lane_s_coordinates() {
        let lane = Lane::straight([10.0, 4.0], [110.0, 4.0], LaneSides::default());
        let road = crate::road::StraightLane {
            start: [10.0, 4.0],
            length: 100.0,
            width: DEFAULT_WIDTH,
            speed_limit: DEFAULT_SPEED_LIMIT,
            line_types: [LineType::Striped, LineType::Striped],
            forbidden: false,
        };
        for p in [[12.5, 3.0], [-40.0, 9.5], [300.25, -1.0]] {
            assert_eq!(lane.local_coordinates(p), road.local_coordinates(p));
            let (s, r) = lane.local_coordinates(p);
            assert_eq!(lane.position(s, r), road.position(s, r));
        }
        assert_eq!(lane.heading_at(3.0), 0.0);
    }

    #[test]
    fn circular_lanes_go_either_way_round() {
        let sides = LaneSides::default();
        let ccw = Lane::circular(
            [0.0, 0.0],
            10.0,
            0.0,
            std::f64::consts::PI,
            true,
            sides.clone(),
        );
        let cw = Lane::circular([0.0, 0.0], 10.0, 0.0, -std::f64::consts::PI, false, sides);
        assert!((ccw.length() - 10.0 * std::f64::consts::PI).abs() < 1e-12);
        assert!((cw.length() - ccw.length()).abs() < 1e-12);
        // A quarter along, on opposite sides of the x axis.
        let quarter = ccw.length() / 2.0;
        let (a, b) = (ccw.position(quarter, 0.0), cw.position(quarter, 0.0));
        assert!(a[1] > 9.99 && b[1] < -9.99, "{a:?} {b:?}");
        // The lateral coordinate points left of the direction of travel on both.
        let (_, left_of_ccw) = ccw.local_coordinates([0.0, 9.0]);
        let (_, left_of_cw) = cw.local_coordinates([0.0, -11.0]);
        assert!(left_of_ccw > 0.0 && left_of_cw > 0.0);
    }

    #[test]
    fn a_lane_config_is_read_with_defaults_and_refused_with_the_reason() {
        let lane = Lane::from_config(&json!({
            "class_path": "highway_env.road.lane.SineLane",
            "config": {"start": [0, 0], "end": [100, 0], "amplitude": 2.0, "pulsation": 0.1, "phase": 0.0}
        }))
        .unwrap();
        assert_eq!(lane.sides, LaneSides::default());
        for (config, says) in [
            (
                json!({"class_path": "x.PolyLane", "config": {}}),
                "unknown lane class `PolyLane`",
            ),
            (
                json!({"class_path": "StraightLane", "config": {"start": [0, 0], "end": [0, 0]}}),
                "must differ",
            ),
            (
                json!({"class_path": "StraightLane", "config": {"start": [0, 0], "end": [1, 0], "widht": 3}}),
                "unknown key `widht`",
            ),
            (
                json!({"class_path": "CircularLane", "config": {"center": [0, 0], "radius": -1, "start_phase": 0, "end_phase": 1}}),
                "`radius` of CircularLane: must be > 0",
            ),
            (
                json!({"class_path": "StraightLane", "config": {"start": [0, 1e300], "end": [1, 0]}}),
                "magnitude at most",
            ),
            (
                json!({"class_path": "StraightLane", "config": {"start": [0, 0], "end": [1, 0], "line_types": [1, 7]}}),
                "a line type is 0",
            ),
        ] {
            let err = Lane::from_config(&config).unwrap_err().to_string();
            assert!(err.contains(says), "{err}");
        }
    }

    #[test]
    fn after_end_recomputes_a_known_longitudinal_of_zero_as_the_reference_does() {
        let lane = Lane::straight([0.0, 0.0], [10.0, 0.0], LaneSides::default());
        // Past the end (s = 20), though the caller said 0: the reference's `if not longitudinal`.
        assert!(lane.after_end([20.0, 0.0], Some(0.0)));
        assert!(!lane.after_end([20.0, 0.0], Some(1.0)));
        assert!(lane.after_end([20.0, 0.0], None));
    }
}
