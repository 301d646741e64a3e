//! Turning the simulation state into the renderer's primitives: the worker (skin), the backpack,
//! both arms (grey links, dark grippers with their kinematic fingers), the tube (aluminium) and
//! markers of the current sub-goals.

use nalgebra::{Isometry3, Point3, Vector3};

use crate::render::{Rgb, Scene, Shape};
use crate::scene::avatar::{GeomRole, GeomShape};
use crate::scene::collision_world::{finger_width, FINGER_RADIUS, FINGER_Z};
use crate::scene::grasp::Holder;

use super::perturbation::mismatch::episode_tube;
use super::state::SimState;
use super::world::World;
use super::{sub_goals, EnvConfig};

const SKIN: Rgb = [222, 170, 135];
const BAG: Rgb = [60, 90, 140];
const ARM: [Rgb; 2] = [[205, 210, 215], [185, 195, 210]];
const GRIPPER: Rgb = [50, 50, 55];
const TUBE: Rgb = [190, 195, 200];
const GOAL: Rgb = [230, 60, 50];

fn segment(pose: &Isometry3<f64>, half_length: f64) -> (Point3<f64>, Point3<f64>) {
    (
        pose * Point3::new(0.0, 0.0, -half_length),
        pose * Point3::new(0.0, 0.0, half_length),
    )
}

/// Fills `scene` with the world as it is in `state` (cleared first; allocation-free once warm).
pub fn draw_scene(world: &World, state: &SimState, config: &EnvConfig, scene: &mut Scene) {
    scene.clear();
    // The worker and the backpack.
    for (gi, g) in world.model.avatar.geoms.iter().enumerate() {
        if !g.visible || g.role == GeomRole::Support {
            continue;
        }
        let pose = state.avatar.world_from_geom[gi];
        let color = if g.role == GeomRole::Bag { BAG } else { SKIN };
        let shape = match g.shape {
            GeomShape::Capsule {
                radius,
                half_length,
            } => {
                let (a, b) = segment(&pose, half_length);
                Shape::Capsule { a, b, radius }
            }
            GeomShape::Sphere { radius } => Shape::Sphere {
                center: Point3::from(pose.translation.vector),
                radius,
            },
            GeomShape::Box { half_extents } => Shape::Box {
                pose,
                half_extents: Vector3::from(half_extents),
            },
        };
        scene.add(shape, color);
    }
    // The arms: link capsules from forward kinematics, gripper body and fingers.
    for arm in 0..2 {
        let base = &world.data.world_from_base[arm];
        let data = &world.data.arms[arm];
        let last = world.model.arm.capsules.len() - 1;
        for (k, c) in world.model.arm.capsules.iter().enumerate() {
            let r = &data.base_r_link[c.frame];
            let p = &data.base_p_link[c.frame];
            let a = base * Point3::from(p + r * c.a);
            let b = base * Point3::from(p + r * c.b);
            scene.capsule(a, b, c.radius, if k == last { GRIPPER } else { ARM[arm] });
        }
        let holding = state.grasps.holds(Holder::gripper(arm));
        let width = finger_width(state.gripper[arm], holding, config.tube.radius);
        let tool = base * data.base_from_tool;
        for sign in [1.0, -1.0] {
            let y = sign * 0.5 * width;
            scene.capsule(
                tool * Point3::new(0.0, y, FINGER_Z[0]),
                tool * Point3::new(0.0, y, FINGER_Z[1]),
                FINGER_RADIUS,
                GRIPPER,
            );
        }
    }
    // The tube.
    // As long as the episode's tube is (a length mismatch makes it differ from the nominal one).
    let half = 0.5 * episode_tube(config, state).length;
    scene.cylinder(
        state.tube.axis_point(-half),
        state.tube.axis_point(half),
        config.tube.radius,
        TUBE,
    );
    // Sub-goal markers of the active arm.
    let goals = sub_goals(state);
    for (active, p) in [
        (goals.active[0], goals.main),
        (goals.active[1], goals.secondary),
    ] {
        if active {
            scene.sphere(p, 0.012, GOAL);
        }
    }
}
