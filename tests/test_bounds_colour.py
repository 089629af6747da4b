"""Colour-aware brick bounds (legocp.bounds with ``colour``): only the placements whose
cells' allowed-colour masks share a colour, checked against exhaustive enumeration of the
colour-legal covers of tiny shapes, against the uncoloured bounds, and through the
certified default of ``solve`` on random shapes."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from legocp.bounds import (_colour_legal, _full_origins, brick_lower_bound, cover_lp,
                           layer_lp_bound)
from legocp.bricks import FOOTPRINTS
from legocp.budget import WorkBudget
from legocp.colour.masks import ALL, label_masks
from legocp.graphs import components
from legocp.layout import Layout, validate_layout
from legocp.regions import island_labels


def _random_masks(rng, shape, bits: int = 3) -> np.ndarray:
    """Allowed-colour masks as a tolerance gives them: most voxels one colour, some two
    or three (a tolerance), some every colour (hidden)."""
    one = np.left_shift(np.uint64(1), rng.integers(0, bits, shape).astype(np.uint64))
    two = one | np.left_shift(np.uint64(1), rng.integers(0, bits, shape).astype(np.uint64))
    pick = rng.random(shape)
    return np.where(pick < 0.55, one, np.where(pick < 0.85, two, ALL)).astype(np.uint64)


def _placements(vox, masks):
    """Every colour-legal placement of ``vox`` as a frozenset of flat cells, by brute
    force (independent of the summed-area tables of legocp.bounds)."""
    X, Y, Z = vox.shape
    out = []
    for z in range(Z):
        for x in range(X):
            for y in range(Y):
                for sx, sy in FOOTPRINTS:
                    if x + sx > X or y + sy > Y or not vox[x:x + sx, y:y + sy, z].all():
                        continue
                    m = np.bitwise_and.reduce(masks[x:x + sx, y:y + sy, z].ravel())
                    if int(m) == 0:
                        continue
                    out.append(((x, y, z, sx, sy), frozenset(
                        np.ravel_multi_index((x + i, y + j, z), vox.shape)
                        for i in range(sx) for j in range(sy))))
    return out


def _coloured_covers(vox, masks):
    """Every exact cover of ``vox`` by colour-legal placements (rows), exhaustively."""
    pls = _placements(vox, masks)
    by_cell: dict[int, list[int]] = {}
    for p, (_, cs) in enumerate(pls):
        for c in cs:
            by_cell.setdefault(int(c), []).append(p)
    todo = sorted(np.flatnonzero(vox.ravel()).tolist())

    def rec(covered, chosen):
        free = next((c for c in todo if c not in covered), None)
        if free is None:
            yield list(chosen)
            return
        for p in by_cell.get(free, []):
            if not (pls[p][1] & covered):
                chosen.append(p)
                yield from rec(covered | pls[p][1], chosen)
                chosen.pop()

    for chosen in rec(frozenset(), []):
        yield np.array([pls[p][0] for p in chosen], dtype=np.int64).reshape(-1, 5)


def _min_coloured_cover(vox, masks) -> int | None:
    """The fewest bricks of a colour-legal cover (connectivity ignored), memoised."""
    pls = _placements(vox, masks)
    todo = sorted(np.flatnonzero(vox.ravel()).tolist())
    pos = {c: i for i, c in enumerate(todo)}
    by_cell: dict[int, list[int]] = {}
    for _, cs in pls:
        bitset = sum(1 << pos[int(c)] for c in cs)
        for c in cs:
            by_cell.setdefault(pos[int(c)], []).append(bitset)
    full = (1 << len(todo)) - 1

    @lru_cache(maxsize=None)
    def best(covered: int):
        if covered == full:
            return 0
        free = next(i for i in range(len(todo)) if not covered >> i & 1)
        got = [best(covered | m) for m in by_cell.get(free, []) if not covered & m]
        got = [g for g in got if g is not None]
        return 1 + min(got) if got else None

    return best(0)


def _tiny(seed, max_voxels=13):
    rng = np.random.default_rng(seed)
    shape = (int(rng.integers(1, 5)), int(rng.integers(1, 5)), int(rng.integers(1, 4)))
    vox = rng.random(shape) < rng.uniform(0.5, 0.95)
    thin = np.random.default_rng(seed + 1)
    while vox.sum() > max_voxels:  # the enumeration is exponential in it
        vox &= thin.random(shape) < 0.6
    if vox.sum() == 0:
        vox[0, 0, 0] = True
    return vox, _random_masks(rng, shape, bits=int(rng.integers(1, 4)))


def test_colour_legal_origins_are_the_brute_force_placements():
    rng = np.random.default_rng(3)
    vox = rng.random((6, 5, 2)) < 0.8
    masks = _random_masks(rng, vox.shape)
    got = sorted((int(x), int(y), int(z), sx, sy) for sx, sy, full in _full_origins(vox, masks)
                 for x, y, z in np.argwhere(full))
    assert got == sorted(p for p, _ in _placements(vox, masks))
    # one footprint by itself: a window's AND
    legal = _colour_legal(masks, 2, 3)
    for x, y, z in np.ndindex(legal.shape):
        want = int(np.bitwise_and.reduce(masks[x:x + 2, y:y + 3, z].ravel())) != 0
        assert bool(legal[x, y, z]) == want


@pytest.mark.parametrize("labels, want", [
    ([[0, 1]], 2),                                  # a 1x2 of two colours: two bricks
    ([[0, 0, 0, 0, 1, 1, 1, 1]] * 2, 2),            # a 2x8 in two 2x4 halves
    ([[0, -1, 1]], 2),                              # a hidden voxel joins either side
    ([[-1, -1, -1, -1]] * 2, 1),                    # hidden: any colour, one 2x4
])
def test_exact_labels_on_small_layers(labels, want):
    lab = np.asarray(labels, dtype=np.int32).T[:, :, None]
    vox = np.ones(lab.shape, dtype=bool)
    assert _min_coloured_cover(vox, label_masks(lab)[0]) == want
    for colour in (lab, label_masks(lab)[0]):  # labels or masks alike
        assert brick_lower_bound(vox, fast=True, colour=colour)["bound"] == want
        assert layer_lp_bound(vox, colour=colour)["bound"] == want
        assert cover_lp(vox, colour=colour)[0] == want


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_colour_bounds_are_sound_against_exhaustive_coloured_covers(seed):
    """On tiny random shapes with random allowed colours: the coloured fast and LP bounds
    are at most the fewest bricks of any colour-legal cover, the attached LP at most the
    fewest of any colour-legal layout with one component per island, the coloured LP at
    least the uncoloured one, and its integral regions' tilings are colour-legal."""
    vox, masks = _tiny(seed)
    fast = brick_lower_bound(vox, fast=True, colour=masks)
    assert fast["colour"] is True
    loose = layer_lp_bound(vox, WorkBudget(10.0), colour=masks, attached=False)
    tight = layer_lp_bound(vox, WorkBudget(10.0), colour=masks)
    plain = layer_lp_bound(vox, WorkBudget(10.0))
    assert plain["bound"] <= tight["bound"]
    assert layer_lp_bound(vox, WorkBudget(10.0), attached=False)["bound"] <= loose["bound"]
    truth = _min_coloured_cover(vox, masks)
    assert truth is not None  # a 1x1 is always colour-legal
    assert fast["bound"] <= truth and loose["bound"] <= truth
    islands = island_labels(vox)[0]
    connected = [len(r) for r in _coloured_covers(vox, masks)
                 if components(Layout.from_bricks(vox.shape, r))[0] == islands]
    if connected:
        assert tight["bound"] <= min(connected)
    for rows in tight["tilings"].values():
        cells = np.zeros(vox.shape, dtype=bool)
        for x, y, z, sx, sy in rows.tolist():
            cells[x:x + sx, y:y + sy, z] = True
            assert int(np.bitwise_and.reduce(masks[x:x + sx, y:y + sy, z].ravel())) != 0
        validate_layout(cells, Layout.from_bricks(vox.shape, rows))


