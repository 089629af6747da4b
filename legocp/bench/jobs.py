"""The benchmark's jobs: one solve per (model, resolution, method, run), each in a process.

A *job* solves one BRICKS voxelization with one method and seed (run ``r`` uses seed
``r``) and returns one flat record. Jobs run in child processes with a wall-clock limit:

* ``local`` executor: up to ``--jobs`` forked children of the parent, which loaded the
  compiled kernels once (:func:`warm_up`), so a job's own timing holds no start-up cost.
* ``dask`` executor: each job is a ``dask.distributed`` task that runs the job in a fresh
  Python (``subprocess``) on the worker, warms it up, then times it.

A job over its limit is killed and recorded as a ``"status": "timeout"`` line, so the
report can count it and a rerun does not pay for it again; a rerun with a larger
``--job-timeout`` retries it. A job that raised is recorded as ``"status": "error"`` and
is retried on every rerun. Only the parent writes ``jobs.jsonl``: each line with one
``os.write`` on an ``O_APPEND`` descriptor, so a killed job leaves nothing, and a killed
parent leaves at most a trailing partial line, which :func:`read_records` ignores.

A job is identified by :func:`job_key`: model, resolution, method, run, the window budget
(``--time-limit``) and a hash of its voxel files; a rerun skips keys already finished.

Examples
--------
>>> METHODS["op+exact"]
('op', 'exact')
>>> job_key({"model": "bunny", "resolution": "low", "method": "op", "run": 3,
...          "time_limit": None, "data": "ab12"})
('bunny', 'low', 'op', 3, None, 'ab12')
"""

from __future__ import annotations

import hashlib
import json
import math
import multiprocessing as mp
import os
import re
import signal
import socket
import subprocess
import sys
import time
from collections import deque
from contextlib import closing
from multiprocessing.connection import wait as wait_any
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Callable, Iterable, Iterator

import numpy as np

from ..jsonio import dumps
from ..voxels import VoxelError, load_voxels

__all__ = ["METHODS", "DEFAULT_METHODS", "DEFAULT_RESOLUTIONS", "DEFAULT_JOB_TIMEOUT",
           "EXECUTORS", "Job", "BenchError", "ExecutorUnavailable", "JobLog", "find_arrays",
           "make_jobs", "job_key", "run_job", "read_records", "latest_records", "is_done",
           "run_local", "run_dask", "run_sweep", "warm_up"]

#: ``--methods`` names: (warm start, window solver) of :func:`legocp.solve.solve`.
#: ``random+heuristic`` is the paper's Table 3 "random" row; it is not run by default.
METHODS = {
    "random": ("random", "none"),
    "op": ("op", "none"),
    "op+heuristic": ("op", "heuristic"),
    "op+exact": ("op", "exact"),
    "random+exact": ("random", "exact"),
    "random+heuristic": ("random", "heuristic"),
    # hollow models (legocp.hollow, solve --hollow K): OP and exact windows on shell +
    # supports; not run by default
    "op+hollow1": ("op", "exact"),
    "op+hollow2": ("op", "exact"),
    "op+hollow3": ("op", "exact"),
}
#: The hollow methods' shell thickness K.
HOLLOW_METHODS = {"op+hollow1": 1, "op+hollow2": 2, "op+hollow3": 3}
DEFAULT_METHODS = ("random", "op", "op+heuristic", "op+exact", "random+exact")
DEFAULT_RESOLUTIONS = ("low", "medium", "high")
#: Seconds a job may take before it is killed (the paper's slowest mean is 274 s).
DEFAULT_JOB_TIMEOUT = 600.0
#: Version of the jobs.jsonl line format.
FORMAT = 1

_KEY_FIELDS = ("model", "resolution", "method", "run", "time_limit", "data")
_ARRAY = re.compile(r"^(?P<name>.+)_(?P<res>[A-Za-z0-9.]+)_fill\.npy$")
_MESH_SUFFIX = re.compile(r"\.(ply|obj|stl|off)$", re.IGNORECASE)


class BenchError(ValueError):
    """Bad benchmark input (folder, model or method names): the command line exits 2."""


