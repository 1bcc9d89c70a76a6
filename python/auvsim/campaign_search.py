"""The seeded random search behind docs/controller.md §13 ("the same
front"): AuvController settings drawn around its defaults, each scored on
the first ``--draws`` draws of the realistic depth-only campaign (seed 1),
one JSON line per setting (the settings and the campaign's summary).
About 13 s per setting on two cores at 400 draws.

    PYTHONPATH=python python -m auvsim.campaign_search --evals 120 --draws 400 --seed 7 \\
        --out out/campaign-search.jsonl
"""

import argparse
import json
import math
import random
from pathlib import Path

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


def setting(rng: random.Random, defaults: dict) -> dict:
    """One setting: every parameter of VARIED scaled log-uniformly around
    its value in ``defaults``, and ``model_uncertainty`` left 0 in two of
    three draws."""
    p = {k: defaults[k] * math.exp(rng.uniform(-1.0, 1.0) if k in WIDE
                                   else rng.uniform(-0.4, 0.4))
         for k in VARIED}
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
    defaults = controller_defaults(args.dist / "AuvController.fmu")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with args.out.open("w") as out:
        for i in range(args.evals):
            p = setting(rng, defaults) if i else {}
            _, results, _ = campaign.run_campaign(args.draws, 1, args.dist, 60.0,
                                                  progress=False, realistic=True, controller=p)
            s = campaign.summary(results, 60.0)
            out.write(json.dumps({"p": p, "m": {k: s[k] for k in KEYS}}) + "\n")
            out.flush()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
