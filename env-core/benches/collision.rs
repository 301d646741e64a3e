//! Collision queries on an SRL-like fixture: two arms of 8 capsules on a backpack, an 18-geom avatar
//! (capsules, spheres, three boxes), the 2.5 m tube, the floor and a keep-out box.
//!
//! `cargo bench -p srl-env-core --bench collision`. Cases:
//! - `set_poses`: writing the 47 geom poses (the per-step update);
//! - `min_distance/{all,robot_human}` on one configuration (warm start valid, like consecutive physics
//!   steps) and cycling through 64 random configurations (warm start useless: the worst case);
//! - `min_distance_exhaustive/all`: the same without pruning, for comparison;
//! - `min_distance/{all,robot_human}/trajectory`: along a smooth trajectory (≈ 1 mm per step), where
//!   the per-pair distance cache settles most pairs — the physics-step case;
//! - `step`: pose update + robot–human distance + contact list, per physics step;
//! - `any_within_0.02/{free,colliding}`: the planner's check on collision-free configurations (a full
//!   scan) and on colliding ones (early exit);
//! - `contacts/all/static`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use env_core::collision::*;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const ARM_LINKS: usize = 8;
const ARM_RADII: [f64; ARM_LINKS] = [0.055, 0.055, 0.05, 0.05, 0.045, 0.045, 0.04, 0.045];
const ARM_LENGTHS: [f64; ARM_LINKS] = [0.12, 0.2, 0.2, 0.2, 0.2, 0.1, 0.1, 0.12];

fn pose_along(centre: Vector3<f64>, dir: Vector3<f64>) -> Isometry3<f64> {
    let rot = UnitQuaternion::rotation_between(&Vector3::z(), &dir).unwrap_or_else(|| {
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    });
    Isometry3::from_parts(Translation3::from(centre), rot)
}

fn rand_unit(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    loop {
        let v = Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        if (1e-3..=1.0).contains(&v.norm()) {
            return v.normalize();
        }
    }
}

