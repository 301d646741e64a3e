//! The varying part of the collision world: geom poses, cached world-space primitives and bounding
//! spheres, runtime enable masks, query results. Sized once from a [`CollisionModel`]; nothing here
//! allocates after [`CollisionData::new`].

use nalgebra::{Isometry3, Vector3};

use super::model::CollisionModel;
use super::narrow::WorldGeom;
use super::query::DistanceReport;
use super::shape::Group;
use crate::error::{Error, Result};

/// Index meaning "no pair" in the query hints.
pub(crate) const NO_HINT: usize = usize::MAX;

/// Poses, caches, masks and results of one collision world (see the module docs).
#[derive(Debug)]
pub struct CollisionData {
    /// Pose of each geom in the world (`n_geoms`), set by the caller.
    world_from_geom: Vec<Isometry3<f64>>,
    /// Each geom's primitive in world coordinates (`n_geoms`), refreshed with its pose.
    pub(crate) geom_world: Vec<WorldGeom>,
    /// Bounding-sphere centre of each geom in the world (`n_geoms`).
    pub(crate) geom_bound_centre: Vec<Vector3<f64>>,
    /// Cumulative motion bound of each geom, m (`n_geoms`): the sum over pose updates of the largest
    /// displacement of any point of the geom. Grows monotonically.
    pub(crate) geom_motion: Vec<f64>,
    /// Per pair (`n_pairs`): its last exact distance plus both geoms' motion bounds at that time, so
    /// that the distance now is at least `pair_key − geom_motion[a] − geom_motion[b]` (`−∞` before the
    /// first evaluation: prunes nothing).
    pub(crate) pair_key: Vec<f64>,
    /// Per-geom enable flag (`n_geoms`).
    geom_enabled: Vec<bool>,
    /// Per-pair enable flag set by the caller (`n_pairs`).
    pair_enabled: Vec<bool>,
    /// Effective flag of each pair: its own flag and both geoms' flags (`n_pairs`).
    pub(crate) pair_active: Vec<bool>,
    /// Pair that won the last `min_distance` (warm start of the pruning bound).
    pub(crate) hint_min: usize,
    /// Pair that ended the last successful `any_within` (tested first next time).
    pub(crate) hint_hit: usize,
    /// Candidate pairs of the current query (capacity `n_pairs`, never reallocated).
    pub(crate) scratch: Vec<u32>,
    /// Result buffer of `contacts` (capacity `n_pairs`, never reallocated).
    pub(crate) contacts: Vec<DistanceReport>,
}

/// A clone keeps the query buffers' full capacity, so a cloned world's queries stay allocation-free.
impl Clone for CollisionData {
    fn clone(&self) -> Self {
        let with_capacity = |v: &Vec<u32>| {
            let mut out = Vec::with_capacity(v.capacity());
            out.extend_from_slice(v);
            out
        };
        let mut contacts = Vec::with_capacity(self.contacts.capacity());
        contacts.extend_from_slice(&self.contacts);
        Self {
            world_from_geom: self.world_from_geom.clone(),
            geom_world: self.geom_world.clone(),
            geom_bound_centre: self.geom_bound_centre.clone(),
            geom_motion: self.geom_motion.clone(),
            pair_key: self.pair_key.clone(),
            geom_enabled: self.geom_enabled.clone(),
            pair_enabled: self.pair_enabled.clone(),
            pair_active: self.pair_active.clone(),
            hint_min: self.hint_min,
            hint_hit: self.hint_hit,
            scratch: with_capacity(&self.scratch),
            contacts,
        }
    }
}

