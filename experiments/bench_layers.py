"""The ``layers`` warm start (per-layer minimum tilings) against OP and greedy-only.

Usage::

    python experiments/bench_layers.py [--data DIR] [--resolutions low,medium]
        [--budgets 1,10] [--models a,b] [--seed 1] [--clock cpu]
        [--out experiments/reports/exact/layers]

For every BRICKS model, resolution and budget ``b`` (``b`` x :func:`legocp.lns.auto_time_limit`
of the model, a strict limit covering warm start and search), four strategies at equal time:

* ``op``: the default, OP warm start then the window search (``--windows exact``);
* ``greedy``: OP then greedy-only (``--windows greedy``; it may stop before its budget);
* ``layers``: :func:`legocp.warm.layers.layers_warm_start` (CP-SAT tilings of every
  region within :data:`legocp.warm.layers.LAYERS_SHARE` of the budget, OP bricks as
  fallback), then the window search in what is left;
* ``op+layers``: OP and the window search in ``A`` of the budget (the components come
  first), then the tilings with *that* layout as fallback in ``B``, then the
  window search again in what is left; the second answer is kept only if no worse in
  (components, bricks) than the first.

Also the fast per-layer lower bound (no solver) and, where
``experiments/reports/exact/optimal_low_60s.csv`` has it, the CP-SAT per-layer bound,
and each strategy's gap to the best of them. With ``--clock cpu`` (default) every time
limit and time is the process's CPU seconds (``time.perf_counter`` is replaced by
``time.process_time``, as in bench_budget.py), so that the strategies get equal CPU on a
loaded machine; CP-SAT's limits are deterministic time anyway. Writes ``OUT.csv`` (one
row per run, appended as it goes) and ``OUT.md`` (summary per resolution and budget).
"""

from __future__ import annotations

import csv
import os
import sys
import time
from pathlib import Path

import numpy as np
from common import load, model_names, parser

from legocp.bounds import brick_lower_bound
from legocp.graphs import owner_components
from legocp.layout import validate_layout
from legocp.lns import auto_time_limit, exact_lns, greedy_lns
from legocp.warm import op_warm_start
from legocp.warm.layers import LAYERS_SHARE, layers_warm_start, op_then_layers

STRATEGIES = ("op", "greedy", "layers", "op+layers")
#: op+layers: the first search's and the tilings' shares of the budget (measured on four
#: low models at 10 x: 0.4 / 0.3 saved 1-7 bricks a model against op).
COMBO_A, COMBO_B = 0.4, 0.3


def _objective(lay):  # (components, bricks)
    return int(owner_components(lay.owner, lay.n_bricks)[0]), int(lay.n_bricks)


def run(vox, strategy, seed, limit):
    t0 = time.perf_counter()
    c0 = time.process_time()
    extra = {}
    if strategy in ("op", "greedy"):
        lay = op_warm_start(vox, seed=seed)
        solver = exact_lns if strategy == "op" else greedy_lns
        out = solver(vox, lay, seed=seed, time_limit=max(limit - (time.perf_counter() - t0),
                                                         0.01)).layout
    elif strategy == "layers":
        st: dict = {}
        lay = layers_warm_start(vox, time_limit=LAYERS_SHARE * limit, seed=seed, stats=st)
        extra = {"tiled_bricks": st["bricks"], "regions_solved": st["solved"],
                 "regions_optimal": st["optimal"], "warm_seconds": round(st["seconds"], 4)}
        out = exact_lns(vox, lay, seed=seed,
                        time_limit=max(limit - (time.perf_counter() - t0), 0.01)).layout
    else:
        st = {}
        out = op_then_layers(vox, time_limit=limit, seed=seed, first_share=COMBO_A,
                             tiling_share=COMBO_B, stats=st)
        extra = {k: st[k] for k in ("tiled_bricks", "regions_solved", "regions_optimal",
                                    "first_bricks")}
    dt, cpu = time.perf_counter() - t0, time.process_time() - c0
    validate_layout(vox, out)
    comps, bricks = _objective(out)
    return {"bricks": bricks, "components": comps, "seconds": round(dt, 4),
            "cpu_seconds": round(cpu, 4), **extra}


