"""Tests of legocp.prove and legocp.certificate: Figure-16 configurations, soundness against
an exhaustive search of whole shapes, certificates and the command line."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from legocp.bricks import FOOTPRINTS
from legocp.certificate import (certificate_document, exhaustive_region_check,
                                read_certificate, shape_hash, verify_certificate)
from legocp.graphs import components
from legocp.layout import validate_layout
from legocp.prove import (island_labels, isolated_run_proofs, isolated_voxel_proofs,
                          parse_region, prove, prove_region, region_voxels, run_labels)


# ---------------------------------------------------------------------------------------
# The reference: every exact cover of a whole shape, layer by layer


def layer_tilings(cells: list[tuple[int, int]]) -> list[list[frozenset]]:
    """Every exact tiling of a set of (x, y) cells by legal bricks (lists of cell sets)."""
    cellset = set(cells)
    order = sorted(cells)
    out: list[list[frozenset]] = []

    def rec(covered: frozenset, bricks: list):
        free = [c for c in order if c not in covered]
        if not free:
            out.append(list(bricks))
            return
        x, y = free[0]  # the smallest free cell is the origin of its brick
        for sx, sy in FOOTPRINTS:
            rect = frozenset((x + i, y + j) for i in range(sx) for j in range(sy))
            if rect <= cellset and not rect & covered:
                bricks.append(rect)
                rec(covered | rect, bricks)
                bricks.pop()

    rec(frozenset(), [])
    return out


def all_partitions(voxels: np.ndarray) -> tuple[set, dict, list]:
    """The run partitions that exact covers of ``voxels`` can produce (deduplicated), the
    run of each voxel, and the per-layer minimum brick counts."""
    _, runs = run_labels(voxels)
    run_of = {tuple(v): int(runs[tuple(v)]) for v in np.argwhere(voxels)}
    n_runs = len(set(run_of.values()))
    states = {tuple(range(n_runs))}
    mins = []
    for z in range(voxels.shape[2]):
        cells = [(int(x), int(y)) for x, y in np.argwhere(voxels[:, :, z])]
        if not cells:
            continue
        tilings = layer_tilings(cells)
        mins.append(min(len(t) for t in tilings))
        joins = {tuple(tuple(sorted({run_of[(x, y, z)] for x, y in b})) for b in t
                       if len(b) > 1) for t in tilings}
        new = set()
        for s in states:
            for j in joins:
                lab = list(s)
                for group in j:
                    target = lab[group[0]]
                    for g in group[1:]:
                        old = lab[g]
                        if old != target:
                            lab = [target if v == old else v for v in lab]
                new.add(_canon(lab))
        states = new
    return states, run_of, mins


def _canon(lab: list[int]) -> tuple:
    seen: dict[int, int] = {}
    return tuple(seen.setdefault(v, len(seen)) for v in lab)


def has_connected_layout(voxels: np.ndarray) -> bool:
    states, _, _ = all_partitions(voxels)
    return any(len(set(s)) == 1 for s in states)


def core_can_reach_outside(voxels: np.ndarray, box, core) -> bool:
    """Some layout puts every core voxel in one component with a voxel outside ``box`` (or,
    when the island lies in the box, all core voxels in one component)."""
    states, run_of, _ = all_partitions(voxels)
    n_isl, labels = island_labels(voxels)
    isl = labels[tuple(core[0])]
    x0, x1, y0, y1, z0, z1 = box
    outside = [r for v, r in run_of.items() if labels[v] == isl and not (
        x0 <= v[0] < x1 and y0 <= v[1] < y1 and z0 <= v[2] < z1)]
    core_runs = {run_of[tuple(int(c) for c in v)] for v in core}
    for s in states:
        classes = {s[r] for r in core_runs}
        if len(classes) != 1:
            continue
        if not outside or any(s[r] in classes for r in outside):
            return True
    return False


# ---------------------------------------------------------------------------------------
# Figure-16 configurations


def figure16(extra=(), body: bool = True, column=(0, 3)) -> np.ndarray:
    """C at (2, 2, 1) on a column, A at (1, 2, 1) and B at (2, 1, 1) beside it on
    perpendicular sides, nothing above or below A and B, and a solid main body beside the
    column (not touching A or B), so the shape has voxels outside small regions."""
    vox = np.zeros((5, 6, 3), dtype=bool)
    vox[2, 2, column[0]:column[1]] = True    # C's column
    if body:
        vox[2:4, 3:5, column[0]:column[1]] = True
    vox[1, 2, 1] = vox[2, 1, 1] = True       # A and B
    for v in extra:
        vox[v] = True
    return vox


FIG16 = {
    "base": figure16(),
    "mirrored": np.flip(figure16(), axis=0).copy(),
    "rotated": np.rot90(figure16(), axes=(0, 1)).copy(),
    "support-below": figure16(column=(0, 2)),
    "support-above": figure16(column=(1, 3)),
    "bare": figure16(body=False),
}


@pytest.mark.parametrize("name", list(FIG16))
def test_figure16_is_proven_unbuildable_fast_and_verifies(name):
    vox = FIG16[name]
    assert not has_connected_layout(vox)  # the reference agrees
    res = prove(vox, time_limit=20)  # its time is a benchmark's figure, not a test's
    assert res.unbuildable and res.component_bound == 2
    assert {p.kind for p in res.proofs} == {"cp-sat-region"}
    doc = certificate_document(vox, res)
    rep = verify_certificate(json.loads(json.dumps(doc)), vox)
    assert rep["valid"], rep
    for r in rep["proofs"]:
        assert r["cp_sat"] == "infeasible"
        assert r["exhaustive"] == "no-connecting-cover"


@pytest.mark.parametrize("closing", [
    [(1, 2, 0)],            # support below A: A stacks on it, and it joins C's column
    [(1, 2, 2)],            # support above A
    [(1, 1, 1)],            # the corner: A + corner + B + C is a 2x2
    [(2, 1, 0), (1, 2, 0)],  # support below both
])
def test_figure16_closed_by_one_voxel_is_never_unbuildable(closing):
    vox = figure16(closing)
    assert has_connected_layout(vox)
    res = prove(vox, time_limit=20)
    assert not res.unbuildable
    assert res.proofs == []


def test_cheap_isolated_voxel():
    # A flat 1 x 12 arm on a column: the far end is out of reach of any brick that touches
    # the column, so it is stranded in every layout.
    vox = np.zeros((12, 1, 2), dtype=bool)
    vox[:, 0, 1] = True
    vox[0, 0, 0] = True
    proofs = isolated_voxel_proofs(vox)
    assert [tuple(p.core[0]) for p in proofs] == [(x, 0, 1) for x in range(8, 12)]
    assert all(p.claim == "detached" for p in proofs)
    res = prove(vox, time_limit=10)
    assert res.unbuildable and res.component_bound == 2
    assert {p.kind for p in res.proofs} >= {"isolated-voxel"}
    rep = verify_certificate(certificate_document(vox, res), vox)
    assert rep["valid"], rep


def test_cheap_isolated_run():
    # Two columns joined by a flat bridge 16 long: each end of the bridge can join its
    # column, the middle cannot, so the two columns are separate groups of runs.
    vox = np.zeros((18, 1, 2), dtype=bool)
    vox[:, 0, 1] = True
    vox[0, 0, 0] = vox[17, 0, 0] = True
    runs = isolated_run_proofs(vox)
    assert len(runs) == 1 and runs[0].kind == "isolated-run"
    res = prove(vox, time_limit=10)
    kinds = [p.kind for p in res.proofs]
    assert "isolated-run" in kinds and "isolated-voxel" in kinds
    # the columns' groups and the stranded middle voxels are disjoint containers
    assert res.component_bound >= 3
    rep = verify_certificate(certificate_document(vox, res), vox)
    assert rep["valid"], rep
    assert rep["component_lower_bound"] == res.component_bound


def test_islands_are_unbuildable():
    vox = np.zeros((3, 1, 1), dtype=bool)
    vox[0] = vox[2] = True
    res = prove(vox, time_limit=5)
    assert res.islands == 2 and res.component_bound == 2
    assert [p.kind for p in res.proofs] == ["islands"]
    assert verify_certificate(certificate_document(vox, res), vox)["valid"]


def test_single_brick_island_is_buildable():
    vox = np.zeros((2, 4, 1), dtype=bool)
    vox[:, :, 0] = True
    res = prove(vox, time_limit=5)
    assert not res.unbuildable and res.proofs == []


def test_wrong_shape_fails_verification():
    vox = FIG16["base"]
    doc = certificate_document(vox, prove(vox, time_limit=10))
    other = vox.copy()
    other[1, 2, 0] = True  # the closing voxel
    rep = verify_certificate(doc, other)
    assert not rep["valid"] and not rep["hash_ok"]
    assert shape_hash(vox) != shape_hash(other)


def test_tampered_claim_fails_verification():
    vox = figure16([(1, 2, 0)])  # buildable
    isl = island_labels(vox)[1]
    box = (0, 5, 0, 5, 1, 2)
    core = region_voxels(isl, 1, box)
    doc = certificate_document(vox, prove(FIG16["base"], time_limit=10))
    doc["shape"]["sha256"] = shape_hash(vox)
    doc["proofs"] = [{"kind": "cp-sat-region", "claim": "detached", "region": list(box),
                      "core": core.tolist(), "statement": "forged"}]
    rep = verify_certificate(doc, vox)
    assert not rep["valid"]
    assert rep["proofs"][0]["cp_sat"] == "feasible"
    assert rep["proofs"][0]["exhaustive"] == "connecting-cover"


def test_region_model_exact_on_whole_island_gives_a_connected_layout():
    vox = np.ones((3, 3, 2), dtype=bool)
    vox[1, 1, 1] = False
    res = prove(vox, regions=[(0, 3, 0, 3, 0, 2)], time_limit=10)
    assert not res.unbuildable
    assert res.layout is not None
    validate_layout(vox, res.layout)
    assert components(res.layout)[0] == 1


def test_parse_region():
    assert parse_region("1:3,0:2,4:5") == (1, 3, 0, 2, 4, 5)
    assert parse_region(":,:,2:", (4, 5, 6)) == (0, 4, 0, 5, 2, 6)
    for bad in ("1:3,0:2", "a:b,0:1,0:1", "3:1,0:1,0:1"):
        with pytest.raises(ValueError):
            parse_region(bad, (4, 4, 4))


# ---------------------------------------------------------------------------------------
# Soundness on random small shapes


@st.composite
def connected_shapes(draw, max_voxels: int = 14, box=(4, 4, 3)):
    """A 6-connected shape grown voxel by voxel from a random start."""
    n = draw(st.integers(2, max_voxels))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    vox = np.zeros(box, dtype=bool)
    start = tuple(int(rng.integers(s)) for s in box)
    vox[start] = True
    cells = [start]
    # flat growth is likelier, so voxels without support (the hard cases) appear often
    steps = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)]
    weights = np.array([3, 3, 3, 3, 1, 1], dtype=float)
    for _ in range(20 * n):
        if len(cells) >= n:
            break
        c = cells[int(rng.integers(len(cells)))]
        d = steps[int(rng.choice(6, p=weights / weights.sum()))]
        nb = tuple(c[i] + d[i] for i in range(3))
        if all(0 <= nb[i] < box[i] for i in range(3)) and not vox[nb]:
            vox[nb] = True
            cells.append(nb)
    return vox


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(connected_shapes(max_voxels=16), st.booleans())
def test_prove_agrees_with_exhaustive_search(vox, whole):
    """``whole``: small islands are decided whole (exact); else only through the OP
    layout's secondary components, boxes that start small and grow."""
    truth = has_connected_layout(vox)
    res = prove(vox, time_limit=20, margin=1, grow=1,
                exact_island_voxels=200 if whole else 0)
    if res.unbuildable:
        assert not truth, "prove claims unbuildable, exhaustive search found a layout"
    if truth:
        assert not res.unbuildable
    else:
        assert res.unbuildable  # small shapes: the boxes grow to the exact model
    if res.layout is not None:
        validate_layout(vox, res.layout)
        assert components(res.layout)[0] == 1
    if res.proofs:
        assert verify_certificate(certificate_document(vox, res), vox)["valid"]


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(connected_shapes(max_voxels=14), st.data())
def test_region_model_is_a_relaxation(vox, data):
    """On random boxes and cores: when CP-SAT says no solution reaches outside, no exact
    cover of the whole shape does; the exhaustive region check agrees with CP-SAT."""
    cells = np.argwhere(vox)
    v = cells[data.draw(st.integers(0, len(cells) - 1))]
    box = []
    for axis in range(3):
        box.append(data.draw(st.integers(0, int(v[axis]))))
        box.append(data.draw(st.integers(int(v[axis]) + 1, vox.shape[axis])))
    box = tuple(box)
    _, labels = island_labels(vox)
    inside = region_voxels(labels, 1, box)
    k = data.draw(st.integers(1, len(inside)))
    pick = data.draw(st.permutations(range(len(inside))))[:k]
    core = inside[sorted(pick)]
    ans, model = prove_region(vox, box, core, labels=labels, time_limit=10)
    ex = exhaustive_region_check(vox, box, core)
    assert ex["result"] != "limit"
    assert (ans.status == "infeasible") == (ex["result"] == "no-connecting-cover")
    if ans.status == "infeasible":
        assert not core_can_reach_outside(vox, box, core)


