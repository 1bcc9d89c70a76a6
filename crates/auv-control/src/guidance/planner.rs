//! The preview planner of the bottom follower (`docs/guidance.md` item 4):
//! the reference `(p, v) = (z_ref, z_ref')` as a double integrator
//! `p'' = a` whose acceleration minimises
//!
//! ```text
//! J = integral_0^inf (p - r)^2 + (2 / w^2) (v - r')^2 + a^2 / w^4 dt
//! ```
//!
//! for a target `r(t + tau)` known over the preview horizon `[0, T]`
//! (from the seabed profile) and extrapolated along a line beyond it. The
//! weights make the Riccati solution's state feedback `K = [w^2, 2 w]`
//! (both closed-loop poles at `-w`: critically damped, as the
//! second-order filter it replaces), and the optimal tracking term
//! `B' g / rho`, `g(t) = integral_0^inf e^(A_c' tau) Q [r, r'](t + tau) d
//! tau`, after integrating its `r'` part by parts, weights the target by a
//! point weight at `tau = 0` and a kernel:
//!
//! ```text
//! a = -w^2 p - 2 w v - 2 w^2 r(t) + integral_0^inf k(tau) r(t + tau) d tau
//! k(tau) = w^3 (4 - w tau) e^(-w tau)
//! ```
//!
//! With a target that is a line `r0 + r1 tau` the terms add up to `w^2
//! (r0 - p) + 2 w (r1 - v)`: the planner is then exactly the critically
//! damped follower with rate feed-forward of the first version; what it
//! adds is the seabed's curvature and obstacles ahead, seen before the
//! vehicle is over them. The integral over `[0, T]` is taken over the
//! piecewise-linear interpolation of `PREVIEW_SAMPLES + 1` samples
//! (weights by 5-point Gauss-Legendre quadrature per interval, at set-up),
//! the tail beyond `T` in closed form.

/// Samples of the target over the horizon, beyond the one at `tau = 0`.
pub const PREVIEW_SAMPLES: usize = 40;

/// The planner's weights for one bandwidth and horizon.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PreviewPlanner {
    /// Bandwidth `w` [rad/s].
    w: f64,
    /// Sample spacing `T / PREVIEW_SAMPLES` [s].
    dt: f64,
    /// Weight of sample `k` (at `tau = k dt`) [1/s^2].
    weights: Vec<f64>,
    /// Weight of the last sample's value beyond `T` [1/s^2].
    tail_value: f64,
    /// Weight of the extrapolated rate beyond `T` [1/s].
    tail_rate: f64,
}

/// The preview kernel `k(tau) = w^3 (4 - w tau) e^(-w tau)`: the optimal
/// weight of the target `tau` ahead (besides the point weight `-2 w^2` at
/// `tau = 0`) [1/s^3].
pub fn preview_kernel(w: f64, tau: f64) -> f64 {
    w.powi(3) * (4.0 - w * tau) * (-w * tau).exp()
}

/// `integral_T^inf k(tau) d tau = w^2 (3 - w T) e^(-w T)` and
/// `integral_T^inf (tau - T) k(tau) d tau = w (2 - w T) e^(-w T)` (at `T =
/// 0`: `3 w^2` and `2 w`, so that with the point weight a constant target
/// weighs `w^2` and a rate `2 w`).
pub fn kernel_tail(w: f64, t: f64) -> (f64, f64) {
    let e = (-w * t).exp();
    (w * w * (3.0 - w * t) * e, w * (2.0 - w * t) * e)
}

