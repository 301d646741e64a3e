//! The constant collision model: geoms, and the candidate pairs generated once from group rules.

use nalgebra::Isometry3;

use super::convert::ParryShape;
use super::shape::{GeomDesc, Group, Shape};
use crate::error::{Error, Result};

/// The default pair rules of the SRL scene: arm–arm (main vs secondary), arm–avatar, arm–tube,
/// arm–floor, tube–avatar, arm–obstacle. Same-arm pairs (self-collision) and tube–floor are not
/// candidates (the tube's floor contact belongs to its dynamics).
pub const DEFAULT_PAIR_RULES: [(Group, Group); 10] = [
    (Group::MainArm, Group::SecondaryArm),
    (Group::MainArm, Group::Avatar),
    (Group::SecondaryArm, Group::Avatar),
    (Group::MainArm, Group::Tube),
    (Group::SecondaryArm, Group::Tube),
    (Group::MainArm, Group::Floor),
    (Group::SecondaryArm, Group::Floor),
    (Group::Tube, Group::Avatar),
    (Group::MainArm, Group::Obstacle),
    (Group::SecondaryArm, Group::Obstacle),
];

/// How a pair is evaluated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum PairKind {
    /// Bounding spheres first, then a closed form or parry.
    Bounded,
    /// One side is a half-space: evaluated exactly every time (as cheap as a bound).
    HalfSpace,
}

/// One candidate pair. `geom_a` belongs to the first group of the rule that produced it (e.g. the arm
/// in an arm–avatar pair); for a same-group rule, `geom_a < geom_b`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CollisionPair {
    /// First geom (index into [`CollisionModel::geoms`]).
    pub geom_a: usize,
    /// Second geom.
    pub geom_b: usize,
    /// Group bit of `geom_a`.
    pub(crate) bit_a: u8,
    /// Group bit of `geom_b`.
    pub(crate) bit_b: u8,
    pub(crate) kind: PairKind,
    /// Sum of the two bounding radii, m.
    pub(crate) bound_sum: f64,
}

/// The constant description of the collision world: geoms (shape, group, offset in their frame) and the
/// candidate pairs. Built once; the varying part (poses, enable masks, results) lives in
/// [`CollisionData`](super::CollisionData).
#[derive(Clone, Debug)]
pub struct CollisionModel {
    /// The geoms, in the order given (`n_geoms`).
    geoms: Vec<GeomDesc>,
    /// Bounding-sphere radius of each geom, m (`n_geoms`; infinite for a half-space).
    geom_bound_radius: Vec<f64>,
    /// Whether each geom's `frame_from_geom` is the identity (`n_geoms`): its pose update skips the
    /// composition.
    pub(crate) geom_on_frame: Vec<bool>,
    /// parry's version of each shape (`n_geoms`).
    pub(crate) geom_parry: Vec<ParryShape>,
    /// Candidate pairs (`n_pairs`), in rule order, then `geom_a`, then `geom_b`.
    pairs: Vec<CollisionPair>,
    /// Dense `n_geoms × n_geoms` table: pair index of `(i, j)` (symmetric), `u32::MAX` if none.
    pair_lookup: Vec<u32>,
}

const NO_PAIR: u32 = u32::MAX;

impl CollisionModel {
    /// Builds the model with [`DEFAULT_PAIR_RULES`] and the geom pairs in `excluded` removed (e.g. the
    /// arm base links and the backpack they are bolted to).
    ///
    /// # Errors
    /// [`Error::InvalidModel`] for a bad shape or a duplicate name; [`Error::InvalidOption`] for an
    /// excluded index out of range.
    pub fn new(geoms: Vec<GeomDesc>, excluded: &[(usize, usize)]) -> Result<Self> {
        Self::with_rules(geoms, &DEFAULT_PAIR_RULES, excluded)
    }

