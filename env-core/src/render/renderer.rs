//! The renderer: owns the buffers and runs a frame as a recipe of passes.
//!
//! 1. background: floor and sky for this camera (recomputed only when the camera or light changes);
//! 2. clear the G-buffer to the background's depth;
//! 3. rasterise every item: frustum-cull its bounding sphere, pick a level of detail from its size on
//!    screen, transform the unit meshes it is made of and scan-convert their triangles;
//! 4. shadows: the items' occlusion of the key light on a floor grid;
//! 5. shade: items per pixel, floor pixels under shadow, the rest copied; optionally rows in parallel.

use super::camera::{Camera, CameraFrame};
use super::floor::{srgb_to_linear, Background};
use super::mesh::{Mesh, MeshLibrary};
use super::raster::{draw_triangle, Targets, Vertex, NEAR, NO_ITEM};
use super::scene::{Scene, Shape};
use super::shade::{shade_row, srgb_lut, BackgroundCache, Lighting, ShadeInputs};
use super::shadow::{Caster, ShadowLight, ShadowMap};
use nalgebra::{Matrix3, Point3, Vector3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Rendering options.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RenderOptions {
    /// Direction toward the key light, world frame (normalised internally; its elevation is kept at least
    /// about 6° so shadows stay finite).
    pub light_dir: Vector3<f64>,
    /// Draw the checkerboard floor at `z = 0` (which also hides geometry below it); sky only otherwise.
    pub floor: bool,
    /// Draw soft shadows of the items on the floor.
    pub shadows: bool,
    /// Penumbra half-width per metre between shadow and caster (0 gives hard shadows).
    pub shadow_softness: f64,
    /// Shade rows in parallel on the rayon pool (the output is identical either way).
    pub parallel: bool,
}

impl Default for RenderOptions {
    fn default() -> Self {
        Self {
            light_dir: Vector3::new(0.1, -0.7, 0.8),
            floor: true,
            shadows: true,
            shadow_softness: 0.04,
            parallel: false,
        }
    }
}

/// A headless software renderer for [`Scene`]s: z-buffered triangles, per-pixel lighting, a checkerboard
/// floor with soft shadows, and a sky.
///
/// The image is RGB, 8 bits per channel, row-major with the top row first: `width · height · 3` bytes, the
/// layout of a NumPy `(height, width, 3)` `uint8` array. Buffers are kept between frames; after the first
/// frame at a given resolution and scene size, rendering allocates nothing.
#[derive(Debug, Clone)]
pub struct Renderer {
    options: RenderOptions,
    targets: Targets,
    rgb: Vec<u8>,
    meshes: MeshLibrary,
    /// Transformed vertices of the part being drawn.
    verts: Vec<Vertex>,
    /// Linear albedo per item of the current frame.
    albedo: Vec<[f32; 3]>,
    casters: Vec<Caster>,
    shadow_map: ShadowMap,
    cache: BackgroundCache,
    background: Background,
    lut: Vec<u8>,
    /// sRGB → linear table.
    to_linear: [f32; 256],
}

/// A rigid frame with a scale: world point = `rotation · (scale ∘ p) + origin`.
struct PartFrame {
    rotation: Matrix3<f64>,
    origin: Point3<f64>,
    scale: Vector3<f64>,
}

impl Renderer {
    /// A renderer for `width × height` images with default options.
    pub fn new(width: u32, height: u32) -> Self {
        Self::with_options(width, height, RenderOptions::default())
    }

    /// A renderer for `width × height` images with the given options.
    pub fn with_options(width: u32, height: u32, options: RenderOptions) -> Self {
        let meshes = MeshLibrary::new();
        let mut renderer = Self {
            options,
            targets: Targets::default(),
            rgb: Vec::new(),
            verts: Vec::with_capacity(meshes.max_vertices()),
            meshes,
            albedo: Vec::new(),
            casters: Vec::new(),
            shadow_map: ShadowMap::default(),
            cache: BackgroundCache::default(),
            background: Background::default(),
            lut: srgb_lut(),
            to_linear: std::array::from_fn(|i| srgb_to_linear(i as u8)),
        };
        renderer.resize(width as usize, height as usize);
        renderer
    }

    /// The options in use.
    pub fn options(&self) -> &RenderOptions {
        &self.options
    }

    /// Replaces the options (takes effect at the next frame).
    pub fn set_options(&mut self, options: RenderOptions) {
        self.options = options;
    }

    /// Image width, pixels.
    pub fn width(&self) -> u32 {
        self.targets.width as u32
    }

    /// Image height, pixels.
    pub fn height(&self) -> u32 {
        self.targets.height as u32
    }

    /// The last rendered image (`width · height · 3` bytes, see [`Renderer`]); black before the first frame.
    pub fn image(&self) -> &[u8] {
        &self.rgb
    }

    /// Index in the last rendered scene of the item visible at pixel `(x, y)` (column, row from the top), or
    /// `None` for floor, sky or a pixel outside the image.
    pub fn item_at(&self, x: u32, y: u32) -> Option<usize> {
        let (x, y) = (x as usize, y as usize);
        if x >= self.targets.width || y >= self.targets.height {
            return None;
        }
        let id = self.targets.item[y * self.targets.width + x];
        (id != NO_ITEM).then_some(id as usize)
    }

    /// View depth (metres along the optical axis) of the surface at pixel `(x, y)` in the last frame, item or
    /// floor, or `None` for sky or a pixel outside the image.
    pub fn depth_at(&self, x: u32, y: u32) -> Option<f64> {
        let (x, y) = (x as usize, y as usize);
        if x >= self.targets.width || y >= self.targets.height {
            return None;
        }
        let inv = self.targets.inv_depth[y * self.targets.width + x];
        (inv > 0.0).then(|| 1.0 / inv as f64)
    }

    fn resize(&mut self, width: usize, height: usize) {
        self.targets.resize(width, height);
        self.rgb.resize(width * height * 3, 0);
    }

    /// Renders `scene` seen by `camera` and returns the image: RGB bytes, row-major, top row first,
    /// `width · height · 3` long.
    ///
    /// The image has the camera's resolution; if it differs from the renderer's, the buffers are resized
    /// (the only time rendering allocates, apart from the first frames of a larger scene). Items with
    /// non-finite coordinates or non-positive sizes are skipped; items behind the camera draw nothing.
    ///
    /// # Example
    /// ```
    /// use env_core::render::{Camera, Renderer, Scene};
    /// use nalgebra::{Point3, Vector3};
    ///
    /// let camera = Camera::look_at(
    ///     Point3::new(3.0, 0.0, 1.0), Point3::new(0.0, 0.0, 1.0), Vector3::z(), 40.0, 64, 48);
    /// let mut scene = Scene::new();
    /// scene.sphere(Point3::new(0.0, 0.0, 1.0), 0.3, [200, 40, 40]);
    ///
    /// let mut renderer = Renderer::new(64, 48);
    /// let rgb = renderer.render(&camera, &scene);
    /// assert_eq!(rgb.len(), 64 * 48 * 3);
    /// let centre = &rgb[(24 * 64 + 32) * 3..][..3];
    /// assert!(centre[0] > centre[1] && centre[0] > centre[2], "the red sphere covers the centre");
    /// assert_eq!(renderer.item_at(32, 24), Some(0));
    /// ```
    pub fn render(&mut self, camera: &Camera, scene: &Scene) -> &[u8] {
        let (width, height) = (camera.width as usize, camera.height as usize);
        if width != self.targets.width || height != self.targets.height {
            self.resize(width, height);
        }
        if width == 0 || height == 0 {
            return &self.rgb;
        }
        let frame = camera.frame();
        let options = self.options;
        let mut light_dir = options.light_dir;
        if !(light_dir.norm() > 1e-9 && light_dir.iter().all(|v| v.is_finite())) {
            light_dir = RenderOptions::default().light_dir;
        }
        let mut light_dir = light_dir.normalize();
        if light_dir.z < 0.1 {
            light_dir.z = 0.1;
            light_dir.normalize_mut();
        }
        let lighting = Lighting::new(&light_dir);

        // 1. Background for this camera.
        self.cache.update(
            camera,
            &frame,
            options.floor,
            &lighting,
            &self.background,
            &self.lut,
            options.parallel,
        );

        // 2. Clear to the background's depth.
        self.targets.clear(&self.cache.inv_depth);

        // 3. Rasterise the items.
        self.albedo.clear();
        for (id, item) in scene.items().iter().enumerate() {
            self.albedo
                .push(item.color.map(|c| self.to_linear[c as usize]));
            if item.shape.is_valid() && id < NO_ITEM as usize {
                self.draw_shape(&frame, &item.shape, id as u32);
            }
        }

        // 4. Shadows on the floor.
        let shadow_light = ShadowLight {
            dir: light_dir,
            softness: options.shadow_softness.max(0.0),
        };
        self.casters.clear();
        if options.floor && options.shadows {
            let valid = scene.items().iter().filter(|i| i.shape.is_valid());
            self.casters
                .extend(valid.filter_map(|i| Caster::new(&i.shape, &shadow_light)));
        }
        self.shadow_map.build(&self.casters, &shadow_light);

        // 5. Shade.
        let inputs = ShadeInputs {
            frame: &frame,
            targets: &self.targets,
            albedo: &self.albedo,
            shadows: &self.shadow_map,
            lighting: &lighting,
            background: &self.cache,
            colours: &self.background,
            lut: &self.lut,
        };
        if options.parallel {
            self.rgb
                .par_chunks_exact_mut(width * 3)
                .enumerate()
                .for_each(|(row, rgb)| shade_row(&inputs, row, rgb));
        } else {
            for (row, rgb) in self.rgb.chunks_exact_mut(width * 3).enumerate() {
                shade_row(&inputs, row, rgb);
            }
        }
        &self.rgb
    }

    /// Frustum-culls a shape and draws its parts.
    fn draw_shape(&mut self, frame: &CameraFrame, shape: &Shape, id: u32) {
        let (centre, bound) = shape.bounding_sphere();
        let c = frame.camera_coords(&centre.coords);
        if c.z + bound < NEAR {
            return;
        }
        let (tx, ty) = (frame.cx / frame.focal, frame.cy / frame.focal);
        let side = |a: f64, t: f64| (a.abs() - t * c.z) / (1.0 + t * t).sqrt();
        if side(c.x, tx) > bound || side(c.y, ty) > bound {
            return;
        }
        // Radius on screen of the round parts, from the nearest point of the shape.
        let radius_px = |r: f64, dist: f64| frame.focal * r / (dist - r).max(NEAR);
        let eye = Point3::from(frame.eye);
        match *shape {
            Shape::Sphere { center, radius } => {
                let level = self
                    .meshes
                    .level_for(radius_px(radius, (center - eye).norm()));
                let f = PartFrame {
                    rotation: Matrix3::identity(),
                    origin: center,
                    scale: Vector3::repeat(radius),
                };
                draw_part(
                    &mut self.targets,
                    &mut self.verts,
                    frame,
                    &level.sphere,
                    &f,
                    id,
                );
            }
            Shape::Capsule { a, b, radius } | Shape::Cylinder { a, b, radius } => {
                let axis = b - a;
                let length = axis.norm();
                let capsule = matches!(shape, Shape::Capsule { .. });
                let dist = distance_to_segment(&eye, &a, &b);
                let level = self.meshes.level_for(radius_px(radius, dist));
                let rotation = basis_with_z(&axis);
                let flipped = rotation * Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0));
                let r3 = Vector3::repeat(radius);
                let parts: [(&Mesh, PartFrame); 3] = if capsule {
                    [
                        (
                            &level.tube,
                            PartFrame {
                                rotation,
                                origin: a,
                                scale: Vector3::new(radius, radius, length),
                            },
                        ),
                        (
                            &level.hemisphere,
                            PartFrame {
                                rotation,
                                origin: b,
                                scale: r3,
                            },
                        ),
                        (
                            &level.hemisphere,
                            PartFrame {
                                rotation: flipped,
                                origin: a,
                                scale: r3,
                            },
                        ),
                    ]
                } else {
                    let disc = Vector3::new(radius, radius, 1.0);
                    [
                        (
                            &level.tube,
                            PartFrame {
                                rotation,
                                origin: a,
                                scale: Vector3::new(radius, radius, length),
                            },
                        ),
                        (
                            &level.disc,
                            PartFrame {
                                rotation,
                                origin: b,
                                scale: disc,
                            },
                        ),
                        (
                            &level.disc,
                            PartFrame {
                                rotation: flipped,
                                origin: a,
                                scale: disc,
                            },
                        ),
                    ]
                };
                for (k, (mesh, f)) in parts.iter().enumerate() {
                    // A zero-length capsule is a sphere: skip its empty tube.
                    if k == 0 && length < 1e-12 {
                        continue;
                    }
                    draw_part(&mut self.targets, &mut self.verts, frame, mesh, f, id);
                }
            }
            Shape::Box { pose, half_extents } => {
                let f = PartFrame {
                    rotation: *pose.rotation.to_rotation_matrix().matrix(),
                    origin: Point3::from(pose.translation.vector),
                    scale: half_extents,
                };
                draw_part(
                    &mut self.targets,
                    &mut self.verts,
                    frame,
                    &self.meshes.cube,
                    &f,
                    id,
                );
            }
        }
    }
}

