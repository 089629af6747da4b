"""The building booklet: steps, self-contained HTML, and a real browser opening it."""

from __future__ import annotations

import re
import shutil
import subprocess

import matplotlib.image
import numpy as np
import pytest

from legocp.instructions import booklet_html, building_steps, write_booklet
from legocp.layout import Layout
from legocp.solve import solve


def _layout() -> Layout:
    v = np.ones((8, 6, 3), bool)
    return solve(v, warm="op", windows="none", bounds=False).layout


def test_steps_cover_every_brick_once_bottom_up_and_respect_the_limit():
    lay = _layout()
    steps = building_steps(lay, max_step_bricks=2)
    bricks = np.concatenate([s.bricks for s in steps])
    assert sorted(bricks.tolist()) == list(range(lay.n_bricks))
    layers = [s.layer for s in steps]
    assert layers == sorted(layers) and all(len(s.bricks) <= 2 for s in steps)
    for s in steps:
        assert (lay.bricks[s.bricks, 2] == s.layer).all()
    with pytest.raises(ValueError):
        building_steps(lay, 0)


def test_booklet_is_self_contained_html():
    lay = _layout()
    text = booklet_html(lay, np.full(lay.n_bricks, 4), size=(160, 120), max_step_bricks=3)
    n_steps = len(building_steps(lay, 3))
    assert text.startswith("<!DOCTYPE html>") and text.count('<section class="step"') == n_steps
    assert text.count("data:image/png;base64,") == n_steps + 1  # the cover too
    # nothing to fetch: no external URL, no script
    assert not re.search(r'(src|href)="(https?:|//)', text) and "<script" not in text
    assert "break-before:page" in text and "Red" in text


def _browser() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome", "chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


@pytest.mark.skipif(_browser() is None, reason="no Chromium/Chrome installed")
def test_a_headless_browser_renders_the_booklet(tmp_path):
    lay = _layout()
    path = tmp_path / "booklet.html"
    steps = write_booklet(path, lay, np.full(lay.n_bricks, 1), size=(320, 240),
                          max_step_bricks=4)
    browser = _browser()
    common = [browser, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars"]
    dom = subprocess.run(common + ["--dump-dom", path.as_uri()], capture_output=True,
                         text=True, timeout=120)
    assert dom.returncode == 0
    assert dom.stdout.count('<section class="step"') == steps
    shot = tmp_path / "shot.png"
    subprocess.run(common + ["--window-size=900,1800", f"--screenshot={shot}", path.as_uri()],
                   capture_output=True, timeout=120)
    img = matplotlib.image.imread(shot)[..., :3]
    assert img.shape[0] >= 1000
    # not blank: the cover picture's blue bricks and dark text are there
    blue = (img[..., 2] > img[..., 0] + 0.2) & (img[..., 2] > 0.3)
    assert blue.sum() > 500 and (img.mean(axis=2) < 0.3).sum() > 200


def test_step_headings_number_layers_from_0_like_every_other_output():
    import numpy as np

    from legocp.instructions.booklet import booklet_html
    from legocp.layout import Layout

    lay = Layout.from_bricks((2, 2, 2), [[0, 0, 0, 2, 2], [0, 0, 1, 2, 1], [0, 1, 1, 2, 1]])
    html = booklet_html(lay, size=(120, 90))
    assert "(layer 0 of 0-1: 1 brick)" in html and "(layer 1 of 0-1: 2 bricks)" in html