/// The model and the nominal pose of every geom (arms filled in by `configuration`).
fn fixture() -> (CollisionModel, Vec<Isometry3<f64>>) {
    let mut geoms = Vec::new();
    let mut poses = Vec::new();
    for (side, group) in [(0, Group::MainArm), (1, Group::SecondaryArm)] {
        for k in 0..ARM_LINKS {
            let shape = Shape::Capsule {
                half_length: ARM_LENGTHS[k] / 2.0,
                radius: ARM_RADII[k],
            };
            geoms.push(GeomDesc::new(format!("arm{side}/link{k}"), group, shape));
            poses.push(Isometry3::identity());
        }
    }
    let mut add = |name: String, group: Group, shape: Shape, pose: Isometry3<f64>| {
        geoms.push(GeomDesc::new(name, group, shape));
        poses.push(pose);
    };
    let cap = |half_length: f64, radius: f64| Shape::Capsule {
        half_length,
        radius,
    };
    let v = Vector3::new;
    let av = Group::Avatar;
    add(
        "head".into(),
        av,
        Shape::Sphere { radius: 0.09 },
        Isometry3::translation(0.0, 0.0, 1.62),
    );
    add(
        "torso".into(),
        av,
        cap(0.07, 0.07),
        pose_along(v(0.0, 0.0, 1.38), Vector3::y()),
    );
    add(
        "waist_upper".into(),
        av,
        cap(0.06, 0.06),
        pose_along(v(-0.01, 0.0, 1.26), Vector3::y()),
    );
    add(
        "waist_lower".into(),
        av,
        cap(0.06, 0.055),
        pose_along(v(0.0, 0.0, 1.14), Vector3::y()),
    );
    add(
        "butt".into(),
        av,
        cap(0.07, 0.09),
        pose_along(v(-0.02, 0.0, 1.0), Vector3::y()),
    );
    for (s, y) in [("r", -1.0), ("l", 1.0)] {
        add(
            format!("thigh_{s}"),
            av,
            cap(0.17, 0.06),
            pose_along(v(0.0, 0.09 * y, 0.75), Vector3::z()),
        );
        add(
            format!("shin_{s}"),
            av,
            cap(0.15, 0.049),
            pose_along(v(0.0, 0.09 * y, 0.3), Vector3::z()),
        );
        let upper = pose_along(v(0.08, 0.28 * y, 1.3), v(1.0, y, -1.0));
        add(format!("upper_arm_{s}"), av, cap(0.139, 0.04), upper);
        let lower = pose_along(v(0.25, 0.4 * y, 1.15), v(1.0, y, 1.0));
        add(format!("lower_arm_{s}"), av, cap(0.139, 0.031), lower);
        let hand = Isometry3::translation(0.33, 0.5 * y, 1.25);
        add(
            format!("hand_{s}"),
            av,
            Shape::Sphere { radius: 0.04 },
            hand,
        );
    }
    // The backpack (torso frame at (−0.10, 0, 1.202) standing): a back plate and the two mounting
    // plates the arm bases sit on, tilted ±45° about x.
    let bag_back = Shape::Cuboid {
        half_extents: v(0.01, 0.15, 0.1),
    };
    add(
        "bag_back".into(),
        av,
        bag_back,
        Isometry3::translation(-0.2, 0.0, 1.102),
    );
    for (s, y, angle) in [("r", -1.0, 0.785), ("l", 1.0, -0.785)] {
        let wing = Shape::Cuboid {
            half_extents: v(0.08, 0.09, 0.01),
        };
        add(
            format!("bag_{s}"),
            av,
            wing,
            Isometry3::new(v(-0.27, 0.06 * y, 1.082), v(angle, 0.0, 0.0)),
        );
    }
    // The tube at its start pose, lying beside the worker's right foot.
    let tube = pose_along(v(-0.2, -0.35, 0.021), Vector3::x());
    add("tube".into(), Group::Tube, cap(1.25, 0.02), tube);
    add(
        "floor".into(),
        Group::Floor,
        Shape::HalfSpace,
        Isometry3::identity(),
    );
    let keep_out = Shape::Cuboid {
        half_extents: v(0.25, 0.22, 0.2),
    };
    add(
        "keep_out".into(),
        Group::Obstacle,
        keep_out,
        Isometry3::translation(0.4, 0.0, 0.3),
    );
    let bags: Vec<usize> = ["bag_back", "bag_r", "bag_l"]
        .iter()
        .map(|b| geoms.iter().position(|g| g.name == *b).unwrap())
        .collect();
    // The base links are bolted to the backpack, and to each other through it.
    let mut excluded: Vec<(usize, usize)> = [0, ARM_LINKS]
        .iter()
        .flat_map(|&base| bags.iter().map(move |&b| (base, b)))
        .collect();
    excluded.push((0, ARM_LINKS));
    (CollisionModel::new(geoms, &excluded).unwrap(), poses)
}

/// A random configuration: each arm a random-walk capsule chain from its base on the backpack.
fn configuration(nominal: &[Isometry3<f64>], rng: &mut ChaCha8Rng) -> Vec<Isometry3<f64>> {
    let mut poses = nominal.to_vec();
    for side in 0..2 {
        let y = if side == 0 { -0.06 } else { 0.06 };
        let mut at = Vector3::new(-0.29, y, 1.092);
        // Base link along the mounting direction (backwards, outwards, 45° up), then a random walk
        // biased away from the body, as the arms are worn.
        let away = Vector3::new(-0.5, 16.0 * y, 0.7).normalize();
        let mut dir = Vector3::new(0.0, y / 0.06, 1.0).normalize(); // the mounting plate's normal
        for k in 0..ARM_LINKS {
            if k > 0 {
                dir = (dir + rand_unit(rng) * 0.6 + away * 0.3).normalize();
            }
            poses[side * ARM_LINKS + k] = pose_along(at + dir * (ARM_LENGTHS[k] / 2.0), dir);
            at += dir * ARM_LENGTHS[k];
        }
    }
    poses
}

fn set_all(model: &CollisionModel, data: &mut CollisionData, poses: &[Isometry3<f64>]) {
    for (g, pose) in poses.iter().enumerate() {
        data.set_world_from_frame(model, g, pose).unwrap();
    }
}

