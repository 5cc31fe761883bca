"""Static equilibrium of an assembled form: which loads can contact forces balance?

An independent check of steadiness beside the physics simulator (docs/sim.md,
"The static check"): rigid pieces, no time stepping, one linear programme
(HiGHS, scipy.optimize.linprog) per load. For a form (label grid, +z up,
voxel edge s mm), a support (the held piece; a table under it; or a floor it
lands on, at one of its six sides) and a load direction u (a unit vector: the inertial load every
piece feels, gravity is -z), it finds the largest factor lambda (in g) such
that forces on the pieces' contact faces balance lambda * m_i * g * u on every
free piece, forces and torques. The contact forces are:

* compressive normal forces at the corners of every face group (the faces
  two pieces share in one plane, `dissect.core.faces`), or rather at the
  corners of its convex hull, which is exact for rigid bodies;
* on a **clamped** group, the snug fit's friction at its centre, within
  |t1| + |t2| <= mu * p * (its area), whatever its normal forces;
* on the faces resting on a **floor**, Coulomb friction at each corner of
  their hull within |t1| + |t2| <= mu * (that corner's normal force), as the
  simulator's plane contacts (so it resists a twist about the normal);
* no friction anywhere else.

Why no Coulomb friction between pieces: a rigid programme can invent
self-stress. Normal forces that sandwich a piece cost nothing in equilibrium,
and the fit's friction can press pieces against their stops, so normal forces
between pieces that no load causes could buy friction from nothing (measured:
with no load at all, 69 form-weights of normal force on the unclamped faces
of a 16-piece form). Normal forces on a floor cannot be inflated that way
(they sum to the load), and the fit's friction is bounded by itself. So the
capacity found is exactly the limit load of rigid pieces with frictionless
contacts, the fit as a cohesive friction, and Coulomb friction on the floor:
a lower bound. The friction that loads cause between pieces (weight pressing
a piece onto a ledge) can only add to it; the simulator has it.

A landing differs from standing on a table in one way: while the floor stops
it, the whole form may turn (its angular acceleration is whatever the floor's
forces give it about its centre of mass, and each piece feels the inertial
load of that turn), since pieces that turn together have not come apart. A
form on a table must stand.

Units: lengths mm, forces in units of the form's weight, load factors in g.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import linprog
from scipy.sparse import coo_matrix, csr_matrix, hstack

from .faces import FaceGroups, face_groups
from .grid import DIR_NAMES, DIR_VECTORS

LOAD_CAP_G = 1000.0  # a load this large counts as held by the geometry alone (reported as this)


@dataclass(frozen=True)
class Material:
    """What the check needs of the print and the fit (units in the names)."""

    friction: float = 0.25
    fit_pressure_kpa: float = 30.0
    density_g_cm3: float = 1.24
    voxel_mm: float = 8.0


@dataclass
class _Contacts:
    """Contact data of a form against one support, for the programme: normal
    force points (NP), friction blocks (NF), bodies 0..n-1 the pieces and n
    the support."""

    n_lo: np.ndarray  # (NP,) body pushed along -normal
    n_hi: np.ndarray  # (NP,) body pushed along +normal
    n_axis: np.ndarray  # (NP,)
    n_point: np.ndarray  # (NP, 3) mm
    f_lo: np.ndarray  # (NF,)
    f_hi: np.ndarray  # (NF,)
    f_axis: np.ndarray  # (NF,) the normal axis of the block's plane
    f_point: np.ndarray  # (NF, 3) mm
    f_fixed: np.ndarray  # (NF,) a fixed limit (weights), or 0
    f_points: list  # (NF,) indices of the normal points whose sum bounds it (Coulomb), or []


@dataclass
class _Programme:
    A_eq: csr_matrix  # 6 rows per free piece, columns: normals, frictions[, the form's spin]
    A_ub: csr_matrix
    b_ub: np.ndarray
    nvar: int
    nn: int  # normal variables
    mass: np.ndarray  # (free,) the free pieces' share of the weight
    cache: dict = field(default_factory=dict)


def piece_ids(labels: np.ndarray) -> list[int]:
    return sorted(set(np.unique(labels).tolist()) - {0})


def largest_piece(labels: np.ndarray) -> int:
    """The piece a hand holds: the most voxels, the smallest id on ties (as in dissect sim)."""
    labels = np.asarray(labels)
    counts = np.bincount(labels.ravel())
    return max(piece_ids(labels), key=lambda i: (int(counts[i]), -i))


def _between_pieces(groups: FaceGroups, mat: Material, weight_mn: float) -> _Contacts:
    s = mat.voxel_mm
    n_lo, n_hi, n_axis, n_point = [], [], [], []
    f_lo, f_hi, f_axis, f_point, f_fixed = [], [], [], [], []
    fit_per_face = mat.friction * mat.fit_pressure_kpa * s * s / weight_mn  # kPa mm^2 = mN
    for g in range(len(groups)):
        hull = groups.point[groups.point_start[g] : groups.point_start[g + 1]]
        k = len(hull)
        n_lo += [groups.lo[g]] * k
        n_hi += [groups.hi[g]] * k
        n_axis += [groups.axis[g]] * k
        n_point.append(hull * s)
        if groups.clamped[g] and fit_per_face > 0:
            f_lo.append(groups.lo[g])
            f_hi.append(groups.hi[g])
            f_axis.append(groups.axis[g])
            f_point.append(groups.centre[g] * s)
            f_fixed.append(fit_per_face * groups.faces[g])
    return _Contacts(
        np.array(n_lo, int),
        np.array(n_hi, int),
        np.array(n_axis, int),
        np.concatenate(n_point) if n_point else np.zeros((0, 3)),
        np.array(f_lo, int),
        np.array(f_hi, int),
        np.array(f_axis, int),
        np.array(f_point, float).reshape(-1, 3),
        np.array(f_fixed, float),
        [[] for _ in f_lo],
    )


def _on_floor(labels: np.ndarray, ids: list[int], direction: int, mat: Material) -> _Contacts:
    """The faces by which the form rests on a floor plane normal to
    `direction` (a DIR_NAMES index) when the load points along it: the faces
    of the voxels on the extreme layer, each piece's faces there one group
    (normal forces at the corners of the hull of its faces, each with Coulomb
    friction within mu times its own normal force)."""
    from scipy.spatial import ConvexHull

    labels = np.asarray(labels)
    s = mat.voxel_mm
    ax, sign = direction // 2, 1 if direction % 2 == 0 else -1
    occ = np.argwhere(labels > 0)
    layer = occ[:, ax].max() if sign > 0 else occ[:, ax].min()
    plane = layer + 1 if sign > 0 else layer
    cells = occ[occ[:, ax] == layer]
    pieces = labels[tuple(cells.T)]
    t = [(ax + 1) % 3, (ax + 2) % 3]
    floor = len(ids)
    pos = {p: i for i, p in enumerate(ids)}
    n_lo, n_hi, n_axis, n_point = [], [], [], []
    f_lo, f_hi, f_axis, f_point, f_pts = [], [], [], [], []
    for p in sorted(set(pieces.tolist())):
        uv = cells[pieces == p][:, t]
        corners = np.unique(
            np.concatenate([uv + d for d in ((0, 0), (1, 0), (0, 1), (1, 1))]), axis=0
        )
        hull = corners[np.sort(ConvexHull(corners).vertices)]
        pts = np.zeros((len(hull), 3))
        pts[:, ax] = plane
        pts[:, t[0]], pts[:, t[1]] = hull[:, 0], hull[:, 1]
        lo, hi = (pos[p], floor) if sign > 0 else (floor, pos[p])
        first = len(n_lo)
        n_lo += [lo] * len(pts)
        n_hi += [hi] * len(pts)
        n_axis += [ax] * len(pts)
        n_point.append(pts * s)
        # friction at each corner, within mu * that corner's normal force, as
        # the simulator's plane contacts (sim/engine.py): friction spread over
        # the patch resists a twist about the normal, one force at its centre
        # cannot (a form whose centre of mass is not above its floor faces'
        # centre then held no sideways load at all)
        for k in range(len(pts)):
            f_lo.append(lo)
            f_hi.append(hi)
            f_axis.append(ax)
            f_point.append(pts[k] * s)
            f_pts.append([first + k])
    return _Contacts(
        np.array(n_lo, int),
        np.array(n_hi, int),
        np.array(n_axis, int),
        np.concatenate(n_point),
        np.array(f_lo, int),
        np.array(f_hi, int),
        np.array(f_axis, int),
        np.array(f_point, float).reshape(-1, 3),
        np.zeros(len(f_lo)),
        f_pts,
    )


def _join(a: _Contacts, b: _Contacts) -> _Contacts:
    off = len(a.n_lo)
    return _Contacts(
        np.concatenate([a.n_lo, b.n_lo]),
        np.concatenate([a.n_hi, b.n_hi]),
        np.concatenate([a.n_axis, b.n_axis]),
        np.concatenate([a.n_point, b.n_point]),
        np.concatenate([a.f_lo, b.f_lo]),
        np.concatenate([a.f_hi, b.f_hi]),
        np.concatenate([a.f_axis, b.f_axis]),
        np.concatenate([a.f_point, b.f_point]),
        np.concatenate([a.f_fixed, b.f_fixed]),
        a.f_points + [[k + off for k in pts] for pts in b.f_points],
    )


def _programme(
    c: _Contacts,
    centroid: np.ndarray,
    mass: np.ndarray,
    fixed: int,
    mu: float,
    inertia: np.ndarray | None = None,
) -> _Programme:
    """Equilibrium of every body but `fixed` (a piece index, or len(mass): the
    floor). With `inertia` ((n, 3, 3), kg mm^2 about each piece's centroid),
    the whole form may also turn as one rigid body (d'Alembert: three free
    angular accelerations and the inertial loads they put on every piece), so
    a form that tips over as a whole on a floor is not counted as coming apart."""
    n = len(mass)
    free = np.array([i for i in range(n) if i != fixed], int)
    row0 = np.full(n + 1, -1)
    row0[free] = 6 * np.arange(len(free))
    NP, NF = len(c.n_lo), len(c.f_lo)
    rows, cols, vals = [], [], []

    def add(body, point, axis, col, sign):
        """Unit force sign * e_axis at `point` (mm) on `body`, variable `col` (arrays)."""
        ok = row0[body] >= 0
        b, p, a, cl = body[ok], point[ok], axis[ok], col[ok]
        e = np.zeros((len(b), 3))
        e[np.arange(len(b)), a] = sign
        torque = np.cross(p - centroid[b], e)
        rows.append(row0[b] + a)
        cols.append(cl)
        vals.append(np.full(len(b), sign))
        for k in range(3):
            rows.append(row0[b] + 3 + k)
            cols.append(cl)
            vals.append(torque[:, k])

    col = np.arange(NP)
    add(c.n_hi, c.n_point, c.n_axis, col, 1.0)  # pushes the +side body along +axis
    add(c.n_lo, c.n_point, c.n_axis, col, -1.0)
    for j in (1, 2):
        ta = (c.f_axis + j) % 3
        col = NP + 2 * np.arange(NF) + (j - 1)
        add(c.f_hi, c.f_point, ta, col, 1.0)
        add(c.f_lo, c.f_point, ta, col, -1.0)
    nvar = NP + 2 * NF
    if inertia is not None:
        # angular acceleration alpha (in g per mm, three free variables) of the
        # whole form about its centre of mass c: piece i feels -m_i alpha x (c_i - c)
        # and, about its centroid, -I_i alpha (units of the weight, and of weight x mm)
        M = mass.sum()
        com = (mass[:, None] * centroid).sum(0) / M
        for i in free:
            r = centroid[i] - com
            for k in range(3):
                e = np.zeros(3)
                e[k] = 1.0
                f = -mass[i] / M * np.cross(e, r)
                t = -(inertia[i] @ e) / M
                rows.append(row0[i] + np.arange(6))
                cols.append(np.full(6, nvar + k))
                vals.append(np.concatenate([f, t]))
        nvar += 3
    A_eq = coo_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
        shape=(6 * len(free), nvar),
    ).tocsr()
    # friction pyramids: +-t1 +-t2 <= fixed + mu * (the normals named)
    ur, uc, uv, b = [], [], [], []
    r = 0
    for j in range(NF):
        for s1 in (1.0, -1.0):
            for s2 in (1.0, -1.0):
                ur += [r, r]
                uc += [NP + 2 * j, NP + 2 * j + 1]
                uv += [s1, s2]
                for k in c.f_points[j]:
                    ur.append(r)
                    uc.append(k)
                    uv.append(-mu)
                b.append(c.f_fixed[j])
                r += 1
    A_ub = coo_matrix((uv, (ur, uc)), shape=(r, nvar)).tocsr()
    return _Programme(A_eq, A_ub, np.array(b, float), nvar, NP, mass[free] / mass.sum())


def inertia_tensors(labels: np.ndarray, ids: list[int], voxel_mm: float, density_g_cm3: float):
    """(n, 3, 3) inertia tensors of the pieces about their centroids, kg mm^2 (solid voxels)."""
    out = []
    for p in ids:
        r = (np.argwhere(labels == p) + 0.5) * voxel_mm
        r -= r.mean(0)
        m1 = density_g_cm3 * voxel_mm**3 * 1e-6
        I = m1 * ((r * r).sum() * np.eye(3) - r.T @ r)
        I += len(r) * m1 * voxel_mm**2 / 6.0 * np.eye(3)
        out.append(I)
    return np.array(out)


def _load_column(prog: _Programme, u: np.ndarray) -> np.ndarray:
    """The inertial load m_i * u of every free piece, as the equilibrium rows hold it."""
    nfree = len(prog.mass)
    load = np.zeros(6 * nfree)
    for k in range(3):
        load[6 * np.arange(nfree) + k] = prog.mass * u[k]
    return load


def _force_bounds(prog: _Programme) -> list:
    """Normal forces push (>= 0); friction and spin variables take either sign."""
    return [(0, None)] * prog.nn + [(None, None)] * (prog.nvar - prog.nn)


def _max_load(prog: _Programme, u: np.ndarray) -> float:
    """The largest lambda (g, at most LOAD_CAP_G) with contact forces balancing
    lambda * m_i * u on every free piece."""
    key = tuple(np.round(u, 12))
    if key in prog.cache:
        return prog.cache[key]
    load = _load_column(prog, u)
    A = hstack([prog.A_eq, csr_matrix(load.reshape(-1, 1))], format="csr")
    A_ub = hstack([prog.A_ub, csr_matrix((prog.A_ub.shape[0], 1))], format="csr")
    c = np.zeros(prog.nvar + 1)
    c[-1] = -1.0
    bounds = _force_bounds(prog) + [(0, LOAD_CAP_G)]
    res = linprog(
        c,
        A_ub=A_ub if A_ub.shape[0] else None,
        b_ub=prog.b_ub if A_ub.shape[0] else None,
        A_eq=A,
        b_eq=np.zeros(A.shape[0]),
        bounds=bounds,
        method="highs",
    )
    out = max(0.0, float(res.x[-1])) if res.status == 0 else 0.0  # no -0.0 from round-off
    prog.cache[key] = out
    return out


def _feasible(prog: _Programme, u: np.ndarray, lam: float) -> bool:
    """Whether contact forces balance lam * m_i * u on every free piece: the
    question `_max_load(prog, u) >= lam` answers, as a feasibility programme
    (HiGHS stops at a first feasible point; about half the time of _max_load)."""
    key = tuple(np.round(u, 12))
    if key in prog.cache:
        return prog.cache[key] >= lam
    if lam > LOAD_CAP_G:
        return False
    res = linprog(
        np.zeros(prog.nvar),
        A_ub=prog.A_ub if prog.A_ub.shape[0] else None,
        b_ub=prog.b_ub if prog.A_ub.shape[0] else None,
        A_eq=prog.A_eq,
        b_eq=-lam * _load_column(prog, u),
        bounds=_force_bounds(prog),
        method="highs",
    )
    return res.status == 0


@dataclass(frozen=True)
class Load:
    """One test of the static check: a support and a load vector (g) on every piece."""

    name: str
    support: str  # "hand", "table" or a DIR_NAMES entry (a landing): StaticCheck.capacity
    load_g: tuple  # (3,) inertial load, g; gravity is (0, 0, -1)


class StaticCheck:
    """The static check of one form: programmes built once per support, then
    evaluated for any load (`capacity`, `holds`)."""

    def __init__(self, labels: np.ndarray, mat: Material, held: int | None = None):
        self.labels = labels = np.asarray(labels)
        self.mat = mat
        self.ids = piece_ids(labels)
        self.held = largest_piece(labels) if held is None else int(held)
        cnt = np.bincount(labels.ravel())
        s = mat.voxel_mm
        self.mass = np.array([cnt[i] for i in self.ids], float) * mat.density_g_cm3 * s**3 * 1e-6
        self.centroid = np.array([np.argwhere(labels == i).mean(0) + 0.5 for i in self.ids]) * s
        weight = self.mass.sum() * 9806.65
        self.groups = face_groups(labels, self.ids)
        self.pieces = _between_pieces(self.groups, mat, weight)
        self._progs: dict = {}

    def _prog(self, support: str) -> _Programme:
        if support not in self._progs:
            mu = self.mat.friction
            if support == "hand":
                fixed = self.ids.index(self.held)
                self._progs[support] = _programme(self.pieces, self.centroid, self.mass, fixed, mu)
            elif support == "table":
                c = _join(
                    self.pieces, _on_floor(self.labels, self.ids, DIR_NAMES.index("-z"), self.mat)
                )
                self._progs[support] = _programme(c, self.centroid, self.mass, len(self.ids), mu)
            else:  # a landing: the floor stops the form, which may turn as a whole meanwhile
                d = DIR_NAMES.index(support)
                c = _join(self.pieces, _on_floor(self.labels, self.ids, d, self.mat))
                inertia = inertia_tensors(
                    self.labels, self.ids, self.mat.voxel_mm, self.mat.density_g_cm3
                )
                self._progs[support] = _programme(
                    c, self.centroid, self.mass, len(self.ids), mu, inertia
                )
        return self._progs[support]

    def capacity(self, support: str, direction) -> float:
        """The largest load (g) along the unit vector `direction` that the form
        holds on `support`: "hand" (held by the held piece), "table" (standing
        on a floor below it, +z up, as designed), or "+x".."-z" (landing on a
        floor at that side, the form free to turn as a whole meanwhile)."""
        u = np.asarray(direction, float)
        return _max_load(self._prog(support), u / np.linalg.norm(u))

    def carries(self, load: Load) -> bool:
        """holds(load)[0] without the capacity: a feasibility programme."""
        v = np.asarray(load.load_g, float)
        size = float(np.linalg.norm(v))
        if size == 0:
            return True
        return _feasible(self._prog(load.support), v / size, size * (1 - 1e-9))

    def holds(self, load: Load) -> tuple[bool, float]:
        """(holds, capacity along the load's direction in g)."""
        v = np.asarray(load.load_g, float)
        size = float(np.linalg.norm(v))
        if size == 0:
            return True, LOAD_CAP_G
        cap = self.capacity(load.support, v)
        return cap >= size * (1 - 1e-9), cap


def check(labels: np.ndarray, mat: Material, loads: list[Load], held: int | None = None) -> dict:
    """The static report of a form (plain data, for sim.json): the largest load
    per axis direction in the hand and landing on a floor at that side (g), and
    each load's verdict. `steady` when every load holds."""
    sc = StaticCheck(labels, mat, held)
    hand = {n: _r(sc.capacity("hand", DIR_VECTORS[d])) for d, n in enumerate(DIR_NAMES)}
    landing = {n: _r(sc.capacity(n, DIR_VECTORS[d])) for d, n in enumerate(DIR_NAMES)}
    tests = []
    for ld in loads:
        ok, cap = sc.holds(ld)
        tests.append(
            {
                "test": ld.name,
                "support": ld.support,
                "load_g": [_r(x) for x in ld.load_g],
                "capacity_g": _r(cap),
                "pass": bool(ok),
            }
        )
    return {
        "steady": all(t["pass"] for t in tests),
        "held_piece": sc.held,
        "hand_g": hand,
        "landing_g": landing,
        "tests": tests,
    }


def _r(x: float, nd: int = 2) -> float:
    return float(round(float(x), nd))
