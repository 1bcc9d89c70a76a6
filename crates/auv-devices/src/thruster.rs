//! A propeller thruster driven by a demanded force.
//!
//! Propeller (open water, linear `K_T(J)`), with `n` in rev/s, `D` the
//! diameter and `u_a = (1 - w_t) u` the advance speed:
//!
//! ```text
//! J = u_a / (n D),   K_T = k_t0 - k_t1 J          (n > 0)
//! T = rho D^4 K_T n^2 = a n^2 - b n,  a = rho D^4 k_t0,  b = rho D^3 k_t1 u_a
//! T = -a n^2                                       (n < 0, bollard-like reverse)
//! ```
//!
//! The rpm loop inverts the propeller law at the current advance speed:
//! the demanded force, clamped to `[thrust_min, thrust_max]`, gives
//! `n_cmd = (b + sqrt(b^2 + 4 a T)) / (2 a)` for `T >= -b^2/(4a)` (moving
//! ahead, a small negative demand turns the shaft slower than the windmill
//! speed `b/a`) and `n_cmd = -sqrt(-T / a)` beyond, clamped to
//! `[n_min, n_max]`: continuous and increasing through zero demand. The
//! motor follows with a first-order lag `tau n' = n_cmd - n`, integrated
//! exactly over the step (`n_cmd` held), and the delivered thrust is the
//! propeller law at the new `n`.

use crate::DeviceError;

/// The one declaration of the thruster's settings, as an X-macro (the
/// grammar of the `parameter-tree` crate):
/// `thruster_parameter_table!(callback! { head })` expands to `callback! {
/// { head } tree }`, here into [`ThrusterParams`] and
/// [`ThrusterParams::REMUS`], in `fmu-tables` into AuvThruster's
/// parameters (shaft speeds shown in rpm: `x 60.0`). Adding a setting is
/// one row; the rows are in modelDescription order.
#[macro_export]
#[rustfmt::skip]
macro_rules! thruster_parameter_table {
    ($callback:path, { $($head:tt)* }) => {
        $callback! { { $($head)* }
            /// Thruster settings (SI units, `n` in rev/s).
            #[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
            pub struct ThrusterParams {
                // --- propeller ---------------------------------------------------------
                /// Water density [kg/m³].
                rho: f64 = 1025.0 => real rho "Water density" .unit("kg/m3").min(1e-3);
                /// Propeller diameter [m].
                diameter: f64 = 0.14 => real D_prop "Propeller diameter" .unit("m").range(1e-3, 10.0);
                /// Open-water thrust coefficient at `J = 0`.
                k_t0: f64 = 0.36 => real K_T0 "Open-water thrust coefficient at J = 0 (K_T = K_T0 - K_T1 J)" .range(1e-6, 2.0);
                /// Slope of `K_T` in the advance ratio `J`.
                k_t1: f64 = 0.33 => real K_T1 "Slope of K_T in the advance ratio J = (1 - w_t) u / (n D)" .range(0.0, 5.0);
                /// Wake fraction `w_t` (`u_a = (1 - w_t) u`).
                wake: f64 = 0.1 => real wake_fraction "Wake fraction w_t" .range(0.0, 0.99);
                // --- motor and limits ----------------------------------------------------
                /// Motor/rpm time constant [s]; 0 follows the command at once.
                tau: f64 = 0.2 => real tau_motor "Motor/rpm first-order time constant (0: follows the command at once)" .unit("s").range(0.0, 100.0);
                /// Lowest shaft speed [rev/s].
                n_min: f64 = -750.0 / 60.0 => real rpm_min x 60.0 "Lowest shaft speed (reverse)" .unit("rpm").range(-1e5, 0.0);
                /// Highest shaft speed [rev/s].
                n_max: f64 = 1500.0 / 60.0 => real rpm_max x 60.0 "Highest shaft speed" .unit("rpm").range(0.0, 1e5);
                /// Lowest thrust demand passed to the rpm loop [N].
                thrust_min: f64 = -30.0 => real thrust_min "Lowest thrust demand passed to the rpm loop" .unit("N").range(-1e6, 0.0);
                /// Highest thrust demand passed to the rpm loop [N].
                thrust_max: f64 = 60.0 => real thrust_max "Highest thrust demand passed to the rpm loop" .unit("N").range(0.0, 1e6);
            }
            /// A REMUS-class thruster: 0.14 m propeller, 1500 rpm forward and 750
            /// rpm reverse, `K_T = 0.36 - 0.33 J` (a typical small three-bladed
            /// propeller), wake fraction 0.1, motor lag 0.2 s, thrust demand
            /// limited to the controller's `[-30, 60] N`.
            pub const REMUS;
        }
    };
}

