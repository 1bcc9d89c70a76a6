//! The AuvController: the funnel-based NTSM speed law (eq. 25-40) and depth
//! law (eq. 54-67), corrected as documented in `docs/controller.md`, fed by
//! the extended state estimator of [`crate::estimator`].
//!
//! The controller is discrete-time at the communication step: at `t_k` it
//! reads the measurements and references, computes `delta` first (because
//! `f_u` contains `delta`) and then `F_P`, holds both over `[t_k, t_k + h]`
//! and predicts the estimator over that interval.

use auv_dynamics::{ParamError, level_trim};

use crate::estimator::{Commands, DesignPoint, Estimator, EstimatorError, Ix, Start, Vector};
use crate::events::ControllerEvent;
use crate::funnel::{Funnel, FunnelShape, Transformed, transform};
use crate::model::{InternalModel, z_ddot_at};
use crate::reaching::reach_with_layer;
use crate::reference::{ShapedReference, Shaper};

pub use crate::params::{ControllerParams, DepthParams, Limits, Resolution, SpeedParams};

impl Default for ControllerParams {
    fn default() -> Self {
        ControllerParams::DEFAULT
    }
}

/// Measured values at a communication point.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Measurements {
    /// Forward speed `u` [m/s].
    pub u: f64,
    /// Depth `z` [m].
    pub z: f64,
    /// Pitch angle [rad] (used only with an attitude sensor).
    pub theta: f64,
    /// Pitch rate [rad/s] (used only with an attitude sensor).
    pub q: f64,
    /// Whether `u` holds a measurement (false: a dropout, `u` is ignored).
    pub u_valid: bool,
    /// Whether `z` holds a measurement.
    pub z_valid: bool,
}

impl Measurements {
    /// Valid measurements of `u`, `z`, `theta`, `q`.
    pub fn new(u: f64, z: f64, theta: f64, q: f64) -> Measurements {
        Measurements {
            u,
            z,
            theta,
            q,
            u_valid: true,
            z_valid: true,
        }
    }

    /// The values per [`Sensor`], `None` where invalid.
    fn values(&self) -> [Option<f64>; 4] {
        [
            self.z_valid.then_some(self.z),
            self.u_valid.then_some(self.u),
            Some(self.theta),
            Some(self.q),
        ]
    }
}

impl Default for Measurements {
    fn default() -> Self {
        Measurements::new(0.0, 0.0, 0.0, 0.0)
    }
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
    /// Estimated forward speed [m/s].
    pub u_hat: f64,
    /// Estimated depth [m].
    pub z_hat: f64,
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
    /// Recoveries so far ([`ControllerEvent::is_recovery`]).
    pub recoveries: u32,
}

/// Why a communication step cannot be taken (checked before anything
/// changes).
#[derive(Clone, Debug, PartialEq)]
pub enum StepSizeError {
    /// The estimator's prediction would need too many substeps.
    EstimatorSubsteps {
        /// The step [s].
        h: f64,
        /// Substeps it needs.
        needed: f64,
    },
    /// The estimator's history cannot hold the latency at this step.
    Estimator(EstimatorError),
    /// The reference shaper would need too many substeps.
    ShaperSubsteps {
        /// The step [s].
        h: f64,
        /// Substeps it needs.
        needed: f64,
        /// The shaper's bandwidth [rad/s].
        omega: f64,
    },
}

impl std::fmt::Display for StepSizeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let max = Controller::MAX_SUBSTEPS;
        match self {
            StepSizeError::EstimatorSubsteps { h, needed } => write!(
                f,
                "step size {h:e} s needs {needed:e} estimator substeps, more than {max:e}"
            ),
            StepSizeError::Estimator(e) => write!(f, "{e}"),
            StepSizeError::ShaperSubsteps { h, needed, omega } => write!(
                f,
                "step size {h:e} s needs {needed:e} reference-shaper substeps \
                 (shaper_bandwidth {omega:e} rad/s), more than {max:e}"
            ),
        }
    }
}

impl std::error::Error for StepSizeError {}

/// Why a controller cannot be built.
#[derive(Clone, Debug, PartialEq)]
pub enum ControlError {
    /// The internal model's parameters are invalid.
    Model(ParamError),
    /// The estimator cannot be designed.
    Estimator(EstimatorError),
}

