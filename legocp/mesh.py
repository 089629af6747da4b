"""Triangle meshes to BRICKS-style voxelizations: loading, repair, orientation, scaling,
voxelization and the BRICKS statistics.

The pipeline follows the BRICKS benchmark (Fanni, De Rossi, Giachetti, STAG 2022) so that a
fitted BRICKS mesh gives the published arrays voxel for voxel:

1. :func:`load_mesh` reads OBJ, PLY, STL or OFF with trimesh and merges vertices that are
   split only by texture or normal seams; :func:`repair_mesh` checks and repairs the
   result (winding, small holes, inside-out; open holes are capped only on request).
2. :func:`to_z_up` turns the file's up axis into +z (brick stacking axis).
3. :func:`orientation_angle` finds the azimuth of the dominant side faces (a 90-degree
   cyclic, area-weighted kernel density estimate of the face-normal azimuths) and
   :func:`rotate_z` turns the mesh by the smallest angle that lines them up with x and y
   (the mode taken in (-45, 45] degrees).
4. :func:`fit_to_volume` translates the bounding-box minimum to the origin and scales
   uniformly to the target volume (mm^3).
5. :func:`voxelize_surface` 4-splits triangles until every edge is at most half the pitch
   in its edge slot, rounds all vertices to the 8 x 8 x 9.6 mm grid: the *shell*.
   ``scipy.ndimage.binary_fill_holes`` of the shell is the *solid*.
6. :func:`voxel_stats` counts voxels, overhangs, unsupported, outside and surface as in
   the BRICKS ``models.csv``.

:func:`mesh_to_voxels` runs it all. Arrays are ``bool``, indexed ``[x, y, z]``, z up, tight
(index 0 is the min corner of the occupied box); the shell shares the solid's grid.

Examples
--------
>>> import trimesh
>>> box = trimesh.creation.box(extents=(24.0, 16.0, 19.2))
>>> vox = mesh_to_voxels(box, volume=box.volume, orient=False)
>>> vox.solid.shape, int(vox.solid.sum()), int(vox.shell.sum())
((4, 3, 3), 36, 34)
>>> voxel_stats(vox.solid, vox.shell)["unsupported"]
0
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .limits import file_problem, grid_problem

__all__ = [
    "MeshError",
    "MESH_SUFFIXES",
    "PITCH",
    "LITRE",
    "Voxelization",
    "load_mesh",
    "repair_mesh",
    "fix_winding",
    "cap_boundaries",
    "to_z_up",
    "orientation_angle",
    "rotate_z",
    "fit_to_volume",
    "predicted_shape",
    "check_grid_size",
    "voxelize_surface",
    "MAX_SUBDIVIDED",
    "fill_solid",
    "voxel_stats",
    "mesh_to_voxels",
    "STAT_COLUMNS",
    "STAT_MEANINGS",
    "describe_stats",
]

#: Mesh file suffixes understood by :func:`load_mesh`.
MESH_SUFFIXES = (".obj", ".ply", ".stl", ".off")
#: Size of one 1x1 brick cell in mm (x, y, z); z is the stacking axis.
PITCH = np.array([8.0, 8.0, 9.6])
#: One litre in mm^3.
LITRE = 1e6
#: Most triangles :func:`voxelize_surface` may subdivide a mesh into (about a minute of work).
MAX_SUBDIVIDED = 1 << 27
#: Columns of :func:`voxel_stats`, in the order of the BRICKS ``models.csv``.
STAT_COLUMNS = ("voxels", "overhangs", "unsupported", "outside", "surface")
#: What each statistic of :func:`voxel_stats` counts, for people (``legocp voxelize``).
STAT_MEANINGS = {
    "voxels": "solid voxels (the --out file: shell plus interior)",
    "outside": "shell voxels (the --shell file: voxels the surface passes through)",
    "overhangs": "solid voxels above an empty voxel of their column (layers 1 and up)",
    "unsupported": "solid voxels with no solid voxel directly above or below",
    "surface": "the BRICKS models.csv 'surface' column, the benchmark notebook's "
               "count with its quirks (informational; not the shell)",
}


class MeshError(ValueError):
    """A mesh that cannot be voxelized; the message is one line for the user."""


@dataclass
class Voxelization:
    """Result of :func:`mesh_to_voxels`.

    Attributes
    ----------
    solid : (X, Y, Z) bool
        Shell plus interior.
    shell : (X, Y, Z) bool
        Voxels hit by the surface; a subset of ``solid`` on the same grid.
    angle : float
        Azimuth of the dominant side faces that was corrected, in degrees in (-45, 45]
        (0 when orientation is off): the mesh was turned about z by ``-angle``, the
        smallest turn that lines those faces up with x and y.
    scale : float
        Uniform scale factor applied after the translation (mesh units to mm).
    volume : float
        Volume of the scaled mesh in mm^3 (for the open fallback, of the filled voxels).
    repairs : list of str
        What :func:`repair_mesh` changed (empty if nothing).
    method : str
        ``"closed"`` for a watertight mesh, ``"open"`` for the ``allow_open`` fallback.
    """

    solid: np.ndarray
    shell: np.ndarray
    angle: float = 0.0
    scale: float = 1.0
    volume: float = 0.0
    repairs: list = field(default_factory=list)
    method: str = "closed"

    def stats(self) -> dict:
        """:func:`voxel_stats` of ``solid`` and ``shell``."""
        return voxel_stats(self.solid, self.shell)


# ---------------------------------------------------------------------------------------
# loading and repair


#: Largest vertex coordinate accepted (any unit): the fourth power, of which areas and
#: volumes are made, stays far below float64's 1.8e308.
MAX_COORDINATE = 1e30


def load_mesh(path) -> "trimesh.Trimesh":  # noqa: F821
    """Read a triangle mesh and merge vertices split only by texture or normal seams.

    Parameters
    ----------
    path : str or Path
        An ``.obj``, ``.ply``, ``.stl`` or ``.off`` file. Scenes with several parts are
        concatenated into one mesh.

    Returns
    -------
    trimesh.Trimesh
        Rebuilt from ``(vertices, faces)`` with ``process=True``, so vertices at the same
        position are one vertex (an OBJ with ``vt``/``vn`` records is loaded split along
        its seams and would not be watertight otherwise).

    Raises
    ------
    MeshError
        Missing, unreadable or empty file, unknown suffix, NaN or infinite vertices.
    """
    import trimesh

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in MESH_SUFFIXES:
        raise MeshError(f"{path}: unknown mesh format {suffix!r} "
                        f"(expected {', '.join(MESH_SUFFIXES)})")
    if not path.is_file():
        raise MeshError(f"{path}: no such file")
    problem = file_problem(path)
    if problem:
        raise MeshError(problem)
    if suffix == ".stl":
        _check_stl(path)
    try:
        # process=False: keep the raw arrays, so NaN vertices are seen before trimesh's
        # processing silently drops or merges them.
        loaded = trimesh.load(path, force="mesh", process=False, skip_materials=True)
    except ImportError as exc:  # an optional decoder trimesh reaches for on odd bytes
        raise MeshError(f"{path}: not a readable {suffix} mesh (the content is not valid "
                        f"{suffix[1:].upper()}; {_one_line(exc)})") from None
    except Exception as exc:  # trimesh raises many types on corrupt files
        raise MeshError(f"{path}: not a readable {suffix} mesh "
                        f"({type(exc).__name__}: {_one_line(exc)})") from None
    vertices = np.asarray(getattr(loaded, "vertices", np.empty((0, 3))), dtype=np.float64)
    faces = np.asarray(getattr(loaded, "faces", np.empty((0, 3))))
    if len(faces) == 0 or len(vertices) == 0:
        raise MeshError(f"{path}: the mesh is empty (no triangle)")
    return _build_mesh(vertices, faces, name=str(path))


def _check_stl(path: Path) -> None:
    """Refuse a file that is neither binary STL (80-byte header, triangle count, 50 bytes
    a triangle) nor ASCII STL (starts with ``solid``). trimesh would try to guess its text
    encoding and fail with an unrelated error (a missing ``charset_normalizer``)."""
    size = path.stat().st_size
    with open(path, "rb") as fh:
        head = fh.read(84)
    if head.lstrip().lower().startswith(b"solid"):
        return
    if len(head) == 84 and size == 84 + 50 * int.from_bytes(head[80:84], "little"):
        return
    raise MeshError(f"{path}: not an STL file (neither binary STL, whose size must be 84 "
                    f"bytes + 50 per triangle, nor ASCII STL starting with 'solid')")


def _build_mesh(vertices, faces, name: str = "the mesh"):
    """Check raw arrays and build a merged trimesh."""
    import trimesh

    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces)
    if vertices.ndim != 2 or vertices.shape[1] != 3 or faces.ndim != 2 or faces.shape[1] != 3:
        raise MeshError(f"{name}: expected (n, 3) vertices and (m, 3) triangles, got "
                        f"{vertices.shape} and {faces.shape}")
    if len(faces) == 0:
        raise MeshError(f"{name}: the mesh is empty (no triangle)")
    if not np.isfinite(vertices).all():
        bad = int((~np.isfinite(vertices)).any(axis=1).sum())
        raise MeshError(f"{name}: {bad} vertices have NaN or infinite coordinates")
    if len(vertices) and np.abs(vertices).max() > MAX_COORDINATE:
        # areas and volumes of such coordinates overflow float64
        raise MeshError(f"{name}: vertex coordinates up to {np.abs(vertices).max():.3g}, "
                        f"beyond the {MAX_COORDINATE:g} a mesh may have")
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise MeshError(f"{name}: triangles refer to missing vertices")
    return trimesh.Trimesh(vertices, faces.astype(np.int64), process=True)


def repair_mesh(mesh, allow_open: bool = False, name: str = "the mesh"):
    """Make ``mesh`` a closed, outward-oriented surface, or raise :class:`MeshError`.

    Repairs tried, in order: drop degenerate and duplicate triangles, make the winding
    consistent (:func:`fix_winding`), fill small holes (``trimesh.repair.fill_holes``, which closes holes of 3
    or 4 edges), and flip an inside-out mesh. A mesh that is still open is refused unless
    ``allow_open``, in which case it is returned as is (see :func:`mesh_to_voxels` for
    how an open mesh is voxelized).

    Parameters
    ----------
    mesh : trimesh.Trimesh
        Modified in place.
    allow_open : bool
        Cap the holes that remain with :func:`cap_boundaries`; if the surface is still not
        closed after that (non-manifold edges), return it open.
    name : str
        Used in error messages.

    Returns
    -------
    mesh : trimesh.Trimesh
    repairs : list of str
        One short phrase for each repair that changed something.
    """
    import trimesh

    repairs: list[str] = []
    n = len(mesh.faces)
    mesh.update_faces(mesh.nondegenerate_faces())
    mesh.update_faces(mesh.unique_faces())
    mesh.remove_unreferenced_vertices()
    if len(mesh.faces) < n:
        repairs.append(f"removed {n - len(mesh.faces)} degenerate or duplicate triangles")
    if len(mesh.faces) == 0:
        raise MeshError(f"{name}: no non-degenerate triangle")
    if not mesh.is_winding_consistent:
        flipped = fix_winding(mesh)
        repairs.append(f"made the winding consistent ({flipped} triangles flipped)")
    if not mesh.is_watertight:
        n = len(mesh.faces)
        trimesh.repair.fill_holes(mesh)
        if len(mesh.faces) > n:
            repairs.append(f"filled holes with {len(mesh.faces) - n} triangles")
    if not mesh.is_watertight:
        if not allow_open:
            raise MeshError(f"{name}: the surface is open ({_boundary_edges(mesh)} boundary "
                            "edges) and could not be repaired; close it, or pass --allow-open "
                            "to cap its holes (or voxelize the surface and fill it)")
        loops, edges = cap_boundaries(mesh)
        if mesh.is_watertight:
            repairs.append(f"capped {loops} open boundary loops ({edges} edges) with "
                           "triangle fans")
        else:
            return mesh, repairs
    with np.errstate(invalid="ignore", divide="ignore"):  # trimesh divides by a 0 volume
        volume = float(mesh.volume)
    if volume < 0:
        mesh.invert()
        repairs.append("turned the inside-out mesh outside in")
        volume = -volume
    extent = mesh.extents
    if not np.isfinite(volume) or volume <= 1e-12 * float(np.prod(extent)) or volume <= 0:
        raise MeshError(f"{name}: the mesh encloses no volume (volume {volume:.3g})")
    return mesh, repairs


def fix_winding(mesh) -> int:
    """Flip triangles (in place) so that neighbours run their shared edge in opposite
    directions; returns the number flipped.

    Each connected patch keeps the winding of the majority of its triangles; the overall
    orientation (outward) is settled later from the sign of the volume. Same job as
    ``trimesh.repair.fix_winding``, vectorised apart from one pass over a breadth-first
    order (63k triangles: 0.1 s instead of 8 s).

    >>> import trimesh
    >>> box = trimesh.creation.box()
    >>> box.faces[[0, 5]] = box.faces[[0, 5]][:, ::-1]
    >>> fix_winding(box), box.is_winding_consistent, bool(box.volume > 0)
    (2, True, True)
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import breadth_first_order, connected_components

    faces = np.asarray(mesh.faces)
    pairs = np.asarray(mesh.face_adjacency)  # (p, 2) faces sharing an edge
    if len(pairs) == 0:
        return 0
    shared = np.asarray(mesh.face_adjacency_edges)  # (p, 2) the shared edge (a, b)
    # does each face of the pair run the edge a -> b (True) or b -> a?
    forward = [_runs_forward(faces[pairs[:, k]], shared[:, 0], shared[:, 1]) for k in (0, 1)]
    # neighbours are consistent when they run the edge in opposite directions
    mismatch = (forward[0] == forward[1]).astype(np.int8)
    n = len(faces)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), (n, n)).tocsr()
    label_count, labels = connected_components(graph, directed=False)
    # parity of every face relative to the root of its patch, along a BFS tree
    lookup = {}
    for (a, b), m in zip(pairs.tolist(), mismatch.tolist()):
        lookup[(a, b)] = lookup[(b, a)] = m
    flip = np.zeros(n, dtype=bool)
    roots = np.unique(labels, return_index=True)[1]
    for root in roots:
        order, pred = breadth_first_order(graph, int(root), directed=False)
        for node in order[1:].tolist():
            parent = int(pred[node])
            flip[node] = flip[parent] ^ bool(lookup[(parent, node)])
    # keep the winding of the majority of each patch: fewest flips
    flipped = np.bincount(labels, weights=flip, minlength=label_count)
    size = np.bincount(labels, minlength=label_count)
    flip ^= (2 * flipped > size)[labels]
    count = int(flip.sum())
    if count:
        new = faces.copy()
        new[flip] = new[flip][:, ::-1]
        mesh.faces = new
    return count


