"""Layouts: the validator (the specification of a legal layout), owner grids, JSON files."""

import json
import os

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from legocp import layout as L
from legocp.bricks import FOOTPRINTS
from legocp.layout import (FORMAT, VERSION, Layout, LayoutError, LayoutFormatError,
                           atomic_write_text, expand_cells, owner_grid, read_layout,
                           validate_layout, write_layout)

try:
    from strategies import layout_rows, random_layout_rows
except ImportError:  # tests/ imported as a package
    from tests.strategies import layout_rows, random_layout_rows


def covered(shape, rows) -> np.ndarray:
    return Layout.from_bricks(shape, rows).voxels()


def brute_force_problems(voxels: np.ndarray, shape, rows) -> set[str]:
    """The rules of validate_layout, checked one brick and one cell at a time."""
    problems = set()
    if tuple(voxels.shape) != tuple(shape):
        return {"shape"}
    count = np.zeros(voxels.shape, dtype=int)
    for x, y, z, sx, sy in np.asarray(rows).tolist():
        if (sx, sy) not in FOOTPRINTS:
            problems.add("size")
            continue
        for i in range(x, x + sx):
            for j in range(y, y + sy):
                if not (0 <= i < shape[0] and 0 <= j < shape[1] and 0 <= z < shape[2]):
                    problems.add("outside")
                else:
                    count[i, j, z] += 1
    if "size" in problems or "outside" in problems:
        return problems
    if (count > 1).any():
        problems.add("overlap")
    if ((count > 0) & ~voxels).any():
        problems.add("empty")
    if ((count == 0) & voxels).any():
        problems.add("uncovered")
    return problems


# ---------------------------------------------------------------------------------------
# the validator accepts legal layouts


def test_every_footprint_alone_is_legal():
    for sx, sy in FOOTPRINTS:
        vox = np.ones((sx, sy, 1), dtype=bool)
        validate_layout(vox, Layout.from_bricks(vox.shape, [[0, 0, 0, sx, sy]]))


def test_a_two_layer_layout_with_several_sizes():
    vox = np.zeros((4, 8, 2), dtype=bool)
    vox[:, :, 0] = True
    vox[1:3, 0:8, 1] = True
    rows = [[0, 0, 0, 2, 8], [2, 0, 0, 1, 8], [3, 0, 0, 1, 6], [3, 6, 0, 1, 2],
            [1, 0, 1, 2, 3], [1, 3, 1, 2, 2], [1, 5, 1, 1, 3], [2, 5, 1, 1, 3]]
    validate_layout(vox, Layout.from_bricks(vox.shape, rows))


def test_float_rows_with_integral_values_are_accepted():
    vox = np.ones((2, 2, 1), dtype=bool)
    validate_layout(vox, Layout.from_bricks(vox.shape, np.array([[0.0, 0, 0, 2, 2]])))


def test_empty_layout_of_an_empty_grid():
    vox = np.zeros((2, 2, 2), dtype=bool)
    validate_layout(vox, Layout.from_bricks(vox.shape, []))


@settings(max_examples=60, deadline=None)
@given(layout_rows())
def test_random_legal_layouts_pass(case):
    shape, rows = case
    validate_layout(covered(shape, rows), Layout.from_bricks(shape, rows))


# ---------------------------------------------------------------------------------------
# ... and rejects each illegal kind


BASE = np.ones((4, 4, 2), dtype=bool)
LEGAL_ROWS = [[0, 0, 0, 2, 4], [2, 0, 0, 2, 4], [0, 0, 1, 4, 2], [0, 2, 1, 4, 2]]


def test_base_case_is_legal():
    validate_layout(BASE, Layout.from_bricks(BASE.shape, LEGAL_ROWS))


def test_overlap():
    rows = LEGAL_ROWS + [[1, 1, 0, 1, 1]]
    with pytest.raises(LayoutError, match="more than once"):
        validate_layout(BASE, Layout.from_bricks(BASE.shape, rows))


