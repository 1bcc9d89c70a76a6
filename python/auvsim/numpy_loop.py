"""The whole closed loop (AuvController + AuvPlant) in plain Python/NumPy, no FMI.

A line-by-line port of the Rust controller crate ``crates/auv-control`` for
benchmarking (issue #7: "the same closed loop in plain numpy/scipy") and as
an independent cross-check of the packaged FMUs. It mirrors:

* ``crates/auv-control/src/model.rs``      -> :class:`InternalModel`, :func:`z_dot`, :func:`z_ddot`
  (the force model itself, ``crates/auv-dynamics/src/model.rs``
  ``Vehicle::forces``, is ported in :meth:`InternalModel.forces`);
* ``crates/auv-dynamics/src/trim.rs``      -> :func:`level_trim` (Newton, central differences);
* ``crates/auv-control/src/observer.rs``   -> :func:`reconstruction_gain`, :func:`filter_riccati`
  (the structure-preserving doubling iteration), :class:`Observer`;
* ``crates/auv-control/src/funnel.rs``     -> :class:`Funnel`, :func:`transform`;
* ``crates/auv-control/src/reaching.rs``   -> :func:`reaching_gain`, :func:`implicit_magnitude`,
  :func:`reach`;
* ``crates/auv-control/src/reference.rs``  -> :class:`Shaper`;
* ``crates/auv-control/src/controller.rs`` -> :class:`Controller` (``command``, ``propagate``,
  ``step``), :func:`operating_point`, :func:`observer_gain`;
* ``fmu-controller/src/lib.rs``            -> the controller's clock (start time plus the sum of
  the step sizes) and its initial outputs (a command on a copy);
* ``fmu-controller/src/variables.rs``      -> :data:`CONTROLLER_DEFAULTS` (the FMU's parameter
  names and start values, ``docs/generated/AuvController-variables.md``).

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

import numpy as np

from . import reference as ref

# ---------------------------------------------------------------------------
# Parameters
# ---------------------------------------------------------------------------

#: The controller FMU's parameters and their start values
#: (fmu-controller/src/variables.rs, ControllerParams::DEFAULT in
#: crates/auv-control/src/controller.rs). The internal vehicle model defaults
#: to Table 1 (VehicleParams::REMUS), the same numbers as the plant.
CONTROLLER_DEFAULTS = {
    **ref.params(),
    # speed loop (eq. 25-40)
    "k_u": 1.0,              # reaching gain [1/s]
    "rho_u": 0.6,            # reaching exponent [-]
    "gamma0_u": 1.45,        # funnel decaying part [m/s]
    "gamma_inf_u": 0.02,     # funnel asymptotic width [m/s]
    "a0_u": 2.0,             # funnel decay rate [1/s]
    # depth loop (eq. 54-67)
    "k_z": 1.0,              # reaching gain [1/s^(2-rho)]
    "rho_z": 0.6,            # reaching exponent [-]
    "alpha_z": 0.3,          # sliding-surface coefficient [1/s]
    "gamma0_z": 0.1,         # funnel decaying part [m]
    "gamma_inf_z": 0.05,     # funnel asymptotic width [m]
    "a0_z": 0.05,            # funnel decay rate [1/s]
    "lookahead": 1.5,        # look-ahead l of y = z - l sin(theta) [m]
    "ki_z": 0.05,            # integral gain [1/s]
    "zeta_max": 0.3,         # integral bound [m]
    "zeta_band": 0.5,        # integral runs while |z - z_d| < band [m]
    # both loops
    "reaching_law": 1,       # 0 = paper (divided by F Phi), 1 = robust (multiplied)
    "kappa": 0.1,            # largest fraction of S removed per step [-]
    "arm_margin": 0.8,       # a (re-)armed funnel starts with |e| <= margin F [-]
    "rearm_threshold_u": 0.01,  # [m/s]
    "rearm_threshold_z": 0.01,  # [m]
    # reference shaping
    "shape_reference": True,
    "z_rate_max": 0.8,       # [m/s]
    "shaper_bandwidth": 0.8,  # [rad/s]
    # observer
    "L_z": 0.05,             # [m/s^3]
    "L_u": 0.05,             # [m/s^3]
    "obs_q_w": 1e-4,
    "obs_q_q": 1e-4,
    "obs_q_theta": 1e-6,
    "obs_q_b": 1e-2,
    "obs_r_zdot": 1e-6,
    "observer_max_substep": 0.001,  # [s]
    "observer_design_step": 0.01,   # [s]
    "compensate_drift": True,
    "use_attitude_sensor": False,
    # limits
    "delta_max": 0.4363323129985824,  # 25 deg [rad]
    "F_P_min": -30.0,        # [N]
    "F_P_max": 60.0,         # [N]
    "u_min": 0.5,            # depth control engages at u >= u_min [m/s]
}

#: The plant FMU's initial state (u0 = 1 m/s at the surface, fmu-plant/src/variables.rs).
PLANT_START = {"u0": 1.0, "w0": 0.0, "q0": 0.0, "theta0": 0.0, "z0": 0.0, "x0": 0.0}

#: AuvPlant's default RK4 substep [s] (auv_dynamics::Integrator::DEFAULT_MAX_SUBSTEP).
PLANT_MAX_SUBSTEP = 0.005

Measurements = namedtuple("Measurements", "u z theta q")     # m/s, m, rad, rad/s
References = namedtuple("References", "u u_dot z z_dot z_ddot")  # m/s, m/s^2, m, m/s, m/s^2
HeavePitch = namedtuple("HeavePitch", "f_w f_q g_w g_q")     # m/s^2, rad/s^2, per rad
FunnelValue = namedtuple("FunnelValue", "f fd fdd")
Transformed = namedtuple("Transformed", "sigma phi sigma_dot phi_dot gamma f_phi proximity")
OperatingPoint = namedtuple("OperatingPoint", "u w theta delta")
Output = namedtuple("Output", "f_p delta w_hat q_hat theta_hat z_dot_hat z_d e_u funnel_u "
                              "e_z funnel_z depth_active breaches")
ZERO_OUTPUT = Output(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, False, 0)


# Rust's f64::max / f64::min / clamp: a NaN operand of max/min is ignored,
# clamp passes NaN through.
def _fmax(a, b):
    if a != a:
        return b
    if b != b:
        return a
    return a if a >= b else b


def _fmin(a, b):
    if a != a:
        return b
    if b != b:
        return a
    return a if a <= b else b


def _clamp(x, lo, hi):
    return lo if x < lo else hi if x > hi else x


def _powf(x, y):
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

    def __init__(self, p):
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
    def g_u(self):
        """``g_u = 1 / (m - X_udot)`` [1/kg] (eq. 26)."""
        return self.inv[0][0]

    def forces(self, u, w, q, theta, delta, f_p=0.0, z_h=0.0, m_p=0.0):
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

    def fin_forces(self, u, w, q):
        """forces(delta = 1) - forces(delta = 0) from the fin terms alone
        (Vehicle::fin_forces) [N, N, N m]."""
        p = self.p
        return (p["X_qdelta"] * u * q + p["X_wdelta"] * u * w + p["X_deltadelta"] * u * u,
                p["Z_uudelta"] * u * u,
                p["M_uudelta"] * u * u)

    def _mul_inv(self, f):
        (a, b, c), (d, e, g), (h, i, j) = self.inv
        return (a * f[0] + b * f[1] + c * f[2],
                d * f[0] + e * f[1] + g * f[2],
                h * f[0] + i * f[1] + j * f[2])

    def accelerations(self, u, w, q, theta, delta, f_p=0.0, z_h=0.0, m_p=0.0):
        """(u', w', q') = M^-1 (f_x + g_x) [m/s^2, m/s^2, rad/s^2]."""
        return self._mul_inv(self.forces(u, w, q, theta, delta, f_p, z_h, m_p))

    def f_u(self, u, w, q, theta, delta):
        """Surge acceleration without thrust [m/s^2] (eq. 26)."""
        return self.inv[0][0] * self.forces(u, w, q, theta, delta)[0]

    def heave_pitch(self, u, w, q, theta):
        """(f_w, f_q, g_w, g_q): w' = f_w + g_w delta, q' = f_q + g_q delta."""
        f0 = self.forces(u, w, q, theta, 0.0)
        a0 = self._mul_inv(f0)
        a1 = self._mul_inv(self.fin_forces(u, w, q))
        return HeavePitch(a0[1], a0[2], a1[1], a1[2])


def z_dot(u, w, theta):
    """z' = -u sin(theta) + w cos(theta) [m/s]."""
    return -u * math.sin(theta) + w * math.cos(theta)


def z_ddot(u, u_dot, w, w_dot, q, theta):
    """z'' = -u' sin(theta) - u q cos(theta) + w' cos(theta) - w q sin(theta) [m/s^2]."""
    s, c = math.sin(theta), math.cos(theta)
    return -u_dot * s - u * q * c + w_dot * c - w * q * s


# ---------------------------------------------------------------------------
# Level-flight trim (auv-dynamics/src/trim.rs)
# ---------------------------------------------------------------------------

def _central_jacobian(f, x0, rel_step):
    """Central-difference Jacobian of f at x0, steps rel_step (1 + |x0_k|)
    (as the Rust code's trim Newton and observer gain design)."""
    jac = np.empty((len(f(x0)), len(x0)))
    for k in range(len(x0)):
        step = rel_step * (1.0 + abs(x0[k]))
        xp, xm = x0.copy(), x0.copy()
        xp[k] += step
        xm[k] -= step
        jac[:, k] = (np.asarray(f(xp)) - np.asarray(f(xm))) / (2.0 * step)
    return jac


def level_trim(model, u, z_h=0.0, m_p=0.0):
    """(w [m/s], theta [rad], delta [rad], F_P [N]) of level flight at speed u
    [m/s], or None when Newton does not converge (e.g. u = 0)."""
    def residual(v):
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
# Observer (observer.rs)
# ---------------------------------------------------------------------------

def signed_power(x, p):
    """|x|^p sgn(x)."""
    return 0.0 if x == 0.0 else math.copysign(math.pow(abs(x), p), x)


def _sign(x):
    return 1.0 if x > 0.0 else -1.0 if x < 0.0 else 0.0


def _reconstruction_rate(model, u, x, delta):
    """(w, q, theta, b)' of the reconstruction for held u [m/s], delta [rad]."""
    hp = model.heave_pitch(u, x[0], x[1], x[2])
    return np.array([hp.f_w + hp.g_w * delta, hp.f_q + hp.g_q * delta + x[3], x[1], 0.0])


def filter_riccati(ad, c, q, r):
    """Prior covariance P of ``P = A (P - P C' (C P C' + r)^-1 C P) A' + Q`` by
    the structure-preserving doubling algorithm on the dual control equation
    (``A -> A'``, ``B -> C'``), as observer.rs does."""
    if not (r > 0.0 and math.isfinite(r)):
        raise ValueError(f"observer measurement noise r = {r} must be finite and > 0")
    eye = np.eye(4)
    a = ad.T.copy()
    g = np.outer(c, c) / r
    h = q.copy()
    for _ in range(100):
        try:
            w = np.linalg.inv(eye + g @ h)
        except np.linalg.LinAlgError:
            raise ValueError("observer Riccati doubling: I + G H is singular") from None
        a_next = a @ w @ a
        g_next = g + a @ w @ g @ a.T
        h_next = h + a.T @ h @ w @ a
        change = np.abs(h_next - h).max()
        a, g, h = a_next, g_next, h_next
        if not np.all(np.isfinite(h)):
            break
        if change <= 1e-13 * max(np.abs(h).max(), 1e-300):
            return (h + h.T) * 0.5
    raise ValueError("observer Riccati iteration did not converge (is the trim observable?)")


def reconstruction_gain(model, op, h, q, r, riccati=filter_riccati):
    """Steady-state Kalman gain (per step, shape (4,)) of the reconstruction
    linearised at the trim ``op`` (q = b = 0), sampled at h [s], for process
    noise ``q`` on (w, q, theta, b) and measurement noise ``r`` on the z'
    innovation. ``riccati(ad, c, Q, r)`` returns the prior covariance."""
    x0 = np.array([op.w, 0.0, op.theta, 0.0])
    a = _central_jacobian(lambda x: _reconstruction_rate(model, op.u, x, op.delta), x0, 1e-6)
    ct, st = math.cos(op.theta), math.sin(op.theta)
    c = np.array([ct, 0.0, -op.u * ct - op.w * st, 0.0])
    ah = a * h
    ad = np.eye(4) + ah + ah @ ah * 0.5          # second-order discretisation
    p = riccati(ad, c, np.diag(np.asarray(q, dtype=float)), r)
    pc = p @ c
    k = pc / (c @ pc + r)
    if not np.all(np.isfinite(k)):
        raise ValueError("observer gain is not finite")
    return k


class Observer:
    """Levant observer on z, super-twisting observer on u, model-based
    reconstruction of (w, q, theta, b) with a constant injection gain."""

    def __init__(self, p, gain, z, u):
        self.l_z, self.l_u = p["L_z"], p["L_u"]        # [m/s^3]
        self.max_substep = p["observer_max_substep"]   # [s]
        self.gain = tuple(float(g) for g in gain)      # [1/s] per unit innovation
        self.z = [z, 0.0, 0.0]          # z [m], z' [m/s], lumped drift of z'' [m/s^2]
        self.u = [u, 0.0]               # u [m/s], lumped drift of u' [m/s^2]
        self.x = [0.0, 0.0, 0.0, 0.0]   # w [m/s], q [rad/s], theta [rad], b [rad/s^2]

    def use_attitude(self, u, theta, q):
        """Overwrite (q, theta) with sensor values; w from the estimated z'."""
        c = math.cos(theta)
        self.x[1] = q
        self.x[2] = theta
        if abs(c) > 1e-3:
            self.x[0] = (self.z[1] + u * math.sin(theta)) / c

    def propagate(self, model, u, z, delta, f_p, h):
        """Integrate over [t, t + h] with the measured u [m/s], z [m] at t and
        the commands delta [rad], f_p [N] held; innovations held over the step."""
        cbrt = math.cbrt(self.l_z)
        mu1, mu2, mu3 = 6.0 * cbrt, 11.0 * (cbrt * cbrt), 6.0 * self.l_z
        k1, k2 = 1.5 * math.sqrt(self.l_u), 1.1 * self.l_u
        e_z = z - self.z[0]
        e_u = u - self.u[0]
        x = self.x
        innovation = self.z[1] - z_dot(u, x[0], x[2])
        g = self.gain
        corr = (g[0] * innovation, g[1] * innovation, g[2] * innovation, g[3] * innovation)
        phi1, phi2, phi3 = signed_power(e_z, 2.0 / 3.0), signed_power(e_z, 1.0 / 3.0), _sign(e_z)
        psi1, psi2 = signed_power(e_u, 0.5), _sign(e_u)
        n = int(_fmax(math.ceil(h / self.max_substep), 1.0))
        hs = h / n
        g_u = model.g_u
        w, q, theta, b = x
        z1, z2, z3 = self.z
        u1, d = self.u
        for _ in range(n):
            hp = model.heave_pitch(u, w, q, theta)
            w_dot = hp.f_w + hp.g_w * delta
            u_dot = model.f_u(u, w, q, theta, delta) + g_u * f_p
            a = z_ddot(u, u_dot, w, w_dot, q, theta)
            # reconstruction (w, q, theta, b) += rate * hs (rate from the old state)
            rate_q = hp.f_q + hp.g_q * delta + b
            w, q, theta, b = (w + (w_dot + corr[0]) * hs, q + (rate_q + corr[1]) * hs,
                              theta + (q + corr[2]) * hs, b + (0.0 + corr[3]) * hs)
            z1, z2, z3 = z1 + hs * (z2 + mu1 * phi1), z2 + hs * (z3 + a + mu2 * phi2), \
                z3 + hs * mu3 * phi3
            u1, d = u1 + hs * (u_dot + d + k1 * psi1), d + hs * k2 * psi2
        self.x = [w, q, theta, b]
        self.z = [z1, z2, z3]
        self.u = [u1, d]

    def is_finite(self):
        return all(math.isfinite(v) for v in (*self.x, *self.z, *self.u))


# ---------------------------------------------------------------------------
# Funnel (funnel.rs)
# ---------------------------------------------------------------------------

class Funnel:
    """F(t) = (width0 - gamma_inf) exp(-a0 (t - t0)) + gamma_inf (eq. 35),
    re-armed at t0 with width0 = max(gamma0 + gamma_inf, |e| / margin)."""

    def __init__(self, gamma0, gamma_inf, a0, t, e, margin):
        self.gamma0, self.gamma_inf, self.a0 = gamma0, gamma_inf, a0
        self.t0, self.width0 = t, gamma0 + gamma_inf
        self.arm(t, e, margin)

    def arm(self, t, e, margin):
        self.t0 = t
        self.width0 = _fmax(self.gamma0 + self.gamma_inf, abs(e) / margin)

    def eval(self, t):
        a = self.width0 - self.gamma_inf
        decay = math.exp(-self.a0 * (t - self.t0))
        return FunnelValue(a * decay + self.gamma_inf, -self.a0 * a * decay,
                           self.a0 * self.a0 * a * decay)


def transform(e, e_dot, fv):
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

def reaching_gain(robust, k, f, phi):
    """c of S' = -c |S|^rho sgn S: k (paper) or k (F^2 Phi)^2 (robust)."""
    if not robust:
        return k
    closeness = f * f * phi
    return k * closeness * closeness


def implicit_magnitude(b, a, rho):
    """Positive root x of x + a x^rho = b (safeguarded Newton in [0, b])."""
    if b <= 0.0 or a <= 0.0:
        return _fmax(b, 0.0)
    if abs(rho - 1.0) < 1e-15:
        return b / (1.0 + a)
    lo, hi = 0.0, b
    x = _fmin(b, _powf(b / a, 1.0 / rho))
    tol = 1e-15 * _fmax(b, 2.2250738585072014e-308)
    for _ in range(200):
        gx = x + a * _powf(x, rho) - b
        if gx == 0.0:
            return x
        if gx > 0.0:
            hi = x
        else:
            lo = x
        dg = 1.0 + a * rho * _powf(x, rho - 1.0)
        nxt = x - gx / dg
        if not (lo < nxt < hi and math.isfinite(nxt)):
            nxt = 0.5 * (lo + hi)
        if abs(nxt - x) <= tol:
            return nxt
        x = nxt
    return x


def reach(s, c, rho, h, kappa):
    """Desired S' over a step h [s]: implicit Euler of S' = -c |S|^rho sgn S,
    removing at most a fraction kappa of S."""
    b, a = abs(s), h * c
    floor = (1.0 - kappa) * b
    # x + a x^rho increases with x: the root is below the cap's floor exactly
    # when the left side at the floor is >= b; then skip Newton (as reaching.rs).
    if floor > 0.0 and a > 0.0 and floor + a * floor ** rho >= b:
        magnitude = floor
    else:
        magnitude = _fmax(implicit_magnitude(b, a, rho), floor)
    return (math.copysign(magnitude, s) - s) / h


# ---------------------------------------------------------------------------
# Reference shaper (reference.rs)
# ---------------------------------------------------------------------------

class Shaper:
    """Slew-rate limiter (rate_max [m/s]) then (omega/(s+omega))^3 (omega [rad/s])."""

    MAX_OMEGA_SUBSTEP = 0.5

    def __init__(self, rate_max, omega, z):
        self.rate_max, self.omega = rate_max, omega
        self.za = z                      # slew-limited command [m]
        self.x = [z, 0.0, 0.0]           # z_d [m], z_d' [m/s], z_d'' [m/s^2]

    def _jerk(self, x, za):
        w = self.omega
        return w * w * w * (za - x[0]) - 3.0 * w * w * x[1] - 3.0 * w * x[2]

    def value(self):
        """(z_d, z_d', z_d'', z_d''')."""
        z, zd, zdd = self.x
        return z, zd, zdd, self._jerk(self.x, self.za)

    def substeps(self, h):
        return _fmax(math.ceil(self.omega * h / self.MAX_OMEGA_SUBSTEP), 1.0)

    def advance(self, z_ref, h):
        """Advance over h [s] towards z_ref [m] (held), RK4 with z_a ramping."""
        limit = self.rate_max * h
        step = _clamp(z_ref - self.za, -limit, limit)
        za0, za_dot = self.za, step / h

        def f(x, tau):
            return (x[1], x[2], self._jerk(x, za0 + za_dot * tau))

        def add(x, k, s):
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

def operating_point(model, u, u_min):
    """Level trim at max(u, u_min) as the gain-design point; level and at rest
    when no trim exists."""
    u_design = _fmax(u, u_min)
    trim = level_trim(model, u_design)
    if trim is not None and abs(trim[1]) < 1.0:
        w, theta, delta, _ = trim
        return OperatingPoint(u_design, w, theta, delta)
    return OperatingPoint(u_design, 0.0, 0.0, 0.0)


def observer_gain(model, p, op, riccati=filter_riccati):
    """Continuous-time injection gain: the per-step Kalman gain / design step."""
    q = [p["obs_q_w"], p["obs_q_q"], p["obs_q_theta"], p["obs_q_b"]]
    k = reconstruction_gain(model, op, p["observer_design_step"], q, p["obs_r_zdot"], riccati)
    return k / p["observer_design_step"]


class Controller:
    """The AuvController: observer, funnels, reference shaper, NTSM speed and
    depth laws. ``p``: a dict like :data:`CONTROLLER_DEFAULTS`."""

    def __init__(self, p, m, r, riccati=filter_riccati):
        self.p = p = {**CONTROLLER_DEFAULTS, **(p or {})}
        if p["F_P_min"] > p["F_P_max"]:
            raise ValueError("F_P_min is greater than F_P_max")
        self.model = InternalModel(p)
        self.riccati = riccati
        op = operating_point(self.model, r.u, p["u_min"])
        self.observer = Observer(p, observer_gain(self.model, p, op, riccati), m.z, m.u)
        if p["use_attitude_sensor"]:
            self.observer.use_attitude(m.u, m.theta, m.q)
        self.shaper = (Shaper(p["z_rate_max"], p["shaper_bandwidth"], m.z)
                       if p["shape_reference"] else None)
        margin = p["arm_margin"]
        self.speed_funnel = Funnel(p["gamma0_u"], p["gamma_inf_u"], p["a0_u"], 0.0, 0.0, margin)
        self.depth_funnel = Funnel(p["gamma0_z"], p["gamma_inf_z"], p["a0_z"], 0.0, 0.0, margin)
        self.robust = p["reaching_law"] != 0
        self.armed = False
        self.zeta = 0.0          # integral correction [m]
        self.zeta_rate = 0.0     # [m/s]
        self.theta_trim = op.theta   # [rad]
        self.last_refs = r
        self.depth_active = False
        self.breaches = 0
        self.out = ZERO_OUTPUT

    def _transformed(self, funnel, t, e, e_dot):
        """transform() with breach handling: re-arm around e and count."""
        tr = transform(e, e_dot, funnel.eval(t))
        if tr is not None:
            return tr
        self.breaches += 1
        funnel.arm(t, e, self.p["arm_margin"])
        tr = transform(e, e_dot, funnel.eval(t))
        return tr if tr is not None else _FALLBACK

    def command(self, t, h, m, r):
        """Commands for [t, t + h] from the measurements m and references r at t
        (t [s], h [s]); does not advance the observer."""
        p = self.p
        model, obs = self.model, self.observer
        # Speed-reference steps: re-arm, re-trim, re-design the observer gain.
        u_jump = abs(r.u - self.last_refs.u - h * r.u_dot) > p["rearm_threshold_u"]
        if u_jump:
            self.speed_funnel.arm(t, m.u - r.u, p["arm_margin"])
            op = operating_point(model, r.u, p["u_min"])
            self.theta_trim = op.theta
            try:
                obs.gain = tuple(float(g) for g in observer_gain(model, p, op, self.riccati))
            except ValueError:
                pass
        z_jump = abs(r.z - self.last_refs.z - 0.5 * h * (r.z_dot + self.last_refs.z_dot)) \
            > p["rearm_threshold_z"]
        self.last_refs = r

        if p["use_attitude_sensor"]:
            obs.use_attitude(m.u, m.theta, m.q)
        w, q, theta = obs.x[0], obs.x[1], obs.x[2]
        z_dot_hat = obs.z[1]
        s_th, c_th = math.sin(theta), math.cos(theta)
        u_drift = obs.u[1] if p["compensate_drift"] else 0.0
        z_drift = obs.z[2] if p["compensate_drift"] else 0.0

        # ---- reference ----
        if self.shaper is not None:
            zr, zr_dot, zr_ddot, zr_dddot = self.shaper.value()
        else:
            zr, zr_dot, zr_ddot, zr_dddot = r.z, r.z_dot, r.z_ddot, 0.0

        # ---- depth law (eq. 54-67, corrected) ----
        l = p["lookahead"]  # noqa: E741  [m]
        u_eff = _fmax(m.u, p["u_min"])
        in_band = abs(m.z - zr) < p["zeta_band"]
        self.zeta_rate = -p["ki_z"] * (m.z - zr) if in_band else 0.0
        zeta_acc = -p["ki_z"] * (z_dot_hat - zr_dot) if in_band else 0.0
        # Look-ahead output with trim feed-forward and integral correction [m].
        y = m.z - l * (s_th - math.sin(self.theta_trim)) - self.zeta
        y_dot = z_dot_hat - l * c_th * q - self.zeta_rate
        # Its reference: the point l ahead on the reference path.
        y_d = zr + l / u_eff * zr_dot
        y_d_dot = zr_dot + l / u_eff * zr_ddot
        y_d_ddot = zr_ddot + l / u_eff * zr_dddot
        e_z = y - y_d
        e_z_dot = y_dot - y_d_dot

        active = m.u >= p["u_min"]
        if (not self.armed or (active and not self.depth_active)
                or (z_jump and self.shaper is None) or u_jump):
            self.depth_funnel.arm(t, e_z, p["arm_margin"])
        if not self.armed:
            self.speed_funnel.arm(t, m.u - r.u, p["arm_margin"])
            self.armed = True
        self.depth_active = active

        tz = self._transformed(self.depth_funnel, t, e_z, e_z_dot)
        fz = self.depth_funnel.eval(t).f
        alpha = p["alpha_z"]
        s2 = tz.sigma_dot + alpha * tz.sigma
        c2 = reaching_gain(self.robust, p["k_z"], fz, tz.phi)
        s2_dot = reach(s2, c2, p["rho_z"], h, p["kappa"])
        # s2' = F Phi (y'' - y_d'') + Gamma + alpha sigma'  (eq. 62-63)
        y_ddot_cmd = y_d_ddot + (s2_dot - tz.gamma - alpha * tz.sigma_dot) / tz.f_phi
        hp = model.heave_pitch(m.u, w, q, theta)
        f_q = hp.f_q + obs.x[3]
        u_dot = (model.f_u(m.u, w, q, theta, self.out.delta) + model.g_u * self.out.f_p
                 + u_drift)
        z_ddot_free = z_ddot(m.u, u_dot, w, hp.f_w, q, theta) + z_drift
        # y'' = f_y + g_y delta (eq. 54-55 for the look-ahead output)
        f_y = z_ddot_free - l * (c_th * f_q - s_th * q * q) - zeta_acc
        g_y = c_th * (hp.g_w - l * hp.g_q)
        delta_max = p["delta_max"]
        if active and abs(g_y) > 1e-9:
            delta = _clamp((y_ddot_cmd - f_y) / g_y, -delta_max, delta_max)
        else:
            delta = 0.0
        if not math.isfinite(delta):
            delta = 0.0

        # ---- speed law (eq. 25-40, corrected) ----
        e_u = m.u - r.u
        tu = self._transformed(self.speed_funnel, t, e_u, 0.0)
        fu = self.speed_funnel.eval(t)
        c1 = reaching_gain(self.robust, p["k_u"], fu.f, tu.phi)
        s0_dot = reach(tu.sigma, c1, p["rho_u"], h, p["kappa"])
        # S0' = F Phi sigma' - F' Phi sigma (eq. 36)  =>  sigma'_cmd
        sigma_dot_cmd = fu.fd / fu.f * e_u + s0_dot / tu.f_phi
        f_u = model.f_u(m.u, w, q, theta, delta) + u_drift
        # eq. (40) with + u_d'
        f_p = _clamp((sigma_dot_cmd + r.u_dot - f_u) / model.g_u, p["F_P_min"], p["F_P_max"])
        if not math.isfinite(f_p):
            f_p = 0.0

        self.out = Output(f_p, delta, w, q, theta, z_dot_hat, zr, e_u, fu.f, e_z, fz,
                          active, self.breaches)
        return self.out

    def propagate(self, m, r, h):
        """Advance observer, integral and shaper over [t, t + h], commands held."""
        obs = self.observer
        obs.propagate(self.model, m.u, m.z, self.out.delta, self.out.f_p, h)
        if not obs.is_finite():
            self.observer = Observer(self.p, obs.gain, m.z, m.u)
        limit = self.p["zeta_max"]
        self.zeta = _clamp(self.zeta + h * self.zeta_rate, -limit, limit)
        if self.shaper is not None:
            self.shaper.advance(r.z, h)

    def step(self, t, h, m, r):
        """command then propagate: the commands for [t, t + h] and the
        estimates propagated to t + h."""
        self.command(t, h, m, r)
        self.propagate(m, r, h)
        obs = self.observer
        self.out = self.out._replace(w_hat=obs.x[0], q_hat=obs.x[1], theta_hat=obs.x[2],
                                     z_dot_hat=obs.z[1])
        return self.out


# ---------------------------------------------------------------------------
# Plant step and closed loop
# ---------------------------------------------------------------------------

def plant_step(x, f_p, delta, z_h, m_p, p, h, max_substep=PLANT_MAX_SUBSTEP):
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


def _model_step(h):
    """The step size the FMUs use: h rounded to their 1 ns time grid
    (fmi2-export instance.rs ``model_step``; f64::round rounds half away from 0)."""
    if 1e-9 <= h <= 1e6:
        return math.floor(h * 1e9 + 0.5) / 1e9
    return h


#: The recorded signals (the scenario's plant and controller columns).
SIGNALS = ("t", "u", "w", "q", "theta", "z", "x", "Z_H", "M_P", "F_P", "delta", "w_hat",
           "q_hat", "theta_hat", "z_dot_hat", "z_d", "e_u", "funnel_u", "e_z", "funnel_z",
           "funnel_breaches", "depth_active", "u_ref", "z_ref")


def simulate(t_end=100.0, h=0.01, disturbed=False, plant_params=None, controller_params=None,
             plant_start=None, u_ref=2.0, z_ref=20.0, coupling="gauss-seidel",
             riccati=filter_riccati):
    """Run the closed loop from t = 0 to t_end [s] with communication step h [s].

    ``disturbed``: Z_H = 0.3 sin t [N], M_P = 0.2 cos 1.5t [N m] on the plant
    (the ``disturbed`` scenario); ``plant_params``: overrides of the plant's
    Table 1 values (:func:`auvsim.reference.params`); ``controller_params``:
    overrides of :data:`CONTROLLER_DEFAULTS`; ``plant_start``: overrides of
    :data:`PLANT_START`; ``u_ref`` [m/s], ``z_ref`` [m]: constant references;
    ``coupling``: ``"gauss-seidel"`` (controller first, as the scenarios) or
    ``"jacobi"``.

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

    def disturbances(t):
        if disturbed:
            return 0.3 * math.sin(t), 0.2 * math.cos(1.5 * t)
        return 0.0, 0.0

    def measure(x):
        return Measurements(float(x[0]), float(x[4]), float(x[3]), float(x[2]))

    refs = References(u_ref, 0.0, z_ref, 0.0, 0.0)
    m = measure(x)
    ctrl = Controller(controller_params, m, refs, riccati)
    # Initial outputs: the command at t0 on a copy (fmu-controller initialize).
    out = copy.deepcopy(ctrl).command(0.0, ctrl.p["observer_design_step"], m, refs)

    rec = {k: np.empty(n_steps + 1) for k in SIGNALS}

    def record(k, t, x, out, zh, mp):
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
        out = ctrl.step(clock, hm, measure(x), refs)
        clock += hm
        if not jacobi:
            applied = out
        x = plant_step(x, applied.f_p, applied.delta, zh, mp, pp, hm)
        record(k + 1, (k + 1) * h, x, out, zh, mp)
    return rec
