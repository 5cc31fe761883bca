"""Which mesh axis points up: as given, or chosen (`up = "auto"`, the default).

The up axis is one of the six axis directions of the mesh file (x, y, z, -x,
-y, -z); it becomes +z, the puzzle's up (docs/puzzle-format.md). Only these six
are considered so that the voxel grid stays aligned with the file's axes (a
shape modelled along them is voxelized without staircases).

`auto` decides, for each input on its own (`resolve_up`, one call per mesh):

1. the format defines it: glTF (.gltf, .glb) is +Y up (glTF 2.0 specification,
   "Coordinate System and Units"), so y, whatever the shape;
2. otherwise the format's usual up axes, in order: OBJ y then z (most OBJ
   exporters write +Y up), STL, PLY and OFF z then y (3D-printing tools
   read STL as +Z up): the first on which the shape stands, i.e. whose
   toppling acceleration (below) is at least STANDS_G;
3. if it stands on neither, the most stable of the six: the largest toppling
   acceleration; ties (equal to 1e-6) go to the earlier of TIE_ORDER.

Why not always the most stable pose: measured on the test meshes
(docs/voxelizer.md, "The up axis"), it lays the chair on its back and turns
the stool and the bowl upside down (an upturned bowl stands better than an
upright one); steps 1-2 keep a shape as its file has it whenever it stands so.

The toppling acceleration of a pose, in g: the horizontal acceleration (a
shake of the table) that tips the rigid shape over an edge of its support
polygon, d / h, where h is the height of the centre of mass above the table
and d the distance from its projection to the nearest edge of the support
polygon (negative when it lies outside: the shape falls over). The support
polygon is the convex hull of the mesh within SUPPORT_BAND of the lowest
point (a share of the longest side; a voxel at resolution 16 is 1/16), so that a
curved or slightly uneven bottom still has an area, as its voxels will. The
centre of mass is trimesh's for a watertight mesh, else the mean of a 40^3
grid of points inside by the generalized winding number (the voxelizer's rule).

Coordinates are the loaded mesh's (file axes, normalised); no unit matters:
d / h is a ratio.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dissect.core.errors import InputError

AUTO = "auto"

UP_AXES = {
    # name: rotation taking that mesh axis to +z (proper rotations)
    "z": np.eye(3),
    "-z": np.array([[1, 0, 0], [0, -1, 0], [0, 0, -1]]),
    "y": np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]]),
    "-y": np.array([[1, 0, 0], [0, 0, 1], [0, -1, 0]]),
    "x": np.array([[0, 0, -1], [0, 1, 0], [1, 0, 0]]),
    "-x": np.array([[0, 0, 1], [0, 1, 0], [-1, 0, 0]]),
}
UP_AXES.update({"+" + k: v for k, v in list(UP_AXES.items()) if not k.startswith("-")})

FORMAT_UP = {".gltf": "y", ".glb": "y"}  # formats that define their up axis
USUAL_UP = {".obj": ("y", "z"), ".stl": ("z", "y"), ".ply": ("z", "y"), ".off": ("z", "y")}
TIE_ORDER = ("z", "y", "x", "-z", "-y", "-x")  # step 3's ties: today's z first, + before -
STANDS_G = 0.1  # a pose stands when 0.1 g (a 5.7 degree tilt) does not tip it: a plate
# thinner than 1/10 of its height does not stand on its edge
SUPPORT_BAND = 0.02  # support polygon: the mesh within 2 % of its longest side of the table
COM_GRID = 40  # points per axis of the inside grid of a mesh that is not watertight


def up_rotation(axis: str, param: str = "up") -> np.ndarray:
    """The rotation taking mesh axis `axis` to +z; InputError naming `param` otherwise."""
    key = str(axis).strip().lower()
    if key not in UP_AXES:
        raise InputError(f"`{param}` {axis!r} is not an axis; use one of x, y, z, -x, -y, -z")
    return UP_AXES[key].astype(float)


def check_up(up: str, param: str = "up") -> None:
    """InputError naming `param` unless `up` is an axis or "auto" (before any work)."""
    if str(up).strip().lower() != AUTO:
        up_rotation(up, param)


@dataclass(frozen=True)
class UpChoice:
    """The up axis of one mesh and how it was decided.

    rule: "given" (the caller's axis), "format" (step 1), "usual" (step 2)
    or "most stable" (step 3); toppling_g: the toppling acceleration of
    each of the six axes (auto steps 2-3 only)."""

    axis: str
    rule: str = "given"
    why: str = ""
    toppling_g: dict = field(default_factory=dict)

    @property
    def auto(self) -> bool:
        return self.rule != "given"

    @property
    def signed(self) -> str:
        """The axis as +x .. -z."""
        a = self.axis.strip().lower()
        return a if a[0] in "+-" else "+" + a

    def source(self) -> dict:
        """The optional keys of a form's puzzle.json `source` (auto only; a
        given axis adds none, so such a puzzle is as it was before auto)."""
        if not self.auto:
            return {}
        out = {"up": self.axis, "up_auto": {"rule": self.rule, "why": self.why}}
        if self.toppling_g:
            out["up_auto"]["toppling_g"] = self.toppling_g
        return out

    def note(self, name: str) -> str:
        """One line for the terminal: which axis of `name` is up, and why."""
        how = f"auto: {self.why}" if self.auto else "given"
        return f"up of {name}: {self.signed} ({how})"


def resolve_up(mesh, suffix: str, up: str, param: str = "up") -> UpChoice:
    """The up axis of one loaded mesh (a trimesh.Trimesh in file axes) read
    from a file ending in `suffix`: `up` itself when it is an axis, else the
    rule of the module doc. InputError naming `param` for anything else."""
    key = str(up).strip().lower()
    if key != AUTO:
        up_rotation(up, param)
        return UpChoice(up)
    suffix = suffix.lower()
    if suffix in FORMAT_UP:
        axis = FORMAT_UP[suffix]
        return UpChoice(axis, "format", f"{suffix[1:]} files are +{axis.upper()} up")
    scores = toppling_accelerations(mesh)
    shown = {f"+{a}" if a[0] != "-" else a: round(v, 4) for a, v in scores.items()}
    for axis in USUAL_UP.get(suffix, ()):
        if scores[axis] >= STANDS_G:
            why = f"stands on its usual {suffix[1:]} axis (tips at {scores[axis]:.2f} g)"
            return UpChoice(axis, "usual", why, shown)
    best = max(TIE_ORDER, key=lambda a: (round(scores[a], 6), -TIE_ORDER.index(a)))
    why = f"the most stable pose (tips at {scores[best]:.2f} g)"
    return UpChoice(best, "most stable", why, shown)


def toppling_accelerations(mesh) -> dict[str, float]:
    """The toppling acceleration (g) of the mesh standing with each axis of
    TIE_ORDER up (the module doc)."""
    V = np.asarray(mesh.vertices, dtype=float)
    edges = np.asarray(mesh.edges_unique, dtype=np.int64)
    com = centre_of_mass(mesh)
    band = SUPPORT_BAND * float(np.max(mesh.extents))
    return {a: _toppling(V, edges, com, UP_AXES[a].astype(float), band) for a in TIE_ORDER}


def _toppling(V, edges, com, R, band) -> float:
    from scipy.spatial import ConvexHull, QhullError

    P, c = V @ R.T, R @ com
    z0 = float(P[:, 2].min())
    top = z0 + band
    # the mesh below the plane z = top: its vertices and where its edges cross the plane
    a, b = P[edges[:, 0]], P[edges[:, 1]]
    cross = (a[:, 2] - top) * (b[:, 2] - top) < 0
    t = (top - a[cross, 2]) / (b[cross, 2] - a[cross, 2])
    pts = np.vstack(
        [P[P[:, 2] <= top, :2], a[cross, :2] + t[:, None] * (b[cross, :2] - a[cross, :2])]
    )
    height = float(c[2]) - z0
    if height <= 0:
        return 0.0
    try:
        hull = ConvexHull(pts)
    except (QhullError, ValueError):  # a point or a line: no area to stand on
        return 0.0
    # hull.equations: n . p + offset <= 0 inside, |n| = 1: the margin is the least -(n . c + offset)
    margin = float(np.min(-(hull.equations[:, :2] @ c[:2] + hull.equations[:, 2])))
    return margin / height


def centre_of_mass(mesh) -> np.ndarray:
    """Of the solid: trimesh's for a watertight mesh, else the mean of the
    COM_GRID^3 bounding-box grid points inside by the winding number."""
    if mesh.is_watertight:
        return np.asarray(mesh.center_mass, dtype=float)
    import igl

    lo, hi = mesh.bounds
    n = COM_GRID
    axes = [lo[i] + (np.arange(n) + 0.5) * (hi[i] - lo[i]) / n for i in range(3)]
    pts = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    w = np.abs(
        igl.fast_winding_number(
            np.ascontiguousarray(mesh.vertices, dtype=np.float64),
            np.ascontiguousarray(mesh.faces, dtype=np.int64),
            pts,
        )
    )
    inside = pts[w > 0.5]
    return inside.mean(0) if len(inside) else (lo + hi) / 2
