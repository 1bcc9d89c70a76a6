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

/// Which form of the reaching law; the discriminants are the FMU's
/// `reaching_law` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum ReachingLaw {
    /// As printed in eq. (40) and (67): corrective term divided by `F Phi`.
    Paper = 0,
    /// Corrective term multiplied by `F Phi` (default).
    Robust = 1,
}

impl From<i32> for ReachingLaw {
    /// `0` is [`ReachingLaw::Paper`], any other value [`ReachingLaw::Robust`]
    /// (the FMU's range check admits 0 and 1 only).
    fn from(index: i32) -> Self {
        if index == 0 {
            ReachingLaw::Paper
        } else {
            ReachingLaw::Robust
        }
    }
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
    // Start from the smaller of b and the root of the power term alone.
    let x = b.min((b / a).powf(1.0 / rho));
    newton(b, a, rho, (0.0, b), x, x.powf(rho))
}

/// [`implicit_magnitude`] where the root is known to lie above `lo > 0`
/// whose power `lo^rho` is given (`lo + a lo^rho < b`): Newton from `lo`.
/// `x + a x^rho` is concave and increasing, so every tangent from the left
/// of the root lands left of it again: the iterates rise monotonically to
/// the root, with no power spent on a starting guess.
fn implicit_magnitude_above(b: f64, a: f64, rho: f64, lo: f64, lo_power: f64) -> f64 {
    if (rho - 1.0).abs() < 1e-15 {
        return b / (1.0 + a);
    }
    newton(b, a, rho, (lo, b), lo, lo_power)
}

/// Safeguarded Newton on `x + a x^rho - b` inside `bracket`, from `x` whose
/// power `x^rho` is `power`; one power per further iteration
/// (`x^(rho - 1) = x^rho / x`, `x > 0` inside the bracket).
fn newton(b: f64, a: f64, rho: f64, bracket: (f64, f64), mut x: f64, mut power: f64) -> f64 {
    let (mut lo, mut hi) = bracket;
    for _ in 0..200 {
        let gx = x + a * power - b;
        if gx == 0.0 {
            return x;
        }
        if gx > 0.0 {
            hi = x;
        } else {
            lo = x;
        }
        let dg = 1.0 + a * rho * (power / x);
        let mut next = x - gx / dg;
        let inside = next > lo && next < hi && next.is_finite();
        if !inside {
            next = 0.5 * (lo + hi);
        }
        if (next - x).abs() <= 1e-15 * b.max(f64::MIN_POSITIVE) {
            return next;
        }
        x = next;
        power = x.powf(rho);
    }
    x
}

/// The desired rate `S'` over one step `h`: implicit Euler of
/// `S' = -c |S|^rho sgn S`, capped so that at most a fraction `kappa` of `S`
/// is removed per step.
pub fn reach(s: f64, c: f64, rho: f64, h: f64, kappa: f64) -> f64 {
    let (b, a) = (s.abs(), h * c);
    let floor = (1.0 - kappa) * b;
    // `x + a x^rho` increases with x, so the implicit root lies below the
    // cap's floor exactly when the left side at the floor is already >= b:
    // then the floor is the answer and the Newton iteration can be skipped
    // (the common case near the sliding surface, where |S|^rho dominates).
    let magnitude = if floor > 0.0 && a > 0.0 {
        let power = floor.powf(rho);
        if floor + a * power >= b {
            floor
        } else {
            implicit_magnitude_above(b, a, rho, floor, power).max(floor)
        }
    } else {
        implicit_magnitude(b, a, rho).max(floor)
    };
    (magnitude.copysign(s) - s) / h
}