def _runs_forward(tri: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """For triangles ``tri`` (p, 3) and edges (a, b): True where the triangle's cyclic
    order goes a -> b."""
    nxt = np.roll(tri, -1, axis=1)  # the vertex after each corner
    return ((tri == a[:, None]) & (nxt == b[:, None])).any(axis=1)


def cap_boundaries(mesh) -> tuple[int, int]:
    """Close every hole of ``mesh`` (in place) with a fan of triangles around the centroid
    of its boundary loop, wound to match the faces around the hole.

    Returns ``(loops, edges)``: the number of boundary loops and boundary edges capped. A
    loop is a connected component of the boundary edges, so it need not be planar or
    convex; a cap may cut through the shape for very twisted holes, which is harmless for
    the voxelization (its voxels are filled anyway).

    >>> import trimesh
    >>> box = trimesh.creation.box()
    >>> box.update_faces(np.arange(len(box.faces)) >= 2)  # remove one side: a 4-edge hole
    >>> cap_boundaries(box), box.is_watertight
    ((1, 4), True)
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    # directed edges of every face; an edge used once is on the boundary
    directed = mesh.faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    counts = np.bincount(mesh.edges_unique_inverse, minlength=len(mesh.edges_unique))
    boundary = directed[counts[mesh.edges_unique_inverse] == 1]
    if len(boundary) == 0:
        return 0, 0
    # loops = connected components of the boundary edge graph
    n = len(mesh.vertices)
    graph = coo_matrix((np.ones(len(boundary)), (boundary[:, 0], boundary[:, 1])), (n, n))
    _, label = connected_components(graph, directed=False)
    loop_of_edge = label[boundary[:, 0]]
    loops, loop_index = np.unique(loop_of_edge, return_inverse=True)
    # centroid of each loop's vertices (each vertex counted once per outgoing edge)
    sums = np.zeros((len(loops), 3))
    np.add.at(sums, loop_index, mesh.vertices[boundary[:, 0]])
    centroids = sums / np.bincount(loop_index)[:, None]
    # cap triangle (b, a, c) runs the boundary edge a->b the other way, so it is consistent
    centre = n + loop_index
    caps = np.column_stack([boundary[:, 1], boundary[:, 0], centre])
    mesh.vertices = np.vstack([mesh.vertices, centroids])
    mesh.faces = np.vstack([mesh.faces, caps])
    return len(loops), len(boundary)


def _boundary_edges(mesh) -> int:
    """Number of edges used by only one triangle."""
    counts = np.bincount(mesh.edges_unique_inverse, minlength=len(mesh.edges_unique))
    return int((counts == 1).sum())


def _one_line(exc: Exception) -> str:
    text = " ".join(str(exc).split())
    return text[:200] if text else "no detail"


# ---------------------------------------------------------------------------------------
# orientation, placement


def to_z_up(mesh, up: str = "z"):
    """Rotate ``mesh`` in place so that its up axis ``up`` ('x', 'y' or 'z') becomes +z.

    Proper rotations only, matching :func:`legocp.voxels.to_z_up` for grids: y-up is turned
    by +90 degrees about x, ``(x, y, z) -> (x, -z, y)``; x-up by -90 degrees about y,
    ``(x, y, z) -> (-z, y, x)``.

    >>> import trimesh
    >>> m = trimesh.Trimesh([[0, 0, 0], [0, 5, 0], [1, 0, 0]], [[0, 1, 2]], process=False)
    >>> to_z_up(m, "y").vertices[1].tolist()
    [0.0, 0.0, 5.0]
    """
    v = mesh.vertices
    if up == "z":
        return mesh
    if up == "y":
        new = np.column_stack([v[:, 0], 0.0 - v[:, 2], v[:, 1]])  # 0.0 - : no -0.0
    elif up == "x":
        new = np.column_stack([0.0 - v[:, 2], v[:, 1], v[:, 0]])
    else:
        raise MeshError(f"unknown up axis {up!r}; choose x, y or z")
    mesh.vertices = new  # a proper rotation keeps the winding outward
    return mesh


def orientation_angle(mesh, bandwidth: float | None = None, bins: int = 3600) -> float:
    """Azimuth of the dominant side faces, in degrees in [0, 90).

    Every triangle votes for the azimuth of its normal, ``atan2(ny, nx)`` taken modulo 90
    degrees, with a weight equal to its area projected on the vertical plane whose normal
    is the horizontal part of the face normal (``area * hypot(nx, ny)``; horizontal faces
    do not vote). The mode of a Gaussian kernel density estimate that wraps around with
    period 90 degrees is returned. Rotating the mesh about z by minus this angle lines the
    dominant side faces up with the x and y axes.

    Parameters
    ----------
    mesh : trimesh.Trimesh
    bandwidth : float, optional
        Kernel standard deviation in degrees. Default: the width the paper's code gets
        from Scott's rule, ``sigma * n_eff ** (-1/5)`` for the votes copied at -90, 0 and
        +90 degrees: ``sigma^2`` is the circular variance of the votes plus
        ``(2/3) * 90^2``, ``n_eff = 3 (sum w)^2 / sum w^2``. It comes to about 7-16 degrees
        on the BRICKS meshes; with it, the fitted BRICKS meshes (already turned by the
        paper's code) give modes within 0.7 degrees of 0 mod 90.
    bins : int
        Resolution of the density grid over the 90-degree period.

    Returns
    -------
    float
        Degrees in [0, 90); 0 when no face is steep enough to vote.

    Notes
    -----
    The votes are linearly binned on the circle and convolved with the wrapped kernel by
    FFT: O(F + bins log bins) for F faces. The paper's code (``optimal_rotation_angle``)
    copies the votes at -90, 0 and +90 degrees and uses ``scipy.stats.gaussian_kde``; the
    periodic kernel here is the same estimate without the truncation at +-135 degrees.

    Examples
    --------
    >>> import trimesh
    >>> box = trimesh.creation.box(extents=(30, 20, 10))
    >>> box.apply_transform(trimesh.transformations.rotation_matrix(np.radians(20), [0, 0, 1]))
    ... # doctest: +ELLIPSIS
    <trimesh.Trimesh...>
    >>> round(orientation_angle(box), 2)
    20.0
    """
    normals = np.asarray(mesh.face_normals, dtype=np.float64)
    # projected area on the vertical plane defined by the normal = area * |n_horizontal|
    weights = np.asarray(mesh.area_faces) * np.hypot(normals[:, 0], normals[:, 1])
    keep = weights > 0
    if not keep.any():
        return 0.0
    weights = weights[keep]
    period = np.pi / 2
    theta = np.mod(np.arctan2(normals[keep, 1], normals[keep, 0]), period)
    # position on the 90-degree circle, in bins; linear binning spreads each vote between
    # its two nearest bin centres so the mode is not quantised to the grid
    pos = theta / period * bins
    lo = np.floor(pos).astype(np.int64)
    frac = pos - lo
    hist = np.bincount(lo % bins, weights * (1 - frac), minlength=bins)
    hist += np.bincount((lo + 1) % bins, weights * frac, minlength=bins)
    if bandwidth is None:
        bandwidth = _paper_bandwidth(theta, weights, period)
    h = np.radians(bandwidth) / period * bins  # in bins
    # wrapped Gaussian kernel on the circle of `bins` cells, centred on cell 0
    d = np.arange(bins, dtype=np.float64)
    d = np.minimum(d, bins - d)
    kernel = sum(np.exp(-0.5 * ((d + k * bins) / h) ** 2) for k in (-1, 0, 1))
    density = np.fft.irfft(np.fft.rfft(hist) * np.fft.rfft(kernel), n=bins)
    # the mode, refined by a parabola through the peak cell and its neighbours
    i = int(np.argmax(density))
    y0, y1, y2 = density[(i - 1) % bins], density[i], density[(i + 1) % bins]
    denom = y0 - 2 * y1 + y2
    offset = 0.5 * (y0 - y2) / denom if denom < 0 else 0.0
    angle = float(np.mod((i + offset) / bins * 90.0, 90.0))
    return 0.0 if angle >= 90.0 else angle  # np.mod(-1e-17, 90) rounds to 90.0


def _paper_bandwidth(theta: np.ndarray, weights: np.ndarray, period: float) -> float:
    """Default kernel width in degrees: the one ``scipy.stats.gaussian_kde`` (Scott's rule)
    picks for the votes copied at ``-period``, 0 and ``+period``, as the paper's code
    does, with the circular variance of one copy so the width does not depend on where the
    period is cut."""
    w = weights / weights.sum()
    # circular variance of the angles: map the period onto the full circle and back
    r = float(np.clip(abs(np.sum(w * np.exp(1j * theta * (2 * np.pi / period)))), 1e-12, 1.0))
    var_one = -2.0 * math.log(r) * (period / (2 * np.pi)) ** 2
    # three equally weighted copies shifted by -period, 0, +period add 2/3 period^2
    sigma = math.sqrt(var_one + (2.0 / 3.0) * period ** 2)
    n_eff = 3.0 / np.sum(w ** 2)  # Kish's effective size of the tripled sample
    return float(np.degrees(sigma * n_eff ** -0.2))


def _signed(degrees: float) -> float:
    """An angle modulo 90 degrees, in (-45, 45]."""
    return float(degrees - 90.0 if degrees > 45.0 else degrees)


def rotate_z(mesh, degrees: float):
    """Rotate ``mesh`` in place about the z axis by ``degrees`` (counter-clockwise)."""
    if degrees == 0:
        return mesh
    import trimesh

    mesh.apply_transform(trimesh.transformations.rotation_matrix(np.radians(degrees),
                                                                  [0, 0, 1]))
    return mesh


def fit_to_volume(mesh, volume: float, mesh_volume: float | None = None) -> float:
    """Translate the bounding-box minimum to the origin, then scale uniformly so that the
    mesh encloses ``volume`` mm^3. Modifies ``mesh`` in place; returns the scale factor.

    ``mesh_volume`` replaces ``mesh.volume`` (used for open meshes).

    >>> import trimesh
    >>> cube = trimesh.creation.box(extents=(1, 1, 1))
    >>> fit_to_volume(cube, 8.0)
    2.0
    >>> cube.bounds.tolist()
    [[0.0, 0.0, 0.0], [2.0, 2.0, 2.0]]
    """
    if not (np.isfinite(volume) and volume > 0):
        raise MeshError(f"the target volume must be a positive number, got {volume}")
    current = float(mesh.volume if mesh_volume is None else mesh_volume)
    if not (np.isfinite(current) and current > 0):
        raise MeshError(f"the mesh encloses no volume (volume {current:.3g})")
    scale = float(np.cbrt(volume / current))
    # translate, then scale, as the paper's fit_mesh_to_volume does; the fitted BRICKS
    # meshes (minimum already at 0) give the published arrays this way (tests/test_mesh.py)
    vertices = (mesh.vertices - mesh.bounds[0]) * scale
    mesh.vertices = vertices
    return scale


# ---------------------------------------------------------------------------------------
# voxelization


def predicted_shape(bounds: np.ndarray, pitch=PITCH) -> tuple[int, int, int]:
    """Grid shape that :func:`voxelize_surface` will produce for a mesh with these bounds.

    Rounding is monotonic and the subdivided vertices stay inside the bounding box, whose
    extremes are original vertices, so the shape is exact and known before subdividing.

    >>> predicted_shape(np.array([[0, 0, 0], [24.0, 16.0, 19.2]]))
    (4, 3, 3)
    """
    bounds = np.asarray(bounds, dtype=np.float64)
    lo = np.round(bounds[0] / pitch)
    hi = np.round(bounds[1] / pitch)
    return tuple(int(s) for s in (hi - lo + 1))


def check_grid_size(shape, name: str = "the target") -> None:
    """Raise :class:`MeshError` if a grid of ``shape`` is beyond what a reader may allocate
    (:func:`legocp.limits.grid_problem`)."""
    problem = grid_problem(shape, f"{name}: voxelized")
    if problem:
        raise MeshError(f"{problem}; use a smaller --volume")


def voxelize_surface(vertices, faces, pitch=PITCH, max_iter: int = 10,
                     chunk: int = 1 << 21, progress=None) -> np.ndarray:
    """Voxels hit by a triangle surface, by subdividing and rounding.

    Every triangle with an edge longer than half the pitch is split into four, comparing
    edge ``k`` of ``(v0v1, v1v2, v2v0)`` with ``pitch[k] / 2``, until all edges are short
    enough; then every vertex is rounded to the grid, ``round(v / pitch)``. This is
    trimesh's old "subdivide" voxelizer with an anisotropic pitch, the method behind the
    BRICKS arrays.

    Parameters
    ----------
    vertices : (n, 3) float
    faces : (m, 3) int
    pitch : (3,) float
        Cell size in mm.
    max_iter : int
        Subdivision rounds of the original method (10). Raised to what the longest edge
        needs, so the surface never has gaps (the original dropped faces still too long).
    chunk : int
        Triangles are processed in groups that subdivide into about this many triangles,
        to bound memory. A midpoint depends only on its edge's two end points, so the
        result does not depend on the grouping.
    progress : callable, optional
        Called with a short message after each group.

    Returns
    -------
    (X, Y, Z) bool
        Tight grid: index 0 is the min of the rounded points.

    Raises
    ------
    MeshError
        If the subdivision would make more than :data:`MAX_SUBDIVIDED` triangles (very long
        thin triangles at a large volume).

    Notes
    -----
    A triangle whose longest edge is ``L`` times half the pitch becomes up to
    ``4 ** ceil(log2(L))`` triangles; the cost is linear in that total.
    """
    pitch = np.asarray(pitch, dtype=np.float64)
    max_edge = pitch / 2.0
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    # rounds each triangle needs at most (each round halves every edge), and its cost
    tri = v[f]
    longest = np.sqrt((np.diff(tri[:, [0, 1, 2, 0]], axis=1) ** 2).sum(axis=2)).max(axis=1)
    rounds = np.ceil(np.log2(np.maximum(longest / max_edge.min(), 1.0))).astype(np.int64)
    max_iter = max(max_iter, int(rounds.max()))
    cost = np.cumsum(4.0 ** rounds)
    if cost[-1] > MAX_SUBDIVIDED:
        raise MeshError(f"the subdivision would make about {cost[-1]:.3g} triangles (over "
                        f"{MAX_SUBDIVIDED:.3g}): the mesh has triangles up to "
                        f"{longest.max():.0f} mm long; remesh it or use a smaller volume")
    # contiguous groups of faces of about `chunk` subdivided triangles each
    cuts = np.searchsorted(cost, np.arange(chunk, cost[-1], chunk), side="right")
    groups = np.split(np.arange(len(f)), np.unique(cuts))
    points = []
    for g in groups:
        if len(g):
            points.append(_subdivide_round(v, f[g], pitch, max_edge, max_iter))
            if progress is not None:
                progress(f"subdivided {g[-1] + 1:,}/{len(f):,} triangles")
    hit = np.unique(np.concatenate(points), axis=0)
    hit -= hit.min(axis=0)
    grid = np.zeros(tuple(hit.max(axis=0) + 1), dtype=bool)
    grid[hit[:, 0], hit[:, 1], hit[:, 2]] = True
    return grid


def _subdivide_round(v, f, pitch, max_edge, max_iter) -> np.ndarray:
    """Unique rounded grid points of faces ``f`` after subdivision: (k, 3) int64."""
    import trimesh

    # compact to the vertices these faces use
    used, inverse = np.unique(f, return_inverse=True)
    v, f = v[used], inverse.reshape(-1, 3)
    points = []  # grid points of the faces that are done, one array per round
    for _ in range(max_iter + 1):
        tri = v[f]
        # same formula as the original, so faces exactly at the threshold split alike
        lengths = (np.diff(tri[:, [0, 1, 2, 0]], axis=1) ** 2).sum(axis=2) ** 0.5
        too_long = (lengths > max_edge).any(axis=1)
        done = np.unique(f[~too_long])
        if len(done):
            points.append(np.unique(np.round(v[done] / pitch).astype(np.int64), axis=0))
        if not too_long.any():
            break
        # keep only the vertices the remaining faces use, then split those faces
        used, inverse = np.unique(f[too_long], return_inverse=True)
        v, f = trimesh.remesh.subdivide(v[used], inverse.reshape(-1, 3))
    return np.unique(np.concatenate(points), axis=0)


def fill_solid(shell: np.ndarray) -> np.ndarray:
    """Shell plus every empty voxel not 6-connected to the outside
    (``scipy.ndimage.binary_fill_holes``), on the same grid."""
    from scipy import ndimage  # here: a solve of a voxel file imports this module too

    return ndimage.binary_fill_holes(shell)


def voxel_stats(solid: np.ndarray, shell: np.ndarray | None = None) -> dict:
    """The statistics of the BRICKS ``models.csv``.

    Parameters
    ----------
    solid : (X, Y, Z) bool
    shell : (X, Y, Z) bool, optional
        Surface voxels; ``outside`` is 0 without it.

    Returns
    -------
    dict
        ``voxels``: filled voxels. ``overhangs``: filled voxels at ``iz >= 1`` with an empty
        voxel somewhere below them in their column, looking only at ``iz >= 1``.
        ``unsupported``: filled voxels with no filled voxel directly above or below (outside
        the grid counts as empty). ``outside``: shell voxels. ``surface``: the BRICKS
        notebook's count, reproduced with its quirks: filled voxels at ``iz >= 1`` that lie
        on the grid's bounding box, or whose -x, -y, +y, -z or +z neighbour is empty, or
        whose +x neighbour is *filled* (the notebook tests ``voxels[ix+1, iy, iz]`` where
        ``== 0`` was surely meant). It matches the published column; treat it as
        informational.

    Examples
    --------
    >>> g = np.zeros((1, 1, 4), dtype=bool); g[0, 0, [0, 2, 3]] = True
    >>> s = voxel_stats(g)
    >>> s["voxels"], s["overhangs"], s["unsupported"]
    (3, 2, 1)
    """
    v = np.asarray(solid, dtype=bool)
    # outside the grid counts as empty: pad one empty layer on every side
    p = np.pad(v, 1)
    above = p[1:-1, 1:-1, 2:]
    below = p[1:-1, 1:-1, :-2]
    unsupported = int((v & ~above & ~below).sum())
    # overhangs: at iz >= 1, filled voxels after the first empty one of their column
    upper = v[:, :, 1:]
    seen_empty = np.logical_or.accumulate(~upper, axis=2)
    overhangs = int((upper & seen_empty).sum())
    # surface, as the notebook computes it (see the docstring)
    X, Y, Z = v.shape
    on_box = np.zeros_like(v)
    on_box[[0, -1], :, :] = on_box[:, [0, -1], :] = on_box[:, :, [0, -1]] = True
    c = p[1:-1, 1:-1, 1:-1]
    neighbour = (~p[:-2, 1:-1, 1:-1] | p[2:, 1:-1, 1:-1] | ~p[1:-1, :-2, 1:-1]
                 | ~p[1:-1, 2:, 1:-1] | ~below | ~above)
    surf = c & (on_box | neighbour)
    surface = int(surf[:, :, 1:].sum())
    return {
        "voxels": int(v.sum()),
        "overhangs": overhangs,
        "unsupported": unsupported,
        "outside": int(np.asarray(shell, dtype=bool).sum()) if shell is not None else 0,
        "surface": surface,
    }


def describe_stats(stats: dict) -> list[str]:
    """One line per statistic of :func:`voxel_stats`, saying what it counts, files first.

    >>> describe_stats({"voxels": 36, "outside": 34})[0]
    'voxels 36: solid voxels (the --out file: shell plus interior)'
    """
    order = ("voxels", "outside", "overhangs", "unsupported", "surface")
    return [f"{k} {stats[k]}: {STAT_MEANINGS[k]}" for k in order if k in stats]


# ---------------------------------------------------------------------------------------
# the whole pipeline


def mesh_to_voxels(mesh, volume: float, orient: bool = True, up: str = "z",
                   allow_open: bool = False, name: str = "the mesh",
                   pitch=PITCH, progress=None) -> Voxelization:
    """Voxelize a mesh as the BRICKS benchmark does.

    Parameters
    ----------
    mesh : trimesh.Trimesh or str or Path
        A mesh (copied, not modified) or a mesh file for :func:`load_mesh`.
    volume : float
        Target volume in mm^3 (0.7 litres is ``0.7e6``).
    orient : bool
        Rotate about z by minus :func:`orientation_angle`.
    up : {'x', 'y', 'z'}
        The mesh's up axis, turned to +z first.
    allow_open : bool
        Accept a surface that stays open after :func:`repair_mesh`. Its holes are capped
        with triangle fans (:func:`cap_boundaries`) and the closed result is voxelized as
        usual. If it is still not closed (non-manifold edges), the surface is voxelized and
        filled with ``binary_fill_holes`` (holes smaller than a voxel still give a solid),
        the scale coming from the filled voxel volume: scale to the convex hull's volume,
        voxelize, correct the scale by the cube root of target / filled volume, voxelize
        again.
    name : str
        Used in error messages.
    pitch : (3,) float
        Cell size in mm.
    progress : callable, optional
        Called with short messages during the subdivision.

    Returns
    -------
    Voxelization

    Raises
    ------
    MeshError
        Unusable mesh, or a grid over the size limit (checked from the bounding box before
        any subdivision).
    """
    if isinstance(mesh, (str, Path)):
        name = str(mesh)
        mesh = load_mesh(mesh)
    else:
        mesh = _build_mesh(mesh.vertices, mesh.faces, name=name)
    if not (np.isfinite(volume) and volume > 0):
        raise MeshError(f"the target volume must be a positive number, got {volume}")
    pitch = np.asarray(pitch, dtype=np.float64)
    mesh, repairs = repair_mesh(mesh, allow_open=allow_open, name=name)
    closed = bool(mesh.is_watertight)
    to_z_up(mesh, up)
    # the smallest turn that lines the dominant faces up: the mode in (-45, 45] degrees
    angle = _signed(orientation_angle(mesh)) if orient else 0.0
    rotate_z(mesh, -angle)
    if closed:
        scale = fit_to_volume(mesh, volume)
        shell = _checked_voxelize(mesh, pitch, name, progress)
        method = "closed"
    else:
        hull = float(mesh.convex_hull.volume)
        if not (np.isfinite(hull) and hull > 0):
            raise MeshError(f"{name}: the open surface spans no volume")
        scale = fit_to_volume(mesh, volume, mesh_volume=hull)
        shell = _checked_voxelize(mesh, pitch, name, progress)
        filled = float(fill_solid(shell).sum()) * float(np.prod(pitch))
        correction = float(np.cbrt(volume / filled))
        mesh.vertices = mesh.vertices * correction
        scale *= correction
        shell = _checked_voxelize(mesh, pitch, name, progress)
        method = "open"
        repairs = repairs + ["voxelized the open surface and filled it"]
    solid = fill_solid(shell)
    final_volume = float(mesh.volume) if closed else float(solid.sum() * np.prod(pitch))
    return Voxelization(solid=solid, shell=shell, angle=float(angle), scale=scale,
                        volume=final_volume, repairs=repairs, method=method)


def _checked_voxelize(mesh, pitch, name, progress=None):
    check_grid_size(predicted_shape(mesh.bounds, pitch), name=name)
    return voxelize_surface(mesh.vertices, mesh.faces, pitch, progress=progress)
