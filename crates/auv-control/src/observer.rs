//! The observer: the paper's extended super-twisting observer (eq. 10-17)
//! rebuilt so that it works from the measured `u` and `z` alone.
//!
//! Why the printed observer cannot work: from `z` alone eq. (10)-(12) estimate
//! `xi_2 = u sin(theta)` and `xi_3 = w cos(theta)`, but only their difference
//! `z' = -xi_2 + xi_3` reaches the output, so the two are not separable; eq.
//! (12) also uses `q` and `theta`, which are not observer states. The gains
//! must scale as `6 L^(1/3)`, `11 L^(2/3)`, `6 L` for homogeneity (the paper
//! prints `11 L^(1/3)`).
//!
//! What is implemented (continuous time, integrated inside the step):
//!
//! 1. a third-order Levant / extended super-twisting observer on `z`:
//!    `z1' = z2 + mu1 |e|^(2/3) sgn e`, `z2' = z3 + a + mu2 |e|^(1/3) sgn e`,
//!    `z3' = mu3 sgn e`, `e = z - z1`, `mu = (6 L^(1/3), 11 L^(2/3), 6 L)`,
//!    where `a` is the model's `z''`; `z2` estimates `z'` and `z3` the lumped
//!    drift `z'' - a` (model error and disturbances);
//! 2. a super-twisting observer on `u`: `u1' = f_u + g_u F_P + d + k1 |e|^(1/2)
//!    sgn e`, `d' = k2 sgn e`, `k = (1.5 L^(1/2), 1.1 L)`; `d` estimates the
//!    lumped surge drift;
//! 3. a model-based reconstruction of `(w, q, theta)` plus a pitch-
//!    acceleration bias `b` (so that a model error does not leave a steady
//!    pitch-rate bias), driven by the fin and thrust commands and corrected by
//!    the innovation `z2 - (-u sin theta + w cos theta)` with a constant gain
//!    (steady-state Kalman gain of the linearisation at the trim).
//!
//! The measurement is sampled at the communication points: the innovations
//! are held over a step, the model part is integrated with substeps.

use nalgebra::{Matrix4, RowVector4, Vector4};

use crate::model::{HeavePitch, InternalModel, z_ddot_at, z_dot};

/// Observer settings.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ObserverParams {
    /// `L` of the depth observer [m/s³]: bound on the derivative of the
    /// lumped drift.
    pub l_z: f64,
    /// `L` of the speed observer [m/s³].
    pub l_u: f64,
    /// Process-noise intensities of `(w, q, theta, b)` for the gain design.
    pub q: [f64; 4],
    /// Measurement-noise intensity of the `z'` innovation.
    pub r: f64,
    /// Largest integration substep [s].
    pub max_substep: f64,
}

/// `|x|^p sgn(x)`.
pub fn signed_power(x: f64, p: f64) -> f64 {
    if x == 0.0 {
        0.0
    } else {
        x.abs().powf(p).copysign(x)
    }
}

fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Reconstruction dynamics `(w, q, theta, b)' ` for held `u`, `delta`.
fn reconstruction_rate(
    model: &InternalModel,
    u: f64,
    x: &Vector4<f64>,
    delta: f64,
) -> Vector4<f64> {
    reconstruction_rate_at(&model.heave_pitch(u, x[0], x[1], x[2]), x, delta)
}

/// [`reconstruction_rate`] with the heave/pitch terms at `x` already computed.
fn reconstruction_rate_at(hp: &HeavePitch, x: &Vector4<f64>, delta: f64) -> Vector4<f64> {
    Vector4::new(
        hp.f_w + hp.g_w * delta,
        hp.f_q + hp.g_q * delta + x[3],
        x[1],
        0.0,
    )
}

/// An operating point for the gain design (a level-flight trim).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OperatingPoint {
    /// Forward speed [m/s].
    pub u: f64,
    /// Heave velocity [m/s].
    pub w: f64,
    /// Pitch angle [rad].
    pub theta: f64,
    /// Fin angle [rad].
    pub delta: f64,
}

