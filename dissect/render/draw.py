"""Fast voxel rendering: shaded exposed faces with outlines (PIL polygons).

Only faces between a voxel and empty space are drawn, back faces are culled
and the rest painted far-to-near (orthographic camera, so sorting face centres
by depth is exact enough for unit faces). A 20-piece puzzle renders in tens of
milliseconds, against minutes for matplotlib's ax.voxels.

Coordinates: voxel units, +z up. The camera looks at the scene from
(azimuth, elevation) degrees; azimuth 0 looks along +y (from -y), increasing
counter-clockwise seen from above.
"""

from __future__ import annotations

import colorsys
from dataclasses import dataclass

import numpy as np
from PIL import Image, ImageDraw

from dissect.core.grid import DIR_VECTORS

# The four corners (in voxel-local 0/1 coordinates) of the face on side d,
# ordered counter-clockwise seen from outside.
_FACE_CORNERS = {
    0: [(1, 0, 0), (1, 1, 0), (1, 1, 1), (1, 0, 1)],
    1: [(0, 0, 0), (0, 0, 1), (0, 1, 1), (0, 1, 0)],
    2: [(0, 1, 0), (0, 1, 1), (1, 1, 1), (1, 1, 0)],
    3: [(0, 0, 0), (1, 0, 0), (1, 0, 1), (0, 0, 1)],
    4: [(0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)],
    5: [(0, 0, 0), (0, 1, 0), (1, 1, 0), (1, 0, 0)],
}
_BASE = (
    (0.90, 0.36, 0.30),
    (0.27, 0.52, 0.85),
    (0.97, 0.75, 0.22),
    (0.35, 0.72, 0.42),
    (0.62, 0.40, 0.78),
    (0.95, 0.55, 0.15),
    (0.20, 0.74, 0.78),
    (0.86, 0.42, 0.66),
    (0.58, 0.70, 0.22),
    (0.55, 0.38, 0.28),
    (0.45, 0.47, 0.90),
    (0.92, 0.82, 0.50),
)


def piece_color(pid: int) -> tuple[int, int, int]:
    """A stable, distinct colour per piece id (the manual keeps it throughout)."""
    if pid <= 0:
        return (200, 200, 200)
    if pid <= len(_BASE):
        rgb = _BASE[pid - 1]
    else:  # golden-ratio hues beyond the base palette
        h = (0.13 + 0.618034 * pid) % 1.0
        rgb = colorsys.hsv_to_rgb(h, 0.55 + 0.25 * (pid % 2), 0.85 - 0.15 * (pid % 3 == 0))
    return tuple(int(round(255 * c)) for c in rgb)


def mute(rgb, amount: float = 0.7, toward=(235, 235, 235)) -> tuple[int, int, int]:
    return tuple(int(round((1 - amount) * c + amount * t)) for c, t in zip(rgb, toward))


@dataclass
class Camera:
    azimuth: float = 35.0  # degrees
    elevation: float = 28.0  # degrees

    def basis(self):
        """(right, up, forward) unit vectors; forward points from the camera into the scene."""
        az, el = np.radians(self.azimuth), np.radians(self.elevation)
        forward = np.array([np.sin(az) * np.cos(el), np.cos(az) * np.cos(el), -np.sin(el)])
        right = np.cross(forward, [0.0, 0.0, 1.0])
        right /= np.linalg.norm(right)
        up = np.cross(right, forward)
        return right, up, forward


def exposed_faces(labels: np.ndarray):
    """All faces between a labelled voxel and empty space (or the grid edge).
    Returns (corners (n, 4, 3) float, direction index (n,), label (n,))."""
    labels = np.asarray(labels)
    occ = labels > 0
    pad = np.pad(occ, 1)
    corners, dirs, labs = [], [], []
    for d in range(6):
        v = DIR_VECTORS[d]
        nb = pad[
            1 + v[0] : pad.shape[0] - 1 + v[0],
            1 + v[1] : pad.shape[1] - 1 + v[1],
            1 + v[2] : pad.shape[2] - 1 + v[2],
        ]
        idx = np.argwhere(occ & ~nb)
        if len(idx) == 0:
            continue
        c = idx[:, None, :] + np.array(_FACE_CORNERS[d])[None, :, :]
        corners.append(c)
        dirs.append(np.full(len(idx), d))
        labs.append(labels[tuple(idx.T)])
    if not corners:
        return np.zeros((0, 4, 3)), np.zeros(0, int), np.zeros(0, int)
    return (np.concatenate(corners).astype(float), np.concatenate(dirs), np.concatenate(labs))


