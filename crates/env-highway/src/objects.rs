//! Road objects that do not drive (`vehicle/objects.py`): obstacles, which vehicles see, brake
//! for and crash into (merge's ramp end), and landmarks, which they see and pass through
//! (a goal to reach).

use crate::collision::Collider;
use crate::network::{LaneId, RoadNetwork};
use crate::vehicle::{Body, rectangle};

/// An object's length \[m\] (`RoadObject.LENGTH`).
pub const OBJECT_LENGTH: f64 = 2.0;
/// An object's width \[m\] (`RoadObject.WIDTH`).
pub const OBJECT_WIDTH: f64 = 2.0;

/// What an object is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObjectKind {
    /// Solid: a vehicle that touches it crashes, and so does it (`Obstacle`).
    Obstacle,
    /// Not solid: a vehicle that touches it only marks it hit (`Landmark`).
    Landmark,
}

impl ObjectKind {
    /// The reference's class name.
    pub fn name(self) -> &'static str {
        match self {
            ObjectKind::Obstacle => "Obstacle",
            ObjectKind::Landmark => "Landmark",
        }
    }
}

/// A road object (`RoadObject`), at rest unless given a speed.
#[derive(Debug, Clone, PartialEq)]
pub struct RoadObject {
    /// Obstacle or landmark.
    pub kind: ObjectKind,
    /// Centre position \[m\].
    pub position: [f64; 2],
    /// Heading \[rad\].
    pub heading: f64,
    /// Speed \[m/s\] (0 for every object the scenarios place).
    pub speed: f64,
    /// The lane closest to it when placed.
    pub lane_index: LaneId,
    /// Something solid touched it.
    pub crashed: bool,
    /// A vehicle touched it (landmarks).
    pub hit: bool,
}

impl RoadObject {
    /// An object of `kind` at `position` with `heading`, at rest, on its closest lane.
    pub fn new(kind: ObjectKind, network: &RoadNetwork, position: [f64; 2], heading: f64) -> Self {
        let lane_index = network
            .closest_lane_index(position, Some(heading))
            .expect("objects are placed on a network with lanes");
        RoadObject {
            kind,
            position,
            heading,
            speed: 0.0,
            lane_index,
            crashed: false,
            hit: false,
        }
    }

    /// Whether it is solid (`solid`): obstacles are, landmarks are not.
    pub fn solid(&self) -> bool {
        self.kind == ObjectKind::Obstacle
    }

    /// Unit vector of the heading.
    pub fn direction(&self) -> [f64; 2] {
        [self.heading.cos(), self.heading.sin()]
    }
}

impl Body for RoadObject {
    fn centre(&self) -> [f64; 2] {
        self.position
    }
    fn moving(&self) -> [f64; 2] {
        let d = self.direction();
        [self.speed * d[0], self.speed * d[1]]
    }
}

impl Collider for RoadObject {
    fn at(&self) -> [f64; 2] {
        self.position
    }
    fn speed_now(&self) -> f64 {
        self.speed
    }
    fn velocity_now(&self) -> [f64; 2] {
        self.moving()
    }
    fn diagonal_length(&self) -> f64 {
        (OBJECT_LENGTH * OBJECT_LENGTH + OBJECT_WIDTH * OBJECT_WIDTH).sqrt()
    }
    fn corners(&self) -> [[f64; 2]; 5] {
        rectangle(self.position, self.direction(), OBJECT_LENGTH, OBJECT_WIDTH)
    }
}
