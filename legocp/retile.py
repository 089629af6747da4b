"""Greedy re-tiling windows: a fast neighbourhood that runs before the exact windows.

A window frees the bricks that intersect a small box and re-tiles their cells layer by
layer with the largest bricks first (long side along the layer's preferred direction,
scan direction drawn at random). The answer is kept only if the whole layout becomes
lexicographically better in (components, bricks); components are recounted over the
whole layout with a union-find, so a kept window never disconnects anything.

Each window costs microseconds (compiled with numba), against tens of milliseconds for a
CP-SAT window, so thousands run in the time one exact window takes: they harvest the easy
savings (two 1x3 and two 1x1 become one 2x4) and leave the exact windows the hard ones.

Examples
--------
>>> import numpy as np
>>> from legocp.warm import op_warm_start
>>> from legocp.layout import validate_layout
>>> from legocp.graphs import components
>>> from legocp.layout import Layout
>>> vox = np.ones((8, 8, 4), dtype=bool)
>>> warm = op_warm_start(vox, seed=0)
>>> rows, stats = greedy_windows(vox, warm.bricks, n_windows=500, seed=0)
>>> lay = Layout.from_bricks(vox.shape, rows); validate_layout(vox, lay)
>>> components(lay)[0] == 1 and lay.n_bricks < warm.n_bricks
True
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .bricks import FOOTPRINTS
from .graphs import _count_components, _find
from .layout import owner_grid
from .warm.merge import preferred_directions

__all__ = ["greedy_windows"]


def _footprint_orders() -> np.ndarray:
    """``(2, 20, 2)``: footprints by decreasing area, long side along x first (row 0) or
    along y first (row 1)."""
    out = np.zeros((2, len(FOOTPRINTS), 2), dtype=np.int32)
    for d in (0, 1):
        key = sorted(FOOTPRINTS, key=lambda f: (-f[0] * f[1],
                                                 (f[0] < f[1]) if d == 0 else (f[1] < f[0])))
        out[d] = np.array(key, dtype=np.int32)
    return out


def greedy_windows(voxels: np.ndarray, rows: np.ndarray, *, n_windows: int = 1000,
                   side: int = 4, height: int = 2, seed: int = 0,
                   time_limit: float = 1e9) -> tuple[np.ndarray, dict]:
    """Run ``n_windows`` greedy windows (or until ``time_limit`` seconds); returns the new
    brick rows and ``{"windows": n, "accepted": a, "components": c}``."""
    import time

    rows = np.asarray(rows, dtype=np.int32)
    n = len(rows)
    batch = 200
    cap = n + batch * 64 + 1024  # ids for the bricks that a batch of windows may add
    bx = np.zeros(cap, np.int32)
    by = np.zeros(cap, np.int32)
    bz = np.zeros(cap, np.int32)
    bsx = np.zeros(cap, np.int32)
    bsy = np.zeros(cap, np.int32)
    alive = np.zeros(cap, np.bool_)
    bx[:n], by[:n], bz[:n], bsx[:n], bsy[:n] = rows.T
    alive[:n] = True
    own = owner_grid(voxels.shape, rows)
    pref = preferred_directions(voxels)
    orders = _footprint_orders()
    stats = np.zeros(3, dtype=np.int64)
    t0 = time.perf_counter()
    done = 0
    while done < n_windows and time.perf_counter() - t0 < time_limit:
        k = min(batch, n_windows - done)
        n = _kernel(own, bx, by, bz, bsx, bsy, alive, n, pref, orders, k, side, height,
                    (seed * 1000003 + done) & 0x7FFFFFFF, stats)
        # compact so that the id space never runs out
        keep = np.flatnonzero(alive[:n])
        m = len(keep)
        for arr in (bx, by, bz, bsx, bsy):
            arr[:m] = arr[keep]
        alive[:] = False
        alive[:m] = True
        remap = np.full(n + 1, -1, np.int32)
        remap[keep] = np.arange(m, dtype=np.int32)
        own = remap[own]  # -1 stays -1 (index n, the last entry)
        n = m
        done += k
    out = np.column_stack([bx[:n], by[:n], bz[:n], bsx[:n], bsy[:n]]).astype(np.int32)
    return out, {"windows": int(stats[0]), "accepted": int(stats[1]),
                 "components": int(stats[2])}


@njit(cache=True)
def _relabel(parent, alive, n, lab):
    for i in range(n):
        if alive[i]:
            lab[i] = _find(parent, i)


@njit(cache=True)
def _attached(own, i, bx, by, bz, bsx, bsy, out, count, stamp, tag):
    """Append to ``out`` the bricks stacked on or under brick i not yet stamped ``tag``."""
    for dz in (-1, 1):
        z = bz[i] + dz
        if z < 0 or z >= own.shape[2]:
            continue
        for x in range(bx[i], bx[i] + bsx[i]):
            for y in range(by[i], by[i] + bsy[i]):
                o = own[x, y, z]
                if o >= 0 and stamp[o] != tag:
                    stamp[o] = tag
                    out[count] = o
                    count += 1
    return count


@njit(cache=True)
def _locally_connected(own, bx, by, bz, bsx, bsy, start, n, targets, nt, box, stamp, tag,
                       queue):
    """True when every target brick is reached from brick ``start`` by attachments between
    bricks whose first cell lies in ``box`` (x0, y0, z0, x1, y1, z1)."""
    stamp[start] = tag
    queue[0] = start
    head, tail = 0, 1
    while head < tail:
        i = queue[head]
        head += 1
        if not (box[0] <= bx[i] < box[3] and box[1] <= by[i] < box[4]
                and box[2] <= bz[i] < box[5]):
            continue  # reached, but not explored: it lies outside the local box
        tail = _attached(own, i, bx, by, bz, bsx, bsy, queue, tail, stamp, tag)
    for k in range(nt):
        if stamp[targets[k]] != tag:
            return False
    return True


@njit(cache=True)
def _kernel(own, bx, by, bz, bsx, bsy, alive, n, pref, orders, n_windows, side, height,
            seed, stats):
    np.random.seed(seed)
    cap = len(bx)
    X, Y, Z = own.shape
    parent = np.empty(cap, dtype=np.int64)
    stamp = np.zeros(cap, dtype=np.int64)
    seen = np.zeros(cap, dtype=np.int64)
    freed = np.empty(cap, dtype=np.int64)
    targets = np.empty(cap, dtype=np.int64)
    queue = np.empty(cap, dtype=np.int64)
    box = np.empty(6, dtype=np.int64)
    lab = np.zeros(cap, dtype=np.int64)
    seen_tag = 0
    comps = _count_components(own, alive, n, parent)
    _relabel(parent, alive, n, lab)
    for w in range(n_windows):
        if n + 1024 >= cap:  # out of fresh ids: the caller compacts and calls again
            break
        # a random live brick, uniformly: small bricks are where bricks can be saved
        b = np.random.randint(n)
        while not alive[b]:
            b = np.random.randint(n)
        cx = bx[b] + np.random.randint(bsx[b])
        cy = by[b] + np.random.randint(bsy[b])
        cz = bz[b]
        x0 = max(0, cx - side // 2)
        y0 = max(0, cy - side // 2)
        z0 = max(0, cz - height // 2)
        x1 = min(X, x0 + side)
        y1 = min(Y, y0 + side)
        z1 = min(Z, z0 + height)
        nf = 0
        tag = w + 1
        for x in range(x0, x1):
            for y in range(y0, y1):
                for z in range(z0, z1):
                    o = own[x, y, z]
                    if o >= 0 and stamp[o] != tag:
                        stamp[o] = tag
                        freed[nf] = o
                        nf += 1
        if nf < 2:
            continue
        stats[0] += 1
        # the fixed bricks attached to the freed ones: the new bricks must hold them together
        seen_tag += 1
        for k in range(nf):
            seen[freed[k]] = seen_tag
        nt = 0
        for k in range(nf):
            nt = _attached(own, freed[k], bx, by, bz, bsx, bsy, targets, nt, seen, seen_tag)
        # free the cells; remember the bounding box of what was freed
        lx, ly, lz, hx, hy, hz = X, Y, Z, 0, 0, 0
        for k in range(nf):
            o = freed[k]
            alive[o] = False
            for x in range(bx[o], bx[o] + bsx[o]):
                for y in range(by[o], by[o] + bsy[o]):
                    own[x, y, bz[o]] = -2
            lx = min(lx, bx[o])
            ly = min(ly, by[o])
            lz = min(lz, bz[o])
            hx = max(hx, bx[o] + bsx[o])
            hy = max(hy, by[o] + bsy[o])
            hz = max(hz, bz[o] + 1)
        # re-tile, largest bricks first, in a random scan direction
        flipx = np.random.random() < 0.5
        flipy = np.random.random() < 0.5
        start = n
        for z in range(lz, hz):
            order = orders[pref[z]]
            for f in range(order.shape[0]):
                sx = order[f, 0]
                sy = order[f, 1]
                for ix in range(hx - lx - sx + 1):
                    x = hx - sx - ix if flipx else lx + ix
                    for iy in range(hy - ly - sy + 1):
                        y = hy - sy - iy if flipy else ly + iy
                        if own[x, y, z] != -2:
                            continue
                        fits = True
                        for u in range(x, x + sx):
                            for v in range(y, y + sy):
                                if own[u, v, z] != -2:
                                    fits = False
                                    break
                            if not fits:
                                break
                        if fits:
                            for u in range(x, x + sx):
                                for v in range(y, y + sy):
                                    own[u, v, z] = n
                            bx[n], by[n], bz[n], bsx[n], bsy[n] = x, y, z, sx, sy
                            alive[n] = True
                            n += 1
        placed = n - start
        accept = False
        new_comps = comps
        # Does the window touch more than one component? Only then can it join some.
        multi = False
        for k in range(nf):
            if lab[freed[k]] != lab[freed[0]]:
                multi = True
        for k in range(nt):
            if lab[targets[k]] != lab[freed[0]]:
                multi = True
        if not multi and placed < nf:
            # Sufficient for keeping the components: the new bricks and every fixed brick
            # that was attached to a freed one meet within a margin around the window (any
            # path that crossed the freed bricks can then be rerouted). Else count exactly.
            for k in range(placed):
                targets[nt + k] = start + k
            box[0], box[1], box[2] = lx - 8, ly - 8, lz - 2
            box[3], box[4], box[5] = hx + 8, hy + 8, hz + 2
            seen_tag += 1
            if _locally_connected(own, bx, by, bz, bsx, bsy, start, n, targets, nt + placed,
                                  box, seen, seen_tag, queue):
                accept = True
                for k in range(placed):
                    lab[start + k] = lab[freed[0]]
            else:
                new_comps = _count_components(own, alive, n, parent)
                accept = new_comps <= comps
                if accept:
                    _relabel(parent, alive, n, lab)
        elif multi:
            new_comps = _count_components(own, alive, n, parent)
            accept = (new_comps < comps) or (new_comps == comps and placed < nf)
            if accept:
                _relabel(parent, alive, n, lab)
        if accept:
            comps = new_comps
            stats[1] += 1
        else:  # put the old bricks back
            for i in range(start, n):
                alive[i] = False
            n = start
            for k in range(nf):
                o = freed[k]
                alive[o] = True
                for x in range(bx[o], bx[o] + bsx[o]):
                    for y in range(by[o], by[o] + bsy[o]):
                        own[x, y, bz[o]] = o
    stats[2] = comps
    return n
