//! Pinhole camera: a pose (`eye`, `target`, `up`), a vertical field of view and a resolution.
//!
//! Pixel coordinates: x to the right, y down, the top-left pixel covers `[0, 1) × [0, 1)` so its centre is
//! `(0.5, 0.5)`. Camera coordinates (internal): x right, y up, z forward (the depth along the view axis).

use nalgebra::{Point2, Point3, Vector3};
use serde::{Deserialize, Serialize};

/// Smallest and largest accepted vertical field of view, degrees.
const FOVY_RANGE_DEG: (f64, f64) = (0.1, 170.0);

/// A pinhole camera looking from `eye` at `target`.
///
/// The fields are public so a caller can move the camera each frame; every method tolerates degenerate
/// values (`eye == target`, `up` parallel to the view direction, a field of view out of range) by falling back
/// to a sensible frame instead of producing NaN.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Camera {
    /// Centre of projection, world frame, metres.
    pub eye: Point3<f64>,
    /// Point the optical axis passes through, world frame, metres.
    pub target: Point3<f64>,
    /// Approximate up direction (world frame); only its component orthogonal to the view axis matters.
    pub up: Vector3<f64>,
    /// Vertical field of view, degrees (clamped to `[0.1, 170]`).
    pub fovy_deg: f64,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
}

/// The camera's orthonormal frame and intrinsics, computed once per frame.
#[derive(Debug, Clone, Copy)]
pub(crate) struct CameraFrame {
    /// Centre of projection (world).
    pub eye: Vector3<f64>,
    /// Unit vector to the right of the image (world).
    pub right: Vector3<f64>,
    /// Unit vector to the top of the image (world).
    pub up: Vector3<f64>,
    /// Unit view direction (world).
    pub forward: Vector3<f64>,
    /// Focal length, pixels.
    pub focal: f64,
    /// Principal point x, pixels.
    pub cx: f64,
    /// Principal point y, pixels.
    pub cy: f64,
    /// Image width, pixels.
    pub width: usize,
    /// Image height, pixels.
    pub height: usize,
}

impl CameraFrame {
    /// World point to camera coordinates (x right, y up, z forward).
    #[inline]
    pub fn camera_coords(&self, p: &Vector3<f64>) -> Vector3<f64> {
        let d = p - self.eye;
        Vector3::new(d.dot(&self.right), d.dot(&self.up), d.dot(&self.forward))
    }

    /// Camera coordinates (with `z > 0`) to pixel coordinates.
    #[inline]
    pub fn project_camera(&self, c: &Vector3<f64>) -> (f64, f64) {
        let inv_z = 1.0 / c.z;
        (
            self.cx + self.focal * c.x * inv_z,
            self.cy - self.focal * c.y * inv_z,
        )
    }

    /// Un-normalised world ray direction through pixel coordinates `(px, py)`, scaled so that its component
    /// along `forward` is 1 (a point at view depth `z` is `eye + z · ray`).
    #[inline]
    pub fn ray(&self, px: f64, py: f64) -> Vector3<f64> {
        let u = (px - self.cx) / self.focal;
        let v = (self.cy - py) / self.focal;
        self.forward + self.right * u + self.up * v
    }
}

impl Camera {
    /// A camera at `eye` looking at `target` with the given approximate `up`, vertical field of view
    /// (degrees) and resolution (pixels).
    ///
    /// # Example
    /// ```
    /// use env_core::render::Camera;
    /// use nalgebra::{Point3, Vector3};
    /// let cam = Camera::look_at(
    ///     Point3::new(3.0, 0.0, 1.0), Point3::new(0.0, 0.0, 1.0), Vector3::z(), 60.0, 320, 240);
    /// let centre = cam.project(&Point3::new(0.0, 0.0, 1.0)).unwrap();
    /// assert!((centre.x - 160.0).abs() < 1e-9 && (centre.y - 120.0).abs() < 1e-9);
    /// ```
    pub fn look_at(
        eye: Point3<f64>,
        target: Point3<f64>,
        up: Vector3<f64>,
        fovy_deg: f64,
        width: u32,
        height: u32,
    ) -> Self {
        Self {
            eye,
            target,
            up,
            fovy_deg,
            width,
            height,
        }
    }

    /// The default third-person view of the SRL scene: from the front-right at a 3/4 angle, eye at
    /// `(2.6, -2.6, 2.0)` looking at `(-0.2, 0, 0.9)`.
    ///
    /// It frames a standing person at the origin facing +x (about 1.8 m tall), the two arms on his back and
    /// the 2.5 m tube he holds: the vertical field of view is chosen so that the whole box
    /// `x ∈ [-2.2, 1.3], y ∈ [-1, 1], z ∈ [0, 2]` is in frame, with a small margin, at any aspect ratio.
    pub fn default_third_person(width: u32, height: u32) -> Self {
        let mut cam = Self::look_at(
            Point3::new(2.6, -2.6, 2.0),
            Point3::new(-0.2, 0.0, 0.9),
            Vector3::z(),
            60.0,
            width,
            height,
        );
        let (lo, hi) = ([-2.2, -1.0, 0.0], [1.3, 1.0, 2.0]);
        let corners = (0..8).map(|i| {
            Point3::new(
                if i & 1 == 0 { lo[0] } else { hi[0] },
                if i & 2 == 0 { lo[1] } else { hi[1] },
                if i & 4 == 0 { lo[2] } else { hi[2] },
            )
        });
        cam.fovy_deg = cam.fovy_to_fit(corners, 1.06);
        cam
    }

