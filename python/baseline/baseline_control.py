"""Textbook depth controllers for the AUV, as a control engineer would pick
instead of the funnel/NTSM design: the comparison baselines of
``docs/controller.md`` ("Baselines").

Two designs on one estimator, both on the linearisation of the plant
equations at the level trim of ``u_ref`` (computed from the independent
Python model :mod:`auvsim.reference`, not from the Rust crates):

* :class:`Lqg`: discrete LQR on the deviations from a reference state
  ``(w, q, theta, z - z_d, integral of z - z_d, previous fin)`` with the fin
  *rate* as its input (the fin is a state, so its rate is weighted), plus
  the optimal feed-forward of the estimated disturbance states;
* :class:`PidCascade`: depth -> pitch -> fin as in Fossen's REMUS 100 depth
  autopilot (PI on depth giving a pitch command, PID on pitch with the
  pitch rate as its D term), fed by the same Kalman filter.

The estimator (:class:`DelayedKalman`) is a discrete Kalman filter at the
communication step ``h`` on ``(w, q, theta, z)`` plus disturbance states:
a random-walk heave and pitch acceleration and, optionally, a lightly
damped oscillator per channel (Fossen's linear wave model) at the
frequencies given. Measurements are processed only at their sample
instants ``t0 + k / rate``, with the latency handled by a delay line of
past outputs in the state (state augmentation, exact for a latency that is
a multiple of ``h``), and with the quantisation as added white noise of
variance ``r^2 / 12``. The covariance is propagated every step (time
varying gain), so dropouts and the multirate pattern are handled exactly.

The speed loop is a PI on the measured speed with the trim thrust as
feed-forward; the depth reference is shaped exactly as AuvController's is
(slew-rate limit, third-order filter), so that both designs track the same
feasible trajectory, and the steady-glide state of that trajectory is the
linear designs' feed-forward (Franklin-Powell ``N_x``, ``N_u``).

Everything here is plain NumPy/SciPy; :mod:`AuvBaseline` wraps it as a
PythonFMU with AuvController's variable names.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

try:  # inside the PythonFMU the reference model is a resource next to this file
    from auvsim import reference as ref
except ImportError:  # pragma: no cover - exercised inside the FMU
    import reference as ref  # type: ignore[no-redef]

#: Base states of the linear model.
BASE = ("w", "q", "theta", "z")


def linearise(p: dict, u: float):
    """Trim ``(w0, theta0, delta0, F0)`` at speed ``u`` and the Jacobians
    ``A`` (4x4 over ``BASE``) and ``B`` (fin) there, by central differences
    of :func:`auvsim.reference.derivatives`."""
    w0, th0, d0, f0 = ref.level_trim(u, p)
    x0 = np.array([u, w0, 0.0, th0, 0.0, 0.0])
    idx = [1, 2, 3, 4]

    def f(x, d):
        return ref.derivatives(x, f0, d, 0.0, 0.0, p)[idx]

    a = np.zeros((4, 4))
    for j, i in enumerate(idx):
        e = 1e-6 * (1.0 + abs(x0[i]))
        xp, xm = x0.copy(), x0.copy()
        xp[i] += e
        xm[i] -= e
        a[:, j] = (f(xp, d0) - f(xm, d0)) / (2 * e)
    b = (f(x0, d0 + 1e-6) - f(x0, d0 - 1e-6)) / 2e-6
    return (w0, th0, d0, f0), a, b


def discretise(a: np.ndarray, b: np.ndarray, h: float):
    """Zero-order-hold discretisation: ``(Ad, Bd)``."""
    n = a.shape[0]
    b = b.reshape(n, -1)
    m = np.zeros((n + b.shape[1], n + b.shape[1]))
    m[:n, :n], m[:n, n:] = a, b
    e = sla.expm(m * h)
    return e[:n, :n], e[:n, n:]


@dataclass
class Channel:
    """One measured signal: a row of the base state, its noise, sample rate
    (0: every step) and latency, as AuvDepthSensor's parameters."""
    row: np.ndarray
    sigma: float
    resolution: float
    rate: float
    latency: float

    @property
    def variance(self) -> float:
        return self.sigma ** 2 + self.resolution ** 2 / 12.0


