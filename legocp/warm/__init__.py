"""Warm starts: layouts built by the merging machinery of Algorithm 1.

``WARM_STARTS`` maps a name to a function
``f(voxels, *, seed, surface, schedule, labels=None, progress=None) -> Layout``: ``labels``
is an optional colour class per voxel (-1 any colour; no brick covers two classes),
``progress`` an optional ``callable(str)`` called about once a second on big inputs.
"""

from .layers import layers_warm_start
from .op import op_warm_start
from .random import random_warm_start
from .tiling import tiling_warm_start

__all__ = ["WARM_STARTS", "op_warm_start", "random_warm_start", "layers_warm_start",
           "tiling_warm_start", "auto_warm", "TILING_FROM"]

WARM_STARTS = {
    "op": op_warm_start,
    "random": random_warm_start,
    # per-layer minimum tilings (CP-SAT), OP where unsolved: legocp.warm.layers
    "layers": layers_warm_start,
    # block tiling LPs (HiGHS), layers bonded by direction: legocp.warm.tiling
    "tiling": tiling_warm_start,
}

#: The certified default (``legocp solve`` without ``--fast``) starts from the tiling above
#: this many voxels, from OP up to it. Measured by ``experiments/bench_default.py --modes
#: default,warm:tiling`` (README, "Warm starts for the certified default"): at high and
#: medium the tiling start ended with fewer bricks at the same work; at low the whole-shape
#: certificate (legocp.exact.whole) starts from its own per-layer tilings anyway.
TILING_FROM = 5_000


def auto_warm(n_voxels: int, certified: bool, coloured: bool = False) -> str:
    """The warm start ``--warm auto`` (the command line's default) stands for: ``tiling``
    for the certified default above :data:`TILING_FROM` voxels without colour classes
    (the tiling knows none), else ``op``.

    >>> auto_warm(1700, True), auto_warm(14000, True), auto_warm(14000, False)
    ('op', 'tiling', 'op')
    """
    return "tiling" if certified and not coloured and n_voxels > TILING_FROM else "op"
