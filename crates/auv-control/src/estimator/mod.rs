//! The extended state estimator: the paper's "extended" observer (eq.
//! 10-17: estimate what is not measured, and the lumped disturbance) in a
//! form that works with real sensors. Derivation: `docs/controller.md` §3.
//!
//! A discrete extended Kalman filter at the communication step on thirteen
//! states ([`Ix`]): the vehicle's `(u, w, q, theta, z)` and the lumped
//! disturbance accelerations as extended states, a random walk per axis
//! (`d_u`, `b_w`, `b_q`: model error, buoyancy and trim errors), a
//! lightly damped oscillator for heave and for pitch (a narrow-band sea:
//! Fossen's linear wave model; off for a frequency of 0), and the relative
//! error `e` of the heave lift coefficient `Z_uw` (the model-error state,
//! [`lift_error_acceleration`]):
//!
//! ```text
//! u' = f_u + g_u F_P + d_u                    d_u' = n_u
//! w' = f_w + g_w delta + b_w + o_w1 + E_w e   b_w' = n_bw     o_w1' = o_w2,  o_w2' = -om_w^2 o_w1 - 2 zeta om_w o_w2 + n_ow
//! q' = f_q + g_q delta + b_q + o_q1 + E_q e   b_q' = n_bq     (the same for pitch)
//! theta' = q,   z' = -u sin(theta) + w cos(theta)             e' = n_e      (eq. 1)
//! ```
//!
//! with `f`, `g` the internal model of eq. (5)-(9). The states are
//! predicted through this nonlinear model ([`predict_state`]: Heun's
//! method, substeps of at most `max_substep`) with the commands actually
//! applied. The covariance is kept only at the steps a measurement belongs
//! to and predicted from one such step to the next through the Jacobian at
//! the estimate, held over pieces of at most [`COVARIANCE_PIECE`]
//! ([`crate::covariance::predict_covariance`]: the exact discrete
//! prediction, summed as the series of the Lyapunov equation's solution).
//!
//! Each measured signal ([`Channel`]: depth, speed and optionally pitch and
//! pitch rate, described by the same numbers as AuvDepthSensor's
//! parameters) is processed only at its own sample instants `t0 + k/rate`,
//! as the value of the state `latency` seconds earlier: the estimator keeps
//! the priors, measurements and commands of the last steps (and the
//! covariance at their covariance points), applies the measurement at the
//! step it belongs to and re-predicts to now (exact for a linear system;
//! the cost is one state prediction per step of latency, per sample).
//! Quantisation enters as white noise of variance `resolution^2 / 12`.

use std::collections::VecDeque;

use nalgebra::{SMatrix, SVector};

use crate::covariance::{Sparse, predict_covariance_in_place};
use crate::model::{InternalModel, z_dot};
use crate::numeric;

mod resolution;

/// Number of estimator states.
pub const N: usize = 13;
/// A state vector.
pub type Vector = SVector<f64, N>;
/// A state matrix.
pub type Matrix = SMatrix<f64, N, N>;

/// Index of each estimator state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(usize)]
pub enum Ix {
    /// Forward speed `u` [m/s].
    U = 0,
    /// Heave velocity `w` [m/s].
    W,
    /// Pitch rate `q` [rad/s].
    Q,
    /// Pitch angle `theta` [rad].
    Theta,
    /// Depth `z` [m].
    Z,
    /// Lumped surge acceleration `d_u` [m/s²] (random walk).
    Du,
    /// Lumped heave acceleration bias `b_w` [m/s²] (random walk).
    Bw,
    /// Lumped pitch acceleration bias `b_q` [rad/s²] (random walk).
    Bq,
    /// Heave oscillator, acceleration part [m/s²].
    Ow1,
    /// Heave oscillator, rate part [m/s³].
    Ow2,
    /// Pitch oscillator, acceleration part [rad/s²].
    Oq1,
    /// Pitch oscillator, rate part [rad/s³].
    Oq2,
    /// Relative error `e_Zuw` of the heave lift coefficient `Z_uw` (a slow
    /// random walk, `lift_error_walk`): the model-error state.
    Zuw,
}

/// One measured signal, described as AuvDepthSensor describes its channels
/// (the same parameter names): white noise, quantisation, sample rate,
/// latency.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Channel {
    /// Standard deviation of the white noise per sample.
    pub sigma: f64,
    /// Quantisation step (0: none).
    pub resolution: f64,
    /// Sample rate [Hz] (0: a new sample at every communication point).
    pub rate: f64,
    /// Delay from the true value to the measurement [s].
    pub latency: f64,
}

