"""Compiled force/torque kernels of the ion beam on a finite cylinder (paper Secs. 3.3-3.4).

All kernels take the target (cylinder) centre ``r_ocyl_c`` in CLVLH [m], the DCM ``R_c2b``
(CLVLH to target body axes, ``v_body = R_c2b @ v_clvlh``, the paper's ``R_C^B``), the distance
``d_v`` from the chaser COM to the beam cone vertex (vertex at ``[0, -d_v, 0]`` in CLVLH), the
cylinder ``radius`` and ``height`` (axis along body ``z``) and a beam discretization (``dirs``,
``weights``: see :mod:`proxops.ibs.grid`). They return ``(F_c, M_b)``: the force on the target
in CLVLH [N] and the torque about the cylinder centre in body axes [N m],

    F_c = sum_k w_k rho_hat_k b_k                                              # eq. (26)
    M_b = R_C^B sum_k r_{OCyl,P_k} x (w_k rho_hat_k b_k),                      # eq. (27)
    r_{OCyl,P_k} = rho_k rho_hat_k - (r_OCyl - d_V).                          # eq. (28)

Because every elementary force acts along its ray through the cone vertex, ``rho_k rho_hat_k x
dF_k = 0`` and eq. (27) reduces to ``M_b = R_C^B ((d_V - r_OCyl) x F_c)``: the torque needs only
the hit flags, not the distances. The exact and accurate kernels use this identity; the
ray-marching kernel evaluates eqs. (27)-(28) as written, which cross-checks it.

``force_torque_raymarch``
    The paper's algorithm: sphere tracing from the vertex with the exterior distance of eq. (22)
    and the vertex position of eq. (23). A ray hits when the distance drops below ``tol``
    (default ``RAYMARCH_TOL = 1e-6`` m). It misses when the distance grows from one step to the
    next (the exterior distance to a convex body is a convex function along a ray, so the ray
    has passed its closest approach; this can only misclassify rays whose closest approach lies
    in [tol/2, tol)), when the marched length exceeds the far side of the cylinder's bounding
    sphere (``|Q| + sqrt(R^2 + H^2/4)``), or after ``max_iter`` steps (default
    ``RAYMARCH_MAX_ITER = 1000``). The paper gives none of these values. Typical rays need
    5-30 steps; grazing hits converge linearly, and the rare one that needs more than
    ``max_iter`` steps counts as a miss (one ray in 2000 in one of our random partial cases).
    Eight rays are marched interleaved so that their square-root latencies overlap.
``force_torque_exact``
    Analytic ray/finite-cylinder intersection (lateral surface as a quadratic, both caps as a
    slab): the fast default.
``force_torque_exact_hull``
    The exact kernel with a full-impact shortcut: the rays that meet a convex target from the
    vertex form a convex cone, so if the grid's hull rays (the outer ring, see
    :attr:`proxops.ibs.grid.BeamGrid.hull`) all hit, every ray inside their cone hits too and
    the force is the grid's full-impact force. Only a partial impact runs the full ray loop.
    Same result as ``force_torque_exact`` (tested), ~100x faster at (100, 20) in the nominal
    (full-impact) case: the truth's right-hand side uses it.
``force_torque_accurate``
    Semi-analytic integral of the plume force over the hit set. For a half-plane of constant
    ``beta`` the rays that hit form ``alpha`` intervals whose ends are roots of three quadratics
    in ``tan(alpha)`` (tangency to the lateral surface; passage through either rim circle), and
    the force over each interval is a closed form (:mod:`proxops.ibs.plume`). The remaining
    integral over ``beta`` uses globally adaptive Gauss-Kronrod (7, 15) quadrature, starting
    from ``n_panels`` uniform panels and bisecting the panel of largest error estimate until
    the total estimate is below ``rel_tol * F_full`` (default ``ACCURATE_REL_TOL = 1e-7``). The
    only error left is that of the quadrature in ``beta``, near the kinks where the silhouette
    crosses the beam edge and the square-root points where a half-plane is tangent to it.

No kernel allocates inside its ray loop.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from proxops.astro.rotations import mat3_vec_xyz
from proxops.ibs.geometry import scene_sdf, sdf_cylinder_exterior
from proxops.ibs.plume import axial_cum_t, radial_cum_t

__all__ = [
    "ACCURATE_MAX_PANELS",
    "ACCURATE_REL_TOL",
    "RAYMARCH_MAX_ITER",
    "RAYMARCH_TOL",
    "accurate_integrate",
    "force_torque_accurate",
    "force_torque_exact",
    "force_torque_exact_hull",
    "force_torque_exact_hull_xyz",
    "force_torque_raymarch",
    "force_torque_raymarch_scene",
    "hit_flags_exact",
    "line_force",
    "ray_hits_cylinder",
]

RAYMARCH_TOL = 1e-6  # [m] hit threshold on the eq. (22) distance
RAYMARCH_MAX_ITER = 1000
ACCURATE_REL_TOL = 1e-7  # quadrature error target, as a fraction of the full-impact force
ACCURATE_MAX_PANELS = 4000


@nb.njit(cache=True, fastmath=False)
def _force_torque(R_c2b, fx, fy, fz, mx, my, mz):
    """``(F_c, M_b)``: the force in CLVLH and the CLVLH torque rotated to body axes (eq. 27)."""
    f_c = np.empty(3)
    f_c[0] = fx
    f_c[1] = fy
    f_c[2] = fz
    m_b = np.empty(3)
    m_b[0], m_b[1], m_b[2] = mat3_vec_xyz(R_c2b, mx, my, mz)
    return f_c, m_b


@nb.njit(cache=True, fastmath=False)
def _vertex_force_torque(r_ocyl_c, R_c2b, d_v, fx, fy, fz):
    f_c = np.empty(3)
    m_b = np.empty(3)
    (f_c[0], f_c[1], f_c[2], m_b[0], m_b[1],
     m_b[2]) = _vertex_force_torque_xyz(r_ocyl_c, R_c2b, d_v, fx, fy, fz)
    return f_c, m_b


@nb.njit(cache=True, fastmath=False)
def _vertex_force_torque_xyz(r_ocyl_c, R_c2b, d_v, fx, fy, fz):
    # M_B = R_C^B ((d_V - r_OCyl) x F): every dF acts along a ray through the vertex, eq. (27)
    lx = -r_ocyl_c[0]
    ly = -d_v - r_ocyl_c[1]
    lz = -r_ocyl_c[2]
    mbx, mby, mbz = mat3_vec_xyz(R_c2b, ly * fz - lz * fy, lz * fx - lx * fz,
                                 lx * fy - ly * fx)
    return fx, fy, fz, mbx, mby, mbz


@nb.njit(cache=True, fastmath=False, inline="always")
def _meets_cylinder(a, b, c, qz, dz, half_h):
    """Whether ``s >= 0`` exists with the ray inside the lateral surface
    ``a s^2 + 2 b s + c <= 0`` and the slab ``|qz + s dz| <= H/2`` (both caps)."""
    if a > 0.0:
        disc = b * b - a * c
        if disc < 0.0:
            return False
        sq = math.sqrt(disc)
        q = -(b + sq) if b >= 0.0 else -(b - sq)  # numerically stable roots q/a and c/q
        s1 = q / a
        s2 = c / q if q != 0.0 else s1
        if s1 > s2:
            s1, s2 = s2, s1
    else:
        if c > 0.0:
            return False
        s1 = -np.inf
        s2 = np.inf
    if dz != 0.0:
        inv = 1.0 / dz
        t1 = (-half_h - qz) * inv
        t2 = (half_h - qz) * inv
        if t1 > t2:
            t1, t2 = t2, t1
    else:
        if abs(qz) > half_h:
            return False
        t1 = -np.inf
        t2 = np.inf
    return max(max(t1, s1), 0.0) <= min(t2, s2)


@nb.njit(cache=True, fastmath=False)
def ray_hits_cylinder(qx, qy, qz, dx, dy, dz, radius, half_h):
    """Whether the ray ``Q + s D`` (``s >= 0``, body axes, ``D`` need not be unit) meets the
    solid cylinder ``x^2 + y^2 <= R^2, |z| <= H/2``."""
    return _meets_cylinder(dx * dx + dy * dy, qx * dx + qy * dy,
                           qx * qx + qy * qy - radius * radius, qz, dz, half_h)


@nb.njit(cache=True, fastmath=False, inline="always")
def _vertex_in_cylinder_frame(r_ocyl_c, R_c2b, d_v, radius):
    """``(rx, ry, rz, ax, ay, az, qz, cq)``: the vertex relative to the cylinder centre in
    CLVLH (``d_V - r_OCyl``, eq. 23 before rotation), the cylinder axis (body z, the third row
    of R_C^B) in CLVLH, the vertex's axial coordinate and ``|Q_perp|^2 - R^2``."""
    rx = -r_ocyl_c[0]
    ry = -d_v - r_ocyl_c[1]
    rz = -r_ocyl_c[2]
    ax = R_c2b[2, 0]
    ay = R_c2b[2, 1]
    az = R_c2b[2, 2]
    qz = ax * rx + ay * ry + az * rz
    cq = rx * rx + ry * ry + rz * rz - qz * qz - radius * radius
    return rx, ry, rz, ax, ay, az, qz, cq