/// 5-point Gauss-Legendre nodes and weights on `[-1, 1]`.
const GAUSS5: [(f64, f64); 5] = [
    (0.0, 0.568_888_888_888_888_9),
    (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (-0.906_179_845_938_664, 0.236_926_885_056_189_08),
    (0.906_179_845_938_664, 0.236_926_885_056_189_08),
];

impl PreviewPlanner {
    /// The weights for bandwidth `w` [rad/s] and horizon `horizon` [s]:
    /// sample `k`'s weight is `integral k(tau) phi_k(tau) d tau` with
    /// `phi_k` the hat function of the linear interpolation.
    pub fn new(w: f64, horizon: f64) -> PreviewPlanner {
        let n = PREVIEW_SAMPLES;
        let dt = horizon / n as f64;
        let mut weights = vec![0.0; n + 1];
        for i in 0..n {
            let t0 = i as f64 * dt;
            for (x, g) in GAUSS5 {
                let f = 0.5 * (1.0 + x); // position in the interval
                let k = preview_kernel(w, t0 + f * dt) * g * 0.5 * dt;
                weights[i] += (1.0 - f) * k;
                weights[i + 1] += f * k;
            }
        }
        weights[0] -= 2.0 * w * w; // the point weight at tau = 0
        let (tail_value, tail_rate) = kernel_tail(w, horizon);
        PreviewPlanner {
            w,
            dt,
            weights,
            tail_value,
            tail_rate,
        }
    }

    /// Sample spacing [s].
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The optimal (unbounded) acceleration at the reference `(p, v)` for
    /// the target samples `r[k]` at `tau = k dt` (`PREVIEW_SAMPLES + 1`
    /// of them) continued beyond the horizon at the rate `r_rate` [m/s].
    pub fn acceleration(&self, p: f64, v: f64, r: &[f64], r_rate: f64) -> f64 {
        let w = self.w;
        let preview: f64 = self.weights.iter().zip(r).map(|(k, r)| k * r).sum();
        let last = r.last().copied().unwrap_or(p);
        -w * w * p - 2.0 * w * v + preview + self.tail_value * last + self.tail_rate * r_rate
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The weights integrate the kernel exactly: a constant target gives
    /// `w^2 r`, a line `r0 + r1 tau` gives `w^2 r0 + 2 w r1`, the
    /// critically damped follower with rate feed-forward.
    #[test]
    fn weights_integrate_the_kernel_moments() {
        for (w, horizon) in [(0.5, 4.0), (1.3, 2.0), (0.2, 10.0)] {
            let pl = PreviewPlanner::new(w, horizon);
            let taus: Vec<f64> = (0..=PREVIEW_SAMPLES).map(|k| k as f64 * pl.dt()).collect();
            let ones = vec![1.0; PREVIEW_SAMPLES + 1];
            assert!((pl.acceleration(0.0, 0.0, &ones, 0.0) - w * w).abs() < 1e-12 * w * w);
            let line: Vec<f64> = taus.iter().map(|t| 2.0 + 0.3 * t).collect();
            let exact = w * w * 2.0 + 2.0 * w * 0.3;
            assert!((pl.acceleration(0.0, 0.0, &line, 0.3) - exact).abs() < 1e-12 * exact);
            let (t0, t1) = kernel_tail(w, 0.0);
            assert!((t0 - 3.0 * w * w).abs() < 1e-12 && (t1 - 2.0 * w).abs() < 1e-12);
        }
    }

    /// A step of the target with nothing previewed (constant samples) is
    /// the critically damped step response `1 - (1 + w t) e^(-w t)`.
    #[test]
    fn a_constant_target_gives_the_analytic_step_response() {
        let (w, h) = (0.5, 1e-4);
        let pl = PreviewPlanner::new(w, 4.0);
        let r = vec![1.0; PREVIEW_SAMPLES + 1];
        let (mut p, mut v) = (0.0, 0.0);
        for k in 1..=100_000 {
            let a = pl.acceleration(p, v, &r, 0.0);
            // semi-implicit midpoint: second order
            let v1 = v + a * h;
            p += 0.5 * (v + v1) * h;
            v = v1;
            let t = k as f64 * h;
            let exact = 1.0 - (1.0 + w * t) * (-w * t).exp();
            assert!((p - exact).abs() < 1e-4, "t = {t}: {p} against {exact}");
        }
    }

    /// A target step `T_s` ahead: the previewed reference starts moving
    /// before the step arrives, and it is closer to the target overall
    /// than the reference that sees the step only when it happens.
    #[test]
    fn a_previewed_step_is_met_early_and_better() {
        let (w, h, t_step) = (0.5, 0.01, 3.0);
        let pl = PreviewPlanner::new(w, 4.0);
        let target = |t: f64| if t >= t_step { 1.0 } else { 0.0 };
        let run = |preview: bool| {
            let (mut p, mut v, mut cost, mut moved_at) = (0.0, 0.0, 0.0, f64::INFINITY);
            for k in 0..2000 {
                let t = k as f64 * h;
                let r: Vec<f64> = (0..=PREVIEW_SAMPLES)
                    .map(|i| target(if preview { t + i as f64 * pl.dt() } else { t }))
                    .collect();
                let a = pl.acceleration(p, v, &r, 0.0);
                let v1 = v + a * h;
                p += 0.5 * (v + v1) * h;
                v = v1;
                cost += (p - target(t + h)).powi(2) * h;
                if p > 1e-3 && moved_at.is_infinite() {
                    moved_at = t;
                }
            }
            (cost, moved_at)
        };
        let (with, early) = run(true);
        let (without, late) = run(false);
        assert!(early < t_step && late >= t_step, "{early} {late}");
        assert!(with < 0.5 * without, "{with} against {without}");
    }
}
