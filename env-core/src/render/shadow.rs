//! Soft drop shadows of the items on the floor.
//!
//! Each item becomes a caster: round shapes (spheres, capsules, cylinders) as a segment with a radius, boxes
//! as the convex polygon their corners project to on the floor along the light. A floor point is shadowed by a
//! round caster when the ray from it toward the light passes within the radius of the segment; the penumbra
//! widens with the distance travelled along that ray, so contact shadows are sharp and far ones soft.
//!
//! The occlusion is evaluated once per frame on a floor-space grid ([`ShadowMap`], texels of about 2 cm
//! over the union of the casters' floor footprints, each caster visiting only its own footprint), and the
//! floor shading samples that grid bilinearly; its cost depends on the scene, not on the image size.

use super::scene::Shape;
use nalgebra::{Point3, Vector3};

/// Penumbra half-width at contact, metres.
const MIN_PENUMBRA: f64 = 0.012;

/// Light direction and penumbra growth shared by all casters.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ShadowLight {
    /// Unit direction toward the light, `z > 0`.
    pub dir: Vector3<f64>,
    /// Penumbra half-width per metre travelled toward the light.
    pub softness: f64,
}

/// The caster's geometry.
#[derive(Debug, Clone, Copy)]
enum Geometry {
    /// Points within `radius` of the segment `a + u·e`, `u ∈ [0, 1]`.
    Round {
        a: Vector3<f64>,
        e: Vector3<f64>,
        ee: f64,
        radius: f64,
    },
    /// Convex floor polygon (counter-clockwise, `n` vertices) and its penumbra half-width.
    Polygon {
        pts: [[f64; 2]; 8],
        n: usize,
        half: f64,
    },
}

/// One shadow caster with the floor rectangle `lo..hi` outside which it casts no shadow.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Caster {
    geometry: Geometry,
    lo: [f64; 2],
    hi: [f64; 2],
}

#[inline]
fn smoothstep(e0: f64, e1: f64, x: f64) -> f64 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

impl Caster {
    /// A caster for `shape`, or `None` when it has no finite footprint.
    pub fn new(shape: &Shape, light: &ShadowLight) -> Option<Self> {
        let l = light.dir;
        let to_floor = |p: &Vector3<f64>| [p.x - l.x * p.z / l.z, p.y - l.y * p.z / l.z];
        let (geometry, lo, hi) = match *shape {
            Shape::Sphere { center, radius } => round(center, center, radius, light, &to_floor),
            Shape::Capsule { a, b, radius } | Shape::Cylinder { a, b, radius } => {
                round(a, b, radius, light, &to_floor)
            }
            Shape::Box { pose, half_extents } => {
                let mut proj = [[0.0; 2]; 8];
                for (i, q) in proj.iter_mut().enumerate() {
                    let local = Point3::new(
                        if i & 1 == 0 {
                            -half_extents.x
                        } else {
                            half_extents.x
                        },
                        if i & 2 == 0 {
                            -half_extents.y
                        } else {
                            half_extents.y
                        },
                        if i & 4 == 0 {
                            -half_extents.z
                        } else {
                            half_extents.z
                        },
                    );
                    *q = to_floor(&(pose * local).coords);
                }
                let height = pose.translation.vector.z.max(0.0) / l.z;
                let half = MIN_PENUMBRA + light.softness * height;
                let (pts, n) = convex_hull(proj);
                let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
                for p in &pts[..n] {
                    for k in 0..2 {
                        lo[k] = lo[k].min(p[k] - 2.0 * half);
                        hi[k] = hi[k].max(p[k] + 2.0 * half);
                    }
                }
                (Geometry::Polygon { pts, n, half }, lo, hi)
            }
        };
        let finite = lo.iter().chain(&hi).all(|v| v.is_finite());
        finite.then_some(Self { geometry, lo, hi })
    }

