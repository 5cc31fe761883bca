"""The rigid-body engine of `dissect sim`: pieces, their faces, planes (numba).

One assembled form is a set of rigid pieces that touch each other at the
faces the assembly gives them (dissect.core.faces) and touch the world only at
horizontal planes: a hard floor, the top sheet of a blanket, a table top.
One piece may be held (driven kinematically: the hand). Every step solves all
contacts together, the snug fit's friction among them, as one problem:

* normal forces at the corner points of every face group (compressive) and
  at every piece corner that reaches a plane;
* friction at the centre of every face group and at every plane corner,
  within mu * (its normal forces), plus, on a clamped group, the snug fit's
  mu * p * (area x the fraction still facing, fading as the faces open or
  turn apart) (docs/sim.md, "The snug fit"): a load that presses a piece
  onto a clamped face adds Coulomb friction to the fit's there. The normal
  forces here are only those the loads and motions cause (pieces start
  unstressed), so none of them is invented prestress.

The solver is projected Gauss-Seidel on velocities (sequential impulses),
warm-started from the last step's impulses: the contacts between pieces
persist (they are the assembly's faces), so a form at rest keeps the
impulses that hold it and converges to exact equilibrium instead of creeping.
Contacts ahead of a piece are speculative (a closing gap is allowed to close
within the step and no further), penetration is removed by a separate
position pass that adds no velocity (split impulse), and restitution acts on
plane impacts faster than `RESTITUTION_MIN_MM_S`. Friction blocks are 2D and
projected onto a disc. The fit's and Coulomb's friction dissipate; the
position pass stores nothing; so the engine adds no energy (checked by an
energy audit in tests/test_sim_engine.py).

Why our own engine and not Bullet's contacts with friction patches beside
them (the model before this one, docs/sim.md "Why not Bullet's contacts"):
Bullet has no friction constraint with a limit independent of the normal
force between rigid bodies, so the fit was applied as external forces solved
on free bodies; blind to the contacts, that network spent its friction on
motions the contacts stop and let hanging forms fall at any fit pressure,
and Bullet's own solver creeps on networks of 16-19 pieces even without it.

Units: millimetres, kilograms, seconds; impulses in kg mm / s; +z up.
Body frames are the form's axes with the origin at the piece's centroid.
"""

from __future__ import annotations

import numpy as np
from numba import njit

G_MM_S2 = 9806.65  # standard gravity
RESTITUTION_MIN_MM_S = 100.0  # slower impacts do not bounce (resting contacts stay at rest)
SLOP_VOX = 1e-3  # penetration the position pass leaves (voxels)
POSITION_GAIN = 0.2  # share of the penetration the position pass removes per step
SPECULATIVE_VOX = 0.25  # face-group corners further apart than this are not contacts
SUPPORT_TOL = 0.1  # voxels: a corner this close to the other piece's face still touches it

# platform kinds (the plane under the assembly)
NO_PLANE, FLOOR, TABLE, SHEET = 0, 1, 2, 3


@njit(cache=True)
def _quat_to_matrix(q):
    w, x, y, z = q[0], q[1], q[2], q[3]
    R = np.empty((3, 3))
    R[0, 0] = 1 - 2 * (y * y + z * z)
    R[0, 1] = 2 * (x * y - z * w)
    R[0, 2] = 2 * (x * z + y * w)
    R[1, 0] = 2 * (x * y + z * w)
    R[1, 1] = 1 - 2 * (x * x + z * z)
    R[1, 2] = 2 * (y * z - x * w)
    R[2, 0] = 2 * (x * z - y * w)
    R[2, 1] = 2 * (y * z + x * w)
    R[2, 2] = 1 - 2 * (x * x + y * y)
    return R


@njit(cache=True)
def _cross(a, b):
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


@njit(cache=True)
def _supported(px, py, off, wu, wv, win):
    """Does the window cell set contain the point (window coordinates) within SUPPORT_TOL?"""
    iu0 = int(np.floor(px - SUPPORT_TOL))
    iu1 = int(np.floor(px + SUPPORT_TOL))
    iv0 = int(np.floor(py - SUPPORT_TOL))
    iv1 = int(np.floor(py + SUPPORT_TOL))
    for iu in range(iu0, iu1 + 1):
        if iu < 0 or iu >= wu:
            continue
        for iv in range(iv0, iv1 + 1):
            if iv < 0 or iv >= wv:
                continue
            if win[off + iu * wv + iv]:
                return True
    return False


