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

import zipfile
from pathlib import Path

import numpy as np

from ..voxels import VoxelError, check_voxels, npz_array, read_vox, write_vox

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
            solid = check_voxels(npz_array(npz, "voxels", path), name=str(path))
            if "rgb" in keys:
                rgb = np.asarray(npz_array(npz, "rgb", path))
                if rgb.shape != solid.shape + (3,) or rgb.dtype != np.uint8:
                    raise VoxelError(f"{path}: 'rgb' must be uint8 of shape "
                                     f"{solid.shape + (3,)}, got {rgb.dtype} {rgb.shape}")
                return solid, rgb
            codes = np.asarray(npz_array(npz, "ldraw", path))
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
