"""LEGO colours: LDraw colour codes with their RGB and their BrickLink and Rebrickable numbers.

Sources
-------
RGB values
    The LDraw colour table ``LDConfig.ldr``, ``!LDRAW_ORG Configuration UPDATE 2023-04-13``
    (the copy in the public repository ``pybricks/ldraw`` at commit
    ``1a7cd3e2a3ba0d8f52e092691e2d4617fa0113f7``): the ``VALUE`` of each ``!COLOUR`` line.
    An older table (UPDATE 2017-12-15) has other values for most colours (e.g. Red
    ``#C91A09`` there, ``#B40000`` here); Rebrickable still lists the older ones.
LDraw to Rebrickable
    Rebrickable's ``colors.csv`` (rebrickable.com/downloads, 2025 snapshot with the columns
    ``id,name,rgb,is_trans,num_parts,num_sets,y1,y2``). Rebrickable took over the LDraw
    codes for most colours, so the number is the same except for colours Rebrickable added
    later: LDraw 326 Yellowish Green is Rebrickable 158, LDraw 330 Olive Green is
    Rebrickable 326, LDraw 353 Coral is 1050, LDraw 368 Neon Yellow ("Vibrant Yellow") is
    1062, LDraw 370 Medium Brown is 1088 and LDraw 371 Medium Tan ("Warm Tan") is 1089.
LDraw to BrickLink
    BrickLink's colour guide (bricklink.com/catalogColors.asp) numbers, matched by name
    (LDraw and BrickLink mostly share colour names, as LDConfig.ldr's header says), and
    cross-checked against three public wanted-list exporters that carry the same table.

Which colours
-------------
:data:`COLOURS` holds the solid (opaque, not pearl, metallic, chrome, glow or speckle)
colours whose Rebrickable ``y2`` (last year the colour appears in a set) is 2025: the
colours LEGO produces parts in today. It says nothing about a given part.

The default palette ``bricks`` keeps the twelve colours of :data:`BRICK_COLOURS`: the
colours in which the 11 basic bricks (3005 3004 3622 3010 3009 3008 3003 3002 3001 2456
3007) are all sold today, as far as we could tell. This could **not** be checked part by
part here (no per-element production data offline). It rests on the colours that Rebrickable
lists with the most parts (``num_parts`` above 50,000 in the 2025 table: Black, White, Light
and Dark Bluish Grey, Red, Yellow, Blue, Tan, Reddish Brown, Green, Dark Tan, Orange) and on
the BrickLink catalogue's known colours of the large bricks, where 2456 (2x6) and 3007 (2x8)
are the ones with the fewest colours. ``current`` is the whole of :data:`COLOURS`; check
a part's colours in a shop before ordering in one of its rarer colours.

Palette files
-------------
``--palette FILE`` reads either an LDraw colour table (``LDConfig.ldr`` or any file of
``0 !COLOUR NAME CODE n VALUE #RRGGBB`` lines; transparent, metallic and other non-solid
colours are skipped) or a CSV file with a header ``ldraw,name,rgb`` and optionally
``bricklink,rebrickable`` (``rgb`` as ``#RRGGBB``). Codes missing from a file get their
BrickLink and Rebrickable numbers from :data:`COLOURS` (or -1 when unknown).

Examples
--------
>>> p = load_palette("bricks")
>>> len(p), p.codes[:4].tolist()
(12, [0, 1, 2, 4])
>>> p.entry(71)
('Light_Bluish_Grey', '#969696', 86, 71)
>>> load_palette("current").bricklink_of([326, 330]).tolist()
[158, 155]
"""

from __future__ import annotations

import csv
import io
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = [
    "PaletteError",
    "Palette",
    "COLOURS",
    "BRICK_COLOURS",
    "PALETTES",
    "DEFAULT_PALETTE",
    "load_palette",
    "parse_ldconfig",
    "unknown_codes",
    "SPECIAL_CODES",
    "DIRECT_COLOURS",
]

