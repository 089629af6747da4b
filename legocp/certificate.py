"""Certificates of unbuildability: the JSON file, its shape hash and its re-checking.

A certificate (``{"format": "legocp-certificate", "version": 1, ...}``) names the shape by
the sha256 of its packed voxels (:func:`shape_hash`), and lists proofs, each with its kind,
claim, region box, core voxels and a sentence. :func:`verify_certificate` trusts none of
it: it recomputes the hash, rebuilds each region model and re-solves it with CP-SAT,
re-derives the cheap arguments, and on small regions checks the claim a second way, by
:func:`exhaustive_region_check`, a backtracking enumeration of the region's exact covers
in plain Python that shares no code with the CP-SAT model.

Examples
--------
>>> import numpy as np
>>> from legocp.prove import prove
>>> vox = np.zeros((3, 3, 2), dtype=bool)
>>> vox[1, 1, :] = True; vox[0, 1, 1] = vox[1, 0, 1] = True
>>> doc = certificate_document(vox, prove(vox, time_limit=10))
>>> doc["conclusion"], doc["component_lower_bound"]
('unbuildable', 2)
>>> report = verify_certificate(doc, vox)
>>> report["valid"], report["proofs"][0]["exhaustive"]
(True, 'no-connecting-cover')
"""

from __future__ import annotations

import json
import time
from collections import deque
from pathlib import Path

import numpy as np

from .bricks import FOOTPRINTS
from .voxels import shape_hash  # one hash of a voxel grid for certificates and layouts
from .jsonio import dumps

__all__ = [
    "FORMAT",
    "VERSION",
    "CertificateError",
    "shape_hash",
    "certificate_document",
    "write_certificate",
    "read_certificate",
    "certificate_voxels",
    "verify_certificate",
    "exhaustive_region_check",
    "EXHAUSTIVE_MAX_VOXELS",
]

FORMAT = "legocp-certificate"
VERSION = 1

#: Regions up to this many voxels are also checked by exhaustive enumeration.
EXHAUSTIVE_MAX_VOXELS = 40


class CertificateError(ValueError):
    """A file that is not a readable legocp certificate, or one for another shape."""


def _proof_entry(p) -> dict:
    return {"kind": p.kind, "claim": p.claim, "region": [int(b) for b in p.region],
            "core": np.asarray(p.core).astype(int).tolist(), "statement": p.statement,
            "seconds": round(float(p.seconds), 4), "solver": p.solver}


def certificate_document(voxels: np.ndarray, result, path: str | None = None,
                         source: dict | None = None, colour: dict | None = None) -> dict:
    """The JSON document of a :class:`legocp.prove.ProveResult`.

    ``path`` names the voxel file (best relative to the certificate's folder, where
    :func:`certificate_voxels` looks for it); ``source`` is its
    :func:`legocp.source.source_record`, so a mesh is re-voxelized as it was. ``colour``
    (:func:`legocp.colour.certify.colour_record`) is there when the proofs are about
    coloured layouts: how the colour classes were made and their hash."""
    from . import __version__

    try:
        import ortools

        ort = ortools.__version__
    except Exception:  # pragma: no cover
        ort = None
    v = np.asarray(voxels, dtype=bool)
    return {
        "format": FORMAT,
        "version": VERSION,
        "shape": {"sha256": shape_hash(v), "grid": [int(s) for s in v.shape],
                  "voxels": int(v.sum()), "path": str(path) if path else None},
        "conclusion": "unbuildable" if result.component_bound > 1 else "undecided",
        "islands": int(result.islands),
        "component_lower_bound": int(result.component_bound),
        "proofs": [_proof_entry(p) for p in result.proofs],
        "created_by": {"name": "legocp", "version": __version__, "ortools": ort},
        # how the search was bounded: work (proof seconds are then work seconds) or clock
        **({"budget": result.budget} if getattr(result, "budget", None) else {}),
        **({"source": source} if source else {}),
        **({"colour": colour} if colour else {}),
    }


