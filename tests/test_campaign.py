"""The Monte-Carlo campaign end to end (docs/performance.md): 20 seeded draws through
Dask on a local cluster with one and with two workers give identical
results; the report files are written; replaying a draw reproduces it. The
runs execute the packaged FMUs through target/release/auv-campaign."""

import json
import math
import random
import subprocess
import sys
from pathlib import Path

import pytest

from auvsim import campaign

ROOT = Path(__file__).resolve().parent.parent


def test_draws_depend_only_on_seed_and_index():
    a, b = campaign.draw(20, 5), campaign.draw(40, 5)
    assert a == b[:20]
    assert campaign.draw(20, 6) != a
    for r in a:
        for name, value in r["plant"].items():
            nominal = campaign.ref.TABLE1[name]
            if name == "B":
                continue
            assert min(0.8 * nominal, 1.2 * nominal) <= value <= max(0.8 * nominal, 1.2 * nominal)
        net = r["plant"]["B"] - r["plant"]["W"]
        assert abs(net / r["plant"]["W"] - 7 / 299) < 0.011


def test_campaign_on_dask_is_identical_for_one_and_two_workers(binary, plant_fmu, tmp_path):
    dist = plant_fmu.parent
    _, one, _ = campaign.run_campaign(20, 3, dist, duration=40.0, workers=1, chunk=3,
                                      progress=False)
    runs, two, timing = campaign.run_campaign(20, 3, dist, duration=40.0, workers=2, chunk=3,
                                            progress=False)
    assert [r["index"] for r in two] == list(range(20))
    assert one == two
    assert 0 < timing["startup_s"] and 0 < timing["compute_s"] < timing["wall_s"]
    s = campaign.write_report(runs, two, tmp_path, 40.0, timing, 2)
    for name in ("runs.csv", "summary.md", "worst.csv", "histograms.png", "scatter.png"):
        assert (tmp_path / name).stat().st_size > 0, name
    assert s["failed"] == 0 and s["settled_fraction"] == 1.0
    assert len((tmp_path / "runs.csv").read_text().splitlines()) == 21


def test_replay_reproduces_a_draw(binary, plant_fmu):
    runs = campaign.draw(20, 3, 40.0)
    direct = campaign.run_chunk(runs[7:8], str(plant_fmu.parent), str(binary))[0]
    out = subprocess.run([sys.executable, "-m", "auvsim", "campaign", "--seed", "3",
                          "--replay", "7", "--duration", "40", "--dist", str(plant_fmu.parent)],
                         capture_output=True, text=True, cwd=ROOT,
                         env={"PYTHONPATH": str(ROOT / "python"), "PATH": ""})
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout) == direct


def test_set_reaches_the_controller_and_a_wrong_name_is_an_error(binary, plant_fmu):
    """`campaign --set NAME=VALUE`: the value reaches AuvController in every
    draw (the same draw with the realistic sensor differs with and without
    it, and the command line's replay equals it); an unknown name fails
    the run with its name."""
    dist = str(plant_fmu.parent)
    base = campaign.draw(2, 4, 20.0, realistic=True)
    tuned = campaign.draw(2, 4, 20.0, realistic=True, controller={"model_uncertainty": 0.07})
    assert all(r["controller"] == {"model_uncertainty": 0.07} for r in tuned)
    a, b = (campaign.run_chunk(r, dist, str(binary)) for r in (base, tuned))
    assert a[1]["delta_chatter_deg"] != b[1]["delta_chatter_deg"]
    out = subprocess.run([sys.executable, "-m", "auvsim", "campaign", "--seed", "4", "--realistic",
                          "--replay", "1", "--duration", "20", "--dist", dist,
                          "--set", "model_uncertainty=0.07"],
                         capture_output=True, text=True, cwd=ROOT,
                         env={"PYTHONPATH": str(ROOT / "python"), "PATH": ""})
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout) == b[1]
    wrong = campaign.draw(1, 4, 20.0, controller={"no_such_parameter": 1.0})
    assert campaign.run_chunk(wrong, dist, str(binary)) == [
        {"index": 0, "failed": "no variable no_such_parameter"}]


