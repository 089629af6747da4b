"""Building instructions: a self-contained HTML booklet of a layout
(:mod:`legocp.instructions.booklet`, ``legocp instructions LAYOUT --out booklet.html``)."""

from .booklet import MAX_STEP_BRICKS, Step, booklet_html, building_steps, write_booklet

__all__ = ["MAX_STEP_BRICKS", "Step", "booklet_html", "building_steps", "write_booklet"]
