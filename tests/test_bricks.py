"""The brick dictionary: 11 sizes, 20 footprints, LDraw part numbers, legality."""

import pytest

from legocp import bricks
from legocp.bricks import FOOTPRINTS, LDRAW_PART, LEGAL, MAX_SIDE, SIZES, canonical, is_legal

EXPECTED_SIZES = [(1, 1), (1, 2), (1, 3), (1, 4), (1, 6), (1, 8),
                  (2, 2), (2, 3), (2, 4), (2, 6), (2, 8)]


def test_eleven_sizes_in_algorithm_1_order():
    assert list(SIZES) == EXPECTED_SIZES
    assert all(a <= b for a, b in SIZES)


def test_twenty_footprints_both_orientations_once():
    assert len(FOOTPRINTS) == 20
    assert len(set(FOOTPRINTS)) == 20
    expected = {fp for a, b in EXPECTED_SIZES for fp in ((a, b), (b, a))}
    assert set(FOOTPRINTS) == expected
    # the two square sizes appear once, every other size twice
    assert sum(1 for fp in FOOTPRINTS if fp[0] == fp[1]) == 2


def test_ldraw_part_numbers():
    assert LDRAW_PART == {
        (1, 1): "3005", (1, 2): "3004", (1, 3): "3622", (1, 4): "3010", (1, 6): "3009",
        (1, 8): "3008", (2, 2): "3003", (2, 3): "3002", (2, 4): "3001", (2, 6): "2456",
        (2, 8): "3007",
    }
    assert set(bricks.PART_NAME) == set(SIZES)
    assert bricks.PART_NAME[(2, 4)] == "Brick 2 x 4"


@pytest.mark.parametrize("sx, sy", [fp for fp in FOOTPRINTS])
def test_every_footprint_is_legal(sx, sy):
    assert is_legal(sx, sy)
    assert LEGAL[sx, sy]
    assert canonical(sx, sy) in LDRAW_PART


@pytest.mark.parametrize("sx, sy", [(3, 3), (1, 5), (5, 1), (1, 7), (2, 5), (2, 7), (3, 4),
                                    (4, 4), (1, 9), (9, 1), (2, 9), (8, 8), (0, 1), (1, 0),
                                    (0, 0), (-1, 2), (2, -1), (-2, -4), (100, 1)])
def test_illegal_footprints(sx, sy):
    assert not is_legal(sx, sy)


def test_is_legal_matches_the_footprint_list_everywhere():
    for sx in range(-2, MAX_SIDE + 4):
        for sy in range(-2, MAX_SIDE + 4):
            assert is_legal(sx, sy) == ((sx, sy) in FOOTPRINTS), (sx, sy)


def test_legal_table_is_read_only_and_complete():
    assert LEGAL.shape == (MAX_SIDE + 1, MAX_SIDE + 1)
    assert int(LEGAL.sum()) == 20
    with pytest.raises(ValueError):
        LEGAL[3, 3] = True


def test_canonical():
    assert canonical(4, 2) == (2, 4)
    assert canonical(2, 4) == (2, 4)
    assert canonical(1, 1) == (1, 1)
    assert {canonical(*fp) for fp in FOOTPRINTS} == set(SIZES)