def certificate_voxels(doc: dict, cert_path, up: str | None = None):
    """``(path, voxels)`` of the shape a certificate names, for ``legocp verify``.

    The recorded ``source`` (re-voxelizing a mesh with its parameters) or, for older
    certificates, ``shape.path``; a relative path is taken relative to the certificate's
    folder (where ``legocp prove`` writes it from), not the current one. The voxels are
    not compared with the hash here: :func:`verify_certificate` does that.

    Raises :class:`CertificateError` when no file is named or it cannot be read.
    """
    from .mesh import MeshError
    from .source import SourceError, _find, load_input, source_voxels
    from .voxels import VoxelError

    base = Path(cert_path).parent
    src = doc.get("source")
    if isinstance(src, dict) and src.get("path"):
        try:
            voxels = source_voxels(src, base=base, check=False)
        except SourceError as exc:
            raise CertificateError(f"{cert_path}: {exc}") from None
        return _find(src["path"], src.get("absolute"), base), voxels
    named = (doc.get("shape") or {}).get("path")
    if not isinstance(named, str) or not named:
        raise CertificateError(f"{cert_path}: the certificate records no voxel file; give "
                               f"--voxels FILE")
    path = Path(named) if Path(named).is_absolute() else base / named
    try:
        return path, load_input(path, up=up)[0]
    except (VoxelError, MeshError) as exc:
        raise CertificateError(f"{cert_path}: {exc}; give --voxels FILE") from None


def write_certificate(path, doc: dict) -> None:
    from .layout import atomic_write_text

    atomic_write_text(path, dumps(doc, indent=1) + "\n")


def read_certificate(path) -> dict:
    from .limits import file_problem

    problem = file_problem(path)
    if problem:
        raise CertificateError(problem)
    try:
        doc = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        raise CertificateError(f"{path}: not a readable JSON certificate ({exc})") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise CertificateError(f"{path}: not a legocp certificate (format must be "
                               f"'{FORMAT}')")
    if doc.get("version") != VERSION:
        raise CertificateError(f"{path}: certificate version {doc.get('version')!r} is not "
                               f"supported (this legocp reads version {VERSION})")
    if not isinstance(doc.get("shape"), dict) or not isinstance(doc.get("proofs"), list):
        raise CertificateError(f"{path}: certificate lacks 'shape' or 'proofs'")
    return doc


# ---------------------------------------------------------------------------------------
# Verification


def _proof_from_entry(entry: dict, shape):
    from .prove import KINDS, Proof

    try:
        kind, claim = entry["kind"], entry["claim"]
        region = tuple(int(b) for b in entry["region"])
        core = np.asarray(entry["core"], dtype=np.int64).reshape(-1, 3)
    except (KeyError, TypeError, ValueError) as exc:
        raise CertificateError(f"malformed proof entry ({exc})") from None
    if kind not in KINDS or claim not in ("detached", "split", "islands") or len(region) != 6:
        raise CertificateError(f"unknown proof kind/claim {kind!r}/{claim!r}")
    if not len(core) or np.any(core < 0) or np.any(core >= np.array(shape)):
        raise CertificateError("proof core voxels outside the grid")
    return Proof(kind=kind, claim=claim, region=region, core=core,
                 statement=str(entry.get("statement", "")))


