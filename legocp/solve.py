"""One entry point for every front end: warm start -> window re-solving -> metrics.

``WARM_STARTS`` and ``WINDOW_SOLVERS`` are registries of plain functions, so the command
line maps ``--warm`` and ``--windows`` to one function each.

Examples
--------
>>> import numpy as np
>>> r = solve(np.ones((4, 4, 3), dtype=bool), warm="op", windows="none", seed=1)
>>> r.metrics["components"], r.valid
(1, True)
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from . import __version__
from .layout import Layout, validate_layout
from .metrics import layout_metrics
from .voxels import check_voxels
from .warm import WARM_STARTS

__all__ = ["solve", "SolveResult", "WARM_STARTS", "WARM_CHOICES", "WINDOW_SOLVERS",
           "no_windows", "NoLayoutFound", "add_bounds"]


@dataclass
class WindowOutcome:
    """What a window solver returns: the best layout and its search statistics."""

    layout: Layout
    stats: dict = field(default_factory=dict)
    interrupted: bool = False


def no_windows(voxels, layout, **_kwargs) -> WindowOutcome:
    """``--windows none``: the warm start is the result."""
    return WindowOutcome(layout)


def _exact(voxels, layout, **kw) -> WindowOutcome:
    from .lns import exact_lns

    return exact_lns(voxels, layout, **kw)


def _heuristic(voxels, layout, **kw) -> WindowOutcome:
    from .reassembly import heuristic_reassembly

    return heuristic_reassembly(voxels, layout, **kw)


WINDOW_SOLVERS: dict[str, Callable[..., WindowOutcome]] = {
    "none": no_windows,
    "exact": _exact,
    "heuristic": _heuristic,
}

#: ``--warm`` choices: the warm starts, and "none" for one exact model of the whole shape.
WARM_CHOICES = (*WARM_STARTS, "none")


class NoLayoutFound(RuntimeError):
    """The whole-model solve found no layout within its time limit."""


@dataclass
class SolveResult:
    layout: Layout
    metrics: dict
    solver_info: dict
    seconds: float
    valid: bool
    interrupted: bool = False

    def summary(self) -> dict:
        """The ``--json`` line: at least voxels, bricks, components, snc, seconds, valid."""
        m = self.metrics
        out = {"voxels": m["voxels"], "bricks": m["bricks"], "components": m["components"],
               "snc": round(m["snc"], 4), "seconds": round(self.seconds, 4),
               "valid": self.valid, "warm": self.solver_info["warm"],
               "windows": self.solver_info["windows"], "seed": self.solver_info["seed"],
               "warm_seconds": round(self.solver_info["warm_seconds"], 4),
               "secondary_voxels": sum(c["voxels"] for c in m["secondary"]["components"]),
               "interrupted": self.interrupted}
        if "bounds" in m:
            b = m["bounds"]
            out.update({"bricks_bound": b["bricks"], "gap_percent": b["gap_percent"],
                        "components_bound": b["components"],
                        "unavoidable": b["unavoidable"], "bound_seconds": b["seconds"]})
        out.update({k: v for k, v in self.solver_info.get("window_stats", {}).items()
                    if k != "trace"})
        return out

    def human_summary(self, name: str) -> str:
        m = self.metrics
        state = "one connected component" if m["components"] == 1 else (
            f"{m['components']} components ({m['secondary']['count']} detached, "
            f"{sum(c['voxels'] for c in m['secondary']['components'])} voxels)")
        lines = [f"{name}: {m['voxels']} voxels -> {m['bricks']} bricks, {state}",
                 f"  warm start {self.solver_info['warm']}, windows "
                 f"{self.solver_info['windows']}, seed {self.solver_info['seed']}: "
                 f"{self.seconds:.2f} s, SNC {m['snc']:.2f}, layout "
                 f"{'valid' if self.valid else 'INVALID'}"]
        if "bounds" in m:
            b = m["bounds"]
            lines.append(f"  lower bounds: {b['bricks']} bricks (gap {b['gap_percent']:.1f}%), "
                         f"{b['components']} component(s)")
            for c in b["proven"]:
                where = f", region {c['region']}" if c["region"] else ""
                lines.append(f"  proven unavoidable: a detached component of {c['voxels']} "
                             f"voxel(s) ({c['kind']} argument{where})")
        if self.interrupted:
            lines.append("  interrupted: this is the best layout found so far")
        return "\n".join(lines)


def solve(voxels: np.ndarray, *, warm: str = "op", windows: str = "none", seed: int = 0,
          surface: np.ndarray | None = None, border: np.ndarray | None = None,
          schedule: str = "full",
          progress: Callable[[str], None] | None = None, time_limit: float | None = None,
          workers: int = 1, force: bool = False, bounds: bool = True,
          prove_time: float = 10.0, bound_time: float = 0.0,
          **window_options) -> SolveResult:
    """Solve ``voxels``: warm start, then window re-solving, then metrics.

    ``warm="none"`` solves one CP-SAT model of the whole shape within ``time_limit``
    (default 60 s; refused above :data:`legocp.exact.whole.MAX_WHOLE_VOXELS` unless
    ``force``). ``time_limit`` is otherwise the window search's budget (default: scaled to
    the shape, see :func:`legocp.lns.auto_time_limit`). Every returned layout has passed
    :func:`legocp.layout.validate_layout`.

    ``surface`` (e.g. a BRICKS ``*_out.npy`` shell) is where the metrics look for
    secondary components on the surface. ``border`` is the border indicator I(n) of the
    warm start's Equation 1; by default it is computed from the voxels (a filled voxel
    with an empty 6-neighbour), as the paper's implementation does, which measured 0.4% to
    1% fewer bricks on BRICKS medium and high than taking the shell.

    With ``bounds`` (default), the metrics also hold lower bounds (see :func:`add_bounds`):
    bricks (the fast per-layer tiling bound) and components (islands, plus what the prover
    shows unavoidable within ``prove_time`` seconds when the layout is disconnected). The
    solve's ``seconds`` do not include them; ``metrics["bounds"]["seconds"]`` does.
    """
    if warm not in WARM_CHOICES:
        raise ValueError(f"unknown warm start {warm!r}; choose from {sorted(WARM_CHOICES)}")
    if windows not in WINDOW_SOLVERS:
        raise ValueError(f"unknown window solver {windows!r}; choose from "
                         f"{sorted(WINDOW_SOLVERS)}")
    voxels = check_voxels(voxels)
    t0 = time.perf_counter()
    if progress:
        progress(f"warm start {warm}")
    whole_stats: dict = {}
    if warm == "none":
        from .exact.whole import solve_whole

        layout, res = solve_whole(voxels, time_limit=60.0 if time_limit is None else time_limit,
                                  workers=workers, seed=seed, force=force)
        whole_stats = {"whole_status": res.status, "objective_bound": res.bound,
                       "objective_weight": res.weight, "objective": res.objective}
        if layout is None:
            raise NoLayoutFound(f"CP-SAT found no layout of the whole shape in the time "
                                f"limit ({res.status}); raise --time-limit or use --warm op")
    else:
        layout = WARM_STARTS[warm](voxels, seed=seed, surface=border, schedule=schedule)
    warm_seconds = time.perf_counter() - t0
    if warm == "none" and whole_stats["whole_status"] == "optimal":
        outcome = WindowOutcome(layout)  # a proven optimum: nothing for windows to do
    else:
        # after a whole-model solve, the windows get what is left of its time limit
        window_limit = time_limit if time_limit is None or warm != "none" else max(
            0.0, time_limit - warm_seconds)
        outcome = WINDOW_SOLVERS[windows](voxels, layout, seed=seed, surface=border,
                                          schedule=schedule, progress=progress, warm=warm,
                                          time_limit=window_limit, workers=workers,
                                          **window_options)
    outcome.stats.update(whole_stats)
    seconds = time.perf_counter() - t0
    validate_layout(voxels, outcome.layout)
    metrics = layout_metrics(voxels, outcome.layout, surface=surface, seed=seed)
    info = {"name": "legocp", "version": __version__, "warm": warm, "windows": windows,
            "seed": seed, "schedule": schedule, "warm_seconds": warm_seconds,
            "seconds": seconds, "window_stats": outcome.stats}
    metrics["seconds"] = seconds
    if bounds and not outcome.interrupted:
        add_bounds(voxels, outcome.layout, metrics, prove_time=prove_time,
                   bound_time=bound_time, seed=seed)
    return SolveResult(outcome.layout, metrics, info, seconds, True, outcome.interrupted)


def add_bounds(voxels: np.ndarray, layout: Layout, metrics: dict, *, prove_time: float = 10.0,
               bound_time: float = 0.0, seed: int = 0) -> dict:
    """Put lower bounds on bricks and components, and the gap, into ``metrics["bounds"]``.

    The brick bound is the fast one (no solver) unless ``bound_time`` > 0, which runs the
    per-layer CP-SAT minimum tilings within that many seconds (on the bundled Spot model:
    216 in 3.8 s, against 188 for the fast bound in 0.5 s).

    ``gap_percent`` is ``100 (bricks - bound) / bricks``. When the layout has more
    components than there are voxel islands, :func:`legocp.prove.prove` looks for proofs
    that the extra ones are unavoidable; ``unavoidable`` is True when the layout's count
    equals the proven bound (every extra component is proven), and ``proven`` names them.
    """
    from .bounds import brick_lower_bound, component_lower_bound

    t0 = time.perf_counter()
    bricks = brick_lower_bound(voxels, fast=bound_time <= 0,
                               time_limit=bound_time if bound_time > 0 else None)["bound"]
    comps = component_lower_bound(voxels)
    proven: list[dict] = []
    if metrics["components"] > comps and prove_time > 0:
        from .prove import prove

        result = prove(voxels, layout, time_limit=prove_time, seed=seed)
        comps = max(comps, result.component_bound)
        proven = [{"voxels": c["voxels"], "kind": c["kind"], "region": c["region"]}
                  for c in result.components if c["proven"]]
    out = {"bricks": int(bricks), "components": int(comps),
           "gap_percent": round(100.0 * (metrics["bricks"] - bricks) / metrics["bricks"], 2),
           "unavoidable": metrics["components"] > 1 and metrics["components"] == comps,
           "proven": proven, "seconds": round(time.perf_counter() - t0, 4)}
    metrics["bounds"] = out
    return out
