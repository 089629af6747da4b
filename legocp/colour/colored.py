"""Coloured shapes end to end: input -> matched colours and labels -> brick colours -> error.

:func:`coloured_input` reads any coloured input (a textured or vertex-coloured mesh, a
coloured ``.npz`` or a MagicaVoxel ``.vox``; see :mod:`legocp.colour.sample` and
:mod:`legocp.colour.grid`), matches each voxel's colour to the palette (CIEDE2000) and
returns the label grid for :func:`legocp.solve.solve`. After the solve,
:func:`colour_layout` gives each brick its colour and measures the colour error of the
visible faces.

Examples
--------
>>> solid = np.ones((4, 2, 1), bool)
>>> rgb = np.zeros((4, 2, 1, 3), np.uint8); rgb[:2] = (200, 0, 0); rgb[2:] = (240, 240, 240)
>>> shape = coloured_grid(solid, rgb, "bricks")
>>> np.unique(shape.labels).tolist()  # palette positions of Red and White
[3, 5]
>>> from legocp.layout import Layout
>>> lay = Layout.from_bricks((4, 2, 1), [[0, 0, 0, 2, 2], [2, 0, 0, 2, 2]])
>>> codes, stats = colour_layout(lay, shape)
>>> codes.tolist(), stats["colors"]
([4, 15], 2)
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..layout import Layout
from .labels import colour_labels, visible_voxels
from .match import delta_e, match_colors, rgb_to_lab
from .palette import Palette, load_palette

__all__ = ["ColouredShape", "coloured_grid", "coloured_input", "colour_layout",
           "visible_face_error", "height_bands", "read_layout_colors", "colour_rgb_of_codes"]


@dataclass
class ColouredShape:
    """A solid with a colour per voxel, matched to a palette.

    Attributes
    ----------
    solid : (X, Y, Z) bool
    rgb : (X, Y, Z, 3) uint8
        The input (sampled) colour of each voxel.
    palette : Palette
    labels : (X, Y, Z) int32
        Palette position of each visible voxel, -1 elsewhere.
    visible : (X, Y, Z) bool
    info : dict
        How the colours were obtained (sampling statistics for meshes).
    voxelization : optional
        The :class:`legocp.mesh.Voxelization` of a mesh input.
    masks : (X, Y, Z) uint64, optional
        The colours each voxel allows (:mod:`legocp.colour.masks`; bit ``i`` is palette
        position ``bits[i]``): one bit per visible voxel at tolerance 0, the colours within
        the tolerance otherwise, all ones on hidden voxels. Default: those of ``labels``.
    bits : (B,) int64, optional
    """

    solid: np.ndarray
    rgb: np.ndarray
    palette: Palette
    labels: np.ndarray
    visible: np.ndarray
    info: dict = field(default_factory=dict)
    voxelization: object = None
    masks: np.ndarray | None = None
    bits: np.ndarray | None = None

    def __post_init__(self):
        if self.masks is None:
            from .masks import label_masks

            self.masks, self.bits = label_masks(self.labels)

    @property
    def chooses(self) -> bool:
        """Do some visible voxels allow more than one colour (the search chooses)?"""
        from .masks import ALL

        m = self.masks[(self.masks != ALL)]
        return bool(((m & (m - np.uint64(1))) != 0).any())

    def search_colour(self) -> np.ndarray:
        """What :func:`legocp.solve.solve` takes as ``labels``: the label grid when each
        visible voxel has one colour (proofs and certificates on the classes, as before),
        else the mask grid (the prover then reasons on the masks)."""
        return self.masks if self.chooses else self.labels

    def colour_names(self) -> list[str]:
        """Names for :meth:`search_colour`'s classes: by palette position for labels, by
        bit for masks."""
        if self.chooses:
            return [str(self.palette.names[int(b)]) for b in self.bits]
        return [str(n) for n in self.palette.names]


#: How a colour tolerance is used (``coloured_grid(colour_choice=...)``): "search" (the
#: default), the windows choose each brick's colour among those its voxels allow;
#: "fixed", the colours are chosen once before the search
#: (:func:`legocp.colour.tolerance.choose_colours`) and kept. On bob at 0.7 and 7 L the
#: search's choice needs fewer bricks at every tolerance (``experiments/bench_colour.py``,
#: README "Colour"); choosing before the search for the warm start only was tried and
#: saved nothing over it.
COLOUR_CHOICES = ("search", "fixed")


def coloured_grid(solid: np.ndarray, rgb: np.ndarray, palette="bricks", *,
                  dither: bool = False, info: dict | None = None,
                  tolerance: float = 0.0, colour_choice: str = "search",
                  table: bool | None = None) -> ColouredShape:
    """Match the visible voxels' colours of ``solid`` to ``palette`` (name, file or
    :class:`Palette`).

    ``tolerance`` (CIEDE2000, ``--colour-tolerance``) lets each visible voxel take any
    palette colour that close to its own (:func:`legocp.colour.tolerance.allowed_colours`);
    ``colour_choice`` (:data:`COLOUR_CHOICES`) says who chooses among them. 0 keeps the
    matches. ``table``: whether the bottom of layer 0 is seen (default
    :data:`legocp.colour.labels.TABLE_SEEN`; :func:`legocp.colour.labels.seen_faces`)."""
    from .labels import TABLE_SEEN

    solid = np.asarray(solid, dtype=bool)
    pal = load_palette(palette)
    table = TABLE_SEEN if table is None else bool(table)
    visible = visible_voxels(solid, table)
    cells = np.argwhere(visible)
    idx, de = match_colors(np.asarray(rgb)[visible], pal, dither=dither, cells=cells)
    index = np.full(solid.shape, -1, dtype=np.int32)
    index[visible] = idx
    chosen = None
    if tolerance < 0:
        raise ValueError(f"a colour tolerance is a CIEDE2000 difference >= 0, not "
                         f"{tolerance:g}")
    if colour_choice not in COLOUR_CHOICES:
        raise ValueError(f"colour_choice must be one of {COLOUR_CHOICES}, not "
                         f"{colour_choice!r}")
    masks = bits = None
    if tolerance > 0:
        from .masks import tolerance_masks
        from .tolerance import allowed_colours, choose_colours

        if colour_choice == "fixed":
            index, chosen = choose_colours(solid, rgb, pal, index, tolerance, visible=visible)
            idx = index[visible]
        else:  # the labels keep the matched colours, the masks what each voxel allows
            matched = colour_labels(solid, index, visible=visible)
            allowed, _ = allowed_colours(np.asarray(rgb)[visible], pal, tolerance,
                                         matched[visible])
            masks, bits = tolerance_masks(matched, allowed, visible)
            chosen = {"tolerance": float(tolerance),
                      "allowed_mean": round(float(allowed.sum(axis=1).mean()), 3)
                      if len(allowed) else 0.0}
        chosen["choice"] = colour_choice
    labels = colour_labels(solid, index, visible=visible)
    info = dict(info or {})
    if chosen is not None:
        info["tolerance"] = chosen
    info.update(palette=pal.name, dither=bool(dither), visible_voxels=int(visible.sum()),
                table=table,
                match_delta_e_mean=float(de.mean()) if len(de) else 0.0,
                colors_used=int(len(np.unique(idx))))
    return ColouredShape(solid, np.asarray(rgb, np.uint8), pal, labels, visible, info,
                         masks=masks, bits=bits)


def height_bands(solid: np.ndarray, colours=((180, 0, 0), (250, 200, 10), (30, 90, 168),
                                             (244, 244, 244))) -> np.ndarray:
    """A colouring recipe for uncoloured shapes: ``len(colours)`` equal bands by height.

    Returns ``(X, Y, Z, 3) uint8`` (band ``k`` holds layers ``z`` with
    ``floor(k_bands * z / Z) == k``). Used by the colour benchmark on BRICKS shapes.
    """
    solid = np.asarray(solid, bool)
    Z = solid.shape[2]
    band = (np.arange(Z) * len(colours)) // max(Z, 1)
    rgb = np.zeros(solid.shape + (3,), np.uint8)
    rgb[:] = np.asarray(colours, np.uint8)[band][None, None, :, :]
    rgb[~solid] = 0
    return rgb


def coloured_input(path, *, palette="bricks", dither: bool = False, up: str | None = None,
                   volume: float = 0.7, orient: bool = True, allow_open: bool = False,
                   progress=None, tolerance: float = 0.0, colour_choice: str = "search",
                   table: bool | None = None) -> ColouredShape:
    """Read a coloured mesh (voxelized at ``volume`` litres) or coloured grid file.

    Raises
    ------
    legocp.voxels.VoxelError, legocp.mesh.MeshError, PaletteError
        For unusable input, one line each.
    """
    from ..mesh import LITRE

    path = Path(path)
    pal = load_palette(palette)  # a bad palette fails before minutes of voxelizing
    suffix = path.suffix.lower()
    if suffix in (".npz", ".vox"):
        from .grid import load_colored_voxels

        solid, rgb = load_colored_voxels(path)
        return coloured_grid(solid, rgb, pal, dither=dither, info={"input": "grid"},
                             tolerance=tolerance, colour_choice=colour_choice, table=table)
    if suffix in (".npy", ".binvox"):
        from ..voxels import VoxelError

        raise VoxelError(f"{path}: a {suffix} grid has no colours; give a .npz with "
                         "'voxels' and 'rgb' (or 'ldraw'), a MagicaVoxel .vox or a "
                         "coloured mesh")
    from .sample import mesh_colors

    vox, rgb, info = mesh_colors(path, volume * LITRE, orient=orient, up=up or "z",
                                 allow_open=allow_open, progress=progress)
    shape = coloured_grid(vox.solid, rgb, pal, dither=dither,
                          info={"input": "mesh", **info}, tolerance=tolerance,
                          colour_choice=colour_choice, table=table)
    shape.voxelization = vox
    return shape


def visible_face_error(layout: Layout, shape: ColouredShape,
                       palette_index: np.ndarray) -> np.ndarray:
    """CIEDE2000 between each visible voxel's input colour and its brick's colour, one
    value per visible voxel *face* (a voxel with two open faces counts twice)."""
    from .labels import seen_faces

    cells, _ = seen_faces(shape.solid, shape.info.get("table"))
    if len(cells) == 0:
        return np.zeros(0)
    brick = layout.owner[cells[:, 0], cells[:, 1], cells[:, 2]]
    target = rgb_to_lab(shape.rgb[cells[:, 0], cells[:, 1], cells[:, 2]])
    got = rgb_to_lab(shape.palette.rgb[np.asarray(palette_index)[brick]])
    return delta_e(target, got)


def colour_layout(layout: Layout, shape: ColouredShape,
                  interior_code: int | None = None) -> tuple[np.ndarray, dict]:
    """LDraw colour code per brick of a colour-legal layout, and colour statistics.

    Parameters
    ----------
    layout : Layout
        A layout of ``shape.solid`` in which no brick covers two labels (as
        :func:`legocp.solve.solve` with ``labels`` returns).
    shape : ColouredShape
    interior_code : int, optional
        LDraw code of bricks that show no face (``--interior-color``); default: the colour
        most bricks have. It must be in the palette.

    Returns
    -------
    codes : (n,) int64
        LDraw colour codes.
    stats : dict
        ``colors`` (distinct colours used), ``delta_e_mean`` and ``delta_e_p95`` (CIEDE2000
        of visible faces against the input colours) and ``interior_bricks``.

    Raises
    ------
    legocp.colour.labels.ColourError, PaletteError
    """
    from ..layout import LayoutError, validate_layout
    from .labels import ColourError
    from .masks import ALL, brick_masks, brick_colours

    interior = None
    if interior_code is not None:
        interior = int(shape.palette.index_of([interior_code])[0])
    cells, weight = visible_face_cells(shape)
    bits = np.asarray(shape.bits, np.int64)
    cost = None
    if len(cells) and len(bits):  # each visible voxel's CIEDE2000 in each bit's colour
        from .tolerance import allowed_colours

        rgb = shape.rgb[cells[:, 0], cells[:, 1], cells[:, 2]]
        cost = allowed_colours(rgb, shape.palette, 0.0, np.zeros(len(cells), np.int64))[1]
        cost = cost[:, bits]
    index = brick_colours(layout, shape.masks, bits, cells=cells, cost=cost, weight=weight,
                          interior=interior)
    try:
        validate_layout(shape.solid, layout, colour_masks=shape.masks, colour_bits=bits,
                        colours=index)
    except LayoutError as exc:
        raise ColourError(str(exc)) from None
    de = visible_face_error(layout, shape, index)
    if shape.chooses and "tolerance" in shape.info:  # visible voxels off their match
        vis = np.argwhere(shape.visible & (shape.labels >= 0))
        got = index[layout.owner[tuple(vis.T)]]
        shape.info["tolerance"]["recoloured"] = int((got != shape.labels[tuple(vis.T)]).sum())
    stats = {"palette": shape.palette.name, "colors": int(len(np.unique(index))),
             "delta_e_mean": float(de.mean()) if len(de) else 0.0,
             "delta_e_p95": float(np.percentile(de, 95)) if len(de) else 0.0,
             "interior_bricks": int((brick_masks(layout, shape.masks) == ALL).sum())}
    return shape.palette.codes[index], stats


def visible_face_cells(shape: ColouredShape) -> tuple[np.ndarray, np.ndarray]:
    """``(cells, faces)``: the visible voxels (``(k, 3)``) and how many of their faces
    show (what a voxel's colour error weighs in its brick's choice of colour)."""
    from .labels import seen_faces

    faces, _ = seen_faces(shape.solid, shape.info.get("table"))
    if len(faces) == 0:
        return np.zeros((0, 3), np.int64), np.zeros(0)
    cells, count = np.unique(faces.astype(np.int64), axis=0, return_counts=True)
    return cells, count.astype(np.float64)


def read_layout_colors(path, n_bricks: int) -> np.ndarray | None:
    """LDraw colour codes per brick stored with a layout file, or None.

    A legocp JSON layout keeps them in ``colors`` (:func:`legocp.layout.layout_document`);
    an LDraw file in the colour field of its type-1 lines, in the order
    :func:`legocp.export.ldraw.read_ldraw` reads the bricks. Files of one colour
    (e.g. every brick 71) count as coloured too; JSON files without ``colors`` give None.
    """
    import json

    path = Path(path)
    if path.suffix.lower() in (".ldr", ".mpd"):
        codes = []
        for line in path.read_text(encoding="utf-8", errors="replace").splitlines():
            t = line.split()
            if len(t) >= 15 and t[0] == "1" and t[1].isdigit():
                codes.append(int(t[1]))
        return np.array(codes, np.int64) if len(codes) == n_bricks else None
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    colors = doc.get("colors") if isinstance(doc, dict) else None
    if isinstance(colors, list) and len(colors) == n_bricks:
        return np.asarray(colors, dtype=np.int64)
    return None


def colour_rgb_of_codes(codes) -> np.ndarray:
    """``(n, 3) uint8`` RGB of LDraw codes from the ``current`` palette; codes it lacks
    (e.g. from a palette file) are grey."""
    pal = load_palette("current")
    codes = np.asarray(codes, np.int64)
    out = np.full((len(codes), 3), 150, np.uint8)
    known = np.isin(codes, pal.codes)
    if known.any():
        out[known] = pal.rgb_of(codes[known])
    return out
