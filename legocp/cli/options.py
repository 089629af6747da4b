"""The option groups and argument types that several subcommands share, each defined
once: a subcommand module adds them with one call, so that the same option reads and
checks the same everywhere.

Building a parser imports nothing of legocp's stages (``legocp --help`` stays fast):
an argument type that needs a stage imports it when it is called.
"""

from __future__ import annotations

import argparse
from pathlib import Path


# ---------------------------------------------------------------------------------------
# argument types: refused at parse time (exit 2), before any work


def positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {text}")
    return value


def nonnegative_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not value >= 0:  # also refuses NaN
        raise argparse.ArgumentTypeError(f"must be 0 or more, got {text}")
    return value


def int_at_least(low: int):
    """An argparse ``type``: an integer >= ``low``, refused at parse time (before any
    work) rather than failing later with a misleading message."""

    def check(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"must be at least {low}, got {value}")
        return value

    return check


def suffix_type(label: str, suffixes: tuple[str, ...]):
    """An argparse ``type`` that accepts a path ending in one of ``suffixes``."""

    def check(text: str) -> str:
        if Path(text).suffix.lower() not in suffixes:
            raise argparse.ArgumentTypeError(
                f"{label} file name must end in {' or '.join(suffixes)}: {text!r}")
        return text

    return check


LDRAW_PATH = suffix_type("an LDraw", (".ldr", ".mpd"))
PNG_PATH = suffix_type("a picture", (".png",))
BOM_PATH = suffix_type("a parts list", (".csv", ".json"))


def size_type(text: str) -> tuple[int, int]:
    from ..render import parse_size

    try:
        return parse_size(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def color_type(text: str) -> int:
    try:
        code = int(text)
    except ValueError:
        code = -1
    if code < 0:
        raise argparse.ArgumentTypeError(f"an LDraw colour code is an integer >= 0, "
                                         f"e.g. 71 (light bluish grey), got {text!r}")
    return code


def known_color_type(text: str) -> int:
    """:func:`color_type` that also refuses a code legocp knows no colour for, as the
    BrickLink and Rebrickable lists refuse it (``--color`` of export and instructions;
    ``--interior-color`` is checked against the solve's palette, which a palette file
    may extend)."""
    code = color_type(text)
    from ..colour.palette import unknown_codes

    if unknown_codes([code]):
        raise argparse.ArgumentTypeError(
            f"LDraw colour {code} is not one legocp knows (the 44 colours of the palette "
            f"'current', 16, 24 or a direct colour 0x2RRGGBB), e.g. 71 (light bluish grey)")
    return code


# ---------------------------------------------------------------------------------------
# single options that several subcommands take


def add_up(p: argparse.ArgumentParser, what: str = "input file") -> None:
    p.add_argument("--up", choices=["x", "y", "z"], default=None,
                   help=f"up axis of the {what} (default: z for numpy, y for binvox)")


def add_volume(p: argparse.ArgumentParser, help: str) -> None:
    p.add_argument("--volume", type=positive_float, default=0.7, help=help)


def add_seed(p: argparse.ArgumentParser) -> None:
    p.add_argument("--seed", type=int, default=0, help="random seed (default: 0)")


def add_json(p: argparse.ArgumentParser,
             help: str = "print one JSON line on stdout") -> None:
    p.add_argument("--json", action="store_true", help=help)


def add_quiet(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quiet", action="store_true", help="no progress display")


# ---------------------------------------------------------------------------------------
# option groups


def add_physics_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--support", choices=["table", "plate"], default="table",
                   help="what the bottom layer stands on for the stability analysis: a "
                        "table (pushes only) or a baseplate (its studs hold it down too; "
                        "default: table)")
    p.add_argument("--physics-time", type=positive_float, default=None, metavar="S",
                   help="wall-clock seconds for the stability analysis; past them it is "
                        "undecided (default: no clock, its solvers stop on iteration "
                        "budgets, so the verdict does not depend on the machine's load)")


def add_colour_options(p: argparse.ArgumentParser, interior: bool = True) -> None:
    g = p.add_argument_group("colour (legocp.colour)")
    which = g.add_mutually_exclusive_group()
    which.add_argument("--colors", action="store_true",
                       help="build in the input's colours, and fail if it has none. Inputs "
                            "that carry colour are coloured by default: a textured or "
                            "vertex-coloured mesh (.obj+.mtl+image, .glb, .ply), a coloured "
                            ".npz (voxels + rgb) or a MagicaVoxel .vox; visible voxels keep "
                            "their nearest palette colour (CIEDE2000), each brick has one "
                            "colour")
    which.add_argument("--no-colors", action="store_true",
                       help="ignore the input's colours: one grey model")
    g.add_argument("--palette", default="bricks", metavar="NAME|FILE",
                   help="LEGO colours to match: bricks (default: 12 colours all 11 bricks "
                        "are made in), current (44 solid colours in production), grey, or "
                        "an LDConfig.ldr / CSV file (ldraw,name,rgb)")
    g.add_argument("--dither", action="store_true",
                   help="ordered dithering between the two nearest palette colours")
    g.add_argument("--colour-tolerance", type=nonnegative_float, default=0.0, metavar="DE",
                   help="let a visible voxel take any palette colour at most DE (CIEDE2000) "
                        "worse than its nearest, chosen to save bricks (default: 0, the "
                        "nearest colour)")
    if interior:
        g.add_argument("--interior-color", type=color_type, default=None, metavar="N",
                       help="LDraw colour of bricks that show no face (default: the colour "
                            "most bricks have)")


def add_mesh_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--no-orient", dest="orient", action="store_false",
                   help="do not rotate about z to line the dominant side faces up with x/y")
    p.add_argument("--up", choices=["x", "y", "z"], default="z",
                   help="up axis of the mesh file, turned to +z (default: z)")
    add_allow_open(p)


def add_allow_open(p: argparse.ArgumentParser) -> None:
    p.add_argument("--allow-open", action="store_true",
                   help="accept a mesh whose surface stays open after repair: voxelize it "
                        "and fill what the voxels enclose")


def add_layout_input(p: argparse.ArgumentParser) -> None:
    p.add_argument("layout", help="layout file (legocp JSON from 'solve --out', or LDraw "
                   ".ldr/.mpd)")
    p.add_argument("--voxels", help="voxel grid the layout must be a legal layout of "
                   "(default: the layout's source file, when it exists)")

