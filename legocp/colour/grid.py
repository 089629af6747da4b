"""Coloured voxel grids: files that give each voxel a colour.

Two formats are read by :func:`load_colored_voxels`:

``.npz`` (numpy)
    ``voxels``: the solid, ``(X, Y, Z)`` bool, z up (as for :func:`legocp.voxels.load_voxels`),
    and one of

    * ``rgb``: ``(X, Y, Z, 3) uint8`` sRGB per voxel (values of empty voxels are ignored);
    * ``ldraw``: ``(X, Y, Z)`` integer LDraw colour codes, -1 for "no colour".

    Write one with ``np.savez_compressed(path, voxels=solid, rgb=rgb)``.
``.vox`` (MagicaVoxel)
    The RIFF-like format documented in ephtracy/voxel-model ``MagicaVoxel-file-format-vox.txt``:
    ``'VOX '``, version, then a ``MAIN`` chunk whose children are ``SIZE`` (x, y, z),
    ``XYZI`` (count, then x, y, z, colour index bytes) and ``RGBA`` (256 RGBA entries; colour
    index ``i`` is entry ``i - 1``). Chunk header: id, content bytes, children bytes (int32,
    little endian). Only the first model is read (files with several models are refused);
    scene graph chunks (``nTRN``, ``nGRP``, ``nSHP``, ``MATL``, ...) are skipped. MagicaVoxel's
    z is up, as legocp's. A file without an ``RGBA`` chunk (which means MagicaVoxel's
    built-in palette) is refused: save it again from MagicaVoxel, which writes the chunk.

Examples
--------
>>> import tempfile, os
>>> solid = np.ones((2, 1, 1), bool)
>>> rgb = np.array([[[[255, 0, 0]]], [[[0, 0, 255]]]], np.uint8)
>>> path = os.path.join(tempfile.mkdtemp(), "two.vox")
>>> write_vox(path, solid, rgb)
>>> s, c = load_colored_voxels(path)
>>> s.shape, c[1, 0, 0].tolist()
((2, 1, 1), [0, 0, 255])
"""

from __future__ import annotations

import struct
import zipfile
from pathlib import Path

import numpy as np

from ..voxels import VoxelError, check_voxels

__all__ = ["COLORED_SUFFIXES", "load_colored_voxels", "read_vox", "write_vox",
           "save_colored_npz"]

COLORED_SUFFIXES = (".npz", ".vox")


def load_colored_voxels(path, palette=None) -> tuple[np.ndarray, np.ndarray]:
    """``(solid, rgb)`` of a coloured grid file: ``(X, Y, Z) bool`` and ``(X, Y, Z, 3) uint8``.

    ``palette`` (a :class:`legocp.colour.palette.Palette`, default ``'current'``) turns an
    ``.npz``'s ``ldraw`` codes into RGB.

    Raises
    ------
    VoxelError
        Missing, unreadable or malformed file; arrays of the wrong shape or type.
    """
    path = Path(path)
    if not path.is_file():
        raise VoxelError(f"{path}: no such file")
    suffix = path.suffix.lower()
    if suffix == ".vox":
        return read_vox(path)
    if suffix != ".npz":
        raise VoxelError(f"{path}: a coloured voxel grid is .npz or .vox, not {suffix!r}")
    try:
        with np.load(path, allow_pickle=False) as npz:
            keys = set(npz.keys())
            if "voxels" not in keys or not ({"rgb", "ldraw"} & keys):
                raise VoxelError(f"{path}: a coloured .npz holds 'voxels' and 'rgb' (or "
                                 f"'ldraw'); it has {sorted(keys)}")
            solid = check_voxels(npz["voxels"], name=str(path))
            if "rgb" in keys:
                rgb = np.asarray(npz["rgb"])
                if rgb.shape != solid.shape + (3,) or rgb.dtype != np.uint8:
                    raise VoxelError(f"{path}: 'rgb' must be uint8 of shape "
                                     f"{solid.shape + (3,)}, got {rgb.dtype} {rgb.shape}")
                return solid, rgb
            codes = np.asarray(npz["ldraw"])
    except VoxelError:
        raise
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, KeyError) as exc:
        raise VoxelError(f"{path}: not a readable .npz file ({exc})") from None
    if codes.shape != solid.shape or codes.dtype.kind not in "iu":
        raise VoxelError(f"{path}: 'ldraw' must be integer codes of shape {solid.shape}")
    from .palette import PaletteError, load_palette

    pal = load_palette(palette or "current")
    rgb = np.zeros(solid.shape + (3,), dtype=np.uint8)
    used = solid & (codes >= 0)
    try:
        rgb[used] = pal.rgb_of(codes[used])
    except PaletteError as exc:
        raise VoxelError(f"{path}: {exc}") from None
    return solid, rgb


def save_colored_npz(path, solid: np.ndarray, rgb: np.ndarray) -> None:
    """Write ``voxels`` and ``rgb`` as a compressed ``.npz`` (see the module docstring)."""
    np.savez_compressed(path, voxels=np.asarray(solid, bool), rgb=np.asarray(rgb, np.uint8))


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
