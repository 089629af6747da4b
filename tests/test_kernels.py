"""The compiled kernels of ``legocp/_kernels.c``: pinned results, slicing, colours, input
checks, and Ctrl-C / SIGTERM during the warm start of a big grid.

The pinned digests are the layouts of the numba kernels that the C module replaced; the C
port was checked bit-identical against them on random shapes and on the BRICKS models
before numba left, and these digests keep it so.
"""

import hashlib
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from legocp import _kernels
from legocp.bounds import _dual_ascent, _layer_placements
from legocp.graphs import owner_components, touching_other_component
from legocp.layout import Layout, owner_grid, validate_layout
from legocp.retile import greedy_windows
from legocp.voxels import surface_voxels
from legocp.warm import merge, op_warm_start, random_warm_start
from legocp.warm.merge import MODE_OP, MODE_RANDOM, merge_bricks, preferred_directions
from legocp.warm.op import unit_layout

try:
    import strategies as S
except ImportError:  # tests/ imported as a package
    from tests import strategies as S


def digest(rows: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(rows, np.int32).tobytes()).hexdigest()[:16]


PINNED_VOX = np.random.default_rng(7).random((14, 11, 7)) < 0.75


@pytest.mark.parametrize("fn,seed,expected", [
    (op_warm_start, 0, "aa32d157a063aa1b"), (op_warm_start, 1, "b9554aaa5a545ccc"),
    (op_warm_start, 2, "44fc9a8357e74fd6"), (random_warm_start, 0, "89af07551dfc0fa0"),
    (random_warm_start, 1, "657fb87b33f65ee2"), (random_warm_start, 2, "fa694c43529e0234"),
])
def test_warm_starts_match_the_numba_kernels(fn, seed, expected):
    assert digest(fn(PINNED_VOX, seed=seed).bricks) == expected


def test_greedy_windows_match_the_numba_kernel():
    warm = op_warm_start(PINNED_VOX, seed=0)
    rows, stats = greedy_windows(PINNED_VOX, warm.bricks, n_windows=1500, seed=4)
    assert digest(rows) == "357bf33ec557b73d"
    assert stats == {"windows": 1500, "accepted": 48, "components": 4}


# ---------------------------------------------------------------------------------------
# slicing never changes the result


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(vox=S.voxel_grids(max_side=7, max_height=4), seed=st.integers(0, 2**31 - 1),
       mode=st.sampled_from([MODE_OP, MODE_RANDOM]), schedule=st.sampled_from(["full",
                                                                               "listing"]))
def test_merge_in_one_unit_slices_equals_one_call(vox, seed, mode, schedule):
    rows, owner = unit_layout(vox)
    border = surface_voxels(vox)[vox]
    pref = preferred_directions(vox)
    whole = merge_bricks(owner, rows, border, pref, schedule, mode, seed)
    saved = merge.SLICE_UNITS
    try:
        merge.SLICE_UNITS = 1  # every call does one unit of work
        sliced = merge_bricks(owner, rows, border, pref, schedule, mode, seed)
    finally:
        merge.SLICE_UNITS = saved
    assert np.array_equal(whole, sliced)
    validate_layout(vox, Layout.from_bricks(vox.shape, whole))


def test_progress_messages_name_the_stage(monkeypatch):
    monkeypatch.setattr(merge, "SLICE_UNITS", 50)
    monkeypatch.setattr(merge, "PROGRESS_SECONDS", 0.0)
    seen = []
    op_warm_start(np.ones((6, 6, 3), bool), seed=0, progress=seen.append)
    # the preparation steps first (each a second or more on 10^7 voxels), then the loop
    assert seen[:3] == ["warm start op: preparing (border voxels)",
                        "warm start op: preparing (1x1 bricks)",
                        "warm start op: preparing (directions)"]
    assert len(seen) > 3 and all(m.startswith("warm start op: stage ") for m in seen[3:])
    assert seen[-1].endswith("% merged") and "/11" in seen[-1]


