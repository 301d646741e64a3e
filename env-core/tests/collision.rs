//! Collision module: closed forms vs parry, pruning vs exhaustive search, filters, masks, queries.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use env_core::collision::*;
use env_core::Error;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

// ---------------------------------------------------------------------------------------------
// Counting allocator (per thread), to prove the queries allocate nothing.

struct CountingAlloc;
thread_local! {
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}
unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}
#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

fn allocations() -> usize {
    ALLOCS.with(|c| c.get())
}

// ---------------------------------------------------------------------------------------------
// Random helpers.

fn rand_unit(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    loop {
        let v = Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        let n = v.norm();
        if n > 1e-3 && n <= 1.0 {
            return v / n;
        }
    }
}

fn rand_rotation(rng: &mut ChaCha8Rng) -> UnitQuaternion<f64> {
    UnitQuaternion::from_scaled_axis(rand_unit(rng) * rng.random_range(0.0..std::f64::consts::PI))
}

fn rand_pose(rng: &mut ChaCha8Rng, extent: f64) -> Isometry3<f64> {
    let t = Vector3::new(
        rng.random_range(-extent..extent),
        rng.random_range(-extent..extent),
        rng.random_range(-extent..extent),
    );
    Isometry3::from_parts(Translation3::from(t), rand_rotation(rng))
}

/// Pose whose local z axis is `dir`, centred at `centre`.
fn pose_along(centre: Vector3<f64>, dir: Vector3<f64>) -> Isometry3<f64> {
    let rot = UnitQuaternion::rotation_between(&Vector3::z(), &dir).unwrap_or_else(|| {
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    });
    Isometry3::from_parts(Translation3::from(centre), rot)
}

fn rand_capsule(rng: &mut ChaCha8Rng) -> Shape {
    // A sixth of the capsules are degenerate (points / segments).
    let half_length = if rng.random_bool(1.0 / 6.0) {
        0.0
    } else {
        rng.random_range(0.0..0.4)
    };
    let radius = if rng.random_bool(1.0 / 6.0) {
        0.0
    } else {
        rng.random_range(0.005..0.15)
    };
    Shape::Capsule {
        half_length,
        radius,
    }
}

fn rand_sphere(rng: &mut ChaCha8Rng) -> Shape {
    Shape::Sphere {
        radius: rng.random_range(0.0..0.2),
    }
}

fn rand_cuboid(rng: &mut ChaCha8Rng) -> Shape {
    Shape::Cuboid {
        half_extents: Vector3::new(
            rng.random_range(0.005..0.3),
            rng.random_range(0.005..0.3),
            rng.random_range(0.005..0.3),
        ),
    }
}

/// Checks our signed distance against parry's distance; returns the largest disagreement seen on
/// separated pairs. Witness points: `|point_b − point_a| = |distance|`.
fn check_against_parry(
    a: &Shape,
    pa: &Isometry3<f64>,
    b: &Shape,
    pb: &Isometry3<f64>,
    tol: f64,
    context: &str,
) -> f64 {
    let (d, wa, wb) = signed_distance(a, pa, b, pb);
    let oracle = parry_distance(a, pa, b, pb);
    assert!(d.is_finite(), "{context}: non-finite distance");
    let witness = (wb - wa).norm();
    assert!(
        (witness - d.abs()).abs() < 1e-9,
        "{context}: witness gap {witness} vs distance {d}"
    );
    if d > tol {
        let err = (d - oracle).abs();
        assert!(
            err < tol,
            "{context}: closed form {d} vs parry {oracle} ({a:?} at {pa}, {b:?} at {pb})"
        );
        err
    } else if d < -tol {
        assert!(
            oracle <= tol,
            "{context}: closed form penetrates ({d}) but parry says {oracle}"
        );
        0.0
    } else {
        assert!(
            oracle <= 2.0 * tol,
            "{context}: touching ({d}) but parry says {oracle}"
        );
        0.0
    }
}

const AGREEMENT: f64 = 1e-9;

#[test]
fn closed_forms_match_parry_on_random_poses() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let n = 2_000;
    let mut worst = 0.0f64;
    type Gen = fn(&mut ChaCha8Rng) -> Shape;
    let combos: [(&str, Gen, Gen); 8] = [
        ("capsule-capsule", rand_capsule, rand_capsule),
        ("capsule-sphere", rand_capsule, rand_sphere),
        ("sphere-capsule", rand_sphere, rand_capsule),
        ("sphere-sphere", rand_sphere, rand_sphere),
        ("sphere-cuboid", rand_sphere, rand_cuboid),
        ("cuboid-sphere", rand_cuboid, rand_sphere),
        ("capsule-cuboid", rand_capsule, rand_cuboid),
        ("cuboid-capsule", rand_cuboid, rand_capsule),
    ];
    let mut checked = 0;
    for (name, ga, gb) in combos {
        for i in 0..n {
            let (a, b) = (ga(&mut rng), gb(&mut rng));
            let (pa, pb) = (rand_pose(&mut rng, 0.5), rand_pose(&mut rng, 0.5));
            worst = worst.max(check_against_parry(
                &a,
                &pa,
                &b,
                &pb,
                AGREEMENT,
                &format!("{name} #{i}"),
            ));
            checked += 1;
        }
    }
    // Anything vs the half-space (the floor), either order, the plane itself at a random pose.
    let gens: [Gen; 3] = [rand_capsule, rand_sphere, rand_cuboid];
    for i in 0..3 * n {
        let a = gens[i % 3](&mut rng);
        let (pa, pb) = (rand_pose(&mut rng, 0.5), rand_pose(&mut rng, 0.5));
        worst = worst.max(check_against_parry(
            &a,
            &pa,
            &Shape::HalfSpace,
            &pb,
            AGREEMENT,
            &format!("x-halfspace #{i}"),
        ));
        worst = worst.max(check_against_parry(
            &Shape::HalfSpace,
            &pb,
            &a,
            &pa,
            AGREEMENT,
            &format!("halfspace-x #{i}"),
        ));
        checked += 2;
    }
    assert!(checked >= 10_000);
    println!("closed forms vs parry: {checked} pairs, worst disagreement {worst:.3e}");
}