class ExecutorUnavailable(BenchError):
    """The chosen executor needs an optional dependency that is not installed."""


@dataclass(frozen=True)
class Job:
    """One solve of the sweep. ``data`` hashes the voxel files, so other data is other jobs."""

    model: str
    resolution: str
    method: str
    run: int
    time_limit: float | None
    data: str
    fill: str
    out: str | None
    voxels: int = 0

    def key(self) -> tuple:
        return job_key(asdict(self))

    def spec(self) -> dict:
        """The job as plain JSON-ready data: what a worker receives."""
        return asdict(self)

    def label(self) -> str:
        return f"{self.model} {self.resolution} {self.method} run {self.run}"


def job_key(record: dict) -> tuple:
    """The identity of a job or jobs.jsonl line: the fields that change its result."""
    return tuple(record.get(k) for k in _KEY_FIELDS)


# ---------------------------------------------------------------------------------------
# the job list


def find_arrays(data) -> dict[tuple[str, str], tuple[Path, Path | None]]:
    """``{(model, resolution): (fill, out or None)}`` for the BRICKS arrays under ``data``.

    ``data`` is a folder of ``{name}.ply_{resolution}_fill.npy`` (+ ``_out.npy``) files, as
    in BRICKS' ``ndarrays/`` or ``legocp dataset build`` (which writes ``{name}_{res}``), or
    its parent holding ``ndarrays/``.
    """
    folder = Path(data)
    if not folder.is_dir():
        raise BenchError(f"--data {data}: no such folder")
    if not any(folder.glob("*_fill.npy")) and (folder / "ndarrays").is_dir():
        folder = folder / "ndarrays"
    found = {}
    for fill in sorted(folder.glob("*_fill.npy")):
        m = _ARRAY.match(fill.name)
        if not m:
            continue
        name = _MESH_SUFFIX.sub("", m["name"])
        out = fill.with_name(fill.name[: -len("_fill.npy")] + "_out.npy")
        found[(name, m["res"])] = (fill, out if out.exists() else None)
    if not found:
        raise BenchError(f"--data {data}: no BRICKS arrays ({{name}}.ply_{{resolution}}"
                         f"_fill.npy) in {folder}")
    return found


def _file_hash(*paths) -> str:
    h = hashlib.sha1()
    for p in paths:
        h.update(b"-" if p is None else Path(p).read_bytes())
    return h.hexdigest()[:12]


def make_jobs(data, *, models: Iterable[str] | None = None,
              resolutions: Iterable[str] = DEFAULT_RESOLUTIONS,
              methods: Iterable[str] = DEFAULT_METHODS, runs: int = 10,
              time_limit: float | None = None) -> list[Job]:
    """The sweep: every (model, resolution, method, run), resolution by resolution."""
    arrays = find_arrays(data)
    resolutions, methods = list(resolutions), list(methods)
    bad = [m for m in methods if m not in METHODS]
    if bad:
        raise BenchError(f"unknown method {', '.join(bad)}; choose from {', '.join(METHODS)}")
    if runs < 1:
        raise BenchError(f"--runs must be at least 1, got {runs}")
    have = sorted({name for name, _ in arrays})
    names = list(models) if models else have
    missing = [n for n in names if n not in have]
    if missing:
        raise BenchError(f"no model {', '.join(missing)} in --data; there are: "
                         f"{', '.join(have)}")
    jobs = []
    for res in resolutions:
        present = [n for n in names if (n, res) in arrays]
        if not present:
            raise BenchError(f"no arrays at resolution {res!r} for the chosen models")
        for name in present:
            fill, out = arrays[(name, res)]
            digest = _file_hash(fill, out)
            try:  # the header checked before the array is read (legocp.limits)
                n_voxels = int(load_voxels(fill).sum())
            except VoxelError as exc:
                raise BenchError(str(exc)) from None
            for method in methods:
                for run in range(runs):
                    jobs.append(Job(name, res, method, run, time_limit, digest, str(fill),
                                    None if out is None else str(out), n_voxels))
    return jobs


# ---------------------------------------------------------------------------------------
# one job


