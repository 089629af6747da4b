"""``--warm none`` on BRICKS: one CP-SAT model of each whole shape, with a generous limit.

Usage::

    python experiments/bench_whole.py [--data DIR] [--resolution low] [--time-limit 60]
        [--workers 1] [--models a,b] [--out CSV]

Reports per model the status (optimal: a proven optimum), the bricks and components found,
CP-SAT's proven bound on the objective ``(voxels + 1) x components + bricks`` turned into a
bound on bricks at one component, the gap, and the exact LNS's bricks at its default budget
for comparison.
"""

from __future__ import annotations

import csv
import sys
import time
from pathlib import Path

import numpy as np
from common import load, model_names, parser

from legocp.exact.whole import solve_whole
from legocp.graphs import components
from legocp.layout import validate_layout
from legocp.lns import exact_lns
from legocp.warm import op_warm_start


def main(argv=None) -> int:
    ap = parser(__doc__, resolution="low", time_limit=60.0, models="",
                out=Path("experiments/results/whole.csv"))
    ap.add_argument("--workers", type=int, default=1)
    args = ap.parse_args(argv)
    names = model_names(args.data, args.models)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    rows = []
    print(f"{'model':24} {'status':9} {'bricks':>7} {'CC':>3} {'bound':>7} {'gap %':>6} "
          f"{'s':>6} {'LNS':>6}")
    for name in names:
        vox, _ = load(args.data, name, args.resolution)
        t0 = time.perf_counter()
        lay, res = solve_whole(vox, time_limit=args.time_limit, workers=args.workers,
                               seed=1, force=True)
        dt = time.perf_counter() - t0
        row = {"model": name, "voxels": int(vox.sum()), "status": res.status,
               "seconds": round(dt, 2), "bricks": None, "components": None,
               "bricks_bound": None, "gap_percent": None}
        if res.bound is not None:
            # objective = weight * components + bricks; with components >= 1 the bound on
            # bricks at one component is bound - weight (never below 0).
            row["bricks_bound"] = int(max(0, np.ceil(res.bound - 1e-6) - res.weight))
        if lay is not None:
            validate_layout(vox, lay)
            row["bricks"] = lay.n_bricks
            row["components"] = components(lay)[0]
            if row["bricks_bound"]:
                row["gap_percent"] = round(100 * (lay.n_bricks - row["bricks_bound"])
                                           / lay.n_bricks, 2)
        lns = exact_lns(vox, op_warm_start(vox, seed=1), seed=1)
        row["lns_default_bricks"] = lns.stats["bricks"]
        rows.append(row)
        print(f"{name:24} {row['status']:9} {str(row['bricks']):>7} "
              f"{str(row['components']):>3} {str(row['bricks_bound']):>7} "
              f"{str(row['gap_percent']):>6} {dt:6.1f} {row['lns_default_bricks']:>6}",
              flush=True)
    with open(args.out, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    opt = sum(r["status"] == "optimal" for r in rows)
    gaps = [r["gap_percent"] for r in rows if r["status"] != "optimal" and r["gap_percent"]]
    print(f"{opt} of {len(rows)} proven optimal within {args.time_limit} s; "
          f"mean gap of the rest {np.mean(gaps) if gaps else float('nan'):.2f}%")
    return 0


if __name__ == "__main__":
    sys.exit(main())
