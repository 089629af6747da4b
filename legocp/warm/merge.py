"""The brick-merging machinery of the paper's Algorithm 1, shared by every warm start.

Bricks start as they are given (1x1 bricks for a warm start, a partly disassembled layout
for the window reassembly of Algorithm 2). For each *partner shape* of the schedule (1x1,
1x2, ..., then 2x2, ...), a priority queue of the active bricks is built; the brick served
first absorbs one neighbour of its layer that has the partner shape (either orientation)
and shares a whole side with it, so that the union is one of the 11 legal bricks. The
merged brick goes back into the queue and may absorb another partner of the same shape; a
brick with no feasible partner leaves the queue until the next shape. As in the authors'
implementation, a partner must still be waiting in the queue: a brick that was served and
found nothing is not absorbed later in the same shape. On the 25 BRICKS models (3 seeds)
this gave 438.0 / 2,939.8 / 24,885.8 OP bricks at low / medium / high against 432.3 /
2,961.2 / 25,504.0 without it, and 1.55 / 1.55 / 1.72 components against 1.60 / 1.65 / 1.68.

Neighbour choice follows the filters of Algorithm 1 in order: feasibility, priority (the
highest anchoring value, see :mod:`legocp.warm.op`), the layer's preferred direction (the
merged brick's long side along it; square bricks match both), then uniformly at random.

The loop runs once per brick and shape, so it is compiled (``legocp/_kernels.c``,
``merge_step``): a binary heap with lazy deletion over flat brick arrays and the owner grid,
O(n log n) per shape. The C function works in slices of a given number of steps and keeps
its whole state in arrays held here, so :func:`merge_bricks` regains control every ~50 ms:
it reports progress and lets Ctrl-C (or SIGTERM raised as an exception) stop a 27-million
voxel warm start at once. Slicing does not change the result.

Colours: with a ``labels`` grid (-1 "any colour", >= 0 a colour class) or a grid of
allowed-colour masks (:mod:`legocp.colour.masks`), two bricks merge only if some colour is
allowed on both (the AND of their masks is not zero); the merged brick keeps that AND, so
every brick has a colour all its cells allow.
"""

from __future__ import annotations

import numpy as np
import time
from typing import Callable

from .. import _kernels
from ..bricks import LEGAL, SIZES

__all__ = ["SCHEDULES", "MODE_OP", "MODE_RANDOM", "merge_bricks", "preferred_directions"]

#: Partner shapes (short, long), in the order they are processed. "listing" is Algorithm
#: 1's listing, which stops at 2x4; "full" continues to 2x6 and 2x8 as the text's brick
#: dictionary allows. Both produce all 11 sizes: a 2x6 also arises from 1x6 + 1x6.
SCHEDULES: dict[str, tuple[tuple[int, int], ...]] = {
    "full": SIZES,
    "listing": SIZES[:9],
}

MODE_OP = 0
MODE_RANDOM = 1

# Lexicographic weights of the anchoring value (Equation 1): an attachment degree is at
# most 32 (16 cells above, 16 below a 2x8) and an adjacency degree at most 20 (a 2x8's
# perimeter), so each weight exceeds the largest value of the terms after it.
W_INNER = 64 * 64
W_ATTACH = 64
W_ADJ = 1


def preferred_directions(voxels: np.ndarray) -> np.ndarray:
    """Preferred merge direction per layer: 0 for x, 1 for y.

    The layer with the largest footprint gets the direction in which it is most elongated
    (number of occupied x columns against occupied y rows; ties go to y); the others
    alternate outwards from it, so bricks of adjacent layers cross at right angles.
    """
    area = voxels.sum(axis=(0, 1))
    zmax = int(np.argmax(area))
    layer = voxels[:, :, zmax]
    nx_occ = int(layer.any(axis=1).sum())
    ny_occ = int(layer.any(axis=0).sum())
    d0 = 0 if nx_occ > ny_occ else 1
    z = np.arange(voxels.shape[2])
    return np.where((np.abs(z - zmax) % 2) == 0, d0, 1 - d0).astype(np.int8)


def brick_labels(owner: np.ndarray, n: int, labels: np.ndarray) -> np.ndarray:
    """``(n,) uint64``: the colours each brick's cells all allow (the AND of their masks,
    :mod:`legocp.colour.masks`; a label grid is turned into masks first).

    >>> own = np.array([[[0], [0]], [[1], [-1]]], dtype=np.int32)
    >>> m = brick_labels(own, 2, np.array([[[-1], [3]], [[-1], [5]]]))  # bits of 3 and 5
    >>> hex(int(m[0])), bool(m[1] == np.uint64(2**64 - 1))  # brick 1: no colour, all
    ('0x1', True)
    """
    from ..colour.masks import ALL, as_masks

    labels = np.asarray(labels)
    if labels.shape != owner.shape:
        raise ValueError(f"labels have shape {labels.shape}, the voxels {owner.shape}")
    masks = as_masks(labels)
    out = np.full(n, ALL, dtype=np.uint64)
    filled = owner >= 0
    np.bitwise_and.at(out, owner[filled], masks[filled])
    return out


