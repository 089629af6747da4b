"""What a builder pays for a layout: voxels built (shell and supports), bricks, grams.

A solid covers every voxel, all of them mandatory: its shell is the whole model and it
has no supports. A hollow layout (:mod:`legocp.hollow`) covers its shell (mandatory) and
some interior voxels, the *supports*. The mass is the sum of the bricks' BrickLink masses
(:data:`legocp.bricks.MASS_G`, the masses the force analysis loads the model with).

Examples
--------
>>> import numpy as np
>>> from legocp.layout import Layout
>>> lay = Layout.from_bricks((4, 2, 2), [[0, 0, 0, 2, 4], [0, 0, 1, 1, 1]])
>>> builder_cost(lay)
{'voxels_built': 9, 'shell_voxels': 9, 'support_voxels': 0, 'bricks': 2, 'mass_g': 2.59}
>>> builder_cost(lay, shell_voxels=8)["support_voxels"]
1
"""

from __future__ import annotations

import numpy as np

from .bricks import MASS_G
from .layout import Layout

__all__ = ["builder_cost", "mass_grams", "describe_cost"]


def mass_grams(bricks: np.ndarray) -> float:
    """The bricks' total mass in grams (BrickLink part masses), rounded to 0.01 g."""
    b = np.asarray(bricks, dtype=np.int64).reshape(-1, 5)
    if not len(b):
        return 0.0
    table = np.zeros((9, 9))
    for (a, c), m in MASS_G.items():
        table[a, c] = table[c, a] = m
    return round(float(table[b[:, 3], b[:, 4]].sum()), 2)


def builder_cost(layout: Layout, shell_voxels: int | None = None) -> dict:
    """``voxels_built``, ``shell_voxels``, ``support_voxels``, ``bricks`` and ``mass_g`` of
    ``layout``. ``shell_voxels``: the mandatory voxels of a hollow model (default: every
    voxel built, a solid)."""
    b = np.asarray(layout.bricks, dtype=np.int64).reshape(-1, 5)
    built = int((b[:, 3] * b[:, 4]).sum())
    shell = built if shell_voxels is None else int(shell_voxels)
    return {"voxels_built": built, "shell_voxels": shell, "support_voxels": built - shell,
            "bricks": int(len(b)), "mass_g": mass_grams(b)}


def describe_cost(cost: dict) -> str:
    """The summary line of :func:`builder_cost`.

    >>> describe_cost({'voxels_built': 9, 'shell_voxels': 8, 'support_voxels': 1,
    ...                'bricks': 2, 'mass_g': 2.59})
    '  builder pays: 9 voxels built (shell 8 + supports 1), 2 bricks, 2.59 g'
    """
    from .text import plural

    return (f"  builder pays: {plural(cost['voxels_built'], 'voxel')} built (shell "
            f"{cost['shell_voxels']} + supports {cost['support_voxels']}), "
            f"{plural(cost['bricks'], 'brick')}, {cost['mass_g']:.2f} g")
