"""The seeded random search behind docs/controller.md §13 ("Tuned by the
campaign"): AuvController settings drawn around its defaults, each scored
on a training set, the first ``--draws`` draws of the realistic depth-only
campaign of ``--train-seed``, one JSON line per setting (the settings and
the campaign's summary); then the setting the search picks
(:func:`select`) and the defaults judged on a separate test set, the whole
campaigns (``--test-draws`` draws) of ``--test-seeds`` (other plants,
disturbances and sensor noise), written beside the lines as a Markdown
report (``OUT`` with the suffix ``.md``) with the decision. About 4 s per
setting at 400 draws and 9 s per 1000-draw test campaign on two cores.

    PYTHONPATH=python python -m auvsim.campaign_search --evals 120 --draws 400 --seed 7 \\
        --out out/campaign-search.jsonl
"""

from __future__ import annotations

import argparse
import json
import math
import random
from pathlib import Path
from typing import Any, Mapping

from . import campaign
from .numpy_loop import controller_defaults

#: AuvController Real parameters varied around their start values (read
#: from the packaged FMU's modelDescription.xml).
VARIED = ("k_z", "alpha_z", "lookahead", "ki_z", "kappa", "dist_bias_w", "dist_bias_q",
          "process_w", "process_q", "layer_sigma", "fin_bandwidth")
#: Noise intensities are varied over a decade (factor e^+-1), gains by e^+-0.4.
WIDE = {"dist_bias_w", "dist_bias_q", "process_w", "process_q"}
KEYS = ("within_10cm_fraction", "within_5cm_fraction", "no_breach_fraction",
        "last_error_max", "fin_std_deg_median")
#: The test set's campaigns: seeds the training set does not use.
TEST_SEEDS = (2, 3)
#: A setting may spend at most this fraction more fin (median fin std) than
#: the defaults on the training set (the campaign bar: not above today's).
FIN_SLACK = 0.01


def score(m: Mapping[str, float]) -> float:
    """What the search maximises: the fraction within 10 cm over the last
    10 s, and half the fraction within 5 cm (the two campaign targets of docs/controller.md §13)."""
    return m["within_10cm_fraction"] + 0.5 * m["within_5cm_fraction"]


def select(lines: list[dict[str, Any]]) -> dict[str, Any]:
    """The line the search picks from its lines (the first the defaults'):
    of those with no breach on the training draws and a median fin std at
    most ``FIN_SLACK`` above the defaults', the highest :func:`score` (ties:
    the smaller worst draw); the defaults when none qualifies."""
    base = lines[0]["m"]
    fin = base["fin_std_deg_median"] * (1.0 + FIN_SLACK)
    ok = [line for line in lines
          if line["m"]["no_breach_fraction"] == 1.0 and line["m"]["fin_std_deg_median"] <= fin]
    return max(ok or lines[:1], key=lambda line: (score(line["m"]), -line["m"]["last_error_max"]))


def judge(p: Mapping[str, float], seeds: tuple[int, ...], draws: int, dist: Path) -> dict[str, Any]:
    """The setting ``p`` over the test set: each seed's campaign summary
    (``KEYS``) and their mean."""
    per_seed = {}
    for seed in seeds:
        _, results, _ = campaign.run_campaign(draws, seed, dist, 60.0, progress=False,
                                              realistic=True, controller=p)
        s = campaign.summary(results, 60.0)
        per_seed[seed] = {k: s[k] for k in KEYS}
    mean = {k: sum(m[k] for m in per_seed.values()) / len(per_seed) for k in KEYS}
    return {"seeds": per_seed, "mean": mean}


def adopt(defaults: Mapping[str, Any], pick: Mapping[str, Any]) -> bool:
    """Whether the pick is better than the defaults on the test set: no
    lower within either band, no breach more, no more fin (``FIN_SLACK``),
    and better in one band."""
    d: Mapping[str, float] = defaults["mean"]
    q: Mapping[str, float] = pick["mean"]
    return (q["within_10cm_fraction"] >= d["within_10cm_fraction"]
            and q["within_5cm_fraction"] >= d["within_5cm_fraction"]
            and q["no_breach_fraction"] >= d["no_breach_fraction"]
            and q["fin_std_deg_median"] <= d["fin_std_deg_median"] * (1.0 + FIN_SLACK)
            and score(q) > score(d))