impl std::fmt::Display for ControlError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ControlError::Model(e) => write!(f, "internal model: {e}"),
            ControlError::Estimator(e) => write!(f, "estimator: {e}"),
        }
    }
}

impl std::error::Error for ControlError {}

/// The controller's state.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Controller {
    p: ControllerParams,
    model: InternalModel,
    estimator: Estimator,
    /// Boundary-layer half-widths in the error's units: depth on
    /// `e' + alpha e` [m/s], speed on `e_u` [m/s].
    layer_z: f64,
    layer_u: f64,
    /// The fin filter's bandwidth and the speed loop's reaching gain for
    /// these sensors ([`fin_bandwidth`], [`speed_gain`]).
    fin_omega: f64,
    speed_k: f64,
    /// The bandwidth of the speed law's surge-disturbance filter
    /// ([`disturbance_bandwidth`]) and its state [m/s^2].
    d_u_omega: f64,
    d_u_law: f64,
    speed_funnel: Funnel,
    depth_funnel: Funnel,
    armed: bool,
    shaper: Option<Shaper>,
    /// Integral correction `zeta` [m] and its rate.
    zeta: f64,
    zeta_rate: f64,
    /// Pitch angle of the level trim at `u_ref` (look-ahead feed-forward)
    /// and its sine.
    theta_trim: f64,
    sin_theta_trim: f64,
    last_refs: References,
    depth_active: bool,
    breaches: u32,
    /// Whether `u` / `z` were missing at the last command.
    u_missing: bool,
    z_missing: bool,
    /// The measurements of the last command.
    last_measurements: Measurements,
    /// A funnel to re-arm at the next command: a measurement came back.
    rearm_speed: bool,
    rearm_depth: bool,
    out: Output,
    /// Events since the last [`Controller::take_events`].
    events: Vec<ControllerEvent>,
    recoveries: u32,
}

/// What [`Controller::reference_step`] found at this command.
struct ReferenceStep {
    /// The depth reference the loop tracks (shaped, or `z_ref`).
    reference: ShapedReference,
    /// `u_ref` jumped.
    u_jump: bool,
    /// `z_ref` jumped.
    z_jump: bool,
    /// The first command (nothing armed yet).
    first: bool,
}

/// The estimate the laws act on.
struct Estimate {
    u: f64,
    w: f64,
    q: f64,
    theta: f64,
    /// `(sin theta, cos theta)`, once for every law that needs them.
    trig: (f64, f64),
    z: f64,
    z_dot: f64,
    /// Lumped accelerations fed forward (0 without `compensate_drift`).
    d_u: f64,
    d_w: f64,
    d_q: f64,
}

/// The depth law's result.
struct DepthCommand {
    /// Applied (filtered) fin [rad].
    delta: f64,
    /// Look-ahead error [m] and its funnel width [m].
    e_z: f64,
    funnel: f64,
    /// Depth control engaged.
    active: bool,
}

/// The speed law's result.
struct SpeedCommand {
    /// Thrust [N].
    f_p: f64,
    /// Speed error [m/s] and its funnel width [m/s].
    e_u: f64,
    funnel: f64,
}

/// The level-flight trim at `u_ref` (at least `u_min`) as the estimator's
/// design point and commands, and its pitch angle; level and at rest, with
/// [`ControllerEvent::NoTrim`], when no trim exists.
fn operating_point(
    model: &InternalModel,
    u: f64,
    u_min: f64,
) -> (Vector, Commands, f64, Option<ControllerEvent>) {
    let u_design = u.max(u_min);
    let mut x = Vector::zeros();
    x[Ix::U as usize] = u_design;
    match level_trim(model.vehicle(), u_design, 0.0, 0.0) {
        Ok(t) if t.theta.abs() < 1.0 => {
            x[Ix::W as usize] = t.w;
            x[Ix::Theta as usize] = t.theta;
            let c = Commands {
                delta: t.delta,
                f_p: t.f_p,
            };
            (x, c, t.theta, None)
        }
        _ => (
            x,
            Commands::default(),
            0.0,
            Some(ControllerEvent::NoTrim { u: u_design }),
        ),
    }
}

/// The fin filter's bandwidth [rad/s] (§8): `fin_bandwidth` for sampled
/// sensors; none with exact measurements (`ideal_sensors`, or every setting
/// of the used channels 0), which make no sample jumps for it to spread,
/// and where its 50 ms lag is what made the weakest fins of the Monte-Carlo
/// campaign oscillate.
fn fin_bandwidth(p: &ControllerParams) -> f64 {
    if p.estimator.exact() {
        0.0
    } else {
        p.fin_bandwidth
    }
}

