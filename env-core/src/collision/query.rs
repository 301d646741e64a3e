//! The queries: minimum distance, early-exit margin test, contact list.
//!
//! Each query walks the candidate pairs of the model that are active in the data and selected by a
//! [`PairFilter`]. A pair's exact distance is computed only when its bounding spheres could beat the
//! current bound (`|c_a − c_b| − r_a − r_b`, compared squared, no square root); half-space pairs are
//! evaluated exactly (the exact test is as cheap as the bound). `min_distance` and `contacts` also
//! skip a pair whose last exact distance, less the motion of its two geoms since (accumulated by the
//! pose setters), cannot beat the bound: between consecutive physics steps almost every pair is
//! settled by that one subtraction. Exact distances are closed forms
//! (Ericson; see `narrow.rs`) except cuboid–cuboid: parry's GJK while apart, the separating-axis
//! depth once they overlap.

use nalgebra::{Isometry3, Point3};

use super::convert::{parry_separated, ParryShape};
use super::data::{CollisionData, NO_HINT};
use super::model::{CollisionModel, CollisionPair, PairKind};
use super::narrow::{closed_form, core_penetration, SignedDistance, WorldGeom};
use super::shape::{GroupMask, Shape};

/// What a pair with no distance (half-space vs half-space, never a candidate) evaluates to.
const NAN_DISTANCE: SignedDistance = SignedDistance {
    distance: f64::NAN,
    point_a: nalgebra::Vector3::new(0.0, 0.0, 0.0),
    point_b: nalgebra::Vector3::new(0.0, 0.0, 0.0),
};

/// Slack added to pruning bounds so that rounding in the bound can never hide a pair (m).
pub(crate) const PRUNE_SLACK: f64 = 1.0e-9;

/// Which pairs a query looks at: a pair is selected when one geom's group is in `a` and the other's in
/// `b` (either way round).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PairFilter {
    /// Groups of one side.
    pub a: GroupMask,
    /// Groups of the other side.
    pub b: GroupMask,
}

impl PairFilter {
    /// Every candidate pair.
    pub const ALL: PairFilter = PairFilter {
        a: GroupMask::ALL,
        b: GroupMask::ALL,
    };
    /// Robot–human: either arm vs the avatar (the environment's `min_human_distance`).
    pub const ROBOT_HUMAN: PairFilter = PairFilter {
        a: GroupMask::ARMS,
        b: GroupMask::AVATAR,
    };
    /// Everything the arms can hit: the other arm, avatar, tube, floor, obstacles (the planner's check).
    pub const ROBOT_ALL: PairFilter = PairFilter {
        a: GroupMask::ARMS,
        b: GroupMask::ALL,
    };

    /// Pairs between the groups in `a` and the groups in `b`.
    pub fn between(a: impl Into<GroupMask>, b: impl Into<GroupMask>) -> Self {
        Self {
            a: a.into(),
            b: b.into(),
        }
    }

    /// Whether `pair` is selected.
    #[inline]
    pub fn selects(&self, pair: &CollisionPair) -> bool {
        let (fa, fb) = (self.a.0, self.b.0);
        ((fa & pair.bit_a) != 0) & ((fb & pair.bit_b) != 0)
            | ((fa & pair.bit_b) != 0) & ((fb & pair.bit_a) != 0)
    }
}

/// Signed distance between two geoms and where it is measured.
///
/// `distance` > 0: separation; < 0: penetration depth — the exact translational depth for every pair
/// (closed forms for capsule, sphere, half-space and sphere–cuboid pairs; separating axes for
/// capsule–cuboid and cuboid–cuboid). Points are in the world frame: `point_a` on (or, penetrating,
/// deepest inside) geom `geom_a`, `point_b` likewise on `geom_b`, and `|point_b − point_a| =
/// |distance|` (for an overlapping capsule–cuboid or cuboid–cuboid pair `point_b` is `point_a` moved
/// by the depth along the contact normal, on `geom_b`'s supporting plane).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DistanceReport {
    /// Signed distance, m.
    pub distance: f64,
    /// First geom of the pair (see [`CollisionPair`]).
    pub geom_a: usize,
    /// Second geom of the pair.
    pub geom_b: usize,
    /// Witness point on `geom_a`, world frame.
    pub point_a: Point3<f64>,
    /// Witness point on `geom_b`, world frame.
    pub point_b: Point3<f64>,
}

