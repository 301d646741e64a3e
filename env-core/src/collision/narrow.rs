//! Closed-form signed distances between world-space primitives.
//!
//! Sources: C. Ericson, *Real-Time Collision Detection*, Morgan Kaufmann 2005 — §5.1.9 (closest points
//! of two segments, `ClosestPtSegmentSegment`), §5.1.2 (closest point on a segment to a point), §5.1.3
//! (closest point on an OBB to a point). The segment–segment solve uses the cross-product form of the
//! 2×2 system (Binet–Cauchy: `a·e − b² = |d1×d2|²`, `b·f − c·e = (d1×d2)·(d2×r)`), which keeps the
//! near-parallel case accurate to a few ulps where `a·e − b²` would cancel catastrophically.
//!
//! Every result is a *signed* distance: the core distance (segment/point/box) minus the radii. Because a
//! capsule, sphere or ball-swept box is its core dilated by a ball, this is exact on both sides of
//! contact: positive = separation, negative = translational penetration depth (capsule–capsule,
//! capsule–sphere, sphere–sphere, sphere–cuboid, anything–half-space).

use nalgebra::{Isometry3, Matrix3, Vector3};

use super::shape::Shape;

/// Signed distance and witness points (world frame) of one pair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct SignedDistance {
    /// Signed distance, m (negative = penetration depth).
    pub distance: f64,
    /// Point of the first shape nearest to (or deepest into) the second.
    pub point_a: Vector3<f64>,
    /// Point of the second shape nearest to (or deepest into) the first.
    pub point_b: Vector3<f64>,
}

impl SignedDistance {
    #[inline]
    fn swapped(self) -> Self {
        Self {
            distance: self.distance,
            point_a: self.point_b,
            point_b: self.point_a,
        }
    }
}

/// A geom's primitive in world coordinates, refreshed whenever its pose is set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum WorldGeom {
    /// Core segment `a`–`b`.
    Capsule {
        a: Vector3<f64>,
        b: Vector3<f64>,
        radius: f64,
    },
    /// Centre.
    Sphere { centre: Vector3<f64>, radius: f64 },
    /// Centre, rotation (columns = box axes in world), half extents. Handled by parry except against a
    /// sphere or a half-space.
    Cuboid {
        centre: Vector3<f64>,
        axes: Matrix3<f64>,
        half_extents: Vector3<f64>,
    },
    /// Solid `{p : normal·p ≤ offset}`.
    HalfSpace { normal: Vector3<f64>, offset: f64 },
}

impl WorldGeom {
    /// `shape` placed at `world_from_geom`.
    #[inline]
    pub(crate) fn new(shape: &Shape, world_from_geom: &Isometry3<f64>) -> Self {
        let centre = world_from_geom.translation.vector;
        let z = world_from_geom.rotation * Vector3::z();
        match *shape {
            Shape::Capsule {
                half_length,
                radius,
            } => {
                let half = z * half_length;
                WorldGeom::Capsule {
                    a: centre - half,
                    b: centre + half,
                    radius,
                }
            }
            Shape::Sphere { radius } => WorldGeom::Sphere { centre, radius },
            Shape::Cuboid { half_extents } => WorldGeom::Cuboid {
                centre,
                axes: *world_from_geom.rotation.to_rotation_matrix().matrix(),
                half_extents,
            },
            Shape::HalfSpace => WorldGeom::HalfSpace {
                normal: z,
                offset: z.dot(&centre),
            },
        }
    }
}

/// Squared lengths below this are treated as zero (degenerate segments, coincident centres).
const TINY: f64 = 1.0e-300;

/// Closest points of segments `p1 q1` and `p2 q2`: returns the parameters `(s, t)` in `[0, 1]`
/// (Ericson §5.1.9, cross-product form). Handles points (zero-length segments) and parallel segments.
#[inline]
pub(crate) fn segment_segment_params(
    p1: &Vector3<f64>,
    q1: &Vector3<f64>,
    p2: &Vector3<f64>,
    q2: &Vector3<f64>,
) -> (f64, f64) {
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let r = p1 - p2;
    let a = d1.norm_squared();
    let e = d2.norm_squared();
    let f = d2.dot(&r);
    if a <= TINY && e <= TINY {
        return (0.0, 0.0);
    }
    if a <= TINY {
        return (0.0, (f / e).clamp(0.0, 1.0));
    }
    let c = d1.dot(&r);
    if e <= TINY {
        return ((-c / a).clamp(0.0, 1.0), 0.0);
    }
    let b = d1.dot(&d2);
    let n = d1.cross(&d2);
    let denom = n.norm_squared();
    // Closest point of the infinite lines, clamped to segment 1; parallel lines: any s, take 0.
    let mut s = if denom > TINY {
        (n.dot(&d2.cross(&r)) / denom).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mut t = (b * s + f) / e;
    if t < 0.0 {
        t = 0.0;
        s = (-c / a).clamp(0.0, 1.0);
    } else if t > 1.0 {
        t = 1.0;
        s = ((b - c) / a).clamp(0.0, 1.0);
    }
    (s, t)
}

/// Parameter of the point of segment `a b` closest to `p` (Ericson §5.1.2).
#[inline]
fn segment_point_param(a: &Vector3<f64>, b: &Vector3<f64>, p: &Vector3<f64>) -> f64 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    if len2 <= TINY {
        0.0
    } else {
        ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
    }
}

