//! Unit meshes the primitives are built from, tessellated once at several levels of detail.
//!
//! Every mesh is in its own unit frame with outward normals and counter-clockwise triangles seen from
//! outside. A primitive is drawn as a few of these parts, each with a rigid frame and a scale
//! (see `renderer.rs`): a capsule is a tube and two hemispheres, a cylinder a tube and two discs.

/// A triangle mesh: positions, per-vertex unit normals, triangles as vertex indices.
#[derive(Debug, Clone, Default)]
pub(crate) struct Mesh {
    /// Vertex positions, unit frame.
    pub positions: Vec<[f32; 3]>,
    /// Vertex normals (unit), same length as `positions`.
    pub normals: Vec<[f32; 3]>,
    /// Triangles, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

impl Mesh {
    fn vertex(&mut self, p: [f32; 3], n: [f32; 3]) -> u32 {
        self.positions.push(p);
        self.normals.push(n);
        (self.positions.len() - 1) as u32
    }

    /// A latitude–longitude patch of the unit sphere from the +z pole down to polar angle `theta_max`,
    /// `segments` around and `rows` bands. Pole triangles that would be degenerate are left out.
    fn lat_long(segments: usize, rows: usize, theta_max: f64) -> Self {
        let mut mesh = Self::default();
        for k in 0..=rows {
            let theta = theta_max * k as f64 / rows as f64;
            for s in 0..segments {
                let phi = std::f64::consts::TAU * s as f64 / segments as f64;
                let p = [
                    (theta.sin() * phi.cos()) as f32,
                    (theta.sin() * phi.sin()) as f32,
                    theta.cos() as f32,
                ];
                mesh.vertex(p, p);
            }
        }
        let idx = |k: usize, s: usize| (k * segments + s % segments) as u32;
        let south_pole = theta_max >= std::f64::consts::PI - 1e-9;
        for k in 0..rows {
            for s in 0..segments {
                // (k, s) → (k+1, s) is "south", (k, s) → (k, s+1) is "east"; south × east points outward.
                if k > 0 {
                    mesh.triangles
                        .push([idx(k, s), idx(k + 1, s), idx(k, s + 1)]);
                }
                if !(south_pole && k + 1 == rows) {
                    mesh.triangles
                        .push([idx(k, s + 1), idx(k + 1, s), idx(k + 1, s + 1)]);
                }
            }
        }
        mesh
    }

    /// The unit sphere.
    fn sphere(segments: usize) -> Self {
        Self::lat_long(segments, (segments / 2).max(2), std::f64::consts::PI)
    }

    /// The upper unit hemisphere (`z ≥ 0`), open at the equator.
    fn hemisphere(segments: usize) -> Self {
        Self::lat_long(segments, (segments / 4).max(2), std::f64::consts::FRAC_PI_2)
    }

    /// The open unit tube: radius 1 around the z axis, from `z = 0` to `z = 1`, radial normals.
    fn tube(segments: usize) -> Self {
        let mut mesh = Self::default();
        for z in [1.0_f32, 0.0] {
            for s in 0..segments {
                let phi = std::f64::consts::TAU * s as f64 / segments as f64;
                let (x, y) = (phi.cos() as f32, phi.sin() as f32);
                mesh.vertex([x, y, z], [x, y, 0.0]);
            }
        }
        let idx = |k: usize, s: usize| (k * segments + s % segments) as u32;
        for s in 0..segments {
            mesh.triangles.push([idx(0, s), idx(1, s), idx(0, s + 1)]);
            mesh.triangles
                .push([idx(0, s + 1), idx(1, s), idx(1, s + 1)]);
        }
        mesh
    }

    /// The unit disc at `z = 0` facing +z.
    fn disc(segments: usize) -> Self {
        let mut mesh = Self::default();
        let centre = mesh.vertex([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]);
        for s in 0..segments {
            let phi = std::f64::consts::TAU * s as f64 / segments as f64;
            mesh.vertex([phi.cos() as f32, phi.sin() as f32, 0.0], [0.0, 0.0, 1.0]);
        }
        for s in 0..segments as u32 {
            mesh.triangles
                .push([centre, 1 + s, 1 + (s + 1) % segments as u32]);
        }
        mesh
    }

