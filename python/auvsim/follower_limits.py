"""The best altitude error any reference follower could achieve over a
seabed (docs/guidance.md, The limit), to show beside
what AuvGuidance achieves.

Both limits take the seabed along the vehicle's path, ``seabed(x(t))`` on a
time grid (``Track``), and a depth trajectory ``z(t)`` for the vehicle
bounded as the guidance bounds its reference: ``|z'| <= rate_max``,
``|z''| <= accel_max``, starting from the run's initial depth at rest. The
trajectory is discretised as the guidance integrates its reference:
piecewise-constant acceleration over each step ``h``, so the rate is
piecewise linear (its bound holds between the grid points too) and
``z_{k+1} = z_k + h (z'_k + z'_{k+1}) / 2`` (trapezoid). The error is the
altitude error ``seabed(x(t)) - z(t) - altitude_ref``, its RMS taken over
the grid points of the evaluation window ``t >= t0``.

* ``full_preview_limit``: knowing the whole seabed, the trajectory that
  minimises that RMS, with the hard floor ``z <= seabed - altitude_min``
  at every grid point: a convex QP (Clarabel, an interior-point solver
  shipped as a PyPI wheel, called directly). No follower, however it
  looks ahead, does better under the same bounds.
* ``causal_limit``: the best follower that knows the true seabed depth and
  its rate under the vehicle at each instant and nothing ahead, in the
  guidance's own form: a bounded critically damped follower with rate
  feed-forward, ``z'' = clamp(w^2 (r - z) + 2 w (r' - z'), -accel_max,
  accel_max)``, ``|z'| <= rate_max``, ``r = seabed - altitude_ref``, with
  the bandwidth ``w`` the best of a scan (``BANDWIDTHS``: 57 log-spaced
  values from 0.05 to 8 rad/s, those with ``w dt <= 0.8``: the discrete
  follower is stable for ``w dt < 1``). Its trajectory satisfies the
  QP's bounds (not necessarily its floor: reported as ``alt_min``), so
  where it keeps the floor its RMS is at least the full-preview one. It is
  the best of this one family, not a bound on every causal follower (over
  rough seabeds the same follower without the feed-forward can do
  better), and a guidance that looks ahead (AuvGuidance's forward beam)
  can beat it.

* ``preview_limit``: between the two, the best receding-horizon follower
  that knows the true seabed exactly ``L`` metres ahead of the vehicle along
  its path and nothing beyond (what a forward beam can show: the default
  45 deg beam reaches 5 m ahead from 5 m up, a 60 deg one 8.7 m): every
  ``REPLAN`` seconds it solves the full-preview QP over the next ``L / x' +
  HORIZON_BEYOND`` seconds, the target beyond the seen seabed held at the
  last seen depth and the floor applied only where seen, the acceleration
  piecewise constant over ``BLOCK`` seconds (OSQP, the operator-splitting
  solver cvxpy ships, called directly: the problem's matrices are fixed,
  only its vectors change), and flies the first ``REPLAN`` of the plan.
  Within the same bounds as the others, so never below the full-preview
  limit where it keeps the floor; not a bound on every follower with that
  preview (the plan ignores what it will see next), but what an optimal
  planner with exact knowledge of the seabed ``L`` ahead achieves.

Inputs:

* a shipped scenario: its own run (``track_from_run``): the true seabed
  under the vehicle is ``plant.z + sonar.altitude_true`` with
  ``altitude_true`` taken one communication step later: AuvSonar steps
  before the plant (Gauss-Seidel order), so the ``altitude_true`` of row
  ``k`` is that of the pose of row ``k - 1`` (checked on
  ``bottom-ramp-up`` against the ramp's formula: equal to 4e-15 m with the
  shift, up to 9 mm off without it, ``z' h``). Window ``t >= 40 s``, the
  issue's "altitude RMS after 40 s".
* the random-seabed campaign (``seabed_campaign``): the seabed points of
  run ``i``, regenerated with the campaign's own functions and seeds,
  interpolated as AuvSonar does (linear, constant beyond the ends), along
  the ``x(t)`` of a nominal run: the ``bottom-flat`` system (same start at
  the surface, u_ref = 2 m/s) run for the campaign's 120 s (the campaign's
  plant draws change ``x(t)`` by a few per cent, ignored). Window
  ``t >= 45 s``, the campaign's (``seabed_campaign.run_one``).

Command line (``out/follower-limits.md`` for the scenarios)::

    PYTHONPATH=python python -m auvsim.follower_limits scenarios [NAMES]
    PYTHONPATH=python python -m auvsim.follower_limits campaign --runs 20 --seed 1
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np
import numpy.typing as npt

if TYPE_CHECKING:
    from scipy.sparse import csc_matrix

_Array = npt.NDArray[np.float64]

ROOT = Path(__file__).resolve().parents[2]

#: The guidance's defaults (docs/guidance.md).
ALTITUDE_REF, ALTITUDE_MIN = 5.0, 2.0
#: Bound settings ``(rate_max [m/s], accel_max [m/s^2])``: the guidance's
#: defaults, and twice its acceleration.
BOUNDS = [(0.8, 0.15), (0.8, 0.3)]
#: Time grid of both limits [s].
DT = 0.1
#: Evaluation windows: the issue's "altitude RMS after 40 s" for the
#: shipped scenarios, the seabed campaign's "after 45 s".
SCENARIO_AFTER, CAMPAIGN_AFTER = 40.0, 45.0
#: Bandwidths [rad/s] the causal follower's scan tries (ratio 1.095), those
#: with ``w dt <= W_DT_MAX`` on a grid of ``dt``.
BANDWIDTHS = np.geomspace(0.05, 8.0, 57)
W_DT_MAX = 0.8
#: The full-preview QP's gap and feasibility tolerances (Clarabel's).
QP_TOLERANCE = 1e-10
#: The receding-horizon follower (``preview_limit``): its re-planning
#: interval, the length of its acceleration blocks and how far its horizon
#: reaches beyond the preview [s].
REPLAN, BLOCK, HORIZON_BEYOND = 0.2, 0.5, 4.0
#: OSQP's statuses whose iterate the follower flies (clipped to the
#: acceleration bound; counted unless "solved").
USABLE = ("solved", "solved inaccurate", "maximum iterations reached")
#: The bottom-following scenarios the ``scenarios`` command leaves out by
#: default, with the reason: over their flat seabed both limits are those
#: of bottom-flat (0), and after 40 s their guidance deliberately holds or
#: climbs through an echo outage, which no limit that knows the seabed
#: describes.
SKIPPED = {"bottom-outage-5s": "echo outage 60-65 s (hold)",
           "bottom-outage-20s": "echo outage 60-80 s (hold, then climb to 2 m)",
           "bottom-no-echo-max": "echo outage 60-65 s (equals bottom-outage-5s)"}


@dataclass(frozen=True)
class Track:
    """The seabed along the vehicle's path on a uniform time grid: ``t``
    [s], ``seabed`` the true seabed depth under the vehicle at ``t`` [m,
    positive down], ``seabed_rate`` its rate of change [m/s] (the seabed's
    slope times ``x'``), ``z0`` the vehicle's initial depth (at rest)."""
    t: _Array
    seabed: _Array
    seabed_rate: _Array
    z0: float = 0.0

    @property
    def dt(self) -> float:
        return float(self.t[1] - self.t[0])


def make_track(t: npt.ArrayLike, seabed: npt.ArrayLike, z0: float = 0.0,
               seabed_rate: npt.ArrayLike | None = None) -> Track:
    """A ``Track`` from the seabed depth on a uniform grid ``t``;
    ``seabed_rate`` defaults to the backward difference on the grid (what a
    follower knows at ``t_k``: the seabed under it now and one step ago;
    exactly slope times ``x'`` on a piecewise-linear seabed except the step
    after each corner, and for a wall the jump over one step)."""
    t = np.asarray(t, dtype=float)
    seabed = np.asarray(seabed, dtype=float)
    if t.ndim != 1 or len(t) < 3 or seabed.shape != t.shape:
        raise ValueError("t and seabed: 1-D arrays of the same length >= 3")
    h = np.diff(t)
    if not np.allclose(h, h[0], rtol=1e-6, atol=1e-9) or h[0] <= 0:
        raise ValueError("t: a uniform increasing grid")
    if seabed_rate is None:
        seabed_rate = np.concatenate([[0.0], np.diff(seabed) / h[0]])
    return Track(t, seabed, np.asarray(seabed_rate, dtype=float), float(z0))


def _grid(t0: float, t1: float, dt: float) -> _Array:
    n = int(math.floor((t1 - t0) / dt + 1e-9)) + 1
    return t0 + dt * np.arange(n)


def track_from_run(data: npt.NDArray[Any], dt: float = DT) -> Track:
    """The true seabed under a recorded bottom-following run (``time``,
    ``plant.z``, ``sonar.altitude_true``) on a grid of ``dt``: row ``k``'s
    seabed is ``plant.z[k] + sonar.altitude_true[k + 1]`` (AuvSonar steps
    before the plant: module docstring), so the last row is dropped."""
    t, z, a = data["time"], data["plant.z"], data["sonar.altitude_true"]
    seabed = z[:-1] + a[1:]
    tg = _grid(float(t[0]), float(t[-2]), dt)
    return make_track(tg, np.interp(tg, t[:-1], seabed), float(z[0]))


def track_from_points(points: _Array, t: _Array, x: _Array, z0: float = 0.0,
                      dt: float = DT) -> Track:
    """The seabed of ``points`` (rows ``x, depth``, linear between them and
    constant beyond the ends, as AuvSonar's points profile) along the path
    ``x(t)`` on a grid of ``dt``."""
    tg = _grid(float(t[0]), float(t[-1]), dt)
    xg = np.interp(tg, t, x)
    return make_track(tg, np.interp(xg, points[:, 0], points[:, 1]), z0)


@dataclass
class Limit:
    """One limit's result: the RMS altitude error over the window [m], the
    trajectory (``z``, ``v`` at the grid points, ``a`` the acceleration over
    each step), the closest approach to the seabed over the whole run, and
    for the causal follower its bandwidth and the scan."""
    rms: float
    z: _Array
    v: _Array
    a: _Array
    alt_min: float
    bandwidth: float = math.nan
    scan: dict[float, float] = field(default_factory=dict)
    solve_s: float = math.nan
    status: str = ""


def _rms(track: Track, z: _Array, t0: float, altitude_ref: float) -> float:
    win = track.t >= t0 - 1e-9
    if not win.any():
        raise ValueError(f"no grid point at or after t0 = {t0} s")
    e = (track.seabed - z - altitude_ref)[win]
    return float(np.sqrt(np.mean(e * e)))


def full_preview_qp(track: Track, t0: float, altitude_ref: float, altitude_min: float,
                    rate_max: float, accel_max: float
                    ) -> tuple[csc_matrix, _Array, csc_matrix, _Array, list[Any]]:
    """``full_preview_limit``'s QP in Clarabel's form: minimise ``x' P x / 2
    + q' x`` subject to ``A x + s = b``, ``s`` in the cones, for ``x = (z,
    v)`` at the grid points: the objective ``sum_i (z_i - target_i)^2 / m``
    over the window's ``m`` points (``P = 2 / m`` on their diagonal, ``q =
    -2 target / m``); the equalities ``z_0 = z0``, ``v_0 = 0`` and ``z_{k+1}
    - z_k = h (v_k + v_{k+1}) / 2``; the inequalities ``+/-(v_{k+1} - v_k)
    <= h accel_max``, ``+/-v <= rate_max`` and ``z <= seabed -
    altitude_min``. Returns ``(P, q, A, b, cones)``."""
    import clarabel
    import scipy.sparse as sp
    n, h = len(track.t), track.dt
    idx = np.nonzero(track.t >= t0 - 1e-9)[0]
    if len(idx) == 0:
        raise ValueError(f"no grid point at or after t0 = {t0} s")
    m = len(idx)
    weight = np.zeros(n)
    weight[idx] = 2.0 / m
    P = sp.block_diag([sp.diags(weight), sp.csc_matrix((n, n))], format="csc")
    q = np.zeros(2 * n)
    q[idx] = -2.0 * (track.seabed[idx] - altitude_ref) / m
    eye = sp.eye(n, format="csc")
    diff = sp.eye(n - 1, n, 1) - sp.eye(n - 1, n)      # x_{k+1} - x_k
    mean = 0.5 * h * (sp.eye(n - 1, n, 1) + sp.eye(n - 1, n))
    first = sp.csc_matrix(([1.0], ([0], [0])), shape=(1, n))
    zero_1, zero_d, zero_n = (sp.csc_matrix(s) for s in ((1, n), (n - 1, n), (n, n)))
    A = sp.bmat([[first, zero_1], [zero_1, first], [diff, -mean],        # equalities
                 [zero_d, diff], [zero_d, -diff],                         # acceleration
                 [zero_n, eye], [zero_n, -eye],                           # rate
                 [eye, zero_n]], format="csc")                            # floor
    b = np.concatenate([[track.z0, 0.0], np.zeros(n - 1),
                        np.full(2 * (n - 1), h * accel_max), np.full(2 * n, rate_max),
                        track.seabed - altitude_min])
    cones = [clarabel.ZeroConeT(n + 1), clarabel.NonnegativeConeT(2 * (n - 1) + 3 * n)]
    return P, q, A, b, cones


def full_preview_limit(track: Track, t0: float = SCENARIO_AFTER,
                       altitude_ref: float = ALTITUDE_REF, altitude_min: float = ALTITUDE_MIN,
                       rate_max: float = BOUNDS[0][0], accel_max: float = BOUNDS[0][1]) -> Limit:
    """The trajectory that minimises the RMS altitude error over ``t >=
    t0`` knowing the whole seabed, subject to ``|z'| <= rate_max``,
    ``|z''| <= accel_max``, ``z <= seabed - altitude_min`` and ``z(0) =
    z0``, ``z'(0) = 0`` (module docstring): the QP of ``full_preview_qp``
    in the depths and rates at the grid points, solved by Clarabel (called
    directly: cvxpy's modelling of the same problem, which
    tests/test_follower_limits.py solves too, cost as much as the solve).
    Raises ``RuntimeError`` unless the solver reports an optimum."""
    import clarabel
    P, q, A, b, cones = full_preview_qp(track, t0, altitude_ref, altitude_min, rate_max,
                                        accel_max)
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    # Tighter than Clarabel's 1e-8 defaults: the window's RMS then agrees
    # with cvxpy's scaled model of the same problem (tests/test_follower_limits.py
    # asks 1e-7 m).
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = QP_TOLERANCE
    # First without iterative refinement of each KKT solve: the same
    # iterations to the same tolerances (the RMS within 4e-9 m of the refined
    # solve's on the first 20 campaign draws), 40 % less time; a solve that
    # does not reach them is repeated with it.
    t_start = time.perf_counter()
    for refine in (False, True):
        settings.iterative_refinement_enable = refine
        solution = clarabel.DefaultSolver(P, q, A, b, cones, settings).solve()
        if solution.status == clarabel.SolverStatus.Solved:
            break
    solve_s = time.perf_counter() - t_start
    status = str(solution.status)
    if solution.status != clarabel.SolverStatus.Solved:
        raise RuntimeError(f"full-preview QP: Clarabel returned {status}")
    n, h = len(track.t), track.dt
    x = np.asarray(solution.x)
    zv, vv = x[:n], x[n:]
    return Limit(_rms(track, zv, t0, altitude_ref), zv, vv, np.diff(vv) / h,
                 float(np.min(track.seabed - zv)), solve_s=solve_s, status=status)


def preview_limit(track: Track, x: npt.ArrayLike, preview: float, t0: float = SCENARIO_AFTER,
                  altitude_ref: float = ALTITUDE_REF, altitude_min: float = ALTITUDE_MIN,
                  rate_max: float = BOUNDS[0][0], accel_max: float = BOUNDS[0][1]) -> Limit:
    """The receding-horizon follower with ``preview`` metres of exact
    seabed ahead (module docstring) over ``track``, ``x`` the vehicle's
    path on the track's grid [m]. ``status`` counts the re-plans whose
    floor could not be kept (then solved without it) and those the solver
    did not solve to its tolerance (``USABLE``); raises ``RuntimeError`` if
    one fails outright."""
    import osqp
    import scipy.sparse as sp
    n, h = len(track.t), track.dt
    x = np.asarray(x, dtype=float)
    if x.shape != track.t.shape:
        raise ValueError("x: the path on the track's grid")
    speed = max((x[-1] - x[0]) / (track.t[-1] - track.t[0]), 1e-3)
    per_block, replan = max(1, round(BLOCK / h)), max(1, round(REPLAN / h))
    blocks = math.ceil((preview / speed + HORIZON_BEYOND) / (per_block * h))
    m = per_block * blocks
    expand = np.kron(np.eye(blocks), np.ones((per_block, 1)))  # grid steps from blocks
    j, i = np.arange(m)[:, None], np.arange(m)[None, :]
    # From (z, v) now, under the accelerations a_i over the steps: v_j = v +
    # h sum_{i<=j} a_i, z_j = z + h (j+1) v + h^2 sum_{i<=j} (j - i + 1/2) a_i
    # (trapezoid), at the ends of steps j = 0..m-1.
    rate = h * np.tril(np.ones((m, m))) @ expand
    depth = h * h * np.where(i <= j, j - i + 0.5, 0.0) @ expand
    ahead = h * np.arange(1, m + 1)
    big = 1e9
    solver = osqp.OSQP()
    solver.setup(P=sp.csc_matrix(2.0 * depth.T @ depth), q=np.zeros(blocks),
                 A=sp.csc_matrix(np.vstack([np.eye(blocks), rate, depth])),
                 l=np.full(blocks + 2 * m, -big), u=np.full(blocks + 2 * m, big),
                 verbose=False, eps_abs=1e-6, eps_rel=1e-6, max_iter=50_000)
    z, v = np.empty(n), np.empty(n)
    z[0], v[0] = track.z0, 0.0
    no_floor = inaccurate = 0
    plan = np.zeros(replan)
    t_start = time.perf_counter()
    for k in range(n - 1):
        if k % replan == 0:
            idx = np.minimum(np.arange(k + 1, k + 1 + m), n - 1)
            seen = x[idx] <= x[k] + preview
            last = idx[seen][-1] if seen.any() else k
            seabed = np.where(seen, track.seabed[idx], track.seabed[last])
            free = z[k] + ahead * v[k]
            upper = np.concatenate([np.full(blocks, accel_max), np.full(m, rate_max - v[k]),
                                    np.where(seen, seabed - altitude_min - free, big)])
            lower = np.concatenate([np.full(blocks, -accel_max), np.full(m, -rate_max - v[k]),
                                    np.full(m, -big)])
            solver.update(q=2.0 * depth.T @ (free - (seabed - altitude_ref)), l=lower, u=upper)
            res = solver.solve(raise_error=False)
            if "infeasible" in res.info.status:
                no_floor += 1
                upper[blocks + m:] = big
                solver.update(u=upper)
                res = solver.solve(raise_error=False)
            if res.info.status not in USABLE or res.x is None or not np.all(np.isfinite(res.x)):
                raise RuntimeError(f"preview QP at t = {track.t[k]:.1f} s: {res.info.status}")
            inaccurate += res.info.status != "solved"
            plan = (expand @ np.clip(res.x, -accel_max, accel_max))[:replan]
        v[k + 1] = np.clip(v[k] + h * plan[k % replan], -rate_max, rate_max)
        z[k + 1] = z[k] + 0.5 * h * (v[k] + v[k + 1])
    return Limit(_rms(track, z, t0, altitude_ref), z, v, np.diff(v) / h,
                 float(np.min(track.seabed - z)), solve_s=time.perf_counter() - t_start,
                 status=f"floor dropped {no_floor}, inaccurate {inaccurate}")


def follow(track: Track, bandwidths: npt.ArrayLike, altitude_ref: float = ALTITUDE_REF,
           rate_max: npt.ArrayLike = BOUNDS[0][0],
           accel_max: npt.ArrayLike = BOUNDS[0][1]) -> tuple[_Array, _Array, _Array]:
    """The bounded critically damped follower with rate feed-forward over
    ``track`` for each bandwidth (vectorised): ``a_k = clamp(w^2 (r_k -
    z_k) + 2 w (r'_k - v_k), -accel_max, accel_max)``, ``v_{k+1} =
    clamp(v_k + h a_k, -rate_max, rate_max)``, ``z_{k+1} = z_k + h (v_k +
    v_{k+1}) / 2`` from ``z0`` at rest. ``rate_max`` and ``accel_max`` are
    numbers or one per bandwidth. Returns ``z, v`` of shape ``(n,
    len(bandwidths))`` and the acceleration flown over each step ``(n - 1,
    len(bandwidths))``. The step is written as in-place operations on two
    scratch rows (the same arithmetic in the same order as the formulas:
    the loop over the ~1200 grid points is the cost, not the width)."""
    w = np.atleast_1d(np.asarray(bandwidths, dtype=float))
    n, h = len(track.t), track.dt
    vm = np.broadcast_to(np.asarray(rate_max, dtype=float), w.shape)
    am = np.broadcast_to(np.asarray(accel_max, dtype=float), w.shape)
    vm_neg, am_neg = -vm, -am
    r = track.seabed - altitude_ref
    rd = track.seabed_rate
    z = np.empty((n, len(w)))
    v = np.empty((n, len(w)))
    z[0], v[0] = track.z0, 0.0
    w2, w1 = w * w, 2.0 * w
    a, b = np.empty(len(w)), np.empty(len(w))
    for k in range(n - 1):
        np.subtract(r[k], z[k], out=a)
        np.multiply(w2, a, out=a)
        np.subtract(rd[k], v[k], out=b)
        np.multiply(w1, b, out=b)
        np.add(a, b, out=a)
        np.maximum(a, am_neg, out=a)   # clamp: np.clip's arithmetic, cheaper per call
        np.minimum(a, am, out=a)
        vn, zn = v[k + 1], z[k + 1]
        np.multiply(h, a, out=vn)
        np.add(v[k], vn, out=vn)
        np.maximum(vn, vm_neg, out=vn)
        np.minimum(vn, vm, out=vn)
        np.add(v[k], vn, out=zn)
        np.multiply(0.5 * h, zn, out=zn)
        np.add(z[k], zn, out=zn)
    return z, v, np.diff(v, axis=0) / h


def causal_limits(track: Track, t0: float = SCENARIO_AFTER, altitude_ref: float = ALTITUDE_REF,
                  bounds: Sequence[tuple[float, float]] = BOUNDS,
                  bandwidths: npt.ArrayLike | None = None) -> list[Limit]:
    """``causal_limit`` for each ``(rate_max, accel_max)`` of ``bounds``, all
    bandwidths of every bound in one pass of ``follow``."""
    if bandwidths is None:
        bandwidths = BANDWIDTHS[BANDWIDTHS * track.dt <= W_DT_MAX]
    w = np.atleast_1d(np.asarray(bandwidths, dtype=float))
    if len(w) == 0:
        raise ValueError(f"no bandwidth to scan on a grid of {track.dt} s")
    bounds = list(bounds)
    vm = np.repeat([vm for vm, _ in bounds], len(w))
    am = np.repeat([am for _, am in bounds], len(w))
    z, v, a = follow(track, np.tile(w, len(bounds)), altitude_ref, vm, am)
    out = []
    for i in range(len(bounds)):
        cols = range(i * len(w), (i + 1) * len(w))
        rms = [_rms(track, z[:, j], t0, altitude_ref) for j in cols]
        best = i * len(w) + int(np.argmin(rms))
        out.append(Limit(min(rms), z[:, best], v[:, best], a[:, best],
                         float(np.min(track.seabed - z[:, best])),
                         bandwidth=float(w[best - i * len(w)]),
                         scan={float(wi): ri for wi, ri in zip(w, rms)}))
    return out


def causal_limit(track: Track, t0: float = SCENARIO_AFTER, altitude_ref: float = ALTITUDE_REF,
                 rate_max: float = BOUNDS[0][0], accel_max: float = BOUNDS[0][1],
                 bandwidths: npt.ArrayLike | None = None) -> Limit:
    """The follower of ``follow`` with the bandwidth of ``bandwidths``
    (default: those of ``BANDWIDTHS`` with ``w dt <= W_DT_MAX``) that gives
    the smallest RMS altitude error over ``t >= t0`` (the first on a tie);
    ``scan`` holds the RMS of every bandwidth."""
    return causal_limits(track, t0, altitude_ref, [(rate_max, accel_max)], bandwidths)[0]


def limits(track: Track, t0: float, bounds: Sequence[tuple[float, float]] = BOUNDS,
           altitude_ref: float = ALTITUDE_REF, altitude_min: float = ALTITUDE_MIN,
           x: _Array | None = None,
           previews: Sequence[float] = ()) -> dict[tuple[float, float], dict[str, Limit]]:
    """Both limits for each ``(rate_max, accel_max)`` of ``bounds``, and the
    receding-horizon follower for each preview length of ``previews`` [m]
    (keys ``"preview L"``; needs the path ``x`` on the track's grid)."""
    if previews and x is None:
        raise ValueError("limits: previews need the path x")
    out = {}
    causal = causal_limits(track, t0, altitude_ref, bounds)
    for (vm, am), causal_row in zip(bounds, causal):
        row = {"full": full_preview_limit(track, t0, altitude_ref, altitude_min, vm, am),
               "causal": causal_row}
        for length in previews:
            assert x is not None  # checked above
            row[f"preview {length:g}"] = preview_limit(track, x, length, t0, altitude_ref,
                                                       altitude_min, vm, am)
        out[(vm, am)] = row
    return out


# --- the shipped scenarios -------------------------------------------------------------------

def scenario_names(names: list[str] | None = None) -> list[str]:
    """``names``, or every ``bottom-*`` scenario but those of ``SKIPPED``."""
    from .scenarios import SCENARIOS
    if names:
        unknown = [n for n in names if n not in SCENARIOS or not SCENARIOS[n].bottom]
        if unknown:
            raise SystemExit(f"not a bottom-following scenario: {', '.join(unknown)}")
        return list(names)
    return [n for n in SCENARIOS if n.startswith("bottom-") and n not in SKIPPED]


def _bounds_label(vm: float, am: float) -> str:
    return f"{vm:g} m/s, {am:g} m/s^2"


def scenarios_table(rows: dict[str, dict[str, Any]], bounds: Sequence[tuple[float, float]],
                    after: float, dt: float) -> str:
    """The Markdown table of the ``scenarios`` command: per scenario the
    run's own altitude RMS after ``after`` and its guidance's part, and
    for each bound setting the full-preview RMS and the causal RMS with its
    bandwidth."""
    head = ["run: altitude RMS [m]", "run: guidance part [m]"]
    for vm, am in bounds:
        b = _bounds_label(vm, am)
        head += [f"full preview ({b}) [m]", f"causal ({b}) [m] (w [rad/s])"]
    lines = [f"Altitude error RMS after {after:g} s, altitude_ref {ALTITUDE_REF:g} m; "
             f"limits on a {dt:g} s grid (python/auvsim/follower_limits.py); "
             "run: the scenario's six-FMU run (`rms_after_40`, `guidance_rms` of "
             "metrics.bottom_metrics).", "",
             "| scenario | " + " | ".join(head) + " |", "|---" * (len(head) + 1) + "|"]
    for name, r in rows.items():
        cells = [f"{r['run_rms']:.3f}", f"{r['guidance_rms']:.3f}"
                 if math.isfinite(r["guidance_rms"]) else "-"]
        for bnd in bounds:
            lim = r["limits"][bnd]
            cells += [f"{lim['full'].rms:.3f}",
                      f"{lim['causal'].rms:.3f} ({lim['causal'].bandwidth:.2f})"]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    lines += ["", "w: the causal follower's best bandwidth of the scan (over a flat seabed "
              "every w that has settled by then gives about 0)."]
    return "\n".join(lines) + "\n"


def run_scenarios(names: list[str], dist: Path, bounds: Sequence[tuple[float, float]] = BOUNDS,
                  after: float = SCENARIO_AFTER, dt: float = DT,
                  progress: bool = True) -> dict[str, dict[str, Any]]:
    """Run each scenario's FMUs and compute both limits over its seabed."""
    from .metrics import bottom_metrics
    from .native import unsupported
    from .scenarios import SCENARIOS
    rows = {}
    for name in names:
        t_start = time.perf_counter()
        # The native master where it can run the system (the same
        # recording), fmpy where it cannot (a PythonFMU in the loop).
        why = unsupported(SCENARIOS[name].build(dist))
        master = "fmpy" if why else "native"
        data = SCENARIOS[name].run(dist, master=master)
        run_s = time.perf_counter() - t_start
        m = bottom_metrics(data)
        err = data["sonar.altitude_true"][data["time"] >= after] - ALTITUDE_REF
        t_start = time.perf_counter()
        lim = limits(track_from_run(data, dt), after, bounds)
        rows[name] = {"run_rms": float(np.sqrt(np.mean(err ** 2))),
                      "guidance_rms": m.get("guidance_rms", math.nan) if after == 40.0
                      else math.nan, "limits": lim}
        if progress:
            qp = max(v["full"].solve_s for v in lim.values())
            print(f"{name}: run {run_s:.1f} s in the {master} master"
                  + (f" ({why})" if why else "")
                  + f", limits {time.perf_counter() - t_start:.2f} s "
                  f"(QP solve at most {qp:.2f} s)", flush=True)
    return rows


# --- the random-seabed campaign --------------------------------------------------------------

def nominal_path(dist: Path, stop_time: float = 120.0) -> tuple[_Array, _Array, float]:
    """``t``, ``x(t)`` and the initial depth of the ``bottom-flat`` system
    run for ``stop_time`` (the campaign's runs start and speed up alike)."""
    from .scenarios import SCENARIOS
    sc = SCENARIOS["bottom-flat"]
    d = sc.build(dist).run(stop_time, sc.step)
    return d["time"], d["plant.x"], float(d["plant.z"][0])


def campaign_seabeds(n: int, seed: int) -> list[tuple[int, _Array]]:
    """The seabed points of the first ``n`` runs of ``seabed-campaign
    --seed seed``, from the campaign's own draws and generator."""
    from . import seabed_campaign as sc
    return [(r["index"], sc.fractal_seabed(np.random.default_rng(
        np.random.SeedSequence(r["seabed_seed"])))) for r in sc.draws(n, seed)]


def run_campaign(n: int, seed: int, dist: Path, bounds: Sequence[tuple[float, float]] = BOUNDS,
                 after: float = CAMPAIGN_AFTER, dt: float = DT, progress: bool = True,
                 previews: Sequence[float] = ()) -> list[dict[str, Any]]:
    """Both limits (and the receding-horizon follower of each preview
    length of ``previews``) over the first ``n`` campaign seabeds along the
    nominal path; one dict per seabed (``index``, ``limits``)."""
    t, x, z0 = nominal_path(dist)
    rows = []
    for index, points in campaign_seabeds(n, seed):
        t_start = time.perf_counter()
        tr = track_from_points(points, t, x, z0, dt)
        lim = limits(tr, after, bounds, x=np.interp(tr.t, t, x), previews=previews)
        rows.append({"index": index, "limits": lim})
        if progress:
            cells = "; ".join(f"{vm:g}/{am:g}: full {v['full'].rms:.3f}, causal "
                              f"{v['causal'].rms:.3f} (w {v['causal'].bandwidth:.2f})"
                              + "".join(f", {k} {r.rms:.3f}" for k, r in v.items()
                                        if k.startswith("preview"))
                              for (vm, am), v in lim.items())
            print(f"seabed {index}: {cells} [{time.perf_counter() - t_start:.2f} s]",
                  flush=True)
    return rows


def _guidance_campaign(path: Path, n: int, seed: int) -> _Array | None:
    """The campaign's own altitude RMS of the first ``n`` runs from its
    ``runs.csv``, if there is one of the same seed with them all."""
    if not path.exists():
        return None
    import csv
    with path.open() as f:
        rows = {int(r["index"]): r for r in csv.DictReader(f)}
    try:
        if any(int(rows[i]["seed"]) != seed or rows[i]["alt_rms_m"] == "" for i in range(n)):
            return None
        return np.array([float(rows[i]["alt_rms_m"]) for i in range(n)])
    except KeyError:
        return None


def campaign_table(rows: list[dict[str, Any]], bounds: Sequence[tuple[float, float]],
                   after: float, dt: float, seed: int, guidance: _Array | None = None) -> str:
    """min / median / max over the campaign seabeds of each limit (and of
    the campaign's own runs if given)."""
    def stats(a: npt.ArrayLike) -> str:
        a = np.asarray(a, dtype=float)
        return f"{a.min():.3f} / {np.median(a):.3f} / {a.max():.3f}"
    lines = [f"Altitude error RMS after {after:g} s over the first {len(rows)} seabeds of "
             f"`seabed-campaign --seed {seed}` along the nominal path (bottom-flat's x(t)), "
             f"{dt:g} s grid: min / median / max [m].", "",
             "| quantity | min / median / max [m] |", "|---|---|"]
    if guidance is not None:
        lines.append(f"| the campaign's runs (runs.csv alt_rms_m) | {stats(guidance)} |")
    for bnd in bounds:
        b = _bounds_label(*bnd)
        full = [r["limits"][bnd]["full"].rms for r in rows]
        causal = [r["limits"][bnd]["causal"] for r in rows]
        lines += [f"| full preview ({b}) | {stats(full)} |"]
        for key in [k for k in rows[0]["limits"][bnd] if k.startswith("preview")]:
            lines.append(f"| receding horizon, {key[len('preview '):]} m of exact preview ({b}) | "
                         f"{stats([r['limits'][bnd][key].rms for r in rows])} |")
        lines += [f"| causal ({b}) | {stats([c.rms for c in causal])} |",
                  f"| causal ({b}): best w [rad/s] | {stats([c.bandwidth for c in causal])} |",
                  f"| causal ({b}): closest approach [m] | "
                  f"{stats([c.alt_min for c in causal])} |"]
    return "\n".join(lines) + "\n"


# --- command line ----------------------------------------------------------------------------

def _bounds_arg(text: str) -> tuple[float, float]:
    """``RATE,ACCEL`` of ``--bounds``."""
    try:
        vm, am = (float(s) for s in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected RATE_MAX,ACCEL_MAX, got {text!r}") from None
    if vm <= 0 or am <= 0:
        raise argparse.ArgumentTypeError("bounds must be positive")
    return vm, am


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m auvsim.follower_limits",
        description="The best altitude error any rate- and acceleration-bounded reference "
                    "follower could achieve (full preview: a QP; causal: the best-tuned "
                    "critically damped follower) over the bottom-* scenarios' seabeds or the "
                    "random-seabed campaign's.")
    sub = ap.add_subparsers(dest="cmd", required=True)
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--dist", type=Path, default=ROOT / "dist", help="the packaged FMUs")
    common.add_argument("--bounds", type=_bounds_arg, action="append", metavar="RATE,ACCEL",
                        help="a bound setting rate_max [m/s], accel_max [m/s^2] (repeatable; "
                             "default: 0.8,0.15 and 0.8,0.3)")
    common.add_argument("--dt", type=float, default=DT, help="time grid [s] (default 0.1)")
    common.add_argument("--after", type=float, default=None,
                        help="evaluation window t >= AFTER [s] (default: 40 for the "
                             "scenarios, 45 for the campaign)")
    s = sub.add_parser("scenarios", parents=[common],
                       help="the shipped bottom-* scenarios (their own runs' seabeds)")
    s.add_argument("names", nargs="*", help="scenarios (default: every bottom-* but "
                   + ", ".join(SKIPPED) + ")")
    s.add_argument("--out", type=Path, default=ROOT / "out" / "follower-limits.md")
    c = sub.add_parser("campaign", parents=[common],
                       help="the first N seabeds of the random-seabed campaign")
    c.add_argument("--runs", type=int, default=20)
    c.add_argument("--preview", type=lambda t: tuple(float(v) for v in t.split(",") if v),
                   default=(), metavar="L,L,...",
                   help="also the receding-horizon follower with L m of exact preview (e.g. "
                        "5,10,20; about 10-40 s per seabed and length)")
    c.add_argument("--seed", type=int, default=1)
    c.add_argument("--guidance-runs", type=Path,
                   default=ROOT / "out" / "seabed-campaign" / "runs.csv",
                   help="the campaign's runs.csv to show beside (if present, same seed)")
    c.add_argument("--out", type=Path, default=ROOT / "out" / "follower-limits-campaign.md")
    args = ap.parse_args(argv)
    bounds = args.bounds or BOUNDS
    t_start = time.perf_counter()
    if args.cmd == "scenarios":
        after = SCENARIO_AFTER if args.after is None else args.after
        by_scenario = run_scenarios(scenario_names(args.names), args.dist, bounds, after, args.dt)
        md = scenarios_table(by_scenario, bounds, after, args.dt)
    else:
        after = CAMPAIGN_AFTER if args.after is None else args.after
        rows = run_campaign(args.runs, args.seed, args.dist, bounds, after, args.dt,
                            previews=args.preview)
        guidance = (_guidance_campaign(args.guidance_runs, args.runs, args.seed)
                    if after == CAMPAIGN_AFTER else None)
        md = campaign_table(rows, bounds, after, args.dt, args.seed, guidance)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(md)
    print()
    print(md)
    print(f"-> {args.out} ({time.perf_counter() - t_start:.1f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
