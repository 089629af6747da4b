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
           "tiling_warm_start"]

WARM_STARTS = {
    "op": op_warm_start,
    "random": random_warm_start,
    # per-layer minimum tilings (CP-SAT), OP where unsolved: legocp.warm.layers
    "layers": layers_warm_start,
    # block tiling LPs (HiGHS), layers bonded by direction: legocp.warm.tiling
    "tiling": tiling_warm_start,
}