@pytest.mark.parametrize("size", [(3, 3), (1, 5), (5, 1), (3, 4), (4, 4), (2, 5), (1, 7)])
def test_illegal_size_even_when_coverage_is_perfect(size):
    sx, sy = size
    vox = np.ones((sx, sy, 1), dtype=bool)
    with pytest.raises(LayoutError, match="illegal size"):
        validate_layout(vox, Layout.from_bricks(vox.shape, [[0, 0, 0, sx, sy]]))


@pytest.mark.parametrize("size", [(0, 1), (1, 0), (-1, 2), (2, -1), (0, 0), (9, 1), (1, 16)])
def test_degenerate_or_oversized(size):
    sx, sy = size
    with pytest.raises(LayoutError):
        validate_layout(BASE, Layout.from_bricks(BASE.shape, LEGAL_ROWS + [[0, 0, 0, sx, sy]]))


@pytest.mark.parametrize("row", [
    [3, 0, 0, 2, 1],     # x + sx > X
    [0, 3, 0, 1, 2],     # y + sy > Y
    [-1, 0, 0, 1, 1],    # x < 0
    [0, -2, 0, 1, 2],    # y < 0
    [0, 0, 2, 1, 1],     # z = Z
    [0, 0, -1, 1, 1],    # z < 0
])
def test_brick_outside_the_grid(row):
    vox = np.ones((4, 4, 2), dtype=bool)
    with pytest.raises(LayoutError, match="outside the grid"):
        validate_layout(vox, Layout.from_bricks(vox.shape, [row]))


def test_covering_an_empty_voxel():
    vox = BASE.copy()
    vox[3, 3, 1] = False
    with pytest.raises(LayoutError, match="empty in the voxel grid"):
        validate_layout(vox, Layout.from_bricks(vox.shape, LEGAL_ROWS))


def test_uncovered_voxel():
    rows = LEGAL_ROWS[:-1] + [[0, 2, 1, 4, 1]]
    with pytest.raises(LayoutError, match="not covered"):
        validate_layout(BASE, Layout.from_bricks(BASE.shape, rows))
    with pytest.raises(LayoutError, match="not covered"):
        validate_layout(BASE, Layout.from_bricks(BASE.shape, []))


def test_shape_mismatch():
    with pytest.raises(LayoutError, match="shape"):
        validate_layout(np.ones((4, 4, 3), dtype=bool),
                        Layout.from_bricks(BASE.shape, LEGAL_ROWS))
    with pytest.raises(LayoutError, match="shape"):
        validate_layout(np.ones((4, 4), dtype=bool), Layout.from_bricks(BASE.shape, LEGAL_ROWS))


def test_malformed_rows():
    with pytest.raises(LayoutError):
        Layout.from_bricks((2, 2, 1), [[0, 0, 0, 1]])
    with pytest.raises(LayoutError):
        Layout.from_bricks((2, 2), [[0, 0, 0, 1, 1]])
    with pytest.raises(LayoutError, match="integers"):
        Layout.from_bricks((2, 2, 1), [[0.5, 0, 0, 1, 1]])
    with pytest.raises(LayoutError, match="integers"):
        Layout.from_bricks((2, 2, 1), [[np.nan, 0, 0, 1, 1]])


@pytest.mark.parametrize("big", [2**32, 2**31, -(2**32), 2**32 + 1])
def test_coordinates_beyond_int32_do_not_wrap_into_the_grid(big):
    # 2**32 wrapped to 0 when the rows were cast to int32, so the validator accepted a
    # brick four billion cells away from the grid.
    vox = np.ones((1, 1, 1), dtype=bool)
    lay = Layout(shape=(1, 1, 1), bricks=np.array([[big, 0, 0, 1, 1]], dtype=np.int64))
    with pytest.raises(LayoutError):
        validate_layout(vox, lay)
    with pytest.raises(LayoutError):
        Layout.from_bricks((1, 1, 1), [[0, 0, big, 1, 1]])


