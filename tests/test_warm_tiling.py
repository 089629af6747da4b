"""The ``tiling`` warm start (legocp.warm.tiling): legal exact covers on random shapes,
minimum tilings where the LP is integral, layers bonded by direction, and the default
search from it.

No timed assertions: HiGHS's dual simplex runs to its optimum, so the layout depends on
the shape alone.
"""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from legocp.bounds import brick_lower_bound, cover_lp
from legocp.layout import validate_layout
from legocp.solve import solve
from legocp.warm import WARM_STARTS, tiling_warm_start
from legocp.warm.tiling import tile_block, tiling_work

try:
    import strategies as S
except ImportError:  # tests/ imported as a package
    from tests import strategies as S


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(S.voxel_grids(), st.sampled_from([8, 16]), st.integers(1, 3))
def test_tiling_valid_exact_cover(vox, block, passes):
    stats = {}
    lay = tiling_warm_start(vox, block=block, passes=passes, stats=stats)
    validate_layout(vox, lay)
    assert S.covers_once(vox, lay)
    assert stats["bricks"] == lay.n_bricks
    assert lay.n_bricks >= brick_lower_bound(vox, fast=True)["bound"]
    assert stats["work"] == pytest.approx(tiling_work(stats["blocks"], stats["cells"]),
                                          abs=1e-3)
    # the same shape, the same layout
    assert np.array_equal(tiling_warm_start(vox, block=block, passes=passes).bricks,
                          lay.bricks)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(1, 10), st.integers(1, 10), st.integers(0, 2**31 - 1), st.booleans())
def test_tile_block_minimum_when_integral(a, b, seed, along_y):
    rng = np.random.default_rng(seed)
    mask = rng.random((a, b)) < 0.8
    rows, integral = tile_block(mask, along_y)
    lay_rows = np.column_stack([rows[:, :2], np.zeros(len(rows), np.int64), rows[:, 2:]])
    vox = mask[:, :, None]
    from legocp.layout import Layout

    validate_layout(vox, Layout.from_bricks(vox.shape, lay_rows))
    bound = cover_lp(vox)[0]
    assert len(rows) >= bound
    if integral:  # the LP's optimum is a tiling: a minimum one
        assert len(rows) == bound


def test_layers_alternate_direction():
    vox = np.ones((16, 16, 4), dtype=bool)
    lay = tiling_warm_start(vox)
    for z in range(4):
        r = lay.bricks[lay.bricks[:, 2] == z]
        long_x = r[:, 3] > r[:, 4]
        if z % 2 == 0:  # one block: 16 2x8 bricks along x
            assert len(r) == 16 and long_x.all()
        else:  # shifted blocks, their seams cost bricks; ties go along y
            assert (r[:, 4] > r[:, 3]).sum() > len(r) / 2
    # not one component in general: the default search connects it
    res = solve(vox, warm="tiling", windows="exact", certify=True, physics=None,
                bounds=False)
    validate_layout(vox, res.layout)
    assert res.metrics["components"] == 1


def test_bond_tie_break_keeps_fewest():
    # an irregular layer: the direction never costs a brick
    rng = np.random.default_rng(3)
    mask = rng.random((14, 13)) < 0.9
    a, ia = tile_block(mask, False)
    b, ib = tile_block(mask, True)
    if ia and ib:
        assert len(a) == len(b)


def test_registry_and_block_check():
    assert WARM_STARTS["tiling"] is tiling_warm_start
    with pytest.raises(ValueError):
        tiling_warm_start(np.ones((2, 2, 1), dtype=bool), block=4)


@settings(max_examples=4, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(S.voxel_grids(max_side=10, max_height=4), st.integers(0, 3))
def test_default_search_from_tiling(vox, seed):
    res = solve(vox, warm="tiling", windows="exact", seed=seed, certify=True,
                physics=None, bounds=False)
    validate_layout(vox, res.layout)
    assert res.solver_info["warm"] == "tiling"


def test_auto_names_tiling_for_the_certified_default(monkeypatch):
    import legocp.warm as W

    monkeypatch.setattr(W, "TILING_FROM", 10)
    vox = np.ones((6, 5, 3), dtype=bool)
    res = solve(vox, warm="auto", windows="exact", certify=True, physics=None, bounds=False)
    validate_layout(vox, res.layout)
    assert res.solver_info["warm"] == "tiling"
    quick = solve(vox, warm="auto", windows="exact", physics=None, bounds=False)
    assert quick.solver_info["warm"] == "op"
    labels = np.zeros(vox.shape, dtype=np.int32)
    assert W.auto_warm(100, True, coloured=labels is not None) == "op"
