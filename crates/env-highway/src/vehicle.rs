//! Vehicles: the kinematic bicycle model (`vehicle/kinematics.py`), the lane and speed
//! controllers of `ControlledVehicle` and the discrete speeds of `MDPVehicle` (`vehicle/controller.py`).

use std::f64::consts::PI;

use crate::geometry::{LaneGeometry, Lanes};
use crate::road::{RoadNetwork, wrap_to_pi};

/// Vehicle length \[m\] (`Vehicle.LENGTH`).
pub const LENGTH: f64 = 5.0;

/// The parameters of `Vehicle.create_random`, which places the traffic of a new scene.
/// The IDM exponent of a vehicle until it is randomised \[\] (`IDMVehicle.DELTA`).
pub const DELTA: f64 = 4.0;
/// Traffic speeds at reset are uniform in these fractions of the lane's speed limit (`Vehicle.create_random`).
pub const TRAFFIC_SPEED_FRACTIONS: [f64; 2] = [0.7, 0.8];
/// Base spawn gap \[m\] and its growth with speed \[s\] (`default_spacing = 12 + 1.0 * speed`).
pub const SPAWN_GAP: [f64; 2] = [12.0, 1.0];
/// Decay of the spawn gap with the number of lanes \[1/lane\] (`exp(-5/40 * lanes)`).
pub const SPAWN_LANE_DECAY: f64 = -5.0 / 40.0;
/// Random factor range of each spawn gap (`uniform(0.9, 1.1)`).
pub const SPAWN_JITTER: [f64; 2] = [0.9, 1.1];
/// Vehicle width \[m\] (`Vehicle.WIDTH`).
pub const WIDTH: f64 = 2.0;
/// Maximum reachable speed \[m/s\] (`Vehicle.MAX_SPEED`).
pub const MAX_SPEED: f64 = 40.0;
/// Minimum reachable speed \[m/s\] (`Vehicle.MIN_SPEED`).
pub const MIN_SPEED: f64 = -40.0;

/// Speed controller time constant \[s\] (`ControlledVehicle.TAU_ACC`).
pub const TAU_ACC: f64 = 0.6;
/// Heading controller time constant \[s\] (`ControlledVehicle.TAU_HEADING`).
pub const TAU_HEADING: f64 = 0.2;
/// Lateral position controller time constant \[s\] (`ControlledVehicle.TAU_LATERAL`).
pub const TAU_LATERAL: f64 = 0.6;
/// Pursuit look-ahead time \[s\]: half of `TAU_HEADING` (`ControlledVehicle.TAU_PURSUIT`).
pub const TAU_PURSUIT: f64 = 0.5 * TAU_HEADING;
/// Speed controller gain \[1/s\] (`ControlledVehicle.KP_A`).
pub const KP_A: f64 = 1.0 / TAU_ACC;
/// Heading controller gain \[1/s\] (`ControlledVehicle.KP_HEADING`).
pub const KP_HEADING: f64 = 1.0 / TAU_HEADING;
/// Lateral position controller gain \[1/s\] (`ControlledVehicle.KP_LATERAL`).
pub const KP_LATERAL: f64 = 1.0 / TAU_LATERAL;
/// Steering limit \[rad\] (`ControlledVehicle.MAX_STEERING_ANGLE`).
pub const MAX_STEERING_ANGLE: f64 = PI / 3.0;
/// Target speed step of a plain `ControlledVehicle` \[m/s\] (`ControlledVehicle.DELTA_SPEED`).
pub const DELTA_SPEED: f64 = 5.0;
/// The ego's default target speeds \[m/s\] (`MDPVehicle.DEFAULT_TARGET_SPEEDS = linspace(20, 30, 3)`).
pub const DEFAULT_TARGET_SPEEDS: [f64; 3] = [20.0, 25.0, 30.0];

/// The low-level command a vehicle applies until it acts again.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Control {
    /// Front wheel angle \[rad\].
    pub steering: f64,
    /// Acceleration \[m/s^2\].
    pub acceleration: f64,
}

/// The behaviour class of a vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VehicleKind {
    /// The controlled ego vehicle (`MDPVehicle`).
    Mdp,
    /// Traffic driven by IDM and MOBIL (`IDMVehicle`).
    Idm,
}

impl VehicleKind {
    /// The reference's class name.
    pub fn name(self) -> &'static str {
        match self {
            VehicleKind::Mdp => "MDPVehicle",
            VehicleKind::Idm => "IDMVehicle",
        }
    }
}

