"""The whole closed loop (AuvController + AuvPlant) in plain Python/NumPy, no FMI.

A line-by-line port of the Rust controller crate ``crates/auv-control`` for
benchmarking (docs/performance.md: "the same closed loop in plain numpy/scipy") and as
an independent cross-check of the packaged FMUs. It mirrors:

* ``crates/auv-control/src/model.rs``      -> :class:`InternalModel`, :func:`z_dot`, :func:`z_ddot`
  (the force model itself, ``crates/auv-dynamics/src/model.rs``
  ``Vehicle::forces``, is ported in :meth:`InternalModel.forces`);
* ``crates/auv-dynamics/src/trim.rs``      -> :func:`level_trim` (Newton, central differences);
* ``crates/auv-control/src/estimator/``    -> :func:`rates`, :func:`jacobian`, :func:`predict_state`,
  :class:`Estimator` (the extended Kalman filter: sample clocks, latency by re-filtering,
  covariance points; the stationary resolution in ``resolution.rs``);
* ``crates/auv-control/src/covariance.rs`` -> :func:`predict_covariance`, :func:`series` (the series of the
  Lyapunov equation's solution), :class:`Transition`;
* ``crates/auv-control/src/funnel.rs``     -> :class:`Funnel`, :func:`transform`;
* ``crates/auv-control/src/reaching.rs``   -> :func:`reaching_gain`, :func:`implicit_magnitude`,
  :func:`reach`, :func:`reach_with_layer`;
* ``crates/auv-control/src/reference.rs``  -> :class:`Shaper`;
* ``crates/auv-control/src/controller.rs`` -> :class:`Controller` (``command``, ``propagate``,
  ``step``, dropouts, re-arming, the restart when depth control engages, the fin filter),
  :func:`operating_point`; not ported: the recording of recoveries
  (``events.rs``: the FMU's warnings and its ``recoveries`` output) and the
  funnel re-arm after a non-finite command, which only absurd inputs reach;
* ``fmu-controller/src/lib.rs``            -> the controller's clock (start time plus the sum of
  the step sizes) and its initial outputs (a command on a copy);
* ``crates/fmu-tables/src/controller.rs``      -> :func:`controller_defaults`, read from the packaged
  FMU's generated ``modelDescription.xml`` (the one table), not copied.

The plant is the independent NumPy model of :mod:`auvsim.reference`
(``reference.derivatives``) integrated by classical RK4 with substeps of at
most 5 ms (``crates/auv-dynamics/src/integrate.rs``, default
``max_substep``: two substeps per 10 ms step), inputs held over the step.

:func:`simulate` couples the two as :class:`auvsim.master.CoSimulation`
does for the ``nominal`` and ``disturbed`` scenarios of
:mod:`auvsim.scenarios`: Gauss-Seidel, controller first (at ``t_k`` the
controller reads the plant state at ``t_k`` and its command drives the plant
over ``[t_k, t_k + h]``), or Jacobi (the plant gets the command computed at
the previous communication point). Scalar arithmetic uses :mod:`math` (the
same C library functions as Rust's ``f64`` methods); the controller is
sequential scalar code, so NumPy arrays are used only for the plant state,
the 4x4 gain design and the recorded signals.

Units: SI throughout (m, s, N, N m, rad); angles in rad.
"""

from __future__ import annotations

import copy
import math
from collections import namedtuple
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence, TypedDict, cast

import numpy as np
import numpy.typing as npt

from . import reference as ref

# ---------------------------------------------------------------------------
# Parameters
# ---------------------------------------------------------------------------

#: The packaged controller whose generated modelDescription.xml holds the
#: parameters' start values (crates/fmu-tables/src/controller.rs, the one table).
CONTROLLER_FMU = Path(__file__).resolve().parents[2] / "dist" / "AuvController.fmu"

_DEFAULTS: dict[str, dict[str, bool | int | float]] = {}

_Array = npt.NDArray[np.float64]


def controller_defaults(fmu: str | Path = CONTROLLER_FMU) -> dict[str, bool | int | float]:
    """The controller FMU's parameters and their start values, read from its
    generated modelDescription.xml (Real and Integer as float/int, Boolean
    as bool); the internal vehicle model defaults to Table 1."""
    key = str(fmu)
    if key not in _DEFAULTS:
        from fmpy import read_model_description
        out: dict[str, bool | int | float] = {}
        for v in read_model_description(key).modelVariables:
            if v.causality != "parameter":
                continue
            if v.type == "Boolean":
                out[v.name] = v.start in (True, "true", "1", 1)
            elif v.type == "Integer":
                out[v.name] = int(v.start)
            else:
                out[v.name] = float(v.start)
        _DEFAULTS[key] = out
    return dict(_DEFAULTS[key])


#: The plant FMU's initial state (u0 = 1 m/s at the surface, crates/fmu-tables/src/plant.rs).
PLANT_START = {"u0": 1.0, "w0": 0.0, "q0": 0.0, "theta0": 0.0, "z0": 0.0, "x0": 0.0}

#: AuvPlant's default RK4 substep [s] (auv_dynamics::Integrator::DEFAULT_MAX_SUBSTEP).
PLANT_MAX_SUBSTEP = 0.005

Measurements = namedtuple("Measurements", "u z theta q u_valid z_valid",
                          defaults=(True, True))                # m/s, m, rad, rad/s
References = namedtuple("References", "u u_dot z z_dot z_ddot")  # m/s, m/s^2, m, m/s, m/s^2
HeavePitch = namedtuple("HeavePitch", "f_w f_q g_w g_q")     # m/s^2, rad/s^2, per rad
FunnelValue = namedtuple("FunnelValue", "f fd fdd")
Transformed = namedtuple("Transformed", "sigma phi sigma_dot phi_dot gamma f_phi proximity")
Output = namedtuple("Output", "f_p delta w_hat q_hat theta_hat z_dot_hat u_hat z_hat z_d e_u "
                              "funnel_u e_z funnel_z depth_active breaches")
ZERO_OUTPUT = Output(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, False, 0)


# Rust's f64::max / f64::min / clamp: a NaN operand of max/min is ignored,
# clamp passes NaN through.
def _fmax(a: float, b: float) -> float:
    if a != a:
        return b
    if b != b:
        return a
    return a if a >= b else b


def _fmin(a: float, b: float) -> float:
    if a != a:
        return b
    if b != b:
        return a
    return a if a <= b else b


