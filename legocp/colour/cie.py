"""sRGB, CIE L*a*b* (D65) and CIEDE2000 in numpy: the colour science legocp needs.

Three steps, each the published definition:

* the sRGB transfer function of IEC 61966-2-1 (:func:`srgb_to_linear`,
  :func:`linear_to_srgb`);
* linear sRGB to CIE XYZ by the matrix of IEC 61966-2-1 (its four-decimal figures, as
  ``colour-science`` uses them), then CIE 1976 L*a*b* relative to the D65 white of
  chromaticity (0.3127, 0.3290) (:func:`srgb_to_lab`);
* the CIEDE2000 colour difference with kL = kC = kH = 1 as written out by Sharma, Wu and
  Dalal, "The CIEDE2000 color-difference formula: implementation notes, supplementary test
  data, and mathematical observations" (Color Res. Appl. 30, 2005) (:func:`ciede2000`).

They were computed by ``colour-science`` before; importing it costs about 1 s of CPU
and 80 MB (it loads matplotlib and scipy.interpolate for its plotting module), which made
a coloured solve of bob at 0.7 L take 2.1 times the CPU of the uncoloured one.
``tests/test_colour.py`` checks these functions against ``colour-science`` (a test
dependency) on random colours and against Sharma et al.'s 34 test pairs.

Examples
--------
>>> lab = srgb_to_lab(np.array([[255, 255, 255], [255, 0, 0]], np.uint8))
>>> np.round(lab, 2).tolist()   # the rounded matrix puts white a hair off D65
[[100.0, 0.01, 0.0], [53.23, 80.11, 67.22]]
>>> round(float(ciede2000([50.0, 2.6772, -79.7751], [50.0, 0.0, -82.7485])), 4)
2.0425
"""

from __future__ import annotations

import numpy as np

__all__ = ["srgb_to_linear", "linear_to_srgb", "srgb_to_lab", "ciede2000", "WHITE_D65"]


def _xy_to_XYZ(x: float, y: float) -> np.ndarray:
    return np.array([x / y, 1.0, (1.0 - x - y) / y])


#: CIE XYZ of the D65 white (Y = 1), from its chromaticity (0.3127, 0.3290).
WHITE_D65 = _xy_to_XYZ(0.3127, 0.3290)


#: Linear sRGB -> CIE XYZ, IEC 61966-2-1.
_RGB_TO_XYZ = np.array([[0.4124, 0.3576, 0.1805],
                        [0.2126, 0.7152, 0.0722],
                        [0.0193, 0.1192, 0.9505]])


def srgb_to_linear(v) -> np.ndarray:
    """sRGB values in [0, 1] to linear light (IEC 61966-2-1), same shape and dtype kind
    (float32 stays float32)."""
    v = np.asarray(v)
    if v.dtype.kind != "f":
        v = v.astype(np.float64)
    v = np.clip(v, 0, 1)
    return np.where(v <= 0.04045, v / 12.92, ((v + 0.055) / 1.055) ** 2.4).astype(v.dtype)


def linear_to_srgb(v) -> np.ndarray:
    """Linear light in [0, 1] to sRGB values (the inverse of :func:`srgb_to_linear`)."""
    v = np.asarray(v)
    if v.dtype.kind != "f":
        v = v.astype(np.float64)
    v = np.clip(v, 0, 1)
    return np.where(v <= 0.0031308, 12.92 * v,
                    1.055 * np.power(v, 1 / 2.4) - 0.055).astype(v.dtype)


def srgb_to_lab(rgb) -> np.ndarray:
    """CIE L*a*b* (D65) of sRGB colours: ``(..., 3)`` uint8 (0-255) or float (0-1)."""
    a = np.asarray(rgb)
    unit = a.astype(np.float64) / 255.0 if a.dtype.kind in "ui" else \
        np.clip(a.astype(np.float64), 0.0, 1.0)
    xyz = srgb_to_linear(unit) @ _RGB_TO_XYZ.T / WHITE_D65
    eps, kappa = 216 / 24389, 24389 / 27
    f = np.where(xyz > eps, np.cbrt(xyz), (kappa * xyz + 16) / 116)
    L = 116 * f[..., 1] - 16
    return np.stack([L, 500 * (f[..., 0] - f[..., 1]), 200 * (f[..., 1] - f[..., 2])],
                    axis=-1)


def ciede2000(lab1, lab2) -> np.ndarray:
    """CIEDE2000 difference of broadcastable ``(..., 3)`` L*a*b* arrays (Sharma et al.
    2005, equations 1-17, kL = kC = kH = 1)."""
    lab1, lab2 = np.asarray(lab1, np.float64), np.asarray(lab2, np.float64)
    L1, a1, b1 = lab1[..., 0], lab1[..., 1], lab1[..., 2]
    L2, a2, b2 = lab2[..., 0], lab2[..., 1], lab2[..., 2]
    c_bar = (np.hypot(a1, b1) + np.hypot(a2, b2)) / 2
    c7 = c_bar ** 7
    g = 0.5 * (1 - np.sqrt(c7 / (c7 + 25.0 ** 7)))
    a1p, a2p = (1 + g) * a1, (1 + g) * a2
    c1p, c2p = np.hypot(a1p, b1), np.hypot(a2p, b2)
    h1p = np.where((a1p == 0) & (b1 == 0), 0.0, np.degrees(np.arctan2(b1, a1p)) % 360)
    h2p = np.where((a2p == 0) & (b2 == 0), 0.0, np.degrees(np.arctan2(b2, a2p)) % 360)
    dl = L2 - L1
    dc = c2p - c1p
    zero = c1p * c2p == 0
    dh = h2p - h1p
    dh = np.where(dh > 180, dh - 360, np.where(dh < -180, dh + 360, dh))
    dh = np.where(zero, 0.0, dh)
    dH = 2 * np.sqrt(c1p * c2p) * np.sin(np.radians(dh) / 2)
    l_bar = (L1 + L2) / 2
    cp_bar = (c1p + c2p) / 2
    hsum = h1p + h2p
    h_bar = np.where(np.abs(h1p - h2p) <= 180, hsum / 2,
                     np.where(hsum < 360, (hsum + 360) / 2, (hsum - 360) / 2))
    h_bar = np.where(zero, hsum, h_bar)
    t = (1 - 0.17 * np.cos(np.radians(h_bar - 30)) + 0.24 * np.cos(np.radians(2 * h_bar))
         + 0.32 * np.cos(np.radians(3 * h_bar + 6)) - 0.20 * np.cos(np.radians(4 * h_bar - 63)))
    d_theta = 30 * np.exp(-(((h_bar - 275) / 25) ** 2))
    cp7 = cp_bar ** 7
    r_c = 2 * np.sqrt(cp7 / (cp7 + 25.0 ** 7))
    s_l = 1 + 0.015 * (l_bar - 50) ** 2 / np.sqrt(20 + (l_bar - 50) ** 2)
    s_c = 1 + 0.045 * cp_bar
    s_h = 1 + 0.015 * cp_bar * t
    r_t = -np.sin(np.radians(2 * d_theta)) * r_c
    x, y, z = dl / s_l, dc / s_c, dH / s_h
    return np.sqrt(np.maximum(x * x + y * y + z * z + r_t * y * z, 0.0))
