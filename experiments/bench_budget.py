"""Greedy-only (``--windows greedy``) against the default (``--windows exact``) at multiples
of the default budget.

Usage::

    python experiments/bench_budget.py [--data DIR] [--resolutions low,medium]
        [--budgets 1,10] [--models a,b] [--seeds 1] [--out experiments/reports/exact/budget]

For every BRICKS model, resolution and seed, one OP warm start feeds both window solvers.
Budget 1 is legocp's automatic budget (no time limit given); budget b is b times it, as a
strict limit (less the warm start's time). Greedy-only may stop before its budget: it ends
when a greedy cycle saves under 0.2 %. Writes ``OUT.csv`` (one row per run) and
``OUT.md`` (per resolution and budget: mean bricks, components, seconds of each solver,
and the default's bricks against greedy-only's, in per cent, over the same models).
Times are in-process wall clock of the window search and warm start (CPU seconds of the
process in the CSV); with ``--clock cpu`` every time limit, and the times, are the
process's CPU seconds, so that both solvers get equal CPU on a loaded machine; exact windows closed are those skipped because their bricks met the
region bound of their voxels (or their tiling LP bound), and ``exact_lp`` the improving
windows answered by the tiling LP's cover without CP-SAT (``legocp.lns``).
"""

from __future__ import annotations

import csv
import sys
import time
from pathlib import Path

import numpy as np
from common import load, model_names, parser

from legocp.layout import validate_layout
from legocp.lns import auto_time_limit
from legocp.metrics import layout_metrics
from legocp.solve import WINDOW_SOLVERS
from legocp.warm import WARM_STARTS

SOLVERS = ("greedy", "exact")


def run(vox, windows, seed, budget):
    t0, c0 = time.perf_counter(), time.process_time()
    lay = WARM_STARTS["op"](vox, seed=seed)
    t_warm = time.perf_counter() - t0
    limit = None if budget == 1 else max(budget * auto_time_limit(int(vox.sum())) - t_warm,
                                          0.0)
    out = WINDOW_SOLVERS[windows](vox, lay, seed=seed, warm="op", time_limit=limit)
    dt, cpu = time.perf_counter() - t0, time.process_time() - c0
    validate_layout(vox, out.layout)
    m = layout_metrics(vox, out.layout, seed=seed)
    return {"bricks": m["bricks"], "components": m["components"], "seconds": round(dt, 4),
            "cpu_seconds": round(cpu, 4),
            "exact_windows": out.stats.get("windows_tried", 0),
            "exact_improved": out.stats.get("windows_improved", 0),
            "exact_closed": out.stats.get("windows_closed", 0),
            # of the improving ones, answered by the tiling LP's cover (no CP-SAT)
            "exact_lp": out.stats.get("windows_lp", 0)}


def markdown(rows) -> str:
    out = ["| resolution | budget | models | greedy bricks | default bricks | default vs greedy "
           "| greedy CC | default CC | greedy s | default s | exact windows (improved) |",
           "|---|---|---|---|---|---|---|---|---|---|---|"]
    keys = sorted({(r["resolution"], r["budget"]) for r in rows},
                  key=lambda k: (["low", "medium", "high"].index(k[0]), k[1]))
    for res, b in keys:
        g = {(r["model"], r["seed"]): r for r in rows
             if (r["resolution"], r["budget"], r["windows"]) == (res, b, "greedy")}
        e = {(r["model"], r["seed"]): r for r in rows
             if (r["resolution"], r["budget"], r["windows"]) == (res, b, "exact")}
        both = sorted(set(g) & set(e))
        if not both:
            continue
        gb = np.mean([g[k]["bricks"] for k in both])
        eb = np.mean([e[k]["bricks"] for k in both])
        per = 100 * np.mean([(e[k]["bricks"] - g[k]["bricks"]) / g[k]["bricks"] for k in both])
        out.append(
            f"| {res} | {b:g} x | {len({k[0] for k in both})} | {gb:.1f} | {eb:.1f} | "
            f"{per:+.2f} % | {np.mean([g[k]['components'] for k in both]):.2f} | "
            f"{np.mean([e[k]['components'] for k in both]):.2f} | "
            f"{np.mean([g[k]['seconds'] for k in both]):.3f} | "
            f"{np.mean([e[k]['seconds'] for k in both]):.3f} | "
            f"{np.mean([e[k]['exact_windows'] for k in both]):.1f} "
            f"({np.mean([e[k]['exact_improved'] for k in both]):.1f}) |")
    out.append("")
    out.append("'default vs greedy': mean over models of (default - greedy) / greedy bricks; "
               "negative means the default (greedy and CP-SAT windows) uses fewer bricks.")
    return "\n".join(out)


def main(argv=None) -> int:
    ap = parser(__doc__, resolutions="low,medium", models="", seeds="1",
                out=Path("experiments/reports/exact/budget"), clock="wall")
    ap.add_argument("--budgets", default="1,10")
    args = ap.parse_args(argv)
    if args.clock == "cpu":
        # Every budget of the search (LNS phases, greedy batches, Algorithm 2) is read
        # from time.perf_counter: counting CPU seconds instead gives both solvers the same
        # CPU however many other processes share the machine (CP-SAT's own limit is
        # deterministic; its wall-clock guard then only grows).
        time.perf_counter = time.process_time
    names = model_names(args.data, args.models)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    rows = []
    with open(args.out.with_suffix(".csv"), "w", newline="") as fh:
        writer = None
        for res in args.resolutions.split(","):
            for name in names:
                vox, _ = load(args.data, name, res)
                for b in (float(v) for v in args.budgets.split(",")):
                    for seed in (int(s) for s in args.seeds.split(",")):
                        for win in SOLVERS:
                            r = {"model": name, "resolution": res, "budget": b, "seed": seed,
                                 "windows": win, **run(vox, win, seed, b)}
                            rows.append(r)
                            if writer is None:
                                writer = csv.DictWriter(fh, fieldnames=list(r))
                                writer.writeheader()
                            writer.writerow(r)
                            fh.flush()
                            print(f"{res} {name} {b:g}x {win}: {r['bricks']} bricks, "
                                  f"{r['components']} CC, {r['seconds']:.2f} s",
                                  file=sys.stderr, flush=True)
    table = markdown(rows)
    args.out.with_suffix(".md").write_text(table + "\n")
    print(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