    /// Occlusion in `[0, 1]` of the light at floor point `p` (`z = 0`).
    #[inline]
    pub fn occlusion(&self, p: &Vector3<f64>, light: &ShadowLight) -> f64 {
        match self.geometry {
            Geometry::Round { a, e, ee, radius } => {
                let l = light.dir;
                // Closest points of the ray p + s·l (s ≥ 0) and the segment a + u·e (Ericson, §5.1.9).
                let w0 = p - a;
                let (b, c, f) = (l.dot(&e), l.dot(&w0), e.dot(&w0));
                let (s, u) = if ee < 1e-12 {
                    ((-c).max(0.0), 0.0)
                } else {
                    let denom = ee - b * b;
                    let s = if denom > 1e-12 {
                        ((b * f - c * ee) / denom).max(0.0)
                    } else {
                        0.0
                    };
                    let u = (b * s + f) / ee;
                    if u < 0.0 {
                        ((-c).max(0.0), 0.0)
                    } else if u > 1.0 {
                        ((b - c).max(0.0), 1.0)
                    } else {
                        (s, u)
                    }
                };
                let dist = (w0 + l * s - e * u).norm();
                let half = MIN_PENUMBRA + light.softness * s;
                1.0 - smoothstep(radius - half, radius + half, dist)
            }
            Geometry::Polygon { pts, n, half } => {
                // Signed distance to a convex polygon, approximated by the largest edge-line distance.
                let mut sd = f64::NEG_INFINITY;
                for k in 0..n {
                    let (a, b) = (pts[k], pts[(k + 1) % n]);
                    let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
                    let len = (ex * ex + ey * ey).sqrt().max(1e-12);
                    // Outward normal of a counter-clockwise polygon: (ey, −ex).
                    sd = sd.max((ey * (p.x - a[0]) - ex * (p.y - a[1])) / len);
                }
                1.0 - smoothstep(-half, half, sd)
            }
        }
    }
}

/// A round caster and its floor bounding box.
fn round(
    a: Point3<f64>,
    b: Point3<f64>,
    radius: f64,
    light: &ShadowLight,
    to_floor: &impl Fn(&Vector3<f64>) -> [f64; 2],
) -> (Geometry, [f64; 2], [f64; 2]) {
    let l = light.dir;
    let e = b - a;
    let s_max = (a.z.max(b.z).max(0.0) + radius) / l.z;
    // A shadowed floor point p has p + s·l = c + δ for a segment point c and |δ| ≤ r + penumbra; its offset
    // from c's floor projection is δ_xy − l_xy δ_z / l_z, a linear map of δ with largest singular value 1/l_z.
    let reach = (radius + MIN_PENUMBRA + light.softness * s_max) / l.z;
    let (pa, pb) = (to_floor(&a.coords), to_floor(&b.coords));
    let lo = [pa[0].min(pb[0]) - reach, pa[1].min(pb[1]) - reach];
    let hi = [pa[0].max(pb[0]) + reach, pa[1].max(pb[1]) + reach];
    (
        Geometry::Round {
            a: a.coords,
            e,
            ee: e.norm_squared(),
            radius,
        },
        lo,
        hi,
    )
}

/// Convex hull (Andrew's monotone chain), counter-clockwise.
fn convex_hull(mut p: [[f64; 2]; 8]) -> ([[f64; 2]; 8], usize) {
    p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut hull = [[0.0; 2]; 17];
    let mut k = 0;
    for &q in p.iter() {
        while k >= 2 && cross(hull[k - 2], hull[k - 1], q) <= 0.0 {
            k -= 1;
        }
        hull[k] = q;
        k += 1;
    }
    let lower = k + 1;
    for &q in p.iter().rev().skip(1) {
        while k >= lower && cross(hull[k - 2], hull[k - 1], q) <= 0.0 {
            k -= 1;
        }
        hull[k] = q;
        k += 1;
    }
    let n = (k - 1).min(8);
    let mut out = [[0.0; 2]; 8];
    out[..n].copy_from_slice(&hull[..n]);
    (out, n)
}

/// Largest shadow map side, texels.
const MAX_TEXELS: usize = 512;

/// Finest texel size, metres.
const TEXEL: f64 = 0.02;

/// Key light visibility on a floor grid: `lit[j * nx + i]` at texel centre
/// `origin + ((i + 0.5) texel, (j + 0.5) texel)`; 1 (fully lit) outside the grid.
#[derive(Debug, Clone, Default)]
pub(crate) struct ShadowMap {
    origin: [f64; 2],
    texel: f64,
    nx: usize,
    ny: usize,
    lit: Vec<f32>,
}

