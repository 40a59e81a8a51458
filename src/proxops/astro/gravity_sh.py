"""Normalized spherical-harmonic gravity of any degree, nonsingular, compiled; NEAR15A loader.

The field of thesis eq. (2.14) (notes ch. 6 Sec. 1.3) with fully normalized coefficients
``C_nm, S_nm`` (geodesy normalization ``N_nm = sqrt((2 - d_m0)(2n+1)(n-m)!/(n+m)!)``, no
Condon-Shortley phase)::

    U = (mu / R) sum_n sum_m (R/r)^(n+1) P_nm(sin phi) (C_nm cos m lam + S_nm sin m lam)

The thesis evaluates the gradient in spherical components, which has ``1/cos phi`` and
``1/cos^2 phi`` factors that blow up over the poles (the i0 = 90 deg orbit passes them,
notes P36). Here the field uses Cunningham's Cartesian recursion of the solid harmonics
``V_nm, W_nm`` (Montenbruck & Gill, *Satellite Orbits*, Sec. 3.2.4-3.2.5), which has no
division by ``cos phi``: with ``V_00 = R/r``,

    V_mm = (2m-1) (x R/r^2 V_{m-1,m-1} - y R/r^2 W_{m-1,m-1}),   (W: x W + y V)
    V_nm = (2n-1)/(n-m) z R/r^2 V_{n-1,m} - (n+m-1)/(n-m) R^2/r^2 V_{n-2,m}

and ``U = mu/R sum (C V + S W)`` with unnormalized coefficients. Every derivative of a
``V_nm``/``W_nm`` is a combination of degree ``n+1`` terms (M&G eq. 3.33), so the
acceleration needs the recursion to ``n_max + 1`` and the Jacobian (gravity-gradient matrix)
to ``n_max + 2``: :func:`_gradient_coefficients` applies that linear rule to any set of
coefficients, once for the acceleration and twice for the Jacobian.

Positions are in the body-fixed frame A of the attracting body [m]; results are A components
[m^2/s^2, m/s^2, 1/s^2]. ``n_min``/``n_max`` select the degrees summed: ``n_min = 0`` with
``C_00 = 1`` includes the point mass, ``n_min = 2`` gives the inhomogeneous part that the
thesis's GVE add to the Keplerian motion.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from importlib import resources
from math import lgamma
from pathlib import Path

import numba as nb
import numpy as np

from proxops.validation import InputError

__all__ = [
    "MAX_DEGREE",
    "SphericalHarmonicField",
    "load_near15a",
    "load_sh_coefficients",
    "normalization_factors",
    "sh_acceleration",
    "sh_acceleration_into",
    "sh_acceleration_partials",
    "sh_jacobian",
    "sh_potential",
    "solid_harmonics",
    "solid_harmonics_into",
]

MAX_DEGREE = 60
"""Largest degree the compiled functions accept (their normalization table's size - 3)."""


def normalization_factors(n_max: int) -> np.ndarray:
    """``N_nm`` with ``C_unnormalized = N_nm C_normalized`` (0 above the diagonal)."""
    N = np.zeros((n_max + 1, n_max + 1))
    for n in range(n_max + 1):
        for m in range(n + 1):
            d = 1.0 if m == 0 else 2.0
            N[n, m] = np.exp(0.5 * (np.log(d * (2 * n + 1)) + lgamma(n - m + 1)
                                    - lgamma(n + m + 1)))
    return N


_NORM = normalization_factors(MAX_DEGREE + 2)


@nb.njit(cache=True)
def solid_harmonics(r: np.ndarray, radius: float, n_top: int) -> tuple[np.ndarray, np.ndarray]:
    """Cunningham's ``V_nm, W_nm`` (unnormalized) for ``n, m <= n_top`` at ``r`` (frame A)."""
    V = np.zeros((n_top + 1, n_top + 1))
    W = np.zeros((n_top + 1, n_top + 1))
    solid_harmonics_into(r[0], r[1], r[2], radius, n_top, V, W)
    return V, W


@nb.njit(cache=True)
def solid_harmonics_into(x: float, y: float, z: float, radius: float, n_top: int,
                         V: np.ndarray, W: np.ndarray) -> None:
    """:func:`solid_harmonics` at ``r = (x, y, z)`` written into ``V, W`` (at least
    ``(n_top + 1, n_top + 1)``): the entries ``m <= n <= n_top`` are set, the others left as
    they are; no allocation, for repeated evaluations with the same work arrays."""
    r2 = x * x + y * y + z * z
    rho = radius * radius / r2
    x0, y0, z0 = x * radius / r2, y * radius / r2, z * radius / r2
    V[0, 0] = radius / np.sqrt(r2)
    W[0, 0] = 0.0
    for m in range(n_top + 1):
        if m > 0:
            V[m, m] = (2 * m - 1) * (x0 * V[m - 1, m - 1] - y0 * W[m - 1, m - 1])
            W[m, m] = (2 * m - 1) * (x0 * W[m - 1, m - 1] + y0 * V[m - 1, m - 1])
        if m + 1 <= n_top:
            V[m + 1, m] = (2 * m + 1) * z0 * V[m, m]
            W[m + 1, m] = (2 * m + 1) * z0 * W[m, m]
        for n in range(m + 2, n_top + 1):
            V[n, m] = ((2 * n - 1) * z0 * V[n - 1, m] - (n + m - 1) * rho * V[n - 2, m]) / (n - m)
            W[n, m] = ((2 * n - 1) * z0 * W[n - 1, m] - (n + m - 1) * rho * W[n - 2, m]) / (n - m)


@nb.njit(cache=True)
def _unnormalized(C: np.ndarray, S: np.ndarray, n_min: int, n_max: int):
    A = np.zeros((n_max + 1, n_max + 1))
    B = np.zeros((n_max + 1, n_max + 1))
    for n in range(n_min, n_max + 1):
        for m in range(n + 1):
            A[n, m] = _NORM[n, m] * C[n, m]
            B[n, m] = _NORM[n, m] * S[n, m]
    return A, B


@nb.njit(cache=True)
def _gradient_coefficients(A: np.ndarray, B: np.ndarray):
    """Coefficients one degree up whose ``V/W`` sums are ``R d/dx_i`` of ``sum A V + B W``
    (M&G eq. 3.33 term by term; ``W_n0 = 0`` identically, so ``B[:, 0]`` contributes nothing)."""
    nt = A.shape[0]  # degrees 0..nt-1 in, 0..nt out
    Ax = np.zeros((nt + 1, nt + 1))
    Bx = np.zeros((nt + 1, nt + 1))
    Ay = np.zeros((nt + 1, nt + 1))
    By = np.zeros((nt + 1, nt + 1))
    Az = np.zeros((nt + 1, nt + 1))
    Bz = np.zeros((nt + 1, nt + 1))
    for n in range(nt):
        for m in range(n + 1):
            a, b = A[n, m], B[n, m]
            if a == 0.0 and b == 0.0:
                continue
            if m == 0:
                Ax[n + 1, 1] -= a
                By[n + 1, 1] -= a
                Az[n + 1, 0] -= (n + 1) * a
                continue
            f = (n - m + 2) * (n - m + 1)
            # d V_nm / dx = (-V_{n+1,m+1} + f V_{n+1,m-1}) / 2, d W_nm / dx likewise with W
            Ax[n + 1, m + 1] -= 0.5 * a
            Ax[n + 1, m - 1] += 0.5 * f * a
            Bx[n + 1, m + 1] -= 0.5 * b
            Bx[n + 1, m - 1] += 0.5 * f * b
            # d V_nm / dy = (-W_{n+1,m+1} - f W_{n+1,m-1}) / 2, d W_nm / dy = (V + f V) / 2
            By[n + 1, m + 1] -= 0.5 * a
            By[n + 1, m - 1] -= 0.5 * f * a
            Ay[n + 1, m + 1] += 0.5 * b
            Ay[n + 1, m - 1] += 0.5 * f * b
            # d V_nm / dz = -(n-m+1) V_{n+1,m}
            Az[n + 1, m] -= (n - m + 1) * a
            Bz[n + 1, m] -= (n - m + 1) * b
    return Ax, Bx, Ay, By, Az, Bz


@nb.njit(cache=True)
def _dot(A, B, V, W):
    s = 0.0
    for n in range(A.shape[0]):
        for m in range(n + 1):
            s += A[n, m] * V[n, m]
            if m > 0:
                s += B[n, m] * W[n, m]
    return s


@nb.njit(cache=True)
def sh_potential(r: np.ndarray, mu: float, radius: float, C: np.ndarray, S: np.ndarray,
                 n_min: int, n_max: int) -> float:
    """Potential ``U`` [m^2/s^2] of degrees ``n_min..n_max`` at ``r`` (frame A, m)."""
    A, B = _unnormalized(C, S, n_min, n_max)
    V, W = solid_harmonics(r, radius, n_max)
    return mu / radius * _dot(A, B, V, W)


@nb.njit(cache=True)
def sh_acceleration(r: np.ndarray, mu: float, radius: float, C: np.ndarray, S: np.ndarray,
                    n_min: int, n_max: int) -> np.ndarray:
    """Acceleration ``grad U`` [m/s^2] (frame A) of degrees ``n_min..n_max`` (M&G eq. 3.33)."""
    V = np.zeros((n_max + 2, n_max + 2))
    W = np.zeros((n_max + 2, n_max + 2))
    out = np.empty(3)
    out[0], out[1], out[2] = sh_acceleration_into(r[0], r[1], r[2], mu, radius, C, S, n_min,
                                                  n_max, V, W)
    return out


@nb.njit(cache=True)
def sh_acceleration_into(x: float, y: float, z: float, mu: float, radius: float,
                         C: np.ndarray, S: np.ndarray, n_min: int, n_max: int,
                         V: np.ndarray, W: np.ndarray) -> tuple[float, float, float]:
    """:func:`sh_acceleration` at ``r = (x, y, z)`` (frame A) as three floats, with the
    solid harmonics in the caller's work arrays ``V, W`` (at least ``(n_max + 2, n_max +
    2)``, overwritten): no allocation, for many evaluations per step."""
    solid_harmonics_into(x, y, z, radius, n_max + 1, V, W)
    ax = 0.0
    ay = 0.0
    az = 0.0
    for n in range(n_min, n_max + 1):
        for m in range(n + 1):
            c = _NORM[n, m] * C[n, m]
            s = _NORM[n, m] * S[n, m]
            if m == 0:
                ax -= c * V[n + 1, 1]
                ay -= c * W[n + 1, 1]
                az -= (n + 1) * c * V[n + 1, 0]
            else:
                f = (n - m + 2) * (n - m + 1)
                ax += 0.5 * (-c * V[n + 1, m + 1] - s * W[n + 1, m + 1]
                             + f * (c * V[n + 1, m - 1] + s * W[n + 1, m - 1]))
                ay += 0.5 * (-c * W[n + 1, m + 1] + s * V[n + 1, m + 1]
                             + f * (-c * W[n + 1, m - 1] + s * V[n + 1, m - 1]))
                az += (n - m + 1) * (-c * V[n + 1, m] - s * W[n + 1, m])
    k = mu / (radius * radius)
    return k * ax, k * ay, k * az


@nb.njit(cache=True)
def sh_acceleration_partials(r: np.ndarray, mu: float, radius: float, cidx: np.ndarray,
                             sidx: np.ndarray) -> np.ndarray:
    """``d a / d (C_nm, S_nm)`` [m/s^2] (frame A, 3 x (len(cidx) + len(sidx))) at ``r``: the
    acceleration is linear in the normalized coefficients, ``a = G [C_cidx; S_sidx]``.

    Column ``j`` is the term ``(n, m) = cidx[j]`` (then ``sidx``) of M&G eq. 3.33 with a unit
    normalized coefficient: for ``C_nm``, ``m = 0``: ``-(V_{n+1,1}, W_{n+1,1}, (n+1)
    V_{n+1,0})``; ``m > 0``: ``((f V_{n+1,m-1} - V_{n+1,m+1}) / 2, -(W_{n+1,m+1} + f
    W_{n+1,m-1}) / 2, -(n-m+1) V_{n+1,m})``, ``f = (n-m+2)(n-m+1)``; for ``S_nm`` the same
    with ``V -> W``, ``W -> -V``; each times ``N_nm mu / R^2``."""
    n_top = 0
    for i in range(cidx.shape[0]):
        n_top = max(n_top, cidx[i, 0])
    for i in range(sidx.shape[0]):
        n_top = max(n_top, sidx[i, 0])
    V = np.zeros((n_top + 2, n_top + 2))
    W = np.zeros((n_top + 2, n_top + 2))
    solid_harmonics_into(r[0], r[1], r[2], radius, n_top + 1, V, W)
    nc = cidx.shape[0]
    G = np.zeros((3, nc + sidx.shape[0]))
    k = mu / (radius * radius)
    for j in range(nc + sidx.shape[0]):
        is_c = j < nc
        n, m = (cidx[j, 0], cidx[j, 1]) if is_c else (sidx[j - nc, 0], sidx[j - nc, 1])
        q = k * _NORM[n, m]
        # the unit coefficient's own harmonics: C multiplies (V, W), S multiplies (W, -V)
        P, Qm = (V, W) if is_c else (W, V)
        sg = 1.0 if is_c else -1.0
        if m == 0:
            G[0, j] = -q * P[n + 1, 1]
            G[1, j] = -q * sg * Qm[n + 1, 1]
            G[2, j] = -q * (n + 1) * P[n + 1, 0]
        else:
            f = (n - m + 2) * (n - m + 1)
            G[0, j] = 0.5 * q * (f * P[n + 1, m - 1] - P[n + 1, m + 1])
            G[1, j] = -0.5 * q * sg * (Qm[n + 1, m + 1] + f * Qm[n + 1, m - 1])
            G[2, j] = -q * (n - m + 1) * P[n + 1, m]
    return G


@nb.njit(cache=True)
def sh_jacobian(r: np.ndarray, mu: float, radius: float, C: np.ndarray, S: np.ndarray,
                n_min: int, n_max: int) -> np.ndarray:
    """Jacobian ``d a / d r`` [1/s^2] (frame A; symmetric), from the second derivatives of the
    solid harmonics (recursion to ``n_max + 2``)."""
    A, B = _unnormalized(C, S, n_min, n_max)
    V, W = solid_harmonics(r, radius, n_max + 2)
    g1 = _gradient_coefficients(A, B)
    out = np.empty((3, 3))
    k = mu / radius ** 3
    for i in range(3):
        g2 = _gradient_coefficients(g1[2 * i], g1[2 * i + 1])
        for j in range(3):
            out[i, j] = k * _dot(g2[2 * j], g2[2 * j + 1], V, W)
    return out


@dataclass(frozen=True)
class SphericalHarmonicField:
    """A normalized spherical-harmonic gravity field.

    Attributes
    ----------
    mu : float
        Gravitational parameter [m^3/s^2].
    radius : float
        Reference radius [m].
    C, S : ndarray, shape (n+1, n+1)
        Normalized coefficients, ``C[n, m]`` (``C[0, 0] = 1``; zero above the diagonal).
    sigma_C, sigma_S : ndarray
        Their 1-sigma uncertainties (zeros when unknown).
    """

    mu: float
    radius: float
    C: np.ndarray
    S: np.ndarray
    sigma_C: np.ndarray
    sigma_S: np.ndarray

    @property
    def degree(self) -> int:
        return self.C.shape[0] - 1

    def truncated(self, n_max: int) -> SphericalHarmonicField:
        """The field to degree and order ``n_max`` (an error beyond the file's degree)."""
        if not isinstance(n_max, (int, np.integer)) or n_max < 0 or n_max > self.degree:
            raise InputError("degree", n_max, f"must be an integer in [0, {self.degree}] "
                             "(the coefficient file's degree)")
        k = n_max + 1
        return SphericalHarmonicField(self.mu, self.radius, self.C[:k, :k].copy(),
                                      self.S[:k, :k].copy(), self.sigma_C[:k, :k].copy(),
                                      self.sigma_S[:k, :k].copy())

    def acceleration(self, r_A: np.ndarray, n_min: int = 0, n_max: int | None = None
                     ) -> np.ndarray:
        """Acceleration [m/s^2] in frame A at ``r_A`` [m] (degrees ``n_min..n_max``)."""
        n_max = self._check_degree(n_max)
        return sh_acceleration(np.asarray(r_A, float), self.mu, self.radius, self.C, self.S,
                               n_min, n_max)

    def potential(self, r_A: np.ndarray, n_min: int = 0, n_max: int | None = None) -> float:
        """Potential [m^2/s^2] at ``r_A`` [m]."""
        n_max = self._check_degree(n_max)
        return sh_potential(np.asarray(r_A, float), self.mu, self.radius, self.C, self.S,
                            n_min, n_max)

    def jacobian(self, r_A: np.ndarray, n_min: int = 0, n_max: int | None = None) -> np.ndarray:
        """Gravity-gradient matrix ``d a / d r`` [1/s^2] in frame A."""
        n_max = self._check_degree(n_max)
        return sh_jacobian(np.asarray(r_A, float), self.mu, self.radius, self.C, self.S,
                           n_min, n_max)

    def _check_degree(self, n_max: int | None) -> int:
        if n_max is None:
            return self.degree
        if n_max < 0 or n_max > min(self.degree, MAX_DEGREE):
            raise InputError("n_max", n_max, f"must be in [0, {min(self.degree, MAX_DEGREE)}]")
        return int(n_max)


def _read_label_constants(label_text: str, where: str) -> tuple[float, float]:
    gm = re.search(r"Gravitational Constant, GM:\s*([-+0-9.Ee]+)\s*km\^3/s\^2", label_text)
    rad = re.search(r"Reference Radius:\s*([-+0-9.Ee]+)\s*km", label_text)
    if gm is None or rad is None:
        raise InputError(where, "label", "must state 'Gravitational Constant, GM: ... km^3/s^2' "
                         "and 'Reference Radius: ... km'")
    return float(gm.group(1)) * 1e9, float(rad.group(1)) * 1e3


def load_sh_coefficients(table: str | Path, mu: float, radius: float) -> SphericalHarmonicField:
    """Parse a PDS coefficient table of rows ``n m C S sigma_C sigma_S`` (normalized).

    The parser checks every line: six fields, integer ``0 <= m <= n``, finite floats, ``S = 0``
    for ``m = 0``, no duplicate ``(n, m)`` and every ``(n, m)`` up to the largest degree
    present (degree 0 may be omitted: ``C_00 = 1``; degree-1 rows must be zero, the origin
    being the centre of mass). A bad line raises :class:`InputError` naming file and line.
    """
    path = Path(table)
    rows: dict[tuple[int, int], tuple[float, float, float, float]] = {}
    for lineno, line in enumerate(path.read_text().splitlines(), start=1):
        field = f"{path.name} line {lineno}"
        if not line.strip():
            continue
        parts = line.split()
        if len(parts) != 6:
            raise InputError(field, line.strip(), "must have 6 fields: n m C S sigma_C sigma_S")
        try:
            n, m = int(parts[0]), int(parts[1])
            vals = tuple(float(p) for p in parts[2:])
        except ValueError:
            raise InputError(field, line.strip(), "n, m must be integers and C, S, sigma_C, "
                             "sigma_S numbers") from None
        if not (0 <= m <= n) or not all(np.isfinite(vals)):
            raise InputError(field, line.strip(), "needs 0 <= m <= n and finite values")
        if m == 0 and vals[1] != 0.0:
            raise InputError(field, line.strip(), "S_n0 must be 0")
        if n == 1 and (vals[0] != 0.0 or vals[1] != 0.0):
            raise InputError(field, line.strip(), "degree-1 terms must be 0 (centre of mass)")
        if (n, m) in rows:
            raise InputError(field, line.strip(), f"duplicate coefficient (n, m) = ({n}, {m})")
        rows[(n, m)] = vals
    if not rows:
        raise InputError(path.name, "empty", "must hold coefficient rows")
    n_top = max(n for n, _ in rows)
    C = np.zeros((n_top + 1, n_top + 1))
    S, sC, sS = np.zeros_like(C), np.zeros_like(C), np.zeros_like(C)
    C[0, 0] = 1.0
    for n in range(1, n_top + 1):
        for m in range(n + 1):
            if (n, m) not in rows:
                raise InputError(path.name, f"(n, m) = ({n}, {m})", "missing coefficient row")
            C[n, m], S[n, m], sC[n, m], sS[n, m] = rows[(n, m)]
    return SphericalHarmonicField(float(mu), float(radius), C, S, sC, sS)


def _data_dir() -> Path:
    return Path(str(resources.files("proxops") / "data" / "eros"))


def load_near15a(table: str | Path | None = None, label: str | Path | None = None
                 ) -> SphericalHarmonicField:
    """The NEAR15A 15x15 field of 433 Eros (Miller, Konopliv et al. 2002; the thesis's truth
    gravity, notes ch. 6 Sec. 1.4), with GM and the reference radius read from its PDS label.
    Defaults: the copies shipped in ``proxops/data/eros``."""
    table = Path(table) if table is not None else _data_dir() / "n15acoeff.tab"
    label = Path(label) if label is not None else table.with_suffix(".lbl")
    mu, radius = _read_label_constants(label.read_text(), label.name)
    return load_sh_coefficients(table, mu, radius)