/// Transforms a unit mesh by `part` into camera coordinates and rasterises its triangles.
fn draw_part(
    targets: &mut Targets,
    verts: &mut Vec<Vertex>,
    frame: &CameraFrame,
    mesh: &Mesh,
    part: &PartFrame,
    id: u32,
) {
    // camera = V · (R · (s ∘ p) + o − eye), V's rows being right, up, forward; world normal = R · n.
    let view = Matrix3::from_rows(&[
        frame.right.transpose(),
        frame.up.transpose(),
        frame.forward.transpose(),
    ]);
    let m = view * part.rotation * Matrix3::from_diagonal(&part.scale);
    let t = view * (part.origin.coords - frame.eye);
    let r = &part.rotation;
    verts.clear();
    for (p, n) in mesh.positions.iter().zip(&mesh.normals) {
        let (px, py, pz) = (p[0] as f64, p[1] as f64, p[2] as f64);
        let cam = std::array::from_fn(|i| m[(i, 0)] * px + m[(i, 1)] * py + m[(i, 2)] * pz + t[i]);
        let (nx, ny, nz) = (n[0] as f64, n[1] as f64, n[2] as f64);
        let normal = std::array::from_fn(|i| r[(i, 0)] * nx + r[(i, 1)] * ny + r[(i, 2)] * nz);
        verts.push(Vertex::new(frame, cam, normal));
    }
    for tri in &mesh.triangles {
        draw_triangle(targets, frame, tri.map(|i| &verts[i as usize]), id);
    }
}

/// A rotation whose third column is `axis` normalised (any rotation if `axis` is zero).
fn basis_with_z(axis: &Vector3<f64>) -> Matrix3<f64> {
    let k = axis.try_normalize(1e-12).unwrap_or_else(Vector3::z);
    let helper = if k.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let i = helper.cross(&k).normalize();
    let j = k.cross(&i);
    Matrix3::from_columns(&[i, j, k])
}

/// Distance from `p` to the segment `a`–`b`.
fn distance_to_segment(p: &Point3<f64>, a: &Point3<f64>, b: &Point3<f64>) -> f64 {
    let e = b - a;
    let ee = e.norm_squared();
    let u = if ee > 0.0 {
        ((p - a).dot(&e) / ee).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + e * u)).norm()
}
