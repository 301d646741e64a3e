//! Triangle rasterisation into a G-buffer: inverse depth, item id and interpolated normal per pixel.
//!
//! Triangles arrive in camera coordinates (x right, y up, z forward). Those crossing the near plane are
//! clipped (Sutherland–Hodgman against `z = NEAR`), back faces are culled, and the rest are scan-converted
//! with edge functions evaluated at pixel centres, one exact span per row. Depth is tested on `1/z`, which is
//! affine in screen space, so depth and the normals (interpolated as `n/z`, then normalised when shading) are
//! perspective-correct. Shading happens later, once per pixel (`shade.rs`).

use super::camera::CameraFrame;

/// Id stored where no item covers the pixel.
pub(crate) const NO_ITEM: u32 = u32::MAX;

/// Near clipping plane, metres of view depth.
pub(crate) const NEAR: f64 = 0.01;

/// Per-pixel render targets, row-major, top row first.
#[derive(Debug, Clone, Default)]
pub(crate) struct Targets {
    /// Width, pixels.
    pub width: usize,
    /// Height, pixels.
    pub height: usize,
    /// `1 / view depth` of the nearest surface so far (the floor's, or 0 for sky).
    pub inv_depth: Vec<f32>,
    /// Index of the item covering the pixel, or [`NO_ITEM`].
    pub item: Vec<u32>,
    /// World normal of the nearest surface, unnormalised (interpolated `n / z`).
    pub normal: Vec<[f32; 3]>,
}

impl Targets {
    /// Resizes the buffers (allocates only when the pixel count grows).
    pub fn resize(&mut self, width: usize, height: usize) {
        let n = width * height;
        self.width = width;
        self.height = height;
        self.inv_depth.resize(n, 0.0);
        self.item.resize(n, NO_ITEM);
        self.normal.resize(n, [0.0; 3]);
    }

    /// Clears to the background: no item, and the background's depth (the floor plane's, 0 for sky) so that
    /// geometry below the floor is hidden.
    pub fn clear(&mut self, background_inv_depth: &[f32]) {
        self.item.fill(NO_ITEM);
        self.inv_depth.copy_from_slice(background_inv_depth);
    }
}

/// A vertex in camera coordinates with its world normal and, when in front of the near plane, its
/// projection.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Vertex {
    /// Camera coordinates (x right, y up, z forward), metres.
    pub cam: [f64; 3],
    /// World-frame unit normal.
    pub normal: [f64; 3],
    /// Projection, valid when `cam[2] >= NEAR`.
    pub screen: ScreenVertex,
}

/// A projected vertex: pixel coordinates, inverse depth and normal divided by depth.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct ScreenVertex {
    x: f64,
    y: f64,
    inv_z: f64,
    n_over_z: [f64; 3],
}

impl Vertex {
    /// Builds a vertex and projects it if it lies in front of the near plane.
    #[inline]
    pub fn new(frame: &CameraFrame, cam: [f64; 3], normal: [f64; 3]) -> Self {
        let screen = if cam[2] >= NEAR {
            project(frame, &cam, &normal)
        } else {
            ScreenVertex::default()
        };
        Self {
            cam,
            normal,
            screen,
        }
    }
}

#[inline]
fn project(frame: &CameraFrame, cam: &[f64; 3], n: &[f64; 3]) -> ScreenVertex {
    let inv_z = 1.0 / cam[2];
    ScreenVertex {
        x: frame.cx + frame.focal * cam[0] * inv_z,
        y: frame.cy - frame.focal * cam[1] * inv_z,
        inv_z,
        n_over_z: [n[0] * inv_z, n[1] * inv_z, n[2] * inv_z],
    }
}

/// Draws one triangle (counter-clockwise seen from outside), clipping it against the near plane.
#[inline]
pub(crate) fn draw_triangle(t: &mut Targets, frame: &CameraFrame, v: [&Vertex; 3], item: u32) {
    let inside = v.iter().filter(|p| p.cam[2] >= NEAR).count();
    match inside {
        3 => raster(t, &v[0].screen, &v[1].screen, &v[2].screen, item),
        0 => {}
        _ => {
            // Sutherland–Hodgman against z = NEAR: a triangle gives at most four vertices.
            let mut poly = [ScreenVertex::default(); 4];
            let mut n = 0;
            for k in 0..3 {
                let (a, b) = (v[k], v[(k + 1) % 3]);
                let (a_in, b_in) = (a.cam[2] >= NEAR, b.cam[2] >= NEAR);
                if a_in {
                    poly[n] = a.screen;
                    n += 1;
                }
                if a_in != b_in {
                    let s = (NEAR - a.cam[2]) / (b.cam[2] - a.cam[2]);
                    let lerp = |p: &[f64; 3], q: &[f64; 3]| {
                        std::array::from_fn(|i| p[i] + s * (q[i] - p[i]))
                    };
                    let mut cam: [f64; 3] = lerp(&a.cam, &b.cam);
                    cam[2] = NEAR;
                    poly[n] = project(frame, &cam, &lerp(&a.normal, &b.normal));
                    n += 1;
                }
            }
            for k in 1..n.saturating_sub(1) {
                raster(t, &poly[0], &poly[k], &poly[k + 1], item);
            }
        }
    }
}

