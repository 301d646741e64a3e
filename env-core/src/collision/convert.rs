//! The one place where nalgebra meets glam/parry3d.
//!
//! parry3d 0.26+ speaks glam (`glamx::DPose3`, `DVec3`); the rest of env-core speaks nalgebra. Every
//! conversion between the two, and every call into parry's queries, lives in this file, so the rest of
//! the collision module is parry-free and a parry upgrade touches one file.
//!
//! parry is used for the one pair kind with no closed form here (cuboid–cuboid: GJK while apart; the
//! depth once they overlap comes from `narrow::core_penetration`) and as the independent oracle of the closed-form paths in the tests
//! ([`parry_distance`], [`parry_signed_distance`]).

use nalgebra::{Isometry3, Vector3};
use parry3d_f64::math::{Pose, Real, Vector};
use parry3d_f64::query::{self, ClosestPoints};
use parry3d_f64::shape::{Ball, Capsule, Cuboid, HalfSpace, Segment};

use super::narrow::SignedDistance;
use super::shape::Shape;

/// A parry shape built once from a [`Shape`] (plain data, no allocation). A capsule is kept as its
/// core segment plus radius: GJK on polytopes terminates exactly, whereas on a capsule's round caps
/// it stops at a tolerance (~1e-5 m error measured on random capsule pairs), so distances are taken
/// between cores and the radius subtracted — exact for separation and penetration alike.
#[derive(Clone, Copy, Debug)]
pub(crate) enum ParryShape {
    Capsule(Segment, Real),
    Ball(Ball),
    Cuboid(Cuboid),
    HalfSpace(HalfSpace),
}

impl ParryShape {
    pub(crate) fn new(shape: &Shape) -> Self {
        match *shape {
            Shape::Capsule {
                half_length,
                radius,
            } => ParryShape::Capsule(
                Segment::new(
                    Vector::new(0.0, 0.0, -half_length),
                    Vector::new(0.0, 0.0, half_length),
                ),
                radius,
            ),
            Shape::Sphere { radius } => ParryShape::Ball(Ball::new(radius)),
            Shape::Cuboid { half_extents } => {
                ParryShape::Cuboid(Cuboid::new(vector(&half_extents)))
            }
            Shape::HalfSpace => ParryShape::HalfSpace(HalfSpace::new(Vector::Z)),
        }
    }

    /// The core parry shape and the radius it is dilated by.
    fn core(&self) -> (&dyn parry3d_f64::shape::Shape, Real) {
        match self {
            ParryShape::Capsule(s, r) => (s, *r),
            ParryShape::Ball(s) => (s, 0.0),
            ParryShape::Cuboid(s) => (s, 0.0),
            ParryShape::HalfSpace(s) => (s, 0.0),
        }
    }
}

#[inline]
fn vector(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

#[inline]
fn nvector(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

#[inline]
fn pose(world_from_geom: &Isometry3<f64>) -> Pose {
    Pose::from(*world_from_geom)
}

/// Signed distance through parry's GJK between the cores, radii subtracted; `None` when the cores
/// touch or overlap (the caller then takes the SAT depth, `narrow::core_penetration`). Witness points
/// (world frame) only when `with_points`; otherwise they are the geom origins. NaN if parry does not
/// support the pair (never the case for the four [`Shape`]s, except two half-spaces).
/// Allocation-free (GJK works on a stack simplex).
pub(crate) fn parry_separated(
    a: &ParryShape,
    world_from_a: &Isometry3<f64>,
    b: &ParryShape,
    world_from_b: &Isometry3<f64>,
    with_points: bool,
) -> Option<SignedDistance> {
    let (pa, pb) = (pose(world_from_a), pose(world_from_b));
    let ((ca, ra), (cb, rb)) = (a.core(), b.core());
    let core = query::distance(&pa, ca, &pb, cb).map_or(f64::NAN, |d| d.distance);
    if core <= 0.0 {
        return None;
    }
    let mut out = SignedDistance {
        distance: core - ra - rb,
        point_a: world_from_a.translation.vector,
        point_b: world_from_b.translation.vector,
    };
    if with_points {
        if let Ok(ClosestPoints::WithinMargin(p1, p2)) =
            query::closest_points(&pa, ca, &pb, cb, f64::MAX)
        {
            let (p1, p2) = (nvector(p1), nvector(p2));
            let n = (p2 - p1) / core;
            out.point_a = p1 + n * ra;
            out.point_b = p2 - n * rb;
        }
    }
    Some(out)
}

/// Oracle: parry's `query::distance` between two shapes at world poses (≥ 0; 0 when touching or
/// penetrating). Used by the tests to check the closed-form paths. A capsule is measured through its
/// core segment (parry's segment–segment, ball–convex and support-map–half-space paths are exact;
/// GJK on round caps is not), its radius subtracted.
///
/// # Example
/// ```
/// use env_core::collision::{parry_distance, Shape};
/// use nalgebra::Isometry3;
/// let ball = Shape::Sphere { radius: 0.1 };
/// let d = parry_distance(
///     &ball, &Isometry3::identity(), &ball, &Isometry3::translation(1.0, 0.0, 0.0));
/// assert!((d - 0.8).abs() < 1e-12);
/// ```
pub fn parry_distance(
    a: &Shape,
    world_from_a: &Isometry3<f64>,
    b: &Shape,
    world_from_b: &Isometry3<f64>,
) -> f64 {
    let (sa, sb) = (ParryShape::new(a), ParryShape::new(b));
    let ((ca, ra), (cb, rb)) = (sa.core(), sb.core());
    match query::distance(&pose(world_from_a), ca, &pose(world_from_b), cb) {
        Ok(d) => (d.distance - ra - rb).max(0.0),
        Err(_) => f64::NAN,
    }
}

/// Oracle: parry's signed distance between two shapes at world poses: `query::contact` (EPA depth
/// when overlapping, negative) on the whole shapes, capsules included. `None` if parry reports no
/// contact within 1 km. (Allocates: an oracle, not for the hot path.)
pub fn parry_signed_distance(
    a: &Shape,
    world_from_a: &Isometry3<f64>,
    b: &Shape,
    world_from_b: &Isometry3<f64>,
) -> Option<f64> {
    let whole = |s: &Shape| -> Box<dyn parry3d_f64::shape::Shape> {
        match *s {
            Shape::Capsule {
                half_length,
                radius,
            } => Box::new(Capsule::new_z(half_length, radius)),
            Shape::Sphere { radius } => Box::new(Ball::new(radius)),
            Shape::Cuboid { half_extents } => Box::new(Cuboid::new(vector(&half_extents))),
            Shape::HalfSpace => Box::new(HalfSpace::new(Vector::Z)),
        }
    };
    let (sa, sb) = (whole(a), whole(b));
    let (pa, pb) = (pose(world_from_a), pose(world_from_b));
    // parry 0.31.1's `contact(support map, half-space)` passes `pos12` un-inverted to the
    // half-space–support-map routine and returns wrong depths; ask with the half-space first.
    let contact = if *b == Shape::HalfSpace {
        query::contact(&pb, &*sb, &pa, &*sa, 1.0e3)
    } else {
        query::contact(&pa, &*sa, &pb, &*sb, 1.0e3)
    };
    contact.ok().flatten().map(|c| c.dist)
}
