"""What the user waits for: ``legocp`` commands timed as fresh processes, next to the
time each command spends on its own work, so that what is left is the start-up overhead.

For each command, ``--runs`` fresh processes (``python -m``-free: the installed
``legocp`` console script beside this interpreter), each timed from start to exit (whole
process wall clock) with its CPU time and peak resident memory (``os.wait4``). ``solve`` runs also
give the in-process figures of their ``--json`` line: ``seconds`` (warm start + window
search), ``warm_seconds``, ``bound_seconds`` + ``brick_bound_seconds`` (bounds, outside
``seconds``) and ``physics_seconds`` (the stability analysis).

**Start-up overhead** (``overhead_s``, ``cpu_overhead_s``): the whole process less the
command's own work, ``own_s`` / ``own_cpu_s``: the command run a second time inside one
process that has already run it once (every module imported, every first-call cost paid),
median of ``--own-runs`` such processes. So it counts the interpreter, the imports, the
first-call costs and the exit; for ``solve`` ``json_work_s`` is the same work by the
``--json`` figures (seconds + bounds + physics).

Two cache states:

* **cold**: as right after ``pip install -e .``: a new bytecode cache (and numba cache, for
  versions that had numba kernels) through ``PYTHONPYCACHEPREFIX`` and ``NUMBA_CACHE_DIR``,
  holding the dependencies' bytecode (pip compiles them at install) but none of legocp's
  (an editable install compiles nothing); the working tree's own caches are left alone;
* **warm**: the caches as they are (one untimed run first fills them). Both states run
  without ``PYTHONDONTWRITEBYTECODE`` (a user's shell writes bytecode; with it set, every
  run would compile legocp's modules anew).

Usage::

    python experiments/bench_cli.py [--data DIR] [--models kitten,bunny_alessia]
        [--resolutions low,medium,high] [--runs 5] [--cold-runs 1] [--own-runs 3]
        [--fast] [--commands help,solve,bricks,export,analyze,render,instructions,prove,verify,bench]
        [--sizes 30,50,70] [--out experiments/reports/cli]

writes ``OUT/cli.csv`` and ``OUT/cli.md`` (and with ``--sizes``, all-filled cubes of
those sides: ``OUT/sizes.csv``, ``OUT/sizes.md``, the measurements behind
:mod:`legocp.limits`). ``--fast`` passes ``--fast`` to every solve (the quick budget the
start-up targets are set at).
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


def user_env() -> dict:
    """This process's environment as a user's shell has it: bytecode written."""
    return {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}


def cold_env() -> dict:
    """An environment with a new, empty bytecode cache, into which the dependencies are
    then compiled (as ``pip install`` does for them), but no module of legocp."""
    root = Path(tempfile.mkdtemp(prefix="legocp-cold-"))
    env = {**user_env(), "PYTHONPYCACHEPREFIX": str(root / "pyc"),
           "NUMBA_CACHE_DIR": str(root / "numba")}
    subprocess.run([sys.executable, "-c", "import " + ", ".join(DEPENDENCIES)], env=env,
                   check=True)
    return env


#: Runs ``legocp.cli.main`` on argv list 0, then times it on argv list 1 (the same
#: command, its outputs elsewhere) in the same process: the command's own work.
OWN = """
import contextlib, io, json, sys, time
from legocp.cli import main
argvs = json.loads(sys.argv[1])
def once(argv):
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        try:
            return main(argv)
        except SystemExit as exc:
            return exc.code
