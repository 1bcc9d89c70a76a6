//! Level-flight trim and linearisation.
//!
//! At a forward speed `u`, level flight at constant depth (`q = 0`, `ż = 0`)
//! with all accelerations zero fixes the heave velocity `w`, the pitch angle
//! `θ`, the fin angle `δ` and the propulsion force `F_P`. These four unknowns
//! solve four equations: `u̇ = ẇ = q̇ = 0` and `-u sin θ + w cos θ = 0`.
//! The controller uses the trim as feed-forward; the tests compare it with
//! values computed outside the project.

use nalgebra::{DMatrix, Matrix4, SMatrix, Vector4};

use crate::model::{Inputs, State, Vehicle};

/// A level-flight trim point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trim {
    /// Forward speed [m/s].
    pub u: f64,
    /// Heave velocity [m/s].
    pub w: f64,
    /// Pitch angle [rad].
    pub theta: f64,
    /// Fin angle [rad].
    pub delta: f64,
    /// Propulsion force [N].
    pub f_p: f64,
}

/// Why no trim was found.
#[derive(Clone, Debug, PartialEq)]
pub enum TrimError {
    /// Newton's method did not converge (e.g. `u = 0`: the fin has no authority).
    NoConvergence {
        /// Residual norm at the end.
        residual: f64,
    },
}

impl std::fmt::Display for TrimError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TrimError::NoConvergence { residual } => {
                write!(f, "trim did not converge (residual {residual:e})")
            }
        }
    }
}

impl std::error::Error for TrimError {}

fn residual(vehicle: &Vehicle, u: f64, v: &Vector4<f64>, z_h: f64, m_p: f64) -> Vector4<f64> {
    let s = State {
        u,
        w: v[0],
        q: 0.0,
        theta: v[1],
        z: 0.0,
        x: 0.0,
    };
    let i = Inputs {
        f_p: v[3],
        delta: v[2],
        z_h,
        m_p,
    };
    let d = vehicle.derivatives(&s, &i);
    Vector4::new(d.u, d.w, d.q, d.z)
}

/// Level-flight trim at speed `u` with constant disturbances `z_h`, `m_p`.
pub fn level_trim(vehicle: &Vehicle, u: f64, z_h: f64, m_p: f64) -> Result<Trim, TrimError> {
    let mut v = Vector4::zeros();
    let mut r = residual(vehicle, u, &v, z_h, m_p);
    for _ in 0..50 {
        if r.norm() < 1e-13 {
            break;
        }
        let mut jac = Matrix4::zeros();
        for k in 0..4 {
            let step = 1e-7 * (1.0 + v[k].abs());
            let mut vp = v;
            let mut vm = v;
            vp[k] += step;
            vm[k] -= step;
            let col = (residual(vehicle, u, &vp, z_h, m_p) - residual(vehicle, u, &vm, z_h, m_p))
                / (2.0 * step);
            jac.set_column(k, &col);
        }
        let Some(dv) = jac.lu().solve(&r) else {
            break;
        };
        v -= dv;
        r = residual(vehicle, u, &v, z_h, m_p);
    }
    let norm = r.norm();
    if norm.is_nan() || norm >= 1e-10 {
        return Err(TrimError::NoConvergence { residual: norm });
    }
    Ok(Trim {
        u,
        w: v[0],
        theta: v[1],
        delta: v[2],
        f_p: v[3],
    })
}

/// Central-difference Jacobian of the first five state derivatives
/// `(u, w, q, θ, z)` with respect to the same five states, at `state` with
/// `inputs` held (the horizontal position `x` enters nothing).
pub fn state_jacobian(vehicle: &Vehicle, state: &State, inputs: &Inputs) -> SMatrix<f64, 5, 5> {
    let mut jac = SMatrix::<f64, 5, 5>::zeros();
    let x0 = state.to_vector();
    for k in 0..5 {
        let step = 1e-6 * (1.0 + x0[k].abs());
        let mut xp = x0;
        let mut xm = x0;
        xp[k] += step;
        xm[k] -= step;
        let fp = vehicle
            .derivatives(&State::from_vector(&xp), inputs)
            .to_vector();
        let fm = vehicle
            .derivatives(&State::from_vector(&xm), inputs)
            .to_vector();
        for row in 0..5 {
            jac[(row, k)] = (fp[row] - fm[row]) / (2.0 * step);
        }
    }
    jac
}

/// Eigenvalues `(re, im)` of a square matrix, sorted by real part.
pub fn eigenvalues(m: &SMatrix<f64, 5, 5>) -> Vec<(f64, f64)> {
    let d = DMatrix::from_iterator(5, 5, m.iter().copied());
    let mut ev: Vec<(f64, f64)> = d
        .complex_eigenvalues()
        .iter()
        .map(|c| (c.re, c.im))
        .collect();
    ev.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    ev
}
