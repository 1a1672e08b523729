//! Collision tests between vehicles and road objects: the circle pre-check and the separating-axis test on
//! rectangles with the displacement over one frame (`RoadObject._is_colliding`, `utils.are_polygons_intersecting`).

use crate::geometry::Lanes;
use crate::vehicle::{Vehicle, diagonal};

/// The outcome of one pairwise test.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CollisionTest {
    /// The rectangles overlap now.
    pub intersecting: bool,
    /// The rectangles overlap after moving by their displacement over `dt`.
    pub will_intersect: bool,
    /// The minimum translation that separates them (when `will_intersect`).
    pub translation: Option<[f64; 2]>,
}

const NO_COLLISION: CollisionTest = CollisionTest {
    intersecting: false,
    will_intersect: false,
    translation: None,
};

#[inline]
fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

fn project(polygon: &[[f64; 2]; 5], axis: [f64; 2]) -> (f64, f64) {
    let mut min_p = dot(polygon[0], axis);
    let mut max_p = min_p;
    for p in &polygon[1..] {
        let x = dot(*p, axis);
        if x < min_p {
            min_p = x;
        }
        if x > max_p {
            max_p = x;
        }
    }
    (min_p, max_p)
}

#[inline]
fn interval_distance(min_a: f64, max_a: f64, min_b: f64, max_b: f64) -> f64 {
    if min_a < min_b {
        min_b - max_a
    } else {
        min_a - max_b
    }
}

fn centre(polygon: &[[f64; 2]; 5]) -> [f64; 2] {
    let mut c = [0.0; 2];
    for k in 0..2 {
        c[k] = (((polygon[0][k] + polygon[1][k]) + polygon[2][k]) + polygon[3][k]) / 4.0;
    }
    c
}

/// Separating-axis test of two closed convex polygons moving by `disp_a` and `disp_b`.
pub fn are_polygons_intersecting(
    a: &[[f64; 2]; 5],
    b: &[[f64; 2]; 5],
    disp_a: [f64; 2],
    disp_b: [f64; 2],
) -> CollisionTest {
    let mut intersecting = true;
    let mut will_intersect = true;
    let mut min_distance = f64::INFINITY;
    let mut translation_axis: Option<[f64; 2]> = None;
    let rel = [disp_a[0] - disp_b[0], disp_a[1] - disp_b[1]];
    for polygon in [a, b] {
        for e in 0..4 {
            let (p1, p2) = (polygon[e], polygon[e + 1]);
            let mut normal = [-p2[1] + p1[1], p2[0] - p1[0]];
            let norm = dot(normal, normal).sqrt();
            normal[0] /= norm;
            normal[1] /= norm;
            let (mut min_a, mut max_a) = project(a, normal);
            let (min_b, max_b) = project(b, normal);
            if interval_distance(min_a, max_a, min_b, max_b) > 0.0 {
                intersecting = false;
            }
            let velocity_projection = dot(normal, rel);
            if velocity_projection < 0.0 {
                min_a += velocity_projection;
            } else {
                max_a += velocity_projection;
            }
            let distance = interval_distance(min_a, max_a, min_b, max_b);
            if distance > 0.0 {
                will_intersect = false;
            }
            if !intersecting && !will_intersect {
                break;
            }
            if distance.abs() < min_distance {
                min_distance = distance.abs();
                let (ca, cb) = (centre(a), centre(b));
                let d = [ca[0] - cb[0], ca[1] - cb[1]];
                translation_axis = Some(if dot(d, normal) > 0.0 {
                    normal
                } else {
                    [-normal[0], -normal[1]]
                });
            }
        }
    }
    let translation = if will_intersect {
        translation_axis.map(|ax| [min_distance * ax[0], min_distance * ax[1]])
    } else {
        None
    };
    CollisionTest {
        intersecting,
        will_intersect,
        translation,
    }
}

/// What the collision test needs of a vehicle or a road object: a rectangle that moves.
pub trait Collider {
    /// Centre position \[m\].
    fn at(&self) -> [f64; 2];
    /// Speed \[m/s\].
    fn speed_now(&self) -> f64;
    /// Velocity \[m/s\].
    fn velocity_now(&self) -> [f64; 2];
    /// Diagonal of the rectangle \[m\].
    fn diagonal_length(&self) -> f64;
    /// The rectangle's corners, closed (`RoadObject.polygon`).
    fn corners(&self) -> [[f64; 2]; 5];
}

impl<N: Lanes> Collider for Vehicle<N> {
    #[inline]
    fn at(&self) -> [f64; 2] {
        self.position
    }
    #[inline]
    fn speed_now(&self) -> f64 {
        self.speed
    }
    #[inline]
    fn velocity_now(&self) -> [f64; 2] {
        self.velocity()
    }
    #[inline]
    fn diagonal_length(&self) -> f64 {
        diagonal()
    }
    #[inline]
    fn corners(&self) -> [[f64; 2]; 5] {
        self.polygon()
    }
}

/// `_is_colliding(a, b, dt)`: a distance pre-check with `a`'s speed, then the rectangle test.
pub fn is_colliding(a: &impl Collider, b: &impl Collider, dt: f64) -> CollisionTest {
    let (pa, pb) = (a.at(), b.at());
    let dx = pb[0] - pa[0];
    let dy = pb[1] - pa[1];
    if (dx * dx + dy * dy).sqrt()
        > (a.diagonal_length() + b.diagonal_length()) / 2.0 + a.speed_now() * dt
    {
        return NO_COLLISION;
    }
    let va = a.velocity_now();
    let vb = b.velocity_now();
    are_polygons_intersecting(
        &a.corners(),
        &b.corners(),
        [va[0] * dt, va[1] * dt],
        [vb[0] * dt, vb[1] * dt],
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::road::RoadNetwork;

    #[test]
    fn overlapping_and_separate_rectangles() {
        let net = RoadNetwork::highway(2);
        let a = Vehicle::new_idm(&net, [10.0, 0.0], 0.0, 10.0);
        let b = Vehicle::new_idm(&net, [14.0, 0.5], 0.0, 10.0);
        let t = is_colliding(&a, &b, 0.1);
        assert!(t.intersecting && t.will_intersect);
        let tr = t.translation.unwrap();
        // Overlaps: 1 m along x, 1.5 m along y; the shallower pushes a back along -x.
        assert!((tr[0] + 1.0).abs() < 1e-12 && tr[1].abs() < 1e-12, "{tr:?}");
        let c = Vehicle::new_idm(&net, [16.0, 0.0], 0.0, 0.0);
        let t = is_colliding(&a, &c, 0.05);
        assert!(!t.intersecting && !t.will_intersect);
        // Moving fast enough to close the 1 m gap within dt.
        let t = is_colliding(&a, &c, 0.2);
        assert!(!t.intersecting && t.will_intersect);
    }
}
