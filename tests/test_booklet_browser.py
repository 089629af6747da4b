"""The booklet in a real browser: Playwright for Python driving the system's Chromium.

Playwright cannot download its own browser builds here, so the tests point it at an
installed Chromium (``/usr/bin/chromium``, Debian's package) and skip cleanly where there
is none (or Playwright is not installed). WebGL runs on SwiftShader, Chromium's software
renderer, so no GPU is needed.
"""

from __future__ import annotations

import io
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from legocp.bricks import LDRAW_PART
from legocp.instructions import write_booklet
from legocp.instructions.order import standing_steps
from legocp.layout import Layout
from legocp.solve import solve

sync_api = pytest.importorskip("playwright.sync_api")


def _chromium() -> str | None:
    for path in ("/usr/bin/chromium", shutil.which("chromium"),
                 shutil.which("chromium-browser"), shutil.which("google-chrome")):
        if path and Path(path).exists():
            return path
    return None


pytestmark = pytest.mark.skipif(_chromium() is None, reason="no Chromium installed")

ARGS = ["--no-sandbox", "--use-gl=angle", "--use-angle=swiftshader",
        "--enable-unsafe-swiftshader"]


@pytest.fixture(scope="module")
def booklet(tmp_path_factory):
    v = np.ones((8, 6, 4), bool)
    v[5:, :, 2:] = False  # a step in the shape, so layers differ
    lay = solve(v, warm="op", windows="none", bounds=False).layout
    colors = np.where(np.arange(lay.n_bricks) % 2, 4, 1)  # red and blue
    path = tmp_path_factory.mktemp("booklet") / "booklet.html"
    n = write_booklet(path, lay, colors, max_step_bricks=4, size=(160, 120))
    return path, lay, n


@pytest.fixture(scope="module")
def browser():
    with sync_api.sync_playwright() as p:
        try:
            b = p.chromium.launch(executable_path=_chromium(), args=ARGS)
        except Exception as e:  # a browser that does not start is like none
            pytest.skip(f"Chromium does not start: {e}")
        yield b
        b.close()


@pytest.fixture(scope="module")
def page(browser, booklet):
    path, _, _ = booklet
    pg = browser.new_page(viewport={"width": 1000, "height": 900})
    errors = []
    pg.on("pageerror", lambda e: errors.append(str(e)))
    pg.goto(path.as_uri(), timeout=120_000)
    pg.wait_for_function("window.lcpViewer && window.lcpViewer.ready", timeout=120_000)
    yield pg
    assert not errors
    pg.close()


def _canvas(pg) -> np.ndarray:
    from PIL import Image

    png = pg.locator("#lcp-canvas").screenshot()
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.int16)


def test_steps_slider_next_and_a_canvas_that_draws_each_step(page, booklet):
    _, lay, n = booklet
    assert page.locator("section.step").count() == n
    assert page.evaluate("lcpViewer.steps") == n and n >= 4
    whole = _canvas(page)
    # not blank: many colours, red and blue bricks among them
    assert whole.std() > 10
    red = (whole[..., 0] > whole[..., 2] + 60).sum()
    blue = (whole[..., 2] > whole[..., 0] + 60).sum()
    assert red > 200 and blue > 200
    page.locator("#lcp-slider").fill("1")
    assert page.locator("#lcp-canvas").get_attribute("data-step") == "1"
    assert "Step 1 of" in page.inner_text("#lcp-label")
    first = _canvas(page)
    page.click("#lcp-next")
    assert page.locator("#lcp-canvas").get_attribute("data-step") == "2"
    second = _canvas(page)
    assert np.abs(first - second).sum(axis=2).astype(bool).mean() > 0.01
    page.click("#lcp-prev")
    assert page.evaluate("lcpViewer.step") == 1
    # the later steps as a ghost draw more
    page.check("#lcp-above")
    ghost = _canvas(page)
    page.uncheck("#lcp-above")
    assert np.abs(ghost - first).sum(axis=2).astype(bool).mean() > 0.01
    # each step's section gets a 3D picture framed on it when it scrolls into view
    page.locator("#step-2").scroll_into_view_if_needed()
    page.wait_for_function("document.querySelector('#step-2 img.shot').src.length > 1000",
                           timeout=60_000)


def test_clicking_a_brick_names_its_part_colour_and_position(page, booklet):
    _, lay, n = booklet
    page.locator("#lcp-canvas").scroll_into_view_if_needed()
    page.evaluate(f"lcpViewer.showStep({n})")
    # a brick of the top layer: nothing covers its top face
    data = page.evaluate("lcpViewer.data")
    b = np.array(data["b"]).reshape(-1, 5)
    i = int(np.flatnonzero(b[:, 2] == b[:, 2].max())[0])
    x, y = page.evaluate(f"lcpViewer.screenOf({i})")
    page.mouse.click(x, y)
    info = page.inner_text("#lcp-info")
    w, d = sorted(b[i, 3:5].tolist())
    assert f"part {LDRAW_PART[(w, d)]}" in info
    assert f"x {b[i, 0]}-{b[i, 0] + b[i, 3] - 1}" in info and f"layer {b[i, 2]}" in info
    assert re.search(r"(Red|Blue) \(LDraw (4|1)\)", info)


def test_print_to_pdf_has_a_page_per_step_and_every_plan(page, booklet, tmp_path):
    pypdf = pytest.importorskip("pypdf")
    _, lay, n = booklet
    pdf = tmp_path / "booklet.pdf"
    page.pdf(path=str(pdf), format="A4", print_background=True)
    reader = pypdf.PdfReader(str(pdf))
    texts = [p.extract_text() for p in reader.pages]
    # a small booklet prints a 3D picture of every step too (drawn before printing)
    assert sum(len(p.images) for p in reader.pages) >= n + 1
    assert len(texts) >= n + 2  # the cover, a page per step, the parts list
    steps = standing_steps(lay, 4)
    for k, step in enumerate(steps, start=1):
        pages = [t for t in texts if re.search(rf"Step {k}\b", t)]
        assert len(pages) == 1, k
        # the plan is printed: its new bricks' size labels and the ruler's numbers
        b = lay.bricks[step.bricks]
        for w, d in zip(b[:, 3], b[:, 4]):
            assert f"{min(w, d)}x{max(w, d)}" in pages[0]
        assert re.search(r"\b0\b", pages[0]) and re.search(r"\b5\b", pages[0])