@settings(max_examples=80, deadline=None)
@given(layout_rows(max_side=5, max_height=3), st.integers(0, 2**32 - 1))
def test_validator_agrees_with_a_brute_force_check(case, seed):
    shape, rows = case
    rng = np.random.default_rng(seed)
    vox = covered(shape, rows)
    rows = rows.astype(np.int64).copy()
    kind = rng.integers(5)
    if kind == 0:                       # move one brick
        rows[rng.integers(len(rows)), rng.integers(3)] += rng.choice([-1, 1])
    elif kind == 1:                     # resize one brick
        rows[rng.integers(len(rows)), 3 + rng.integers(2)] += rng.choice([-1, 1, 2])
    elif kind == 2:                     # flip one voxel
        vox[tuple(rng.integers(s) for s in shape)] ^= True
    elif kind == 3:                     # drop a brick
        rows = np.delete(rows, rng.integers(len(rows)), axis=0)
    expected = brute_force_problems(vox, shape, rows)
    if expected:
        with pytest.raises(LayoutError):
            validate_layout(vox, Layout.from_bricks(shape, rows))
    else:
        validate_layout(vox, Layout.from_bricks(shape, rows))


# ---------------------------------------------------------------------------------------
# owner grids


def test_owner_grid_and_expand_cells():
    rows = np.array([[0, 0, 0, 2, 1], [0, 1, 0, 1, 2], [1, 1, 1, 1, 1]])
    owner = owner_grid((2, 3, 2), rows)
    assert owner.dtype == np.int32
    assert owner[:, :, 0].tolist() == [[0, 1, 1], [0, -1, -1]]
    assert owner[:, :, 1].tolist() == [[-1, -1, -1], [-1, 2, -1]]
    r, x, y, z = expand_cells(rows)
    assert sorted(zip(r.tolist(), x.tolist(), y.tolist(), z.tolist())) == [
        (0, 0, 0, 0), (0, 1, 0, 0), (1, 0, 1, 0), (1, 0, 2, 0), (2, 1, 1, 1)]
    with pytest.raises(LayoutError, match="outside"):
        owner_grid((2, 2, 2), rows)
    with pytest.raises(LayoutError, match="positive"):
        expand_cells(np.array([[0, 0, 0, 0, 1]]))


def test_expand_cells_of_a_2x8_in_both_orientations():
    for sx, sy in ((2, 8), (8, 2)):
        _, x, y, _ = expand_cells(np.array([[1, 2, 0, sx, sy]]))
        assert sorted(zip(x.tolist(), y.tolist())) == [
            (1 + i, 2 + j) for i in range(sx) for j in range(sy)]


@settings(max_examples=60, deadline=None)
@given(layout_rows(), st.integers(0, 1000), st.integers(1, 9))
def test_from_owner_round_trip(case, offset, stride):
    shape, rows = case
    lay = Layout.from_bricks(shape, rows)
    back = Layout.from_owner(lay.owner)
    assert back.shape == lay.shape
    np.testing.assert_array_equal(back.bricks, lay.bricks)   # owner ids are row numbers
    # ids need not be contiguous: the same bricks come back, in the order of their ids
    relabelled = np.where(lay.owner >= 0, lay.owner * stride + offset, -1)
    again = Layout.from_owner(relabelled)
    np.testing.assert_array_equal(again.bricks, lay.bricks)
    np.testing.assert_array_equal(again.owner, lay.owner)


def test_from_owner_of_a_non_rectangle_is_caught_by_the_validator():
    owner = np.array([[[0], [0]], [[0], [-1]]], dtype=np.int32)     # an L of one id
    lay = Layout.from_owner(owner)
    assert lay.bricks.tolist() == [[0, 0, 0, 2, 2]]
    with pytest.raises(LayoutError):
        validate_layout(owner >= 0, lay)


def test_from_owner_of_an_empty_grid():
    lay = Layout.from_owner(np.full((2, 2, 2), -1))
    assert lay.n_bricks == 0 and lay.bricks.shape == (0, 5)


def test_owner_is_cached_and_voxels_derived():
    lay = Layout.from_bricks((2, 2, 1), [[0, 0, 0, 2, 1]])
    assert lay.owner is lay.owner
    assert lay.voxels()[:, :, 0].tolist() == [[True, False], [True, False]]
    assert lay.n_bricks == 1 and lay.bricks.dtype == np.int32


