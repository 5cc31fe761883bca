"""Pictures for the manual, built on dissect.render (shaded exposed voxel faces
with outlines, painted far to near).

A step picture shows the pieces in place (muted colours) and the moving piece
in its own colour with a black arrow for the way it travels: for an insertion
the piece is drawn slid clear of the rest along its removal direction and the
arrow points back in across the gap; for a removal the piece is drawn in place
and the arrow leads out from its face. The camera is picked per step among
a few candidates (the four diagonal views from above and from below) by how
much of the moving piece and of its slot stays visible, how many of its faces
show and how long the arrow looks, with a bonus for keeping the previous
step's camera.

Coordinates: voxel units, +z up; a form's voxel (x, y, z) spans
[x, x+1] x [y, y+1] x [z, z+1]. Pixel coordinates have y down.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np
from PIL import Image, ImageDraw, ImageFont
from scipy import ndimage

from dissect.core.grid import DIR_INDEX, DIR_VECTORS
from dissect.render.draw import (
    Camera,
    View,
    draw_voxels,
    exposed_faces,
    font_path,
    mute,
    piece_color,
)

BACKGROUND = (255, 255, 255)
ARROW_RGB = (0, 0, 0)  # pure black: no face or outline is this dark (see tests)
HALO_RGB = (255, 255, 255)
GIZMO_RGB = (110, 110, 110)
TAG_TEXT_RGB = (40, 40, 40)
MUTE = 0.68  # how far placed pieces fade toward grey

# Candidate viewpoints: the four diagonals from above, then from below.
# Azimuth 0 looks along +y (camera on the -y "front" side).
ABOVE, BELOW = 28.0, -24.0
AZIMUTHS = (35.0, 125.0, 215.0, 305.0)
CANDIDATES = tuple(Camera(a, e) for e in (ABOVE, BELOW) for a in AZIMUTHS)
DEFAULT_CAMERA = CANDIDATES[0]
_SIDES = {35.0: "front-left", 125.0: "back-left", 215.0: "back-right", 305.0: "front-right"}
# A planar puzzle's form (one voxel thick, its tiles lying on a table) is seen from
# straight above, front (-y) at the bottom of the page: the same pages, from above.
TOP = Camera(0.0, 89.9)


def flat(labels) -> bool:
    """A form one voxel thick (a planar puzzle's): drawn from above (TOP)."""
    return np.asarray(labels).shape[2] == 1


def view_name(camera: Camera) -> str:
    """Where the picture is seen from, in words ('front' is the -y side, 'left' -x)."""
    if camera == TOP:
        return "above"
    side = _SIDES.get(float(camera.azimuth), f"azimuth {camera.azimuth:g} deg")
    return f"{side}, {'above' if camera.elevation >= 0 else 'below'}"


# ------------------------------------------------------------------ faces


@dataclass
class Faces:
    """Exposed unit faces in world voxel coordinates (see render.exposed_faces)."""

    corners: np.ndarray  # (n, 4, 3) float
    dirs: np.ndarray  # (n,) direction index of the outward normal
    labels: np.ndarray  # (n,) piece id

    @staticmethod
    def of(labels: np.ndarray) -> "Faces":
        return Faces(*exposed_faces(labels))

    def shifted(self, offset) -> "Faces":
        return Faces(self.corners + np.asarray(offset, float), self.dirs, self.labels)

    def __add__(self, other: "Faces") -> "Faces":
        return Faces(
            np.concatenate([self.corners, other.corners]),
            np.concatenate([self.dirs, other.dirs]),
            np.concatenate([self.labels, other.labels]),
        )

    def __len__(self):
        return len(self.dirs)

    def bounds(self):
        if not len(self):
            return np.zeros(3), np.ones(3)
        pts = self.corners.reshape(-1, 3)
        return pts.min(0), pts.max(0)

    def astuple(self):
        return self.corners, self.dirs, self.labels


def piece_faces(labels: np.ndarray, pid: int) -> Faces:
    """The faces of piece `pid` alone (including those touching other pieces)."""
    return Faces.of(np.where(labels == pid, pid, 0).astype(np.int32))


def static_faces(labels: np.ndarray, present) -> Faces:
    """The exposed faces of the sub-assembly made of the pieces in `present`."""
    if len(present) == 0:
        return Faces(np.zeros((0, 4, 3)), np.zeros(0, int), np.zeros(0, int))
    return Faces.of(np.where(np.isin(labels, list(present)), labels, 0).astype(np.int32))


# --------------------------------------------------------------- geometry


def gap_voxels(dims) -> int:
    """Clearance between a slid-out piece and the rest: about 0.4 of the
    form's largest side, at least 3 voxels, so the arrow has room."""
    return max(3, int(math.ceil(0.4 * max(dims))))


def clear_shift(piece_vox: np.ndarray, rest_vox: np.ndarray, removal: str, gap: int) -> int:
    """Voxels to slide the piece along `removal` until it is `gap` voxels clear
    of the bounding box of `rest_vox` along that axis."""
    d = DIR_INDEX[removal]
    ax, sign = d // 2, (1 if d % 2 == 0 else -1)
    if len(rest_vox) == 0:
        return gap
    if sign > 0:
        need = int(rest_vox[:, ax].max()) + 1 + gap - int(piece_vox[:, ax].min())
    else:
        need = int(piece_vox[:, ax].max()) + 1 - int(rest_vox[:, ax].min()) + gap
    return max(gap, need)


def arrow_segment(
    piece_vox: np.ndarray, rest_vox: np.ndarray, removal: str, shift: int, motion: str
) -> tuple[np.ndarray, np.ndarray]:
    """3D start and end (voxel units) of the arrow: in the gap between the
    rest's face and the slid-out piece's near face, through the piece's
    cross-section centre, pointing along `motion`."""
    d = DIR_INDEX[removal]
    ax, sign = d // 2, (1 if d % 2 == 0 else -1)
    centre = (piece_vox.min(0) + piece_vox.max(0) + 1) / 2.0
    if sign > 0:
        rest_face = float(rest_vox[:, ax].max() + 1)
        near = float(piece_vox[:, ax].min() + shift)
    else:
        rest_face = float(rest_vox[:, ax].min())
        near = float(piece_vox[:, ax].max() + 1 - shift)
    inset = 0.15 * abs(near - rest_face)
    a, b = centre.copy(), centre.copy()
    a[ax] = rest_face + sign * inset  # assembly side
    b[ax] = near - sign * inset  # piece side
    return (a, b) if motion == removal else (b, a)


def exit_segment(piece_vox: np.ndarray, removal: str, gap: int) -> tuple[np.ndarray, np.ndarray]:
    """3D start and end of the arrow of a removal drawn with the piece in place:
    from just outside its face on the `removal` side, `gap` voxels outward,
    through its cross-section centre."""
    d = DIR_INDEX[removal]
    ax, sign = d // 2, (1 if d % 2 == 0 else -1)
    centre = (piece_vox.min(0) + piece_vox.max(0) + 1) / 2.0
    face = float(piece_vox[:, ax].max() + 1) if sign > 0 else float(piece_vox[:, ax].min())
    a, b = centre.copy(), centre.copy()
    a[ax] = face + sign * 0.3
    b[ax] = face + sign * gap
    return a, b


# ---------------------------------------------------------------- buffers


def id_buffer(view: View, faces: Faces) -> np.ndarray:
    """(h, w) int32 index of the face seen at each pixel (-1: background),
    painted with the same culling and far-to-near order as draw_voxels but
    with flat ids instead of shaded colours (render.draw_voxels shades every
    fill, so it cannot carry ids)."""
    w, h = view.size
    img = Image.new("I", (w, h), -1)
    if len(faces):
        normals = DIR_VECTORS[faces.dirs].astype(float)
        front = np.flatnonzero(normals @ view.forward < -1e-9)
        order = front[np.argsort(-view.depth(faces.corners[front].mean(1)), kind="stable")]
        quads = view.project(faces.corners[order]).reshape(len(order), 8).tolist()
        draw = ImageDraw.Draw(img)
        for i, quad in zip(order.tolist(), quads):
            draw.polygon(quad, fill=i)
    return np.asarray(img)


@dataclass
class Visibility:
    piece_px: float  # fraction of the moving piece's pixels not hidden (slid out)
    slot_px: float  # the same with the piece in place (can one see where it goes)
    faces: float  # fraction of all its exposed faces that show at all (slid out)
    arrow: float  # projected length of a unit step along the motion, 0..1

    def score(self, same_as_previous: bool, above: bool) -> float:
        return (
            0.35 * self.piece_px
            + 0.2 * self.slot_px
            + 0.15 * self.faces
            + 0.2 * self.arrow
            + 0.12 * same_as_previous
            + 0.04 * above
        )


def _visible(view: View, rest: Faces, moving: Faces) -> tuple[float, float, np.ndarray]:
    """(pixel fraction, face fraction, mask) of `moving` not hidden by `rest`."""
    alone = id_buffer(view, moving)
    scene = id_buffer(view, rest + moving)
    n0 = len(rest)
    mask = scene >= n0
    px_alone = int((alone >= 0).sum())
    if px_alone == 0:
        return 0.0, 0.0, mask
    seen = len(np.unique(scene[mask]))
    return float(mask.sum()) / px_alone, seen / max(1, len(moving)), mask


def projected_length(camera: Camera, direction: str) -> float:
    right, up, _ = camera.basis()
    v = DIR_VECTORS[DIR_INDEX[direction]].astype(float)
    return float(math.hypot(v @ right, v @ up))


# --------------------------------------------------------------- drawing


@functools.lru_cache(maxsize=32)
def _font(px: int) -> ImageFont.FreeTypeFont:
    return ImageFont.truetype(str(font_path()), px)


@functools.lru_cache(maxsize=32)
def bold_font(px: int) -> ImageFont.FreeTypeFont:
    bold = font_path().with_name("DejaVuSans-Bold.ttf")
    return ImageFont.truetype(str(bold if bold.exists() else font_path()), px)


def draw_arrow(draw: ImageDraw.ImageDraw, p0, p1, scale: float) -> None:
    """A filled black arrow from p0 to p1 (pixels) with a white halo; `scale`
    is pixels per nominal pixel (image width / 1000 times the supersampling)."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    v = p1 - p0
    length = float(np.linalg.norm(v))
    if length < 1e-6:
        return
    u = v / length
    n = np.array([-u[1], u[0]])
    head = min(30.0 * scale, 0.55 * length)
    half_head, half_shaft = 0.62 * head, max(0.2 * head, 3.2 * scale)
    base = p1 - u * head
    poly = [
        p0 + n * half_shaft,
        base + n * half_shaft,
        base + n * half_head,
        p1,
        base - n * half_head,
        base - n * half_shaft,
        p0 - n * half_shaft,
    ]
    pts = [tuple(p) for p in poly]
    halo = max(2, int(round(3 * scale)))
    draw.line(pts + [pts[0]], fill=HALO_RGB, width=2 * halo, joint="curve")
    draw.polygon(pts, fill=ARROW_RGB)


def draw_gizmo(draw: ImageDraw.ImageDraw, camera: Camera, origin, scale: float) -> None:
    """Small x/y/z axis cross (grey) so a reader can match the picture to the text."""
    right, up, _ = camera.basis()
    font = _font(max(8, int(19 * scale)))
    o = np.asarray(origin, float)
    for name, v in (("x", (1, 0, 0)), ("y", (0, 1, 0)), ("z", (0, 0, 1))):
        v = np.asarray(v, float)
        p = np.array([v @ right, -(v @ up)]) * 52 * scale
        draw.line([tuple(o), tuple(o + p)], fill=GIZMO_RGB, width=max(1, int(3 * scale)))
        q = o + p * 1.3
        draw.text(tuple(q), name, fill=GIZMO_RGB, font=font, anchor="mm")


def draw_tag(draw: ImageDraw.ImageDraw, centre, text: str, rgb, scale: float) -> None:
    """Round white tag with the piece id, ringed in the piece colour."""
    r = 19 * scale * (1 + 0.25 * max(0, len(text) - 2))
    c = np.asarray(centre, float)
    draw.ellipse(
        [c[0] - r, c[1] - r, c[0] + r, c[1] + r],
        fill=(255, 255, 255),
        outline=rgb,
        width=max(2, int(4 * scale)),
    )
    draw.text(
        tuple(c), text, fill=TAG_TEXT_RGB, font=bold_font(max(8, int(21 * scale))), anchor="mm"
    )


def _tag_point(mask: np.ndarray) -> np.ndarray | None:
    """The pixel deepest inside a mask (best spot for a label), as (x, y)."""
    if not mask.any():
        return None
    dist = ndimage.distance_transform_edt(np.pad(mask, 1))[1:-1, 1:-1]
    y, x = np.unravel_index(int(np.argmax(dist)), dist.shape)
    return np.array([x + 0.5, y + 0.5])


def paint(
    faces: Faces,
    colors: dict,
    camera: Camera,
    bounds,
    size,
    supersample: int = 2,
    extras=None,
    scale: float | None = None,
) -> tuple[Image.Image, View]:
    """Render `faces` with dissect.render.draw.draw_voxels into a new image, framed on
    `bounds` (lo, hi); `scale` (pixels per voxel) overrides the fitted zoom.
    `extras` = {"under"/"over": f(draw, view, ss)} draws on the supersampled
    canvas before / after the voxels. Returns (image at `size`, view)."""
    view = View(camera, bounds[0], bounds[1], size)
    if scale is not None:
        view.scale = float(scale)
    big = Image.new("RGB", (size[0] * supersample, size[1] * supersample), BACKGROUND)
    if extras is not None:
        extras.get("under", lambda d, v, s: None)(ImageDraw.Draw(big), view, supersample)
    if len(faces):
        draw_voxels(big, view, None, colors, supersample=supersample, faces=faces.astuple())
    if extras is not None:
        extras.get("over", lambda d, v, s: None)(ImageDraw.Draw(big), view, supersample)
    # A box filter is exact for an integer supersample and 2x cheaper than LANCZOS.
    img = big.reduce(supersample) if supersample > 1 else big
    return img, view


# ------------------------------------------------------------ step shots


@dataclass
class Shot:
    """A rendered step: the image plus what a test or a page needs to know."""

    image: Image.Image
    camera: Camera
    shift: np.ndarray  # (3,) voxels the moving piece is drawn away from its place
    arrow_px: list | None  # [[x0, y0], [x1, y1]] in image pixels, or None
    arrow_3d: list | None  # the same in voxel coordinates
    tag_px: list | None
    scores: dict = field(default_factory=dict)


def union_bounds(*boxes):
    lo = np.min([b[0] for b in boxes], axis=0)
    hi = np.max([b[1] for b in boxes], axis=0)
    return lo, hi


def shoot_move(
    labels: np.ndarray,
    move,
    size=(1000, 760),
    previous: Camera | None = None,
    probe_size=(220, 168),
    supersample: int = 2,
) -> Shot:
    """Render one manual step (plan.Move) of the form whose grid is `labels`."""
    pid = move.piece
    rest = static_faces(labels, move.present)
    piece = piece_faces(labels, pid)
    piece_vox = np.argwhere(labels == pid)
    rest_vox = (
        np.argwhere(np.isin(labels, list(move.present))) if move.present else np.zeros((0, 3), int)
    )
    form_box = (np.zeros(3), np.array(labels.shape, float))
    colors = {p: mute(piece_color(p), MUTE) for p in move.present}
    colors[pid] = piece_color(pid)

    shift, seg, moving, bounds = np.zeros(3, int), None, piece, form_box
    gap = gap_voxels(labels.shape)
    if move.kind == "insert":
        # drawn slid out along its removal direction, the arrow pointing back in
        s = clear_shift(piece_vox, rest_vox, move.removal, gap)
        shift = DIR_VECTORS[DIR_INDEX[move.removal]] * s
        moving = piece.shifted(shift)
        seg = arrow_segment(piece_vox, rest_vox, move.removal, s, move.motion)
        bounds = union_bounds(form_box, moving.bounds(), (np.min(seg, 0), np.max(seg, 0)))
    elif move.kind == "remove":
        # drawn in place (so it differs from the insertion picture), the arrow leading out
        seg = exit_segment(piece_vox, move.removal, gap)
        bounds = union_bounds(form_box, (np.min(seg, 0), np.max(seg, 0)))

    best, best_score, best_mask, scores = None, -1.0, None, {}
    in_plane = move.removal in ("+x", "-x", "+y", "-y")
    for cam in (TOP,) if flat(labels) and in_plane else CANDIDATES:
        pview = View(cam, bounds[0], bounds[1], probe_size)
        vis_px, vis_faces, mask = _visible(pview, rest, moving)
        if move.kind != "insert":
            vis = Visibility(
                vis_px,
                vis_px,
                vis_faces,
                1.0 if seg is None else projected_length(cam, move.motion),
            )
        else:
            slot_px, _, _ = _visible(pview, rest, piece)
            vis = Visibility(vis_px, slot_px, vis_faces, projected_length(cam, move.motion))
        sc = vis.score(previous is not None and cam == previous, cam.elevation >= 0)
        if sc > best_score + 1e-9:
            best, best_score, best_mask = cam, sc, mask
            scores = {
                "piece_visible": round(vis.piece_px, 4),
                "slot_visible": round(vis.slot_px, 4),
                "faces_visible": round(vis.faces, 4),
                "arrow_length": round(vis.arrow, 4),
                "score": round(sc, 4),
            }

    k = size[0] / 1000.0
    tag = _tag_point(best_mask)
    tag_px = None if tag is None else tag * (size[0] / probe_size[0])
    out = {}

    def under(draw, view, ss):
        draw_gizmo(draw, best, (80 * k * ss, size[1] * ss - 80 * k * ss), k * ss)

    def over(draw, view, ss):
        if seg is not None:
            a, b = view.project(np.array(seg))
            out["arrow"] = [a.tolist(), b.tolist()]
            draw_arrow(draw, a * ss, b * ss, k * ss)
        if tag_px is not None:
            draw_tag(draw, tag_px * ss, str(pid), piece_color(pid), k * ss)

    img, _ = paint(
        rest + moving, colors, best, bounds, size, supersample, {"under": under, "over": over}
    )
    return Shot(
        img,
        best,
        shift,
        out.get("arrow"),
        None if seg is None else [np.round(seg[0], 4).tolist(), np.round(seg[1], 4).tolist()],
        None if tag_px is None else np.round(tag_px, 2).tolist(),
        scores,
    )


def render_form(
    labels: np.ndarray, size=(700, 560), camera: Camera = DEFAULT_CAMERA, supersample: int = 2
) -> Image.Image:
    """An assembled form, every piece in its own colour (a flat one from above)."""
    camera = TOP if flat(labels) else camera
    ids = [int(v) for v in np.unique(labels) if v > 0]
    img, _ = paint(
        Faces.of(labels),
        {p: piece_color(p) for p in ids},
        camera,
        (np.zeros(3), np.array(labels.shape, float)),
        size,
        supersample,
    )
    return img


def _piece_grid(voxels: np.ndarray, pid: int) -> np.ndarray:
    v = np.asarray(voxels) - np.asarray(voxels).min(0)
    grid = np.zeros(tuple(v.max(0) + 1), np.int32)
    grid[tuple(v.T)] = pid
    return grid


def common_scale(
    pieces_voxels, size, camera: Camera = DEFAULT_CAMERA, margin: float = 0.08
) -> float:
    """Pixels per voxel at which the largest piece (as seen by `camera`) just fits
    `size`: one scale for the whole parts list, so sizes compare at a glance."""
    fits = []
    for vox in pieces_voxels:
        ext = np.asarray(vox).max(0) - np.asarray(vox).min(0) + 1
        cam = TOP if ext[2] == 1 else camera
        fits.append(View(cam, np.zeros(3), ext.astype(float), size, margin).scale)
    return min(fits)


def render_piece(
    voxels: np.ndarray,
    pid: int,
    size=(400, 300),
    camera: Camera = DEFAULT_CAMERA,
    scale: float | None = None,
    supersample: int = 2,
) -> Image.Image:
    """One piece alone, centred; `scale` (pixels per voxel, see common_scale)
    keeps all parts at one scale."""
    grid = _piece_grid(voxels, pid)
    camera = TOP if flat(grid) else camera
    img, _ = paint(
        Faces.of(grid),
        {pid: piece_color(pid)},
        camera,
        (np.zeros(3), np.array(grid.shape, float)),
        size,
        supersample,
        scale=scale,
    )
    return img
