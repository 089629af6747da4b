"""Render time of high-resolution BRICKS models (issue 3: under 30 s for ~25,000 bricks).

Usage::

    python experiments/bench_render.py [--data DIR] [--models bunny_alessia,armadillo]
        [--resolution high] [--size 1200x900] [--layers] [--out DIR]

DIR defaults to ``$LEGOCP_BRICKS_DIR`` or ``/work/shared/data/bricks``; models are read
from ``DIR/ndarrays/{model}.ply_{resolution}_fill.npy``. Each model is laid out with
:func:`legocp.solve.solve` (OP warm start, no windows), or with greedy 1x2 pairs when the
solver is missing, then the model picture (and with ``--layers`` every layer picture) is
rendered and timed. Prints one line per model and writes the pictures to ``--out``
(default: a temporary folder) so they can be looked at.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from common import parser

from legocp.jsonio import dumps
from legocp.layout import Layout, validate_layout
from legocp.render import parse_size, render_layers, render_model


def greedy_pairs(voxels: np.ndarray) -> Layout:
    """1x2 bricks along x where two filled cells start at an even x, 1x1 elsewhere."""
    v = np.asarray(voxels, dtype=bool)
    pair = np.zeros_like(v)
    pair[:-1:2] = v[:-1:2] & v[1::2]
    cells = np.argwhere(v & ~np.roll(pair, 1, axis=0) & ~pair)
    starts = np.argwhere(pair)
    rows = np.concatenate([np.column_stack([starts, np.full(len(starts), 2),
                                            np.ones(len(starts), int)]),
                           np.column_stack([cells, np.ones((len(cells), 2), int)])])
    return Layout.from_bricks(v.shape, rows)


def layout_of(voxels: np.ndarray) -> tuple[Layout, str]:
    try:
        from legocp.solve import solve
    except ImportError:
        return greedy_pairs(voxels), "greedy 1x2"
    return solve(voxels, warm="op", windows="none", seed=0).layout, "solve(op)"


def main(argv=None) -> int:
    ap = parser(__doc__, models="bunny_alessia,armadillo", resolution="high")
    ap.add_argument("--size", default="1200x900")
    ap.add_argument("--layers", action="store_true", help="also time the layer pictures")
    ap.add_argument("--out", type=Path, default=None, help="folder for the pictures")
    args = ap.parse_args(argv)
    size = parse_size(args.size)
    out = args.out or Path(tempfile.mkdtemp(prefix="bench_render_"))
    out.mkdir(parents=True, exist_ok=True)
    for model in [m for m in args.models.split(",") if m]:
        path = args.data / "ndarrays" / f"{model}.ply_{args.resolution}_fill.npy"
        if not path.is_file():
            print(f"{model}: {path} not found", file=sys.stderr)
            continue
        voxels = np.load(path, allow_pickle=False).astype(bool)
        layout, how = layout_of(voxels)
        validate_layout(voxels, layout)
        layout.owner  # noqa: B018 - built once, outside the timing, as after a solve
        t0 = time.perf_counter()
        render_model(layout, out / f"{model}_{args.resolution}.png", size=size)
        seconds = time.perf_counter() - t0
        row = {"model": model, "resolution": args.resolution, "voxels": int(voxels.sum()),
               "bricks": layout.n_bricks, "layout": how, "size": args.size,
               "render_s": round(seconds, 3)}
        if args.layers:
            t0 = time.perf_counter()
            pics = render_layers(layout, out / f"{model}_{args.resolution}_layers", size=size)
            row.update(layers=len(pics), layers_s=round(time.perf_counter() - t0, 3))
        print(dumps(row), flush=True)
    print(f"pictures in {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
