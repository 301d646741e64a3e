//! The avatar model: the shipped data file loads into the seed's structure, its geometry reads as in the
//! seed's MJCF, and each kind of bad input gives an error naming the field and what is allowed.

use env_core::scene::avatar::*;
use env_core::Error;
use nalgebra::Point3;
use serde_json::{json, Value};

fn p(x: f64, y: f64, z: f64) -> Point3<f64> {
    Point3::new(x, y, z)
}

fn assert_near(what: &str, got: Point3<f64>, want: Point3<f64>, tol: f64) {
    let d = (got - want).norm();
    assert!(
        d <= tol,
        "{what}: got {got:?}, expected {want:?}, distance {d} > {tol}"
    );
}

fn at(key: &AvatarKeyframe) -> (AvatarModel, AvatarData) {
    let model = AvatarModel::default();
    let data = AvatarData::at_keyframe(&model, key).expect("keyframe in range");
    (model, data)
}

// ---- the shipped file -------------------------------------------------------------------------------------

#[test]
fn shipped_file_loads_validates_and_round_trips() {
    let model = AvatarModel::from_json(AVATAR_JSON).unwrap();
    model.validate().unwrap();
    assert_eq!(model, AvatarModel::default());
    // The schema serialises back to a file that loads to the same model, bit for bit.
    let spec: AvatarSpec = serde_json::from_str(AVATAR_JSON).unwrap();
    let again = AvatarModel::from_json(&serde_json::to_string(&spec).unwrap()).unwrap();
    assert_eq!(format!("{again:?}"), format!("{model:?}"));
    // Names resolved to indices: parents, joint bodies, drives, mounts, torso and hands.
    let body = |n: &str| model.body_index(n).expect(n);
    let joint = |n: &str| model.joint_index(n).expect(n);
    assert_eq!(
        model.bodies[body("shin_left")].parent,
        Some(body("thigh_left"))
    );
    assert_eq!(
        model.joints[joint("elbow_left")].body,
        body("lower_arm_left")
    );
    assert_eq!(
        model.joints[joint("elbow_left")].drive,
        JointDrive::Channel(CH_L_ELBOW)
    );
    assert_eq!(
        model.joints[joint("knee_left")].drive,
        JointDrive::Coupled {
            source: joint("knee_right"),
            coef: [0.0, 1.0, 0.0]
        }
    );
    assert_eq!(model.mount(Side::MAIN).body, body("bag"));
    assert_eq!(model.torso, body("torso"));
    assert_eq!(model.hands, [body("hand_right"), body("hand_left")]);
    let names: Vec<_> = model.channels.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, CHANNEL_NAMES);
}

// ---- model structure ------------------------------------------------------------------------------------

#[test]
fn model_lists_every_seed_geom_with_roles() {
    let model = AvatarModel::default();
    model.validate().unwrap();
    assert_eq!(model.bodies.len(), 16);
    assert_eq!(model.joints.len(), 11);
    assert_eq!(model.geoms.len(), 19);
    for n in [
        "upper_arm_right",
        "lower_arm_right",
        "hand_right",
        "upper_arm_left",
        "lower_arm_left",
        "hand_left",
    ] {
        let g = &model.geoms[model.geom_index(n).expect(n)];
        assert!(!g.seed_contact && g.role == GeomRole::Human, "{n}");
    }
    for n in [
        "torso",
        "waist_upper",
        "head",
        "waist_lower",
        "butt",
        "thigh_right",
        "shin_left",
    ] {
        let g = &model.geoms[model.geom_index(n).expect(n)];
        assert!(g.seed_contact && g.role == GeomRole::Human, "{n}");
    }
    assert_eq!(
        model
            .geoms
            .iter()
            .filter(|g| g.role == GeomRole::Bag)
            .count(),
        3
    );
    let lift = &model.geoms[model.geom_index("lift").unwrap()];
    assert!(lift.role == GeomRole::Support && !lift.visible);
}

