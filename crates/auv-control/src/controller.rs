//! The AuvController: the funnel-based NTSM speed law (eq. 25-40) and depth
//! law (eq. 54-67), corrected as documented in `docs/controller.md`, fed by
//! the observer of [`crate::observer`].
//!
//! The controller is discrete-time at the communication step: at `t_k` it
//! reads the measurements and references, computes `delta` first (because
//! `f_u` contains `delta`) and then `F_P`, holds both over `[t_k, t_k + h]`
//! and integrates the observer over that interval.

use auv_dynamics::{ParamError, VehicleParams, level_trim};
use nalgebra::Vector4;

use crate::funnel::{Funnel, FunnelShape, Transformed, transform};
use crate::model::{InternalModel, z_ddot};
use crate::observer::{Observer, ObserverParams, OperatingPoint, reconstruction_gain};
use crate::reaching::{ReachingLaw, reach};
use crate::reference::{ShapedReference, Shaper, ShaperParams};

/// Speed-loop settings (eq. 25-40).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SpeedParams {
    /// Reaching gain `k = 1/beta` [1/s].
    pub k: f64,
    /// Reaching exponent `rho = p/q` (finite time for `0 < rho < 1`).
    pub rho: f64,
    /// Funnel on `sigma = u - u_d` [m/s].
    pub funnel: FunnelShape,
}

/// Depth-loop settings (eq. 54-67).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DepthParams {
    /// Reaching gain `k = 1/beta_2` [1/s^(2-rho)].
    pub k: f64,
    /// Reaching exponent `rho = p_2/q_2`.
    pub rho: f64,
    /// Sliding-surface coefficient `alpha_2` of eq. (56) [1/s].
    pub alpha: f64,
    /// Funnel on the look-ahead depth error [m].
    pub funnel: FunnelShape,
    /// Look-ahead distance `l` [m] of the output `y = z - l sin(theta)`;
    /// `0` is the paper's `y = z` (non-minimum phase).
    pub lookahead: f64,
    /// Integral gain on the depth error [1/s] (removes the steady offset a
    /// model error leaves in the look-ahead trim).
    pub integral_gain: f64,
    /// Bound on the integral correction [m].
    pub integral_limit: f64,
    /// The integral runs only while `|z - z_d|` is below this [m].
    pub integral_band: f64,
}

/// Actuator limits the commands are clamped to.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Limits {
    /// `|delta| <= delta_max` [rad].
    pub delta_max: f64,
    /// Lowest thrust [N].
    pub f_p_min: f64,
    /// Highest thrust [N].
    pub f_p_max: f64,
}

/// Every controller setting.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ControllerParams {
    /// The internal vehicle model.
    pub vehicle: VehicleParams,
    /// Speed loop.
    pub speed: SpeedParams,
    /// Depth loop.
    pub depth: DepthParams,
    /// Reaching-law form (both loops).
    pub law: ReachingLaw,
    /// Largest fraction of a sliding variable removed in one step.
    pub kappa: f64,
    /// When a funnel is (re-)armed, the error starts at most this fraction of
    /// the way to the boundary.
    pub arm_margin: f64,
    /// A jump of `u_ref` larger than this re-arms the speed funnel [m/s].
    pub rearm_threshold_u: f64,
    /// A jump of `z_ref` larger than this re-arms the depth funnel [m]
    /// (only without reference shaping; a shaped reference is continuous).
    pub rearm_threshold_z: f64,
    /// Depth reference shaping, `None` to track `z_ref` (with `z_ref_dot`,
    /// `z_ref_ddot`) as given.
    pub shaper: Option<ShaperParams>,
    /// Observer.
    pub observer: ObserverParams,
    /// Step the observer gain is designed for [s].
    pub design_step: f64,
    /// Feed the observers' lumped drifts forward into both laws.
    pub compensate_drift: bool,
    /// Use the measured `theta`, `q` instead of the reconstruction.
    pub use_attitude_sensor: bool,
    /// Actuator limits.
    pub limits: Limits,
    /// Depth control is engaged only at `u >= u_min` [m/s] (the fin's
    /// authority scales with `u^2`; at `u = 0` the depth law is singular).
    pub u_min: f64,
}

