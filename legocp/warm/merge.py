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

The loop runs once per brick and shape, so it is compiled with numba: a binary heap with
lazy deletion over flat brick arrays and the owner grid, O(n log n) per shape.
"""

from __future__ import annotations

import numpy as np
from numba import njit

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


def merge_bricks(owner: np.ndarray, bricks: np.ndarray, border: np.ndarray,
                 pref: np.ndarray, schedule: str = "full", mode: int = MODE_OP,
                 seed: int = 0, active: np.ndarray | None = None) -> np.ndarray:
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

    Returns
    -------
    (m, 5) int32 rows, m <= n.
    """
    if schedule not in SCHEDULES:
        raise ValueError(f"unknown schedule {schedule!r}; choose from {sorted(SCHEDULES)}")
    n = len(bricks)
    b = np.asarray(bricks, dtype=np.int32).reshape(-1, 5)
    if active is None:
        active = np.ones(n, dtype=np.bool_)
    partners = np.array(SCHEDULES[schedule], dtype=np.int32)
    own = np.ascontiguousarray(owner, dtype=np.int32).copy()
    bx, by, bz = b[:, 0].copy(), b[:, 1].copy(), b[:, 2].copy()
    bsx, bsy = b[:, 3].copy(), b[:, 4].copy()
    alive = np.ones(n, dtype=np.bool_)
    _merge_kernel(own, bx, by, bz, bsx, bsy, alive, np.asarray(border, np.bool_).copy(),
                  np.asarray(active, np.bool_).copy(), np.asarray(pref, np.int8), partners,
                  np.ascontiguousarray(LEGAL), int(mode), int(seed) & 0x7FFFFFFF)
    keep = np.flatnonzero(alive)
    return np.column_stack([bx[keep], by[keep], bz[keep], bsx[keep], bsy[keep]]).astype(np.int32)


# ---------------------------------------------------------------------------------------
# compiled kernel


@njit(cache=True)
def _heap_push(keys, vals, size, key, val):
    i = size
    keys[i] = key
    vals[i] = val
    while i > 0:
        p = (i - 1) >> 1
        if keys[p] <= keys[i]:
            break
        keys[p], keys[i] = keys[i], keys[p]
        vals[p], vals[i] = vals[i], vals[p]
        i = p
    return size + 1


@njit(cache=True)
def _heap_pop(keys, vals, size):
    val = vals[0]
    size -= 1
    keys[0] = keys[size]
    vals[0] = vals[size]
    i = 0
    while True:
        left = 2 * i + 1
        if left >= size:
            break
        c = left
        if left + 1 < size and keys[left + 1] < keys[left]:
            c = left + 1
        if keys[i] <= keys[c]:
            break
        keys[c], keys[i] = keys[i], keys[c]
        vals[c], vals[i] = vals[i], vals[c]
        i = c
    return val, size


@njit(cache=True)
def _add_distinct(buf, count, v):
    for k in range(count):
        if buf[k] == v:
            return count
    buf[count] = v
    return count + 1


@njit(cache=True)
def _attach_degree(own, i, bx, by, bz, bsx, bsy, buf):
    z = bz[i]
    count = 0
    for dz in (-1, 1):
        zz = z + dz
        if zz < 0 or zz >= own.shape[2]:
            continue
        for x in range(bx[i], bx[i] + bsx[i]):
            for y in range(by[i], by[i] + bsy[i]):
                o = own[x, y, zz]
                if o >= 0:
                    count = _add_distinct(buf, count, o)
    return count


@njit(cache=True)
def _layer_neighbours(own, i, bx, by, bz, bsx, bsy, buf):
    """Distinct bricks sharing an edge with brick i in its layer, written to buf."""
    z = bz[i]
    x0, y0, x1, y1 = bx[i], by[i], bx[i] + bsx[i], by[i] + bsy[i]
    count = 0
    for y in range(y0, y1):
        if x0 - 1 >= 0 and own[x0 - 1, y, z] >= 0:
            count = _add_distinct(buf, count, own[x0 - 1, y, z])
        if x1 < own.shape[0] and own[x1, y, z] >= 0:
            count = _add_distinct(buf, count, own[x1, y, z])
    for x in range(x0, x1):
        if y0 - 1 >= 0 and own[x, y0 - 1, z] >= 0:
            count = _add_distinct(buf, count, own[x, y0 - 1, z])
        if y1 < own.shape[1] and own[x, y1, z] >= 0:
            count = _add_distinct(buf, count, own[x, y1, z])
    return count


@njit(cache=True)
def _anchoring(own, i, bx, by, bz, bsx, bsy, border, buf):
    """Equation 1 with the paper's sign convention: larger for better anchored bricks."""
    inner = 0 if border[i] else 1
    deg_at = _attach_degree(own, i, bx, by, bz, bsx, bsy, buf)
    deg_adj = _layer_neighbours(own, i, bx, by, bz, bsx, bsy, buf)
    return inner * W_INNER + deg_at * W_ATTACH + deg_adj * W_ADJ