def run_job(spec: dict) -> dict:
    """Solve one job (a :meth:`Job.spec`) and return its jobs.jsonl record."""
    from .. import __version__
    from ..solve import solve

    voxels = load_voxels(spec["fill"])
    surface = None if spec["out"] is None else load_voxels(spec["out"])
    warm, windows = METHODS[spec["method"]]
    # No lower bounds or proofs per job: the paper's tables do not use them, and a proof
    # attempt on every disconnected warm start would cost seconds a job.
    k = HOLLOW_METHODS.get(spec["method"])
    if k is not None:
        from ..hollow import solve_hollow

        result = solve_hollow(voxels, k, seed=spec["run"], surface=surface,
                              time_limit=spec["time_limit"], bounds=False)
    else:
        result = solve(voxels, warm=warm, windows=windows, seed=spec["run"],
                       surface=surface, time_limit=spec["time_limit"], bounds=False)
    m, s = result.metrics, result.summary()
    sec = m["secondary"]["components"]
    stats = result.solver_info.get("window_stats", {})
    rec = _key_fields(spec)
    rec.update({
        "status": "interrupted" if result.interrupted else "ok",
        "seed": spec["run"], "warm": warm, "windows": windows,
        "voxels": m["voxels"], "bricks": m["bricks"], "components": m["components"],
        # what a builder pays (legocp.cost): voxels built, shell, supports, grams
        **{f: s[f] for f in ("voxels_built", "shell_voxels", "support_voxels", "mass_g")},
        "snc": m["snc"], "seconds": result.seconds, "warm_seconds": s["warm_seconds"],
        "reassembly_seconds": stats.get("lns_seconds", 0.0) if windows != "none" else 0.0,
        "secondary_count": len(sec), "secondary_bricks": sum(c["bricks"] for c in sec),
        "secondary_voxels": sum(c["voxels"] for c in sec),
        "secondary_on_surface": sum(bool(c["on_surface"]) for c in sec),
        "iterations": stats.get("iterations"), "windows_tried": stats.get("windows_tried"),
        "windows_accepted": stats.get("windows_accepted"),
        "time_to_one_component": stats.get("time_to_one_component"),
        "budget": stats.get("time_limit"),
        "start_bricks": stats.get("start_bricks"),
        "start_components": stats.get("start_components"),
        "surface": "shell" if surface is not None else "computed",
        # every scalar the window solver reported, for statistics added later
        "window_stats": {k: v for k, v in stats.items()
                         if isinstance(v, (int, float, str, bool)) or v is None},
        "legocp": __version__,
    })
    if "hollow" in m:  # shell, supports, stable, worst utilisation of a hollow method
        rec["hollow"] = m["hollow"]
    return rec


def _key_fields(spec: dict) -> dict:
    return {"format": FORMAT, **{k: spec[k] for k in _KEY_FIELDS}}


def _failure(spec: dict, status: str, message: str, **extra) -> dict:
    return {**_key_fields(spec), "status": status, "error": message, **extra}


_WARMED: set[tuple[str, str]] = set()


def warm_up(methods: Iterable[str]) -> None:
    """Run each method once on a small ragged shape, so numba's kernels and OR-Tools are
    loaded before anything is timed (the random shape leaves the random warm start with
    detached components, so the reassembly's code runs too)."""
    from ..solve import solve

    rng = np.random.default_rng(0)
    shape = rng.random((9, 9, 5)) < 0.7
    shape[:, :, 0] = True
    for method in methods:
        pair = METHODS[method]
        if pair in _WARMED:
            continue
        solve(shape, warm=pair[0], windows=pair[1], seed=0, time_limit=0.05, bounds=False)
        _WARMED.add(pair)


def _run_guarded(spec: dict) -> dict:
    try:
        return run_job(spec)
    except Exception as exc:  # the parent records it; a rerun retries it
        return _failure(spec, "error", f"{type(exc).__name__}: {exc}")


# ---------------------------------------------------------------------------------------
# jobs.jsonl


