"""Where a layout's voxels came from, and getting the same voxels back.

A layout file records its input as ``source`` (README, "Layout file"):

``path``
    the input file as the user gave it; ``absolute``: the same, absolute.
``kind``
    ``"voxels"`` (a ``.npy``/``.npz``/``.binvox`` grid) or ``"mesh"`` (voxelized first).
``up``
    the file's up axis as given (None: the format's default).
``volume``, ``orient``, ``angle``, ``pitch``
    for a mesh: litres, whether it was turned about z, the azimuth that was corrected
    (degrees, informational) and the cell size in mm; ``allow_open``: true when it was
    voxelized with ``--allow-open`` (absent otherwise).
``sha256``, ``shape``
    :func:`legocp.voxels.shape_hash` and the grid shape of the voxels the layout covers.

:func:`load_input` reads an input (grid or mesh) and returns its voxels with that record;
:func:`source_voxels` re-creates the voxels from a record (re-voxelizing a mesh with the
same parameters, or loading the grid file) and checks the hash; :func:`load_layout` reads
a layout file and gives back its voxels so checked, for ``export``, ``render``, ``prove``
and ``analyze``. Files of legocp before the record (``source = {"path": ...}`` only) are
still read: a voxel file is loaded, a mesh cannot be re-created (no volume recorded).

Examples
--------
>>> import numpy as np, os, tempfile
>>> d = tempfile.mkdtemp(); path = os.path.join(d, "cube.npy")
>>> np.save(path, np.ones((2, 2, 1), dtype=bool))
>>> vox, rec = load_input(path)
>>> rec["kind"], rec["shape"], rec["sha256"][:8]
('voxels', [2, 2, 1], '10e93b0b')
>>> int(source_voxels(rec).sum())
4
>>> np.save(path, np.ones((2, 2, 2), dtype=bool))  # the file changed since
>>> source_voxels(rec)
Traceback (most recent call last):
...
legocp.source.SourceError: the voxels re-created from ... differ from the ones the layout was made for (grid (2, 2, 2), expected (2, 2, 1)); give --voxels FILE
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .voxels import VOXEL_SUFFIXES, shape_hash

__all__ = ["SourceError", "LoadedLayout", "load_input", "source_record", "source_voxels",
           "load_layout", "MESH_KIND", "VOXELS_KIND"]

VOXELS_KIND = "voxels"
MESH_KIND = "mesh"
_MESH_SUFFIXES = (".obj", ".ply", ".stl", ".off")  # legocp.mesh.MESH_SUFFIXES, lazily


class SourceError(ValueError):
    """An input, or a layout's recorded input, whose voxels cannot be had; one line."""


def source_record(path, voxels: np.ndarray, *, kind: str = VOXELS_KIND,
                  up: str | None = None, volume: float | None = None,
                  orient: bool | None = None, angle: float | None = None,
                  pitch=None, allow_open: bool = False) -> dict:
    """The ``source`` record of a layout of ``voxels`` read from ``path``."""
    rec = {"path": str(path), "absolute": os.path.abspath(path), "kind": kind, "up": up,
           "sha256": shape_hash(voxels), "shape": [int(s) for s in np.shape(voxels)]}
    if kind == MESH_KIND:
        rec.update(volume=float(volume), orient=bool(orient),
                   angle=None if angle is None else round(float(angle), 6),
                   pitch=[float(p) for p in pitch])
        if allow_open:
            rec["allow_open"] = True
    return rec


def load_input(path, up: str | None = None, volume: float = 0.7, orient: bool = True,
               allow_open: bool = False, progress=None) -> tuple[np.ndarray, dict]:
    """Voxels of a grid file or of a mesh voxelized at ``volume`` litres, and their
    ``source`` record.

    ``up`` is the file's up axis (grids: default z for numpy, y for binvox; meshes:
    default z). Raises :class:`legocp.voxels.VoxelError` or
    :class:`legocp.mesh.MeshError` for unusable input.
    """
    path = Path(path)
    if path.suffix.lower() in _MESH_SUFFIXES:
        from .mesh import LITRE, PITCH, MeshError, mesh_to_voxels

        if not (volume > 0 and volume < float("inf")):
            raise MeshError(f"--volume must be a positive number of litres, got {volume}")
        vox = mesh_to_voxels(path, volume * LITRE, orient=orient, up=up or "z",
                             allow_open=allow_open, progress=progress)
        return vox.solid, source_record(path, vox.solid, kind=MESH_KIND, up=up or "z",
                                        volume=volume, orient=orient, angle=vox.angle,
                                        pitch=PITCH, allow_open=allow_open)
    from .voxels import load_voxels

    voxels = load_voxels(path, up=up)
    return voxels, source_record(path, voxels, up=up)


def _find(named: str, absolute: str | None, base: Path | None) -> Path | None:
    """The recorded file: at its absolute path, relative to the layout's (or
    certificate's) folder (moved together with its input), as given (relative to the
    current folder), or by its name in that folder. A wrong file found this way is
    caught by the hash."""
    candidates = [Path(absolute)] if absolute else []
    if base is not None and not Path(named).is_absolute():
        candidates.append(base / named)
    candidates.append(Path(named))
    if base is not None:
        candidates.append(base / Path(named).name)
    return next((c for c in candidates if c.is_file()), None)