@dataclass
class DisturbanceModel:
    """Heave (``w``) and pitch (``q``) acceleration disturbances: random walks
    of intensity ``q_bias`` plus, where ``omega > 0``, an oscillator
    ``x1' = x2``, ``x2' = -omega^2 x1 - 2 zeta omega x2 + n`` whose ``x1``
    adds to the acceleration, driven so that its stationary amplitude is
    ``amplitude`` (intensity ``2 zeta omega^3 amplitude^2``)."""
    q_bias: tuple[float, float] = (1e-6, 1e-5)
    omega: tuple[float, float] = (0.0, 0.0)
    amplitude: tuple[float, float] = (0.005, 0.025)
    zeta: float = 0.05


class DelayedKalman:
    """Discrete Kalman filter on ``(w, q, theta, z)``, the disturbance
    states and one delay line per delayed channel (see the module doc)."""

    def __init__(self, a, b, h, channels: list[Channel], dist: DisturbanceModel,
                 q_plant=(1e-6, 1e-6, 0.0, 0.0), t0=0.0):
        self.h, self.t0 = h, t0
        osc = [k for k in range(2) if dist.omega[k] > 0]
        nd = 2 + 2 * len(osc)
        n0 = 4 + nd
        ac = np.zeros((n0, n0))
        ac[:4, :4] = a
        qc = np.zeros(n0)
        qc[:4] = q_plant
        # random walks on w', q'
        ac[0, 4] = ac[1, 5] = 1.0
        qc[4:6] = dist.q_bias
        col = 6
        for k in osc:
            w = dist.omega[k]
            ac[k, col] = 1.0
            ac[col, col + 1] = 1.0
            ac[col + 1, col] = -w * w
            ac[col + 1, col + 1] = -2 * dist.zeta * w
            qc[col + 1] = 2 * dist.zeta * w ** 3 * dist.amplitude[k] ** 2
            col += 2
        bc = np.zeros(n0)
        bc[:4] = b
        self.dmap = ac[:2, 4:].copy()
        ad, bd = discretise(ac, bc, h)
        qd = self._van_loan(ac, np.diag(qc), h)
        # delay lines: channel i with latency n_i steps keeps C x at k-1 .. k-n_i
        self.channels = channels
        self.delays = [int(round(c.latency / h)) for c in channels]
        n = n0 + sum(self.delays)
        self.n0, self.n = n0, n
        self.ad = np.zeros((n, n))
        self.ad[:n0, :n0] = ad
        self.bd = np.zeros(n)
        self.bd[:n0] = bd[:, 0]
        self.qd = np.zeros((n, n))
        self.qd[:n0, :n0] = qd
        self.rows = []
        pos = n0
        for c, d in zip(channels, self.delays):
            full = np.zeros(n)
            full[:4] = c.row
            if d == 0:
                self.rows.append(full)
                continue
            # pos holds C x_{k-1}, ..., pos + d - 1 holds C x_{k-d}
            # C x_{k-1} at step k+1 is C x_k: the row of the current state
            self.ad[pos, :4] = c.row
            for j in range(1, d):
                self.ad[pos + j, pos + j - 1] = 1.0
            meas = np.zeros(n)
            meas[pos + d - 1] = 1.0
            self.rows.append(meas)
            pos += d
        self.x = np.zeros(n)
        self.p = np.eye(n) * 1e-6
        self.p[:4, :4] = np.diag([1e-2, 1e-3, 1e-3, 1e-2])
        self.p[4:n0, 4:n0] = np.eye(n0 - 4) * 1e-4
        self.last_sample = [-1] * len(channels)
        self.dist_cols = (4, 5, [6 + 2 * i for i in range(len(osc))], osc)

    @staticmethod
    def _van_loan(ac, qc, h):
        n = ac.shape[0]
        m = np.zeros((2 * n, 2 * n))
        m[:n, :n] = -ac
        m[:n, n:] = qc
        m[n:, n:] = ac.T
        e = sla.expm(m * h)
        phi = e[n:, n:].T
        return phi @ e[:n, n:]

    def start(self, base: np.ndarray):
        """Start at ``base`` (w, q, theta, z) with every delay line at it."""
        self.x[:4] = base
        pos = self.n0
        for c, d in zip(self.channels, self.delays):
            self.x[pos:pos + d] = c.row @ base
            pos += d

    def due(self, i: int, t: float) -> bool:
        """Whether channel ``i`` has a new sample at ``t``."""
        c = self.channels[i]
        if c.rate <= 0:
            return True
        k = math.floor((t - self.t0) * c.rate + 1e-9)
        if k > self.last_sample[i]:
            self.last_sample[i] = k
            return True
        return False

    def update(self, i: int, y: float):
        hrow = self.rows[i]
        r = max(self.channels[i].variance, 1e-10)
        ph = self.p @ hrow
        s = hrow @ ph + r
        k = ph / s
        self.x = self.x + k * (y - hrow @ self.x)
        self.p = self.p - np.outer(k, ph)
        self.p = 0.5 * (self.p + self.p.T)

    def predict(self, delta: float, base=None):
        """Propagate one step; ``base(x) -> x_base_next`` replaces the
        linear prediction of the base states (an extended Kalman filter:
        nonlinear prediction, covariance on the linearisation)."""
        nxt = self.ad @ self.x + self.bd * delta
        if base is not None:
            nxt[:4] = base(self.x)
        self.x = nxt
        self.p = self.ad @ self.p @ self.ad.T + self.qd

    def acceleration(self) -> np.ndarray:
        """Estimated disturbance accelerations ``(w', q')``."""
        return self.dmap @ self.x[4:self.n0]

    def disturbance(self) -> np.ndarray:
        """The disturbance states (in the order of the design model)."""
        return self.x[4:self.n0]


