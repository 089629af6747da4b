"""What the user waits for: ``legocp`` commands timed as fresh processes, next to the
figures the solve reports about itself.

For each command, ``--runs`` fresh processes (``python -m``-free: the installed
``legocp`` console script beside this interpreter), each timed from start to exit (whole
process wall clock) with its CPU time and peak resident memory (``os.wait4``). ``solve`` runs also
give the in-process figures of their ``--json`` line: ``seconds`` (warm start + window
search), ``warm_seconds`` and ``bound_seconds`` (bounds, outside ``seconds``).

Two cache states:

* **cold**: as right after ``pip install -e .``: a new bytecode cache (and numba cache, for
  versions that had numba kernels) through ``PYTHONPYCACHEPREFIX`` and ``NUMBA_CACHE_DIR``,
  holding the dependencies' bytecode (pip compiles them at install) but none of legocp's
  (an editable install compiles nothing); the working tree's own caches are left alone;
* **warm**: the caches as they are (one untimed run first fills them).

Usage::

    python experiments/bench_cli.py [--data DIR] [--models kitten,bunny_alessia]
        [--resolutions low,medium,high] [--runs 5] [--cold-runs 1] [--sizes 30,50,70]
        [--out experiments/reports/cli]

writes ``OUT/cli.csv`` and ``OUT/cli.md`` (and with ``--sizes``, all-filled cubes of
those sides: ``OUT/sizes.csv``, ``OUT/sizes.md``, the measurements behind
:mod:`legocp.limits`).
"""

from __future__ import annotations

import csv
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import parser

from legocp import DEFAULT_MODEL

HERE = Path(__file__).resolve().parent
LEGOCP = Path(sys.executable).with_name("legocp")


def fill_array(data: Path, name: str, resolution: str) -> Path:
    for folder in (data / "ndarrays", data):
        path = folder / f"{name}.ply_{resolution}_fill.npy"
        if path.exists():
            return path
    raise SystemExit(f"no {name} {resolution} array in {data}")


def run_once(argv: list[str], env: dict) -> dict:
    """Start ``argv``, wait; wall and CPU (user + system) seconds, peak MiB, exit code
    and the last stdout line."""
    with tempfile.TemporaryFile("w+") as out:
        t0 = time.perf_counter()
        proc = subprocess.Popen(argv, stdout=out, stderr=subprocess.DEVNULL, env=env)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - t0
        proc.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        lines = out.read().strip().splitlines()
    rec = {"wall": wall, "cpu": usage.ru_utime + usage.ru_stime,
           "peak_mib": usage.ru_maxrss / 1024.0, "rc": proc.returncode}
    if lines and lines[-1].startswith("{"):
        rec["json"] = json.loads(lines[-1])
    return rec


#: What ``pip install`` byte-compiles: the dependencies, not an editable legocp.
DEPENDENCIES = ("numpy", "scipy.sparse.csgraph", "scipy.ndimage", "scipy.optimize",
                "ortools.sat.python.cp_model", "argparse", "json")


def cold_env() -> dict:
    """An environment with a new, empty bytecode cache, into which the dependencies are
    then compiled (as ``pip install`` does for them), but no module of legocp."""
    root = Path(tempfile.mkdtemp(prefix="legocp-cold-"))
    env = {**os.environ, "PYTHONPYCACHEPREFIX": str(root / "pyc"),
           "NUMBA_CACHE_DIR": str(root / "numba")}
    subprocess.run([sys.executable, "-c", "import " + ", ".join(DEPENDENCIES)], env=env,
                   check=True)
    return env


def measure(label: str, argv: list[str], runs: int, cold_runs: int) -> list[dict]:
    rows = []
    for state, n in (("cold", cold_runs), ("warm", runs)):
        if n <= 0:
            continue
        if state == "warm":
            run_once(argv, dict(os.environ))  # fill the caches, untimed
        recs = [run_once(argv, cold_env() if state == "cold" else dict(os.environ))
                for _ in range(n)]
        row = {"command": label, "cache": state, "runs": n,
               "wall_s": statistics.median(r["wall"] for r in recs),
               "wall_min_s": min(r["wall"] for r in recs),
               "cpu_s": statistics.median(r["cpu"] for r in recs),
               "peak_mib": max(r["peak_mib"] for r in recs),
               "exit_codes": ",".join(sorted({str(r["rc"]) for r in recs}))}
        js = [r["json"] for r in recs if "json" in r]
        for key in ("seconds", "warm_seconds", "bound_seconds", "physics_seconds", "bricks",
                    "components"):
            vals = [j[key] for j in js if j.get(key) is not None]
            row[key] = statistics.median(vals) if vals else ""
        # start-up overhead: the whole process less the solve's own seconds (warm start +
        # window search), by the wall clock and by CPU time (on a loaded machine the CPU
        # figure is the closer to an idle machine's wall clock)
        own = row["seconds"] if row["seconds"] != "" else 0.0
        row["overhead_s"] = row["wall_s"] - own
        row["cpu_overhead_s"] = row["cpu_s"] - own
        rows.append(row)
        print(" | ".join(f"{k} {v:.3f}" if isinstance(v, float) else f"{k} {v}"
                         for k, v in row.items()), flush=True)
    return rows


