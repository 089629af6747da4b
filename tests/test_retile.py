"""Greedy re-tiling windows: always valid, never worse in (components, bricks)."""

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from legocp.graphs import components
from legocp.layout import Layout, validate_layout
from legocp.retile import greedy_windows
from legocp.warm import op_warm_start, random_warm_start


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 2**32 - 1), st.booleans(), st.sampled_from([(4, 2), (8, 1), (6, 3)]))
def test_greedy_windows_valid_and_never_worse(seed, use_random, dims):
    rng = np.random.default_rng(seed)
    shape = tuple(rng.integers(3, 11, size=3))
    vox = rng.random(shape) < rng.uniform(0.4, 0.95)
    vox[0, 0, 0] = True
    warm = (random_warm_start if use_random else op_warm_start)(vox, seed=seed % 97)
    rows, stats = greedy_windows(vox, warm.bricks, n_windows=300, side=dims[0],
                                 height=dims[1], seed=seed % 1000)
    lay = Layout.from_bricks(vox.shape, rows)
    validate_layout(vox, lay)
    before = (components(warm)[0], warm.n_bricks)
    after = (components(lay)[0], lay.n_bricks)
    assert after <= before
    assert stats["components"] == after[0]


def test_greedy_windows_deterministic():
    vox = np.ones((12, 9, 5), dtype=bool)
    vox[3:6, 2:5, 1:4] = False
    warm = op_warm_start(vox, seed=2)
    a, _ = greedy_windows(vox, warm.bricks, n_windows=2000, seed=5)
    b, _ = greedy_windows(vox, warm.bricks, n_windows=2000, seed=5)
    assert np.array_equal(a, b)


def test_greedy_windows_keep_thin_bridge_connected():
    # a one-voxel-wide bridge between two blocks: re-tiling must not cut it
    vox = np.zeros((13, 4, 3), dtype=bool)
    vox[0:4, :, :] = True
    vox[9:13, :, :] = True
    vox[4:9, 1, 1] = True
    warm = op_warm_start(vox, seed=0)
    rows, _ = greedy_windows(vox, warm.bricks, n_windows=3000, side=6, height=2, seed=3)
    lay = Layout.from_bricks(vox.shape, rows)
    validate_layout(vox, lay)
    assert components(lay)[0] <= components(warm)[0]
