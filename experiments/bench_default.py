"""The default solve (a certified gap) against ``--fast`` on BRICKS: bricks, gap, proofs, time.

Usage::

    python experiments/bench_default.py [--data DIR] [--resolutions low] [--models a,b]
        [--modes default,fast,one] [--seed 0] [--no-physics] [--summarise]
        [--meshes DIR [--mesh-names a,b] [--volume 1.2]]
        [--out experiments/reports/default/default]

Per model, resolution and mode, one fresh ``legocp solve FILE --json --quiet`` process
(``--fast`` for the quick budget; ``one``: the default on one thread, ``--workers 1``;
``--gap P``, ``--time-limit S`` or ``--warm W`` as further modes ``gap:P``, ``time:S``
and ``warm:W``), one at a time. Records the bricks, components, the bound and
its kind, the certified gap, proven optimal or not, whether the rule's goal was reached,
the work spent, the whole process's wall clock and CPU seconds (user + system of the
child), and the load average at the start. Rows are appended to ``OUT.csv`` (a row
already there for the same model, resolution, mode and seed is skipped, so a rerun
resumes); ``OUT.md`` is the summary by resolution and mode, rewritten after every row
(``--summarise``: only that). With ``--meshes``, the cases are meshes instead (models
never tuned on), each voxelized by the solve itself at ``--volume`` litres (1.2: about
2,000-3,000 voxels, BRICKS low's size) and summarised as resolution low.
"""

from __future__ import annotations

import sys
from pathlib import Path

from common import model_names, parser, read_rows, record_row, timed_json_run

from legocp.bench.jobs import find_arrays

FIELDS = ["model", "resolution", "mode", "seed", "voxels", "bricks", "components",
          "bound", "bound_kind", "gap_percent", "proven_optimal", "gap_reached",
          "work_used", "work_seconds", "wall_capped", "solve_seconds", "wall", "cpu",
          "load", "exit", "threads", "search_work", "bound_work", "spare_work",
          "windows_paired"]


def mode_args(mode: str) -> list[str]:
    """The ``legocp solve`` options of a mode: ``default``, ``fast``, ``gap:P``,
    ``time:S``."""
    if mode == "default":
        return []
    if mode == "fast":
        return ["--fast"]
    if mode == "one":  # the default on one thread: the bound and the search in turn
        return ["--workers", "1"]
    kind, _, value = mode.partition(":")
    if kind == "gap":
        return ["--gap", value]
    if kind == "time":
        return ["--time-limit", value]
    if kind == "warm":  # the default rule from another warm start
        return ["--warm", value]
    raise SystemExit(f"unknown mode {mode!r}")


def run_one(fill: Path, mode: str, seed: int, physics: bool, extra=()) -> dict:
    cmd = [sys.executable, "-m", "legocp.cli", "solve", str(fill), "--json", "--quiet",
           "--seed", str(seed), *mode_args(mode), *extra] + \
        ([] if physics else ["--no-physics"])
    s, timing = timed_json_run(cmd)
    return {"voxels": s["voxels"], "bricks": s["bricks"], "components": s["components"],
            "bound": s.get("bricks_bound"), "bound_kind": s.get("bound_kind"),
            "gap_percent": s.get("gap_percent"), "proven_optimal": s.get("proven_optimal"),
            "gap_reached": s.get("gap_reached"), "work_used": s.get("work_used"),
            "work_seconds": s.get("work_seconds"), "wall_capped": s.get("wall_capped"),
            "solve_seconds": s.get("seconds"), "threads": s.get("threads", 1),
            "search_work": s.get("search_work"), "bound_work": s.get("bound_work"),
            "spare_work": s.get("spare_work"), "windows_paired": s.get("windows_paired"),
            **timing}


GOALS = {"low": 1.0, "medium": 3.0, "high": 5.0}
BUDGETS = {"low": 3.0, "medium": 15.0, "high": 60.0}


