//! The controller's internal vehicle model: eq. (1) split into the pieces
//! the control laws need (eq. 26, 54-55), computed from the very same force
//! model as the plant (`auv_dynamics::Vehicle::forces`), so with equal
//! parameters the controller's model is exact.

use auv_dynamics::{Inputs, ParamError, State, Vehicle, VehicleParams};

/// Heave and pitch accelerations, affine in the fin angle:
/// `w' = f_w + g_w delta`, `q' = f_q + g_q delta` (disturbances excluded).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeavePitch {
    /// `f_w` [m/s²].
    pub f_w: f64,
    /// `f_q` [rad/s²].
    pub f_q: f64,
    /// `g_w` [m/s² per rad].
    pub g_w: f64,
    /// `g_q` [rad/s² per rad].
    pub g_q: f64,
}

/// The internal model.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct InternalModel {
    vehicle: Vehicle,
}

fn state(u: f64, w: f64, q: f64, theta: f64) -> State {
    State {
        u,
        w,
        q,
        theta,
        z: 0.0,
        x: 0.0,
    }
}

fn fin(delta: f64) -> Inputs {
    Inputs {
        f_p: 0.0,
        delta,
        z_h: 0.0,
        m_p: 0.0,
    }
}

impl InternalModel {
    /// Validate the parameters (as the plant does).
    pub fn new(params: VehicleParams) -> Result<InternalModel, ParamError> {
        Ok(InternalModel {
            vehicle: Vehicle::new(params)?,
        })
    }

    /// The vehicle.
    pub fn vehicle(&self) -> &Vehicle {
        &self.vehicle
    }

    /// `g_u = 1 / (m - X_u̇)` of eq. (26) [1/kg].
    pub fn g_u(&self) -> f64 {
        self.vehicle.inertia_inv()[(0, 0)]
    }

    /// `f_u(x, delta)` of eq. (26): the surge acceleration without thrust
    /// [m/s²]. It depends on `delta` (`X_qδ`, `X_wδ`, `X_δδ` terms), so the
    /// fin angle is computed first.
    pub fn f_u(&self, u: f64, w: f64, q: f64, theta: f64, delta: f64) -> f64 {
        self.f_u_at(u, w, q, theta, delta, theta.sin_cos())
    }

    /// [`InternalModel::f_u`] with `trig = (sin theta, cos theta)` given.
    #[inline]
    pub fn f_u_at(&self, u: f64, w: f64, q: f64, theta: f64, delta: f64, trig: (f64, f64)) -> f64 {
        self.g_u()
            * self
                .vehicle
                .forces_at(&state(u, w, q, theta), &fin(delta), trig)[0]
    }

    /// `(f_u, w', q')` at the fin angle `delta`, `trig = (sin theta, cos
    /// theta)` given, from one evaluation of the forces: the surge
    /// acceleration without thrust of eq. (26) and the heave and pitch rows
    /// of `M^-1 (f_x + g_x)` (eq. 6; the same as `f_w + g_w delta`, `f_q +
    /// g_q delta` of [`InternalModel::heave_pitch`], as heave and pitch
    /// forces are affine in `delta`). What the estimator's prediction
    /// evaluates.
    #[inline]
    pub fn accelerations_at(
        &self,
        u: f64,
        w: f64,
        q: f64,
        theta: f64,
        delta: f64,
        trig: (f64, f64),
    ) -> (f64, f64, f64) {
        let f = self
            .vehicle
            .forces_at(&state(u, w, q, theta), &fin(delta), trig);
        let a = self.vehicle.inertia_inv() * f;
        (self.g_u() * f[0], a[1], a[2])
    }

    /// `(f_w, f_q, g_w, g_q)`: the heave/pitch rows of `M^-1 (f_x + g_x)`.
    pub fn heave_pitch(&self, u: f64, w: f64, q: f64, theta: f64) -> HeavePitch {
        self.heave_pitch_at(u, w, q, theta, theta.sin_cos())
    }

    /// [`InternalModel::heave_pitch`] with `trig = (sin theta, cos theta)`
    /// given (the laws evaluate it, `f_u` and `z''` at one attitude: one
    /// `sin_cos` instead of four).
    #[inline]
    pub fn heave_pitch_at(
        &self,
        u: f64,
        w: f64,
        q: f64,
        theta: f64,
        trig: (f64, f64),
    ) -> HeavePitch {
        let s = state(u, w, q, theta);
        let f0 = self.vehicle.forces_at(&s, &fin(0.0), trig);
        let inv = self.vehicle.inertia_inv();
        let a0 = inv * f0;
        let a1 = inv * self.vehicle.fin_forces(&s);
        HeavePitch {
            f_w: a0[1],
            f_q: a0[2],
            g_w: a1[1],
            g_q: a1[2],
        }
    }
}

/// `z' = -u sin(theta) + w cos(theta)` (eq. 1, last line; eq. 10's `xi_1'`).
pub fn z_dot(u: f64, w: f64, theta: f64) -> f64 {
    -u * theta.sin() + w * theta.cos()
}

/// `z'' = -u' sin(theta) - u q cos(theta) + w' cos(theta) - w q sin(theta)`.
/// Eq. (55) prints `f̄_3` without the `-u' sin(theta)` term, which is not
/// small while the vehicle accelerates at a pitch angle.
pub fn z_ddot(u: f64, u_dot: f64, w: f64, w_dot: f64, q: f64, theta: f64) -> f64 {
    z_ddot_at(u, u_dot, w, w_dot, q, theta.sin_cos())
}

/// [`z_ddot`] with `(sin theta, cos theta)` given.
#[inline]
pub fn z_ddot_at(u: f64, u_dot: f64, w: f64, w_dot: f64, q: f64, (s, c): (f64, f64)) -> f64 {
    -u_dot * s - u * q * c + w_dot * c - w * q * s
}
