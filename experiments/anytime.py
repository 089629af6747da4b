"""Anytime curves of the exact LNS: bricks and components against seconds.

Usage::

    python experiments/anytime.py [--data DIR] [--model bunny_alessia]
        [--resolutions low,medium,high] [--seconds 5,20,120] [--out PNG]

One OP warm start per resolution, then ``exact_lns`` with a trace of every accepted step,
and beside it greedy-only (``--windows greedy``: no CP-SAT window) from the same warm
start; greedy-only stops once a greedy cycle saves under 0.2 %, and its curve is drawn
flat from there. Marks legocp's default budget and Brickr's measured bricks for reference.
``--clock cpu`` counts the process's CPU seconds for every limit and on the x axis.
Writes the PNG and a CSV of the traces beside it.
"""

from __future__ import annotations

import csv
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from common import load, parser  # noqa: E402

from legocp.lns import auto_time_limit, exact_lns  # noqa: E402
from legocp.warm import op_warm_start  # noqa: E402

BRICKR = {"low": 448.7, "medium": 3263.0, "high": 27955.1}  # averages over BRICKS


def plot(rows: list[dict], defaults: dict, out: Path, model: str) -> None:
    """One panel per resolution: bricks (steps) and components (right axis, while > 1)."""
    resolutions = list(dict.fromkeys(r["resolution"] for r in rows))
    fig, axes = plt.subplots(1, len(resolutions), figsize=(5 * len(resolutions), 4),
                             squeeze=False)
    for ax, res in zip(axes[0], resolutions):
        end = max(float(r["seconds"]) for r in rows if r["resolution"] == res)
        for solver, colour in (("greedy", "tab:orange"), ("exact", "tab:blue")):
            part = [r for r in rows if r["resolution"] == res
                    and r.get("solver", "exact") == solver]
            if part:
                t = [max(float(r["seconds"]), 1e-3) for r in part] + [end]
                b = [int(r["bricks"]) for r in part]
                ax.step(t, b + b[-1:], where="post", color=colour,
                        label="default (greedy + exact windows)" if solver == "exact"
                        else "greedy only")
        pts = [r for r in rows if r["resolution"] == res and r.get("solver", "exact") == "exact"]
        ts = [max(float(r["seconds"]), 1e-3) for r in pts]
        ax.axhline(BRICKR[res], color="grey", ls=":", label="Brickr (BRICKS mean)")
        ax.axvline(defaults[res], color="tab:green", ls="--", label="default budget")
        comps = [(t, int(r["components"])) for t, r in zip(ts, pts) if r["components"] != ""
                 and r["components"] is not None]
        if any(c > 1 for _, c in comps):
            ax2 = ax.twinx()
            ax2.step([t for t, _ in comps], [c for _, c in comps], where="post",
                     color="tab:red", label="components")
            ax2.set_ylabel("components", color="tab:red")
            ax2.set_yticks(range(1, max(c for _, c in comps) + 1))
        ax.set_xscale("log")
        ax.set_xlabel("seconds (warm start included)")
        ax.set_ylabel("bricks")
        ax.set_title(f"{model} {res}")
        ax.legend(loc="center right", fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)


def main(argv=None) -> int:
    ap = parser(__doc__, resolutions="low,medium,high", seed=1,
                out=Path("experiments/figures/anytime.png"), clock="wall")
    ap.add_argument("--model", default="bunny_alessia")
    ap.add_argument("--seconds", default="5,20,120")
    ap.add_argument("--replot", action="store_true",
                    help="redraw the PNG from the CSV beside it, without solving")
    args = ap.parse_args(argv)
    if args.clock == "cpu":  # as in bench_budget.py: equal CPU on a loaded machine
        time.perf_counter = time.process_time
    csv_path = args.out.with_suffix(".csv")
    defaults = {}
    if args.replot:
        with open(csv_path) as fh:
            rows = list(csv.DictReader(fh))
        for r in rows:
            defaults[r["resolution"]] = float(r["default_budget"])
        plot(rows, defaults, args.out, args.model)
        print(f"written {args.out}")
        return 0
    budgets = [float(s) for s in args.seconds.split(",")]
    op_warm_start(np.ones((2, 2, 2), bool))  # compile before timing
    args.out.parent.mkdir(parents=True, exist_ok=True)
    rows = []
    for res, budget in zip(args.resolutions.split(","), budgets):
        vox, _ = load(args.data, args.model, res)
        defaults[res] = auto_time_limit(int(vox.sum()))
        t0 = time.perf_counter()
        warm = op_warm_start(vox, seed=args.seed)
        t_warm = time.perf_counter() - t0
        for solver in ("exact", "greedy"):
            out = exact_lns(vox, warm, time_limit=budget, seed=args.seed, trace=True,
                            exact=solver == "exact")
            for t, c, b in [(0.0, None, warm.n_bricks)] + out.stats["trace"]:
                rows.append({"resolution": res, "solver": solver,
                             "seconds": round(t_warm + t, 4),
                             "components": "" if c is None else c, "bricks": b,
                             "default_budget": defaults[res]})
            print(f"{res} {solver}: OP {warm.n_bricks} -> {out.stats['bricks']} bricks, "
                  f"{out.stats['components']} components in {out.stats['lns_seconds']} s "
                  f"(budget {budget} s)", file=sys.stderr)
    with open(csv_path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    plot(rows, defaults, args.out, args.model)
    print(f"written {args.out} and {csv_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
