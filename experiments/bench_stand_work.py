"""The stand phase's work charges against its CPU seconds, per run and per charged piece.

Usage::

    python experiments/bench_stand_work.py [--data DIR] [--cases NAME,...] [--out FILE]

``legocp solve --stable`` (solid, and ``--hollow 2 --stable``) on BRICKS models at low and
medium and on constructed shapes that break (``experiments/bench_stable.py``), in this
process, with the stand phase's pieces timed in CPU seconds (``time.process_time``):

* every force analysis (:func:`legocp.physics.analyze`), and inside it each step of the
  ladder that ran (simplex LP, Clarabel maximin, own interior point) with its count;
* every CP-SAT window (:func:`legocp.exact.window.solve_region`) with its deterministic
  time and placements; every greedy cover (:func:`legocp.stable.greedy_cover`) with its
  cells.

Per run it prints the work the stand phase charged (:func:`legocp.stable.make_stable`'s
``work_used``; for a hollow model also the analyses its stand phase runs outside any
budget) beside the phase's CPU seconds, and per piece the charge
(:data:`legocp.budget.RATES`) beside its CPU seconds. ``--out`` writes the rows as JSON
lines. Timing figures depend on the load: the load average is printed at the start and
the end.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import legocp.exact.window as window  # noqa: E402
import legocp.physics as physics  # noqa: E402
import legocp.physics.maximin as maximin  # noqa: E402
import legocp.stable as stable  # noqa: E402
from legocp.budget import RATES  # noqa: E402

#: What one run recorded: analyses, steps, windows, covers (each a list of dicts).
LOG: dict[str, list] = {}
DEPTH = {"stand": 0}


def _cpu() -> float:
    return time.process_time()


def _wrap(module, name, kind, describe):
    real = getattr(module, name)

    def wrapped(*a, **k):
        c0 = _cpu()
        out = real(*a, **k)
        if DEPTH["stand"]:
            LOG.setdefault(kind, []).append({"cpu": _cpu() - c0, **describe(a, k, out)})
        return out

    setattr(module, name, wrapped)
    return real


def _iterations(sol) -> int | None:
    if sol is None:
        return None
    words = str(sol.status).replace(",", " ").split()
    for i, w in enumerate(words[:-1]):
        if w.isdigit() and words[i + 1].startswith("iteration"):
            return int(w)
    return None


def _step(name):
    def describe(a, k, out):
        c = a[0]
        return {"step": name, "bricks": int(c.n_bricks), "knobs": int(len(c.knob_joint)),
                "joints": int(c.n_joints), "decided": out is not None,
                "iterations": _iterations(out)}
    return describe


def _analysis(a, k, out):
    return {"bricks": int(a[0].n_bricks), "method": out.method, "stable": out.stable,
            "steps": list(getattr(out, "steps", []))}


def _cut(a, k, out):
    return {"voxels": int(np.asarray(a[0]).sum()), "counts": dict(k.get("counts") or {})}


def _window(a, k, out):
    return {"det_time": float(out.deterministic_time), "placements": int(out.n_placements)}


def _cover(a, k, out):
    return {"cells": int(np.asarray(a[0]).sum())}


def install() -> None:
    _wrap(physics, "analyze", "analyses", _analysis)
    _wrap(physics, "solve_forces", "steps", _step("lp"))
    _wrap(physics, "solve_feasibility", "steps", _step("ipm"))
    _wrap(maximin, "solve_maximin", "steps", _step("maximin"))
    _wrap(window, "solve_region", "windows", _window)
    _wrap(stable, "greedy_cover", "covers", _cover)
    _wrap(stable, "cannot_stand", "cuts", _cut)
    real = stable.make_stable

    def make_stable(*a, **k):
        DEPTH["stand"] += 1
        c0 = _cpu()
        try:
            lay, st = real(*a, **k)
        finally:
            DEPTH["stand"] -= 1
        LOG.setdefault("make_stable", []).append({"cpu": _cpu() - c0,
                                                  "work": st.get("work_used", 0.0),
                                                  "result": st.get("result")})
        return lay, st

    stable.make_stable = make_stable
    import legocp.hollow as hollow

    phase = hollow._stand_phase

    def stand_phase(ctx, state):
        DEPTH["stand"] += 1
        c0 = _cpu()
        used0 = ctx.meter.used
        try:
            return phase(ctx, state)
        finally:
            DEPTH["stand"] -= 1
            LOG.setdefault("hollow_phase", []).append(
                {"cpu": _cpu() - c0, "meter_work": ctx.meter.used - used0})

    hollow._stand_phase = stand_phase


def _charge(counts: dict) -> float:
    r = RATES["stable"]
    return sum(r.get(k, 0.0) * float(v) for k, v in counts.items())


#: Whether the legocp imported charges the stand phase by counts (or, before, by size:
#: an analysis by its bricks, a window at the window search's CP-SAT rates).
BY_COUNTS = "window_det_time" in RATES["stable"]


def analysis_charge(a: dict) -> float:
    if not BY_COUNTS:
        return _charge({"analyses": 1, "brick_work": a["bricks"] ** 1.3})
    from legocp.stable import analysis_work

    class Rep:
        steps = a["steps"]

    return _charge(analysis_work(Rep))


def window_charge(w: dict) -> float:
    if not BY_COUNTS:
        r = RATES["cpsat"]
        return r["det_time"] * w["det_time"] + r["placements"] * w["placements"] + r["solves"]
    return _charge({"window_det_time": w["det_time"], "window_placements": w["placements"],
                    "windows": 1})


def cover_charge(c: dict) -> float:
    return RATES["stable"]["greedy_cells"] * c["cells"]


#: ``(model, resolution, K or None, seed)`` of the BRICKS cases: layouts that the stand
#: phase repairs (armadillo, cactus low), one that stands already (kitten medium), and
#: hollow ones (``--hollow 2``).
BRICKS_CASES = (("armadillo", "low", None, 0), ("cactus", "low", None, 2),
                ("kitten", "medium", None, 0), ("armadillo", "low", 2, 0),
                ("cactus", "medium", 2, 0), ("kitten", "low", 2, 0))

#: Constructed cases (``experiments/bench_stable.py``) and the seed whose default layout
#: fails: repaired in many windows, or (neck2_8x4) never, spending the whole budget.
CONSTRUCTED_CASES = {"arm24x2x2": 0, "tee20x2x2": 0, "neck3_8x3": 2, "neck2_8x4": 0}


def cases(data: Path, names: list[str] | None):
    from bench_stable import constructed

    out = []
    for name, res, k, seed in BRICKS_CASES:
        path = next(iter(sorted((data / "ndarrays").glob(f"{name}*_{res}_fill.npy"))), None)
        if path is not None:
            out.append((f"{name}-{res}" + (f"-k{k}" if k else ""), np.load(path).astype(bool),
                        "table", k, seed))
    seen = set()
    for name, _, vox, support in constructed():
        if name in CONSTRUCTED_CASES and name not in seen:
            seen.add(name)
            out.append((f"{name}-{support}", vox, support, None, CONSTRUCTED_CASES[name]))
    if names:
        out = [c for c in out if c[0] in names]
    return out


def run(name, vox, support, k, seed=0) -> dict:
    from legocp.hollow import solve_hollow
    from legocp.solve import solve

    LOG.clear()
    t0 = time.perf_counter()
    if k is None:
        r = solve(vox, windows="exact", seed=seed, physics=support, bounds=False,
                  stable=True)
    else:
        r = solve_hollow(vox, k, stable=True, support=support, seed=seed, bounds=False)
    wall = time.perf_counter() - t0
    ms = LOG.get("make_stable", [])
    row = {"case": name, "support": support, "seed": seed, "voxels": int(vox.sum()),
           "bricks": int(r.layout.n_bricks), "wall": round(wall, 3),
           "stand_cpu": round(sum(m["cpu"] for m in ms), 4),
           "stand_work": round(sum(m["work"] for m in ms), 4),
           "results": [m["result"] for m in ms]}
    if k is not None:
        hp = LOG.get("hollow_phase", [])
        row["phase_cpu"] = round(sum(h["cpu"] for h in hp), 4)
        row["phase_meter_work"] = round(sum(h["meter_work"] for h in hp), 4)
    an = LOG.get("analyses", [])
    row["analyses"] = len(an)
    row["analysis_cpu"] = round(sum(a["cpu"] for a in an), 4)
    row["analysis_charge"] = round(sum(analysis_charge(a) for a in an), 4)
    wins = LOG.get("windows", [])
    row["windows"] = len(wins)
    row["window_cpu"] = round(sum(w["cpu"] for w in wins), 4)
    row["window_charge"] = round(sum(window_charge(w) for w in wins), 4)
    cov = LOG.get("covers", [])
    row["covers"] = len(cov)
    row["cover_cpu"] = round(sum(c["cpu"] for c in cov), 4)
    row["cover_charge"] = round(sum(cover_charge(c) for c in cov), 4)
    cut = LOG.get("cuts", [])
    row["cut_cpu"] = round(sum(c["cpu"] for c in cut), 4)
    row["cut_charge"] = round(sum(_charge(c["counts"]) for c in cut), 4)
    row["log"] = {key: LOG.get(key, []) for key in ("analyses", "steps", "windows", "covers",
                                                    "cuts", "make_stable", "hollow_phase")}
    return row


def warm_imports() -> None:
    """Import the solvers first: a command pays their import once, not per analysis, and
    no work rate counts it."""
    import clarabel  # noqa: F401
    import highspy  # noqa: F401
    import scipy.optimize  # noqa: F401
    import scipy.sparse.linalg  # noqa: F401

    from legocp.cpsat import cp_model  # noqa: F401
    from legocp.layout import Layout

    lay = Layout.from_bricks((2, 1, 2), [[0, 0, 0, 2, 1], [0, 0, 1, 2, 1]])
    physics.analyze(lay)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--data", default=os.environ.get("LEGOCP_BRICKS_DIR", "data/bricks"))
    p.add_argument("--cases", default=None)
    p.add_argument("--out", default=None)
    args = p.parse_args()
    install()
    print("load average at start:", os.getloadavg())
    rows = []
    warm_imports()
    for name, vox, support, k, seed in cases(Path(args.data),
                                             args.cases.split(",") if args.cases else None):
        row = run(name, vox, support, k, seed)
        rows.append(row)
        brief = {key: v for key, v in row.items() if key != "log"}
        print(json.dumps(brief), flush=True)
        if args.out:
            with open(args.out, "a") as f:
                f.write(json.dumps(row) + "\n")
    print("load average at end:", os.getloadavg())


if __name__ == "__main__":
    main()
