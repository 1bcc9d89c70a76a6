"""PNG plots of a run (matplotlib, Agg backend)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib
import numpy.typing as npt

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

DEG = 180.0 / math.pi


def plant_states(data: npt.NDArray[Any], title: str, path: Path) -> None:
    t = data["time"]
    fig, ax = plt.subplots(3, 2, figsize=(11, 8), sharex=True)
    panels = [
        ("plant.u", "u [m/s]", 1.0), ("plant.z", "z [m] (down)", 1.0),
        ("plant.w", "w [m/s]", 1.0), ("plant.theta", "theta [deg]", DEG),
        ("plant.q", "q [deg/s]", DEG), ("plant.delta", "delta [deg]", DEG),
    ]
    for a, (col, label, scale) in zip(ax.flat, panels):
        a.plot(t, data[col] * scale)
        a.set_ylabel(label)
        a.grid(True, alpha=0.3)
    ax[0][1].invert_yaxis()
    for a in ax[-1]:
        a.set_xlabel("t [s]")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


PLOTS = {"plant-states": plant_states}


def _finish(fig: Figure, ax: Axes | npt.NDArray[Any], title: str, path: Path) -> None:
    for a in (ax.flat if hasattr(ax, "flat") else [ax]):
        a.grid(True, alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _column(data: npt.NDArray[Any], name: str) -> npt.NDArray[Any] | None:
    """``data[name]``, or None for a controller without that output (the
    textbook baselines have no funnels)."""
    assert data.dtype.names is not None  # a structured recording
    return data[name] if name in data.dtype.names else None


def speed(data: npt.NDArray[Any], title: str, path: Path) -> None:
    """Paper Fig. 2: forward speed with its funnel around u_d (whole run and
    the first 5 s)."""
    t = data["time"]
    u, u_ref, f = data["plant.u"], data["controller.u_ref"], _column(data, "controller.funnel_u")
    fig, ax = plt.subplots(1, 2, figsize=(11, 4), width_ratios=[2, 1])
    for a, end in zip(ax, (t[-1], min(5.0, t[-1]))):
        k = t <= end
        a.plot(t[k], u[k], label="u")
        a.plot(t[k], u_ref[k], "k--", label="u_d")
        if f is not None:
            a.fill_between(t[k], (u_ref - f)[k], (u_ref + f)[k], color="C0", alpha=0.12,
                           label="funnel u_d +/- F_u")
        a.set_xlabel("t [s]")
        a.set_ylim(min(u.min(), 0.8) - 0.1, max(u.max(), 2.0) + 0.2)
    ax[0].set_ylabel("u [m/s]")
    ax[1].set_title("first 5 s")
    ax[0].legend(loc="lower right")
    _finish(fig, ax, title, path)


def depth(data: npt.NDArray[Any], title: str, path: Path) -> None:
    """Paper Fig. 3/6: depth, its reference and the funnel of the look-ahead
    error drawn around the tracked reference."""
    t = data["time"]
    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True, height_ratios=[3, 1])
    z_d, f = data["controller.z_d"], _column(data, "controller.funnel_z")
    ax[0].plot(t, data["plant.z"], label="z")
    ax[0].plot(t, z_d, "k--", label="z_d (tracked reference)")
    if f is not None:
        ax[0].fill_between(t, z_d - f, z_d + f, color="C0", alpha=0.15, label="z_d +/- F_z")
    ax[0].invert_yaxis()
    ax[0].set_ylabel("depth [m] (down)")
    ax[0].legend(loc="upper right")
    ax[1].plot(t, data["plant.z"] - z_d, label="z - z_d")
    e = _column(data, "controller.e_z")
    if e is not None and f is not None:
        ax[1].plot(t, e, label="e_z (look-ahead)")
        ax[1].plot(t, f, "k:", label="+/- F_z")
        ax[1].plot(t, -f, "k:")
    lim = 1.5 * max(float(abs(data["plant.z"] - z_d if e is None else e).max()), 0.05)
    ax[1].set_ylim(-lim, lim)
    ax[1].set_xlabel("t [s]")
    ax[1].set_ylabel("error [m]")
    ax[1].legend(loc="upper right", fontsize=8)
    _finish(fig, ax, title, path)


def states(data: npt.NDArray[Any], title: str, path: Path) -> None:
    """Paper Fig. 4/7: w, theta, q with the observer's estimates."""
    t = data["time"]
    fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    for a, (name, est, label, scale) in zip(ax, [
            ("w", "w_hat", "w [m/s]", 1.0), ("theta", "theta_hat", "theta [deg]", DEG),
            ("q", "q_hat", "q [deg/s]", DEG)]):
        a.plot(t, data[f"plant.{name}"] * scale, label=name)
        a.plot(t, data[f"controller.{est}"] * scale, "--", label=f"{name} estimated")
        a.set_ylabel(label)
        a.legend(loc="upper right", fontsize=8)
    ax[-1].set_xlabel("t [s]")
    _finish(fig, ax, title, path)


def controls(data: npt.NDArray[Any], title: str, path: Path) -> None:
    """Paper Fig. 5/8: the control laws' outputs."""
    t = data["time"]
    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    ax[0].plot(t, data["controller.F_P"])
    ax[0].set_ylabel("F_P [N]")
    ax[1].plot(t, data["controller.delta"] * DEG)
    ax[1].set_ylabel("delta [deg]")
    ax[1].set_xlabel("t [s]")
    _finish(fig, ax, title, path)