/// What the IDM needs of the vehicle or object ahead: where it is and how it moves.
pub trait Body {
    /// Centre position \[m\].
    fn centre(&self) -> [f64; 2];
    /// Velocity \[m/s\].
    fn moving(&self) -> [f64; 2];
}

/// One vehicle on a road: the union of the reference's `Vehicle`,
/// `ControlledVehicle`, `MDPVehicle` and `IDMVehicle` state. `N` is the road it drives
/// on: highway-v0's straight road unless said.
#[derive(Debug, Clone, PartialEq)]
pub struct Vehicle<N: Lanes = RoadNetwork> {
    /// Behaviour class.
    pub kind: VehicleKind,
    /// Centre position \[m\].
    pub position: [f64; 2],
    /// Heading \[rad\].
    pub heading: f64,
    /// Speed \[m/s\].
    pub speed: f64,
    /// The lane the vehicle is on (closest lane, updated after every step).
    pub lane_index: N::Index,
    /// The lane the vehicle is steering to.
    pub target_lane_index: N::Index,
    /// The planned route (`ControlledVehicle.route`), followed at the ends of lanes.
    pub route: N::Route,
    /// The speed the vehicle is tracking \[m/s\].
    pub target_speed: f64,
    /// Crashed vehicles brake to a stop with zero steering.
    pub crashed: bool,
    /// Whether this vehicle checks its own collisions.
    pub check_collisions: bool,
    /// The command applied at the next step.
    pub action: Control,
    /// A collision displacement applied (and turned into a crash) at the next step.
    pub impact: Option<[f64; 2]>,
    /// IDM: time since the last lane change decision \[s\].
    pub timer: f64,
    /// IDM: exponent of the velocity term (`DELTA`, randomised per vehicle).
    pub delta: f64,
    /// IDM: whether MOBIL lane changes are enabled.
    pub enable_lane_change: bool,
    /// Ego: index of the current target speed in `target_speeds`.
    pub speed_index: usize,
    /// Ego: the discrete target speeds \[m/s\].
    pub target_speeds: Vec<f64>,
    /// On a regulated road, told to yield, with the regulation steps since
    /// (`is_yielding`, `yield_timer`); `None` when free.
    pub yielding: Option<u32>,
    /// `(cos, sin)` of the heading it was computed for: saves the trigonometry in
    /// the hot paths, and is ignored whenever `heading` has changed since.
    dir_cache: DirectionCache,
    /// Its coordinates on its lane where the last step left it (roads whose
    /// [`Lanes::REMEMBERS_COORDINATES`]): a frame's decisions ask for them several times;
    /// ignored for another lane or once the position has changed.
    coordinates: CoordinatesCache<N::Index>,
}

/// A lane, a position and the position's coordinates on the lane. Never part of a
/// vehicle's identity.
#[derive(Debug, Clone, Copy, Default)]
struct CoordinatesCache<I>(Option<(I, [u64; 2], (f64, f64))>);

impl<I> PartialEq for CoordinatesCache<I> {
    fn eq(&self, _other: &Self) -> bool {
        true
    }
}

/// A heading and its unit vector. Never part of a vehicle's identity.
#[derive(Debug, Clone, Copy, Default)]
struct DirectionCache {
    heading: f64,
    dir: [f64; 2],
}

impl PartialEq for DirectionCache {
    fn eq(&self, _other: &Self) -> bool {
        true
    }
}

impl DirectionCache {
    fn of(heading: f64) -> Self {
        DirectionCache {
            heading,
            dir: [heading.cos(), heading.sin()],
        }
    }
}

/// `utils.not_zero` with eps 1e-2.
#[inline]
pub(crate) fn not_zero(x: f64) -> f64 {
    const EPS: f64 = 1e-2;
    if x.abs() > EPS {
        x
    } else if x >= 0.0 {
        EPS
    } else {
        -EPS
    }
}

/// Below this magnitude sin, tan, asin and atan of `x` are `x` itself: their next Taylor
/// term is at most `x^3 / 3`, under a third of `x`'s half-ulp, so the correctly rounded
/// value is `x`, which the C library returns (a test below checks it on 10^6 arguments).
pub(crate) const ODD_IDENTITY_BELOW: f64 = 1e-8;

/// `f(x)` for one of the odd functions that are the identity below
/// [`ODD_IDENTITY_BELOW`]: `x` there (zeros keep their sign), without the call; most
/// vehicles drive straight, with every angle of their controller exactly 0.
#[inline]
pub(crate) fn odd(x: f64, f: fn(f64) -> f64) -> f64 {
    if x.abs() < ODD_IDENTITY_BELOW {
        x
    } else {
        f(x)
    }
}

