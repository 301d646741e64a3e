//! A fixed demonstration scene for tests, benchmarks and examples: a capsule figure standing at the origin
//! facing +x, two seven-joint arms on his back, and a 2.5 m tube he carries on his right.
//!
//! The layout only resembles the SRL scene (it is hand-placed, not computed by the kinematics); use it to look
//! at the renderer or to time it on a realistic load (61 items, mostly capsules).

use super::scene::{Rgb, Scene};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

const SKIN: Rgb = [226, 182, 152];
const SHIRT: Rgb = [72, 112, 164];
const TROUSERS: Rgb = [62, 64, 76];
const SHOES: Rgb = [44, 42, 40];
const PACK: Rgb = [52, 54, 60];
const LINK: Rgb = [184, 188, 194];
const JOINT: Rgb = [46, 50, 58];
const TUBE: Rgb = [232, 142, 42];

fn p(x: f64, y: f64, z: f64) -> Point3<f64> {
    Point3::new(x, y, z)
}

/// A box centred at `centre` whose z axis points along `dir`.
fn oriented(centre: Point3<f64>, dir: &Vector3<f64>) -> Isometry3<f64> {
    let rotation = UnitQuaternion::rotation_between(&Vector3::z(), dir)
        .unwrap_or_else(UnitQuaternion::identity);
    Isometry3::from_parts(Translation3::from(centre.coords), rotation)
}

/// An arm through `joints`: a dark ring at each joint, a light capsule per link, a two-finger gripper.
fn arm(scene: &mut Scene, joints: &[Point3<f64>]) {
    for w in joints.windows(2) {
        scene.capsule(w[0], w[1], 0.042, LINK);
    }
    for (k, j) in joints.iter().enumerate() {
        let next = joints.get(k + 1).unwrap_or(j);
        let prev = if k > 0 { joints[k - 1] } else { *j };
        let dir = (next - prev).try_normalize(1e-9).unwrap_or_else(Vector3::z);
        scene.cylinder(j - dir * 0.035, j + dir * 0.035, 0.052, JOINT);
    }
    let (last, before) = (joints[joints.len() - 1], joints[joints.len() - 2]);
    let dir = (last - before).normalize();
    let side = dir
        .cross(&Vector3::z())
        .try_normalize(1e-9)
        .unwrap_or_else(Vector3::x);
    for s in [-1.0, 1.0] {
        let centre = last + dir * 0.08 + side * (0.03 * s);
        scene.cuboid(
            oriented(centre, &dir),
            Vector3::new(0.012, 0.012, 0.045),
            JOINT,
        );
    }
}

/// Fills `scene` (after clearing it) with the demonstration scene.
///
/// # Example
/// ```
/// let mut scene = env_core::render::Scene::new();
/// env_core::render::demo_scene(&mut scene);
/// assert!(scene.len() > 50);
/// ```
pub fn demo_scene(scene: &mut Scene) {
    scene.clear();
    // Legs and feet.
    for y in [-0.1, 0.1] {
        scene.cuboid(
            Isometry3::translation(0.05, y, 0.04),
            Vector3::new(0.12, 0.05, 0.04),
            SHOES,
        );
        scene.capsule(p(0.0, y, 0.12), p(0.0, y, 0.48), 0.055, TROUSERS);
        scene.capsule(p(0.0, y, 0.5), p(0.0, y * 0.9, 0.9), 0.07, TROUSERS);
    }
    // Pelvis, torso, shoulders, neck, head.
    scene.capsule(p(0.0, -0.1, 0.95), p(0.0, 0.1, 0.95), 0.1, TROUSERS);
    for y in [-0.07, 0.07] {
        scene.capsule(p(0.0, y, 1.02), p(0.0, y, 1.36), 0.13, SHIRT);
    }
    scene.capsule(p(0.0, -0.19, 1.42), p(0.0, 0.19, 1.42), 0.07, SHIRT);
    scene.capsule(p(0.0, 0.0, 1.45), p(0.01, 0.0, 1.56), 0.05, SKIN);
    scene.sphere(p(0.02, 0.0, 1.66), 0.11, SKIN);
    // Arms down to the tube on his right.
    scene.capsule(p(0.0, -0.2, 1.42), p(0.12, -0.3, 1.16), 0.05, SHIRT);
    scene.capsule(p(0.12, -0.3, 1.16), p(0.38, -0.34, 1.08), 0.043, SKIN);
    scene.sphere(p(0.41, -0.35, 1.07), 0.05, SKIN);
    scene.capsule(p(0.0, 0.2, 1.42), p(0.16, 0.12, 1.15), 0.05, SHIRT);
    scene.capsule(p(0.16, 0.12, 1.15), p(0.56, -0.3, 1.08), 0.043, SKIN);
    scene.sphere(p(0.6, -0.34, 1.07), 0.05, SKIN);
    // The 2.5 m tube, from in front of him to behind.
    scene.cylinder(p(1.2, -0.36, 1.07), p(-1.3, -0.36, 1.07), 0.035, TUBE);
    // Backpack frame.
    scene.cuboid(
        Isometry3::translation(-0.22, 0.0, 1.2),
        Vector3::new(0.07, 0.18, 0.22),
        PACK,
    );
    scene.capsule(p(-0.24, -0.17, 1.38), p(-0.24, 0.17, 1.38), 0.035, PACK);
    // Left arm reaching out and back; right arm holding the tube's far end.
    arm(
        scene,
        &[
            p(-0.26, 0.16, 1.38),
            p(-0.32, 0.3, 1.52),
            p(-0.4, 0.5, 1.5),
            p(-0.5, 0.68, 1.34),
            p(-0.62, 0.8, 1.14),
            p(-0.78, 0.76, 1.02),
            p(-0.9, 0.66, 0.98),
        ],
    );
    arm(
        scene,
        &[
            p(-0.26, -0.16, 1.38),
            p(-0.34, -0.32, 1.52),
            p(-0.5, -0.5, 1.46),
            p(-0.72, -0.6, 1.3),
            p(-0.92, -0.56, 1.18),
            p(-1.04, -0.46, 1.12),
            p(-1.08, -0.38, 1.14),
        ],
    );
}