class Shaper:
    """AuvController's reference shaper (crates/auv-control/src/reference.rs):
    slew-rate limit then ``(omega/(s + omega))^3``, RK4 substeps."""

    def __init__(self, z: float, rate_max=0.8, omega=0.8):
        self.za, self.x, self.rate_max, self.omega = z, [z, 0.0, 0.0], rate_max, omega

    def advance(self, z_ref: float, h: float):
        lim = self.rate_max * h
        step = min(max(z_ref - self.za, -lim), lim)
        za0, zad, w = self.za, step / h, self.omega

        def f(x, tau):
            return [x[1], x[2], w ** 3 * (za0 + zad * tau - x[0]) - 3 * w * w * x[1] - 3 * w * x[2]]

        n = max(1, math.ceil(w * h / 0.5))
        hs = h / n
        for k in range(n):
            tau, x = k * hs, self.x
            k1 = f(x, tau)
            k2 = f([a + hs / 2 * b for a, b in zip(x, k1)], tau + hs / 2)
            k3 = f([a + hs / 2 * b for a, b in zip(x, k2)], tau + hs / 2)
            k4 = f([a + hs * b for a, b in zip(x, k3)], tau + hs)
            self.x = [a + hs / 6 * (b + 2 * c + 2 * d + e) for a, b, c, d, e in zip(x, k1, k2, k3, k4)]
        self.za = za0 + step