impl ControllerParams {
    /// The tuned defaults (see `docs/controller.md`).
    pub const DEFAULT: ControllerParams = ControllerParams {
        vehicle: VehicleParams::REMUS,
        speed: SpeedParams {
            k: 1.0,
            rho: 0.6,
            funnel: FunnelShape {
                gamma0: 1.45,
                gamma_inf: 0.02,
                a0: 2.0,
            },
        },
        depth: DepthParams {
            k: 1.0,
            rho: 0.6,
            alpha: 0.3,
            // Widened after the Monte-Carlo campaign (docs/performance.md):
            // with 0.07/0.03/0.1 some 12 % of +/-20 % parameter draws grazed
            // the funnel at the end of the dive.
            funnel: FunnelShape {
                gamma0: 0.1,
                gamma_inf: 0.05,
                a0: 0.05,
            },
            lookahead: 1.5,
            integral_gain: 0.05,
            integral_limit: 0.3,
            integral_band: 0.5,
        },
        law: ReachingLaw::Robust,
        kappa: 0.1,
        arm_margin: 0.8,
        rearm_threshold_u: 0.01,
        rearm_threshold_z: 0.01,
        shaper: Some(ShaperParams {
            rate_max: 0.8,
            omega: 0.8,
        }),
        observer: ObserverParams {
            l_z: 0.05,
            l_u: 0.05,
            q: [1e-4, 1e-4, 1e-6, 1e-2],
            r: 1e-6,
            max_substep: 0.001,
        },
        design_step: 0.01,
        compensate_drift: true,
        use_attitude_sensor: false,
        limits: Limits {
            delta_max: 0.436_332_312_998_582_4, // 25 deg
            f_p_min: -30.0,
            f_p_max: 60.0,
        },
        u_min: 0.5,
    };
}

impl Default for ControllerParams {
    fn default() -> Self {
        ControllerParams::DEFAULT
    }
}

/// Measured values at a communication point.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Measurements {
    /// Forward speed `u` [m/s].
    pub u: f64,
    /// Depth `z` [m].
    pub z: f64,
    /// Pitch angle [rad] (used only with an attitude sensor).
    pub theta: f64,
    /// Pitch rate [rad/s] (used only with an attitude sensor).
    pub q: f64,
}

/// References at a communication point.
#[derive(Clone, Copy, Debug, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct References {
    /// `u_d` [m/s].
    pub u: f64,
    /// `u_d'` [m/s²].
    pub u_dot: f64,
    /// `z_d` [m].
    pub z: f64,
    /// `z_d'` [m/s] (used without shaping).
    pub z_dot: f64,
    /// `z_d''` [m/s²] (used without shaping).
    pub z_ddot: f64,
}

/// What the controller outputs at a communication point.
#[derive(Clone, Copy, Debug, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Output {
    /// Propulsion force command [N].
    pub f_p: f64,
    /// Fin angle command [rad].
    pub delta: f64,
    /// Estimated heave velocity [m/s].
    pub w_hat: f64,
    /// Estimated pitch rate [rad/s].
    pub q_hat: f64,
    /// Estimated pitch angle [rad].
    pub theta_hat: f64,
    /// Estimated depth rate [m/s].
    pub z_dot_hat: f64,
    /// The depth reference the loop tracks (shaped, or `z_ref`) [m].
    pub z_d: f64,
    /// Speed error `u - u_d` [m/s].
    pub e_u: f64,
    /// Speed funnel width [m/s].
    pub funnel_u: f64,
    /// Look-ahead depth error `y - y_d` [m].
    pub e_z: f64,
    /// Depth funnel width [m].
    pub funnel_z: f64,
    /// Whether depth control is engaged (`u >= u_min`).
    pub depth_active: bool,
    /// Times an error reached its funnel boundary (each re-arms the funnel).
    pub breaches: u32,
}

