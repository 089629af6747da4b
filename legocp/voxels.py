"""Voxel grids: loading, checking and surface voxels.

A voxel grid is a 3-D ``bool`` numpy array indexed ``[x, y, z]`` with z the stacking axis;
one voxel is one 1x1 brick cell (8 x 8 x 9.6 mm). Files: BRICKS ``.npy``
(``np.load(allow_pickle=False)``), ``.npz`` (the array ``voxels``, or the only array), and
``.binvox`` (run-length encoded; its own up axis is y) and MagicaVoxel ``.vox``
(:func:`read_vox`, :func:`write_vox`; the format is described in
:mod:`legocp.colour.grid`, which reads its colours).

Examples
--------
>>> import numpy as np
>>> g = np.zeros((3, 3, 3), dtype=bool); g[:, :, :] = True
>>> int(surface_voxels(g).sum())  # all but the centre
26
>>> check_voxels(np.zeros((2, 2, 2)))
Traceback (most recent call last):
...
legocp.voxels.VoxelError: the voxel grid is empty (no filled voxel)
"""

from __future__ import annotations

import hashlib
import math
import struct
import sys
from pathlib import Path

import numpy as np

from .limits import MAX_CELLS, MAX_SIDE, file_problem, grid_problem

__all__ = [
    "VoxelError",
    "MAX_SIDE",
    "MAX_CELLS",
    "check_voxels",
    "load_voxels",
    "save_binvox",
    "shape_hash",
    "surface_voxels",
    "to_z_up",
    "VOXEL_SUFFIXES",
    "read_vox",
    "write_vox",
    "npz_array",
]

# MAX_SIDE, MAX_CELLS: the largest grid side and grid (legocp.limits, the rule of every
# reader), re-exported here where they were first defined.

VOXEL_SUFFIXES = (".npy", ".npz", ".binvox", ".vox")  # .vox: MagicaVoxel (legocp.colour.grid)


class VoxelError(ValueError):
    """Input that is not a usable voxel grid; the message is one line for the user."""


def check_voxels(arr, name: str = "the voxel grid") -> np.ndarray:
    """Return ``arr`` as a C-contiguous ``bool`` array, or raise :class:`VoxelError`.

    Accepted: a 3-D numeric or boolean array whose values are all 0 or 1, with at least one
    filled voxel, no side above :data:`MAX_SIDE` and at most :data:`MAX_CELLS` cells.
    """
    arr = np.asarray(arr)
    if arr.dtype == object or arr.dtype.kind not in "biuf":
        raise VoxelError(f"{name} has dtype {arr.dtype}; expected bool or 0/1 numbers")
    if arr.ndim != 3:
        raise VoxelError(f"{name} must be a 3-D array, got {arr.ndim}-D with shape {arr.shape}")
    if any(s > MAX_SIDE for s in arr.shape) or arr.size > MAX_CELLS:
        raise VoxelError(f"{name} of shape {arr.shape} exceeds the limit of {MAX_SIDE} voxels "
                         f"a side and {MAX_CELLS} cells")
    if arr.dtype != np.bool_:
        if not np.all((arr == 0) | (arr == 1)):
            raise VoxelError(f"{name} has values other than 0 and 1")
    out = np.ascontiguousarray(arr, dtype=bool)
    if not out.any():
        raise VoxelError(f"{name} is empty (no filled voxel)")
    return out


def to_z_up(arr: np.ndarray, up: str) -> np.ndarray:
    """Turn a grid whose up axis is ``up`` ('x', 'y' or 'z') into a z-up grid by a proper
    rotation (no mirroring)."""
    if up == "z":
        return arr
    if up == "y":  # (x, y, z) -> (x, -z, y): rotation of +90 degrees about x
        return np.ascontiguousarray(np.flip(np.transpose(arr, (0, 2, 1)), axis=1))
    if up == "x":  # (x, y, z) -> (-z, y, x): rotation of -90 degrees about y
        return np.ascontiguousarray(np.flip(np.transpose(arr, (2, 1, 0)), axis=0))
    raise VoxelError(f"unknown up axis {up!r}; choose x, y or z")