# ---------------------------------------------------------------------------------------
# Command line


def test_cli_prove_and_verify(tmp_path):
    from legocp.cli import EXIT_OK, EXIT_UNBUILDABLE, main

    src = tmp_path / "fig16.npy"
    np.save(src, FIG16["base"])
    cert = tmp_path / "cert.json"
    assert main(["prove", str(src), "--out", str(cert), "--time-limit", "20"]) == \
        EXIT_UNBUILDABLE
    doc = read_certificate(cert)
    assert doc["conclusion"] == "unbuildable" and doc["shape"]["path"] == "fig16.npy"
    assert main(["verify", str(cert)]) == EXIT_OK
    other = tmp_path / "closed.npy"
    np.save(other, figure16([(1, 2, 0)]))
    assert main(["verify", str(cert), "--voxels", str(other)]) == 1
    lay = tmp_path / "lay.json"
    assert main(["prove", str(other), "--out", str(tmp_path / "c2.json"),
                 "--layout-out", str(lay)]) == EXIT_OK
    from legocp.layout import read_layout

    layout, _ = read_layout(lay)
    validate_layout(figure16([(1, 2, 0)]), layout)
    assert not (tmp_path / "c2.json").exists()


def test_cli_prove_bad_input(tmp_path, capsys):
    from legocp.cli import EXIT_BAD_INPUT, main

    src = tmp_path / "v.npy"
    np.save(src, FIG16["base"])
    assert main(["prove", str(src), "--out", str(tmp_path / "c.json"),
                 "--region", "1:2,3"]) == EXIT_BAD_INPUT
    assert main(["verify", str(tmp_path / "missing.json")]) == EXIT_BAD_INPUT
    assert "error" in capsys.readouterr().err