#: ``(LDraw code, LDraw name, RGB as in LDConfig.ldr 2023-04-13, BrickLink, Rebrickable)``.
COLOURS: tuple[tuple[int, str, str, int, int], ...] = (
    (0, "Black", "#1B2A34", 11, 0),
    (1, "Blue", "#1E5AA8", 7, 1),
    (2, "Green", "#00852B", 6, 2),
    (3, "Dark_Turquoise", "#069D9F", 39, 3),
    (4, "Red", "#B40000", 5, 4),
    (5, "Dark_Pink", "#D3359D", 47, 5),
    (10, "Bright_Green", "#58AB41", 36, 10),
    (14, "Yellow", "#FAC80A", 3, 14),
    (15, "White", "#F4F4F4", 1, 15),
    (19, "Tan", "#B0A06F", 2, 19),
    (25, "Orange", "#D67923", 4, 25),
    (26, "Magenta", "#901F76", 71, 26),
    (27, "Lime", "#A5CA18", 34, 27),
    (28, "Dark_Tan", "#897D62", 69, 28),
    (29, "Bright_Pink", "#FF9ECD", 104, 29),
    (30, "Medium_Lavender", "#A06EB9", 157, 30),
    (31, "Lavender", "#CDA4DE", 154, 31),
    (70, "Reddish_Brown", "#5F3109", 88, 70),
    (71, "Light_Bluish_Grey", "#969696", 86, 71),
    (72, "Dark_Bluish_Grey", "#646464", 85, 72),
    (73, "Medium_Blue", "#7396C8", 42, 73),
    (78, "Light_Nougat", "#FFC995", 90, 78),
    (84, "Medium_Nougat", "#AA7D55", 150, 84),
    (85, "Medium_Lilac", "#441A91", 89, 85),  # BrickLink/Rebrickable: Dark Purple
    (92, "Nougat", "#BB805A", 28, 92),
    (191, "Bright_Light_Orange", "#FCAC00", 110, 191),
    (212, "Bright_Light_Blue", "#9DC3F7", 105, 212),
    (226, "Bright_Light_Yellow", "#FFEC6C", 103, 226),
    (272, "Dark_Blue", "#19325A", 63, 272),
    (288, "Dark_Green", "#00451A", 80, 288),
    (308, "Dark_Brown", "#352100", 120, 308),
    (320, "Dark_Red", "#720012", 59, 320),
    (321, "Dark_Azure", "#469BC3", 153, 321),
    (322, "Medium_Azure", "#68C3E2", 156, 322),
    (323, "Light_Aqua", "#D3F2EA", 152, 323),
    (326, "Yellowish_Green", "#E2F99A", 158, 158),
    (330, "Olive_Green", "#77774E", 155, 326),
    (353, "Coral", "#FF6D77", 220, 1050),
    (368, "Neon_Yellow", "#EDFF21", 236, 1062),
    (370, "Medium_Brown", "#755945", 240, 1088),
    (371, "Medium_Tan", "#CCA373", 241, 1089),
    (378, "Sand_Green", "#708E7C", 48, 378),
    (379, "Sand_Blue", "#70819A", 55, 379),
    (484, "Dark_Orange", "#91501C", 68, 484),
)

#: LDraw codes of the default palette (see the module docstring for how they were chosen).
BRICK_COLOURS: tuple[int, ...] = (0, 1, 2, 4, 14, 15, 19, 25, 28, 70, 71, 72)

#: Named palettes: name -> LDraw codes.
PALETTES: dict[str, tuple[int, ...]] = {
    "bricks": BRICK_COLOURS,
    "current": tuple(c[0] for c in COLOURS),
    "grey": (71,),
}
DEFAULT_PALETTE = "bricks"

_BY_CODE = {c[0]: c for c in COLOURS}
_COLOUR_RE = re.compile(r"^\s*0\s+!COLOUR\s+(\S+)\s+CODE\s+(\d+)\s+VALUE\s+#([0-9A-Fa-f]{6})"
                        r"(.*)$")
# Words after VALUE/EDGE that make a colour not solid.
_NOT_SOLID = re.compile(r"\b(ALPHA|LUMINANCE|CHROME|PEARLESCENT|METAL|RUBBER|MATTE_METALLIC|"
                        r"MATERIAL)\b")