    /// The cube `[-1, 1]³` with flat per-face normals.
    fn cube() -> Self {
        let mut mesh = Self::default();
        for axis in 0..3 {
            for sign in [1.0_f32, -1.0] {
                let mut n = [0.0_f32; 3];
                n[axis] = sign;
                // (u, v, n) right-handed: u × v = n.
                let (mut u, mut v) = ([0.0_f32; 3], [0.0_f32; 3]);
                let (ua, va) = if sign > 0.0 {
                    ((axis + 1) % 3, (axis + 2) % 3)
                } else {
                    ((axis + 2) % 3, (axis + 1) % 3)
                };
                u[ua] = 1.0;
                v[va] = 1.0;
                let corner = |su: f32, sv: f32| {
                    [
                        n[0] + su * u[0] + sv * v[0],
                        n[1] + su * u[1] + sv * v[1],
                        n[2] + su * u[2] + sv * v[2],
                    ]
                };
                let i0 = mesh.vertex(corner(-1.0, -1.0), n);
                let i1 = mesh.vertex(corner(1.0, -1.0), n);
                let i2 = mesh.vertex(corner(1.0, 1.0), n);
                let i3 = mesh.vertex(corner(-1.0, 1.0), n);
                mesh.triangles.push([i0, i1, i2]);
                mesh.triangles.push([i0, i2, i3]);
            }
        }
        mesh
    }
}

/// The round meshes at one tessellation level.
#[derive(Debug, Clone)]
pub(crate) struct RoundMeshes {
    /// Segments around the axis.
    pub segments: usize,
    /// Unit sphere.
    pub sphere: Mesh,
    /// Upper unit hemisphere.
    pub hemisphere: Mesh,
    /// Open unit tube.
    pub tube: Mesh,
    /// Unit disc facing +z.
    pub disc: Mesh,
}

/// All unit meshes, built once per renderer.
#[derive(Debug, Clone)]
pub(crate) struct MeshLibrary {
    /// Round meshes, coarsest first.
    pub levels: Vec<RoundMeshes>,
    /// The cube `[-1, 1]³`.
    pub cube: Mesh,
}

/// Segment counts of the levels of detail, coarsest first.
const LEVEL_SEGMENTS: [usize; 7] = [8, 12, 16, 24, 32, 48, 64];

/// Largest allowed gap, pixels, between a round silhouette and its polygon.
const MAX_SILHOUETTE_ERROR_PX: f64 = 0.3;

impl MeshLibrary {
    /// Tessellates every level.
    pub fn new() -> Self {
        let levels = LEVEL_SEGMENTS
            .iter()
            .map(|&segments| RoundMeshes {
                segments,
                sphere: Mesh::sphere(segments),
                hemisphere: Mesh::hemisphere(segments),
                tube: Mesh::tube(segments),
                disc: Mesh::disc(segments),
            })
            .collect();
        Self {
            levels,
            cube: Mesh::cube(),
        }
    }

    /// The coarsest level whose polygonal silhouette stays within `MAX_SILHOUETTE_ERROR_PX` of a circle of
    /// `radius_px` pixels: the chord sagitta is `r · (1 − cos(π / n))`.
    pub fn level_for(&self, radius_px: f64) -> &RoundMeshes {
        self.levels
            .iter()
            .find(|l| {
                radius_px * (1.0 - (std::f64::consts::PI / l.segments as f64).cos())
                    <= MAX_SILHOUETTE_ERROR_PX
            })
            .unwrap_or_else(|| self.levels.last().expect("at least one level"))
    }

    /// The largest vertex count of any mesh (to size scratch buffers once).
    pub fn max_vertices(&self) -> usize {
        self.levels
            .iter()
            .map(|l| l.sphere.positions.len())
            .max()
            .unwrap_or(0)
            .max(self.cube.positions.len())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every triangle's geometric normal agrees with its vertex normals (outward, counter-clockwise).
    fn check_outward(mesh: &Mesh) {
        for t in &mesh.triangles {
            let p = t.map(|i| mesh.positions[i as usize]);
            let e1 = [p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]];
            let e2 = [p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]];
            let g = [
                e1[1] * e2[2] - e1[2] * e2[1],
                e1[2] * e2[0] - e1[0] * e2[2],
                e1[0] * e2[1] - e1[1] * e2[0],
            ];
            let area = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
            assert!(area > 1e-7, "degenerate triangle {t:?}");
            for &i in t {
                let n = mesh.normals[i as usize];
                assert!(
                    g[0] * n[0] + g[1] * n[1] + g[2] * n[2] > 0.0,
                    "triangle {t:?} faces inward"
                );
            }
        }
    }

    #[test]
    fn unit_meshes_are_outward_and_closed_where_expected() {
        let lib = MeshLibrary::new();
        for l in &lib.levels {
            for m in [&l.sphere, &l.hemisphere, &l.tube, &l.disc] {
                check_outward(m);
            }
            // A closed sphere: every edge (vertices identified by position, since the poles are duplicated
            // per segment) shared by exactly two triangles, in opposite directions.
            let key = |i: u32| l.sphere.positions[i as usize].map(|c| (c * 1e5).round() as i64);
            let mut edges = std::collections::HashMap::new();
            for t in &l.sphere.triangles {
                for k in 0..3 {
                    *edges.entry((key(t[k]), key(t[(k + 1) % 3]))).or_insert(0) += 1;
                }
            }
            for (&(a, b), &c) in &edges {
                assert_eq!(c, 1, "edge {a:?}-{b:?} used twice in one direction");
                assert_eq!(edges.get(&(b, a)), Some(&1), "open edge {a:?}-{b:?}");
            }
        }
        check_outward(&lib.cube);
    }

    #[test]
    fn level_of_detail_grows_with_size() {
        let lib = MeshLibrary::new();
        assert_eq!(lib.level_for(1.0).segments, 8);
        assert!(lib.level_for(40.0).segments >= 24);
        assert_eq!(lib.level_for(1e6).segments, 64);
    }
}