/// The speed loop's reaching gain (eq. 39, §11): `k_u` for sampled
/// sensors, whose noise it keeps from the thrust; `k_u_exact` with exact
/// measurements (`ideal_sensors`, or every setting of the used channels
/// 0), where only the thrust bounds it (the paper's transient).
fn speed_gain(p: &ControllerParams) -> f64 {
    if p.estimator.exact() {
        p.speed.k_exact
    } else {
        p.speed.k
    }
}

/// The bandwidth [rad/s] of the first-order filter through which the speed
/// law takes the surge-disturbance estimate `d_u` (eq. 40, §8): none for
/// sampled sensors; [`EXACT_DISTURBANCE_BANDWIDTH`] with exact
/// measurements, whose estimate follows every communication step, so that
/// the extra steps of delay of a Jacobi master's four-FMU chain
/// (controller, thruster, plant, sensor) do not turn it into a
/// step-to-step oscillation of the thrust.
fn disturbance_bandwidth(p: &ControllerParams) -> f64 {
    if p.estimator.exact() {
        EXACT_DISTURBANCE_BANDWIDTH
    } else {
        0.0
    }
}

/// [`disturbance_bandwidth`] with exact measurements [rad/s]: five times
/// the speed loop's bandwidth (its phase at 2 rad/s moved by 11 deg).
/// Measured (docs/controller.md §8): 20 rad/s still lets a Jacobi chain
/// with a 0.2 s thruster hunt (thrust command's deviation 7.5 N), 10 rad/s
/// does not (0.01 N), and moves the paper scenarios' speed settling by at
/// most 0.03 s.
pub const EXACT_DISTURBANCE_BANDWIDTH: f64 = 10.0;

/// The fin command after the first-order filter of bandwidth `omega`
/// [rad/s] (exact for a command held over the step; `omega <= 0`: none).
fn fin_filter(previous: f64, command: f64, omega: f64, h: f64) -> f64 {
    if omega > 0.0 {
        previous + (command - previous) * -(-omega * h).exp_m1()
    } else {
        command
    }
}

/// Seconds of the covariance recursion run at initialisation to find the
/// estimator's stationary resolution.
pub const RESOLUTION_RUN_IN: f64 = 30.0;

/// Rows of the linearised look-ahead error `y = z - l sin(theta)`, of the
/// depth law's `y' + alpha y` (`y' = -u sin(theta) + w cos(theta) - l
/// cos(theta) q`) and of the speed error, at the design point `op`.
fn resolution_rows(op: &Vector, l: f64, alpha: f64) -> [Vector; 3] {
    let (u, w, th) = (
        op[Ix::U as usize],
        op[Ix::W as usize],
        op[Ix::Theta as usize],
    );
    let (s, c) = th.sin_cos();
    let mut y = Vector::zeros();
    y[Ix::Z as usize] = 1.0;
    y[Ix::Theta as usize] = -l * c;
    let mut y_dot = Vector::zeros();
    y_dot[Ix::U as usize] = -s;
    y_dot[Ix::W as usize] = c;
    y_dot[Ix::Q as usize] = -l * c;
    y_dot[Ix::Theta as usize] = -u * c - w * s;
    let mut e_u = Vector::zeros();
    e_u[Ix::U as usize] = 1.0;
    [y, y_dot + y * alpha, e_u]
}

