"""What the experiment scripts share: where BRICKS is, its models one by one, and the
command-line preamble (:func:`parser`: ``--data`` and the options most scripts take), and
one timed ``--json`` run of a command (:func:`timed_json_run`)."""

from __future__ import annotations

import argparse
import csv
import os
import resource
import subprocess
import time
from pathlib import Path

import numpy as np

from legocp.bench.jobs import find_arrays
from legocp.jsonio import dumps, loads_strict


def default_data() -> Path:
    """``$LEGOCP_BRICKS_DIR``, or ``../shared/data/bricks`` beside the repository."""
    return Path(os.environ.get("LEGOCP_BRICKS_DIR", Path(__file__).resolve().parents[2]
                               / "shared" / "data" / "bricks"))


def model_names(data: Path, models: str = "") -> list[str]:
    """The comma-separated ``models``, or every model with a low-resolution array."""
    if models:
        return models.split(",")
    return sorted({name for name, res in find_arrays(data) if res == "low"})


def load(data: Path, name: str, resolution: str) -> tuple[np.ndarray, np.ndarray | None]:
    """The solid and (where present) shell arrays of one BRICKS voxelization."""
    fill, shell = find_arrays(data)[(name, resolution)]
    return (np.load(fill, allow_pickle=False),
            None if shell is None else np.load(shell, allow_pickle=False))


#: The options :func:`parser` adds on request: name -> (flag, argparse keywords, help
#: with ``{}`` for the default).
SHARED = {
    "models": ("--models", {}, "comma separated BRICKS models (default: {})"),
    "resolutions": ("--resolutions", {}, "comma separated, from low, medium, high "
                                         "(default: {})"),
    "resolution": ("--resolution", {"choices": ["low", "medium", "high"]},
                   "one of low, medium, high (default: {})"),
    "seed": ("--seed", {"type": int}, "random seed (default: {})"),
    "seeds": ("--seeds", {}, "comma separated random seeds, a run each (default: {})"),
    "time_limit": ("--time-limit", {"type": float, "metavar": "S"},
                   "seconds per solve (default: {})"),
    "clock": ("--clock", {"choices": ("wall", "cpu")},
              "cpu: time limits and measured seconds count this process's CPU seconds "
              "(default: {})"),
    "out": ("--out", {"type": Path}, "output (default: {})"),
}


def parser(doc: str, *, data: bool = True, paragraph: bool = False,
           **defaults) -> argparse.ArgumentParser:
    """The argument parser of an experiment script: described by the first line of its
    ``doc`` (the whole first paragraph with ``paragraph``), with ``--data DIR`` (the
    BRICKS folder, :func:`default_data`) unless ``data`` is false, and each option of
    :data:`SHARED` named in ``defaults`` with that default (``models=""``: every model).

    >>> parser("Time a thing.", models="", seed=1).parse_args(["--seed", "3"]).seed
    3
    """
    text = doc.strip()
    ap = argparse.ArgumentParser(description=text.split("\n\n")[0] if paragraph
                                 else text.splitlines()[0])
    if data:
        ap.add_argument("--data", type=Path, default=default_data(), metavar="DIR",
                        help="BRICKS arrays, or the folder holding ndarrays/ (default: "
                             "$LEGOCP_BRICKS_DIR or ../shared/data/bricks)")
    for name, default in defaults.items():
        flag, keywords, help_text = SHARED[name]
        shown = ("every model with a low array" if name == "models" and not default
                 else "none" if default is None else default)
        ap.add_argument(flag, default=default,
                        help=help_text.format(shown).replace("%", "%%"), **keywords)
    return ap


def timed_run(cmd: list[str]) -> tuple[subprocess.CompletedProcess, dict]:
    """Run ``cmd`` once as a child process: the finished process (its output captured as
    text) and ``{"wall", "cpu", "load", "exit"}`` (the child's user + system seconds, the
    1-minute load average at its start)."""
    load = os.getloadavg()[0]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return proc, {"wall": round(wall, 3), "cpu": round(cpu, 3), "load": round(load, 2),
                  "exit": proc.returncode}


def timed_json_run(cmd: list[str], ok=(0, 3, 4)) -> tuple[dict, dict]:
    """Run ``cmd`` (a ``legocp ... --json`` process) once (:func:`timed_run`): its last
    standard-output line as strict JSON, and the timing. An exit code outside ``ok``
    raises."""
    proc, timing = timed_run(cmd)
    if proc.returncode not in ok:
        raise RuntimeError(f"{cmd}: exit {proc.returncode}: {proc.stderr.strip()[-500:]}")
    return loads_strict(proc.stdout.strip().splitlines()[-1]), timing


def read_rows(out: Path) -> tuple[Path, list[dict]]:
    """The CSV of a sweep written to ``out`` (``out.csv``, its folder made) and the rows it
    already holds, as strings: a sweep skips what is there and resumes where it stopped."""
    out.parent.mkdir(parents=True, exist_ok=True)
    path = out.with_suffix(".csv")
    return path, (list(csv.DictReader(path.open())) if path.exists() else [])


def record_row(path: Path, fields: list[str], row: dict, rows: list[dict]) -> None:
    """Append ``row`` to the CSV ``path`` (its header first when new) and to ``rows`` as
    the strings the CSV holds, and print it as one strict JSON line."""
    new = not path.exists()
    with path.open("a", newline="") as f:
        w = csv.DictWriter(f, fields)
        if new:
            w.writeheader()
        w.writerow(row)
    rows.append({k: "" if v is None else str(v) for k, v in row.items()})
    print(dumps(row), flush=True)
