"""``solve --hollow K --stable`` stops on work, not the clock: one answer whatever the load.

The hollow search spends seconds of work (:mod:`legocp.budget`), the stand phase's
re-bonding (:func:`legocp.stable.make_stable`) charges its analyses and windows to a
work budget, and every force analysis stops on its iteration budgets, so two fresh
processes that run the same solve while four CPU-bound processes compete for the cores
write the same bricks and report the same verdict, worst utilisation and stand phase
(the helper of ``test_reproducible``).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from test_reproducible import _same_solve_twice

#: The ``--json`` figures both runs must share (besides the brick rows).
FIGURES = ("voxels", "bricks", "components", "voxels_built", "shell_voxels",
           "support_voxels", "mass_g", "stable", "max_utilisation", "utilisation_kind",
           "physics_method", "failing_joints", "failing_bricks", "windows_tried",
           "windows_accepted", "greedy_windows_tried")


def _stand(line: dict) -> dict:
    """The stand phase's record without its seconds."""
    return {k: v for k, v in line["stable_search"].items() if k != "seconds"}


def _same_hollow_stable_solve(tmp_path, src) -> dict:
    lines = _same_solve_twice(tmp_path, [str(src), "--hollow", "2", "--stable", "--seed", "1"],
                              physics=True, figures=FIGURES)
    assert _stand(lines[0]) == _stand(lines[1])
    assert lines[0]["stable"] is True
    return lines[0]


def test_hollow_stable_solve_is_the_same_under_load(tmp_path):
    # a mushroom: a 4x4 stalk under a 24x24 cap, whose seams at the stalk's edge break
    # on a table: the stand phase re-bonds them (analyses and CP-SAT windows)
    vox = np.zeros((24, 24, 9), dtype=bool)
    vox[10:14, 10:14] = True
    vox[:, :, 5:] = True
    src = tmp_path / "mushroom.npy"
    np.save(src, vox)
    line = _same_hollow_stable_solve(tmp_path, src)
    assert line["stable_search"]["result"] in ("stable", "repaired")


@pytest.mark.skipif(not os.environ.get("LEGOCP_BRICKS_DIR"),
                    reason="needs the BRICKS data (LEGOCP_BRICKS_DIR)")
def test_hollow_stable_bricks_low_solve_is_the_same_under_load(tmp_path):
    root = Path(os.environ["LEGOCP_BRICKS_DIR"])
    src = root / "ndarrays" / "kitten.ply_low_fill.npy"
    if not src.exists():
        pytest.skip(f"{src} is missing")
    _same_hollow_stable_solve(tmp_path, src)