def test_bricks_dragonstand_low_region_proofs(bricks_dir):
    """On a BRICKS model, every proof found verifies (no exhaustive check: regions big)."""
    from legocp.warm import op_warm_start

    name = bricks_dir / "ndarrays" / "dragonstand_recon100K.ply_low_fill.npy"
    if not name.exists():
        pytest.skip("dragonstand not in this BRICKS copy")
    vox = np.load(name)
    lay = op_warm_start(vox, seed=1)
    res = prove(vox, layout=lay, time_limit=60)
    assert res.component_bound <= components(lay)[0]
    doc = certificate_document(vox, res)
    rep = verify_certificate(doc, vox, exhaustive=False)
    assert rep["valid"] or not res.proofs


@pytest.mark.slow
def test_bricks_dragonstand_high_figure16_is_proven(bricks_dir, tmp_path):
    """The paper's Figure 16 (dragonstand, 70 litres): the OP layout's small detached
    component next to a column is proven unavoidable, and the certificate verifies, the
    exhaustive check included."""
    name = bricks_dir / "ndarrays" / "dragonstand_recon100K.ply_high_fill.npy"
    if not name.exists():
        pytest.skip("dragonstand not in this BRICKS copy")
    vox = np.load(name).astype(bool)
    res = prove(vox, time_limit=120)
    assert res.unbuildable and res.islands == 1
    assert any(p.kind == "cp-sat-region" for p in res.proofs)
    rep = verify_certificate(certificate_document(vox, res, path=str(name)), vox)
    assert rep["valid"], rep
    assert any(r.get("exhaustive") == "no-connecting-cover" for r in rep["proofs"])


