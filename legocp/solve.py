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
from dataclasses import dataclass
from typing import Callable

import numpy as np

from . import __version__
from .colour.labels import label_kwargs
from .layout import Layout, validate_layout
from .metrics import layout_metrics
from .outcome import WindowOutcome  # noqa: F401 - re-exported: solvers return it
from .voxels import check_voxels
from .warm import WARM_STARTS

__all__ = ["solve", "SolveResult", "WARM_STARTS", "WARM_CHOICES", "WINDOW_SOLVERS",
           "no_windows", "NoLayoutFound", "add_bounds"]


def no_windows(voxels, layout, **_kwargs) -> WindowOutcome:
    """``--windows none``: the warm start is the result."""
    return WindowOutcome(layout)


def _exact(voxels, layout, **kw) -> WindowOutcome:
    from .lns import exact_lns

    return exact_lns(voxels, layout, **kw)


def _greedy(voxels, layout, **kw) -> WindowOutcome:
    from .lns import greedy_lns

    return greedy_lns(voxels, layout, **kw)


def _heuristic(voxels, layout, **kw) -> WindowOutcome:
    from .reassembly import heuristic_reassembly

    return heuristic_reassembly(voxels, layout, **kw)


WINDOW_SOLVERS: dict[str, Callable[..., WindowOutcome]] = {
    "none": no_windows,
    "exact": _exact,
    "greedy": _greedy,
    "heuristic": _heuristic,
}

