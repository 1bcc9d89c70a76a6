"""Control metrics of a closed-loop run, computed from the recorded FMU
outputs (columns ``plant.*`` and ``controller.*`` of a run)."""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

import numpy as np
import numpy.typing as npt

DEG = 180.0 / math.pi

#: A run's recording: the structured array of a master (``time`` and the
#: ``fmu.variable`` columns) or the same columns as a dict of arrays.
Recording = npt.NDArray[Any] | Mapping[str, npt.NDArray[np.float64]]
_Array = npt.NDArray[np.float64]


def settling_time(t: _Array, x: _Array, target: float, tol: float) -> float:
    """First time after which |x - target| <= tol for the rest of the run
    (inf if it never settles, 0 if always inside)."""
    bad = np.nonzero(np.abs(x - target) > tol)[0]
    if len(bad) == 0:
        return 0.0
    i = bad[-1] + 1
    return float(t[i]) if i < len(t) else math.inf


def chatter_rms(t: _Array, x: _Array, after: float) -> float:
    """RMS of the step-to-step increments of x for t >= after."""
    d = np.diff(x[t >= after])
    return float(np.sqrt(np.mean(d * d))) if len(d) else 0.0


def fin_std(t: _Array, delta: _Array, after: float = 40.0) -> float:
    """Standard deviation of the fin angle for t >= after."""
    x = delta[t >= after]
    return float(np.std(x)) if len(x) else math.nan


def fin_moving_average_deviation(t: _Array, delta: _Array, after: float = 40.0,
                                 window: float = 1.0) -> float:
    """RMS of the fin's deviation from its centred ``window``-second moving
    average for t >= after (points within half a window of the end
    excluded): the fin's activity above 1 Hz, which the step-to-step
    increments understate when the fin moves every sample."""
    h = float(np.median(np.diff(t)))
    n = max(1, int(round(window / h)))
    half = n // 2
    kernel = np.ones(n) / n
    ma = np.convolve(delta, kernel, mode="same")
    idx = np.nonzero(t >= after)[0]
    idx = idx[(idx >= half) & (idx < len(t) - half)]
    d = delta[idx] - ma[idx]
    return float(np.sqrt(np.mean(d * d))) if len(d) else math.nan


def rms_between(t: _Array, x: _Array, target: float, t0: float = 60.0, t1: float = 90.0) -> float:
    """RMS of x - target over [t0, t1]."""
    sel = (t >= t0) & (t <= t1)
    e = x[sel] - target
    return float(np.sqrt(np.mean(e * e))) if len(e) else math.nan


def closed_loop_metrics(data: Recording, u_ref: float = 2.0, z_ref: float | None = 20.0,
                        observer_after: float = 5.0, last: float = 10.0) -> dict[str, float]:
    """The metrics of docs/controller.md §12-13 for a run against constant
    references (``z_ref=None`` for a trajectory: the step-response metrics
    are NaN). Columns a controller does not output (the baseline has no
    funnels) give NaN."""
    t = data["time"]
    u, z = data["plant.u"], data["plant.z"]
    names = set(data.dtype.names or ()) if hasattr(data, "dtype") else set(data)

    def c(n: str) -> _Array:
        key = f"controller.{n}"
        return data[key] if key in names else np.full(len(t), math.nan)
    after = t >= observer_after
    tail = t >= t[-1] - last
    nan = math.nan
    m = {
        "u_settle_2pct": settling_time(t, u, u_ref, 0.02 * abs(u_ref)),
        "z_settle_2pct": settling_time(t, z, z_ref, 0.02 * abs(z_ref)) if z_ref is not None else nan,
        "z_overshoot": (float(max(0.0, np.max((z - z_ref) * np.sign(z_ref - z[0]))))
                        if z_ref is not None else nan),
        "z_final_error": float(abs(z[-1] - z_ref)) if z_ref is not None else nan,
        "z_last_error": float(np.max(np.abs(z[tail] - z_ref))) if z_ref is not None else nan,
        "delta_peak_deg": float(np.max(np.abs(c("delta"))) * DEG),
        "F_P_peak": float(np.max(np.abs(c("F_P")))),
        "delta_chatter_rms_deg": chatter_rms(t, c("delta"), 10.0) * DEG,
        "delta_std_deg": fin_std(t, c("delta")) * DEG,
        "delta_ma_dev_deg": fin_moving_average_deviation(t, c("delta")) * DEG,
        "z_rms_60_90": rms_between(t, z, z_ref) if z_ref is not None else nan,
        "F_P_chatter_rms": chatter_rms(t, c("F_P"), 10.0),
        "obs_theta_err_deg": float(np.max(np.abs(c("theta_hat") - data["plant.theta"])[after]) * DEG),
        "obs_q_err_degps": float(np.max(np.abs(c("q_hat") - data["plant.q"])[after]) * DEG),
        "obs_w_err": float(np.max(np.abs(c("w_hat") - data["plant.w"])[after])),
        "funnel_u_closest": float(np.max(np.abs(c("e_u")) / c("funnel_u"))),
        "funnel_z_closest": float(np.max(np.abs(c("e_z")) / c("funnel_z"))),
        "funnel_breaches": (int(c("funnel_breaches")[-1])
                            if np.isfinite(c("funnel_breaches")[-1]) else nan),
        "F_z_at_30s": float(np.interp(30.0, t, c("funnel_z"))) if t[-1] >= 30 else math.nan,
        "theta_peak_deg": float(np.max(np.abs(data["plant.theta"])) * DEG),
        "z_track_max": float(np.max(np.abs(z - c("z_d"))[after])),
    }
    return m