/// Why a controller cannot be built.
#[derive(Clone, Debug, PartialEq)]
pub enum ControlError {
    /// The internal model's parameters are invalid.
    Model(ParamError),
    /// The observer gain design failed.
    Observer(String),
}

impl std::fmt::Display for ControlError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ControlError::Model(e) => write!(f, "internal model: {e}"),
            ControlError::Observer(e) => write!(f, "observer: {e}"),
        }
    }
}

impl std::error::Error for ControlError {}

/// The controller's state.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Controller {
    p: ControllerParams,
    model: InternalModel,
    observer: Observer,
    speed_funnel: Funnel,
    depth_funnel: Funnel,
    armed: bool,
    shaper: Option<Shaper>,
    /// Integral correction `zeta` [m] and its rate.
    zeta: f64,
    zeta_rate: f64,
    /// Pitch angle of the level trim at `u_ref` (look-ahead feed-forward).
    theta_trim: f64,
    last_refs: References,
    depth_active: bool,
    breaches: u32,
    /// Whether `u` / `z` were missing at the last [`Controller::fill_missing`].
    u_missing: bool,
    z_missing: bool,
    /// A funnel to re-arm at the next command: a measurement came back.
    rearm_speed: bool,
    rearm_depth: bool,
    out: Output,
}

/// Level-flight trim at `u` as an operating point; level and at rest when
/// no trim exists (e.g. `u` below the depth-control threshold).
fn operating_point(model: &InternalModel, u: f64, u_min: f64) -> OperatingPoint {
    let u_design = u.max(u_min);
    match level_trim(model.vehicle(), u_design, 0.0, 0.0) {
        Ok(t) if t.theta.abs() < 1.0 => OperatingPoint {
            u: u_design,
            w: t.w,
            theta: t.theta,
            delta: t.delta,
        },
        _ => OperatingPoint {
            u: u_design,
            w: 0.0,
            theta: 0.0,
            delta: 0.0,
        },
    }
}

fn observer_gain(
    model: &InternalModel,
    p: &ControllerParams,
    op: OperatingPoint,
) -> Result<Vector4<f64>, ControlError> {
    let k = reconstruction_gain(model, op, p.design_step, p.observer.q, p.observer.r)
        .map_err(ControlError::Observer)?;
    // Continuous-time injection gain: K per design step.
    Ok(k / p.design_step)
}

impl Controller {
    /// A controller for the first communication point: observer at the
    /// measured `u`, `z`, level and at rest; reference shaper at the measured
    /// depth; funnels armed at the first [`Controller::command`].
    pub fn new(
        p: ControllerParams,
        m: &Measurements,
        r: &References,
    ) -> Result<Controller, ControlError> {
        let model = InternalModel::new(p.vehicle).map_err(ControlError::Model)?;
        let op = operating_point(&model, r.u, p.u_min);
        let gain = observer_gain(&model, &p, op)?;
        let mut observer = Observer::new(p.observer, gain, m.z, m.u);
        if p.use_attitude_sensor {
            observer.use_attitude(m.u, m.theta, m.q);
        }
        let shaper = p.shaper.map(|s| Shaper::new(s, m.z));
        Ok(Controller {
            speed_funnel: Funnel::armed(p.speed.funnel, 0.0, 0.0, p.arm_margin),
            depth_funnel: Funnel::armed(p.depth.funnel, 0.0, 0.0, p.arm_margin),
            armed: false,
            shaper,
            zeta: 0.0,
            zeta_rate: 0.0,
            theta_trim: op.theta,
            last_refs: *r,
            depth_active: false,
            breaches: 0,
            u_missing: false,
            z_missing: false,
            rearm_speed: false,
            rearm_depth: false,
            out: Output::default(),
            model,
            observer,
            p,
        })
    }

    /// Largest number of observer substeps one step may take.
    pub const MAX_SUBSTEPS: f64 = 1e7;