class PaletteError(ValueError):
    """A palette name or file that cannot be used; the message is one line for the user."""


@dataclass(frozen=True)
class Palette:
    """A set of LEGO colours, parallel arrays in a fixed order.

    Attributes
    ----------
    name : str
    codes : (k,) int64
        LDraw colour codes.
    names : tuple of str
        LDraw names.
    rgb : (k, 3) uint8
        sRGB of each colour.
    bricklink, rebrickable : (k,) int64
        The colour's number in BrickLink's and Rebrickable's catalogues (-1: unknown).
    """

    name: str
    codes: np.ndarray
    names: tuple
    rgb: np.ndarray
    bricklink: np.ndarray
    rebrickable: np.ndarray

    def __len__(self) -> int:
        return len(self.codes)

    def index_of(self, codes) -> np.ndarray:
        """Positions of LDraw ``codes`` in the palette; raises PaletteError for others."""
        codes = np.asarray(codes, dtype=np.int64)
        order = np.argsort(self.codes)
        pos = np.searchsorted(self.codes[order], codes)
        pos = np.clip(pos, 0, len(self.codes) - 1)
        found = self.codes[order][pos] == codes
        if not found.all():
            missing = sorted(set(codes[~found].tolist()))
            raise PaletteError(f"LDraw colour(s) {missing} not in the palette {self.name!r}")
        return order[pos]

    def entry(self, code: int) -> tuple[str, str, int, int]:
        """``(name, '#RRGGBB', BrickLink, Rebrickable)`` of one LDraw code."""
        i = int(self.index_of([code])[0])
        r, g, b = self.rgb[i].tolist()
        return (self.names[i], f"#{r:02X}{g:02X}{b:02X}", int(self.bricklink[i]),
                int(self.rebrickable[i]))

    def rgb_of(self, codes) -> np.ndarray:
        """``(n, 3) uint8`` sRGB of LDraw ``codes``."""
        return self.rgb[self.index_of(codes)]

    def bricklink_of(self, codes) -> np.ndarray:
        """BrickLink colour numbers of LDraw ``codes`` (-1 where unknown)."""
        return self.bricklink[self.index_of(codes)]

    def rebrickable_of(self, codes) -> np.ndarray:
        """Rebrickable colour numbers of LDraw ``codes`` (-1 where unknown)."""
        return self.rebrickable[self.index_of(codes)]


#: LDraw codes that are colours without a palette entry: 16 (the colour of the
#: including file) and 24 (edge colour).
SPECIAL_CODES = (16, 24)
#: LDraw "direct colours" 0x2RRGGBB: any RGB, written into the code itself.
DIRECT_COLOURS = range(0x2000000, 0x3000000)


def unknown_codes(codes) -> list[int]:
    """The distinct LDraw colour codes of ``codes`` that legocp knows no colour for (not one
    of :data:`COLOURS`, :data:`SPECIAL_CODES` or a direct colour): LDraw viewers show
    them as they please and no shop sells them.

    >>> unknown_codes([71, 9999, 16, 0x2FF0000, 9999])
    [9999]
    """
    known = set(_BY_CODE) | set(SPECIAL_CODES)
    return sorted({int(c) for c in np.asarray(codes, dtype=np.int64).ravel().tolist()
                   if int(c) not in known and int(c) not in DIRECT_COLOURS})


def _hex_rgb(text: str) -> tuple[int, int, int]:
    t = text.strip().lstrip("#")
    if not re.fullmatch(r"[0-9A-Fa-f]{6}", t):
        raise ValueError(f"not an RGB colour #RRGGBB: {text!r}")
    return int(t[0:2], 16), int(t[2:4], 16), int(t[4:6], 16)


