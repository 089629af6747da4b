"""Heuristic (the paper's Algorithm 2) against exact CP-SAT windows, from the same warm starts.

Usage::

    python experiments/bench_windows.py [--data DIR] [--resolutions low,medium]
        [--warms op,random] [--windows heuristic,exact] [--seeds 1] [--budget 1]
        [--models a,b] [--out CSV]
    python experiments/bench_windows.py --one-window 20 [--window 6,6,4] [--resolutions low]

For every BRICKS model, resolution, warm start and seed, the warm start is computed once
and both window solvers start from it.
With ``--budget 1`` the exact search runs at
legocp's defaults (no time limit given: 0.4 of Brickr's measured time for a model of that
size, with more for connecting while disconnected); another budget is that multiple of the
default, as a strict limit. The heuristic runs its own ``components + 20`` iterations. Time is the total of warm start and
windows. Prints the paper's Table 3 layout with the paper's numbers beside ours, the
share of models connected, and writes one CSV row per run.

``--one-window N`` times single exact windows instead: per model, an OP warm start (seed
1) and one greedy cycle, then ``N`` windows of ``--window`` sides centred as the LNS
centres them (a brick drawn inversely to its area), each solved with the LNS's options
and *not* applied, so the same windows are solved whatever the solver's version. As in
the LNS, a window whose bricks meet the region bound of its voxels
(``legocp.exact.window.region_brick_bound``) is not solved (its time is the bound's), and
the others get the bound. ``--before FILE`` also solves every window with the
``solve_region`` of an older copy of ``legocp/exact/window.py`` (for example
``git show 581e390:legocp/exact/window.py > /tmp/window_581e390.py``), without the bound.
``--lp`` also times each window as today's default brick-saving window treats it
(``legocp.lns``'s tiling LP, its cover, CP-SAT when neither settles it; not applied).
Prints per resolution the median seconds of one window (build and solve, in process: wall
clock and the process's CPU time, which a loaded machine distorts less), the median freed
voxels and placements, the share proven optimal and the bricks saved.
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


def load_solver(path: Path):
    """``solve_region`` of a copy of ``legocp/exact/window.py`` at ``path``, loaded as a
    module of ``legocp.exact`` so that its relative imports resolve."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("legocp.exact._bench_before", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod.solve_region


def lp_window(state, vox, ids, is_freed, freed, fixed, wseed):
    """The default brick-saving window of ``legocp.lns`` (``window_lp``) on the bricks
    ``ids``, *not* applied: the tiling LP (``LnsState.region_lp``, uncached here); at its
    bound the window is closed (no cover of its cells has fewer bricks, and the layout is
    connected: proven optimal); else its cover when the re-validated layout is no worse
    (``LnsState.try_rows``, undone after), else CP-SAT under connectivity with the LP
    bound. Returns ``(how, bricks saved, CPU seconds)``."""
    from legocp.exact.window import solve_region

    state._lp_cache.clear()
    cpu = time.process_time()
    bound, rows = state.region_lp(ids)
    how, saved = "closed", 0
    if bound < len(ids):
        how = "cpsat"
        if rows is not None and len(rows) < len(ids):
            saved_state = (state.rows, state.owner, state.n_components, state.labels,
                           state._pairs)
            ok, better = state.try_rows(ids, rows)
            (state.rows, state.owner, state.n_components, state.labels,
             state._pairs) = saved_state
            if better:
                how, saved = "cover", len(ids) - len(rows)
        if how == "cpsat":
            res = solve_region(vox, state.runs, fixed, freed, hint_rows=state.rows[ids],
                               time_limit=1.0, seed=wseed, brick_bound=bound,
                               groups=state.fixed_groups(is_freed))
            saved = len(ids) - (res.bricks or len(ids))
    return how, saved, time.process_time() - cpu


def one_window_rows(vox, n, dims, seed=1, before=None, lp=False):
    """``n`` exact windows of ``dims`` on a greedy-improved OP layout: one dict each.
    ``before``: another ``solve_region``, timed on the same windows without the bound.
    ``lp``: also the LP-chosen window of today's default (:func:`lp_window`)."""
    from legocp.exact.window import region_brick_bound, solve_region
    from legocp.lns import LnsState, _improve_centre, _window_box
    from legocp.retile import greedy_windows

    lay = WARM_STARTS["op"](vox, seed=seed)
    rows = lay.bricks
    for side, height in ((8, 1), (10, 2), (6, 2)):
        rows, _ = greedy_windows(vox, rows, n_windows=max(1000, len(rows)), side=side,
                                 height=height, time_limit=2.0, seed=seed)
    state = LnsState(vox, type(lay).from_bricks(vox.shape, rows))
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        lo, hi = _window_box(_improve_centre(state, rng), dims, vox.shape)
        ids = state.box_bricks(lo, hi)
        is_freed = np.zeros(len(state.rows) + 1, dtype=bool)
        is_freed[ids] = True
        freed = is_freed[state.owner]
        fixed = np.where(freed, -1, state.owner)
        wseed = int(rng.integers(1 << 30))
        row = {}
        if before is not None:
            cpu = time.process_time()
            res = before(vox, state.runs, fixed, freed, hint_rows=state.rows[ids],
                         time_limit=1.0, seed=wseed)
            row = {"before_seconds": res.seconds,
                   "before_cpu_seconds": time.process_time() - cpu,
                   "before_status": res.status,
                   "before_saved": len(ids) - (res.bricks or len(ids))}
        t0, cpu = time.perf_counter(), time.process_time()
        bound = region_brick_bound(freed)  # as LnsState.region_bound, on the freed box
        closed = bound >= len(ids)
        if not closed:
            res = solve_region(vox, state.runs, fixed, freed, hint_rows=state.rows[ids],
                               time_limit=1.0, seed=wseed, brick_bound=bound)
        cpu = time.process_time() - cpu
        if lp:
            how, lp_saved, lp_cpu = lp_window(state, vox, ids, is_freed, freed, fixed, wseed)
            row.update(lp_how=how, lp_saved=lp_saved, lp_cpu_seconds=lp_cpu)
        out.append({"seconds": time.perf_counter() - t0, "cpu_seconds": cpu,
                    "free": int(freed.sum()),
                    "placements": 0 if closed else res.n_placements,
                    "groups": 0 if closed else res.n_groups,
                    "status": "optimal" if closed else res.status, "closed": closed,
                    "saved": 0 if closed else len(ids) - (res.bricks or len(ids)), **row})
    return out


