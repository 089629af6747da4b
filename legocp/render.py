"""Pictures of a layout: a shaded 3-D view of the model and per-layer building steps.

The renderer is a small orthographic z-buffer rasteriser in numpy. Only *visible faces*
are drawn: faces of brick cells whose neighbour cell is empty and that face the camera,
a few per cent of all cell faces for a solid model. In an orthographic view every face of
one orientation projects to the same parallelogram, so the pixels each face covers are
found for thousands of faces at once (pixel centres inside the parallelogram, in face
coordinates), and ``np.minimum.at`` over keys ``depth << 32 | face`` keeps the nearest
face of each pixel. Brick outlines are drawn in image space where the brick or the face
orientation changes from one pixel to the next, so they follow the bricks, not the voxel
grid. The image is rendered at ``supersample`` times the size and averaged down.

Colours follow the paper's Figure 8: the main (largest) component neutral grey, detached
components red. Layer pictures draw the bricks of one layer over a faded copy of the
layer below, all from one camera, so they can be paged through as instructions.

Examples
--------
>>> import numpy as np
>>> from legocp.layout import Layout
>>> lay = Layout.from_bricks((4, 2, 2), [[0, 0, 0, 4, 2], [1, 0, 1, 2, 2], [3, 0, 1, 1, 1]])
>>> img = render_model(lay, size=(80, 60))
>>> img.shape, img.dtype, bool((img < 250).any())
((60, 80, 3), dtype('uint8'), True)
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .arrays import unique
from .graphs import component_ranks
from .layout import Layout, expand_cells
from .text import plural

__all__ = [
    "DEFAULT_SIZE",
    "BRICK_ASPECT",
    "MAIN_RGB",
    "SECONDARY_RGB",
    "NEW_RGB",
    "Camera",
    "visible_faces",
    "rasterize",
    "render_model",
    "render_layers",
    "render_steps",
    "parse_size",
]

#: Default picture size (width, height) in pixels.
DEFAULT_SIZE = (1200, 900)
#: Height of a brick layer in stud pitches (9.6 mm / 8 mm).
BRICK_ASPECT = 1.2
#: Colour of the main component (neutral grey).
MAIN_RGB = (0.78, 0.78, 0.76)
#: Colour of detached (secondary) components.
SECONDARY_RGB = (0.86, 0.10, 0.08)
#: Colour of a layer picture's new bricks.
NEW_RGB = (0.98, 0.76, 0.18)
#: The faded layer below in layer pictures: its colour mixed this much with white.
FADE = 0.65
BACKGROUND_RGB = (1.0, 1.0, 1.0)
#: Outline colour = face colour times this.
OUTLINE = 0.30
#: Outline colour against the background.
OUTLINE_RGB = (0.25, 0.25, 0.25)

# The 6 face directions: (axis, sign). Index d is used throughout.
_DIRECTIONS = ((0, 1), (0, -1), (1, 1), (1, -1), (2, 1), (2, -1))
_KEY_FACE_BITS = 32
_MAX_CANDIDATES = 1 << 21  # pixel candidates per vectorised batch (about 16 MB an array)


@dataclass(frozen=True)
class Camera:
    """An orthographic camera looking at the model from ``azimuth`` and ``elevation``
    (degrees, as in matplotlib: azimuth about z from +x, elevation above the xy plane).

    World coordinates are voxel units with z scaled by :data:`BRICK_ASPECT`.
    """

    azimuth: float = -120.0
    elevation: float = 30.0

    def axes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(right, up, towards_camera)``: an orthonormal right-handed screen basis."""
        az, el = np.radians(self.azimuth), np.radians(self.elevation)
        toward = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
        right = np.array([-np.sin(az), np.cos(az), 0.0])
        up = np.cross(toward, right)
        return right, up, toward

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Screen ``(u, v)`` (v up) and depth (larger is farther) of ``(n, 3)`` points."""
        right, up, toward = self.axes()
        p = np.asarray(points, dtype=np.float64)
        return np.column_stack([p @ right, p @ up]), -(p @ toward)


def parse_size(text: str) -> tuple[int, int]:
    """``'WxH'`` -> ``(W, H)``; raises ValueError unless both are in 16..8192.

    >>> parse_size("640x480")
    (640, 480)
    """
    parts = text.lower().replace("*", "x").split("x")
    try:
        w, h = (int(p) for p in parts)
    except ValueError:
        raise ValueError(f"size must be WIDTHxHEIGHT, e.g. 1200x900, got {text!r}") from None
    if not (16 <= w <= 8192 and 16 <= h <= 8192):
        raise ValueError(f"size {w}x{h} out of range: each side 16 to 8192 pixels")
    return w, h


def visible_faces(filled: np.ndarray, directions=range(6)) -> tuple[np.ndarray, np.ndarray]:
    """Cell faces whose neighbour cell is empty (outside the grid counts as empty).

    Parameters
    ----------
    filled : (X, Y, Z) bool array
    directions : iterable of int
        Indices into ``+x, -x, +y, -y, +z, -z``.

    Returns
    -------
    cells : (m, 3) int64 array
        The cell of each face.
    direction : (m,) int8 array

    Examples
    --------
    >>> g = np.zeros((2, 1, 1), dtype=bool); g[:] = True
    >>> cells, d = visible_faces(g)
    >>> len(d), np.bincount(d).tolist()  # a 2x1x1 box: 10 faces, none between the cells
    (10, [1, 1, 2, 2, 2, 2])
    """
    filled = np.asarray(filled, dtype=bool)
    padded = np.pad(filled, 1)
    inner = (slice(1, -1),) * 3
    cells, dirs = [], []
    for d in directions:
        axis, sign = _DIRECTIONS[d]
        nb = [slice(1, -1)] * 3
        nb[axis] = slice(1 + sign, padded.shape[axis] - 1 + sign)
        face = padded[inner] & ~padded[tuple(nb)]
        c = np.argwhere(face)
        cells.append(c)
        dirs.append(np.full(len(c), d, dtype=np.int8))
    if not cells:
        return np.zeros((0, 3), np.int64), np.zeros(0, np.int8)
    return np.concatenate(cells).astype(np.int64), np.concatenate(dirs)


def _face_geometry(d: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Corner offset of the face's origin from its cell corner, and its two edges (x, y, z
    in voxel units)."""
    axis, sign = _DIRECTIONS[d]
    origin = np.zeros(3)
    origin[axis] = 1.0 if sign > 0 else 0.0
    e1, e2 = np.zeros(3), np.zeros(3)
    a, b = [k for k in range(3) if k != axis]
    e1[a], e2[b] = 1.0, 1.0
    return origin, e1, e2


