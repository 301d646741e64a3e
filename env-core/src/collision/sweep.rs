//! A margin test specialised for many queries in which only some geoms move and those are capsules:
//! the planner's validity check, where the arm links and fingers move and the worker, backpack, tube,
//! floor and obstacles stay put.
//!
//! Built once for a set of pairs, a margin and the current poses of the fixed geoms, it owns the
//! moving capsules: the caller sets each one's core segment straight from forward kinematics
//! ([`MarginSweep::set_segment`], no pose, quaternion or [`CollisionData`] update), and a query only
//! reads them. Per moving capsule, its fixed partners' bounding-sphere centres and squared reach
//! thresholds lie in chunks of [`LANES`] (structure of arrays, scanned branch-free as packed
//! `f64`s); likewise its moving partners, a run of consecutive slots whose centres the sweep keeps in
//! arrays of its own. Those chunks are scanned only to rebuild a capsule's neighbour list (Verlet
//! list): the partners within their threshold plus a skin, valid until the capsule has moved by the
//! skin. A query walks the lists; each listed pair meets its
//! temporal-coherence bound (last exact distance less how far its capsules have moved since), then
//! its bounding spheres, then the exact closed-form distance. Half-space pairs (the floor) are exact
//! at the price of a bound: three dot products.
//!
//! How far a capsule has moved between two segments is bounded by the larger end-point displacement:
//! every point of the core segment moves by at most that much (it is the same convex combination of
//! the ends), so the capsule stays within that distance of where it was (Hausdorff), and a signed
//! distance to any convex set drops by at most that much. The bound is taken from where the pair
//! was last evaluated, not summed along the way, so the planner's jumps between tree branches do not
//! wear it out.

use nalgebra::Vector3;

use super::data::CollisionData;
use super::model::{CollisionModel, PairKind};
use super::narrow::{capsule_halfspace_distance, closed_form, WorldGeom};
use super::query::PRUNE_SLACK;
use super::shape::Shape;
use crate::error::{Error, Result};

/// Width of the chunks of the neighbour-list scans.
const LANES: usize = 4;

/// Skin of the neighbour lists (m): a pair is listed while its bounding spheres are within this of
/// the threshold. A capsule's fixed-partner list stays exact while its centre moves less than the
/// skin; the arm–arm list while every centre moves less than half of it.
const SKIN: f64 = 0.08;

/// A sentinel partner that never passes the bounding-sphere stage (pads a slot's chunks).
const PAD_THRESHOLD2: f64 = -1.0;

/// One moving capsule: its core segment now.
#[derive(Debug, Clone, Copy)]
struct MovingCapsule {
    radius: f64,
    a: Vector3<f64>,
    b: Vector3<f64>,
}

/// A pair's last exact distance and where its moving capsules were then: the distance now is at
/// least that less how far they have moved since (see the module docs). One cache line: a list walk
/// touches one per pair.
#[derive(Debug, Clone, Copy)]
#[repr(align(64))]
struct Key {
    /// `(d − margin − slack)²` for the last exact distance `d` when that exceeds the margin, else
    /// −1 (also: never evaluated): the pair is settled while its capsules moved less than the root.
    room2: f64,
    /// The (first) moving capsule's segment at the evaluation.
    a: Vector3<f64>,
    b: Vector3<f64>,
}

impl Key {
    const NEVER: Key = Key {
        room2: -1.0,
        a: Vector3::new(0.0, 0.0, 0.0),
        b: Vector3::new(0.0, 0.0, 0.0),
    };

    /// Whether the pair is still clear of the margin after its capsules moved by `moved2` (squared;
    /// NaN is never clear).
    #[inline(always)]
    fn settled(&self, moved2: f64) -> bool {
        moved2 < self.room2
    }
}

impl MovingCapsule {
    fn world(&self) -> WorldGeom {
        WorldGeom::Capsule {
            a: self.a,
            b: self.b,
            radius: self.radius,
        }
    }

    /// Largest squared end-point displacement from the segment `a`–`b`.
    #[inline(always)]
    fn displacement2(&self, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
        let (da, db) = ((self.a - a).norm_squared(), (self.b - b).norm_squared());
        // Not `f64::max`, which prefers a number to NaN: a NaN here must compare as "moved".
        if da.is_nan() || da > db {
            da
        } else {
            db
        }
    }
}

