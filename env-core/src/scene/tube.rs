//! The tube: a free rigid body (a thin-walled aluminium cylinder) under gravity, grasp forces and
//! floor contact.
//!
//! Floor contact is a penalty spring–damper with viscous friction at the two rim points nearest the
//! floor at each end. A tube that lies on the floor, unheld and nearly still, is put to sleep (its pose
//! frozen exactly), so an untouched tube does not drift; any grasp wakes it.

use nalgebra::{Matrix3, Point3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// Constant description of the tube.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TubeModel {
    /// Length (m).
    pub length: f64,
    /// Outer radius (m).
    pub radius: f64,
    /// Wall thickness (m).
    pub wall: f64,
    /// Mass (kg).
    pub mass: f64,
    /// Floor contact stiffness (N/m) per contact point.
    pub floor_stiffness: f64,
    /// Floor contact damping (N·s/m) per contact point.
    pub floor_damping: f64,
    /// Viscous tangential friction at the floor (N·s/m) per contact point.
    pub floor_friction: f64,
    /// Speed below which an unheld tube resting on the floor falls asleep (m/s and rad/s).
    pub sleep_speed: f64,
    /// Angular damping about the tube's own axis (N·m·s/rad): grasps are point attachments, so this
    /// keeps the free roll about the axis from drifting.
    pub roll_damping: f64,
}

impl Default for TubeModel {
    fn default() -> Self {
        Self {
            length: 2.5,
            radius: 0.02,
            wall: 0.002,
            mass: 1.6,
            floor_stiffness: 2.0e4,
            floor_damping: 150.0,
            floor_friction: 60.0,
            sleep_speed: 0.02,
            roll_damping: 0.05,
        }
    }
}

impl TubeModel {
    /// Principal inertia `(axial, transverse)` about the centre of mass (thick-walled cylinder).
    pub fn principal_inertia(&self) -> (f64, f64) {
        let ro2 = self.radius * self.radius;
        let ri = (self.radius - self.wall).max(0.0);
        let ri2 = ri * ri;
        let axial = 0.5 * self.mass * (ro2 + ri2);
        let transverse = self.mass * (3.0 * (ro2 + ri2) + self.length * self.length) / 12.0;
        (axial, transverse)
    }

    /// Validates the parameters, naming the first bad one.
    pub fn validate(&self) -> Result<(), String> {
        let checks = [
            ("tube.length", self.length),
            ("tube.radius", self.radius),
            ("tube.mass", self.mass),
            ("tube.wall", self.wall),
        ];
        for (name, v) in checks {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{name} must be > 0, got {v}"));
            }
        }
        if self.wall > self.radius {
            return Err("tube.wall must not exceed tube.radius".into());
        }
        Ok(())
    }
}

/// The tube's dynamic state. The body frame has its x axis along the tube, origin at the centre.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TubeState {
    /// Centre position (world, m).
    pub position: Point3<f64>,
    /// Orientation (world from body).
    pub orientation: UnitQuaternion<f64>,
    /// Linear velocity of the centre (world, m/s).
    pub linear_velocity: Vector3<f64>,
    /// Angular velocity (world, rad/s).
    pub angular_velocity: Vector3<f64>,
    /// Whether the tube is asleep on the floor (pose frozen).
    pub asleep: bool,
}

impl TubeState {
    /// A tube at rest with its centre at `position`, axis along world x.
    pub fn at_rest(position: Point3<f64>) -> Self {
        Self {
            position,
            orientation: UnitQuaternion::identity(),
            linear_velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
            asleep: true,
        }
    }

    /// Unit axis of the tube (world).
    pub fn axis(&self) -> Vector3<f64> {
        self.orientation * Vector3::x()
    }

    /// World position of the axis point at arc coordinate `s` (m from the centre along the axis).
    pub fn axis_point(&self, s: f64) -> Point3<f64> {
        self.position + self.axis() * s
    }

    /// World velocity of the body point currently at `p`.
    pub fn point_velocity(&self, p: &Point3<f64>) -> Vector3<f64> {
        self.linear_velocity + self.angular_velocity.cross(&(p - self.position))
    }

