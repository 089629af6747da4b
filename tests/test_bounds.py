"""Tests of legocp.bounds: brick lower bounds against exhaustive minimum tilings, known
rectangles, and component lower bounds."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from legocp.bounds import (brick_lower_bound, component_lower_bound, dual_bounds,
                           fractional_bound, min_tiling)
from legocp.bricks import FOOTPRINTS
from legocp.graphs import components
from legocp.prove import prove


def min_bricks_exhaustive(layer: np.ndarray) -> int:
    """The fewest bricks tiling a 2-D mask, by memoised search over covered-cell sets."""
    cells = sorted(map(tuple, np.argwhere(layer).tolist()))
    pos = {c: i for i, c in enumerate(cells)}
    full = (1 << len(cells)) - 1
    rects = {}
    for x, y in cells:  # placements by their smallest cell
        rects[(x, y)] = []
        for sx, sy in FOOTPRINTS:
            cs = [(x + i, y + j) for i in range(sx) for j in range(sy)]
            if all(c in pos for c in cs):
                rects[(x, y)].append(sum(1 << pos[c] for c in cs))

    @lru_cache(maxsize=None)
    def best(covered: int) -> int:
        if covered == full:
            return 0
        free = next(i for i in range(len(cells)) if not covered >> i & 1)
        return 1 + min(best(covered | m) for m in rects[cells[free]] if not covered & m)

    return best(0)


@pytest.mark.parametrize("sx, sy, expected", [
    (8, 8, 4), (2, 8, 1), (8, 2, 1), (3, 8, 2), (4, 4, 2), (3, 3, 2), (1, 5, 2), (2, 5, 2),
    (4, 8, 2), (6, 6, 3), (1, 1, 1), (16, 2, 2),
])
def test_rectangles(sx, sy, expected):
    vox = np.ones((sx, sy, 1), dtype=bool)
    assert brick_lower_bound(vox)["bound"] == expected
    assert brick_lower_bound(vox)["optimal_layers"] == 1
    assert brick_lower_bound(vox, fast=True)["bound"] <= expected


def test_layers_add_up():
    vox = np.zeros((8, 8, 3), dtype=bool)
    vox[:, :, 0] = True          # 4 bricks
    vox[:2, :8, 1] = True        # 1 brick
    vox[0, 0, 2] = vox[5, 5, 2] = True  # two separate cells: 2 bricks
    out = brick_lower_bound(vox)
    assert out["bound"] == 7 and out["layers"] == 3 and out["optimal_layers"] == 3
    assert out["regions"] == 4
    assert set(out) >= {"bound", "optimal_layers", "layers", "seconds"}


def test_time_limit_gives_a_valid_bound():
    rng = np.random.default_rng(3)
    vox = rng.random((20, 20, 1)) < 0.85
    exact = brick_lower_bound(vox, region_time_limit=20)
    rushed = brick_lower_bound(vox, time_limit=1e-9)
    assert rushed["bound"] <= exact["bound"]
    assert rushed["bound"] == rushed["fast_bound"]


@settings(max_examples=80, deadline=None)
@given(st.integers(1, 5), st.integers(1, 5), st.integers(0, 2**32 - 1),
       st.sampled_from([0.5, 0.75, 0.95]))
def test_bounds_never_exceed_the_optimum(sx, sy, seed, density):
    layer = np.random.default_rng(seed).random((sx, sy)) < density
    if not layer.any():
        layer[0, 0] = True
    truth = min_bricks_exhaustive(layer)
    vox = layer[:, :, None]
    full = brick_lower_bound(vox)
    assert full["bound"] == truth  # tiny regions are solved to optimality
    fast = brick_lower_bound(vox, fast=True)
    assert fast["bound"] <= truth
    assert fractional_bound(layer) <= truth or not _connected(layer)
    b, opt = min_tiling(layer) if _connected(layer) else (truth, True)
    assert opt and b == truth


def _connected(layer: np.ndarray) -> bool:
    from scipy import ndimage

    return ndimage.label(layer)[1] == 1


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_bound_below_every_layout_on_3d_shapes(seed):
    """The bound is below the bricks of any layout, the OP layout included."""
    from legocp.warm import op_warm_start

    vox = np.random.default_rng(seed).random((5, 5, 3)) < 0.7
    if not vox.any():
        vox[0, 0, 0] = True
    truth = sum(min_bricks_exhaustive(vox[:, :, z]) for z in range(3) if vox[:, :, z].any())
    b = brick_lower_bound(vox)
    assert b["bound"] == truth
    assert brick_lower_bound(vox, fast=True)["bound"] <= truth
    assert op_warm_start(vox, seed=1).n_bricks >= b["bound"]


def test_dual_bound_beats_area_over_16_on_thin_shapes():
    # a 1-wide zigzag: no brick longer than the straight pieces
    layer = np.zeros((9, 9), dtype=bool)
    layer[0, :] = True
    layer[:, 8] = True
    layer[8, :] = True
    lab = layer.astype(np.int64)
    d = dual_bounds(layer, lab, 1)[0]
    assert int(np.ceil(layer.sum() / 16)) < d <= min_tiling(layer)[0]


def test_component_lower_bound():
    vox = np.zeros((5, 1, 1), dtype=bool)
    vox[0] = vox[2] = vox[4] = True
    assert component_lower_bound(vox) == 3
    # Figure 16: one island, one unavoidable extra component
    fig = np.zeros((3, 3, 2), dtype=bool)
    fig[1, 1, :] = True
    fig[0, 1, 1] = fig[1, 0, 1] = True
    res = prove(fig, time_limit=10)
    assert component_lower_bound(fig) == 1
    assert component_lower_bound(fig, res.proofs) == 2


def test_component_bound_never_exceeds_a_layout():
    """On shapes with several stranded places the bound stays below the layout's count."""
    vox = np.zeros((20, 3, 2), dtype=bool)
    vox[:, 1, 1] = True            # a long flat arm
    vox[0, 1, 0] = True            # on one column
    vox[19, 0:3, 1] = True         # a T at the far end
    from legocp.warm import op_warm_start

    res = prove(vox, time_limit=20)
    lay = op_warm_start(vox, seed=1)
    assert res.unbuildable
    assert res.component_bound <= components(lay)[0]


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_layer_fractional_bounds_match_the_per_layer_fractional_bound(seed):
    from legocp.bounds import layer_fractional_bounds

    rng = np.random.default_rng(seed)
    vox = rng.random((int(rng.integers(1, 11)), int(rng.integers(1, 11)), 3)) < rng.uniform(
        0.3, 1.0)
    got = layer_fractional_bounds(vox).tolist()
    want = [fractional_bound(vox[:, :, z]) if vox[:, :, z].any() else 0 for z in range(3)]
    assert got == want


