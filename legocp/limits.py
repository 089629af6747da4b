"""How much memory and time a solve of a grid is expected to take, and where legocp stops.

Import-free (only the standard library), so the command line can check a grid's size
before it imports numpy's consumers.

Measured
--------
``legocp solve CUBE.npy --json --quiet`` on all-filled cubes, fresh processes on the
2-core CI machine while other jobs ran; peak memory is the maximum resident set size,
wall clock the whole process, "outside" the wall clock minus the window search
(``lns_seconds``). With the default stability analysis (``legocp.physics``, its force LP
is most of the memory), from ``python experiments/bench_cli.py --sizes 30,50,70``
(experiments/reports/cli/sizes.md, load average about 10 at the start):

=========  ==========  ========  =======  ==========
side       voxels      peak MiB  wall s   outside s
=========  ==========  ========  =======  ==========
30         27,000      230       1.7      0.7
50         125,000     668       16.2     5.8
70         343,000     1,574     65.2     14.8
=========  ==========  ========  =======  ==========

and earlier the same day, before the stability analysis existed (``/usr/bin/time -f %M``;
the last with ``--time-limit 5``): 108, 132, 166 and 184 MiB at 27,000, 125,000, 343,000
and 1,000,000 voxels. The issue that asked for this module measured 2.5 GB on a 300^3
cube in the warm start. :func:`estimate` is affine in the filled voxels:
:data:`BASE_MIB` + :data:`MIB_PER_VOXEL` a voxel (110 MiB + 100 bytes a voxel), plus
:data:`PHYSICS_MIB_PER_VOXEL` (4.4 KB a voxel) with the stability analysis, and
:data:`SECONDS_PER_VOXEL` a voxel for warm start, bounds and metrics, plus the window
search's own budget (:func:`legocp.lns.auto_time_limit`, which the command line adds).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

__all__ = ["Estimate", "estimate", "memory_limit_mib", "WARN_VOXELS", "BASE_MIB",
           "MIB_PER_VOXEL", "PHYSICS_MIB_PER_VOXEL", "SECONDS_PER_VOXEL", "TooLarge",
           "check_size", "duration"]

#: Resident memory of a solve without its grid: interpreter, numpy, scipy, OR-Tools.
BASE_MIB = 110.0
#: Peak memory a filled voxel adds (owner grids, run ids, placements, bound arrays).
MIB_PER_VOXEL = 1.0e-4
#: Peak memory a filled voxel adds with the stability analysis (``legocp.physics``).
PHYSICS_MIB_PER_VOXEL = 4.3e-3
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


def estimate(n_voxels: int, physics: bool = True) -> Estimate:
    """The affine model of the module docstring; ``physics``: with the stability analysis.

    >>> e = estimate(27_000_000, physics=False)
    >>> round(e.mib / 1024, 1), round(e.seconds / 60)
    (2.7, 22)
    >>> round(estimate(27_000_000).mib / 1024)
    116
    """
    n = max(int(n_voxels), 0)
    per_voxel = MIB_PER_VOXEL + (PHYSICS_MIB_PER_VOXEL if physics else 0.0)
    return Estimate(n, BASE_MIB + per_voxel * n, SECONDS_PER_VOXEL * n)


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
               warn=None, physics: bool = True) -> Estimate:
    """Refuse a grid whose estimate exceeds the memory limit unless ``force``; above
    :data:`WARN_VOXELS`, pass the estimate to ``warn`` (one line)."""
    est = estimate(n_voxels, physics=physics)
    limit = memory_limit_mib() if limit_mib is None else limit_mib
    if limit is not None and est.mib > limit and not force:
        hint = "" if not physics or estimate(n_voxels, physics=False).mib > limit else (
            " (without the stability analysis, --no-physics, it would fit)")
        raise TooLarge(f"{est.describe()}, above the {limit / 1024:.1f} GiB this machine "
                       f"can spare{hint}; use a coarser grid, or --force to try anyway")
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