/// An affine function of pixel coordinates, `a·x + b·y + c`, relative to the triangle's bounding-box origin.
#[derive(Clone, Copy)]
struct Plane {
    a: f64,
    b: f64,
    c: f64,
}

/// Scan-converts a projected triangle. Counter-clockwise in a y-up image means negative signed area in
/// y-down pixel coordinates; anything else (back faces, degenerate, NaN) is culled.
#[inline]
fn raster(t: &mut Targets, v0: &ScreenVertex, v1: &ScreenVertex, v2: &ScreenVertex, item: u32) {
    let signed = (v1.x - v0.x) * (v2.y - v0.y) - (v2.x - v0.x) * (v1.y - v0.y);
    if signed.is_nan() || signed >= 0.0 {
        return;
    }
    // Swap to positive orientation: vertices p[0], p[1], p[2] with E01, E12, E20 ≥ 0 inside.
    let p = [v0, v2, v1];
    let area = -signed;

    let (w, h) = (t.width as f64, t.height as f64);
    let min_x = v0.x.min(v1.x).min(v2.x);
    let max_x = v0.x.max(v1.x).max(v2.x);
    let min_y = v0.y.min(v1.y).min(v2.y);
    let max_y = v0.y.max(v1.y).max(v2.y);
    // Pixel j is covered when its centre j + 0.5 is inside.
    let x0 = (min_x - 0.5).ceil().max(0.0);
    let x1 = (max_x - 0.5).floor().min(w - 1.0);
    let y0 = (min_y - 0.5).ceil().max(0.0);
    let y1 = (max_y - 0.5).floor().min(h - 1.0);
    if !(x0 <= x1 && y0 <= y1) {
        return;
    }
    let (ox, oy) = (x0 + 0.5, y0 + 0.5);

    // Edge functions E_ij(q) = (xj − xi)(qy − yi) − (yj − yi)(qx − xi), relative to (ox, oy).
    let edge = |i: &ScreenVertex, j: &ScreenVertex| {
        let (xi, yi, xj, yj) = (i.x - ox, i.y - oy, j.x - ox, j.y - oy);
        Plane {
            a: -(yj - yi),
            b: xj - xi,
            c: (yj - yi) * xi - (xj - xi) * yi,
        }
    };
    // Barycentric weight of vertex k is the edge opposite to it over the area.
    let e = [edge(p[1], p[2]), edge(p[2], p[0]), edge(p[0], p[1])];
    let inv_area = 1.0 / area;
    let attribute = |f: [f64; 3]| Plane {
        a: (e[0].a * f[0] + e[1].a * f[1] + e[2].a * f[2]) * inv_area,
        b: (e[0].b * f[0] + e[1].b * f[1] + e[2].b * f[2]) * inv_area,
        c: (e[0].c * f[0] + e[1].c * f[1] + e[2].c * f[2]) * inv_area,
    };
    let z = attribute([p[0].inv_z, p[1].inv_z, p[2].inv_z]);
    let n: [Plane; 3] =
        std::array::from_fn(|k| attribute([p[0].n_over_z[k], p[1].n_over_z[k], p[2].n_over_z[k]]));

    let width = t.width;
    let (jx0, jx1) = (x0 as usize, x1 as usize);
    for row in (y0 as usize)..=(y1 as usize) {
        let qy = row as f64 - y0;
        // Exact span of this row: every edge a·qx + r ≥ 0.
        let (mut lo, mut hi) = (0.0_f64, x1 - x0);
        for ek in &e {
            let r = ek.b * qy + ek.c;
            if ek.a > 0.0 {
                lo = lo.max((-r / ek.a).ceil());
            } else if ek.a < 0.0 {
                hi = hi.min((-r / ek.a).floor());
            } else if r < 0.0 {
                hi = -1.0;
            }
        }
        if lo > hi {
            continue;
        }
        let z_row = z.b * qy + z.c;
        let base = row * width;
        for qx in (lo as usize)..=(hi as usize) {
            let idx = base + jx0 + qx;
            debug_assert!(jx0 + qx <= jx1);
            let fx = qx as f64;
            let iz = (z.a * fx + z_row) as f32;
            if iz > t.inv_depth[idx] {
                t.inv_depth[idx] = iz;
                t.item[idx] = item;
                t.normal[idx] =
                    std::array::from_fn(|k| (n[k].a * fx + n[k].b * qy + n[k].c) as f32);
            }
        }
    }
}