@njit(cache=True)
def _overlap(g, s1, s2, face_start, face_uv, win_origin, win_shape, win_start, win):
    """Fraction of group g's faces still facing the hi piece after it slid by (s1, s2) voxels."""
    off, wu, wv = win_start[g], win_shape[g, 0], win_shape[g, 1]
    total = 0.0
    n = face_start[g + 1] - face_start[g]
    for f in range(face_start[g], face_start[g + 1]):
        lu = face_uv[f, 0] - win_origin[g, 0] - s1
        lv = face_uv[f, 1] - win_origin[g, 1] - s2
        cu0 = int(np.floor(lu))
        cv0 = int(np.floor(lv))
        for cu in range(cu0, cu0 + 2):
            if cu < 0 or cu >= wu:
                continue
            ou = min(lu + 1.0, cu + 1.0) - max(lu, float(cu))
            if ou <= 0:
                continue
            for cv in range(cv0, cv0 + 2):
                if cv < 0 or cv >= wv:
                    continue
                ov = min(lv + 1.0, cv + 1.0) - max(lv, float(cv))
                if ov > 0 and win[off + cu * wv + cv]:
                    total += ou * ov
    return total / max(n, 1)


@njit(cache=True)
def _ramp(x, start, end):
    if x <= start:
        return 1.0
    if x >= end:
        return 0.0
    return (end - x) / (end - start)


@njit(cache=True)
def _set_row(R, k, a, b, ra, rb, n, Iinv, im3, dst_n, dst_aa, dst_ab, dst_ia, dst_ib):
    """Fill row k (relative velocity of b against a at their levers ra, rb
    along n): the arms r x n, their images under I^-1, and return the
    inverse of the row's effective mass (0 when neither body can move)."""
    ax = ra[1] * n[2] - ra[2] * n[1]
    ay = ra[2] * n[0] - ra[0] * n[2]
    az = ra[0] * n[1] - ra[1] * n[0]
    bx = rb[1] * n[2] - rb[2] * n[1]
    by = rb[2] * n[0] - rb[0] * n[2]
    bz = rb[0] * n[1] - rb[1] * n[0]
    kk = 0.0
    for c in range(3):
        dst_n[k, c] = n[c]
        kk += n[c] * n[c] * (im3[a, c] + im3[b, c])
    dst_aa[k, 0], dst_aa[k, 1], dst_aa[k, 2] = ax, ay, az
    dst_ab[k, 0], dst_ab[k, 1], dst_ab[k, 2] = bx, by, bz
    for c in range(3):
        ia = Iinv[a, c, 0] * ax + Iinv[a, c, 1] * ay + Iinv[a, c, 2] * az
        ib = Iinv[b, c, 0] * bx + Iinv[b, c, 1] * by + Iinv[b, c, 2] * bz
        dst_ia[k, c] = ia
        dst_ib[k, c] = ib
    kk += ax * dst_ia[k, 0] + ay * dst_ia[k, 1] + az * dst_ia[k, 2]
    kk += bx * dst_ib[k, 0] + by * dst_ib[k, 1] + bz * dst_ib[k, 2]
    return kk


@njit(cache=True)
def _rel_vel(k, a, b, v, w, dn, daa, dab):
    """n . (v_b + w_b x r_b - v_a - w_a x r_a) of row k."""
    s = 0.0
    for c in range(3):
        s += dn[k, c] * (v[b, c] - v[a, c]) + dab[k, c] * w[b, c] - daa[k, c] * w[a, c]
    return s


@njit(cache=True)
def _push(k, a, b, dl, v, w, im3, dn, dia, dib):
    """Apply impulse dl along row k: +dl to b, -dl to a."""
    for c in range(3):
        v[b, c] += im3[b, c] * dn[k, c] * dl
        v[a, c] -= im3[a, c] * dn[k, c] * dl
        w[b, c] += dib[k, c] * dl
        w[a, c] -= dia[k, c] * dl


