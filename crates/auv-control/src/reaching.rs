//! The non-singular terminal sliding-mode reaching law of eq. (39)-(40) and
//! (66)-(67), in two forms, discretised implicitly.
//!
//! Continuous law on a sliding variable `S` (dimensionless `S_0` of eq. 33
//! for speed, `s_2` of eq. 56 for depth):
//! `S' = -c |S|^rho sgn(S)` with `0 < rho < 1` (the paper prints the exponent
//! as `q/p` with `p < q`, i.e. > 1, while its proof uses `p/q < 1`).
//!
//! * [`ReachingLaw::Paper`]: `c = k`. Written in the physical channel
//!   (thrust, fin) the corrective term is `k |S|^rho / (F Phi)`, which
//!   vanishes at the funnel boundary where `F Phi -> inf`, while a model error
//!   `d` enters `S'` as `F Phi d`.
//! * [`ReachingLaw::Robust`]: `c = k (F^2 Phi)^2`, i.e. the corrective term is
//!   multiplied by `F Phi` instead of divided (normalised by `F^2` so that `k`
//!   keeps its meaning as `e -> 0`). Near the boundary `c/(F Phi) -> inf`, so
//!   any bounded model error is dominated and the error cannot leave the
//!   funnel. Proof in `docs/controller.md`.
//!
//! Discretisation: the communication step `h` is the controller's sample
//! time. An explicit Euler step of a finite-time law chatters around `S = 0`
//! (its effective gain `c |S|^(rho-1)` is unbounded there); the implicit step
//! `S_next + h c |S_next|^rho sgn(S_next) = S` never changes sign and reaches
//! 0 in finite steps. A cap keeps at least `(1 - kappa)` of `S` per step, which
//! bounds the loop bandwidth at `kappa / h` so that estimation lag and
//! actuator limits do not turn the deadbeat behaviour into a limit cycle.

/// Which form of the reaching law.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum ReachingLaw {
    /// As printed in eq. (40) and (67): corrective term divided by `F Phi`.
    Paper,
    /// Corrective term multiplied by `F Phi` (default).
    Robust,
}

impl ReachingLaw {
    /// The gain `c` of `S' = -c |S|^rho sgn S` for funnel width `f` and
    /// `phi = 1/(F - |e|)^2`.
    pub fn gain(self, k: f64, f: f64, phi: f64) -> f64 {
        match self {
            ReachingLaw::Paper => k,
            ReachingLaw::Robust => {
                let closeness = f * f * phi; // = 1 / (1 - |e|/F)^2 >= 1
                k * closeness * closeness
            }
        }
    }
}

/// Positive root `x` of `x + a x^rho = b` (`a >= 0`, `b >= 0`, `rho > 0`):
/// safeguarded Newton inside the bracket `[0, b]`.
pub fn implicit_magnitude(b: f64, a: f64, rho: f64) -> f64 {
    if b <= 0.0 || a <= 0.0 {
        return b.max(0.0);
    }
    if (rho - 1.0).abs() < 1e-15 {
        return b / (1.0 + a);
    }
    let g = |x: f64| x + a * x.powf(rho) - b;
    let (mut lo, mut hi) = (0.0_f64, b);
    // Start from the smaller of b and the root of the power term alone.
    let mut x = b.min((b / a).powf(1.0 / rho));
    for _ in 0..200 {
        let gx = g(x);
        if gx == 0.0 {
            return x;
        }
        if gx > 0.0 {
            hi = x;
        } else {
            lo = x;
        }
        let dg = 1.0 + a * rho * x.powf(rho - 1.0);
        let mut next = x - gx / dg;
        let inside = next > lo && next < hi && next.is_finite();
        if !inside {
            next = 0.5 * (lo + hi);
        }
        if (next - x).abs() <= 1e-15 * b.max(f64::MIN_POSITIVE) {
            return next;
        }
        x = next;
    }
    x
}

/// The desired rate `S'` over one step `h`: implicit Euler of
/// `S' = -c |S|^rho sgn S`, capped so that at most a fraction `kappa` of `S`
/// is removed per step.
pub fn reach(s: f64, c: f64, rho: f64, h: f64, kappa: f64) -> f64 {
    let magnitude = implicit_magnitude(s.abs(), h * c, rho).max((1.0 - kappa) * s.abs());
    (magnitude.copysign(s) - s) / h
}
