"""The bottom-following campaign over random seabeds (issue #14) end to
end: the seabeds are slope-limited and reproducible from (seed, index),
and a small campaign on a local Dask cluster runs the six packaged FMUs
with no failure and writes its report (the full 200-run campaign is
`python -m auvsim seabed-campaign`, docs/guidance.md)."""

import math
import subprocess
import sys
from pathlib import Path

import numpy as np

from auvsim import seabed_campaign as sc

ROOT = Path(__file__).resolve().parent.parent


def test_seabeds_are_reproducible_and_slope_limited():
    runs = sc.draws(5, 3)
    assert runs == sc.draws(8, 3)[:5]
    for r in runs:
        a = sc.fractal_seabed(np.random.default_rng(np.random.SeedSequence(r["seabed_seed"])))
        b = sc.fractal_seabed(np.random.default_rng(np.random.SeedSequence(r["seabed_seed"])))
        assert np.array_equal(a, b)
        slope = np.abs(np.diff(a[:, 1]) / np.diff(a[:, 0]))
        assert slope.max() <= math.tan(math.radians(15.0)) + 1e-12
        assert (a[a[:, 0] <= 60.0, 1] == 25.0).all(), "flat where the vehicle dives"
        assert 1.0 < np.std(a[a[:, 0] > 60.0, 1]) < 10.0, "a seabed with relief"


def test_a_small_campaign_runs_on_dask(plant_fmu, tmp_path):
    out = tmp_path / "campaign"
    p = subprocess.run([sys.executable, "-m", "auvsim", "seabed-campaign", "--runs", "4",
                        "--workers", "2", "--no-progress", "--dist", str(plant_fmu.parent),
                        "--out", str(out)],
                       capture_output=True, text=True, cwd=ROOT,
                       env={"PYTHONPATH": str(ROOT / "python"), "PATH": ""})
    assert p.returncode == 0, p.stdout + p.stderr
    rows = (out / "runs.csv").read_text().splitlines()
    assert len(rows) == 5 and all(',"",' in r for r in rows[1:]), rows
    assert len(list((out / "seabeds").glob("seabed-*.csv"))) == 4
    text = (out / "summary.md").read_text()
    assert "| never_closer_than_1m_fraction | 1 |" in text, text
    assert (out / "histograms.png").stat().st_size > 1000
