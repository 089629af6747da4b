"""legocp.limits: the readers' rule (grid_problem, file_problem), an address-space limit
of the process, and the solve's estimate of a sparse grid."""

from __future__ import annotations

import subprocess
import sys

from legocp.limits import (CELL_BYTES, MAX_CELLS, MAX_SIDE, estimate, file_problem,
                           grid_problem)


def test_grid_problem_names_each_limit():
    assert grid_problem((MAX_SIDE, 16, 16)) is None
    assert "a side" in grid_problem((MAX_SIDE + 1, 1, 1), "x")
    assert "cells" in grid_problem((2048, 2048, 17), "x")
    assert "not three positive sides" in grid_problem((0, 2, 2), "x")
    assert "not three positive sides" in grid_problem((2, 2), "x")
    cells = 1_000_000
    assert grid_problem((100, 100, 100), limit_mib=cells * CELL_BYTES / 2**20 + 1) is None
    assert "can spare" in grid_problem((100, 100, 100), limit_mib=1)
    assert MAX_CELLS == 64 * 1024 * 1024


def test_file_problem(tmp_path):
    f = tmp_path / "a.json"
    f.write_bytes(b"x" * 100_000)
    assert file_problem(f, limit_mib=1000) is None
    assert "100,000 bytes" in file_problem(f, limit_mib=1)
    assert file_problem(tmp_path / "missing.json", limit_mib=1) is None  # the reader says


def test_the_estimate_counts_the_empty_cells_of_the_box():
    dense = estimate(1000, physics=False, cells=1000)
    sparse = estimate(1000, physics=False, cells=27_000_000)
    assert dense.mib == estimate(1000, physics=False).mib
    assert 2000 < sparse.mib < 2600  # measured: 2,255 MiB peak (limits docstring)


def test_an_address_space_limit_lowers_the_memory_limit():
    code = ("import resource, legocp.limits as L\n"
            "free = L.memory_limit_mib()\n"
            "vm = [int(l.split()[1]) for l in open('/proc/self/status') "
            "if l.startswith('VmSize:')][0] * 1024\n"
            "resource.setrlimit(resource.RLIMIT_AS, (vm + 500 * 2**20, "
            "resource.RLIM_INFINITY))\n"
            "print(free, L.memory_limit_mib())\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60, check=True).stdout.split()
    free, capped = float(out[0]), float(out[1])
    assert capped <= 0.8 * 500 + 1 and capped < free
