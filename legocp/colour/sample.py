"""Colours of a mesh's surface voxels, sampled from its texture or vertex colours.

:func:`mesh_colors` voxelizes a coloured mesh exactly as :func:`legocp.mesh.mesh_to_voxels`
does (same solid, same shell) and gives every voxel a colour:

1. The coloured mesh is read again with its visuals (trimesh, ``process=False`` so UVs and
   vertex colours stay aligned with the vertices), and put through the same transform the
   voxelization applied: :func:`legocp.mesh.to_z_up`, the turn about z by
   ``-Voxelization.angle``, the translation of the bounding-box minimum to the origin and
   the uniform scale ``Voxelization.scale``. The voxel of a point ``p`` (mm) is then
   ``round(p / PITCH)``, the rounding :func:`legocp.mesh.voxelize_surface` applies (the
   grid's minimum is 0 because the mesh's minimum is).
2. Points are sampled on the surface, area-uniformly, about ``samples`` per voxel face
   area of surface; each gets the colour of the texture at its interpolated UV (bilinear)
   or its interpolated vertex colour, or its face colour.
3. The colour of a voxel is the mean, in linear light, of the samples that fall in it:
   the average over what the voxel covers. Voxels that got no sample (interior voxels, and
   a few surface voxels hit only by the rounding of the subdivision) take the colour of the
   nearest voxel that did (``scipy.ndimage.distance_transform_edt``).

Inputs: OBJ with MTL and an image (``map_Kd``), glTF/GLB (base colour texture or factor,
vertex colours), PLY and OBJ with vertex colours. A mesh with no colour raises
:class:`MeshColourError`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import ndimage

from ..mesh import PITCH, MeshError, Voxelization, mesh_to_voxels, rotate_z, to_z_up

__all__ = ["MeshColourError", "ColoredMesh", "COLORED_MESH_SUFFIXES", "load_colored_mesh",
           "surface_samples", "mesh_colors"]

#: Mesh formats that can carry colour.
COLORED_MESH_SUFFIXES = (".obj", ".ply", ".glb", ".gltf", ".off")


class MeshColourError(MeshError):
    """A mesh whose colours cannot be read; the message is one line for the user."""


@dataclass
class ColoredMesh:
    """Triangles with a colour at any surface point.

    Exactly one of ``uv`` + ``image``, ``vertex_rgb`` or ``face_rgb`` is set (``image`` may
    come with a constant ``tint``).
    """

    vertices: np.ndarray            # (n, 3) float64
    faces: np.ndarray               # (m, 3) int64
    uv: np.ndarray | None = None    # (n, 2) float64
    image: np.ndarray | None = None  # (H, W, 3) uint8 sRGB, decoded per lookup
    vertex_rgb: np.ndarray | None = None  # (n, 3) float32, linear light
    face_rgb: np.ndarray | None = None    # (m, 3) float32, linear light

    def colors_at(self, face: np.ndarray, bary: np.ndarray) -> np.ndarray:
        """Linear-light RGB ``(k, 3) float32`` at points given by face and barycentrics."""
        tri = self.faces[face]
        if self.image is not None:
            uv = np.einsum("kj,kjc->kc", bary, self.uv[tri])
            return _bilinear(self.image, uv)
        if self.vertex_rgb is not None:
            return np.einsum("kj,kjc->kc", bary, self.vertex_rgb[tri]).astype(np.float32)
        return self.face_rgb[face]


def _to_linear(srgb: np.ndarray) -> np.ndarray:
    from .cie import srgb_to_linear

    return np.asarray(srgb_to_linear(np.clip(np.asarray(srgb, np.float64), 0, 1)),
                      dtype=np.float32)


def _to_srgb8(linear: np.ndarray) -> np.ndarray:
    from .cie import linear_to_srgb

    s = np.asarray(linear_to_srgb(np.clip(np.asarray(linear, np.float64), 0, 1)))
    return np.clip(np.rint(s * 255), 0, 255).astype(np.uint8)


_LINEAR_LUT: np.ndarray | None = None


def _linear_lut() -> np.ndarray:
    """``(256,) float32``: the linear-light value of each 8-bit sRGB level."""
    global _LINEAR_LUT
    if _LINEAR_LUT is None:
        _LINEAR_LUT = _to_linear(np.arange(256, dtype=np.float32) / 255.0)
    return _LINEAR_LUT


def _bilinear(image: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """Bilinear lookup, in linear light, of ``(k, 2)`` UVs (wrapped, v up) in an
    ``(H, W, 3)`` uint8 sRGB image.

    The image stays 8-bit: only the four texels around each sample are decoded (a
    256-entry table), so a 2048 x 2048 texture costs 12 MB instead of the 0.8 GB that
    decoding it whole in floating point took (bob: peak 909 MB for a 0.7 L solve)."""
    lut = _linear_lut()
    H, W, _ = image.shape
    u = np.mod(uv[:, 0], 1.0) * W - 0.5
    v = (1.0 - np.mod(uv[:, 1], 1.0)) * H - 0.5  # image row 0 is the top (v = 1)
    x0, y0 = np.floor(u).astype(np.int64), np.floor(v).astype(np.int64)
    fx, fy = (u - x0)[:, None].astype(np.float32), (v - y0)[:, None].astype(np.float32)
    x0, x1 = np.mod(x0, W), np.mod(x0 + 1, W)
    y0, y1 = np.clip(y0, 0, H - 1), np.clip(y0 + 1, 0, H - 1)
    top = lut[image[y0, x0]] * (1 - fx) + lut[image[y0, x1]] * fx
    bottom = lut[image[y1, x0]] * (1 - fx) + lut[image[y1, x1]] * fx
    return top * (1 - fy) + bottom * fy


def _image_array(img) -> np.ndarray:
    """``(H, W, 3) uint8`` sRGB of a texture (PIL image or array; floats taken as 0-1)."""
    a = np.asarray(img.convert("RGB") if hasattr(img, "convert") else img)
    if a.ndim == 2:
        a = np.repeat(a[:, :, None], 3, axis=2)
    a = a[:, :, :3]
    if a.dtype.kind == "f":
        a = np.rint(np.clip(a, 0, 1) * 255)
    return np.ascontiguousarray(a, dtype=np.uint8)


def load_colored_mesh(path) -> ColoredMesh:
    """Read a mesh with its colours (see the module docstring for the formats).

    Raises
    ------
    MeshColourError
        Unreadable file, no triangles, or no colour information.
    """
    import trimesh

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in COLORED_MESH_SUFFIXES:
        raise MeshColourError(f"{path}: colours are read from "
                              f"{', '.join(COLORED_MESH_SUFFIXES)} meshes, not {suffix!r}")
    if not path.is_file():
        raise MeshColourError(f"{path}: no such file")
    from ..limits import file_problem

    problem = file_problem(path)
    if problem:
        raise MeshColourError(problem)
    try:
        loaded = trimesh.load(path, process=False)
        if isinstance(loaded, trimesh.Scene):
            geoms = [g for g in loaded.dump() if isinstance(g, trimesh.Trimesh)]
            if not geoms:
                raise MeshColourError(f"{path}: the scene holds no triangle mesh")
            loaded = geoms[0] if len(geoms) == 1 else trimesh.util.concatenate(geoms)
    except MeshColourError:
        raise
    except Exception as exc:  # trimesh raises many types on corrupt files
        raise MeshColourError(f"{path}: not a readable {suffix} mesh "
                              f"({type(exc).__name__}: {exc})") from None
    # a file of points only loads as a PointCloud: no faces, no visual
    v = np.asarray(getattr(loaded, "vertices", np.empty((0, 3))), dtype=np.float64)
    f = np.asarray(getattr(loaded, "faces", np.empty((0, 3))), dtype=np.int64)
    if f.ndim != 2 or len(f) == 0 or v.ndim != 2 or len(v) == 0:
        raise MeshColourError(f"{path}: the mesh is empty (no triangle)")
    if f.min() < 0 or f.max() >= len(v) or not np.isfinite(v).all():
        raise MeshColourError(f"{path}: triangles refer to missing vertices, or vertices "
                              f"have NaN or infinite coordinates")
    visual = loaded.visual
    kind = getattr(visual, "kind", None)
    if kind == "texture":
        mat = visual.material
        image = getattr(mat, "image", None)
        if image is None:
            image = getattr(mat, "baseColorTexture", None)
        uv = getattr(visual, "uv", None)
        if image is not None and uv is not None and len(uv) == len(v):
            return ColoredMesh(v, f, uv=np.asarray(uv, np.float64), image=_image_array(image))
        main = getattr(mat, "main_color", None)
        if main is None:
            main = getattr(mat, "baseColorFactor", None)
        if main is not None:
            rgb = _to_linear(np.asarray(main, np.float32)[:3] / 255.0)
            return ColoredMesh(v, f, face_rgb=np.broadcast_to(rgb, (len(f), 3)).copy())
    elif kind == "vertex":
        rgb = np.asarray(visual.vertex_colors)[:, :3].astype(np.float32) / 255.0
        return ColoredMesh(v, f, vertex_rgb=_to_linear(rgb))
    elif kind == "face":
        rgb = np.asarray(visual.face_colors)[:, :3].astype(np.float32) / 255.0
        return ColoredMesh(v, f, face_rgb=_to_linear(rgb))
    raise MeshColourError(f"{path}: the mesh has no colours (no texture, vertex or face "
                          "colours)")


def surface_samples(vertices: np.ndarray, faces: np.ndarray, count: int,
                    seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``count`` area-uniform random points: ``(points (k, 3), face (k,), bary (k, 3))``.

    Faces are drawn by area (``rng.choice``), points uniformly in each by the square-root
    rule for barycentric coordinates.
    """
    rng = np.random.default_rng(seed)
    tri = vertices[faces]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    total = area.sum()
    if not total > 0:
        raise MeshColourError("the mesh has no surface area")
    face = rng.choice(len(faces), size=int(count), p=area / total)
    r1, r2 = np.sqrt(rng.random(int(count))), rng.random(int(count))
    bary = np.column_stack([1 - r1, r1 * (1 - r2), r1 * r2])
    points = np.einsum("kj,kjc->kc", bary, tri[face])
    return points, face, bary


