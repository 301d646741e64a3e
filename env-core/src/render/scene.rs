//! What to draw: primitives with a colour, in a list the caller refills every frame.

use nalgebra::{Isometry3, Point3, Vector3};
use serde::{Deserialize, Serialize};

/// An sRGB colour, 8 bits per channel.
pub type Rgb = [u8; 3];

/// A solid primitive, world frame, metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Shape {
    /// A ball.
    Sphere {
        /// Centre.
        center: Point3<f64>,
        /// Radius (> 0).
        radius: f64,
    },
    /// The set of points within `radius` of the segment `a`–`b` (a cylinder with hemispherical caps).
    Capsule {
        /// First end of the axis.
        a: Point3<f64>,
        /// Second end of the axis.
        b: Point3<f64>,
        /// Radius (> 0).
        radius: f64,
    },
    /// A cylinder with flat caps at `a` and `b`.
    Cylinder {
        /// Centre of the first cap.
        a: Point3<f64>,
        /// Centre of the second cap.
        b: Point3<f64>,
        /// Radius (> 0).
        radius: f64,
    },
    /// An oriented box.
    Box {
        /// Pose of the box centre (world from box).
        pose: Isometry3<f64>,
        /// Half sizes along the box's own x, y, z axes (each > 0).
        half_extents: Vector3<f64>,
    },
}

impl Shape {
    /// A bounding sphere `(centre, radius)`.
    pub fn bounding_sphere(&self) -> (Point3<f64>, f64) {
        match *self {
            Shape::Sphere { center, radius } => (center, radius),
            Shape::Capsule { a, b, radius } | Shape::Cylinder { a, b, radius } => {
                (nalgebra::center(&a, &b), 0.5 * (b - a).norm() + radius)
            }
            Shape::Box { pose, half_extents } => {
                (Point3::from(pose.translation.vector), half_extents.norm())
            }
        }
    }

    /// Whether every number is finite and every size positive (the renderer skips shapes that are not).
    pub fn is_valid(&self) -> bool {
        let finite = |p: &[f64]| p.iter().all(|v| v.is_finite());
        match self {
            Shape::Sphere { center, radius } => {
                finite(center.coords.as_slice()) && *radius > 0.0 && radius.is_finite()
            }
            Shape::Capsule { a, b, radius } | Shape::Cylinder { a, b, radius } => {
                finite(a.coords.as_slice())
                    && finite(b.coords.as_slice())
                    && *radius > 0.0
                    && radius.is_finite()
            }
            Shape::Box { pose, half_extents } => {
                finite(pose.translation.vector.as_slice())
                    && finite(pose.rotation.coords.as_slice())
                    && half_extents.iter().all(|h| *h > 0.0 && h.is_finite())
            }
        }
    }
}

/// One primitive and its colour.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DrawItem {
    /// Geometry, world frame.
    pub shape: Shape,
    /// Base colour (sRGB); lighting is applied on top.
    pub color: Rgb,
}

/// The list of items to draw in one frame.
///
/// Reuse one `Scene` across frames: [`Scene::clear`] keeps the allocation, so refilling it with the same
/// number of items allocates nothing.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    items: Vec<DrawItem>,
}

impl Scene {
    /// An empty scene.
    pub fn new() -> Self {
        Self::default()
    }

    /// An empty scene with room for `capacity` items.
    pub fn with_capacity(capacity: usize) -> Self {
        Self {
            items: Vec::with_capacity(capacity),
        }
    }

    /// Removes every item, keeping the allocation.
    pub fn clear(&mut self) {
        self.items.clear();
    }

    /// Appends an item.
    pub fn push(&mut self, item: DrawItem) {
        self.items.push(item);
    }

    /// Appends a shape with a colour.
    pub fn add(&mut self, shape: Shape, color: Rgb) {
        self.items.push(DrawItem { shape, color });
    }

    /// Appends a sphere.
    pub fn sphere(&mut self, center: Point3<f64>, radius: f64, color: Rgb) {
        self.add(Shape::Sphere { center, radius }, color);
    }

    /// Appends a capsule around the segment `a`–`b`.
    pub fn capsule(&mut self, a: Point3<f64>, b: Point3<f64>, radius: f64, color: Rgb) {
        self.add(Shape::Capsule { a, b, radius }, color);
    }

    /// Appends a flat-capped cylinder from `a` to `b`.
    pub fn cylinder(&mut self, a: Point3<f64>, b: Point3<f64>, radius: f64, color: Rgb) {
        self.add(Shape::Cylinder { a, b, radius }, color);
    }

    /// Appends an oriented box.
    pub fn cuboid(&mut self, pose: Isometry3<f64>, half_extents: Vector3<f64>, color: Rgb) {
        self.add(Shape::Box { pose, half_extents }, color);
    }

    /// The items, in insertion order.
    pub fn items(&self) -> &[DrawItem] {
        &self.items
    }

    /// Number of items.
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// Whether the scene has no items.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }
}

impl Extend<DrawItem> for Scene {
    fn extend<T: IntoIterator<Item = DrawItem>>(&mut self, iter: T) {
        self.items.extend(iter);
    }
}