/// `np.clip` on a scalar.
#[inline]
pub(crate) fn clip(x: f64, lo: f64, hi: f64) -> f64 {
    if x < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}

/// The corners of a `length` x `width` rectangle centred at `position` and turned to the
/// unit vector `[c, s]`, closed (first corner repeated), as `RoadObject.polygon`.
pub fn rectangle(position: [f64; 2], [c, s]: [f64; 2], length: f64, width: f64) -> [[f64; 2]; 5] {
    let pts = [
        [-length / 2.0, -width / 2.0],
        [-length / 2.0, width / 2.0],
        [length / 2.0, width / 2.0],
        [length / 2.0, -width / 2.0],
    ];
    let mut out = [[0.0; 2]; 5];
    for (o, p) in out.iter_mut().zip(pts.iter()) {
        o[0] = c * p[0] + -s * p[1] + position[0];
        o[1] = s * p[0] + c * p[1] + position[1];
    }
    out[4] = out[0];
    out
}

/// Diagonal of a vehicle's rectangle \[m\].
pub fn diagonal() -> f64 {
    (LENGTH * LENGTH + WIDTH * WIDTH).sqrt()
}

impl<N: Lanes> Body for Vehicle<N> {
    #[inline]
    fn centre(&self) -> [f64; 2] {
        self.position
    }
    #[inline]
    fn moving(&self) -> [f64; 2] {
        self.velocity()
    }
}

impl<N: Lanes> Vehicle<N> {
    /// A vehicle of `kind` at rest in its closest lane, with the reference's defaults
    /// (target lane = current lane, target speed = speed, no route).
    pub fn new(
        kind: VehicleKind,
        network: &N,
        position: [f64; 2],
        heading: f64,
        speed: f64,
    ) -> Self {
        let lane_index = network.closest_lane(position, heading);
        Vehicle {
            kind,
            position,
            heading,
            speed,
            lane_index,
            target_lane_index: lane_index,
            route: N::Route::default(),
            // `target_speed or speed`
            target_speed: speed,
            crashed: false,
            check_collisions: true,
            action: Control::default(),
            impact: None,
            timer: 0.0,
            delta: DELTA,
            enable_lane_change: true,
            speed_index: 0,
            yielding: None,
            coordinates: CoordinatesCache(None),
            target_speeds: Vec::new(),
            dir_cache: DirectionCache::of(heading),
        }
    }

    /// The ego vehicle (`MDPVehicle`): its target speed snaps to the closest of `target_speeds`.
    pub fn new_mdp(
        network: &N,
        position: [f64; 2],
        heading: f64,
        speed: f64,
        target_speeds: &[f64],
    ) -> Self {
        let mut v = Vehicle::new(VehicleKind::Mdp, network, position, heading, speed);
        v.target_speeds = target_speeds.to_vec();
        v.speed_index = v.speed_to_index(v.target_speed);
        v.target_speed = v.target_speeds[v.speed_index];
        v
    }

    /// Unit vector of the heading.
    #[inline]
    pub fn direction(&self) -> [f64; 2] {
        if self.dir_cache.heading.to_bits() == self.heading.to_bits() {
            self.dir_cache.dir
        } else {
            [self.heading.cos(), self.heading.sin()]
        }
    }

    /// Bring the cached unit vector of the heading up to date.
    #[inline]
    pub(crate) fn refresh_direction(&mut self) {
        if self.dir_cache.heading.to_bits() != self.heading.to_bits() {
            self.dir_cache = DirectionCache::of(self.heading);
        }
    }

    /// Velocity `speed * direction` \[m/s\] (without the slip angle, as the reference).
    #[inline]
    pub fn velocity(&self) -> [f64; 2] {
        let d = self.direction();
        [self.speed * d[0], self.speed * d[1]]
    }

    /// Whether the vehicle is on its current lane.
    pub fn on_road(&self, network: &N) -> bool {
        network.lane_at(self.lane_index).is_on_lane(self.position)
    }

    /// Signed longitudinal distance to `other` along this vehicle's lane \[m\].
    #[inline]
    pub fn lane_distance_to(&self, other: &(impl Body + ?Sized), network: &N) -> f64 {
        let lane = network.lane_at(self.lane_index);
        lane.local_coordinates(other.centre()).0 - self.coordinates_on(network, self.lane_index).0
    }