def read_records(path) -> tuple[list[dict], int]:
    """The records of a jobs.jsonl file and the number of lines ignored: a trailing line
    without its newline (a writer killed mid-line) and any line that is not a JSON object."""
    try:
        raw = Path(path).read_bytes()
    except FileNotFoundError:
        return [], 0
    lines = raw.split(b"\n")
    ignored = 1 if lines[-1].strip() else 0  # no newline at the end: a partial line
    records = []
    for line in lines[:-1]:
        if not line.strip():
            continue
        try:
            rec = json.loads(line)
        except ValueError:
            ignored += 1
            continue
        if isinstance(rec, dict):
            records.append(rec)
        else:
            ignored += 1
    return records, ignored


def latest_records(records: Iterable[dict]) -> dict[tuple, dict]:
    """The last record of each job key (a retried job's newest line wins)."""
    return {job_key(r): r for r in records}


def is_done(record: dict | None, job_timeout: float) -> bool:
    """Whether a job needs no rerun: it finished, or it timed out under a limit at least
    as long as this one."""
    if record is None:
        return False
    if record.get("status") == "ok":
        return True
    return record.get("status") == "timeout" and record.get("job_timeout", 0) >= job_timeout


class JobLog:
    """``OUT/jobs.jsonl`` opened for appending by one process at a time (a lock file keeps
    a second ``legocp bench`` on the same folder out)."""

    def __init__(self, out_dir):
        self.dir = Path(out_dir)
        self.path = self.dir / "jobs.jsonl"
        self._fd = None
        self._lock = None

    def __enter__(self) -> "JobLog":
        import fcntl

        self.dir.mkdir(parents=True, exist_ok=True)
        self._lock = os.open(self.dir / "jobs.lock", os.O_WRONLY | os.O_CREAT, 0o666)
        try:
            fcntl.flock(self._lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(self._lock)
            raise BenchError(f"another legocp bench is writing {self.path}") from None
        self._fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o666)
        size = os.fstat(self._fd).st_size
        if size:  # end a partial line left by a killed writer, so it stays one bad line
            with open(self.path, "rb") as fh:
                fh.seek(size - 1)
                if fh.read(1) != b"\n":
                    os.write(self._fd, b"\n")
        return self

    @property
    def fds(self) -> tuple[int, ...]:
        return tuple(fd for fd in (self._fd, self._lock) if fd is not None)

    def append(self, record: dict) -> None:
        data = (dumps(record) + "\n").encode()
        written = os.write(self._fd, data)  # one write: the line is all there or not at all
        if written != len(data):
            raise OSError(f"short write to {self.path} ({written} of {len(data)} bytes)")

    def __exit__(self, *exc) -> None:
        if self._fd is not None:
            os.close(self._fd)
        if self._lock is not None:
            os.close(self._lock)  # releases the flock


# ---------------------------------------------------------------------------------------
# executors: each yields one record per job, in the order they finish


def _fork_child(spec: dict, conn, parent_fds: tuple[int, ...]) -> None:
    # The parent owns Ctrl-C and stops children itself; a job must not turn a signal into
    # a "best so far" result that looks finished.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    for fd in parent_fds:  # jobs.jsonl and its lock belong to the parent alone
        try:
            os.close(fd)
        except OSError:
            pass
    _die_with_parent()
    conn.send(_run_guarded(spec))
    conn.close()


def _die_with_parent() -> None:
    """Linux: have the kernel kill this child when the parent dies (a killed bench leaves
    no orphan computing a job nobody will record)."""
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