impl Controller {
    /// A controller for the first communication point `t0`: estimator at
    /// the measured `u`, `z`, level and at rest; reference shaper at the
    /// measured depth; funnels floored at what the estimate resolves and
    /// armed at the first [`Controller::command`].
    pub fn new(
        p: ControllerParams,
        m: &Measurements,
        r: &References,
        t0: f64,
    ) -> Result<Controller, ControlError> {
        let model = InternalModel::new(p.vehicle).map_err(ControlError::Model)?;
        let (op, c, theta_trim, no_trim) = operating_point(&model, r.u, p.u_min);
        let design = DesignPoint { x: op, commands: c };
        let start = Start { t0, z: m.z, u: m.u };
        let estimator = Estimator::new(p.estimator, &model, design, p.design_step, start)
            .map_err(ControlError::Estimator)?;
        let rows = resolution_rows(&op, p.depth.lookahead, p.depth.alpha);
        let [std_y, std_s, std_u] =
            estimator.stationary_std(&rows, p.design_step, RESOLUTION_RUN_IN);
        let res = p.resolution;
        let floored = |shape: FunnelShape, std: f64| FunnelShape {
            gamma_inf: shape.gamma_inf.max(res.funnel_sigma * std),
            ..shape
        };
        let depth_shape = floored(p.depth.funnel, std_y);
        let speed_shape = floored(p.speed.funnel, std_u);
        let shaping = p.shape_reference && p.shaper.omega > 0.0;
        let shaper = shaping.then(|| Shaper::new(p.shaper, m.z));
        Ok(Controller {
            speed_funnel: Funnel::armed(speed_shape, t0, 0.0, p.arm_margin),
            depth_funnel: Funnel::armed(depth_shape, t0, 0.0, p.arm_margin),
            layer_z: res.layer_sigma * std_s,
            layer_u: res.layer_sigma * std_u,
            fin_omega: fin_bandwidth(&p),
            speed_k: speed_gain(&p),
            d_u_omega: disturbance_bandwidth(&p),
            d_u_law: 0.0,
            armed: false,
            shaper,
            zeta: 0.0,
            zeta_rate: 0.0,
            theta_trim,
            sin_theta_trim: theta_trim.sin(),
            last_refs: *r,
            depth_active: false,
            breaches: 0,
            u_missing: false,
            z_missing: false,
            rearm_speed: false,
            rearm_depth: false,
            last_measurements: *m,
            out: Output::default(),
            events: no_trim.into_iter().collect(),
            recoveries: u32::from(no_trim.is_some()),
            model,
            estimator,
            p,
        })
    }

    /// Largest number of estimator substeps one step may take.
    pub const MAX_SUBSTEPS: f64 = 1e7;

    /// Whether a step of length `h` can be computed (the estimator's
    /// substeps and latency history, the reference shaper's substeps);
    /// checked before anything changes, so a refused step leaves the
    /// controller as it was.
    pub fn check_step(&self, h: f64) -> Result<(), StepSizeError> {
        let needed = (h / self.p.estimator.max_substep).ceil();
        if needed.is_nan() || needed > Self::MAX_SUBSTEPS {
            return Err(StepSizeError::EstimatorSubsteps { h, needed });
        }
        self.estimator
            .check_step(h)
            .map_err(StepSizeError::Estimator)?;
        if let Some(shaper) = &self.shaper {
            let needed = shaper.substeps(h);
            if needed.is_nan() || needed > Self::MAX_SUBSTEPS {
                return Err(StepSizeError::ShaperSubsteps {
                    h,
                    needed,
                    omega: self.p.shaper.omega,
                });
            }
        }
        Ok(())
    }

    /// The settings.
    pub fn params(&self) -> &ControllerParams {
        &self.p
    }

    /// The estimator.
    pub fn estimator(&self) -> &Estimator {
        &self.estimator
    }

    /// The funnel shapes in use (depth, speed): the parameters' with the
    /// floors raised to what the estimate resolves.
    pub fn funnel_shapes(&self) -> (FunnelShape, FunnelShape) {
        (self.depth_funnel.shape(), self.speed_funnel.shape())
    }