/// A unit vector orthogonal to `v` (any, deterministic); `+z` for a zero `v`.
#[inline]
fn any_perpendicular(v: &Vector3<f64>) -> Vector3<f64> {
    let w = if v.x.abs() < 0.57 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let p = v.cross(&w);
    let n2 = p.norm_squared();
    if n2 > TINY {
        p / n2.sqrt()
    } else {
        Vector3::z()
    }
}

/// Two balls `B(ca, ra)` and `B(cb, rb)`; `fallback` is the separating direction used when the centres
/// coincide.
#[inline]
fn balls(
    ca: &Vector3<f64>,
    ra: f64,
    cb: &Vector3<f64>,
    rb: f64,
    fallback: impl FnOnce() -> Vector3<f64>,
) -> SignedDistance {
    let delta = cb - ca;
    let d2 = delta.norm_squared();
    let (d, n) = if d2 > TINY {
        let d = d2.sqrt();
        (d, delta / d)
    } else {
        (0.0, fallback())
    };
    SignedDistance {
        distance: d - ra - rb,
        point_a: ca + n * ra,
        point_b: cb - n * rb,
    }
}

/// Capsule `(a1 b1, r1)` vs capsule `(a2 b2, r2)`.
#[inline]
fn capsule_capsule(
    a1: &Vector3<f64>,
    b1: &Vector3<f64>,
    r1: f64,
    a2: &Vector3<f64>,
    b2: &Vector3<f64>,
    r2: f64,
) -> SignedDistance {
    let (s, t) = segment_segment_params(a1, b1, a2, b2);
    let c1 = a1 + (b1 - a1) * s;
    let c2 = a2 + (b2 - a2) * t;
    balls(&c1, r1, &c2, r2, || {
        // Crossing cores: leave along the normal of the plane of the two axes.
        let (d1, d2) = (b1 - a1, b2 - a2);
        let n = d1.cross(&d2);
        let n2 = n.norm_squared();
        if n2 > TINY {
            n / n2.sqrt()
        } else {
            any_perpendicular(if d1.norm_squared() > TINY { &d1 } else { &d2 })
        }
    })
}

/// Capsule `(a b, ra)` vs sphere `(c, rb)`.
#[inline]
fn capsule_sphere(
    a: &Vector3<f64>,
    b: &Vector3<f64>,
    ra: f64,
    c: &Vector3<f64>,
    rb: f64,
) -> SignedDistance {
    let s = segment_point_param(a, b, c);
    let core = a + (b - a) * s;
    balls(&core, ra, c, rb, || any_perpendicular(&(b - a)))
}

/// Sphere `(c, r)` vs cuboid `(centre, axes, h)` (Ericson §5.1.3, with the inside case resolved through
/// the nearest face).
#[inline]
fn sphere_cuboid(
    c: &Vector3<f64>,
    r: f64,
    centre: &Vector3<f64>,
    axes: &Matrix3<f64>,
    h: &Vector3<f64>,
) -> SignedDistance {
    let local = axes.tr_mul(&(c - centre));
    let clamped = Vector3::new(
        local.x.clamp(-h.x, h.x),
        local.y.clamp(-h.y, h.y),
        local.z.clamp(-h.z, h.z),
    );
    let delta = local - clamped;
    let d2 = delta.norm_squared();
    if d2 > TINY {
        let d = d2.sqrt();
        let n_world = axes * (delta / d);
        let on_box = centre + axes * clamped;
        return SignedDistance {
            distance: d - r,
            point_a: c - n_world * r,
            point_b: on_box,
        };
    }
    // Centre inside (or on) the box: leave through the nearest face.
    let gaps = Vector3::new(
        h.x - local.x.abs(),
        h.y - local.y.abs(),
        h.z - local.z.abs(),
    );
    let axis = gaps.imin();
    let sign = if local[axis] >= 0.0 { 1.0 } else { -1.0 };
    let mut on_face = local;
    on_face[axis] = sign * h[axis];
    let n_world = axes.column(axis) * sign;
    SignedDistance {
        distance: -gaps[axis] - r,
        point_a: c - n_world * r,
        point_b: centre + axes * on_face,
    }
}