def layer_bounds(root: Path, own: Path | None = None) -> dict:
    """CP-SAT per-layer bounds by (model, resolution) from earlier reports, if any, and
    from ``own`` (``--bounds``); the largest wins."""
    out: dict = {}
    paths = [root / "experiments/reports/exact" / name
             for name in ("optimal_low_60s.csv", "optimal_medium_layers_20s.csv")]
    for p in paths + ([own] if own else []):
        if p.exists():
            with open(p) as f:
                for r in csv.DictReader(f):
                    if r.get("layer_bound"):
                        k = (r["model"], r.get("resolution") or "medium")
                        out[k] = max(out.get(k, 0), int(r["layer_bound"]))
    return out


def markdown(rows, load_avg: str) -> str:
    out = [f"Load average at the end: {load_avg}.", "",
           "| resolution | budget | models | op bricks | greedy | layers | op+layers "
           "| op vs greedy | layers vs greedy | layers vs op | op+layers vs op "
           "| CC op / greedy / layers / op+layers | gap to bound op / layers "
           "| cpu s op / layers |",
           "|" + "---|" * 14]
    keys = sorted({(r["resolution"], r["budget"]) for r in rows},
                  key=lambda k: (["low", "medium", "high"].index(k[0]), k[1]))
    worse_lines = []
    for res, b in keys:
        by = {}
        for r in rows:
            if r["resolution"] == res and r["budget"] == b:
                by.setdefault(r["model"], {})[r["strategy"]] = r
        models = [m for m, d in by.items() if all(s in d for s in ("op", "greedy", "layers"))]
        if not models:
            continue
        combo = all("op+layers" in by[m] for m in models)

        def tot(s, k="bricks"):
            if s == "op+layers" and not combo:
                return None
            return sum(int(by[m][s][k]) for m in models)

        def gap(s):
            return np.mean([100.0 * (int(by[m][s]["bricks"]) - int(by[m][s]["bound"]))
                            / int(by[m][s]["bricks"]) for m in models])

        def cpu(s):
            return np.mean([float(by[m][s]["cpu_seconds"]) for m in models])

        def pct(a, b_):
            return "-" if a is None or b_ is None else f"{100 * (a - b_) / b_:+.2f} %"

        def show(v):
            return "-" if v is None else str(v)

        g, o = tot("greedy"), tot("op")
        out.append(
            f"| {res} | {b:g} x | {len(models)} | {o} | {g} | {tot('layers')} | "
            f"{show(tot('op+layers'))} | {pct(o, g)} | {pct(tot('layers'), g)} | "
            f"{pct(tot('layers'), o)} | {pct(tot('op+layers'), o)} | "
            f"{tot('op', 'components')} / {tot('greedy', 'components')} / "
            f"{tot('layers', 'components')} / {show(tot('op+layers', 'components'))} | "
            f"{gap('op'):.2f} / {gap('layers'):.2f} % | "
            f"{cpu('op'):.2f} / {cpu('layers'):.2f} |")
        for m in models:
            for s in ("layers", "op+layers"):
                if s in by[m] and int(by[m][s]["components"]) > int(by[m]["op"]["components"]):
                    worse_lines.append(f"* {res} {b:g} x {m}: {s} has "
                                       f"{by[m][s]['components']} components, op "
                                       f"{by[m]['op']['components']}")
    out += ["", "Bricks and components (CC) are sums over the models (op+layers: low only); "
            "against greedy-only or op in per cent (negative: fewer bricks); the gap is the "
            "mean over models of (bricks - bound) / bricks, the bound the best per-layer "
            "bound known (the fast bound, or the CP-SAT per-layer bound of an earlier "
            "report where it has one). Times are CPU seconds of the process (warm start and "
            "search).", "",
            "Components worse than op: " + ("none." if not worse_lines else "")]
    out += worse_lines
    return "\n".join(out) + "\n"