    /// The local coordinates of the vehicle's position on `lane` (`local_coordinates`),
    /// from the step that put it there when it can be.
    #[inline]
    pub fn coordinates_on(&self, network: &N, lane: N::Index) -> (f64, f64) {
        if N::REMEMBERS_COORDINATES
            && let Some((at, position, coordinates)) = self.coordinates.0
            && at == lane
            && position == self.position.map(f64::to_bits)
        {
            return coordinates;
        }
        network.lane_at(lane).local_coordinates(self.position)
    }

    /// Index of the target speed closest to `speed`, assuming uniform target speeds
    /// (`MDPVehicle.speed_to_index`; numpy rounds half to even).
    pub fn speed_to_index(&self, speed: f64) -> usize {
        let ts = &self.target_speeds;
        let n = ts.len();
        let x = (speed - ts[0]) / (ts[n - 1] - ts[0]);
        let r = (x * (n as f64 - 1.0)).round_ties_even();
        clip(r, 0.0, n as f64 - 1.0) as usize
    }

    /// Apply the crash override and the speed limits to the stored command (`clip_actions`).
    fn clip_actions(&mut self) {
        if self.crashed {
            self.action.steering = 0.0;
            self.action.acceleration = -self.speed;
        }
        if self.speed > MAX_SPEED {
            let cap = 1.0 * (MAX_SPEED - self.speed);
            if cap < self.action.acceleration {
                self.action.acceleration = cap;
            }
        } else if self.speed < MIN_SPEED {
            let floor = 1.0 * (MIN_SPEED - self.speed);
            if floor > self.action.acceleration {
                self.action.acceleration = floor;
            }
        }
    }

    /// Integrate the kinematic bicycle model over `dt` seconds (`Vehicle.step`),
    /// then update the current lane. IDM vehicles advance their timer first.
    pub fn step(&mut self, dt: f64, network: &N) {
        if self.kind == VehicleKind::Idm {
            self.timer += dt;
        }
        self.clip_actions();
        let delta_f = self.action.steering;
        // atan(tan(x) / 2) is x / 2 for a tiny x, +-0 for +-0 (see `odd`): the trigonometry
        // of vehicles driving straight (most of the traffic) is skipped, the same bits.
        let beta = odd(0.5 * odd(delta_f, f64::tan), f64::atan);
        let course = self.heading + beta;
        let [cos_course, sin_course] = if course.to_bits() == self.heading.to_bits() {
            self.direction()
        } else {
            [course.cos(), course.sin()]
        };
        let vx = self.speed * cos_course;
        let vy = self.speed * sin_course;
        self.position[0] += vx * dt;
        self.position[1] += vy * dt;
        if let Some(impact) = self.impact.take() {
            self.position[0] += impact[0];
            self.position[1] += impact[1];
            self.crashed = true;
        }
        let sin_beta = odd(beta, f64::sin);
        self.heading += self.speed * sin_beta / (LENGTH / 2.0) * dt;
        self.speed += self.action.acceleration * dt;
        if N::REMEMBERS_COORDINATES {
            let (lane, known) = network.closest_lane_and_coordinates_from(
                self.lane_index,
                self.position,
                self.heading,
            );
            let coordinates =
                known.unwrap_or_else(|| network.lane_at(lane).local_coordinates(self.position));
            self.lane_index = lane;
            let position = self.position.map(f64::to_bits);
            self.coordinates = CoordinatesCache(Some((lane, position, coordinates)));
        } else {
            self.lane_index =
                network.closest_lane_from(self.lane_index, self.position, self.heading);
        }
        self.refresh_direction();
    }

    /// Steering command to follow the centre of `target_lane_index` (`steering_control`).
    pub fn steering_control(&self, network: &N, target_lane_index: N::Index) -> f64 {
        let target_lane = network.lane_at(target_lane_index);
        let (s, r) = self.coordinates_on(network, target_lane_index);
        let lane_next_coords = s + self.speed * TAU_PURSUIT;
        let lane_future_heading = target_lane.heading_at(lane_next_coords);
        let lateral_speed_command = -KP_LATERAL * r;
        let heading_command = odd(
            clip(lateral_speed_command / not_zero(self.speed), -1.0, 1.0),
            f64::asin,
        );
        let heading_ref = lane_future_heading + clip(heading_command, -PI / 4.0, PI / 4.0);
        let heading_rate_command = KP_HEADING * wrap_to_pi(heading_ref - self.heading);
        let slip_angle = odd(
            clip(
                LENGTH / 2.0 / not_zero(self.speed) * heading_rate_command,
                -1.0,
                1.0,
            ),
            f64::asin,
        );
        let steering_angle = odd(2.0 * odd(slip_angle, f64::tan), f64::atan);
        clip(steering_angle, -MAX_STEERING_ANGLE, MAX_STEERING_ANGLE)
    }

