//! Spatial algebra after Featherstone, *Rigid Body Dynamics Algorithms* (2008), ch. 2.
//!
//! Conventions: a motion vector is `(ω, v)` (angular first), a force vector `(n, f)`, both expressed in
//! some frame at that frame's origin. A [`Transform`] `X = (E, r)` maps coordinates from frame A to frame B,
//! where `r` is B's origin in A coordinates and `E` rotates A coordinates into B coordinates
//! (`E = A_R_Bᵀ`). Everything is fixed-size and allocation-free.

use nalgebra::{Matrix3, Vector3};

use super::rotation::skew;

/// A spatial motion vector (twist or spatial acceleration): angular part first.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Motion {
    /// Angular part ω (rad/s) or ω̇.
    pub ang: Vector3<f64>,
    /// Linear part v (m/s) of the frame origin, or its spatial-acceleration counterpart.
    pub lin: Vector3<f64>,
}

/// A spatial force vector (wrench at the frame origin): moment first.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Force {
    /// Moment n about the frame origin (N·m).
    pub ang: Vector3<f64>,
    /// Force f (N).
    pub lin: Vector3<f64>,
}

impl Motion {
    /// Zero motion.
    pub fn zero() -> Self {
        Self::default()
    }
    /// Spatial cross product for motions, `self ×ₘ m`.
    #[inline]
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion {
            ang: self.ang.cross(&m.ang),
            lin: self.ang.cross(&m.lin) + self.lin.cross(&m.ang),
        }
    }
    /// `self ×ₘ (ω_z e_z, 0)`: cross with a pure rotation about the local z axis (revolute joint motion).
    #[inline]
    pub fn cross_joint_z(&self, qd: f64) -> Motion {
        // (ω × e_z qd, v × e_z qd)
        Motion {
            ang: Vector3::new(self.ang.y * qd, -self.ang.x * qd, 0.0),
            lin: Vector3::new(self.lin.y * qd, -self.lin.x * qd, 0.0),
        }
    }
    /// Spatial cross product for forces, `self ×f f` (the dual of `×ₘ`).
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            ang: self.ang.cross(&f.ang) + self.lin.cross(&f.lin),
            lin: self.ang.cross(&f.lin),
        }
    }
    /// Component-wise sum.
    #[inline]
    pub fn add(&self, o: &Motion) -> Motion {
        Motion {
            ang: self.ang + o.ang,
            lin: self.lin + o.lin,
        }
    }
}

impl Force {
    /// Zero force.
    pub fn zero() -> Self {
        Self::default()
    }
    /// Component-wise sum.
    #[inline]
    pub fn add(&self, o: &Force) -> Force {
        Force {
            ang: self.ang + o.ang,
            lin: self.lin + o.lin,
        }
    }
    /// Component-wise difference.
    #[inline]
    pub fn sub(&self, o: &Force) -> Force {
        Force {
            ang: self.ang - o.ang,
            lin: self.lin - o.lin,
        }
    }
    /// Scalar product with a motion, `self · m` (power).
    #[inline]
    pub fn dot(&self, m: &Motion) -> f64 {
        self.ang.dot(&m.ang) + self.lin.dot(&m.lin)
    }
}

/// A Plücker coordinate transform `X = (E, r)` from frame A to frame B (see module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    /// Rotation from A coordinates into B coordinates.
    pub e: Matrix3<f64>,
    /// Origin of B expressed in A.
    pub r: Vector3<f64>,
}

impl Default for Transform {
    fn default() -> Self {
        Self {
            e: Matrix3::identity(),
            r: Vector3::zeros(),
        }
    }
}

impl Transform {
    /// From the pose of B in A: rotation `a_r_b` (columns = B axes in A) and origin `a_p_b`.
    #[inline]
    pub fn from_pose(a_r_b: &Matrix3<f64>, a_p_b: &Vector3<f64>) -> Self {
        Self {
            e: a_r_b.transpose(),
            r: *a_p_b,
        }
    }
    /// Motion A → B: `(E ω, E (v − r × ω))`.
    #[inline]
    pub fn apply_motion(&self, m: &Motion) -> Motion {
        Motion {
            ang: self.e * m.ang,
            lin: self.e * (m.lin - self.r.cross(&m.ang)),
        }
    }
    /// Force A → B: `(E (n − r × f), E f)`.
    #[inline]
    pub fn apply_force(&self, f: &Force) -> Force {
        Force {
            ang: self.e * (f.ang - self.r.cross(&f.lin)),
            lin: self.e * f.lin,
        }
    }
    /// Force B → A (the transpose map `Xᵀ`): `(Eᵀ n + r × Eᵀ f, Eᵀ f)`.
    #[inline]
    pub fn inv_apply_force(&self, f: &Force) -> Force {
        let lin = self.e.tr_mul(&f.lin);
        Force {
            ang: self.e.tr_mul(&f.ang) + self.r.cross(&lin),
            lin,
        }
    }
    /// Motion B → A: `(Eᵀ ω, Eᵀ v + r × Eᵀ ω)`.
    #[inline]
    pub fn inv_apply_motion(&self, m: &Motion) -> Motion {
        let ang = self.e.tr_mul(&m.ang);
        Motion {
            ang,
            lin: self.e.tr_mul(&m.lin) + self.r.cross(&ang),
        }
    }
}

