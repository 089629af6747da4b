"""legocp.regions: labellings and boxes equal to scipy.ndimage's, which a solve no longer
imports."""

import numpy as np
import pytest
from hypothesis import given, settings
from scipy import ndimage

from legocp import _kernels
from legocp.regions import bounding_boxes, island_labels, layer_labels
from legocp.voxels import surface_voxels

try:
    from strategies import voxel_grids
except ImportError:  # tests/ imported as a package
    from tests.strategies import voxel_grids

SIX = ndimage.generate_binary_structure(3, 1)
IN_LAYER = np.zeros((3, 3, 3), dtype=bool)
IN_LAYER[:, :, 1] = ndimage.generate_binary_structure(2, 1)


def random_grids(count: int = 300):
    rng = np.random.default_rng(0)
    for _ in range(count):
        shape = tuple(int(s) for s in rng.integers(1, 9, size=3))
        yield rng.random(shape) < rng.random()


def check(v: np.ndarray) -> None:
    want, want_n = ndimage.label(v, structure=SIX)
    n, lab = island_labels(v)
    assert n == want_n and lab.dtype == np.int32 and (lab == want).all()
    want, want_n = ndimage.label(v, structure=IN_LAYER)
    n, lab = layer_labels(v)
    assert n == want_n and (lab == want).all()
    assert bounding_boxes(lab, n) == ndimage.find_objects(want)
    assert bounding_boxes(lab, n + 2) == ndimage.find_objects(want, max_label=n + 2)
    layer = v[:, :, -1]
    want, want_n = ndimage.label(layer, structure=ndimage.generate_binary_structure(2, 1))
    n, lab = layer_labels(layer)
    assert n == want_n and lab.shape == layer.shape and (lab == want).all()
    assert bounding_boxes(lab, n) == ndimage.find_objects(want)
    inner = ndimage.binary_erosion(v, structure=SIX, border_value=0)
    assert (surface_voxels(v) == (v & ~inner)).all()


def test_labels_boxes_and_surface_equal_scipy_on_random_grids():
    for v in random_grids():
        check(v)


@settings(max_examples=60, deadline=None)
@given(voxel_grids())
def test_labels_boxes_and_surface_equal_scipy_on_the_shapes_of_the_property_tests(v):
    check(v)


def test_empty_grids():
    for shape in [(0, 3, 2), (2, 2, 2)]:
        n, lab = island_labels(np.zeros(shape, dtype=bool))
        assert n == 0 and lab.shape == shape and not lab.any()
    assert bounding_boxes(np.zeros((2, 2), dtype=np.int32), 0) == []


def test_csr_transpose_equals_scipy_tocsc():
    import scipy.sparse as sp

    rng = np.random.default_rng(1)
    for _ in range(200):
        rows, cols = int(rng.integers(1, 30)), int(rng.integers(1, 30))
        counts = rng.integers(0, min(cols, 5) + 1, rows)
        idx = np.concatenate([rng.choice(cols, c, replace=False) for c in counts])
        idx = idx.astype(np.int64)
        ptr = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        want = sp.csr_matrix((np.ones(len(idx), np.int8), idx, ptr),
                             shape=(rows, cols)).tocsc()
        out_ptr, out_idx = np.empty(cols + 1, np.int64), np.empty(len(idx), np.int64)
        _kernels.csr_transpose(ptr, idx, cols, out_ptr, out_idx)
        assert out_ptr.tolist() == want.indptr.tolist()
        assert out_idx.tolist() == want.indices.tolist()


def test_kernels_refuse_bad_input():
    with pytest.raises(ValueError):
        _kernels.pair_components(np.array([0, 5]), np.array([1, 1]), 3,
                                 np.empty(3, np.int64))
    with pytest.raises(ValueError):
        _kernels.node_connectivity(np.array([[0, 1]]), 2, np.array([0]), np.array([0]),
                                   np.empty(1, np.int64))
    with pytest.raises(ValueError):
        _kernels.csr_transpose(np.array([0, 1]), np.array([4]), 3, np.empty(4, np.int64),
                               np.empty(1, np.int64))