def _check_proof(voxels, labels, n_isl, p, time_limit: float, exhaustive: bool,
                 cheap_cache: dict, colour=None, names=None) -> dict:
    """Re-check one proof; returns a dict with ``ok`` and what was checked. ``colour``:
    the colour classes of a coloured model (placements of one colour only)."""
    from .prove import (attachable_cover, build_region_model, isolated_run_proofs,
                        region_voxels, solve_region)

    out: dict = {"kind": p.kind, "claim": p.claim, "ok": False}
    core = p.core
    if not voxels[tuple(core.T)].all():
        out["error"] = "a core voxel is empty"
        return out
    isl = labels[tuple(core.T)]
    if p.kind == "islands":
        # one core voxel in each island, every island named
        out["ok"] = bool(n_isl >= 2 and len(set(isl.tolist())) == len(isl) == n_isl)
        out["islands"] = n_isl
        if not out["ok"]:
            out["error"] = f"the core must hold one voxel of each of the {n_isl} islands"
        return out
    if len(set(isl.tolist())) != 1:
        out["error"] = "core voxels in different islands"
        return out
    isl = int(isl[0])
    x0, x1, y0, y1, z0, z1 = p.region
    if not (0 <= x0 < x1 <= voxels.shape[0] and 0 <= y0 < y1 <= voxels.shape[1]
            and 0 <= z0 < z1 <= voxels.shape[2]):
        out["error"] = "region outside the grid"
        return out
    inside = region_voxels(labels, isl, p.region)
    island_size = int((labels == isl).sum())
    expect = "detached" if len(inside) < island_size else "split"
    if p.claim != expect:
        out["error"] = f"claim {p.claim!r} does not fit the region (expected {expect!r})"
        return out
    if len(set(map(tuple, core.tolist())) - set(map(tuple, inside.tolist()))):
        out["error"] = "core voxels outside the region"
        return out
    checks = []
    if p.kind == "isolated-voxel":
        union = _isolated_voxel_recheck(voxels, tuple(int(c) for c in core[0]), labels, isl,
                                        colour)
        checks.append(("never-attachable", union is not None))
        if union is not None:
            p.container, p.component = np.asarray(union, dtype=np.int64), "lonely-brick"
    elif p.kind == "isolated-run":
        if "runs" not in cheap_cache:
            cheap_cache["runs"] = isolated_run_proofs(voxels, labels, n_isl,
                                                      attachable_cover(voxels, colour), colour)
        cs = set(map(tuple, core.tolist()))
        # the whole group, not a part of it: the certificate states its voxels
        group = next((q for q in cheap_cache["runs"]
                      if cs == set(map(tuple, q.core.tolist()))), None)
        checks.append(("attachable-groups", group is not None))
        if group is not None:
            p.container, p.component = group.core, "attachable"
    # A split claim is about the whole island: every voxel of it must join the others.
    model_core = inside if p.claim == "split" else core
    if p.kind == "cp-sat-region" or len(inside) <= 20000:
        t0 = time.perf_counter()
        model = build_region_model(labels == isl, p.region, model_core, colour)
        ans = solve_region(model, time_limit=time_limit)
        out["cp_sat"] = ans.status
        out["cp_sat_seconds"] = round(time.perf_counter() - t0, 4)
        checks.append(("cp-sat", ans.status == "infeasible"))
    if exhaustive and len(inside) <= EXHAUSTIVE_MAX_VOXELS:
        res = exhaustive_region_check(voxels, p.region, model_core, colour=colour)
        out["exhaustive"] = res["result"]
        out["exhaustive_nodes"] = res["nodes"]
        if res["result"] != "limit":  # past the node limit it is inconclusive, not a failure
            checks.append(("exhaustive", res["result"] == "no-connecting-cover"))
    else:
        out["exhaustive"] = "skipped"
    # The sentence is part of what the certificate states: it must be the one the
    # prover writes for these fields (a core that lost a voxel no longer matches it).
    checks.append(("statement", p.statement == _statement(p, labels, isl, voxels, colour,
                                                          names)))
    out["checks"] = {name: bool(ok) for name, ok in checks}
    out["ok"] = bool(checks) and all(ok for _, ok in checks)
    return out