@dataclass
class Settings:
    """Everything the baselines need; defaults: the default AuvDepthSensor,
    the AHRS of docs/controller.md §13, the REMUS thrust limits."""
    h: float = 0.01
    u_ref: float = 2.0
    params: dict = field(default_factory=ref.params)
    depth: Channel = field(default_factory=lambda: Channel(np.array([0, 0, 0, 1.0]), 0.01, 0.01, 10.0, 0.05))
    theta: Channel = field(default_factory=lambda: Channel(np.array([0, 0, 1.0, 0]), math.radians(0.1), 0.0, 50.0, 0.0))
    q: Channel = field(default_factory=lambda: Channel(np.array([0, 1.0, 0, 0]), math.radians(0.05), 0.0, 50.0, 0.0))
    use_attitude_sensor: bool = False
    disturbance: DisturbanceModel = field(default_factory=DisturbanceModel)
    delta_max: float = math.radians(25.0)
    f_min: float = -30.0
    f_max: float = 60.0
    speed_kp: float = 1.0
    speed_ki: float = 0.2
    integral_band: float = 0.5
    #: White acceleration-noise intensities on (w, q, theta, z) of the filter.
    q_plant: tuple = (1e-6, 1e-6, 0.0, 0.0)


class _Base:
    """What both designs share: linearisation, estimator, shaper, speed PI."""

    def __init__(self, s: Settings, z0: float, u0: float, t0: float = 0.0):
        self.s = s
        self.trim, self.a, self.b = linearise(s.params, s.u_ref)
        chans = [s.depth] + ([s.theta, s.q] if s.use_attitude_sensor else [])
        self.kf = DelayedKalman(self.a, self.b, s.h, chans, s.disturbance, q_plant=s.q_plant,
                                 t0=t0)
        w0, th0, d0, _ = self.trim
        # deviations from the trim; depth absolute
        self.kf.start(np.array([0.0 - w0, 0.0, 0.0 - th0, z0]))
        self.shaper = Shaper(z0)
        self.delta = 0.0
        self.u_int = 0.0
        self.z_int = 0.0
        self.glide = self._glide_gains()
        m_u = s.params["m"] - s.params["X_udot"]
        self.m_u = m_u

    def _glide_gains(self):
        """Steady glide at depth rate 1 m/s in the linear model: ``(w, theta,
        delta)`` deviations with w' = q' = 0, q = 0 (Franklin-Powell N)."""
        a, b = self.a, self.b
        m = np.array([[a[0, 0], a[0, 2], b[0]], [a[1, 0], a[1, 2], b[1]], [a[3, 0], a[3, 2], b[3]]])
        return np.linalg.solve(m, [0.0, 0.0, 1.0])

    def speed(self, u_meas: float) -> float:
        s = self.s
        e = s.u_ref - u_meas
        f = self.trim[3] + self.m_u * (s.speed_kp * e + s.speed_ki * self.u_int)
        if s.f_min < f < s.f_max:
            self.u_int += s.h * e
        return min(max(f, s.f_min), s.f_max)

    def measure(self, t: float, z: float, theta: float, q: float, z_valid=True):
        s = self.s
        w0, th0, _, _ = self.trim
        values = [z] + ([theta - th0, q] if s.use_attitude_sensor else [])
        for i, y in enumerate(values):
            if self.kf.due(i, t) and (i > 0 or z_valid):
                self.kf.update(i, y)

    def predict(self, u: float, delta: float):
        """Kalman prediction with the nonlinear model (RK4, 2 substeps) at
        the measured speed, the fin held and the estimated disturbance
        accelerations added to w' and q'."""
        p, kf = self.s.params, self.kf
        w0, th0, _, f0 = self.trim
        n = 2
        hs = self.s.h / n
        trim = np.array([w0, 0.0, th0, 0.0])

        def rate(xb, d):
            full = np.array([u, xb[0], xb[1], xb[2], xb[3], 0.0])
            f = ref.derivatives(full, f0, delta, 0.0, 0.0, p)
            return np.array([f[1] + d[0], f[2] + d[1], f[3], f[4]])

        def base(x):
            xb = x[:4] + trim
            d = kf.acceleration()
            for _ in range(n):
                k1 = rate(xb, d)
                k2 = rate(xb + hs / 2 * k1, d)
                k3 = rate(xb + hs / 2 * k2, d)
                k4 = rate(xb + hs * k3, d)
                xb = xb + hs / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            return xb - trim

        kf.predict(delta - self.trim[2], base)

    def reference_state(self):
        z_d, zd_dot, _ = self.shaper.x
        gw, gth, gd = self.glide * zd_dot
        return np.array([gw, 0.0, gth, z_d]), gd