@dataclass(frozen=True)
class _Frame:
    """Pixel frame: screen (u, v) -> pixel (column, row) = ((u - u0) s, (v0 - v) s)."""

    u0: float
    v0: float
    scale: float
    width: int
    height: int
    d_lo: float
    d_hi: float


def _fit(camera: Camera, points: np.ndarray, width: int, height: int,
         margin: float = 0.04) -> _Frame:
    """The frame that fits the world ``(n, 3)`` points in the picture, centred."""
    uv, depth = camera.project(points)
    span = np.maximum(uv.max(axis=0) - uv.min(axis=0), 1e-9)
    scale = min(width * (1 - 2 * margin) / span[0], height * (1 - 2 * margin) / span[1])
    centre = (uv.max(axis=0) + uv.min(axis=0)) / 2
    return _Frame(u0=centre[0] - width / 2 / scale, v0=centre[1] + height / 2 / scale,
                  scale=scale, width=width, height=height,
                  d_lo=float(depth.min()) - 1.0, d_hi=float(depth.max()) + 1.0)


def _cell_corners(cells: np.ndarray, z_values=None) -> np.ndarray:
    """World coordinates of the 8 corners of each ``(m, 3)`` cell, deduplicated; with
    ``z_values``, the 4 corners of each cell's column at each of those heights instead."""
    c = unique(np.asarray(cells, dtype=np.int64), axis=0)
    if z_values is None:
        steps = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)])
        pts = (c[:, None, :] + steps[None]).reshape(-1, 3)
    else:
        steps = np.array([[i, j] for i in (0, 1) for j in (0, 1)])
        xy = unique((c[:, None, :2] + steps[None]).reshape(-1, 2), axis=0)
        pts = np.concatenate([np.column_stack([xy, np.full(len(xy), z)]) for z in z_values])
    pts = unique(pts, axis=0).astype(np.float64)
    pts[:, 2] *= BRICK_ASPECT
    return pts