# ---------------------------------------------------------------------------------------
# colour labels


def two_colour_box():
    vox = np.ones((9, 7, 4), dtype=bool)
    labels = np.full(vox.shape, -1, dtype=np.int32)
    labels[:4] = 0
    labels[5:] = 1  # x = 4 is "any colour"
    return vox, labels


def colours_per_brick(rows: np.ndarray, shape, labels: np.ndarray) -> np.ndarray:
    own = owner_grid(shape, rows)
    filled = own >= 0
    pairs = np.unique(np.column_stack([own[filled], labels[filled]]), axis=0)
    pairs = pairs[pairs[:, 1] >= 0]
    return np.bincount(pairs[:, 0], minlength=len(rows))


@pytest.mark.parametrize("fn", [op_warm_start, random_warm_start])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_warm_start_never_spans_two_colours(fn, seed):
    vox, labels = two_colour_box()
    lay = fn(vox, seed=seed, labels=labels)
    validate_layout(vox, lay)
    assert colours_per_brick(lay.bricks, vox.shape, labels).max() <= 1
    # without labels the same box has bricks across the colour boundary
    free = fn(vox, seed=seed)
    assert colours_per_brick(free.bricks, vox.shape, labels).max() > 1


@pytest.mark.parametrize("seed", [0, 3])
def test_greedy_windows_never_span_two_colours(seed):
    vox, labels = two_colour_box()
    warm = op_warm_start(vox, seed=seed, labels=labels)
    rows, _ = greedy_windows(vox, warm.bricks, n_windows=3000, seed=seed, labels=labels)
    validate_layout(vox, Layout.from_bricks(vox.shape, rows))
    assert colours_per_brick(rows, vox.shape, labels).max() <= 1


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(vox=S.voxel_grids(max_side=7, max_height=4), seed=st.integers(0, 1000))
def test_labels_all_any_colour_change_nothing(vox, seed):
    anyc = np.full(vox.shape, -1, dtype=np.int32)
    for fn in (op_warm_start, random_warm_start):
        a = fn(vox, seed=seed)
        b = fn(vox, seed=seed, labels=anyc)
        assert np.array_equal(a.bricks, b.bricks)
    a, sa = greedy_windows(vox, op_warm_start(vox, seed=seed).bricks, n_windows=200, seed=seed)
    b, sb = greedy_windows(vox, op_warm_start(vox, seed=seed).bricks, n_windows=200, seed=seed,
                           labels=anyc)
    assert np.array_equal(a, b) and sa == sb


def test_labels_of_the_wrong_shape_are_refused():
    vox = np.ones((3, 3, 2), bool)
    with pytest.raises(ValueError, match="labels have shape"):
        op_warm_start(vox, labels=np.zeros((3, 3), np.int32))
    with pytest.raises(ValueError, match="labels have shape"):
        greedy_windows(vox, op_warm_start(vox).bricks, labels=np.zeros((2, 3, 2)))


# ---------------------------------------------------------------------------------------
# input checks of the C functions (a wrong dtype must not read out of bounds)


def test_kernels_refuse_buffers_of_the_wrong_size():
    own = np.zeros((2, 2, 2), dtype=np.int64)  # int64, not int32
    with pytest.raises(ValueError, match="own has"):
        _kernels.owner_components(own, own.shape, 1, np.ones(1, bool), np.empty(1, np.int64))
    own = np.zeros((2, 2, 2), dtype=np.int32)
    with pytest.raises(ValueError, match="labels has"):
        _kernels.touching_other(own, own.shape, np.zeros(1, np.int32), np.zeros(1, bool))
    with pytest.raises(ValueError, match="contiguous"):
        _kernels.owner_components(np.zeros((2, 2, 4), np.int32)[:, :, ::2], (2, 2, 2), 1,
                                  np.ones(1, bool), np.empty(1, np.int64))