/// Capsule `(a b, r)` vs cuboid `(centre, axes, h)`, exact, while the core segment misses the box;
/// `None` once it touches or enters it (the depth then comes from [`core_penetration`]).
///
/// In the box frame the squared distance of the segment point `p(s) = p0 + s·d` to the box is
/// `Σ_i max(0, |p_i(s)| − h_i)²`: convex and piecewise quadratic in `s`, with at most six breakpoints
/// where `p_i(s) = ±h_i` (cf. Ericson §5.1.3 for the point case, §5.1.9 for the piecewise treatment of
/// segments). Each piece is minimised in closed form; the smallest piece minimum is the distance.
#[inline]
fn capsule_cuboid(
    a: &Vector3<f64>,
    b: &Vector3<f64>,
    r: f64,
    centre: &Vector3<f64>,
    axes: &Matrix3<f64>,
    h: &Vector3<f64>,
) -> Option<SignedDistance> {
    let p0 = axes.tr_mul(&(a - centre));
    let d = axes.tr_mul(&(b - a));
    // Breakpoints in (0, 1), then 0 and 1; sorted (at most 8 values).
    let mut cuts = [0.0f64; 8];
    let mut n = 0;
    cuts[n] = 0.0;
    n += 1;
    for i in 0..3 {
        if d[i] != 0.0 {
            for bound in [h[i], -h[i]] {
                let s = (bound - p0[i]) / d[i];
                if s > 0.0 && s < 1.0 {
                    cuts[n] = s;
                    n += 1;
                }
            }
        }
    }
    cuts[n] = 1.0;
    n += 1;
    let cuts = &mut cuts[..n];
    for i in 1..n {
        let mut j = i;
        while j > 0 && cuts[j - 1] > cuts[j] {
            cuts.swap(j - 1, j);
            j -= 1;
        }
    }
    let dist2_at = |s: f64| -> f64 {
        let p = p0 + d * s;
        let mut acc = 0.0;
        for i in 0..3 {
            let excess = p[i].abs() - h[i];
            if excess > 0.0 {
                acc += excess * excess;
            }
        }
        acc
    };
    let (mut best_s, mut best) = (0.0, dist2_at(0.0));
    for w in cuts.windows(2) {
        let (lo, hi) = (w[0], w[1]);
        if hi <= lo {
            continue;
        }
        // On (lo, hi) each axis is either inside its slab or outside on a fixed side: a quadratic.
        let mid = 0.5 * (lo + hi);
        let (mut qa, mut qb) = (0.0, 0.0);
        for i in 0..3 {
            let v = p0[i] + d[i] * mid;
            let offset = if v > h[i] {
                p0[i] - h[i]
            } else if v < -h[i] {
                p0[i] + h[i]
            } else {
                continue;
            };
            qa += d[i] * d[i];
            qb += offset * d[i];
        }
        // No axis outside: the segment is inside the box on this piece.
        let s = if qa > 0.0 {
            (-qb / qa).clamp(lo, hi)
        } else {
            mid
        };
        for s in [s, hi] {
            let v = dist2_at(s);
            if v < best {
                best = v;
                best_s = s;
            }
        }
    }
    // Touching or entering (to rounding: 1e-12 m): the SAT depth takes over.
    if best <= 1.0e-24 {
        return None;
    }
    let on_segment_local = p0 + d * best_s;
    let on_box_local = Vector3::new(
        on_segment_local.x.clamp(-h.x, h.x),
        on_segment_local.y.clamp(-h.y, h.y),
        on_segment_local.z.clamp(-h.z, h.z),
    );
    let core = best.sqrt();
    let n_world = axes * ((on_box_local - on_segment_local) / core);
    let on_segment = a + (b - a) * best_s;
    Some(SignedDistance {
        distance: core - r,
        point_a: on_segment + n_world * r,
        point_b: centre + axes * on_box_local,
    })
}

