"""Eros navigation sensors (thesis Sec. 6.2, Table 6.2; notes ch. 6 Sec. 1.5, 2.3-2.4).

* :class:`Camera` - pinhole, 2048 x 2048 px, focal length 300 mm, pixel width 75.8 um
  (thesis value; ``2 f sin 15 deg / 2048``), boresight ``k_C = -i_B`` (R_B^C of (6.4)).
  Landmark pixels (6.19)-(6.21): ``rho^C = R_B^C R_I^B rho^I`` with ``rho = r - r_lmk``
  (landmark to spacecraft, so a landmark in front has ``z_C < 0``), ``u = f x/z``,
  ``v = f y/z``, ``p = floor(u / p_w + noise)`` with the principal point at the centre
  (pixels -1024..1023). A landmark is *visible* when its plate faces the spacecraft, it is in
  front of the camera, its pixel lies on the detector and the segment to it does not cross
  the body (thesis (6.15), Moller-Trumbore over the plate model).
* :class:`Lidar` - range ``|rho|`` to the same landmarks, 5 m noise.
* :class:`StarTracker` - ``sigma_meas = sigma_BI (+) e tan(dtheta/4)``, ``dtheta ~ N(0, 10")``
  about a uniformly random unit axis ``e`` (notes [UNSPEC]), composed with (2.88).
* :class:`Gyro` - ``omega + bias + N(0, 0.05 deg/h)``, bias 5 deg/h per axis (Table 6.2).

Selection rule (the thesis processes at most l = 3 landmarks per orbit-filter call and does not
say which): among the candidates that pass the cheap tests, the ones *closest to the
boresight* (smallest pixel radius) are checked for line of sight in that order until
``max_landmarks`` visible ones are found; only then is the expensive segment test run.

Every sensor draws from its own ``numpy`` generator made from a seed, so a seed fixes the run.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from proxops.astro.mrp import dcm_from_mrp, mrp_compose, mrp_switch
from proxops.astro.smallbody.shape import ShapeModel, segment_hits_mesh
from proxops.validation import InputError

__all__ = [
    "ARCSEC",
    "DEG_PER_H",
    "R_B_TO_C",
    "Camera",
    "Gyro",
    "LandmarkObservation",
    "LandmarkSensors",
    "Lidar",
    "StarTracker",
    "sensor_streams",
]

ARCSEC = np.pi / (180.0 * 3600.0)
DEG_PER_H = np.pi / (180.0 * 3600.0)
"""1 deg/h in rad/s (numerically equal to 1 arcsec in rad)."""
R_B_TO_C = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
"""Passive ``R_B^C`` of thesis (6.4): ``k_C = -i_B``."""


def sensor_streams(seed: int, count: int = 4) -> list[np.random.Generator]:
    """Independent generators for the sensors, all from one seed."""
    return [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(count)]


@dataclass(frozen=True)
class LandmarkObservation:
    """Landmarks a camera + LIDAR pair measured at one instant."""

    index: np.ndarray
    """Landmark numbers (into the landmark table)."""
    position_A: np.ndarray
    """Their positions in A [m], (l, 3)."""
    pixels: np.ndarray
    """Measured pixel coordinates (l, 2)."""
    ranges: np.ndarray
    """Measured ranges [m] (l,)."""

    @property
    def vector(self) -> np.ndarray:
        """Stacked measurement ``[p_1, ..., p_l, rho_1, ..., rho_l]`` (thesis (6.15)/(6.22))."""
        return np.concatenate([self.pixels.ravel(), self.ranges])


@dataclass
class Camera:
    """Pinhole camera with landmark visibility (see the module docstring)."""

    focal_length: float = 0.3
    pixel_width: float = 75.8e-6
    resolution: int = 2048
    noise_px: float = 0.5
    bias_px: float = 0.0

    def project(self, rho_C: np.ndarray) -> np.ndarray:
        """Continuous pixel coordinates ``[u, v] / p_w`` of C-frame vectors (l, 3) (6.20)."""
        z = rho_C[:, 2]
        return np.stack([self.focal_length * rho_C[:, 0] / z,
                         self.focal_length * rho_C[:, 1] / z], axis=1) / self.pixel_width

    def candidates(self, r_I: np.ndarray, sigma_BI: np.ndarray, R_IA: np.ndarray,
                   landmarks_A: np.ndarray, normals_A: np.ndarray) -> tuple[np.ndarray, ...]:
        """Landmarks that face the spacecraft, are in front and fall on the detector, sorted
        by pixel radius: (indices, continuous pixels, ranges)."""
        r_A = R_IA @ r_I
        rho_A = r_A[None, :] - landmarks_A
        facing = np.einsum("ij,ij->i", rho_A, normals_A) > 0.0
        rho_C = rho_A @ (R_B_TO_C @ dcm_from_mrp(sigma_BI) @ R_IA.T).T
        front = rho_C[:, 2] < 0.0
        ok = np.flatnonzero(facing & front)
        pix = self.project(rho_C[ok])
        half = self.resolution // 2
        on = np.all((pix >= -half) & (pix < half), axis=1)
        ok, pix = ok[on], pix[on]
        order = np.argsort(np.hypot(pix[:, 0], pix[:, 1]))
        return ok[order], pix[order], np.linalg.norm(rho_A[ok[order]], axis=1)


@dataclass
class Lidar:
    """Range to landmarks, Gaussian noise (Table 6.2: 5 m, no bias)."""

    noise_m: float = 5.0
    bias_m: float = 0.0


class LandmarkSensors:
    """Camera + LIDAR on the plate model: visible landmarks and their noisy measurements."""

    def __init__(self, shape: ShapeModel, landmarks_A: np.ndarray, plates: np.ndarray,
                 camera: Camera | None = None, lidar: Lidar | None = None,
                 max_landmarks: int = 3, rng_camera: np.random.Generator | None = None,
                 rng_lidar: np.random.Generator | None = None) -> None:
        if not isinstance(max_landmarks, (int, np.integer)) or max_landmarks < 1:
            raise InputError("max_landmarks", max_landmarks, "must be an integer >= 1")
        self.shape = shape
        self.landmarks_A = np.ascontiguousarray(landmarks_A, dtype=float)
        self.plates = np.asarray(plates, dtype=np.int64)
        self.normals_A = shape.normals[self.plates]
        self.camera = camera if camera is not None else Camera()
        self.lidar = lidar if lidar is not None else Lidar()
        self.max_landmarks = int(max_landmarks)
        self._mt = (shape.v0, shape.e1, shape.e2)
        self.rng_camera = rng_camera if rng_camera is not None else np.random.default_rng(0)
        self.rng_lidar = rng_lidar if rng_lidar is not None else np.random.default_rng(1)

    def visible(self, r_I: np.ndarray, sigma_BI: np.ndarray, R_IA: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Up to ``max_landmarks`` visible landmarks, closest to the boresight first:
        (indices, true continuous pixels, true ranges)."""
        idx, pix, rng = self.camera.candidates(r_I, sigma_BI, R_IA, self.landmarks_A,
                                               self.normals_A)
        r_A = R_IA @ r_I
        keep: list[int] = []
        for j, q in enumerate(idx):
            if not segment_hits_mesh(r_A, self.landmarks_A[q], *self._mt, int(self.plates[q])):
                keep.append(j)
                if len(keep) == self.max_landmarks:
                    break
        k = np.asarray(keep, dtype=np.int64)
        return idx[k], pix[k], rng[k]

    def measure(self, r_I: np.ndarray, sigma_BI: np.ndarray, R_IA: np.ndarray
                ) -> LandmarkObservation:
        """Noisy pixels (floored, (6.21)) and ranges of the visible landmarks."""
        idx, pix, rng = self.visible(r_I, sigma_BI, R_IA)
        cam, lid = self.camera, self.lidar
        noisy = pix + cam.bias_px + cam.noise_px * self.rng_camera.standard_normal(pix.shape)
        ranges = rng + lid.bias_m + lid.noise_m * self.rng_lidar.standard_normal(rng.shape)
        return LandmarkObservation(idx, self.landmarks_A[idx], np.floor(noisy), ranges)


