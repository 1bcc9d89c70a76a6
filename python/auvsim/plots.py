"""PNG plots of a run (matplotlib, Agg backend)."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

DEG = 180.0 / math.pi


def plant_states(data, title: str, path: Path):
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