def _clamp(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else hi if x > hi else x


def _powf(x: float, y: float) -> float:
    """f64::powf for x >= 0: 0^negative is +inf instead of an exception."""
    if x == 0.0 and y < 0.0:
        return math.inf
    return math.pow(x, y)


# ---------------------------------------------------------------------------
# Internal model (model.rs; the force model of auv-dynamics/src/model.rs)
# ---------------------------------------------------------------------------

class InternalModel:
    """Eq. (1) split into the pieces the control laws need, from the same
    force model as the plant."""

    def __init__(self, p: Mapping[str, float]) -> None:
        self.p = {k: float(p[k]) for k in ref.params()}
        q = self.p
        mass = np.array([[q["m"] - q["X_udot"], 0.0, 0.0],
                         [0.0, q["m"] - q["Z_wdot"], -q["Z_qdot"]],
                         [0.0, -q["M_wdot"], q["Iyy"] - q["M_qdot"]]])
        if not (mass[0, 0] > 0 and mass[1, 1] > 0 and mass[2, 2] > 0
                and mass[1, 1] * mass[2, 2] - mass[1, 2] * mass[2, 1] > 0):
            raise ValueError("inertia matrix (eq. 4) is not positive definite")
        # M^-1, rows of plain floats for scalar code.
        self.inv = tuple(tuple(float(v) for v in row) for row in np.linalg.inv(mass))
        # Force-model constants.
        self.w_minus_b = q["W"] - q["B"]                       # [N]
        self.bg_z = q["zG"] * q["W"] - q["zB"] * q["B"]        # [N m]
        self.bg_x = q["xG"] * q["W"] - q["xB"] * q["B"]        # [N m]

    @property
    def g_u(self) -> float:
        """``g_u = 1 / (m - X_udot)`` [1/kg] (eq. 26)."""
        return self.inv[0][0]

    def forces(self, u: float, w: float, q: float, theta: float, delta: float, f_p: float = 0.0,
               z_h: float = 0.0, m_p: float = 0.0) -> tuple[float, float, float]:
        """Generalised forces (X [N], Z [N], M [N m]): Vehicle::forces."""
        p = self.p
        d = delta
        s, c = math.sin(theta), math.cos(theta)
        x = (p["X_qq"] * q * q + p["X_wq"] * w * q + p["X_qdelta"] * u * q * d
             + p["X_ww"] * w * w + p["X_wdelta"] * u * w * d
             + p["X_deltadelta"] * u * u * d * d + p["X_uabsu"] * u * abs(u)
             - p["m"] * w * q - self.w_minus_b * s + f_p)
        z = (p["Z_uq"] * u * q + p["Z_uw"] * u * w + p["Z_uudelta"] * u * u * d
             + p["Z_wabsw"] * w * abs(w) + p["Z_qabsq"] * q * abs(q)
             + p["m"] * u * q + self.w_minus_b * c + z_h)
        m = (p["M_uq"] * u * q + p["M_uw"] * u * w + p["M_uudelta"] * u * u * d
             + p["M_wabsw"] * w * abs(w) + p["M_qabsq"] * q * abs(q)
             - self.bg_z * s - self.bg_x * c + m_p)
        return x, z, m

    def fin_forces(self, u: float, w: float, q: float) -> tuple[float, float, float]:
        """forces(delta = 1) - forces(delta = 0) from the fin terms alone
        (Vehicle::fin_forces) [N, N, N m]."""
        p = self.p
        return (p["X_qdelta"] * u * q + p["X_wdelta"] * u * w + p["X_deltadelta"] * u * u,
                p["Z_uudelta"] * u * u,
                p["M_uudelta"] * u * u)

    def _mul_inv(self, f: Sequence[float]) -> tuple[float, float, float]:
        (a, b, c), (d, e, g), (h, i, j) = self.inv
        return (a * f[0] + b * f[1] + c * f[2],
                d * f[0] + e * f[1] + g * f[2],
                h * f[0] + i * f[1] + j * f[2])

    def accelerations(self, u: float, w: float, q: float, theta: float, delta: float,
                      f_p: float = 0.0, z_h: float = 0.0,
                      m_p: float = 0.0) -> tuple[float, float, float]:
        """(u', w', q') = M^-1 (f_x + g_x) [m/s^2, m/s^2, rad/s^2]."""
        return self._mul_inv(self.forces(u, w, q, theta, delta, f_p, z_h, m_p))

    def f_u(self, u: float, w: float, q: float, theta: float, delta: float) -> float:
        """Surge acceleration without thrust [m/s^2] (eq. 26)."""
        return self.inv[0][0] * self.forces(u, w, q, theta, delta)[0]

    def heave_pitch(self, u: float, w: float, q: float, theta: float) -> HeavePitch:
        """(f_w, f_q, g_w, g_q): w' = f_w + g_w delta, q' = f_q + g_q delta."""
        f0 = self.forces(u, w, q, theta, 0.0)
        a0 = self._mul_inv(f0)
        a1 = self._mul_inv(self.fin_forces(u, w, q))
        return HeavePitch(a0[1], a0[2], a1[1], a1[2])


def z_dot(u: float, w: float, theta: float) -> float:
    """z' = -u sin(theta) + w cos(theta) [m/s]."""
    return -u * math.sin(theta) + w * math.cos(theta)


def z_ddot(u: float, u_dot: float, w: float, w_dot: float, q: float, theta: float) -> float:
    """z'' = -u' sin(theta) - u q cos(theta) + w' cos(theta) - w q sin(theta) [m/s^2]."""
    s, c = math.sin(theta), math.cos(theta)
    return -u_dot * s - u * q * c + w_dot * c - w * q * s


# ---------------------------------------------------------------------------
# Level-flight trim (auv-dynamics/src/trim.rs)
# ---------------------------------------------------------------------------

def _central_jacobian(f: Callable[[_Array], _Array], x0: _Array, rel_step: float) -> _Array:
    """Central-difference Jacobian of f at x0, steps rel_step (1 + |x0_k|)
    (as the Rust code's trim Newton)."""
    jac = np.empty((len(f(x0)), len(x0)))
    for k in range(len(x0)):
        step = rel_step * (1.0 + abs(x0[k]))
        xp, xm = x0.copy(), x0.copy()
        xp[k] += step
        xm[k] -= step
        jac[:, k] = (np.asarray(f(xp)) - np.asarray(f(xm))) / (2.0 * step)
    return jac


def level_trim(model: InternalModel, u: float, z_h: float = 0.0,
               m_p: float = 0.0) -> tuple[float, ...] | None:
    """(w [m/s], theta [rad], delta [rad], F_P [N]) of level flight at speed u
    [m/s], or None when Newton does not converge (e.g. u = 0)."""
    def residual(v: _Array) -> _Array:
        w, theta, delta, f_p = v
        du, dw, dq = model.accelerations(u, w, 0.0, theta, delta, f_p, z_h, m_p)
        return np.array([du, dw, dq, z_dot(u, w, theta)])

    v = np.zeros(4)
    r = residual(v)
    for _ in range(50):
        if np.linalg.norm(r) < 1e-13:
            break
        jac = _central_jacobian(residual, v, 1e-7)
        try:
            dv = np.linalg.solve(jac, r)
        except np.linalg.LinAlgError:
            break
        v = v - dv
        r = residual(v)
    norm = np.linalg.norm(r)
    if math.isnan(norm) or norm >= 1e-10:
        return None
    return tuple(float(x) for x in v)


# ---------------------------------------------------------------------------
# Extended state estimator (estimator/mod.rs)
# ---------------------------------------------------------------------------

#: State indices: u, w, q, theta, z, d_u, b_w, b_q, o_w1, o_w2, o_q1, o_q2,
#: e_Zuw (the relative error of Z_uw, the model-error state).
U, W, Q, THETA, Z, DU, BW, BQ, OW1, OW2, OQ1, OQ2, ZUW = range(13)
N_STATES = 13
#: Sensors in estimator order: (suffix of the parameters, measured state,
#: noise floor of Sensor::floor).
SENSORS = (("z", Z, 1e-4), ("u", U, 1e-4), ("theta", THETA, 1e-4), ("q", Q, 1e-4))
#: Initial standard deviations (estimator/mod.rs INITIAL_STD).
INITIAL_STD = (1.0, 0.05, 0.02, 0.02, 1.0, 0.02, 0.02, 0.02, 0.01, 0.01, 0.03, 0.03, 0.0)
#: Correlation time of the model-error noise [s] (UNCERTAINTY_CORRELATION).
UNCERTAINTY_CORRELATION = 1.0
#: Seconds of the covariance run-in for the resolution (RESOLUTION_RUN_IN).
RESOLUTION_RUN_IN = 30.0
MAX_HISTORY = 4096


class DisturbanceModel:
    """The lumped disturbances (DisturbanceModel): random walks, oscillators,
    white process noise, model uncertainty."""

    def __init__(self, p: Mapping[str, float]) -> None:
        self.bias = (p["dist_bias_u"], p["dist_bias_w"], p["dist_bias_q"])
        self.omega = (p["wave_omega_w"], p["wave_omega_q"])
        self.zeta = p["wave_zeta"]
        self.amplitude = (p["wave_amp_w"], p["wave_amp_q"])
        self.process = (p["process_u"], p["process_w"], p["process_q"])
        self.model_uncertainty = p["model_uncertainty"]
        self.lift_error_std = p["lift_error_std"]
        self.lift_error_walk = p["lift_error_walk"]
        self.on = tuple(1.0 if o > 0.0 else 0.0 for o in self.omega)


def lift_error_acceleration(model: InternalModel, u: float, w: float,
                            e: float) -> tuple[float, float]:
    """(w', q') of a relative error e of Z_uw: dZ = e Z_uw u w through M^-1
    (estimator::lift_error_acceleration)."""
    dz = e * model.p["Z_uw"] * u * w
    return model.inv[1][1] * dz, model.inv[2][1] * dz


def rates(model: InternalModel, dm: DisturbanceModel, x: _Array, delta: float,
          f_p: float) -> _Array:
    """The states' rates with the commands held (estimator::rates)."""
    u, w, q, theta = x[U], x[W], x[Q], x[THETA]
    f = model.forces(u, w, q, theta, delta)
    a = model._mul_inv(f)
    d_w = x[BW] + dm.on[0] * x[OW1]
    d_q = x[BQ] + dm.on[1] * x[OQ1]
    e_w, e_q = lift_error_acceleration(model, u, w, x[ZUW])
    r = np.zeros(N_STATES)
    r[U] = model.g_u * f[0] + model.g_u * f_p + x[DU]
    r[W] = a[1] + d_w + e_w
    r[Q] = a[2] + d_q + e_q
    r[THETA] = q
    r[Z] = -u * math.sin(theta) + w * math.cos(theta)
    for k, (o1, o2) in enumerate(((OW1, OW2), (OQ1, OQ2))):
        om = dm.omega[k]
        r[o1] = x[o2]
        r[o2] = -om * om * x[o1] - 2.0 * dm.zeta * om * x[o2]
    return r


def noise_intensities(dm: DisturbanceModel) -> _Array:
    q = np.zeros(N_STATES)
    q[U], q[W], q[Q] = dm.process
    q[DU], q[BW], q[BQ] = dm.bias
    q[ZUW] = dm.lift_error_walk
    for k, o2 in enumerate((OW2, OQ2)):
        om = dm.omega[k]
        q[o2] = 2.0 * dm.zeta * om ** 3 * dm.amplitude[k] ** 2 if om > 0.0 else 0.0
    return q


def jacobian(model: InternalModel, dm: DisturbanceModel, x: _Array, delta: float,
             f_p: float) -> _Array:
    """Central differences in (u, w, q, theta) and e_Zuw, the disturbance
    columns exact."""
    a = np.zeros((N_STATES, N_STATES))
    for k in (U, W, Q, THETA, ZUW):
        step = 1e-6 * (1.0 + abs(x[k]))
        xp, xm = x.copy(), x.copy()
        xp[k] += step
        xm[k] -= step
        a[:, k] = (rates(model, dm, xp, delta, f_p) - rates(model, dm, xm, delta, f_p)) \
            / (2.0 * step)
    a[U, DU] = a[W, BW] = a[Q, BQ] = 1.0
    a[W, OW1], a[Q, OQ1] = dm.on
    for k, (o1, o2) in enumerate(((OW1, OW2), (OQ1, OQ2))):
        om = dm.omega[k]
        a[o1, o2] = 1.0
        a[o2, o1] = -om * om
        a[o2, o2] = -2.0 * dm.zeta * om
    return a


#: Longest piece [s] the covariance series is summed over (covariance::SERIES_SUBSTEP).
SERIES_SUBSTEP = 0.1
#: The series stops at the first term below this fraction of the sum's largest
#: diagonal entry (covariance::SERIES_TOLERANCE).
SERIES_TOLERANCE = 1e-9
#: Largest number of terms (covariance::SERIES_TERMS).
SERIES_TERMS = 40
#: Longest piece [s] between covariance points the Jacobian is held over
#: (estimator::COVARIANCE_PIECE).
COVARIANCE_PIECE = 0.1
#: Steps the oldest covariance point may lag (estimator::BASE_LAG).
BASE_LAG = 16


#: Most pieces summed one after the other (covariance::DIRECT_PIECES).
DIRECT_PIECES = 8
#: Largest number of doublings (covariance::MAX_DOUBLINGS).
MAX_DOUBLINGS = 60


def substeps(a: _Array, h: float) -> float:
    """Equal pieces of at most SERIES_SUBSTEP with |A|_inf h_s <= 1
    (covariance::substeps)."""
    n = _fmax(math.ceil(h / SERIES_SUBSTEP), math.ceil(h * np.abs(a).sum(axis=1).max()))
    return 1.0 if math.isnan(n) else min(_fmax(n, 1.0), 2.0 ** MAX_DOUBLINGS)


def series(a: _Array, q: _Array, p: _Array, h: float) -> _Array:
    """One piece of the Taylor series of P' = A P + P A' + Q's solution
    (covariance::series): T_1 = h (L(P) + Q), T_k = (h / k) L(T_{k-1})."""
    t = p @ a.T
    term = (t + t.T) * h
    term[np.diag_indices(N_STATES)] += h * q
    total = p + term
    scale = np.abs(np.diag(total)).max()
    for k in range(2, SERIES_TERMS + 1):
        t = term @ a.T
        term = (t + t.T) * (h / k)
        total = total + term
        if np.abs(term).max() <= SERIES_TOLERANCE * scale:
            break
    return total


def predict_covariance(a: _Array, q: _Array, p: _Array, h: float) -> _Array:
    """P(h) with A held (covariance::predict_covariance): the series over each
    substep, or a Transition by doubling beyond DIRECT_PIECES pieces."""
    n = substeps(a, h)
    if n > DIRECT_PIECES:
        return Transition(a, q, h).apply(p)
    hs = h / n
    for _ in range(int(n)):
        p = series(a, q, p, hs)
    return p


def piece_transition(a: _Array, h: float) -> _Array:
    """exp(A h) of one piece by its Taylor series (covariance::piece_transition)."""
    term = np.eye(N_STATES)
    total = term.copy()
    for k in range(1, SERIES_TERMS + 1):
        term = (a @ term) * (h / k)
        total = total + term
        if np.abs(term).max() <= SERIES_TOLERANCE * np.abs(total).max():
            break
    return total


class Transition:
    """P -> Phi P Phi' + Q_d over a gap h with A constant (covariance::Transition):
    one piece h / 2^k composed by k doublings."""

    def __init__(self, a: _Array, q: _Array, h: float) -> None:
        doublings = int(math.ceil(math.log2(substeps(a, h))))
        hs = h / 2.0 ** doublings
        phi = piece_transition(a, hs)
        qd = series(a, q, np.zeros((N_STATES, N_STATES)), hs)
        for _ in range(doublings):
            qd = qd + phi @ qd @ phi.T
            qd = (qd + qd.T) * 0.5
            phi = phi @ phi
        self.phi, self.qd = phi, qd

    def apply(self, p: _Array) -> _Array:
        r = self.phi @ p @ self.phi.T + self.qd
        return (r + r.T) * 0.5


def predict_state(model: InternalModel, dm: DisturbanceModel, x: _Array, delta: float,
                  f_p: float, h: float, max_substep: float) -> _Array:
    """Heun's method over equal substeps of at most max_substep (estimator::predict_state)."""
    n = int(_fmax(math.ceil(h / max_substep), 1.0))
    hs = h / n
    x = x.copy()
    for _ in range(n):
        k1 = rates(model, dm, x, delta, f_p)
        k2 = rates(model, dm, x + k1 * hs, delta, f_p)
        x = x + (k1 + k2) * (0.5 * hs)
    return x


def initial_covariance(dm: DisturbanceModel) -> _Array:
    """INITIAL_STD squared, lift_error_std squared for e_Zuw
    (estimator::initial_covariance)."""
    d = np.square(INITIAL_STD)
    d[ZUW] = dm.lift_error_std * dm.lift_error_std
    return np.diag(d)


def _apply(x: _Array, p: _Array, i: int, y: float, r: float) -> tuple[_Array, _Array]:
    """Scalar Kalman update of state i measured as y with variance r."""
    pc = p[:, i].copy()
    k = pc / (pc[i] + r)
    x = x + k * (y - x[i])
    p = p - np.outer(k, pc)
    return x, (p + p.T) * 0.5


class _Step(TypedDict):
    """One communication step of the estimator's history: its id and time,
    the state before its measurements, the measurements that belong to it
    (by channel, None: none), the commands held over it and its length."""
    id: int
    t: float
    prior: _Array
    meas: list[float | None]
    c: tuple[float, float]
    h: float


class _Node(TypedDict):
    """A covariance point: the step's id, the covariance before and after
    its measurements and the state after them."""
    id: int
    prior: _Array
    post: _Array
    x: _Array


class Estimator:
    """The extended Kalman filter of estimator/mod.rs: samples on each sensor's
    clock ``t0 + k / rate``, applied at the step they belong to (latency) and
    re-filtered to now; the covariance kept only at the steps a measurement
    belongs to (covariance points), predicted between them through the
    Jacobian at each piece's middle step."""

    def __init__(self, p: Mapping[str, Any], model: InternalModel, op_x: _Array,
                 op_c: tuple[float, float], h: float, t0: float, z: float, u: float) -> None:
        self.dm = DisturbanceModel(p)
        self.ideal = bool(p["ideal_sensors"])
        self.attitude = bool(p["use_attitude_sensor"])
        self.channels = [tuple(p[f"{k}_{name}"] for k in ("sigma", "resolution", "rate",
                                                          "latency"))
                         for name, _, _ in SENSORS]
        self.max_substep = p["observer_max_substep"]
        self.noise = noise_intensities(self.dm)
        self.a = jacobian(model, self.dm, op_x, *op_c)
        self.op_x, self.op_c = op_x.copy(), op_c
        self.h = h
        self.t0 = t0
        self.history: list[_Step] = []
        self.nodes: list[_Node] = []
        self.next_id = 0
        self.finite_covariance = True
        self.last_sample = [-1.0] * 4
        self.restart(z, u)

    def channel(self, i: int) -> tuple[float, ...]:
        return (0.0, 0.0, 0.0, 0.0) if self.ideal else self.channels[i]

    def uses(self, i: int) -> bool:
        return self.attitude or i < 2

    def exact(self) -> bool:
        """Every used channel exact (estimator/mod.rs EstimatorParams::exact)."""
        return all(self.channel(i) == (0.0, 0.0, 0.0, 0.0) for i in range(4) if self.uses(i))

    def variance(self, i: int) -> float:
        sigma, res, _, _ = self.channel(i)
        floor = SENSORS[i][2]
        return _fmax(sigma * sigma + res * res / 12.0, floor * floor)

    def max_latency(self) -> float:
        return max([self.channel(i)[3] for i in range(4) if self.uses(i)] + [0.0])

    def restart(self, z: float, u: float) -> None:
        self.x: _Array = np.zeros(N_STATES)
        self.x[U], self.x[Z] = u, z
        self.history = []
        self.nodes = []
        self.finite_covariance = True

    def redesign(self, model: InternalModel, op_x: _Array, op_c: tuple[float, float]) -> None:
        self.a = jacobian(model, self.dm, op_x, *op_c)
        self.op_x, self.op_c = op_x.copy(), op_c

    def disturbance(self) -> tuple[float, float, float]:
        x, on = self.x, self.dm.on
        return x[DU], x[BW] + on[0] * x[OW1], x[BQ] + on[1] * x[OQ1]

    def z_dot(self) -> float:
        return z_dot(self.x[U], self.x[W], self.x[THETA])

    def is_finite(self) -> bool:
        return bool(self.finite_covariance and np.all(np.isfinite(self.x)))

    def _new_sample(self, i: int, t: float) -> float | None:
        _, _, rate, latency = self.channel(i)
        if rate <= 0.0:
            return t - latency
        k = math.floor((t - self.t0) * rate + 1e-9)
        if k > self.last_sample[i]:
            self.last_sample[i] = k
            return self.t0 + k / rate - latency
        return None

    def _index(self, node: _Step | _Node) -> int:
        return node["id"] - self.history[0]["id"]

    def update(self, model: InternalModel, t: float, values: Sequence[float | None]) -> None:
        self.history.append({"id": self.next_id, "t": t, "prior": self.x, "meas": [None] * 4,
                             "c": (0.0, 0.0), "h": 0.0})
        self.next_id += 1
        if not self.nodes:
            p0 = initial_covariance(self.dm)
            self.nodes.append({"id": self.history[-1]["id"], "prior": p0, "post": p0,
                               "x": self.x})
        self._trim(model, t)
        start = None
        for i in range(4):
            if not self.uses(i):
                continue
            tau = self._new_sample(i, t)
            if tau is None or values[i] is None:
                continue
            tol = 1e-9 * _fmax(abs(tau), 1.0)
            j = 0
            for idx in range(len(self.history) - 1, -1, -1):
                if self.history[idx]["t"] <= tau + tol:
                    j = idx
                    break
            self.history[j]["meas"][i] = values[i]
            start = j if start is None else min(start, j)
        if start is not None:
            self._refilter(model, start)

    def _trim(self, model: InternalModel, t: float) -> None:
        keep_after = t - self.max_latency() - self.h * 1.5
        edge = None
        for idx in range(len(self.history) - 1, -1, -1):
            if self.history[idx]["t"] <= keep_after:
                edge = idx
                break
        if edge is None:
            return
        base = max(k for k, n in enumerate(self.nodes) if self._index(n) <= edge)
        if base > 0:
            del self.nodes[:base]
        elif edge > self._index(self.nodes[0]) + BASE_LAG:
            n = self.nodes[0]
            p = self._propagated(model, n["post"], n["x"], self._index(n), edge)
            e = self.history[edge]
            self.nodes[0] = {"id": e["id"], "prior": p, "post": p, "x": e["prior"]}
        del self.history[:self._index(self.nodes[0])]

    def _refilter(self, model: InternalModel, start: int) -> None:
        last = len(self.history) - 1
        k = max(i for i, n in enumerate(self.nodes) if self._index(n) <= start)
        at = self._index(self.nodes[k])
        passed = None
        if at < start:
            n = self.nodes[k]
            passed = (at, n["post"], n["x"])
            k += 1
        x = self.history[start]["prior"]
        for j in range(start, last + 1):
            e = self.history[j]
            if j > start:
                e["prior"] = x
            is_node = k < len(self.nodes) and self.nodes[k]["id"] == e["id"]
            if is_node or any(y is not None for y in e["meas"]):
                if passed is not None:
                    prior = self._propagated(model, passed[1], passed[2], passed[0], j)
                else:
                    prior = self.nodes[k]["prior"]
                post = prior
                for i in range(4):
                    y = e["meas"][i]
                    if y is not None:
                        x, post = _apply(x, post, SENSORS[i][1], y, self.variance(i))
                node: _Node = {"id": e["id"], "prior": prior, "post": post, "x": x}
                if is_node:
                    self.nodes[k] = node
                else:
                    self.nodes.insert(k, node)
                k += 1
                passed = (j, post, x)
            if j < last:
                x = predict_state(model, self.dm, x, e["c"][0], e["c"][1], e["h"],
                                  self.max_substep)
        self.x = x
        self.finite_covariance = bool(np.all(np.isfinite(self.nodes[-1]["post"])))

    def _propagated(self, model: InternalModel, p: _Array, x: _Array, start: int,
                    to: int) -> _Array:
        """The covariance p at step start (after its measurements, state x)
        predicted to step to: pieces of at most COVARIANCE_PIECE, each with the
        Jacobian at its middle step (Estimator::propagated)."""
        i = start
        while i < to:
            span = self.history[i]["h"]
            j = i + 1
            while j < to and span + self.history[j]["h"] <= COVARIANCE_PIECE * (1.0 + 1e-9):
                span += self.history[j]["h"]
                j += 1
            m, begin = i, 0.0
            while m + 1 < j and begin + self.history[m]["h"] <= 0.5 * span:
                begin += self.history[m]["h"]
                m += 1
            e = self.history[m]
            xm = x if m == start else e["prior"]
            a = jacobian(model, self.dm, xm, *e["c"])
            noise = self.noise + self._model_error_noise(model, a, xm, e["c"])
            p = predict_covariance(a, noise, p, span)
            i = j
        return p

    def _model_error_noise(self, model: InternalModel, a: _Array, x: _Array,
                           c: tuple[float, float]) -> _Array:
        q = np.zeros(N_STATES)
        mu = self.dm.model_uncertainty
        if mu <= 0.0:
            return q
        step = 1e-6
        b = (rates(model, self.dm, x, c[0] + step, c[1])
             - rates(model, self.dm, x, c[0] - step, c[1])) / (2.0 * step)
        dx = x - self.op_x
        dd = c[0] - self.op_c[0]
        for i in (U, W, Q):
            terms = sum(abs(a[i, j] * dx[j]) for j in range(4)) + abs(b[i] * dd)
            q[i] = (mu * terms) ** 2 * UNCERTAINTY_CORRELATION
        return q

    def propagate(self, model: InternalModel, c: tuple[float, float], h: float) -> None:
        self.h = h
        if self.history:
            self.history[-1]["c"], self.history[-1]["h"] = c, h
        self.x = predict_state(model, self.dm, self.x, c[0], c[1], h, self.max_substep)

    def stationary_std(self, rows: Sequence[_Array], h: float, duration: float) -> list[float]:
        """What the estimate resolves (Estimator::stationary_std): the covariance
        from sample step to sample step by the design model's transitions."""
        gaps = {}

        def gap(steps: int) -> Transition:
            if steps not in gaps:
                gaps[steps] = Transition(self.a, self.noise, steps * h)
            return gaps[steps]

        delay = int(round(self.max_latency() / h))
        p = initial_covariance(self.dm)
        at = 0
        samples = []
        clocks = [-1.0] * 4
        steps = int(_fmax(math.ceil(duration / h), 1.0))
        tail = min(int(math.ceil(1.0 / h)), steps)
        worst = [0.0] * len(rows)
        x = np.zeros(N_STATES)
        for k in range(steps):
            t = k * h
            taken = False
            for i in range(4):
                if not self.uses(i):
                    continue
                rate = self.channel(i)[2]
                if rate <= 0.0:
                    due = True
                else:
                    idx = math.floor(t * rate + 1e-9)
                    due = idx > clocks[i]
                    clocks[i] = idx
                if due:
                    if not taken and k > at:
                        p = gap(k - at).apply(p)
                        at = k
                    taken = True
                    x, p = _apply(x, p, SENSORS[i][1], 0.0, self.variance(i))
            if taken:
                samples.append((k, p))
            while len(samples) > 1 and samples[1][0] + delay <= k:
                samples.pop(0)
            if k + tail >= steps:
                s, ps = samples[0]
                pd = gap(k - s).apply(ps) if k > s else ps
                for n, row in enumerate(rows):
                    # row @ pd @ row: a scalar (numpy's stubs type it as an array)
                    worst[n] = _fmax(worst[n], math.sqrt(_fmax(cast(float, row @ pd @ row), 0.0)))
        return worst


# ---------------------------------------------------------------------------
# Funnel (funnel.rs)
# ---------------------------------------------------------------------------

class Funnel:
    """F(t) = (width0 - gamma_inf) exp(-a0 (t - t0)) + gamma_inf (eq. 35),
    re-armed at t0 with width0 = max(gamma0 + gamma_inf, |e| / margin)."""

    def __init__(self, gamma0: float, gamma_inf: float, a0: float, t: float, e: float,
                 margin: float) -> None:
        self.gamma0, self.gamma_inf, self.a0 = gamma0, gamma_inf, a0
        self.t0, self.width0 = t, gamma0 + gamma_inf
        self.arm(t, e, margin)

    def arm(self, t: float, e: float, margin: float) -> None:
        self.t0 = t
        self.width0 = _fmax(self.gamma0 + self.gamma_inf, abs(e) / margin)

    def eval(self, t: float) -> FunnelValue:
        a = self.width0 - self.gamma_inf
        decay = math.exp(-self.a0 * (t - self.t0))
        return FunnelValue(a * decay + self.gamma_inf, -self.a0 * a * decay,
                           self.a0 * self.a0 * a * decay)


def transform(e: float, e_dot: float, fv: FunnelValue) -> Transformed | None:
    """sigma = e / (F - |e|) and its derivatives (eq. 33, 36-37, 57-61);
    None outside the funnel."""
    f, fd, fdd = fv
    gap = f - abs(e)
    if gap != gap or gap <= 0.0 or math.isinf(gap):
        return None
    phi = 1.0 / (gap * gap)
    lead = f * e_dot - fd * e
    sign = 1.0 if e >= 0.0 else -1.0
    phi_dot = -2.0 * phi / gap * (fd - sign * e_dot)
    return Transformed(e / gap, phi, phi * lead, phi_dot, phi_dot * lead - phi * fdd * e,
                       f * phi, abs(e) / f)


_FALLBACK = Transformed(0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0)


# ---------------------------------------------------------------------------
# Reaching law (reaching.rs)
# ---------------------------------------------------------------------------

def reaching_gain(robust: bool, k: float, f: float, phi: float) -> float:
    """c of S' = -c |S|^rho sgn S: k (paper) or k (F^2 Phi)^2 (robust)."""
    if not robust:
        return k
    closeness = f * f * phi
    return k * closeness * closeness


def implicit_magnitude(b: float, a: float, rho: float) -> float:
    """Positive root x of x + a x^rho = b (safeguarded Newton in [0, b])."""
    if b <= 0.0 or a <= 0.0:
        return _fmax(b, 0.0)
    if abs(rho - 1.0) < 1e-15:
        return b / (1.0 + a)
    x = _fmin(b, _powf(b / a, 1.0 / rho))
    return _newton(b, a, rho, (0.0, b), x, _powf(x, rho))


def implicit_magnitude_above(b: float, a: float, rho: float, lo: float,
                             lo_power: float) -> float:
    """implicit_magnitude where the root lies above lo > 0 (lo^rho given):
    Newton from lo, rising monotonically to the root."""
    if abs(rho - 1.0) < 1e-15:
        return b / (1.0 + a)
    return _newton(b, a, rho, (lo, b), lo, lo_power)


def _newton(b: float, a: float, rho: float, bracket: tuple[float, float], x: float,
            power: float) -> float:
    """Safeguarded Newton on x + a x^rho - b inside bracket from x (x^rho =
    power), one power per further iteration (reaching.rs ``newton``)."""
    lo, hi = bracket
    tol = 1e-15 * _fmax(b, 2.2250738585072014e-308)
    for _ in range(200):
        gx = x + a * power - b
        if gx == 0.0:
            return x
        if gx > 0.0:
            hi = x
        else:
            lo = x
        dg = 1.0 + a * rho * (power / x)
        nxt = x - gx / dg
        if not (lo < nxt < hi and math.isfinite(nxt)):
            nxt = 0.5 * (lo + hi)
        if abs(nxt - x) <= tol:
            return nxt
        x = nxt
        power = _powf(x, rho)
    return x


def reach(s: float, c: float, rho: float, h: float, kappa: float) -> float:
    """Desired S' over a step h [s]: implicit Euler of S' = -c |S|^rho sgn S,
    removing at most a fraction kappa of S."""
    b, a = abs(s), h * c
    floor = (1.0 - kappa) * b
    # x + a x^rho increases with x: the root is below the cap's floor exactly
    # when the left side at the floor is >= b; then skip Newton, else start it
    # at the floor (as reaching.rs).
    if floor > 0.0 and a > 0.0:
        power = _powf(floor, rho)
        if floor + a * power >= b:
            magnitude = floor
        else:
            magnitude = _fmax(implicit_magnitude_above(b, a, rho, floor, power), floor)
    else:
        magnitude = _fmax(implicit_magnitude(b, a, rho), floor)
    return (math.copysign(magnitude, s) - s) / h


def reach_with_layer(s: float, c: float, rho: float, h: float, kappa: float,
                     phi: float) -> float:
    """reach with a boundary layer of half-width phi: linear inside
    (S' = -c phi^(rho-1) S), the terminal law outside."""
    if phi > 0.0 and c > 0.0:
        g = c * _powf(phi, rho - 1.0)
        b = abs(s)
        if b <= phi * (1.0 + h * g):
            magnitude = _fmax(b / (1.0 + h * g), (1.0 - kappa) * b)
            return (math.copysign(magnitude, s) - s) / h
    return reach(s, c, rho, h, kappa)


# ---------------------------------------------------------------------------
# Reference shaper (reference.rs)
# ---------------------------------------------------------------------------

class Shaper:
    """Slew-rate limiter (rate_max [m/s]) then (omega/(s+omega))^3 (omega [rad/s])."""

    MAX_OMEGA_SUBSTEP = 0.5

    def __init__(self, rate_max: float, omega: float, z: float) -> None:
        self.rate_max, self.omega = rate_max, omega
        self.za = z                      # slew-limited command [m]
        self.x: list[float] = [z, 0.0, 0.0]  # z_d [m], z_d' [m/s], z_d'' [m/s^2]

    def _jerk(self, x: Sequence[float], za: float) -> float:
        w = self.omega
        return w * w * w * (za - x[0]) - 3.0 * w * w * x[1] - 3.0 * w * x[2]

    def value(self) -> tuple[float, float, float, float]:
        """(z_d, z_d', z_d'', z_d''')."""
        z, zd, zdd = self.x
        return z, zd, zdd, self._jerk(self.x, self.za)

    def substeps(self, h: float) -> float:
        return _fmax(math.ceil(self.omega * h / self.MAX_OMEGA_SUBSTEP), 1.0)

    def advance(self, z_ref: float, h: float) -> None:
        """Advance over h [s] towards z_ref [m] (held), RK4 with z_a ramping."""
        limit = self.rate_max * h
        step = _clamp(z_ref - self.za, -limit, limit)
        za0, za_dot = self.za, step / h

        def f(x: Sequence[float], tau: float) -> tuple[float, float, float]:
            return (x[1], x[2], self._jerk(x, za0 + za_dot * tau))

        def add(x: Sequence[float], k: Sequence[float], s: float) -> tuple[float, float, float]:
            return (x[0] + s * k[0], x[1] + s * k[1], x[2] + s * k[2])

        n = self.substeps(h)
        hs = h / n
        for k in range(int(n)):
            tau = k * hs
            x = self.x
            k1 = f(x, tau)
            k2 = f(add(x, k1, hs / 2.0), tau + hs / 2.0)
            k3 = f(add(x, k2, hs / 2.0), tau + hs / 2.0)
            k4 = f(add(x, k3, hs), tau + hs)
            self.x = [x[i] + hs / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
                      for i in range(3)]
        self.za = za0 + step


# ---------------------------------------------------------------------------
# Controller (controller.rs)
# ---------------------------------------------------------------------------

def operating_point(model: InternalModel, u: float,
                    u_min: float) -> tuple[_Array, tuple[float, float], float]:
    """The level trim at max(u, u_min) as the estimator's design state and
    commands, and its pitch; level and at rest when no trim exists."""
    u_design = _fmax(u, u_min)
    x = np.zeros(N_STATES)
    x[U] = u_design
    trim = level_trim(model, u_design)
    if trim is not None and abs(trim[1]) < 1.0:
        w, theta, delta, f_p = trim
        x[W], x[THETA] = w, theta
        return x, (delta, f_p), theta
    return x, (0.0, 0.0), 0.0


def resolution_rows(op: _Array, l: float, alpha: float) -> list[_Array]:  # noqa: E741
    """Rows of y = z - l sin(theta), of y' + alpha y and of e_u at op."""
    u, w, th = op[U], op[W], op[THETA]
    s, c = math.sin(th), math.cos(th)
    y = np.zeros(N_STATES)
    y[Z], y[THETA] = 1.0, -l * c
    y_dot = np.zeros(N_STATES)
    y_dot[U], y_dot[W], y_dot[Q], y_dot[THETA] = -s, c, -l * c, -u * c - w * s
    e_u = np.zeros(N_STATES)
    e_u[U] = 1.0
    return [y, y_dot + y * alpha, e_u]


#: controller.rs EXACT_DISTURBANCE_BANDWIDTH [rad/s]
EXACT_DISTURBANCE_BANDWIDTH = 10.0


def fin_filter(previous: float, command: float, omega: float, h: float) -> float:
    """The first-order fin-command filter of bandwidth omega [rad/s]."""
    if omega > 0.0:
        return previous + (command - previous) * -math.expm1(-omega * h)
    return command


class Controller:
    """The AuvController: estimator, funnels, reference shaper, NTSM speed and
    depth laws. ``p``: overrides of :func:`controller_defaults`."""

    def __init__(self, p: Mapping[str, Any] | None, m: Measurements, r: References,
                 t0: float = 0.0) -> None:
        self.p = p = {**controller_defaults(), **(p or {})}
        if p["F_P_min"] > p["F_P_max"]:
            raise ValueError("F_P_min is greater than F_P_max")
        self.model = InternalModel(p)
        op, c, theta_trim = operating_point(self.model, r.u, p["u_min"])
        self.estimator = Estimator(p, self.model, op, c, p["observer_design_step"], t0, m.z, m.u)
        rows = resolution_rows(op, p["lookahead"], p["alpha_z"])
        std_y, std_s, std_u = self.estimator.stationary_std(rows, p["observer_design_step"],
                                                            RESOLUTION_RUN_IN)
        fs = p["funnel_sigma"]
        margin = p["arm_margin"]
        self.speed_funnel = Funnel(p["gamma0_u"], _fmax(p["gamma_inf_u"], fs * std_u), p["a0_u"],
                                   t0, 0.0, margin)
        self.depth_funnel = Funnel(p["gamma0_z"], _fmax(p["gamma_inf_z"], fs * std_y), p["a0_z"],
                                   t0, 0.0, margin)
        self.layer_z = p["layer_sigma"] * std_s
        self.layer_u = p["layer_sigma"] * std_u
        self.shaper = (Shaper(p["z_rate_max"], p["shaper_bandwidth"], m.z)
                       if p["shape_reference"] and p["shaper_bandwidth"] > 0 else None)
        self.robust = p["reaching_law"] != 0
        self.armed = False
        self.zeta = 0.0          # integral correction [m]
        self.zeta_rate = 0.0     # [m/s]
        self.theta_trim = theta_trim   # [rad]
        self.last_refs = r
        self.depth_active = False
        self.breaches = 0
        # the speed law's surge-disturbance filter (controller.rs disturbance_bandwidth)
        self.d_u_omega = EXACT_DISTURBANCE_BANDWIDTH if self.estimator.exact() else 0.0
        self.d_u_law = 0.0
        self.u_missing = self.z_missing = False
        self.rearm_speed = self.rearm_depth = False
        self.last_measurements = m
        self.out = ZERO_OUTPUT

    def _transformed(self, funnel: Funnel, t: float, e: float, e_dot: float) -> Transformed:
        """transform() with breach handling: re-arm around e and count."""
        tr = transform(e, e_dot, funnel.eval(t))
        if tr is not None:
            return tr
        self.breaches += 1
        funnel.arm(t, e, self.p["arm_margin"])
        tr = transform(e, e_dot, funnel.eval(t))
        return tr if tr is not None else _FALLBACK

    def _restart_at(self, m: Measurements) -> None:
        x = self.estimator.x

        def pick(valid: bool, measured: float, estimate: float) -> float:
            for v, ok in ((measured, valid), (estimate, True)):
                if ok and math.isfinite(v):
                    return v
            return 0.0
        self.estimator.restart(pick(m.z_valid, m.z, x[Z]), pick(m.u_valid, m.u, x[U]))

    def command(self, t: float, h: float, m: Measurements, r: References) -> Output:
        """Commands for [t, t + h] from the measurements m and references r at t
        (t [s], h [s]): the estimator takes the samples new at t, the laws act
        on the estimate; does not advance the estimator."""
        p = self.p
        model, est = self.model, self.estimator
        self.rearm_speed |= self.u_missing or not m.u_valid
        self.rearm_depth |= self.z_missing or not m.z_valid
        self.u_missing, self.z_missing = not m.u_valid, not m.z_valid
        values = [m.z if m.z_valid else None, m.u if m.u_valid else None, m.theta, m.q]
        est.update(model, t, values)
        self.last_measurements = m
        if not est.is_finite():
            self._restart_at(m)
            est.update(model, t, values)
        # depth control engaging after the first command: restart (controller.rs
        # Controller::take_measurements)
        if self.armed and not self.depth_active and est.x[U] >= p["u_min"]:
            self._restart_at(m)
            est.update(model, t, values)

        u_jump = abs(r.u - self.last_refs.u - h * r.u_dot) > p["rearm_threshold_u"]
        x = est.x
        u, w, q, theta, z = x[U], x[W], x[Q], x[THETA], x[Z]
        if u_jump or self.rearm_speed:
            self.speed_funnel.arm(t, u - r.u, p["arm_margin"])
        self.rearm_speed = False
        if u_jump:
            op, c, self.theta_trim = operating_point(model, r.u, p["u_min"])
            est.redesign(model, op, c)
        z_jump = abs(r.z - self.last_refs.z - 0.5 * h * (r.z_dot + self.last_refs.z_dot)) \
            > p["rearm_threshold_z"]
        self.last_refs = r

        z_dot_hat = est.z_dot()
        s_th, c_th = math.sin(theta), math.cos(theta)
        d_u, d_w, d_q = est.disturbance() if p["compensate_drift"] else (0.0, 0.0, 0.0)

        # ---- reference ----
        if self.shaper is not None:
            zr, zr_dot, zr_ddot, zr_dddot = self.shaper.value()
        else:
            zr, zr_dot, zr_ddot, zr_dddot = r.z, r.z_dot, r.z_ddot, 0.0

        # ---- depth law (eq. 54-67, corrected) ----
        l = p["lookahead"]  # noqa: E741  [m]
        u_eff = _fmax(u, p["u_min"])
        in_band = abs(z - zr) < p["zeta_band"]
        self.zeta_rate = -p["ki_z"] * (z - zr) if in_band else 0.0
        zeta_acc = -p["ki_z"] * (z_dot_hat - zr_dot) if in_band else 0.0
        y = z - l * (s_th - math.sin(self.theta_trim)) - self.zeta
        y_dot = z_dot_hat - l * c_th * q - self.zeta_rate
        y_d = zr + l / u_eff * zr_dot
        y_d_dot = zr_dot + l / u_eff * zr_ddot
        y_d_ddot = zr_ddot + l / u_eff * zr_dddot
        e_z = y - y_d
        e_z_dot = y_dot - y_d_dot

        active = u >= p["u_min"]
        if (not self.armed or (active and not self.depth_active)
                or (z_jump and self.shaper is None) or u_jump or self.rearm_depth):
            self.depth_funnel.arm(t, e_z, p["arm_margin"])
        self.rearm_depth = False
        if not self.armed:
            self.speed_funnel.arm(t, u - r.u, p["arm_margin"])
            self.armed = True
        self.depth_active = active

        tz = self._transformed(self.depth_funnel, t, e_z, e_z_dot)
        fz = self.depth_funnel.eval(t).f
        alpha = p["alpha_z"]
        s2 = tz.sigma_dot + alpha * tz.sigma
        c2 = reaching_gain(self.robust, p["k_z"], fz, tz.phi)
        s2_dot = reach_with_layer(s2, c2, p["rho_z"], h, p["kappa"], self.layer_z / fz)
        y_ddot_cmd = y_d_ddot + (s2_dot - tz.gamma - alpha * tz.sigma_dot) / tz.f_phi
        hp = model.heave_pitch(u, w, q, theta)
        f_q = hp.f_q + d_q
        u_dot = model.f_u(u, w, q, theta, self.out.delta) + model.g_u * self.out.f_p + d_u
        z_ddot_free = z_ddot(u, u_dot, w, hp.f_w + d_w, q, theta)
        f_y = z_ddot_free - l * (c_th * f_q - s_th * q * q) - zeta_acc
        g_y = c_th * (hp.g_w - l * hp.g_q)
        delta_max = p["delta_max"]
        if active and abs(g_y) > 1e-9:
            delta = _clamp((y_ddot_cmd - f_y) / g_y, -delta_max, delta_max)
        else:
            delta = 0.0
        if not math.isfinite(delta):
            delta = 0.0
        # no fin filter with ideal sensors (controller.rs fin_bandwidth)
        omega = 0.0 if self.estimator.exact() else p["fin_bandwidth"]
        delta = fin_filter(self.out.delta, delta, omega, h)

        # ---- speed law (eq. 25-40, corrected) ----
        e_u = u - r.u
        tu = self._transformed(self.speed_funnel, t, e_u, 0.0)
        fu = self.speed_funnel.eval(t)
        # k_u_exact with ideal sensors (controller.rs speed_gain)
        k_u = p["k_u_exact"] if self.estimator.exact() else p["k_u"]
        c1 = reaching_gain(self.robust, k_u, fu.f, tu.phi)
        s0_dot = reach_with_layer(tu.sigma, c1, p["rho_u"], h, p["kappa"], self.layer_u / fu.f)
        sigma_dot_cmd = fu.fd / fu.f * e_u + s0_dot / tu.f_phi
        self.d_u_law = fin_filter(self.d_u_law, d_u, self.d_u_omega, h)
        f_u = model.f_u(u, w, q, theta, delta) + self.d_u_law
        f_p = _clamp((sigma_dot_cmd + r.u_dot - f_u) / model.g_u, p["F_P_min"], p["F_P_max"])
        if not math.isfinite(f_p):
            f_p = 0.0

        self.out = Output(f_p, delta, w, q, theta, z_dot_hat, u, z, zr, e_u, fu.f, e_z, fz,
                          active, self.breaches)
        return self.out

    def propagate(self, r: References, h: float) -> None:
        """Advance estimator, integral and shaper over [t, t + h], commands held."""
        self.estimator.propagate(self.model, (self.out.delta, self.out.f_p), h)
        if not self.estimator.is_finite():
            self._restart_at(self.last_measurements)
        limit = self.p["zeta_max"]
        self.zeta = _clamp(self.zeta + h * self.zeta_rate, -limit, limit)
        if self.shaper is not None:
            self.shaper.advance(r.z, h)

    def step(self, t: float, h: float, m: Measurements, r: References) -> Output:
        """command then propagate: the commands for [t, t + h] and the
        estimates propagated to t + h."""
        self.command(t, h, m, r)
        self.propagate(r, h)
        x = self.estimator.x
        self.out = self.out._replace(u_hat=x[U], w_hat=x[W], q_hat=x[Q], theta_hat=x[THETA],
                                     z_hat=x[Z], z_dot_hat=self.estimator.z_dot())
        return self.out


# ---------------------------------------------------------------------------
# Plant step and closed loop
# ---------------------------------------------------------------------------

def plant_step(x: _Array, f_p: float, delta: float, z_h: float, m_p: float, p: Mapping[str, float],
               h: float, max_substep: float = PLANT_MAX_SUBSTEP) -> _Array:
    """Advance the plant state [u, w, q, theta, z, x] over h [s] with the inputs
    held (F_P [N], delta [rad], Z_H [N], M_P [N m]): classical RK4 in
    ceil(h / max_substep) equal substeps (auv-dynamics/src/integrate.rs)."""
    n = max(math.ceil(h / max_substep * (1.0 - 1e-12)), 1)
    hs = h / n
    f = ref.derivatives
    for _ in range(n):
        k1 = f(x, f_p, delta, z_h, m_p, p)
        k2 = f(x + k1 * (hs / 2.0), f_p, delta, z_h, m_p, p)
        k3 = f(x + k2 * (hs / 2.0), f_p, delta, z_h, m_p, p)
        k4 = f(x + k3 * hs, f_p, delta, z_h, m_p, p)
        x = x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (hs / 6.0)
    return x


def _model_step(h: float) -> float:
    """The step size the FMUs use: h rounded to their 1 ns time grid
    (fmi2-export instance.rs ``model_step``; f64::round rounds half away from 0)."""
    if 1e-9 <= h <= 1e6:
        return math.floor(h * 1e9 + 0.5) / 1e9
    return h


#: The recorded signals (the scenario's plant and controller columns).
SIGNALS = ("t", "u", "w", "q", "theta", "z", "x", "Z_H", "M_P", "F_P", "delta", "w_hat",
           "q_hat", "theta_hat", "z_dot_hat", "z_d", "e_u", "funnel_u", "e_z", "funnel_z",
           "funnel_breaches", "depth_active", "u_ref", "z_ref")


def simulate(t_end: float = 100.0, h: float = 0.01, disturbed: bool = False,
             plant_params: Mapping[str, float] | None = None,
             controller_params: Mapping[str, Any] | None = None,
             plant_start: Mapping[str, float] | None = None, u_ref: float = 2.0,
             z_ref: float = 20.0, coupling: str = "gauss-seidel",
             valid: Callable[[float], tuple[bool, bool]] | None = None) -> dict[str, _Array]:
    """Run the closed loop from t = 0 to t_end [s] with communication step h [s].

    ``disturbed``: Z_H = 0.3 sin t [N], M_P = 0.2 cos 1.5t [N m] on the plant
    (the ``disturbed`` scenario); ``plant_params``: overrides of the plant's
    Table 1 values (:func:`auvsim.reference.params`); ``controller_params``:
    overrides of :func:`controller_defaults` (default: the paper's setting,
    ``ideal_sensors``, as the scenarios); ``plant_start``: overrides of
    :data:`PLANT_START`; ``u_ref`` [m/s], ``z_ref`` [m]: constant references;
    ``coupling``: ``"gauss-seidel"`` (controller first, as the scenarios) or
    ``"jacobi"``; ``valid``: ``t -> (u_valid, z_valid)`` (sensor dropouts,
    the controller's Boolean inputs; default always valid).

    Returns a dict of NumPy arrays of length ``n + 1`` (n = t_end / h), one per
    name in :data:`SIGNALS`, sampled at the communication points ``t_k = k h``:
    the plant state at ``t_k``, the commands applied over ``[t_{k-1}, t_k]``
    and the estimates propagated to ``t_k`` (row 0: the controller's initial
    outputs), as the fmpy runner records them.
    """
    if coupling not in ("gauss-seidel", "jacobi"):
        raise ValueError(f"unknown coupling '{coupling}'")
    n_steps = int(round(t_end / h))
    if not math.isclose(n_steps * h, t_end, rel_tol=1e-12, abs_tol=1e-12):
        raise ValueError("t_end must be a multiple of h")
    pp = ref.params(**(plant_params or {}))
    start = {**PLANT_START, **(plant_start or {})}
    x = np.array([start[k] for k in ("u0", "w0", "q0", "theta0", "z0", "x0")], dtype=float)
    hm = _model_step(h)

    def disturbances(t: float) -> tuple[float, float]:
        if disturbed:
            return 0.3 * math.sin(t), 0.2 * math.cos(1.5 * t)
        return 0.0, 0.0

    def measure(x: _Array, t: float = 0.0) -> Measurements:
        u_valid, z_valid = valid(t) if valid is not None else (True, True)
        return Measurements(float(x[0]), float(x[4]), float(x[3]), float(x[2]), u_valid, z_valid)

    refs = References(u_ref, 0.0, z_ref, 0.0, 0.0)
    m = measure(x)
    ctrl = Controller({"ideal_sensors": True} if controller_params is None else controller_params,
                      m, refs)
    # Initial outputs: the command at t0 on a copy (fmu-controller initialize).
    out = copy.deepcopy(ctrl).command(0.0, ctrl.p["observer_design_step"], m, refs)

    rec = {k: np.empty(n_steps + 1) for k in SIGNALS}

    def record(k: int, t: float, x: _Array, out: Output, zh: float, mp: float) -> None:
        rec["t"][k] = t
        for i, name in enumerate(("u", "w", "q", "theta", "z", "x")):
            rec[name][k] = x[i]
        rec["Z_H"][k], rec["M_P"][k] = zh, mp
        for name in ("F_P", "delta", "w_hat", "q_hat", "theta_hat", "z_dot_hat", "z_d", "e_u",
                     "funnel_u", "e_z", "funnel_z"):
            rec[name][k] = getattr(out, "f_p" if name == "F_P" else name)
        rec["funnel_breaches"][k] = out.breaches
        rec["depth_active"][k] = out.depth_active
        rec["u_ref"][k], rec["z_ref"][k] = u_ref, z_ref

    record(0, 0.0, x, out, *disturbances(0.0))
    clock = 0.0          # the controller's time: start plus the sum of the steps
    jacobi = coupling == "jacobi"
    for k in range(n_steps):
        t = k * h        # the master's communication point
        zh, mp = disturbances(t)
        applied = out    # Jacobi: the plant gets the command of the previous point
        out = ctrl.step(clock, hm, measure(x, t), refs)
        clock += hm
        if not jacobi:
            applied = out
        x = plant_step(x, applied.f_p, applied.delta, zh, mp, pp, hm)
        record(k + 1, (k + 1) * h, x, out, zh, mp)
    return rec