impl CollisionData {
    /// Data for `model`: every geom at its frame's identity pose, every pair enabled.
    pub fn new(model: &CollisionModel) -> Self {
        let n = model.n_geoms();
        let n_pairs = model.pairs().len();
        let mut data = Self {
            world_from_geom: vec![Isometry3::identity(); n],
            geom_world: vec![
                WorldGeom::HalfSpace {
                    normal: Vector3::z(),
                    offset: 0.0
                };
                n
            ],
            geom_bound_centre: vec![Vector3::zeros(); n],
            geom_motion: vec![0.0; n],
            pair_key: vec![f64::NEG_INFINITY; n_pairs],
            geom_enabled: vec![true; n],
            pair_enabled: vec![true; n_pairs],
            pair_active: vec![true; n_pairs],
            hint_min: NO_HINT,
            hint_hit: NO_HINT,
            scratch: Vec::with_capacity(n_pairs),
            contacts: Vec::with_capacity(n_pairs),
        };
        for (g, desc) in model.geoms().iter().enumerate() {
            data.refresh(model, g, desc.frame_from_geom);
        }
        data
    }

    /// Sets the pose of the frame geom `geom` is attached to; the geom's pose becomes
    /// `world_from_frame · frame_from_geom` and its caches are refreshed.
    ///
    /// # Errors
    /// [`Error::InvalidOption`] if `geom` is out of range.
    #[inline]
    pub fn set_world_from_frame(
        &mut self,
        model: &CollisionModel,
        geom: usize,
        world_from_frame: &Isometry3<f64>,
    ) -> Result<()> {
        let desc = model
            .geoms()
            .get(geom)
            .ok_or_else(|| bad_geom(geom, model))?;
        let pose = if model.geom_on_frame[geom] {
            *world_from_frame
        } else {
            world_from_frame * desc.frame_from_geom
        };
        self.refresh(model, geom, pose);
        Ok(())
    }

    /// Sets the pose of geom `geom` in the world directly (ignoring its `frame_from_geom`).
    ///
    /// # Errors
    /// [`Error::InvalidOption`] if `geom` is out of range.
    #[inline]
    pub fn set_world_from_geom(
        &mut self,
        model: &CollisionModel,
        geom: usize,
        world_from_geom: &Isometry3<f64>,
    ) -> Result<()> {
        if geom >= model.n_geoms() {
            return Err(bad_geom(geom, model));
        }
        self.refresh(model, geom, *world_from_geom);
        Ok(())
    }

    /// Takes up a new shape of geom `geom` ([`CollisionModel::set_shape`]): its world primitive is
    /// rebuilt at its current pose, and the distance bounds cached for its pairs are dropped (a longer
    /// shape can come nearer without moving).
    ///
    /// # Errors
    /// [`Error::InvalidOption`] if `geom` is out of range.
    pub fn shape_changed(&mut self, model: &CollisionModel, geom: usize) -> Result<()> {
        if geom >= model.n_geoms() {
            return Err(bad_geom(geom, model));
        }
        let pose = self.world_from_geom[geom];
        self.geom_world[geom] = WorldGeom::new(&model.geoms()[geom].shape, &pose);
        for (p, pair) in model.pairs().iter().enumerate() {
            if pair.geom_a == geom || pair.geom_b == geom {
                self.pair_key[p] = f64::NEG_INFINITY;
            }
        }
        Ok(())
    }

    /// Pose of geom `geom` in the world.
    pub fn world_from_geom(&self, geom: usize) -> &Isometry3<f64> {
        &self.world_from_geom[geom]
    }

    #[inline]
    fn refresh(&mut self, model: &CollisionModel, geom: usize, pose: Isometry3<f64>) {
        // Largest displacement of any point within the bounding radius ρ of the centre:
        // |Δc| + 2ρ·sin(θ/2), θ the relative rotation angle; sin(θ/2) = |imag(q_old⁻¹ q_new)|, which
        // has no cancellation for small θ. Inflated by 1e-12 relative + 1e-15 m against rounding.
        let old = &self.world_from_geom[geom];
        let shift = (pose.translation.vector - old.translation.vector).norm();
        let sin_half = (old.rotation.inverse() * pose.rotation).imag().norm();
        let turn = if sin_half > 0.0 {
            2.0 * model.geom_bound_radius(geom) * sin_half
        } else {
            0.0
        };
        let moved = shift + turn;
        if moved > 0.0 {
            self.geom_motion[geom] += moved * (1.0 + 1e-12) + 1e-15;
        }
        self.geom_world[geom] = WorldGeom::new(&model.geoms()[geom].shape, &pose);
        self.geom_bound_centre[geom] = pose.translation.vector;
        self.world_from_geom[geom] = pose;
    }

