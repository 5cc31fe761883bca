"""Meshes -> solid voxel models (paper section 3).

Membership rule: a voxel belongs to the model when its CENTRE is inside the
mesh. "Inside" is decided by the generalized winding number (libigl's fast
winding number, Jacobson et al. 2013/Barill et al. 2018): |w| > 0.5. Unlike
ray parity it degrades gracefully on meshes with small holes or open parts
(the Utah teapot), and it tells us when the inside cannot be determined: if
many voxel centres have 0.25 < |w| < 0.75 the surface is too open to define
a solid and we refuse (exit 2).

After classification the model is made solid: enclosed cavities are filled
(scipy.ndimage.binary_fill_holes) and only the largest face-connected
component is kept (a puzzle form must be one piece of material).

Noticeability (section 5.1): N(v) = 0 for voxels whose six face neighbours are
all in the model (internal; the same 'boundary' rule as the checker uses),
otherwise the fraction a(v) of the voxel inside the mesh, estimated with a
4x4x4 stratified grid of sample points (measured accuracy: docs/voxelizer.md),
floored at 1/64 so that every exposed voxel counts as noticeable.

Two models (section 3): both meshes are scaled to the same volume, one pitch
is chosen so that the larger grid has about N voxels along its longest side,
then the second model's scale is fine-tuned (a few secant steps on the voxel
count, which grows like scale^3) until the two voxel counts are as close as
the grid allows (typically < 1 %, always checked against 5 %).
"""

from __future__ import annotations

import warnings as _warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy import ndimage

from dissect.core.errors import InputError
from dissect.core.grid import FACE6, boundary
from dissect.solver.stance import stance_warning, table_failures
from dissect.solver.upaxis import UpChoice, check_up, resolve_up, up_rotation

MESH_SUFFIXES = (".obj", ".stl", ".ply", ".off", ".glb", ".gltf")
SAMPLES_PER_AXIS = 4
MIN_RES, MAX_RES = 4, 64
MAX_AMBIGUOUS = 0.10  # share of inside centres with 0.25 < |w| < 0.75 we tolerate
MAX_COUNT_DIFFERENCE = 0.05  # the voxel counts of the forms may differ by this share at most


@dataclass
class MeshInfo:
    path: str
    triangles: int
    watertight_as_loaded: bool
    watertight: bool
    repaired: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    # loading normalises the mesh: loaded = rotation @ (file coordinates - centre) / unit
    centre: np.ndarray = field(default_factory=lambda: np.zeros(3))
    unit: float = 1.0
    up: UpChoice | None = None  # the mesh axis that became +z (solver.upaxis)


@dataclass
class VoxelModel:
    """One voxelized form. Grid axes are the rotated mesh axes; +z is up."""

    name: str
    occupancy: np.ndarray  # (nx, ny, nz) bool
    noticeability: np.ndarray  # (nx, ny, nz) float32 in [0, 1]; 0 outside and inside
    pitch: float  # voxel edge in the input mesh's units
    transform: np.ndarray  # 4x4: input mesh coordinates -> voxel coordinates
    mesh: MeshInfo | None = None

    @property
    def voxels(self) -> int:
        return int(self.occupancy.sum())

    @property
    def boundary_voxels(self) -> int:
        return int(boundary(self.occupancy).sum())

    def source(self) -> dict:
        """The puzzle.json `source` entry of this form."""
        return {
            "mesh": Path(self.mesh.path).name if self.mesh else None,
            "pitch": float(self.pitch),
            "transform": np.round(self.transform, 9).tolist(),
            "rule": "voxel centre inside (generalized winding number > 0.5)",
        } | (self.mesh.up.source() if self.mesh and self.mesh.up else {})


# ------------------------------------------------------------------ loading


