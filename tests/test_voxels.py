"""Voxel loading (.npy, .npz, .binvox), the checks of bad input, surface voxels, axes."""

import zipfile

import numpy as np
import pytest

from legocp import voxels as V
from legocp.voxels import (VoxelError, check_voxels, load_voxels, save_binvox, surface_voxels,
                           to_z_up)


def chiral_shape() -> np.ndarray:
    """A tetracube with no mirror symmetry, in a grid of three different sides."""
    g = np.zeros((2, 3, 4), dtype=bool)
    g[0, 0, 0] = g[1, 0, 0] = g[0, 1, 0] = g[0, 0, 1] = True
    g[0, 2, 3] = True
    return g


def write_npy_header(path, shape, descr="|b1", payload=b"\x01" * 16):
    with open(path, "wb") as fh:
        np.lib.format.write_array_header_1_0(
            fh, {"descr": descr, "fortran_order": False, "shape": tuple(shape)})
        fh.write(payload)


# ---------------------------------------------------------------------------------------
# loading good files


@pytest.mark.parametrize("dtype", [bool, np.uint8, np.int64, np.float32, np.float64])
def test_npy_round_trip(tmp_path, dtype):
    g = chiral_shape()
    np.save(tmp_path / "g.npy", g.astype(dtype))
    out = load_voxels(tmp_path / "g.npy")
    assert out.dtype == np.bool_ and out.flags.c_contiguous
    np.testing.assert_array_equal(out, g)


def test_npy_fortran_order_is_read_by_index(tmp_path):
    g = chiral_shape()
    np.save(tmp_path / "g.npy", np.asfortranarray(g))
    np.testing.assert_array_equal(load_voxels(tmp_path / "g.npy"), g)


def test_npz_named_voxels_and_single_array(tmp_path):
    g = chiral_shape()
    np.savez(tmp_path / "named.npz", other=np.zeros(3), voxels=g)
    np.testing.assert_array_equal(load_voxels(tmp_path / "named.npz"), g)
    np.savez_compressed(tmp_path / "single.npz", grid=g.astype(np.uint8))
    np.testing.assert_array_equal(load_voxels(tmp_path / "single.npz"), g)


def test_npz_with_several_arrays_and_no_voxels_is_refused(tmp_path):
    np.savez(tmp_path / "two.npz", a=chiral_shape(), b=chiral_shape())
    with pytest.raises(VoxelError, match="voxels"):
        load_voxels(tmp_path / "two.npz")


def test_suffix_is_case_insensitive(tmp_path):
    g = chiral_shape()
    np.save(tmp_path / "g.npy", g)
    (tmp_path / "g.npy").rename(tmp_path / "G.NPY")
    np.testing.assert_array_equal(load_voxels(tmp_path / "G.NPY"), g)


@pytest.mark.parametrize("shape", [(2, 3, 4), (8, 8, 8), (17, 5, 3), (1, 1, 1)])
def test_binvox_round_trip(tmp_path, shape):
    rng = np.random.default_rng(sum(shape))
    g = rng.random(shape) < 0.5
    g[0, 0, 0] = True
    save_binvox(tmp_path / "g.binvox", g)
    # as stored (z up), and with binvox's own y-up convention turned to z-up
    np.testing.assert_array_equal(load_voxels(tmp_path / "g.binvox", up="z"), g)
    np.testing.assert_array_equal(load_voxels(tmp_path / "g.binvox"), to_z_up(g, "y"))


def test_binvox_long_runs_are_split(tmp_path):
    g = np.ones((8, 8, 8), dtype=bool)      # one run of 512 > 255
    save_binvox(tmp_path / "full.binvox", g)
    data = (tmp_path / "full.binvox").read_bytes()
    rle = data[data.find(b"data\n") + 5:]
    assert rle == bytes([1, 255, 1, 255, 1, 2])
    np.testing.assert_array_equal(load_voxels(tmp_path / "full.binvox", up="z"), g)


def test_binvox_voxel_order_follows_the_format(tmp_path):
    # binvox stores x slowest, then z, then y fastest: flat index 1 is (x=0, z=0, y=1)
    # and flat index 2 is (x=0, z=1, y=0).
    header = b"#binvox 1\ndim 2 2 2\ntranslate 0 0 0\nscale 1\ndata\n"
    (tmp_path / "a.binvox").write_bytes(header + bytes([0, 1, 1, 1, 0, 6]))
    a = load_voxels(tmp_path / "a.binvox", up="z")
    assert np.argwhere(a).tolist() == [[0, 1, 0]]
    (tmp_path / "b.binvox").write_bytes(header + bytes([0, 2, 1, 1, 0, 5]))
    b = load_voxels(tmp_path / "b.binvox", up="z")
    assert np.argwhere(b).tolist() == [[0, 0, 1]]