def write(rows: list[dict], out: Path, stem: str, title: str, notes: list[str]) -> None:
    out.mkdir(parents=True, exist_ok=True)
    keys = list(rows[0])
    with open(out / f"{stem}.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)

    def cell(v):
        return f"{v:.3f}" if isinstance(v, float) else str(v)

    lines = [f"# {title}", "", *notes, "", "| " + " | ".join(keys) + " |",
             "|" + "---|" * len(keys)]
    lines += ["| " + " | ".join(cell(r[k]) for k in keys) + " |" for r in rows]
    (out / f"{stem}.md").write_text("\n".join(lines) + "\n")
    print(f"wrote {out / stem}.csv and .md")


def main() -> None:
    ap = parser(__doc__, paragraph=True, models="kitten,bunny_alessia,armadillo",
                resolutions="low,medium,high", out=HERE / "reports" / "cli")
    ap.add_argument("--runs", type=int, default=5, help="warm runs per command")
    ap.add_argument("--cold-runs", type=int, default=1, help="cold runs per command")
    ap.add_argument("--sizes", default="", help="also all-filled cubes of these sides")
    ap.add_argument("--extra", default="", help="extra solve options, e.g. '--no-bounds'")
    args = ap.parse_args()
    extra = args.extra.split()
    notes = [f"Machine: {os.cpu_count()} cores, shared with other jobs (load average "
             f"{os.getloadavg()[0]:.1f} at the start). wall_s: whole-process wall clock, "
             "median of the runs; cpu_s: its user + system CPU seconds, median (on a "
             "loaded machine the figure closest to an idle machine's wall clock for these "
             "single-threaded runs); peak_mib: largest resident set; seconds, "
             "warm_seconds, bound_seconds: medians of the solve's own --json figures "
             "(in-process wall clock). cold: as after pip install -e . (dependencies "
             "byte-compiled, legocp not); warm: caches filled by an untimed run first. "
             "Command: python experiments/bench_cli.py " + " ".join(sys.argv[1:])]
    rows = []
    rows += measure("legocp --help", [str(LEGOCP), "--help"], args.runs, args.cold_runs)
    rows += measure("legocp solve --help", [str(LEGOCP), "solve", "--help"], args.runs,
                    args.cold_runs)
    rows += measure("legocp solve (bundled Spot)", [str(LEGOCP), "solve", "--json", *extra],
                    args.runs, args.cold_runs)
    for res in args.resolutions.split(","):
        for name in args.models.split(","):
            path = fill_array(args.data, name, res)
            rows += measure(f"legocp solve {name} {res}",
                            [str(LEGOCP), "solve", str(path), "--json", *extra],
                            args.runs, args.cold_runs)
    with tempfile.TemporaryDirectory() as tmp:  # the other commands, on the bundled model
        lay, cert = str(Path(tmp) / "spot.json"), str(Path(tmp) / "c.json")
        subprocess.run([str(LEGOCP), "solve", "--out", lay, "--quiet"], check=True,
                       stdout=subprocess.DEVNULL)
        for label, argv in [
                ("legocp export --bom (bundled layout)", ["export", lay, "--bom",
                                                          str(Path(tmp) / "p.csv")]),
                ("legocp analyze (bundled layout)", ["analyze", lay, "--json"]),
                ("legocp render (bundled layout)", ["render", lay, "--out",
                                                    str(Path(tmp) / "m.png")]),
                ("legocp instructions (bundled layout)", ["instructions", lay, "--out",
                                                          str(Path(tmp) / "b.html")]),
                ("legocp prove (bundled model)", ["prove", str(DEFAULT_MODEL), "--out", cert,
                                                  "--json"])]:
            rows += measure(label, [str(LEGOCP), *argv], args.runs, args.cold_runs)
    write(rows, args.out, "cli", "legocp commands as fresh processes", notes)
    if args.sizes:
        import numpy as np

        rows = []
        with tempfile.TemporaryDirectory() as tmp:
            for side in (int(s) for s in args.sizes.split(",")):
                path = Path(tmp) / f"cube{side}.npy"
                np.save(path, np.ones((side, side, side), dtype=bool))
                for r in measure(f"cube {side}^3 ({side ** 3} voxels)",
                                 [str(LEGOCP), "solve", str(path), "--json", "--quiet",
                                  *extra], 1, 0):
                    rows.append({"side": side, "voxels": side ** 3, **r})
        write(rows, args.out, "sizes", "All-filled cubes: memory and time (legocp.limits)",
              notes)


if __name__ == "__main__":
    main()
