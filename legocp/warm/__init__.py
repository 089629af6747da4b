"""Warm starts: layouts built by the merging machinery of Algorithm 1.

``WARM_STARTS`` maps a name to a function ``f(voxels, *, seed, surface, schedule) -> Layout``.
"""

from .op import op_warm_start
from .random import random_warm_start

__all__ = ["WARM_STARTS", "op_warm_start", "random_warm_start"]

WARM_STARTS = {
    "op": op_warm_start,
    "random": random_warm_start,
}
