"""Independent reference implementation of the AuvPlant equations.

Written from the paper (eq. 1-9, Table 1) and the corrections listed in
docs/plant-model.md, in Python with NumPy/SciPy, sharing no code with the
Rust crates. Tests compare the FMU against it:

* ``TABLE1``: Table 1 as printed, keyed by the FMU's parameter names;
* ``derivatives``: eq. (1) solved for (u', w', q') with the inertia matrix (4);
* ``simulate_zoh``: DOP853 (rtol 1e-10 by default) over each communication
  interval with the inputs held, i.e. the Co-Simulation semantics;
* ``level_trim``: the level-flight trim by ``scipy.optimize.fsolve``.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np
import numpy.typing as npt
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve

#: Table 1 of the paper, SI units, under the FMU's variable names.
TABLE1 = {
    "W": 299.0, "B": 306.0, "m": 30.48, "Iyy": 3.45,
    "zG": 0.0, "zB": -0.0196, "xG": 0.0, "yG": 0.0, "xB": 0.0, "yB": 0.0,
    "X_qq": -1.5, "X_udot": -16.0, "X_wq": -20.0, "X_qdelta": 2.5,
    "X_ww": 17.0, "X_wdelta": 4.6, "X_deltadelta": 1.0,
    "Z_qdot": -1.93, "Z_wdot": -35.5, "Z_uq": -5.22, "Z_uw": -28.6,
    "Z_uudelta": -6.15, "Z_wabsw": -131.0, "Z_qabsq": -0.632,
    "M_qdot": -4.88, "M_wdot": -1.93, "M_uq": -2.0, "M_uw": 24.0,
    "M_uudelta": -6.15, "M_wabsw": -3.18, "M_qabsq": -188.0,
}

#: Not in Table 1: surge drag, 0 as printed.
EXTRA_DEFAULTS = {"X_uabsu": 0.0}

STATE_NAMES = ("u", "w", "q", "theta", "z", "x")


def params(**overrides: float) -> dict[str, float]:
    p = dict(TABLE1)
    p.update(EXTRA_DEFAULTS)
    p.update(overrides)
    return p


def derivatives(x: Sequence[float] | npt.NDArray[np.float64], F_P: float, delta: float, Z_H: float,
                M_P: float, p: Mapping[str, float]) -> npt.NDArray[np.float64]:
    """Time derivative of [u, w, q, theta, z, x] with held inputs."""
    u, w, q, th, z, xh = x
    s, c = np.sin(th), np.cos(th)
    m = p["m"]
    WB = p["W"] - p["B"]
    X = (p["X_qq"] * q * q + p["X_wq"] * w * q + p["X_qdelta"] * u * q * delta
         + p["X_ww"] * w * w + p["X_wdelta"] * delta * u * w
         + p["X_deltadelta"] * u * u * delta * delta + p["X_uabsu"] * u * abs(u)
         - m * q * w - WB * s + F_P)
    Z = (p["Z_uq"] * u * q + p["Z_uw"] * u * w + p["Z_uudelta"] * u * u * delta
         + p["Z_wabsw"] * w * abs(w) + p["Z_qabsq"] * q * abs(q)
         + m * u * q + WB * c + Z_H)
    M = (p["M_uq"] * u * q + p["M_uw"] * u * w + p["M_uudelta"] * u * u * delta
         + p["M_wabsw"] * w * abs(w) + p["M_qabsq"] * q * abs(q)
         - (p["zG"] * p["W"] - p["zB"] * p["B"]) * s
         - (p["xG"] * p["W"] - p["xB"] * p["B"]) * c + M_P)
    mass = np.array([
        [m - p["X_udot"], 0.0, 0.0],
        [0.0, m - p["Z_wdot"], -p["Z_qdot"]],
        [0.0, -p["M_wdot"], p["Iyy"] - p["M_qdot"]],
    ])
    du, dw, dq = np.linalg.solve(mass, [X, Z, M])
    return np.array([du, dw, dq, q, -u * s + w * c, u * c + w * s])


def simulate_zoh(x0: npt.ArrayLike, times: Sequence[float] | npt.NDArray[np.float64],
                 inputs: Sequence[Sequence[float]] | npt.NDArray[np.float64],
                 p: Mapping[str, float], rtol: float = 1e-10,
                 atol: float = 1e-12) -> npt.NDArray[np.float64]:
    """States at ``times`` with ``inputs[k] = (F_P, delta, Z_H, M_P)`` held on
    [times[k], times[k+1]]. Returns an array of shape (len(times), 6)."""
    out = np.empty((len(times), 6))
    out[0] = x = np.asarray(x0, dtype=float)
    for k in range(len(times) - 1):
        args = tuple(inputs[k]) + (p,)
        sol = solve_ivp(lambda t, y, args=args: derivatives(y, *args), (times[k], times[k + 1]), x,
                        method="DOP853", rtol=rtol, atol=atol)
        if not sol.success:
            raise RuntimeError(sol.message)
        x = sol.y[:, -1]
        out[k + 1] = x
    return out


def level_trim(u: float, p: Mapping[str, float], Z_H: float = 0.0,
               M_P: float = 0.0) -> tuple[float, ...]:
    """(w, theta, delta, F_P) for level flight at speed u."""
    def residual(v: npt.NDArray[np.float64]) -> list[float]:
        w, th, d, fp = v
        f = derivatives([u, w, 0.0, th, 0.0, 0.0], fp, d, Z_H, M_P, p)
        return [f[0], f[1], f[2], f[4]]
    sol, info, ier, msg = fsolve(residual, [0.0, 0.0, 0.0, 0.0], xtol=1e-14, full_output=True)
    if ier != 1:
        raise RuntimeError(msg)
    return tuple(sol)


def relative_error(result: npt.NDArray[np.float64],
                   reference: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """Per state: max over time of |result - reference| divided by the
    reference's range scale max(max|reference|, 1e-3)."""
    scale = np.maximum(np.abs(reference).max(axis=0), 1e-3)
    error: npt.NDArray[np.float64] = (np.abs(result - reference) / scale).max(axis=0)
    return error
