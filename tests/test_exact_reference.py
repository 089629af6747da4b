"""legocp's exact engine and bounds against an independent exact model (tests/exact_reference).

On random tiny shapes (at most 30 voxels): every bound legocp reports is at most the
independent optimum (the per-layer ones at most the fewest bricks of any exact cover, the
connected ones at most the fewest of a connected layout); a layout legocp calls proven
optimal has exactly the independent optimum; legocp's "no connected layout" (a component
bound above the islands, a proof of unbuildability) agrees with the model's infeasibility,
and on these shapes, small enough for the prover's exact island model, so does the
converse. The reference itself is checked against brute-force enumeration and legocp's
brick catalogue.
"""

import numpy as np
import pytest
from exact_reference import (SIZES, ReferenceUndecided, brute_force_optimum, components,
                             fewest_components, islands, mip_optimum, placements)
from hypothesis import HealthCheck, event, given, reject, settings
from strategies import voxel_grids

from legocp.bounds import brick_lower_bound, connected_brick_bound, layer_lp_bound
from legocp.bricks import FOOTPRINTS
from legocp.bricks import SIZES as LEGOCP_SIZES
from legocp.exact.placements import enumerate_placements
from legocp.exact.whole import prove_optimal
from legocp.graphs import owner_components
from legocp.layout import Layout, validate_layout
from legocp.prove import prove
from legocp.regions import island_labels
from legocp.solve import solve


def _clip(vox: np.ndarray, most: int) -> np.ndarray:
    """``vox`` with only its first ``most`` filled voxels, lowest layers first."""
    vox = vox.copy()
    order = np.argsort(np.nonzero(vox)[2], kind="stable")
    cells = np.argwhere(vox)[order]
    for c in cells[most:]:
        vox[tuple(c)] = False
    return vox


def tiny(max_voxels: int, side: int = 5, height: int = 3):
    return voxel_grids(max_side=side, max_height=height).map(lambda v: _clip(v, max_voxels))


def _check_reference_layout(vox, ref, connected=True):
    """The reference's own layout is legal by legocp's validator, and connected by
    legocp's component count when it claims to be."""
    lay = Layout.from_bricks(vox.shape, np.array(ref.rows, dtype=np.int64).reshape(-1, 5))
    validate_layout(vox, lay)
    assert lay.n_bricks == ref.bricks
    if connected:
        assert owner_components(lay.owner, lay.n_bricks)[0] == island_labels(vox)[0]


def test_catalogue_and_placements_match_legocp():
    assert sorted(SIZES) == sorted(LEGOCP_SIZES)
    rng = np.random.default_rng(5)
    for _ in range(20):
        vox = rng.random((6, 9, 2)) < rng.uniform(0.4, 1.0)
        assert set(placements(vox)) == set(map(tuple, enumerate_placements(vox).tolist()))
    assert len({(p[3], p[4]) for p in placements(np.ones((8, 8, 1), bool))}) == len(
        FOOTPRINTS)


def test_reference_on_known_shapes():
    # an L in one layer: two bricks, never attached
    flat_l = np.zeros((2, 2, 1), dtype=bool)
    flat_l[0, :, 0] = flat_l[1, 0, 0] = True
    assert mip_optimum(flat_l).bricks is None
    # two full 4 x 4 layers: two 2 x 4 a layer, crossing
    assert mip_optimum(np.ones((4, 4, 2), dtype=bool)).bricks == 4
    # a 1 x 4 x 3 wall: a 1x4 per layer is connected
    assert mip_optimum(np.ones((1, 4, 3), dtype=bool)).bricks == 3
    # the Figure-16 configuration of legocp.prove: no connected layout
    vox = np.zeros((3, 3, 2), dtype=bool)
    vox[1, 1, :] = True
    vox[0, 1, 1] = vox[1, 0, 1] = True
    assert mip_optimum(vox).bricks is None and brute_force_optimum(vox).bricks is None
    vox[0, 1, 0] = True
    assert mip_optimum(vox).bricks == brute_force_optimum(vox).bricks == 3
    # two separate columns: one component each, so "connected" per island
    two = np.zeros((3, 1, 2), dtype=bool)
    two[0, 0, :] = two[2, 0, :] = True
    ref = mip_optimum(two)
    assert (ref.bricks, ref.islands, components(ref.rows)) == (4, 2, 2)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(tiny(12))
def test_mip_matches_brute_force(vox):
    optimum = {}
    for connected in (True, False):
        mip, brute = mip_optimum(vox, connected), brute_force_optimum(vox, connected)
        assert mip.bricks == brute.bricks
        if mip.bricks is not None:
            _check_reference_layout(vox, mip, connected)
            _check_reference_layout(vox, brute, connected)
        optimum[connected] = mip.bricks
    assert mip.islands == len(islands(vox)) == island_labels(vox)[0]
    comps, lex = fewest_components(vox)
    brute_comps, brute_lex = brute_force_optimum(vox, fewest=True)
    assert (comps, lex.bricks) == (brute_comps, brute_lex.bricks)
    assert (comps == mip.islands) == (optimum[True] is not None)
    if comps == mip.islands:
        assert lex.bricks == optimum[True]