@nb.njit(cache=True, fastmath=False, inline="always")
def _ray_meets(dx, dy, dz_c, rx, ry, rz, ax, ay, az, qz, cq, half_h):
    """Whether the CLVLH ray direction ``(dx, dy, dz_c)`` from the vertex meets the cylinder."""
    dz = ax * dx + ay * dy + az * dz_c  # axial component of the ray
    qd = rx * dx + ry * dy + rz * dz_c
    a = dx * dx + dy * dy + dz_c * dz_c - dz * dz  # |D_perp|^2
    return _meets_cylinder(a, qd - qz * dz, cq, qz, dz, half_h)  # b = Q_perp . D_perp


@nb.njit(cache=True, fastmath=False)
def force_torque_exact(r_ocyl_c, R_c2b, d_v, radius, height, dirs, weights):
    """Force (CLVLH) and torque (body, about the centre) by exact ray/cylinder intersection."""
    rx, ry, rz, ax, ay, az, qz, cq = _vertex_in_cylinder_frame(r_ocyl_c, R_c2b, d_v, radius)
    half_h = 0.5 * height
    fx = 0.0
    fy = 0.0
    fz = 0.0
    for k in range(weights.shape[0]):
        dx = dirs[k, 0]
        dy = dirs[k, 1]
        dz_c = dirs[k, 2]
        if _ray_meets(dx, dy, dz_c, rx, ry, rz, ax, ay, az, qz, cq, half_h):
            w = weights[k]
            fx += w * dx
            fy += w * dy
            fz += w * dz_c
    return _vertex_force_torque(r_ocyl_c, R_c2b, d_v, fx, fy, fz)