impl ShadowMap {
    /// Rebuilds the map for `casters` (allocates only when it needs more texels than ever before).
    pub fn build(&mut self, casters: &[Caster], light: &ShadowLight) {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for c in casters {
            for k in 0..2 {
                lo[k] = lo[k].min(c.lo[k]);
                hi[k] = hi[k].max(c.hi[k]);
            }
        }
        if !(lo[0] < hi[0] && lo[1] < hi[1]) {
            self.nx = 0;
            self.ny = 0;
            return;
        }
        let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]);
        self.texel = TEXEL.max(extent / MAX_TEXELS as f64);
        self.origin = lo;
        self.nx = (((hi[0] - lo[0]) / self.texel).ceil() as usize).clamp(1, MAX_TEXELS);
        self.ny = (((hi[1] - lo[1]) / self.texel).ceil() as usize).clamp(1, MAX_TEXELS);
        self.lit.clear();
        self.lit.resize(self.nx * self.ny, 1.0);
        for c in casters {
            let i0 = ((c.lo[0] - lo[0]) / self.texel).floor().max(0.0) as usize;
            let j0 = ((c.lo[1] - lo[1]) / self.texel).floor().max(0.0) as usize;
            let i1 = (((c.hi[0] - lo[0]) / self.texel).ceil() as usize).min(self.nx);
            let j1 = (((c.hi[1] - lo[1]) / self.texel).ceil() as usize).min(self.ny);
            for j in j0..j1 {
                let y = lo[1] + (j as f64 + 0.5) * self.texel;
                let row = &mut self.lit[j * self.nx..(j + 1) * self.nx];
                for (i, lit) in row.iter_mut().enumerate().take(i1).skip(i0) {
                    if *lit <= 0.0 {
                        continue;
                    }
                    let p = Vector3::new(lo[0] + (i as f64 + 0.5) * self.texel, y, 0.0);
                    *lit = lit.min(1.0 - c.occlusion(&p, light) as f32);
                }
            }
        }
    }

    /// Key light visibility at floor point `(x, y)`, bilinear between texel centres.
    #[inline]
    pub fn sample(&self, x: f32, y: f32) -> f32 {
        let u = (x as f64 - self.origin[0]) / self.texel - 0.5;
        let v = (y as f64 - self.origin[1]) / self.texel - 0.5;
        if !(u > -1.0 && v > -1.0 && u < self.nx as f64 && v < self.ny as f64) {
            return 1.0;
        }
        // floor(u) for u > −1, without a libm call.
        let (i, j) = ((u + 1.0) as isize - 1, (v + 1.0) as isize - 1);
        let (fu, fv) = ((u - i as f64) as f32, (v - j as f64) as f32);
        let at = |i: isize, j: isize| {
            if i < 0 || j < 0 || i >= self.nx as isize || j >= self.ny as isize {
                1.0
            } else {
                self.lit[j as usize * self.nx + i as usize]
            }
        };
        let top = at(i, j) + fu * (at(i + 1, j) - at(i, j));
        let bottom = at(i, j + 1) + fu * (at(i + 1, j + 1) - at(i, j + 1));
        top + fv * (bottom - top)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Floor points whose light ray passes through the capsule's axis are dark, points beside it lit.
    #[test]
    fn capsule_occludes_along_the_light_ray() {
        let light = ShadowLight {
            dir: Vector3::new(0.35, -0.55, 1.0).normalize(),
            softness: 0.05,
        };
        let shape = Shape::Capsule {
            a: Point3::new(0.0, 0.0, 1.0),
            b: Point3::new(0.0, 0.0, 1.4),
            radius: 0.13,
        };
        let c = Caster::new(&shape, &light).unwrap();
        let under = |h: f64| {
            let p = Vector3::new(0.0, 0.0, h) - light.dir * (h / light.dir.z);
            Vector3::new(p.x, p.y, 0.0)
        };
        for h in [1.0, 1.2, 1.4] {
            assert!(
                c.occlusion(&under(h), &light) > 0.999,
                "shadow of the axis point at height {h}"
            );
        }
        for h in [0.0, 0.5, 2.0] {
            assert!(
                c.occlusion(&under(h), &light) < 1e-3,
                "no shadow for height {h}"
            );
        }
        let p = under(1.2) + Vector3::new(0.0, 0.0, 0.0);
        assert!(
            p.x >= c.lo[0] && p.x <= c.hi[0] && p.y >= c.lo[1] && p.y <= c.hi[1],
            "inside the footprint"
        );
    }

    #[test]
    fn hull_of_a_square_prism_is_its_square() {
        let mut p = [[0.0; 2]; 8];
        for (i, q) in p.iter_mut().enumerate() {
            *q = [(i & 1) as f64, ((i >> 1) & 1) as f64];
        }
        let (h, n) = convex_hull(p);
        assert_eq!(n, 4);
        let area: f64 = (0..n)
            .map(|k| h[k][0] * h[(k + 1) % n][1] - h[(k + 1) % n][0] * h[k][1])
            .sum::<f64>()
            / 2.0;
        assert!(
            (area - 1.0).abs() < 1e-12,
            "counter-clockwise unit square, got area {area}"
        );
    }
}
