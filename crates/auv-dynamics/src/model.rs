//! The vertical-plane equations of motion, eq. (1)-(9) of the paper, with the
//! typographical corrections documented in `docs/plant-model.md`:
//!
//! ```text
//! (m - X_u̇) u̇                  = X_qq q² + X_wq w q + X_qδ u q δ + X_ww w² + X_wδ u w δ
//!                                 + X_δδ u² δ² + X_u|u| u|u| - m w q - (W - B) sin θ + F_P
//! (m - Z_ẇ) ẇ - Z_q̇ q̇          = Z_uq u q + Z_uw u w + Z_uuδ u² δ + Z_w|w| w|w| + Z_q|q| q|q|
//!                                 + m u q + (W - B) cos θ + Z_H
//! -M_ẇ ẇ + (I_yy - M_q̇) q̇      = M_uq u q + M_uw u w + M_uuδ u² δ + M_w|w| w|w| + M_q|q| q|q|
//!                                 - (z_G W - z_B B) sin θ - (x_G W - x_B B) cos θ + M_P
//! θ̇ = q
//! ż = -u sin θ + w cos θ
//! ẋ =  u cos θ + w sin θ
//! ```
//!
//! The left-hand sides are the inertia matrix of eq. (4) applied to
//! `(u̇, ẇ, q̇)`; the right-hand side is `f_x + g_x` of eq. (5).

use nalgebra::{Matrix3, Vector3};

use crate::params::VehicleParams;

/// Vehicle state: the paper's `x = [u, w, q, θ, z]` of eq. (2) plus the
/// horizontal (north) position `x_n`, which no equation of eq. (1) needs but
/// every user plots.
#[derive(Clone, Copy, Debug, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct State {
    /// Surge velocity `u` [m/s] (body x).
    pub u: f64,
    /// Heave velocity `w` [m/s] (body z, positive down).
    pub w: f64,
    /// Pitch rate `q` [rad/s].
    pub q: f64,
    /// Pitch angle `θ` [rad] (positive nose up).
    pub theta: f64,
    /// Depth `z` [m] (earth z, positive down).
    pub z: f64,
    /// Horizontal position `x` [m] (earth x).
    pub x: f64,
}

impl State {
    /// The state as a column `[u, w, q, θ, z, x]`.
    pub fn to_vector(&self) -> nalgebra::SVector<f64, 6> {
        nalgebra::SVector::<f64, 6>::new(self.u, self.w, self.q, self.theta, self.z, self.x)
    }

    /// Inverse of [`State::to_vector`].
    pub fn from_vector(v: &nalgebra::SVector<f64, 6>) -> State {
        State {
            u: v[0],
            w: v[1],
            q: v[2],
            theta: v[3],
            z: v[4],
            x: v[5],
        }
    }

    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.to_vector().iter().all(|x| x.is_finite())
    }
}

/// Control and disturbance inputs, held constant over a step.
#[derive(Clone, Copy, Debug, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Inputs {
    /// Propulsion force `F_P` [N] (eq. 3).
    pub f_p: f64,
    /// Fin angle `δ` [rad] (eq. 3).
    pub delta: f64,
    /// Heave disturbance force `Z_H` [N].
    pub z_h: f64,
    /// Pitch disturbance moment `M_P` [N m].
    pub m_p: f64,
}

/// Why a parameter set cannot be simulated.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamError {
    /// A parameter is NaN or infinite.
    NotFinite(&'static str, f64),
    /// The inertia matrix of eq. (4) is not invertible or not positive
    /// definite (e.g. `m - X_u̇ <= 0`).
    Inertia(String),
}

impl std::fmt::Display for ParamError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ParamError::NotFinite(name, v) => write!(f, "parameter {name} = {v} is not finite"),
            ParamError::Inertia(msg) => write!(f, "inertia matrix (eq. 4): {msg}"),
        }
    }
}

impl std::error::Error for ParamError {}

/// A validated parameter set with the inverse of the inertia matrix (4)
/// precomputed.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Vehicle {
    params: VehicleParams,
    inertia: Matrix3<f64>,
    inertia_inv: Matrix3<f64>,
}