def _normalisation(path, points: np.ndarray) -> tuple[np.ndarray, float]:
    """Centre (of the bounding box) and unit (a power of two near its
    longest side) that bring the mesh to about size 1 at the origin, so
    that the tolerances of the steps after it (vertex merging, hole filling,
    the winding number) do not depend on the file's units. A power of two
    scales exactly: a mesh and its copy scaled by 2^k voxelize alike."""
    with np.errstate(all="ignore"):
        lo, hi = points.min(0), points.max(0)
        size = float(np.max(hi - lo))
        centre = lo / 2 + hi / 2
    if not np.isfinite(size) or not np.isfinite(centre).all():
        raise InputError(f"{path}: the coordinates are too large to compute with (above 1e307)")
    if size <= 0:
        raise InputError(f"{path} has zero size (every vertex is at one point)")
    return centre, float(2.0 ** round(np.log2(size)))


def load_mesh(path, up: str = "z", *, up_param: str = "up"):
    """Load a mesh file with trimesh (scenes are merged), normalise it (see
    `_normalisation`), repair what trimesh can and rotate so that `up` (an
    axis, or "auto": solver.upaxis.resolve_up) becomes +z (errors name it
    `up_param`). Returns (Trimesh, MeshInfo); MeshInfo.centre and .unit take
    the result back to file coordinates, MeshInfo.up is the axis used."""
    import trimesh

    if not str(path).strip():
        raise InputError("the mesh file name is empty")
    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such file")
    if path.is_dir():
        raise InputError(f"{path} is a directory, not a mesh file")
    if path.stat().st_size == 0:
        raise InputError(f"{path} is empty")
    if path.suffix.lower() not in MESH_SUFFIXES:
        raise InputError(
            f"{path}: unsupported mesh format {path.suffix!r}; use one of "
            + ", ".join(s[1:].upper() for s in MESH_SUFFIXES)
        )
    check_up(up, up_param)
    kind = path.suffix[1:].upper()
    if kind in ("OBJ", "OFF"):  # text-only formats: binary data is not one, whatever
        # trimesh makes of it (with charset_normalizer installed it decodes anything)
        with open(path, "rb") as fh:
            if b"\0" in fh.read(65536):
                raise InputError(f"{path} is not a readable {kind} mesh (binary data)")
    try:
        with _warnings.catch_warnings():
            _warnings.simplefilter("ignore")
            loaded = trimesh.load(str(path), force="mesh", process=False)
    except Exception:  # trimesh (and the libraries it calls) raise many types for bad files
        raise InputError(f"{path} is not a readable {kind} mesh") from None
    if not isinstance(loaded, trimesh.Trimesh) or len(getattr(loaded, "faces", [])) == 0:
        raise InputError(f"{path} contains no triangles")
    faces = np.asarray(loaded.faces, dtype=np.int64)
    verts = np.asarray(loaded.vertices, dtype=float)
    if faces.ndim != 2 or faces.shape[1] != 3 or faces.min() < 0 or faces.max() >= len(verts):
        raise InputError(
            f"{path} is not a readable {kind} mesh (a triangle names a vertex it does not have)"
        )
    used, faces = np.unique(faces, return_inverse=True)
    verts, faces = verts[used], faces.reshape(-1, 3)
    bad = int((~np.isfinite(verts).all(1)).sum())
    if bad:
        raise InputError(
            f"{path}: {bad} {'vertex has' if bad == 1 else 'vertices have'} NaN or infinite "
            "coordinates; repair the mesh (the triangles using them have no shape)"
        )
    centre, unit = _normalisation(path, verts)
    # Drop UVs/normals so that vertices split at texture seams merge again.
    with np.errstate(all="ignore"):
        mesh = trimesh.Trimesh(vertices=(verts - centre) / unit, faces=faces, process=True)
    if len(mesh.faces) == 0 or mesh.bounds is None or not np.isfinite(mesh.vertices).all():
        raise InputError(f"{path} contains no valid triangles (every one has zero area)")
    info = MeshInfo(
        str(path),
        int(len(mesh.faces)),
        bool(mesh.is_watertight),
        False,
        centre=centre,
        unit=unit,
    )
    if not mesh.is_watertight:
        # Zero-area and duplicate faces are harmless to the winding number but
        # confuse hole filling; drop them only when repair is needed.
        mesh.update_faces(mesh.nondegenerate_faces())
        mesh.update_faces(mesh.unique_faces())
        mesh.remove_unreferenced_vertices()
        trimesh.repair.fill_holes(mesh)
        info.repaired.append("filled holes" if mesh.is_watertight else "tried to fill holes")
    if len(mesh.faces) == 0 or mesh.bounds is None:
        raise InputError(f"{path} contains no valid triangles (every one has zero area)")
    if not mesh.is_winding_consistent:
        trimesh.repair.fix_winding(mesh)
        info.repaired.append("fixed winding")
    if mesh.is_watertight and mesh.volume < 0:
        mesh.invert()
        info.repaired.append("inverted normals")
    info.watertight = bool(mesh.is_watertight)
    if not info.watertight:
        info.warnings.append(
            f"{path.name} is not watertight even after repair; the inside is "
            "decided by the winding number"
        )
    info.up = resolve_up(mesh, path.suffix, up, up_param)  # on the repaired mesh, file axes
    mesh.apply_transform(_affine(up_rotation(info.up.axis, up_param)))
    return mesh, info


