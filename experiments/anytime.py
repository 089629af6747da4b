"""Anytime curves of the exact LNS: bricks and components against seconds.

Usage::

    python experiments/anytime.py [--data DIR] [--model bunny_alessia]
        [--resolutions low,medium,high] [--seconds 5,20,120] [--out PNG]

One OP warm start per resolution, then ``exact_lns`` with a trace of every accepted step.
Marks legocp's default budget and Brickr's measured bricks for reference. Writes the PNG
and a CSV of the traces beside it.
"""

from __future__ import annotations

import argparse
import csv
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from common import default_data, load  # noqa: E402

from legocp.lns import auto_time_limit, exact_lns  # noqa: E402
from legocp.warm import op_warm_start  # noqa: E402

BRICKR = {"low": 448.7, "medium": 3263.0, "high": 27955.1}  # averages over BRICKS


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=default_data())
    ap.add_argument("--model", default="bunny_alessia")
    ap.add_argument("--resolutions", default="low,medium,high")
    ap.add_argument("--seconds", default="5,20,120")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", type=Path, default=Path("experiments/figures/anytime.png"))
    args = ap.parse_args(argv)
    resolutions = args.resolutions.split(",")
    budgets = [float(s) for s in args.seconds.split(",")]
    op_warm_start(np.ones((2, 2, 2), bool))  # compile before timing
    fig, axes = plt.subplots(1, len(resolutions), figsize=(5 * len(resolutions), 4),
                             squeeze=False)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    rows = []
    for ax, res, budget in zip(axes[0], resolutions, budgets):
        vox, _ = load(args.data, args.model, res)
        t0 = time.perf_counter()
        warm = op_warm_start(vox, seed=args.seed)
        t_warm = time.perf_counter() - t0
        out = exact_lns(vox, warm, time_limit=budget, seed=args.seed, trace=True)
        trace = [(t_warm + t, c, b) for t, c, b in out.stats["trace"]]
        trace = [(t_warm, None, warm.n_bricks)] + trace
        for t, c, b in trace:
            rows.append({"resolution": res, "seconds": t, "components": c, "bricks": b})
        ts = [max(t, 1e-3) for t, _, _ in trace]
        ax.step(ts, [b for _, _, b in trace], where="post", label="legocp bricks")
        ax.axhline(BRICKR[res], color="grey", ls=":", label="Brickr (BRICKS mean)")
        ax.axvline(auto_time_limit(int(vox.sum())), color="tab:green", ls="--",
                   label="default budget")
        comps = [(t, c) for t, c, _ in trace if c is not None and c > 1]
        if comps:
            ax2 = ax.twinx()
            ax2.step([t for t, _ in comps], [c for _, c in comps], where="post",
                     color="tab:red", label="components")
            ax2.set_ylabel("components", color="tab:red")
        ax.set_xscale("log")
        ax.set_xlabel("seconds (warm start included)")
        ax.set_ylabel("bricks")
        ax.set_title(f"{args.model} {res}: {int(vox.sum())} voxels")
        ax.legend(loc="upper right", fontsize=8)
        print(f"{res}: OP {warm.n_bricks} -> {out.stats['bricks']} bricks, "
              f"{out.stats['components']} components in {budget} s", file=sys.stderr)
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    with open(args.out.with_suffix(".csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(f"written {args.out} and {args.out.with_suffix('.csv')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