/// Exact signed distance of pair `p`; witness points only when `with_points`.
#[inline]
fn exact(
    model: &CollisionModel,
    data: &CollisionData,
    p: usize,
    with_points: bool,
) -> SignedDistance {
    let pair = &model.pairs()[p];
    let (a, b) = (pair.geom_a, pair.geom_b);
    let (ga, gb) = (&data.geom_world[a], &data.geom_world[b]);
    closed_form(ga, gb)
        .or_else(|| {
            parry_separated(
                &model.geom_parry[a],
                data.world_from_geom(a),
                &model.geom_parry[b],
                data.world_from_geom(b),
                with_points,
            )
        })
        .or_else(|| core_penetration(ga, gb))
        .unwrap_or(NAN_DISTANCE)
}

/// Whether pair `p`'s last exact distance, less the motion of its geoms since, leaves room for a
/// distance below `bound` (temporal coherence; always true before the first evaluation).
#[inline(always)]
pub(crate) fn cache_may_be_below(
    data: &CollisionData,
    pair: &CollisionPair,
    p: usize,
    bound: f64,
) -> bool {
    let lower = data.pair_key[p] - data.geom_motion[pair.geom_a] - data.geom_motion[pair.geom_b];
    lower - PRUNE_SLACK < bound
}

/// Remembers `distance` as pair `p`'s last exact distance.
#[inline]
fn remember(data: &mut CollisionData, pair: &CollisionPair, p: usize, distance: f64) {
    data.pair_key[p] = distance + data.geom_motion[pair.geom_a] + data.geom_motion[pair.geom_b];
}

/// Exact distance of pair `p` (no witness points), out of line.
#[inline(never)]
fn exact_distance(model: &CollisionModel, data: &CollisionData, p: usize) -> f64 {
    exact(model, data, p, false).distance
}

/// Exact distance of pair `p` (no witness points), remembered for [`cache_may_be_below`]. Kept out of
/// line so that the scanning loops stay small.
#[inline(never)]
pub(crate) fn exact_cached(model: &CollisionModel, data: &mut CollisionData, p: usize) -> f64 {
    let d = exact(model, data, p, false).distance;
    remember(data, &model.pairs()[p], p, d);
    d
}

/// Whether the bounding spheres of pair `p` leave room for a distance below `bound`.
#[inline(always)]
fn may_be_below(data: &CollisionData, pair: &CollisionPair, bound: f64) -> bool {
    if pair.kind == PairKind::HalfSpace {
        return true;
    }
    let reach = bound + pair.bound_sum + PRUNE_SLACK;
    reach > 0.0
        && (data.geom_bound_centre[pair.geom_a] - data.geom_bound_centre[pair.geom_b])
            .norm_squared()
            < reach * reach
}

/// Lower bound of pair `p`'s distance from its bounding spheres (exact for half-space pairs).
#[inline]
fn lower_bound(model: &CollisionModel, data: &CollisionData, p: usize) -> f64 {
    let pair = &model.pairs()[p];
    match pair.kind {
        PairKind::HalfSpace => exact(model, data, p, false).distance,
        PairKind::Bounded => {
            (data.geom_bound_centre[pair.geom_a] - data.geom_bound_centre[pair.geom_b]).norm()
                - pair.bound_sum
        }
    }
}

/// Replaces `out` by the selected active pairs (but `skip`) that may be below `bound`, by cached
/// distance and motion, then bounding spheres. `out` has capacity `n_pairs`: no allocation.
#[inline]
fn candidates(
    model: &CollisionModel,
    data: &CollisionData,
    filter: &PairFilter,
    bound: f64,
    skip: usize,
    out: &mut Vec<u32>,
) {
    out.clear();
    let pairs = model.pairs();
    let n = pairs.len();
    let (active, keys) = (&data.pair_active[..n], &data.pair_key[..n]);
    let motion = &data.geom_motion[..];
    let threshold = bound + PRUNE_SLACK;
    for p in 0..n {
        let pair = &pairs[p];
        // Branch-free first stage (`&`, not `&&`): mask, filter and cached bound together.
        let lower = keys[p] - motion[pair.geom_a] - motion[pair.geom_b];
        if active[p] & filter.selects(pair) & (lower < threshold)
            && may_be_below(data, pair, bound)
            && p != skip
        {
            out.push(p as u32);
        }
    }
}

#[inline]
fn report(pair: &CollisionPair, d: SignedDistance) -> DistanceReport {
    DistanceReport {
        distance: d.distance,
        geom_a: pair.geom_a,
        geom_b: pair.geom_b,
        point_a: Point3::from(d.point_a),
        point_b: Point3::from(d.point_b),
    }
}