thruster_parameter_table!(parameter_tree::parameter_structs, {});

impl ThrusterParams {
    /// Check the settings: positive geometry and `K_T(0)`, non-negative
    /// slope, lag and wake fraction below 1, ordered limits.
    pub fn validate(&self) -> Result<(), DeviceError> {
        let finite = [
            ("rho", self.rho),
            ("D_prop", self.diameter),
            ("K_T0", self.k_t0),
            ("K_T1", self.k_t1),
            ("wake_fraction", self.wake),
            ("tau_motor", self.tau),
            ("rpm_min", self.n_min),
            ("rpm_max", self.n_max),
            ("thrust_min", self.thrust_min),
            ("thrust_max", self.thrust_max),
        ];
        if let Some((name, v)) = finite.iter().find(|(_, v)| !v.is_finite()) {
            return Err(DeviceError::NotFinite {
                name: (*name).to_owned(),
                value: *v,
            });
        }
        if self.rho <= 0.0 || self.diameter <= 0.0 || self.k_t0 <= 0.0 {
            return Err(DeviceError::PropellerGeometry {
                values: [self.rho, self.diameter, self.k_t0],
            });
        }
        if self.k_t1 < 0.0 || self.tau < 0.0 || !(0.0..1.0).contains(&self.wake) {
            return Err(DeviceError::PropellerShape {
                values: [self.k_t1, self.tau, self.wake],
            });
        }
        if self.n_min > 0.0 || self.n_max < 0.0 || self.thrust_min > 0.0 || self.thrust_max < 0.0 {
            return Err(DeviceError::Limits {
                values: [
                    self.n_min * 60.0,
                    self.n_max * 60.0,
                    self.thrust_min,
                    self.thrust_max,
                ],
            });
        }
        Ok(())
    }

    // Powers by multiplication, not `powi`: LLVM folds `powi` of a constant
    // with another rounding than the runtime's `__powidf2`, so the same
    // parameters would give results 1 ulp apart in a test (constants) and
    // in the FMU (values from the store). Multiplication rounds the same way
    // folded or not.
    fn a(&self) -> f64 {
        let d2 = self.diameter * self.diameter;
        self.rho * (d2 * d2) * self.k_t0
    }

    fn b(&self, u: f64) -> f64 {
        let d = self.diameter;
        self.rho * (d * d * d) * self.k_t1 * (1.0 - self.wake) * u
    }

    /// Propeller thrust [N] at shaft speed `n` [rev/s] and vehicle speed `u` [m/s].
    pub fn thrust(&self, n: f64, u: f64) -> f64 {
        if n >= 0.0 {
            self.a() * n * n - self.b(u) * n
        } else {
            -self.a() * n * n
        }
    }

    /// The shaft speed [rev/s] that delivers `demand` [N] at speed `u`
    /// (demand and result clamped to the limits).
    pub fn rpm_command(&self, demand: f64, u: f64) -> f64 {
        let t = demand.clamp(self.thrust_min, self.thrust_max);
        let (a, b) = (self.a(), self.b(u));
        let disc2 = b * b + 4.0 * a * t;
        let n = if t >= 0.0 || (b > 0.0 && disc2 >= 0.0) {
            // The larger root of a n^2 - b n - t = 0. Moving ahead (b > 0),
            // a small negative demand is met by turning slower than the
            // windmill speed b/a (down to b/2a, thrust -b^2/4a): the inverse
            // is then continuous and increasing through zero demand; jumping
            // to the reverse branch there would drop the shaft from ~700 rpm
            // to 0 and back, a limit cycle. Written to avoid cancellation
            // when b < 0.
            let disc = disc2.max(0.0).sqrt();
            if b >= 0.0 {
                (b + disc) / (2.0 * a)
            } else if disc - b > 0.0 {
                2.0 * t / (disc - b)
            } else {
                0.0
            }
        } else {
            // More braking than turning slowly gives: reverse.
            -(-t / a).sqrt()
        };
        n.clamp(self.n_min, self.n_max)
    }
}

/// The thruster's state: shaft speed, and what it last delivered.
#[derive(Clone, Copy, Debug, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Thruster {
    /// Shaft speed [rev/s].
    pub n: f64,
    /// Shaft-speed command of the last step [rev/s].
    pub n_cmd: f64,
    /// Delivered thrust [N].
    pub thrust: f64,
}

impl Thruster {
    /// At shaft speed `n` and vehicle speed `u`.
    pub fn new(p: &ThrusterParams, n: f64, u: f64) -> Thruster {
        Thruster {
            n,
            n_cmd: n,
            thrust: p.thrust(n, u),
        }
    }