def report(args: argparse.Namespace, lines: list[dict[str, Any]], pick: dict[str, Any],
           tested: dict[str, Any]) -> str:
    """The Markdown report: both sets, the pick, both judged, the decision."""
    fmt = {"within_10cm_fraction": "{:.1%}", "within_5cm_fraction": "{:.1%}",
           "no_breach_fraction": "{:.2%}", "last_error_max": "{:.3f}",
           "fin_std_deg_median": "{:.2f}"}

    def cells(m: Mapping[str, float]) -> str:
        return " | ".join(fmt[k].format(m[k]) for k in KEYS)

    out = ["# Campaign search: training and test sets", "",
           f"Training set: the first {args.draws} draws of the realistic depth-only campaign, "
           f"seed {args.train_seed}; {len(lines)} settings (search seed {args.seed}, the first the "
           f"defaults). Test set: the {args.test_draws}-draw campaigns of seeds "
           f"{', '.join(map(str, args.test_seeds))}. The pick: no breach and a median fin std at most "
           f"{FIN_SLACK:.0%} above the defaults' on the training set, the highest score "
           "(within 10 cm + half of within 5 cm).", "",
           "| setting | set | within 10 cm | within 5 cm | no breach | worst [m] | median fin std [deg] |",
           "|---|---|---|---|---|---|---|",
           f"| defaults | training | {cells(lines[0]['m'])} |",
           f"| pick (line {lines.index(pick) + 1}) | training | {cells(pick['m'])} |"]
    for name, t in (("defaults", tested["defaults"]), ("pick", tested["pick"])):
        for seed, m in t["seeds"].items():
            out.append(f"| {name} | test, seed {seed} | {cells(m)} |")
        out.append(f"| {name} | test, mean | {cells(t['mean'])} |")
    verdict = ("adopt the pick: better on the test set" if tested["adopt"] else
               "keep the defaults: the pick is not better on the test set")
    out += ["", f"Pick: `{json.dumps(pick['p'], sort_keys=True)}`", "", f"Decision: {verdict}.", ""]
    return "\n".join(out)


def setting(rng: random.Random, defaults: Mapping[str, float]) -> dict[str, float]:
    """One setting: every parameter of VARIED scaled log-uniformly around
    its value in ``defaults``, and ``model_uncertainty`` left 0 in two of
    three draws."""
    p = {k: defaults[k] * math.exp(rng.uniform(-1.0, 1.0) if k in WIDE
                                   else rng.uniform(-0.4, 0.4))
         for k in VARIED}
    p["model_uncertainty"] = rng.choice([0.0, 0.0, rng.uniform(0.0, 0.08)])
    return p


def search(args: argparse.Namespace, rng: random.Random,
           defaults: Mapping[str, float]) -> list[dict[str, Any]]:
    """The settings scored on the training set, written to ``args.out`` as
    they come (the first the defaults)."""
    lines = []
    with args.out.open("w") as out:
        for i in range(args.evals):
            p = setting(rng, defaults) if i else {}
            _, results, _ = campaign.run_campaign(args.draws, args.train_seed, args.dist, 60.0,
                                                  progress=False, realistic=True, controller=p)
            s = campaign.summary(results, 60.0)
            lines.append({"p": p, "m": {k: s[k] for k in KEYS}})
            out.write(json.dumps(lines[-1]) + "\n")
            out.flush()
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--evals", type=int, default=160, help="settings, the first the defaults")
    ap.add_argument("--draws", type=int, default=400, help="campaign draws per setting")
    ap.add_argument("--seed", type=int, default=7, help="search seed")
    ap.add_argument("--train-seed", type=int, default=1, help="campaign seed of the training draws")
    ap.add_argument("--test-seeds", type=lambda v: tuple(int(x) for x in v.split(",")),
                    default=TEST_SEEDS, help="comma-separated campaign seeds of the test set")
    ap.add_argument("--test-draws", type=int, default=1000,
                    help="draws per test campaign (0: no test)")
    ap.add_argument("--from", dest="lines_from", type=Path,
                    help="judge the lines of an earlier search (its JSONL) instead of searching")
    ap.add_argument("--dist", type=Path, default=campaign.ROOT / "dist")
    ap.add_argument("--out", type=Path, default=campaign.ROOT / "out" / "campaign-search.jsonl")
    args = ap.parse_args(argv)
    rng = random.Random(args.seed)
    defaults = controller_defaults(args.dist / "AuvController.fmu")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    if args.lines_from:
        lines = [json.loads(line) for line in args.lines_from.read_text().splitlines() if line]
    else:
        lines = search(args, rng, defaults)
    if args.test_draws > 0:
        pick = select(lines)
        tested: dict[str, Any] = {"defaults": judge({}, args.test_seeds, args.test_draws,
                                                    args.dist)}
        tested["pick"] = (tested["defaults"] if pick is lines[0] else
                          judge(pick["p"], args.test_seeds, args.test_draws, args.dist))
        tested["adopt"] = pick is not lines[0] and adopt(tested["defaults"], tested["pick"])
        args.out.with_suffix(".md").write_text(report(args, lines, pick, tested))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
