"""The hollow shell of --hollow K (Brickr's preHollow rule)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from legocp.shell import hollow


def _brickr_prehollow(voxels, k):
    """The rule as Brickr states it, cell by cell: keep a voxel unless its whole
    (2k+1)^3 neighbourhood is filled and inside the grid."""
    X, Y, Z = voxels.shape
    keep = np.zeros_like(voxels)
    for x, y, z in np.argwhere(voxels):
        lo = np.array([x, y, z]) - k
        hi = np.array([x, y, z]) + k + 1
        if (lo < 0).any() or (hi > np.array([X, Y, Z])).any():
            keep[x, y, z] = True
        else:
            keep[x, y, z] = not voxels[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]].all()
    return keep


def test_box_at_k1_keeps_exactly_its_surface_layer():
    box = np.zeros((8, 7, 6), dtype=bool)
    box[1:7, 1:6, 1:5] = True
    shell, interior = hollow(box, 1)
    expected_interior = np.zeros_like(box)
    expected_interior[2:6, 2:5, 2:4] = True
    assert np.array_equal(interior, expected_interior)
    assert np.array_equal(shell, box & ~expected_interior)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 3), st.floats(0.3, 0.95))
def test_matches_the_cell_by_cell_rule(seed, k, density):
    rng = np.random.default_rng(seed)
    vox = rng.random((7, 6, 5)) < density
    shell, interior = hollow(vox, k)
    assert np.array_equal(shell, _brickr_prehollow(vox, k))
    assert not (shell & interior).any()
    assert np.array_equal(shell | interior, vox)


@pytest.mark.parametrize("k", [0, -1, 1.5, True])
def test_bad_thickness(k):
    with pytest.raises(ValueError, match="whole number >= 1"):
        hollow(np.ones((3, 3, 3), dtype=bool), k)