def _statement(p, labels, isl: int, voxels=None, colour=None, names=None) -> str:
    """The sentence :func:`legocp.prove.prove` writes for proof ``p`` (with the colour
    boundary it names on a coloured model, recomputed here from the colour classes)."""
    from .prove import _colour_suffix, _region_statement, isolated_voxel_statement
    from .regions import region_voxels

    if p.kind == "isolated-voxel":
        cells = p.container if p.container is not None else p.core
        return isolated_voxel_statement(p.core[0]) + _colour_suffix(colour, voxels, cells,
                                                                     names)
    if p.kind == "isolated-run":
        return (f"no attachable brick joins these {len(p.core)} voxels to the rest of "
                f"island {isl}, so they never share its component"
                + _colour_suffix(colour, voxels, p.core, names))
    return _region_statement(p.claim, len(p.core), tuple(p.region)) + _colour_suffix(
        colour, voxels, region_voxels(labels, isl, tuple(p.region)), names,
        within=p.claim == "split")


def _isolated_voxel_recheck(voxels, v, labels, isl, colour=None) -> list | None:
    """The cells of every legal placement covering ``v`` (of one colour, with ``colour``)
    when none of them has a cell with a voxel above or below and the island is not that
    one brick; else None."""
    from .colour.classes import single_colour_rect

    x, y, z = v
    X, Y, Z = voxels.shape
    size = int((labels == isl).sum())
    union = set()
    for sx, sy in FOOTPRINTS:
        for ox in range(x - sx + 1, x + 1):
            for oy in range(y - sy + 1, y + 1):
                if ox < 0 or oy < 0 or ox + sx > X or oy + sy > Y:
                    continue
                if not voxels[ox:ox + sx, oy:oy + sy, z].all():
                    continue
                if colour is not None and not single_colour_rect(colour, ox, oy, z, sx, sy):
                    continue
                if size == sx * sy:
                    return None  # the island is this brick
                if z > 0 and voxels[ox:ox + sx, oy:oy + sy, z - 1].any():
                    return None
                if z + 1 < Z and voxels[ox:ox + sx, oy:oy + sy, z + 1].any():
                    return None
                union.update((ox + i, oy + j, z) for i in range(sx) for j in range(sy))
    return sorted(union)


