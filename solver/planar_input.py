"""2D inputs of planar puzzles -> one-voxel-thick grids (shared/puzzle-format.md,
"Planar (2D) puzzles"; the paper's SQUARE - RECTANGLE comparison with [ZW12]).

An input is
- an SVG file: its closed paths and basic shapes (rect, circle, ellipse, polygon),
  with their transforms, parsed by svgelements; the shape is their filled region
  (each element by its own `fill-rule`, nonzero or evenodd; open subpaths are
  closed), the union of all elements;
- a PNG or JPEG silhouette: the dark pixels on a light background (luminance below
  half), or, when the image has an alpha channel that is not all opaque, its opaque
  pixels (alpha at least half);
- a primitive in cells: `square:N`, `rect:WxH` (W along x, H along y), `disk:N`
  (the cells whose centre lies in the disk of diameter N).

Rasterisation follows the voxelizer's rule (solver.voxelize): a cell belongs when
its CENTRE is inside; the largest 4-connected part is kept (a form is one piece of
material; holes stay: they show in the plane). The file's y axis points down (SVG,
images) and the grid's +y up, so the grid is the picture as seen, not mirrored.
Cells are (x, y, 0) of grids of shape (nx, ny, 1); the tiles lie on a table, +z up.

Two inputs get equal areas (section 3 in the plane): a primitive is used as given;
a file is rasterised at `resolution` cells along the longest side of the larger
shape (or to the primitive's cell count), the second one's pitch scaled by the
square root of the area ratio and then fine-tuned (secant steps on the cell count,
which goes like 1 / pitch^2, then sub-cell grid offsets) until the counts are as
close as the grid allows (checked against 5 %).

Noticeability N(v) (section 5.1): the fraction of the cell inside the shape (4 x 4
samples), at least 1/16, for EVERY cell: a tile is seen from above, so a cell deleted
inside the shape is a hole through it as visible as one on its outline (the paper's
N(v) is 0 inside a solid, where nothing shows).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy import ndimage

from dissect.core.errors import InputError
from dissect.core.planar import planar_boundary

SUFFIXES = (".svg", ".png", ".jpg", ".jpeg")
PRIMITIVES = ("square", "rect", "disk")
MAX_SIDE = 64  # cells along one side of a grid (the voxelizer's bound)
SAMPLES = 4  # per cell side, for noticeability
_INT = r"\s*([0-9]+)\s*"
PLUS4 = ndimage.generate_binary_structure(2, 1)


def is_planar_input(spec) -> bool:
    """True for a 2D input: a primitive square:/rect:/disk: or an .svg/.png/.jpg/.jpeg file."""
    s = str(spec).strip().lower()
    return (":" in s and s.split(":", 1)[0] in PRIMITIVES) or s.endswith(SUFFIXES)


@dataclass
class _Info:
    path: str
    warnings: list[str] = field(default_factory=list)
    up = None  # a 2D input lies in the plane: no up axis (the voxelizer's MeshInfo.up)


@dataclass
class PlanarModel:
    """One rasterised 2D form (the voxelizer's VoxelModel for planar puzzles)."""

    name: str
    occupancy: np.ndarray  # (nx, ny, 1) bool
    noticeability: np.ndarray  # (nx, ny, 1) float32
    pitch: float  # cell edge in the file's units (SVG user units, pixels; 1 for a primitive)
    transform: np.ndarray  # 4x4: file (x, y, 0) -> cell coordinates
    kind: str  # "svg", "image" or "primitive"
    mesh: _Info = None  # the input (named mesh as the voxelizer's, for the callers)
    planar: bool = True

    @property
    def voxels(self) -> int:
        return int(self.occupancy.sum())

    @property
    def boundary_voxels(self) -> int:
        return int(planar_boundary(self.occupancy).sum())

    def source(self) -> dict:
        """The puzzle.json `source` entry of this form."""
        what = self.mesh.path if self.kind == "primitive" else Path(self.mesh.path).name
        return {
            self.kind: what,
            "pitch": float(self.pitch),
            "transform": np.round(self.transform, 9).tolist(),
            "rule": "cell centre inside the filled region (planar)",
        }


# ------------------------------------------------------------------ shapes


class _Region:
    """A 2D region in file coordinates, y down: its subclasses give `inside(points
    (n, 2)) -> bool (n,)`, `box` (x0, y0, x1, y1) and `area`."""

    kind = ""

    def __init__(self, path: str):
        self.path = path


class _Image(_Region):
    kind = "image"

    def __init__(self, path: str):
        super().__init__(path)
        from PIL import Image, UnidentifiedImageError

        try:
            with Image.open(path) as im:
                im.load()
                rgba = np.asarray(im.convert("RGBA"), dtype=np.float64)
        except (UnidentifiedImageError, OSError) as exc:
            raise InputError(f"{path}: not a readable image ({exc})") from None
        alpha = rgba[..., 3]
        if (alpha < 255).any():
            ink = alpha >= 128
        else:
            lum = rgba[..., :3] @ np.array([0.299, 0.587, 0.114])
            ink = lum < 128
        if not ink.any() or ink.all():
            raise InputError(
                f"{path}: no silhouette (dark pixels on a light background, or opaque "
                "pixels on a transparent one)"
            )
        self.ink = ink  # (rows, cols): row = y down
        rows, cols = np.nonzero(ink)
        self.box = (cols.min(), rows.min(), cols.max() + 1.0, rows.max() + 1.0)
        self.area = float(ink.sum())

    def inside(self, pts):
        c = np.floor(pts[:, 0]).astype(np.int64)
        r = np.floor(pts[:, 1]).astype(np.int64)
        ok = (c >= 0) & (r >= 0) & (c < self.ink.shape[1]) & (r < self.ink.shape[0])
        out = np.zeros(len(pts), bool)
        out[ok] = self.ink[r[ok], c[ok]]
        return out


class _Svg(_Region):
    kind = "svg"

    def __init__(self, path: str):
        super().__init__(path)
        import svgelements as se

        try:
            doc = se.SVG.parse(path)
        except Exception as exc:  # svgelements raises what its XML parser raises
            raise InputError(f"{path}: not a readable SVG file ({exc})") from None
        self.polys = []  # per element: (list of closed rings (k, 2), evenodd)
        for el in doc.elements():
            if not isinstance(el, se.Shape) or isinstance(el, se.SimpleLine):
                continue
            p = se.Path(el)
            p.reify()
            rings = []
            for sub in p.as_subpaths():
                pts = []
                for seg in sub:
                    if isinstance(seg, se.Move):
                        pts.append((seg.end.x, seg.end.y))
                    elif isinstance(seg, (se.Line, se.Close)):
                        if seg.end is not None:
                            pts.append((seg.end.x, seg.end.y))
                    else:
                        q = seg.npoint(np.linspace(0, 1, 17)[1:])
                        pts.extend((float(x), float(y)) for x, y in q)
                ring = np.array(pts, dtype=np.float64)
                if len(ring) >= 3 and np.isfinite(ring).all():
                    rings.append(ring)
            if rings:
                rule = str(el.values.get("fill-rule", "nonzero")).strip().lower()
                self.polys.append((rings, rule == "evenodd"))
        if not self.polys:
            raise InputError(f"{path}: no closed path or shape to fill")
        allp = np.concatenate([r for rings, _ in self.polys for r in rings])
        lo, hi = allp.min(0), allp.max(0)
        if not (hi > lo).all():
            raise InputError(f"{path}: the paths enclose no area")
        self.box = (lo[0], lo[1], hi[0], hi[1])
        # area by sampling the box at 256 x 256 (the pitch search only needs a ratio)
        n = 256
        u = (np.arange(n) + 0.5) / n
        g = np.stack(np.meshgrid(lo[0] + u * (hi[0] - lo[0]), lo[1] + u * (hi[1] - lo[1])), -1)
        self.area = float(self.inside(g.reshape(-1, 2)).mean() * np.prod(hi - lo))
        if self.area <= 0:
            raise InputError(f"{path}: the paths enclose no area")

    def inside(self, pts):
        out = np.zeros(len(pts), bool)
        for rings, evenodd in self.polys:
            w = sum(_winding(pts, r) for r in rings)
            out |= (w % 2 == 1) if evenodd else (w != 0)
        return out


def _winding(pts: np.ndarray, ring: np.ndarray, chunk: int = 4096) -> np.ndarray:
    """Winding number of the closed polygon `ring` around each point (crossing rule)."""
    a, b = ring, np.roll(ring, -1, axis=0)
    out = np.zeros(len(pts), np.int64)
    for s in range(0, len(pts), chunk):
        p = pts[s : s + chunk, None, :]
        left = (b[:, 0] - a[:, 0]) * (p[..., 1] - a[:, 1]) - (p[..., 0] - a[:, 0]) * (
            b[:, 1] - a[:, 1]
        )
        up = (a[:, 1] <= p[..., 1]) & (b[:, 1] > p[..., 1]) & (left > 0)
        down = (b[:, 1] <= p[..., 1]) & (a[:, 1] > p[..., 1]) & (left < 0)
        out[s : s + chunk] = up.sum(1) - down.sum(1)
    return out


def _region(spec: str) -> _Region:
    path = Path(spec)
    if not path.exists():
        raise InputError(f"{spec}: no such file")
    if path.is_dir():
        raise InputError(f"{spec} is a folder, not an SVG or image file")
    return _Svg(str(path)) if path.suffix.lower() == ".svg" else _Image(str(path))


def primitive(spec: str) -> np.ndarray:
    """`square:N`, `rect:WxH`, `disk:N` as a (nx, ny) bool grid; InputError naming the problem."""
    kind, _, rest = spec.strip().partition(":")
    kind = kind.strip().lower()

    def side(t):
        n = int(t)
        if not 2 <= n <= MAX_SIDE:
            raise InputError(f"{spec!r}: sides must be 2..{MAX_SIDE} cells, got {n}")
        return n

    if kind in ("square", "disk"):
        m = re.fullmatch(_INT, rest)
        if not m:
            raise InputError(f"{spec!r}: write {kind}:N with N in cells, e.g. {kind}:8")
        n = side(m.group(1))
        if kind == "square":
            return np.ones((n, n), bool)
        c = (np.arange(n) + 0.5 - n / 2) ** 2
        return (c[:, None] + c[None, :]) <= (n / 2) ** 2
    if kind == "rect":
        m = re.fullmatch(_INT + "[xX]" + _INT, rest)
        if not m:
            raise InputError(f"{spec!r}: write rect:WxH with the sides in cells, e.g. rect:16x4")
        return np.ones((side(m.group(1)), side(m.group(2))), bool)
    raise InputError(f"unknown primitive {kind!r} in {spec!r}; use square:N, rect:WxH or disk:N")


# ------------------------------------------------------------------ rasterising


def _raster(region: _Region, pitch: float, offset: float = 0.0):
    """Cells of `pitch` over the region's box (grid shifted by `offset` cells):
    occupancy (nx, ny) with +y up, and the file point of cell (0, 0)'s corner."""
    x0, y0, x1, y1 = region.box
    nx = int(np.ceil((x1 - x0) / pitch)) + 2
    ny = int(np.ceil((y1 - y0) / pitch)) + 2
    if nx * ny > 4 * MAX_SIDE * MAX_SIDE * 16:
        raise InputError(f"{region.path}: the grid would be too fine (raise the shape's size)")
    ox, oy = x0 - (1 - offset) * pitch, y1 + (1 - offset) * pitch  # top-left, y down
    ix, iy = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    pts = np.stack([ox + (ix + 0.5) * pitch, oy - (iy + 0.5) * pitch], -1).reshape(-1, 2)
    occ = region.inside(pts).reshape(nx, ny)
    return occ, (ox, oy)


def _keep(occ: np.ndarray) -> np.ndarray:
    lab, n = ndimage.label(occ, structure=PLUS4)
    if n <= 1:
        return occ
    sizes = np.bincount(lab.ravel())
    sizes[0] = 0
    return lab == int(np.argmax(sizes))


def _fit(region: _Region, pitch: float, target: int | None, tolerance=0.005):
    """Rasterise at `pitch`, or, with a `target` cell count, at the pitch and
    offset (secant steps on count ~ 1 / pitch^2, then offsets) closest to it."""

    def run(p, off):
        occ, origin = _raster(region, p, off)
        occ = _keep(occ)
        return int(occ.sum()), occ, origin, p

    best = run(pitch, 0.0)
    if target is None:
        return best
    p = pitch
    for _ in range(6):
        cnt = best[0] if p == best[3] else run(p, 0.0)[0]
        if cnt == 0 or abs(cnt - target) <= tolerance * target:
            break
        p = p * np.sqrt(cnt / target)
        cand = run(p, 0.0)
        if abs(cand[0] - target) < abs(best[0] - target):
            best = cand
    for off in (0.5, 0.25, 0.75):
        if abs(best[0] - target) <= tolerance * target:
            break
        cand = run(best[3], off)
        if abs(cand[0] - target) < abs(best[0] - target):
            best = cand
    return best


def _notice(occ2: np.ndarray, inside_frac: np.ndarray | None) -> np.ndarray:
    occ = occ2[:, :, None]
    N = np.zeros(occ.shape, np.float32)
    frac = np.ones(occ.shape, np.float32) if inside_frac is None else inside_frac[:, :, None]
    N[occ] = np.maximum(frac[occ], 1.0 / SAMPLES**2)
    return N


def _fraction(region: _Region, occ: np.ndarray, origin, pitch: float) -> np.ndarray:
    """Share of each cell inside the region (SAMPLES^2 samples), on occ's cells."""
    out = np.zeros(occ.shape, np.float32)
    cells = np.argwhere(occ)
    u = (np.arange(SAMPLES) + 0.5) / SAMPLES
    sub = np.stack(np.meshgrid(u, u, indexing="ij"), -1).reshape(-1, 2)
    x = origin[0] + (cells[:, None, 0] + sub[None, :, 0]) * pitch
    y = origin[1] - (cells[:, None, 1] + sub[None, :, 1]) * pitch
    f = region.inside(np.stack([x, y], -1).reshape(-1, 2)).reshape(len(cells), -1).mean(1)
    out[tuple(cells.T)] = f
    return out


def _crop(occ: np.ndarray):
    idx = np.argwhere(occ)
    lo, hi = idx.min(0), idx.max(0) + 1
    return occ[lo[0] : hi[0], lo[1] : hi[1]], lo


def _file_model(name, region: _Region, pitch, target) -> PlanarModel:
    cnt, occ, origin, p = _fit(region, pitch, target)
    if cnt == 0:
        raise InputError(f"{region.path}: no cell centre lies inside the shape; raise `resolution`")
    frac = _fraction(region, occ, origin, p)
    occ, lo = _crop(occ)
    frac = frac[lo[0] : lo[0] + occ.shape[0], lo[1] : lo[1] + occ.shape[1]]
    if max(occ.shape) > MAX_SIDE:
        raise InputError(
            f"{region.path}: {max(occ.shape)} cells across at this scale, more than "
            f"{MAX_SIDE}; lower `resolution` or use a smaller primitive"
        )
    # file (x, y) -> cell coordinates: x = (x - ox) / p - lo_x, y = (oy - y) / p - lo_y
    T = np.eye(4)
    T[0, 0], T[1, 1] = 1 / p, -1 / p
    T[0, 3] = -origin[0] / p - lo[0]
    T[1, 3] = origin[1] / p - lo[1]
    return PlanarModel(
        name, occ[:, :, None], _notice(occ, frac), float(p), T, region.kind, _Info(region.path)
    )


def _primitive_model(name, spec: str) -> PlanarModel:
    occ = primitive(spec)
    frac = None
    if spec.strip().lower().startswith("disk"):
        n = occ.shape[0]
        u = (np.arange(n * SAMPLES) + 0.5) / SAMPLES - n / 2
        fine = (u[:, None] ** 2 + u[None, :] ** 2) <= (n / 2) ** 2
        frac = fine.reshape(n, SAMPLES, n, SAMPLES).mean((1, 3)).astype(np.float32)
    return PlanarModel(
        name, occ[:, :, None], _notice(occ, frac), 1.0, np.eye(4), "primitive", _Info(spec.strip())
    )


def form_name(spec: str) -> str:
    s = spec.strip()
    if ":" in s and s.split(":", 1)[0].lower() in PRIMITIVES:
        return re.sub(r"[^0-9a-zA-Z]+", "", s.lower().replace(":", ""))
    return Path(s).stem or "form"


def rasterize_pair(spec_a: str, spec_b: str, resolution: int, names=None):
    """Two 2D inputs (module doc) -> (PlanarModel, PlanarModel, parameters dict);
    InputError for a bad input, or when the two cell counts differ by over 5 %."""
    if not isinstance(resolution, int) or not (4 <= resolution <= MAX_SIDE):
        raise InputError(f"`resolution` {resolution} is outside 4..{MAX_SIDE} cells")
    names = names or _unique([form_name(spec_a), form_name(spec_b)])
    prim = [is_planar_input(s) and not str(s).lower().endswith(SUFFIXES) for s in (spec_a, spec_b)]
    models: list = [None, None]
    regions = [None if prim[k] else _region(s) for k, s in enumerate((spec_a, spec_b))]
    for k, s in enumerate((spec_a, spec_b)):
        if prim[k]:
            models[k] = _primitive_model(names[k], s)
    if prim[0] and prim[1]:
        pass
    elif prim[0] or prim[1]:
        k = 1 if prim[0] else 0
        target = models[1 - k].voxels
        r = regions[k]
        models[k] = _file_model(names[k], r, float(np.sqrt(r.area / target)), target)
    else:
        ra, rb = regions
        s = np.sqrt(rb.area / ra.area)  # B's lengths per A's at equal area
        side = max(ra.box[2] - ra.box[0], ra.box[3] - ra.box[1])
        side_b = max(rb.box[2] - rb.box[0], rb.box[3] - rb.box[1]) / s
        pitch = max(side, side_b) / resolution
        models[0] = _file_model(names[0], ra, pitch, None)
        models[1] = _file_model(names[1], rb, pitch * s, models[0].voxels)
    a, b = models
    diff = abs(a.voxels - b.voxels) / max(a.voxels, 1)
    if diff > 0.05:
        raise InputError(
            f"the cell counts of {a.name} ({a.voxels}) and {b.name} ({b.voxels}) differ by "
            f"{100 * diff:.1f}%; use primitives of equal area or raise `resolution`"
        )
    params = {
        "planar": True,
        "resolution": resolution,
        "pitch": [a.pitch, b.pitch],
        "voxels": [a.voxels, b.voxels],
        "count_difference": diff,
    }
    return a, b, params


def _unique(names: list[str]) -> list[str]:
    out = []
    for n in names:
        m, k = n, 2
        while m in out:
            m, k = f"{n}_{k}", k + 1
        out.append(m)
    return out


def check_pair(spec_a, spec_b) -> bool:
    """True when both inputs are 2D, False when both are meshes; InputError when mixed."""
    pa, pb = is_planar_input(spec_a), is_planar_input(spec_b)
    for spec, planar in ((spec_a, pa), (spec_b, pb)):
        t = str(spec).strip()
        if not planar and ":" in t and not Path(t).exists() and (pa or pb):
            raise InputError(
                f"unknown primitive {t.split(':', 1)[0]!r} in {t!r}; use square:N, rect:WxH "
                "or disk:N, or an SVG, PNG or JPEG file"
            )
    if pa != pb:
        two, three = (spec_a, spec_b) if pa else (spec_b, spec_a)
        raise InputError(
            f"{two} is a 2D input and {three} a 3D one: a puzzle is planar (two SVG/PNG/JPEG "
            "files or square:/rect:/disk: primitives) or spatial (two meshes), not both"
        )
    return pa