@nb.njit(cache=True, fastmath=False)
def force_torque_exact_hull(r_ocyl_c, R_c2b, d_v, radius, height, dirs, weights, hull,
                            f_full):
    """:func:`force_torque_exact` that tests the ``hull`` rays first and returns the
    full-impact force ``f_full`` when they all hit (rays in their convex cone hit a convex
    target whenever they do)."""
    f_c = np.empty(3)
    m_b = np.empty(3)
    (f_c[0], f_c[1], f_c[2], m_b[0], m_b[1], m_b[2]) = force_torque_exact_hull_xyz(
        r_ocyl_c, R_c2b, d_v, radius, height, dirs, weights, hull, f_full)
    return f_c, m_b


@nb.njit(cache=True, fastmath=False)
def force_torque_exact_hull_xyz(r_ocyl_c, R_c2b, d_v, radius, height, dirs, weights, hull,
                                f_full):
    """:func:`force_torque_exact_hull` as six floats ``(F_c, M_b)`` (no arrays on the
    full-impact path: the truth's right-hand side)."""
    rx, ry, rz, ax, ay, az, qz, cq = _vertex_in_cylinder_frame(r_ocyl_c, R_c2b, d_v, radius)
    half_h = 0.5 * height
    for j in range(hull.shape[0]):
        k = hull[j]
        if not _ray_meets(dirs[k, 0], dirs[k, 1], dirs[k, 2], rx, ry, rz, ax, ay, az, qz, cq,
                          half_h):
            f, m = force_torque_exact(r_ocyl_c, R_c2b, d_v, radius, height, dirs, weights)
            return f[0], f[1], f[2], m[0], m[1], m[2]
    return _vertex_force_torque_xyz(r_ocyl_c, R_c2b, d_v, f_full[0], f_full[1], f_full[2])