def run_local(jobs: list[Job], *, n_jobs: int | None = None,
              job_timeout: float = DEFAULT_JOB_TIMEOUT, parent_fds: tuple[int, ...] = (),
              **_ignored) -> Iterator[dict]:
    """Run ``jobs`` in up to ``n_jobs`` child processes (default: all cores)."""
    if not jobs:
        return
    n_jobs = max(1, n_jobs or os.cpu_count() or 1)
    if "fork" not in mp.get_all_start_methods():  # no fork: a fresh Python per job
        yield from _run_threads(jobs, n_jobs, job_timeout)
        return
    warm_up({j.method for j in jobs})
    ctx = mp.get_context("fork")
    pending = deque(jobs)
    running: dict = {}  # reader end -> (process, job, start, deadline)
    try:
        while pending or running:
            while pending and len(running) < n_jobs:
                job = pending.popleft()
                reader, writer = ctx.Pipe(duplex=False)
                proc = ctx.Process(target=_fork_child, args=(job.spec(), writer, parent_fds),
                                   daemon=True)
                start = time.monotonic()
                proc.start()
                writer.close()
                running[reader] = (proc, job, start, start + job_timeout)
            wait = max(0.0, min(d for *_, d in running.values()) - time.monotonic())
            for reader in wait_any(list(running), timeout=wait):
                proc, job, start, _ = running.pop(reader)
                try:
                    rec = reader.recv()
                except EOFError:
                    proc.join()
                    rec = _failure(job.spec(), "error",
                                   f"worker process died (exit code {proc.exitcode})")
                reader.close()
                proc.join()
                yield _stamp(rec, start, "local", n_jobs)
            now = time.monotonic()
            for reader, (proc, job, start, deadline) in list(running.items()):
                if now >= deadline:
                    proc.kill()
                    proc.join()
                    reader.close()
                    del running[reader]
                    yield _stamp(_failure(job.spec(), "timeout",
                                          f"killed after {job_timeout:g} s",
                                          job_timeout=job_timeout), start, "local", n_jobs)
    finally:
        for reader, (proc, *_rest) in running.items():
            proc.kill()
            proc.join()
            reader.close()


def _stamp(rec: dict, start: float, executor: str, parallel: int | None) -> dict:
    rec.setdefault("job_seconds", round(time.monotonic() - start, 4))
    rec.setdefault("host", socket.gethostname())
    rec["executor"] = executor
    rec["parallel"] = parallel
    rec["finished"] = time.strftime("%Y-%m-%dT%H:%M:%S%z")
    return rec


def run_in_subprocess(spec: dict, job_timeout: float = DEFAULT_JOB_TIMEOUT) -> dict:
    """One job in a fresh Python, killed after ``job_timeout`` s: the Dask task body."""
    start = time.monotonic()
    cmd = [sys.executable, "-c", "from legocp.bench.jobs import _child_main; _child_main()"]
    try:
        proc = subprocess.run(cmd, input=json.dumps(spec), capture_output=True, text=True,
                              timeout=job_timeout)
    except subprocess.TimeoutExpired:
        rec = _failure(spec, "timeout", f"killed after {job_timeout:g} s",
                       job_timeout=job_timeout)
    else:
        lines = proc.stdout.strip().splitlines()
        try:
            rec = json.loads(lines[-1]) if proc.returncode == 0 and lines else None
        except ValueError:
            rec = None
        if rec is None:
            tail = (proc.stderr.strip().splitlines() or ["no output"])[-1]
            rec = _failure(spec, "error", f"worker exited with code {proc.returncode}: {tail}")
    rec["job_seconds"] = round(time.monotonic() - start, 4)
    rec["host"] = socket.gethostname()
    return rec


def _child_main() -> None:
    """Entry point of :func:`run_in_subprocess`: a job spec on stdin, its record on stdout."""
    spec = json.loads(sys.stdin.read())
    warm_up([spec["method"]])
    print(dumps(_run_guarded(spec)))


def _run_threads(jobs, n_jobs, job_timeout):
    from concurrent.futures import ThreadPoolExecutor, as_completed

    with ThreadPoolExecutor(n_jobs) as pool:
        futures = [pool.submit(run_in_subprocess, j.spec(), job_timeout) for j in jobs]
        for fut in as_completed(futures):
            yield _stamp(fut.result(), time.monotonic(), "local", n_jobs)


