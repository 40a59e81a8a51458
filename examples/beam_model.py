"""The ion-beam model on its own (IBS paper Sec. 3), from the Python API.

What it shows: the force and torque that the beam of the shepherd exerts on the Zenit-2
target (a cylinder) for a few relative positions and attitudes, with the closed-form ray
model (``method="exact"``) against the paper's discretized grid (``"accurate"`` panels), and
how the force falls once the target leaves the beam cone (partial impact).

Run: ``python examples/beam_model.py``.
"""

from __future__ import annotations

import numpy as np

from proxops.astro.rotations import rot3
from proxops.ibs import beam_force_torque

NOMINAL = np.array([0.0, -12.0, 0.0])  # target centre in CLVLH [m]: 12 m along -y


def main(n_alpha: int = 100, n_beta: int = 20) -> list[dict[str, object]]:
    rows = []
    cases = {
        "nominal, axis along x": (NOMINAL, np.eye(3)),
        "nominal, tilted 30 deg": (NOMINAL, rot3(np.radians(30.0))),
        "1 m radial offset": (NOMINAL + np.array([1.0, 0.0, 0.0]), np.eye(3)),
        "3 m radial offset (partial)": (NOMINAL + np.array([3.0, 0.0, 0.0]), np.eye(3)),
    }
    print(f"{'case':32s} {'method':9s} {'F_x [mN]':>9s} {'F_y [mN]':>9s} {'|M| [mN m]':>10s}")
    for label, (pos, R) in cases.items():
        for method in ("exact", "accurate"):
            f, m = beam_force_torque(pos, R, n_alpha=n_alpha, n_beta=n_beta, method=method)
            rows.append({"case": label, "method": method, "force_clvlh_N": f.tolist(),
                         "torque_body_Nm": m.tolist()})
            print(f"{label:32s} {method:9s} {1e3 * f[0]:9.3f} {1e3 * f[1]:9.3f} "
                  f"{1e3 * np.linalg.norm(m):10.4f}")
    return rows


if __name__ == "__main__":
    main()