    /// Whether a step of length `h` can be computed (the observer integrates
    /// with substeps of at most `max_substep`); checked before anything
    /// changes, so a refused step leaves the controller as it was.
    pub fn check_step(&self, h: f64) -> Result<(), String> {
        let needed = (h / self.p.observer.max_substep).ceil();
        if needed.is_nan() || needed > Self::MAX_SUBSTEPS {
            return Err(format!(
                "step size {h:e} s needs {needed:e} observer substeps, more than {:e}",
                Self::MAX_SUBSTEPS
            ));
        }
        if let Some(shaper) = &self.shaper {
            let needed = shaper.substeps(h);
            if needed.is_nan() || needed > Self::MAX_SUBSTEPS {
                return Err(format!(
                    "step size {h:e} s needs {needed:e} reference-shaper substeps \
                     (shaper_bandwidth {:e} rad/s), more than {:e}",
                    self.p.shaper.map_or(f64::NAN, |s| s.omega),
                    Self::MAX_SUBSTEPS
                ));
            }
        }
        Ok(())
    }

    /// The settings.
    pub fn params(&self) -> &ControllerParams {
        &self.p
    }

    /// The observer.
    pub fn observer(&self) -> &Observer {
        &self.observer
    }

    /// The last output.
    pub fn output(&self) -> Output {
        self.out
    }

    /// Transform with breach handling: an error at or beyond the boundary
    /// re-arms the funnel around it and counts a breach.
    fn transformed(
        funnel: &mut Funnel,
        breaches: &mut u32,
        t: f64,
        e: f64,
        e_dot: f64,
        margin: f64,
    ) -> Transformed {
        if let Some(tr) = transform(e, e_dot, funnel.eval(t)) {
            return tr;
        }
        *breaches = breaches.saturating_add(1);
        funnel.arm(t, e, margin);
        // After arming |e| <= margin F < F.
        transform(e, e_dot, funnel.eval(t)).unwrap_or(Transformed {
            sigma: 0.0,
            phi: 1.0,
            sigma_dot: 0.0,
            phi_dot: 0.0,
            gamma: 0.0,
            f_phi: 1.0,
            proximity: 0.0,
        })
    }