/// The end of the segment `a`–`b` deepest in direction `−n` (a capsule's support point before its
/// radius).
#[inline(always)]
fn segment_deepest(a: &Vector3<f64>, b: &Vector3<f64>, n: &Vector3<f64>) -> Vector3<f64> {
    if n.dot(a) <= n.dot(b) {
        *a
    } else {
        *b
    }
}

/// Signed distance of the capsule `a`–`b`, `radius` from the half-space `{p : n·p ≤ o}`: the same
/// value as [`closed_form`], without the witness points.
#[inline(always)]
pub(crate) fn capsule_halfspace_distance(
    a: &Vector3<f64>,
    b: &Vector3<f64>,
    radius: f64,
    n: &Vector3<f64>,
    o: f64,
) -> f64 {
    (n.dot(&segment_deepest(a, b, n)) - o) - radius
}

/// Any shape except a half-space vs the half-space `{p : n·p ≤ o}`: the support point of the shape in
/// direction `−n` against the plane.
#[inline]
fn geom_halfspace(g: &WorldGeom, n: &Vector3<f64>, o: f64) -> SignedDistance {
    let (deepest, radius) = match g {
        WorldGeom::Capsule { a, b, radius } => (segment_deepest(a, b, n), *radius),
        WorldGeom::Sphere { centre, radius } => (*centre, *radius),
        WorldGeom::Cuboid {
            centre,
            axes,
            half_extents,
        } => {
            let mut p = *centre;
            for i in 0..3 {
                let axis = axes.column(i);
                let s = if axis.dot(n) > 0.0 { -1.0 } else { 1.0 };
                p += axis * (s * half_extents[i]);
            }
            (p, 0.0)
        }
        WorldGeom::HalfSpace { .. } => (Vector3::zeros(), f64::NEG_INFINITY),
    };
    let core_height = n.dot(&deepest) - o;
    let point_a = deepest - n * radius;
    SignedDistance {
        distance: core_height - radius,
        point_a,
        point_b: deepest - n * core_height,
    }
}

/// Signed distance of two *overlapping* polyhedral cores (segment or box), each dilated by a radius,
/// by the separating-axis theorem: the translational penetration depth of two convex polytopes is the
/// smallest overlap over the face normals of their Minkowski difference — the box face normals and
/// the cross products of edge directions (Ericson §4.4, §5.2.1). Used for capsule–cuboid and
/// cuboid–cuboid once parry's GJK has found the cores in contact; allocation-free (unlike EPA).
/// `None` if either geom is not a capsule or cuboid.
///
/// Witness points: `point_a` is the point of A deepest into B along the contact normal `n` (A → B),
/// `point_b = point_a + n·distance` (on B's supporting plane).
pub(crate) fn core_penetration(ga: &WorldGeom, gb: &WorldGeom) -> Option<SignedDistance> {
    let (core_a, ra) = Core::of(ga)?;
    let (core_b, rb) = Core::of(gb)?;
    let mut best_depth = f64::INFINITY;
    let mut best_n = Vector3::z();
    let mut test = |l: Vector3<f64>| {
        let len2 = l.norm_squared();
        if len2 < 1e-20 {
            return;
        }
        let l = l / len2.sqrt();
        let (a0, a1) = core_a.interval(&l);
        let (b0, b1) = core_b.interval(&l);
        // Push B along +l by a1 − b0, or along −l by b1 − a0.
        let (depth, n) = if a1 - b0 <= b1 - a0 {
            (a1 - b0, l)
        } else {
            (b1 - a0, -l)
        };
        if depth < best_depth {
            best_depth = depth;
            best_n = n;
        }
    };
    let (dirs_a, na) = core_a.directions();
    let (dirs_b, nb) = core_b.directions();
    // Face normals of a box are its edge directions; a segment has no faces.
    for (dirs, n, core) in [(&dirs_a, na, &core_a), (&dirs_b, nb, &core_b)] {
        if matches!(core, Core::Box { .. }) {
            dirs[..n].iter().for_each(|d| test(*d));
        }
    }
    for da in &dirs_a[..na] {
        for db in &dirs_b[..nb] {
            test(da.cross(db));
        }
    }
    let distance = -best_depth - ra - rb;
    let point_a = core_a.support(&best_n) + best_n * ra;
    Some(SignedDistance {
        distance,
        point_a,
        point_b: point_a + best_n * distance,
    })
}

/// A polyhedral core: a capsule's segment or a box.
#[derive(Clone, Copy)]
enum Core {
    Segment(Vector3<f64>, Vector3<f64>),
    Box {
        centre: Vector3<f64>,
        axes: Matrix3<f64>,
        half_extents: Vector3<f64>,
    },
}