# ---------------------------------------------------------------------------------------
# the JSON file


def test_json_round_trip(tmp_path):
    rows = random_layout_rows(np.random.default_rng(5), (6, 7, 3))
    lay = Layout.from_bricks((6, 7, 3), rows)
    path = tmp_path / "layout.json"  # the folder must exist: legocp.outputs
    write_layout(path, lay, metrics={"bricks": lay.n_bricks, "snc": 1.5},
                 solver={"name": "legocp", "seed": 3}, source={"path": "x.npy"})
    back, doc = read_layout(path)
    assert back.shape == lay.shape
    np.testing.assert_array_equal(back.bricks, lay.bricks)
    assert doc["format"] == FORMAT and doc["version"] == VERSION
    assert doc["metrics"] == {"bricks": lay.n_bricks, "snc": 1.5}
    assert doc["solver"] == {"name": "legocp", "seed": 3}
    assert doc["source"] == {"path": "x.npy"}
    validate_layout(covered((6, 7, 3), rows), back)
    text = path.read_text()
    assert text.endswith("\n") and text.count("\n") == 1


def test_json_round_trip_of_an_empty_layout(tmp_path):
    write_layout(tmp_path / "e.json", Layout.from_bricks((1, 2, 3), []))
    back, doc = read_layout(tmp_path / "e.json")
    assert back.shape == (1, 2, 3) and back.n_bricks == 0
    assert doc["metrics"] == {} and doc["solver"] == {} and "source" not in doc


def _doc(**changes):
    doc = {"format": FORMAT, "version": VERSION, "shape": [2, 2, 1],
           "bricks": [[0, 0, 0, 2, 2]], "metrics": {}, "solver": {}}
    doc.update(changes)
    return {k: v for k, v in doc.items() if v is not _DROP}


_DROP = object()


def _write(tmp_path, doc) -> str:
    path = tmp_path / "l.json"
    path.write_text(json.dumps(doc))
    return path


def test_read_the_minimal_document(tmp_path):
    lay, _ = read_layout(_write(tmp_path, _doc()))
    assert lay.bricks.tolist() == [[0, 0, 0, 2, 2]]


@pytest.mark.parametrize("doc", [
    _doc(format="something-else"), _doc(format=_DROP), _doc(format=None),
    [1, 2, 3], "legocp-layout", None, 42,
], ids=["other", "missing", "null", "list", "string", "null-doc", "number"])
def test_wrong_format(tmp_path, doc):
    with pytest.raises(LayoutFormatError, match="not a legocp layout"):
        read_layout(_write(tmp_path, doc))


@pytest.mark.parametrize("version", [0, 2, "1", None, 1.5, _DROP])
def test_wrong_version(tmp_path, version):
    with pytest.raises(LayoutFormatError, match="version"):
        read_layout(_write(tmp_path, _doc(version=version)))


@pytest.mark.parametrize("shape", [[2, 2], [2, 2, 0], [2, -2, 1], "2x2x1", None, [2, 2, 1.5],
                                   [2, 2, "1"], [2, 2, True], _DROP])
def test_malformed_shape(tmp_path, shape):
    with pytest.raises(LayoutFormatError, match="shape"):
        read_layout(_write(tmp_path, _doc(shape=shape)))


@pytest.mark.parametrize("bricks", [
    [[0, 0, 0, 2]], [[0, 0, 0, 2, 2, 0]], [0, 0, 0, 2, 2], 5, "bricks", {"x": 0},
    [[0, 0, 0, 2, None]], [[0, 0, 0, [2], 2]], [[0, 0, 0, 2, 2], [0, 0]],
    [[0, 0, 0, 1.5, 2]], [[0, 0, 0, "2", 2]], [[0, 0, 0, True, 2]],
    [[2**32, 0, 0, 2, 2]], [[2**70, 0, 0, 2, 2]],
], ids=["short", "long", "flat", "number", "string", "object", "null", "nested", "ragged",
        "fraction", "numeric-string", "bool", "int32-wrap", "huge"])