    /// A camera on a sphere around `target`: `distance` metres away, at `azimuth_deg` (measured in the
    /// floor plane from +x toward +y) and `elevation_deg` above the floor plane, with world +z up.
    ///
    /// # Example
    /// ```
    /// use env_core::render::Camera;
    /// use nalgebra::Point3;
    /// let cam = Camera::orbit(Point3::new(0.0, 0.0, 1.0), 4.0, 90.0, 0.0, 50.0, 64, 64);
    /// assert!((cam.eye - Point3::new(0.0, 4.0, 1.0)).norm() < 1e-12);
    /// ```
    pub fn orbit(
        target: Point3<f64>,
        distance: f64,
        azimuth_deg: f64,
        elevation_deg: f64,
        fovy_deg: f64,
        width: u32,
        height: u32,
    ) -> Self {
        let (az, el) = (azimuth_deg.to_radians(), elevation_deg.to_radians());
        let dir = Vector3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
        Self::look_at(
            target + dir * distance,
            target,
            Vector3::z(),
            fovy_deg,
            width,
            height,
        )
    }

    /// Unit view direction, world frame (`+x` if `eye == target` or either is not finite).
    pub fn forward(&self) -> Vector3<f64> {
        let d = self.target - self.eye;
        let n = d.norm();
        if n > 1e-12 && n.is_finite() {
            d / n
        } else {
            Vector3::x()
        }
    }

    /// Focal length in pixels: `(height / 2) / tan(fovy / 2)`.
    pub fn focal_length_px(&self) -> f64 {
        let fovy = self.fovy_deg.clamp(FOVY_RANGE_DEG.0, FOVY_RANGE_DEG.1);
        let fovy = if fovy.is_finite() { fovy } else { 60.0 };
        0.5 * self.height.max(1) as f64 / (0.5 * fovy.to_radians()).tan()
    }

    /// Pixel coordinates (x right, y down; `(0.5, 0.5)` is the centre of the top-left pixel) of a world
    /// point, or `None` if it lies behind the camera (or on its plane). Points outside the image are
    /// returned too, with coordinates outside `[0, width] × [0, height]`.
    pub fn project(&self, p: &Point3<f64>) -> Option<Point2<f64>> {
        let frame = self.frame();
        let c = frame.camera_coords(&p.coords);
        (c.z > 1e-12).then(|| {
            let (x, y) = frame.project_camera(&c);
            Point2::new(x, y)
        })
    }

    /// View depth of a world point: its distance from the camera plane along the view direction, metres
    /// (negative behind the camera).
    pub fn depth(&self, p: &Point3<f64>) -> f64 {
        (p - self.eye).dot(&self.forward())
    }

    /// The orthonormal frame (right, up, forward) and intrinsics used by the renderer.
    pub(crate) fn frame(&self) -> CameraFrame {
        let forward = self.forward();
        let mut right = forward.cross(&self.up);
        if right.norm().is_nan() || right.norm() <= 1e-9 {
            // `up` is parallel to the view axis (or degenerate): pick another world axis.
            let alt = if forward.z.abs() < 0.9 {
                Vector3::z()
            } else {
                Vector3::y()
            };
            right = forward.cross(&alt);
        }
        let right = right.normalize();
        let up = right.cross(&forward);
        let eye = if self.eye.coords.iter().all(|v| v.is_finite()) {
            self.eye.coords
        } else {
            Vector3::zeros()
        };
        CameraFrame {
            eye,
            right,
            up,
            forward,
            focal: self.focal_length_px(),
            cx: 0.5 * self.width as f64,
            cy: 0.5 * self.height as f64,
            width: self.width as usize,
            height: self.height as usize,
        }
    }

    /// The smallest vertical field of view (degrees) that keeps all `points` in frame for this camera's
    /// pose and aspect ratio, times `margin` (on the half-angle's tangent). Points behind the camera are
    /// ignored.
    fn fovy_to_fit(&self, points: impl Iterator<Item = Point3<f64>>, margin: f64) -> f64 {
        let frame = self.frame();
        let aspect = self.width.max(1) as f64 / self.height.max(1) as f64;
        let mut tan_half = 1e-3_f64;
        for p in points {
            let c = frame.camera_coords(&p.coords);
            if c.z > 1e-9 {
                tan_half = tan_half
                    .max((c.y / c.z).abs())
                    .max((c.x / c.z).abs() / aspect);
            }
        }
        (2.0 * (tan_half * margin).atan())
            .to_degrees()
            .clamp(FOVY_RANGE_DEG.0, FOVY_RANGE_DEG.1)
    }
}
