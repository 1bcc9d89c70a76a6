"""The bottom-following campaign over random seabeds (docs/guidance.md) end to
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


def test_one_beam_keeps_altitude_min_over_the_draws_it_used_to_hit(plant_fmu, tmp_path):
    """The unseen-rise bound (docs/guidance.md item 5) on the packaged FMUs:
    the campaign's one-beam runs that came closest before it (draws 63 and
    5 of seed 1 went 2.8 m and 0.5 m into the seabed, 148 to 0.18 m above
    it) stay at least altitude_min (2 m) above the seabed at the default
    slope_unseen, and the same draws with slope_unseen = 0 (a flat worst
    case, which never binds at these rates) still go below 1 m: the bound
    is what keeps them clear."""
    from auvsim import native
    runs = {r["index"]: r for r in sc.draws(149, 1)}
    altimeters = {"default": {"use_forward": False},
                  "no bound": {"use_forward": False, "slope_unseen": 0.0}}
    jobs = []
    for index in (63, 5, 148):
        file = sc.write_seabed(runs[index], tmp_path)
        jobs += [(s, 120.0, 0.01) for s in sc.draw_systems(runs[index], plant_fmu.parent, file,
                                                           altimeters)]
    closest = [sc.run_metrics(d)["closest_m"] for d in native.run_many(jobs)]
    bounded, unbounded = closest[0::2], closest[1::2]
    assert min(bounded) >= 2.0, bounded
    assert max(unbounded) < 1.0, unbounded