def summarise(rows: list[dict], out: Path) -> None:
    import statistics as st

    lines = ["# The default (a certified gap) against --fast", "",
             "| resolution | mode | models | bricks (sum) | gap median | gap max | within "
             "goal | proven optimal | wall s median | wall s max | CPU s median | CPU s max "
             "| within budget (CPU / threads) | load |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    keys = sorted({(r["resolution"], r["mode"]) for r in rows},
                  key=lambda k: (["low", "medium", "high"].index(k[0]), k[1]))
    for res, mode in keys:
        rs = [r for r in rows if r["resolution"] == res and r["mode"] == mode]
        gaps = [float(r["gap_percent"]) for r in rs]
        walls = [float(r["wall"]) for r in rs]
        cpus = [float(r["cpu"]) for r in rs]
        # the whole machine's budget: each thread has the rule's seconds of work
        per_thread = [float(r["cpu"]) / int(r.get("threads") or 1) for r in rs]
        loads = [float(r["load"]) for r in rs]
        goal = GOALS[res]
        lines.append(
            f"| {res} | {mode} | {len(rs)} | {sum(int(r['bricks']) for r in rs)} | "
            f"{st.median(gaps):.2f} % | {max(gaps):.2f} % | "
            f"{sum(g <= goal + 1e-9 for g in gaps)} of {len(rs)} (<= {goal:g} %) | "
            f"{sum(str(r['proven_optimal']) == 'True' for r in rs)} | "
            f"{st.median(walls):.2f} | {max(walls):.2f} | {st.median(cpus):.2f} | "
            f"{max(cpus):.2f} | {sum(c <= BUDGETS[res] for c in per_thread)} of {len(rs)} "
            f"(<= {BUDGETS[res]:g} s) | {min(loads):.1f}-{max(loads):.1f} |")
    lines += ["", "Per model:", "",
              "| model | resolution | mode | voxels | bricks | CC | bound (kind) | gap | "
              "proven | work s | wall s | CPU s | load |", "|---|---|---|---|---|---|---|"
              "---|---|---|---|---|---|"]
    for r in sorted(rows, key=lambda r: (["low", "medium", "high"].index(r["resolution"]),
                                         r["model"], r["mode"])):
        lines.append(f"| {r['model']} | {r['resolution']} | {r['mode']} | {r['voxels']} | "
                     f"{r['bricks']} | {r['components']} | {r['bound']} ({r['bound_kind']}) "
                     f"| {float(r['gap_percent']):.2f} % | {r['proven_optimal']} | "
                     f"{r['work_used']} | {r['wall']} | {r['cpu']} | {r['load']} |")
    out.with_suffix(".md").write_text("\n".join(lines) + "\n")


def main() -> None:
    ap = parser(__doc__, models="", resolutions="low", seed=0,
                out=Path("experiments/reports/default/default"))
    ap.add_argument("--modes", default="default,fast")
    ap.add_argument("--no-physics", dest="physics", action="store_false")
    ap.add_argument("--summarise", action="store_true")
    ap.add_argument("--meshes", type=Path, default=None, metavar="DIR",
                    help="instead of BRICKS: the *.obj meshes there (--mesh-names: some), "
                         "voxelized by the solve at --volume litres, as resolution low")
    ap.add_argument("--mesh-names", default="")
    ap.add_argument("--volume", default="1.2")
    args = ap.parse_args()
    out = args.out
    path, rows = read_rows(out)
    if args.meshes and not args.summarise:
        done = {(r["model"], r["mode"], str(r["seed"])) for r in rows}
        names = [n for n in args.mesh_names.split(",") if n] or \
            sorted(p.stem for p in args.meshes.glob("*.obj"))
        for name in names:
            for mode in args.modes.split(","):
                if (name, mode, str(args.seed)) in done:
                    continue
                row = {"model": name, "resolution": "low", "mode": mode, "seed": args.seed,
                       **run_one(args.meshes / f"{name}.obj", mode, args.seed, args.physics,
                                 ["--volume", args.volume])}
                record_row(path, FIELDS, row, rows)
                summarise(rows, out)
    elif not args.summarise:
        done = {(r["model"], r["resolution"], r["mode"], str(r["seed"])) for r in rows}
        arrays = find_arrays(args.data)
        for res in args.resolutions.split(","):
            for name in model_names(args.data, args.models):
                for mode in args.modes.split(","):
                    if (name, res, mode, str(args.seed)) in done or (name, res) not in arrays:
                        continue
                    row = {"model": name, "resolution": res, "mode": mode,
                           "seed": args.seed,
                           **run_one(arrays[(name, res)][0], mode, args.seed, args.physics)}
                    record_row(path, FIELDS, row, rows)
                    summarise(rows, out)
    summarise(rows, out)


if __name__ == "__main__":
    main()