def test_known_model_sets_the_internal_model_to_each_draws_plant(binary, plant_fmu):
    """`campaign --known-model` (a diagnostic of what model error costs):
    every draw's controller gets that draw's plant as its internal model.
    The realistic campaign's (seed 1) three worst draws, 132, 567 and 283
    (24, 17 and 17 cm off under the nominal model), are each within 6.5 cm
    (2.3, 6.1 and 3.7 cm) with no breach when the model is known
    (docs/controller.md §13)."""
    dist = str(plant_fmu.parent)
    runs = campaign.draw(1000, 1, 60.0, realistic=True, known_model=True)
    assert all(r["controller"] == r["plant"] and r["known_model"] for r in runs)
    misses = [runs[i] for i in (132, 567, 283)]
    nominal = campaign.run_chunk([{k: v for k, v in r.items()
                                   if k not in ("controller", "known_model")} for r in misses],
                                 dist, str(binary))
    known = campaign.run_chunk(misses, dist, str(binary))
    assert all(r["last_error"] > 0.15 for r in nominal), nominal
    assert all(r["last_error"] < 0.065 and r["breaches"] == 0 for r in known), known
    part = campaign.draw(2, 1, 60.0, realistic=True, known_model=["M_uw", "Z_uw"])
    assert all(r["controller"] == {k: r["plant"][k] for k in ("M_uw", "Z_uw")} for r in part)
    with pytest.raises(ValueError, match="no AuvPlant parameter M_ww"):
        campaign.draw(1, 1, known_model=["M_ww"])


def test_campaign_search_scores_the_defaults_first_then_draws_around_them(binary, plant_fmu,
                                                                        tmp_path):
    """`python -m auvsim.campaign_search` (docs/controller.md §13): the first
    line is the defaults, scored as the campaign scores the same draws; the
    others vary every listed parameter within its range, reproducibly."""
    from auvsim import campaign_search as cs
    out = tmp_path / "search.jsonl"
    assert cs.main(["--evals", "2", "--draws", "10", "--dist", str(plant_fmu.parent),
                    "--test-draws", "10", "--test-seeds", "2", "--out", str(out)]) == 0
    lines = [json.loads(line) for line in out.read_text().splitlines()]
    assert len(lines) == 2 and lines[0]["p"] == {}
    direct = campaign.summary(campaign.run_chunk(campaign.draw(10, 1, 60.0, realistic=True),
                                                 str(plant_fmu.parent), str(binary)), 60.0)
    assert lines[0]["m"] == {k: direct[k] for k in cs.KEYS}
    p = lines[1]["p"]
    defaults = cs.controller_defaults(plant_fmu.parent / "AuvController.fmu")
    assert set(p) == set(cs.VARIED) | {"model_uncertainty"}
    for k in cs.VARIED:
        w = 1.0 if k in cs.WIDE else 0.4
        assert defaults[k] * math.exp(-w) <= p[k] <= defaults[k] * math.exp(w), k
    assert p == cs.setting(random.Random(7), defaults)
    # The report judges the defaults on the test set as the campaign scores
    # seed 2's draws.
    md = out.with_suffix(".md").read_text()
    test = campaign.summary(campaign.run_chunk(campaign.draw(10, 2, 60.0, realistic=True),
                                               str(plant_fmu.parent), str(binary)), 60.0)
    row = f"| defaults | test, seed 2 | {test['within_10cm_fraction']:.1%} |"
    assert row in md and "Decision: " in md


def test_campaign_search_picks_by_its_rule_and_adopts_only_what_the_test_set_confirms():
    """`campaign_search.select`: no breach, no more fin than the defaults
    (1 %), then the highest score; `adopt`: better on the test set in one
    band and no worse in anything."""
    from auvsim import campaign_search as cs

    def m(w10, w5, breach_free=1.0, worst=0.2, fin=4.0):
        return {"within_10cm_fraction": w10, "within_5cm_fraction": w5,
                "no_breach_fraction": breach_free, "last_error_max": worst,
                "fin_std_deg_median": fin}
    lines = [{"p": {}, "m": m(0.90, 0.50)},
             {"p": {"k": 1}, "m": m(0.99, 0.90, breach_free=0.99)},   # a breach
             {"p": {"k": 2}, "m": m(0.98, 0.90, fin=4.1)},            # more fin
             {"p": {"k": 3}, "m": m(0.93, 0.55, fin=4.03)},
             {"p": {"k": 4}, "m": m(0.93, 0.55, worst=0.1)}]          # same score, smaller worst
    assert cs.select(lines) is lines[4]
    assert cs.select(lines[:3]) is lines[0]
    d = {"mean": m(0.96, 0.56)}
    assert cs.adopt(d, {"mean": m(0.97, 0.56)})
    assert not cs.adopt(d, {"mean": m(0.97, 0.55)})
    assert not cs.adopt(d, {"mean": m(0.97, 0.60, fin=4.1)})
    assert not cs.adopt(d, {"mean": m(0.96, 0.56)})