/// Penetration depths are exact translational depths: moving B by the depth (plus ε) along the
/// reported normal separates the shapes by exactly ε (checked with parry's distance); parry's EPA, whose
/// polytope lies inside the Minkowski difference, never finds a deeper penetration.
#[test]
fn penetration_depths_are_exact() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    type Gen = fn(&mut ChaCha8Rng) -> Shape;
    let combos: [(&str, Gen, Gen); 7] = [
        ("capsule-capsule", rand_capsule, rand_capsule),
        ("capsule-sphere", rand_capsule, rand_sphere),
        ("sphere-sphere", rand_sphere, rand_sphere),
        ("sphere-cuboid", rand_sphere, rand_cuboid),
        ("cuboid-sphere", rand_cuboid, rand_sphere),
        ("capsule-cuboid", rand_capsule, rand_cuboid),
        ("cuboid-cuboid", rand_cuboid, rand_cuboid),
    ];
    let eps = 1e-6;
    let mut compared = 0;
    for (name, ga, gb) in combos {
        for i in 0..2_000 {
            let (a, b) = (ga(&mut rng), gb(&mut rng));
            let (pa, pb) = (rand_pose(&mut rng, 0.15), rand_pose(&mut rng, 0.15));
            let (d, wa, wb) = signed_distance(&a, &pa, &b, &pb);
            if d >= -1e-6 {
                continue;
            }
            // Contact normal A → B: the witness points satisfy point_b − point_a = d·n.
            let n = (wb - wa) / d;
            assert!(
                (n.norm() - 1.0).abs() < 1e-9,
                "{name} #{i}: witness not along a unit normal"
            );
            let moved = Isometry3::from(Translation3::from(n * (eps - d))) * pb;
            let gap = parry_distance(&a, &pa, &b, &moved);
            assert!(
                (gap - eps).abs() < 1e-9,
                "{name} #{i}: depth {d}, moved by it + {eps}: gap {gap}"
            );
            if let Some(epa) = parry_signed_distance(&a, &pa, &b, &pb) {
                assert!(
                    epa >= d - 1e-7,
                    "{name} #{i}: EPA {epa} deeper than the exact {d}"
                );
            }
            compared += 1;
        }
    }
    // Half-space depths are exact in parry too (support point vs plane).
    for i in 0..2_000 {
        let a = [rand_capsule, rand_sphere, rand_cuboid][i % 3](&mut rng);
        let (pa, pb) = (rand_pose(&mut rng, 0.2), rand_pose(&mut rng, 0.2));
        let (d, _, _) = signed_distance(&a, &pa, &Shape::HalfSpace, &pb);
        if d < 0.0 {
            let exact = parry_signed_distance(&a, &pa, &Shape::HalfSpace, &pb).unwrap();
            assert!(
                (d - exact).abs() < AGREEMENT,
                "halfspace #{i}: {d} vs {exact}"
            );
            compared += 1;
        }
    }
    assert!(compared > 5_000, "only {compared} penetrating pairs");
}

/// Cuboid pairs are signed too, and agree with parry's own GJK/EPA on the whole shapes to GJK's
/// tolerance (on round caps GJK stops at ~1e-5 m).
#[test]
fn parry_paths_are_signed_and_consistent() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (mut separated, mut penetrating) = (0, 0);
    for i in 0..3_000 {
        let a = if i % 2 == 0 {
            rand_capsule(&mut rng)
        } else {
            rand_cuboid(&mut rng)
        };
        let b = rand_cuboid(&mut rng);
        let (pa, pb) = (rand_pose(&mut rng, 0.4), rand_pose(&mut rng, 0.4));
        let (d, wa, wb) = signed_distance(&a, &pa, &b, &pb);
        assert!(
            ((wb - wa).norm() - d.abs()).abs() < 1e-7,
            "#{i}: witness vs distance {d}"
        );
        let whole = parry_signed_distance(&a, &pa, &b, &pb).unwrap();
        if d > 0.0 {
            assert!(
                (d - whole).abs() < 1e-4,
                "#{i}: {d} vs parry whole-shape {whole}"
            );
            separated += 1;
            assert!((d - parry_distance(&a, &pa, &b, &pb)).abs() < AGREEMENT);
        } else {
            penetrating += 1;
        }
    }
    assert!(
        separated > 300 && penetrating > 300,
        "{separated} / {penetrating}"
    );
}

