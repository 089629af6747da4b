"""What the force analysis reports: :class:`StabilityReport`, and heatmap colours."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["StabilityReport", "describe", "utilisation_rgb", "utilisation_ldraw_colors",
           "heatmap_caption", "write_heatmap"]


@dataclass
class StabilityReport:
    """The static stability of one layout on one support.

    Attributes
    ----------
    stable : bool or None
        None when the LP ran out of time (undecided). Otherwise True when every brick in equilibrium (``brick_slack`` below
        :data:`legocp.physics.lp.SLACK_TOL`) and no knob over its capacity (overload below
        :data:`legocp.physics.lp.OVER_TOL`).
    support : str
        ``"table"`` or ``"plate"``.
    method : str
        Which answered (:data:`legocp.physics.LADDER`): ``"lp"`` (the whole force LP,
        HiGHS simplex), ``"ipm"`` (the feasibility LP by interior point,
        :func:`legocp.physics.lp.solve_feasibility`), ``"maximin"`` (the maximin LP by
        Clarabel, :mod:`legocp.physics.maximin`), ``"screen"`` (the older one load path,
        :mod:`legocp.physics.screen`, on request) or ``"floating"`` (a part touches no
        support: unstable before any LP, its bricks failing); ``"undecided"`` (no step
        decided within its iteration budget) and ``"lp-timeout"`` (a wall-clock
        ``time_limit`` ran out) when undecided.
    max_utilisation : float
        The worst joint utilisation (see ``joint_utilisation``), of the kind
        ``utilisation_kind`` says; NaN when not measured (None in :meth:`summary`).
    margin : float
        ``1 - max_utilisation``: Luo et al. 2015's maximin margin (negative when a joint
        is over capacity).
    joint_lower, joint_upper, joint_knobs : (J,) int arrays
        Each joint's bricks (``lower`` -1: the support) and its number of knobs.
    joint_utilisation : (J,) float
        The joint's total knob pull divided by ``T * knobs`` (0 for joints without knobs);
        above 1 only when the joint is over capacity.
    joint_overload : (J,) float
        Newtons of pull beyond the capacity of its knobs, summed.
    brick_utilisation : (n,) float
        The worst utilisation of the joints the brick takes part in.
    brick_slack : (n,) float
        Newtons missing from the brick's equilibrium (L1 over the force row and the two
        torque rows divided by the lever unit of one stud).
    failing_joints, failing_bricks : int arrays
        Joints with a knob over capacity; bricks out of equilibrium.
    seconds : float
        Time of the analysis (contacts, LP, report), in-process.
    utilisation_kind : str
        ``"exact"``: ``max_utilisation`` is the least worst utilisation any force
        distribution achieves (the maximin, checked from the returned forces);
        ``"upper-bound"``: that of one valid distribution (the load-path screen, or a
        maximin answer certified within 0.02 of the least only), at least the maximin; ``"not-measured"``: no figure (unstable, undecided, or a layout too
        large for the maximin LP); the utilisations are then NaN.
    """

    stable: bool | None
    support: str
    method: str
    max_utilisation: float
    margin: float
    joint_lower: np.ndarray
    joint_upper: np.ndarray
    joint_knobs: np.ndarray
    joint_utilisation: np.ndarray
    joint_overload: np.ndarray
    brick_utilisation: np.ndarray
    brick_slack: np.ndarray
    failing_joints: np.ndarray
    failing_bricks: np.ndarray
    seconds: float
    utilisation_kind: str = "not-measured"
    #: The work of the analysis, per step of the ladder that ran (:func:`legocp.physics.
    #: analyze`): ``method``, ``bricks``, ``knobs``, and the solver's ``iterations`` (and
    #: ``nnz`` of its matrix); counts, not seconds, so a work budget can charge them.
    steps: list = field(default_factory=list)

    def summary(self) -> dict:
        """The fields that go into ``solve``'s and ``analyze``'s JSON line."""
        def num(v):
            return None if not np.isfinite(v) else round(float(v), 4)

        return {"stable": None if self.stable is None else bool(self.stable),
                "max_utilisation": num(self.max_utilisation), "margin": num(self.margin),
                "utilisation_kind": self.utilisation_kind,
                "failing_joints": int(len(self.failing_joints)),
                "failing_bricks": int(len(self.failing_bricks)),
                "support": self.support, "physics_method": self.method,
                "physics_seconds": round(self.seconds, 4)}

    def details(self, bricks: np.ndarray, limit: int = 20) -> dict:
        """The failing joints and bricks by name, worst first, at most ``limit`` each."""
        def brick(i):
            return [int(v) for v in bricks[i]] if i >= 0 else self.support

        def num(v, digits):
            return None if not np.isfinite(v) else round(float(v), digits)

        fj = self.failing_joints[np.argsort(-self.joint_overload[self.failing_joints],
                                            kind="stable")][:limit]
        fb = self.failing_bricks[np.argsort(-self.brick_slack[self.failing_bricks],
                                            kind="stable")][:limit]
        return {"failing_joint_list": [
                    {"lower": brick(int(self.joint_lower[j])),
                     "upper": brick(int(self.joint_upper[j])),
                     "knobs": int(self.joint_knobs[j]),
                     "utilisation": num(self.joint_utilisation[j], 4),
                     "overload_n": num(self.joint_overload[j], 6)} for j in fj],
                "failing_brick_list": [
                    {"brick": brick(int(i)), "slack_n": num(self.brick_slack[i], 6)}
                    for i in fb]}

    def record(self, bricks: np.ndarray, limit: int = 20) -> dict:
        """:meth:`summary` and :meth:`details` in one JSON-ready dict (what a layout file's
        metrics keep)."""
        return {**self.summary(), **self.details(bricks, limit)}

    def human(self, bricks: np.ndarray, limit: int = 5) -> list[str]:
        """Summary lines for a terminal."""
        return describe(self.record(bricks, limit))


def describe(rec: dict, limit: int = 5) -> list[str]:
    """Terminal lines for a :meth:`StabilityReport.record`.

    >>> describe({"stable": False, "support": "table", "physics_method": "ipm",
    ...           "max_utilisation": None, "utilisation_kind": "not-measured",
    ...           "failing_joints": 1, "failing_bricks": 0, "physics_seconds": 0.02,
    ...           "failing_joint_list": [{"lower": [0, 0, 0, 2, 1], "upper": [1, 0, 1, 8, 1],
    ...                                   "knobs": 1, "utilisation": None,
    ...                                   "overload_n": 0.05}]})[1]
    '    joint [0, 0, 0, 2, 1] under [1, 0, 1, 8, 1]: 1 knob(s), 0.0500 N over capacity'
    """
    if rec["stable"] is None:
        why = ("the analysis ran out of time" if rec["physics_method"] == "lp-timeout" else
               "no method decided within its iteration budget")
        return [f"  physics ({rec['support']}): undecided, {why} ({rec['physics_seconds']:.2f} "
                f"s; --physics-time S gives it a wall-clock budget instead)"]
    state = "stable" if rec["stable"] else "UNSTABLE"
    kind = rec.get("utilisation_kind", "exact")
    if rec["max_utilisation"] is None:
        worst = "utilisations not measured"
    else:
        bound = "at most " if kind == "upper-bound" else ""
        worst = (f"worst joint at {bound}{100 * rec['max_utilisation']:.1f}% of its knobs' "
                 f"capacity ({kind})")
    lines = [f"  physics ({rec['support']}, {rec['physics_method']}): {state}, {worst}, "
             f"{rec['failing_joints']} failing joint(s), {rec['failing_bricks']} brick(s) out "
             f"of equilibrium ({rec['physics_seconds']:.3f} s)"]
    for j in rec.get("failing_joint_list", [])[:limit]:
        at = "" if j["utilisation"] is None else f" at {100 * j['utilisation']:.0f}%"
        lines.append(f"    joint {j['lower']} under {j['upper']}: {j['knobs']} knob(s){at}, "
                     f"{j['overload_n']:.4f} N over capacity")
    for b in rec.get("failing_brick_list", [])[:limit]:
        lines.append(f"    brick {b['brick']} out of equilibrium by {b['slack_n']:.4f} N")
    return lines


#: Heatmap stops: utilisation 0, 0.5, 1 -> green, yellow, red; the bricks of a failing
#: joint red; out of equilibrium magenta; not measured grey.
_STOPS = np.array([[0.20, 0.65, 0.30], [0.95, 0.85, 0.20], [0.85, 0.15, 0.10]])
FAIL_RGB = np.array([0.75, 0.10, 0.75])
OVER_RGB = _STOPS[2]
UNMEASURED_RGB = np.array([0.62, 0.62, 0.62])


def _failing_joint_bricks(report: StabilityReport) -> np.ndarray:
    """The bricks on either side of a failing joint (the support left out)."""
    fj = report.failing_joints
    both = np.concatenate([report.joint_lower[fj], report.joint_upper[fj]])
    return np.unique(both[both >= 0])


def utilisation_rgb(report: StabilityReport) -> np.ndarray:
    """``(n, 3) float`` heatmap colour per brick: green (0) to yellow (0.5) to red (1 and
    above) by ``brick_utilisation``, grey where it was not measured; whatever the method,
    the bricks of a failing joint red and bricks out of equilibrium magenta.

    >>> from legocp.layout import Layout
    >>> from legocp.physics import analyze
    >>> tip = Layout.from_bricks((9, 1, 2), [[0, 0, 0, 2, 1], [1, 0, 1, 8, 1]])
    >>> r = analyze(tip, "plate", capacity=0.001, method="ipm")   # weak knobs: it breaks
    >>> r.stable, r.utilisation_kind, utilisation_rgb(r).round(2).tolist()
    (False, 'not-measured', [[0.85, 0.15, 0.1], [0.85, 0.15, 0.1]])
    """
    u = np.clip(np.nan_to_num(report.brick_utilisation, nan=0.0), 0.0, 1.0) * 2.0
    i = np.minimum(u.astype(int), 1)
    t = (u - i)[:, None]
    rgb = _STOPS[i] * (1 - t) + _STOPS[i + 1] * t
    rgb[np.isnan(report.brick_utilisation)] = UNMEASURED_RGB
    rgb[_failing_joint_bricks(report)] = OVER_RGB
    rgb[report.failing_bricks] = FAIL_RGB
    return rgb


#: LDraw colours by utilisation band (< 0.1, < 0.25, < 0.5, < 0.75, < 1, >= 1): Green,
#: Lime, Yellow, Orange, Red, Dark Red; Magenta for bricks out of equilibrium, Red for the
#: bricks of a failing joint, Light Bluish Grey where not measured.
_LDRAW_BANDS = np.array([0.1, 0.25, 0.5, 0.75, 1.0 - 1e-9])
_LDRAW_CODES = np.array([2, 27, 14, 25, 4, 320])
LDRAW_FAIL = 26
LDRAW_OVER = 4
LDRAW_UNMEASURED = 71


def utilisation_ldraw_colors(report: StabilityReport) -> np.ndarray:
    """``(n,) int`` LDraw colour code per brick by utilisation band (standard colours, so
    every viewer shows them)."""
    u = report.brick_utilisation
    codes = _LDRAW_CODES[np.searchsorted(_LDRAW_BANDS, np.nan_to_num(u, nan=0.0),
                                         side="right")]
    codes[np.isnan(u)] = LDRAW_UNMEASURED
    codes[_failing_joint_bricks(report)] = LDRAW_OVER
    codes[report.failing_bricks] = LDRAW_FAIL
    return codes


def heatmap_caption(n_bricks: int, report: StabilityReport) -> str:
    """The heatmap picture's caption: verdict, worst joint (and of what kind), or that the
    utilisations were not measured (the bricks are grey then), and the failing joints.

    >>> from legocp.layout import Layout
    >>> from legocp.physics import analyze
    >>> tip = Layout.from_bricks((9, 1, 2), [[0, 0, 0, 2, 1], [1, 0, 1, 8, 1]])
    >>> heatmap_caption(2, analyze(tip, "plate"))
    '2 bricks, stable on a plate, worst joint 18% (exact)'
    >>> heatmap_caption(2, analyze(tip, "plate", method="ipm"))
    '2 bricks, stable on a plate, utilisations not measured (grey)'
    """
    state = {True: "stable", False: "UNSTABLE", None: "undecided"}[report.stable]
    text = f"{n_bricks} bricks, {state} on a {report.support}"
    if report.utilisation_kind == "not-measured" or not np.isfinite(report.max_utilisation):
        text += ", utilisations not measured (grey)"
    else:
        bound = "at most " if report.utilisation_kind == "upper-bound" else ""
        text += (f", worst joint {bound}{100 * report.max_utilisation:.0f}% "
                 f"({report.utilisation_kind})")
    if len(report.failing_joints):
        text += f", {len(report.failing_joints)} failing joint(s) in red"
    return text


def write_heatmap(layout, report: StabilityReport, path) -> None:
    """Write the utilisation heatmap of ``layout`` to ``path``: a PNG through
    :func:`legocp.render.render_model` (``.png``), or an LDraw model with a standard colour
    per brick by utilisation band (``.ldr``/``.mpd``)."""
    from pathlib import Path

    path = Path(path)
    if path.suffix.lower() == ".png":
        from ..render import render_model

        render_model(layout, path, brick_rgb=utilisation_rgb(report),
                     caption=heatmap_caption(layout.n_bricks, report))
    else:
        from ..export.ldraw import ldraw_text
        from ..layout import atomic_write_text

        atomic_write_text(path, ldraw_text(layout, utilisation_ldraw_colors(report),
                                           name=path.name, mpd=path.suffix.lower() == ".mpd"))