    /// Enables or disables every pair involving geom `geom` (e.g. a geom that is absent this episode).
    /// Allocation-free.
    ///
    /// # Errors
    /// [`Error::InvalidOption`] if `geom` is out of range.
    pub fn set_geom_enabled(
        &mut self,
        model: &CollisionModel,
        geom: usize,
        enabled: bool,
    ) -> Result<()> {
        if geom >= model.n_geoms() {
            return Err(bad_geom(geom, model));
        }
        self.geom_enabled[geom] = enabled;
        self.refresh_active(model);
        Ok(())
    }

    /// Whether geom `geom` is enabled.
    pub fn geom_enabled(&self, geom: usize) -> bool {
        self.geom_enabled[geom]
    }

    /// Enables or disables the pair of geoms `a` and `b` (either order).
    ///
    /// # Errors
    /// [`Error::InvalidOption`] if `(a, b)` is not a candidate pair of the model.
    pub fn set_pair_enabled(
        &mut self,
        model: &CollisionModel,
        a: usize,
        b: usize,
        enabled: bool,
    ) -> Result<()> {
        let p = model.pair_index(a, b).ok_or_else(|| Error::InvalidOption {
            name: "pair".into(),
            value: format!("({a}, {b})"),
            allowed: "a candidate pair of the collision model".into(),
        })?;
        self.pair_enabled[p] = enabled;
        self.refresh_active(model);
        Ok(())
    }

    /// Enables or disables every pair between geom `geom` and the geoms of `group`, e.g. "the holding
    /// gripper's geoms do not collide with the tube". Returns how many pairs were changed.
    ///
    /// # Errors
    /// [`Error::InvalidOption`] if `geom` is out of range.
    pub fn set_geom_group_enabled(
        &mut self,
        model: &CollisionModel,
        geom: usize,
        group: Group,
        enabled: bool,
    ) -> Result<usize> {
        if geom >= model.n_geoms() {
            return Err(bad_geom(geom, model));
        }
        let geoms = model.geoms();
        let mut count = 0;
        for (p, pair) in model.pairs().iter().enumerate() {
            let other = if pair.geom_a == geom {
                pair.geom_b
            } else if pair.geom_b == geom {
                pair.geom_a
            } else {
                continue;
            };
            if geoms[other].group == group {
                self.pair_enabled[p] = enabled;
                count += 1;
            }
        }
        self.refresh_active(model);
        Ok(count)
    }

    /// Re-enables every geom and pair.
    pub fn enable_all(&mut self, model: &CollisionModel) {
        self.geom_enabled.fill(true);
        self.pair_enabled.fill(true);
        self.refresh_active(model);
    }

    /// Whether pair `pair` (index into [`CollisionModel::pairs`]) takes part in queries: its own flag
    /// and both geoms' flags.
    pub fn pair_active(&self, pair: usize) -> bool {
        self.pair_active[pair]
    }

    fn refresh_active(&mut self, model: &CollisionModel) {
        for (p, pair) in model.pairs().iter().enumerate() {
            self.pair_active[p] = self.pair_enabled[p]
                && self.geom_enabled[pair.geom_a]
                && self.geom_enabled[pair.geom_b];
        }
    }
}

fn bad_geom(geom: usize, model: &CollisionModel) -> Error {
    Error::InvalidOption {
        name: "geom".into(),
        value: geom.to_string(),
        allowed: format!("0..{}", model.n_geoms()),
    }
}
