"""The default budgets are work, not the clock: a seed gives one layout whatever the load.

Two fresh processes run the same solve at the same time while four CPU-bound processes
compete for the cores (the clock-dependent decisions this guards against are window
counts and sizes, greedy shares, CP-SAT limits and the certificate's stopping point,
which all depend on how much the machine gets done in a given time); they must write the
same brick rows and report the same bound, gap and certificate figures. The stability
analysis has a clock limit of its own (its determinism is tested with the physics), so
these runs leave it out.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from legocp.layout import read_layout

FIGURES = ("voxels", "bricks", "components", "bricks_bound", "gap_percent", "bound_kind",
           "proven_optimal", "windows_tried", "windows_accepted", "greedy_windows_tried",
           "work_used", "gap_reached")


def ellipsoid(rx: int, ry: int, rz: int) -> np.ndarray:
    x, y, z = np.ogrid[-rx:rx + 1, -ry:ry + 1, -rz:rz + 1]
    return (x / rx) ** 2 + (y / ry) ** 2 + (z / rz) ** 2 <= 1.0


def _hogs(n: int = 4) -> list[subprocess.Popen]:
    return [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(n)]


def _same_solve_twice(tmp_path, args: list[str], timeout: float = 600,
                      physics: bool = False, figures=FIGURES) -> list[dict]:
    """The solve of ``args`` run twice at once beside four CPU hogs: the same brick rows
    and the same ``figures`` of the ``--json`` line (``physics``: with the analysis)."""
    hogs = _hogs()
    try:
        procs = []
        for i in (1, 2):
            out = tmp_path / f"layout{i}.json"
            procs.append((out, subprocess.Popen(
                [sys.executable, "-m", "legocp.cli", "solve", *args,
                 *([] if physics else ["--no-physics"]), "--quiet", "--json",
                 "--out", str(out)],
                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)))
        results = []
        for out, proc in procs:
            stdout, stderr = proc.communicate(timeout=timeout)
            assert proc.returncode in (0, 3), stderr
            line = json.loads(stdout.strip().splitlines()[-1])
            assert not line.get("wall_capped"), "the clock cap ended a run: raise WALL_CAP"
            results.append((read_layout(out)[0].bricks, line))
    finally:
        for h in hogs:
            h.kill()
            h.wait()
    (rows1, line1), (rows2, line2) = results
    o1, o2 = np.lexsort(rows1.T[::-1]), np.lexsort(rows2.T[::-1])
    np.testing.assert_array_equal(rows1[o1], rows2[o2])
    assert {k: line1.get(k) for k in figures} == {k: line2.get(k) for k in figures}
    return [line1, line2]


def test_default_solve_is_the_same_under_load(tmp_path):
    # the bundled model (low resolution), the default certificate rule
    line = _same_solve_twice(tmp_path, ["--seed", "3"])[0]
    assert line["bound_kind"] and line["bricks_bound"] <= line["bricks"]


def test_fast_medium_solve_is_the_same_under_load(tmp_path):
    path = tmp_path / "ellipsoid.npy"
    np.save(path, ellipsoid(17, 13, 9))  # about 8,000 voxels: the quick budget, as work
    line = _same_solve_twice(tmp_path, [str(path), "--fast", "--seed", "1"])[0]
    assert line["work_used"] > 0


def test_max_windows_mode_is_the_same_under_load(tmp_path):
    # the older reproducible mode: a window count, with a clock limit that does not bind
    _same_solve_twice(tmp_path, ["--max-windows", "20", "--seed", "3", "--time-limit",
                                 "1000", "--no-bounds"])


@pytest.mark.slow
def test_default_medium_solve_is_the_same_under_load(tmp_path):
    path = tmp_path / "ellipsoid.npy"
    np.save(path, ellipsoid(30, 24, 12))  # about 36,000 voxels: the medium rule
    _same_solve_twice(tmp_path, [str(path), "--seed", "1"], timeout=1800)


@pytest.mark.slow
def test_fast_high_solve_is_the_same_under_load(tmp_path):
    path = tmp_path / "ellipsoid.npy"
    np.save(path, ellipsoid(60, 45, 25))  # about 280,000 voxels
    _same_solve_twice(tmp_path, [str(path), "--fast", "--seed", "1"], timeout=1800)
