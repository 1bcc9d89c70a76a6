"""The baselines' campaign table (`python -m auvsim baselines --campaign N`,
docs/controller.md §13): every controller over the realistic campaign's
draws through the fmpy runner. AuvController's runs there must be the
campaign's own: the same draw through `auv-campaign` (the Rust host, a
second master) gives the same last-10-s error to the bit; each baseline
design runs a draw to the end with finite metrics; the table's fractions
and order statistics are what the rows say."""

import math

import numpy as np
import pytest

from auvsim import baselines, campaign
from auvsim.structure import build_baseline


def test_the_controllers_campaign_runs_are_the_campaign_hosts(binary, plant_fmu):
    dist = plant_fmu.parent
    runs = campaign.draw(3, 1, 60.0, realistic=True)[1:3]
    ahrs = campaign.draw(3, 1, 60.0, realistic=True, ahrs=True)[2:3]
    host = campaign.run_chunk(runs + ahrs, str(dist), str(binary))
    labels = ["AuvController (defaults)"] * len(runs) + ["AuvController + AHRS"] * len(ahrs)
    for run, h, label in zip(runs + ahrs, host, labels):
        mine = baselines.campaign_one((label, run, str(dist)))
        assert mine["last_10s"] == h["last_error"], (run["index"], mine, h)
        assert mine["overshoot"] == pytest.approx(max(0.0, h["overshoot"]), abs=1e-12)
        assert mine["breaches"] == h["breaches"] == 0
        # auv-campaign takes the fin after 40 s one sample later (the output
        # of the step from 40 s on): the same statistic within a sample.
        assert mine["fin_std_deg"] == pytest.approx(h["fin_std_deg"], abs=0.01)


@pytest.fixture(scope="module")
def with_baseline(plant_fmu, tmp_path_factory):
    """A dist folder: the packaged FMUs (linked) and the PythonFMU baseline
    built from python/baseline, as `python -m auvsim export` builds it."""
    d = tmp_path_factory.mktemp("dist")
    for f in plant_fmu.parent.glob("*.fmu"):
        (d / f.name).symlink_to(f)
    build_baseline(d / "baseline")
    return d


@pytest.mark.parametrize("label", [c for c in baselines.CONTROLLERS if "AuvController" not in c])
def test_every_baseline_design_runs_a_campaign_draw(label, with_baseline):
    run = campaign.draw(1, 1, 60.0, realistic=True)[0]
    m = baselines.campaign_one((label, run, str(with_baseline)))
    assert m["breaches"] is None, "the baselines have no funnel"
    for k in ("last_10s", "rms_40_60", "fin_std_deg", "fin_increments_deg", "fin_ma_dev_deg"):
        assert math.isfinite(m[k]) and m[k] >= 0.0, (label, k, m)
    # Every design brings the vehicle to 20 m: within half a metre over the
    # last 10 s, whatever its tuning.
    assert m["last_10s"] < 0.5, (label, m)


def test_the_campaign_table_counts_what_the_rows_say():
    rows = []
    for c in baselines.CONTROLLERS:
        for i, last in enumerate([0.03, 0.07, 0.12, 0.05]):
            rows.append({"controller": c, "index": i, "seed": 1, "last_10s": last,
                         "rms_40_60": 0.01 * (i + 1), "overshoot": 0.02, "fin_std_deg": 4.0,
                         "fin_increments_deg": 0.3, "fin_ma_dev_deg": 3.0,
                         "breaches": (1 if i == 2 else 0) if "AuvController" in c else None})
    md = baselines.campaign_markdown(rows, 4, 1).splitlines()
    body = [line for line in md if line.startswith("| ") and "---" not in line][1:]
    assert [line.split(" | ")[0][2:] for line in body] == list(baselines.CONTROLLERS)
    cells = {line.split(" | ")[0][2:]: line.split(" | ") for line in body}
    ours = cells["AuvController (defaults)"]
    # 3 of 4 within 10 cm (0.12 m is not), 2 of 4 within 5 cm (0.05 m is).
    assert ours[1:3] == ["75.0 %", "50.0 %"]
    assert ours[3] == f"{np.median([3, 7, 12, 5]):.2f} / {np.percentile([3, 7, 12, 5], 99):.1f} / 12.0"
    assert ours[4] == "2.50" and ours[-1] == "1 |"
    assert cells["LQG"][-1] == "- |"
