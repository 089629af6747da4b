"""What the force analysis reports: :class:`StabilityReport`, and heatmap colours."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["StabilityReport", "describe", "utilisation_rgb", "utilisation_ldraw_colors"]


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
        Which answered: ``"witness"`` (the layered LP witness,
        :mod:`legocp.physics.witness`: stable, or a part that touches no support),
        ``"local"`` (relaxation LPs around the witness's failing bricks proved it
        unstable, :mod:`legocp.physics.local`), ``"lp"`` (the maximin force LP),
        ``"ipm"`` (the feasibility LP by interior point,
        :func:`legocp.physics.lp.solve_feasibility`) or ``"screen"`` (the older one load
        path, :mod:`legocp.physics.screen`, on request), ``"floating"`` (a part touches
        no support: unstable before any LP, its bricks failing); ``"lp-timeout"`` and
        ``"lp-skipped"`` when undecided.
    max_utilisation : float
        The worst joint utilisation (see ``joint_utilisation``); with ``"lp"`` on a stable
        layout, the smallest worst utilisation that any force distribution achieves; with
        ``"witness"`` and ``"screen"`` that of their force distribution (an upper bound,
        often several times the maximin); with ``"local"`` that of the refuting
        relaxations (joints around the failure only); NaN with ``"ipm"`` (not computed)
        and when undecided.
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

    def summary(self) -> dict:
        """The fields that go into ``solve``'s and ``analyze``'s JSON line."""
        def num(v):
            return None if not np.isfinite(v) else round(float(v), 4)

        return {"stable": None if self.stable is None else bool(self.stable),
                "max_utilisation": num(self.max_utilisation), "margin": num(self.margin),
                "failing_joints": int(len(self.failing_joints)),
                "failing_bricks": int(len(self.failing_bricks)),
                "support": self.support, "physics_method": self.method,
                "physics_seconds": round(self.seconds, 4)}

    def details(self, bricks: np.ndarray, limit: int = 20) -> dict:
        """The failing joints and bricks by name, worst first, at most ``limit`` each."""
        def brick(i):
            return [int(v) for v in bricks[i]] if i >= 0 else self.support

        fj = self.failing_joints[np.argsort(-self.joint_overload[self.failing_joints],
                                            kind="stable")][:limit]
        fb = self.failing_bricks[np.argsort(-self.brick_slack[self.failing_bricks],
                                            kind="stable")][:limit]
        return {"failing_joint_list": [
                    {"lower": brick(int(self.joint_lower[j])),
                     "upper": brick(int(self.joint_upper[j])),
                     "knobs": int(self.joint_knobs[j]),
                     "utilisation": round(float(self.joint_utilisation[j]), 4),
                     "overload_n": round(float(self.joint_overload[j]), 6)} for j in fj],
                "failing_brick_list": [
                    {"brick": brick(int(i)), "slack_n": round(float(self.brick_slack[i]), 6)}
                    for i in fb]}

    def record(self, bricks: np.ndarray, limit: int = 20) -> dict:
        """:meth:`summary` and :meth:`details` in one JSON-ready dict (what a layout file's
        metrics keep)."""
        return {**self.summary(), **self.details(bricks, limit)}

    def human(self, bricks: np.ndarray, limit: int = 5) -> list[str]:
        """Summary lines for a terminal."""
        return describe(self.record(bricks, limit))


def describe(rec: dict, limit: int = 5) -> list[str]:
    """Terminal lines for a :meth:`StabilityReport.record`."""
    if rec["stable"] is None:
        why = ("the analysis ran out of time" if rec["physics_method"] == "lp-timeout" else
               "the witness left bricks unbalanced and the LP's budget was too small to try")
        return [f"  physics ({rec['support']}): undecided, {why} ({rec['physics_seconds']:.2f} "
                f"s; --physics-time S gives the LP more)"]
    state = "stable" if rec["stable"] else "UNSTABLE"
    # the interior point answer ("ipm") decides stability but reports no utilisation
    worst = ("worst joint not measured by this method" if rec["max_utilisation"] is None
             else f"worst joint at {100 * rec['max_utilisation']:.1f}% of its knobs' capacity")
    lines = [f"  physics ({rec['support']}, {rec['physics_method']}): {state}, {worst}, "
             f"{rec['failing_joints']} failing joint(s), {rec['failing_bricks']} brick(s) out "
             f"of equilibrium ({rec['physics_seconds']:.3f} s)"]
    for j in rec.get("failing_joint_list", [])[:limit]:
        lines.append(f"    joint {j['lower']} under {j['upper']}: {j['knobs']} knob(s) at "
                     f"{100 * j['utilisation']:.0f}% ({j['overload_n']:.4f} N over)")
    for b in rec.get("failing_brick_list", [])[:limit]:
        lines.append(f"    brick {b['brick']} out of equilibrium by {b['slack_n']:.4f} N")
    return lines


#: Heatmap stops: utilisation 0, 0.5, 1 -> green, yellow, red; out of equilibrium magenta.
_STOPS = np.array([[0.20, 0.65, 0.30], [0.95, 0.85, 0.20], [0.85, 0.15, 0.10]])
FAIL_RGB = np.array([0.75, 0.10, 0.75])


def utilisation_rgb(report: StabilityReport) -> np.ndarray:
    """``(n, 3) float`` heatmap colour per brick: green (0) to yellow (0.5) to red (1 and
    above) by ``brick_utilisation``, magenta for bricks out of equilibrium."""
    u = np.clip(report.brick_utilisation, 0.0, 1.0) * 2.0
    i = np.minimum(u.astype(int), 1)
    t = (u - i)[:, None]
    rgb = _STOPS[i] * (1 - t) + _STOPS[i + 1] * t
    rgb[report.failing_bricks] = FAIL_RGB
    return rgb


#: LDraw colours by utilisation band (< 0.1, < 0.25, < 0.5, < 0.75, < 1, >= 1): Green,
#: Lime, Yellow, Orange, Red, Dark Red; Magenta for bricks out of equilibrium.
_LDRAW_BANDS = np.array([0.1, 0.25, 0.5, 0.75, 1.0 - 1e-9])
_LDRAW_CODES = np.array([2, 27, 14, 25, 4, 320])
LDRAW_FAIL = 26


def utilisation_ldraw_colors(report: StabilityReport) -> np.ndarray:
    """``(n,) int`` LDraw colour code per brick by utilisation band (standard colours, so
    every viewer shows them)."""
    codes = _LDRAW_CODES[np.searchsorted(_LDRAW_BANDS, report.brick_utilisation, side="right")]
    codes[report.failing_bricks] = LDRAW_FAIL
    return codes


def write_heatmap(layout, report: StabilityReport, path) -> None:
    """Write the utilisation heatmap of ``layout`` to ``path``: a PNG through
    :func:`legocp.render.render_model` (``.png``), or an LDraw model with a standard colour
    per brick by utilisation band (``.ldr``/``.mpd``)."""
    from pathlib import Path

    path = Path(path)
    if path.suffix.lower() == ".png":
        from ..render import render_model

        state = {True: "stable", False: "UNSTABLE", None: "undecided"}[report.stable]
        render_model(layout, path, brick_rgb=utilisation_rgb(report),
                     caption=f"{layout.n_bricks} bricks, {state} on a {report.support}"
                             + (f", worst joint {100 * report.max_utilisation:.0f}%"
                                if np.isfinite(report.max_utilisation) else ""))
    else:
        from ..export.ldraw import ldraw_text
        from ..layout import atomic_write_text

        atomic_write_text(path, ldraw_text(layout, utilisation_ldraw_colors(report),
                                           name=path.name, mpd=path.suffix.lower() == ".mpd"))