@pytest.mark.parametrize("seed, certify, workers", [
    (0, 20.0, None),  # a loose target: the run stops as soon as it is reached
    (0, 20.0, 1),  # one thread: the LP bound in turn, not beside the search
    pytest.param(1, 20.0, None, marks=pytest.mark.slow),  # colour splits it: no early stop
    pytest.param(2, True, None, marks=pytest.mark.slow)])  # the default rule's whole budget
def test_certified_default_in_colour_reports_a_colour_bound_below_its_layout(seed, certify,
                                                                             workers):
    """The certified default of a coloured solve: a valid, colour-legal layout, and a
    certified bound of a colour kind that is at most its bricks (and, on shapes small
    enough to enumerate, at most the fewest bricks of any colour-legal cover)."""
    from legocp.colour.masks import brick_masks
    from legocp.solve import solve

    rng = np.random.default_rng(seed)
    vox = np.ones((int(rng.integers(3, 7)), int(rng.integers(3, 7)), 2), dtype=bool)
    vox &= rng.random(vox.shape) < 0.9
    vox[:, :, 0] = True  # one island
    masks = _random_masks(rng, vox.shape)
    r = solve(vox, warm="op", windows="exact", labels=masks, physics=None, seed=0,
              certify=certify, workers=workers)
    validate_layout(vox, r.layout)
    assert (brick_masks(r.layout, masks) != 0).all()
    stats = r.solver_info["window_stats"]
    assert stats["threads"] == (1 if workers == 1 else 2)
    b = r.metrics["bounds"]
    assert b["kind"].endswith("-colour")
    assert b["bricks"] <= r.layout.n_bricks
    if stats["certified_bricks_bound"] is not None:
        assert stats["certified_bound_kind"].endswith("-colour")
        assert stats["certified_bricks_bound"] <= r.layout.n_bricks
    if vox.sum() <= 14:
        assert b["bricks"] <= _min_coloured_cover(vox, masks)


def test_bob_like_texture_noise_raises_the_bound():
    """Noisy colour (every voxel one of two colours at random) leaves few large bricks:
    the coloured bound is far above the uncoloured one."""
    rng = np.random.default_rng(0)
    vox = np.ones((8, 8, 2), dtype=bool)
    lab = rng.integers(0, 2, vox.shape).astype(np.int32)
    plain = layer_lp_bound(vox)["bound"]
    coloured = layer_lp_bound(vox, colour=lab)["bound"]
    assert plain == 8 and coloured > 2 * plain