@njit(cache=True)
def step(
    # bodies
    x,
    q,
    v_in,
    w_in,
    inv_m0,
    Iinv_form,
    cent,
    kinematic,
    # face groups
    g_lo,
    g_hi,
    g_axis,
    g_centre_mm,
    g_clamped,
    g_fit_mn,
    point_start,
    point_group,
    point_mm,
    point_vox,
    face_start,
    face_uv,
    win_origin,
    win_shape,
    win_start,
    win,
    # plane corners per body
    corner_start,
    corner_rel,
    # platform: kind, state [z, vx, vy, vz], sheet parameters
    plane_kind,
    plane,
    sheet_params,
    # persistent impulses (warm start)
    lam_n,
    lam_f,
    lam_cn,
    lam_cf,
    # settings
    dt,
    gravity,
    voxel_mm,
    mu,
    restitution,
    release_vox,
    release_cos,
    iterations,
    pos_iterations,
    out,
):
    """One step of length dt, in place (x, q, v, w, the platform state and the
    impulses). Positions are of the centroids (world mm), `cent` the centroids
    in the form frame (mm), points and group centres form mm. `out` (4,)
    receives: sweeps used, contacts active between pieces, plane contacts
    active, fit groups at their limit."""
    nb = x.shape[0]
    P = nb  # the platform's index in the velocity arrays
    G = g_lo.shape[0]
    N = point_mm.shape[0]
    C = corner_rel.shape[0]
    # ---------------------------------------------------------------- bodies
    v = np.zeros((nb + 1, 3))
    w = np.zeros((nb + 1, 3))
    im3 = np.zeros((nb + 1, 3))
    Iinv = np.zeros((nb + 1, 3, 3))
    R = np.empty((nb, 3, 3))
    total_m = 0.0
    for i in range(nb):
        R[i] = _quat_to_matrix(q[i])
        v[i] = v_in[i]
        w[i] = w_in[i]
        total_m += 1.0 / inv_m0[i]
        if not kinematic[i]:
            im3[i, 0] = im3[i, 1] = im3[i, 2] = inv_m0[i]
            Iinv[i] = R[i] @ Iinv_form[i] @ R[i].T
            v[i, 2] -= gravity * dt
    v[P, 0], v[P, 1], v[P, 2] = plane[1], plane[2], plane[3]
    pz = plane[0]
    if plane_kind == SHEET:
        m_s, k_b, c_in, c_out, rest_z, stop_z = (
            sheet_params[0],
            sheet_params[1],
            sheet_params[2],
            sheet_params[3],
            sheet_params[4],
            sheet_params[5],
        )
        if pz <= stop_z and v[P, 2] <= 0.0:
            # squeezed through: the sheet lies on the floor under the blanket,
            # as rigid as that floor for this step
            v[P, 2] = 0.0
        else:
            # The blanket's spring and damper act on the sheet implicitly
            # (backward Euler, the force at the end of the step): explicitly, the
            # damper's c dt / m_s is about 10 at 1 ms for a sheet of 1 % of the
            # puzzle, far past the explicit limit of 2, and the kicks it left to
            # the contacts moved the first pieces to touch by an amount in
            # proportion to the step (docs/sim.md, "The blanket, integrated
            # implicitly"). Contact impulses then meet the sheet's inertia
            # together with the spring's and damper's, m_s + c dt + k dt^2.
            squeeze = rest_z - pz
            vz = v[P, 2]
            m_eff = m_s
            new = vz - gravity * dt
            if squeeze > 0:
                c = c_out if vz > 0 else c_in
                m_imp = m_s + c * dt + k_b * dt * dt
                v_imp = (m_s * vz + dt * (k_b * squeeze - m_s * gravity)) / m_imp
                if k_b * (squeeze - dt * v_imp) - c * v_imp > 0.0:  # a blanket only pushes
                    new, m_eff = v_imp, m_imp
            v[P, 2] = new
            im3[P, 2] = 1.0 / m_eff  # the sheet gives way only vertically
    # ------------------------------------------------------------ normal rows
    M = N + C
    ra_ = np.empty(3)
    rb_ = np.empty(3)
    nv = np.empty(3)
    r_a = np.zeros(M, np.int64)
    r_b = np.zeros(M, np.int64)
    dn = np.zeros((M, 3))
    daa = np.zeros((M, 3))
    dab = np.zeros((M, 3))
    dia = np.zeros((M, 3))
    dib = np.zeros((M, 3))
    rk = np.zeros(M)
    rbias = np.zeros(M)
    rgap = np.zeros(M)
    rlam = np.zeros(M)
    rsrc = np.zeros(M, np.int64)  # persistent index: point p, or N + corner c
    # friction blocks (two rows each)
    B = G + C
    f_a = np.zeros(B, np.int64)
    f_b = np.zeros(B, np.int64)
    fn = np.zeros((2 * B, 3))
    faa = np.zeros((2 * B, 3))
    fab = np.zeros((2 * B, 3))
    fia = np.zeros((2 * B, 3))
    fib = np.zeros((2 * B, 3))
    fK = np.zeros((B, 2, 2))
    ffix = np.zeros(B)
    fmu = np.zeros(B)
    f_n0 = np.zeros(B, np.int64)  # normal rows bounding it: f_n0 .. f_n1
    f_n1 = np.zeros(B, np.int64)
    flam = np.zeros((B, 2))
    fsrc = np.zeros(B, np.int64)  # group g, or G + corner c
    m = 0
    nf = 0
    active_pp = 0
    for g in range(G):
        a, b, ax = g_lo[g], g_hi[g], g_axis[g]
        t1i, t2i = (ax + 1) % 3, (ax + 2) % 3
        Ra, Rb = R[a], R[b]
        ca = g_centre_mm[g]
        pa = x[a] + Ra @ (ca - cent[a])
        pb = x[b] + Rb @ (ca - cent[b])
        d = pb - pa
        s1 = (Ra[0, t1i] * d[0] + Ra[1, t1i] * d[1] + Ra[2, t1i] * d[2]) / voxel_mm
        s2 = (Ra[0, t2i] * d[0] + Ra[1, t2i] * d[1] + Ra[2, t2i] * d[2]) / voxel_mm
        gap_c = (Ra[0, ax] * d[0] + Ra[1, ax] * d[1] + Ra[2, ax] * d[2]) / voxel_mm
        off, wu, wv = win_start[g], win_shape[g, 0], win_shape[g, 1]
        ou, ov = win_origin[g, 0], win_origin[g, 1]
        for c in range(3):
            nv[c] = Ra[c, ax]
        m0 = m
        for p in range(point_start[g], point_start[g + 1]):
            gap = 0.0
            for c in range(3):
                da = point_mm[p, 0] - cent[a, 0]
                db = point_mm[p, 0] - cent[b, 0]
                pa_c = x[a, c] + Ra[c, 0] * da
                pb_c = x[b, c] + Rb[c, 0] * db
                for e in range(1, 3):
                    pa_c += Ra[c, e] * (point_mm[p, e] - cent[a, e])
                    pb_c += Rb[c, e] * (point_mm[p, e] - cent[b, e])
                ra_[c] = pa_c - x[a, c]
                rb_[c] = pa_c - x[b, c]
                gap += nv[c] * (pb_c - pa_c)
            if gap > SPECULATIVE_VOX * voxel_mm or not _supported(
                point_vox[p, t1i] - ou - s1, point_vox[p, t2i] - ov - s2, off, wu, wv, win
            ):
                lam_n[p] = 0.0
                continue
            kk = _set_row(R, m, a, b, ra_, rb_, nv, Iinv, im3, dn, daa, dab, dia, dib)
            r_a[m], r_b[m] = a, b
            rk[m] = 1.0 / kk if kk > 0 else 0.0
            rgap[m] = gap
            rbias[m] = -max(gap, 0.0) / dt  # speculative: v_n >= -gap / dt
            rlam[m] = lam_n[p]
            rsrc[m] = p
            m += 1
        active_pp += m - m0
        lim = 0.0
        if g_clamped[g]:
            cos = (np.trace(Ra.T @ Rb) - 1.0) / 2.0
            frac = _overlap(g, s1, s2, face_start, face_uv, win_origin, win_shape, win_start, win)
            lim = (
                g_fit_mn[g]
                * frac
                * _ramp(gap_c, release_vox[0], release_vox[1])
                * _ramp(-cos, -release_cos[0], -release_cos[1])
                * dt
            )
        if m == m0 and lim == 0.0:
            lam_f[g, 0] = 0.0
            lam_f[g, 1] = 0.0
            continue
        for c in range(3):
            ra_[c] = pa[c] - x[a, c]
            rb_[c] = pa[c] - x[b, c]
        K = np.zeros((2, 2))
        for j, ti in enumerate((t1i, t2i)):
            for c in range(3):
                nv[c] = Ra[c, ti]
            K[j, j] = _set_row(R, 2 * nf + j, a, b, ra_, rb_, nv, Iinv, im3, fn, faa, fab, fia, fib)
        K[0, 1] = _cross_k(2 * nf, 2 * nf + 1, a, b, im3, fn, faa, fab, fia, fib)
        K[1, 0] = K[0, 1]
        _inv2(K, fK, nf)
        f_a[nf], f_b[nf] = a, b
        ffix[nf] = lim
        fmu[nf] = mu  # Coulomb on the normal forces the loads cause, on top of the fit
        f_n0[nf], f_n1[nf] = m0, m
        flam[nf, 0], flam[nf, 1] = lam_f[g, 0], lam_f[g, 1]
        fsrc[nf] = g
        nf += 1
    # ------------------------------------------------------------ plane rows
    active_pl = 0
    if plane_kind != NO_PLANE:
        e = restitution if plane_kind != SHEET else 0.0
        nv[0], nv[1], nv[2] = 0.0, 0.0, 1.0
        zero = np.zeros(3)
        for i in range(nb):
            for c in range(corner_start[i], corner_start[i + 1]):
                r = R[i] @ corner_rel[c]
                gap = x[i, 2] + r[2] - pz
                vn = v[i, 2] + (w[i, 0] * r[1] - w[i, 1] * r[0]) - v[P, 2]
                if gap > max(0.5, -2.0 * vn * dt):
                    lam_cn[c] = 0.0
                    lam_cf[c, 0] = 0.0
                    lam_cf[c, 1] = 0.0
                    continue
                # row: the corner (body i, "b") against the platform ("a")
                kk = _set_row(R, m, P, i, zero, r, nv, Iinv, im3, dn, daa, dab, dia, dib)
                r_a[m], r_b[m] = P, i
                rk[m] = 1.0 / kk if kk > 0 else 0.0
                rgap[m] = gap
                if gap <= 0.5 * SLOP_VOX * voxel_mm and vn < -RESTITUTION_MIN_MM_S:
                    rbias[m] = -e * vn  # bounces off at e times the speed it came in
                else:
                    rbias[m] = -max(gap, 0.0) / dt
                rlam[m] = lam_cn[c]
                rsrc[m] = N + c
                K = np.zeros((2, 2))
                for j in range(2):
                    nv[0], nv[1], nv[2] = 0.0, 0.0, 0.0
                    nv[j] = 1.0
                    K[j, j] = _set_row(
                        R, 2 * nf + j, P, i, zero, r, nv, Iinv, im3, fn, faa, fab, fia, fib
                    )
                nv[0], nv[1], nv[2] = 0.0, 0.0, 1.0
                K[0, 1] = _cross_k(2 * nf, 2 * nf + 1, P, i, im3, fn, faa, fab, fia, fib)
                K[1, 0] = K[0, 1]
                _inv2(K, fK, nf)
                f_a[nf], f_b[nf] = P, i
                ffix[nf] = 0.0
                fmu[nf] = mu
                f_n0[nf], f_n1[nf] = m, m + 1
                flam[nf, 0], flam[nf, 1] = lam_cf[c, 0], lam_cf[c, 1]
                fsrc[nf] = G + c
                nf += 1
                m += 1
                active_pl += 1
    # ------------------------------------------------------- warm start, sweeps
    for k in range(m):
        if rlam[k] != 0.0:
            _push(k, r_a[k], r_b[k], rlam[k], v, w, im3, dn, dia, dib)
    for j in range(nf):
        for h in range(2):
            if flam[j, h] != 0.0:
                _push(2 * j + h, f_a[j], f_b[j], flam[j, h], v, w, im3, fn, fia, fib)
    tol = 1e-7 * total_m * G_MM_S2 * dt  # impulse: a ten-millionth of the weight's per step
    sweeps = 0
    for it in range(iterations):
        sweeps += 1
        change = 0.0
        for k in range(m):
            a, b = r_a[k], r_b[k]
            vn = _rel_vel(k, a, b, v, w, dn, daa, dab)
            new = max(0.0, rlam[k] + rk[k] * (rbias[k] - vn))
            dl = new - rlam[k]
            if dl != 0.0:
                rlam[k] = new
                _push(k, a, b, dl, v, w, im3, dn, dia, dib)
                if abs(dl) > change:
                    change = abs(dl)
        for j in range(nf):
            a, b = f_a[j], f_b[j]
            lim = ffix[j]
            if fmu[j] > 0.0:
                s = 0.0
                for k in range(f_n0[j], f_n1[j]):
                    s += rlam[k]
                lim += fmu[j] * s
            u1 = _rel_vel(2 * j, a, b, v, w, fn, faa, fab)
            u2 = _rel_vel(2 * j + 1, a, b, v, w, fn, faa, fab)
            n1 = flam[j, 0] - (fK[j, 0, 0] * u1 + fK[j, 0, 1] * u2)
            n2 = flam[j, 1] - (fK[j, 1, 0] * u1 + fK[j, 1, 1] * u2)
            nrm = np.sqrt(n1 * n1 + n2 * n2)
            if nrm > lim:
                sc = lim / nrm if nrm > 0 else 0.0
                n1 *= sc
                n2 *= sc
            d1, d2 = n1 - flam[j, 0], n2 - flam[j, 1]
            if d1 != 0.0:
                flam[j, 0] = n1
                _push(2 * j, a, b, d1, v, w, im3, fn, fia, fib)
            if d2 != 0.0:
                flam[j, 1] = n2
                _push(2 * j + 1, a, b, d2, v, w, im3, fn, fia, fib)
            dd = np.sqrt(d1 * d1 + d2 * d2)
            if dd > change:
                change = dd
        if change < tol:
            break
    # ------------------------------------------ position pass (split impulse)
    vp = np.zeros((nb + 1, 3))
    wp = np.zeros((nb + 1, 3))
    plam = np.zeros(m)
    slop = SLOP_VOX * voxel_mm
    for it in range(pos_iterations):
        for k in range(m):
            if rgap[k] >= -slop:
                continue
            a, b = r_a[k], r_b[k]
            target = POSITION_GAIN * (-rgap[k] - slop) / dt
            vn = _rel_vel(k, a, b, vp, wp, dn, daa, dab)
            new = max(0.0, plam[k] + rk[k] * (target - vn))
            dl = new - plam[k]
            if dl != 0.0:
                plam[k] = new
                _push(k, a, b, dl, vp, wp, im3, dn, dia, dib)
    # ------------------------------------------------- store, integrate
    for k in range(m):
        src = rsrc[k]
        if src < N:
            lam_n[src] = rlam[k]
        else:
            lam_cn[src - N] = rlam[k]
    at_limit = 0
    for j in range(nf):
        src = fsrc[j]
        if src < G:
            lam_f[src, 0], lam_f[src, 1] = flam[j, 0], flam[j, 1]
            if g_clamped[src] and ffix[j] > 0:
                if np.sqrt(flam[j, 0] ** 2 + flam[j, 1] ** 2) >= ffix[j] * (1 - 1e-9):
                    at_limit += 1
        else:
            lam_cf[src - G, 0], lam_cf[src - G, 1] = flam[j, 0], flam[j, 1]
    for i in range(nb):
        if kinematic[i]:
            continue
        for k in range(3):
            v_in[i, k] = v[i, k]
            w_in[i, k] = w[i, k]
            x[i, k] += dt * (v[i, k] + vp[i, k])
        o0, o1, o2 = w[i, 0] + wp[i, 0], w[i, 1] + wp[i, 1], w[i, 2] + wp[i, 2]
        wq, xq, yq, zq = q[i, 0], q[i, 1], q[i, 2], q[i, 3]
        h = 0.5 * dt
        q[i, 0] = wq + h * (-o0 * xq - o1 * yq - o2 * zq)
        q[i, 1] = xq + h * (o0 * wq + o1 * zq - o2 * yq)
        q[i, 2] = yq + h * (o1 * wq + o2 * xq - o0 * zq)
        q[i, 3] = zq + h * (o2 * wq + o0 * yq - o1 * xq)
        nq = np.sqrt(q[i, 0] ** 2 + q[i, 1] ** 2 + q[i, 2] ** 2 + q[i, 3] ** 2)
        for k in range(4):
            q[i, k] /= nq
    if plane_kind == SHEET:
        pz += dt * (v[P, 2] + vp[P, 2])
        vz = v[P, 2]
        if pz < sheet_params[5]:  # squeezed through: the floor under the blanket
            pz = sheet_params[5]
            vz = max(vz, 0.0)
        plane[0] = pz
        plane[3] = vz
    out[0] = sweeps
    out[1] = active_pp
    out[2] = active_pl
    out[3] = at_limit


@njit(cache=True)
def _cross_k(k1, k2, a, b, im3, dn, daa, dab, dia, dib):
    """Off-diagonal effective mass of rows k1, k2 of the same two bodies."""
    s = 0.0
    for c in range(3):
        s += dn[k1, c] * dn[k2, c] * (im3[a, c] + im3[b, c])
        s += daa[k1, c] * dia[k2, c] + dab[k1, c] * dib[k2, c]
    return s


@njit(cache=True)
def _inv2(K, out, j):
    det = K[0, 0] * K[1, 1] - K[0, 1] * K[1, 0]
    if det > 0:
        out[j, 0, 0] = K[1, 1] / det
        out[j, 1, 1] = K[0, 0] / det
        out[j, 0, 1] = -K[0, 1] / det
        out[j, 1, 0] = -K[1, 0] / det
