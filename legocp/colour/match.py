"""Perceptual colour matching: sampled colours to the nearest palette colour by CIEDE2000.

Colours are compared in CIE L*a*b* (D65) with the CIEDE2000 difference
(:mod:`legocp.colour.cie`: the published definitions in numpy, checked against
``colour-science`` in the tests; importing that library cost a coloured solve 1 s). A
difference
of about 1 is just noticeable side by side; 2-10 is clearly visible; above 20 is another
colour.

Matching is done once per *distinct* input colour (``np.unique`` over the rows), so a
texture with a few hundred distinct colours over 100,000 voxels costs a few hundred
palette comparisons, not 100,000.

Dithering
---------
With ``dither=True`` each colour picks between its two nearest palette colours c1 and c2
by ordered dithering: ``t`` is where the colour projects onto the Lab segment from c1 to c2
(0 at c1, 1 at c2, clipped), and the voxel takes c2 where ``t`` exceeds a threshold from a
4 x 4 x 4 ordered-dither pattern indexed by the voxel's position. A surface whose colour
lies between two palette colours then shows a mix of both in proportion. Vectorised; no
error diffusion (that would need a voxel-by-voxel order on a 3-D surface).

Examples
--------
>>> from legocp.colour.palette import load_palette
>>> p = load_palette("bricks")
>>> idx, de = match_colors(np.array([[250, 0, 0], [250, 250, 250]], np.uint8), p)
>>> p.codes[idx].tolist()
[4, 15]
>>> bool(de[1] < 3)
True
"""

from __future__ import annotations

import numpy as np

from .cie import ciede2000, srgb_to_lab
from .palette import Palette

__all__ = ["rgb_to_lab", "delta_e", "match_colors", "bayer_threshold"]


def _as_unit_rgb(rgb) -> np.ndarray:
    a = np.asarray(rgb)
    if a.dtype.kind in "ui":
        return a.astype(np.float64) / 255.0
    return np.clip(a.astype(np.float64), 0.0, 1.0)


def rgb_to_lab(rgb) -> np.ndarray:
    """CIE L*a*b* (D65) of sRGB colours: ``(..., 3)`` uint8 (0-255) or float (0-1)."""
    return srgb_to_lab(_as_unit_rgb(rgb))


def delta_e(lab1, lab2) -> np.ndarray:
    """CIEDE2000 difference of broadcastable ``(..., 3)`` Lab arrays."""
    return np.asarray(ciede2000(lab1, lab2), dtype=np.float64)


def bayer_threshold(cells) -> np.ndarray:
    """A threshold in (0, 1) per ``(n, 3)`` voxel from a 4 x 4 x 4 ordered-dither pattern.

    The 2-D 4 x 4 Bayer matrix is shifted by a quarter-turn per layer (z), so stacked
    layers do not repeat the same pattern; 64 distinct thresholds.
    """
    bayer = np.array([[0, 8, 2, 10], [12, 4, 14, 6], [3, 11, 1, 9], [15, 7, 13, 5]])
    c = np.asarray(cells, dtype=np.int64)
    x, y, z = c[:, 0] % 4, c[:, 1] % 4, c[:, 2] % 4
    level = bayer[(x + z) % 4, (y + 2 * z) % 4] * 4 + z
    return (level + 0.5) / 64.0


def match_colors(rgb, palette: Palette, *, dither: bool = False,
                 cells=None) -> tuple[np.ndarray, np.ndarray]:
    """The nearest palette colour (CIEDE2000) of each of ``n`` colours.

    Parameters
    ----------
    rgb : (n, 3) uint8 (0-255) or float (0-1)
    palette : Palette
    dither : bool
        Ordered dithering between the two nearest colours (see the module docstring);
        needs ``cells``.
    cells : (n, 3) int, optional
        The voxel of each colour (for the dither pattern).

    Returns
    -------
    index : (n,) int64
        Position in ``palette``.
    delta : (n,) float64
        CIEDE2000 between each colour and the palette colour it got.

    Notes
    -----
    O(u k) CIEDE2000 evaluations for u distinct colours and k palette colours.
    """
    rgb = np.asarray(rgb)
    n = len(rgb)
    if n == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.float64)
    unit = _as_unit_rgb(rgb.reshape(n, 3))
    # Quantise to 8 bits before the unique: float averages of textures are all distinct.
    q = np.rint(unit * 255).astype(np.int64)
    key = (q[:, 0] << 16) | (q[:, 1] << 8) | q[:, 2]
    uniq, inverse = np.unique(key, return_inverse=True)
    u_rgb = np.column_stack([uniq >> 16, (uniq >> 8) & 255, uniq & 255]).astype(np.uint8)
    u_lab = rgb_to_lab(u_rgb)
    p_lab = rgb_to_lab(palette.rgb)
    d = delta_e(u_lab[:, None, :], p_lab[None, :, :])  # (u, k)
    if not dither or len(palette) < 2:
        best = np.argmin(d, axis=1)
        return best[inverse], d[np.arange(len(uniq)), best][inverse]
    if cells is None:
        raise ValueError("dithering needs the voxel of each colour (cells)")
    two = np.argsort(d, axis=1)[:, :2]
    c1, c2 = p_lab[two[:, 0]], p_lab[two[:, 1]]
    seg = c2 - c1
    t = np.einsum("ij,ij->i", u_lab - c1, seg) / np.maximum(np.einsum("ij,ij->i", seg, seg),
                                                            1e-12)
    t = np.clip(t, 0.0, 1.0)[inverse]
    pick_second = t > bayer_threshold(cells)
    chosen = np.where(pick_second, two[inverse, 1], two[inverse, 0])
    return chosen, d[inverse, chosen]