#: ``--warm`` choices: the warm starts, "auto" (:func:`legocp.warm.auto_warm`: the tiling
#: for the certified default above a size, else OP) and "none" for one exact model of the
#: whole shape.
WARM_CHOICES = (*WARM_STARTS, "auto", "none")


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

    def cost(self) -> dict:
        """What a builder pays (:func:`legocp.cost.builder_cost`): voxels built, shell and
        support voxels, bricks, grams; a solid's shell is every voxel it builds."""
        from .cost import builder_cost

        h = self.metrics.get("hollow")
        return builder_cost(self.layout, None if h is None else h["shell_voxels"])

    def summary(self) -> dict:
        """The ``--json`` line: at least voxels, bricks, components, snc, seconds, valid;
        ``voxels_built``, ``shell_voxels``, ``support_voxels`` and ``mass_g``
        (:meth:`cost`)."""
        m = self.metrics
        out = {"voxels": m["voxels"], "bricks": m["bricks"], "components": m["components"],
               **{k: v for k, v in self.cost().items() if k != "bricks"},
               "snc": round(m["snc"], 4), "seconds": round(self.seconds, 4),
               "valid": self.valid, "warm": self.solver_info["warm"],
               "windows": self.solver_info["windows"], "seed": self.solver_info["seed"],
               "warm_seconds": round(self.solver_info["warm_seconds"], 4),
               "secondary_voxels": sum(c["voxels"] for c in m["secondary"]["components"]),
               "interrupted": self.interrupted}
        if "bounds" in m:
            b = m["bounds"]
            out.update({"bricks_bound": b["bricks"], "gap_percent": b["gap_percent"],
                        "bound_kind": b["kind"], "proven_optimal": b["proven_optimal"],
                        "components_bound": b["components"],
                        "unavoidable": b["unavoidable"], "bound_seconds": b["seconds"],
                        "brick_bound_seconds": b["bricks_seconds"]})
        # the search's own counts of bricks and components describe its layout, which
        # --stable and --prove-optimal may change afterwards: the metrics' figures win
        out.update({k: v for k, v in self.solver_info.get("window_stats", {}).items()
                    if k != "trace" and k not in out})
        if "colour" in m:  # a coloured solve (labels): colours used, error, split bricks
            out["colour"] = m["colour"]
        if "hollow" in m:  # solve --hollow K: shell, supports, columns (legocp.hollow)
            out["hollow"] = m["hollow"]
        if "stable_search" in m:  # solve --stable on a solid (legocp.stable)
            out["stable_search"] = m["stable_search"]
        if "physics" in m:  # legocp.physics: stable, max_utilisation, failing joints
            out.update({k: v for k, v in m["physics"].items() if not k.endswith("_list")})
        return out

    def human_summary(self, name: str) -> str:
        from .text import plural

        m = self.metrics
        state = "one connected component" if m["components"] == 1 else (
            f"{m['components']} components ({m['secondary']['count']} detached, "
            f"{plural(sum(c['voxels'] for c in m['secondary']['components']), 'voxel')})")
        lines = [f"{name}: {plural(m['voxels'], 'voxel')} -> {plural(m['bricks'], 'brick')}, "
                 f"{state}",
                 f"  warm start {self.solver_info['warm']}, windows "
                 f"{self.solver_info['windows']}, seed {self.solver_info['seed']}: "
                 f"{self.seconds:.2f} s, SNC {m['snc']:.2f}, layout "
                 f"{'valid' if self.valid else 'INVALID'}"]
        from .cost import describe_cost

        lines.append(describe_cost(self.cost()))
        if "bounds" in m:
            b = m["bounds"]
            lines.append(f"  lower bounds: {plural(b['bricks'], 'brick')} ({b['kind']}; "
                         + ("proven optimal" if b["proven_optimal"] else
                            f"certified gap {b['gap_percent']:.2f}%")
                         + f"), {plural(b['components'], 'component')}")
            for c in b["proven"]:
                where = f", region {c['region']}" if c["region"] else ""
                lines.append(f"  proven unavoidable: a detached component of "
                             f"{plural(c['voxels'], 'voxel')} ({c['kind']} argument{where})"
                             + (f": {c['colour_boundary']}" if c.get("colour_boundary")
                                else ""))
        c = m.get("colour", {})
        if "colors" in c:  # a coloured solve, coloured by legocp.colour.colored
            lines.append(f"  colour: {plural(c['colors'], 'colour')} of palette "
                         f"{c['palette']}; CIEDE2000 of visible faces mean "
                         f"{c['delta_e_mean']:.2f}, 95th percentile {c['delta_e_p95']:.2f}"
                         + (f"; {plural(c['split_bricks'], 'brick')} split"
                            if c.get("split_bricks") else "")
                         + (f"; tolerance {c['tolerance']['tolerance']:g}: "
                            f"{plural(c['tolerance'].get('recoloured', 0), 'visible voxel')} "
                            f"recoloured" if c.get("tolerance") else ""))
        ws = self.solver_info.get("window_stats", {})
        if "proven_optimal" in ws and "whole_seconds" in ws and "certify_seconds" not in ws:
            lines.append("  whole model: " + (
                "proven optimal" if ws["proven_optimal"] else
                f"not proven optimal in {ws['whole_seconds']:.1f} s ({ws['whole_status']})"
                + ("" if ws["certified_bricks_bound"] is None else
                   f", certified bound {plural(ws['certified_bricks_bound'], 'brick')}"
                   + (f" ({ws['certified_bound_kind']})" if ws.get("certified_bound_kind")
                      else ""))))
        if "physics" in m:
            from .physics.report import describe

            lines.extend(describe(m["physics"]))
        if "stable_search" in m:  # solve --stable (legocp.stable)
            from .stable import describe_search

            lines.append(describe_search(m["stable_search"]))
        if "hollow" in m:  # solve --hollow K (legocp.hollow)
            h = m["hollow"]
            lines.append(f"  hollow K={h['k']}: shell {plural(h['shell_voxels'], 'voxel')} + "
                         f"{plural(h['support_voxels'], 'support voxel')} of "
                         f"{h['interior_voxels']} interior ({plural(h['columns'], 'connecting support')}"
                         f", warm start {h['warm_chosen']})")
        if "certify_seconds" in ws:  # the default: a certified gap (legocp.certify)
            lines.append(f"  certificate: goal {ws['goal_gap_percent']:.2f}% "
                         + ("reached" if ws["gap_reached"] else "not reached")
                         + f", work {ws['work_used']:.2f} of {ws['work_seconds']:.2f} s"
                         + (" (stopped by the clock cap)" if ws["wall_capped"] else ""))
        if self.interrupted:
            lines.append("  interrupted: this is the best layout found so far")
        return "\n".join(lines)