def _certificate(tmp_path):
    from legocp.cli import EXIT_UNBUILDABLE, main

    (tmp_path / "shapes").mkdir()
    src = tmp_path / "shapes" / "fig16.npy"
    np.save(src, FIG16["base"])
    cert = tmp_path / "shapes" / "cert.json"
    assert main(["prove", str(src), "--out", str(cert), "--time-limit", "20"]) == \
        EXIT_UNBUILDABLE
    return src, cert


def test_verify_resolves_paths_against_the_certificates_folder(tmp_path, monkeypatch):
    from legocp.cli import EXIT_OK, main

    _, cert = _certificate(tmp_path)
    doc = read_certificate(cert)
    assert doc["shape"]["path"] == "fig16.npy" and doc["source"]["path"] == "fig16.npy"
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    np.save(elsewhere / "fig16.npy", np.ones((3, 3, 3), dtype=bool))  # a decoy in the cwd
    monkeypatch.chdir(elsewhere)
    # an old certificate without 'source': shape.path, relative to the certificate
    del doc["source"]
    (tmp_path / "shapes" / "old.json").write_text(json.dumps(doc))
    assert main(["verify", str(tmp_path / "shapes" / "old.json")]) == EXIT_OK
    # moved together with its shape to another folder
    moved = tmp_path / "moved"
    (tmp_path / "shapes").rename(moved)
    assert main(["verify", str(moved / "cert.json")]) == EXIT_OK