impl Vehicle {
    /// Validate `params` and precompute `M^-1`.
    pub fn new(params: VehicleParams) -> Result<Vehicle, ParamError> {
        let p = &params;
        let named = p.named();
        if let Some((name, v)) = named.iter().find(|(_, v)| !v.is_finite()) {
            return Err(ParamError::NotFinite(name, *v));
        }
        let inertia = inertia_matrix(p);
        let m11 = inertia[(0, 0)];
        let m22 = inertia[(1, 1)];
        let m33 = inertia[(2, 2)];
        let det23 = m22 * m33 - inertia[(1, 2)] * inertia[(2, 1)];
        if m11 <= 0.0 || m22 <= 0.0 || m33 <= 0.0 || det23 <= 0.0 {
            return Err(ParamError::Inertia(format!(
                "need m - X_udot > 0, m - Z_wdot > 0, Iyy - M_qdot > 0 and \
                 (m - Z_wdot)(Iyy - M_qdot) - Z_qdot M_wdot > 0; got {m11}, {m22}, {m33}, \
                 {det23} (m = {}, X_udot = {}, Z_wdot = {}, Iyy = {}, M_qdot = {}, \
                 Z_qdot = {}, M_wdot = {})",
                p.mass, p.x_udot, p.z_wdot, p.iyy, p.m_qdot, p.z_qdot, p.m_wdot
            )));
        }
        let inertia_inv = inertia
            .try_inverse()
            .filter(|inv| inv.iter().all(|x| x.is_finite()))
            .ok_or_else(|| {
                ParamError::Inertia(format!(
                    "the inertia matrix (eq. 4) cannot be inverted in floating point (m = {}, \
                     Iyy = {}, X_udot = {}, Z_wdot = {}, M_qdot = {}, Z_qdot = {}, M_wdot = {})",
                    p.mass, p.iyy, p.x_udot, p.z_wdot, p.m_qdot, p.z_qdot, p.m_wdot
                ))
            })?;
        Ok(Vehicle {
            params,
            inertia,
            inertia_inv,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &VehicleParams {
        &self.params
    }

    /// The inertia matrix of eq. (4), rows/columns `(u, w, q)`.
    pub fn inertia(&self) -> &Matrix3<f64> {
        &self.inertia
    }

    /// `M^-1` for the `(u, w, q)` block.
    pub fn inertia_inv(&self) -> &Matrix3<f64> {
        &self.inertia_inv
    }

    /// Generalised forces `(X, Z, M)` [N, N, N m]: the right-hand side of the
    /// first three lines of eq. (1), everything but the added-mass
    /// acceleration terms, which are on the left in `M`.
    #[inline]
    pub fn forces(&self, s: &State, i: &Inputs) -> Vector3<f64> {
        self.forces_at(s, i, s.theta.sin_cos())
    }

    /// [`Vehicle::forces`] with `(sin theta, cos theta)` already computed, for
    /// callers that evaluate several forces at one attitude (the same
    /// arithmetic, so the same bits).
    #[inline]
    pub fn forces_at(&self, s: &State, i: &Inputs, (sin_t, cos_t): (f64, f64)) -> Vector3<f64> {
        let p = &self.params;
        let State { u, w, q, .. } = *s;
        let d = i.delta;
        let w_minus_b = p.weight - p.buoyancy;
        let x = p.x_qq * q * q
            + p.x_wq * w * q
            + p.x_qdelta * u * q * d
            + p.x_ww * w * w
            + p.x_wdelta * u * w * d
            + p.x_deltadelta * u * u * d * d
            + p.x_uabsu * u * u.abs()
            - p.mass * w * q
            - w_minus_b * sin_t
            + i.f_p;
        let z = p.z_uq * u * q
            + p.z_uw * u * w
            + p.z_uudelta * u * u * d
            + p.z_wabsw * w * w.abs()
            + p.z_qabsq * q * q.abs()
            + p.mass * u * q
            + w_minus_b * cos_t
            + i.z_h;
        let m = p.m_uq * u * q
            + p.m_uw * u * w
            + p.m_uudelta * u * u * d
            + p.m_wabsw * w * w.abs()
            + p.m_qabsq * q * q.abs()
            - (p.z_g * p.weight - p.z_b * p.buoyancy) * sin_t
            - (p.x_g * p.weight - p.x_b * p.buoyancy) * cos_t
            + i.m_p;
        Vector3::new(x, z, m)
    }

    /// The fin's share of the forces: `forces(s, delta = 1) - forces(s,
    /// delta = 0)` with the other inputs zero, computed from its own terms
    /// (`X_qδ u q + X_wδ u w + X_δδ u²`, `Z_uuδ u²`, `M_uuδ u²`) instead of
    /// as a difference of two full sums (one evaluation instead of two, and
    /// no cancellation).
    #[inline]
    pub fn fin_forces(&self, s: &State) -> Vector3<f64> {
        let p = &self.params;
        let State { u, w, q, .. } = *s;
        Vector3::new(
            p.x_qdelta * u * q + p.x_wdelta * u * w + p.x_deltadelta * u * u,
            p.z_uudelta * u * u,
            p.m_uudelta * u * u,
        )
    }

    /// `(u̇, ẇ, q̇) = M^-1 (f_x + g_x)` (eq. 6, first three rows).
    #[inline]
    pub fn accelerations(&self, s: &State, i: &Inputs) -> Vector3<f64> {
        self.inertia_inv * self.forces(s, i)
    }

    /// Time derivative of the full state (eq. 6 plus `ẋ`).
    #[inline]
    pub fn derivatives(&self, s: &State, i: &Inputs) -> State {
        // One sin/cos for the forces and the kinematics.
        let (sin_t, cos_t) = s.theta.sin_cos();
        let a = self.inertia_inv * self.forces_at(s, i, (sin_t, cos_t));
        State {
            u: a[0],
            w: a[1],
            q: a[2],
            theta: s.q,
            z: -s.u * sin_t + s.w * cos_t,
            x: s.u * cos_t + s.w * sin_t,
        }
    }
}

/// The inertia matrix of eq. (4) restricted to `(u, w, q)` (the kinematic
/// rows are identity).
pub fn inertia_matrix(p: &VehicleParams) -> Matrix3<f64> {
    Matrix3::new(
        p.mass - p.x_udot,
        0.0,
        0.0,
        0.0,
        p.mass - p.z_wdot,
        -p.z_qdot,
        0.0,
        -p.m_wdot,
        p.iyy - p.m_qdot,
    )
}