/// How the sweep tests a pair, by what its moving capsule meets. The order is the tested order: the
/// pairs are sorted by kind (then by slot), so that the keys a list walk reads lie together.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
#[repr(u8)]
enum PartnerKind {
    /// A fixed geom other than a half-space: on the moving capsule's fixed-partner neighbour list.
    Fixed = 0,
    /// Another moving capsule (arm–arm): on the arm–arm neighbour list.
    Moving = 1,
    /// A half-space (the floor): exact at every query, no bounding sphere.
    HalfSpace = 2,
}

/// A pair the sweep tests.
#[derive(Debug, Clone, Copy)]
struct Tested {
    /// Slot of its (first) moving capsule.
    slot: u32,
    /// The other side: a slot when `mutual`, else a geom index.
    other: u32,
    /// Whether both sides move.
    mutual: bool,
    /// Index into [`CollisionModel::pairs`].
    pair: u32,
}

impl Tested {
    fn fixed(slot: u32, geom: usize, pair: u32) -> Self {
        Self {
            slot,
            other: geom as u32,
            mutual: false,
            pair,
        }
    }
}

/// [`LANES`] partners of one moving capsule (structure of arrays), scanned when its neighbour list is
/// rebuilt: bounding-sphere centre (fixed partners only; a moving partner's is read from the sweep's
/// centre arrays), squared neighbour radius (padding: [`PAD_THRESHOLD2`]), tested-pair index.
#[derive(Debug, Clone, Copy)]
struct Chunk {
    x: [f64; LANES],
    y: [f64; LANES],
    z: [f64; LANES],
    /// `(√threshold2 + SKIN)²`: the neighbour-list radius.
    skin2: [f64; LANES],
    tested: [u32; LANES],
}

impl Chunk {
    const PAD: Chunk = Chunk {
        x: [0.0; LANES],
        y: [0.0; LANES],
        z: [0.0; LANES],
        skin2: [PAD_THRESHOLD2; LANES],
        tested: [0; LANES],
    };
}