def _transform_like(vertices: np.ndarray, faces: np.ndarray, vox: Voxelization,
                    up: str) -> np.ndarray:
    """``vertices`` moved as :func:`legocp.mesh.mesh_to_voxels` moved the mesh of ``vox``."""
    import trimesh

    m = trimesh.Trimesh(vertices, faces, process=False)
    to_z_up(m, up)
    rotate_z(m, -vox.angle)
    used = np.unique(faces)
    v = np.asarray(m.vertices)
    return (v - v[used].min(axis=0)) * vox.scale


def mesh_colors(path, volume: float, *, orient: bool = True, up: str = "z",
                allow_open: bool = False, samples: float = 24.0, seed: int = 0,
                pitch=PITCH, progress=None) -> tuple[Voxelization, np.ndarray, dict]:
    """Voxelize a coloured mesh and colour its voxels.

    Parameters
    ----------
    path : path-like
        The mesh (see :func:`load_colored_mesh`).
    volume : float
        Target volume in mm^3, as for :func:`legocp.mesh.mesh_to_voxels`.
    orient, up, allow_open, pitch, progress
        As for :func:`legocp.mesh.mesh_to_voxels`.
    samples : float
        Surface samples per ``pitch[0] * pitch[1]`` of surface area (about per voxel face).
    seed : int
        Seed of the sample positions.

    Returns
    -------
    vox : Voxelization
    rgb : (X, Y, Z, 3) uint8
        sRGB per voxel of ``vox.solid``'s grid (zero outside the solid).
    info : dict
        ``samples``, ``sampled_voxels`` and ``in_shell`` (the share of samples whose
        voxel is in the shell: 1.0 when the transform matches the voxelization).
    """
    path = Path(path)
    colored = load_colored_mesh(path)
    from ..mesh import MESH_SUFFIXES

    # legocp.mesh reads OBJ/PLY/STL/OFF itself (so a layout's source record re-creates the
    # same voxels); glTF geometry is handed over as triangles, voxelized the same way
    if path.suffix.lower() in MESH_SUFFIXES:
        source = path
    else:
        import trimesh

        source = trimesh.Trimesh(colored.vertices, colored.faces, process=False)
    vox = mesh_to_voxels(source, volume, orient=orient, up=up, allow_open=allow_open,
                         name=str(path), pitch=pitch, progress=progress)
    pitch = np.asarray(pitch, dtype=np.float64)
    verts = _transform_like(colored.vertices, colored.faces, vox, up)
    tri = verts[colored.faces]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]),
                                axis=1).sum()
    count = int(np.clip(area / (pitch[0] * pitch[1]) * samples, 1000, 4_000_000))
    points, face, bary = surface_samples(verts, colored.faces, count, seed=seed)
    colours = colored.colors_at(face, bary)
    cell = np.rint(points / pitch).astype(np.int64)
    shape = np.array(vox.solid.shape)
    inside = np.all((cell >= 0) & (cell < shape), axis=1)
    flat = np.ravel_multi_index(cell[inside].T, vox.solid.shape)
    n_cells = int(np.prod(shape))
    hits = np.bincount(flat, minlength=n_cells)
    sums = np.stack([np.bincount(flat, weights=colours[inside, k], minlength=n_cells)
                     for k in range(3)], axis=1)
    has = (hits > 0).reshape(vox.solid.shape)
    mean = np.zeros((n_cells, 3), np.float32)
    mean[hits > 0] = sums[hits > 0] / hits[hits > 0, None]
    mean = mean.reshape(tuple(shape) + (3,))
    if has.any():
        # every voxel without a sample takes the colour of the nearest voxel with one
        _, idx = ndimage.distance_transform_edt(~has, return_indices=True)
        mean = mean[idx[0], idx[1], idx[2]]
    rgb = _to_srgb8(mean)
    rgb[~vox.solid] = 0
    info = {"samples": count, "sampled_voxels": int(has.sum()),
            "in_shell": float(vox.shell[has].mean()) if has.any() else 0.0,
            "inside_grid": float(inside.mean())}
    return vox, rgb, info