    /// Acceleration command to track `target_speed` (`speed_control`).
    #[inline]
    pub fn speed_control(&self, target_speed: f64) -> f64 {
        KP_A * (target_speed - self.speed)
    }

    /// The ego's low-level control (`ControlledVehicle.act` without a high-level action).
    pub fn controlled_act(&mut self, network: &N) {
        self.follow_road(network);
        self.track_targets(network);
    }

    /// Steer to the target lane and track the target speed (the end of
    /// `ControlledVehicle.act`).
    fn track_targets(&mut self, network: &N) {
        let steering = clip(
            self.steering_control(network, self.target_lane_index),
            -MAX_STEERING_ANGLE,
            MAX_STEERING_ANGLE,
        );
        let acceleration = self.speed_control(self.target_speed);
        self.action = Control {
            steering,
            acceleration,
        };
    }

    /// At the end of the target lane, switch to the next one (`follow_road`).
    pub fn follow_road(&mut self, network: &N) {
        let lane = network.lane_at(self.target_lane_index);
        let after_end = if N::REMEMBERS_COORDINATES {
            let s = self.coordinates_on(network, self.target_lane_index).0;
            lane.is_after_end_at(self.position, s)
        } else {
            lane.is_after_end(self.position)
        };
        if after_end {
            self.target_lane_index =
                network.lane_after(self.target_lane_index, &mut self.route, self.position);
        }
    }

    /// The rectangle's corners, closed (first corner repeated), as `RoadObject.polygon`.
    pub fn polygon(&self) -> [[f64; 2]; 5] {
        rectangle(self.position, self.direction(), LENGTH, WIDTH)
    }
}

/// A high-level action of the ego (`DiscreteMetaAction`'s labels).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MetaAction {
    /// Change to the lane of lower id.
    LaneLeft,
    /// Keep lane and target speed.
    Idle,
    /// Change to the lane of higher id.
    LaneRight,
    /// Target the next higher discrete speed.
    Faster,
    /// Target the next lower discrete speed.
    Slower,
}

impl MetaAction {
    /// The reference's label.
    pub fn label(self) -> &'static str {
        match self {
            MetaAction::LaneLeft => "LANE_LEFT",
            MetaAction::Idle => "IDLE",
            MetaAction::LaneRight => "LANE_RIGHT",
            MetaAction::Faster => "FASTER",
            MetaAction::Slower => "SLOWER",
        }
    }
}