def solve(voxels: np.ndarray, *, warm: str = "op", windows: str = "none", seed: int = 0,
          surface: np.ndarray | None = None, border: np.ndarray | None = None,
          schedule: str = "full",
          progress: Callable[[str], None] | None = None, time_limit: float | None = None,
          workers: int | None = None, force: bool = False, bounds: bool = True,
          prove_time: float = 10.0, bound_time: float = 0.0,
          labels: np.ndarray | None = None, physics: str | None = "table",
          physics_time: float | None = None, prove_optimal: float | None = None,
          stable: bool = False, stable_time: float | None = None,
          colour_names=None, certify: bool | float = False,
          work_seconds: float | None = None, **window_options) -> SolveResult:
    """Solve ``voxels``: warm start, then window re-solving, then metrics.

    ``warm``: a name of :data:`legocp.warm.WARM_STARTS`, ``"auto"`` (the command line's
    default: :func:`legocp.warm.auto_warm` by size, the tiling for the certified default
    above :data:`legocp.warm.TILING_FROM` voxels, else OP) or ``"none"`` (below).

    ``prove_optimal`` (seconds) ends the solve with one CP-SAT model of the whole shape
    that starts from the search's layout as a complete hint
    (:func:`legocp.exact.whole.prove_optimal`): it returns a proven optimum or a certified
    brick bound, and never a worse layout (refused above
    :data:`legocp.exact.whole.MAX_WHOLE_VOXELS` voxels unless ``force``). ``warm="none"``
    is its alias: an OP warm start and the default search, then the whole model within
    ``time_limit`` (default 60 s). ``time_limit`` is otherwise the window search's budget
    in wall-clock seconds (default: work, see Budgets below). Every returned layout has
    passed :func:`legocp.layout.validate_layout`.

    ``surface`` (e.g. a BRICKS ``*_out.npy`` shell) is where the metrics look for
    secondary components on the surface. ``border`` is the border indicator I(n) of the
    warm start's Equation 1; by default it is computed from the voxels (a filled voxel
    with an empty 6-neighbour), as the paper's implementation does, which measured 0.4% to
    1% fewer bricks on BRICKS medium and high than taking the shell.

    With ``bounds`` (default), the metrics also hold lower bounds (see :func:`add_bounds`):
    bricks (the fast per-layer tiling bound) and components (islands, plus what the prover
    shows unavoidable within ``prove_time`` seconds when the layout is disconnected). The
    fast brick bound runs in a background thread from the start
    (:class:`legocp.bounds.BackgroundBound`), beside the search. The solve's ``seconds``
    do not include the bounds; ``metrics["bounds"]["seconds"]`` is what they add after the
    search (waiting for the brick bound, the prover), ``["bricks_seconds"]`` the brick
    bound's own time.

    ``labels`` (an ``int32`` grid of the voxels' shape: -1 any colour, ``k >= 0`` colour
    class ``k``; see :mod:`legocp.colour.labels`) makes the result colour-legal: every brick
    covers at most one class. Warm starts and window solvers that take a ``labels``
    argument get it; bricks that still cover two classes are split afterwards
    (:func:`legocp.colour.labels.split_mixed_bricks`), counted in
    ``metrics["colour"]["split_bricks"]``. Hidden voxels (-1) take whatever colour the
    bricks that connect the model need; the prover, when components remain, reasons
    about coloured layouts, and a component the colour classes force apart names the
    colour boundary that does it (``colour_names``: a name per class).
    ``labels`` may instead be a ``uint64`` grid of allowed-colour masks
    (:mod:`legocp.colour.masks`, ``--colour-tolerance``): a brick is then legal when its
    cells allow a common colour, and the search chooses among them; the prover reasons
    on the masks (``colour_names``: a name per bit). The search always works on masks (a
    label grid converts exactly).

    ``physics`` (``"table"``, ``"plate"`` or None to skip) runs the static stability
    analysis (:func:`legocp.physics.analyze`) on the result: ``stable``,
    ``max_utilisation`` (with ``utilisation_kind``) and the failing counts go into
    ``metrics["physics"]``. By default its methods stop on their iteration budgets (the
    same verdict and figures whatever the machine's load); ``physics_time`` seconds of
    wall clock instead, only when given (past them it is undecided).

    Budgets. Without ``time_limit`` the search is bounded by work, not the clock
    (:mod:`legocp.budget`): the same input, seed, version and platform give the same
    layout however loaded the machine is. ``certify`` False (the quick budget, ``legocp
    solve --fast``): :func:`legocp.lns.auto_time_limit` seconds of work (``work_seconds``
    instead, when given: ``legocp prove``'s search after its proofs). ``certify`` True
    (``legocp solve``'s default) or a target in per cent (``--gap P``): with
    ``windows="exact"``, :func:`legocp.certify.certified_search`, which stops once the
    certified gap to a sound brick bound reaches the target (True: the rule of
    :func:`legocp.certify.default_rule` by size), or when its budget (work; with
    ``time_limit``, that many wall-clock seconds) is spent. ``time_limit`` alone is the
    wall-clock mode: the window search runs for that long.

    ``workers``: CP-SAT's workers per solve (default 1). The certified default also runs
    its LP bound in a second thread beside the search (:mod:`legocp.beside`) unless
    ``workers`` is 1: ``workers=1`` is the one-thread run, the bound and the search in
    turn.

    ``stable`` (with ``physics``) re-bonds the searched layout where the analysis finds it
    failing (:func:`legocp.stable.make_stable`, within ``stable_time`` seconds of work,
    default :data:`legocp.stable.STABLE_SECONDS`, or of the clock with ``time_limit``;
    inside the solve's ``seconds``); what it did goes into ``metrics["stable_search"]``.
    """
    if warm not in WARM_CHOICES:
        raise ValueError(f"unknown warm start {warm!r}; choose from {sorted(WARM_CHOICES)}")
    if windows not in WINDOW_SOLVERS:
        raise ValueError(f"unknown window solver {windows!r}; choose from "
                         f"{sorted(WINDOW_SOLVERS)}")
    voxels = check_voxels(voxels)
    # the certified default's threads: the bound beside the search unless one is asked for
    threads, workers = (2, 1) if workers is None else (min(int(workers), 2), int(workers))
    t0 = time.perf_counter()
    if progress:
        progress(f"warm start {warm}")
    whole_stats: dict = {}
    start = warm
    if prove_optimal is not None or warm == "none":
        from .exact.whole import check_size

        # refuse before any work, with advice for the option the user gave
        check_size(voxels, force, "--warm none" if warm == "none" else "--prove-optimal")
    if warm == "none":  # alias of prove_optimal: the whole model gets the time limit
        start, prove_optimal, time_limit = "op", (60.0 if time_limit is None
                                                 else time_limit), None
    if warm == "auto":  # the tiling for the certified default above a size (legocp.warm)
        from .warm import auto_warm

        start = auto_warm(int(voxels.sum()), certify is not False and certify is not None
                          and windows == "exact", labels is not None)
    # the fast brick bound needs the voxels only: beside the search, once they are accepted
    background = None
    if bounds and bound_time <= 0:
        from .bounds import BackgroundBound
        from .colour.masks import as_masks

        # a coloured solve's bound is over the colour-legal placements (kind *-colour)
        background = BackgroundBound(voxels, colour=as_masks(labels))
    warm_kw = {}
    if start == "layers":  # CP-SAT tilings: a share of the budget (legocp.warm.layers)
        from .warm.layers import LAYERS_SHARE

        warm_kw = {"workers": workers, "time_limit": None if time_limit is None
                   else LAYERS_SHARE * time_limit}
    warm_stats: dict = {}
    if start == "tiling":  # its LPs' work is charged to the search's budget below
        warm_kw = {"stats": warm_stats}
    from .colour.masks import as_masks

    colour = as_masks(labels)  # what the search keeps: allowed colours per voxel
    layout = WARM_STARTS[start](voxels, seed=seed, surface=border, schedule=schedule,
                                progress=progress, **label_kwargs(WARM_STARTS[start], colour),
                                **warm_kw)
    warm_seconds = time.perf_counter() - t0
    search_limit = time_limit
    if start == "layers" and time_limit is not None:  # a given limit covers both
        search_limit = max(time_limit - warm_seconds, 0.1 * time_limit)
    certifying = certify is not False and certify is not None and windows == "exact"
    floor = None
    if colour is not None and windows in ("exact", "greedy"):
        # connecting windows stop where the colour classes force the components
        from .colour.connect import ColourFloor

        floor = ColourFloor(voxels, colour)
        window_options = {**window_options, "component_floor": floor}
    budget_kw: dict = {}
    if (search_limit is None and window_options.get("max_windows") is None
            and windows in ("exact", "greedy") and not certifying):
        # the quick budget, as work: the same layout whatever the load (legocp.budget)
        from .budget import WorkBudget
        from .lns import auto_time_limit

        budget_kw = {"budget": WorkBudget(auto_time_limit(int(voxels.sum())) if
                                          work_seconds is None else float(work_seconds)),
                     "connect_extra": True}
        if warm_stats.get("work"):
            budget_kw["budget"].charge("lp", region_work=warm_stats["work"])
    if certifying:
        from .certify import certified_search, default_rule

        target, goal, rule_seconds = default_rule(int(voxels.sum()))
        if certify is not True:
            target = goal = float(certify) / 100.0
        fast_bound = 0 if background is None else int(background.result()["bound"])
        outcome = certified_search(voxels, layout, target=target, seconds=rule_seconds,
                                   wall=search_limit, seed=seed, workers=workers,
                                   progress=progress, warm=start, fast_bound=fast_bound,
                                   labels=colour, goal=goal, threads=threads,
                                   fast_colour=background is not None and colour is not None,
                                   start_work=warm_stats.get("work", 0.0), **window_options)
        whole_stats = {k: outcome.stats[k] for k in (
            "proven_optimal", "certified_bricks_bound", "certified_bound_kind")}
        whole_stats["certified_components_bound"] = None
    else:
        outcome = WINDOW_SOLVERS[windows](voxels, layout, seed=seed, surface=border,
                                          schedule=schedule, progress=progress, warm=start,
                                          time_limit=search_limit, workers=workers,
                                          **label_kwargs(WINDOW_SOLVERS[windows], colour),
                                          **budget_kw, **window_options)
    reconnect = None
    if labels is not None and windows == "exact" and not outcome.interrupted:
        # colour leaves fewer bonds: more connecting windows where they can help
        # (legocp.colour.connect; bounded by windows, not the clock)
        from .colour.connect import reconnect_coloured

        outcome.layout, reconnect = reconnect_coloured(voxels, outcome.layout, colour,
                                                       seed=seed, floor=floor)
        outcome.interrupted = bool(reconnect.get("interrupted", False))
    if prove_optimal is not None and not outcome.interrupted:
        from .exact.whole import prove_optimal as whole_model

        if progress:
            progress("whole model: proving the layout optimal or bounding its gap")
        try:
            po = whole_model(voxels, outcome.layout, time_limit=prove_optimal,
                             workers=workers, seed=seed, force=force, labels=colour)
        except KeyboardInterrupt:  # the search's layout is complete: return it
            outcome.interrupted = True
        else:
            outcome.layout = po.layout
            whole_stats = {"whole_status": po.status, "proven_optimal": po.optimal,
                           "certified_bricks_bound": po.bricks_bound,
                           "certified_components_bound": po.components_bound,
                           "objective_bound": po.objective_bound,
                           "whole_improved": po.improved,
                           # which bound certifies: layers-fast, layers, connected, whole
                           "certified_bound_kind": po.stats.get("bound_kind"),
                           "whole_seconds": round(po.seconds, 4)}
    outcome.stats.update({k: v for k, v in whole_stats.items()
                          if k != "certified_components_bound"})
    stable_stats = None
    stable_reports: list = []  # the analysis of the layout --stable returns
    if stable and physics is not None and not outcome.interrupted:
        from .stable import STABLE_SECONDS, make_stable

        try:
            outcome.layout, stable_stats = make_stable(
                voxels, outcome.layout, support=physics, seed=seed, workers=workers,
                time_limit=STABLE_SECONDS if stable_time is None else stable_time,
                progress=progress, physics_time=physics_time, labels=colour,
                reports=stable_reports, wall_clock=time_limit is not None)
            outcome.interrupted = stable_stats["interrupted"]
        except KeyboardInterrupt:  # in its first analysis: the searched layout stays
            outcome.interrupted = True
    split = 0
    if labels is not None:
        from .colour.labels import split_mixed_bricks

        before = outcome.layout.n_bricks
        outcome.layout = split_mixed_bricks(outcome.layout, colour)
        split = outcome.layout.n_bricks - before
    seconds = time.perf_counter() - t0
    validate_layout(voxels, outcome.layout)
    metrics = layout_metrics(voxels, outcome.layout, surface=surface, seed=seed)
    info = {"name": "legocp", "version": __version__,
            "warm": start if warm == "auto" else warm, "windows": windows,
            "seed": seed, "schedule": schedule, "warm_seconds": warm_seconds,
            "seconds": seconds, "window_stats": outcome.stats}
    metrics["seconds"] = seconds
    if stable_stats is not None:
        metrics["stable_search"] = stable_stats
    if labels is not None:
        from .colour.masks import colour_count

        metrics["colour"] = {"classes": colour_count(labels), "split_bricks": split}
        if reconnect is not None:
            metrics["colour"]["reconnect"] = reconnect
    interrupted = outcome.interrupted
    if physics is not None and not interrupted:
        from .physics import analyze

        try:
            if stable_reports and not split:  # --stable analysed this very layout
                report = stable_reports[0]
            else:
                report = analyze(outcome.layout, physics, time_limit=physics_time)
            metrics["physics"] = report.record(outcome.layout.bricks)
        except KeyboardInterrupt:  # the layout is complete: return it, without the analysis
            interrupted = True
    if bounds and not interrupted:
        try:
            add_bounds(voxels, outcome.layout, metrics, prove_time=prove_time,
                       bound_time=bound_time, seed=seed, colour=labels,
                       colour_names=colour_names,
                       brick_bound=None if background is None else background.result(),
                       certified=whole_stats.get("certified_bricks_bound"),
                       certified_components=whole_stats.get("certified_components_bound"),
                       certified_kind=whole_stats.get("certified_bound_kind"),
                       proven_optimal=whole_stats.get("proven_optimal"))
        except KeyboardInterrupt:  # the layout is complete: return it, without bounds
            metrics.pop("bounds", None)
            interrupted = True
    return SolveResult(outcome.layout, metrics, info, seconds, True, interrupted)


