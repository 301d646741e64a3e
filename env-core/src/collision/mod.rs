//! Collision distances between the arms, the avatar, the tube, the floor and obstacles.
//!
//! Model / data split, as in the rest of env-core:
//! - [`CollisionModel`] (constant): the geoms ([`GeomDesc`]: name, [`Group`], [`Shape`], offset in the
//!   frame it is attached to) and the candidate pairs, generated once from group rules
//!   ([`DEFAULT_PAIR_RULES`]: arm–arm, arm–avatar, arm–tube, arm–floor, tube–avatar, arm–obstacle) minus
//!   the geom pairs excluded at build time (the arm base links and the backpack they are bolted to).
//! - [`CollisionData`] (per world): the pose of every geom, set by the caller each step
//!   ([`CollisionData::set_world_from_frame`]); cached world-space primitives and bounding spheres;
//!   runtime enable masks per geom and per pair (e.g. the holding gripper vs the tube:
//!   [`CollisionData::set_geom_group_enabled`]); result buffers.
//! - Queries, free functions, allocation-free: [`min_distance`] (smallest signed distance, with witness
//!   points), [`any_within`] (early exit, the planner's validity check), [`contacts`] (all pairs in
//!   penetration, for events). A [`PairFilter`] selects the groups looked at (e.g.
//!   [`PairFilter::ROBOT_HUMAN`]). [`MarginSweep`]: `any_within` prepared for many queries in which
//!   only some geoms move and those are capsules set straight from forward kinematics (the planner's
//!   arms): neighbour lists, a displacement-based coherence bound, no pose updates.
//!
//! **Signed distances.** Every distance is signed: positive = separation, negative = penetration depth.
//! It is the exact translational depth for every pair: closed forms for capsule–capsule,
//! capsule–sphere, sphere–sphere, sphere–cuboid and anything–half-space; the separating-axis theorem
//! for capsule–cuboid and cuboid–cuboid once their cores (segment, box) overlap.
//!
//! **Narrow phase.** Closed forms after C. Ericson, *Real-Time Collision Detection* (2005), §5.1
//! (segment–segment in a cross-product form that stays accurate for near-parallel segments;
//! segment–box as a convex piecewise quadratic), parry3d's GJK (`query::distance`,
//! `query::closest_points`) for separated cuboid–cuboid pairs, separating axes for the depth of
//! overlapping capsule–cuboid and cuboid–cuboid pairs (parry's EPA allocates); the closed forms are cross-checked against
//! parry in `tests/collision.rs`. All nalgebra ↔ glam/parry conversion is in `convert.rs`.
//!
//! **Contacts are events**: reported, penalised, optionally ending an episode, never resolved by
//! contact dynamics.

mod convert;
mod data;
mod model;
mod narrow;
mod query;
mod shape;
mod sweep;

pub use convert::{parry_distance, parry_signed_distance};
pub use data::CollisionData;
pub use model::{CollisionModel, CollisionPair, DEFAULT_PAIR_RULES};
pub use query::{
    any_within, contacts, min_distance, min_distance_exhaustive, pair_distance, signed_distance,
    DistanceReport, PairFilter,
};
pub use shape::{GeomDesc, Group, GroupMask, Shape};
pub use sweep::MarginSweep;
