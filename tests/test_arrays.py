"""legocp.arrays.unique against numpy's unique (the values it replaces it for)."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from legocp.arrays import unique

ints = st.sampled_from([np.int8, np.int32, np.int64, np.uint16])


@settings(max_examples=200, deadline=None)
@given(st.data())
def test_unique_is_numpys_unique(data):
    dtype = data.draw(ints)
    a = data.draw(arrays(dtype, st.integers(0, 40), elements=st.integers(0, 9)))
    got = unique(a)
    assert got.dtype == np.unique(a).dtype and np.array_equal(got, np.unique(a))
    cols = data.draw(st.integers(1, 4))
    rows = data.draw(arrays(dtype, (data.draw(st.integers(0, 30)), cols),
                            elements=st.integers(0, 3)))
    got = unique(rows, axis=0)
    assert got.shape[1] == cols and np.array_equal(got, np.unique(rows, axis=0))


def test_unique_of_floats_and_of_a_grid():
    a = np.array([[2.5, 1.0], [0.5, 3.0], [2.5, 1.0], [0.5, -1.0]])
    assert np.array_equal(unique(a, axis=0), np.unique(a, axis=0))
    grid = np.arange(24).reshape(2, 3, 4) % 5
    assert np.array_equal(unique(grid), np.unique(grid))