@nb.njit(cache=True, fastmath=False)
def hit_flags_exact(r_ocyl_c, R_c2b, d_v, radius, height, dirs):
    """Boolean hit flag of every ray (exact intersection), for diagnostics and tests."""
    rel = np.empty(3)
    rel[0] = -r_ocyl_c[0]
    rel[1] = -d_v - r_ocyl_c[1]
    rel[2] = -r_ocyl_c[2]
    qx = R_c2b[0, 0] * rel[0] + R_c2b[0, 1] * rel[1] + R_c2b[0, 2] * rel[2]
    qy = R_c2b[1, 0] * rel[0] + R_c2b[1, 1] * rel[1] + R_c2b[1, 2] * rel[2]
    qz = R_c2b[2, 0] * rel[0] + R_c2b[2, 1] * rel[1] + R_c2b[2, 2] * rel[2]
    out = np.zeros(dirs.shape[0], dtype=np.bool_)
    for k in range(dirs.shape[0]):
        bx = R_c2b[0, 0] * dirs[k, 0] + R_c2b[0, 1] * dirs[k, 1] + R_c2b[0, 2] * dirs[k, 2]
        by = R_c2b[1, 0] * dirs[k, 0] + R_c2b[1, 1] * dirs[k, 1] + R_c2b[1, 2] * dirs[k, 2]
        bz = R_c2b[2, 0] * dirs[k, 0] + R_c2b[2, 1] * dirs[k, 1] + R_c2b[2, 2] * dirs[k, 2]
        out[k] = ray_hits_cylinder(qx, qy, qz, bx, by, bz, radius, 0.5 * height)
    return out


_LANES = 8  # rays marched in an interleaved fashion (independent dependency chains)


@nb.njit(cache=True, fastmath=False)
def _lane_load(k, dirs, R_c2b, ux, uy, uz, bx, by, bz, lane):
    # unit CLVLH direction (ux, uy, uz) and its body-axes image (bx, by, bz) of ray k
    cx = dirs[k, 0]
    cy = dirs[k, 1]
    cz = dirs[k, 2]
    norm = math.sqrt(cx * cx + cy * cy + cz * cz)
    cx /= norm
    cy /= norm
    cz /= norm
    ux[lane] = cx
    uy[lane] = cy
    uz[lane] = cz
    bx[lane] = R_c2b[0, 0] * cx + R_c2b[0, 1] * cy + R_c2b[0, 2] * cz
    by[lane] = R_c2b[1, 0] * cx + R_c2b[1, 1] * cy + R_c2b[1, 2] * cz
    bz[lane] = R_c2b[2, 0] * cx + R_c2b[2, 1] * cy + R_c2b[2, 2] * cz
    return norm