# ---------------------------------------------------------------------------------------
# the up axis: proper rotations


def _rotation_of(before: np.ndarray, after: np.ndarray) -> np.ndarray:
    """The 3x3 matrix R with after-centred = R @ before-centred, from a labelled grid."""
    src = np.argwhere(before >= 0).astype(float)
    labels = before[tuple(src.astype(int).T)]
    dst = np.array([np.argwhere(after == v)[0] for v in labels], dtype=float)
    src -= (np.array(before.shape) - 1) / 2
    dst -= (np.array(after.shape) - 1) / 2
    r, *_ = np.linalg.lstsq(src, dst, rcond=None)
    r = r.T
    np.testing.assert_allclose(src @ r.T, dst, atol=1e-9)
    return np.rint(r).astype(int)


@pytest.mark.parametrize("up, up_vector", [("y", (0, 1, 0)), ("x", (1, 0, 0))])
def test_to_z_up_is_a_proper_rotation(up, up_vector):
    labelled = np.arange(2 * 3 * 4).reshape(2, 3, 4)
    turned = to_z_up(labelled, up)
    r = _rotation_of(labelled, turned)
    np.testing.assert_array_equal(r @ r.T, np.eye(3, dtype=int))
    assert round(np.linalg.det(r)) == 1                      # no mirroring
    np.testing.assert_array_equal(r @ np.array(up_vector), [0, 0, 1])   # old up is new +z


def test_up_y_maps_a_known_shape():
    # +90 degrees about x: (x, y, z) -> (x, Z-1-z, y), grid (X, Y, Z) -> (X, Z, Y)
    g = chiral_shape()
    X, Y, Z = g.shape
    t = to_z_up(g, "y")
    assert t.shape == (X, Z, Y)
    expected = sorted((x, Z - 1 - z, y) for x, y, z in np.argwhere(g).tolist())
    assert sorted(map(tuple, np.argwhere(t).tolist())) == expected
    # a mirror image would have the same voxel count but not the same voxels
    mirrored = np.flip(t, axis=0)
    assert not np.array_equal(mirrored, t)


def test_up_y_on_binvox_file(tmp_path):
    g = chiral_shape()
    save_binvox(tmp_path / "g.binvox", g)
    loaded = load_voxels(tmp_path / "g.binvox", up="y")
    np.testing.assert_array_equal(loaded, to_z_up(g, "y"))
    assert loaded.shape == (2, 4, 3)
    # the voxel at the top of the y axis (y = 2) ends at the top of the new z axis
    assert loaded[0, 4 - 1 - 3, 2]


def test_up_z_is_identity_and_unknown_up_is_refused(tmp_path):
    g = chiral_shape()
    assert to_z_up(g, "z") is g
    with pytest.raises(VoxelError):
        to_z_up(g, "w")
    np.save(tmp_path / "g.npy", g)
    with pytest.raises(VoxelError):
        load_voxels(tmp_path / "g.npy", up="w")


# ---------------------------------------------------------------------------------------
# bad input: always VoxelError


@pytest.mark.parametrize("arr", [
    np.ones((3, 3)), np.ones(4), np.ones((2, 2, 2, 2)), np.array(1.0),
])
def test_not_3d(arr, tmp_path):
    with pytest.raises(VoxelError, match="3-D"):
        check_voxels(arr)
    np.save(tmp_path / "a.npy", arr)
    with pytest.raises(VoxelError):
        load_voxels(tmp_path / "a.npy")


@pytest.mark.parametrize("bad", [2, -1, 0.5, np.nan, np.inf])
def test_values_other_than_0_1(bad, tmp_path):
    arr = np.ones((2, 2, 2))
    arr[1, 1, 1] = bad
    with pytest.raises(VoxelError, match="0 and 1"):
        check_voxels(arr)
    np.save(tmp_path / "a.npy", arr)
    with pytest.raises(VoxelError):
        load_voxels(tmp_path / "a.npy")


@pytest.mark.parametrize("arr", [
    np.array([[[1, 0]]], dtype=object),
    np.array([[["1", "0"]]]),
    np.ones((1, 1, 2), dtype=complex),
    np.zeros((1, 1, 2), dtype=[("a", "i4")]),
])
def test_non_numeric_dtypes(arr):
    with pytest.raises(VoxelError, match="dtype"):
        check_voxels(arr)