def source_voxels(source: dict, base=None, check: bool = True) -> np.ndarray:
    """Re-create the voxels a ``source`` record describes and check them against its
    hash.

    Parameters
    ----------
    source : dict
        A record from :func:`source_record` (or a version-1 ``{"path": ...}``).
    base : path-like, optional
        The layout file's folder, where a relative or moved input is also looked for.
    check : bool
        Compare with the recorded shape and hash (``legocp verify`` compares itself, to
        report a mismatch as an invalid certificate).

    Raises
    ------
    SourceError
        The file is gone, cannot be read or voxelized, or its voxels differ from the
        recorded hash (the file was changed or replaced).
    """
    from .mesh import MeshError
    from .voxels import VoxelError

    hint = "; give --voxels FILE"
    named = source.get("path") if isinstance(source, dict) else None
    if not isinstance(named, str) or not named:
        raise SourceError("the layout records no input file" + hint)
    found = _find(named, source.get("absolute"), Path(base) if base is not None else None)
    if found is None:
        raise SourceError(f"its input {named} is gone, so its voxels cannot be "
                          f"re-created" + hint)
    kind = source.get("kind") or (MESH_KIND if found.suffix.lower() in _MESH_SUFFIXES
                                  else VOXELS_KIND)
    try:
        if kind == MESH_KIND:
            if not isinstance(source.get("volume"), (int, float)):
                raise SourceError(f"it was made from the mesh {named} but does not record "
                                  f"the volume it was voxelized at" + hint)
            voxels, _ = load_input(found, up=source.get("up"), volume=source["volume"],
                                   orient=source.get("orient", True),
                                   allow_open=source.get("allow_open") is True)
        elif kind == VOXELS_KIND:
            if found.suffix.lower() not in VOXEL_SUFFIXES:
                raise SourceError(f"its input {named} is not a voxel file" + hint)
            voxels, _ = load_input(found, up=source.get("up"))
        else:
            raise SourceError(f"unknown source kind {kind!r}" + hint)
    except (VoxelError, MeshError) as exc:
        raise SourceError(f"its input cannot be re-read: {exc}") from None
    if not check:
        return voxels
    shape = source.get("shape")
    if isinstance(shape, list) and list(voxels.shape) != shape:
        raise SourceError(f"the voxels re-created from {found} differ from the ones the "
                          f"layout was made for (grid {tuple(voxels.shape)}, expected "
                          f"{tuple(shape)})" + hint)
    digest = source.get("sha256")
    if isinstance(digest, str) and digest != shape_hash(voxels):
        raise SourceError(f"the voxels re-created from {found} differ from the ones the "
                          f"layout was made for (sha256 {shape_hash(voxels)[:12]}..., "
                          f"recorded {digest[:12]}...)" + hint)
    return voxels


@dataclass
class LoadedLayout:
    """A layout file read and checked by :func:`load_layout`.

    ``voxels`` is the grid it was checked against (None when it records no input and
    none was given: then it was checked against the cells it covers), ``against`` its
    file, ``doc`` the layout document (empty for LDraw)."""

    layout: object
    voxels: np.ndarray | None
    against: Path | None
    doc: dict


def load_layout(path, voxels=None, up: str | None = None) -> LoadedLayout:
    """Read a layout (legocp JSON or LDraw) and its voxels, and check it is a legal layout
    of them.

    Parameters
    ----------
    path : path-like
        The layout file.
    voxels : path-like, optional
        A voxel grid (or mesh, voxelized as the layout records, else at 0.7 litres) to
        check against instead of the recorded input. Default: the recorded input,
        re-created by :func:`source_voxels`; a layout that records none (LDraw, or
        written without) is checked against the cells it covers.
    up : str, optional
        Up axis of ``voxels``.

    Raises
    ------
    SourceError
        Unreadable layout, input that cannot be re-created, or not a legal layout.
    """
    from .export.ldraw import LDRAW_SUFFIXES, LDrawError, read_ldraw
    from .layout import LayoutError, LayoutFormatError, read_layout, validate_layout
    from .mesh import MeshError
    from .voxels import VoxelError

    path = Path(path)
    if not path.is_file():
        raise SourceError(f"{path}: no such layout file")
    doc: dict = {}
    try:
        if path.suffix.lower() in LDRAW_SUFFIXES:
            layout = read_ldraw(path)
        else:
            layout, doc = read_layout(path)
    except (LayoutFormatError, LDrawError) as exc:
        raise SourceError(str(exc)) from None
    source = doc.get("source") if isinstance(doc.get("source"), dict) else {}
    grid, against = None, None
    if voxels is not None:
        against = Path(voxels)
        rec = source if source.get("kind") == MESH_KIND else {}
        try:
            grid, _ = load_input(against, up=up or rec.get("up"),
                                 volume=rec.get("volume", 0.7), orient=rec.get("orient", True),
                                 allow_open=rec.get("allow_open") is True)
        except (VoxelError, MeshError) as exc:
            raise SourceError(str(exc)) from None
    elif source.get("path"):
        try:
            grid = source_voxels(source, base=path.parent)
        except SourceError as exc:
            raise SourceError(f"{path}: {exc}") from None
        against = _find(source["path"], source.get("absolute"), path.parent)
    optional = None
    if grid is not None and isinstance(doc.get("hollow"), dict):
        # a hollow layout (solve --hollow K): the shell is mandatory, the interior optional
        from .shell import hollow

        optional = hollow(grid, int(doc["hollow"]["k"]))[1]
    try:
        validate_layout(layout.voxels() if grid is None else grid, layout, optional=optional)
    except LayoutError as exc:
        what = f"its voxel grid {against}" if against is not None else "itself"
        raise SourceError(f"{path}: not a legal layout of {what}: {exc}") from None
    if optional is not None:  # what the readers work on: the solid actually built
        grid = layout.voxels()
    if layout.n_bricks == 0:
        raise SourceError(f"{path}: the layout has no bricks")
    return LoadedLayout(layout=layout, voxels=grid, against=against, doc=doc)