def verify_certificate(doc: dict, voxels: np.ndarray, time_limit: float = 60.0,
                       exhaustive: bool = True, colour: np.ndarray | None = None,
                       colour_names=None) -> dict:
    """Re-check every proof of a certificate against ``voxels``.

    A certificate of a coloured model (a ``colour`` section) is checked against the
    colour classes ``colour`` (label grid, re-made from the input:
    :func:`legocp.colour.certify.recorded_colour`), which must match its hash; every
    argument then counts placements of one colour only. ``colour_names`` name the classes
    in the statements (default: the certificate's own list).

    Returns a dict: ``valid`` (bool), ``hash_ok``, ``component_lower_bound`` (recomputed
    from the proofs that check out) and ``proofs`` (one report each).
    """
    from .bounds import component_lower_bound
    from .prove import island_labels

    voxels = np.ascontiguousarray(voxels, dtype=bool)
    shape = doc.get("shape", {})
    hash_ok = shape.get("sha256") == shape_hash(voxels) and list(shape.get("grid", [])) == \
        list(voxels.shape)
    report = {"valid": False, "hash_ok": bool(hash_ok), "proofs": []}
    if not hash_ok:
        report["error"] = "the voxel grid does not match the certificate's sha256"
        return report
    colour_doc = doc.get("colour")
    if colour_doc is not None:
        from .colour.classes import labels_hash

        if colour is None:
            report["error"] = ("the certificate is about a coloured model: its colour "
                               "classes are needed (the coloured input it names)")
            return report
        colour = np.asarray(colour)
        if not isinstance(colour_doc, dict) or colour.shape != voxels.shape or \
                colour_doc.get("classes_sha256") != labels_hash(colour):
            report["error"] = "the colour classes do not match the certificate's sha256"
            return report
        if colour_names is None and isinstance(colour_doc.get("names"), list):
            colour_names = [str(n) for n in colour_doc["names"]]
    else:
        colour = None  # an uncoloured certificate: placements of any colour
    report["colour"] = colour is not None
    n_isl, labels = island_labels(voxels)
    # Every field the certificate states is checked, not only the hash and the proofs.
    stated = [("shape.voxels", shape.get("voxels"), int(voxels.sum())),
              ("islands", doc.get("islands"), n_isl)]
    for name, value, actual in stated:
        if not (isinstance(value, int) and not isinstance(value, bool) and value == actual):
            report["error"] = f"the certificate states {name} = {value!r}, the voxels " \
                              f"give {actual}"
            return report
    good = []
    cache: dict = {}
    for entry in doc.get("proofs", []):
        try:
            p = _proof_from_entry(entry, voxels.shape)
        except CertificateError as exc:
            report["proofs"].append({"ok": False, "error": str(exc)})
            continue
        r = _check_proof(voxels, labels, n_isl, p, time_limit, exhaustive, cache, colour,
                         colour_names)
        report["proofs"].append(r)
        if r["ok"]:
            good.append(p)
    bound = component_lower_bound(voxels, good, labels=labels)
    report["component_lower_bound"] = bound
    claimed = doc.get("component_lower_bound")
    conclusion = "unbuildable" if bound > 1 else "undecided"
    all_ok = bool(report["proofs"]) and all(r["ok"] for r in report["proofs"])
    report["valid"] = bool(all_ok and claimed == bound
                           and doc.get("conclusion") == conclusion)
    if not report["valid"] and "error" not in report:
        from .text import plural

        report["error"] = (
            "some proof does not check out" if not all_ok else
            f"the proofs give {plural(bound, 'component')}, the certificate claims "
            f"{claimed!r}" if claimed != bound else
            f"the certificate concludes {doc.get('conclusion')!r}, the proofs give "
            f"{conclusion!r}")
    return report


# ---------------------------------------------------------------------------------------
# The second, independent method


