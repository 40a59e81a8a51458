"""proxops.estimation: relative navigation (peer of :mod:`proxops.control`; neither imports
the other, a scenario wires them together).

* :mod:`.kalman` -- linear Kalman filter on a discrete model ``x+ = A x + B u + w``,
  ``y = C x + v``, with known inputs, and its steady-state (constant-gain) form.
* :mod:`.error_bound` -- guaranteed bound of the estimation error of a constant-gain filter
  when ``w`` and ``v`` are only known to lie in boxes (set-membership analysis of the error
  dynamics ``e+ = (I - L C) A e + (I - L C) w - L v+``).
* :mod:`.attitude` -- multiplicative EKF of a tumbling body's attitude, rate and COM offset
  from attitude samples, with the known external force and torque as inputs (the IBS
  target's attitude knowledge, issue 10).
"""

from proxops.estimation.attitude import RigidBodyAttitudeFilter
from proxops.estimation.error_bound import ErrorBound, estimation_error_bound
from proxops.estimation.kalman import (
    KalmanFilter,
    SteadyStateKalmanFilter,
    steady_state_gain,
    uniform_covariance,
)

__all__ = [
    "ErrorBound",
    "KalmanFilter",
    "RigidBodyAttitudeFilter",
    "SteadyStateKalmanFilter",
    "estimation_error_bound",
    "steady_state_gain",
    "uniform_covariance",
]
