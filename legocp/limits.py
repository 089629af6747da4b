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
:data:`PHYSICS_MIB_PER_VOXEL` (4.4 KB a voxel) with the stability analysis, plus
:data:`MIB_PER_CELL` (85 bytes) an empty cell of the grid's box, and
:data:`SECONDS_PER_VOXEL` a voxel for warm start, bounds and metrics, plus the window
search's own budget (:func:`legocp.lns.auto_time_limit`, which the command line adds).

Readers
-------
Every reader of a file (voxel grids, layouts, certificates, LDraw models, MagicaVoxel
files, meshes) asks :func:`grid_problem` about the grid a file announces, and
:func:`file_problem` about a text file it is to parse, *before* it allocates anything of
that size, and refuses with the answer as its one-line error. A grid may have at most
:data:`MAX_SIDE` cells a side and :data:`MAX_CELLS` cells, and its cells at
:data:`CELL_BYTES` each must fit in what :func:`memory_limit_mib` says the process can
spare. The commands that read a layout (``export``, ``render``, ``analyze``,
``instructions``) on a sparse 300^3 grid (27 million cells, 1,000 filled) peaked at
180-350 MiB, about 4-10 bytes a cell beyond the interpreter (the grid, its int32 owner
grid and the checks' copies); :data:`CELL_BYTES` allows 16. A solve needs far more a
filled voxel, which :func:`check_size` checks once the grid is read.
:func:`memory_limit_mib` also honours an address-space limit of the process
(``ulimit -v``, ``RLIMIT_AS``), so a reader refuses in one line what would otherwise end
in a ``MemoryError``.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

__all__ = ["Estimate", "estimate", "memory_limit_mib", "WARN_VOXELS", "BASE_MIB",
           "MIB_PER_VOXEL", "PHYSICS_MIB_PER_VOXEL", "MIB_PER_CELL", "SECONDS_PER_VOXEL", "TooLarge",
           "check_size", "duration", "MAX_SIDE", "MAX_CELLS", "CELL_BYTES", "TEXT_BYTES",
           "grid_problem", "file_problem"]

#: Resident memory of a solve without its grid: interpreter, numpy, scipy, OR-Tools.
BASE_MIB = 110.0
#: Peak memory a filled voxel adds (owner grids, run ids, placements, bound arrays).
MIB_PER_VOXEL = 1.0e-4
#: Peak memory a filled voxel adds with the stability analysis (``legocp.physics``).
PHYSICS_MIB_PER_VOXEL = 4.3e-3
#: Peak memory an empty cell of the grid adds to a solve (the grids of the warm start,
#: the windows and the metrics span the whole box): ``legocp solve`` of a 300^3 grid
#: with a 10^3 cube filled peaked at 2,255 MiB (``/usr/bin/time -f %M``, load about 7),
#: 8.1e-5 MiB a cell beyond the interpreter.
MIB_PER_CELL = 8.1e-5
#: Seconds a filled voxel adds outside the window search (warm start, bounds, metrics).
SECONDS_PER_VOXEL = 5.0e-5
#: Above this many filled voxels ``legocp solve`` prints its estimate before it starts
#: (the BRICKS high models are up to about 400,000).
WARN_VOXELS = 1_000_000
#: Share of the machine's memory (MemAvailable, else physical) a solve may plan to use.
MEMORY_SHARE = 0.8
#: Largest grid side a reader accepts, in cells.
MAX_SIDE = 2048
#: Largest grid a reader accepts, in cells (x * y * z); the owner grid alone is 4 bytes a
#: cell.
MAX_CELLS = 64 * 1024 * 1024
#: Memory a grid cell, filled or empty, may cost the commands that read a grid or layout.
CELL_BYTES = 16
#: Memory a byte of a text file (JSON, LDraw, a mesh) may cost once parsed: a JSON list
#: of small integers is about 2 bytes a number in the file and 36 as Python objects.
TEXT_BYTES = 40


@dataclass(frozen=True)
class Estimate:
    """Expected peak memory (MiB) and seconds (outside the window search) of a solve."""

    voxels: int
    mib: float
    seconds: float

    def describe(self) -> str:
        return (f"{self.voxels:,} voxels: about {self.mib / 1024:.1f} GiB of memory and "
                f"{duration(self.seconds)} before the window search")


def estimate(n_voxels: int, physics: bool = True, cells: int = 0) -> Estimate:
    """The affine model of the module docstring; ``physics``: with the stability analysis;
    ``cells``: the grid's cells, of which those beyond ``n_voxels`` cost
    :data:`MIB_PER_CELL` each (a sparse grid in a large box).

    >>> e = estimate(27_000_000, physics=False)
    >>> round(e.mib / 1024, 1), round(e.seconds / 60)
    (2.7, 22)
    >>> round(estimate(27_000_000).mib / 1024)
    116
    """
    n = max(int(n_voxels), 0)
    per_voxel = MIB_PER_VOXEL + (PHYSICS_MIB_PER_VOXEL if physics else 0.0)
    empty = max(int(cells) - n, 0)
    return Estimate(n, BASE_MIB + per_voxel * n + MIB_PER_CELL * empty, SECONDS_PER_VOXEL * n)


def memory_limit_mib() -> float | None:
    """:data:`MEMORY_SHARE` of MemAvailable (Linux), else of physical memory, and at most
    what an address-space limit of the process (``RLIMIT_AS``) leaves beyond what it
    already maps; None if unknown."""
    limit = None
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    limit = MEMORY_SHARE * int(line.split()[1]) / 1024.0
                    break
    except OSError:
        pass
    if limit is None:
        try:
            limit = (MEMORY_SHARE * os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
                     / 2**20)
        except (ValueError, OSError, AttributeError):
            limit = None
    room = _address_space_left_mib()
    if room is not None:
        limit = room if limit is None else min(limit, room)
    return limit


def _address_space_left_mib() -> float | None:
    """:data:`MEMORY_SHARE` of the address space ``RLIMIT_AS`` leaves beyond the process's
    current size (VmSize), or None without such a limit."""
    try:
        import resource

        soft = resource.getrlimit(resource.RLIMIT_AS)[0]
    except (ImportError, OSError, ValueError, AttributeError):
        return None
    if soft == resource.RLIM_INFINITY or soft < 0:
        return None
    used = 0.0
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("VmSize:"):
                    used = int(line.split()[1]) * 1024.0
                    break
    except OSError:
        pass
    return MEMORY_SHARE * max(soft - used, 0.0) / 2**20


def _gib(mib: float) -> str:
    return f"{mib / 1024:.1f} GiB" if mib >= 1024 else f"{mib:.0f} MiB"


def grid_problem(shape, name: str = "the grid", limit_mib: float | None = None) -> str | None:
    """Why a reader must not allocate a grid of ``shape`` (a one-line message naming
    ``name``), or None if it may: a side outside 1 .. :data:`MAX_SIDE`, more than
    :data:`MAX_CELLS` cells, or :data:`CELL_BYTES` a cell above the memory limit.

    >>> grid_problem((10, 10, 10)) is None
    True
    >>> grid_problem((1000, 1000, 1000), "lay.json")
    'lay.json: a grid of 1000 x 1000 x 1000 (1,000,000,000 cells) is over the limit of 2048 cells a side and 67,108,864 cells'
    >>> grid_problem((100, 100, 100), "g.npy", limit_mib=10)
    'g.npy: a grid of 100 x 100 x 100 (1,000,000 cells) would need about 15 MiB, above the 10 MiB this process can spare'
    """
    dims = [int(s) for s in shape]
    text = " x ".join(str(d) for d in dims)
    if len(dims) != 3 or min(dims) < 1:
        return f"{name}: a grid of {text} is not three positive sides"
    cells = math.prod(dims)
    if max(dims) > MAX_SIDE or cells > MAX_CELLS:
        return (f"{name}: a grid of {text} ({cells:,} cells) is over the limit of "
                f"{MAX_SIDE} cells a side and {MAX_CELLS:,} cells")
    limit = memory_limit_mib() if limit_mib is None else limit_mib
    need = cells * CELL_BYTES / 2**20
    if limit is not None and need > limit:
        return (f"{name}: a grid of {text} ({cells:,} cells) would need about {_gib(need)}, "
                f"above the {_gib(limit)} this process can spare")
    return None


def file_problem(path, name: str | None = None, per_byte: float = TEXT_BYTES,
                 limit_mib: float | None = None) -> str | None:
    """Why a reader must not read and parse the file ``path`` (``per_byte`` bytes of memory
    a byte of it, :data:`TEXT_BYTES` for text), or None if it may (also when it cannot
    be examined: the reader's own error says so)."""
    try:
        size = os.stat(path).st_size
    except OSError:
        return None
    limit = memory_limit_mib() if limit_mib is None else limit_mib
    need = size * per_byte / 2**20
    if limit is not None and need > limit:
        return (f"{name or path}: a file of {size:,} bytes would need about {_gib(need)} "
                f"to read, above the {_gib(limit)} this process can spare")
    return None


class TooLarge(ValueError):
    """The estimated memory of a solve is above :func:`memory_limit_mib`."""


def check_size(n_voxels: int, *, force: bool = False, limit_mib: float | None = None,
               warn=None, physics: bool = True, cells: int = 0) -> Estimate:
    """Refuse a grid whose estimate exceeds the memory limit unless ``force``; above
    :data:`WARN_VOXELS`, pass the estimate to ``warn`` (one line). ``cells``: the grid's
    size, see :func:`estimate`."""
    est = estimate(n_voxels, physics=physics, cells=cells)
    limit = memory_limit_mib() if limit_mib is None else limit_mib
    if limit is not None and est.mib > limit and not force:
        hint = "" if not physics or estimate(n_voxels, False, cells).mib > limit else (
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