class Lqg(_Base):
    """LQR on ``(w, q, theta, z - z_d, int, fin)`` with the fin rate as the
    input, plus disturbance feed-forward, on the Kalman estimate."""

    def __init__(self, s: Settings, z0: float, u0: float, t0: float = 0.0,
                 weights=None):
        super().__init__(s, z0, u0, t0)
        self.weights = weights or dict(z=1 / 0.05 ** 2, integral=1 / 0.5 ** 2, theta=1 / 0.2 ** 2,
                                       w=0.0, q=1 / 0.5 ** 2, fin=1 / 0.3 ** 2, rate=1 / 0.5 ** 2)
        self.k = self._design()

    def _design(self):
        s, kf = self.s, self.kf
        h, n0 = s.h, kf.n0
        ad, bd = kf.ad[:n0, :n0], kf.bd[:n0]
        # design state: base (4), integral, previous fin, disturbance (n0 - 4)
        nd = n0 - 4
        n = 6 + nd
        a = np.zeros((n, n))
        b = np.zeros(n)
        a[:4, :4] = ad[:4, :4]
        a[:4, 6:] = ad[:4, 4:n0]
        a[:4, 5] = bd[:4]           # delta_k = delta_{k-1} + h v
        b[:4] = bd[:4] * h
        a[4, 4] = 1.0
        a[4, 3] = h                  # integral of z error
        a[5, 5] = 1.0
        b[5] = h
        dis = ad[4:n0, 4:n0] * 0.999  # slightly stable for the design (uncontrollable modes)
        a[6:, 6:] = dis
        wts = self.weights
        q = np.zeros(n)
        q[0], q[1], q[2], q[3], q[4], q[5] = (wts["w"], wts["q"], wts["theta"], wts["z"],
                                              wts["integral"], wts["fin"])
        qm = np.diag(q) * h
        r = np.array([[wts["rate"] * h]])
        p = sla.solve_discrete_are(a, b.reshape(-1, 1), qm, r)
        k = np.linalg.solve(r + b @ p @ b, (b @ p @ a).reshape(1, -1))
        return k.ravel()

    def step(self, t, u, z, theta, q, z_ref, z_valid=True):
        s = self.s
        self.measure(t, z, theta, q, z_valid)
        x = self.kf.x
        xr, dr = self.reference_state()
        e = x[:4] - xr
        if abs(e[3]) < s.integral_band:
            self.z_int += s.h * e[3]
        w0, th0, d0, _ = self.trim
        dev = self.delta - d0 - dr
        state = np.concatenate([e, [self.z_int, dev], self.kf.disturbance()])
        v = -self.k @ state
        delta = min(max(self.delta + s.h * v, -s.delta_max), s.delta_max)
        self.delta = delta
        f_p = self.speed(u)
        self.predict(u, delta)
        self.shaper.advance(z_ref, s.h)
        return f_p, delta


class PidCascade(_Base):
    """Depth -> pitch -> fin (Fossen's REMUS 100 depth autopilot) on the
    Kalman estimate: ``theta_d = theta_glide - sat(Kp_z e_z + Ki_z int e_z)``,
    ``delta = delta_ff - Kp_t (theta - theta_d) - Kd_t q - Ki_t int``."""

    def __init__(self, s: Settings, z0, u0, t0=0.0, gains=None):
        super().__init__(s, z0, u0, t0)
        self.g = gains or dict(kp_z=0.1, ki_z=0.005, theta_max=math.radians(30), kp_t=3.0,
                               kd_t=1.5, ki_t=0.0)
        self.t_int = 0.0

    def step(self, t, u, z, theta, q, z_ref, z_valid=True):
        s, g = self.s, self.g
        self.measure(t, z, theta, q, z_valid)
        x = self.kf.x
        xr, dr = self.reference_state()
        ez = x[3] - xr[3]
        if abs(ez) < s.integral_band:
            self.z_int += s.h * ez
        th_d = xr[2] + min(max(g["kp_z"] * ez + g["ki_z"] * self.z_int, -g["theta_max"]),
                           g["theta_max"])
        et = x[2] - th_d
        self.t_int += s.h * et
        w0, th0, d0, _ = self.trim
        delta = d0 + dr + g["kp_t"] * et + g["kd_t"] * x[1] + g["ki_t"] * self.t_int
        delta = min(max(delta, -s.delta_max), s.delta_max)
        self.delta = delta
        f_p = self.speed(u)
        self.predict(u, delta)
        self.shaper.advance(z_ref, s.h)
        return f_p, delta


