"""The ``layers`` warm start (legocp.warm.layers): legal, exact covers, no worse than OP.

No timed assertions: CP-SAT's limits are deterministic time, and the tests check only
what holds whatever the solver reaches in them.
"""

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from legocp.bounds import brick_lower_bound
from legocp.graphs import components
from legocp.layout import validate_layout
from legocp.lns import exact_lns
from legocp.solve import solve
from legocp.warm import WARM_STARTS, layers_warm_start, op_warm_start
from legocp.warm.layers import op_then_layers, tile_region

try:
    import strategies as S
except ImportError:  # tests/ imported as a package
    from tests import strategies as S


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(S.voxel_grids(), st.integers(0, 3), st.sampled_from([0.0005, 0.01, 0.2]))
def test_layers_valid_and_exact_cover(vox, seed, limit):
    stats = {}
    lay = layers_warm_start(vox, time_limit=limit, seed=seed, stats=stats)
    validate_layout(vox, lay)
    assert S.covers_once(vox, lay)
    assert (lay.bricks[:, 3:] >= 1).all()
    # the OP bricks are the fallback: never more bricks than OP
    assert lay.n_bricks <= op_warm_start(vox, seed=seed).n_bricks
    assert stats["bricks"] == lay.n_bricks <= stats["op_bricks"]


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(S.random_grids(), st.integers(0, 3))
def test_layers_valid_on_random_grids(vox, seed):
    lay = layers_warm_start(vox, time_limit=0.05, seed=seed)
    validate_layout(vox, lay)
    assert S.covers_once(vox, lay)


def test_layers_reaches_the_per_layer_bound_with_time():
    vox = np.zeros((7, 9, 3), dtype=bool)
    vox[:, :, 0] = True
    vox[1:6, 2:9, 1] = True
    vox[2:4, 3:5, 2] = True
    stats = {}
    lay = layers_warm_start(vox, time_limit=5.0, seed=0, stats=stats)
    bound = brick_lower_bound(vox, time_limit=10.0)["bound"]
    assert lay.n_bricks == bound
    assert stats["optimal"] == stats["solved"]


def test_fallback_when_out_of_time():
    vox = np.ones((5, 7, 2), dtype=bool)
    hint = op_warm_start(vox, seed=2)
    lay = layers_warm_start(vox, time_limit=1e-6, seed=2, fallback=hint)  # no time at all
    validate_layout(vox, lay)
    assert lay.n_bricks <= hint.n_bricks


def test_tile_region_exact_and_hinted():
    mask = np.ones((4, 6), dtype=bool)
    mask[0, 0] = False
    rows, optimal, _ = tile_region(mask, time_limit=2.0)
    assert optimal
    cover = np.zeros(mask.shape, dtype=int)
    for x, y, sx, sy in rows:
        cover[x:x + sx, y:y + sy] += 1
    assert np.array_equal(cover, mask.astype(int))
    hint = np.array([[x, y, 1, 1] for x, y in np.argwhere(mask)])
    rows2, optimal2, _ = tile_region(mask, hint, time_limit=2.0)
    assert optimal2 and len(rows2) == len(rows)


def test_deterministic_for_a_seed():
    vox = np.zeros((10, 10, 3), dtype=bool)
    vox[1:9, :, :] = True
    vox[3:6, 4:7, 1] = False
    a = layers_warm_start(vox, time_limit=0.05, seed=4, workers=1)
    b = layers_warm_start(vox, time_limit=0.05, seed=4, workers=1)
    assert np.array_equal(a.bricks, b.bricks)


def test_registered_and_solve():
    assert "layers" in WARM_STARTS
    vox = np.ones((6, 6, 3), dtype=bool)
    r = solve(vox, warm="layers", windows="exact", seed=1, time_limit=2.0, bounds=False,
              physics=None)
    assert r.valid and r.metrics["components"] == 1
    validate_layout(vox, r.layout)


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(S.voxel_grids(max_side=6, max_height=3), st.integers(0, 2))
def test_layers_then_lns_no_worse_in_components_than_op(vox, seed):
    # deterministic searches (max_windows): the same answer however loaded the machine
    lay = layers_warm_start(vox, time_limit=0.2, seed=seed)
    a = exact_lns(vox, lay, seed=seed, max_windows=30, time_limit=30.0)
    b = exact_lns(vox, op_warm_start(vox, seed=seed), seed=seed, max_windows=30,
                  time_limit=30.0)
    validate_layout(vox, a.layout)
    assert components(a.layout)[0] <= max(components(b.layout)[0], 1)


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(S.voxel_grids(max_side=6, max_height=3), st.integers(0, 2))
def test_op_then_layers_valid_and_no_worse_than_its_first_search(vox, seed):
    stats = {}
    lay = op_then_layers(vox, time_limit=0.5, seed=seed, stats=stats)
    validate_layout(vox, lay)
    assert S.covers_once(vox, lay)
    # the kept layout is the better of the two searches in (components, bricks)
    assert lay.n_bricks in (stats["first_bricks"], stats["second_bricks"])