/// [`reach`] with a boundary layer of half-width `phi >= 0` on `S`: the law
/// is `S' = -c |S|^rho sgn S` outside and linear inside,
/// `S' = -c phi^(rho - 1) S` for `|S| < phi` (continuous at `|S| = phi`),
/// implicit and capped as [`reach`]. A layer as wide as the estimation
/// error of `S` keeps the terminal law's unbounded gain near `S = 0`
/// (`c |S|^(rho-1)`) from acting on measurement noise; outside the layer
/// the law is unchanged, so `S` still reaches the layer in finite time
/// (`docs/controller.md` §5). `phi = 0` is [`reach`].
pub fn reach_with_layer(s: f64, c: f64, rho: f64, h: f64, kappa: f64, phi: f64) -> f64 {
    if phi > 0.0 && c > 0.0 {
        // Linear gain inside the layer.
        let g = c * phi.powf(rho - 1.0);
        let b = s.abs();
        if b <= phi * (1.0 + h * g) {
            // The implicit step lands inside the layer: x (1 + h g) = |S|.
            let magnitude = (b / (1.0 + h * g)).max((1.0 - kappa) * b);
            return (magnitude.copysign(s) - s) / h;
        }
    }
    reach(s, c, rho, h, kappa)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `reach` as first written: the Newton root from above (the smaller of
    /// `b` and the power term's root), then the cap.
    fn reach_by_newton(s: f64, c: f64, rho: f64, h: f64, kappa: f64) -> f64 {
        let magnitude = implicit_magnitude(s.abs(), h * c, rho).max((1.0 - kappa) * s.abs());
        (magnitude.copysign(s) - s) / h
    }

    #[test]
    fn the_shortcut_and_newton_from_the_floor_give_the_root() {
        // A deterministic spread of S over 16 decades, gains, exponents,
        // steps and caps (including kappa = 0 and 1, rho = 1).
        let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
        let mut uniform = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut same_bits, mut capped) = (0, 0);
        for _ in 0..200_000 {
            let s = (uniform() - 0.5) * 10f64.powf(8.0 * (2.0 * uniform() - 1.0));
            let c = 10f64.powf(4.0 * uniform() - 2.0);
            let rho = [0.3, 0.5, 0.6, 0.9, 1.0][(uniform() * 5.0) as usize % 5];
            let h = [1e-3, 0.01, 0.1][(uniform() * 3.0) as usize % 3];
            let kappa = [0.0, 0.05, 0.1, 0.5, 1.0][(uniform() * 5.0) as usize % 5];
            let (fast, slow) = (
                reach(s, c, rho, h, kappa),
                reach_by_newton(s, c, rho, h, kappa),
            );
            let floor = (1.0 - kappa) * s.abs();
            let at_floor = (fast - (floor.copysign(s) - s) / h).abs() == 0.0;
            capped += usize::from(at_floor);
            if fast.to_bits() == slow.to_bits() {
                same_bits += 1;
            } else {
                // Where the root and the floor coincide to rounding, or
                // Newton from the floor ends a rounding away from Newton
                // from above.
                assert!(
                    (fast - slow).abs() <= 1e-12 * s.abs() / h,
                    "s {s} c {c} rho {rho} h {h} kappa {kappa}: {fast} vs {slow}"
                );
            }
            let (b, a) = (s.abs(), h * c);
            if !at_floor && floor > 0.0 && a > 0.0 {
                // Newton from the floor solves the implicit equation to its
                // stopping rule (1e-15 b in x) and rounding.
                let m = implicit_magnitude_above(b, a, rho, floor, floor.powf(rho));
                let slope = 1.0 + a * rho * m.powf(rho - 1.0);
                let residual = m + a * m.powf(rho) - b;
                let bound = 1e-14 * slope * b + 1e-15 * (m + a * m.powf(rho) + b);
                assert!(
                    residual.abs() <= bound,
                    "s {s} c {c} rho {rho}: {residual:e}"
                );
            }
        }
        assert!(same_bits >= 150_000, "{same_bits} of 200000 bit-identical");
        assert!(
            capped > 10_000 && capped < 190_000,
            "both branches exercised: {capped}"
        );
    }

    /// The boundary-layer law is linear inside the layer, the terminal law
    /// outside, continuous at the edge, and the terminal law for phi = 0.
    #[test]
    fn boundary_layer_is_linear_inside_and_continuous_at_its_edge() {
        let (c, rho, h, kappa, phi): (f64, f64, f64, f64, f64) = (2.0, 0.6, 0.01, 0.5, 0.3);
        let g = c * phi.powf(rho - 1.0);
        for s in [0.01, 0.1, 0.2] {
            let rate = reach_with_layer(s, c, rho, h, kappa, phi);
            // implicit linear step: S+ (1 + h g) = S
            assert!((rate - (s / (1.0 + h * g) - s) / h).abs() < 1e-12);
            assert_eq!(
                rate.to_bits(),
                (-reach_with_layer(-s, c, rho, h, kappa, phi)).to_bits()
            );
        }
        let edge = phi * (1.0 + h * g);
        let inside = reach_with_layer(edge * (1.0 - 1e-12), c, rho, h, kappa, phi);
        let outside = reach_with_layer(edge * (1.0 + 1e-12), c, rho, h, kappa, phi);
        assert!((inside - outside).abs() < 1e-9, "{inside} vs {outside}");
        for s in [0.5, 3.0, -7.0] {
            assert_eq!(
                reach_with_layer(s, c, rho, h, kappa, phi).to_bits(),
                reach(s, c, rho, h, kappa).to_bits()
            );
            assert_eq!(
                reach_with_layer(s, c, rho, h, kappa, 0.0).to_bits(),
                reach(s, c, rho, h, kappa).to_bits()
            );
        }
    }
}