impl Channel {
    /// An exact measurement at every communication point.
    pub const EXACT: Channel = Channel {
        sigma: 0.0,
        resolution: 0.0,
        rate: 0.0,
        latency: 0.0,
    };

    /// Noise variance of one sample: `sigma^2 + resolution^2 / 12`
    /// (quantisation as uniform white noise), never below `floor^2`.
    pub fn variance(&self, floor: f64) -> f64 {
        (self.sigma * self.sigma + self.resolution * self.resolution / 12.0).max(floor * floor)
    }
}

/// Which signal a measurement is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Sensor {
    /// Depth `z` (pressure sensor).
    Depth = 0,
    /// Forward speed `u` (DVL).
    Speed = 1,
    /// Pitch angle `theta` (AHRS).
    Pitch = 2,
    /// Pitch rate `q` (AHRS).
    PitchRate = 3,
}

impl Sensor {
    /// Every sensor, in [`Sensor`] order.
    pub const ALL: [Sensor; 4] = [
        Sensor::Depth,
        Sensor::Speed,
        Sensor::Pitch,
        Sensor::PitchRate,
    ];

    /// The state the sensor measures.
    pub fn state(self) -> Ix {
        match self {
            Sensor::Depth => Ix::Z,
            Sensor::Speed => Ix::U,
            Sensor::Pitch => Ix::Theta,
            Sensor::PitchRate => Ix::Q,
        }
    }

    /// Smallest noise standard deviation assumed (a Kalman filter needs a
    /// positive measurement variance; also what `ideal_sensors` assumes).
    pub fn floor(self) -> f64 {
        match self {
            Sensor::Depth => 1e-4,     // 0.1 mm
            Sensor::Speed => 1e-4,     // 0.1 mm/s
            Sensor::Pitch => 1e-4,     // 0.006 deg
            Sensor::PitchRate => 1e-4, // 0.006 deg/s
        }
    }
}

pub use crate::params::{DisturbanceModel, EstimatorParams};

/// Correlation time [s] of the model-error noise of
/// [`DisturbanceModel::model_uncertainty`] (the vehicle's own time scale).
pub const UNCERTAINTY_CORRELATION: f64 = 1.0;

impl EstimatorParams {
    /// The channel of `sensor` as the estimator uses it.
    pub fn channel(&self, sensor: Sensor) -> Channel {
        if self.ideal {
            Channel::EXACT
        } else {
            self.channels[sensor as usize]
        }
    }

    /// Whether every used channel is exact at every communication point:
    /// `ideal`, or every setting of each used channel 0 (the same thing
    /// said parameter by parameter, as an SSP with Real values only says it).
    pub fn exact(&self) -> bool {
        Sensor::ALL
            .iter()
            .filter(|s| self.uses(**s))
            .all(|s| self.channel(*s) == Channel::EXACT)
    }

    /// Whether `sensor` is used.
    pub fn uses(&self, sensor: Sensor) -> bool {
        self.attitude || matches!(sensor, Sensor::Depth | Sensor::Speed)
    }

    /// The longest latency of a used channel [s].
    pub fn max_latency(&self) -> f64 {
        Sensor::ALL
            .iter()
            .filter(|s| self.uses(**s))
            .map(|s| self.channel(*s).latency)
            .fold(0.0, f64::max)
    }
}

/// Why the estimator cannot be designed or stepped.
#[derive(Clone, Debug, PartialEq)]
pub enum EstimatorError {
    /// A setting is out of its range.
    Setting {
        /// The setting.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        expected: &'static str,
    },
    /// The linearisation or its discretisation is not finite.
    NotFinite(&'static str),
    /// A latency needs more history than the estimator keeps at this step.
    History {
        /// Steps of history needed.
        needed: f64,
    },
}

impl std::fmt::Display for EstimatorError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EstimatorError::Setting {
                name,
                value,
                expected,
            } => write!(f, "{name} = {value:e} must be {expected}"),
            EstimatorError::NotFinite(what) => write!(f, "{what} is not finite"),
            EstimatorError::History { needed } => write!(
                f,
                "the sensor latency needs {needed:e} steps of history at this step size, \
                 more than {MAX_HISTORY}"
            ),
        }
    }
}

impl std::error::Error for EstimatorError {}

