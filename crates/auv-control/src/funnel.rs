//! The performance funnel of eq. (35) and the funnel transformation of
//! eq. (33), (36)-(37) and (57)-(61).
//!
//! `F(t) = gamma_0 exp(-a_0 (t - t_0)) + gamma_inf` (eq. 35) with the time
//! origin `t_0` and the initial width re-armed when the reference steps, so
//! that a new error starts inside the funnel.

/// Shape parameters of eq. (35).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FunnelShape {
    /// Decaying part `gamma_0` (same unit as the error).
    pub gamma0: f64,
    /// Asymptotic width `gamma_inf > 0`.
    pub gamma_inf: f64,
    /// Decay rate `a_0 > 0` [1/s].
    pub a0: f64,
}

/// `F`, `F'`, `F''` at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FunnelValue {
    /// Width `F` (> 0).
    pub f: f64,
    /// `dF/dt`.
    pub fd: f64,
    /// `d²F/dt²`.
    pub fdd: f64,
}

/// A funnel with its arming time and initial width.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Funnel {
    shape: FunnelShape,
    t0: f64,
    width0: f64,
}

impl Funnel {
    /// A funnel armed at `t` for the error `e`: the initial width is
    /// `max(gamma_0 + gamma_inf, |e| / margin)` (`0 < margin < 1`), so the
    /// error starts at most a fraction `margin` of the way to the boundary.
    pub fn armed(shape: FunnelShape, t: f64, e: f64, margin: f64) -> Funnel {
        let mut f = Funnel {
            shape,
            t0: t,
            width0: shape.gamma0 + shape.gamma_inf,
        };
        f.arm(t, e, margin);
        f
    }

    /// Re-arm at `t` for the error `e` (see [`Funnel::armed`]).
    pub fn arm(&mut self, t: f64, e: f64, margin: f64) {
        self.t0 = t;
        self.width0 = (self.shape.gamma0 + self.shape.gamma_inf).max(e.abs() / margin);
    }

    /// The shape.
    pub fn shape(&self) -> FunnelShape {
        self.shape
    }

    /// `F(t)`, `F'(t)`, `F''(t)` (eq. 35, with `gamma_0` replaced by the armed
    /// decaying part `width0 - gamma_inf`).
    pub fn eval(&self, t: f64) -> FunnelValue {
        let a = self.width0 - self.shape.gamma_inf;
        let decay = (-self.shape.a0 * (t - self.t0)).exp();
        FunnelValue {
            f: a * decay + self.shape.gamma_inf,
            fd: -self.shape.a0 * a * decay,
            fdd: self.shape.a0 * self.shape.a0 * a * decay,
        }
    }
}

/// The funnel-transformed error and its derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transformed {
    /// `sigma = e / (F - |e|)` (eq. 33, 57).
    pub sigma: f64,
    /// `Phi = 1 / (F - |e|)^2` (eq. 37, 59).
    pub phi: f64,
    /// `sigma' = Phi (F e' - F' e)` (eq. 36, 58).
    pub sigma_dot: f64,
    /// `Phi' = -2 Phi^(3/2) (F' - sgn(e) e')`.
    pub phi_dot: f64,
    /// `Gamma = Phi' (F e' - F' e) - Phi F'' e`, so that
    /// `sigma'' = F Phi e'' + Gamma` (eq. 60; the printed eq. 61 is garbled).
    pub gamma: f64,
    /// `F Phi`, the factor that multiplies `e''` and `e'`.
    pub f_phi: f64,
    /// `|e| / F`, the fraction of the funnel used (< 1 inside).
    pub proximity: f64,
}

/// Transform an error `e` with rate `e_dot`; `None` if `|e| >= F` (outside
/// the funnel, where the transformation is undefined).
pub fn transform(e: f64, e_dot: f64, fv: FunnelValue) -> Option<Transformed> {
    let FunnelValue { f, fd, fdd } = fv;
    let gap = f - e.abs();
    if gap.is_nan() || gap <= 0.0 || gap.is_infinite() {
        return None;
    }
    let phi = 1.0 / (gap * gap);
    let lead = f * e_dot - fd * e;
    let sign = if e >= 0.0 { 1.0 } else { -1.0 };
    let phi_dot = -2.0 * phi / gap * (fd - sign * e_dot);
    Some(Transformed {
        sigma: e / gap,
        phi,
        sigma_dot: phi * lead,
        phi_dot,
        gamma: phi_dot * lead - phi * fdd * e,
        f_phi: f * phi,
        proximity: e.abs() / f,
    })
}