    /// Arc coordinate of the axis point closest to `p`, clamped to the tube's extent.
    pub fn closest_arc(&self, model: &TubeModel, p: &Point3<f64>) -> f64 {
        (p - self.position)
            .dot(&self.axis())
            .clamp(-0.5 * model.length, 0.5 * model.length)
    }

    /// Tilt of the axis from horizontal (rad).
    pub fn tilt(&self) -> f64 {
        self.axis().z.abs().min(1.0).asin()
    }
}

/// Accumulated external wrench on the tube for one step (world frame, about the centre).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TubeLoad {
    /// Total force (N).
    pub force: Vector3<f64>,
    /// Total moment about the centre (N·m).
    pub moment: Vector3<f64>,
}

impl TubeLoad {
    /// Adds a force `f` applied at world point `p`.
    pub fn add_at(&mut self, state: &TubeState, f: &Vector3<f64>, p: &Point3<f64>) {
        self.force += f;
        self.moment += (p - state.position).cross(f);
    }
}

/// Adds the floor contact forces to `load` and returns whether the tube touches the floor.
pub fn floor_contact(model: &TubeModel, state: &TubeState, load: &mut TubeLoad) -> bool {
    let axis = state.axis();
    let mut touching = false;
    for end in [-0.5, 0.5] {
        let centre = state.axis_point(end * model.length);
        // Lowest rim point of this end's cross-section: the axis point minus radius along the
        // downward direction projected perpendicular to the axis.
        let down = Vector3::new(0.0, 0.0, -1.0);
        let perp = down - axis * down.dot(&axis);
        let n = perp.norm();
        let rim = if n > 1e-9 {
            centre + perp * (model.radius / n)
        } else {
            centre
        };
        let depth = -rim.z;
        if depth > 0.0 {
            touching = true;
            let v = state.point_velocity(&rim);
            let normal = (model.floor_stiffness * depth - model.floor_damping * v.z).max(0.0);
            let tangential = Vector3::new(
                -model.floor_friction * v.x,
                -model.floor_friction * v.y,
                0.0,
            );
            load.add_at(state, &(Vector3::new(0.0, 0.0, normal) + tangential), &rim);
        }
    }
    touching
}

/// Advances the tube by `dt` under gravity `g` plus `load` (semi-implicit Euler; the orientation is
/// integrated with the exponential map). `held` wakes a sleeping tube; an unheld tube on the floor
/// that has come to rest falls asleep.
pub fn step_tube(
    model: &TubeModel,
    state: &mut TubeState,
    load: &TubeLoad,
    g: &Vector3<f64>,
    held: bool,
    on_floor: bool,
    dt: f64,
) {
    if state.asleep {
        if !held {
            return;
        }
        state.asleep = false;
    }
    let (axial, transverse) = model.principal_inertia();
    let r = state.orientation.to_rotation_matrix();
    let body_inertia = Matrix3::from_diagonal(&Vector3::new(axial, transverse, transverse));
    let inertia = r * body_inertia * r.transpose();
    let axis = state.axis();
    let roll_rate = state.angular_velocity.dot(&axis);
    let moment = load.moment - axis * (model.roll_damping * roll_rate);
    // Euler's equations in the world frame: I ω̇ = τ − ω × I ω.
    let gyro = state
        .angular_velocity
        .cross(&(inertia * state.angular_velocity));
    let alpha = inertia.try_inverse().unwrap_or_else(Matrix3::zeros) * (moment - gyro);
    state.linear_velocity += dt * (load.force / model.mass + g);
    state.angular_velocity += dt * alpha;
    state.position += dt * state.linear_velocity;
    state.orientation =
        UnitQuaternion::from_scaled_axis(state.angular_velocity * dt) * state.orientation;
    if !held
        && on_floor
        && state.linear_velocity.norm() < model.sleep_speed
        && state.angular_velocity.norm() < model.sleep_speed
    {
        state.asleep = true;
        state.linear_velocity = Vector3::zeros();
        state.angular_velocity = Vector3::zeros();
    }
}