def one_window_main(args, names, resolutions) -> int:
    dims = tuple(int(v) for v in args.window.split(","))
    before = load_solver(args.before) if args.before else None
    args.out.parent.mkdir(parents=True, exist_ok=True)
    allrows = []
    with open(args.out, "w", newline="") as fh:
        writer = None
        for res in resolutions:
            for name in names:
                vox, _ = load(args.data, name, res)
                for i, r in enumerate(one_window_rows(vox, args.one_window, dims,
                                                      before=before, lp=args.lp)):
                    r = {"model": name, "resolution": res, "window": i, **r}
                    allrows.append(r)
                    if writer is None:
                        writer = csv.DictWriter(fh, fieldnames=list(r))
                        writer.writeheader()
                    writer.writerow(r)
                fh.flush()
                mine = [r for r in allrows if (r["model"], r["resolution"]) == (name, res)]
                print(f"{res} {name}: median {np.median([r['seconds'] for r in mine]):.4f} s, "
                      f"{np.median([r['free'] for r in mine]):.0f} free voxels",
                      file=sys.stderr, flush=True)
    print(f"{'res':7} {'windows':>7} {'median s':>9} {'mean s':>8} {'median cpu':>10} "
          f"{'free':>6} {'placements':>10} {'optimal':>8} {'closed':>7} {'saved':>6}"
          + ("  before: median s, mean s, median cpu, optimal, saved" if before else ""))
    for res in resolutions:
        rs = [r for r in allrows if r["resolution"] == res]
        line = (f"{res:7} {len(rs):7d} {np.median([r['seconds'] for r in rs]):9.4f} "
                f"{np.mean([r['seconds'] for r in rs]):8.4f} "
                f"{np.median([r['cpu_seconds'] for r in rs]):10.4f} "
                f"{np.median([r['free'] for r in rs]):6.0f} "
                f"{np.median([r['placements'] for r in rs]):10.0f} "
                f"{100 * np.mean([r['status'] == 'optimal' for r in rs]):7.0f}% "
                f"{100 * np.mean([r['closed'] for r in rs]):6.0f}% "
                f"{sum(r['saved'] for r in rs):6d}")
        if before:
            line += (f"  {np.median([r['before_seconds'] for r in rs]):.4f} "
                     f"{np.mean([r['before_seconds'] for r in rs]):.4f} "
                     f"{np.median([r['before_cpu_seconds'] for r in rs]):.4f} "
                     f"{100 * np.mean([r['before_status'] == 'optimal' for r in rs]):.0f}% "
                     f"{sum(r['before_saved'] for r in rs)}")
        if args.lp:
            line += (f"  LP: median cpu {np.median([r['lp_cpu_seconds'] for r in rs]):.4f}, "
                     f"mean {np.mean([r['lp_cpu_seconds'] for r in rs]):.4f}, closed / cover / "
                     f"CP-SAT {sum(r['lp_how'] == 'closed' for r in rs)} / "
                     f"{sum(r['lp_how'] == 'cover' for r in rs)} / "
                     f"{sum(r['lp_how'] == 'cpsat' for r in rs)}, "
                     f"saved {sum(r['lp_saved'] for r in rs)}")
        print(line)
    print(f"window {dims}, rows written to {args.out}")
    return 0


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
    ap = parser(__doc__, resolutions="low,medium", seeds="1", models="",
                out=Path("experiments/results/windows.csv"))
    ap.add_argument("--warms", default="op,random")
    ap.add_argument("--windows", default="heuristic,exact")
    ap.add_argument("--budget", type=float, default=1.0,
                    help="multiple of legocp's default time limit for exact windows")
    ap.add_argument("--one-window", type=int, default=0, metavar="N",
                    help="time N single exact windows per model instead")
    ap.add_argument("--window", default="6,6,4", help="sides of --one-window's windows")
    ap.add_argument("--before", type=Path, default=None,
                    help="with --one-window: also time an older window.py's solve_region")
    ap.add_argument("--lp", action="store_true",
                    help="with --one-window: also time the LP-chosen window of the default")
    args = ap.parse_args(argv)
    resolutions = args.resolutions.split(",")
    names = model_names(args.data, args.models)
    WARM_STARTS["op"](np.ones((2, 2, 2), bool), seed=0)  # compile before timing
    if args.one_window:
        return one_window_main(args, names, resolutions)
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