#: Column order and formats of the metrics table.
TABLE = [
    ("u_settle_2pct", "u 2% [s]", "{:.2f}"),
    ("z_settle_2pct", "z 2% [s]", "{:.1f}"),
    ("z_overshoot", "z overshoot [m]", "{:.4f}"),
    ("z_final_error", "final abs(z-z_d) [m]", "{:.2e}"),
    ("z_last_error", "max abs(z-z_d) last 10 s [m]", "{:.4f}"),
    ("delta_peak_deg", "peak abs(delta) [deg]", "{:.1f}"),
    ("F_P_peak", "peak abs(F_P) [N]", "{:.1f}"),
    ("z_rms_60_90", "RMS z-z_d 60-90 s [m]", "{:.4f}"),
    ("delta_chatter_rms_deg", "delta increments RMS [deg]", "{:.3f}"),
    ("delta_std_deg", "delta std after 40 s [deg]", "{:.2f}"),
    ("delta_ma_dev_deg", "delta - 1 s mean, RMS [deg]", "{:.2f}"),
    ("F_P_chatter_rms", "F_P chatter RMS [N]", "{:.2e}"),
    ("obs_theta_err_deg", "obs theta err [deg]", "{:.3f}"),
    ("obs_q_err_degps", "obs q err [deg/s]", "{:.3f}"),
    ("obs_w_err", "obs w err [m/s]", "{:.4f}"),
    ("funnel_u_closest", "max abs(e_u)/F_u", "{:.2f}"),
    ("funnel_z_closest", "max abs(e_z)/F_z", "{:.2f}"),
    ("funnel_breaches", "breaches", "{:d}"),
    ("theta_peak_deg", "peak abs(theta) [deg]", "{:.1f}"),
    ("z_track_max", "max abs(z - z_d) after 5 s [m]", "{:.3f}"),
]


def _table(rows: Mapping[str, Mapping[str, float]], columns: Sequence[tuple[str, str, str]],
           missing: str, infinite: str) -> str:
    """``rows`` (scenario -> metrics) as a Markdown table of ``columns``
    ``(key, label, format)``; NaN or absent values print as ``missing``,
    infinite ones as ``infinite``."""
    head = "| scenario | " + " | ".join(label for _, label, _ in columns) + " |"
    lines = [head, "|---" * (len(columns) + 1) + "|"]
    for name, m in rows.items():
        cells = []
        for key, _, fmt in columns:
            v = m.get(key)
            if v is None or (isinstance(v, float) and math.isnan(v)):
                cells.append(missing)
            elif isinstance(v, float) and math.isinf(v):
                cells.append(infinite)
            else:
                cells.append(fmt.format(v))
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def markdown_table(rows: Mapping[str, Mapping[str, float]]) -> str:
    """The closed-loop metrics as a Markdown table."""
    return _table(rows, TABLE, "n/a", "inf")


