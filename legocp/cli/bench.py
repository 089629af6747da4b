"""``legocp bench``: reproduce the paper's evaluation on BRICKS (legocp.bench): jobs,
tables, statistics, plots."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from ..text import plural
from .common import EXIT_OK, UserError, check_outputs, clock
from .options import add_quiet, int_at_least, positive_float


#: ``bench``'s choices and defaults, hard-coded so that building the parser imports
#: nothing (legocp.bench.jobs imports numpy: ``legocp bench --help`` took 0.26 CPU s
#: against 0.08 for ``legocp --help``); tests/test_startup.py checks that they match
#: legocp.bench.jobs's METHODS, DEFAULT_METHODS, DEFAULT_RESOLUTIONS, EXECUTORS and
#: DEFAULT_JOB_TIMEOUT.
METHODS = ("random", "op", "op+heuristic", "op+exact", "random+exact", "random+heuristic",
           "op+hollow1", "op+hollow2", "op+hollow3")
DEFAULT_METHODS = ("random", "op", "op+heuristic", "op+exact", "random+exact")
DEFAULT_RESOLUTIONS = ("low", "medium", "high")
EXECUTORS = ("local", "dask")
DEFAULT_JOB_TIMEOUT = 600.0


def add(p: argparse.ArgumentParser) -> None:
    p.epilog = ("One job per (model, resolution, method, run), run r with seed r, each in "
                "its own process; one JSON line per finished job in OUT/jobs.jsonl, so a "
                "rerun resumes. Then OUT/report.md, OUT/table{1..4}.csv, "
                "OUT/statistics.csv and OUT/figures/*.png. Exit 0 when every job finished "
                "or timed out, 1 when some failed, 2 on bad input.")
    p.add_argument("--data", required=True, metavar="DIR",
                   help="BRICKS arrays ({name}.ply_{resolution}_fill.npy and _out.npy), "
                        "or the folder holding ndarrays/")
    p.add_argument("--models", metavar="A,B", help="only these models (default: all)")
    p.add_argument("--resolutions", default=",".join(DEFAULT_RESOLUTIONS),
                   help=f"comma separated (default: {','.join(DEFAULT_RESOLUTIONS)})")
    p.add_argument("--runs", type=int_at_least(1), default=10, help="runs per model and method; run r "
                   "uses seed r (default: 10)")
    p.add_argument("--methods", default=",".join(DEFAULT_METHODS),
                   help=f"comma separated, from {', '.join(METHODS)} "
                        f"(default: {','.join(DEFAULT_METHODS)})")
    p.add_argument("--time-limit", type=positive_float, default=None, metavar="S",
                   help="window-search budget of each solve (default: legocp's, scaled "
                        "to the shape)")
    p.add_argument("--executor", choices=sorted(EXECUTORS), default="local",
                   help="local: child processes on this machine; dask: tasks on a "
                        "dask.distributed cluster (pip install 'legocp[cluster]') "
                        "(default: local)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="dask scheduler, e.g. "
                   "tcp://host:8786 (default with --executor dask: a LocalCluster)")
    p.add_argument("--jobs", type=int_at_least(1), default=None, metavar="N",
                   help="jobs at a time: local processes or LocalCluster workers "
                        "(default: all cores)")
    p.add_argument("--job-timeout", type=positive_float, default=DEFAULT_JOB_TIMEOUT,
                   metavar="S", help="kill a job after S seconds and record it as timed "
                   f"out; a rerun with a larger value retries it (default: "
                   f"{DEFAULT_JOB_TIMEOUT:g})")
    p.add_argument("--out", required=True, metavar="OUT", help="output folder")
    p.add_argument("--report-only", action="store_true",
                   help="run nothing: write the report from OUT/jobs.jsonl as it is")
    add_quiet(p)


def run(args) -> int:
    import os

    from ..bench import BenchError, make_jobs, run_sweep, write_report

    def names(text: str) -> list[str]:
        return [t.strip() for t in text.split(",") if t.strip()]

    if args.jobs is not None and args.jobs < 1:
        raise UserError(f"--jobs must be at least 1, got {args.jobs}")
    if args.scheduler and args.executor != "dask":
        raise UserError("--scheduler needs --executor dask")
    check_outputs(folders=[(args.out, "--out")])
    n_jobs = args.jobs or os.cpu_count() or 1
    tty = sys.stderr.isatty()
    shown = [False]

    def progress(rec: dict, c: dict) -> None:
        if args.quiet:
            return
        done = c["ok"] + c["timeout"] + c["error"]
        line = (f"bench: {c['skipped'] + done}/{c['total']} done, {c['timeout']} timed out, "
                f"{c['error']} failed, {clock(time.monotonic() - c['start'])} elapsed, "
                f"ETA {clock(c['eta'])} | {rec['model']} {rec['resolution']} "
                f"{rec['method']} run {rec['run']}: " + (
                    f"{plural(rec['bricks'], 'brick')}, "
                    f"{plural(rec['components'], 'component')}, "
                    f"{rec['seconds']:.2f} s" if rec.get("status") == "ok"
                    else f"{rec.get('status')}: {rec.get('error', '')}"))
        shown[0] = True
        sys.stderr.write(f"\r\x1b[K{line}" if tty else line + "\n")
        sys.stderr.flush()

    t0 = time.monotonic()
    counts = None
    try:
        jobs = make_jobs(args.data, models=names(args.models) if args.models else None,
                         resolutions=names(args.resolutions), methods=names(args.methods),
                         runs=args.runs, time_limit=args.time_limit)
        if not args.report_only:
            counts = run_sweep(jobs, args.out, executor=args.executor, n_jobs=n_jobs,
                               scheduler=args.scheduler, job_timeout=args.job_timeout,
                               progress=progress)
    except BenchError as exc:
        raise UserError(str(exc)) from None
    finally:
        if shown[0] and tty:
            sys.stderr.write("\n")
    wall = time.monotonic() - t0
    meta = {"data": args.data, "time limit (window search)":
            f"{args.time_limit:g} s" if args.time_limit else "legocp's default "
            "(legocp.lns.auto_time_limit, scaled to the shape)",
            "runs per model and method": args.runs, "job timeout": f"{args.job_timeout:g} s"}
    if counts is not None:
        meta["this invocation"] = (
            f"{args.executor} executor, {n_jobs if not args.scheduler else args.scheduler} "
            f"at a time; {counts['todo']} jobs run ({counts['skipped']} already done) in "
            f"{clock(wall)} wall time")
    try:
        write_report(args.out, jobs, meta)
    except OSError as exc:
        raise UserError(f"cannot write the report in {args.out}: {exc}") from None
    if counts is not None:
        print(f"{counts['ok']} jobs finished, {counts['timeout']} timed out, "
              f"{counts['error']} failed, {counts['skipped']} already done; "
              f"{clock(wall)} wall time")
    print(f"report written to {Path(args.out) / 'report.md'}")
    return 1 if counts is not None and counts["error"] else EXIT_OK