def test_pickled_object_array(tmp_path):
    np.save(tmp_path / "obj.npy", np.array([[[1, 0]]], dtype=object), allow_pickle=True)
    with pytest.raises(VoxelError):
        load_voxels(tmp_path / "obj.npy")
    np.savez(tmp_path / "obj.npz", voxels=np.array([[[1, 0]]], dtype=object))
    with pytest.raises(VoxelError):
        load_voxels(tmp_path / "obj.npz")


def test_plain_pickle_with_npy_suffix(tmp_path):
    import pickle
    (tmp_path / "p.npy").write_bytes(pickle.dumps(np.ones((2, 2, 2), bool)))
    with pytest.raises(VoxelError):
        load_voxels(tmp_path / "p.npy")


@pytest.mark.parametrize("shape", [(2, 2, 2), (0, 3, 3)])
def test_empty_grid(shape, tmp_path):
    with pytest.raises(VoxelError, match="empty"):
        check_voxels(np.zeros(shape, dtype=bool))
    np.save(tmp_path / "e.npy", np.zeros(shape, dtype=bool))
    with pytest.raises(VoxelError):
        load_voxels(tmp_path / "e.npy")


@pytest.mark.parametrize("keep", [0, 3, 8, 20, 60, -1])
def test_truncated_npy(keep, tmp_path):
    np.save(tmp_path / "g.npy", np.ones((4, 4, 4), dtype=bool))
    data = (tmp_path / "g.npy").read_bytes()
    (tmp_path / "t.npy").write_bytes(data[:keep] if keep >= 0 else data[:-5])
    with pytest.raises(VoxelError):
        load_voxels(tmp_path / "t.npy")


@pytest.mark.parametrize("content", [
    b"", b"not a numpy file at all", b"\x93NUMPY\x01\x00garbage-header",
    bytes(range(256)) * 4,
])
def test_corrupt_npy(content, tmp_path):
    (tmp_path / "c.npy").write_bytes(content)
    with pytest.raises(VoxelError):
        load_voxels(tmp_path / "c.npy")


def test_npy_header_with_a_nonsense_dtype(tmp_path):
    write_npy_header(tmp_path / "d.npy", (2, 2, 2), descr="<U3")
    with pytest.raises(VoxelError):
        load_voxels(tmp_path / "d.npy")