def rasterize(cells: np.ndarray, direction: np.ndarray, camera: Camera, frame: _Frame,
              z_shift: float = 0.0) -> np.ndarray:
    """The nearest face at each pixel centre: ``(height, width) int64``, -1 for none.

    Parameters
    ----------
    cells, direction
        Faces as returned by :func:`visible_faces`; faces turned away from the camera are
        skipped.
    camera, frame
        The view and its pixel frame (see :func:`_fit`).
    z_shift : float
        Added to every cell's z (in layers) before projection.

    Notes
    -----
    O(faces x pixels per face) in batches of about two million pixel candidates; a pixel
    belongs to a face when its centre lies in the face's half-open parallelogram, so faces
    that share an edge never share a pixel and leave no crack between them.
    """
    W, H = frame.width, frame.height
    best = np.full(W * H, np.iinfo(np.int64).max, dtype=np.int64)
    _rasterize_keys(best, cells, direction, camera, frame, z_shift)
    face = best & ((1 << _KEY_FACE_BITS) - 1)
    face[best == np.iinfo(np.int64).max] = -1
    return face.reshape(H, W)


def _rasterize_keys(best: np.ndarray, cells: np.ndarray, direction: np.ndarray,
                    camera: Camera, frame: _Frame, z_shift: float = 0.0,
                    first_id: int = 0) -> None:
    """Lower ``best`` (``(H * W,) int64`` keys ``depth << 32 | face``) by the faces given;
    face ``i`` gets the id ``first_id + i``. Keys from earlier calls stay comparable (the
    depth scale comes from the frame), so faces can be added to a picture step by step."""
    W, H = frame.width, frame.height
    right, up, toward = camera.axes()
    scale_z = np.array([1.0, 1.0, BRICK_ASPECT])
    to_px = np.array([[frame.scale, 0.0], [0.0, -frame.scale]])
    depth_levels = float((1 << 30) - 1) / max(frame.d_hi - frame.d_lo, 1e-9)
    for d in unique(direction).tolist():
        axis, sign = _DIRECTIONS[d]
        normal = np.zeros(3)
        normal[axis] = sign
        if normal @ toward <= 1e-9:
            continue  # turned away from the camera, or seen edge-on
        ids = np.flatnonzero(direction == d)
        origin, e1, e2 = _face_geometry(d)
        # Projected edges in pixels, and the map from pixel offsets to face coordinates.
        E = np.column_stack([to_px @ np.array([(e * scale_z) @ right, (e * scale_z) @ up])
                             for e in (e1, e2)])
        if abs(np.linalg.det(E)) < 1e-12:
            continue
        inv = np.linalg.inv(E)
        dE1, dE2 = -((e1 * scale_z) @ toward), -((e2 * scale_z) @ toward)
        box = np.array([[0.0, 0.0], E[:, 0], E[:, 1], E[:, 0] + E[:, 1]])
        lo, hi = box.min(axis=0), box.max(axis=0)
        kx, ky = (np.ceil(hi - lo).astype(int) + 1).tolist()
        ox, oy = np.meshgrid(np.arange(kx), np.arange(ky), indexing="ij")
        ox, oy = ox.ravel(), oy.ravel()
        per_batch = max(1, _MAX_CANDIDATES // (kx * ky))
        for start in range(0, len(ids), per_batch):
            fid = ids[start:start + per_batch]
            corner = (cells[fid] + origin + [0.0, 0.0, z_shift]) * scale_z
            uv, depth0 = camera.project(corner)
            P = np.column_stack([(uv[:, 0] - frame.u0) * frame.scale,
                                 (frame.v0 - uv[:, 1]) * frame.scale])
            first = np.ceil(P + lo - 0.5).astype(np.int64)  # first pixel centre in the box
            col = first[:, :1] + ox
            row = first[:, 1:] + oy
            # Face coordinates (a, b) of each candidate pixel centre.
            dx, dy = col + 0.5 - P[:, :1], row + 0.5 - P[:, 1:]
            a = inv[0, 0] * dx + inv[0, 1] * dy
            b = inv[1, 0] * dx + inv[1, 1] * dy
            inside = ((a >= 0) & (a < 1) & (b >= 0) & (b < 1)
                      & (col >= 0) & (col < W) & (row >= 0) & (row < H))
            depth = depth0[:, None] + a * dE1 + b * dE2
            q = np.clip((depth[inside] - frame.d_lo) * depth_levels, 0, (1 << 30) - 1
                        ).astype(np.int64)
            key = (q << _KEY_FACE_BITS) | np.broadcast_to(fid[:, None] + first_id,
                                                          inside.shape)[inside]
            np.minimum.at(best, row[inside] * W + col[inside], key)


def _shades(camera: Camera) -> np.ndarray:
    """Brightness of each of the 6 face directions: ambient plus Lambert from a light above
    and to the left of the camera."""
    right, up, toward = camera.axes()
    light = 0.55 * toward + 0.75 * np.array([0.0, 0.0, 1.0]) - 0.35 * right
    light /= np.linalg.norm(light)
    normals = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]],
                       dtype=np.float64)
    return 0.38 + 0.62 * np.clip(normals @ light, 0.0, None)


