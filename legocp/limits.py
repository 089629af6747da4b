"""How much memory and time a solve of a grid is expected to take, and where legocp stops.

Import-free (only the standard library), so the command line can check a grid's size
before it imports numpy's consumers.

Measured
--------
``legocp solve CUBE.npy --json --quiet`` on all-filled cubes, fresh processes on the
2-core CI machine while other jobs ran (load average about 10, so times are about 3 to 5
times an idle machine's); peak memory is the maximum resident set size (``/usr/bin/time
-f %M``), wall clock the whole process, "outside" the wall clock minus the window search
(``lns_seconds``):

=========  ==========  ========  =======  ==========  =================
side       voxels      peak MiB  wall s   outside s   settings
=========  ==========  ========  =======  ==========  =================
30         27,000      108       5.4      4.0         default
50         125,000     132       21.1     11.0        default
70         343,000     166       83.2     31.1        default
100        1,000,000   184       84.2     75.1        ``--time-limit 5``
=========  ==========  ========  =======  ==========  =================

(the first three with the numba kernels of the day, the last with the C kernels; the
fast brick bound is about half of "outside"). The issue that asked for this module
measured 2.5 GB peak on a 300^3 cube. :func:`estimate` is affine in the filled voxels:
:data:`BASE_MIB` + :data:`MIB_PER_VOXEL` a voxel (110 MiB + 100 bytes a voxel: 2.8 GB at
300^3), and :data:`SECONDS_PER_VOXEL` a voxel for warm start, bounds and metrics, plus
the window search's own budget (:func:`legocp.lns.auto_time_limit`, which the command
line adds). ``python experiments/bench_cli.py --sizes 30,50,70`` re-measures the table.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

__all__ = ["Estimate", "estimate", "memory_limit_mib", "WARN_VOXELS", "BASE_MIB",
           "MIB_PER_VOXEL", "SECONDS_PER_VOXEL", "TooLarge", "check_size", "duration"]

#: Resident memory of a solve without its grid: interpreter, numpy, scipy, OR-Tools.
BASE_MIB = 110.0
#: Peak memory a filled voxel adds (owner grids, run ids, placements, bound arrays).
MIB_PER_VOXEL = 1.0e-4
#: Seconds a filled voxel adds outside the window search (warm start, bounds, metrics).
SECONDS_PER_VOXEL = 5.0e-5
#: Above this many filled voxels ``legocp solve`` prints its estimate before it starts
#: (the BRICKS high models are up to about 400,000).
WARN_VOXELS = 1_000_000
#: Share of the machine's memory (MemAvailable, else physical) a solve may plan to use.
MEMORY_SHARE = 0.8


@dataclass(frozen=True)
class Estimate:
    """Expected peak memory (MiB) and seconds (outside the window search) of a solve."""

    voxels: int
    mib: float
    seconds: float

    def describe(self) -> str:
        return (f"{self.voxels:,} voxels: about {self.mib / 1024:.1f} GiB of memory and "
                f"{duration(self.seconds)} before the window search")


def estimate(n_voxels: int) -> Estimate:
    """The affine model of the module docstring.

    >>> e = estimate(27_000_000)
    >>> round(e.mib / 1024, 1), round(e.seconds / 60)
    (2.7, 22)
    """
    n = max(int(n_voxels), 0)
    return Estimate(n, BASE_MIB + MIB_PER_VOXEL * n, SECONDS_PER_VOXEL * n)


def memory_limit_mib() -> float | None:
    """:data:`MEMORY_SHARE` of MemAvailable (Linux), else of physical memory; None if unknown."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return MEMORY_SHARE * int(line.split()[1]) / 1024.0
    except OSError:
        pass
    try:
        return MEMORY_SHARE * os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**20
    except (ValueError, OSError, AttributeError):
        return None


class TooLarge(ValueError):
    """The estimated memory of a solve is above :func:`memory_limit_mib`."""


def check_size(n_voxels: int, *, force: bool = False, limit_mib: float | None = None,
               warn=None) -> Estimate:
    """Refuse a grid whose estimate exceeds the memory limit unless ``force``; above
    :data:`WARN_VOXELS`, pass the estimate to ``warn`` (one line)."""
    est = estimate(n_voxels)
    limit = memory_limit_mib() if limit_mib is None else limit_mib
    if limit is not None and est.mib > limit and not force:
        raise TooLarge(f"{est.describe()}, above the {limit / 1024:.1f} GiB this machine "
                       f"can spare; use a coarser grid, or --force to try anyway")
    if warn is not None and n_voxels > WARN_VOXELS:
        warn(f"large input: {est.describe()}")
    return est


def duration(seconds: float) -> str:
    """``seconds`` for a message: "40 s", "22 min", "13.0 h"."""
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"