impl Core {
    fn of(g: &WorldGeom) -> Option<(Core, f64)> {
        match *g {
            WorldGeom::Capsule { a, b, radius } => Some((Core::Segment(a, b), radius)),
            WorldGeom::Cuboid {
                centre,
                axes,
                half_extents,
            } => Some((
                Core::Box {
                    centre,
                    axes,
                    half_extents,
                },
                0.0,
            )),
            _ => None,
        }
    }

    /// Edge directions (for a box also its face normals), and how many there are.
    fn directions(&self) -> ([Vector3<f64>; 3], usize) {
        match self {
            Core::Segment(a, b) => ([b - a, Vector3::zeros(), Vector3::zeros()], 1),
            Core::Box { axes, .. } => (
                [
                    axes.column(0).into(),
                    axes.column(1).into(),
                    axes.column(2).into(),
                ],
                3,
            ),
        }
    }

    /// Projection interval on the unit axis `l`.
    fn interval(&self, l: &Vector3<f64>) -> (f64, f64) {
        match self {
            Core::Segment(a, b) => {
                let (pa, pb) = (a.dot(l), b.dot(l));
                (pa.min(pb), pa.max(pb))
            }
            Core::Box {
                centre,
                axes,
                half_extents,
            } => {
                let m = centre.dot(l);
                let r = (axes.tr_mul(l)).abs().dot(half_extents);
                (m - r, m + r)
            }
        }
    }

    /// A point of the core furthest along `n`.
    fn support(&self, n: &Vector3<f64>) -> Vector3<f64> {
        match self {
            Core::Segment(a, b) => {
                if a.dot(n) >= b.dot(n) {
                    *a
                } else {
                    *b
                }
            }
            Core::Box {
                centre,
                axes,
                half_extents,
            } => {
                let local = axes.tr_mul(n);
                let corner = Vector3::new(
                    half_extents.x.copysign(local.x),
                    half_extents.y.copysign(local.y),
                    half_extents.z.copysign(local.z),
                );
                centre + axes * corner
            }
        }
    }
}

/// Closed-form signed distance of a pair, or `None` for the pairs left to parry (cuboid–cuboid) and
/// the meaningless half-space–half-space.
#[inline]
pub(crate) fn closed_form(ga: &WorldGeom, gb: &WorldGeom) -> Option<SignedDistance> {
    use WorldGeom::*;
    Some(match (ga, gb) {
        (
            Capsule {
                a: a1,
                b: b1,
                radius: r1,
            },
            Capsule {
                a: a2,
                b: b2,
                radius: r2,
            },
        ) => capsule_capsule(a1, b1, *r1, a2, b2, *r2),
        (Capsule { a, b, radius: ra }, Sphere { centre, radius: rb }) => {
            capsule_sphere(a, b, *ra, centre, *rb)
        }
        (Sphere { centre, radius: ra }, Capsule { a, b, radius: rb }) => {
            capsule_sphere(a, b, *rb, centre, *ra).swapped()
        }
        (
            Sphere {
                centre: ca,
                radius: ra,
            },
            Sphere {
                centre: cb,
                radius: rb,
            },
        ) => balls(ca, *ra, cb, *rb, Vector3::z),
        (HalfSpace { .. }, HalfSpace { .. }) => return None,
        (_, HalfSpace { normal, offset }) => geom_halfspace(ga, normal, *offset),
        (HalfSpace { normal, offset }, _) => geom_halfspace(gb, normal, *offset).swapped(),
        (
            Sphere { centre: c, radius },
            Cuboid {
                centre,
                axes,
                half_extents,
            },
        ) => sphere_cuboid(c, *radius, centre, axes, half_extents),
        (
            Cuboid {
                centre,
                axes,
                half_extents,
            },
            Sphere { centre: c, radius },
        ) => sphere_cuboid(c, *radius, centre, axes, half_extents).swapped(),
        (
            Capsule { a, b, radius },
            Cuboid {
                centre,
                axes,
                half_extents,
            },
        ) => {
            return capsule_cuboid(a, b, *radius, centre, axes, half_extents)
                .or_else(|| core_penetration(ga, gb));
        }
        (
            Cuboid {
                centre,
                axes,
                half_extents,
            },
            Capsule { a, b, radius },
        ) => {
            return capsule_cuboid(a, b, *radius, centre, axes, half_extents)
                .or_else(|| core_penetration(gb, ga))
                .map(SignedDistance::swapped);
        }
        _ => return None,
    })
}
