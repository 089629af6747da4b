"""Hollow models (``legocp solve --hollow K``) on BRICKS, next to the solid layouts.

Usage::

    python experiments/bench_hollow.py [--data DIR] [--models A,B] [--resolutions low,medium]
        [--ks 1,2,3] [--objective voxels|bricks] [--warm pruned|solid|shell|best]
        [--interior-windows] [--stable]
        [--physics-time S] [--stable-time S] [--analysis-time S] [--time-limit S]
        [--seed N] [--out CSV] [--pictures DIR] [--layouts DIR] [--no-solid]
    python experiments/bench_hollow.py --summarize CSV [CSV ...]

For each model, resolution and K: voxels kept (shell + supports; ``built_shell`` their
ratio to the shell's), bricks, the mass in grams (``mass_g``, :mod:`legocp.cost`), components,
stable or not and the worst joint utilisation (the force analysis of :mod:`legocp.physics`
on a table, as every solve runs it: None when undecided in its time), the solve's
in-process time (``seconds``, without the analysis and bounds; ``wall``: the call with
them), and the bricks saved against the default solid solve of the same model and seed
(``legocp solve``, same budget rule). ``bound`` is the hollow brick bound (per layer, the
shell covered exactly once and the interior at most once: ``brick_lower_bound(voxels,
fast=True, optional=interior)``), a lower bound on every hollow layout whatever its
supports: ``bound / solid_bricks`` above 0.6 proves the target "0.6 x the solid layout"
out of reach, ``bound / Brickr`` above 0.5 the target "0.5 x Brickr". ``cpu`` is the
process time of the hollow solve (both cores: the bound's thread included); ``load`` the
machine's load average (1 min) when the run ended; ``support_bound`` the stand phase's
sound lower bound on the support voxels (``stable_search``).
With ``--analysis-time S`` the stability on a table is *decided* apart from the solve:
the solve runs without its own short analysis (unless ``--stable``, whose analyses are
part of it), then ``legocp.physics.analyze(layout, support="table", time_limit=S)`` judges
the final layout; ``stable``, ``method`` (which LP answered: ``ipm``, ``maximin``, ``lp``,
``floating``; ``lp-timeout`` or ``undecided`` undecided), ``failing`` (failing joints + bricks out of
balance), ``max_util`` (where the answer measures it: not ``ipm``) and ``analysis_s`` /
``analysis_cpu`` (the analysis's own wall and CPU seconds, not the solve's) come from it.
``--no-solid`` skips the solid solve (the ratio columns stay empty).
Brickr's hollow figures quoted in issue 11 are printed beside ours where the issue gives
them; there is no Brickr hollow harness in this repository, so they are quoted, not
re-measured.
"""

from __future__ import annotations

import csv
import math
import os
import sys
import time
from pathlib import Path

from common import load, model_names, parser

from legocp.bounds import brick_lower_bound
from legocp.hollow import solve_hollow
from legocp.layout import validate_layout
from legocp.shell import hollow
from legocp.solve import solve

# Brickr's hollow mode as issues 11 and 20 quote it: (model, resolution, K) -> (bricks,
# components); quoted, not re-measured. Issue 20 also quotes kitten medium K=1's time.
BRICKR_SECONDS = {("kitten", "medium", 1): 148.0, ("kitten", "medium", 2): 1.1,
                  ("armadillo", "medium", 2): 4.0, ("kitten", "high", 2): 21.0}
BRICKR = {
    ("kitten", "medium", 1): (1479, 28), ("armadillo", "medium", 1): (2148, 1),
    ("kitten", "medium", 2): (1742, 1), ("armadillo", "medium", 2): (2402, 1),
    ("kitten", "low", 2): (347, 1), ("armadillo", "low", 2): (450, 1),
}

FIELDS = ("model", "resolution", "k", "objective", "voxels", "shell", "supports", "kept",
          "built_shell", "bricks", "mass_g", "solid_mass_g", "components", "stable_search",
          "stable", "method", "failing", "max_util", "analysis_s", "analysis_cpu", "stand_s",
          "support_bound", "load", "brickr_seconds",
          "stand_added", "repair", "slabs", "seconds", "wall", "cpu", "solid_bricks",
          "solid_components", "solid_seconds", "saved", "ratio", "bound", "bound_solid",
          "bricks_bound", "brickr_bricks", "brickr_components")