def add_bounds(voxels: np.ndarray, layout: Layout, metrics: dict, *, prove_time: float = 10.0,
               bound_time: float = 0.0, seed: int = 0, certified: int | None = None,
               certified_components: int | None = None,
               brick_bound: dict | None = None, colour: np.ndarray | None = None,
               colour_names=None, certified_kind: str | None = None,
               proven_optimal: bool | None = None) -> dict:
    """Put lower bounds on bricks and components, and the gap, into ``metrics["bounds"]``.

    The brick bound is the fast one (no solver) unless ``bound_time`` > 0, which runs the
    per-layer CP-SAT minimum tilings within that many seconds (on the bundled Spot model:
    216 in 3.8 s, against 188 for the fast bound in 0.5 s).

    ``gap_percent`` is ``100 (bricks - bound) / bricks``. When the layout has more
    components than there are voxel islands, :func:`legocp.prove.prove` looks for proofs
    that the extra ones are unavoidable; ``unavoidable`` is True when the layout's count
    equals the proven bound (every extra component is proven), and ``proven`` names them.
    ``certified`` and ``certified_components`` are bounds from the whole model
    (:func:`legocp.exact.whole.prove_optimal`; bricks over the layouts with the fewest
    components); the larger bound is reported. ``brick_bound`` is the brick bound's
    dict when it was computed already (:class:`legocp.bounds.BackgroundBound`): then
    ``seconds`` counts only the rest, and ``bricks_seconds`` is the bound's own time.
    ``colour`` (the solve's colour classes) makes the prover reason about coloured
    layouts; a proven component then names the colour boundary that strands it
    (``colour_boundary``).

    Every result says what it knows: ``kind`` names the brick bound (``layers-fast``,
    ``layers``: the per-layer tilings, fast or by CP-SAT; ``layers-lp``: by each region's
    tiling LP; ``connected``; ``whole``; see :mod:`legocp.certify`; ``-colour`` appended
    when ``brick_bound`` is over the colour-legal placements only), ``proven_optimal``
    whether no layout with as few components has fewer bricks (the layout meets its
    brick bound with one component per island, or the whole model proved it).
    """
    from .bounds import brick_lower_bound, component_lower_bound

    t0 = time.perf_counter()
    if brick_bound is None:
        brick_bound = brick_lower_bound(voxels, fast=bound_time <= 0,
                                        time_limit=bound_time if bound_time > 0 else None)
    bricks = brick_bound["bound"]
    kind = "layers" if bound_time > 0 else "layers-fast"
    if brick_bound.get("colour"):  # over the colour-legal placements only
        kind += "-colour"
    if certified is not None and int(certified) > int(bricks):
        bricks = int(certified)
        kind = certified_kind or "certified"
    comps = max(component_lower_bound(voxels), int(certified_components or 0))
    proven: list[dict] = []
    if metrics["components"] > comps and prove_time > 0:
        from .prove import prove

        result = prove(voxels, layout, time_limit=prove_time, seed=seed, colour=colour,
                       colour_names=colour_names)
        comps = max(comps, result.component_bound)
        proven = [{"voxels": c["voxels"], "kind": c["kind"], "region": c["region"]}
                  for c in result.components if c["proven"]]
        if colour is not None:
            from .colour.classes import statement_boundary

            for entry, c in zip(proven, [c for c in result.components if c["proven"]]):
                entry["colour_boundary"] = statement_boundary(c.get("statement", ""))
    from .regions import island_labels

    islands = island_labels(voxels)[0]
    # the brick bound holds for every layout with the fewest components (``comps``): a
    # layout with that many that meets it is optimal, whatever proved the bound
    optimal = metrics["components"] == comps and metrics["bricks"] <= bricks
    if proven_optimal and metrics["components"] == islands:
        optimal = optimal or metrics["bricks"] <= bricks
    out = {"bricks": int(bricks), "components": int(comps), "kind": kind,
           "proven_optimal": optimal,
           "gap_percent": round(100.0 * (metrics["bricks"] - bricks) / metrics["bricks"], 2),
           "unavoidable": metrics["components"] > 1 and metrics["components"] == comps,
           "proven": proven, "seconds": round(time.perf_counter() - t0, 4),
           "bricks_seconds": round(brick_bound["seconds"], 4)}
    metrics["bounds"] = out
    return out