once(argvs[0])
w, c = time.perf_counter(), time.process_time()
once(argvs[1])
print(json.dumps({"wall": time.perf_counter() - w, "cpu": time.process_time() - c}))
"""


def own_work(argv: list[str], runs: int) -> dict:
    """The median wall and CPU seconds of ``argv`` (legocp's arguments, ``{n}`` in an
    output path replaced by a number per call) run again in a process that already ran
    it: its own work, without the start-up."""
    if runs <= 0:
        return {}
    recs = []
    for k in range(runs):
        argvs = [[a.replace("{n}", f"{k}-{i}") for a in argv] for i in range(2)]
        # -P: not the current folder first on sys.path (a checkout there would be imported)
        out = subprocess.run([sys.executable, "-P", "-c", OWN, json.dumps(argvs)],
                             env=user_env(), capture_output=True, text=True, check=True)
        recs.append(json.loads(out.stdout.strip().splitlines()[-1]))
    return {"own_s": statistics.median(r["wall"] for r in recs),
            "own_cpu_s": statistics.median(r["cpu"] for r in recs)}


def measure(label: str, argv: list[str], runs: int, cold_runs: int,
            own_runs: int = 0) -> list[dict]:
    """Rows (cold, warm) of ``legocp argv`` as fresh processes; ``{n}`` in ``argv`` is
    replaced by a number per run (a new output file each time)."""
    own = own_work(argv, own_runs)
    rows = []
    count = iter(range(10 ** 6))

    def one(env):
        return run_once([str(LEGOCP), *(a.replace("{n}", f"p{next(count)}") for a in argv)],
                        env)

    for state, n in (("cold", cold_runs), ("warm", runs)):
        if n <= 0:
            continue
        if state == "warm":
            one(user_env())  # fill the caches, untimed
        recs = [one(cold_env() if state == "cold" else user_env()) for _ in range(n)]
        row = {"command": label, "cache": state, "runs": n,
               "wall_s": statistics.median(r["wall"] for r in recs),
               "wall_min_s": min(r["wall"] for r in recs),
               "cpu_s": statistics.median(r["cpu"] for r in recs),
               "peak_mib": max(r["peak_mib"] for r in recs),
               "exit_codes": ",".join(sorted({str(r["rc"]) for r in recs}))}
        js = [r["json"] for r in recs if "json" in r]
        for key in ("seconds", "warm_seconds", "bound_seconds", "brick_bound_seconds",
                    "physics_seconds", "bricks", "components"):
            vals = [j[key] for j in js if j.get(key) is not None]
            row[key] = statistics.median(vals) if vals else ""
        # the solve's work by its own --json figures: search + bounds + physics
        work = [sum(j.get(k) or 0.0 for k in ("seconds", "bound_seconds",
                                              "brick_bound_seconds", "physics_seconds"))
                for j in js if "seconds" in j]
        row["json_work_s"] = statistics.median(work) if work else ""
        # start-up overhead: the whole process less the command's own work (run again in
        # a warm process), by the wall clock and by CPU time (on a loaded machine the CPU
        # figure is the closer to an idle machine's wall clock)
        row["own_s"] = own.get("own_s", "")
        row["own_cpu_s"] = own.get("own_cpu_s", "")
        row["overhead_s"] = row["wall_s"] - own["own_s"] if own else ""
        row["cpu_overhead_s"] = row["cpu_s"] - own["own_cpu_s"] if own else ""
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


#: The commands besides the BRICKS solves: name -> (label, legocp arguments); {lay} is
#: the bundled model's layout, {cert} a certificate, {tmp} a scratch folder, {n} a number
#: per run (outputs are never overwritten).
COMMANDS = {
    "help": [("legocp --help", ["--help"]), ("legocp solve --help", ["solve", "--help"])],
    "solve": [("legocp solve (bundled Spot)", ["solve", "--json"])],
    "export": [("legocp export --bom (bundled layout)",
                ["export", "{lay}", "--bom", "{tmp}/p{n}.csv"])],
    "analyze": [("legocp analyze (bundled layout)", ["analyze", "{lay}", "--json"])],
    "render": [("legocp render (bundled layout)", ["render", "{lay}", "--out",
                                                   "{tmp}/m{n}.png"])],
    "instructions": [("legocp instructions (bundled layout)",
                      ["instructions", "{lay}", "--out", "{tmp}/b{n}.html"])],
    "prove": [("legocp prove (bundled model)", ["prove", str(DEFAULT_MODEL), "--out",
                                                "{tmp}/c{n}.json", "--json"])],
    "verify": [("legocp verify (a certificate)", ["verify", "{cert}", "--json"])],
    "bench": [("legocp bench --help", ["bench", "--help"])],
}


def main() -> None:
    ap = parser(__doc__, paragraph=True, models="kitten,bunny_alessia,armadillo",
                resolutions="low,medium,high", out=HERE / "reports" / "cli")
    ap.add_argument("--runs", type=int, default=5, help="warm runs per command")
    ap.add_argument("--cold-runs", type=int, default=1, help="cold runs per command")
    ap.add_argument("--own-runs", type=int, default=3,
                    help="processes timing each command's own work (0: none)")
    ap.add_argument("--fast", action="store_true", help="every solve with --fast")
    ap.add_argument("--commands", default=",".join(["help", "solve", "bricks",
                                                    *list(COMMANDS)[2:]]), help="comma separated, from " + ", ".join(["bricks", *COMMANDS])
                    + " (bricks: the BRICKS solves of --models and --resolutions)")
    ap.add_argument("--sizes", default="", help="also all-filled cubes of these sides")
    ap.add_argument("--extra", default="", help="extra solve options, e.g. '--no-bounds'")
    args = ap.parse_args()
    extra = args.extra.split() + (["--fast"] if args.fast else [])
    chosen = args.commands.split(",") if args.commands else []
    notes = [f"Machine: {os.cpu_count()} cores, shared with other jobs (load average "
             f"{os.getloadavg()[0]:.1f} at the start). wall_s: whole-process wall clock, "
             "median of the runs; cpu_s: its user + system CPU seconds, median (on a "
             "loaded machine the figure closest to an idle machine's wall clock for these "
             "single-threaded runs); peak_mib: largest resident set; seconds, "
             "warm_seconds, bound_seconds, brick_bound_seconds, physics_seconds: medians "
             "of the solve's own --json figures (in-process wall clock), json_work_s their "
             "sum; own_s, own_cpu_s: the command's own work (run again in a process that "
             "ran it once); overhead_s = wall_s - own_s, cpu_overhead_s = cpu_s - "
             "own_cpu_s: the start-up. peak_mib is at least this script's own resident "
             "set (each run is forked from it before it starts legocp). "
             "cold: as after pip install -e . (dependencies "
             "byte-compiled, legocp not); warm: caches filled by an untimed run first. "
             "Command: python experiments/bench_cli.py " + " ".join(sys.argv[1:])]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        lay, cert = str(Path(tmp) / "spot.json"), str(Path(tmp) / "cert.json")
        env = user_env()
        subprocess.run([str(LEGOCP), "solve", "--fast", "--out", lay, "--quiet"], check=True,
                       stdout=subprocess.DEVNULL, env=env)
        # a certificate to verify: two voxels no brick can join (the islands proof)
        two = Path(tmp) / "two.npy"
        subprocess.run([sys.executable, "-c", "import numpy as np, sys; v = np.zeros((3, 3, 3), "
                        "bool); v[0, 0, 0] = v[2, 2, 2] = True; np.save(sys.argv[1], v)",
                        str(two)], check=True, env=env)
        subprocess.run([str(LEGOCP), "prove", str(two), "--out", cert, "--quiet"],
                       stdout=subprocess.DEVNULL, env=env)
        for name in chosen:
            if name == "bricks":
                for res in args.resolutions.split(","):
                    for model in args.models.split(",") if args.models else []:
                        path = fill_array(args.data, model, res)
                        rows += measure(" ".join(["legocp solve", model, res, *extra]),
                                        ["solve", str(path), "--json", *extra], args.runs,
                                        args.cold_runs, args.own_runs)
                continue
            for label, argv in COMMANDS[name]:
                argv = [a.format(lay=lay, cert=cert, tmp=tmp, n="{n}") for a in argv]
                if argv[0] == "solve" and "--help" not in argv:
                    argv += extra
                    label += " " + " ".join(extra) if extra else ""
                own = args.own_runs if "--help" not in argv else 0
                rows += measure(label, argv, args.runs, args.cold_runs, own)
    write(rows, args.out, "cli", "legocp commands as fresh processes", notes)
    if args.sizes:
        import numpy as np

        rows = []
        with tempfile.TemporaryDirectory() as tmp:
            for side in (int(s) for s in args.sizes.split(",")):
                path = Path(tmp) / f"cube{side}.npy"
                np.save(path, np.ones((side, side, side), dtype=bool))
                for r in measure(f"cube {side}^3 ({side ** 3} voxels)",
                                 ["solve", str(path), "--json", "--quiet", *extra], 1, 0):
                    rows.append({"side": side, "voxels": side ** 3, **r})
        write(rows, args.out, "sizes", "All-filled cubes: memory and time (legocp.limits)",
              notes)


if __name__ == "__main__":
    main()