@nb.njit(cache=True, fastmath=False)
def force_torque_raymarch(r_ocyl_c, R_c2b, d_v, radius, height, dirs, weights, tol, max_iter):
    """Force (CLVLH) and torque (body) by the paper's ray marching, eqs. (22)-(28).

    Each ray is marched independently; ``_LANES`` rays are in flight at a time (a lane that
    finishes loads the next ray) so that their square-root latencies overlap.
    """
    # eq. (23): Q^B = -R_C^B (r_OCyl^C - d_V^C), the vertex in body axes
    vx = -r_ocyl_c[0]
    vy = -d_v - r_ocyl_c[1]
    vz = -r_ocyl_c[2]
    qx = R_c2b[0, 0] * vx + R_c2b[0, 1] * vy + R_c2b[0, 2] * vz
    qy = R_c2b[1, 0] * vx + R_c2b[1, 1] * vy + R_c2b[1, 2] * vz
    qz = R_c2b[2, 0] * vx + R_c2b[2, 1] * vy + R_c2b[2, 2] * vz
    s_max = math.sqrt(qx * qx + qy * qy + qz * qz) + math.sqrt(radius**2 + 0.25 * height**2)
    n = weights.shape[0]
    ux = np.empty(_LANES)
    uy = np.empty(_LANES)
    uz = np.empty(_LANES)
    bx = np.empty(_LANES)
    by = np.empty(_LANES)
    bz = np.empty(_LANES)
    s = np.zeros(_LANES)
    d_prev = np.full(_LANES, np.inf)
    scale = np.ones(_LANES)
    ray = np.full(_LANES, -1, dtype=np.int64)
    steps = np.zeros(_LANES, dtype=np.int64)
    fx = 0.0
    fy = 0.0
    fz = 0.0
    mx = 0.0
    my = 0.0
    mz = 0.0
    nxt = 0
    busy = 0
    for lane in range(_LANES):
        if nxt < n:
            scale[lane] = _lane_load(nxt, dirs, R_c2b, ux, uy, uz, bx, by, bz, lane)
            ray[lane] = nxt
            nxt += 1
            busy += 1
    while busy > 0:
        for lane in range(_LANES):
            k = ray[lane]
            if k < 0:
                continue
            sl = s[lane]
            d = sdf_cylinder_exterior(qx + sl * bx[lane], qy + sl * by[lane],
                                      qz + sl * bz[lane], radius, height)  # eq. (22)
            steps[lane] += 1
            done = True
            if d < tol:  # hit
                w = weights[k] * scale[lane]  # eq. (25): the weight of the unit ray
                dfx = w * ux[lane]
                dfy = w * uy[lane]
                dfz = w * uz[lane]
                fx += dfx  # eq. (26)
                fy += dfy
                fz += dfz
                # eq. (28): r_OCyl,P = rho rho_hat - (r_OCyl - d_V)
                px = sl * ux[lane] + vx
                py = sl * uy[lane] + vy
                pz = sl * uz[lane] + vz
                mx += py * dfz - pz * dfy  # eq. (27), still in CLVLH
                my += pz * dfx - px * dfz
                mz += px * dfy - py * dfx
            elif d > d_prev[lane] or sl > s_max or steps[lane] >= max_iter:
                pass  # miss: past the closest approach (eq. 22 is convex along a ray)
            else:
                d_prev[lane] = d
                s[lane] = sl + d
                done = False
            if done:
                if nxt < n:
                    scale[lane] = _lane_load(nxt, dirs, R_c2b, ux, uy, uz, bx, by, bz, lane)
                    ray[lane] = nxt
                    nxt += 1
                    s[lane] = 0.0
                    d_prev[lane] = np.inf
                    steps[lane] = 0
                else:
                    ray[lane] = -1
                    busy -= 1
    return _force_torque(R_c2b, fx, fy, fz, mx, my, mz)