@njit(cache=True)
def _union(i, j, bx, by, bsx, bsy):
    """Footprint (x, y, sx, sy) of bricks i and j when they share a whole side, else sx=0."""
    if by[i] == by[j] and bsy[i] == bsy[j]:
        if bx[j] == bx[i] + bsx[i] or bx[i] == bx[j] + bsx[j]:
            return min(bx[i], bx[j]), by[i], bsx[i] + bsx[j], bsy[i]
    if bx[i] == bx[j] and bsx[i] == bsx[j]:
        if by[j] == by[i] + bsy[i] or by[i] == by[j] + bsy[j]:
            return bx[i], min(by[i], by[j]), bsx[i], bsy[i] + bsy[j]
    return 0, 0, 0, 0


@njit(cache=True)
def _key(own, i, bx, by, bz, bsx, bsy, border, buf, mode):
    # The queue serves the smallest key first: the least anchored brick merges earliest,
    # because it is the hardest to connect (paper, section 3). The perturbation in [0, 1)
    # only breaks ties, since anchoring values are integers.
    if mode == MODE_RANDOM:
        return np.random.random()
    return _anchoring(own, i, bx, by, bz, bsx, bsy, border, buf) + np.random.random()


@njit(cache=True)
def _merge_kernel(own, bx, by, bz, bsx, bsy, alive, border, active, pref, partners,
                  legal, mode, seed):
    np.random.seed(seed)
    n = len(bx)
    cap = 2 * n + 1
    keys = np.empty(cap, dtype=np.float64)
    vals = np.empty(cap, dtype=np.int64)
    buf = np.empty(64, dtype=np.int64)
    nbrs = np.empty(64, dtype=np.int64)
    cand = np.empty(64, dtype=np.int64)
    score = np.empty(64, dtype=np.float64)
    queued = np.zeros(n, dtype=np.bool_)  # in this shape's queue and not yet served
    for s in range(partners.shape[0]):
        pa, pb = partners[s, 0], partners[s, 1]
        size = 0
        for i in range(n):
            queued[i] = alive[i] and active[i]
            if queued[i]:
                size = _heap_push(keys, vals, size,
                                  _key(own, i, bx, by, bz, bsx, bsy, border, buf, mode), i)
        while size > 0:
            v, size = _heap_pop(keys, vals, size)
            if not alive[v]:
                continue
            queued[v] = False
            nn = _layer_neighbours(own, v, bx, by, bz, bsx, bsy, nbrs)
            # filter 1: feasibility
            nc = 0
            for k in range(nn):
                j = nbrs[k]
                if not ((bsx[j] == pa and bsy[j] == pb) or (bsx[j] == pb and bsy[j] == pa)):
                    continue
                if not queued[j]:  # served already this shape (or never queued)
                    continue
                ux, uy, usx, usy = _union(v, j, bx, by, bsx, bsy)
                if usx == 0 or usx > 8 or usy > 8 or not legal[usx, usy]:
                    continue
                cand[nc] = j
                nc += 1
            if nc == 0:
                continue
            # filter 2: priority. OP prefers the best anchored neighbour, so that a weak
            # brick is tied to the body; random mode draws random priorities.
            best = -np.inf
            for k in range(nc):
                if mode == MODE_RANDOM:
                    score[k] = np.random.random()
                else:
                    score[k] = _anchoring(own, cand[k], bx, by, bz, bsx, bsy, border, buf)
                if score[k] > best:
                    best = score[k]
            m = 0
            for k in range(nc):
                if score[k] == best:
                    cand[m] = cand[k]
                    m += 1
            nc = m
            # filter 3: the layer's preferred direction for the merged brick's long side
            if nc > 1:
                d = pref[bz[v]]
                m = 0
                for k in range(nc):
                    ux, uy, usx, usy = _union(v, cand[k], bx, by, bsx, bsy)
                    if usx == usy or (d == 0 and usx > usy) or (d == 1 and usy > usx):
                        score[m] = cand[k]
                        m += 1
                if m > 0:
                    for k in range(m):
                        cand[k] = np.int64(score[k])
                    nc = m
            # filter 4: random
            j = cand[0] if nc == 1 else cand[np.random.randint(nc)]
            ux, uy, usx, usy = _union(v, j, bx, by, bsx, bsy)
            z = bz[j]
            for x in range(bx[j], bx[j] + bsx[j]):
                for y in range(by[j], by[j] + bsy[j]):
                    own[x, y, z] = v
            alive[j] = False
            border[v] = border[v] or border[j]
            bx[v], by[v], bsx[v], bsy[v] = ux, uy, usx, usy
            queued[v] = True
            size = _heap_push(keys, vals, size,
                              _key(own, v, bx, by, bz, bsx, bsy, border, buf, mode), v)