    /// The boundary-layer half-widths in use: depth on `e' + alpha e`
    /// [m/s], speed on `e_u` [m/s].
    pub fn layers(&self) -> (f64, f64) {
        (self.layer_z, self.layer_u)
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
    /// `t`: the estimator takes the samples that are new at `t`
    /// ([`Controller::take_measurements`]), the references' steps re-arm
    /// what they must ([`Controller::reference_step`]), then the depth law
    /// (eq. 54-67, [`Controller::depth_law`]) and the speed law (eq. 25-40,
    /// [`Controller::speed_law`]) act on the estimate. Does not advance the
    /// estimator (see [`Controller::propagate`]).
    pub fn command(&mut self, t: f64, h: f64, m: &Measurements, r: &References) -> Output {
        self.take_measurements(t, m);
        let step = self.reference_step(t, h, r);
        let est = self.estimate();
        let depth = self.depth_law(t, h, &est, &step);
        let speed = self.speed_law(t, h, &est, r, depth.delta);
        self.out = Output {
            f_p: speed.f_p,
            delta: depth.delta,
            w_hat: est.w,
            q_hat: est.q,
            theta_hat: est.theta,
            z_dot_hat: est.z_dot,
            u_hat: est.u,
            z_hat: est.z,
            z_d: step.reference.z,
            e_u: speed.e_u,
            funnel_u: speed.funnel,
            e_z: depth.e_z,
            funnel_z: depth.funnel,
            depth_active: depth.active,
            breaches: self.breaches,
            recoveries: self.recoveries,
        };
        self.out
    }

    /// The samples new at `t` into the estimator (eq. 10-17, rebuilt: §3),
    /// with the funnels of a loop without its measurement marked for
    /// re-arming (§9.1), the restart of a non-finite estimate, and the
    /// restart when depth control engages (§3).
    fn take_measurements(&mut self, t: f64, m: &Measurements) {
        // A loop without its measurement has no error it could promise to
        // keep in a funnel: its funnel is re-armed at every step of the
        // dropout and when the measurement returns (no breach is counted).
        self.rearm_speed |= self.u_missing || !m.u_valid;
        self.rearm_depth |= self.z_missing || !m.z_valid;
        self.u_missing = !m.u_valid;
        self.z_missing = !m.z_valid;
        self.estimator.update(&self.model, t, m.values());
        self.last_measurements = *m;
        if !self.estimator.is_finite() {
            // As in `propagate`: restart at the measurements.
            self.restart_at(*m);
            self.estimator.update(&self.model, t, m.values());
            self.record(ControllerEvent::EstimatorRestarted {
                after_prediction: false,
            });
        }
        // Depth control engaging (the speed reached `u_min` after the first
        // command): below `u_min` the fin has no authority and the pitch
        // states are not observable from depth, so what the estimate holds
        // there (e.g. after a master's zero inputs before its first
        // exchange) is not trusted; it starts again, level, at the measured
        // depth and speed (docs/controller.md §3).
        let u_min = self.p.u_min;
        if self.armed && !self.depth_active && self.estimator.state()[Ix::U as usize] >= u_min {
            self.restart_at(*m);
            self.estimator.update(&self.model, t, m.values());
            self.record(ControllerEvent::DepthEngaged);
        }
    }

    /// The reference at `t` and what its steps re-arm (§7, §9.1): a jump of
    /// `u_ref` re-arms the speed funnel, re-trims and re-linearises the
    /// estimator; the first command and a measurement back from a dropout
    /// arm the speed funnel.
    fn reference_step(&mut self, t: f64, h: f64, r: &References) -> ReferenceStep {
        let p = self.p;
        let u_jump = (r.u - self.last_refs.u - h * r.u_dot).abs() > p.rearm_threshold_u;
        let u = self.estimator.state()[Ix::U as usize];
        if u_jump || self.rearm_speed {
            self.speed_funnel.arm(t, u - r.u, p.arm_margin);
        }
        self.rearm_speed = false;
        if u_jump {
            let (op, c, theta_trim, no_trim) = operating_point(&self.model, r.u, p.u_min);
            self.theta_trim = theta_trim;
            self.sin_theta_trim = theta_trim.sin();
            if let Some(e) = no_trim {
                self.record(e);
            }
            self.estimator.redesign(&self.model, &op, c);
        }
        let z_jump = (r.z - self.last_refs.z - 0.5 * h * (r.z_dot + self.last_refs.z_dot)).abs()
            > p.rearm_threshold_z;
        self.last_refs = *r;
        let reference = match &self.shaper {
            Some(s) => s.value(),
            None => ShapedReference {
                z: r.z,
                z_dot: r.z_dot,
                z_ddot: r.z_ddot,
                z_dddot: 0.0,
            },
        };
        ReferenceStep {
            reference,
            u_jump,
            z_jump,
            first: !self.armed,
        }
    }

    /// The estimate the laws act on, with the lumped disturbances as
    /// feed-forward (`compensate_drift`).
    fn estimate(&self) -> Estimate {
        let x = *self.estimator.state();
        let (d_u, d_w, d_q) = if self.p.compensate_drift {
            self.estimator.disturbance()
        } else {
            (0.0, 0.0, 0.0)
        };
        Estimate {
            u: x[0],
            w: x[1],
            q: x[2],
            theta: x[3],
            trig: x[3].sin_cos(),
            z: x[4],
            z_dot: self.estimator.z_dot(),
            d_u,
            d_w,
            d_q,
        }
    }

    /// The depth law (eq. 54-67, corrected; docs/controller.md §4-§6): the
    /// look-ahead output `y = z - l (sin θ - sin θ_trim) - ζ` (§4), its funnel
    /// transformation (eq. 56-61), the reaching law on `s_2` (eq. 66, §5) and
    /// the fin from `y'' = f_y + g_y δ` (eq. 54-55, 62-67), filtered (§8).
    fn depth_law(&mut self, t: f64, h: f64, est: &Estimate, step: &ReferenceStep) -> DepthCommand {
        let p = self.p;
        let &Estimate {
            u, w, q, theta, z, ..
        } = est;
        let reference = step.reference;
        let (s_th, c_th) = est.trig;
        let d = p.depth;
        let l = d.lookahead;
        let u_eff = u.max(p.u_min);
        let in_band = (z - reference.z).abs() < d.integral_band;
        self.zeta_rate = if in_band {
            -d.integral_gain * (z - reference.z)
        } else {
            0.0
        };
        let zeta_acc = if in_band {
            -d.integral_gain * (est.z_dot - reference.z_dot)
        } else {
            0.0
        };
        // Look-ahead output with trim feed-forward and integral correction.
        let y = z - l * (s_th - self.sin_theta_trim) - self.zeta;
        let y_dot = est.z_dot - l * c_th * q - self.zeta_rate;
        // Its reference: the point l ahead on the reference path.
        let y_d = reference.z + l / u_eff * reference.z_dot;
        let y_d_dot = reference.z_dot + l / u_eff * reference.z_ddot;
        let y_d_ddot = reference.z_ddot + l / u_eff * reference.z_dddot;
        let e_z = y - y_d;
        let e_z_dot = y_dot - y_d_dot;

        let active = u >= p.u_min;
        // Re-arm the depth funnel when the error jumps for a reason the
        // funnel cannot contain: first command, depth control engaging, an
        // unshaped reference step, a speed-reference step (the trim
        // feed-forward `theta_trim` in `y` changes), a depth measurement
        // returning after a dropout.
        if step.first
            || (active && !self.depth_active)
            || (step.z_jump && self.shaper.is_none())
            || step.u_jump
            || self.rearm_depth
        {
            self.depth_funnel.arm(t, e_z, p.arm_margin);
        }
        self.rearm_depth = false;
        if step.first {
            self.speed_funnel.arm(t, u - self.last_refs.u, p.arm_margin);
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
        // The layer in S units at e = 0 (S = (e' + alpha e) / F there): fixed
        // in the funnel's own scale, so that near the boundary S leaves the
        // layer and the robust terminal law keeps its authority.
        let s2_dot = reach_with_layer(s2, c2, d.rho, h, p.kappa, self.layer_z / fz);
        // s2' = F Phi (y'' - y_d'') + Gamma + alpha sigma'  (eq. 62-63)
        let y_ddot_cmd = y_d_ddot + (s2_dot - tz.gamma - d.alpha * tz.sigma_dot) / tz.f_phi;
        let hp = self.model.heave_pitch_at(u, w, q, theta, est.trig);
        let f_q = hp.f_q + est.d_q;
        let u_dot = self.model.f_u_at(u, w, q, theta, self.out.delta, est.trig)
            + self.model.g_u() * self.out.f_p
            + est.d_u;
        let z_ddot_free = z_ddot_at(u, u_dot, w, hp.f_w + est.d_w, q, est.trig);
        // y'' = f_y + g_y delta (eq. 54-55 for the look-ahead output)
        let f_y = z_ddot_free - l * (c_th * f_q - s_th * q * q) - zeta_acc;
        let g_y = c_th * (hp.g_w - l * hp.g_q);
        let delta = if active && g_y.abs() > 1e-9 {
            ((y_ddot_cmd - f_y) / g_y).clamp(-p.limits.delta_max, p.limits.delta_max)
        } else {
            0.0
        };
        let delta = if delta.is_finite() {
            delta
        } else {
            self.record(ControllerEvent::NonFiniteFin);
            // What made it (an error far outside any funnel, e.g. after an
            // absurd sample) must not make the next one: the depth funnel
            // and the integral start again at the next command.
            self.rearm_depth = true;
            self.zeta = 0.0;
            0.0
        };
        DepthCommand {
            delta: fin_filter(self.out.delta, delta, self.fin_omega, h),
            e_z,
            funnel: fz,
            active,
        }
    }

    /// The speed law (eq. 25-40, corrected; docs/controller.md §5-§6): the
    /// funnel transformation of `σ = u - u_ref` (eq. 33-38), the reaching law
    /// on `S_0` (eq. 39, §5) and the thrust of eq. (40) with `+ u_ref'` and
    /// the fin `delta` this command gives.
    fn speed_law(
        &mut self,
        t: f64,
        h: f64,
        est: &Estimate,
        r: &References,
        delta: f64,
    ) -> SpeedCommand {
        let p = self.p;
        let sp = p.speed;
        let e_u = est.u - r.u;
        let tu = Self::transformed(
            &mut self.speed_funnel,
            &mut self.breaches,
            t,
            e_u,
            0.0,
            p.arm_margin,
        );
        let fu = self.speed_funnel.eval(t);
        let c1 = p.law.gain(self.speed_k, fu.f, tu.phi);
        let s0 = tu.sigma;
        let s0_dot = reach_with_layer(s0, c1, sp.rho, h, p.kappa, self.layer_u / fu.f);
        // S0' = F Phi sigma' - F' Phi sigma (eq. 36)  =>  sigma'_cmd
        let sigma_dot_cmd = fu.fd / fu.f * e_u + s0_dot / tu.f_phi;
        self.d_u_law = fin_filter(self.d_u_law, est.d_u, self.d_u_omega, h);
        let f_u = self
            .model
            .f_u_at(est.u, est.w, est.q, est.theta, delta, est.trig)
            + self.d_u_law;
        // eq. (40) with + u_d' (printed with the wrong sign)
        let f_p = ((sigma_dot_cmd + r.u_dot - f_u) / self.model.g_u())
            .clamp(p.limits.f_p_min, p.limits.f_p_max);
        let f_p = if f_p.is_finite() {
            f_p
        } else {
            self.record(ControllerEvent::NonFiniteThrust);
            self.rearm_speed = true;
            0.0
        };
        SpeedCommand {
            f_p,
            e_u,
            funnel: fu.f,
        }
    }

    /// Note `event` for [`Controller::take_events`] (and count a recovery).
    fn record(&mut self, event: ControllerEvent) {
        if event.is_recovery() {
            self.recoveries = self.recoveries.saturating_add(1);
        }
        self.events.push(event);
    }

    /// The events since the last call, oldest first.
    pub fn take_events(&mut self) -> Vec<ControllerEvent> {
        std::mem::take(&mut self.events)
    }

    /// Restart the estimate at the measurements (or the old estimate where
    /// they are missing or not finite; 0 where neither is), keeping the
    /// estimator's design and sample clocks.
    fn restart_at(&mut self, m: Measurements) {
        let x = *self.estimator.state();
        let pick = |valid: bool, measured: f64, estimate: f64| {
            [measured, estimate]
                .into_iter()
                .zip([valid, true])
                .find(|(v, ok)| *ok && v.is_finite())
                .map_or(0.0, |(v, _)| v)
        };
        let z = pick(m.z_valid, m.z, x[Ix::Z as usize]);
        let u = pick(m.u_valid, m.u, x[Ix::U as usize]);
        self.estimator.restart(z, u);
    }

    /// Advance the estimator, the integral and the reference shaper over
    /// `[t, t + h]` with the last commands held.
    pub fn propagate(&mut self, r: &References, h: f64) {
        let c = Commands {
            delta: self.out.delta,
            f_p: self.out.f_p,
        };
        self.estimator.propagate(&self.model, c, h);
        if !self.estimator.is_finite() {
            // Only for measurements at the edge of the floating-point range
            // (a finite model cannot otherwise overflow in a step): never
            // let a NaN reach the outputs; restart at the last measurements.
            self.restart_at(self.last_measurements);
            self.record(ControllerEvent::EstimatorRestarted {
                after_prediction: true,
            });
            self.out.recoveries = self.recoveries;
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
        self.propagate(r, h);
        let x = self.estimator.state();
        self.out.u_hat = x[Ix::U as usize];
        self.out.w_hat = x[Ix::W as usize];
        self.out.q_hat = x[Ix::Q as usize];
        self.out.theta_hat = x[Ix::Theta as usize];
        self.out.z_hat = x[Ix::Z as usize];
        self.out.z_dot_hat = self.estimator.z_dot();
        self.out
    }
}