    /// Builds the model from explicit group rules: for each rule `(ga, gb)` every geom of `ga` is paired
    /// with every geom of `gb` (`ga == gb` pairs distinct geoms of the group once). Duplicates across
    /// rules, half-space–half-space pairs and the `excluded` geom pairs are dropped.
    ///
    /// # Errors
    /// As [`CollisionModel::new`].
    pub fn with_rules(
        geoms: Vec<GeomDesc>,
        rules: &[(Group, Group)],
        excluded: &[(usize, usize)],
    ) -> Result<Self> {
        let n = geoms.len();
        if n >= u32::MAX as usize {
            return Err(Error::InvalidModel {
                field: "geoms".into(),
                reason: "too many".into(),
            });
        }
        for (i, g) in geoms.iter().enumerate() {
            g.shape.validate(&format!("geoms[{i}].shape"))?;
            if geoms[..i].iter().any(|h| h.name == g.name) {
                return Err(Error::InvalidModel {
                    field: format!("geoms[{i}].name"),
                    reason: format!("duplicate name `{}`", g.name),
                });
            }
        }
        for &(i, j) in excluded {
            if i >= n || j >= n {
                return Err(Error::InvalidOption {
                    name: "excluded".into(),
                    value: format!("({i}, {j})"),
                    allowed: format!("geom indices in 0..{n}"),
                });
            }
        }
        let geom_bound_radius: Vec<f64> = geoms.iter().map(|g| g.shape.bounding_radius()).collect();
        let geom_parry = geoms.iter().map(|g| ParryShape::new(&g.shape)).collect();
        let geom_on_frame = geoms
            .iter()
            .map(|g| g.frame_from_geom == Isometry3::identity())
            .collect();
        let mut pairs = Vec::new();
        let mut pair_lookup = vec![NO_PAIR; n * n];
        for &(ga, gb) in rules {
            for i in (0..n).filter(|&i| geoms[i].group == ga) {
                for j in (0..n).filter(|&j| geoms[j].group == gb) {
                    let plane_i = geoms[i].shape == Shape::HalfSpace;
                    let plane_j = geoms[j].shape == Shape::HalfSpace;
                    let skip = i == j
                        || (ga == gb && j < i)
                        || pair_lookup[i * n + j] != NO_PAIR
                        || (plane_i && plane_j)
                        || excluded
                            .iter()
                            .any(|&(x, y)| (x, y) == (i, j) || (y, x) == (i, j));
                    if skip {
                        continue;
                    }
                    let index = pairs.len() as u32;
                    pair_lookup[i * n + j] = index;
                    pair_lookup[j * n + i] = index;
                    pairs.push(CollisionPair {
                        geom_a: i,
                        geom_b: j,
                        bit_a: geoms[i].group.mask().0,
                        bit_b: geoms[j].group.mask().0,
                        kind: if plane_i || plane_j {
                            PairKind::HalfSpace
                        } else {
                            PairKind::Bounded
                        },
                        bound_sum: geom_bound_radius[i] + geom_bound_radius[j],
                    });
                }
            }
        }
        Ok(Self {
            geoms,
            geom_bound_radius,
            geom_on_frame,
            geom_parry,
            pairs,
            pair_lookup,
        })
    }

    /// Replaces the shape of geom `geom` (e.g. a tube of another length), with its bounding radius
    /// and its pairs' bounds. Every [`CollisionData`](super::CollisionData) of this model must then
    /// call [`shape_changed`](super::CollisionData::shape_changed) for `geom` before its next query.
    ///
    /// # Errors
    /// [`Error::InvalidOption`] if `geom` is out of range or the change would turn a bounded shape into
    /// a half-space or back (that changes which pairs exist); [`Error::InvalidModel`] for a bad shape.
    /// Nothing changes then.
    pub fn set_shape(&mut self, geom: usize, shape: Shape) -> Result<()> {
        let n = self.geoms.len();
        if geom >= n {
            return Err(Error::InvalidOption {
                name: "geom".into(),
                value: geom.to_string(),
                allowed: format!("geom indices in 0..{n}"),
            });
        }
        shape.validate(&format!("geoms[{geom}].shape"))?;
        let was_plane = self.geoms[geom].shape == Shape::HalfSpace;
        if was_plane != (shape == Shape::HalfSpace) {
            return Err(Error::InvalidOption {
                name: format!("geoms[{geom}].shape"),
                value: format!("{shape:?}"),
                allowed: if was_plane {
                    "a half-space (the geom is one)".into()
                } else {
                    "a bounded shape (the geom is one)".into()
                },
            });
        }
        self.geom_bound_radius[geom] = shape.bounding_radius();
        self.geom_parry[geom] = ParryShape::new(&shape);
        self.geoms[geom].shape = shape;
        let radius = &self.geom_bound_radius;
        for pair in self
            .pairs
            .iter_mut()
            .filter(|p| p.geom_a == geom || p.geom_b == geom)
        {
            pair.bound_sum = radius[pair.geom_a] + radius[pair.geom_b];
        }
        Ok(())
    }

    /// The geoms, in construction order.
    pub fn geoms(&self) -> &[GeomDesc] {
        &self.geoms
    }

    /// Number of geoms.
    pub fn n_geoms(&self) -> usize {
        self.geoms.len()
    }

    /// Index of the geom called `name`.
    pub fn geom_index(&self, name: &str) -> Option<usize> {
        self.geoms.iter().position(|g| g.name == name)
    }

    /// Bounding-sphere radius of geom `geom` about its frame origin, m.
    pub fn geom_bound_radius(&self, geom: usize) -> f64 {
        self.geom_bound_radius[geom]
    }

    /// The candidate pairs.
    pub fn pairs(&self) -> &[CollisionPair] {
        &self.pairs
    }

    /// Index into [`pairs`](Self::pairs) of the pair of geoms `a` and `b` (either order), if it is a
    /// candidate.
    pub fn pair_index(&self, a: usize, b: usize) -> Option<usize> {
        let n = self.geoms.len();
        if a >= n || b >= n {
            return None;
        }
        match self.pair_lookup[a * n + b] {
            NO_PAIR => None,
            p => Some(p as usize),
        }
    }
}