def _make(name: str, rows) -> Palette:
    """A palette of ``(code, name, '#RRGGBB', bricklink, rebrickable)`` rows, deduplicated
    by code (the first row wins)."""
    seen, keep = set(), []
    for r in rows:
        if r[0] not in seen:
            seen.add(r[0])
            keep.append(r)
    if not keep:
        raise PaletteError(f"the palette {name!r} has no colour")
    return Palette(name=name,
                   codes=np.array([r[0] for r in keep], dtype=np.int64),
                   names=tuple(r[1] for r in keep),
                   rgb=np.array([_hex_rgb(r[2]) for r in keep], dtype=np.uint8),
                   bricklink=np.array([r[3] for r in keep], dtype=np.int64),
                   rebrickable=np.array([r[4] for r in keep], dtype=np.int64))


def _known(code: int, name: str, value: str) -> tuple[int, str, str, int, int]:
    known = _BY_CODE.get(code)
    return (code, name, value, known[3] if known else -1, known[4] if known else -1)


def parse_ldconfig(text: str, name: str = "LDConfig") -> Palette:
    """The solid colours of an LDraw colour table (``0 !COLOUR ...`` lines).

    Colours with ``ALPHA``, ``LUMINANCE`` or a material keyword (chrome, pearlescent,
    metal, rubber, glitter, speckle) are skipped: a brick of one of them is not the plain
    colour its ``VALUE`` says. Code 16 and 24 (the LDraw "current" and edge colours) are
    skipped too.

    >>> parse_ldconfig("0 !COLOUR Red CODE 4 VALUE #B40000 EDGE #333333").entry(4)
    ('Red', '#B40000', 5, 4)
    """
    rows = []
    for line in text.splitlines():
        m = _COLOUR_RE.match(line)
        if not m or _NOT_SOLID.search(m.group(4) or ""):
            continue
        code = int(m.group(2))
        if code in (16, 24):
            continue
        rows.append(_known(code, m.group(1), "#" + m.group(3)))
    if not rows:
        raise PaletteError(f"{name}: no solid '0 !COLOUR NAME CODE n VALUE #RRGGBB' line")
    return _make(name, rows)


def _parse_csv(text: str, name: str) -> Palette:
    reader = csv.DictReader(io.StringIO(text))
    fields = {f.strip().lower() for f in (reader.fieldnames or [])}
    if not {"ldraw", "rgb"} <= fields:
        raise PaletteError(f"{name}: a CSV palette needs the columns ldraw,name,rgb "
                           f"(optionally bricklink,rebrickable); got {sorted(fields)}")
    rows = []
    for number, raw in enumerate(reader, start=2):
        row = {k.strip().lower(): (v or "").strip() for k, v in raw.items() if k}
        try:
            code = int(row["ldraw"])
            value = "#%02X%02X%02X" % _hex_rgb(row["rgb"])
            known = _known(code, row.get("name") or f"LDraw_{code}", value)
            bl = int(row["bricklink"]) if row.get("bricklink") else known[3]
            rb = int(row["rebrickable"]) if row.get("rebrickable") else known[4]
        except ValueError as exc:
            raise PaletteError(f"{name}: line {number}: {exc}") from None
        if code < 0:
            raise PaletteError(f"{name}: line {number}: LDraw codes are non-negative")
        rows.append((code, known[1], value, bl, rb))
    return _make(name, rows)


def load_palette(spec: str | Path | Palette | None = None) -> Palette:
    """A palette by name (:data:`PALETTES`) or from a file (LDraw table or CSV).

    Raises
    ------
    PaletteError
        For an unknown name, a missing or unreadable file, or a file with no colour.
    """
    if isinstance(spec, Palette):
        return spec
    spec = DEFAULT_PALETTE if spec is None else spec
    if isinstance(spec, str) and spec.lower() in PALETTES:
        key = spec.lower()
        return _make(key, [_BY_CODE[c] for c in PALETTES[key]])
    path = Path(spec)
    if not path.is_file():
        raise PaletteError(f"unknown palette {str(spec)!r}: use one of "
                           f"{', '.join(sorted(PALETTES))} or a palette file (.ldr, .csv)")
    from ..limits import file_problem

    problem = file_problem(path)
    if problem:
        raise PaletteError(problem)
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError as exc:
        raise PaletteError(f"{path}: cannot read ({exc.strerror or exc})") from None
    if path.suffix.lower() == ".csv":
        return _parse_csv(text, str(path))
    return parse_ldconfig(text, str(path))
