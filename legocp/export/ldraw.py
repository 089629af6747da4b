"""LDraw export and import: a layout as standard bricks, one build step per layer.

Coordinates
-----------
One stud is 20 LDraw units (LDU) and one brick is 24 LDU high; LDraw's -Y is up. A voxel
corner ``(x, y, z)`` maps to the LDraw point ``(X, Y, Z) = (20 x, -24 z, 20 y)``. The axis
map (rows X, Y, Z; columns x, y, z) is ``[[1, 0, 0], [0, 0, -1], [0, 1, 0]]`` with
determinant +1: a proper rotation (+90 degrees about x, then scaling), so the model is
not mirrored. Choosing ``Z = -20 y`` instead would give determinant -1, a mirror image.

A standard brick part has its origin at the centre of its top face with its long side
along the part's local X, so the brick ``(x, y, z, sx, sy)`` is placed at
``X = 20 x + 10 sx``, ``Z = 20 y + 10 sy``, ``Y = -24 (z + 1)`` (the top of layer z; the
model stands on ``Y = 0``). A brick whose long side runs along y is turned by +90 degrees
about Y with the matrix :data:`ROT_ALONG_Y`, which takes the part's local X to world +Z.

The file
--------
A header that LDView, LeoCAD and BrickLink Studio read (title, ``Name:``, ``Author:``,
``!LDRAW_ORG Unofficial_Model``), a ``0 // legocp grid NX NY NZ`` comment that lets
:func:`read_ldraw` restore the grid shape, then the bricks of each non-empty layer from the
bottom up, each layer closed by ``0 STEP``. ``.mpd`` files wrap the same text in
``0 FILE`` / ``0 NOFILE``. Lines end in CR LF as the LDraw specification asks.

Examples
--------
>>> import numpy as np
>>> from legocp.layout import Layout
>>> lay = Layout.from_bricks((4, 4, 2), [[0, 0, 0, 4, 2], [1, 0, 1, 2, 3]])
>>> for line in brick_lines(lay, 71):
...     print(line)
1 71 40 -24 20 1 0 0 0 1 0 0 0 1 3001.dat
1 71 40 -48 30 0 0 -1 0 1 0 1 0 0 3002.dat
>>> read_ldraw_text(ldraw_text(lay)).bricks.tolist()
[[0, 0, 0, 4, 2], [1, 0, 1, 2, 3]]
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from .. import __version__
from ..bricks import LDRAW_PART, SIZES
from ..graphs import component_ranks
from ..layout import Layout, LayoutError, atomic_write_text
from ..text import plural

__all__ = [
    "LDrawError",
    "STUD",
    "BRICK_HEIGHT",
    "AXIS_MAP",
    "ROT_IDENTITY",
    "ROT_ALONG_Y",
    "MAIN_COLOR",
    "SECONDARY_COLORS",
    "LDRAW_SUFFIXES",
    "component_ranks",
    "brick_colors",
    "brick_placements",
    "brick_lines",
    "ldraw_text",
    "write_ldraw",
    "read_ldraw",
    "read_ldraw_text",
]

#: LDraw units per stud (x and y pitch).
STUD = 20
#: LDraw units per brick layer.
BRICK_HEIGHT = 24
#: Voxel axes (columns x, y, z) to LDraw axes (rows X, Y, Z), before scaling.
AXIS_MAP = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], dtype=np.int64)
#: Part orientation when the long side runs along x (or the brick is square).
ROT_IDENTITY = np.eye(3, dtype=np.int64)
#: Part orientation when the long side runs along y: +90 degrees about LDraw's Y axis,
#: local X -> world +Z, local Z -> world -X.
ROT_ALONG_Y = np.array([[0, 0, -1], [0, 1, 0], [1, 0, 0]], dtype=np.int64)

#: LDraw colour of the main component (and the default single colour): Light Bluish Grey.
MAIN_COLOR = 71
#: LDraw colours of secondary components, largest first, cycled past the end: Red, Blue,
#: Yellow, Green, Orange, Magenta, Lime, Dark Turquoise, Black, Tan, Reddish Brown,
#: Medium Azure, Dark Blue, Bright Pink, Dark Red, Sand Green.
SECONDARY_COLORS: tuple[int, ...] = (4, 1, 14, 2, 25, 26, 27, 3, 0, 19, 70, 322, 272, 29,
                                      320, 378)

LDRAW_SUFFIXES = (".ldr", ".mpd")

# Part number -> (short, long) size.
_PART_SIZE = {LDRAW_PART[s]: s for s in SIZES}
_CRLF = "\r\n"
_GRID_RE = re.compile(r"^0\s+//\s*legocp\s+grid\s+(\d+)\s+(\d+)\s+(\d+)", re.IGNORECASE)

assert round(np.linalg.det(AXIS_MAP)) == 1 and round(np.linalg.det(ROT_ALONG_Y)) == 1


class LDrawError(ValueError):
    """An LDraw file that is not a layout of the 11 standard bricks on the stud grid."""


# ---------------------------------------------------------------------------------------
# Colours


def brick_colors(layout: Layout, color: int | None = None,
                 color_components: bool = False) -> np.ndarray:
    """LDraw colour code per brick: one ``color``, or one per component.

    With ``color_components`` the main component gets ``color`` (default
    :data:`MAIN_COLOR`) and the k-th largest secondary component
    ``SECONDARY_COLORS[(k - 1) % len(SECONDARY_COLORS)]``.

    Returns
    -------
    (n,) int64 array
    """
    main = MAIN_COLOR if color is None else int(color)
    if main < 0:
        raise ValueError(f"LDraw colour codes are non-negative, got {main}")
    if not color_components:
        return np.full(layout.n_bricks, main, dtype=np.int64)
    rank = component_ranks(layout)
    palette = np.asarray(SECONDARY_COLORS, dtype=np.int64)
    return np.where(rank == 0, main, palette[(np.maximum(rank, 1) - 1) % len(palette)])


# ---------------------------------------------------------------------------------------
# Writing


def _layer_order(bricks: np.ndarray) -> np.ndarray:
    """Row order of the file: by layer, then y, then x (bottom up, deterministic)."""
    return np.lexsort((bricks[:, 0], bricks[:, 1], bricks[:, 2]))


def brick_placements(bricks: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """LDraw placement of each brick row ``(x, y, z, sx, sy)``.

    Returns
    -------
    positions : (n, 3) int64 array
        ``(X, Y, Z)`` of each part's origin, in LDU.
    rotations : (n, 3, 3) int64 array
        :data:`ROT_IDENTITY` or :data:`ROT_ALONG_Y`.
    parts : list of str
        Part numbers, e.g. ``'3001'``.

    Raises
    ------
    LayoutError
        For a footprint that is not one of the 11 bricks.
    """
    b = np.asarray(bricks, dtype=np.int64).reshape(-1, 5)
    x, y, z, sx, sy = b.T
    pos = np.column_stack([STUD * x + STUD // 2 * sx, -BRICK_HEIGHT * (z + 1),
                           STUD * y + STUD // 2 * sy])
    along_y = sy > sx
    rot = np.where(along_y[:, None, None], ROT_ALONG_Y, ROT_IDENTITY)
    short, long_ = np.minimum(sx, sy), np.maximum(sx, sy)
    parts = []
    for s in zip(short.tolist(), long_.tolist()):
        if s not in LDRAW_PART:
            raise LayoutError(f"no LDraw part for a {s[0]} x {s[1]} brick")
        parts.append(LDRAW_PART[s])
    return pos, rot, parts


def brick_lines(layout: Layout, colors) -> list[str]:
    """The type-1 line of each brick, in the layout's row order.

    ``colors`` is one LDraw colour code or one per brick.
    """
    colors = np.broadcast_to(np.asarray(colors, dtype=np.int64), (layout.n_bricks,))
    pos, rot, parts = brick_placements(layout.bricks)
    mats = rot.reshape(-1, 9)
    return [f"1 {c} {p[0]} {p[1]} {p[2]} {' '.join(map(str, m))} {part}.dat"
            for c, p, m, part in zip(colors.tolist(), pos.tolist(), mats.tolist(), parts)]


def ldraw_text(layout: Layout, colors=MAIN_COLOR, *, name: str = "model.ldr",
               title: str | None = None, mpd: bool = False,
               author: str = f"legocp {__version__}") -> str:
    """The LDraw file of ``layout``: header, then one ``0 STEP`` per non-empty layer.

    Parameters
    ----------
    layout : Layout
    colors : int or (n,) array of int
        LDraw colour code(s); see :func:`brick_colors`.
    name : str
        The ``0 Name:`` line (and the ``0 FILE`` name of an ``.mpd``).
    title : str, optional
        The first line; default: ``name`` without its suffix.
    mpd : bool
        Wrap the model in ``0 FILE name`` / ``0 NOFILE``.
    """
    name = Path(name).name
    title = title or (Path(name).stem + " (legocp brick layout)")
    b = layout.bricks
    order = _layer_order(b)
    lines = brick_lines(Layout.from_bricks(layout.shape, b[order]),
                        np.broadcast_to(np.asarray(colors, dtype=np.int64),
                                        (layout.n_bricks,))[order])
    head = [f"0 {title}", f"0 Name: {name}", f"0 Author: {author}",
            "0 !LDRAW_ORG Unofficial_Model", ""]
    nx, ny, nz = layout.shape
    head.append(f"0 // legocp grid {nx} {ny} {nz}, {layout.n_bricks} bricks; "
                "voxel (x, y, z) -> LDraw (20x, -24z, 20y)")
    body = []
    z_sorted = b[order, 2]
    layers, starts = np.unique(z_sorted, return_index=True)
    ends = np.append(starts[1:], len(order))
    for layer, s, e in zip(layers.tolist(), starts.tolist(), ends.tolist()):
        body.append(f"0 // layer {layer}: {plural(e - s, 'brick')}")  # 0-based, the rows' z
        body.extend(lines[s:e])
        body.append("0 STEP")
    text = head + body
    if mpd:
        text = [f"0 FILE {name}"] + text + ["0 NOFILE"]
    return _CRLF.join(text) + _CRLF


def write_ldraw(path, layout: Layout, *, color: int | None = None,
                color_components: bool = False, title: str | None = None,
                colors=None) -> None:
    """Write ``layout`` as ``.ldr`` or ``.mpd`` (chosen by the suffix), atomically.

    ``color`` and ``color_components`` are those of :func:`brick_colors`; ``colors``, an
    LDraw colour code per brick (e.g. a coloured layout's, or a heatmap's), overrides
    both. The model of an ``.mpd`` is its one ``0 FILE``, named after the file with the
    suffix ``.ldr``.

    Raises
    ------
    LDrawError
        For another suffix.
    """
    path = Path(path)
    if path.suffix.lower() not in LDRAW_SUFFIXES:
        raise LDrawError(f"{path}: an LDraw file name ends in .ldr or .mpd")
    if colors is None:
        colors = brick_colors(layout, color, color_components)
    else:
        colors = np.asarray(colors)
        if colors.shape != (layout.n_bricks,) or colors.dtype.kind not in "ui" \
                or (layout.n_bricks and colors.min() < 0):
            raise ValueError(f"colors must be {layout.n_bricks} non-negative integer LDraw "
                             f"colour codes, one per brick, got shape {colors.shape}")
    mpd = path.suffix.lower() == ".mpd"
    # The model inside an .mpd is named like a plain .ldr, as LeoCAD and Studio name it.
    name = f"{path.stem}.ldr" if mpd else path.name
    atomic_write_text(path, ldraw_text(layout, colors, name=name, title=title, mpd=mpd))


# ---------------------------------------------------------------------------------------
# Reading


def read_ldraw(path, shape=None) -> Layout:
    """Read an ``.ldr`` or ``.mpd`` file of standard bricks back into a layout.

    Parameters
    ----------
    path : path-like
    shape : tuple of 3 int, optional
        The grid shape; default: the file's ``0 // legocp grid`` comment, else the
        bounding box of the bricks after shifting them to start at 0.

    Returns
    -------
    Layout
        Bricks in file order (the writer emits them by layer, then y, then x).

    Raises
    ------
    LDrawError
        For an unreadable file, a part other than the 11 bricks, a brick that is not upright
        or not on the stud grid, or bricks outside the grid.

    Notes
    -----
    Submodels of an ``.mpd`` (type-1 lines naming another ``0 FILE`` of the same file) are
    flattened with their transformations; colours and lines of types 2-5 are ignored.
    """
    from ..limits import file_problem

    problem = file_problem(path)
    if problem:
        raise LDrawError(problem)
    try:
        text = Path(path).read_text(encoding="utf-8", errors="replace")
    except OSError as exc:
        raise LDrawError(f"{path}: cannot read ({exc.strerror or exc})") from None
    try:
        return read_ldraw_text(text, shape)
    except LDrawError as exc:
        raise LDrawError(f"{path}: {exc}") from None


def read_ldraw_text(text: str, shape=None) -> Layout:
    """:func:`read_ldraw` on the text of a file."""
    files = _split_files(text)
    main = next(iter(files))
    grid = shape
    if grid is None:
        for _, line in files[main]:
            m = _GRID_RE.match(line)
            if m:
                grid = tuple(int(g) for g in m.groups())
                break
    refs = _flatten(files, main, np.eye(3), np.zeros(3), set())
    if not refs:
        raise LDrawError("no brick in the file")
    rows = _brick_rows(refs)
    if grid is None:
        rows[:, :3] -= rows[:, :3].min(axis=0)
        grid = tuple(int(v) for v in (rows[:, :3] + np.column_stack(
            [rows[:, 3], rows[:, 4], np.ones(len(rows), np.int64)])).max(axis=0))
    from ..limits import grid_problem

    problem = grid_problem(grid, "the model's grid")  # before its owner grid
    if problem:
        raise LDrawError(problem)
    try:
        layout = Layout.from_bricks(grid, rows)
        layout.owner  # noqa: B018 - checks that every brick lies in the grid
    except LayoutError as exc:
        raise LDrawError(str(exc)) from None
    return layout


def _split_files(text: str) -> dict[str, list[tuple[int, str]]]:
    """``{file name (lower case): [(line number, line), ...]}``, the main model first.

    Without ``0 FILE`` lines the whole text is one file named ``''``; with them (``.mpd``),
    lines outside every ``0 FILE`` ... ``0 NOFILE`` block are ignored.
    """
    lines = [(number, raw.strip()) for number, raw in enumerate(text.splitlines(), start=1)]
    heads = [line.split() for _, line in lines]
    if not any(len(h) >= 3 and h[0] == "0" and h[1].upper() == "FILE" for h in heads):
        return {"": lines}
    files: dict[str, list[tuple[int, str]]] = {}
    current = None
    for (number, line), h in zip(lines, heads):
        if len(h) >= 3 and h[0] == "0" and h[1].upper() == "FILE":
            current = " ".join(h[2:]).replace("\\", "/").lower()
            files.setdefault(current, [])
        elif len(h) >= 2 and h[0] == "0" and h[1].upper() == "NOFILE":
            current = None
        elif current is not None:
            files[current].append((number, line))
    return files


def _flatten(files, name, rot, pos, stack) -> list[tuple[int, str, np.ndarray, np.ndarray]]:
    """Every part reference of file ``name`` as ``(line, part, rotation, position)``."""
    if name in stack:
        raise LDrawError(f"submodel {name!r} includes itself")
    out = []
    for number, line in files[name]:
        tokens = line.split()
        if not tokens or tokens[0] != "1":
            continue  # comments, meta commands, STEP, and geometry of types 2-5
        if len(tokens) < 15:
            raise LDrawError(f"line {number}: a type-1 line needs 15 fields: {line!r}")
        try:
            vals = np.array([float(t) for t in tokens[2:14]])
        except ValueError:
            raise LDrawError(f"line {number}: non-numeric field in {line!r}") from None
        if not (np.isfinite(vals).all() and np.abs(vals).max() < 1e12):
            raise LDrawError(f"line {number}: a field is not a finite number of a "
                             f"sensible size (below 1e12) in {line[:80]!r}")
        ref = " ".join(tokens[14:]).replace("\\", "/").lower()
        r = rot @ vals[3:].reshape(3, 3)
        p = pos + rot @ vals[:3]
        if ref in files:
            out.extend(_flatten(files, ref, r, p, stack | {name}))
            continue
        part = ref.rsplit("/", 1)[-1]
        part = part[:-4] if part.endswith(".dat") else part
        if part not in _PART_SIZE:
            raise LDrawError(f"line {number}: part {ref!r} is not one of the 11 standard "
                             f"bricks ({', '.join(sorted(_PART_SIZE))})")
        out.append((number, part, r, p))
    return out


def _brick_rows(refs) -> np.ndarray:
    """Brick rows ``(x, y, z, sx, sy)`` of placed parts; each must be upright on the grid."""
    n = len(refs)
    rot = np.array([r for _, _, r, _ in refs]).reshape(n, 3, 3)
    pos = np.array([p for _, _, _, p in refs]).reshape(n, 3)
    size = np.array([_PART_SIZE[part] for _, part, _, _ in refs], dtype=np.int64)
    numbers = [number for number, _, _, _ in refs]
    # Upright: Y stays Y, and local X goes to world +-X or +-Z (a quarter turn about Y).
    r = np.rint(rot)
    orthonormal = np.all(np.einsum("nij,nkj->nik", r, r) == np.eye(3), axis=(1, 2))
    upright = (np.abs(rot - r).max(axis=(1, 2)) < 1e-3) & orthonormal \
        & (np.rint(np.linalg.det(r)) == 1) & np.all(r[:, :, 1] == [0, 1, 0], axis=1)
    if not upright.all():
        i = int(np.argmin(upright))
        raise LDrawError(f"line {numbers[i]}: brick is not upright on the stud grid "
                         f"(rotation {rot[i].round(4).ravel().tolist()})")
    long_along_x = r[:, 0, 0] != 0
    sx = np.where(long_along_x, size[:, 1], size[:, 0])
    sy = np.where(long_along_x, size[:, 0], size[:, 1])
    # Invert X = 20 x + 10 sx, Z = 20 y + 10 sy, Y = -24 (z + 1).
    grid = np.column_stack([(pos[:, 0] - STUD // 2 * sx) / STUD,
                            (pos[:, 2] - STUD // 2 * sy) / STUD,
                            -pos[:, 1] / BRICK_HEIGHT - 1])
    far = ~np.isfinite(grid).all(axis=1) | (np.abs(grid).max(axis=1) >= 2**31)
    if far.any():
        i = int(np.argmax(far))
        raise LDrawError(f"line {numbers[i]}: brick at LDraw {pos[i].tolist()} is too far "
                         "out (beyond 32-bit grid coordinates)")
    cells = np.rint(grid)
    off = np.abs(grid - cells).max(axis=1) > 1e-3
    if off.any():
        i = int(np.argmax(off))
        raise LDrawError(f"line {numbers[i]}: brick at LDraw {pos[i].round(3).tolist()} is "
                         "not on the stud grid (X, Z multiples of 20 from the brick edge, "
                         "Y a multiple of 24)")
    return np.column_stack([cells.astype(np.int64), sx, sy])