def test_malformed_bricks(tmp_path, bricks):
    with pytest.raises(LayoutFormatError, match="bricks"):
        read_layout(_write(tmp_path, _doc(bricks=bricks)))


@pytest.mark.parametrize("content", [b"", b"{not json", b"\xff\xfe\x00garbage",
                                     b'{"format": "legocp-layout", "version": 1,'])
def test_not_json(tmp_path, content):
    (tmp_path / "bad.json").write_bytes(content)
    with pytest.raises(LayoutFormatError, match="JSON"):
        read_layout(tmp_path / "bad.json")


def test_missing_file_or_directory(tmp_path):
    with pytest.raises(LayoutFormatError):
        read_layout(tmp_path / "nope.json")
    with pytest.raises(LayoutFormatError):
        read_layout(tmp_path)


def test_format_errors_are_value_errors_not_layout_errors():
    assert issubclass(LayoutFormatError, ValueError)
    assert not issubclass(LayoutFormatError, LayoutError)


# ---------------------------------------------------------------------------------------
# atomic writes


def test_atomic_write_leaves_no_temporary_file(tmp_path):
    lay = Layout.from_bricks((2, 2, 1), [[0, 0, 0, 2, 2]])
    for _ in range(3):                      # also overwriting an existing file
        write_layout(tmp_path / "l.json", lay)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["l.json"]


def _fail(*_args, **_kwargs):
    raise OSError("disk full")


@pytest.mark.parametrize("target", ["replace", "fsync"])
def test_failed_write_keeps_the_old_file(tmp_path, monkeypatch, target):
    path = tmp_path / "l.json"
    atomic_write_text(path, "old\n")
    monkeypatch.setattr(L.os, target, _fail)
    with pytest.raises(OSError, match="disk full"):
        atomic_write_text(path, "new\n")
    monkeypatch.undo()
    assert path.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["l.json"]


def test_interrupted_write_keeps_the_old_file(tmp_path, monkeypatch):
    path = tmp_path / "l.json"
    atomic_write_text(path, "old\n")

    def interrupt(*_args):
        raise KeyboardInterrupt

    monkeypatch.setattr(L.os, "fsync", interrupt)
    with pytest.raises(KeyboardInterrupt):
        atomic_write_text(path, "new\n")
    monkeypatch.undo()
    assert path.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["l.json"]


def test_unserialisable_metrics_do_not_clobber(tmp_path):
    path = tmp_path / "l.json"
    lay = Layout.from_bricks((2, 2, 1), [[0, 0, 0, 2, 2]])
    write_layout(path, lay)
    before = path.read_text()
    with pytest.raises(TypeError):
        write_layout(path, lay, metrics={"bad": object()})
    assert path.read_text() == before
    assert [p.name for p in tmp_path.iterdir()] == ["l.json"]


def test_written_file_is_complete_json(tmp_path):
    path = tmp_path / "l.json"
    lay = Layout.from_bricks((2, 2, 1), [[0, 0, 0, 2, 2]])
    write_layout(path, lay)
    json.loads(path.read_text())
    assert os.path.getsize(path) == len(path.read_bytes())


@pytest.mark.skipif(not hasattr(os, "fchmod"), reason="POSIX file modes")
@pytest.mark.parametrize("mask", [0o022, 0o077, 0o002])
def test_written_file_has_the_mode_of_a_plain_write(tmp_path, mask):
    # mkstemp creates 0600 files; a layout file must be as readable as any other file.
    old = os.umask(mask)
    try:
        atomic_write_text(tmp_path / "a.json", "x\n")
        (tmp_path / "b.json").write_text("x\n")
        atomic_write_text(tmp_path / "b.json", "y\n")      # overwriting too
    finally:
        os.umask(old)
    expected = 0o666 & ~mask
    assert os.stat(tmp_path / "a.json").st_mode & 0o777 == expected
    assert os.stat(tmp_path / "b.json").st_mode & 0o777 == expected