fn bench(c: &mut Criterion) {
    let (model, nominal) = fixture();
    let mut data = CollisionData::new(&model);
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let configs: Vec<_> = (0..64).map(|_| configuration(&nominal, &mut rng)).collect();
    // Split into collision-free (2 cm margin) and colliding configurations.
    let (mut free, mut colliding) = (Vec::new(), Vec::new());
    for _ in 0..4_000 {
        let poses = configuration(&nominal, &mut rng);
        set_all(&model, &mut data, &poses);
        let hit = any_within(&model, &mut data, 0.02, &PairFilter::ROBOT_ALL).is_some();
        let bucket = if hit { &mut colliding } else { &mut free };
        if bucket.len() < 64 {
            bucket.push(poses);
        }
    }
    println!(
        "fixture: {} geoms, {} candidate pairs; {} free / {} colliding configurations kept",
        model.n_geoms(),
        model.pairs().len(),
        free.len(),
        colliding.len()
    );
    // The static configuration: the first one where nothing is within 2 cm (a "typical" step).
    let static_config = free.first().unwrap_or(&configs[0]).clone();
    // A smooth trajectory through the free configurations, 200 steps between keyframes (0.4 s at
    // 500 Hz): what consecutive physics steps see.
    let mut trajectory = Vec::new();
    for w in free.windows(2).take(8) {
        for k in 0..200 {
            let t = k as f64 / 200.0;
            trajectory.push(
                w[0].iter()
                    .zip(&w[1])
                    .map(|(a, b)| a.lerp_slerp(b, t))
                    .collect::<Vec<_>>(),
            );
        }
    }

    c.bench_function("set_poses", |b| {
        b.iter(|| set_all(&model, &mut data, black_box(&static_config)))
    });
    set_all(&model, &mut data, &static_config);
    for (name, filter) in [
        ("all", PairFilter::ALL),
        ("robot_human", PairFilter::ROBOT_HUMAN),
    ] {
        c.bench_function(&format!("min_distance/{name}/static"), |b| {
            b.iter(|| min_distance(&model, &mut data, black_box(&filter)))
        });
    }
    c.bench_function("min_distance_exhaustive/all/static", |b| {
        b.iter(|| min_distance_exhaustive(&model, &data, black_box(&PairFilter::ALL)))
    });
    let mut i = 0;
    c.bench_function("min_distance/all/cycling64+set_poses", |b| {
        b.iter(|| {
            i = (i + 1) % configs.len();
            set_all(&model, &mut data, &configs[i]);
            min_distance(&model, &mut data, black_box(&PairFilter::ALL))
        })
    });
    for (name, set) in [("free", &free), ("colliding", &colliding)] {
        if set.is_empty() {
            continue;
        }
        let mut i = 0;
        c.bench_function(&format!("any_within_0.02/{name}64+set_poses"), |b| {
            b.iter(|| {
                i = (i + 1) % set.len();
                set_all(&model, &mut data, &set[i]);
                any_within(&model, &mut data, 0.02, black_box(&PairFilter::ROBOT_ALL))
            })
        });
    }
    if !trajectory.is_empty() {
        for (name, filter) in [
            ("all", PairFilter::ALL),
            ("robot_human", PairFilter::ROBOT_HUMAN),
        ] {
            let mut i = 0;
            c.bench_function(&format!("min_distance/{name}/trajectory+set_poses"), |b| {
                b.iter(|| {
                    i = (i + 1) % trajectory.len();
                    set_all(&model, &mut data, &trajectory[i]);
                    min_distance(&model, &mut data, black_box(&filter))
                })
            });
        }
        let mut i = 0;
        c.bench_function(
            "step/set_poses+min_distance_robot_human+contacts_all",
            |b| {
                b.iter(|| {
                    i = (i + 1) % trajectory.len();
                    set_all(&model, &mut data, &trajectory[i]);
                    let d = min_distance(&model, &mut data, black_box(&PairFilter::ROBOT_HUMAN));
                    (
                        d,
                        contacts(&model, &mut data, black_box(&PairFilter::ALL)).len(),
                    )
                })
            },
        );
    }
    set_all(&model, &mut data, &static_config);
    c.bench_function("any_within_0.02/free/static", |b| {
        b.iter(|| any_within(&model, &mut data, 0.02, black_box(&PairFilter::ROBOT_ALL)))
    });
    c.bench_function("contacts/all/static", |b| {
        b.iter(|| contacts(&model, &mut data, black_box(&PairFilter::ALL)).len())
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(50).measurement_time(std::time::Duration::from_secs(2)).warm_up_time(std::time::Duration::from_millis(500));
    targets = bench
}
criterion_main!(benches);
