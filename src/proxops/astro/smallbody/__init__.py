"""Small-body environment (thesis ch. 6, notes Sec. 1.1-1.6): the rotating asteroid frame,
Sun third body and solar radiation pressure, the five-mass spacecraft and its gravity-gradient
torque, and the triangle-mesh shape model with landmarks."""

from proxops.astro.smallbody.environment import (
    AU,
    MU_SUN,
    P_SRP_1AU,
    accel_srp,
    accel_third_body,
    asteroid_dcm,
)
from proxops.astro.smallbody.eros import ErosModel
from proxops.astro.smallbody.shape import ShapeModel, load_plate_model, segment_hits_mesh
from proxops.astro.smallbody.spacecraft import PointMassSpacecraft, gravity_gradient_torque

__all__ = [
    "AU",
    "MU_SUN",
    "P_SRP_1AU",
    "ErosModel",
    "PointMassSpacecraft",
    "ShapeModel",
    "accel_srp",
    "accel_third_body",
    "asteroid_dcm",
    "gravity_gradient_torque",
    "load_plate_model",
    "segment_hits_mesh",
]
