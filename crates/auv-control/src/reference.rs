//! Depth reference shaping: a slew-rate limiter followed by a critically
//! damped third-order filter.
//!
//! The paper applies the funnel directly to a 20 m depth step. Through
//! `sigma = e/(F - |e|)` an exponential funnel containing a 20 m error asks
//! for `e' ≈ (F'/F) e ≈ -a_0 e`, i.e. about 2 m/s at `a_0 = 0.1`, more than a
//! 2 m/s vehicle can dive; the fin saturates, the pitch reaches -70° and the
//! error grazes the boundary (`docs/controller.md`). A control engineer
//! shapes the command instead: `z_a` follows `z_ref` at no more than
//! `rate_max`, and `z_d` is `z_a` filtered by `(omega/(s+omega))^3`, which
//! gives continuous `z_d`, `z_d'`, `z_d''` and `z_d'''` with `|z_d'| <=
//! rate_max`. The funnel then shapes the tracking error around a feasible
//! trajectory and can be tight.

pub use crate::params::ShaperParams;

/// The shaped reference and its first three derivatives.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ShapedReference {
    /// `z_d` [m].
    pub z: f64,
    /// `z_d'` [m/s].
    pub z_dot: f64,
    /// `z_d''` [m/s²].
    pub z_ddot: f64,
    /// `z_d'''` [m/s³].
    pub z_dddot: f64,
}

/// Third derivative of `z_d` for the filter `(omega/(s+omega))^3` in state
/// `x = [z_d, z_d', z_d'']` driven by `za`.
fn jerk(w: f64, x: &[f64; 3], za: f64) -> f64 {
    w * w * w * (za - x[0]) - 3.0 * w * w * x[1] - 3.0 * w * x[2]
}

/// Shaper state.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Shaper {
    params: ShaperParams,
    /// Slew-limited command.
    za: f64,
    /// Filter state `[z_d, z_d', z_d'']`.
    x: [f64; 3],
}

impl Shaper {
    /// A shaper at rest at depth `z`.
    pub fn new(params: ShaperParams, z: f64) -> Shaper {
        Shaper {
            params,
            za: z,
            x: [z, 0.0, 0.0],
        }
    }

    fn jerk(&self, x: &[f64; 3], za: f64) -> f64 {
        jerk(self.params.omega, x, za)
    }

    /// The reference at the current instant.
    pub fn value(&self) -> ShapedReference {
        let [z, z_dot, z_ddot] = self.x;
        ShapedReference {
            z,
            z_dot,
            z_ddot,
            z_dddot: self.jerk(&self.x, self.za),
        }
    }

    /// Largest `omega * substep` of the RK4 filter integration: RK4 on the
    /// triple pole `-omega` is stable for `omega h` up to about 2.5 and
    /// accurate to ~1e-4 relative per step at 0.5.
    pub const MAX_OMEGA_SUBSTEP: f64 = 0.5;

    /// Number of RK4 substeps [`Shaper::advance`] takes for a step `h`.
    pub fn substeps(&self, h: f64) -> f64 {
        (self.params.omega * h / Self::MAX_OMEGA_SUBSTEP)
            .ceil()
            .max(1.0)
    }

    /// Advance over `h` towards the raw command `z_ref` (held over the step).
    pub fn advance(&mut self, z_ref: f64, h: f64) {
        let limit = self.params.rate_max * h;
        let step = (z_ref - self.za).clamp(-limit, limit);
        let (za0, za_dot) = (self.za, step / h);
        // RK4 of the filter with z_a(t) = za0 + za_dot t on the step, in
        // substeps short enough for the filter's bandwidth.
        let omega = self.params.omega;
        let f = |x: &[f64; 3], tau: f64| -> [f64; 3] {
            [x[1], x[2], jerk(omega, x, za0 + za_dot * tau)]
        };
        let add = |x: &[f64; 3], k: &[f64; 3], s: f64| {
            [x[0] + s * k[0], x[1] + s * k[1], x[2] + s * k[2]]
        };
        let n = self.substeps(h);
        let hs = h / n;
        for k in 0..n as u64 {
            let tau = k as f64 * hs;
            let x = self.x;
            let k1 = f(&x, tau);
            let k2 = f(&add(&x, &k1, hs / 2.0), tau + hs / 2.0);
            let k3 = f(&add(&x, &k2, hs / 2.0), tau + hs / 2.0);
            let k4 = f(&add(&x, &k3, hs), tau + hs);
            for i in 0..3 {
                self.x[i] = x[i] + hs / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        self.za = za0 + step;
    }
}
