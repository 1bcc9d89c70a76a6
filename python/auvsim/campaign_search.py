"""The seeded random search behind docs/controller.md §13 ("the same
front"): AuvController settings drawn around its defaults, each scored on
the first ``--draws`` draws of the realistic depth-only campaign (seed 1),
one JSON line per setting (the settings and the campaign's summary).
About 13 s per setting on two cores at 400 draws.

    PYTHONPATH=python python -m auvsim.campaign_search --evals 160 --draws 400 --seed 7 \\
        --out out/campaign-search.jsonl
"""

import argparse
import json
import math
import random
from pathlib import Path

from . import campaign

#: Real parameters varied, with their defaults (AuvController's start values).
DEFAULTS = {"k_z": 0.88, "alpha_z": 3.0, "lookahead": 4.5, "ki_z": 0.026, "kappa": 0.022,
            "dist_bias_w": 2e-8, "dist_bias_q": 3.7e-4, "process_w": 1.7e-6,
            "process_q": 2.5e-5, "layer_sigma": 0.23, "fin_bandwidth": 20.0}
#: Noise intensities are varied over a decade (factor e^+-1), gains by e^+-0.4.
WIDE = {"dist_bias_w", "dist_bias_q", "process_w", "process_q"}
KEYS = ("within_10cm_fraction", "within_5cm_fraction", "no_breach_fraction",
        "last_error_max", "fin_std_deg_median")


def setting(rng: random.Random) -> dict:
    """One setting: every gain scaled log-uniformly around its default, and
    ``model_uncertainty`` left 0 in two of three draws."""
    p = {k: v * math.exp(rng.uniform(-1.0, 1.0) if k in WIDE else rng.uniform(-0.4, 0.4))
         for k, v in DEFAULTS.items()}
    p["model_uncertainty"] = rng.choice([0.0, 0.0, rng.uniform(0.0, 0.08)])
    return p


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--evals", type=int, default=160, help="settings, the first the defaults")
    ap.add_argument("--draws", type=int, default=400, help="campaign draws per setting")
    ap.add_argument("--seed", type=int, default=7, help="search seed")
    ap.add_argument("--dist", type=Path, default=campaign.ROOT / "dist")
    ap.add_argument("--out", type=Path, default=campaign.ROOT / "out" / "campaign-search.jsonl")
    args = ap.parse_args(argv)
    rng = random.Random(args.seed)
    binary = str(campaign.check_binary())
    draws = campaign.draw(args.draws, 1, 60.0, realistic=True)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with args.out.open("w") as out:
        for i in range(args.evals):
            p = setting(rng) if i else {}
            runs = [{**r, "controller": dict(p)} for r in draws]
            chunks = [runs[k:k + 25] for k in range(0, len(runs), 25)]
            parts, _ = campaign.map_on_dask(campaign.run_chunk, chunks, None, None, False,
                                            dist=str(args.dist), binary=binary)
            s = campaign.summary([x for part in parts for x in part], 60.0)
            out.write(json.dumps({"p": p, "m": {k: s[k] for k in KEYS}}) + "\n")
            out.flush()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