/// Steady-state Kalman gain of the reconstruction, linearised at `op`
/// (`q = b = 0`) and sampled at `h`, for process noise `q` on
/// `(w, q, theta, b)` and measurement noise `r` on the `z'` innovation.
/// The Jacobian is by central differences; the transition matrix is the
/// second-order Taylor series `I + A h + (A h)^2 / 2` (the gain is a design
/// choice, not a simulation: the truncation is (|A| h)^3 / 6, about 5e-6 at
/// h = 10 ms with the plant's fastest mode of 3.1 1/s);
/// the discrete Riccati equation is solved by [`filter_riccati`] (doubling).
pub fn reconstruction_gain(
    model: &InternalModel,
    op: OperatingPoint,
    h: f64,
    q: [f64; 4],
    r: f64,
) -> Result<Vector4<f64>, String> {
    let OperatingPoint {
        u: u0,
        w: w0,
        theta: theta0,
        delta: delta0,
    } = op;
    let x0 = Vector4::new(w0, 0.0, theta0, 0.0);
    let mut a = Matrix4::zeros();
    for k in 0..4 {
        let step = 1e-6 * (1.0 + x0[k].abs());
        let mut xp = x0;
        let mut xm = x0;
        xp[k] += step;
        xm[k] -= step;
        let col = (reconstruction_rate(model, u0, &xp, delta0)
            - reconstruction_rate(model, u0, &xm, delta0))
            / (2.0 * step);
        a.set_column(k, &col);
    }
    let c = RowVector4::new(
        theta0.cos(),
        0.0,
        -u0 * theta0.cos() - w0 * theta0.sin(),
        0.0,
    );
    let ah = a * h;
    let ad = Matrix4::identity() + ah + ah * ah * 0.5;
    let qm = Matrix4::from_diagonal(&Vector4::from(q));
    let p = filter_riccati(&ad, &c, &qm, r)?;
    let pc = p * c.transpose();
    let s = (c * pc)[(0, 0)] + r;
    let k = pc / s;
    if k.iter().all(|v| v.is_finite()) {
        Ok(k)
    } else {
        Err("observer gain is not finite".into())
    }
}

/// The stabilising solution `P` (prior covariance) of the filter Riccati
/// equation `P = A (P - P C' (C P C' + r)^-1 C P) A' + Q`, by the
/// structure-preserving doubling algorithm (Chu, Fan, Lin 2005) applied to
/// the dual control equation (`A -> A'`, `B -> C'`): quadratic convergence,
/// a few tens of iterations even for a slow filter (large `r`) on a plant
/// with an unstable mode, where the plain fixed-point iteration needs
/// hundreds of thousands.
pub fn filter_riccati(
    ad: &Matrix4<f64>,
    c: &RowVector4<f64>,
    q: &Matrix4<f64>,
    r: f64,
) -> Result<Matrix4<f64>, String> {
    if !(r > 0.0 && r.is_finite()) {
        return Err(format!(
            "observer measurement noise r = {r} must be finite and > 0"
        ));
    }
    let mut a = ad.transpose();
    let mut g = c.transpose() * c / r;
    let mut h = *q;
    for _iteration in 0..100 {
        let w = (Matrix4::identity() + g * h)
            .try_inverse()
            .ok_or("observer Riccati doubling: I + G H is singular")?;
        let a_next = a * w * a;
        let g_next = g + a * w * g * a.transpose();
        let h_next = h + a.transpose() * h * w * a;
        let change = (h_next - h).abs().max();
        (a, g, h) = (a_next, g_next, h_next);
        if !h.iter().all(|v| v.is_finite()) {
            break;
        }
        if change <= 1e-13 * h.abs().max().max(1e-300) {
            // Symmetrise the last rounding.
            return Ok((h + h.transpose()) * 0.5);
        }
    }
    Err("observer Riccati iteration did not converge (is the trim observable?)".into())
}

/// Observer state and gain.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Observer {
    params: ObserverParams,
    gain: Vector4<f64>,
    /// Levant states: `z`, `z'`, lumped drift of `z''`.
    pub z: [f64; 3],
    /// Speed observer: `u`, lumped surge drift.
    pub u: [f64; 2],
    /// Reconstruction `(w, q, theta, b)`.
    pub x: Vector4<f64>,
}