def _all_covers(vox):
    """Every exact cover of ``vox`` by legal placements (exhaustive, for tiny shapes)."""
    from legocp.exact.placements import enumerate_placements
    from legocp.layout import expand_cells

    rows = enumerate_placements(vox)
    idx, x, y, z = expand_cells(rows)
    flat = np.ravel_multi_index((x, y, z), vox.shape)
    cells_of = [set() for _ in range(len(rows))]
    for p, c in zip(idx.tolist(), flat.tolist()):
        cells_of[p].add(c)
    by_cell: dict[int, list[int]] = {}
    for p, cs in enumerate(cells_of):
        for c in cs:
            by_cell.setdefault(c, []).append(p)
    todo = sorted(np.flatnonzero(vox.ravel()).tolist())

    def rec(covered, chosen):
        free = next((c for c in todo if c not in covered), None)
        if free is None:
            yield list(chosen)
            return
        for p in by_cell[free]:
            if not (cells_of[p] & covered):
                chosen.append(p)
                yield from rec(covered | cells_of[p], chosen)
                chosen.pop()

    for chosen in rec(frozenset(), []):
        yield rows[chosen]


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_whole_model_bounds_are_sound_against_exhaustive_search(seed):
    """prove_optimal's certified bounds never exceed the true lexicographic optimum
    (components, then bricks), found by enumerating every exact cover of a tiny shape."""
    from legocp.exact.whole import prove_optimal
    from legocp.layout import Layout, validate_layout
    from legocp.warm import random_warm_start

    rng = np.random.default_rng(seed)
    shape = (int(rng.integers(2, 4)), int(rng.integers(1, 4)), int(rng.integers(1, 4)))
    vox = rng.random(shape) < 0.75
    if vox.sum() < 2 or vox.sum() > 12:
        vox = np.zeros(shape, dtype=bool)
        vox[:2, 0, 0] = True
    best = min((components(Layout.from_bricks(shape, r))[0], len(r))
               for r in _all_covers(vox))
    start = random_warm_start(vox, seed=1)
    res = prove_optimal(vox, start, time_limit=20, seed=1)
    validate_layout(vox, res.layout)
    got = (components(res.layout)[0], res.layout.n_bricks)
    assert got <= (components(start)[0], start.n_bricks)  # never worse than the hint
    assert res.components_bound <= best[0]
    assert brick_lower_bound(vox, fast=True)["bound"] <= min(len(r) for r in _all_covers(vox))
    if res.bricks_bound is not None:
        assert got[0] == best[0]  # only certified with the fewest components
        assert res.bricks_bound <= best[1]
    if res.optimal:
        assert got == best


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_fast_bound_of_all_layers_at_once_is_dual_feasible_and_no_weaker(seed):
    from legocp.bounds import _dual_ascent, _max_area_3d, _placements_3d

    rng = np.random.default_rng(seed)
    vox = rng.random((int(rng.integers(1, 12)), int(rng.integers(1, 12)),
                      int(rng.integers(1, 4)))) < rng.uniform(0.3, 1.0)
    vox[0, 0, 0] = True
    cell_ptr, cell_pl, pl_ptr, pl_cell = _placements_3d(vox)
    area = _max_area_3d(vox)[vox]
    y = _dual_ascent(cell_ptr, cell_pl, pl_ptr, pl_cell,
                     np.lexsort((np.arange(len(area)), area)), 10)
    assert y.min() >= 0 and np.add.reduceat(y[pl_cell], pl_ptr[:-1]).max() <= 1 + 1e-9
    per_layer = sum(brick_lower_bound(vox[:, :, z:z + 1], fast=True)["bound"]
                    for z in range(vox.shape[2]))
    assert brick_lower_bound(vox, fast=True)["bound"] >= per_layer