/// Squared distance between two points.
#[inline(always)]
fn distance2(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    let (x, y, z) = (a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    x * x + y * y + z * z
}

/// Bit `k` set when lane `k`'s centre lies within its threshold of `c`. Written lane by lane, one
/// coordinate at a time, so that it compiles to packed arithmetic.
#[inline(always)]
fn near_lanes(
    x: &[f64; LANES],
    y: &[f64; LANES],
    z: &[f64; LANES],
    threshold2: &[f64; LANES],
    c: &[f64; 3],
) -> u32 {
    let mut d2 = [0.0; LANES];
    for k in 0..LANES {
        let d = x[k] - c[0];
        d2[k] = d * d;
    }
    for k in 0..LANES {
        let d = y[k] - c[1];
        d2[k] += d * d;
    }
    for k in 0..LANES {
        let d = z[k] - c[2];
        d2[k] += d * d;
    }
    let mut mask = 0;
    for k in 0..LANES {
        mask |= u32::from(d2[k] < threshold2[k]) << k;
    }
    mask
}

/// Appends to `list` (from index `*len`) the tested pairs of `chunk` whose bits are set in `near`.
#[inline(always)]
fn push_lanes(list: &mut [u32], len: &mut u32, mut near: u32, chunk: &Chunk) {
    while near != 0 {
        list[*len as usize] = chunk.tested[near.trailing_zeros() as usize];
        *len += 1;
        near &= near - 1;
    }
}

/// A moving capsule's moving partners: the slots `first..first + LANES·(end − start)` against the
/// chunks `start..end` of [`MarginSweep::mutual_chunks`].
#[derive(Debug, Clone, Copy)]
struct MutualRow {
    slot: u32,
    first: u32,
    start: u32,
    end: u32,
}

/// A half-space pair: the moving slot, the solid `{p : normal·p ≤ offset}`, the tested-pair index.
#[derive(Debug, Clone, Copy)]
struct HalfSpacePair {
    slot: u32,
    normal: Vector3<f64>,
    offset: f64,
    tested: u32,
}

/// Pairs between moving capsules and fixed geoms (and among moving capsules), prepared for
/// [`MarginSweep::any_within`].
#[derive(Debug, Clone, Default)]
pub struct MarginSweep {
    margin: f64,
    /// Slot of each geom of the model (`u32::MAX`: not moving in this sweep).
    slot_of: Vec<u32>,
    /// Moving capsules, by slot.
    moving: Vec<MovingCapsule>,
    /// Bounding-sphere centres of the moving capsules by slot (structure of arrays, padded by
    /// [`LANES`] so that a row's last chunk can be loaded whole).
    cx: Vec<f64>,
    cy: Vec<f64>,
    cz: Vec<f64>,
    /// Per moving slot: its range in `fixed_chunks`.
    fixed_ranges: Vec<(u32, u32)>,
    /// Fixed partners, [`LANES`] at a time.
    fixed_chunks: Vec<Chunk>,
    /// Moving partners, by row.
    mutual_rows: Vec<MutualRow>,
    mutual_chunks: Vec<Chunk>,
    /// Per tested pair: the fixed partner's bounding-sphere centre and the squared threshold
    /// `(r_a + r_b + margin)²` on the centre distance (for a mutual pair only the threshold).
    sphere: Vec<[f64; 4]>,
    /// Per moving slot: the centre its fixed-partner neighbour list was built at (∞: none yet),
    /// and the list's start and length in `neighbours`.
    fixed_built: Vec<[f64; 3]>,
    fixed_lists: Vec<(u32, u32)>,
    /// Neighbour lists of tested-pair indices: each slot's fixed-partner list (room for all its
    /// partners), then the arm–arm list.
    neighbours: Vec<u32>,
    /// Every slot's centre when the arm–arm list was built (∞: none yet), and the list's start
    /// and length in `neighbours`.
    mutual_built: Vec<[f64; 3]>,
    mutual_list: (u32, u32),
    /// Pairs with a half-space (no bounding sphere): exact every time.
    half_space: Vec<HalfSpacePair>,
    /// The tested pairs.
    tested: Vec<Tested>,
    /// Per tested pair: its temporal-coherence key.
    key: Vec<Key>,
    /// Per tested pair of two moving capsules: the other capsule's segment at the last exact
    /// distance (unused for the others).
    other_anchor: Vec<(Vector3<f64>, Vector3<f64>)>,
    /// Tested pair that ended the last query that found one (tried first).
    hint: Option<u32>,
}

impl MarginSweep {
    /// Prepares `pairs` (indices into [`CollisionModel::pairs`], each active) for margin `margin`;
    /// `is_moving(geom)` tells the moving geoms, which must be capsules or spheres (a sphere is a
    /// capsule with a point segment). Every pair must involve at least one moving geom. The fixed
    /// geoms' current poses are captured: rebuild when one of them moves. The moving capsules start
    /// unset: give each its segment ([`MarginSweep::set_segment`]) before the first query.
    ///
    /// # Errors
    /// [`Error::InvalidOption`] if a moving geom is neither a capsule nor a sphere.
    pub fn new(
        model: &CollisionModel,
        data: &CollisionData,
        pairs: &[u32],
        margin: f64,
        is_moving: impl Fn(usize) -> bool,
    ) -> Result<Self> {
        let mut out = Self {
            margin,
            slot_of: vec![u32::MAX; model.n_geoms()],
            ..Self::default()
        };
        // Slots in geom order, so that each arm's capsules are consecutive slots.
        let mut moving_geoms: Vec<usize> = pairs
            .iter()
            .flat_map(|&p| {
                let pair = &model.pairs()[p as usize];
                [pair.geom_a, pair.geom_b]
            })
            .filter(|&g| is_moving(g))
            .collect();
        moving_geoms.sort_unstable();
        moving_geoms.dedup();
        for &g in &moving_geoms {
            out.add_slot(model, g)?;
        }
        let n = out.moving.len();
        let mut fixed: Vec<Vec<(Vector3<f64>, f64, u32)>> = vec![Vec::new(); n];
        let mut mutual: Vec<Vec<(u32, f64, u32)>> = vec![Vec::new(); n];
        // Each pair as (its kind, its moving slot, the other geom, the pair), in tested order: fixed
        // partners slot by slot, then arm–arm, then half-space pairs, so that the keys a capsule's
        // list walks lie together in memory.
        let mut classified = Vec::with_capacity(pairs.len());
        for &p in pairs {
            let pair = &model.pairs()[p as usize];
            let (a, b) = (pair.geom_a, pair.geom_b);
            let (m, other) = match (is_moving(a), is_moving(b)) {
                (true, _) => (a, b),
                (false, true) => (b, a),
                (false, false) => {
                    debug_assert!(false, "pair {p} has no moving geom");
                    continue;
                }
            };
            let kind = if pair.kind == PairKind::HalfSpace {
                PartnerKind::HalfSpace
            } else if is_moving(other) {
                PartnerKind::Moving
            } else {
                PartnerKind::Fixed
            };
            classified.push((kind, out.slot_of[m], other, p));
        }
        classified.sort_by_key(|&(kind, slot, _, _)| (kind, slot));
        for (kind, sm, other, p) in classified {
            let pair = &model.pairs()[p as usize];
            let threshold2 = (pair.bound_sum + margin + PRUNE_SLACK).max(0.0).powi(2);
            let t = out.tested.len() as u32;
            match kind {
                PartnerKind::HalfSpace => {
                    // The moving geom is a capsule, so the other is the half-space.
                    let WorldGeom::HalfSpace { normal, offset } = data.geom_world[other] else {
                        unreachable!("a half-space pair with a capsule");
                    };
                    out.half_space.push(HalfSpacePair {
                        slot: sm,
                        normal,
                        offset,
                        tested: t,
                    });
                    out.tested.push(Tested::fixed(sm, other, p));
                }
                PartnerKind::Moving => {
                    let so = out.slot_of[other];
                    // Each row belongs to the lower slot and looks at higher ones.
                    let (lo, hi) = (sm.min(so), sm.max(so));
                    mutual[lo as usize].push((hi, threshold2, t));
                    out.tested.push(Tested {
                        slot: lo,
                        other: hi,
                        mutual: true,
                        pair: p,
                    });
                }
                PartnerKind::Fixed => {
                    fixed[sm as usize].push((data.geom_bound_centre[other], threshold2, t));
                    out.tested.push(Tested::fixed(sm, other, p));
                }
            }
        }
        out.key = vec![Key::NEVER; out.tested.len()];
        out.other_anchor = vec![(Vector3::zeros(), Vector3::zeros()); out.tested.len()];
        out.sphere = vec![[0.0; 4]; out.tested.len()];
        let skin2 = |t2: f64| (t2.sqrt() + SKIN).powi(2);
        for partners in fixed {
            let start = out.fixed_chunks.len() as u32;
            out.fixed_lists.push((out.neighbours.len() as u32, 0));
            out.neighbours
                .extend(std::iter::repeat_n(0, partners.len()));
            for lanes in partners.chunks(LANES) {
                let mut chunk = Chunk::PAD;
                for (k, &(c, t2, t)) in lanes.iter().enumerate() {
                    (chunk.x[k], chunk.y[k], chunk.z[k]) = (c.x, c.y, c.z);
                    (chunk.skin2[k], chunk.tested[k]) = (skin2(t2), t);
                    out.sphere[t as usize] = [c.x, c.y, c.z, t2];
                }
                out.fixed_chunks.push(chunk);
            }
            out.fixed_ranges
                .push((start, out.fixed_chunks.len() as u32));
        }
        for (slot, partners) in mutual.into_iter().enumerate() {
            let (Some(first), Some(last)) = (
                partners.iter().map(|e| e.0).min(),
                partners.iter().map(|e| e.0).max(),
            ) else {
                continue;
            };
            let start = out.mutual_chunks.len() as u32;
            let n_chunks = (last - first) as usize / LANES + 1;
            out.mutual_chunks
                .extend(std::iter::repeat_n(Chunk::PAD, n_chunks));
            for (other, t2, t) in partners {
                let k = (other - first) as usize;
                let chunk = &mut out.mutual_chunks[start as usize + k / LANES];
                (chunk.skin2[k % LANES], chunk.tested[k % LANES]) = (skin2(t2), t);
                out.sphere[t as usize][3] = t2;
            }
            out.mutual_rows.push(MutualRow {
                slot: slot as u32,
                first,
                start,
                end: out.mutual_chunks.len() as u32,
            });
        }
        let n_mutual = out.tested.iter().filter(|t| t.mutual).count();
        out.mutual_list = (out.neighbours.len() as u32, 0);
        out.neighbours.extend(std::iter::repeat_n(0, n_mutual));
        // Centre arrays padded so that any row's last chunk loads whole.
        let len = n + LANES;
        (out.cx, out.cy, out.cz) = (vec![0.0; len], vec![0.0; len], vec![0.0; len]);
        // Infinitely far: built at the first query.
        out.fixed_built = vec![[f64::INFINITY; 3]; n];
        out.mutual_built = vec![[f64::INFINITY; 3]; n];
        Ok(out)
    }

    /// Adds moving geom `g` as the next slot.
    fn add_slot(&mut self, model: &CollisionModel, g: usize) -> Result<()> {
        let radius = match model.geoms()[g].shape {
            Shape::Capsule { radius, .. } | Shape::Sphere { radius } => radius,
            _ => {
                return Err(Error::InvalidOption {
                    name: format!("moving geom {:?}", model.geoms()[g].name),
                    value: format!("{:?}", model.geoms()[g].shape),
                    allowed: "a capsule or a sphere".into(),
                })
            }
        };
        self.slot_of[g] = self.moving.len() as u32;
        let nan = Vector3::repeat(f64::NAN);
        self.moving.push(MovingCapsule {
            radius,
            a: nan,
            b: nan,
        });
        Ok(())
    }

    /// The margin the sweep was built for.
    pub fn margin(&self) -> f64 {
        self.margin
    }

    /// Number of pairs the sweep tests.
    pub fn len(&self) -> usize {
        self.tested.len()
    }

    /// Whether the sweep tests no pair.
    pub fn is_empty(&self) -> bool {
        self.tested.is_empty()
    }

    /// Sets the core segment `a`–`b` (world frame) of moving geom `geom` (for a sphere `a = b` = its
    /// centre). A geom the sweep does not move is ignored.
    #[inline]
    pub fn set_segment(&mut self, geom: usize, a: Vector3<f64>, b: Vector3<f64>) {
        let Some(&slot) = self.slot_of.get(geom) else {
            return;
        };
        if slot == u32::MAX {
            return;
        }
        let s = slot as usize;
        let m = &mut self.moving[s];
        (m.a, m.b) = (a, b);
        let c = 0.5 * (a + b);
        (self.cx[s], self.cy[s], self.cz[s]) = (c.x, c.y, c.z);
    }

    /// The first pair closer than the margin (strictly), as `(geom_a, geom_b)`; `None` if every pair
    /// keeps the margin. Same answer as [`any_within`](super::any_within) over the same pairs with the
    /// moving geoms posed on their segments, up to which colliding pair is reported. Reads the fixed
    /// geoms from `data`; allocation-free.
    pub fn any_within(
        &mut self,
        model: &CollisionModel,
        data: &CollisionData,
    ) -> Option<(usize, usize)> {
        let t = self.first_within(data)?;
        self.hint = Some(t);
        let pair = &model.pairs()[self.tested[t as usize].pair as usize];
        Some((pair.geom_a, pair.geom_b))
    }

    /// The tested pair [`MarginSweep::any_within`] reports, by index.
    fn first_within(&mut self, data: &CollisionData) -> Option<u32> {
        if let Some(t) = self.hint {
            if self.may_be_within(t) && self.exact_within(data, t) {
                return Some(t);
            }
        }
        for h in &self.half_space {
            let m = &self.moving[h.slot as usize];
            if capsule_halfspace_distance(&m.a, &m.b, m.radius, &h.normal, h.offset) < self.margin {
                return Some(h.tested);
            }
        }
        for slot in 0..self.moving.len() {
            let c = [self.cx[slot], self.cy[slot], self.cz[slot]];
            if distance2(&c, &self.fixed_built[slot]) >= SKIN * SKIN {
                self.rebuild_fixed_list(slot, c);
            }
            let m = self.moving[slot];
            let (start, len) = self.fixed_lists[slot];
            for i in start as usize..(start + len) as usize {
                let t = self.neighbours[i];
                let key = &self.key[t as usize];
                if key.settled(m.displacement2(&key.a, &key.b)) {
                    continue;
                }
                let [x, y, z, t2] = self.sphere[t as usize];
                if distance2(&c, &[x, y, z]) < t2 && self.exact_within(data, t) {
                    return Some(t);
                }
            }
        }
        if self.mutual_rows.is_empty() {
            return None;
        }
        let half_skin2 = 0.25 * SKIN * SKIN;
        if (0..self.moving.len()).any(|s| {
            distance2(&[self.cx[s], self.cy[s], self.cz[s]], &self.mutual_built[s]) >= half_skin2
        }) {
            self.rebuild_mutual_list();
        }
        let (start, len) = self.mutual_list;
        for i in start..start + len {
            let t = self.neighbours[i as usize];
            if !self.may_be_within(t) {
                continue;
            }
            let Tested { slot, other, .. } = self.tested[t as usize];
            let (a, b) = (slot as usize, other as usize);
            let d2 = distance2(
                &[self.cx[a], self.cy[a], self.cz[a]],
                &[self.cx[b], self.cy[b], self.cz[b]],
            );
            if d2 < self.sphere[t as usize][3] && self.exact_within(data, t) {
                return Some(t);
            }
        }
        None
    }

    /// Lists slot `slot`'s fixed partners within their threshold plus the skin of centre `c`.
    fn rebuild_fixed_list(&mut self, slot: usize, c: [f64; 3]) {
        self.fixed_built[slot] = c;
        let (start, end) = self.fixed_ranges[slot];
        let list = &mut self.neighbours[self.fixed_lists[slot].0 as usize..];
        let mut len = 0;
        for chunk in &self.fixed_chunks[start as usize..end as usize] {
            let near = near_lanes(&chunk.x, &chunk.y, &chunk.z, &chunk.skin2, &c);
            push_lanes(list, &mut len, near, chunk);
        }
        self.fixed_lists[slot].1 = len;
    }

    /// Lists the arm–arm pairs within their threshold plus the skin, at the current centres.
    fn rebuild_mutual_list(&mut self) {
        for s in 0..self.moving.len() {
            self.mutual_built[s] = [self.cx[s], self.cy[s], self.cz[s]];
        }
        let list = &mut self.neighbours[self.mutual_list.0 as usize..];
        let mut len = 0;
        for row in &self.mutual_rows {
            let s = row.slot as usize;
            let c = [self.cx[s], self.cy[s], self.cz[s]];
            for i in row.start..row.end {
                let j = (row.first + (i - row.start) * LANES as u32) as usize;
                let lanes = j..j + LANES;
                let (x, y, z) = (
                    self.cx[lanes.clone()].try_into().expect("LANES"),
                    self.cy[lanes.clone()].try_into().expect("LANES"),
                    self.cz[lanes].try_into().expect("LANES"),
                );
                let chunk = &self.mutual_chunks[i as usize];
                push_lanes(list, &mut len, near_lanes(x, y, z, &chunk.skin2, &c), chunk);
            }
        }
        self.mutual_list.1 = len;
    }

    /// Whether tested pair `t` may be within the margin by its key: not when its last exact distance
    /// exceeds the margin by more than its capsules have moved since (compared squared; for two
    /// moving capsules `(d₁ + d₂)² ≤ 2(d₁² + d₂²)`).
    #[inline(always)]
    fn may_be_within(&self, t: u32) -> bool {
        let key = &self.key[t as usize];
        let Tested {
            slot,
            other,
            mutual,
            ..
        } = self.tested[t as usize];
        let mut moved2 = self.moving[slot as usize].displacement2(&key.a, &key.b);
        if mutual {
            let (oa, ob) = &self.other_anchor[t as usize];
            moved2 = 2.0 * (moved2 + self.moving[other as usize].displacement2(oa, ob));
        }
        !key.settled(moved2)
    }

    /// Whether tested pair `t` is closer than the margin, by its exact distance, which is remembered
    /// with where its capsules are as its temporal-coherence key.
    #[inline(never)]
    fn exact_within(&mut self, data: &CollisionData, t: u32) -> bool {
        let Tested {
            slot,
            other,
            mutual,
            ..
        } = self.tested[t as usize];
        let ga = self.moving[slot as usize].world();
        let distance = if mutual {
            closed_form(&ga, &self.moving[other as usize].world())
        } else {
            closed_form(&ga, &data.geom_world[other as usize])
        }
        // No closed form (never for a capsule): counted as within the margin, the safe answer.
        .map_or(f64::NEG_INFINITY, |s| s.distance);
        let m = &self.moving[slot as usize];
        let room = distance - self.margin - PRUNE_SLACK;
        self.key[t as usize] = Key {
            room2: if room > 0.0 { room * room } else { -1.0 },
            a: m.a,
            b: m.b,
        };
        if mutual {
            let o = &self.moving[other as usize];
            self.other_anchor[t as usize] = (o.a, o.b);
        }
        distance < self.margin
    }
}
