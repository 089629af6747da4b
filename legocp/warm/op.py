"""The outside-in priority-based (OP) warm start of Fanni, De Rossi and Giachetti (2022).

Equation 1 gives each brick an *anchoring value*

    rho(n) = w1 * inner(n) + w2 * deg(n, G_at) + w3 * deg(n, G_adj),  w1 >> w2 >> w3 > 0,

lexicographic in (interior or border, attachment degree, adjacency degree). The signs follow
the paper's text: a brick on the border, with few bricks above and below it and few
neighbours to merge with, is the hardest to connect, so it has the lowest value and the
queue serves it first ("outside-in"); its merge partner is the neighbour with the *highest*
value, the best anchored one, as the paper prefers. This is the brick the paper's Figure 2
calls brick 1: border, unattached, one neighbour; it is served first and merged with brick 2.

Examples
--------
>>> import numpy as np
>>> from legocp.layout import validate_layout
>>> from legocp.graphs import components
>>> vox = np.ones((4, 2, 3), dtype=bool)
>>> lay = op_warm_start(vox, seed=1)
>>> validate_layout(vox, lay); components(lay)[0]
1
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..layout import Layout
from ..voxels import check_voxels, surface_voxels
from .merge import MODE_OP, MODE_RANDOM, merge_bricks, preferred_directions

__all__ = ["op_warm_start", "unit_layout", "aggregate"]


def unit_layout(voxels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One 1x1 brick per filled voxel: ``(rows, owner)``, rows in ``np.argwhere`` order.

    Built from flat indices in int32 pieces rather than ``np.argwhere``: on a 300^3 grid
    argwhere and a column stack were single numpy calls of 5-7 s each, during which
    Ctrl-C waits; here no call takes more than a fraction of a second.

    >>> unit_layout(np.array([[[True, False]], [[True, True]]]))[0].tolist()
    [[0, 0, 0, 1, 1], [1, 0, 0, 1, 1], [1, 0, 1, 1, 1]]
    """
    voxels = np.asarray(voxels, dtype=bool)
    flat = np.flatnonzero(voxels)  # C order, the order of np.argwhere
    n = len(flat)
    _, sy, sz = voxels.shape
    rows = np.ones((n, 5), dtype=np.int32)
    rows[:, 0] = flat // (sy * sz)
    rest = flat % (sy * sz)
    rows[:, 1] = rest // sz
    rows[:, 2] = rest % sz
    owner = np.full(voxels.shape, -1, dtype=np.int32)
    owner.reshape(-1)[flat] = np.arange(n, dtype=np.int32)
    return rows, owner


def aggregate(voxels: np.ndarray, mode: int, seed: int = 0, surface: np.ndarray | None = None,
              schedule: str = "full", labels: np.ndarray | None = None,
              progress: Callable[[str], None] | None = None) -> Layout:
    """Algorithm 1 on the 1x1 layout of ``voxels`` with the priorities of ``mode``.

    ``labels`` and ``progress`` are passed to :func:`legocp.warm.merge.merge_bricks`;
    progress messages are prefixed with ``"warm start op: "`` (or ``random``).
    """
    report = None
    if progress is not None:
        name = "random" if mode == MODE_RANDOM else "op"

        def report(msg: str) -> None:
            progress(f"warm start {name}: {msg}")

    # On big grids (10^7 voxels) each preparation step takes a second or more: saying
    # which one runs puts a progress line up from the first second, not after the setup.
    if report:
        report("preparing (border voxels)")
    voxels = check_voxels(voxels)
    border_vox = surface_voxels(voxels) if surface is None else (np.asarray(surface, bool)
                                                                 & voxels)
    if report:
        report("preparing (1x1 bricks)")
    rows, owner = unit_layout(voxels)
    border = border_vox[voxels]
    if report:
        report("preparing (directions)")
    merged = merge_bricks(owner, rows, border, preferred_directions(voxels),
                          schedule=schedule, mode=mode, seed=seed, labels=labels,
                          progress=report)
    return Layout.from_bricks(voxels.shape, merged)


def op_warm_start(voxels: np.ndarray, *, seed: int = 0, surface: np.ndarray | None = None,
                  schedule: str = "full", labels: np.ndarray | None = None,
                  progress: Callable[[str], None] | None = None) -> Layout:
    """The OP layout of ``voxels``.

    Parameters
    ----------
    voxels : (X, Y, Z) bool
    seed : int
        Seeds the tie-breaking perturbation of each queue and the last neighbour filter.
    surface : (X, Y, Z) bool, optional
        Border voxels for I(n) (e.g. a BRICKS ``*_out.npy`` shell); default: filled voxels
        with an empty 6-neighbour.
    schedule : {"full", "listing"}
        Partner shapes of Algorithm 1, see :data:`legocp.warm.merge.SCHEDULES`.
    labels : (X, Y, Z) int, optional
        Colour class per voxel (-1: any colour); no brick covers two classes.
    progress : callable(str), optional
        Receives e.g. ``"warm start op: stage 3/11, 41% merged"`` about once a second on
        big inputs.
    """
    return aggregate(voxels, MODE_OP, seed=seed, surface=surface, schedule=schedule,
                     labels=labels, progress=progress)