/// Largest number of past steps kept for latency compensation.
pub const MAX_HISTORY: usize = 4096;

/// The commands held over a step and the inputs of the prediction.
#[derive(Clone, Copy, Debug, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Commands {
    /// Fin angle [rad].
    pub delta: f64,
    /// Propulsion force [N].
    pub f_p: f64,
}

/// The continuous-time rates of the states (the model of the module
/// documentation) with the commands held.
pub fn rates(model: &InternalModel, dm: &DisturbanceModel, x: &Vector, c: Commands) -> Vector {
    rates_at(model, dm, x, c, x[Ix::Theta as usize].sin_cos())
}

/// [`rates`] with `trig = (sin theta, cos theta)` of `x` given (the
/// Jacobian's columns that keep `theta` share one `sin_cos`).
fn rates_at(
    model: &InternalModel,
    dm: &DisturbanceModel,
    x: &Vector,
    c: Commands,
    trig: (f64, f64),
) -> Vector {
    let (u, w, q, theta) = (x[0], x[1], x[2], x[3]);
    let (f_u, w_dot, q_dot) = model.accelerations_at(u, w, q, theta, c.delta, trig);
    let [on_w, on_q] = dm.omega.map(|o| if o > 0.0 { 1.0 } else { 0.0 });
    let d_w = x[Ix::Bw as usize] + on_w * x[Ix::Ow1 as usize];
    let d_q = x[Ix::Bq as usize] + on_q * x[Ix::Oq1 as usize];
    let (e_w, e_q) = lift_error_acceleration(model, u, w, x[Ix::Zuw as usize]);
    let mut r = Vector::zeros();
    r[0] = f_u + model.g_u() * c.f_p + x[5];
    r[1] = w_dot + d_w + e_w;
    r[2] = q_dot + d_q + e_q;
    r[3] = q;
    r[4] = -u * trig.0 + w * trig.1;
    for (k, (o1, o2)) in [(Ix::Ow1, Ix::Ow2), (Ix::Oq1, Ix::Oq2)]
        .into_iter()
        .enumerate()
    {
        let om = dm.omega[k];
        r[o1 as usize] = x[o2 as usize];
        r[o2 as usize] = -om * om * x[o1 as usize] - 2.0 * dm.zeta * om * x[o2 as usize];
    }
    r
}

/// Heave and pitch accelerations of a relative error `e` of the heave lift
/// coefficient: the heave force `dZ = e Z_uw u w` through the inverse
/// inertia (eq. 4; the added mass couples it into pitch).
pub fn lift_error_acceleration(model: &InternalModel, u: f64, w: f64, e: f64) -> (f64, f64) {
    let v = model.vehicle();
    let dz = e * v.params().z_uw * u * w;
    let inv = v.inertia_inv();
    (inv[(1, 1)] * dz, inv[(2, 1)] * dz)
}

/// Continuous white-noise intensities of the states (diagonal).
pub fn noise_intensities(dm: &DisturbanceModel) -> Vector {
    let mut q = Vector::zeros();
    q[0] = dm.process[0];
    q[1] = dm.process[1];
    q[2] = dm.process[2];
    q[5] = dm.bias[0];
    q[6] = dm.bias[1];
    q[7] = dm.bias[2];
    q[Ix::Zuw as usize] = dm.lift_error_walk;
    for (k, o2) in [Ix::Ow2, Ix::Oq2].into_iter().enumerate() {
        let om = dm.omega[k];
        q[o2 as usize] = if om > 0.0 {
            2.0 * dm.zeta * om.powi(3) * dm.amplitude[k] * dm.amplitude[k]
        } else {
            0.0
        };
    }
    q
}

