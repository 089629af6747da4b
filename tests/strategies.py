"""Hypothesis strategies for random voxel grids, shared by the test modules.

Every strategy draws a 3-D ``bool`` array indexed ``[x, y, z]`` with at least one filled
voxel, so it is a valid input of :func:`legocp.voxels.check_voxels`. The shapes that break
layout algorithms get their own strategy: walls one voxel thick, hollow shells, lone
one-voxel columns, overhangs (voxels with nothing below), several separate islands, and
fully random grids. :func:`voxel_grids` draws from all of them.

:func:`layout_rows` draws a random *legal layout* instead (rows ``(x, y, z, sx, sy)`` placed
without overlap), for tests of the validator, graphs and metrics that must not depend on a
warm start; :func:`random_layout_rows` is the same with a numpy generator.

Import it as ``strategies`` (pytest puts ``tests/`` on ``sys.path``) or ``tests.strategies``::

    from strategies import voxel_grids
    @given(voxel_grids(max_side=6, max_height=4))
    def test_something(vox): ...
"""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

__all__ = [
    "shapes",
    "random_grids",
    "thin_walls",
    "hollow_shells",
    "single_columns",
    "overhangs",
    "islands",
    "voxel_grids",
    "random_layout_rows",
    "layout_rows",
]

MAX_SIDE = 8
MAX_HEIGHT = 6


