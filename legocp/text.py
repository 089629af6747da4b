"""Small wording helpers shared by every message, so counts read "1 voxel", "2 voxels".

>>> plural(1, "voxel"), plural(3, "voxel"), plural(0, "proof")
('1 voxel', '3 voxels', '0 proofs')
>>> plural(2, "bounding box", "bounding boxes")
'2 bounding boxes'
>>> plural(None, "component")
'an unknown number of components'
"""

from __future__ import annotations

__all__ = ["plural"]


def plural(n, word: str, many: str | None = None) -> str:
    """``"{n} {word}"`` with ``word`` in the plural (``many``, default ``word + "s"``)
    unless ``n`` is 1; ``n=None`` (not known) reads "an unknown number of ...". Integers
    get thousands separators only when asked for by passing a string ``n``."""
    many = many or word + "s"
    if n is None:
        return f"an unknown number of {many}"
    return f"{n} {word if n == 1 else many}"