#: The designs' tuning. Found by seeded random searches over Bryson-rule
#: scales (the maximum acceptable value of each weighted quantity) and the
#: filter's noise intensities, on the realistic four-FMU vehicle with the
#: paper's disturbances (2 noise seeds per draw; 220 draws for the LQG
#: designs, 160 for the PID cascade: a global search, then one round around
#: the best), scored by the RMS depth error at a fin standard deviation of
#: at most 4.5 deg: the same kind of search as AuvController's defaults
#: (docs/controller.md §13), which were also scored on plant-model errors.
#: LQR scales: z [m], integral [m s], theta [rad], q [rad/s], fin [rad],
#: fin rate [rad/s]; Kalman: random-walk intensity of the pitch acceleration
#: (heave: a tenth), oscillator amplitude factor and damping, white
#: acceleration noise on w' and q'.
TUNING = {
    0: dict(z=0.185, integral=0.657, theta=0.0422, q=0.164, fin=0.112, rate=1.83,
            qb=9.0e-06, amp=0.304, zeta=0.103, qp=3.18e-05),
    1: dict(z=0.142, integral=0.428, theta=0.948, q=0.982, fin=0.166, rate=4.96,
            qb=1.42e-07, amp=1.65, zeta=0.0147, qp=7.43e-07),
    2: dict(kp_z=0.0936, ki_z=0.00185, theta_max=math.radians(30), kp_t=4.32, kd_t=0.748,
            ki_t=0.0019, qb=2.66e-07, qp=8.27e-06),
}

#: The paper's disturbance frequencies (heave 1 rad/s, pitch 1.5 rad/s),
#: which the wave-state design models.
WAVE_OMEGA = (1.0, 1.5)


def design_disturbance(design: int) -> DisturbanceModel:
    """The Kalman filter's disturbance model of a design."""
    t = TUNING[design]
    omega = WAVE_OMEGA if design == 1 else (0.0, 0.0)
    amp = t.get("amp", 1.0)
    return DisturbanceModel(q_bias=(t["qb"] / 10, t["qb"]), omega=omega,
                            amplitude=(0.005 * amp, 0.025 * amp), zeta=t.get("zeta", 0.05))


def lqr_weights(t: dict) -> dict:
    """Bryson's rule: weight ``1 / scale^2`` per quantity."""
    return dict(z=1 / t["z"] ** 2, integral=1 / t["integral"] ** 2, theta=1 / t["theta"] ** 2,
                w=0.0, q=1 / t["q"] ** 2, fin=1 / t["fin"] ** 2, rate=1 / t["rate"] ** 2)


def make(design: int, s: Settings, z0: float, u0: float, t0: float = 0.0):
    """The controller of ``design`` (0: LQG, 1: LQG with wave states, 2:
    PID cascade) for settings ``s``, started from the measured ``z0``, ``u0``."""
    t = TUNING[design]
    s.q_plant = (t["qp"], t["qp"], 0.0, 0.0)
    if design == 2:
        gains = {k: t[k] for k in ("kp_z", "ki_z", "theta_max", "kp_t", "kd_t", "ki_t")}
        return PidCascade(s, z0, u0, t0, gains=gains)
    return Lqg(s, z0, u0, t0, weights=lqr_weights(t))