#[inline(always)]
fn selected(data: &CollisionData, filter: &PairFilter, pair: &CollisionPair, p: usize) -> bool {
    data.pair_active[p] && filter.selects(pair)
}

/// The smallest signed distance over the active pairs selected by `filter`, e.g. the robot–human
/// minimum distance with [`PairFilter::ROBOT_HUMAN`]. `None` when no pair is selected.
///
/// Pruned against the best distance so far, warm-started with the pair that won the previous call:
/// a pair is skipped when its last exact distance minus how far its geoms have moved since (temporal
/// coherence: the signed distance is 1-Lipschitz in the motion) or its bounding spheres cannot beat
/// the bound. The result is that of the exhaustive search
/// ([`min_distance_exhaustive`]) — up to which of exactly tied pairs is reported. Allocation-free.
///
/// # Example
/// ```
/// use env_core::collision::*;
/// use nalgebra::Isometry3;
/// let model = CollisionModel::new(vec![
///     GeomDesc::new("main/link", Group::MainArm, Shape::Capsule { half_length: 0.1, radius: 0.05 }),
///     GeomDesc::new("avatar/head", Group::Avatar, Shape::Sphere { radius: 0.09 }),
///     GeomDesc::new("floor", Group::Floor, Shape::HalfSpace),
/// ], &[]).unwrap();
/// let mut data = CollisionData::new(&model);
/// data.set_world_from_frame(&model, 0, &Isometry3::translation(0.0, 0.0, 1.0)).unwrap();
/// data.set_world_from_frame(&model, 1, &Isometry3::translation(0.5, 0.0, 1.0)).unwrap();
/// let r = min_distance(&model, &mut data, &PairFilter::ROBOT_HUMAN).unwrap();
/// assert!((r.distance - (0.5 - 0.05 - 0.09)).abs() < 1e-12);
/// let floor = PairFilter::between(Group::MainArm, Group::Floor);
/// let r = min_distance(&model, &mut data, &floor).unwrap();
/// assert_eq!((r.geom_a, r.geom_b), (0, 2));
/// assert!((r.distance - (1.0 - 0.1 - 0.05)).abs() < 1e-12);
/// ```
pub fn min_distance(
    model: &CollisionModel,
    data: &mut CollisionData,
    filter: &PairFilter,
) -> Option<DistanceReport> {
    let pairs = model.pairs();
    // 1. Initial bound: last winner if still selected, else the pair with the smallest lower bound.
    let mut best_p = data.hint_min;
    if best_p >= pairs.len() || !selected(data, filter, &pairs[best_p], best_p) {
        let mut best_lb = f64::INFINITY;
        best_p = NO_HINT;
        for (p, pair) in pairs.iter().enumerate() {
            if selected(data, filter, pair, p) {
                let lb = lower_bound(model, data, p);
                if lb < best_lb || best_p == NO_HINT {
                    best_lb = lb;
                    best_p = p;
                }
            }
        }
        if best_p == NO_HINT {
            return None;
        }
    }
    let mut best = exact_cached(model, data, best_p);
    // 2. Every other pair that could beat the bound — by its cached distance less its geoms' motion
    //    since, then by bounding spheres — in a tight scan, then evaluated (re-checked against the
    //    improving bound first).
    let mut found = std::mem::take(&mut data.scratch);
    candidates(model, data, filter, best, best_p, &mut found);
    for &p in &found {
        let p = p as usize;
        if cache_may_be_below(data, &pairs[p], p, best) {
            let d = exact_cached(model, data, p);
            if d < best {
                best = d;
                best_p = p;
            }
        }
    }
    data.scratch = found;
    data.hint_min = best_p;
    // 3. Witness points of the winner only.
    let mut r = report(&pairs[best_p], exact(model, data, best_p, true));
    r.distance = best;
    Some(r)
}

/// [`min_distance`] without any pruning or warm start: every selected active pair evaluated exactly,
/// the first of equal minima kept. The reference the pruned query is tested against.
pub fn min_distance_exhaustive(
    model: &CollisionModel,
    data: &CollisionData,
    filter: &PairFilter,
) -> Option<DistanceReport> {
    let mut best: Option<(usize, f64)> = None;
    for (p, pair) in model.pairs().iter().enumerate() {
        if selected(data, filter, pair, p) {
            let d = exact(model, data, p, false).distance;
            if best.is_none_or(|(_, b)| d < b) {
                best = Some((p, d));
            }
        }
    }
    best.map(|(p, d)| {
        let mut r = report(&model.pairs()[p], exact(model, data, p, true));
        r.distance = d;
        r
    })
}