def _islands(vox) -> int:
    from legocp.regions import island_labels

    return island_labels(vox)[0]


def _connected_optimum(vox):
    """The fewest bricks of a layout with one component per island (None if none), by
    enumerating every exact cover."""
    from legocp.layout import Layout

    n = _islands(vox)
    sizes = [len(r) for r in _all_covers(vox)
             if components(Layout.from_bricks(vox.shape, r))[0] == n]
    return min(sizes) if sizes else None


def _check_connected_answer(vox, r):
    from legocp.layout import Layout, validate_layout

    if r["rows"] is not None:
        lay = Layout.from_bricks(vox.shape, r["rows"])
        validate_layout(vox, lay)
        assert components(lay)[0] == _islands(vox)
    if r["optimal"]:
        assert r["rows"] is not None and len(r["rows"]) == r["bound"]


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_connected_bound_is_sound_against_exhaustive_search(seed):
    """On tiny random shapes: the per-layer bound <= the connected bound <= the fewest
    bricks of any layout with one component per island (every exact cover enumerated),
    and a claimed optimum is a valid connected layout with exactly that many bricks."""
    from legocp.bounds import connected_brick_bound

    rng = np.random.default_rng(seed)
    shape = (int(rng.integers(1, 5)), int(rng.integers(1, 4)), int(rng.integers(2, 5)))
    vox = rng.random(shape) < rng.uniform(0.5, 0.9)
    thin = np.random.default_rng(seed + 1)
    while vox.sum() > 13:  # the enumeration of every exact cover is exponential in it
        vox &= thin.random(shape) < 0.6
    if vox.sum() == 0:
        vox[0, 0, :2] = True
    truth = _connected_optimum(vox)
    r = connected_brick_bound(vox, 20, seed=1)
    _check_connected_answer(vox, r)
    # the per-layer bound drops the placements that attach to nothing: at least the
    # per-layer minimum tilings
    assert brick_lower_bound(vox)["bound"] <= r["layer_bound"] <= r["bound"]
    if truth is not None:
        assert r["bound"] <= truth
        assert r["optimal"] and r["bound"] == truth  # tiny shapes are solved to the end
    else:
        assert not r["optimal"]


