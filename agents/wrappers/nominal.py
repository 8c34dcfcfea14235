"""The nominal models the wrappers use, built once: the pendulum's LQR cost-to-go matrix (the alive bonus's and
the state-feedback prior's measure of how upright the pendulum is) and the nominal arm (the computed-torque prior)."""
from __future__ import annotations

import numpy as np

__all__ = ["pendulum_lqr_cost_matrix", "nominal_arm"]


_LQR_P = None


def pendulum_lqr_cost_matrix() -> np.ndarray:
    """P of the LQR cost-to-go xᵀPx of the nominal virtual-link model, x = (θ1 − 90°, θ̇1, θv, θ̇v).

    Nam & Yi eq. 8 linearized at θ3 = 0 (:func:`baselines.design.pendulum_linearization`),
    Q = diag(5°, 60°/s, 10°, 100°/s)⁻², R = (0.2 N·m)⁻² (python-control's ``lqr``).
    From the paper's start under the default disturbance dip-sfc keeps xᵀPx ≤ 0.47 over the last
    10 s (``python -m agents.score --diagnose dip-sfc``).
    Computed once.
    """
    global _LQR_P
    if _LQR_P is None:
        import control
        from baselines.design import pendulum_linearization
        from envs.params import PendulumParams
        A, B = pendulum_linearization(PendulumParams(), 0.0)
        Q = np.diag(1.0 / np.radians([5.0, 60.0, 10.0, 100.0]) ** 2)
        _, P, _ = control.lqr(A, B, Q, np.array([[1.0 / 0.2 ** 2]]))
        _LQR_P = np.asarray(P, dtype=float)
    return _LQR_P


_ARM = None


def nominal_arm():
    """The nominal ArmParams, built once (the prior runs at every control step)."""
    global _ARM
    if _ARM is None:
        from envs.params import ArmParams
        _ARM = ArmParams()
    return _ARM
