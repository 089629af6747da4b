"""Booklet size and time, and steps that stand before and after ordering (issue 19).

Usage::

    python experiments/bench_booklet.py --work DIR [--data DIR] [--models a,b]
        [--resolutions low,medium,high] [--layout NAME=FILE ...] [--physics-work N]
        [--shots DIR] [--report FILE]

For each BRICKS model and resolution, ``DIR/{model}_{res}.json`` is made with
``legocp solve DATA/ndarrays/{model}.ply_{res}_fill.npy`` when it is not there yet (so
runs can share layouts); ``--layout NAME=FILE`` adds any other layout (the textured bob,
a 25,000-brick layout). Then, per layout:

* ``legocp instructions FILE --out DIR/NAME.html`` as a child process: wall clock and CPU
  seconds (its own rusage), the file's size and its steps;
* the steps in plain row order (:func:`legocp.instructions.order.building_steps`) and in
  the standing order (:func:`~legocp.instructions.order.standing_steps`), each checked
  with :func:`~legocp.instructions.order.check_steps` (hanging bricks after every step;
  ``legocp.physics`` on partial models within ``--physics-work`` bricks in all): the steps
  whose partial model fails, and the time of the analysis;
* with ``--shots``, screenshots in headless Chromium (Playwright, the system's chromium):
  the first step's section, a middle step's, and the viewer at that middle step, as small
  PNGs.

Prints a markdown table (and writes it to ``--report``) with the load average.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import parser  # noqa: E402

from legocp.instructions.order import building_steps, check_steps, standing_steps  # noqa: E402
from legocp.layout import read_layout  # noqa: E402

LEGOCP = [sys.executable, "-m", "legocp.cli"]


def _run(cmd: list[str]) -> tuple[float, float, int]:
    """Wall and CPU seconds (user + system of the child) and the exit code of ``cmd``."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    err = proc.stderr.read().decode()
    if proc.returncode:
        raise SystemExit(f"{' '.join(cmd)} failed: {err.strip()}")
    return time.perf_counter() - t0, usage.ru_utime + usage.ru_stime, proc.returncode


def _shots(html: Path, shots: Path, name: str) -> str:
    """Screenshots of the first step, a middle step and the viewer; returns a note."""
    from PIL import Image
    from playwright.sync_api import sync_playwright

    shots.mkdir(parents=True, exist_ok=True)
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path="/usr/bin/chromium", args=[
            "--no-sandbox", "--use-gl=angle", "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader"])
        page = browser.new_page(viewport={"width": 900, "height": 1000})
        t0 = time.perf_counter()
        page.goto(html.as_uri(), timeout=600_000)
        page.wait_for_function("window.lcpViewer && window.lcpViewer.ready",
                               timeout=600_000, polling=200)
        ready = time.perf_counter() - t0
        n = page.evaluate("lcpViewer.steps")
        mid = max(1, n // 2)
        files = []
        for k in (1, mid):
            f = shots / f"{name}_step{k}.png"
            page.locator(f"#step-{k}").scroll_into_view_if_needed()
            page.wait_for_function(f"document.querySelector('#step-{k} img.shot').src.length"
                                   " > 100", timeout=600_000, polling=200)
            page.locator(f"#step-{k}").screenshot(path=str(f), timeout=600_000)
            files.append(f)
        page.evaluate(f"lcpViewer.showStep({mid})")
        f = shots / f"{name}_viewer_step{mid}.png"
        page.locator("#lcp-viewer").scroll_into_view_if_needed()
        page.locator("#lcp-viewer").screenshot(path=str(f), timeout=600_000)
        files.append(f)
        browser.close()
    for f in files:  # small PNGs: at most 640 wide, 64 colours
        img = Image.open(f).convert("RGB")
        if img.width > 640:
            img = img.resize((640, round(img.height * 640 / img.width)), Image.LANCZOS)
        img.quantize(64).save(f, optimize=True)
    return f"viewer ready {ready:.1f} s"


def main() -> None:
    ap = parser(__doc__, models="bunny_alessia,buste,armadillo,chinese_lion,bamboo_pen",
                resolutions="low,medium,high")
    ap.add_argument("--work", required=True, type=Path, help="layouts and booklets")
    ap.add_argument("--layout", action="append", default=[], metavar="NAME=FILE")
    ap.add_argument("--physics-work", type=int, default=20_000)
    ap.add_argument("--shots", type=Path, help="screenshots into this folder")
    ap.add_argument("--shots-for", default="", metavar="NAME,...",
                    help="only of these layouts (as named in the table; default: all)")
    ap.add_argument("--report", type=Path)
    args = ap.parse_args()
    args.work.mkdir(parents=True, exist_ok=True)
    jobs = []
    for model in filter(None, args.models.split(",")):
        for res in args.resolutions.split(","):
            out = args.work / f"{model}_{res}.json"
            if not out.exists():
                src = args.data / "ndarrays" / f"{model}.ply_{res}_fill.npy"
                _run(LEGOCP + ["solve", str(src), "--out", str(out)])
            jobs.append((f"{model} {res}", out))
    for spec in args.layout:
        name, _, path = spec.partition("=")
        jobs.append((name, Path(path)))
    rows = [f"load average at start: {os.getloadavg()[0]:.2f} (2 cores)", "",
            "| layout | bricks | steps | write s (wall) | CPU s | MB | failing steps: row order "
            "| standing order | physics on | analysis s (row / standing) | shots |",
            "|---|---:|---:|---:|---:|---:|---:|---:|---|---:|---|"]
    print("\n".join(rows), flush=True)
    for name, path in jobs:
        slug = "_".join(re.findall(r"[A-Za-z0-9.]+", name))
        html = args.work / f"{slug}.html"
        wall, cpu, _ = _run(LEGOCP + ["instructions", str(path), "--out", str(html)])
        text = html.read_text()
        steps = text.count('<section class="step"')
        assert text.count("data:image/png") == 1, "not a booklet of this version"
        layout, _ = read_layout(path)
        before = check_steps(layout, building_steps(layout), physics_work=args.physics_work)
        after = check_steps(layout, standing_steps(layout), physics_work=args.physics_work)
        wanted = not args.shots_for or name in args.shots_for.split(",")
        note = _shots(html, args.shots, slug) if args.shots and wanted else ""
        row = (f"| {name} | {layout.n_bricks} | {steps} | {wall:.2f} | {cpu:.2f} | "
               f"{len(text.encode()) / 1e6:.2f} | {len(before.failing)} of "
               f"{len(before.hanging)} | {len(after.failing)} of {len(after.hanging)} | "
               f"{after.physics} | {before.seconds:.1f} / {after.seconds:.1f} | {note} |")
        rows.append(row)
        print(row, flush=True)
    rows.append(f"\nload average at end: {os.getloadavg()[0]:.2f}")
    print(rows[-1])
    if args.report:
        args.report.parent.mkdir(parents=True, exist_ok=True)
        args.report.write_text("\n".join(rows) + "\n")


if __name__ == "__main__":
    main()