@nb.njit(cache=True, fastmath=False)
def force_torque_raymarch_scene(r_target_c, R_c2b, d_v, scene, bound_radius, dirs, weights,
                                tol, max_iter):
    """Ray marching against a composite target (see :mod:`proxops.ibs.geometry`).

    ``bound_radius`` bounds the scene about the body origin (``scene_bounding_radius``); the
    torque is about the body origin, in body axes.
    """
    vx = -r_target_c[0]
    vy = -d_v - r_target_c[1]
    vz = -r_target_c[2]
    qx = R_c2b[0, 0] * vx + R_c2b[0, 1] * vy + R_c2b[0, 2] * vz
    qy = R_c2b[1, 0] * vx + R_c2b[1, 1] * vy + R_c2b[1, 2] * vz
    qz = R_c2b[2, 0] * vx + R_c2b[2, 1] * vy + R_c2b[2, 2] * vz
    s_max = math.sqrt(qx * qx + qy * qy + qz * qz) + bound_radius
    fx = 0.0
    fy = 0.0
    fz = 0.0
    mx = 0.0
    my = 0.0
    mz = 0.0
    for k in range(weights.shape[0]):
        cx = dirs[k, 0]
        cy = dirs[k, 1]
        cz = dirs[k, 2]
        inv_n = 1.0 / math.sqrt(cx * cx + cy * cy + cz * cz)
        cx *= inv_n
        cy *= inv_n
        cz *= inv_n
        bx = R_c2b[0, 0] * cx + R_c2b[0, 1] * cy + R_c2b[0, 2] * cz
        by = R_c2b[1, 0] * cx + R_c2b[1, 1] * cy + R_c2b[1, 2] * cz
        bz = R_c2b[2, 0] * cx + R_c2b[2, 1] * cy + R_c2b[2, 2] * cz
        s = 0.0
        hit = False
        for _ in range(max_iter):
            d = scene_sdf(qx + s * bx, qy + s * by, qz + s * bz, scene)
            if d < tol:
                hit = True
                break
            s += d
            if s > s_max:
                break  # left the bounding sphere (a union need not be convex: no early out)
        if hit:
            w = weights[k] / inv_n
            dfx = w * cx
            dfy = w * cy
            dfz = w * cz
            fx += dfx
            fy += dfy
            fz += dfz
            px = s * cx + vx
            py = s * cy + vy
            pz = s * cz + vz
            mx += py * dfz - pz * dfy
            my += pz * dfx - px * dfz
            mz += px * dfy - py * dfx
    return _force_torque(R_c2b, fx, fy, fz, mx, my, mz)


# ---------------------------------------------------------------------------------------------
# accurate mode: exact alpha intervals per beta half-plane + adaptive Gauss-Kronrod in beta
# ---------------------------------------------------------------------------------------------
# Gauss-Kronrod (7, 15) nodes and weights on [-1, 1] (QUADPACK qk15)
_XGK = np.array([0.991455371120812639206854697526329, 0.949107912342758524526189684047851,
                 0.864864423359769072789712788640926, 0.741531185599394439863864773280788,
                 0.586087235467691130294144845693013, 0.405845151377397166906606412076961,
                 0.207784955007898467600689403773245, 0.0])
_WGK = np.array([0.022935322010529224963732008058970, 0.063092092629978553290700663189204,
                 0.104790010322250183839876322541518, 0.140653259715525918745189590510238,
                 0.169004726639267902826583426598550, 0.190350578064785409913256402421014,
                 0.204432940075298892414161999234649, 0.209482141084727828012999174891714])
_WG = np.array([0.129484966168869693270611432679082, 0.279705391489276667901467771423780,
                0.381830050505118944950369775488975, 0.417959183673469387755102040816327])


@nb.njit(cache=True, fastmath=False)
def _add_roots(a2, a1, a0, tmax, buf, n):
    # roots of a2 tau^2 + 2 a1 tau + a0 = 0 inside (0, tmax), appended to buf[n:]
    if a2 == 0.0:
        if a1 != 0.0:
            r = -a0 / (2.0 * a1)
            if 0.0 < r < tmax:
                buf[n] = r
                n += 1
        return n
    disc = a1 * a1 - a2 * a0
    if disc < 0.0:
        return n
    sq = math.sqrt(disc)
    q = -(a1 + sq) if a1 >= 0.0 else -(a1 - sq)
    if q != 0.0:
        r1 = q / a2
        r2 = a0 / q
        if 0.0 < r1 < tmax:
            buf[n] = r1
            n += 1
        if 0.0 < r2 < tmax:
            buf[n] = r2
            n += 1
    return n