    /// The commands for `[t, t + h]` from the measurements and references at
    /// `t`. Does not advance the observer (see [`Controller::propagate`]).
    pub fn command(&mut self, t: f64, h: f64, m: &Measurements, r: &References) -> Output {
        let p = self.p;
        // Speed-reference steps: re-arm, re-trim, re-design the observer gain.
        let u_jump = (r.u - self.last_refs.u - h * r.u_dot).abs() > p.rearm_threshold_u;
        if u_jump || self.rearm_speed {
            self.speed_funnel.arm(t, m.u - r.u, p.arm_margin);
        }
        self.rearm_speed = false;
        if u_jump {
            let op = operating_point(&self.model, r.u, p.u_min);
            self.theta_trim = op.theta;
            if let Ok(gain) = observer_gain(&self.model, &p, op) {
                self.observer.set_gain(gain);
            }
        }
        let z_jump = (r.z - self.last_refs.z - 0.5 * h * (r.z_dot + self.last_refs.z_dot)).abs()
            > p.rearm_threshold_z;
        self.last_refs = *r;

        if p.use_attitude_sensor {
            self.observer.use_attitude(m.u, m.theta, m.q);
        }
        let (w, q, theta) = self.observer.attitude();
        let z_dot_hat = self.observer.z_dot();
        let (s_th, c_th) = theta.sin_cos();
        let u_drift = if p.compensate_drift {
            self.observer.u_drift()
        } else {
            0.0
        };
        let z_drift = if p.compensate_drift {
            self.observer.z_drift()
        } else {
            0.0
        };

        // ---- reference ------------------------------------------------------
        let reference = match &self.shaper {
            Some(s) => s.value(),
            None => ShapedReference {
                z: r.z,
                z_dot: r.z_dot,
                z_ddot: r.z_ddot,
                z_dddot: 0.0,
            },
        };

        // ---- depth law (eq. 54-67, corrected) -------------------------------
        let d = p.depth;
        let l = d.lookahead;
        let u_eff = m.u.max(p.u_min);
        let in_band = (m.z - reference.z).abs() < d.integral_band;
        self.zeta_rate = if in_band {
            -d.integral_gain * (m.z - reference.z)
        } else {
            0.0
        };
        let zeta_acc = if in_band {
            -d.integral_gain * (z_dot_hat - reference.z_dot)
        } else {
            0.0
        };
        // Look-ahead output with trim feed-forward and integral correction.
        let y = m.z - l * (s_th - self.theta_trim.sin()) - self.zeta;
        let y_dot = z_dot_hat - l * c_th * q - self.zeta_rate;
        // Its reference: the point l ahead on the reference path.
        let y_d = reference.z + l / u_eff * reference.z_dot;
        let y_d_dot = reference.z_dot + l / u_eff * reference.z_ddot;
        let y_d_ddot = reference.z_ddot + l / u_eff * reference.z_dddot;
        let e_z = y - y_d;
        let e_z_dot = y_dot - y_d_dot;

        let active = m.u >= p.u_min;
        // Re-arm the depth funnel when the error jumps for a reason the
        // funnel cannot contain: first command, depth control engaging, an
        // unshaped reference step, a speed-reference step (the trim
        // feed-forward `theta_trim` in `y` changes), a depth measurement
        // returning after a dropout.
        if !self.armed
            || (active && !self.depth_active)
            || (z_jump && self.shaper.is_none())
            || u_jump
            || self.rearm_depth
        {
            self.depth_funnel.arm(t, e_z, p.arm_margin);
        }
        self.rearm_depth = false;
        if !self.armed {
            self.speed_funnel.arm(t, m.u - r.u, p.arm_margin);
            self.armed = true;
        }
        self.depth_active = active;

        let tz = Self::transformed(
            &mut self.depth_funnel,
            &mut self.breaches,
            t,
            e_z,
            e_z_dot,
            p.arm_margin,
        );
        let fz = self.depth_funnel.eval(t).f;
        let s2 = tz.sigma_dot + d.alpha * tz.sigma;
        let c2 = p.law.gain(d.k, fz, tz.phi);
        let s2_dot = reach(s2, c2, d.rho, h, p.kappa);
        // s2' = F Phi (y'' - y_d'') + Gamma + alpha sigma'  (eq. 62-63)
        let y_ddot_cmd = y_d_ddot + (s2_dot - tz.gamma - d.alpha * tz.sigma_dot) / tz.f_phi;
        let hp = self.model.heave_pitch(m.u, w, q, theta);
        let f_q = hp.f_q + self.observer.pitch_bias();
        let u_dot = self.model.f_u(m.u, w, q, theta, self.out.delta)
            + self.model.g_u() * self.out.f_p
            + u_drift;
        let z_ddot_free = z_ddot(m.u, u_dot, w, hp.f_w, q, theta) + z_drift;
        // y'' = f_y + g_y delta (eq. 54-55 for the look-ahead output)
        let f_y = z_ddot_free - l * (c_th * f_q - s_th * q * q) - zeta_acc;
        let g_y = c_th * (hp.g_w - l * hp.g_q);
        let delta = if active && g_y.abs() > 1e-9 {
            ((y_ddot_cmd - f_y) / g_y).clamp(-p.limits.delta_max, p.limits.delta_max)
        } else {
            0.0
        };
        let delta = if delta.is_finite() { delta } else { 0.0 };

        // ---- speed law (eq. 25-40, corrected) -------------------------------
        let sp = p.speed;
        let e_u = m.u - r.u;
        let tu = Self::transformed(
            &mut self.speed_funnel,
            &mut self.breaches,
            t,
            e_u,
            0.0,
            p.arm_margin,
        );
        let fu = self.speed_funnel.eval(t);
        let c1 = p.law.gain(sp.k, fu.f, tu.phi);
        let s0 = tu.sigma;
        let s0_dot = reach(s0, c1, sp.rho, h, p.kappa);
        // S0' = F Phi sigma' - F' Phi sigma (eq. 36)  =>  sigma'_cmd
        let sigma_dot_cmd = fu.fd / fu.f * e_u + s0_dot / tu.f_phi;
        let f_u = self.model.f_u(m.u, w, q, theta, delta) + u_drift;
        // eq. (40) with + u_d' (printed with the wrong sign)
        let f_p = ((sigma_dot_cmd + r.u_dot - f_u) / self.model.g_u())
            .clamp(p.limits.f_p_min, p.limits.f_p_max);
        let f_p = if f_p.is_finite() { f_p } else { 0.0 };

        self.out = Output {
            f_p,
            delta,
            w_hat: w,
            q_hat: q,
            theta_hat: theta,
            z_dot_hat,
            z_d: reference.z,
            e_u,
            funnel_u: fu.f,
            e_z,
            funnel_z: fz,
            depth_active: active,
            breaches: self.breaches,
        };
        self.out
    }