/// Rigid-body spatial inertia about a frame origin, stored as mass, mass·CoM and the rotational
/// inertia about the frame origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertia {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the frame (m).
    pub com: Vector3<f64>,
    /// Rotational inertia about the CoM, frame axes (kg·m²).
    pub inertia_com: Matrix3<f64>,
}

impl Inertia {
    /// The inertia of a body with `mass`, `com` and `inertia_com` (about the CoM).
    pub fn new(mass: f64, com: Vector3<f64>, inertia_com: Matrix3<f64>) -> Self {
        Self {
            mass,
            com,
            inertia_com,
        }
    }
    /// Rotational inertia about the frame origin (parallel-axis theorem).
    pub fn inertia_origin(&self) -> Matrix3<f64> {
        let cx = skew(&self.com);
        self.inertia_com - self.mass * cx * cx
    }
    /// `I · v`: momentum of the body moving with twist `v`.
    #[inline]
    pub fn mul_motion(&self, v: &Motion) -> Force {
        // f = m (v + ω × c); n = I_c ω + c × f
        let lin = self.mass * (v.lin + v.ang.cross(&self.com));
        Force {
            ang: self.inertia_com * v.ang + self.com.cross(&lin),
            lin,
        }
    }
    /// The same body seen from frame A, when `self` is expressed in frame B and `x` maps A → B.
    pub fn transformed_to_parent(&self, x: &Transform) -> Inertia {
        let r_ab = x.e.transpose();
        Inertia {
            mass: self.mass,
            com: r_ab * self.com + x.r,
            inertia_com: r_ab * self.inertia_com * x.e,
        }
    }
    /// Sum of two inertias expressed in the same frame (a rigid merge).
    pub fn merged(&self, other: &Inertia) -> Inertia {
        let mass = self.mass + other.mass;
        let com = (self.mass * self.com + other.mass * other.com) / mass;
        let shift = |i: &Inertia| {
            let d = skew(&(i.com - com));
            i.inertia_com - i.mass * d * d
        };
        Inertia {
            mass,
            com,
            inertia_com: shift(self) + shift(other),
        }
    }
    /// As a general articulated inertia (blocks about the frame origin).
    pub fn to_articulated(&self) -> ArticulatedInertia {
        let cx = skew(&self.com);
        ArticulatedInertia {
            a: self.inertia_origin(),
            b: self.mass * cx,
            c: Matrix3::from_diagonal_element(self.mass),
        }
    }
}

/// A general symmetric 6×6 spatial (articulated-body) inertia in blocks `[[A, B], [Bᵀ, C]]`
/// acting on motions `(ω, v)`: `n = A ω + B v`, `f = Bᵀ ω + C v`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArticulatedInertia {
    /// Angular–angular block (symmetric).
    pub a: Matrix3<f64>,
    /// Angular–linear block.
    pub b: Matrix3<f64>,
    /// Linear–linear block (symmetric).
    pub c: Matrix3<f64>,
}

impl Default for ArticulatedInertia {
    fn default() -> Self {
        Self {
            a: Matrix3::zeros(),
            b: Matrix3::zeros(),
            c: Matrix3::zeros(),
        }
    }
}

impl ArticulatedInertia {
    /// `I · v`.
    #[inline]
    pub fn mul_motion(&self, v: &Motion) -> Force {
        Force {
            ang: self.a * v.ang + self.b * v.lin,
            lin: self.b.tr_mul(&v.ang) + self.c * v.lin,
        }
    }
    /// `I S` for `S = (e_z, 0)` (a revolute joint about local z): the third column of `[A; Bᵀ]`.
    #[inline]
    pub fn mul_joint_z(&self) -> Force {
        Force {
            ang: Vector3::new(self.a[(0, 2)], self.a[(1, 2)], self.a[(2, 2)]),
            lin: Vector3::new(self.b[(2, 0)], self.b[(2, 1)], self.b[(2, 2)]),
        }
    }
    /// `self − u uᵀ / d` for a force-like vector `u` (rank-one downdate of ABA).
    #[inline]
    pub fn downdate(&mut self, u: &Force, inv_d: f64) {
        let un = u.ang * inv_d;
        self.a -= un * u.ang.transpose();
        self.b -= un * u.lin.transpose();
        self.c -= (u.lin * inv_d) * u.lin.transpose();
    }
    /// `Xᵀ I X`: the inertia seen from frame A when `self` is expressed in B and `x` maps A → B.
    #[inline]
    pub fn transformed_to_parent(&self, x: &Transform) -> ArticulatedInertia {
        // Rotate into A axes, then shift the reference point from r to A's origin:
        // A' = A − B rx − (B rx)ᵀ − rx C rx, B' = B + rx C, C' = C.
        let et = x.e.transpose();
        let a = et * self.a * x.e;
        let b = et * self.b * x.e;
        let c = et * self.c * x.e;
        let rx = skew(&x.r);
        let b_rx = b * rx;
        let rx_c = rx * c;
        ArticulatedInertia {
            a: a - b_rx - b_rx.transpose() - rx_c * rx,
            b: b + rx_c,
            c,
        }
    }
    /// In-place sum.
    #[inline]
    pub fn add_assign(&mut self, o: &ArticulatedInertia) {
        self.a += o.a;
        self.b += o.b;
        self.c += o.c;
    }
}
