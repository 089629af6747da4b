"""One CP-SAT model of the whole shape (``--warm none``): a proven optimum where it finishes.

The region model of :mod:`legocp.exact.window` with every voxel freed and no hint. Whole
models grow fast (about 11 placements a voxel and a flow node per run): small shapes solve
to proven optimality in seconds, but on a BRICKS low model (kitten, 1,704 voxels, 18,952
placements) 40 s gave a feasible 375 bricks in 2 components, where the LNS's default gives
261 in one. The time limit is wall-clock here. Shapes above :data:`MAX_WHOLE_VOXELS` are
refused unless forced.
"""

from __future__ import annotations

import numpy as np

from ..layout import Layout
from .placements import run_ids
from .window import RegionResult, solve_region

__all__ = ["MAX_WHOLE_VOXELS", "WholeModelTooLarge", "solve_whole"]

#: Largest shape ``--warm none`` accepts without ``--force``.
MAX_WHOLE_VOXELS = 5000


class WholeModelTooLarge(ValueError):
    """The shape is above :data:`MAX_WHOLE_VOXELS` and the solve was not forced."""


def solve_whole(voxels: np.ndarray, *, time_limit: float = 60.0, workers: int = 1,
                seed: int = 0, force: bool = False) -> tuple[Layout | None, RegionResult]:
    """Solve the whole shape exactly; the layout is None when CP-SAT found none in time."""
    n = int(np.count_nonzero(voxels))
    if n > MAX_WHOLE_VOXELS and not force:
        raise WholeModelTooLarge(
            f"{n} voxels is above the whole-model limit of {MAX_WHOLE_VOXELS}; use "
            "--warm op, or force it (--force)")
    res = solve_region(voxels, run_ids(voxels), np.full(voxels.shape, -1, np.int32), voxels,
                       time_limit=time_limit, wall_limit=time_limit, workers=workers,
                       seed=seed, drop_unattachable=True, presolve=True)
    layout = None if res.rows is None else Layout.from_bricks(voxels.shape, res.rows)
    return layout, res