@pytest.mark.parametrize("edit", ["shape.voxels", "islands", "core lost a voxel",
                                  "component_lower_bound", "conclusion", "statement"])
def test_verify_checks_every_field_it_stores(tmp_path, edit):
    src, cert = _certificate(tmp_path)
    vox = np.load(src)
    doc = read_certificate(cert)
    assert verify_certificate(doc, vox)["valid"]
    if edit == "shape.voxels":
        doc["shape"]["voxels"] += 1
    elif edit == "islands":
        doc["islands"] += 1
    elif edit == "core lost a voxel":
        p = max(doc["proofs"], key=lambda p: len(p["core"]))
        assert len(p["core"]) > 1
        p["core"] = p["core"][:-1]
    elif edit == "component_lower_bound":
        doc["component_lower_bound"] -= 1
    elif edit == "conclusion":
        doc["conclusion"] = "undecided"
    else:
        doc["proofs"][0]["statement"] = "trust me"
    rep = verify_certificate(doc, vox)
    assert not rep["valid"] and rep["error"]


def test_prove_with_a_disconnected_layout_and_a_time_limit_searches_first(tmp_path, capsys):
    """``prove --layout L --time-limit S`` of a buildable shape: the short search for a
    connected layout comes first (a quarter of S at most), so the answer is "connected"
    and no proof search runs, though L (every voxel a 1x1) is far from connected."""
    from legocp.cli import EXIT_OK, main
    from legocp.layout import Layout, read_layout, write_layout

    vox = np.zeros((6, 5, 3), dtype=bool)
    vox[:, :, :] = True
    src, lay_in, lay_out = tmp_path / "v.npy", tmp_path / "ones.json", tmp_path / "lay.json"
    np.save(src, vox)
    ones = Layout.from_bricks(vox.shape, [[x, y, z, 1, 1] for x, y, z in np.argwhere(vox)])
    assert components(ones)[0] > 1
    write_layout(lay_in, ones)
    assert main(["prove", str(src), "--layout", str(lay_in), "--time-limit", "10",
                 "--out", str(tmp_path / "c.json"), "--layout-out", str(lay_out),
                 "--json", "--quiet"]) == EXIT_OK
    line = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert line["result"] == "connected" and line["prove_seconds"] == 0.0
    assert line["budget"] == "wall-clock" and "work_used" not in line
    found, _ = read_layout(lay_out)
    validate_layout(vox, found)
    assert components(found)[0] == 1


def test_prove_stops_on_work_by_default():
    """Without ``wall_clock`` the region solves stop on CP-SAT's deterministic time and
    are charged to a work budget: a budget too small for them cuts the search (timed
    out), at a point that does not depend on the clock, and the proofs record work."""
    vox = FIG16["base"]
    res = prove(vox)
    assert res.unbuildable and res.budget["mode"] == "work"
    assert 0 < res.budget["work_used"] < 60
    assert all("det_time" in p.solver and "wall_time" not in p.solver
               for p in res.proofs if p.kind == "cp-sat-region")
    timed = prove(vox, time_limit=10, wall_clock=True)
    assert timed.unbuildable and timed.budget["mode"] == "wall-clock"
    big = np.ones((12, 10, 4), dtype=bool)
    cut = prove(big, regions=[(3, 8, 3, 8, 0, 4)], time_limit=0.01)
    assert cut.timed_out and not cut.unbuildable
    assert cut.budget["work_used"] >= cut.budget["work_seconds"]
    again = prove(big, regions=[(3, 8, 3, 8, 0, 4)], time_limit=0.01)
    assert again.budget == cut.budget and again.components == cut.components