class View:
    """A fitted orthographic view: maps voxel coordinates to pixels."""

    def __init__(self, camera: Camera, bounds_lo, bounds_hi, size=(480, 400), margin=0.08):
        self.camera = camera
        self.size = size
        self.right, self.up, self.forward = camera.basis()
        lo, hi = np.asarray(bounds_lo, float), np.asarray(bounds_hi, float)
        box = np.array(
            [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
        )
        sx, sy = box @ self.right, box @ self.up
        w, h = size
        span = max(
            (sx.max() - sx.min()) / (w * (1 - 2 * margin)),
            (sy.max() - sy.min()) / (h * (1 - 2 * margin)),
            1e-9,
        )
        self.scale = 1.0 / span
        self.cx, self.cy = (sx.max() + sx.min()) / 2, (sy.max() + sy.min()) / 2

    def project(self, pts: np.ndarray) -> np.ndarray:
        """(..., 3) voxel coordinates -> (..., 2) pixel coordinates (y down)."""
        pts = np.asarray(pts, float)
        x = (pts @ self.right - self.cx) * self.scale + self.size[0] / 2
        y = -(pts @ self.up - self.cy) * self.scale + self.size[1] / 2
        return np.stack([x, y], -1)

    def depth(self, pts: np.ndarray) -> np.ndarray:
        return np.asarray(pts, float) @ self.forward


_LIGHT = np.array([0.35, -0.55, 0.75])
_LIGHT /= np.linalg.norm(_LIGHT)


def draw_voxels(
    img: Image.Image,
    view: View,
    labels: np.ndarray,
    colors: dict,
    offset=(0, 0, 0),
    outline: float = 0.55,
    supersample: int = 1,
    faces=None,
) -> None:
    """Paint the exposed faces of `labels` (shifted by `offset` voxels) into img.
    `colors` maps label -> (r, g, b); labels missing from it are not drawn."""
    corners, dirs, labs = faces if faces is not None else exposed_faces(labels)
    if len(corners) == 0:
        return
    keep = np.isin(labs, list(colors))
    corners, dirs, labs = corners[keep], dirs[keep], labs[keep]
    normals = DIR_VECTORS[dirs].astype(float)
    front = normals @ view.forward < -1e-9
    corners, dirs, labs, normals = corners[front], dirs[front], labs[front], normals[front]
    corners = corners + np.asarray(offset, float)
    order = np.argsort(-view.depth(corners.mean(1)), kind="stable")
    shade = 0.50 + 0.50 * np.clip(normals @ _LIGHT, 0, 1)
    px = view.project(corners) * supersample
    draw = ImageDraw.Draw(img)
    for i in order:
        base = colors[int(labs[i])]
        fill = tuple(int(min(255, c * shade[i])) for c in base)
        edge = tuple(int(c * outline) for c in fill)
        pts = [tuple(p) for p in px[i]]
        # fill and outline separately: Pillow's polygon(width > 1) allocates a
        # canvas-sized mask per face, a third of the drawing time
        draw.polygon(pts, fill=fill)
        draw.line(pts + [pts[0]], fill=edge, width=max(1, supersample))


def render(
    labels: np.ndarray,
    colors: dict | None = None,
    camera: Camera | None = None,
    size=(480, 400),
    background=(255, 255, 255),
    bounds=None,
    supersample: int = 2,
) -> Image.Image:
    """Render a labelled grid. `colors` defaults to piece_color per label;
    `bounds` = (lo, hi) in voxel units fixes the framing across images."""
    labels = np.asarray(labels)
    if colors is None:
        colors = {int(v): piece_color(int(v)) for v in np.unique(labels) if v > 0}
    camera = camera or Camera()
    lo, hi = bounds if bounds is not None else ((0, 0, 0), labels.shape)
    view = View(camera, lo, hi, size)
    big = Image.new("RGB", (size[0] * supersample, size[1] * supersample), background)
    draw_voxels(big, view, labels, colors, supersample=supersample)
    return big.resize(size, Image.LANCZOS) if supersample > 1 else big


def render_occupancy(occ: np.ndarray, rgb=(120, 150, 200), **kw) -> Image.Image:
    return render(np.asarray(occ).astype(np.int32), colors={1: rgb}, **kw)


def side_by_side(
    images: list[Image.Image],
    titles: list[str] | None = None,
    pad: int = 8,
    background=(255, 255, 255),
) -> Image.Image:
    """Concatenate images horizontally with optional titles above each."""
    th = 22 if titles else 0
    w = sum(i.width for i in images) + pad * (len(images) + 1)
    h = max(i.height for i in images) + th + 2 * pad
    out = Image.new("RGB", (w, h), background)
    d = ImageDraw.Draw(out)
    font = text_font(16)
    x = pad
    for k, im in enumerate(images):
        out.paste(im, (x, pad + th))
        if titles:
            d.text((x + 4, pad), titles[k], fill=(40, 40, 40), font=font)
        x += im.width + pad
    return out


def text_font(size: int):
    """DejaVuSans from matplotlib (ships with a dependency; no system fonts needed)."""
    from PIL import ImageFont

    return ImageFont.truetype(str(font_path()), size)


def font_path():
    """Path of DejaVuSans.ttf shipped inside matplotlib."""
    from pathlib import Path

    import matplotlib

    return Path(matplotlib.get_data_path()) / "fonts" / "ttf" / "DejaVuSans.ttf"