impl<N: Lanes> Vehicle<N> {
    /// Apply a high-level action to the ego's targets (`MDPVehicle.act` and
    /// `ControlledVehicle.act`), then compute its low-level command. The road is followed
    /// once, before a lane change, as `ControlledVehicle.act` does.
    ///
    /// FASTER and SLOWER move from the index of the *current* speed; a lane
    /// change is relative to the target lane and is ignored when the lane is
    /// not reachable; both saturate at the ends.
    pub fn apply_meta_action(&mut self, network: &N, action: MetaAction) {
        match action {
            MetaAction::Faster | MetaAction::Slower => {
                let step: i64 = if action == MetaAction::Faster { 1 } else { -1 };
                let idx = self.speed_to_index(self.speed) as i64 + step;
                let idx = idx.clamp(0, self.target_speeds.len() as i64 - 1) as usize;
                self.speed_index = idx;
                self.target_speed = self.target_speeds[idx];
            }
            MetaAction::LaneLeft | MetaAction::LaneRight | MetaAction::Idle => {}
        }
        self.follow_road(network);
        if let Some(step) = match action {
            MetaAction::LaneLeft => Some(-1),
            MetaAction::LaneRight => Some(1),
            _ => None,
        } {
            let candidate = network.lane_beside(self.target_lane_index, step);
            if network.lane_at(candidate).reachable_from(self.position) {
                self.target_lane_index = candidate;
            }
        }
        self.track_targets(network);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::road::LaneIndex;

    #[test]
    fn the_odd_functions_are_the_identity_where_the_controller_skips_them() {
        use rand::RngExt;
        let mut rng = rl_core::rng_from_seed(7);
        type Function = (&'static str, fn(f64) -> f64);
        let functions: [Function; 4] = [
            ("sin", f64::sin),
            ("tan", f64::tan),
            ("asin", f64::asin),
            ("atan", f64::atan),
        ];
        // Log-uniform magnitudes from the smallest subnormal up to the bound, both signs.
        for k in 0..1_000_000 {
            let e: f64 = rng.random_range(-323.5..ODD_IDENTITY_BELOW.log10());
            let x = 10f64.powf(e).min(ODD_IDENTITY_BELOW.next_down());
            let x = if k % 2 == 0 { x } else { -x };
            for (name, f) in functions {
                assert_eq!(f(x).to_bits(), x.to_bits(), "{name}({x:e})");
                assert_eq!(odd(x, f).to_bits(), f(x).to_bits());
            }
        }
        for x in [0.0, -0.0, ODD_IDENTITY_BELOW, 0.3, -1.0] {
            for (_, f) in functions {
                assert_eq!(odd(x, f).to_bits(), f(x).to_bits(), "{x}");
            }
        }
        // pow(0, d) and pow(1, d), which the IDM's free-road term skips.
        for d in [3.5, 4.0, 4.5, 1e-300, 0.5] {
            assert_eq!(0f64.powf(d).to_bits(), 0f64.to_bits());
            assert_eq!(1f64.powf(d), 1.0);
        }
        assert_eq!(1f64.powf(f64::NAN), 1.0);
    }

    #[test]
    fn constants_follow_the_reference() {
        assert_eq!(TAU_PURSUIT, 0.1);
        assert!((KP_A - 1.0 / 0.6).abs() < 1e-15);
        assert_eq!(KP_HEADING, 5.0);
        assert!((diagonal() - 29f64.sqrt()).abs() < 1e-15);
    }

    #[test]
    fn speed_index_rounds_half_to_even() {
        let net = RoadNetwork::highway(3);
        let v = Vehicle::new_mdp(&net, [10.0, 0.0], 0.0, 25.0, &DEFAULT_TARGET_SPEEDS);
        assert_eq!(v.speed_index, 1);
        assert_eq!(v.speed_to_index(22.5), 0);
        assert_eq!(v.speed_to_index(27.5), 2);
        assert_eq!(v.speed_to_index(27.4), 1);
        assert_eq!(v.speed_to_index(-5.0), 0);
        assert_eq!(v.speed_to_index(90.0), 2);
        let v = Vehicle::new_mdp(&net, [10.0, 0.0], 0.0, 25.0, &[10.0, 20.0, 30.0]);
        assert_eq!(v.target_speed, 30.0);
    }

    #[test]
    fn a_crashed_vehicle_brakes_to_a_stop_without_steering() {
        let net = RoadNetwork::highway(3);
        let mut v = Vehicle::new_idm(&net, [10.0, 4.0], 0.0, 20.0);
        v.crashed = true;
        v.action = Control {
            steering: 0.3,
            acceleration: 3.0,
        };
        v.step(0.1, &net);
        assert_eq!(v.heading, 0.0);
        assert!((v.speed - 18.0).abs() < 1e-12);
        assert!((v.position[0] - 12.0).abs() < 1e-12);
    }

    #[test]
    fn lane_changes_saturate_and_speeds_move_from_the_current_speed() {
        let net = RoadNetwork::highway(3);
        let mut v = Vehicle::new_mdp(&net, [100.0, 0.0], 0.0, 25.0, &DEFAULT_TARGET_SPEEDS);
        v.apply_meta_action(&net, MetaAction::LaneLeft);
        assert_eq!(v.target_lane_index, LaneIndex(0));
        v.apply_meta_action(&net, MetaAction::LaneRight);
        v.apply_meta_action(&net, MetaAction::LaneRight);
        assert_eq!(v.target_lane_index, LaneIndex(2));
        v.apply_meta_action(&net, MetaAction::LaneRight);
        assert_eq!(v.target_lane_index, LaneIndex(2));
        v.speed = 21.0;
        v.apply_meta_action(&net, MetaAction::Faster);
        assert_eq!((v.speed_index, v.target_speed), (1, 25.0));
        v.apply_meta_action(&net, MetaAction::Slower);
        v.apply_meta_action(&net, MetaAction::Slower);
        assert_eq!((v.speed_index, v.target_speed), (0, 20.0));
        assert!(
            v.action.acceleration < 0.0,
            "21 m/s above the 20 m/s target"
        );
        assert!(v.action.steering.abs() <= MAX_STEERING_ANGLE);
    }
}