def test_connected_bound_counts_the_bond_between_layers():
    """8 x 4 x 2: two 2x8 bricks a layer tile it, but stacked they make two towers; the
    whole-model CP-SAT optimum (a different exact method) is 5, and so is the bound."""
    from legocp.bounds import connected_brick_bound
    from legocp.exact.whole import solve_whole

    vox = np.ones((8, 4, 2), dtype=bool)
    lay, res = solve_whole(vox, time_limit=30, seed=1)
    assert res.status == "optimal" and lay.n_bricks == 5 and components(lay)[0] == 1
    r = connected_brick_bound(vox, 20)
    assert (r["layer_bound"], r["bound"], r["optimal"]) == (4, 5, True)
    _check_connected_answer(vox, r)


@settings(max_examples=10, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_connected_bound_on_boxes_and_towers_matches_the_whole_model(seed):
    """Small boxes and stacked slabs (too big to enumerate) against the whole model's
    proven optimum, and never above a given hint, which is never made worse."""
    from legocp.bounds import connected_brick_bound
    from legocp.exact.whole import solve_whole
    from legocp.warm import op_warm_start

    rng = np.random.default_rng(seed)
    vox = np.zeros((int(rng.integers(2, 5)), int(rng.integers(2, 5)), int(rng.integers(2, 4))),
                   dtype=bool)
    vox[:] = True
    vox &= rng.random(vox.shape) < rng.uniform(0.8, 1.0)
    vox[:, :, 0] = True  # one island: a full bottom layer holds every column,
    vox = np.cumprod(vox, axis=2).astype(bool)  # and every column stands on it
    lay, res = solve_whole(vox, time_limit=30, seed=1)
    assert res.status == "optimal" and components(lay)[0] == 1
    hint = op_warm_start(vox, seed=1)
    r = connected_brick_bound(vox, 30, hint=hint.bricks if components(hint)[0] == 1 else None)
    _check_connected_answer(vox, r)
    assert r["bound"] <= lay.n_bricks
    assert r["optimal"] and r["bound"] == lay.n_bricks
    if components(hint)[0] == 1:
        assert len(r["rows"]) <= hint.n_bricks


def test_connected_bound_with_little_time_is_still_a_bound():
    from legocp.bounds import connected_brick_bound

    vox = np.ones((8, 8, 3), dtype=bool)
    r = connected_brick_bound(vox, 1e-6)
    assert r["bound"] <= 12 and not r["optimal"] and r["status"] == "time"


def test_prove_optimal_certifies_the_bond_between_layers():
    """prove_optimal on 8 x 4 x 2 from the OP layout: the connected bound (5, above the
    per-layer 4) certifies the optimum, and the layout it returns has 5 bricks."""
    from legocp.exact.whole import prove_optimal
    from legocp.layout import validate_layout
    from legocp.warm import op_warm_start

    vox = np.ones((8, 4, 2), dtype=bool)
    start = op_warm_start(vox, seed=1)
    if components(start)[0] != 1:
        pytest.skip("the OP layout is not connected here")
    r = prove_optimal(vox, start, time_limit=20, seed=1)
    validate_layout(vox, r.layout)
    assert r.optimal and r.layout.n_bricks == r.bricks_bound == 5
    assert components(r.layout)[0] == 1
    assert r.stats["layer_brick_bound"] == 4 and r.stats["bound_kind"] == "connected"


def test_prove_optimal_repairs_disconnected_tilings_on_a_bricks_model(bricks_dir):
    """On a BRICKS low model the per-layer tilings split the model; the window search from
    them gives a connected layout no worse than the search's, within the certified bound."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "experiments"))
    from common import load

    from legocp.exact.whole import prove_optimal
    from legocp.layout import validate_layout
    from legocp.lns import exact_lns
    from legocp.warm import op_warm_start

    vox, _ = load(bricks_dir, "david", "low")
    lns = exact_lns(vox, op_warm_start(vox, seed=1), seed=1, warm="op").layout
    r = prove_optimal(vox, lns, time_limit=15, seed=1, force=True)
    validate_layout(vox, r.layout)
    assert components(r.layout)[0] == 1 and r.layout.n_bricks <= lns.n_bricks
    assert r.stats["layer_brick_bound"] <= r.bricks_bound <= r.layout.n_bricks
    assert r.stats["repaired_bricks"] is not None


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31 - 1), st.sampled_from([0.5, 0.75, 0.95]))
def test_cover_lp_bound_is_sound_and_its_covers_are_legal(seed, density):
    """cover_lp's bound is below the exhaustive minimum of every layer (summed), its
    integral optimum and lp_tiling's cover are legal exact covers (validate_layout) with
    at least the bound's bricks, and an integral optimum has exactly the bound's."""
    from legocp.bounds import cover_lp, lp_tiling
    from legocp.layout import Layout, validate_layout

    vox = np.random.default_rng(seed).random((5, 4, 3)) < density
    if not vox.any():
        vox[0, 0, 0] = True
    truth = sum(min_bricks_exhaustive(vox[:, :, z]) for z in range(3) if vox[:, :, z].any())
    bound, rows = cover_lp(vox)
    assert brick_lower_bound(vox, fast=True)["bound"] <= bound <= truth
    if rows is not None:
        validate_layout(vox, Layout.from_bricks(vox.shape, rows))
        assert len(rows) == bound == truth
    b2, cover = lp_tiling(vox, max_rest=60)
    assert b2 == bound
    if cover is not None:
        validate_layout(vox, Layout.from_bricks(vox.shape, cover))
        assert len(cover) >= truth


@settings(max_examples=80, deadline=None)
@given(st.integers(0, 2**31 - 1), st.sampled_from([0.5, 0.75, 0.95]))
def test_cover_lp_dive_finds_only_minimum_tilings(seed, density):
    """A dive (cover_lp's ``dive``) leaves the bound as it is, and a cover it returns is
    a legal exact cover (validate_layout) with exactly the bound's bricks, the exhaustive
    minimum of every layer (summed); with the attached support too."""
    from legocp.bounds import attach_support, cover_lp
    from legocp.layout import Layout, validate_layout

    rng = np.random.default_rng(seed)
    vox = rng.random((int(rng.integers(3, 7)), int(rng.integers(3, 6)), 2)) < density
    if not vox.any():
        vox[0, 0, 0] = True
    truth = sum(min_bricks_exhaustive(vox[:, :, z]) for z in range(2) if vox[:, :, z].any())
    for support in (None, attach_support(vox)):
        plain = cover_lp(vox, support=support)[0]
        bound, rows = cover_lp(vox, support=support, dive=40)
        assert bound == plain
        if support is None:
            assert bound <= truth
        if rows is not None:
            validate_layout(vox, Layout.from_bricks(vox.shape, rows))
            assert len(rows) == bound
            if support is None:
                assert len(rows) == truth


def test_cover_lp_dive_tiles_a_fractional_region():
    """The 3 x 3 square's LP is fractional (2 x 3 and 1 x 3 in many ways at once); the
    dive ends on a tiling of 2 bricks."""
    from legocp.bounds import cover_lp, last_dive_steps

    sq = np.ones((3, 3, 1), dtype=bool)
    b, rows = cover_lp(sq)
    b2, dived = cover_lp(sq, dive=40)
    assert b == b2 == 2
    if rows is None:  # fractional: the dive must have worked
        assert dived is not None and len(dived) == 2 and last_dive_steps() >= 1
    cover_lp(np.ones((2, 4, 1), dtype=bool))  # integral: no dive, none counted
    assert last_dive_steps() == 0


def test_cover_lp_on_rectangles_and_empty():
    from legocp.bounds import cover_lp, lp_tiling

    assert cover_lp(np.zeros((3, 3, 1), dtype=bool))[0] == 0
    b, rows = cover_lp(np.ones((8, 8, 2), dtype=bool))
    assert b == 8 and len(rows) == 8
    # two separate 1 x 3 strips in one layer: rounded up per region, 1 + 1
    v = np.zeros((3, 5, 1), dtype=bool)
    v[0, :3] = v[2, :3] = True
    assert cover_lp(v)[0] == 2
    # left-over cells above max_rest: no cover, the bound stays
    b, cover = lp_tiling(np.ones((3, 3, 1), dtype=bool), max_rest=0)
    assert b == 2


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1), st.sampled_from([0.5, 0.75, 0.95]))
def test_layer_lp_bound_is_sound_against_exhaustive_tilings(seed, density):
    """The per-layer LP bound (each region's tiling LP, legocp.certify's bound at medium
    and high) lies between the fast bound and the sum of every layer's exhaustive
    minimum tiling; its integral regions' tilings are legal minimum tilings."""
    from legocp.bounds import layer_lp_bound
    from legocp.budget import WorkBudget
    from legocp.layout import Layout, validate_layout

    rng = np.random.default_rng(seed)
    vox = rng.random((int(rng.integers(1, 6)), int(rng.integers(1, 6)),
                      int(rng.integers(1, 4)))) < density
    truth = sum(min_bricks_exhaustive(vox[:, :, z]) for z in range(vox.shape[2])
                if vox[:, :, z].any())
    budget = WorkBudget(10.0)
    r = layer_lp_bound(vox, budget, attached=False)
    assert brick_lower_bound(vox, fast=True)["bound"] == r["fast_bound"] <= r["bound"]
    assert r["bound"] <= truth
    assert r["lp_regions"] == r["regions"] and (budget.used > 0 or r["regions"] == 0)
    for rows in r["tilings"].values():
        cells = np.zeros(vox.shape, dtype=bool)
        for x, y, z, sx, sy in rows.tolist():
            cells[x:x + sx, y:y + sy, z] = True
        validate_layout(cells, Layout.from_bricks(vox.shape, rows))
        assert len(rows) == min_bricks_exhaustive(cells[:, :, int(rows[0, 2])])


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_attached_layer_lp_bound_is_sound_against_exhaustive_search(seed):
    """The attached per-layer LP bound (no placement that attaches to nothing, in a
    region that reaches another layer) is at least the plain one and at most the fewest
    bricks of any layout with one component per island (every exact cover enumerated);
    its integral regions' tilings are legal and use only attached placements."""
    from legocp.bounds import attach_support, layer_lp_bound
    from legocp.budget import WorkBudget
    from legocp.layout import Layout, validate_layout

    rng = np.random.default_rng(seed)
    shape = (int(rng.integers(1, 5)), int(rng.integers(1, 4)), int(rng.integers(2, 4)))
    vox = rng.random(shape) < rng.uniform(0.5, 0.95)
    thin = np.random.default_rng(seed + 1)
    while vox.sum() > 13:  # the enumeration of every exact cover is exponential in it
        vox &= thin.random(shape) < 0.6
    if vox.sum() == 0:
        vox[0, 0, :2] = True
    plain = layer_lp_bound(vox, WorkBudget(10.0), attached=False)
    r = layer_lp_bound(vox, WorkBudget(10.0))
    assert plain["bound"] <= r["bound"]
    truth = _connected_optimum(vox)
    if truth is not None:
        assert r["bound"] <= truth
    sup = attach_support(vox)
    for rows in r["tilings"].values():
        cells = np.zeros(vox.shape, dtype=bool)
        for x, y, z, sx, sy in rows.tolist():
            cells[x:x + sx, y:y + sy, z] = True
        validate_layout(cells, Layout.from_bricks(vox.shape, rows))
        region_sup = sup & cells
        if region_sup.any():
            assert all(region_sup[x:x + sx, y:y + sy, z].any()
                       for x, y, z, sx, sy in rows.tolist())


def test_attached_bound_on_ledges():
    """A 1 x 3 ledge over one cell: the 1x3 brick covers the supported cell, so the
    bound stays 2. A plus over its centre only: no cover by bricks through the centre
    exists (no layout is one component), and the plain LP's bound is kept."""
    from legocp.bounds import layer_lp_bound

    v = np.zeros((1, 3, 2), dtype=bool)
    v[0, :, 1] = True
    v[0, 0, 0] = True
    assert layer_lp_bound(v)["bound"] == 2
    w = np.zeros((3, 3, 2), dtype=bool)
    w[1, 1, 0] = True
    w[1, :, 1] = True
    w[:, 1, 1] = True
    assert layer_lp_bound(w)["bound"] == layer_lp_bound(w, attached=False)["bound"] == 4
    # a T on a 1 x 3 bar, its stem over nothing: 1x3 + 1x1 tile the T, but that 1x1
    # attaches to nothing; through the bar, the stem takes a 1x2 and the T 3 bricks:
    # the attached bound is 4 against 3, and 4 is the optimum
    u = np.zeros((3, 2, 2), dtype=bool)
    u[:, 0, :] = True
    u[1, 1, 1] = True
    assert layer_lp_bound(u, attached=False)["bound"] == 3
    assert layer_lp_bound(u)["bound"] == 4 == _connected_optimum(u)


def test_layer_lp_bound_without_work_keeps_the_fast_bound():
    from legocp.bounds import layer_lp_bound
    from legocp.budget import WorkBudget

    vox = np.ones((5, 5, 3), dtype=bool)
    r = layer_lp_bound(vox, WorkBudget(0.0))
    assert r["lp_regions"] == 0 and r["bound"] == r["fast_bound"]


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_connected_bound_on_a_work_budget_is_sound_and_deterministic(seed):
    """With a work budget (legocp.budget) instead of the clock, the connected bound is
    still below every layout with one component per island (every exact cover
    enumerated), and two runs give the same bound, layout and work."""
    from legocp.bounds import connected_brick_bound
    from legocp.budget import WorkBudget

    rng = np.random.default_rng(seed)
    shape = (int(rng.integers(1, 5)), int(rng.integers(1, 4)), int(rng.integers(2, 5)))
    vox = rng.random(shape) < rng.uniform(0.5, 0.9)
    thin = np.random.default_rng(seed + 1)
    while vox.sum() > 13:
        vox &= thin.random(shape) < 0.6
    if vox.sum() == 0:
        vox[0, 0, :2] = True
    truth = _connected_optimum(vox)
    answers = []
    for _ in range(2):
        b = WorkBudget(float(rng.choice([0.01, 0.2, 5.0])) if not answers
                       else answers[0][0])
        r = connected_brick_bound(vox, 1e9, budget=b, seed=1)
        _check_connected_answer(vox, r)
        if truth is not None:
            assert r["bound"] <= truth
        answers.append((b.seconds, r["bound"], None if r["rows"] is None
                        else sorted(map(tuple, r["rows"].tolist())), round(b.used, 9)))
    assert answers[0] == answers[1]


def test_interior_point_region_bound_is_below_the_simplex_one_and_its_tilings():
    """Regions of IPM_CELLS cells or more take the interior point method (no crossover):
    its checked duals give at most the simplex's bound (itself tested against exhaustive
    tilings above), at least the fractional bound, and at most a tiling's bricks."""
    from legocp.bounds import IPM_CELLS, _ipm_region_bound, cover_lp
    from legocp.warm import op_warm_start

    rng = np.random.default_rng(7)
    mask = np.ones((30, 26), dtype=bool)
    mask[rng.integers(0, 30, 40), rng.integers(0, 26, 40)] = False
    from scipy import ndimage

    lab, _ = ndimage.label(mask)
    mask = lab == np.argmax(np.bincount(lab.ravel())[1:]) + 1
    assert mask.sum() >= IPM_CELLS
    ipm = _ipm_region_bound(mask[:, :, None])  # one layer, as layer_lp_bound gives it
    assert fractional_bound(mask) <= ipm <= cover_lp(mask[:, :, None])[0]
    assert ipm <= op_warm_start(mask[:, :, None], seed=0).n_bricks