def _ensure_filled(vox: np.ndarray) -> np.ndarray:
    if not vox.any():
        vox[tuple(s // 2 for s in vox.shape)] = True
    return vox


@st.composite
def shapes(draw, max_side: int = MAX_SIDE, max_height: int = MAX_HEIGHT,
           min_side: int = 1, min_height: int = 1) -> tuple[int, int, int]:
    """A grid shape ``(X, Y, Z)``."""
    return (draw(st.integers(min_side, max_side)), draw(st.integers(min_side, max_side)),
            draw(st.integers(min_height, max_height)))


@st.composite
def random_grids(draw, max_side: int = MAX_SIDE, max_height: int = MAX_HEIGHT):
    """Every voxel filled independently with a drawn density (sparse to nearly full)."""
    shape = draw(shapes(max_side, max_height))
    density = draw(st.sampled_from([0.15, 0.4, 0.7, 0.95]))
    seed = draw(st.integers(0, 2**32 - 1))
    vox = np.random.default_rng(seed).random(shape) < density
    return _ensure_filled(vox)


@st.composite
def thin_walls(draw, max_side: int = MAX_SIDE, max_height: int = MAX_HEIGHT):
    """One or two walls one voxel thick (x = const or y = const), possibly crossing."""
    X, Y, Z = draw(shapes(max_side, max_height, min_side=2))
    vox = np.zeros((X, Y, Z), dtype=bool)
    for _ in range(draw(st.integers(1, 2))):
        if draw(st.booleans()):
            vox[draw(st.integers(0, X - 1)), :, :] = True
        else:
            vox[:, draw(st.integers(0, Y - 1)), :] = True
    return vox


@st.composite
def hollow_shells(draw, max_side: int = MAX_SIDE, max_height: int = MAX_HEIGHT):
    """The one-voxel-thick surface of a box (optionally open at the top)."""
    X, Y, Z = draw(shapes(max_side, max_height, min_side=3, min_height=3))
    vox = np.ones((X, Y, Z), dtype=bool)
    vox[1:-1, 1:-1, 1:-1] = False
    if draw(st.booleans()):
        vox[1:-1, 1:-1, -1] = False
    return vox


@st.composite
def single_columns(draw, max_side: int = MAX_SIDE, max_height: int = MAX_HEIGHT):
    """A few one-voxel columns of varying height, standing apart or touching."""
    shape = draw(shapes(max_side, max_height))
    vox = np.zeros(shape, dtype=bool)
    for _ in range(draw(st.integers(1, 4))):
        x = draw(st.integers(0, shape[0] - 1))
        y = draw(st.integers(0, shape[1] - 1))
        z0 = draw(st.integers(0, shape[2] - 1))
        z1 = draw(st.integers(z0, shape[2] - 1))
        vox[x, y, z0:z1 + 1] = True
    return vox


@st.composite
def overhangs(draw, max_side: int = MAX_SIDE, max_height: int = MAX_HEIGHT):
    """A base slab with a pillar and a cantilevered slab on top that reaches out over empty
    space (the voxels of the overhang have nothing below them)."""
    X, Y, Z = draw(shapes(max_side, max_height, min_side=2, min_height=2))
    vox = np.zeros((X, Y, Z), dtype=bool)
    bx = draw(st.integers(1, X))
    by = draw(st.integers(1, Y))
    vox[:bx, :by, 0] = True
    top = draw(st.integers(1, Z - 1))
    vox[0, 0, :top] = True                      # the pillar
    ox = draw(st.integers(1, X))
    oy = draw(st.integers(1, Y))
    vox[X - ox:, :oy, top] = True               # the cantilever, anchored near x = X - 1
    vox[:, 0, top] = True                       # joined to the pillar along y = 0
    return vox


@st.composite
def islands(draw, max_side: int = MAX_SIDE, max_height: int = MAX_HEIGHT):
    """Two to four separate boxes (they may touch or overlap when the grid is small)."""
    X, Y, Z = draw(shapes(max_side, max_height, min_side=2))
    vox = np.zeros((X, Y, Z), dtype=bool)
    for _ in range(draw(st.integers(2, 4))):
        x0 = draw(st.integers(0, X - 1))
        y0 = draw(st.integers(0, Y - 1))
        z0 = draw(st.integers(0, Z - 1))
        x1 = draw(st.integers(x0, min(X - 1, x0 + 3)))
        y1 = draw(st.integers(y0, min(Y - 1, y0 + 3)))
        z1 = draw(st.integers(z0, Z - 1))
        vox[x0:x1 + 1, y0:y1 + 1, z0:z1 + 1] = True
    return vox


def voxel_grids(max_side: int = MAX_SIDE, max_height: int = MAX_HEIGHT):
    """Any of the strategies above, fully random grids included."""
    return st.one_of(
        random_grids(max_side, max_height),
        thin_walls(max_side, max_height),
        hollow_shells(max_side, max_height),
        single_columns(max_side, max_height),
        overhangs(max_side, max_height),
        islands(max_side, max_height),
    )


# ---------------------------------------------------------------------------------------
# random layouts (legal brick rows, independent of any warm start)


def random_layout_rows(rng: np.random.Generator, shape: tuple[int, int, int],
                       tries: int = 200, small: float = 0.3) -> np.ndarray:
    """Rows ``(x, y, z, sx, sy)`` of legal bricks placed at random without overlap on a grid
    of ``shape``: ``tries`` random placements, each kept when its cells are free. With
    probability ``small`` a placement is a 1x1, so most grids are covered densely."""
    from legocp.bricks import FOOTPRINTS

    X, Y, Z = shape
    free = np.ones(shape, dtype=bool)
    rows = []
    for _ in range(tries):
        sx, sy = (1, 1) if rng.random() < small else FOOTPRINTS[rng.integers(len(FOOTPRINTS))]
        if sx > X or sy > Y:
            continue
        x, y, z = rng.integers(X - sx + 1), rng.integers(Y - sy + 1), rng.integers(Z)
        if free[x:x + sx, y:y + sy, z].all():
            free[x:x + sx, y:y + sy, z] = False
            rows.append((x, y, z, sx, sy))
    if not rows:
        rows.append((0, 0, 0, 1, 1))
    return np.array(rows, dtype=np.int32)


@st.composite
def layout_rows(draw, max_side: int = MAX_SIDE, max_height: int = MAX_HEIGHT):
    """``(shape, rows)`` of a random legal layout; its voxels are the cells it covers."""
    shape = draw(shapes(max_side, max_height))
    seed = draw(st.integers(0, 2**32 - 1))
    tries = draw(st.sampled_from([5, 40, 300]))
    return shape, random_layout_rows(np.random.default_rng(seed), shape, tries=tries)


def covers_once(vox: np.ndarray, lay) -> bool:
    """Whether ``lay``'s bricks cover every filled voxel of ``vox`` exactly once and
    nothing else: counted cell by cell, apart from :func:`legocp.layout.validate_layout`."""
    from legocp.layout import expand_cells

    _, x, y, z = expand_cells(lay.bricks)
    count = np.zeros(vox.shape, dtype=np.int64)
    np.add.at(count, (x, y, z), 1)
    return np.array_equal(count, vox.astype(np.int64))
