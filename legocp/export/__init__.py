"""Exports of a finished layout: LDraw models with build steps and parts lists.

* :mod:`legocp.export.ldraw` writes ``.ldr`` / ``.mpd`` files of the 11 standard bricks,
  one ``0 STEP`` per layer, and reads them back (:func:`read_ldraw`).
* :mod:`legocp.export.bom` counts the parts, overall and per layer (CSV or JSON).
* :mod:`legocp.export.bricklink` and :mod:`legocp.export.rebrickable` write orderable parts
  lists: a BrickLink wanted list (XML) and a Rebrickable parts CSV.

:func:`write_outputs` is the one call the command line makes after a solve;
:func:`load_checked_layout` reads a layout file for ``legocp export`` and
``legocp render`` and checks it against its voxel grid.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..layout import Layout
from .bom import parts_list, write_parts_list
from .ldraw import (LDRAW_SUFFIXES, LDrawError, brick_colors, component_ranks, ldraw_text,
                    read_ldraw, write_ldraw)

__all__ = [
    "ExportInputError",
    "LDrawError",
    "brick_colors",
    "component_ranks",
    "ldraw_text",
    "load_checked_layout",
    "parts_list",
    "read_ldraw",
    "write_ldraw",
    "write_outputs",
    "write_parts_list",
]


class ExportInputError(ValueError):
    """A layout that cannot be exported: unreadable, of another format or version, or not
    a legal layout of its voxel grid. The message is one line for the user."""


def load_checked_layout(path, voxels=None) -> tuple[Layout, Path | None]:
    """Read a layout (legocp JSON, or LDraw ``.ldr``/``.mpd``) and check that it is legal.

    :func:`legocp.source.load_layout` with its errors as :class:`ExportInputError`.

    Parameters
    ----------
    path : path-like
        The layout file.
    voxels : path-like, optional
        The voxel grid to check the layout against. Default: the input the layout
        records (``source``), re-created and checked against its sha256 (a mesh is
        voxelized again with the recorded volume, up axis and orientation); a layout that
        records no input is checked against the cells it covers (legal sizes, inside the
        grid, no overlaps).

    Returns
    -------
    layout : Layout
    checked_against : Path or None
        The voxel file used for the check.

    Raises
    ------
    ExportInputError
        Unreadable layout, recorded input gone or changed, or not a legal layout.
    """
    from ..source import SourceError, load_layout

    try:
        got = load_layout(path, voxels)
    except SourceError as exc:
        raise ExportInputError(str(exc)) from None
    return got.layout, got.against


def write_outputs(layout: Layout, *, ldraw=None, render=None, bom=None,
                  color: int | None = None, color_components: bool = False,
                  size: tuple[int, int] | None = None, colors=None,
                  bricklink=None, rebrickable=None, palette=None) -> list[Path]:
    """Write any of an LDraw model, a picture and a parts list of ``layout``.

    Parameters
    ----------
    layout : Layout
    ldraw, render, bom : path-like, optional
        ``.ldr``/``.mpd`` file, ``.png`` picture, ``.csv``/``.json`` parts list.
    color, color_components
        LDraw colours, see :func:`brick_colors`.
    size : (width, height), optional
        Picture size in pixels.
    colors : (n,) int, optional
        LDraw colour code per brick (a coloured layout); overrides ``color`` and
        ``color_components``, and the picture shows the bricks in these colours.
    bricklink, rebrickable : path-like, optional
        A BrickLink wanted list (XML) and a Rebrickable parts CSV, with the colour numbers
        of ``palette`` (default ``'current'``; see :mod:`legocp.colour.palette`).

    Returns
    -------
    list of Path
        The files written.
    """
    written = []
    coloured = colors is not None
    colors = brick_colors(layout, color, color_components) if colors is None \
        else np.asarray(colors, dtype=np.int64)
    if bricklink is not None or rebrickable is not None:
        # a colour without a shop number is refused before anything is written
        from .bricklink import order_rows

        for shop, path in (("bricklink", bricklink), ("rebrickable", rebrickable)):
            if path is not None:
                order_rows(layout, colors, shop, palette)
    if ldraw is not None:
        write_ldraw(ldraw, layout, colors=colors)
        written.append(Path(ldraw))
    if bricklink is not None:
        from .bricklink import write_wanted_list

        write_wanted_list(bricklink, layout, colors, palette)
        written.append(Path(bricklink))
    if rebrickable is not None:
        from .rebrickable import write_rebrickable_csv

        write_rebrickable_csv(rebrickable, layout, colors, palette)
        written.append(Path(rebrickable))
    if bom is not None:
        write_parts_list(bom, layout, colors)
        written.append(Path(bom))
    if render is not None:
        from ..render import DEFAULT_SIZE, render_model

        brick_rgb = None
        if coloured:
            from ..colour.colored import colour_rgb_of_codes

            brick_rgb = colour_rgb_of_codes(colors)
        render_model(layout, render, size=size or DEFAULT_SIZE, brick_rgb=brick_rgb)
        written.append(Path(render))
    return written