def funnels(data: npt.NDArray[Any], title: str, path: Path) -> None:
    """Both errors normalised by their funnels: inside means |e|/F < 1."""
    t = data["time"]
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(t, data["controller.e_u"] / data["controller.funnel_u"], label="e_u / F_u")
    ax.plot(t, data["controller.e_z"] / data["controller.funnel_z"], label="e_z / F_z")
    ax.axhline(1.0, color="k", ls=":")
    ax.axhline(-1.0, color="k", ls=":")
    ax.set_ylim(-1.2, 1.2)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("e / F")
    ax.legend(loc="lower right")
    _finish(fig, ax, title, path)


def devices(data: npt.NDArray[Any], title: str, path: Path) -> None:
    """Four-FMU runs (docs/devices.md): shaft speed, thrust demanded vs delivered,
    measured vs true depth and speed."""
    t = data["time"]
    fig, ax = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    ax[0].plot(t, data["thruster.rpm"], label="rpm")
    ax[0].plot(t, data["thruster.rpm_cmd"], "--", label="rpm command", lw=0.8)
    ax[0].set_ylabel("shaft speed [rpm]")
    ax[0].legend(loc="upper right", fontsize=8)
    ax[1].plot(t, data["thruster.F_demand"], label="demanded (controller F_P)")
    ax[1].plot(t, data["thruster.thrust"], label="delivered (plant F_P)")
    ax[1].set_ylabel("thrust [N]")
    ax[1].legend(loc="upper right", fontsize=8)
    ax[2].plot(t, data["plant.z"], label="true z")
    ax[2].plot(t, data["sensor.z_meas"], lw=0.6, label="measured z")
    ax[2].set_ylabel("depth [m] (down)")
    ax[2].invert_yaxis()
    ax[2].legend(loc="lower right", fontsize=8)
    late = t >= 40.0
    ax[3].plot(t[late], data["sensor.z_meas"][late] - data["plant.z"][late], lw=0.6,
               label="measured - true z [m]")
    ax[3].plot(t[late], data["sensor.u_meas"][late] - data["plant.u"][late], lw=0.6,
               label="measured - true u [m/s]")
    ax[3].set_ylabel("measurement error")
    ax[3].legend(loc="upper right", fontsize=8)
    ax[3].set_xlabel("t [s]")
    _finish(fig, ax, title, path)


PLOTS.update({"speed": speed, "depth": depth, "states": states, "controls": controls,
              "funnels": funnels, "devices": devices})


def _beam_hits(data: npt.NDArray[Any], angle: float, half_width: float, r_col: str,
               valid_col: str) -> tuple[npt.NDArray[Any], npt.NDArray[Any]]:
    """Where each valid return of a beam lies, placed as for a flat seabed
    (along the cone's edge nearest the vertical), in (x, z)."""
    import numpy as np
    psi = angle + data["plant.theta"]
    edge = psi - np.sign(psi) * np.minimum(np.abs(psi), half_width)
    r = data[r_col]
    ok = data[valid_col] > 0.5
    return (data["plant.x"] + r * np.sin(edge))[ok], (data["plant.z"] + r * np.cos(edge))[ok]


def profile(data: npt.NDArray[Any], title: str, path: Path) -> None:
    """Bottom following (docs/guidance.md): the x-z profile with the seabed (truth:
    vehicle depth + true altitude), the guidance's seabed estimate, the
    vehicle's path, the reference and the two beams' returns."""
    x, z = data["plant.x"], data["plant.z"]
    seabed = z + data["sonar.altitude_true"]
    fig, ax = plt.subplots(1, 1, figsize=(11, 5))
    w = math.radians(3.0)
    for angle, col, label in [(0.0, "down", "down-beam returns"),
                              (math.pi / 4, "forward", "forward-beam returns")]:
        hx, hz = _beam_hits(data, angle, w, f"sonar.range_{col}", f"sonar.valid_{col}")
        ax.plot(hx[::10], hz[::10], ".", ms=2, alpha=0.5, label=label)
    ax.plot(x, seabed, "k", lw=1.5, label="seabed (truth)")
    ax.plot(x, data["guidance.seabed_depth_hat"], "--", lw=0.8, label="seabed estimate")
    ax.plot(x, z, lw=1.2, label="vehicle")
    ax.plot(x, data["guidance.z_ref"], ":", lw=1.0, label="z_ref (guidance)")
    ax.invert_yaxis()
    ax.set_xlabel("x [m]")
    ax.set_ylabel("depth [m] (down)")
    ax.legend(loc="lower left", fontsize=8)
    _finish(fig, ax, title, path)


def altitude(data: npt.NDArray[Any], title: str, path: Path) -> None:
    """Bottom following: true and estimated altitude against the reference,
    the error, and the guidance mode."""
    t = data["time"]
    a = data["sonar.altitude_true"]
    fig, ax = plt.subplots(3, 1, figsize=(9, 8), sharex=True, height_ratios=[2, 2, 1])
    ax[0].plot(t, a, label="altitude (truth)")
    ax[0].plot(t, data["guidance.altitude_hat"], "--", lw=0.8, label="altitude estimate")
    ax[0].axhline(5.0, color="k", lw=0.6, ls=":", label="altitude_ref")
    ax[0].axhline(2.0, color="r", lw=0.6, ls=":", label="altitude_min")
    ax[0].set_ylabel("altitude [m]")
    ax[0].legend(loc="upper right", fontsize=8)
    late = t >= 20.0
    ax[1].plot(t[late], a[late] - 5.0, lw=0.8)
    ax[1].set_ylabel("altitude - 5 m [m]")
    ax[2].step(t, data["guidance.mode"], where="post")
    ax[2].set_yticks([0, 1, 2], ["following", "holding", "climbing"])
    ax[2].set_xlabel("t [s]")
    _finish(fig, ax, title, path)


PLOTS.update({"profile": profile, "altitude": altitude})
