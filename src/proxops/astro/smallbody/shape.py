"""Triangle-mesh shape model of a small body, segment-mesh intersection and landmarks.

The thesis leaves the body shape Omega_body and the landmarks unspecified (notes P24); the
default here is the PDS Thomas plate model of Eros (856 vertices, 1708 plates, body-fixed frame
A, km in the file, m here). Landmarks are centroids of plates drawn at random with a seed.

Visibility of a landmark (thesis (6.15): the segment from the spacecraft to the landmark must
not cross the body) uses a compiled Moller-Trumbore test over all plates with early exit,
skipping the landmark's own plate; the caller culls first with the cheap tests (field of view,
plate facing the spacecraft), so only a handful of segments per measurement reach this loop.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numba as nb
import numpy as np

from proxops.validation import InputError

__all__ = ["ShapeModel", "load_plate_model", "segment_hits_mesh"]


@nb.njit(cache=True)
def segment_hits_mesh(p: np.ndarray, q: np.ndarray, v0: np.ndarray, e1: np.ndarray,
                      e2: np.ndarray, skip: int) -> bool:
    """Whether the open segment ``p -> q`` crosses any triangle ``(v0, v0+e1, v0+e2)`` other
    than number ``skip`` (Moller & Trumbore 1997; end points excluded with a 1e-9 margin)."""
    d = q - p
    for i in range(v0.shape[0]):
        if i == skip:
            continue
        a1, a2, a3 = e1[i, 0], e1[i, 1], e1[i, 2]
        b1, b2, b3 = e2[i, 0], e2[i, 1], e2[i, 2]
        # P = d x e2
        p1 = d[1] * b3 - d[2] * b2
        p2 = d[2] * b1 - d[0] * b3
        p3 = d[0] * b2 - d[1] * b1
        det = a1 * p1 + a2 * p2 + a3 * p3
        if abs(det) < 1e-300:
            continue
        inv = 1.0 / det
        s1, s2, s3 = p[0] - v0[i, 0], p[1] - v0[i, 1], p[2] - v0[i, 2]
        u = (s1 * p1 + s2 * p2 + s3 * p3) * inv
        if u < 0.0 or u > 1.0:
            continue
        # Q = s x e1
        q1 = s2 * a3 - s3 * a2
        q2 = s3 * a1 - s1 * a3
        q3 = s1 * a2 - s2 * a1
        v = (d[0] * q1 + d[1] * q2 + d[2] * q3) * inv
        if v < 0.0 or u + v > 1.0:
            continue
        t = (b1 * q1 + b2 * q2 + b3 * q3) * inv
        if 1e-9 < t < 1.0 - 1e-9:
            return True
    return False


@dataclass(frozen=True)
class ShapeModel:
    """A closed triangle mesh in the body frame A [m].

    Attributes
    ----------
    vertices : ndarray (nv, 3)
    faces : ndarray (nf, 3) of int
        Vertex indices (counter-clockwise seen from outside for outward normals).
    """

    vertices: np.ndarray
    faces: np.ndarray

    @property
    def v0(self) -> np.ndarray:
        return np.ascontiguousarray(self.vertices[self.faces[:, 0]])

    @property
    def e1(self) -> np.ndarray:
        return np.ascontiguousarray(self.vertices[self.faces[:, 1]] - self.v0)

    @property
    def e2(self) -> np.ndarray:
        return np.ascontiguousarray(self.vertices[self.faces[:, 2]] - self.v0)

    @property
    def centroids(self) -> np.ndarray:
        return self.vertices[self.faces].mean(axis=1)

    @property
    def normals(self) -> np.ndarray:
        """Unit plate normals, oriented away from the centroid of the body."""
        n = np.cross(self.e1, self.e2)
        n /= np.linalg.norm(n, axis=1)[:, None]
        out = np.sign(np.einsum("ij,ij->i", n, self.centroids - self.vertices.mean(axis=0)))
        return n * np.where(out == 0, 1.0, out)[:, None]

    @property
    def volume(self) -> float:
        """Enclosed volume [m^3] (divergence theorem; sign-independent)."""
        v0 = self.vertices[self.faces[:, 0]]
        v1 = self.vertices[self.faces[:, 1]]
        v2 = self.vertices[self.faces[:, 2]]
        return float(abs(np.einsum("ij,ij->i", v0, np.cross(v1, v2)).sum()) / 6.0)

    def segment_blocked(self, p_A: np.ndarray, q_A: np.ndarray, skip: int = -1) -> bool:
        """Whether the segment ``p_A -> q_A`` [m, frame A] crosses the body."""
        return bool(segment_hits_mesh(np.asarray(p_A, float), np.asarray(q_A, float),
                                      self._cache()[0], self._cache()[1], self._cache()[2],
                                      int(skip)))

    def _cache(self):
        c = self.__dict__.get("_mt")
        if c is None:
            c = (self.v0, self.e1, self.e2)
            object.__setattr__(self, "_mt", c)
        return c

    def landmarks(self, count: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
        """``count`` landmarks at the centroids of distinct plates drawn with ``seed``:
        positions (count, 3) in A [m] and their plate indices."""
        nf = self.faces.shape[0]
        if not isinstance(count, (int, np.integer)) or not 1 <= count <= nf:
            raise InputError("landmarks", count, f"must be an integer in [1, {nf}]")
        idx = np.sort(np.random.default_rng(seed).choice(nf, size=int(count), replace=False))
        return self.centroids[idx], idx


def load_plate_model(path: str | Path | None = None, scale: float = 1e3) -> ShapeModel:
    """Parse a PDS plate model: rows ``v x y z`` (vertices, km) then ``f i j k`` (zero-based
    vertex indices). Every line is checked; a bad one raises :class:`InputError` naming it.
    Default: the shipped Eros 1708-plate Thomas model; ``scale`` converts to metres."""
    path = (Path(path) if path is not None
            else Path(str(resources.files("proxops") / "data" / "eros" / "eros001708.tab")))
    verts: list[tuple[float, float, float]] = []
    faces: list[tuple[int, int, int]] = []
    for lineno, line in enumerate(path.read_text().splitlines(), start=1):
        field = f"{path.name} line {lineno}"
        parts = line.split()
        if not parts:
            continue
        if len(parts) != 4 or parts[0] not in ("v", "f"):
            raise InputError(field, line.strip(), "must be 'v x y z' or 'f i j k'")
        if parts[0] == "v":
            if faces:
                raise InputError(field, line.strip(), "vertices must precede the plates")
            try:
                xyz = tuple(float(s) for s in parts[1:])
            except ValueError:
                raise InputError(field, line.strip(), "vertex coordinates must be numbers"
                                 ) from None
            if not all(np.isfinite(xyz)):
                raise InputError(field, line.strip(), "vertex coordinates must be finite")
            verts.append(xyz)
        else:
            try:
                ijk = tuple(int(s) for s in parts[1:])
            except ValueError:
                raise InputError(field, line.strip(), "plate indices must be integers") from None
            if min(ijk) < 0 or max(ijk) >= len(verts) or len(set(ijk)) != 3:
                raise InputError(field, line.strip(),
                                 f"plate indices must be 3 distinct in [0, {len(verts) - 1}]")
            faces.append(ijk)
    if len(verts) < 4 or len(faces) < 4:
        raise InputError(path.name, (len(verts), len(faces)), "needs >= 4 vertices and plates")
    return ShapeModel(np.asarray(verts) * scale, np.asarray(faces, dtype=np.int64))