#[test]
fn capsules_span_their_seed_fromto() {
    let (model, d) = at(&STAND_HOLDUP);
    for (name, from, to) in [
        ("upper_arm_right", [0.0, 0.0, 0.0], [0.16, -0.16, -0.16]),
        ("lower_arm_left", [0.01, -0.01, 0.01], [0.17, -0.17, 0.17]),
        ("thigh_right", [0.0, 0.0, 0.0], [0.0, 0.01, -0.34]),
    ] {
        let g = model.geom_index(name).unwrap();
        let geom = &model.geoms[g];
        let (a, b) = geom.capsule_segment(&d.world_from_geom[g]).unwrap();
        let body = d.world_from_body[geom.body];
        assert_near(name, a, body * Point3::from(from), 1e-12);
        assert_near(name, b, body * Point3::from(to), 1e-12);
    }
    // The bag plates are rotated like the mounts.
    let plate = d.world_from_geom[model.geom_index("bag_plate_right").unwrap()];
    let mount = d.world_from_mount(Side::Right);
    assert!(plate.rotation.angle_to(&mount.rotation) < 1e-4);
}

#[test]
fn knee_rotates_about_its_anchor() {
    // The knee anchor (0, 0, 0.02) in the shin frame stays fixed relative to the thigh as the knee bends.
    let model = AvatarModel::default();
    let shin = model.body_index("shin_right").unwrap();
    let thigh = model.body_index("thigh_right").unwrap();
    let anchor_in_thigh = |lift: f64| {
        let mut d = AvatarData::new(&model);
        d.set_state(&model, &[lift, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
            .unwrap();
        d.world_from_body[thigh].inverse() * (d.world_from_body[shin] * p(0.0, 0.0, 0.02))
    };
    assert_near(
        "knee anchor",
        anchor_in_thigh(-0.5),
        anchor_in_thigh(0.0),
        1e-12,
    );
    assert_near(
        "knee anchor",
        anchor_in_thigh(0.0),
        p(0.0, 0.01, -0.38),
        1e-12,
    );
}

// ---- bad input ----------------------------------------------------------------------------------------------

/// The shipped file with `edit` applied, loaded.
fn load_edited(edit: impl FnOnce(&mut Value)) -> Result<AvatarModel, Error> {
    let mut file: Value = serde_json::from_str(AVATAR_JSON).unwrap();
    edit(&mut file);
    AvatarModel::from_json(&file.to_string())
}

/// The shipped file with the value at JSON pointer `at` replaced by `value`, loaded.
fn load_with(at: &str, value: Value) -> Result<AvatarModel, Error> {
    load_edited(|file| *file.pointer_mut(at).unwrap_or_else(|| panic!("no {at}")) = value)
}

/// `result` is an `InvalidModel` error at `field` whose reason contains every one of `words`.
#[track_caller]
fn assert_invalid(result: Result<AvatarModel, Error>, field: &str, words: &[&str]) {
    match result {
        Err(Error::InvalidModel { field: f, reason }) => {
            assert_eq!(f, field, "reason: {reason}");
            for w in words {
                assert!(
                    reason.contains(w),
                    "`{w}` not in the reason for {field}: {reason}"
                );
            }
        }
        other => panic!("expected an invalid-model error at {field}, got {other:?}"),
    }
}

#[test]
fn the_unedited_file_loads_through_the_test_harness() {
    assert_eq!(load_edited(|_| {}).unwrap(), AvatarModel::default());
}

#[test]
fn unknown_names_are_listed_with_the_known_ones() {
    assert_invalid(
        load_with("/bodies/2/parent", json!("torsoo")),
        "bodies[\"head\"].parent",
        &["unknown body `torsoo`", "bodylift, torso, head"],
    );
    assert_invalid(
        load_with("/joints/7/body", json!("forearm")),
        "joints[\"elbow_right\"].body",
        &["unknown body `forearm`"],
    );
    assert_invalid(
        load_with("/geoms/3/body", json!("skull")),
        "geoms[\"head\"].body",
        &["unknown body `skull`"],
    );
    assert_invalid(
        load_with("/mounts/left/body", json!("backpack")),
        "mounts[\"base_link2\"].body",
        &["unknown body `backpack`"],
    );
    assert_invalid(
        load_with("/torso", json!("chest")),
        "torso",
        &["unknown body `chest`"],
    );
    assert_invalid(
        load_with("/hands/right", json!("palm")),
        "hands.right",
        &["unknown body `palm`"],
    );
    assert_invalid(
        load_with("/channels/6/joint", json!("elbow_lft")),
        "channels[\"elbow_left\"].joint",
        &["unknown joint `elbow_lft`", "body_lift, hip_y_right"],
    );
    assert_invalid(
        load_with("/couplings/1/source", json!("hip")),
        "couplings[\"knee_right\"].source",
        &["unknown joint `hip`"],
    );
}

#[test]
fn duplicate_names_are_rejected() {
    assert_invalid(
        load_with("/bodies/15/name", json!("head")),
        "bodies[15].name",
        &["duplicate body name `head`"],
    );
    assert_invalid(
        load_with("/joints/3/name", json!("hip_y_right")),
        "joints[3].name",
        &["duplicate joint name `hip_y_right`"],
    );
    assert_invalid(
        load_with("/geoms/18/name", json!("bag_plate_right")),
        "geoms[18].name",
        &["duplicate geom name `bag_plate_right`"],
    );
    assert_invalid(
        load_with("/mounts/left/name", json!("base_link")),
        "mounts[1].name",
        &["duplicate mount name `base_link`"],
    );
}

#[test]
fn quaternions_must_be_unit_and_axes_non_zero() {
    assert_invalid(
        load_with("/bodies/1/quat", json!([0.0, 0.0, 0.0, 0.0])),
        "bodies[\"torso\"].quat",
        &["unit quaternion", "norm 0"],
    );
    assert_invalid(
        load_with("/geoms/16/shape/box/quat", json!([1.0, 0.0, 0.0, 0.1])),
        "geoms[\"bag_back\"].quat",
        &["unit quaternion", "within 0.0001"],
    );
    assert_invalid(
        load_with("/mounts/right/quat", json!([0.92, 0.38, 0.0, 0.0])),
        "mounts[\"base_link\"].quat",
        &["unit quaternion"],
    );
    assert_invalid(
        load_with("/joints/10/axis", json!([0.0, 0.0, 0.0])),
        "joints[\"elbow_left\"].axis",
        &["non-zero direction"],
    );
    assert_invalid(
        load_with("/geoms/12/shape/sphere/zaxis", json!([0.0, 0.0, 0.0])),
        "geoms[\"hand_right\"].shape.sphere.zaxis",
        &["non-zero direction"],
    );
}

#[test]
fn sizes_must_be_positive_and_capsules_long() {
    assert_invalid(
        load_with("/geoms/1/shape/capsule/radius", json!(-0.07)),
        "geoms[\"torso\"].radius",
        &["> 0", "got -0.07"],
    );
    assert_invalid(
        load_with("/geoms/3/shape/sphere/radius", json!(0.0)),
        "geoms[\"head\"].radius",
        &["> 0", "got 0"],
    );
    assert_invalid(
        load_with("/geoms/17/shape/box/half_extents/1", json!(-0.09)),
        "geoms[\"bag_plate_right\"].half_extents[1]",
        &["> 0"],
    );
    assert_invalid(
        load_with(
            "/geoms/7/shape/capsule/fromto",
            json!([0.0, 0.0, -0.3, 0.0, 0.0, -0.3]),
        ),
        "geoms[\"shin_right\"].shape.capsule.fromto",
        &["the two ends coincide"],
    );
}

#[test]
fn every_joint_follows_exactly_one_channel_or_coupling() {
    assert_invalid(
        load_edited(|f| {
            f["couplings"].as_array_mut().unwrap().pop();
        }),
        "joints[\"knee_left\"]",
        &["no channel or coupling drives this joint"],
    );
    assert_invalid(
        load_with("/couplings/0/joint", json!("body_lift")),
        "couplings[\"body_lift\"].joint",
        &["joint `body_lift` is already driven by channels[\"lift\"].joint"],
    );
    assert_invalid(
        load_with("/couplings/0/source", json!("knee_left")),
        "joints[\"hip_y_right\"].drive",
        &["source must be an earlier joint"],
    );
}

#[test]
fn channels_come_seven_in_order_with_sound_limits() {
    assert_invalid(
        load_edited(|f| {
            f["channels"].as_array_mut().unwrap().pop();
        }),
        "channels",
        &["expected 7 channels", "lift, shoulder1_right"],
    );
    assert_invalid(
        load_edited(|f| f["channels"].as_array_mut().unwrap().swap(1, 2)),
        "channels[1].name",
        &["expected `shoulder1_right`", "got `shoulder2_right`"],
    );
    assert_invalid(
        load_with("/channels/0/lower", json!(0.5)),
        "channels[\"lift\"].lower/upper",
        &["lower <= upper", "[0.5, 0]"],
    );
    assert_invalid(
        load_with("/channels/3/omega", json!(0.0)),
        "channels[\"elbow_right\"].omega",
        &["> 0"],
    );
    assert_invalid(
        load_with("/channels/4/max_acceleration", json!(-1.0)),
        "channels[\"shoulder1_left\"].max_acceleration",
        &["> 0", "got -1"],
    );
}

#[test]
fn the_tree_has_one_root_first_and_parents_before_children() {
    assert_invalid(
        load_with("/bodies/1/parent", Value::Null),
        "bodies[\"torso\"].parent",
        &["only the first body may be the root"],
    );
    assert_invalid(
        load_with("/bodies/0/parent", json!("torso")),
        "bodies[\"bodylift\"].parent",
        &["its parent must be null"],
    );
    assert_invalid(
        load_with("/bodies/2/parent", json!("bag")),
        "bodies[\"head\"].parent",
        &["the parent must come before the body", "`bag`"],
    );
    assert_invalid(
        load_with("/joints/1/body", json!("shin_left")),
        "joints[\"knee_right\"].body",
        &["grouped by body in body order"],
    );
}

#[test]
fn the_torso_slides_by_the_lift_and_carries_the_mounts_rigidly() {
    assert_invalid(
        load_with("/torso", json!("bodylift")),
        "torso",
        &["the torso `bodylift` must have exactly one joint, a slide driven by the `lift` channel"],
    );
    assert_invalid(
        load_with("/torso", json!("head")),
        "bodies[\"torso\"].joints",
        &["an ancestor of the torso `head` must have no joints"],
    );
    assert_invalid(
        load_with("/mounts/right/body", json!("bodylift")),
        "mounts[\"base_link\"].body",
        &["must ride on the torso `torso`"],
    );
    assert_invalid(
        load_with("/mounts/left/body", json!("upper_arm_left")),
        "mounts[\"base_link2\"].body",
        &["must be rigid", "`upper_arm_left` has joints"],
    );
}

#[test]
fn malformed_files_name_the_problem() {
    assert_invalid(
        load_edited(|f| {
            let capsule = &mut f["geoms"][1]["shape"]["capsule"];
            let r = capsule["radius"].take();
            capsule.as_object_mut().unwrap().remove("radius");
            capsule["radus"] = r;
        }),
        "<avatar file>",
        &["unknown field `radus`", "radius"],
    );
    assert_invalid(
        load_with("/joints/0/kind", json!("ball")),
        "<avatar file>",
        &["unknown variant `ball`", "hinge", "slide"],
    );
    assert_invalid(
        load_with("/geoms/0/role", json!("robot")),
        "<avatar file>",
        &["unknown variant `robot`", "human", "bag", "support"],
    );
    assert_invalid(
        AvatarModel::from_json("{}"),
        "<avatar file>",
        &["missing field"],
    );
}

#[test]
fn validate_checks_a_model_changed_in_code() {
    let model = AvatarModel::default();
    let mut broken = model.clone();
    broken.bodies[1].pos[0] = f64::NAN;
    assert_invalid(
        broken.validate().map(|_| model.clone()),
        "bodies[\"torso\"].pos",
        &["must be finite"],
    );
    let mut broken = model.clone();
    broken.joints[5].drive = JointDrive::Channel(7);
    assert_invalid(
        broken.validate().map(|_| model.clone()),
        "joints[\"shoulder1_right\"].drive",
        &["channel index 7 out of range 0..7"],
    );
    let mut broken = model.clone();
    broken.hands[0] = 99;
    assert_invalid(
        broken.validate().map(|_| model.clone()),
        "hands[0]",
        &["body index 99 out of range"],
    );
}