/// Jacobian of [`rates`] at `x` with commands `c`: central differences in
/// the vehicle states `(u, w, q, theta)` (the rates do not depend on `z`)
/// and in the model-error state, the disturbance columns exactly (the
/// disturbances enter linearly).
pub fn jacobian(model: &InternalModel, dm: &DisturbanceModel, x: &Vector, c: Commands) -> Matrix {
    let mut a = Matrix::zeros();
    let theta = Ix::Theta as usize;
    let trig = x[theta].sin_cos();
    for k in [0, 1, 2, theta, Ix::Zuw as usize] {
        let step = 1e-6 * (1.0 + x[k].abs());
        let (mut xp, mut xm) = (*x, *x);
        xp[k] += step;
        xm[k] -= step;
        let col = if k == theta {
            rates(model, dm, &xp, c) - rates(model, dm, &xm, c)
        } else {
            rates_at(model, dm, &xp, c, trig) - rates_at(model, dm, &xm, c, trig)
        } / (2.0 * step);
        a.set_column(k, &col);
    }
    let [on_w, on_q] = dm.omega.map(|o| if o > 0.0 { 1.0 } else { 0.0 });
    a[(Ix::U as usize, Ix::Du as usize)] = 1.0;
    a[(Ix::W as usize, Ix::Bw as usize)] = 1.0;
    a[(Ix::Q as usize, Ix::Bq as usize)] = 1.0;
    a[(Ix::W as usize, Ix::Ow1 as usize)] = on_w;
    a[(Ix::Q as usize, Ix::Oq1 as usize)] = on_q;
    for (k, (o1, o2)) in [(Ix::Ow1, Ix::Ow2), (Ix::Oq1, Ix::Oq2)]
        .into_iter()
        .enumerate()
    {
        let om = dm.omega[k];
        a[(o1 as usize, o2 as usize)] = 1.0;
        a[(o2 as usize, o1 as usize)] = -om * om;
        a[(o2 as usize, o2 as usize)] = -2.0 * dm.zeta * om;
    }
    a
}

/// Where the covariance model is linearised: a state of the thirteen
/// (usually the level trim at `u_ref`) and the commands there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DesignPoint {
    /// The state.
    pub x: Vector,
    /// The commands.
    pub commands: Commands,
}

/// Where the estimate starts: the start time (the sample clocks count from
/// it) and a first depth and speed; level and at rest otherwise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Start {
    /// Start time [s].
    pub t0: f64,
    /// First depth [m].
    pub z: f64,
    /// First forward speed [m/s].
    pub u: f64,
}

/// Longest piece [s] of an interval between covariance points over which
/// the Jacobian is held (evaluated at the piece's middle step). 100 ms:
/// at the default sensors the 100 ms gaps between depth points without a
/// speed sample are one piece (15 Jacobians and series per second instead of 20 at
/// 50 ms, the campaigns no worse: docs/controller.md §3).
pub const COVARIANCE_PIECE: f64 = 0.1;

/// Steps the oldest covariance point may lag behind the oldest step a
/// delayed sample can still belong to; beyond, the covariance is carried
/// forward to a point without a measurement (bounds the history while no
/// sample arrives).
pub const BASE_LAG: usize = 16;

/// One past communication step: what the prediction into it started
/// from, what was measured at it and what was applied over it.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
struct Entry {
    /// Sequence number (consecutive along the history).
    id: u64,
    /// Communication point [s].
    t: f64,
    /// Prior state at `t` (before the measurements at `t`).
    prior: Vector,
    /// Measurements that belong to `t`, per [`Sensor`].
    meas: [Option<f64>; 4],
    /// Commands held over `[t, t + h]`.
    commands: Commands,
    /// Step length (0 until the step is taken).
    h: f64,
}

impl Entry {
    /// Whether a measurement belongs to the step.
    fn measured(&self) -> bool {
        self.meas.iter().any(Option::is_some)
    }
}

/// A covariance point: a step where the covariance is kept (every step a
/// measurement belongs to, and the first step of the history).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
struct Node {
    /// The step's [`Entry::id`].
    id: u64,
    /// Covariance before the step's measurements.
    prior: Matrix,
    /// Covariance after them.
    post: Matrix,
    /// The state after them.
    x: Vector,
}

/// The estimator's state.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Estimator {
    params: EstimatorParams,
    /// Continuous Jacobian at the design point.
    a: Matrix,
    /// The design point and its commands.
    op: Vector,
    op_commands: Commands,
    /// Continuous noise intensities.
    noise: Vector,
    /// Start time: the sample clocks count from it.
    t0: f64,
    /// Current estimate (posterior after [`Estimator::update`], prior after
    /// [`Estimator::propagate`]).
    x: Vector,
    /// The last step length [s] (the history's margin).
    h: f64,
    history: VecDeque<Entry>,
    /// Covariance points, oldest first; the first is at the history's
    /// first step.
    nodes: VecDeque<Node>,
    /// The next step's [`Entry::id`].
    next_id: u64,
    /// Whether the newest covariance point is finite.
    finite_covariance: bool,
    /// Index of the last sample taken per [`Sensor`] (-1: none yet).
    last_sample: [f64; 4],
}