def test_a_failing_task_is_retried_then_its_draws_are_reported_failed(binary, plant_fmu,
                                                                       tmp_path):
    """Fault injection with real processes on a local Dask cluster: a task
    whose auv-campaign fails once (a wrapper that exits 1 on its first call)
    gives, retried, the draws a direct run gives; a chunk whose input
    auv-campaign cannot read (a NaN in its JSON) fails every time and its
    draws come back failed with the error, the other chunk's draws as
    computed."""
    dist = str(plant_fmu.parent)
    runs = campaign.draw(6, 2, 20.0)
    direct = campaign.run_chunk(runs, dist, str(binary))
    marker = tmp_path / "failed-once"
    flaky = tmp_path / "flaky-auv-campaign"
    flaky.write_text(f"#!/bin/sh\nif [ ! -e {marker} ]; then touch {marker}; exit 1; fi\n"
                     f"exec {binary} \"$@\"\n")
    flaky.chmod(0o755)
    parts, _ = campaign.map_on_dask(campaign.run_chunk, [runs], None, 1, False,
                                    failed=campaign.failed_chunk, dist=dist, binary=str(flaky))
    assert marker.exists() and parts[0] == direct
    bad = [dict(r) for r in runs]
    bad[4]["plant"] = {**bad[4]["plant"], "B": math.nan}
    parts, _ = campaign.map_on_dask(campaign.run_chunk, [bad[:3], bad[3:]], None, 2, False,
                                    failed=campaign.failed_chunk, dist=dist, binary=str(binary))
    got = [r for part in parts for r in part]
    assert got[:3] == direct[:3]
    assert [r["index"] for r in got[3:]] == [3, 4, 5]
    for r in got[3:]:
        assert r["failed"].startswith(f"failed {campaign.TASK_RETRIES + 1} times: RuntimeError: "
                                      "auv-campaign failed (1)"), r
    with pytest.raises(RuntimeError, match="auv-campaign failed"):
        campaign.map_on_dask(campaign.run_chunk, [bad[3:]], None, 1, False, dist=dist,
                             binary=str(binary))


def test_an_interrupted_campaign_resumes_without_rerunning_its_draws(binary, plant_fmu, tmp_path):
    """The journal (out/results.jsonl) is written as the tasks end: a
    campaign killed mid-run (SIGKILL to the client and its local cluster)
    and continued with --resume gives the runs.csv of an uninterrupted run,
    having run again only the draws the journal did not hold; a journal cut
    in the middle of a line loses that line only; a journal of another
    campaign, or of this one with other archives, is refused."""
    import os
    import signal
    import time
    args = ["campaign", "--runs", "120", "--seed", "4", "--realistic", "--chunk", "4",
            "--workers", "2", "--no-progress", "--dist", str(plant_fmu.parent)]
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    cli = [str(Path(sys.executable).with_name("auvsim"))]
    full, part = tmp_path / "full", tmp_path / "part"
    subprocess.run(cli + args + ["--out", str(full)], env=env, check=True, capture_output=True,
                   timeout=600)
    run = subprocess.Popen(cli + args + ["--out", str(part)], env=env, start_new_session=True,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    journal = part / "results.jsonl"
    t0 = time.perf_counter()
    while not (journal.exists() and len(journal.read_text().splitlines()) > 9):
        assert run.poll() is None and time.perf_counter() - t0 < 300, "no journal"
        time.sleep(0.02)
    os.killpg(run.pid, signal.SIGKILL)
    run.wait()
    kept = len(journal.read_text().splitlines()) - 1
    assert 8 <= kept < 120, kept
    with journal.open("a") as f:
        f.write('{"index": 119, "z_se')  # a line cut short
    p = subprocess.run(cli + args + ["--out", str(part), "--resume"], env=env, timeout=600,
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert (part / "runs.csv").read_bytes() == (full / "runs.csv").read_bytes()
    resumed = [line for line in (part / "summary.md").read_text().splitlines()
               if line.startswith("| resumed |")]
    assert resumed == [f"| resumed | {kept} |"], resumed
    with pytest.raises(RuntimeError, match="holds another campaign"):
        campaign.run_campaign(120, 5, plant_fmu.parent, realistic=True, workers=1,
                              progress=False, out=part, resume=True)
    # The same campaign with other archives (another build) is another campaign.
    other = tmp_path / "other-dist"
    other.mkdir()
    for name in campaign.HOST_FMUS:
        (other / name).write_bytes((plant_fmu.parent / name).read_bytes())
    (other / "AuvPlant.fmu").write_bytes((other / "AuvPlant.fmu").read_bytes() + b"\0")
    with pytest.raises(RuntimeError, match="holds another campaign"):
        campaign.run_campaign(120, 4, other, realistic=True, workers=1, progress=False,
                              out=part, resume=True)
