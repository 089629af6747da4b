"""Colour in certificates: what a certificate of a coloured model records, and getting the
colour classes back to verify it.

A model that colour forces apart (a red column beside a blue block, a one-voxel spot of
colour with nothing above or below) has no connected *coloured* layout although its shape
has one. ``legocp prove`` on a coloured input proves that with the colour classes
(:func:`legocp.prove.prove` with ``colour``), and the certificate says so in a ``colour``
section (:func:`colour_record`): the palette, dithering and colour tolerance that made
the classes, the sha256 of the label grid (:func:`legocp.colour.classes.labels_hash`) and
the class names. With a colour tolerance the visible voxels allow several colours: the
proofs are then on the allowed-colour masks (:mod:`legocp.colour.masks`, a placement is
legal when its cells allow a common colour), the hash is the masks' and the names are
per bit. ``legocp verify`` re-reads the coloured input the same way
(:func:`recorded_colour`), checks the hash, and re-checks every proof with placements of
one colour only (:func:`legocp.certificate.verify_certificate` with ``colour``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .classes import labels_hash

__all__ = ["colour_record", "recorded_colour"]


def colour_record(shape) -> dict:
    """The ``colour`` section of a certificate about ``shape`` (a
    :class:`legocp.colour.colored.ColouredShape`)."""
    pal = shape.palette
    tolerance = float((shape.info.get("tolerance") or {}).get("tolerance", 0.0))
    return {"palette": pal.name, "dither": bool(shape.info.get("dither", False)),
            "tolerance": tolerance, "classes_sha256": labels_hash(shape.search_colour()),
            "classes": "masks" if shape.chooses else "labels",
            "table": bool(shape.info.get("table", False)),
            "names": shape.colour_names(), "codes": [int(c) for c in pal.codes]}


def recorded_colour(doc: dict, path, up: str | None = None):
    """The colour classes and names of the coloured input ``path`` made as the
    certificate ``doc`` records (palette, dithering; a mesh at its recorded volume):
    ``(labels, names)``.

    Raises
    ------
    legocp.certificate.CertificateError
        When the input cannot be read as a coloured model with that palette.
    """
    from ..certificate import CertificateError
    from ..mesh import MeshError
    from ..voxels import VoxelError
    from .colored import coloured_input
    from .palette import PaletteError

    rec = doc.get("colour") or {}
    src = doc.get("source") if isinstance(doc.get("source"), dict) else {}
    palette = rec.get("palette", "bricks")  # a name, or the palette file's
    try:
        shape = coloured_input(Path(path), palette=palette, dither=bool(rec.get("dither")),
                               up=up or src.get("up"), volume=float(src.get("volume") or 0.7),
                               orient=bool(src.get("orient", True)),
                               tolerance=float(rec.get("tolerance") or 0.0),
                               # certificates before the table rule saw the bottom
                               table=bool(rec.get("table", True)))
    except (VoxelError, MeshError, PaletteError, OSError) as exc:
        raise CertificateError(f"{path}: the colour classes cannot be re-made ({exc})") \
            from None
    return np.asarray(shape.search_colour()), shape.colour_names()

