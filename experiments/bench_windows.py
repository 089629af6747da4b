"""Heuristic (the paper's Algorithm 2) against exact CP-SAT windows, from the same warm starts.

Usage::

    python experiments/bench_windows.py [--data DIR] [--resolutions low,medium]
        [--warms op,random] [--windows heuristic,exact] [--seeds 1] [--budget 1]
        [--models a,b] [--out CSV]

For every BRICKS model, resolution, warm start and seed, the warm start is computed once
and both window solvers start from it. With ``--budget 1`` the exact search runs at
legocp's defaults (no time limit given: 0.4 of Brickr's measured time for a model of that
size, with more for connecting while disconnected); another budget is that multiple of the
default, as a strict limit. The heuristic runs its own ``components + 20`` iterations. Time is the total of warm start and
windows. Prints the paper's Table 3 layout with the paper's numbers beside ours, the
share of models connected, and writes one CSV row per run.
"""

from __future__ import annotations

import argparse
import csv
import sys
import time
from pathlib import Path

import numpy as np
from common import default_data, load, model_names

from legocp.layout import validate_layout
from legocp.lns import auto_time_limit
from legocp.metrics import layout_metrics
from legocp.solve import WINDOW_SOLVERS
from legocp.warm import WARM_STARTS

# The paper's Table 3: time, bricks, components, SNC (33 models).
PAPER = {
    ("low", "random"): (0.89, 523.3, 1.0, 3.03), ("low", "op"): (0.28, 444.3, 1.0, 2.71),
    ("medium", "random"): (12.5, 3890.3, 1.0, 3.65), ("medium", "op"): (3.1, 2972.3, 1.05, 3.70),
    ("high", "random"): (274.2, 33075.4, 1.04, 4.18), ("high", "op"): (27.3, 24997.9, 1.04, 4.75),
}
BRICKR = {"low": (0.115, 448.7), "medium": (0.91, 3263.0), "high": (27.1, 27955.1)}


def run_one(vox, shell, warm, windows, seed, budget):
    t0 = time.perf_counter()
    lay = WARM_STARTS[warm](vox, seed=seed)
    t_warm = time.perf_counter() - t0
    # budget 1 is legocp's default (time_limit=None: the automatic budget, which lets the
    # connecting phases run longer while disconnected); other budgets are strict limits
    limit = None if budget == 1 else max(budget * auto_time_limit(int(vox.sum())) - t_warm,
                                          0.0)
    out = WINDOW_SOLVERS[windows](vox, lay, seed=seed, warm=warm, time_limit=limit)
    dt = time.perf_counter() - t0
    validate_layout(vox, out.layout)
    m = layout_metrics(vox, out.layout, surface=shell, seed=seed)
    return {"warm_bricks": lay.n_bricks, "bricks": m["bricks"], "components": m["components"],
            "snc": m["snc"], "seconds": dt, "iterations": out.stats.get("windows_tried", 0),
            "time_to_one_component": out.stats.get("time_to_one_component")}


def table(rows, resolutions) -> str:
    head = f"{'res':7} {'start':7} {'windows':10} {'time s':>16} {'bricks':>18} " \
           f"{'CC':>12} {'SNC':>12} {'iter':>6} {'% 1 CC':>7} {'vs Brickr':>9}"
    out = [head]
    for res in resolutions:
        for warm in ("random", "op"):
            for win in ("heuristic", "exact"):
                rs = [r for r in rows if (r["resolution"], r["warm"], r["windows"]) == (res, warm, win)]
                if not rs:
                    continue
                p = PAPER.get((res, warm), ("-",) * 4) if win == "heuristic" else ("-",) * 4
                t = np.mean([r["seconds"] for r in rs])
                b = np.mean([r["bricks"] for r in rs])
                c = np.mean([r["components"] for r in rs])
                s = np.mean([r["snc"] for r in rs])
                it = np.mean([r["iterations"] for r in rs])
                one = 100 * np.mean([r["components"] == 1 for r in rs])
                out.append(f"{res:7} {warm:7} {win:10} {f'{t:.3f} ({p[0]})':>16} "
                           f"{f'{b:.1f} ({p[1]})':>18} {f'{c:.2f} ({p[2]})':>12} "
                           f"{f'{s:.2f} ({p[3]})':>12} {it:6.1f} {one:6.0f}% "
                           f"{b / BRICKR[res][1]:9.3f}")
    out.append("cells: ours (paper's Table 3, heuristic rows only); 'vs Brickr': our bricks / "
               "Brickr's measured here; paper: 33 models, ours: "
               f"{len({r['model'] for r in rows})}")
    return "\n".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=default_data())
    ap.add_argument("--resolutions", default="low,medium")
    ap.add_argument("--warms", default="op,random")
    ap.add_argument("--windows", default="heuristic,exact")
    ap.add_argument("--seeds", default="1")
    ap.add_argument("--budget", type=float, default=1.0,
                    help="multiple of legocp's default time limit for exact windows")
    ap.add_argument("--models", default="")
    ap.add_argument("--out", type=Path, default=Path("experiments/results/windows.csv"))
    args = ap.parse_args(argv)
    resolutions = args.resolutions.split(",")
    names = model_names(args.data, args.models)
    WARM_STARTS["op"](np.ones((2, 2, 2), bool), seed=0)  # compile before timing
    args.out.parent.mkdir(parents=True, exist_ok=True)
    rows = []
    with open(args.out, "w", newline="") as fh:
        writer = None
        for res in resolutions:
            for name in names:
                vox, shell = load(args.data, name, res)
                for warm in args.warms.split(","):
                    for win in args.windows.split(","):
                        for seed in (int(s) for s in args.seeds.split(",")):
                            r = {"model": name, "resolution": res, "warm": warm,
                                 "windows": win, "seed": seed, "budget": args.budget,
                                 **run_one(vox, shell, warm, win, seed, args.budget)}
                            rows.append(r)
                            if writer is None:
                                writer = csv.DictWriter(fh, fieldnames=list(r))
                                writer.writeheader()
                            writer.writerow(r)
                            fh.flush()
                            print(f"{res} {name} {warm}+{win}: {r['warm_bricks']} -> "
                                  f"{r['bricks']} bricks, {r['components']} CC, "
                                  f"{r['seconds']:.2f} s", file=sys.stderr, flush=True)
    print(table(rows, resolutions))
    print(f"rows written to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