def cost_tables(paths) -> None:
    """Print, per resolution and K, what a builder pays (markdown): voxels built against
    the shell's, bricks and grams against the solid layout's, stability and the stand
    phase's outcome, time; and one line per model where Brickr's hollow figures are quoted."""
    import statistics as st

    rows = [r for p in paths for r in csv.DictReader(open(p))]
    print("| res | K | runs | 1 component | stable | stand phase results | built / shell "
          "median (max) | runs <= 1.15 | bricks / solid | mass / solid | s median (max) | "
          "CPU s median | load |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    from collections import Counter

    for res in ("low", "medium", "high"):
        for k in ("1", "2", "3"):
            g = [r for r in rows if r["resolution"] == res and r["k"] == k]
            if not g:
                continue
            bs = [float(r["built_shell"]) for r in g]
            br = [int(r["bricks"]) / int(r["solid_bricks"]) for r in g if r.get("solid_bricks")]
            ms = [float(r["mass_g"]) / float(r["solid_mass_g"]) for r in g
                  if r.get("solid_mass_g")]
            sec = [float(r["seconds"]) for r in g]
            cpu = [float(r["cpu"]) for r in g]
            load = [float(r["load"]) for r in g if r.get("load")]
            res_c = Counter(r.get("stable_search") or "-" for r in g)
            print(f"| {res} | {k} | {len(g)} | {sum(r['components'] == '1' for r in g)} | "
                  f"{sum(r['stable'] == 'True' for r in g)} | "
                  + ", ".join(f"{m} {c}" for m, c in res_c.most_common()) + " | "
                  f"{st.median(bs):.3f} ({max(bs):.3f}) | {sum(b <= 1.15 for b in bs)} | "
                  + (f"{st.mean(br):.3f} | " if br else "- | ")
                  + (f"{st.mean(ms):.3f} | " if ms else "- | ")
                  + f"{st.median(sec):.2f} ({max(sec):.2f}) | {st.median(cpu):.2f} | "
                  + (f"{min(load):.1f}-{max(load):.1f} |" if load else "- |"))
    print()
    print("| model | res | K | shell | built | bricks | mass g | solid bricks | solid mass g | "
          "components | stable | stand phase | support bound | s | CPU s | load | "
          "Brickr bricks (quoted) | Brickr s (quoted) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        key = (r["model"], r["resolution"], int(r["k"]))
        if r["resolution"] == "high" or key in BRICKR:
            b = BRICKR.get(key, (None, None))
            print(f"| {r['model']} | {r['resolution']} | {r['k']} | {r['shell']} | "
                  f"{r['kept']} | {r['bricks']} | {r['mass_g']} | "
                  f"{r.get('solid_bricks') or '-'} | {r.get('solid_mass_g') or '-'} | "
                  f"{r['components']} | "
                  f"{r['stable']} | {r.get('stable_search') or '-'} | "
                  f"{r.get('support_bound') or '-'} | {r['seconds']} | "
                  f"{r['cpu']} | {r.get('load') or '-'} | "
                  f"{b[0] if b[0] else '-'}"
                  + (f" ({b[1]} components)" if b[1] and b[1] != 1 else "") + " | "
                  f"{BRICKR_SECONDS.get(key, '-')} |")
    print()


def summarize(paths) -> None:
    """Print the per resolution and K tables (markdown) of the CSV files ``paths``."""
    import statistics as st
    from collections import Counter

    def mean(g, f, fmt=".3f"):
        vals = [float(r[f]) for r in g if r.get(f) not in (None, "")]
        return format(st.mean(vals), fmt) if vals else "-"

    for path in paths:
        rows = list(csv.DictReader(open(path)))
        print(f"{path}\n")
        print("| res | K | models | 1 component | stable yes/no/undecided | answered by | "
              "kept / solid voxels | bricks | solid bricks | hollow / solid (min-max) | "
              "bound / solid (min-max) | bricks / bound | worst util median / max (runs) | s | "
              "CPU s | "
              "analysis s (max) | stand s (max) | solid s |")
        print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
        for res in ("low", "medium", "high"):
            for k in ("1", "2", "3"):
                g = [r for r in rows if r["resolution"] == res and r["k"] == k]
                if not g:
                    continue
                ratio = [float(r["ratio"]) for r in g if r.get("ratio")]
                bs = [float(r["bound_solid"]) for r in g if r.get("bound_solid")]
                stab = [r["stable"] for r in g]
                yes, no = stab.count("True"), stab.count("False")
                util = [float(r["max_util"]) for r in g if r.get("max_util")]
                methods = Counter(r.get("method") or "-" for r in g)
                an = [float(r["analysis_s"]) for r in g if r.get("analysis_s")]
                solid = [int(r["solid_bricks"]) for r in g if r.get("solid_bricks")]
                sd = [float(r["stand_s"]) for r in g
                      if r.get("stand_s") not in (None, "", "None")]
                print(f"| {res} | {k} | {len(g)} | {sum(r['components'] == '1' for r in g)} | "
                      f"{yes}/{no}/{len(g) - yes - no} | "
                      + ", ".join(f"{m} {c}" for m, c in methods.most_common()) + " | "
                      f"{st.mean(int(r['kept']) / int(r['voxels']) for r in g):.3f} | "
                      f"{st.mean(int(r['bricks']) for r in g):.1f} | "
                      + (f"{st.mean(solid):.1f} | " if solid else "- | ")
                      + (f"{st.mean(ratio):.3f} ({min(ratio):.3f}-{max(ratio):.3f}) | "
                         if ratio else "- | ")
                      + (f"{st.mean(bs):.3f} ({min(bs):.3f}-{max(bs):.3f}) | " if bs else "- | ")
                      + f"{mean(g, 'bricks_bound')} | "
                      + (f"{st.median(util):.3f} / {max(util):.3f} ({len(util)}) | "
                         if util else "- | ")
                      + f"{mean(g, 'seconds')} | {mean(g, 'cpu')} | "
                      + (f"{st.mean(an):.2f} ({max(an):.2f}) | " if an else "- | ")
                      + (f"{st.mean(sd):.2f} ({max(sd):.2f}) | " if sd else "- | ")
                      + f"{mean(g, 'solid_seconds')} |")
        print()
        for r in rows:
            if r.get("stand_added") not in (None, "", "None", "0") or \
                    r.get("repair") not in (None, "", "None"):
                print(f"* stand phase changed {r['model']} {r['resolution']} K={r['k']}: "
                      f"{r['stand_added']} bricks added, re-bonding {r['repair']}, "
                      f"slab rounds {r.get('slabs')}, "
                      f"stand {r['stand_s']} s of {r['seconds']} s, final: stable "
                      f"{r['stable']} ({r['method']})")
        for r in rows:
            if r["brickr_bricks"]:
                b = int(r["brickr_bricks"])
                bound = f"; hollow bound {r['bound']} = {int(r['bound']) / b:.3f} x Brickr" \
                    if r.get("bound") else ""
                print(f"* {r['model']} {r['resolution']} K={r['k']}: {r['bricks']} bricks, "
                      f"{r['components']} component(s), {r['seconds']} s; Brickr (issue 11) "
                      f"{b} bricks, {r['brickr_components']} component(s): "
                      f"ratio {int(r['bricks']) / b:.3f}{bound}")
        print()


def main(argv=None) -> int:
    ap = parser(__doc__, models="", resolutions="low,medium", seed=0, out=None)
    ap.add_argument("--ks", default="1,2,3")
    ap.add_argument("--objective", default="voxels", choices=("voxels", "bricks"))
    ap.add_argument("--warm", default=None, help="default: the objective's")
    ap.add_argument("--interior-windows", action="store_true",
                    help="exact windows that add and drop interior voxels (phase 4)")
    ap.add_argument("--time-limit", type=float, default=None,
                    help="search budget of the solid and hollow solves (default: auto)")
    ap.add_argument("--stable", action="store_true")
    ap.add_argument("--physics-time", type=float, default=None,
                    help="seconds per stability analysis (default: as solve_hollow)")
    ap.add_argument("--stable-time", type=float, default=None, metavar="S",
                    help="with --stable: seconds for the re-bonding where columns do not "
                         "help (default: as solve_hollow)")
    ap.add_argument("--analysis-time", type=float, default=None, metavar="S",
                    help="decide the final layout's stability on a table apart from the "
                         "solve, with S seconds (columns method, analysis_s)")
    ap.add_argument("--layouts", type=Path, default=None,
                    help="folder for the layout file of every hollow run "
                         "(MODEL_RES_kK.json: render, analyze, prove read them)")
    ap.add_argument("--no-solid", action="store_true",
                    help="skip the solid solve (no ratio columns)")
    ap.add_argument("--summarize", nargs="+", type=Path, metavar="CSV",
                    help="only print the tables of these result files")
    ap.add_argument("--pictures", type=Path, default=None,
                    help="folder for cut-open pictures (supports orange) of every run")
    args = ap.parse_args(argv)
    if args.summarize:
        if "objective" in open(args.summarize[0]).readline():  # the cost columns
            cost_tables(args.summarize)
        else:
            summarize(args.summarize)
        return 0
    rows = []
    print(" | ".join(FIELDS))
    for res in args.resolutions.split(","):
        for name in model_names(args.data, args.models):
            short = name.removesuffix(".ply")
            vox, _ = load(args.data, name, res)
            vox = vox.astype(bool)
            sol = None if args.no_solid else solve(
                vox, windows="exact", seed=args.seed, bounds=False, time_limit=args.time_limit,
                physics=None)
            for k in (int(s) for s in args.ks.split(",")):
                t, c = time.perf_counter(), time.process_time()
                # no bounds in the solve (as for the solid: its bound thread would share
                # the cores with a search of 0.05 to 0.4 s); the hollow bound after it
                r = solve_hollow(vox, k, seed=args.seed, warm_mode=args.warm,
                                 objective=args.objective,
                                 stable=args.stable, bounds=False,
                                 physics=args.analysis_time is None,
                                 physics_time=args.physics_time,
                                 stable_time=args.stable_time,
                                 time_limit=args.time_limit,
                                 interior_windows=args.interior_windows)
                secs, cpu = time.perf_counter() - t, time.process_time() - c
                interior = hollow(vox, k)[1]
                validate_layout(vox, r.layout, optional=interior)
                bound = brick_lower_bound(vox, fast=True, optional=interior)["bound"]
                h = r.metrics["hollow"]
                stable, method = h["stable"], h["stability_method"]
                util, failing = h["max_utilisation"], h["failing_bricks"]
                an_s = an_cpu = None
                if args.analysis_time is not None:  # decided apart from the solve
                    from legocp.physics import analyze

                    ta, ca = time.perf_counter(), time.process_time()
                    rep = analyze(r.layout, support="table", time_limit=args.analysis_time)
                    an_s = round(time.perf_counter() - ta, 3)
                    an_cpu = round(time.process_time() - ca, 3)
                    stable, method = rep.stable, rep.method
                    failing = None if rep.stable is None else \
                        int(len(rep.failing_joints) + len(rep.failing_bricks))
                    util = (round(float(rep.max_utilisation), 4)
                            if rep.stable is not None and math.isfinite(rep.max_utilisation)
                            else None)
                solid_bricks = None if sol is None else sol.metrics["bricks"]
                brickr = BRICKR.get((short, res, k), (None, None))
                row = dict(model=short, resolution=res, k=k, objective=args.objective,
                           voxels=int(vox.sum()),
                           shell=h["shell_voxels"], supports=h["support_voxels"],
                           kept=h["built_voxels"],
                           built_shell=round(h["built_voxels"] / h["shell_voxels"], 3),
                           bricks=r.metrics["bricks"], mass_g=r.cost()["mass_g"],
                           solid_mass_g=None if sol is None else sol.cost()["mass_g"],
                           stable_search=(h.get("stable_search") or {}).get("result"),
                           components=r.metrics["components"], stable=stable,
                           method=method, failing=failing, max_util=util,
                           analysis_s=an_s, analysis_cpu=an_cpu,
                           stand_s=h.get("stand_seconds") if args.stable else None,
                           support_bound=(h.get("stable_search") or {}).get("support_bound"),
                           load=round(os.getloadavg()[0], 2),
                           brickr_seconds=BRICKR_SECONDS.get((short, res, k)),
                           stand_added=h.get("stand_bricks_added"), repair=h.get("repair"),
                           slabs=h.get("slabs"), seconds=round(r.seconds, 3),
                           wall=round(secs, 3), cpu=round(cpu, 3),
                           solid_bricks=solid_bricks,
                           solid_components=None if sol is None else sol.metrics["components"],
                           solid_seconds=None if sol is None else round(sol.seconds, 3),
                           saved=None if sol is None else solid_bricks - r.metrics["bricks"],
                           ratio=None if sol is None else
                           round(r.metrics["bricks"] / solid_bricks, 3),
                           bound=bound, bound_solid=None if sol is None else
                           round(bound / solid_bricks, 3),
                           bricks_bound=round(r.metrics["bricks"] / bound, 3),
                           brickr_bricks=brickr[0], brickr_components=brickr[1])
                rows.append(row)
                if args.layouts:
                    from legocp.layout import write_layout

                    args.layouts.mkdir(parents=True, exist_ok=True)
                    write_layout(args.layouts / f"{short}_{res}_k{k}.json", r.layout,
                                 r.metrics, r.solver_info, hollow=k)
                if args.pictures:
                    from legocp.hollow import cut_open
                    from legocp.render import render_model

                    args.pictures.mkdir(parents=True, exist_ok=True)
                    half, rgb = cut_open(r.layout, hollow(vox, k)[1])
                    render_model(half, args.pictures / f"{short}_{res}_k{k}_cut.png",
                                 brick_rgb=rgb, size=(800, 600), azimuth=60.0,
                                 caption=f"{short} {res} K={k} cut open: {r.metrics['bricks']}"
                                         f" bricks, supports orange")
                print(" | ".join(str(row[f]) for f in FIELDS), flush=True)
    if args.out:
        with open(args.out, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=FIELDS)
            w.writeheader()
            w.writerows(rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