@nb.njit(cache=True, fastmath=False)
def line_force(cb, sb, q, u, e1, e3, radius, half_h, tan_a0, c, buf):
    """Axial and radial force per unit beta and per unit K over the hit rays of one half-plane.

    The half-plane is ``beta`` (given as ``cb = cos beta``, ``sb = sin beta``); ``q`` is the
    vertex and ``u``, ``e1``, ``e3`` the body-axes images of CLVLH ``-y``, ``x``, ``z``; ``buf``
    is scratch of length >= 6. A ray of the half-plane is ``D = u + tau w`` with
    ``tau = tan(alpha)`` and ``w = cb e1 + sb e3``.
    """
    wx = cb * e1[0] + sb * e3[0]
    wy = cb * e1[1] + sb * e3[1]
    wz = cb * e1[2] + sb * e3[2]
    qx = q[0]
    qy = q[1]
    qz = q[2]
    ux = u[0]
    uy = u[1]
    uz = u[2]
    r2 = radius * radius
    # tangency to the lateral surface: (Q.D)_perp^2 - |D_perp|^2 (|Q_perp|^2 - R^2) = 0
    p = qx * ux + qy * uy
    s = qx * wx + qy * wy
    k = qx * qx + qy * qy - r2
    n = _add_roots(s * s - k * (wx * wx + wy * wy), p * s - k * (ux * wx + uy * wy),
                   p * p - k * (ux * ux + uy * uy), tan_a0, buf, 0)
    # passage through the rim circles z = +-H/2: |Q_xy Dz + e D_xy|^2 - R^2 Dz^2 = 0
    for side in range(2):
        e = (half_h if side == 0 else -half_h) - qz
        mux = qx * uz + e * ux
        muy = qy * uz + e * uy
        mwx = qx * wz + e * wx
        mwy = qy * wz + e * wy
        n = _add_roots(mwx * mwx + mwy * mwy - r2 * wz * wz,
                       mux * mwx + muy * mwy - r2 * uz * wz,
                       mux * mux + muy * muy - r2 * uz * uz, tan_a0, buf, n)
    # insertion sort of the breakpoints
    for i in range(1, n):
        x = buf[i]
        j = i - 1
        while j >= 0 and buf[j] > x:
            buf[j + 1] = buf[j]
            j -= 1
        buf[j + 1] = x
    inv2t = 0.5 / (tan_a0 * tan_a0)
    axial = 0.0
    radial = 0.0
    prev = 0.0
    run_start = -1.0  # start of the current run of hit intervals (tau), -1 if none
    for i in range(n + 1):
        cur = buf[i] if i < n else tan_a0
        if cur > prev:
            tm = 0.5 * (prev + cur)
            hit = ray_hits_cylinder(qx, qy, qz, ux + tm * wx, uy + tm * wy, uz + tm * wz,
                                    radius, half_h)
            if hit and run_start < 0.0:
                run_start = prev
            elif not hit and run_start >= 0.0:
                t_lo = run_start * run_start * inv2t
                t_hi = prev * prev * inv2t
                axial += axial_cum_t(t_hi, c) - axial_cum_t(t_lo, c)
                radial += radial_cum_t(t_hi, c, tan_a0) - radial_cum_t(t_lo, c, tan_a0)
                run_start = -1.0
            prev = cur
    if run_start >= 0.0:
        t_lo = run_start * run_start * inv2t
        t_hi = tan_a0 * tan_a0 * inv2t
        axial += axial_cum_t(t_hi, c) - axial_cum_t(t_lo, c)
        radial += radial_cum_t(t_hi, c, tan_a0) - radial_cum_t(t_lo, c, tan_a0)
    return axial, radial