impl Observer {
    /// Start at the measured `z`, `u`, level and at rest otherwise.
    pub fn new(params: ObserverParams, gain: Vector4<f64>, z: f64, u: f64) -> Observer {
        Observer {
            params,
            gain,
            z: [z, 0.0, 0.0],
            u: [u, 0.0],
            x: Vector4::zeros(),
        }
    }

    /// Replace the reconstruction gain (after a speed-reference change).
    pub fn set_gain(&mut self, gain: Vector4<f64>) {
        self.gain = gain;
    }

    /// The reconstruction gain.
    pub fn gain(&self) -> Vector4<f64> {
        self.gain
    }

    /// Estimated `(w, q, theta)`.
    pub fn attitude(&self) -> (f64, f64, f64) {
        (self.x[0], self.x[1], self.x[2])
    }

    /// Estimated pitch-acceleration bias `b` [rad/s²].
    pub fn pitch_bias(&self) -> f64 {
        self.x[3]
    }

    /// Estimated `z'`.
    pub fn z_dot(&self) -> f64 {
        self.z[1]
    }

    /// Estimated lumped drift of `z''`.
    pub fn z_drift(&self) -> f64 {
        self.z[2]
    }

    /// Estimated lumped drift of `u'`.
    pub fn u_drift(&self) -> f64 {
        self.u[1]
    }

    /// Overwrite `(q, theta)` with sensor values (AUV with an attitude
    /// sensor); `w` then follows from the estimated `z'`.
    pub fn use_attitude(&mut self, u: f64, theta: f64, q: f64) {
        let c = theta.cos();
        self.x[1] = q;
        self.x[2] = theta;
        if c.abs() > 1e-3 {
            self.x[0] = (self.z[1] + u * theta.sin()) / c;
        }
    }

    /// Integrate over `[t, t + h]` with the measured `u`, `z` at `t` and the
    /// commands `delta`, `f_p` held.
    pub fn propagate(
        &mut self,
        model: &InternalModel,
        u: f64,
        z: f64,
        delta: f64,
        f_p: f64,
        h: f64,
    ) {
        let p = self.params;
        let (mu1, mu2, mu3) = (6.0 * p.l_z.cbrt(), 11.0 * p.l_z.cbrt().powi(2), 6.0 * p.l_z);
        let (k1, k2) = (1.5 * p.l_u.sqrt(), 1.1 * p.l_u);
        let e_z = z - self.z[0];
        let e_u = u - self.u[0];
        let innovation = self.z[1] - z_dot(u, self.x[0], self.x[2]);
        // The gain is per second (designed per step, divided by the design step).
        let correction = self.gain * innovation;
        let (phi1, phi2, phi3) = (
            signed_power(e_z, 2.0 / 3.0),
            signed_power(e_z, 1.0 / 3.0),
            sign(e_z),
        );
        let (psi1, psi2) = (signed_power(e_u, 0.5), sign(e_u));
        let n = (h / p.max_substep).ceil().max(1.0);
        let hs = h / n;
        let g_u = model.g_u();
        for _ in 0..n as u64 {
            let (w, q, theta) = (self.x[0], self.x[1], self.x[2]);
            let trig = theta.sin_cos();
            let hp = model.heave_pitch_at(u, w, q, theta, trig);
            let w_dot = hp.f_w + hp.g_w * delta;
            let u_dot = model.f_u_at(u, w, q, theta, delta, trig) + g_u * f_p;
            let a = z_ddot_at(u, u_dot, w, w_dot, q, trig);
            // The same heave/pitch terms as w_dot (both at self.x): computed once.
            let rate = reconstruction_rate_at(&hp, &self.x, delta) + correction;
            self.x += rate * hs;
            let [z1, z2, z3] = self.z;
            self.z = [
                z1 + hs * (z2 + mu1 * phi1),
                z2 + hs * (z3 + a + mu2 * phi2),
                z3 + hs * mu3 * phi3,
            ];
            let [u1, d] = self.u;
            self.u = [u1 + hs * (u_dot + d + k1 * psi1), d + hs * k2 * psi2];
        }
    }

    /// Whether every estimate is finite.
    pub fn is_finite(&self) -> bool {
        self.x
            .iter()
            .chain(&self.z)
            .chain(&self.u)
            .all(|v| v.is_finite())
    }
}