def _shade_image(face: np.ndarray, face_brick: np.ndarray, direction: np.ndarray,
                 brick_rgb: np.ndarray, brick_fade: np.ndarray, camera: Camera,
                 stud_px: float) -> np.ndarray:
    """Colour the face buffer: shaded faces, outlines where brick or orientation changes,
    then each brick mixed with white by its ``brick_fade``.

    ``stud_px`` is the size of a stud in final pixels: below about 6 the outlines get
    thinner and lighter, so a model of tiny bricks does not drown in its lines.
    """
    H, W = face.shape
    hit = face >= 0
    f = face[hit]
    brick = face_brick[f]
    # Outlines: a label per pixel (brick and face orientation), edges where it changes;
    # both pixels of a change are marked, so lines stay visible after downsampling.
    label = np.full((H, W), -1, dtype=np.int64)
    label[hit] = brick.astype(np.int64) * 6 + direction[f]
    edge = np.zeros((H, W), dtype=bool)
    dx = label[:, 1:] != label[:, :-1]
    dy = label[1:, :] != label[:-1, :]
    edge[:, 1:] |= dx
    edge[1:, :] |= dy
    if stud_px >= 6:
        edge[:, :-1] |= dx
        edge[:-1, :] |= dy
    shade = _shades(camera)[direction[f]].astype(np.float32)
    strength = np.float32(np.clip((stud_px - 1.0) / 6.0, 0.3, 1.0))
    on_edge = edge[hit]
    shade[on_edge] = shade[on_edge] * (1 - strength) + OUTLINE * strength
    fade = brick_fade[brick][:, None]
    img = np.empty((H, W, 3), dtype=np.float32)
    img[:] = BACKGROUND_RGB
    img[hit] = (brick_rgb[brick] * shade[:, None]) * (1 - fade) + fade
    img[edge & ~hit] = OUTLINE_RGB
    return img