def test_owner_components_refuses_owner_ids_beyond_n():
    own = np.zeros((2, 1, 2), dtype=np.int32)
    own[1, 0, 1] = 5
    with pytest.raises(ValueError, match="beyond"):
        owner_components(own, 2)


@settings(max_examples=30, deadline=None)
@given(rows=S.layout_rows(max_side=6, max_height=4))
def test_owner_components_agree_with_scipy(rows):
    from legocp.graphs import components

    shape, bricks = rows
    lay = Layout.from_bricks(shape, bricks)
    count, labels = owner_components(lay.owner, lay.n_bricks)
    ref_count, ref_labels = components(lay)
    assert count == ref_count
    # the same partition: labels map one to one
    assert len(set(zip(labels.tolist(), ref_labels.tolist()))) == ref_count
    touch = touching_other_component(lay.owner, labels)
    assert touch.dtype == np.bool_ and len(touch) == lay.n_bricks


@settings(max_examples=30, deadline=None)
@given(vox=S.voxel_grids(max_side=8, max_height=4))
def test_dual_ascent_is_dual_feasible(vox):
    for z in range(vox.shape[2]):
        layer = vox[:, :, z]
        if not layer.any():
            continue
        cell_ptr, cell_pl, pl_ptr, pl_cell = _layer_placements(layer)
        order = np.arange(len(cell_ptr) - 1)
        y = _dual_ascent(cell_ptr, cell_pl, pl_ptr, pl_cell, order, 10)
        assert (y >= 0).all()
        per_placement = np.add.reduceat(y[pl_cell], pl_ptr[:-1])
        assert per_placement.max() <= 1 + 1e-9


# ---------------------------------------------------------------------------------------
# Ctrl-C and SIGTERM during the warm start of a big grid, in a child process

CHILD = textwrap.dedent("""
    import signal, sys
    import numpy as np
    from legocp.warm import merge, op_warm_start

    class Terminated(Exception):
        pass

    def on_term(signum, frame):  # what the CLI does with SIGTERM: an exception
        raise Terminated()

    signal.signal(signal.SIGTERM, on_term)
    # Python ignores SIGINT when it started with SIGINT ignored (a background job): the
    # test is about the kernels, so make Ctrl-C raise KeyboardInterrupt in any case.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    merge.PROGRESS_SECONDS = 0.2
    n = int(sys.argv[1])

    def progress(msg):
        print(msg, flush=True)

    try:
        op_warm_start(np.ones((n, n, n), dtype=bool), seed=0, progress=progress)
    except (KeyboardInterrupt, Terminated) as exc:
        print("stopped", type(exc).__name__, flush=True)
        sys.exit(3)
    print("finished", flush=True)
""")