/// Initial standard deviations: speed and depth from a first measurement
/// (wide, the first sample sets them), attitude and rates of a vehicle at
/// rest, disturbances of the size of the paper's; the model-error state's
/// is `lift_error_std` ([`initial_covariance`]).
const INITIAL_STD: [f64; N] = [
    1.0, 0.05, 0.02, 0.02, 1.0, 0.02, 0.02, 0.02, 0.01, 0.01, 0.03, 0.03, 0.0,
];

/// The initial covariance: [`INITIAL_STD`], and `lift_error_std` for the
/// model-error state.
fn initial_covariance(dm: &DisturbanceModel) -> Matrix {
    let mut d = Vector::from(INITIAL_STD.map(|s| s * s));
    d[Ix::Zuw as usize] = dm.lift_error_std * dm.lift_error_std;
    Matrix::from_diagonal(&d)
}

/// The prediction of the states over `h` with the commands held: Heun's
/// method (second-order Runge-Kutta, two evaluations of [`rates`]) over
/// equal substeps of at most `max_substep`.
pub fn predict_state(
    model: &InternalModel,
    dm: &DisturbanceModel,
    x: &Vector,
    c: Commands,
    h: f64,
    max_substep: f64,
) -> Vector {
    let n = (h / max_substep).ceil().max(1.0);
    let hs = h / n;
    let mut x = *x;
    for _ in 0..n as u64 {
        let k1 = rates(model, dm, &x, c);
        let k2 = rates(model, dm, &(x + k1 * hs), c);
        x += (k1 + k2) * (0.5 * hs);
    }
    x
}

/// The scalar Kalman update of state `i` measured as `y` with variance `r`.
/// In place (no 13x13 temporaries): `P - k P_i'`, then `(P + P') / 2`
/// entry by entry, the same arithmetic as the matrix expressions.
fn apply(x: &mut Vector, p: &mut Matrix, i: usize, y: f64, r: f64) {
    let pc: Vector = p.column(i).into_owned();
    let k = pc / (pc[i] + r);
    *x += k * (y - x[i]);
    for c in 0..N {
        for (row, ki) in k.iter().enumerate() {
            p[(row, c)] -= ki * pc[c];
        }
    }
    for c in 0..N {
        for row in 0..c {
            let m = (p[(row, c)] + p[(c, row)]) * 0.5;
            p[(row, c)] = m;
            p[(c, row)] = m;
        }
    }
}

impl Estimator {
    /// An estimator started at `start`, with its covariance model
    /// linearised at `design`; `h` is the expected communication step (the
    /// history's margin until the first step is taken).
    pub fn new(
        params: EstimatorParams,
        model: &InternalModel,
        design: DesignPoint,
        h: f64,
        start: Start,
    ) -> Result<Estimator, EstimatorError> {
        Self::validate(&params)?;
        let DesignPoint { x: op, commands: c } = design;
        let Start { t0, z, u } = start;
        let a = jacobian(model, &params.disturbance, &op, c);
        let noise = noise_intensities(&params.disturbance);
        if !(a.iter().chain(noise.iter()).all(|v| v.is_finite())) {
            return Err(EstimatorError::NotFinite("the linearised estimator model"));
        }
        let mut e = Estimator {
            params,
            a,
            op,
            op_commands: c,
            noise,
            t0,
            x: Vector::zeros(),
            h,
            history: VecDeque::new(),
            nodes: VecDeque::new(),
            next_id: 0,
            finite_covariance: true,
            last_sample: [-1.0; 4],
        };
        e.restart(z, u);
        Ok(e)
    }

