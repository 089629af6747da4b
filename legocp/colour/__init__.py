"""Colour: LEGO palettes, perceptual matching, coloured inputs, one colour per brick.

* :mod:`legocp.colour.palette`: LDraw colour codes with RGB, BrickLink and Rebrickable
  numbers; named palettes and palette files (``--palette FILE|NAME``).
* :mod:`legocp.colour.match`: nearest palette colour by CIEDE2000 (:mod:`legocp.colour.cie`),
  optional ordered dithering.
* :mod:`legocp.colour.sample`: colours of a textured or vertex-coloured mesh's voxels.
* :mod:`legocp.colour.grid`: coloured voxel files (``.npz`` with ``rgb``, MagicaVoxel ``.vox``).
* :mod:`legocp.colour.labels`: visible voxels, colour classes, one colour per brick, and
  :func:`validate_colors`, the colour rule that every coloured layout obeys.
* :mod:`legocp.colour.cie`: sRGB, CIE L*a*b* (D65) and CIEDE2000 in numpy.
* :mod:`legocp.colour.detect`: whether an input carries colour (colour by default).
* :mod:`legocp.colour.tolerance`: ``--colour-tolerance``, the colours near a voxel's own
  that it allows (and the choice of one before the search, ``colour_choice="fixed"``).
* :mod:`legocp.colour.masks`: the allowed colours per voxel as ``uint64`` bit masks; a
  brick is legal when its cells allow a common colour, and takes the least-error one.
* :mod:`legocp.colour.classes`: one-colour placements for the prover and the colour
  boundary a proof names; :mod:`legocp.colour.certify`: colour in certificates.

The data between them is plain: ``(X, Y, Z, 3) uint8`` RGB grids, ``(X, Y, Z) int32``
label grids (-1 = any colour, ``k >= 0`` = palette position ``k``), ``(X, Y, Z) uint64``
mask grids (bit ``i`` = palette position ``bits[i]``, all ones = any colour), ``(n,)``
palette positions per brick.
"""

from .labels import (ColourError, assign_brick_colors, brick_label_range, colour_labels,
                     split_mixed_bricks, validate_colors, visible_voxels)
from .match import delta_e, match_colors, rgb_to_lab
from .palette import (BRICK_COLOURS, COLOURS, DEFAULT_PALETTE, PALETTES, Palette,
                      PaletteError, load_palette)

__all__ = [
    "BRICK_COLOURS",
    "COLOURS",
    "DEFAULT_PALETTE",
    "PALETTES",
    "ColourError",
    "Palette",
    "PaletteError",
    "assign_brick_colors",
    "brick_label_range",
    "colour_labels",
    "delta_e",
    "load_palette",
    "match_colors",
    "rgb_to_lab",
    "split_mixed_bricks",
    "validate_colors",
    "visible_voxels",
]
