"""What every window solver returns (:data:`legocp.solve.WINDOW_SOLVERS`): plain data,
in a room of its own so that the searches (:mod:`legocp.lns`, :mod:`legocp.reassembly`)
and :mod:`legocp.solve`, which wires them, need not import each other."""

from __future__ import annotations

from dataclasses import dataclass, field

from .layout import Layout

__all__ = ["WindowOutcome"]


@dataclass
class WindowOutcome:
    """What a window solver returns: the best layout and its search statistics."""

    layout: Layout
    stats: dict = field(default_factory=dict)
    interrupted: bool = False