    fn validate(p: &EstimatorParams) -> Result<(), EstimatorError> {
        let mut checks: Vec<(&'static str, f64)> = Vec::new();
        let names = [
            ["sigma_z", "resolution_z", "rate_z", "latency_z"],
            ["sigma_u", "resolution_u", "rate_u", "latency_u"],
            [
                "sigma_theta",
                "resolution_theta",
                "rate_theta",
                "latency_theta",
            ],
            ["sigma_q", "resolution_q", "rate_q", "latency_q"],
        ];
        for (c, n) in p.channels.iter().zip(names) {
            checks.extend([
                (n[0], c.sigma),
                (n[1], c.resolution),
                (n[2], c.rate),
                (n[3], c.latency),
            ]);
        }
        let d = &p.disturbance;
        checks.extend([
            ("dist_bias_u", d.bias[0]),
            ("dist_bias_w", d.bias[1]),
            ("dist_bias_q", d.bias[2]),
            ("wave_omega_w", d.omega[0]),
            ("wave_omega_q", d.omega[1]),
            ("wave_zeta", d.zeta),
            ("wave_amp_w", d.amplitude[0]),
            ("wave_amp_q", d.amplitude[1]),
            ("process_u", d.process[0]),
            ("process_w", d.process[1]),
            ("process_q", d.process[2]),
            ("lift_error_std", d.lift_error_std),
            ("lift_error_walk", d.lift_error_walk),
        ]);
        for (name, value) in checks {
            if !(value.is_finite() && value >= 0.0) {
                return Err(EstimatorError::Setting {
                    name,
                    value,
                    expected: "finite and >= 0",
                });
            }
        }
        if !(p.max_substep.is_finite() && p.max_substep > 0.0) {
            return Err(EstimatorError::Setting {
                name: "observer_max_substep",
                value: p.max_substep,
                expected: "finite and > 0",
            });
        }
        Ok(())
    }

    /// Start the estimate again at depth `z` and speed `u`, level and at
    /// rest, with the initial covariance and no history; the design and the
    /// sample clocks are kept.
    pub fn restart(&mut self, z: f64, u: f64) {
        self.x = Vector::zeros();
        self.x[Ix::U as usize] = u;
        self.x[Ix::Z as usize] = z;
        self.history.clear();
        self.nodes.clear();
        self.finite_covariance = true;
    }

    /// Re-linearise the covariance model's design point at `op` (after a
    /// speed-reference step: the trim moved).
    pub fn redesign(&mut self, model: &InternalModel, op: &Vector, c: Commands) {
        self.a = jacobian(model, &self.params.disturbance, op, c);
        self.op = *op;
        self.op_commands = c;
    }

    /// The settings.
    pub fn params(&self) -> &EstimatorParams {
        &self.params
    }

    /// The current estimate.
    pub fn state(&self) -> &Vector {
        &self.x
    }

    /// Its covariance: the newest covariance point's, predicted to now (it
    /// is computed here; the filter itself keeps the covariance only where
    /// a measurement belongs).
    pub fn covariance(&self, model: &InternalModel) -> Matrix {
        let Some(node) = self.nodes.back() else {
            return initial_covariance(&self.params.disturbance);
        };
        let at = self.index(node.id);
        let end = match self.history.back() {
            Some(e) if e.h > 0.0 => self.history.len(),
            _ => self.history.len() - 1,
        };
        self.propagated(model, &node.post, &node.x, at, end)
    }

    /// Estimated lumped accelerations `(d_u, d_w, d_q)` acting on `u'`,
    /// `w'`, `q'` now [m/s², m/s², rad/s²].
    pub fn disturbance(&self) -> (f64, f64, f64) {
        let x = &self.x;
        let [on_w, on_q] = self
            .params
            .disturbance
            .omega
            .map(|o| if o > 0.0 { 1.0 } else { 0.0 });
        (
            x[Ix::Du as usize],
            x[Ix::Bw as usize] + on_w * x[Ix::Ow1 as usize],
            x[Ix::Bq as usize] + on_q * x[Ix::Oq1 as usize],
        )
    }

    /// Estimated depth rate `z' = -u sin(theta) + w cos(theta)`.
    pub fn z_dot(&self) -> f64 {
        z_dot(self.x[0], self.x[1], self.x[3])
    }

    /// Whether the estimate and the newest covariance point are finite
    /// (a non-finite covariance reaches the estimate only at a
    /// measurement; it is checked where it is made).
    pub fn is_finite(&self) -> bool {
        self.finite_covariance && self.x.iter().all(|v| v.is_finite())
    }

    /// Steps of history a step of length `h` needs for the latencies.
    pub fn history_needed(&self, h: f64) -> f64 {
        (self.params.max_latency() / h).ceil() + 4.0 + BASE_LAG as f64
    }

    /// Whether a step of length `h` can be taken (history and substeps),
    /// checked before anything changes.
    pub fn check_step(&self, h: f64) -> Result<(), EstimatorError> {
        let needed = self.history_needed(h);
        if needed.is_nan() || needed > MAX_HISTORY as f64 {
            return Err(EstimatorError::History { needed });
        }
        Ok(())
    }

    /// The sample of `sensor` that is new at `t`, as the time it measures
    /// (`t_k - latency`), or `None`. Advances that sensor's sample clock.
    fn new_sample(&mut self, sensor: Sensor, t: f64) -> Option<f64> {
        let ch = self.params.channel(sensor);
        if ch.rate <= 0.0 {
            return Some(t - ch.latency);
        }
        let k = numeric::floor((t - self.t0) * ch.rate + 1e-9);
        let last = &mut self.last_sample[sensor as usize];
        if k > *last {
            *last = k;
            Some(self.t0 + k / ch.rate - ch.latency)
        } else {
            None
        }
    }

    /// The history index of the step with sequence number `id`.
    fn index(&self, id: u64) -> usize {
        let first = self.history.front().map_or(id, |e| e.id);
        id.saturating_sub(first) as usize
    }

    /// The measurements at the communication point `t` (`None`: that
    /// signal is not available now, a dropout or an unused sensor). Each
    /// sensor whose sample clock has a new sample contributes its value as
    /// a measurement of the state `latency` earlier; the estimate is then
    /// re-filtered from the oldest step a new measurement belongs to.
    pub fn update(&mut self, model: &InternalModel, t: f64, values: [Option<f64>; 4]) {
        let id = self.next_id;
        self.next_id += 1;
        self.history.push_back(Entry {
            id,
            t,
            prior: self.x,
            meas: [None; 4],
            commands: Commands::default(),
            h: 0.0,
        });
        if self.nodes.is_empty() {
            let p = initial_covariance(&self.params.disturbance);
            let x = self.x;
            self.nodes.push_back(Node {
                id,
                prior: p,
                post: p,
                x,
            });
        }
        self.trim(model, t);
        let mut from = None;
        for sensor in Sensor::ALL {
            if !self.params.uses(sensor) {
                continue;
            }
            let Some(tau) = self.new_sample(sensor, t) else {
                continue;
            };
            let Some(y) = values[sensor as usize] else {
                continue;
            };
            let tol = 1e-9 * tau.abs().max(1.0);
            let j = self
                .history
                .iter()
                .rposition(|e| e.t <= tau + tol)
                .unwrap_or(0);
            self.history[j].meas[sensor as usize] = Some(y);
            from = Some(from.map_or(j, |f: usize| f.min(j)));
        }
        if let Some(from) = from {
            self.refilter(model, from);
        }
    }

    /// Drop the steps no delayed sample can belong to any more: the history
    /// starts at the newest covariance point at or before the oldest step
    /// one can (`t - max latency - 1.5 h`); when that point lags it by more
    /// than [`BASE_LAG`] steps, the covariance is carried forward to that
    /// step first.
    fn trim(&mut self, model: &InternalModel, t: f64) {
        let keep_after = t - self.params.max_latency() - self.h * 1.5;
        let Some(edge) = self.history.iter().rposition(|e| e.t <= keep_after) else {
            return;
        };
        let base = self
            .nodes
            .iter()
            .rposition(|n| self.index(n.id) <= edge)
            .unwrap_or(0); // the first point is at the first step
        if base > 0 {
            self.nodes.drain(..base);
        } else if edge > self.index(self.nodes[0].id) + BASE_LAG {
            let n = &self.nodes[0];
            let p = self.propagated(model, &n.post, &n.x, self.index(n.id), edge);
            let e = &self.history[edge];
            self.nodes[0] = Node {
                id: e.id,
                prior: p,
                post: p,
                x: e.prior,
            };
        }
        let first = self.index(self.nodes[0].id);
        self.history.drain(..first);
    }

    /// Re-run the filter from history step `from` to now: the states step
    /// by step, the covariance from the newest covariance point at or
    /// before `from` to each step a measurement belongs to.
    fn refilter(&mut self, model: &InternalModel, from: usize) {
        let last = self.history.len() - 1;
        let mut k = self
            .nodes
            .iter()
            .rposition(|n| self.index(n.id) <= from)
            .unwrap_or(0); // the first point is at the first step
        let at = self.index(self.nodes[k].id);
        // The last covariance point passed: (step, covariance, state after
        // its measurements).
        let mut passed = None;
        if at < from {
            let n = &self.nodes[k];
            passed = Some((at, n.post, n.x));
            k += 1;
        }
        let mut x = self.history[from].prior;
        for j in from..=last {
            if j > from {
                self.history[j].prior = x;
            }
            let id = self.history[j].id;
            let is_node = self.nodes.get(k).is_some_and(|n| n.id == id);
            if is_node || self.history[j].measured() {
                let prior = match &passed {
                    Some((i, p, xi)) => self.propagated(model, p, xi, *i, j),
                    None => self.nodes[k].prior,
                };
                let mut post = prior;
                let meas = self.history[j].meas;
                for sensor in Sensor::ALL {
                    if let Some(y) = meas[sensor as usize] {
                        let r = self.params.channel(sensor).variance(sensor.floor());
                        apply(&mut x, &mut post, sensor.state() as usize, y, r);
                    }
                }
                let node = Node { id, prior, post, x };
                if is_node {
                    self.nodes[k] = node;
                } else {
                    self.nodes.insert(k, node);
                }
                k += 1;
                passed = Some((j, post, x));
            }
            if j < last {
                let e = &self.history[j];
                let dm = &self.params.disturbance;
                x = predict_state(model, dm, &x, e.commands, e.h, self.params.max_substep);
            }
        }
        self.x = x;
        self.finite_covariance = self
            .nodes
            .back()
            .is_some_and(|n| n.post.iter().all(|v| v.is_finite()));
    }

    /// The covariance `p` at history step `from` (after its measurements,
    /// state `x` there) predicted to step `to` over the steps between:
    /// split at steps into pieces of at most [`COVARIANCE_PIECE`], each
    /// with the Jacobian at the state and commands of its middle step
    /// (extended Kalman filter), summed exactly ([`crate::covariance::predict_covariance`]).
    fn propagated(
        &self,
        model: &InternalModel,
        p: &Matrix,
        x: &Vector,
        from: usize,
        to: usize,
    ) -> Matrix {
        let dm = &self.params.disturbance;
        let mut p = *p;
        let mut i = from;
        while i < to {
            let mut span = self.history[i].h;
            let mut j = i + 1;
            while j < to && span + self.history[j].h <= COVARIANCE_PIECE * (1.0 + 1e-9) {
                span += self.history[j].h;
                j += 1;
            }
            let (mut m, mut start) = (i, 0.0);
            while m + 1 < j && start + self.history[m].h <= 0.5 * span {
                start += self.history[m].h;
                m += 1;
            }
            let e = &self.history[m];
            let xm = if m == from { x } else { &e.prior };
            let a = jacobian(model, dm, xm, e.commands);
            let noise = self.noise + self.model_error_noise(model, &a, xm, e.commands);
            predict_covariance_in_place(&Sparse::of(&a), &noise, &mut p, span);
            i = j;
        }
        p
    }

    /// The extra noise intensities of [`DisturbanceModel::model_uncertainty`]
    /// at `x` with commands `c`, `a` the Jacobian there.
    fn model_error_noise(
        &self,
        model: &InternalModel,
        a: &Matrix,
        x: &Vector,
        c: Commands,
    ) -> Vector {
        let dm = &self.params.disturbance;
        let mut q = Vector::zeros();
        if dm.model_uncertainty <= 0.0 {
            return q;
        }
        let step = 1e-6;
        let up = Commands {
            delta: c.delta + step,
            ..c
        };
        let down = Commands {
            delta: c.delta - step,
            ..c
        };
        let trig = x[Ix::Theta as usize].sin_cos();
        let b =
            (rates_at(model, dm, x, up, trig) - rates_at(model, dm, x, down, trig)) / (2.0 * step);
        let dx = x - self.op;
        let dd = c.delta - self.op_commands.delta;
        for i in [Ix::U as usize, Ix::W as usize, Ix::Q as usize] {
            let terms = (0..4).map(|j| (a[(i, j)] * dx[j]).abs()).sum::<f64>() + (b[i] * dd).abs();
            let e = dm.model_uncertainty * terms;
            q[i] = e * e * UNCERTAINTY_CORRELATION;
        }
        q
    }

    /// Predict the state over `[t, t + h]` with the commands `c` held (they
    /// are recorded for re-filtering; the covariance is predicted only to
    /// where a measurement belongs, in [`Estimator::update`]).
    pub fn propagate(&mut self, model: &InternalModel, c: Commands, h: f64) {
        if let Some(e) = self.history.back_mut() {
            e.commands = c;
            e.h = h;
        }
        self.h = h;
        let dm = &self.params.disturbance;
        self.x = predict_state(model, dm, &self.x, c, h, self.params.max_substep);
    }
}