@dataclass
class StarTracker:
    """MRP star tracker: rotation-angle noise about a random axis (Table 6.2: 10 arcsec)."""

    noise_rad: float = 10.0 * ARCSEC
    rng: np.random.Generator | None = None

    def measure(self, sigma_BI: np.ndarray) -> np.ndarray:
        """``sigma_BI (+) e tan(dtheta/4)`` (2.86), (2.88), short set."""
        rng = self.rng if self.rng is not None else np.random.default_rng(2)
        e = rng.standard_normal(3)
        e /= np.linalg.norm(e)
        d = e * np.tan(self.noise_rad * rng.standard_normal() / 4.0)
        return mrp_switch(mrp_compose(np.asarray(sigma_BI, float), d))

    @property
    def variance(self) -> float:
        """Per-component variance of the MRP noise, ``tan(s/4)^2 / 3`` (notes P23)."""
        return float(np.tan(self.noise_rad / 4.0) ** 2 / 3.0)


@dataclass
class Gyro:
    """Rate gyro with a constant bias (Table 6.2: 5 deg/h bias, 0.05 deg/h noise per axis)."""

    bias: np.ndarray | None = None
    noise_rad_s: float = 0.05 * DEG_PER_H
    rng: np.random.Generator | None = None

    def __post_init__(self) -> None:
        if self.bias is None:
            self.bias = np.full(3, 5.0 * DEG_PER_H)

    def measure(self, omega_B: np.ndarray) -> np.ndarray:
        rng = self.rng if self.rng is not None else np.random.default_rng(3)
        return np.asarray(omega_B, float) + self.bias + self.noise_rad_s * rng.standard_normal(3)