def _downsample(img: np.ndarray, k: int) -> np.ndarray:
    """Average ``k`` x ``k`` pixel blocks (sums of strided views: faster than a mean over
    a reshaped axis)."""
    if k == 1:
        return img
    out = np.zeros((img.shape[0] // k, img.shape[1] // k, img.shape[2]), dtype=np.float32)
    for i in range(k):
        for j in range(k):
            out += img[i::k, j::k]
    out *= 1.0 / (k * k)
    return out


def _render(owner: np.ndarray, brick_rgb: np.ndarray, brick_fade: np.ndarray,
            camera: Camera, frame: _Frame, supersample: int, z_shift: float = 0.0,
            faces=None) -> np.ndarray:
    """The ``(height, width, 3) float32`` picture of the bricks of ``owner`` in ``frame``.

    Only the part of the frame that the model covers is rasterised (a crop aligned to
    the supersampling blocks, with a margin for the outlines), then pasted on the
    background: a layer picture costs what its layer covers, not the whole frame.
    """
    cells, direction = visible_faces(owner >= 0) if faces is None else faces
    k = supersample
    out = np.empty((frame.height // k, frame.width // k, 3), dtype=np.float32)
    out[:] = BACKGROUND_RGB
    if len(cells) == 0:
        return out
    corners = _cell_corners(cells) + [0.0, 0.0, z_shift * BRICK_ASPECT]
    uv, _ = camera.project(corners)
    col = (uv[:, 0] - frame.u0) * frame.scale
    row = (frame.v0 - uv[:, 1]) * frame.scale
    c0, r0 = (max(0, (int(np.floor(v.min())) - 2) // k * k) for v in (col, row))
    c1 = min(frame.width, -(-(int(np.ceil(col.max())) + 3) // k) * k)
    r1 = min(frame.height, -(-(int(np.ceil(row.max())) + 3) // k) * k)
    if c1 <= c0 or r1 <= r0:
        return out
    crop = _Frame(u0=frame.u0 + c0 / frame.scale, v0=frame.v0 - r0 / frame.scale,
                  scale=frame.scale, width=c1 - c0, height=r1 - r0, d_lo=frame.d_lo,
                  d_hi=frame.d_hi)
    face = rasterize(cells, direction, camera, crop, z_shift)
    face_brick = owner[cells[:, 0], cells[:, 1], cells[:, 2]]
    img = _shade_image(face, face_brick, direction, brick_rgb, brick_fade, camera,
                       stud_px=frame.scale / k)
    out[r0 // k:r1 // k, c0 // k:c1 // k] = _downsample(img, k)
    return out


def _component_rgb(layout: Layout, highlight: bool, main=MAIN_RGB) -> np.ndarray:
    """``(n, 3) float32`` colour per brick: ``main``, detached components red."""
    rgb = np.empty((layout.n_bricks, 3), dtype=np.float32)
    rgb[:] = main
    if highlight and layout.n_bricks:
        rgb[component_ranks(layout) > 0] = SECONDARY_RGB
    return rgb


def _caption(img: np.ndarray, caption: str) -> np.ndarray:
    """``img`` ((H, W, 3) uint8) with ``caption`` written at its top left, in dark grey,
    by Pillow (its own scalable sans font, anti-aliased by FreeType)."""
    from PIL import Image, ImageDraw, ImageFont

    H, W, _ = img.shape
    fontsize = max(7.0, min(14.0, H / 60))  # points, at 100 pixels an inch
    pixels = fontsize * 100 / 72
    strip = min(H, int(np.ceil(pixels * 1.8)) + 4)
    picture = Image.fromarray(img)
    ImageDraw.Draw(picture).text((min(0.012 * W, 8), strip / 2), caption, fill=(38, 38, 38),
                                 font=ImageFont.load_default(size=pixels), anchor="lm")
    return np.asarray(picture)


def _to_png(img: np.ndarray, path, caption: str | None) -> np.ndarray:
    """Add ``caption``, write ``img`` ((H, W, 3) float in [0, 1]) as PNG atomically when
    ``path`` is given, and return it as ``uint8``."""
    out = (np.clip(img, 0, 1) * 255 + 0.5).astype(np.uint8)
    if caption and out.shape[1] >= 240 and out.shape[0] >= 120:  # no room on thumbnails
        out = _caption(out, caption)
    if path is not None:
        from PIL import Image

        buf = io.BytesIO()
        Image.fromarray(out).save(buf, format="PNG")
        _atomic_write_bytes(path, buf.getvalue())
    return out


def _atomic_write_bytes(path, data: bytes) -> None:
    # legocp.outputs: the one atomic writer, so a PNG gets the mode of every other output
    from .outputs import write_bytes

    write_bytes(path, data)


def _brick_rgb(layout: Layout, brick_rgb) -> np.ndarray:
    """``brick_rgb`` as an ``(n, 3) float32`` array in [0, 1].

    Accepts floats in [0, 1] or integers 0..255 (a ``uint8`` array, or any integer array),
    one row per brick, or a single colour for every brick.
    """
    rgb = np.asarray(brick_rgb)
    scale = 255.0 if rgb.dtype.kind in "ui" else 1.0
    rgb = rgb.astype(np.float32) / np.float32(scale)
    if rgb.shape == (3,):
        rgb = np.broadcast_to(rgb, (layout.n_bricks, 3))
    if rgb.shape != (layout.n_bricks, 3):
        raise ValueError(f"brick_rgb must have shape ({layout.n_bricks}, 3), one RGB per "
                         f"brick, got {rgb.shape}")
    if not np.isfinite(rgb).all() or rgb.min() < 0 or rgb.max() > 1:
        raise ValueError("brick_rgb values must be floats in [0, 1] or integers 0..255")
    return np.ascontiguousarray(rgb, dtype=np.float32)


def _check(layout: Layout, size, supersample: int) -> tuple[int, int]:
    if layout.n_bricks == 0:
        raise ValueError("nothing to render: the layout has no bricks")
    w, h = (int(s) for s in size)
    if not (16 <= w <= 8192 and 16 <= h <= 8192):
        raise ValueError(f"picture size {w}x{h} out of range: each side 16 to 8192 pixels")
    if supersample not in (1, 2, 3, 4):
        raise ValueError(f"supersample must be 1 to 4, got {supersample}")
    return w, h


def render_model(layout: Layout, path=None, *, size=DEFAULT_SIZE, azimuth: float = -120.0,
                 elevation: float = 30.0, highlight: bool = True, supersample: int = 2,
                 caption: bool | str = True, brick_rgb=None) -> np.ndarray:
    """A shaded 3-D picture of the whole model, detached components in red.

    Parameters
    ----------
    layout : Layout
    path : path-like, optional
        Write the picture here as PNG (atomically).
    size : (width, height)
        In pixels.
    azimuth, elevation : float
        The view, in degrees (see :class:`Camera`).
    highlight : bool
        Colour secondary components :data:`SECONDARY_RGB` (else all :data:`MAIN_RGB`).
    supersample : int
        Render at this many times the size and average down (anti-aliasing).
    caption : bool or str
        A line of text at the top left: ``True`` for brick and component counts.
    brick_rgb : (n, 3) array, optional
        A colour per brick (floats in [0, 1] or integers 0..255), e.g. the bricks' LEGO
        colours or a heatmap; replaces the component colours (``highlight`` is then
        ignored, and the caption does not mention red).

    Returns
    -------
    (height, width, 3) uint8 array

    Notes
    -----
    Time grows with the number of visible faces and of pixels, not with the volume:
    about 1.3 s at 1200 x 900 for a BRICKS high-resolution model (125,000 voxels, 25,000
    bricks; ``experiments/bench_render.py``).
    """
    w, h = _check(layout, size, supersample)
    camera = Camera(azimuth, elevation)
    owner = layout.owner
    faces = visible_faces(owner >= 0)
    frame = _fit(camera, _cell_corners(faces[0]), w * supersample, h * supersample)
    if brick_rgb is not None:
        rgb = _brick_rgb(layout, brick_rgb)
        highlight = False
    else:
        rgb = _component_rgb(layout, highlight)
    img = _render(owner, rgb, np.zeros(layout.n_bricks, np.float32), camera, frame,
                  supersample, faces=faces)
    if caption is True:
        ranks = component_ranks(layout)
        n_comp = int(ranks.max()) + 1
        detached = int((ranks > 0).sum())
        caption = f"{layout.n_bricks} bricks, {n_comp} component{'s' * (n_comp != 1)}"
        if n_comp > 1 and highlight:
            caption += f" ({detached} brick{'s' * (detached != 1)} detached, red)"
    return _to_png(img, path, caption or None)


def render_layers(layout: Layout, folder, *, size=DEFAULT_SIZE, azimuth: float = -120.0,
                  elevation: float = 55.0, highlight: bool = True, supersample: int = 2,
                  prefix: str = "layer_", brick_rgb=None) -> list[Path]:
    """One instruction picture per non-empty layer: its bricks over the faded layer below.

    Every picture uses the same camera and frame (the model's footprint, two layers
    high), so the pictures line up when paged through. New bricks are
    :data:`NEW_RGB`, those of detached components :data:`SECONDARY_RGB`; the layer below
    is mixed with white by :data:`FADE`. With ``brick_rgb`` (an ``(n, 3)`` colour per brick,
    see :func:`render_model`) every brick is drawn in its own colour instead, the layer
    below faded the same way.

    Returns
    -------
    list of Path
        ``folder / f"{prefix}{z:03d}.png"`` for each non-empty layer z, bottom up.
    """
    w, h = _check(layout, size, supersample)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    camera = Camera(azimuth, elevation)
    owner = layout.owner
    frame = _fit(camera, _cell_corners(np.argwhere(owner >= 0), z_values=(0.0, 2.0)),
                 w * supersample, h * supersample)
    if brick_rgb is not None:
        new_rgb = old_rgb = _brick_rgb(layout, brick_rgb)
    else:
        new_rgb = _component_rgb(layout, highlight, main=NEW_RGB)
        old_rgb = np.broadcast_to(np.asarray(MAIN_RGB, np.float32), new_rgb.shape)
    z_all = layout.bricks[:, 2]
    layers = unique(z_all).tolist()
    written = []
    for z in layers:
        below = max(z - 1, 0)
        old = z_all < z
        rgb = np.where(old[:, None], old_rgb, new_rgb)
        fade = np.where(old, np.float32(FADE), np.float32(0.0))
        # Layer z sits in the frame's upper layer (z shift 1 when it is alone).
        img = _render(owner[:, :, below:z + 1], rgb, fade, camera, frame, supersample,
                      z_shift=1.0 if z == 0 else 0.0)
        n_new = int((z_all == z).sum())
        path = folder / f"{prefix}{z:03d}.png"
        # 0-based like the file name and the layout rows' z (layers 0 to the top one)
        _to_png(img, path, f"layer {z} of 0-{layers[-1]}: {plural(n_new, 'new brick')}")
        written.append(path)
    return written


def _open_faces(filled: np.ndarray, cells: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The faces of ``cells`` (``(m, 3)``, filled in ``filled``) whose neighbour is empty or
    outside the grid: ``(cells, direction)`` as :func:`visible_faces` returns them."""
    shape = np.array(filled.shape)
    out_c, out_d = [], []
    for d, (axis, sign) in enumerate(_DIRECTIONS):
        nb = cells.copy()
        nb[:, axis] += sign
        inside = (nb[:, axis] >= 0) & (nb[:, axis] < shape[axis])
        open_ = ~inside
        open_[inside] = ~filled[nb[inside, 0], nb[inside, 1], nb[inside, 2]]
        out_c.append(cells[open_])
        out_d.append(np.full(int(open_.sum()), d, dtype=np.int8))
    return np.concatenate(out_c), np.concatenate(out_d)


def render_steps(layout: Layout, steps, *, size=(640, 480), azimuth: float = -120.0,
                 elevation: float = 35.0, supersample: int = 2, brick_rgb=None,
                 fade: float = 0.55):
    """One picture per building step: the model so far, the step's new bricks highlighted.

    Parameters
    ----------
    layout : Layout
    steps : list of (k,) int arrays
        Brick rows of each step, in building order, each brick in one step. Each step
        must be buildable on the ones before: no brick of a later step lies below or in
        front of it in a way that the camera would see through (true for layers bottom
        up, and for sub-steps of one layer).
    size, azimuth, elevation, supersample
        As for :func:`render_model`; every picture uses one camera and the frame of the
        finished model, so the pictures line up when paged through. ``elevation`` must be
        positive (the camera above the model).
    brick_rgb : (n, 3) array, optional
        The bricks' colours; default :data:`NEW_RGB` for new bricks, :data:`MAIN_RGB` for
        earlier ones. Earlier bricks are mixed with white by ``fade``, so the new ones
        stand out in their own colours.

    Yields
    ------
    (height, width, 3) uint8 array
        One per step, in order.

    Notes
    -----
    Incremental: one z-buffer of the whole frame is kept from step to step and only the
    open faces of the new bricks are rasterised into it. A face that a new brick covers
    needs no removal: every ray to it passes through the new brick, whose faces are nearer
    (the camera is above, and the bricks stand on the ones before). A step then costs its
    own faces plus one shading pass over the picture, not the model so far.
    """
    w, h = _check(layout, size, supersample)
    if not elevation > 0:
        raise ValueError(f"step pictures need a camera above the model, got elevation "
                         f"{elevation}")
    camera = Camera(azimuth, elevation)
    owner = layout.owner
    faces = visible_faces(owner >= 0)
    frame = _fit(camera, _cell_corners(faces[0]), w * supersample, h * supersample)
    n = layout.n_bricks
    if brick_rgb is not None:
        new_rgb = old_rgb = _brick_rgb(layout, brick_rgb)
    else:
        new_rgb = np.broadcast_to(np.asarray(NEW_RGB, np.float32), (n, 3))
        old_rgb = np.broadcast_to(np.asarray(MAIN_RGB, np.float32), (n, 3))
    W, H = frame.width, frame.height
    best = np.full(W * H, np.iinfo(np.int64).max, dtype=np.int64)
    filled = np.zeros(owner.shape, dtype=bool)
    face_brick = np.zeros(0, np.int64)
    face_dir = np.zeros(0, np.int8)
    placed = np.zeros(n, dtype=bool)
    for step in steps:
        step = np.asarray(step, dtype=np.int64)
        if len(step) == 0:
            continue
        placed[step] = True
        _, x, y, z = expand_cells(layout.bricks[step])
        filled[x, y, z] = True
        cells, dirs = _open_faces(filled, np.column_stack([x, y, z]))
        _rasterize_keys(best, cells, dirs, camera, frame, first_id=len(face_brick))
        face_brick = np.concatenate([face_brick, owner[cells[:, 0], cells[:, 1],
                                                       cells[:, 2]].astype(np.int64)])
        face_dir = np.concatenate([face_dir, dirs])
        new = np.zeros(n, dtype=bool)
        new[step] = True
        rgb = np.where(new[:, None], new_rgb, old_rgb)
        brick_fade = np.where(new, np.float32(0.0), np.float32(fade))
        # shade only the box of pixels the model covers so far (aligned to the
        # supersampling blocks, a pixel of margin for the outlines): shading is the
        # step's main cost, and the lower layers cover a fraction of the frame
        grid = best.reshape(H, W)
        hit = grid != np.iinfo(np.int64).max
        rows, cols = np.flatnonzero(hit.any(axis=1)), np.flatnonzero(hit.any(axis=0))
        k = supersample
        r0, c0 = max(0, (rows[0] - 1) // k * k), max(0, (cols[0] - 1) // k * k)
        r1 = min(H, -(-(rows[-1] + 2) // k) * k)
        c1 = min(W, -(-(cols[-1] + 2) // k) * k)
        crop = grid[r0:r1, c0:c1]
        face = crop & ((1 << _KEY_FACE_BITS) - 1)
        face[crop == np.iinfo(np.int64).max] = -1
        img = _shade_image(face, face_brick, face_dir, rgb, brick_fade, camera,
                           stud_px=frame.scale / supersample)
        out = np.empty((H // k, W // k, 3), dtype=np.float32)
        out[:] = BACKGROUND_RGB
        out[r0 // k:r1 // k, c0 // k:c1 // k] = _downsample(img, k)
        yield (np.clip(out, 0, 1) * 255 + 0.5).astype(np.uint8)