#: A call of the compiled loop returns after SLICE_SECONDS (the C code reads the clock every
#: 256 units of work) or SLICE_UNITS units (a brick queued or served), whichever is first.
SLICE_SECONDS = 0.05
SLICE_UNITS = 1 << 62
#: Seconds between two progress messages.
PROGRESS_SECONDS = 1.0


def merge_bricks(owner: np.ndarray, bricks: np.ndarray, border: np.ndarray,
                 pref: np.ndarray, schedule: str = "full", mode: int = MODE_OP,
                 seed: int = 0, active: np.ndarray | None = None,
                 labels: np.ndarray | None = None,
                 progress: Callable[[str], None] | None = None) -> np.ndarray:
    """Run Algorithm 1 on a layout and return the merged brick rows.

    Parameters
    ----------
    owner : (X, Y, Z) int32
        Owner grid of ``bricks`` (row index per cell, -1 empty); not modified.
    bricks : (n, 5) int
        Rows (x, y, z, sx, sy).
    border : (n,) bool
        True for bricks with a voxel on the model's surface (the paper's I(n)).
    pref : (Z,) int8
        Preferred direction per layer, from :func:`preferred_directions`.
    schedule : {"full", "listing"}
        Partner shapes, see :data:`SCHEDULES`.
    mode : int
        :data:`MODE_OP` (Equation 1 priorities) or :data:`MODE_RANDOM`.
    seed : int
        Seeds the perturbations and random choices; same seed, same result.
    active : (n,) bool, optional
        Bricks that enter the queues (default all). Inactive bricks can still be absorbed.
    labels : (X, Y, Z) int or uint64, optional
        Colour class per cell, -1 for "any colour", or allowed-colour masks; bricks with
        no colour in common never merge. None (default): no constraint.
    progress : callable(str), optional
        Called every :data:`PROGRESS_SECONDS` at most, e.g. ``"stage 3/11, 41% merged"``.

    Returns
    -------
    (m, 5) int32 rows, m <= n.

    Raises
    ------
    KeyboardInterrupt
        (or whatever a signal handler raises) within about 50 ms of the signal.
    """
    if schedule not in SCHEDULES:
        raise ValueError(f"unknown schedule {schedule!r}; choose from {sorted(SCHEDULES)}")
    b = np.asarray(bricks, dtype=np.int32).reshape(-1, 5)
    n = len(b)
    own = np.array(owner, dtype=np.int32, order="C")  # a copy: the kernel writes it
    if own.ndim != 3:
        raise ValueError(f"owner must be 3-D, got shape {own.shape}")
    bx, by, bz = (np.ascontiguousarray(b[:, k]) for k in range(3))
    bsx, bsy = np.ascontiguousarray(b[:, 3]), np.ascontiguousarray(b[:, 4])
    alive = np.ones(n, dtype=np.bool_)
    border = np.array(border, dtype=np.bool_).reshape(n)
    active = (np.ones(n, dtype=np.bool_) if active is None
              else np.ascontiguousarray(active, dtype=np.bool_).reshape(n))
    blab = None if labels is None else brick_labels(own, n, labels)
    partners = np.array(SCHEDULES[schedule], dtype=np.int32)
    pref = np.ascontiguousarray(pref, dtype=np.int8)
    if pref.shape != (own.shape[2],):
        raise ValueError(f"pref must have one entry per layer ({own.shape[2]})")
    state = np.zeros(8, dtype=np.int64)
    args = (own, own.shape, bx, by, bz, bsx, bsy, alive, border, active,
            np.zeros(n, dtype=np.bool_), pref, partners, np.ascontiguousarray(LEGAL, np.bool_),
            blab, state, np.empty(2 * n + 1, np.float64), np.empty(2 * n + 1, np.int32),
            np.zeros(625, np.uint32), int(mode), int(seed) & 0x7FFFFFFF)
    t_report = time.perf_counter()
    # Between two slices Python code runs: signal handlers (KeyboardInterrupt) and progress.
    while not _kernels.merge_step(*args, int(SLICE_UNITS), float(SLICE_SECONDS)):
        now = time.perf_counter()
        if progress is not None and now - t_report >= PROGRESS_SECONDS:
            t_report = now
            # a shape's work: n bricks to queue, then one pop per push
            pct = 100 * int(state[2] + state[5]) // max(n + int(state[6]), 1)
            progress(f"stage {int(state[0]) + 1}/{len(partners)}, {pct}% merged")
    keep = np.flatnonzero(alive)
    return np.column_stack([bx[keep], by[keep], bz[keep], bsx[keep], bsy[keep]]).astype(np.int32)
