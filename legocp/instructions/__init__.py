"""Building instructions: a self-contained HTML booklet of a layout
(``legocp instructions LAYOUT --out booklet.html``).

:mod:`~legocp.instructions.booklet` writes the file; :mod:`~legocp.instructions.plan` draws
the top-down SVG plan of each step; :mod:`~legocp.instructions.order` chooses the steps
(a build order that stands) and checks them; ``viewer.js`` is the 3D viewer inlined with
the vendored three.js (``vendor/``)."""

from .booklet import booklet_html, model_warnings, write_booklet
from .order import (MAX_STEP_BRICKS, Step, StepCheck, building_steps, check_steps,
                    standing_steps)

__all__ = ["MAX_STEP_BRICKS", "Step", "StepCheck", "booklet_html", "building_steps",
           "check_steps", "model_warnings", "standing_steps", "write_booklet"]