    /// Advance over `h` [s] with `demand` [N] and vehicle speed `u` held.
    pub fn step(&mut self, p: &ThrusterParams, demand: f64, u: f64, h: f64) {
        self.n_cmd = p.rpm_command(demand, u);
        self.n = if p.tau > 0.0 {
            self.n_cmd + (self.n - self.n_cmd) * (-h / p.tau).exp()
        } else {
            self.n_cmd
        };
        self.thrust = p.thrust(self.n, u);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const P: ThrusterParams = ThrusterParams::REMUS;

    #[test]
    fn remus_defaults_are_valid_and_reach_the_controller_limits() {
        P.validate().expect("valid");
        // Bollard thrust at 1500 rpm: rho D^4 K_T0 n^2 = 88.6 N > 60 N.
        assert!((P.thrust(P.n_max, 0.0) - 1025.0 * 0.14f64.powi(4) * 0.36 * 625.0).abs() < 1e-9);
        assert!(P.thrust(P.n_max, 0.0) > P.thrust_max);
        // Reverse at 750 rpm: 22 N, less than the 30 N asked for: the rpm
        // limit binds.
        assert!(P.thrust(P.n_min, 0.0) > P.thrust_min);
    }

    /// The rpm command inverts the propeller law wherever the limits allow.
    #[test]
    fn rpm_command_inverts_the_thrust_law() {
        for u in [0.0, 0.5, 1.0, 2.0, 2.5, -0.3] {
            for t in [-20.0, -1.0, -1e-6, 0.0, 1e-6, 0.03, 1.0, 10.0, 40.0] {
                let n = P.rpm_command(t, u);
                if n > P.n_min && n < P.n_max {
                    let back = P.thrust(n, u);
                    assert!(
                        (back - t).abs() <= 1e-9 * t.abs().max(1.0),
                        "u {u} t {t}: {back}"
                    );
                }
            }
        }
    }

    /// The exact first-order lag: after one time constant 63.2 % of a step.
    #[test]
    fn motor_lag_is_first_order() {
        let mut th = Thruster::new(&P, 0.0, 0.0);
        let n_cmd = P.rpm_command(20.0, 0.0);
        for _ in 0..20 {
            th.step(&P, 20.0, 0.0, 0.01);
        }
        let expected = n_cmd * (1.0 - (-1.0f64).exp());
        assert!(
            (th.n - expected).abs() < 1e-12 * n_cmd,
            "{} vs {expected}",
            th.n
        );
        // Step-size independence of the exact discretisation.
        let mut once = Thruster::new(&P, 0.0, 0.0);
        once.step(&P, 20.0, 0.0, 0.2);
        assert!((once.n - th.n).abs() < 1e-12 * n_cmd);
    }

    /// The delivered thrust settles at the demand (within limits) and at
    /// the limit beyond.
    #[test]
    fn thrust_settles_at_the_clamped_demand() {
        for (demand, u, want) in [(25.0, 2.0, 25.0), (100.0, 0.0, 60.0), (-5.0, 1.0, -5.0)] {
            let mut th = Thruster::new(&P, 0.0, u);
            for _ in 0..1000 {
                th.step(&P, demand, u, 0.01);
            }
            assert!(
                (th.thrust - want).abs() < 1e-9,
                "{demand} at {u}: {}",
                th.thrust
            );
        }
        // Reverse beyond the rpm limit: the limit's thrust.
        let mut th = Thruster::new(&P, 0.0, 0.0);
        for _ in 0..1000 {
            th.step(&P, -30.0, 0.0, 0.01);
        }
        assert!((th.thrust - P.thrust(P.n_min, 0.0)).abs() < 1e-9);
    }

    /// Through zero demand at speed the command is continuous (no jump to
    /// the reverse branch) and increasing.
    #[test]
    fn rpm_command_is_continuous_and_increasing_through_zero() {
        let u = 2.0;
        let demands: Vec<f64> = (-400..=400).map(|k| f64::from(k) * 0.01).collect();
        let n: Vec<f64> = demands.iter().map(|&t| P.rpm_command(t, u)).collect();
        for w in n.windows(2) {
            assert!(w[1] >= w[0], "increasing");
            assert!(w[1] - w[0] < 0.2, "no jump: {} -> {} rev/s", w[0], w[1]);
        }
    }

    #[test]
    fn bad_settings_are_named() {
        let mut p = P;
        p.diameter = 0.0;
        assert!(p.validate().unwrap_err().to_string().contains("D_prop"));
        let mut p = P;
        p.n_min = 1.0;
        assert!(p.validate().unwrap_err().to_string().contains("rpm_min"));
        let mut p = P;
        p.tau = f64::NAN;
        assert!(p.validate().unwrap_err().to_string().contains("tau_motor"));
    }
}