def main(argv=None) -> int:
    ap = parser(__doc__, resolutions="low,medium", models="", seed=1, clock="cpu",
                out=Path("experiments/reports/exact/layers"))
    ap.add_argument("--budgets", default="1,10")
    ap.add_argument("--limit-models", type=int, default=0, help="first N models only")
    ap.add_argument("--strategies", default=",".join(STRATEGIES))
    ap.add_argument("--summarise", action="store_true", help="only rewrite OUT.md from OUT.csv")
    ap.add_argument("--note", default="", help="Markdown put above the table (--summarise: "
                    "the commands that wrote the CSV, findings)")
    ap.add_argument("--bounds", type=float, default=0.0, metavar="S",
                    help="only compute the CP-SAT per-layer bound of every model (S seconds "
                         "each) into OUT_bounds.csv, which the summary then uses")
    args = ap.parse_args(argv)
    csv_path, md_path = args.out.with_suffix(".csv"), args.out.with_suffix(".md")
    bounds_path = args.out.with_name(args.out.name + "_bounds.csv")
    if args.bounds > 0:
        data = args.data
        with open(bounds_path, "a", newline="") as f:
            w = csv.writer(f)
            if f.tell() == 0:
                w.writerow(["model", "resolution", "layer_bound", "optimal_regions",
                            "regions", "seconds"])
            for res in args.resolutions.split(","):
                for name in model_names(data, args.models):
                    vox = load(data, name, res)[0].astype(bool)
                    b = brick_lower_bound(vox, time_limit=args.bounds)
                    w.writerow([name, res, b["bound"], b["optimal_regions"], b["regions"],
                                round(b["seconds"], 2)])
                    f.flush()
                    print(name, res, b["bound"], flush=True)
        return 0
    fields = ["model", "resolution", "voxels", "budget", "limit", "strategy", "bricks",
              "components", "bound", "fast_bound", "seconds", "cpu_seconds", "tiled_bricks",
              "regions_solved", "regions_optimal", "warm_seconds", "first_bricks", "clock",
              "load"]
    if not args.summarise:
        if args.clock == "cpu":
            time.perf_counter = time.process_time  # every limit in CPU seconds
        data = args.data
        # load OR-Tools and compile the kernels before timing (a process pays it once:
        # the command-line wall clock in the report includes it)
        warm_box = np.ones((6, 6, 2), dtype=bool)
        exact_lns(warm_box, layers_warm_start(warm_box, time_limit=0.05), time_limit=0.2)
        known = layer_bounds(Path(__file__).resolve().parents[1])
        names = model_names(data, args.models)
        if args.limit_models:
            names = names[:args.limit_models]
        new = not csv_path.exists()
        with open(csv_path, "a", newline="") as f:
            w = csv.DictWriter(f, fieldnames=fields)
            if new:
                w.writeheader()
            for res in args.resolutions.split(","):
                for name in names:
                    try:
                        vox = load(data, name, res)[0].astype(bool)
                    except KeyError:
                        continue
                    n = int(vox.sum())
                    fast = int(brick_lower_bound(vox, fast=True)["bound"])
                    bound = max(fast, known.get((name, res), 0))
                    for b in (float(x) for x in args.budgets.split(",")):
                        limit = b * auto_time_limit(n)
                        for s in args.strategies.split(","):
                            r = run(vox, s, args.seed, limit)
                            row = {"model": name, "resolution": res, "voxels": n,
                                   "budget": b, "limit": round(limit, 4), "strategy": s,
                                   "bound": bound, "fast_bound": fast, "clock": args.clock,
                                   "load": round(os.getloadavg()[0], 2), **r}
                            w.writerow(row)
                            f.flush()
                            print(name, res, b, s, r["bricks"], r["components"],
                                  r["cpu_seconds"], flush=True)
    with open(csv_path) as f:
        rows = list(csv.DictReader(f))
    known = layer_bounds(Path(__file__).resolve().parents[1], bounds_path)
    for r in rows:
        r["budget"] = float(r["budget"])
        r["bound"] = max(int(r["bound"]), known.get((r["model"], r["resolution"]), 0))
    command = ("Command: `python experiments/bench_layers.py "
               + " ".join(argv if argv is not None else sys.argv[1:]) + "`\n\n")
    md_path.write_text("# layers warm start against OP and greedy-only\n\n"
                       + (args.note + "\n\n" if args.note else command)
                       + markdown(rows, "%.2f %.2f %.2f" % os.getloadavg()))
    print(md_path.read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
