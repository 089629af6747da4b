"""Reading what the subcommands take: a voxel grid or mesh (with the source record that
lets later commands re-create the same voxels), and a layout checked against its voxels.
Each turns the stage's own error into a :class:`~legocp.cli.common.UserError`.
"""

from __future__ import annotations

import sys
from pathlib import Path

from .common import Progress, UserError, raise_lazy_error


def default_model() -> Path:
    """The bundled default model (see data/README.md)."""
    from .. import DEFAULT_MODEL

    return DEFAULT_MODEL


def load_input(path: str | None, up: str | None, volume: float = 0.7):
    """``(path, voxels)`` of a grid file or mesh (voxelized at ``volume`` litres)."""
    src, voxels, _ = load_input_source(path, up, volume)
    return src, voxels


def load_input_source(path: str | None, up: str | None, volume: float = 0.7,
                      allow_open: bool = False):
    """``(path, voxels, source record)``; the record goes into layout files so that
    ``export``, ``render``, ``prove`` and ``analyze`` re-create the same voxels
    (legocp.source). ``allow_open``: a mesh may stay open (``--allow-open``)."""
    from ..source import load_input as load_source
    from ..voxels import VoxelError

    src = Path(path) if path else default_model()
    progress = Progress("voxelize")
    try:
        voxels, record = load_source(src, up=up, volume=volume, allow_open=allow_open,
                                     progress=progress)
    except VoxelError as exc:
        raise UserError(str(exc)) from None
    except ValueError as exc:
        # legocp.mesh (and its MeshError) is imported only for a mesh input
        raise_lazy_error(exc, "legocp.mesh", "MeshError")
        raise
    finally:
        progress.done()
    return src, voxels, record


def layout_inputs(args) -> list:
    """The files a command that reads a layout reads: the layout and ``--voxels``, for
    :func:`~legocp.cli.common.check_outputs` (the recorded source is found only later,
    and no output suffix is a voxel or mesh file's)."""
    return [(args.layout, None), (getattr(args, "voxels", None), "--voxels")]


def wants_colour(args) -> bool:
    """Is this a coloured run? ``--colors``: yes; ``--no-colors``: no; else when the
    input carries colour (:func:`legocp.colour.detect.carries_colour`), except under
    ``--hollow``, which builds one colour unless ``--colors`` asks."""
    if getattr(args, "colors", False):
        return True
    if getattr(args, "no_colors", False) or getattr(args, "hollow", None) is not None:
        return False
    from ..colour.detect import carries_colour

    return carries_colour(args.input) if args.input else False


def load_coloured_input(args):
    """``(path, voxels, source record, ColouredShape)`` of a coloured input (with the
    run's ``--palette``, ``--dither`` and ``--colour-tolerance``)."""
    from ..colour.colored import coloured_input
    from ..colour.palette import PaletteError
    from ..mesh import PITCH, MeshError
    from ..source import MESH_KIND, source_record
    from ..voxels import VoxelError

    src = Path(args.input) if args.input else default_model()
    progress = Progress("voxelize")
    try:
        shape = coloured_input(src, palette=args.palette, dither=args.dither, up=args.up,
                               volume=args.volume, allow_open=getattr(args, "allow_open", False),
                               progress=progress, tolerance=getattr(args, "colour_tolerance", 0.0))
    except (VoxelError, MeshError, PaletteError) as exc:
        raise UserError(str(exc)) from None
    finally:
        progress.done()
    if shape.voxelization is not None:
        record = source_record(src, shape.solid, kind=MESH_KIND, up=args.up or "z",
                               volume=args.volume, orient=True,
                               angle=shape.voxelization.angle, pitch=PITCH,
                               allow_open=getattr(args, "allow_open", False))
    else:
        record = source_record(src, shape.solid, up=args.up)
    return src, shape.solid, record, shape


def load_checked_layout(args):
    """The layout of ``args.layout``, checked against ``args.voxels`` (or its source)."""
    from ..export import ExportInputError, load_checked_layout as load_checked

    try:
        return load_checked(args.layout, args.voxels)[0]
    except ExportInputError as exc:
        raise UserError(str(exc)) from None


def warn_unknown_colours(codes, command: str) -> None:
    """One line on stderr when a layout file's own colours include LDraw codes legocp
    knows no colour for (from a palette file, or written by hand): they are written as
    they are; a shop list refuses them (``--color`` refuses them at once)."""
    if codes is None:
        return
    from ..colour.palette import unknown_codes

    bad = unknown_codes(codes)
    if bad:
        import sys

        print(f"legocp {command}: warning: LDraw colour(s) {bad} of the layout are not "
              f"colours legocp knows: drawn grey, written to LDraw as they are (viewers "
              f"show them as they please); BrickLink and Rebrickable lists refuse them",
              file=sys.stderr)


def stored_colors(args, layout):
    """The layout file's own LDraw colour per brick (a coloured solve), or None."""
    from ..colour.colored import read_layout_colors

    return read_layout_colors(args.layout, layout.n_bricks)