/// Parallel, collinear, crossing and degenerate segments, computed by hand.
#[test]
fn segment_special_cases() {
    let seg = |half_length: f64| Shape::Capsule {
        half_length,
        radius: 0.0,
    };
    let at = |x: f64, y: f64, z: f64, dir: Vector3<f64>| pose_along(Vector3::new(x, y, z), dir);
    let z = Vector3::z();
    type Case = (
        &'static str,
        Shape,
        Isometry3<f64>,
        Shape,
        Isometry3<f64>,
        f64,
    );
    let cases: [Case; 9] = [
        (
            "parallel, overlapping",
            seg(0.5),
            at(0.0, 0.0, 0.0, z),
            seg(0.5),
            at(0.3, 0.0, 0.2, z),
            0.3,
        ),
        (
            "anti-parallel, overlapping",
            seg(0.5),
            at(0.0, 0.0, 0.0, z),
            seg(0.2),
            at(0.0, 0.4, 0.1, -z),
            0.4,
        ),
        (
            "parallel, disjoint",
            seg(0.5),
            at(0.0, 0.0, 0.0, z),
            seg(0.5),
            at(0.3, 0.0, 1.4, z),
            (0.09f64 + 0.16).sqrt(),
        ),
        (
            "collinear with a gap",
            seg(0.5),
            at(0.0, 0.0, 0.0, z),
            seg(0.25),
            at(0.0, 0.0, 1.0, z),
            0.25,
        ),
        (
            "crossing (cores intersect)",
            seg(0.5),
            at(0.0, 0.0, 0.0, z),
            seg(0.5),
            at(0.0, 0.0, 0.0, Vector3::x()),
            0.0,
        ),
        (
            "skew",
            seg(0.5),
            at(0.0, 0.0, 0.0, z),
            seg(0.5),
            at(0.0, 0.2, 0.1, Vector3::x()),
            0.2,
        ),
        (
            "T, end to side",
            seg(0.5),
            at(0.0, 0.0, 0.0, z),
            seg(0.5),
            at(0.7, 0.0, 0.0, Vector3::x()),
            0.2,
        ),
        (
            "point vs segment",
            seg(0.0),
            at(0.1, 0.0, 0.9, z),
            seg(0.5),
            at(0.0, 0.0, 0.0, z),
            (0.01f64 + 0.16).sqrt(),
        ),
        (
            "point vs point",
            seg(0.0),
            at(0.1, 0.2, 0.3, z),
            seg(0.0),
            at(0.4, 0.6, 0.3, z),
            0.5,
        ),
    ];
    for (name, a, pa, b, pb, expected) in cases {
        for (r1, r2) in [(0.0, 0.0), (0.03, 0.05)] {
            let dilate = |s: Shape, r: f64| match s {
                Shape::Capsule { half_length, .. } => Shape::Capsule {
                    half_length,
                    radius: r,
                },
                other => other,
            };
            let (a, b) = (dilate(a, r1), dilate(b, r2));
            let want = expected - r1 - r2;
            let (d, _, _) = signed_distance(&a, &pa, &b, &pb);
            assert!(
                (d - want).abs() < 1e-12,
                "{name} (r {r1}, {r2}): {d} vs {want}"
            );
            let (d_swapped, _, _) = signed_distance(&b, &pb, &a, &pa);
            assert!(
                (d_swapped - want).abs() < 1e-12,
                "{name} swapped: {d_swapped}"
            );
            if want > 0.0 {
                assert!(
                    (parry_distance(&a, &pa, &b, &pb) - want).abs() < AGREEMENT,
                    "{name}: parry"
                );
            }
        }
    }
    // Nearly parallel: the cross-product form stays accurate where a·e − b² cancels.
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut parry_worst = 0.0f64;
    for i in 0..2_000 {
        let angle = 10f64.powf(rng.random_range(-12.0..-2.0));
        let dir = rand_unit(&mut rng);
        let tilt = UnitQuaternion::from_axis_angle(
            &nalgebra::Unit::new_normalize(dir.cross(&rand_unit(&mut rng))),
            angle,
        );
        let offset = rand_unit(&mut rng) * rng.random_range(0.01..0.3);
        let (h1, h2) = (rng.random_range(0.05..0.5), rng.random_range(0.05..0.5));
        let (a, b) = (seg(h1), seg(h2));
        let shift = dir * rng.random_range(-0.5..0.5);
        let (pa, pb) = (
            pose_along(Vector3::zeros(), dir),
            pose_along(offset + shift, tilt * dir),
        );
        let (d, _, _) = signed_distance(&a, &pa, &b, &pb);
        let oracle = parry_distance(&a, &pa, &b, &pb);
        // Reference by dense sampling + golden-section refinement on segment b (convex in t).
        let (p1, q1) = (
            pa * Point3::new(0.0, 0.0, -h1),
            pa * Point3::new(0.0, 0.0, h1),
        );
        let (p2, q2) = (
            pb * Point3::new(0.0, 0.0, -h2),
            pb * Point3::new(0.0, 0.0, h2),
        );
        let point_seg = |p: Point3<f64>| {
            let ab = q1 - p1;
            let s = ((p - p1).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
            (p - (p1 + ab * s)).norm()
        };
        let f = |t: f64| point_seg(p2 + (q2 - p2) * t);
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..200 {
            let m1 = lo + (hi - lo) * 0.381_966;
            let m2 = lo + (hi - lo) * 0.618_034;
            if f(m1) < f(m2) {
                hi = m2
            } else {
                lo = m1
            }
        }
        let reference = f(0.5 * (lo + hi)).min(f(0.0)).min(f(1.0));
        assert!(
            (d - reference).abs() < 1e-9,
            "near-parallel #{i} (angle {angle:e}): {d} vs {reference}"
        );
        // parry solves the 2×2 system with a·e − b², which cancels catastrophically as the angle
        // shrinks (errors of 1e-8 m at 1e-7 rad): compare with it only where it is accurate.
        if angle > 1e-5 {
            assert!(
                (d - oracle).abs() < AGREEMENT,
                "near-parallel #{i} (angle {angle:e}): {d} vs parry {oracle}"
            );
        } else {
            parry_worst = parry_worst.max((d - oracle).abs());
        }
    }
    println!(
        "near-parallel segments: parry's worst disagreement below 1e-5 rad: {parry_worst:.3e}"
    );
}

// ---------------------------------------------------------------------------------------------
// An SRL-like scene: two 8-capsule arms on a backpack, an 18-geom avatar, the tube, the floor and a
// keep-out box.

struct Scene {
    model: CollisionModel,
    /// Geom indices of each arm's chain (base first, gripper last).
    arms: [Vec<usize>; 2],
    /// Nominal pose of every non-arm geom.
    nominal: Vec<Isometry3<f64>>,
    tube: usize,
    obstacle: usize,
}

const ARM_LINKS: usize = 8;
const ARM_RADII: [f64; ARM_LINKS] = [0.055, 0.055, 0.05, 0.05, 0.045, 0.045, 0.04, 0.045];
const ARM_LENGTHS: [f64; ARM_LINKS] = [0.12, 0.2, 0.2, 0.2, 0.2, 0.1, 0.1, 0.12];

fn build_scene() -> Scene {
    build_scene_with_tube(1.25)
}

/// The fixture with a tube of core half-length `tube_half_length` (m).
fn build_scene_with_tube(tube_half_length: f64) -> Scene {
    let mut geoms = Vec::new();
    let mut nominal = Vec::new();
    let mut arms: [Vec<usize>; 2] = [Vec::new(), Vec::new()];
    for (side, group) in [(0, Group::MainArm), (1, Group::SecondaryArm)] {
        for k in 0..ARM_LINKS {
            arms[side].push(geoms.len());
            let shape = Shape::Capsule {
                half_length: ARM_LENGTHS[k] / 2.0,
                radius: ARM_RADII[k],
            };
            geoms.push(GeomDesc::new(format!("arm{side}/link{k}"), group, shape));
            nominal.push(Isometry3::identity());
        }
    }
    let mut avatar = |name: &str, shape: Shape, pose: Isometry3<f64>| {
        geoms.push(GeomDesc::new(
            format!("avatar/{name}"),
            Group::Avatar,
            shape,
        ));
        nominal.push(pose);
        geoms.len() - 1
    };
    let cap = |half_length: f64, radius: f64| Shape::Capsule {
        half_length,
        radius,
    };
    let v = Vector3::new;
    avatar(
        "head",
        Shape::Sphere { radius: 0.09 },
        Isometry3::translation(0.0, 0.0, 1.62),
    );
    avatar(
        "torso",
        cap(0.07, 0.07),
        pose_along(v(0.0, 0.0, 1.38), Vector3::y()),
    );
    avatar(
        "waist_upper",
        cap(0.06, 0.06),
        pose_along(v(-0.01, 0.0, 1.26), Vector3::y()),
    );
    avatar(
        "waist_lower",
        cap(0.06, 0.055),
        pose_along(v(0.0, 0.0, 1.14), Vector3::y()),
    );
    avatar(
        "butt",
        cap(0.07, 0.09),
        pose_along(v(-0.02, 0.0, 1.0), Vector3::y()),
    );
    for (s, y) in [("r", -1.0), ("l", 1.0)] {
        avatar(
            &format!("thigh_{s}"),
            cap(0.17, 0.06),
            pose_along(v(0.0, 0.09 * y, 0.75), Vector3::z()),
        );
        avatar(
            &format!("shin_{s}"),
            cap(0.15, 0.049),
            pose_along(v(0.0, 0.09 * y, 0.3), Vector3::z()),
        );
        avatar(
            &format!("upper_arm_{s}"),
            cap(0.139, 0.04),
            pose_along(v(0.08, 0.28 * y, 1.3), v(1.0, y, -1.0)),
        );
        avatar(
            &format!("lower_arm_{s}"),
            cap(0.139, 0.031),
            pose_along(v(0.25, 0.4 * y, 1.15), v(1.0, y, 1.0)),
        );
        avatar(
            &format!("hand_{s}"),
            Shape::Sphere { radius: 0.04 },
            Isometry3::translation(0.33, 0.5 * y, 1.25),
        );
    }
    let bag_back = avatar(
        "bag_back",
        Shape::Cuboid {
            half_extents: v(0.01, 0.15, 0.1),
        },
        Isometry3::translation(-0.12, 0.0, 1.28),
    );
    let mut bag_wings = Vec::new();
    for (s, y, angle) in [("r", -1.0, 0.785), ("l", 1.0, -0.785)] {
        bag_wings.push(avatar(
            &format!("bag_{s}"),
            Shape::Cuboid {
                half_extents: v(0.08, 0.09, 0.01),
            },
            Isometry3::new(v(-0.19, 0.06 * y, 1.26), v(angle, 0.0, 0.0)),
        ));
    }
    let tube = geoms.len();
    geoms.push(GeomDesc::new(
        "tube",
        Group::Tube,
        cap(tube_half_length, 0.02),
    ));
    nominal.push(pose_along(v(0.0, -0.3, 1.2), Vector3::x()));
    geoms.push(GeomDesc::new("floor", Group::Floor, Shape::HalfSpace));
    nominal.push(Isometry3::identity());
    let obstacle = geoms.len();
    geoms.push(GeomDesc::new(
        "keep_out",
        Group::Obstacle,
        Shape::Cuboid {
            half_extents: v(0.25, 0.22, 0.2),
        },
    ));
    nominal.push(Isometry3::translation(0.4, 0.0, 0.3));
    // Each arm's base link is bolted to the backpack.
    let mut excluded = Vec::new();
    for arm in &arms {
        for &bag in [bag_back].iter().chain(&bag_wings) {
            excluded.push((arm[0], bag));
        }
    }
    let model = CollisionModel::new(geoms, &excluded).unwrap();
    Scene {
        model,
        arms,
        nominal,
        tube,
        obstacle,
    }
}

/// A random configuration: each arm a random-walk chain of capsules from its base, the avatar
/// jittered by up to 3 cm, the tube near the right hand.
fn randomise(scene: &Scene, data: &mut CollisionData, rng: &mut ChaCha8Rng) {
    let model = &scene.model;
    let jitter = Vector3::new(
        rng.random_range(-0.03..0.03),
        rng.random_range(-0.03..0.03),
        rng.random_range(-0.03..0.03),
    );
    for (g, pose) in scene.nominal.iter().enumerate() {
        if model.geoms()[g].group == Group::Avatar {
            data.set_world_from_frame(
                model,
                g,
                &(Isometry3::from(Translation3::from(jitter)) * pose),
            )
            .unwrap();
        }
    }
    for (side, arm) in scene.arms.iter().enumerate() {
        let y = if side == 0 { -0.06 } else { 0.06 };
        let mut at = Vector3::new(-0.29, y, 1.092);
        let mut dir = Vector3::new(0.0, 2.0 * y, 0.5).normalize();
        for (k, &g) in arm.iter().enumerate() {
            dir = (dir + rand_unit(rng) * 0.9).normalize();
            let centre = at + dir * (ARM_LENGTHS[k] / 2.0);
            data.set_world_from_frame(model, g, &pose_along(centre, dir))
                .unwrap();
            at += dir * ARM_LENGTHS[k];
        }
    }
    let tube_centre = Vector3::new(
        rng.random_range(-0.8..0.6),
        rng.random_range(-0.5..0.1),
        rng.random_range(0.02..1.7),
    );
    let tube_dir = (Vector3::x() + rand_unit(rng) * 0.2).normalize();
    data.set_world_from_frame(model, scene.tube, &pose_along(tube_centre, tube_dir))
        .unwrap();
    data.set_world_from_frame(model, scene.obstacle, &scene.nominal[scene.obstacle])
        .unwrap();
    let floor = model.geom_index("floor").unwrap();
    data.set_world_from_frame(model, floor, &Isometry3::identity())
        .unwrap();
}

/// Brute force from first principles: every candidate pair through `signed_distance` at the data's
/// poses, no model shortcuts.
fn brute_force(
    scene: &Scene,
    data: &CollisionData,
    filter: &PairFilter,
) -> Option<(f64, usize, usize)> {
    let model = &scene.model;
    let mut best: Option<(f64, usize, usize)> = None;
    for (p, pair) in model.pairs().iter().enumerate() {
        if !data.pair_active(p) || !filter.selects(pair) {
            continue;
        }
        let (a, b) = (pair.geom_a, pair.geom_b);
        let (d, _, _) = signed_distance(
            &model.geoms()[a].shape,
            data.world_from_geom(a),
            &model.geoms()[b].shape,
            data.world_from_geom(b),
        );
        if best.is_none_or(|(bd, _, _)| d < bd) {
            best = Some((d, a, b));
        }
    }
    best
}

const FILTERS: [PairFilter; 5] = [
    PairFilter::ALL,
    PairFilter::ROBOT_HUMAN,
    PairFilter::ROBOT_ALL,
    PairFilter {
        a: GroupMask::MAIN_ARM,
        b: GroupMask::SECONDARY_ARM,
    },
    PairFilter {
        a: GroupMask::TUBE,
        b: GroupMask::AVATAR,
    },
];

#[test]
fn scene_pairs_follow_the_group_rules() {
    let scene = build_scene();
    let model = &scene.model;
    let count = |g: Group| model.geoms().iter().filter(|d| d.group == g).count();
    let (arm, avatar) = (count(Group::MainArm), count(Group::Avatar));
    assert_eq!((arm, count(Group::SecondaryArm), avatar), (8, 8, 18));
    // arm–arm, 2 × arm–avatar (minus 2 × 3 bolted base–backpack pairs), arm–tube, arm–floor,
    // arm–obstacle, tube–avatar.
    let expected = arm * arm + 2 * (arm * avatar - 3) + 2 * arm * 3 + avatar;
    assert_eq!(model.pairs().len(), expected);
    for pair in model.pairs() {
        let (ga, gb) = (
            model.geoms()[pair.geom_a].group,
            model.geoms()[pair.geom_b].group,
        );
        assert!(
            DEFAULT_PAIR_RULES.contains(&(ga, gb)),
            "{ga:?}-{gb:?} is not a rule"
        );
        assert_eq!(
            model.pair_index(pair.geom_a, pair.geom_b),
            model.pair_index(pair.geom_b, pair.geom_a)
        );
    }
    let base = scene.arms[0][0];
    let bag = model.geom_index("avatar/bag_back").unwrap();
    assert_eq!(model.pair_index(base, bag), None, "excluded at build time");
    assert!(model.pair_index(scene.arms[0][1], bag).is_some());
    assert_eq!(
        model.pair_index(scene.arms[0][0], scene.arms[0][1]),
        None,
        "no self-collision pairs"
    );
    assert_eq!(
        model.pair_index(scene.tube, model.geom_index("floor").unwrap()),
        None
    );
}

#[test]
fn pruned_min_distance_equals_brute_force() {
    let scene = build_scene();
    let model = &scene.model;
    let mut data = CollisionData::new(model);
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let mut penetrating = 0;
    for i in 0..2_000 {
        randomise(&scene, &mut data, &mut rng);
        for filter in &FILTERS {
            let pruned = min_distance(model, &mut data, filter).unwrap();
            let exhaustive = min_distance_exhaustive(model, &data, filter).unwrap();
            let (bd, ba, bb) = brute_force(&scene, &data, filter).unwrap();
            assert_eq!(
                pruned.distance, exhaustive.distance,
                "config {i} {filter:?}"
            );
            assert_eq!(pruned.distance, bd, "config {i} {filter:?}");
            if (pruned.geom_a, pruned.geom_b) != (ba, bb) {
                // Only an exact tie may report another pair.
                let r = pair_distance(model, &data, model.pair_index(ba, bb).unwrap());
                assert_eq!(r.distance, bd, "config {i}: different pair without a tie");
            }
            assert!(filter
                .selects(&model.pairs()[model.pair_index(pruned.geom_a, pruned.geom_b).unwrap()]));
            assert!(
                ((pruned.point_b - pruned.point_a).norm() - pruned.distance.abs()).abs() < 1e-7
            );
            penetrating += (pruned.distance < 0.0) as usize;
        }
    }
    assert!(
        penetrating > 100,
        "the fixture should exercise penetrations too ({penetrating})"
    );
}

/// Between consecutive steps the geoms move a little and most pairs are settled by their cached
/// distance less the motion since: still exactly the brute-force minimum, and contacts are complete.
#[test]
fn coherent_pruning_on_smooth_motion_equals_brute_force() {
    let scene = build_scene();
    let model = &scene.model;
    let mut data = CollisionData::new(model);
    let mut rng = ChaCha8Rng::seed_from_u64(4242);
    for episode in 0..40 {
        randomise(&scene, &mut data, &mut rng);
        // Per-geom constant velocity: up to 3 mm and 0.02 rad per step.
        let motion: Vec<Isometry3<f64>> = (0..model.n_geoms())
            .map(|g| {
                if model.geoms()[g].shape == Shape::HalfSpace {
                    return Isometry3::identity();
                }
                Isometry3::from_parts(
                    Translation3::from(rand_unit(&mut rng) * rng.random_range(0.0..0.003)),
                    UnitQuaternion::from_scaled_axis(
                        rand_unit(&mut rng) * rng.random_range(0.0..0.02),
                    ),
                )
            })
            .collect();
        for step in 0..100 {
            for (g, m) in motion.iter().enumerate() {
                let pose = *data.world_from_geom(g);
                let moved = Isometry3::from_parts(
                    Translation3::from(pose.translation.vector + m.translation.vector),
                    m.rotation * pose.rotation,
                );
                data.set_world_from_geom(model, g, &moved).unwrap();
            }
            for filter in &FILTERS[..2] {
                let pruned = min_distance(model, &mut data, filter).unwrap();
                let (bd, _, _) = brute_force(&scene, &data, filter).unwrap();
                assert_eq!(
                    pruned.distance, bd,
                    "episode {episode} step {step} {filter:?}"
                );
            }
            let expected = (0..model.pairs().len())
                .filter(|&p| pair_distance(model, &data, p).distance < 0.0)
                .count();
            assert_eq!(contacts(model, &mut data, &PairFilter::ALL).len(), expected);
        }
    }
}

#[test]
fn any_within_agrees_with_min_distance() {
    let scene = build_scene();
    let model = &scene.model;
    let mut data = CollisionData::new(model);
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let (mut hits, mut misses) = (0, 0);
    for i in 0..2_000 {
        randomise(&scene, &mut data, &mut rng);
        for filter in &FILTERS {
            let min = min_distance_exhaustive(model, &data, filter)
                .unwrap()
                .distance;
            for margin in [-0.02, 0.0, 0.02, 0.1] {
                let hit = any_within(model, &mut data, margin, filter);
                assert_eq!(
                    hit.is_some(),
                    min < margin,
                    "config {i} {filter:?} margin {margin}: min {min}"
                );
                if let Some((a, b)) = hit {
                    let p = model.pair_index(a, b).unwrap();
                    assert!(data.pair_active(p) && filter.selects(&model.pairs()[p]));
                    assert!(pair_distance(model, &data, p).distance < margin);
                    hits += 1;
                } else {
                    misses += 1;
                }
            }
        }
    }
    assert!(
        hits > 1_000 && misses > 1_000,
        "{hits} hits, {misses} misses"
    );
}

#[test]
fn contacts_lists_exactly_the_penetrating_pairs() {
    let scene = build_scene();
    let model = &scene.model;
    let mut data = CollisionData::new(model);
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let mut total = 0;
    for _ in 0..500 {
        randomise(&scene, &mut data, &mut rng);
        let expected: Vec<(usize, usize)> = model
            .pairs()
            .iter()
            .enumerate()
            .filter(|(p, _)| pair_distance(model, &data, *p).distance < 0.0)
            .map(|(_, pair)| (pair.geom_a, pair.geom_b))
            .collect();
        let found: Vec<(usize, usize)> = contacts(model, &mut data, &PairFilter::ALL)
            .iter()
            .map(|c| {
                assert!(c.distance < 0.0);
                (c.geom_a, c.geom_b)
            })
            .collect();
        assert_eq!(found, expected);
        total += found.len();
    }
    assert!(total > 100);
}

#[test]
fn masks_and_filters_are_respected() {
    let scene = build_scene();
    let model = &scene.model;
    let mut data = CollisionData::new(model);
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let gripper = scene.arms[0][ARM_LINKS - 1];
    // The holding gripper ignores the tube.
    assert_eq!(
        data.set_geom_group_enabled(model, gripper, Group::Tube, false)
            .unwrap(),
        1
    );
    // A whole geom switched off (the keep-out box is not used this episode).
    data.set_geom_enabled(model, scene.obstacle, false).unwrap();
    // One pair switched off.
    let (elbow, head) = (scene.arms[1][3], model.geom_index("avatar/head").unwrap());
    data.set_pair_enabled(model, elbow, head, false).unwrap();
    assert!(data
        .set_pair_enabled(model, scene.arms[0][0], scene.arms[0][1], false)
        .is_err());
    for _ in 0..1_000 {
        randomise(&scene, &mut data, &mut rng);
        // Put the gripper right on the tube and the elbow inside the head: still ignored.
        let tube_pose = *data.world_from_geom(scene.tube);
        data.set_world_from_frame(model, gripper, &tube_pose)
            .unwrap();
        let head_pose = *data.world_from_geom(head);
        data.set_world_from_frame(model, elbow, &head_pose).unwrap();
        for filter in &FILTERS {
            let r = min_distance(model, &mut data, filter).unwrap();
            let p = model.pair_index(r.geom_a, r.geom_b).unwrap();
            assert!(data.pair_active(p) && filter.selects(&model.pairs()[p]));
            assert_eq!(
                Some(r.distance),
                brute_force(&scene, &data, filter).map(|b| b.0)
            );
            assert_ne!((r.geom_a, r.geom_b), (gripper, scene.tube));
            assert_ne!((r.geom_a, r.geom_b), (elbow, head));
            assert!(r.geom_a != scene.obstacle && r.geom_b != scene.obstacle);
        }
        let r = min_distance(model, &mut data, &PairFilter::ROBOT_HUMAN).unwrap();
        assert!(
            model.geoms()[r.geom_a].group != Group::Avatar
                && model.geoms()[r.geom_b].group == Group::Avatar
        );
        for c in contacts(model, &mut data, &PairFilter::ALL) {
            assert_ne!((c.geom_a, c.geom_b), (gripper, scene.tube));
            assert_ne!((c.geom_a, c.geom_b), (elbow, head));
        }
        if let Some((a, b)) = any_within(
            model,
            &mut data,
            0.5,
            &PairFilter::between(Group::MainArm, Group::Tube),
        ) {
            assert_ne!((a, b), (gripper, scene.tube));
        }
    }
    // Nothing selected: no pair.
    let none = PairFilter::between(Group::Floor, Group::Avatar);
    assert!(min_distance(model, &mut data, &none).is_none());
    assert!(any_within(model, &mut data, 1e9, &none).is_none());
    // Re-enabled: the gripper is back on the tube.
    data.enable_all(model);
    let r = min_distance(
        model,
        &mut data,
        &PairFilter::between(Group::MainArm, Group::Tube),
    )
    .unwrap();
    assert_eq!((r.geom_a, r.geom_b), (gripper, scene.tube));
    assert!(r.distance < 0.0);
}

#[test]
fn queries_allocate_nothing() {
    let scene = build_scene();
    let model = &scene.model;
    let mut data = CollisionData::new(model);
    let mut rng = ChaCha8Rng::seed_from_u64(77);
    let mut configs = Vec::new();
    for _ in 0..200 {
        randomise(&scene, &mut data, &mut rng);
        configs.push(
            (0..model.n_geoms())
                .map(|g| *data.world_from_geom(g))
                .collect::<Vec<_>>(),
        );
    }
    let before = allocations();
    let mut sink = 0.0;
    for poses in &configs {
        for (g, pose) in poses.iter().enumerate() {
            data.set_world_from_geom(model, g, pose).unwrap();
        }
        data.set_geom_group_enabled(model, scene.arms[0][7], Group::Tube, false)
            .unwrap();
        for filter in &FILTERS {
            sink += min_distance(model, &mut data, filter).unwrap().distance;
            sink += any_within(model, &mut data, 0.02, filter).map_or(0.0, |(a, _)| a as f64);
            sink += contacts(model, &mut data, filter).len() as f64;
        }
    }
    assert_eq!(allocations() - before, 0, "queries allocated");
    assert!(sink.is_finite());
}

#[test]
fn bad_models_are_rejected() {
    let g = |name: &str, shape| GeomDesc::new(name, Group::Avatar, shape);
    let err = CollisionModel::new(vec![g("a", Shape::Sphere { radius: -1.0 })], &[]).unwrap_err();
    assert!(
        matches!(err, Error::InvalidModel { ref field, .. } if field == "geoms[0].shape.radius"),
        "{err}"
    );
    let err = CollisionModel::new(
        vec![g(
            "a",
            Shape::Capsule {
                half_length: f64::NAN,
                radius: 0.1,
            },
        )],
        &[],
    )
    .unwrap_err();
    assert!(matches!(err, Error::InvalidModel { .. }));
    let err = CollisionModel::new(
        vec![g("a", Shape::HalfSpace), g("a", Shape::HalfSpace)],
        &[],
    )
    .unwrap_err();
    assert!(matches!(err, Error::InvalidModel { ref field, .. } if field == "geoms[1].name"));
    let err = CollisionModel::new(vec![g("a", Shape::HalfSpace)], &[(0, 5)]).unwrap_err();
    assert!(matches!(err, Error::InvalidOption { .. }));
    let model = CollisionModel::new(vec![g("a", Shape::HalfSpace)], &[]).unwrap();
    let mut data = CollisionData::new(&model);
    assert!(data
        .set_world_from_frame(&model, 1, &Isometry3::identity())
        .is_err());
    assert!(data.set_geom_enabled(&model, 3, false).is_err());
}

/// A geom offset in its frame lands where the composition says.
#[test]
fn frame_offsets_compose() {
    let offset = Isometry3::new(
        Vector3::new(0.0, 0.0, 0.1),
        Vector3::new(0.0, std::f64::consts::FRAC_PI_2, 0.0),
    );
    let model = CollisionModel::new(
        vec![
            GeomDesc::new(
                "link",
                Group::MainArm,
                Shape::Capsule {
                    half_length: 0.2,
                    radius: 0.05,
                },
            )
            .with_offset(offset),
            GeomDesc::new("floor", Group::Floor, Shape::HalfSpace),
        ],
        &[],
    )
    .unwrap();
    let mut data = CollisionData::new(&model);
    let world_from_frame = Isometry3::translation(1.0, 2.0, 0.5);
    data.set_world_from_frame(&model, 0, &world_from_frame)
        .unwrap();
    assert!(
        (data.world_from_geom(0).translation.vector - Vector3::new(1.0, 2.0, 0.6)).norm() < 1e-12
    );
    // The capsule now lies horizontally (its z turned to x) at height 0.6: 0.55 above the floor.
    let r = min_distance(&model, &mut data, &PairFilter::ALL).unwrap();
    assert!((r.distance - 0.55).abs() < 1e-12, "{}", r.distance);
    assert!((r.point_b.z).abs() < 1e-12 && (r.point_a.z - 0.55).abs() < 1e-12);
}

/// A model of a tube (capsule along x) among spheres placed about its ends, the tube `half_length`.
fn tube_among_spheres(half_length: f64, spheres: &[(Vector3<f64>, f64)]) -> CollisionModel {
    let mut geoms = vec![GeomDesc::new(
        "tube",
        Group::Tube,
        Shape::Capsule {
            half_length,
            radius: 0.02,
        },
    )];
    for (k, &(_, radius)) in spheres.iter().enumerate() {
        geoms.push(GeomDesc::new(
            format!("sphere_{k}"),
            Group::Avatar,
            Shape::Sphere { radius },
        ));
    }
    CollisionModel::with_rules(geoms, &[(Group::Tube, Group::Avatar)], &[]).unwrap()
}

/// A geom's shape replaced on a model in use (a tube of another length): queries on the data that
/// cached distances before the change equal brute force and a model built with the new shape from
/// the start, although those cached distances would prune the pairs that a longer tube now reaches.
#[test]
fn a_replaced_shape_is_queried_like_a_model_built_with_it() {
    let mut rng = ChaCha8Rng::seed_from_u64(77);
    let mut winner_changed = 0;
    for round in 0..300 {
        let half_length = rng.random_range(0.8..1.2);
        // Spheres about both ends, some beyond them.
        let spheres: Vec<(Vector3<f64>, f64)> = (0..8)
            .map(|k| {
                let end = if k % 2 == 0 { 1.0 } else { -1.0 };
                let at = Vector3::new(
                    end * rng.random_range(0.6..1.6),
                    rng.random_range(-0.3..0.3),
                    rng.random_range(-0.3..0.3),
                );
                (at, rng.random_range(0.02..0.1))
            })
            .collect();
        let mut model = tube_among_spheres(half_length, &spheres);
        let mut data = CollisionData::new(&model);
        let tilt = UnitQuaternion::from_scaled_axis(rand_unit(&mut rng) * 0.2);
        let tube_pose = pose_along(rand_unit(&mut rng) * 0.05, tilt * Vector3::x());
        data.set_world_from_frame(&model, 0, &tube_pose).unwrap();
        for (k, (at, _)) in spheres.iter().enumerate() {
            data.set_world_from_frame(&model, k + 1, &Isometry3::from(Translation3::from(*at)))
                .unwrap();
        }
        let filter = PairFilter::ALL;
        let before = min_distance(&model, &mut data, &filter).unwrap();
        let new_half_length = half_length * rng.random_range(0.7..1.4);
        let shape = Shape::Capsule {
            half_length: new_half_length,
            radius: 0.02,
        };
        model.set_shape(0, shape).unwrap();
        data.shape_changed(&model, 0).unwrap();
        let twin = tube_among_spheres(new_half_length, &spheres);
        assert_eq!(twin.geoms(), model.geoms());
        assert_eq!(
            (0..twin.n_geoms())
                .map(|g| twin.geom_bound_radius(g))
                .collect::<Vec<_>>(),
            (0..model.n_geoms())
                .map(|g| model.geom_bound_radius(g))
                .collect::<Vec<_>>()
        );
        let mut twin_data = CollisionData::new(&twin);
        for g in 0..twin.n_geoms() {
            twin_data
                .set_world_from_geom(&twin, g, data.world_from_geom(g))
                .unwrap();
        }
        let after = min_distance(&model, &mut data, &filter).unwrap();
        let fresh = min_distance(&twin, &mut twin_data, &filter).unwrap();
        let exhaustive = min_distance_exhaustive(&model, &data, &filter).unwrap();
        assert_eq!(after.distance, fresh.distance, "round {round}");
        assert_eq!(after.distance, exhaustive.distance, "round {round}");
        let within = |d: &mut CollisionData, m: &CollisionModel| {
            any_within(m, d, fresh.distance + 0.01, &filter).is_some()
        };
        assert!(within(&mut data, &model), "round {round}");
        winner_changed += ((before.geom_a, before.geom_b) != (after.geom_a, after.geom_b)) as usize;
    }
    assert!(
        winner_changed > 30,
        "the new lengths should hand the minimum to other pairs ({winner_changed})"
    );
}

#[test]
fn a_shape_change_that_would_change_the_pairs_is_refused() {
    let mut scene = build_scene();
    let floor = scene.model.geom_index("floor").unwrap();
    let before = scene.model.geoms().to_vec();
    let ball = Shape::Sphere { radius: 0.1 };
    let err = scene.model.set_shape(floor, ball).unwrap_err();
    assert!(err.to_string().contains("half-space"), "{err}");
    let err = scene
        .model
        .set_shape(scene.tube, Shape::HalfSpace)
        .unwrap_err();
    assert!(err.to_string().contains("bounded"), "{err}");
    let bad = Shape::Capsule {
        half_length: -1.0,
        radius: 0.02,
    };
    assert!(scene.model.set_shape(scene.tube, bad).is_err());
    let n = scene.model.n_geoms();
    let err = scene.model.set_shape(n, ball).unwrap_err();
    assert!(err.to_string().contains(&format!("0..{n}")), "{err}");
    assert_eq!(
        scene.model.geoms(),
        &before[..],
        "a refused change changes nothing"
    );
}