def _affine(rot: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = rot
    return T


class InsideOracle:
    """Point-in-mesh by the generalized winding number (libigl)."""

    def __init__(self, mesh):
        self.V = np.ascontiguousarray(mesh.vertices, dtype=np.float64)
        self.F = np.ascontiguousarray(mesh.faces, dtype=np.int64)

    def winding(self, points: np.ndarray) -> np.ndarray:
        import igl

        if len(points) == 0:
            return np.zeros(0)
        return np.abs(
            igl.fast_winding_number(self.V, self.F, np.ascontiguousarray(points, dtype=np.float64))
        )


def _volume(mesh, oracle: InsideOracle, n: int = 64) -> float:
    """Mesh volume: exact for watertight meshes, else a winding-number
    estimate on an n^3 grid over the bounding box."""
    if mesh.is_watertight:
        return float(abs(mesh.volume))
    lo, hi = mesh.bounds
    axes = [lo[i] + (np.arange(n) + 0.5) * (hi[i] - lo[i]) / n for i in range(3)]
    pts = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    frac = float((oracle.winding(pts) > 0.5).mean())
    return frac * float(np.prod(hi - lo))


# --------------------------------------------------------------- voxelizing


def _classify(mesh, oracle: InsideOracle, pitch: float, offset: float = 0.0, lift: float = 0.0):
    """Centre-inside occupancy of the mesh at `pitch` on a grid centred on the
    mesh's bounding box, shifted by `offset` voxels along (1, 1, 1) and by
    `lift` more along +z. Returns (occupancy, origin of voxel 0, ambiguous share)."""
    lo, hi = mesh.bounds
    centre = (lo + hi) / 2
    # One voxel of margin; box faces that are whole multiples of the pitch fall
    # on lattice planes. A shifted grid needs one more layer on top.
    n = np.ceil((hi - lo) / pitch - 1e-9).astype(int) + 2
    origin = centre - n * pitch / 2 + offset * pitch
    origin[2] += lift * pitch
    dims = n + (1 if offset else 0) + (np.array([0, 0, 2]) if lift else 0)
    axes = [origin[i] + (np.arange(dims[i]) + 0.5) * pitch for i in range(3)]
    pts = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    w = oracle.winding(pts).reshape(tuple(dims))
    occ = w > 0.5
    amb = (w > 0.25) & (w < 0.75)
    share = float(amb.sum()) / max(1, int((w > 0.25).sum()))
    if occ.any():
        occ = ndimage.binary_fill_holes(occ, structure=FACE6)
        lab, n = ndimage.label(occ, structure=FACE6)
        if n > 1:
            sizes = np.bincount(lab.ravel())[1:]
            occ = lab == (int(np.argmax(sizes)) + 1)
    return occ, origin, share


def _crop(occ: np.ndarray, origin: np.ndarray, pitch: float):
    idx = np.argwhere(occ)
    lo, hi = idx.min(0), idx.max(0) + 1
    sl = tuple(slice(int(a), int(b)) for a, b in zip(lo, hi))
    return occ[sl], origin + lo * pitch


def _noticeability(
    occ: np.ndarray, origin: np.ndarray, pitch: float, oracle: InsideOracle
) -> np.ndarray:
    s = SAMPLES_PER_AXIS
    N = np.zeros(occ.shape, dtype=np.float32)
    bnd = np.argwhere(boundary(occ))
    if len(bnd) == 0:
        return N
    sub = (np.stack(np.meshgrid(*[np.arange(s)] * 3, indexing="ij"), -1).reshape(-1, 3) + 0.5) / s
    pts = origin + (bnd[:, None, :] + sub[None, :, :]) * pitch
    frac = (oracle.winding(pts.reshape(-1, 3)) > 0.5).reshape(len(bnd), -1).mean(1)
    N[tuple(bnd.T)] = np.maximum(frac, 1.0 / s**3)
    return N


def _model(name, info, oracle, pitch, occ, origin) -> VoxelModel:
    """Crop, sample noticeability and record the mesh -> voxel transform.
    `pitch` is in the loaded (normalised) mesh's units; the model's pitch
    and transform are in the file's units."""
    occ, origin = _crop(occ, origin, pitch)
    N = _noticeability(occ, origin, pitch, oracle)
    failures = table_failures(occ)
    if failures:
        info.warnings.append(stance_warning(name, failures))
    # file coords -> voxel coords: centre, scale to unit size, rotate up to +z,
    # shift to the grid, divide by pitch
    R = up_rotation(info.up.axis)
    T = np.eye(4)
    T[:3, :3] = R / (info.unit * pitch)
    T[:3, 3] = -(R @ info.centre / info.unit + origin) / pitch
    return VoxelModel(name, occ, N, pitch * info.unit, T, info)


def voxelize_one(path, resolution: int, up: str = "z", name: str | None = None) -> VoxelModel:
    """One mesh at `resolution` voxels along its longest side."""
    check_resolution(resolution)
    mesh, info = load_mesh(path, up)
    name = name or Path(path).stem
    oracle = InsideOracle(mesh)
    _check_volume(info, _volume(mesh, oracle), mesh)
    pitch = float(mesh.extents.max()) / resolution
    occ, origin, amb = _classify(mesh, oracle, pitch)
    _check_inside(info, occ, amb)
    return _model(name, info, oracle, pitch, occ, origin)


def check_resolution(resolution: int) -> None:
    if not isinstance(resolution, int) or not (MIN_RES <= resolution <= MAX_RES):
        raise InputError(f"`resolution` {resolution} is outside {MIN_RES}..{MAX_RES} voxels")


def _check_volume(info: MeshInfo, vol: float, mesh) -> None:
    if (
        not np.isfinite(vol)
        or vol <= 1e-12 * max(1e-300, float(np.prod(np.maximum(mesh.extents, 1e-300))))
        or vol <= 0
        or float(mesh.extents.min()) <= 0
    ):
        raise InputError(f"{info.path} has zero volume (a flat or open surface encloses nothing)")


def _check_inside(info: MeshInfo, occ: np.ndarray, amb: float) -> None:
    if not occ.any():
        raise InputError(
            f"{info.path}: no voxel centre lies inside the mesh at this resolution "
            "(it is too thin, or its surface is open); raise `resolution` or close the mesh"
        )
    if not info.watertight and amb > MAX_AMBIGUOUS:
        raise InputError(
            f"{info.path}: cannot determine the inside of the mesh ({100 * amb:.0f}% of "
            "the voxels near it are ambiguous); it is an open surface, close its holes"
        )


def voxelize_pair(
    path_a,
    path_b,
    resolution: int,
    *,
    up_a: str = "z",
    up_b: str = "z",
    names: tuple[str, str] | None = None,
) -> tuple[VoxelModel, VoxelModel, dict]:
    """Two meshes at one pitch with (nearly) equal voxel counts (section 3).

    Returns the two models and a dict of parameters (pitch, scales, counts)."""
    check_resolution(resolution)
    mesh_a, info_a = load_mesh(path_a, up_a, up_param="up_a")
    mesh_b, info_b = load_mesh(path_b, up_b, up_param="up_b")
    na, nb = names or form_names(path_a, path_b)
    oa, ob = InsideOracle(mesh_a), InsideOracle(mesh_b)
    va, vb = _volume(mesh_a, oa), _volume(mesh_b, ob)
    _check_volume(info_a, va, mesh_a)
    _check_volume(info_b, vb, mesh_b)
    # Same volume: express B in A's units scaled by s0 (voxelizing B's mesh at
    # pitch p / s is the same as scaling it by s and voxelizing at p).
    s0 = (va / vb) ** (1.0 / 3.0)
    pitch = max(float(mesh_a.extents.max()), float(mesh_b.extents.max()) * s0) / resolution
    occ_a, org_a, amb_a = _first_placement(mesh_a, oa, pitch)
    _check_inside(info_a, occ_a, amb_a)
    target = int(occ_a.sum())
    s, cnt, occ_b, org_b, amb_b, tried = _match_count(mesh_b, ob, pitch, s0, target)
    _check_inside(info_b, occ_b, amb_b)
    t = 1.0
    if abs(cnt - target) > 0.005 * target:
        # B's count moves in coarse jumps (an axis-aligned cube has only k^3
        # voxels): scale A towards B's count instead and keep the closer pair.
        t2, cnt_a, occ_a2, org_a2, amb_a2, tried_a = _match_count(mesh_a, oa, pitch, 1.0, cnt)
        tried += [(-a, o, f, c) for a, o, f, c in tried_a]  # negative scale marks A's search
        if abs(cnt_a - cnt) < abs(cnt - target) and amb_a2 <= MAX_AMBIGUOUS:
            t, target, occ_a, org_a = t2, cnt_a, occ_a2, org_a2
    diff = abs(cnt - target) / max(target, 1)
    if diff > MAX_COUNT_DIFFERENCE:
        raise InputError(
            f"the voxel counts of {na} ({target}) and {nb} ({cnt}) differ by "
            f"{100 * diff:.1f}% at resolution {resolution}; raise `resolution`"
        )
    ma = _model(na, info_a, oa, pitch / t, occ_a, org_a)
    mb = _model(nb, info_b, ob, pitch / s, occ_b, org_b)
    # in file units: pitch in MESH_A's; B's scales relative to them
    ab = info_a.unit / info_b.unit
    params = {
        "resolution": resolution,
        "pitch": pitch * info_a.unit,
        "scale_a": t,
        "scale_b": s * ab,
        "volume_scale_b": s0 * ab,
        "voxels": [ma.voxels, mb.voxels],
        "count_difference": diff,
        "count_search": [
            [float(a) * (ab if a > 0 else 1.0), float(o), float(f), int(c)] for a, o, f, c in tried
        ],
    }
    return ma, mb, params


# Grid placements (offset along (1, 1, 1), then along z: sub-voxel shifts of
# the grid over the mesh) tried when the default one leaves a form that cannot
# stand on a table (solver.stance): the xy and z half-voxel phases first.
STANCE_PLACEMENTS = (
    (0.5, 0.0),
    (0.5, -0.5),
    (0.0, 0.5),
    (0.25, 0.0),
    (0.75, 0.0),
    (0.25, 0.5),
    (0.75, -0.5),
)


def _first_placement(mesh, oracle, pitch):
    """The first model's grid at `pitch`: the default placement, or, when its
    form does not stand on a table (solver.stance) and another placement's
    does, the first such one. Returns (occ, origin, ambiguity)."""
    occ, org, amb = _classify(mesh, oracle, pitch)
    if not (occ.any() and table_failures(occ)):
        return occ, org, amb
    for off, lift in STANCE_PLACEMENTS:
        o2, g2, a2 = _classify(mesh, oracle, pitch, off, lift)
        if o2.any() and not table_failures(o2):
            return o2, g2, a2
    return occ, org, amb


def _match_count(mesh, oracle, pitch, s0, target, tolerance=0.005):
    """Fine-tune the scale s of the second model (voxelized at pitch / s) and
    its sub-voxel grid placement so its voxel count approaches `target`.

    Secant steps on s (count ~ s^3) come close; symmetric shapes change count
    in jumps of whole voxel shells, so the grid offset along (1, 1, 1) is then
    tried at the best scales. Stops once within `tolerance` (0.5 %). When the
    form found does not stand on a table as one rigid body (solver.stance),
    the other placements (STANCE_PLACEMENTS) are tried, each with its own
    secant steps: a form that stands, with a count up to MAX_COUNT_DIFFERENCE
    off, is preferred to one that does not (the caller then matches the other
    models to its count); the first that stands within `tolerance` ends the
    search.
    Returns (scale, count, occ, origin, ambiguity, tried), tried holding
    (scale, offset, lift, count) of every grid evaluated."""
    tried = []
    best = None  # (scale, count, occ, origin, ambiguity, table loads failed or None)

    def within(cnt):
        return abs(cnt - target) <= tolerance * target

    def near(cnt):  # close enough for a form that stands to beat one that does not
        return abs(cnt - target) <= MAX_COUNT_DIFFERENCE * target

    def key(c):
        diff = abs(c[1] - target)
        return (1, 0, diff) if c[5] is None else (0, c[5], diff)

    def evaluate(s, off, lift=0.0, stance=False):
        nonlocal best
        occ, org, amb = _classify(mesh, oracle, pitch / s, off, lift)
        cnt = int(occ.sum())
        tried.append((s, off, lift, cnt))
        nfail = len(table_failures(occ)) if stance and near(cnt) else None
        cand = (s, cnt, occ, org, amb, nfail)
        if best is None or key(cand) < key(best):
            best = cand
        return cnt

    def done():
        return within(best[1])

    s = s0
    for _ in range(5):
        cnt = evaluate(s, 0.0)
        if done() or cnt == 0:
            break
        s = s * (target / cnt) ** (1.0 / 3.0)
    scales = sorted(
        {round(t[0], 12) for t in tried},
        key=lambda v: abs(
            min((t[3] for t in tried if round(t[0], 12) == v), key=lambda c: abs(c - target))
            - target
        ),
    )[:2]
    for sc in scales:
        for off in (0.5, 0.25, 0.75):
            if done():
                break
            evaluate(sc, off)
    nfail = len(table_failures(best[2])) if near(best[1]) else 0
    if nfail:
        best = found = best[:5] + (nfail,)
        for off, lift in STANCE_PLACEMENTS:
            s = best[0]
            for _ in range(4):
                cnt = evaluate(s, off, lift, stance=True)
                if within(cnt) or cnt == 0:
                    break
                s = s * (target / cnt) ** (1.0 / 3.0)
            if best[5] == 0 and within(best[1]):
                break
        if best[5] >= found[5]:
            best = found  # no placement stands better: the first match, as without the search
    s, cnt, occ, org, amb, _ = best
    return s, cnt, occ, org, amb, tried


def form_names(*paths) -> list[str]:
    names = []
    for p in paths:
        stem = Path(p).stem or "form"
        name, k = stem, 2
        while name in names:
            name, k = f"{stem}_{k}", k + 1
        names.append(name)
    return names


def voxelize_models(paths, resolution: int, *, ups, names=None) -> tuple[list[VoxelModel], dict]:
    """Two or more meshes at one pitch with (nearly) equal voxel counts (section 3,
    extended to three or more forms): two as voxelize_pair; with more, every mesh
    is scaled to the first one's volume and its scale fine-tuned until its voxel
    count is within 0.5 % of the first one's; when one cannot get there (a cube's
    count moves in jumps of whole shells), every other mesh is matched to that
    one's count instead, and the closer of the two is kept (at most 5 % off).
    `ups`: the up axis of each mesh. Returns the models and a dict of parameters
    (pitch in the first mesh's units, each mesh's scale relative to them, counts)."""
    paths, ups = list(paths), list(ups)
    names = list(names or form_names(*paths))
    if len(paths) == 2:
        a, b, params = voxelize_pair(*paths, resolution, up_a=ups[0], up_b=ups[1], names=names)
        return [a, b], params
    check_resolution(resolution)
    flags = ["up_a", "up_b"] + ["up_more"] * (len(paths) - 2)  # the parameter each axis is
    loaded = [load_mesh(p, u, up_param=f) for p, u, f in zip(paths, ups, flags)]
    oracles = [InsideOracle(m) for m, _ in loaded]
    vols = [_volume(m, o) for (m, _), o in zip(loaded, oracles)]
    for (m, info), v in zip(loaded, vols):
        _check_volume(info, v, m)
    s0 = [(vols[0] / v) ** (1.0 / 3.0) for v in vols]  # same volume as the first mesh
    pitch = max(float(m.extents.max()) * s for (m, _), s in zip(loaded, s0)) / resolution
    occ, org, amb = _first_placement(loaded[0][0], oracles[0], pitch)
    _check_inside(loaded[0][1], occ, amb)

    def matched(target, fixed):
        """Every mesh's (scale, count, occ, origin, ambiguity, tried) for `target`,
        the meshes in `fixed` as they are."""
        out = dict(fixed)
        for k in range(len(paths)):
            if k not in out:
                out[k] = _match_count(loaded[k][0], oracles[k], pitch, s0[k], target)
        return [out[k] for k in range(len(paths))]

    def worst(res, target):
        return max(abs(r[1] - target) / max(target, 1) for r in res)

    target = int(occ.sum())
    res = matched(target, {0: (1.0, target, occ, org, amb, [])})
    if worst(res, target) > 0.005:
        k = max(range(len(res)), key=lambda i: abs(res[i][1] - target))
        t2 = res[k][1]
        alt = matched(t2, {k: res[k]})
        if worst(alt, t2) < worst(res, target) and all(r[4] <= MAX_AMBIGUOUS for r in alt):
            res, target = alt, t2
    models, scales, tried = [], [], []
    for k, (sc, cnt, occ_k, org_k, amb_k, t_k) in enumerate(res):
        mesh, info = loaded[k]
        _check_inside(info, occ_k, amb_k)
        diff = abs(cnt - target) / max(target, 1)
        if diff > MAX_COUNT_DIFFERENCE:
            raise InputError(
                f"the voxel counts of {names[0]} ({res[0][1]}) and {names[k]} ({cnt}) differ by "
                f"{100 * diff:.1f}% at resolution {resolution}; raise `resolution`"
            )
        models.append(_model(names[k], info, oracles[k], pitch / sc, occ_k, org_k))
        unit = loaded[0][1].unit / info.unit
        scales.append(sc * unit)
        tried.append([[float(a) * unit, float(o), float(f), int(c)] for a, o, f, c in t_k])
    params = {
        "resolution": resolution,
        "pitch": pitch * loaded[0][1].unit,
        "scales": scales,
        "voxels": [m.voxels for m in models],
        "count_difference": worst(res, target),
        "count_search": tried,
    }
    return models, params