def run_dask(jobs: list[Job], *, n_jobs: int | None = None, scheduler: str | None = None,
             job_timeout: float = DEFAULT_JOB_TIMEOUT, **_ignored) -> Iterator[dict]:
    """Run ``jobs`` as tasks of a ``dask.distributed`` cluster: the scheduler at
    ``scheduler``, or a LocalCluster of ``n_jobs`` one-thread workers. Workers need
    legocp installed and the arrays at the same paths (a shared folder)."""
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise ExecutorUnavailable("--executor dask needs dask.distributed: "
                                  "pip install 'legocp[cluster]'") from None
    if not jobs:
        return
    cluster = None
    if scheduler:
        try:
            client = Client(scheduler, timeout="20s")
        except OSError as exc:
            raise BenchError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
    else:
        cluster = LocalCluster(n_workers=max(1, n_jobs or os.cpu_count() or 1),
                               threads_per_worker=1, dashboard_address=None)
        client = Client(cluster)
    parallel = sum(client.nthreads().values())
    try:
        by_future = {}
        for job in jobs:
            fut = client.submit(run_in_subprocess, job.spec(), job_timeout, pure=False,
                                key=f"legocp-bench-{job.label().replace(' ', '-')}-"
                                    f"{os.urandom(4).hex()}")
            by_future[fut] = job
        for fut in as_completed(list(by_future)):
            job = by_future.pop(fut)
            try:
                rec = fut.result()
            except Exception as exc:  # a lost worker, a task that failed to unpickle, ...
                rec = _failure(job.spec(), "error", f"dask: {type(exc).__name__}: {exc}")
            yield _stamp(rec, time.monotonic(), "dask", parallel)
    finally:
        client.cancel(list(by_future))
        client.close()
        if cluster is not None:
            cluster.close()


EXECUTORS: dict[str, Callable[..., Iterator[dict]]] = {"local": run_local, "dask": run_dask}


# ---------------------------------------------------------------------------------------
# the sweep


def run_sweep(jobs: list[Job], out_dir, *, executor: str = "local", n_jobs: int | None = None,
              scheduler: str | None = None, job_timeout: float = DEFAULT_JOB_TIMEOUT,
              progress: Callable[[dict, dict], None] | None = None) -> dict:
    """Run the jobs of ``jobs`` not yet finished in ``OUT/jobs.jsonl``, appending a line per
    job as it ends. Returns counts: ``total``, ``skipped``, ``ok``, ``timeout``, ``error``.

    ``progress(record, counts)`` is called after each job.
    """
    if executor not in EXECUTORS:
        raise BenchError(f"unknown executor {executor!r}; choose from {', '.join(EXECUTORS)}")
    if executor == "dask":
        try:
            import distributed  # noqa: F401
        except ImportError:
            raise ExecutorUnavailable("--executor dask needs dask.distributed: "
                                      "pip install 'legocp[cluster]'") from None
    with JobLog(out_dir) as log:
        records, _ignored = read_records(log.path)
        latest = latest_records(records)
        todo = [j for j in jobs if not is_done(latest.get(j.key()), job_timeout)]
        counts = {"total": len(jobs), "skipped": len(jobs) - len(todo), "ok": 0,
                  "timeout": 0, "error": 0, "start": time.monotonic(), "todo": len(todo),
                  "eta": math.nan}
        # ETA: the time so far scaled by the work left, a job's work taken as voxels^1.3
        # (the paper's times grow a little faster than the voxel counts)
        weight = {j.key(): max(j.voxels, 1) ** 1.3 for j in todo}
        left, done_weight = sum(weight.values()), 0.0
        results = EXECUTORS[executor](todo, n_jobs=n_jobs, scheduler=scheduler,
                                      job_timeout=job_timeout, parent_fds=log.fds)
        # closing(): an interrupt stops the executor's children before the log closes
        with closing(results):
            for rec in results:
                if rec.get("status") == "interrupted":  # a cut-short job is not finished
                    rec = {**_key_fields(rec), "status": "error",
                           "error": "the solve was interrupted"}
                log.append(rec)
                status = rec.get("status")
                counts[status if status in ("ok", "timeout") else "error"] += 1
                w = weight.get(job_key(rec), 0.0)
                done_weight, left = done_weight + w, left - w
                if done_weight > 0:
                    counts["eta"] = (time.monotonic() - counts["start"]) * left / done_weight
                if progress:
                    progress(rec, counts)
    return counts