@nb.njit(cache=True, fastmath=False)
def _gk_panel(b0, b1, q, u, e1, e3, radius, half_h, tan_a0, c, buf, out):
    # out[0:3] = K15 estimate of int g(beta) dbeta (per unit K), out[3] = |K15 - G7|
    half = 0.5 * (b1 - b0)
    mid = 0.5 * (b1 + b0)
    kx = 0.0
    ky = 0.0
    kz = 0.0
    gx = 0.0
    gy = 0.0
    gz = 0.0
    for i in range(15):
        j = i if i < 8 else 14 - i
        x = _XGK[j] if i < 8 else -_XGK[j]
        b = mid + half * x
        cb = math.cos(b)
        sb = math.sin(b)
        ax, rd = line_force(cb, sb, q, u, e1, e3, radius, half_h, tan_a0, c, buf)
        vx = cb * rd
        vy = -ax
        vz = sb * rd
        wk = _WGK[j]
        kx += wk * vx
        ky += wk * vy
        kz += wk * vz
        if j % 2 == 1:
            wg = _WG[j // 2]
            gx += wg * vx
            gy += wg * vy
            gz += wg * vz
    out[0] = half * kx
    out[1] = half * ky
    out[2] = half * kz
    ex = half * (kx - gx)
    ey = half * (ky - gy)
    ez = half * (kz - gz)
    out[3] = math.sqrt(ex * ex + ey * ey + ez * ez)


@nb.njit(cache=True, fastmath=False)
def accurate_integrate(r_ocyl_c, R_c2b, d_v, radius, height, tan_a0, c, n_panels, rel_tol,
                       max_panels):
    """Force per unit K (CLVLH) by the semi-analytic rule, with diagnostics.

    Returns ``(F_over_K, err_over_K, n_panels_used)``; ``err_over_K`` is the summed
    Gauss-Kronrod error estimate.
    """
    vx = -r_ocyl_c[0]
    vy = -d_v - r_ocyl_c[1]
    vz = -r_ocyl_c[2]
    q = np.empty(3)
    u = np.empty(3)
    e1 = np.empty(3)
    e3 = np.empty(3)
    for i in range(3):
        q[i] = R_c2b[i, 0] * vx + R_c2b[i, 1] * vy + R_c2b[i, 2] * vz  # eq. (23)
        u[i] = -R_c2b[i, 1]  # beam axis -y_C in body axes
        e1[i] = R_c2b[i, 0]
        e3[i] = R_c2b[i, 2]
    half_h = 0.5 * height
    buf = np.empty(8)
    cap = max(max_panels, n_panels)
    lo = np.empty(cap)
    hi = np.empty(cap)
    est = np.empty((cap, 3))
    err = np.empty(cap)
    out = np.empty(4)
    full = 2.0 * math.pi * (-math.expm1(-0.5 * c)) / c  # full-impact axial force / K
    tol = rel_tol * full
    width = 2.0 * math.pi / n_panels
    total_err = 0.0
    for i in range(n_panels):
        lo[i] = i * width
        hi[i] = (i + 1) * width
        _gk_panel(lo[i], hi[i], q, u, e1, e3, radius, half_h, tan_a0, c, buf, out)
        est[i, 0] = out[0]
        est[i, 1] = out[1]
        est[i, 2] = out[2]
        err[i] = out[3]
        total_err += out[3]
    m = n_panels
    while total_err > tol and m + 1 < cap:
        worst = 0
        for i in range(1, m):
            if err[i] > err[worst]:
                worst = i
        a = lo[worst]
        b = hi[worst]
        mid = 0.5 * (a + b)
        if not (a < mid < b):
            break  # panel at rounding level: cannot refine further
        total_err -= err[worst]
        _gk_panel(a, mid, q, u, e1, e3, radius, half_h, tan_a0, c, buf, out)
        hi[worst] = mid
        est[worst, 0] = out[0]
        est[worst, 1] = out[1]
        est[worst, 2] = out[2]
        err[worst] = out[3]
        total_err += out[3]
        _gk_panel(mid, b, q, u, e1, e3, radius, half_h, tan_a0, c, buf, out)
        lo[m] = mid
        hi[m] = b
        est[m, 0] = out[0]
        est[m, 1] = out[1]
        est[m, 2] = out[2]
        err[m] = out[3]
        total_err += out[3]
        m += 1
    f = np.zeros(3)
    for i in range(m):
        f[0] += est[i, 0]
        f[1] += est[i, 1]
        f[2] += est[i, 2]
    return f, total_err, m


@nb.njit(cache=True, fastmath=False)
def force_torque_accurate(r_ocyl_c, R_c2b, d_v, radius, height, k, tan_a0, c, n_panels,
                          rel_tol, max_panels):
    """Force (CLVLH) and torque (body) by the semi-analytic accurate rule.

    ``k``, ``tan_a0`` and ``c`` are the plume's ``K``, ``tan(alpha0)`` and ``C``
    (:class:`proxops.ibs.plume.BeamParameters`).
    """
    f, _, _ = accurate_integrate(r_ocyl_c, R_c2b, d_v, radius, height, tan_a0, c, n_panels,
                                 rel_tol, max_panels)
    f_c = k * f
    return _vertex_force_torque(r_ocyl_c, R_c2b, d_v, f_c[0], f_c[1], f_c[2])