/// First active selected pair whose signed distance is below `margin` (strictly), as
/// `(geom_a, geom_b)`; `None` if all are at least `margin` apart. The planner's validity check:
/// `any_within(.., 0.02, ..).is_none()` means "collision-free with a 2 cm safety margin";
/// `margin = 0` reports penetration only.
///
/// Early exit; bounding spheres are compared squared (no square root) before any exact test, and the
/// pair that ended the previous successful call is tried first. Allocation-free.
pub fn any_within(
    model: &CollisionModel,
    data: &mut CollisionData,
    margin: f64,
    filter: &PairFilter,
) -> Option<(usize, usize)> {
    let pairs = model.pairs();
    let hint = data.hint_hit;
    if hint < pairs.len()
        && selected(data, filter, &pairs[hint], hint)
        && exact(model, data, hint, false).distance < margin
    {
        return Some((pairs[hint].geom_a, pairs[hint].geom_b));
    }
    for (p, pair) in pairs.iter().enumerate() {
        if selected(data, filter, pair, p)
            && may_be_below(data, pair, margin)
            && exact_distance(model, data, p) < margin
        {
            data.hint_hit = p;
            return Some((pair.geom_a, pair.geom_b));
        }
    }
    None
}

/// Every active selected pair in contact (signed distance < 0), with depth and witness points, for
/// event reporting. The list lives in `data` (capacity = number of pairs, so it never allocates) and
/// is valid until the next call. Contacts are events (reported, penalised, optionally terminating),
/// never resolved by contact dynamics.
pub fn contacts<'d>(
    model: &CollisionModel,
    data: &'d mut CollisionData,
    filter: &PairFilter,
) -> &'d [DistanceReport] {
    let mut found = std::mem::take(&mut data.contacts);
    let mut maybe = std::mem::take(&mut data.scratch);
    found.clear();
    candidates(model, data, filter, 0.0, NO_HINT, &mut maybe);
    for &p in &maybe {
        let (p, pair) = (p as usize, &model.pairs()[p as usize]);
        let d = exact(model, data, p, true);
        remember(data, pair, p, d.distance);
        if d.distance < 0.0 {
            found.push(report(pair, d));
        }
    }
    data.scratch = maybe;
    data.contacts = found;
    &data.contacts
}

/// Exact signed distance of candidate pair `pair` (index into [`CollisionModel::pairs`]), whether
/// active or not, with witness points.
pub fn pair_distance(model: &CollisionModel, data: &CollisionData, pair: usize) -> DistanceReport {
    report(&model.pairs()[pair], exact(model, data, pair, true))
}

/// Signed distance between two shapes at world poses, by the same narrow phase as the queries (closed
/// form where there is one, parry's GJK for separated cuboid–cuboid). Returns `(distance, point_a, point_b)`, points in the
/// world frame. Half-space vs half-space gives NaN.
///
/// # Example
/// ```
/// use env_core::collision::{signed_distance, Shape};
/// use nalgebra::Isometry3;
/// let capsule = Shape::Capsule { half_length: 0.2, radius: 0.05 };
/// let (d, _, _) = signed_distance(
///     &capsule, &Isometry3::identity(), &Shape::HalfSpace, &Isometry3::translation(0.0, 0.0, -1.0));
/// assert!((d - (1.0 - 0.2 - 0.05)).abs() < 1e-12);
/// ```
pub fn signed_distance(
    a: &Shape,
    world_from_a: &Isometry3<f64>,
    b: &Shape,
    world_from_b: &Isometry3<f64>,
) -> (f64, Point3<f64>, Point3<f64>) {
    let (ga, gb) = (
        WorldGeom::new(a, world_from_a),
        WorldGeom::new(b, world_from_b),
    );
    let d = closed_form(&ga, &gb)
        .or_else(|| {
            parry_separated(
                &ParryShape::new(a),
                world_from_a,
                &ParryShape::new(b),
                world_from_b,
                true,
            )
        })
        .or_else(|| core_penetration(&ga, &gb))
        .unwrap_or(NAN_DISTANCE);
    (d.distance, Point3::from(d.point_a), Point3::from(d.point_b))
}
