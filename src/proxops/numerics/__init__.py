"""Ground-level numerics that every layer may import: compiled integrators and B-splines.

* :mod:`~proxops.numerics.integrators`: the compiled DOP853 and its per-model specialisation;
* :mod:`~proxops.numerics.bspline`: clamped B-spline knots, basis matrices and derivatives;
* :mod:`~proxops.numerics.finite`: a compiled finiteness test for per-step input checks.
"""