def stop_during_warm_start(side: int, sig: int, after: float | None) -> tuple[float, str]:
    """Signal the child ``after`` seconds from its start (None: at its first progress line,
    i.e. inside the compiled merge loop); return (seconds until it is gone, its output)."""
    proc = subprocess.Popen([sys.executable, "-c", CHILD, str(side)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        if after is None:
            line = proc.stdout.readline()
            while line.startswith("warm start op: preparing"):  # the setup before the loop
                line = proc.stdout.readline()
            assert line.startswith("warm start op: stage"), line + proc.stderr.read()
        else:
            time.sleep(after)
        assert proc.poll() is None, "the child ended before the signal"
        t0 = time.perf_counter()
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=30)
        return time.perf_counter() - t0, out + err
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_inside_the_merge_loop_stops_it_at_once(sig):
    gone, out = stop_during_warm_start(120, sig, after=None)
    assert "stopped" in out, out
    assert gone < 2.0, f"{gone:.2f} s after the signal"


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
@pytest.mark.parametrize("after", [1.5, None])
def test_signal_stops_a_300_cube_warm_start_within_2_s(sig, after):
    gone, out = stop_during_warm_start(300, sig, after=after)
    assert "finished" not in out, out
    assert gone < 2.0, f"{gone:.2f} s after the signal"


def _retile_batch_by_batch(voxels, rows, n_windows, batch, side, height, seed, labels=None):
    """What greedy_windows did before retile_many: retile called batch by batch from
    Python, the live bricks compacted after each batch."""
    from legocp.retile import _footprint_orders

    rows = np.asarray(rows, dtype=np.int32)
    n = len(rows)
    cap = n + batch * 64 + 1024
    arrs = [np.zeros(cap, np.int32) for _ in range(5)]
    alive = np.zeros(cap, np.bool_)
    for a, col in zip(arrs, rows.T):
        a[:n] = col
    alive[:n] = True
    own = np.ascontiguousarray(owner_grid(voxels.shape, rows), dtype=np.int32)
    pref = np.ascontiguousarray(preferred_directions(voxels), dtype=np.int8)
    stats = np.zeros(3, np.int64)
    done = 0
    while done < n_windows:
        k = min(batch, n_windows - done)
        n = _kernels.retile(own, own.shape, *arrs, alive, n, pref, _footprint_orders(),
                            labels, k, side, height, (seed * 1000003 + done) & 0x7FFFFFFF,
                            stats)
        keep = np.flatnonzero(alive[:n])
        m = len(keep)
        for a in arrs:
            a[:m] = a[keep]
        alive[:] = False
        alive[:m] = True
        remap = np.full(n + 1, -1, np.int32)
        remap[keep] = np.arange(m, dtype=np.int32)
        own = np.ascontiguousarray(remap[own])
        n = m
        done += k
    return np.column_stack([a[:n] for a in arrs]), stats


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(vox=S.voxel_grids(max_side=9, max_height=4), seed=st.integers(0, 1 << 30),
       batch=st.integers(1, 40), colours=st.booleans())
def test_retile_many_is_retile_batch_by_batch(vox, seed, batch, colours):
    # one call of the compiled batches (its stamps carried from batch to batch, the
    # compaction in C) against the Python loop it replaced: the same bricks, same stats
    rows = unit_layout(vox)[0]
    labels = None
    if colours:
        labels = np.where(vox, np.arange(vox.size).reshape(vox.shape) % 3 != 0, 0)
        labels = np.ascontiguousarray(labels.astype(np.uint64) + 1)  # masks 1 or 2
    want, want_stats = _retile_batch_by_batch(vox, rows, 120, batch, 4, 2, seed, labels)
    from legocp.retile import _footprint_orders

    n = len(rows)
    cap = n + batch * 64 + 1024
    arrs = [np.zeros(cap, np.int32) for _ in range(5)]
    alive = np.zeros(cap, np.bool_)
    for a, col in zip(arrs, np.asarray(rows, np.int32).T):
        a[:n] = col
    alive[:n] = True
    own = np.ascontiguousarray(owner_grid(vox.shape, rows), dtype=np.int32)
    pref = np.ascontiguousarray(preferred_directions(vox), dtype=np.int8)
    stats = np.zeros(3, np.int64)
    n = _kernels.retile_many(own, own.shape, *arrs, alive, n, pref, _footprint_orders(),
                             labels, 120, batch, 4, 2, seed, 1e9, stats)
    got = np.column_stack([a[:n] for a in arrs])
    assert np.array_equal(got, want) and stats.tolist() == want_stats.tolist()
    validate_layout(vox, Layout.from_bricks(vox.shape, got))


@settings(max_examples=60, deadline=None)
@given(shape=st.tuples(st.integers(1, 7), st.integers(1, 7), st.integers(1, 4)),
       rows=st.lists(st.tuples(st.integers(-1, 7), st.integers(-1, 7), st.integers(-1, 4),
                               st.integers(0, 3), st.integers(0, 3)), max_size=25))
def test_owner_grid_paints_like_the_cells_it_expands(shape, rows):
    # the compiled paint (legocp._kernels.paint_owner) against every cell of every brick
    # written in order (later rows win), and the same error where a brick is not legal
    from legocp.layout import LayoutError, _check_bounds, expand_cells

    def by_cells():
        owner = np.full(shape, -1, dtype=np.int32)
        if rows:
            row, x, y, z = expand_cells(np.array(rows))
            _check_bounds(shape, x, y, z)
            owner[x, y, z] = row
        return owner

    try:
        want = by_cells()
    except LayoutError as exc:
        with pytest.raises(LayoutError) as got:
            owner_grid(shape, rows)
        assert str(got.value) == str(exc)
    else:
        assert np.array_equal(owner_grid(shape, rows), want)


def _random_masks(rng: np.random.Generator, shape, kind: str) -> np.ndarray:
    """Allowed-colour masks of a few kinds: one of k colours per voxel in blocks (the
    label grids of tolerance 0), any colour on some voxels (hidden ones), several colours
    per voxel (a tolerance), or every voxel one colour (the masks share it)."""
    from legocp.colour.masks import ALL

    k = int(rng.integers(1, 6))
    x, y, z = np.indices(shape)
    if kind == "blocks":
        side = int(rng.integers(1, 4))
        lab = (x // side + y // side + z) % k
    else:
        lab = rng.integers(0, k, shape)
    masks = np.left_shift(np.uint64(1), lab.astype(np.uint64))
    if kind == "tolerance":
        extra = np.left_shift(np.uint64(1), rng.integers(0, 8, shape).astype(np.uint64))
        masks = np.where(rng.random(shape) < 0.5, masks | extra, masks)
    if kind in ("hidden", "tolerance"):
        masks = np.where(rng.random(shape) < 0.3, ALL, masks)
    if kind == "one":
        masks = np.where(rng.random(shape) < 0.5, ALL, np.uint64(4))
    return np.ascontiguousarray(masks.astype(np.uint64))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(vox=S.voxel_grids(max_side=12, max_height=4), seed=st.integers(0, 1 << 30),
       kind=st.sampled_from(["blocks", "random", "hidden", "tolerance", "one"]),
       side=st.sampled_from([2, 4, 6]), warm=st.booleans())
def test_coloured_retile_on_bit_rows_is_the_cell_scan(vox, seed, kind, side, warm):
    # the coloured re-tiling on per-colour bit rows against the cell-by-cell scan it
    # replaced (retile's scan=True): the same bricks at the same ids, the same stats
    from legocp.colour.masks import brick_masks
    from legocp.retile import _footprint_orders

    masks = _random_masks(np.random.default_rng(seed), vox.shape, kind)
    rows = op_warm_start(vox, seed=seed, labels=masks).bricks if warm else unit_layout(vox)[0]
    results = []
    for scan in (False, True):
        n = len(rows)
        cap = n + 300 * 64 + 1024
        arrs = [np.zeros(cap, np.int32) for _ in range(5)]
        alive = np.zeros(cap, np.bool_)
        for a, col in zip(arrs, np.asarray(rows, np.int32).T):
            a[:n] = col
        alive[:n] = True
        own = np.ascontiguousarray(owner_grid(vox.shape, rows), dtype=np.int32)
        pref = np.ascontiguousarray(preferred_directions(vox), dtype=np.int8)
        stats = np.zeros(3, np.int64)
        n = _kernels.retile(own, own.shape, *arrs, alive, n, pref, _footprint_orders(),
                            masks, 300, side, 2, seed & 0x7FFFFFFF, stats, scan)
        results.append(([a[:n].copy() for a in arrs], alive[:n].copy(), own, stats))
    (got, got_alive, got_own, got_stats), (want, want_alive, want_own, want_stats) = results
    assert all(np.array_equal(g, w) for g, w in zip(got, want))
    assert np.array_equal(got_alive, want_alive) and np.array_equal(got_own, want_own)
    assert got_stats.tolist() == want_stats.tolist()
    live = np.column_stack([a[got_alive] for a in got])
    lay = Layout.from_bricks(vox.shape, live)
    validate_layout(vox, lay)
    assert (brick_masks(lay, masks) != 0).all()
