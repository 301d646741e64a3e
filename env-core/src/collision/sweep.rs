//! A margin test specialised for many queries in which only some geoms move: the planner's validity
//! check, where the arms move and the worker, backpack, tube, floor and obstacles stay put.
//!
//! Built once for a set of pairs, a margin and the current poses of the fixed geoms, it stores, per
//! moving geom, its fixed partners' bounding-sphere centres and squared reach thresholds in contiguous
//! arrays (structure of arrays), so that the bounding-sphere stage of a query is a tight loop over
//! plain `f64`s; the moving–moving pairs (arm vs arm) keep their own short list. Candidates then go
//! through the temporal-coherence bound and the exact distance, as in [`any_within`].
//!
//! [`any_within`]: super::any_within

use nalgebra::Vector3;

use super::data::CollisionData;
use super::model::{CollisionModel, PairKind};
use super::query::{cache_may_be_below, exact_cached, PRUNE_SLACK};

/// Pairs between moving and fixed geoms (and among moving geoms), prepared for [`MarginSweep::any_within`].
#[derive(Debug, Clone, Default)]
pub struct MarginSweep {
    margin: f64,
    /// Geom index of each moving slot.
    moving: Vec<usize>,
    /// Per moving slot: its range in the fixed-partner arrays.
    ranges: Vec<(u32, u32)>,
    /// Fixed partners (structure of arrays): bounding-sphere centre, squared threshold
    /// `(r_a + r_b + margin)²` on the centre distance, pair index.
    fx: Vec<f64>,
    fy: Vec<f64>,
    fz: Vec<f64>,
    threshold2: Vec<f64>,
    fixed_pair: Vec<u32>,
    /// Pairs with a half-space (no bounding sphere): tested by motion and exactly, every time.
    half_space: Vec<u32>,
    /// Moving–moving pairs: slot a, slot b, squared threshold, pair index.
    mutual: Vec<(u32, u32, f64, u32)>,
    /// Pair that ended the last query that found one (tried first).
    hint: Option<u32>,
}

impl MarginSweep {
    /// Prepares `pairs` (indices into [`CollisionModel::pairs`], each active) for margin `margin`;
    /// `is_moving(geom)` tells the moving geoms. Every pair must involve at least one moving geom.
    /// The fixed geoms' current poses are captured: rebuild when one of them moves.
    pub fn new(
        model: &CollisionModel,
        data: &CollisionData,
        pairs: &[u32],
        margin: f64,
        is_moving: impl Fn(usize) -> bool,
    ) -> Self {
        let mut slot_of = vec![u32::MAX; model.n_geoms()];
        let mut moving = Vec::new();
        let mut per_slot: Vec<Vec<(Vector3<f64>, f64, u32)>> = Vec::new();
        let mut mutual = Vec::new();
        let mut half_space = Vec::new();
        let mut slot = |g: usize, moving: &mut Vec<usize>, per_slot: &mut Vec<Vec<_>>| {
            if slot_of[g] == u32::MAX {
                slot_of[g] = moving.len() as u32;
                moving.push(g);
                per_slot.push(Vec::new());
            }
            slot_of[g]
        };
        for &p in pairs {
            let pair = &model.pairs()[p as usize];
            let (a, b) = (pair.geom_a, pair.geom_b);
            let threshold = pair.bound_sum + margin + PRUNE_SLACK;
            if pair.kind == PairKind::HalfSpace {
                half_space.push(p);
                continue;
            }
            match (is_moving(a), is_moving(b)) {
                (true, true) => {
                    let (sa, sb) = (
                        slot(a, &mut moving, &mut per_slot),
                        slot(b, &mut moving, &mut per_slot),
                    );
                    mutual.push((sa, sb, threshold.max(0.0).powi(2), p));
                }
                (true, false) | (false, true) => {
                    let (m, f) = if is_moving(a) { (a, b) } else { (b, a) };
                    let s = slot(m, &mut moving, &mut per_slot) as usize;
                    per_slot[s].push((data.geom_bound_centre[f], threshold.max(0.0).powi(2), p));
                }
                (false, false) => debug_assert!(false, "pair {p} has no moving geom"),
            }
        }
        let mut out = Self {
            margin,
            moving,
            mutual,
            half_space,
            ..Self::default()
        };
        for partners in per_slot {
            let start = out.fx.len() as u32;
            for (c, t, p) in partners {
                out.fx.push(c.x);
                out.fy.push(c.y);
                out.fz.push(c.z);
                out.threshold2.push(t);
                out.fixed_pair.push(p);
            }
            out.ranges.push((start, out.fx.len() as u32));
        }
        out
    }

    /// The margin the sweep was built for.
    pub fn margin(&self) -> f64 {
        self.margin
    }

    /// Number of pairs the sweep tests.
    pub fn len(&self) -> usize {
        self.fixed_pair.len() + self.mutual.len() + self.half_space.len()
    }

    /// Whether the sweep tests no pair.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The first pair closer than the margin (strictly), as `(geom_a, geom_b)`; `None` if every pair
    /// keeps the margin. Same answer as [`any_within`](super::any_within) over the same pairs, up to
    /// which colliding pair is reported. Allocation-free.
    pub fn any_within(
        &mut self,
        model: &CollisionModel,
        data: &mut CollisionData,
    ) -> Option<(usize, usize)> {
        let margin = self.margin;
        let hit = |p: u32, data: &mut CollisionData| {
            let p = p as usize;
            cache_may_be_below(data, &model.pairs()[p], p, margin)
                && exact_cached(model, data, p) < margin
        };
        let found = |p: u32| {
            let pair = &model.pairs()[p as usize];
            Some((pair.geom_a, pair.geom_b))
        };
        if let Some(p) = self.hint {
            if hit(p, data) {
                return found(p);
            }
        }
        for &p in &self.half_space {
            if hit(p, data) {
                self.hint = Some(p);
                return found(p);
            }
        }
        for (slot, &g) in self.moving.iter().enumerate() {
            let c = data.geom_bound_centre[g];
            let (start, end) = self.ranges[slot];
            let range = start as usize..end as usize;
            let (fx, fy, fz) = (
                &self.fx[range.clone()],
                &self.fy[range.clone()],
                &self.fz[range.clone()],
            );
            let (t2, pairs) = (&self.threshold2[range.clone()], &self.fixed_pair[range]);
            for k in 0..pairs.len() {
                let (dx, dy, dz) = (fx[k] - c.x, fy[k] - c.y, fz[k] - c.z);
                if dx * dx + dy * dy + dz * dz < t2[k] && hit(pairs[k], data) {
                    self.hint = Some(pairs[k]);
                    return found(pairs[k]);
                }
            }
        }
        for &(sa, sb, t2, p) in &self.mutual {
            let d = data.geom_bound_centre[self.moving[sa as usize]]
                - data.geom_bound_centre[self.moving[sb as usize]];
            if d.norm_squared() < t2 && hit(p, data) {
                self.hint = Some(p);
                return found(p);
            }
        }
        None
    }
}
