"""With --max-windows (and a clock limit that does not bind), a seed gives one layout.

Two fresh processes, started at the same time so that they compete for the CPU (the
clock-dependent decisions this guards against are window sizes chosen from solve times,
greedy shares and CP-SAT wall-clock limits), must write the same brick rows.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np

from legocp.layout import read_layout


def test_two_processes_give_the_same_bricks(tmp_path):
    procs = []
    for i in (1, 2):
        out = tmp_path / f"layout{i}.json"
        procs.append((out, subprocess.Popen(
            [sys.executable, "-m", "legocp.cli", "solve", "--max-windows", "20", "--seed",
             "3", "--time-limit", "1000", "--no-bounds", "--json", "--out", str(out)],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)))
    rows = []
    for out, proc in procs:
        _, stderr = proc.communicate(timeout=300)
        assert proc.returncode in (0, 3), stderr
        rows.append(read_layout(out)[0].bricks)
    order = [np.lexsort(r.T[::-1]) for r in rows]
    np.testing.assert_array_equal(rows[0][order[0]], rows[1][order[1]])