def load_voxels(path, up: str | None = None) -> np.ndarray:
    """Load a voxel grid from ``.npy``, ``.npz`` or ``.binvox`` as a z-up ``bool`` array.

    ``up`` names the file's up axis; the default is z for numpy files (the BRICKS
    convention) and y for binvox (binvox's own).
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if not path.is_file():
        raise VoxelError(f"{path}: no such file")
    try:
        if suffix == ".npy":
            with open(path, "rb") as fh:
                _check_npy_header(fh, path)
            arr = np.load(path, allow_pickle=False)
            default_up = "z"
        elif suffix == ".npz":
            with np.load(path, allow_pickle=False) as npz:
                keys = list(npz.keys())
                if "voxels" in keys:
                    key = "voxels"
                elif len(keys) == 1:
                    key = keys[0]
                else:
                    raise VoxelError(f"{path}: .npz holds {keys}; name the grid 'voxels'")
                arr = npz_array(npz, key, path)
            default_up = "z"
        elif suffix == ".binvox":
            arr = _read_binvox(path)
            default_up = "y"
        elif suffix == ".vox":  # MagicaVoxel: the solid only; colours in legocp.colour
            arr = read_vox(path)[0]
            default_up = "z"
        else:
            raise VoxelError(f"{path}: unknown voxel format {suffix!r} "
                             f"(expected {', '.join(VOXEL_SUFFIXES)})")
    except VoxelError:
        raise
    except ValueError as exc:
        if "pickle" in str(exc).lower() or "object" in str(exc).lower():
            raise VoxelError(f"{path}: holds a pickled or object array, refused") from None
        raise VoxelError(f"{path}: not a readable {suffix} file ({exc})") from None
    except (OSError, EOFError, KeyError) as exc:
        raise VoxelError(f"{path}: not a readable {suffix} file ({exc})") from None
    except Exception as exc:
        # a broken .npz: zipfile's error (zipfile is imported only by reading an .npz,
        # so that a solve of an .npy does not import it)
        zipfile = sys.modules.get("zipfile")
        if zipfile is None or not isinstance(exc, zipfile.BadZipFile):
            raise
        raise VoxelError(f"{path}: not a readable {suffix} file ({exc})") from None
    arr = check_voxels(arr, name=str(path))
    return check_voxels(to_z_up(arr, up or default_up), name=str(path))


def _check_npy_header(fh, path: Path) -> None:
    """Refuse an array whose .npy header announces more than :data:`MAX_CELLS` cells, before
    numpy allocates it: a corrupt header would otherwise raise MemoryError, or make a huge
    file be read in full only to be refused. Files without the .npy magic are
    refused here: ``np.load`` would call them "a pickled or object array"."""
    try:
        version = np.lib.format.read_magic(fh)
    except ValueError:
        # no "\x93NUMPY" magic: text, a pickle or anything else renamed .npy
        raise VoxelError(f"{path}: not a numpy array file (it does not start with the "
                         f".npy header)") from None
    read_header = (np.lib.format.read_array_header_1_0 if version == (1, 0)
                   else np.lib.format.read_array_header_2_0)
    shape = read_header(fh)[0]
    if math.prod(shape) > MAX_CELLS:
        raise VoxelError(f"{path}: array of shape {shape} exceeds the limit of "
                         f"{MAX_CELLS} cells")
    problem = grid_problem(shape[:3], str(path)) if len(shape) in (3, 4) else None
    if problem:  # a grid (or the (X, Y, Z, 3) colours of one) beyond the memory rule
        raise VoxelError(problem)


def npz_array(npz, key: str, path) -> np.ndarray:
    """The array ``key`` of an open ``np.load`` of an ``.npz``, its header checked first as
    :func:`load_voxels` checks a ``.npy`` (a compressed member can announce any size)."""
    member = f"{key}.npy" if f"{key}.npy" in npz.zip.namelist() else key
    with npz.zip.open(member) as fh:
        _check_npy_header(fh, Path(path))
    return npz[key]


def _read_binvox(path: Path) -> np.ndarray:
    problem = file_problem(path, per_byte=8)  # the run lengths, as int64
    if problem:
        raise VoxelError(problem)
    data = path.read_bytes()
    header_end = data.find(b"data\n")
    if not data.startswith(b"#binvox") or header_end < 0:
        raise VoxelError(f"{path}: not a binvox file (missing '#binvox' header or 'data')")
    dims = None
    for line in data[:header_end].decode("ascii", "replace").splitlines():
        if line.startswith("dim"):
            dims = tuple(int(v) for v in line.split()[1:4])
    if not dims or len(dims) != 3 or min(dims) <= 0:
        raise VoxelError(f"{path}: binvox header has no valid 'dim' line")
    problem = grid_problem(dims, f"{path}: binvox")
    if problem:
        raise VoxelError(problem)
    rle = np.frombuffer(data[header_end + 5:], dtype=np.uint8)
    if len(rle) % 2:
        raise VoxelError(f"{path}: truncated binvox data (odd run-length stream)")
    values, counts = rle[0::2], rle[1::2].astype(np.int64)
    if counts.sum() != int(np.prod(dims)):
        raise VoxelError(f"{path}: truncated or corrupt binvox data "
                         f"({int(counts.sum())} voxels for a {dims} grid)")
    if np.any(values > 1):
        raise VoxelError(f"{path}: binvox data has values other than 0 and 1")
    flat = np.repeat(values.astype(bool), counts)
    # binvox stores x slowest, then z, then y fastest.
    return np.ascontiguousarray(flat.reshape(dims[0], dims[2], dims[1]).transpose(0, 2, 1))


def save_binvox(path, arr: np.ndarray) -> None:
    """Write a boolean ``[x, y, z]`` grid as binvox (axes stored as given, no rotation)."""
    arr = np.asarray(arr, dtype=bool)
    flat = arr.transpose(0, 2, 1).ravel().astype(np.uint8)
    change = np.flatnonzero(np.diff(flat)) + 1
    starts = np.concatenate([[0], change])
    lengths = np.diff(np.concatenate([starts, [len(flat)]]))
    out = bytearray()
    for s, n in zip(starts, lengths):
        v = flat[s]
        while n > 0:
            k = min(int(n), 255)
            out += bytes((v, k))
            n -= k
    header = (f"#binvox 1\ndim {arr.shape[0]} {arr.shape[1]} {arr.shape[2]}\n"
              "translate 0 0 0\nscale 1\ndata\n").encode("ascii")
    from .outputs import write_bytes

    write_bytes(path, header + bytes(out))


def shape_hash(voxels: np.ndarray) -> str:
    """sha256 of ``b"legocp-voxels\\0"``, the grid shape as three little-endian int64 and
    ``np.packbits`` of the C-order boolean array: the name of a voxel grid in certificates
    (:mod:`legocp.certificate`) and layout files (:mod:`legocp.source`).

    >>> shape_hash(np.ones((1, 1, 1), dtype=bool))[:12]
    '59dcb737799c'
    """
    v = np.ascontiguousarray(voxels, dtype=bool)
    h = hashlib.sha256(b"legocp-voxels\0")
    h.update(struct.pack("<3q", *v.shape))
    h.update(np.packbits(v.ravel()).tobytes())
    return h.hexdigest()


def surface_voxels(voxels: np.ndarray) -> np.ndarray:
    """Filled voxels with at least one empty 6-neighbour (outside the grid counts as empty).

    This is the border indicator of the paper's Equation 1 when no shell array is given.
    """
    v = np.asarray(voxels, dtype=bool)
    if v.ndim != 3:  # the 6-neighbourhood is a 3-D one
        raise ValueError(f"surface_voxels takes a 3-D grid, not {v.ndim}-D")
    # a filled cell is inner when its 6 neighbours are filled (numpy slices rather than
    # scipy.ndimage.binary_erosion, whose import costs a solve about 0.1 s of start-up)
    p = np.pad(v, 1)
    inner = (v & p[:-2, 1:-1, 1:-1] & p[2:, 1:-1, 1:-1] & p[1:-1, :-2, 1:-1]
             & p[1:-1, 2:, 1:-1] & p[1:-1, 1:-1, :-2] & p[1:-1, 1:-1, 2:])
    return v & ~inner


def _chunks(data: bytes, start: int, end: int, path):
    """``(id, content, children_start, children_end)`` of the chunks in ``data[start:end]``."""
    pos = start
    while pos < end:
        if pos + 12 > end:
            raise VoxelError(f"{path}: truncated .vox chunk header at byte {pos}")
        cid = data[pos:pos + 4].decode("latin-1")
        n_content, n_children = struct.unpack_from("<ii", data, pos + 4)
        if n_content < 0 or n_children < 0 or pos + 12 + n_content + n_children > end:
            raise VoxelError(f"{path}: malformed .vox chunk {cid!r} at byte {pos}")
        c0 = pos + 12
        yield cid, data[c0:c0 + n_content], c0 + n_content, c0 + n_content + n_children
        pos = c0 + n_content + n_children


def read_vox(path) -> tuple[np.ndarray, np.ndarray]:
    """``(solid, rgb)`` of a MagicaVoxel ``.vox`` file (see the module docstring)."""
    path = Path(path)
    problem = file_problem(path, per_byte=8)  # the voxel records, as int64
    if problem:
        raise VoxelError(problem)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise VoxelError(f"{path}: cannot read ({exc.strerror or exc})") from None
    if len(data) < 20 or data[:4] != b"VOX ":
        raise VoxelError(f"{path}: not a MagicaVoxel .vox file (no 'VOX ' header)")
    main = list(_chunks(data, 8, len(data), path))
    if not main or main[0][0] != "MAIN":
        raise VoxelError(f"{path}: .vox file without a MAIN chunk")
    _, _, c0, c1 = main[0]
    sizes, models, rgba = [], [], None
    for cid, content, _, _ in _chunks(data, c0, c1, path):
        if cid == "SIZE" and len(content) >= 12:
            sizes.append(struct.unpack_from("<iii", content, 0))
        elif cid == "XYZI" and len(content) >= 4:
            (count,) = struct.unpack_from("<i", content, 0)
            if count < 0 or 4 + 4 * count > len(content):
                raise VoxelError(f"{path}: XYZI chunk shorter than its {count} voxels")
            models.append(np.frombuffer(content, dtype=np.uint8, count=4 * count,
                                        offset=4).reshape(count, 4))
        elif cid == "RGBA" and len(content) >= 1024:
            rgba = np.frombuffer(content, dtype=np.uint8, count=1024).reshape(256, 4)
    if not models or len(sizes) < 1:
        raise VoxelError(f"{path}: .vox file without a model (SIZE and XYZI chunks)")
    if len(models) > 1:
        raise VoxelError(f"{path}: .vox file with {len(models)} models; legocp reads "
                         "files of one model (merge them in MagicaVoxel)")
    if rgba is None:
        raise VoxelError(f"{path}: .vox file without an RGBA palette chunk (MagicaVoxel's "
                         "default palette); save it again from MagicaVoxel")
    shape = tuple(int(s) for s in sizes[0])
    problem = grid_problem(shape, f"{path}: the .vox model")  # before np.zeros(shape)
    if problem:
        raise VoxelError(problem)
    xyzi = models[0].astype(np.int64)
    if min(shape) <= 0 or (len(xyzi) and (xyzi[:, :3] >= np.array(shape)).any()):
        raise VoxelError(f"{path}: voxels outside the model size {shape}")
    solid = np.zeros(shape, dtype=bool)
    rgb = np.zeros(shape + (3,), dtype=np.uint8)
    x, y, z, i = xyzi.T
    solid[x, y, z] = True
    # colour index i (1..255) is palette entry i - 1
    rgb[x, y, z] = rgba[(i - 1) % 256, :3]
    return check_voxels(solid, name=str(path)), rgb


def write_vox(path, solid: np.ndarray, rgb: np.ndarray) -> None:
    """Write ``solid`` with colours ``rgb`` as a one-model MagicaVoxel file.

    The palette holds the distinct colours of the filled voxels (at most 255; more raise
    ValueError) and the grid must be at most 256 a side, as the format's byte coordinates
    need.
    """
    solid = np.asarray(solid, bool)
    if max(solid.shape) > 256:
        raise ValueError(f"a .vox model is at most 256 voxels a side, got {solid.shape}")
    cells = np.argwhere(solid)
    colours = np.asarray(rgb, np.uint8)[solid]
    uniq, inverse = np.unique(colours, axis=0, return_inverse=True)
    if len(uniq) > 255:
        raise ValueError(f"a .vox palette holds 255 colours, the grid has {len(uniq)}")
    palette = np.zeros((256, 4), np.uint8)
    palette[:len(uniq), :3] = uniq
    palette[:, 3] = 255
    xyzi = np.column_stack([cells, inverse.reshape(-1) + 1]).astype(np.uint8)

    def chunk(cid: bytes, content: bytes, children: bytes = b"") -> bytes:
        return cid + struct.pack("<ii", len(content), len(children)) + content + children

    body = (chunk(b"SIZE", struct.pack("<iii", *solid.shape))
            + chunk(b"XYZI", struct.pack("<i", len(cells)) + xyzi.tobytes())
            + chunk(b"RGBA", palette.tobytes()))
    Path(path).write_bytes(b"VOX " + struct.pack("<i", 150) + chunk(b"MAIN", b"", body))