def exhaustive_region_check(voxels: np.ndarray, region, core, node_limit: int = 200_000,
                            colour: np.ndarray | None = None) -> dict:
    """Enumerate the exact covers of a region and look for one that connects the core.

    Plain Python, sharing nothing with :func:`legocp.prove.build_region_model` but the
    brick list: the island of ``core[0]`` by breadth-first search, the region's cells,
    their vertical pieces, and every legal all-filled placement meeting the region (its
    cells outside the region free). The search takes an undecided cell (the one with the
    fewest free placements) and tries each placement covering it, a 1x1 last, so each
    exact cover of the region is visited once; a union-find of pieces (and an outside
    node, joined to pieces whose run leaves the region and to placements with a cell
    outside) tells whether the core is connected to outside (or, when the region holds the
    whole island, to itself). A branch is cut when even every placement still free would
    not connect the core. Past ``node_limit`` search nodes the answer is ``"limit"``
    (inconclusive). With ``colour`` (label grid), a placement over two labels ``>= 0`` is
    not legal.

    Returns ``{"result": "no-connecting-cover" | "connecting-cover" | "limit",
    "nodes": int}``.
    """
    filled = set(map(tuple, np.argwhere(np.asarray(voxels, dtype=bool)).tolist()))
    core = [tuple(int(c) for c in v) for v in np.asarray(core).reshape(-1, 3).tolist()]
    x0, x1, y0, y1, z0, z1 = (int(b) for b in region)

    def in_box(c):
        return x0 <= c[0] < x1 and y0 <= c[1] < y1 and z0 <= c[2] < z1

    island = {core[0]}
    todo = deque([core[0]])
    while todo:
        x, y, z = todo.popleft()
        for n in ((x + 1, y, z), (x - 1, y, z), (x, y + 1, z), (x, y - 1, z),
                  (x, y, z + 1), (x, y, z - 1)):
            if n in filled and n not in island:
                island.add(n)
                todo.append(n)
    cells = sorted(c for c in island if in_box(c))
    cellset = set(cells)
    need_outside = len(island) > len(cells)

    # Pieces: each cell belongs to the piece of the lowest cell below it in the region.
    piece_of: dict = {}
    n = 0
    for c in cells:  # sorted, so a column is visited bottom up
        below = (c[0], c[1], c[2] - 1)
        if below in cellset:
            piece_of[c] = piece_of[below]
        else:
            piece_of[c] = n
            n += 1
    OUT = n
    out_pieces = set()
    for c in cells:
        for dz in (-1, 1):
            nb = (c[0], c[1], c[2] + dz)
            if nb in island and nb not in cellset:
                out_pieces.add(piece_of[c])

    seen = {}
    for z in range(z0, z1):
        for sx, sy in FOOTPRINTS:
            if sx * sy == 1:
                continue
            for ox in range(x0 - sx + 1, x1):
                for oy in range(y0 - sy + 1, y1):
                    rect = [(ox + i, oy + j, z) for i in range(sx) for j in range(sy)]
                    inside = frozenset(c for c in rect if c in cellset)
                    if not inside or any(c not in filled for c in rect):
                        continue
                    if colour is not None and len({int(colour[c]) for c in rect
                                                   if colour[c] >= 0}) > 1:
                        continue
                    leaves = len(inside) < len(rect)
                    seen[inside] = seen.get(inside, False) or leaves
    places = [(cs, lv) for cs, lv in seen.items()]
    by_cell = {c: [] for c in cells}
    for i, (cs, _) in enumerate(places):
        for c in cs:
            by_cell[c].append(i)
    for c in cells:  # bigger placements first: connecting covers are found sooner
        by_cell[c].sort(key=lambda i: -len(places[i][0]))
    core_pieces = sorted({piece_of[c] for c in core if c in piece_of})

    def find(par, a):
        while par[a] != a:
            par[a] = par[par[a]]
            a = par[a]
        return a

    def connected(chosen) -> bool:
        par = list(range(n + 1))
        for pc in out_pieces:
            par[find(par, pc)] = find(par, OUT)
        for i in chosen:
            cs, lv = places[i]
            ids = [piece_of[c] for c in cs] + ([OUT] if lv else [])
            r0 = find(par, ids[0])
            for k in ids[1:]:
                par[find(par, k)] = r0
        if need_outside:
            target = find(par, OUT)
            return all(find(par, p) == target for p in core_pieces)
        if len(core_pieces) <= 1:
            return True
        target = find(par, core_pieces[0])
        return all(find(par, p) == target for p in core_pieces)

    nodes = 0
    covered: set = set()
    chosen: list[int] = []

    def search() -> str | None:
        nonlocal nodes
        nodes += 1
        if nodes > node_limit:
            return "limit"
        if connected(chosen):
            return "connecting-cover"  # the cells left take 1x1 bricks
        free = [i for i in range(len(places)) if not (places[i][0] & covered)]
        if not connected(chosen + free):
            return None
        # Branch on the undecided cell with the fewest free placements: every exact cover
        # has exactly one brick on it (a placement, or a 1x1), so nothing is missed.
        best, options = None, None
        for c in cells:
            if c in covered:
                continue
            opts = [i for i in by_cell[c] if not (places[i][0] & covered)]
            if best is None or len(opts) < len(options):
                best, options = c, opts
                if not opts:
                    break
        if best is None:
            return None
        for i in options:
            cs = places[i][0]
            covered.update(cs)
            chosen.append(i)
            r = search()
            chosen.pop()
            covered.difference_update(cs)
            if r:
                return r
        covered.add(best)  # a 1x1 brick
        r = search()
        covered.discard(best)
        return r

    result = search() or "no-connecting-cover"
    return {"result": result, "nodes": nodes}