def bottom_metrics(data: Recording, altitude_ref: float = 5.0,
                   window_x: tuple[float, float] | None = None,
                   window_t: tuple[float, float] | None = None, last: float = 10.0,
                   tol: float = 0.10) -> dict[str, float]:
    """The metrics of docs/guidance.md for a bottom-following run: when the true
    altitude settles within ``tol`` of ``altitude_ref`` (for good), its
    largest error over the last ``last`` seconds, over a horizontal window
    ``(x0, x1)`` (a slope) or time window ``(t0, t1)`` (an echo outage)
    its largest and RMS error, the closest approach to the seabed after
    5 s, the fin's activity, breaches and the largest guidance mode reached
    after the first second (0 following, 1 holding, 2 climbing); the
    altitude error RMS after 40 s (``rms_after_40``) and, when the run
    records ``guidance.z_ref``, its guidance part (``guidance_rms``: the
    true seabed minus the reference minus ``altitude_ref``) and controller
    part (``controller_rms``: ``plant.z - guidance.z_ref``), after 40 s;
    with ``guidance.seabed_depth_hat``, the seabed estimate's largest error
    after 5 s (``estimate_err_max``)."""
    t = data["time"]
    a = data["sonar.altitude_true"]
    err = a - altitude_ref
    bad = np.nonzero(np.abs(err) > tol)[0]
    settle = float(t[bad[-1] + 1]) if len(bad) and bad[-1] + 1 < len(t) else (
        math.inf if len(bad) else 0.0)
    tail = t >= t[-1] - last
    m = {
        "settle_10cm": settle,
        "alt_err_last": float(np.max(np.abs(err[tail]))),
        "alt_min": float(np.min(a[t >= 5.0])),
        "delta_std_deg": fin_std(t, data["controller.delta"]) * DEG,
        "delta_ma_dev_deg": fin_moving_average_deviation(t, data["controller.delta"]) * DEG,
        "breaches": int(data["controller.funnel_breaches"][-1]),
        "mode_max": int(np.max(data["guidance.mode"][t >= 1.0])),
        "win_max": math.nan,
        "win_rms": math.nan,
    }
    w = None
    if window_x is not None:
        x = data["plant.x"]
        w = (x >= window_x[0]) & (x <= window_x[1])
        m["settle_10cm"] = math.nan  # a trajectory: no settling
    if window_t is not None:
        w = (t >= window_t[0]) & (t <= window_t[1])
    if w is not None:
        m["win_max"] = float(np.max(np.abs(err[w])))
        m["win_rms"] = float(np.sqrt(np.mean(err[w] ** 2)))
    # docs/guidance.md: the altitude error after 40 s and its two parts, the
    # guidance's reference against the true seabed and the controller's
    # tracking of that reference (alt - ref = guidance part - controller
    # part, exactly). The true seabed is plant.z + sonar.altitude_true of the
    # same row, as the altitude metrics above take altitude_true as
    # recorded (AuvSonar steps before the plant, so it is the altitude of
    # the previous row's pose: the seabed so formed is off by z' h, a few
    # mm; auvsim.follower_limits.track_from_run pairs the rows exactly).
    late = t >= 40.0
    m["rms_after_40"] = _rms(err[late])
    names = set(data.dtype.names or ()) if hasattr(data, "dtype") else set(data)
    if "guidance.z_ref" in names:
        m["guidance_rms"], m["controller_rms"] = reference_parts(data, 40.0, altitude_ref)
    if "guidance.seabed_depth_hat" in names:
        m["estimate_err_max"] = seabed_estimate_error(data)
    return m


def reference_parts(data: Recording, after: float, altitude_ref: float = 5.0) -> tuple[float, float]:
    """The RMS over ``t >= after`` of a bottom-following run's two parts of
    its altitude error: the guidance's (true seabed ``plant.z +
    sonar.altitude_true`` - ``guidance.z_ref`` - ``altitude_ref``) and the
    controller's (``plant.z - guidance.z_ref``); the altitude error is their
    difference."""
    late = data["time"] >= after
    z, z_ref, a = data["plant.z"], data["guidance.z_ref"], data["sonar.altitude_true"]
    return _rms((z + a - z_ref - altitude_ref)[late]), _rms((z - z_ref)[late])


def seabed_estimate_error(data: Recording, after: float = 5.0) -> float:
    """The largest error of the guidance's seabed estimate against the true
    seabed under the vehicle for ``t >= after`` (the estimate is 0 before
    the first echo: those rows are left out; NaN if no row is left)."""
    hat = data["guidance.seabed_depth_hat"]
    seen = (data["time"] >= after) & (hat != 0.0)
    err = np.abs(hat - data["plant.z"] - data["sonar.altitude_true"])[seen]
    return float(np.max(err)) if len(err) else math.nan


def _rms(e: _Array) -> float:
    """RMS of ``e`` (NaN when empty)."""
    return float(np.sqrt(np.mean(e * e))) if len(e) else math.nan


#: Column order and formats of the bottom-following table.
BOTTOM_TABLE = [
    ("settle_10cm", "within 10 cm from [s]", "{:.1f}"),
    ("alt_err_last", "max abs(alt - 5) last 10 s [m]", "{:.3f}"),
    ("win_max", "window: max abs(alt - 5) [m]", "{:.3f}"),
    ("win_rms", "window: RMS [m]", "{:.3f}"),
    ("alt_min", "closest approach [m]", "{:.2f}"),
    ("delta_std_deg", "fin std after 40 s [deg]", "{:.2f}"),
    ("delta_ma_dev_deg", "fin - 1 s mean [deg]", "{:.2f}"),
    ("breaches", "breaches", "{:d}"),
    ("mode_max", "max mode", "{:d}"),
    ("rms_after_40", "alt RMS after 40 s [m]", "{:.3f}"),
    ("guidance_rms", "guidance part after 40 s [m]", "{:.3f}"),
    ("controller_rms", "controller part after 40 s [m]", "{:.3f}"),
    ("estimate_err_max", "seabed estimate max error after 5 s [m]", "{:.2f}"),
]


def bottom_table(rows: Mapping[str, Mapping[str, float]]) -> str:
    """The bottom-following metrics as a Markdown table."""
    return _table(rows, BOTTOM_TABLE, "-", "never")