    /// The measurements with a missing one (sensor dropout) replaced by the
    /// observer's prediction: `u` by the speed observer's `u`, `z` by the
    /// depth observer's `z` (both propagated to now by the last step).
    ///
    /// Feeding the observer its own prediction makes its correction terms
    /// `e_u = u - u_hat` and `e_z = z - z_hat` zero, so during a dropout it
    /// integrates the internal model with the commands applied, and the
    /// laws act on the estimates. The paper assumes continuous measurements
    /// and is silent on dropouts; this is the usual open-loop prediction of
    /// a state observer. When a measurement returns, the tracking error
    /// jumps by the prediction error, which the funnel never promised to
    /// contain: the funnel of that loop is re-armed around the new error
    /// (as for a reference step, not counted as a breach), and the
    /// super-twisting terms pull the estimate back in finite time.
    pub fn fill_missing(&mut self, m: &Measurements, u_valid: bool, z_valid: bool) -> Measurements {
        self.rearm_speed |= self.u_missing && u_valid;
        self.rearm_depth |= self.z_missing && z_valid;
        self.u_missing = !u_valid;
        self.z_missing = !z_valid;
        Measurements {
            u: if u_valid { m.u } else { self.observer.u[0] },
            z: if z_valid { m.z } else { self.observer.z[0] },
            ..*m
        }
    }

    /// Advance the observer, the integral and the reference shaper over
    /// `[t, t + h]` with the last commands held.
    pub fn propagate(&mut self, m: &Measurements, r: &References, h: f64) {
        let (delta, f_p) = (self.out.delta, self.out.f_p);
        self.observer
            .propagate(&self.model, m.u, m.z, delta, f_p, h);
        if !self.observer.is_finite() {
            // Cannot happen with finite inputs and a valid model; never let a
            // NaN reach the outputs.
            self.observer = Observer::new(self.p.observer, self.observer.gain(), m.z, m.u);
        }
        let limit = self.p.depth.integral_limit;
        self.zeta = (self.zeta + h * self.zeta_rate).clamp(-limit, limit);
        if let Some(s) = self.shaper.as_mut() {
            s.advance(r.z, h);
        }
    }

    /// [`Controller::command`] then [`Controller::propagate`]. The returned
    /// output holds the commands for `[t, t + h]`, the errors and funnel
    /// widths they were computed from (at `t`), and the estimates propagated
    /// to `t + h`.
    pub fn step(&mut self, t: f64, h: f64, m: &Measurements, r: &References) -> Output {
        self.command(t, h, m, r);
        self.propagate(m, r, h);
        let (w, q, theta) = self.observer.attitude();
        self.out.w_hat = w;
        self.out.q_hat = q;
        self.out.theta_hat = theta;
        self.out.z_dot_hat = self.observer.z_dot();
        self.out
    }
}