def test_corrupt_and_truncated_npz(tmp_path):
    (tmp_path / "c.npz").write_bytes(b"PK\x03\x04 this is not really a zip")
    with pytest.raises(VoxelError):
        load_voxels(tmp_path / "c.npz")
    np.savez(tmp_path / "g.npz", voxels=np.ones((4, 4, 4), bool))
    data = (tmp_path / "g.npz").read_bytes()
    (tmp_path / "t.npz").write_bytes(data[: len(data) // 2])
    with pytest.raises(VoxelError):
        load_voxels(tmp_path / "t.npz")


BINVOX_HEADER = b"#binvox 1\ndim 2 2 2\ntranslate 0 0 0\nscale 1\ndata\n"


@pytest.mark.parametrize("content", [
    b"",
    b"#binvox 1\ndim 2 2 2\n",                                   # no data line
    b"P3 not binvox\ndata\n\x01\x08",                            # wrong magic
    b"#binvox 1\ndim 2 2\ndata\n\x01\x04",                        # two dims
    b"#binvox 1\ndim 2 x 2\ndata\n\x01\x08",                      # non-numeric dim
    b"#binvox 1\ndim 0 2 2\ndata\n",                              # zero dim
    b"#binvox 1\ndim -2 2 2\ndata\n\x01\x08",                     # negative dim
    b"#binvox 1\ntranslate 0 0 0\ndata\n\x01\x08",                # no dim line
    BINVOX_HEADER + bytes([1, 4]),                               # too few voxels
    BINVOX_HEADER + bytes([1, 8, 0]),                            # odd stream
    BINVOX_HEADER + bytes([1, 8, 0, 3]),                         # too many voxels
    BINVOX_HEADER + bytes([2, 8]),                               # value 2
    BINVOX_HEADER + bytes([0, 8]),                               # all empty
])
def test_bad_binvox(content, tmp_path):
    (tmp_path / "b.binvox").write_bytes(content)
    with pytest.raises(VoxelError):
        load_voxels(tmp_path / "b.binvox")


def test_truncated_binvox(tmp_path):
    g = np.random.default_rng(1).random((6, 5, 4)) < 0.5
    save_binvox(tmp_path / "g.binvox", g)
    data = (tmp_path / "g.binvox").read_bytes()
    for cut in (1, 2, 7, len(data) // 2):
        (tmp_path / "t.binvox").write_bytes(data[:-cut])
        with pytest.raises(VoxelError):
            load_voxels(tmp_path / "t.binvox")


def test_grid_above_the_limit(tmp_path, monkeypatch):
    g = np.ones((4, 4, 4), dtype=bool)
    np.save(tmp_path / "g.npy", g)
    np.savez(tmp_path / "g.npz", voxels=g)
    save_binvox(tmp_path / "g.binvox", g)
    monkeypatch.setattr(V, "MAX_CELLS", 63)
    for name in ("g.npy", "g.npz", "g.binvox"):
        with pytest.raises(VoxelError, match="limit"):
            load_voxels(tmp_path / name)
    with pytest.raises(VoxelError, match="limit"):
        check_voxels(g)
    monkeypatch.setattr(V, "MAX_CELLS", 64)
    monkeypatch.setattr(V, "MAX_SIDE", 3)
    for name in ("g.npy", "g.npz", "g.binvox"):
        with pytest.raises(VoxelError, match="limit"):
            load_voxels(tmp_path / name)
    monkeypatch.setattr(V, "MAX_SIDE", 4)
    assert check_voxels(g).all()


@pytest.mark.parametrize("suffix", [".npy", ".npz"])
def test_header_announcing_a_huge_grid_is_refused_without_allocating(tmp_path, suffix):
    # A corrupt or hostile header must not make the loader allocate the grid it claims.
    write_npy_header(tmp_path / "huge.npy", (10**6, 10**6, 10**6))
    path = tmp_path / "huge.npy"
    if suffix == ".npz":
        with zipfile.ZipFile(tmp_path / "huge.npz", "w") as z:
            z.write(path, "voxels.npy")
        path = tmp_path / "huge.npz"
    with pytest.raises(VoxelError):
        load_voxels(path)


def test_missing_file_and_directory(tmp_path):
    with pytest.raises(VoxelError, match="no such file"):
        load_voxels(tmp_path / "missing.npy")
    (tmp_path / "d.npy").mkdir()
    with pytest.raises(VoxelError):
        load_voxels(tmp_path / "d.npy")


@pytest.mark.parametrize("name", ["g.txt", "g.obj", "g", "g.npy.bak"])
def test_unknown_suffix(name, tmp_path):
    np.save(tmp_path / "g.npy", chiral_shape())
    (tmp_path / "g.npy").rename(tmp_path / name)
    with pytest.raises(VoxelError, match="unknown voxel format"):
        load_voxels(tmp_path / name)


def test_voxel_error_is_a_value_error_with_one_line():
    with pytest.raises(ValueError) as info:
        check_voxels(np.zeros((2, 2)))
    assert "\n" not in str(info.value)


# ---------------------------------------------------------------------------------------
# surface voxels


def test_surface_of_a_solid_box():
    g = np.ones((4, 5, 3), dtype=bool)
    s = surface_voxels(g)
    inner = np.zeros_like(g)
    inner[1:-1, 1:-1, 1:-1] = True
    np.testing.assert_array_equal(s, g & ~inner)


def test_surface_is_within_the_voxels_and_includes_cavity_walls():
    g = np.ones((5, 5, 5), dtype=bool)
    g[2, 2, 2] = False                 # a one-voxel cavity
    s = surface_voxels(g)
    assert not (s & ~g).any()
    assert s[1, 2, 2] and s[2, 1, 2] and s[2, 2, 1] and s[3, 2, 2]
    assert not s[1, 1, 1]              # touches the cavity only diagonally
    assert int(s.sum()) == 98 + 6


def test_surface_thin_shapes_are_all_surface():
    g = np.zeros((3, 3, 3), dtype=bool)
    g[1, :, :] = True
    np.testing.assert_array_equal(surface_voxels(g), g)


def test_a_text_file_named_npy_is_not_called_a_pickle(tmp_path):
    (tmp_path / "t.npy").write_text("hello world\n")
    with pytest.raises(VoxelError, match="not a numpy array file") as info:
        load_voxels(tmp_path / "t.npy")
    assert "pickle" not in str(info.value)


def test_shape_hash_is_the_certificates():
    from legocp import certificate, voxels

    assert certificate.shape_hash is voxels.shape_hash  # one function, not two