#: The any-root model's nodes in the tests: past them its checks are skipped (a few
#: seconds at most; the model is weak, see exact_reference.fewest_components).
FEWEST_NODES = 2_000


def _check_legocp(vox):
    try:
        ref = mip_optimum(vox)
        cover = mip_optimum(vox, connected=False).bricks
    except ReferenceUndecided:
        event("the reference undecided")
        reject()
    n_islands = ref.islands
    # per-layer bounds hold for every exact cover
    assert brick_lower_bound(vox, fast=True)["bound"] <= cover
    assert brick_lower_bound(vox, time_limit=10)["bound"] <= cover
    assert layer_lp_bound(vox)["bound"] <= cover
    # the default (the certified search), as `legocp solve` runs it
    res = solve(vox, windows="exact", certify=True, physics=None, seed=0)
    validate_layout(vox, res.layout)
    b = res.metrics["bounds"]
    comps = res.metrics["components"]
    if b["kind"] in ("layers-fast", "layers", "layers-lp"):  # a per-layer bound
        assert b["bricks"] <= cover
    if b["components"] > n_islands:  # legocp: no layout with one component per island
        assert ref.bricks is None
    if ref.bricks is None:
        assert comps > n_islands
        # tiny islands are decided whole by the prover, so it finds the proof
        assert b["components"] > n_islands
        # the whole model (--prove-optimal) from that disconnected layout: lexicographic
        po = prove_optimal(vox, res.layout, time_limit=30, seed=0)
        validate_layout(vox, po.layout)
        po_comps = owner_components(po.layout.owner, po.layout.n_bricks)[0]
        # what legocp then certifies: the fewest components, and bricks among those
        try:
            fewest, lex = fewest_components(vox, max_nodes=FEWEST_NODES)
        except ReferenceUndecided:
            event("the any-root reference undecided")
        else:
            assert b["components"] <= fewest <= comps
            assert b["bricks"] <= lex.bricks
            if comps == fewest:
                assert res.layout.n_bricks >= lex.bricks
                if b["proven_optimal"]:
                    assert res.layout.n_bricks == lex.bricks
            assert po.components_bound <= fewest <= po_comps
            if po.bricks_bound is not None:  # over the layouts with the fewest components
                assert po.bricks_bound <= lex.bricks
            if po.optimal:
                assert (po_comps, po.layout.n_bricks) == (fewest, lex.bricks)
    else:
        assert b["bricks"] <= ref.bricks
        assert comps == n_islands  # the search finds a connected layout on these shapes
        assert res.layout.n_bricks >= ref.bricks
        if b["proven_optimal"]:
            assert res.layout.n_bricks == ref.bricks
        ws = res.solver_info["window_stats"]
        if ws.get("certified_bricks_bound") is not None:
            assert ws["certified_bricks_bound"] <= ref.bricks
        if ws.get("proven_optimal"):
            assert res.layout.n_bricks == ref.bricks
        # the exact engine from that layout: its bound, its proof, its layout
        po = prove_optimal(vox, res.layout, time_limit=30, seed=0)
        validate_layout(vox, po.layout)
        assert owner_components(po.layout.owner, po.layout.n_bricks)[0] == n_islands
        assert po.layout.n_bricks >= ref.bricks
        assert po.bricks_bound is not None and po.bricks_bound <= ref.bricks
        if po.optimal:
            assert po.layout.n_bricks == ref.bricks
        cb = connected_brick_bound(vox, 20, hint=res.layout.bricks, seed=0)
        assert cb["bound"] <= ref.bricks
        if cb["rows"] is not None:
            validate_layout(vox, Layout.from_bricks(vox.shape, cb["rows"]))
    # the prover: unbuildable exactly when no layout is one component
    pr = prove(vox, time_limit=20)
    if pr.unbuildable:
        assert ref.bricks is None or n_islands > 1
    elif not pr.timed_out:
        assert n_islands == 1 and ref.bricks is not None
    if n_islands == 1 and not pr.timed_out:
        assert pr.unbuildable == (ref.bricks is None)
    if pr.layout is not None:
        validate_layout(vox, pr.layout)
        assert owner_components(pr.layout.owner, pr.layout.n_bricks)[0] == 1
    event(f"voxels {int(vox.sum()) // 10 * 10}+, islands {n_islands}, "
          f"{'unbuildable' if ref.bricks is None else 'buildable'}, legocp proven "
          f"{bool(b['proven_optimal'])}")
    return ref


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(tiny(30))
def test_legocp_against_reference(vox):
    _check_legocp(vox)


@pytest.mark.slow
@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(tiny(30, side=6, height=4))
def test_legocp_against_reference_more(vox):
    _check_legocp(vox)
