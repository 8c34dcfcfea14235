"""Gain design as plain functions (python-control style): arrays in, gains out.

Numpydoc docstrings; bad arguments raise ValueError naming the problem.
The controllers in :mod:`baselines.arm` and :mod:`baselines.pendulum` run these gains.
"""
from __future__ import annotations

import functools

import numpy as np

__all__ = ["ARM_READINGS", "PENDULUM_LAMBDA", "arm_design_params", "damping_and_frequency", "arm_target_poles",
           "pole_placement_pd", "decoupling_pid", "closed_loop_system", "closed_loop_matrix", "ecc_closed_loop_matrix",
           "pendulum_linearization", "acker", "pendulum_sfc_gain", "pendulum_sfc_gain_table", "pendulum_sfc_gain_grid",
           "spectral_abscissa", "common_gain_search", "nfc_dbar", "nfc_dbar_rows"]

# ===================================================================== manipulator
# (Han & Hong: eqs. 17, 18, 24, 30)

#: Han & Hong section IV prints F = diag(18, 16), E = diag(144, 100), K = diag(100, 100).
#: With e_i = 2ζω, f_i = ω² (eq. 17) that gives ζ ≈ 17 and a pole at −0.125 rad/s; the
#: swapped pair E = diag(18, 16), F = diag(144, 100) gives ω = 12, 10 rad/s with
#: ζ = 0.75, 0.8 (SPEC section 1).  "swapped" is the default reading.
ARM_READINGS = {
    "swapped": {"E": (18.0, 16.0), "F": (144.0, 100.0), "K": (100.0, 100.0)},
    "printed": {"E": (144.0, 100.0), "F": (18.0, 16.0), "K": (100.0, 100.0)},
}


def _square(name, X, n=None):
    """``X`` as a finite float (n, n) array; raise ValueError naming ``name`` otherwise."""
    try:
        X = np.asarray(X, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a numeric (n, n) array, got {X!r}") from None
    if X.ndim != 2 or X.shape[0] != X.shape[1] or X.shape[0] == 0:
        raise ValueError(f"{name} must be a square (n, n) array, got shape {X.shape}")
    if n is not None and X.shape[0] != n:
        raise ValueError(f"{name} must be ({n}, {n}) like A_I, got shape {X.shape}")
    if not np.all(np.isfinite(X)):
        raise ValueError(f"{name} contains NaN or infinity")
    return X


def _diag_param(name, X, n=None):
    """A design matrix given as (n,) diagonal values or an (n, n) array -> (n, n) float."""
    try:
        X = np.asarray(X, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be numeric: (n,) diagonal values or an (n, n) array, got {X!r}") from None
    if X.ndim == 1:
        if X.size == 0:
            raise ValueError(f"{name} must not be empty")
        X = np.diag(X)
    return _square(name, X, n)


def _inertia(A_I):
    A_I = _square("A_I", A_I)
    if not np.allclose(A_I, A_I.T, rtol=1e-9, atol=1e-12):
        raise ValueError("A_I (the inertia matrix M(q_p), eq. 10) must be symmetric")
    if np.min(np.linalg.eigvalsh(0.5 * (A_I + A_I.T))) <= 0:
        raise ValueError("A_I (the inertia matrix M(q_p), eq. 10) must be positive definite")
    return A_I


def arm_design_params(reading: str = "swapped"):
    """Design matrices E, F, K of Han & Hong section IV.

    Parameters
    ----------
    reading : {"swapped", "printed"}
        ``"swapped"`` (default, SPEC section 1): E = diag(18, 16), F = diag(144, 100),
        i.e. ω = 12, 10 rad/s and ζ = 0.75, 0.8 in s² + e_i s + f_i (eq. 17).
        ``"printed"``: E = diag(144, 100), F = diag(18, 16) as the text prints them
        (ζ ≈ 17, a slow real pole at −0.125 rad/s).  K = diag(100, 100) in both.

    Returns
    -------
    E, F, K : ndarray, shape (2, 2)
        Diagonal design matrices: the damping terms e_i, the stiffness terms f_i of
        eq. (17) and the extra poles −k_i of eq. (31).

    Raises
    ------
    ValueError
        If ``reading`` is not one of the two readings.
    """
    if reading not in ARM_READINGS:
        raise ValueError(f"reading must be one of {sorted(ARM_READINGS)}, got {reading!r}")
    r = ARM_READINGS[reading]
    return np.diag(r["E"]), np.diag(r["F"]), np.diag(r["K"])


def damping_and_frequency(E, F):
    """ζ_i and ω_i of the factors s² + e_i s + f_i (eq. 17), and their roots.

    Parameters
    ----------
    E, F : array_like, (n,) or diagonal (n, n)
        e_i = 2 ζ_i ω_i and f_i = ω_i² (f_i > 0).

    Returns
    -------
    zeta, omega : ndarray, shape (n,)
    roots : ndarray, shape (n, 2), complex
        The two roots of each factor.

    Raises
    ------
    ValueError
        If E or F is not diagonal, or some f_i <= 0.
    """
    E, F = _diag_param("E", E), _diag_param("F", F)
    n = E.shape[0]
    F = _diag_param("F", F, n)
    for name, X in (("E", E), ("F", F)):
        if np.any(X - np.diag(np.diag(X))):
            raise ValueError(f"{name} must be diagonal for the factors of eq. (17)")
    e, f = np.diag(E), np.diag(F)
    if np.any(f <= 0):
        raise ValueError(f"every f_i must be > 0 (f_i = ω_i²), got {f}")
    omega = np.sqrt(f)
    zeta = e / (2 * omega)
    roots = np.array([np.roots([1.0, ei, fi]).astype(complex) for ei, fi in zip(e, f)])
    return zeta, omega, roots


def arm_target_poles(E, F, K):
    """Roots of Δ2(s) = Π(s² + e_i s + f_i)·Π(s + k_i) (eqs. 17, 30, 31).

    Parameters
    ----------
    E, F, K : array_like, (n,) or (n, n)
        Design matrices; the product form holds for diagonal matrices.  For general
        matrices the roots are those of det(I s² + E s + F)·det(I s + K).

    Returns
    -------
    poles : ndarray, shape (3n,), complex, sorted by (real, imag)
    """
    E = _diag_param("E", E)
    n = E.shape[0]
    F, K = _diag_param("F", F, n), _diag_param("K", K, n)
    Z, I = np.zeros((n, n)), np.eye(n)
    companion = np.block([[Z, I], [-F, -E]])      # det(sI − companion) = det(I s² + E s + F)
    poles = np.concatenate([np.linalg.eigvals(companion), np.linalg.eigvals(-K)]).astype(complex)
    return np.sort_complex(poles)


def pole_placement_pd(A_I, B_I, C_I, E, F):
    """Pole-placement PD gains of Han & Hong eq. (18).

    K_P = A_I F − C_I and K_D = A_I E − B_I, so that the inner loop (14)-(15) on the
    linearized arm (8) has the characteristic polynomial
    Δ1(s) = det(I s² + E s + F) = Π(s² + e_i s + f_i) (eqs. 16, 17).

    Parameters
    ----------
    A_I, B_I, C_I : array_like, shape (n, n)
        Linearized model at the operating point (eq. 10): A_I = M(q_p) (symmetric
        positive definite), B_I = ∂N/∂q̇, C_I = ∂(N + G)/∂q.
    E, F : array_like, (n,) or (n, n)
        Design matrices of eq. (17) (see :func:`arm_design_params`).

    Returns
    -------
    K_P, K_D : ndarray, shape (n, n)
        Position and velocity feedback gains, N·m/rad and N·m·s/rad.

    Raises
    ------
    ValueError
        On non-square, mismatched or non-finite arrays, or an A_I that is not
        symmetric positive definite.
    """
    A_I = _inertia(A_I)
    n = A_I.shape[0]
    B_I, C_I = _square("B_I", B_I, n), _square("C_I", C_I, n)
    E, F = _diag_param("E", E, n), _diag_param("F", F, n)
    return A_I @ F - C_I, A_I @ E - B_I


def decoupling_pid(A_I, E, F, K):
    """Decoupling PID gains of Han & Hong eq. (24) (also the gains (44)).

    Q_P = A_I E K, Q_I = A_I F K and Q_D = A_I K: with the inner loop of
    :func:`pole_placement_pd`, W_1(s) Q(s) = K / s (eq. 21), so each joint follows its
    reference through k_i / (s + k_i) on the linear model.

    Parameters
    ----------
    A_I : array_like, shape (n, n)
        M(q_p), symmetric positive definite.
    E, F, K : array_like, (n,) or (n, n)
        Design matrices of eqs. (17) and (21).

    Returns
    -------
    Q_P, Q_I, Q_D : ndarray, shape (n, n)
        Proportional (N·m/rad), integral (N·m/(rad·s)) and derivative (N·m·s/rad) gains.

    Raises
    ------
    ValueError
        On non-square, mismatched or non-finite arrays, or an A_I that is not
        symmetric positive definite.
    """
    A_I = _inertia(A_I)
    n = A_I.shape[0]
    E, F, K = (_diag_param(nm, X, n) for nm, X in (("E", E), ("F", F), ("K", K)))
    return A_I @ E @ K, A_I @ F @ K, A_I @ K


def closed_loop_system(A_I, B_I, C_I, K_P, K_D, Q_P, Q_I, Q_D):
    """State and input matrices of the closed loop of Han & Hong eq. (28).

    The linearized arm (8), A_I θ̈ + B_I θ̇ + C_I θ = τ, under the full law (33),
    τ = −K_P θ − K_D θ̇ + Q_P e + Q_I γ + Q_D ė with e = θ_d − θ and γ̇ = e (eq. 27),
    in the state (θ, θ̇, γ) and the input (θ_d, θ̇_d):

    ::

        d/dt [θ; θ̇; γ] = [[0, I, 0], [−A21, −A22, +A23], [−I, 0, 0]] [θ; θ̇; γ]
                         + [[0, 0], [A_I⁻¹Q_P, A_I⁻¹Q_D], [I, 0]] [θ_d; θ̇_d]

    with A21 = A_I⁻¹(C_I + K_P + Q_P), A22 = A_I⁻¹(B_I + K_D + Q_D),
    A23 = A_I⁻¹Q_I.  Eq. (28) prints −A23 in the (2, 3) block; with γ̇ = θ_d − θ
    (row 3, as printed) that sign would make the characteristic polynomial
    s³ + A22 s² + A21 s − A23, contradicting the paper's own eq. (29).  The matrix
    here is derived from (8), (27) and (33), and its characteristic polynomial is
    (29): det(I s³ + A22 s² + A21 s + A23).  Pass K_P = K_D = 0 to get the PID (36)
    alone on the linear model (the closed loop of eq. 37).

    Parameters
    ----------
    A_I, B_I, C_I : array_like, shape (n, n)
        Linearized model (eq. 10).
    K_P, K_D, Q_P, Q_I, Q_D : array_like, shape (n, n)
        Gains of eqs. (18) and (24), or any others.

    Returns
    -------
    A_cl : ndarray, shape (3n, 3n)
    B_cl : ndarray, shape (3n, 2n)

    Raises
    ------
    ValueError
        On non-square, mismatched or non-finite arrays, or a non-SPD A_I.
    """
    A_I = _inertia(A_I)
    n = A_I.shape[0]
    B_I, C_I, K_P, K_D, Q_P, Q_I, Q_D = (
        _square(nm, X, n) for nm, X in (("B_I", B_I), ("C_I", C_I), ("K_P", K_P), ("K_D", K_D),
                                         ("Q_P", Q_P), ("Q_I", Q_I), ("Q_D", Q_D)))
    Ainv = np.linalg.inv(A_I)
    Z, I = np.zeros((n, n)), np.eye(n)
    A21 = Ainv @ (C_I + K_P + Q_P)
    A22 = Ainv @ (B_I + K_D + Q_D)
    A23 = Ainv @ Q_I
    A_cl = np.block([[Z, I, Z], [-A21, -A22, A23], [-I, Z, Z]])
    B_cl = np.block([[Z, Z], [Ainv @ Q_P, Ainv @ Q_D], [I, Z]])
    return A_cl, B_cl


def closed_loop_matrix(A_I, B_I, C_I, K_P, K_D, Q_P, Q_I, Q_D):
    """The 3n × 3n state matrix of Han & Hong eq. (28); see :func:`closed_loop_system`.

    Its eigenvalues are the roots of Δ2(s) = Δ1(s)·Δ(s) = Π(s² + e_i s + f_i)·Π(s + k_i)
    (eq. 30) when the gains come from :func:`pole_placement_pd` and
    :func:`decoupling_pid` at the same operating point as (A_I, B_I, C_I).

    Returns
    -------
    A_cl : ndarray, shape (3n, 3n), state (θ, θ̇, γ)
    """
    return closed_loop_system(A_I, B_I, C_I, K_P, K_D, Q_P, Q_I, Q_D)[0]


def ecc_closed_loop_matrix(A_I, B_I, C_I, Q_P, Q_I, Q_D):
    """The state matrix of Han & Hong eq. (37): the PID (36) alone on the linear model (12).

    With x = (θ, θ̇), A, B, C of eq. (12) and ė = θ̇_d − C ẋ,
    ``[[(I + B Q_D C)⁻¹(A − B Q_P C), (I + B Q_D C)⁻¹ B Q_I], [−C, 0]]``, in the state
    (x, γ).  This is the loop the error-compensation controller's outer PID sees once
    the compensation makes the arm behave like the linear model; with the gains (44)
    at an operating point where B_I = C_I = 0 (θ = 0 at rest) its characteristic
    polynomial is Π(s³ + k_i s² + e_i k_i s + f_i k_i).  Equal to
    ``closed_loop_matrix(A_I, B_I, C_I, 0, 0, Q_P, Q_I, Q_D)`` (tested).

    Parameters
    ----------
    A_I, B_I, C_I, Q_P, Q_I, Q_D : array_like, shape (n, n)

    Returns
    -------
    A_cl : ndarray, shape (3n, 3n)
    """
    A_I = _inertia(A_I)
    n = A_I.shape[0]
    B_I, C_I, Q_P, Q_I, Q_D = (_square(nm, X, n) for nm, X in (
        ("B_I", B_I), ("C_I", C_I), ("Q_P", Q_P), ("Q_I", Q_I), ("Q_D", Q_D)))
    Ainv = np.linalg.inv(A_I)
    Z, I = np.zeros((n, n)), np.eye(n)
    A = np.block([[Z, I], [-Ainv @ C_I, -Ainv @ B_I]])     # eq. (12)
    B = np.vstack([Z, Ainv])
    C = np.hstack([I, Z])
    # ė = θ̇_d − θ̇ and θ̇ = ẋ1 = C ẋ: the Q_D term moves to the left as (I + B Q_D C) ẋ
    S = np.eye(2 * n) + B @ Q_D @ C
    Sinv = np.linalg.inv(S)
    top = np.hstack([Sinv @ (A - B @ Q_P @ C), Sinv @ B @ Q_I])
    bottom = np.hstack([-C, Z])
    return np.vstack([top, bottom])


# ======================================================================== pendulum
# (Nam & Yi: eqs. 8, 10, 11; Ackermann's formula as python-control computes it)

import math as _math

from envs.models import virtual_chain as _virtual_chain
from envs.params import PendulumParams as _PendulumParams

#: Nam & Yi section 3: "임의의 특성근이 λ = 7.5": all four closed-loop poles at −7.5.
PENDULUM_LAMBDA = 7.5


def _check_pendulum_args(params, theta3, lam=PENDULUM_LAMBDA):
    if not isinstance(params, _PendulumParams):
        raise ValueError(f"params must be envs.params.PendulumParams, got {type(params).__name__}")
    if not (isinstance(theta3, (int, float, np.floating, np.integer)) and _math.isfinite(float(theta3))):
        raise ValueError(f"theta3 must be a finite angle in rad, got {theta3!r}")
    if not (isinstance(lam, (int, float, np.floating, np.integer)) and _math.isfinite(float(lam)) and lam > 0):
        raise ValueError(f"lam must be a finite number > 0 (the poles go to -lam), got {lam!r}")


def pendulum_linearization(params, theta3, friction=True):
    """Linearized virtual-link model about upright (Nam & Yi eq. 8).

    The links 2 and 3 are folded into one virtual link for a frozen θ3 (eqs. 4,
    5; :func:`envs.models.virtual_chain`), giving the two-link model of eqs. (2),
    (3) in the coordinates (θ1, θv).  It is linearized about upright,
    q = (π/2, 0), q̇ = 0: ``M Δq̈ + F Δq̇ + C Δq = (0, τ2)`` with M = A_I (the mass
    matrix) and C = C_I = ∂G/∂q; the velocity terms of N vanish at rest.  The
    input τ2 acts on joint 2 only: for a frozen θ3, θv − θ2 is a constant, so
    τ2 is also the generalized force on θv (virtual work) and joint 1 is passive.

    Parameters
    ----------
    params : envs.params.PendulumParams
        The model (controllers pass ``env.unwrapped.nominal_params``).
    theta3 : float
        Disturbance-link angle, rad (it enters through l2n and the virtual
        link's inertia, both even in θ3).
    friction : bool, default True
        Include the viscous friction f1, f2 of eqs. (2), (3) (``params.friction``)
        in A.  The paper keeps f1, f2 in its model; with the default 0.002
        N·m·s/rad it moves the gains by well under 1 %.

    Returns
    -------
    A : ndarray, shape (4, 4)
    B : ndarray, shape (4, 1)
        ``ẋ = A x + B τ2`` with x = (θ1 − π/2, θ̇1, θv, θ̇v) (rad, rad/s) and τ2 in N·m.

    Raises
    ------
    ValueError
        If ``params`` is not a PendulumParams or ``theta3`` is not finite.
    """
    _check_pendulum_args(params, theta3)
    chain = _virtual_chain(params, float(theta3))
    M, _, C = chain.linearize(np.array([_math.pi / 2, 0.0]))
    Minv = np.linalg.inv(M)
    F = np.diag(chain.friction) if friction else np.zeros((2, 2))
    A = np.zeros((4, 4))
    A[0, 1] = A[2, 3] = 1.0
    pos, vel = [0, 2], [1, 3]
    A[np.ix_(vel, pos)] = -Minv @ C
    A[np.ix_(vel, vel)] = -Minv @ F
    B = np.zeros((4, 1))
    B[vel, 0] = Minv @ np.array([0.0, 1.0])
    return A, B


def acker(A, B, poles):
    """Single-input pole placement by Ackermann's formula, ``K = e_nᵀ C⁻¹ p(A)``.

    The arithmetic of python-control's ``control.acker`` (0.10), operation for operation, so the gains
    are the same to the last bit (tests/test_baselines_pendulum.py compares them); here so that making a
    baseline does not import python-control, whose import (scipy.signal with it) costs about 1.8 CPU s
    in every process that makes one (an eval worker, a Ray task).

    Parameters
    ----------
    A : array_like, shape (n, n)
        State matrix.
    B : array_like, shape (n,) or (n, 1)
        Input matrix of the single input.
    poles : array_like, shape (n,)
        Desired closed-loop eigenvalues (repeated ones allowed).

    Returns
    -------
    K : ndarray, shape (n,)
        Gain with the eigenvalues of ``A − B K`` at ``poles``.

    Raises
    ------
    ValueError
        On a non-square ``A``, a ``B`` that is not one column of n rows, a wrong number of poles, or an
        unreachable (A, B).
    """
    A = _square("A", A)
    n = A.shape[0]
    B = np.array(B, dtype=float)
    if B.ndim == 1:
        B = B.reshape(-1, 1)
    if B.shape != (n, 1):
        raise ValueError(f"B must be one input column of {n} rows, got shape {B.shape}")
    if np.size(poles) != n:
        raise ValueError(f"poles: {n} expected (one per state), got {np.size(poles)}")
    ct = np.zeros((n, n))   # controllability matrix [B, AB, ..., A^(n-1) B]
    ct[:, :1] = B
    for k in range(1, n):
        ct[:, k:k + 1] = np.dot(A, ct[:, k - 1:k])
    if np.linalg.matrix_rank(ct) != n:
        raise ValueError("(A, B) is not reachable: pole placement is invalid")
    p = np.real(np.poly(poles))   # the desired characteristic polynomial, highest power first
    m = np.size(p)
    pmat = p[m - 1] * np.linalg.matrix_power(A, 0)
    for i in np.arange(1, m):
        pmat = pmat + p[m - i - 1] * np.linalg.matrix_power(A, i)
    return np.linalg.solve(ct, pmat)[-1, :]


def pendulum_sfc_gain(params, theta3, lam=PENDULUM_LAMBDA, friction=True):
    """State-feedback gain with all four poles at −λ (Nam & Yi eqs. 10, 11).

    Eq. (11), ``k = A_p(θ3)⁻¹ (L − B_p(θ3))``, is coefficient matching of the
    characteristic polynomial, i.e. Ackermann's formula, evaluated for the
    measured θ3.  Repeated poles need Ackermann (:func:`acker`, python-control's ``acker``);
    ``control.place`` refuses a pole of multiplicity above rank(B) = 1.

    Parameters
    ----------
    params : envs.params.PendulumParams
    theta3 : float
        Disturbance-link angle, rad.
    lam : float, default 7.5
        The paper's λ: all poles at −lam (1/s), lam > 0.
    friction : bool, default True
        Passed to :func:`pendulum_linearization`.

    Returns
    -------
    K : ndarray, shape (1, 4)
        Gain for ``τ2 = −K x``, x = (θ1 − π/2, θ̇1, θv, θ̇v); then
        det(sI − A + BK) = (s + lam)⁴.

    Raises
    ------
    ValueError
        On a bad ``params``, non-finite ``theta3``, or ``lam <= 0``.
    """
    _check_pendulum_args(params, theta3, lam)
    A, B = pendulum_linearization(params, theta3, friction)
    K = np.atleast_2d(np.asarray(acker(A, B, [-float(lam)] * 4), dtype=float))
    return K.reshape(1, 4)


def pendulum_sfc_gain_table(params, lam=PENDULUM_LAMBDA, friction=True, step_deg=0.5):
    """Gains of :func:`pendulum_sfc_gain` tabulated over |θ3| ∈ [0°, 180°].

    The virtual link depends on θ3 only through cos θ3 (l2n and its inertia are
    even in θ3), so the gain does too; a table over |θ3| with linear
    interpolation replaces one linearization + Ackermann per control step
    (about 0.3 ms, four times the cost of an env step).

    Parameters
    ----------
    params : envs.params.PendulumParams
    lam : float, default 7.5
    friction : bool, default True
    step_deg : float, default 0.5
        Grid spacing in degrees, in (0, 180].

    Returns
    -------
    theta3_grid : ndarray, shape (n,)
        |θ3| grid, rad, from 0 to π.
    K_table : ndarray, shape (n, 4)
        One gain row per grid point.

    Raises
    ------
    ValueError
        On bad arguments (see :func:`pendulum_sfc_gain`) or a step outside (0, 180].
    """
    _check_pendulum_args(params, 0.0, lam)
    pendulum_sfc_gain_grid(step_deg)   # its check, before the cache
    try:
        grid, table = _gain_table(params, float(lam), bool(friction), step_deg)
    except TypeError:   # an unhashable params-like object: designed each time
        grid, table = _gain_table.__wrapped__(params, float(lam), bool(friction), step_deg)
    return grid.copy(), table.copy()


@functools.lru_cache(maxsize=64)
def _gain_table(params, lam, friction, step_deg):
    """:func:`pendulum_sfc_gain_table`'s grid and table, designed once per process and set of arguments (every
    dip-sfc / dip-hybrid construction on one plant designs the same 361 gains, about 0.6 CPU s; the
    callers get copies, so the numbers are the same bit for bit)."""
    grid = pendulum_sfc_gain_grid(step_deg)
    table = np.vstack([pendulum_sfc_gain(params, th, lam, friction) for th in grid])
    return grid, table


def pendulum_sfc_gain_grid(step_deg=0.5) -> np.ndarray:
    """The |θ3| grid of :func:`pendulum_sfc_gain_table`, rad, from 0 to π in steps of at most ``step_deg``.

    Raises
    ------
    ValueError
        For a step outside (0, 180] degrees.
    """
    if not (isinstance(step_deg, (int, float)) and _math.isfinite(step_deg) and 0 < step_deg <= 180):
        raise ValueError(f"step_deg must be in (0, 180] degrees, got {step_deg!r}")
    return np.linspace(0.0, _math.pi, int(_math.ceil(180.0 / step_deg)) + 1)


def spectral_abscissa(A, B, K) -> float:
    """The largest real part of the eigenvalues of ``A − B K`` (1/s): below 0 the linear loop is stable.

    Parameters
    ----------
    A : array_like, shape (n, n)
    B : array_like, shape (n,) or (n, 1)
    K : array_like, shape (n,) or (1, n)
        Gain of ``u = −K x``.

    Returns
    -------
    float

    Raises
    ------
    ValueError
        On shapes that do not fit together.
    """
    A = _square("A", A)
    n = A.shape[0]
    B = np.asarray(B, dtype=float).reshape(-1, 1)
    K = np.asarray(K, dtype=float).reshape(1, -1)
    if B.shape[0] != n or K.shape[1] != n:
        raise ValueError(f"A is {n}x{n}: B needs {n} rows and K {n} columns, got B {B.shape}, K {K.shape}")
    return float(np.linalg.eigvals(A - B @ K).real.max())


def common_gain_search(systems, bounds, seed=0, maxiter=300, popsize=30):
    """Search one static gain for several linear plants at once (simultaneous stabilization).

    Minimizes the worst :func:`spectral_abscissa` over ``systems`` with SciPy's differential evolution
    over the box ``bounds``.  A result below 0 is a gain that stabilizes every plant (a certificate: check
    it with :func:`spectral_abscissa`); a result above 0 means that the search found none in the box, which
    is evidence, not a proof, that none exists there.  A memoryless controller's linearization at the
    equilibrium is such a gain, so a set of plants no gain holds is one that a controller without memory
    (or a model of the plant) cannot hold near upright either.

    Parameters
    ----------
    systems : sequence of (A, B)
        The plants, each ``ẋ = A x + B u`` of the same state size n (e.g. :func:`pendulum_linearization`
        of each plant).
    bounds : sequence of (low, high), length n
        The box searched, one interval per gain entry.
    seed : int, default 0
        Seed of the search (the result is a deterministic function of it).
    maxiter, popsize : int
        Differential evolution's generations and population multiplier.

    Returns
    -------
    K : ndarray, shape (n,)
        The best gain found.
    worst : float
        Its worst spectral abscissa over ``systems`` (1/s).

    Raises
    ------
    ValueError
        On no systems, systems of different sizes, or bounds that do not match them.
    """
    mats = [(_square("A", A), np.asarray(B, dtype=float).reshape(-1, 1)) for A, B in systems]
    if not mats:
        raise ValueError("systems: at least one (A, B) is needed")
    n = mats[0][0].shape[0]
    if any(A.shape[0] != n or B.shape[0] != n for A, B in mats):
        raise ValueError(f"systems: every (A, B) must have {n} states, as the first")
    bounds = [tuple(float(v) for v in b) for b in bounds]
    if len(bounds) != n or any(len(b) != 2 or not b[0] < b[1] for b in bounds):
        raise ValueError(f"bounds: {n} intervals (low, high) with low < high expected, got {bounds!r}")
    from scipy.optimize import differential_evolution   # here: making a baseline does not import SciPy

    As, Bs = np.stack([A for A, _ in mats]), np.stack([B for _, B in mats])     # (m, n, n), (m, n, 1)

    def worst(k):
        # one eigvals call for the stack: each plant's A - B k and its eigenvalues as one call per plant
        # gives them (the same LAPACK routine per matrix; B k has one product per entry), bit for bit
        return float(np.linalg.eigvals(As - Bs @ k.reshape(1, n)).real.max())

    res = differential_evolution(worst, bounds, seed=int(seed), maxiter=int(maxiter), popsize=int(popsize),
                                 tol=1e-12, polish=False)
    return np.asarray(res.x, dtype=float), float(res.fun)


def nfc_dbar(d11, d12, d22, form="spec"):
    """Effective inertia d̄ of the collocated linearization (Nam & Yi eqs. 12, 13).

    Eliminating θ̈1 with the passive joint's equation (2) from eq. (3) gives
    ``(d22 − d21 d12 / d11) θ̈v + N2 = τ2`` (d21 = d12).

    Parameters
    ----------
    d11, d12, d22 : float
        Entries of the virtual-link mass matrix, kg·m².
    form : {"spec", "printed"}
        ``"spec"`` (default): d22 − d12²/d11, the Schur complement (SPEC
        section 2).  ``"printed"``: (d22 − d12/d11)², as printed in eqs. (12),
        (13) -- dimensionally inconsistent (a typo), kept selectable because it
        changes the loop gain.

    Returns
    -------
    float

    Raises
    ------
    ValueError
        On an unknown ``form`` or d11 <= 0.
    """
    if form not in ("spec", "printed"):
        raise ValueError(f"form must be 'spec' or 'printed', got {form!r}")
    if not d11 > 0:
        raise ValueError(f"d11 must be > 0 (a mass-matrix diagonal), got {d11!r}")
    return float(_dbar(d11, d12, d22, form))


def nfc_dbar_rows(d11, d12, d22, form="spec"):
    """:func:`nfc_dbar` for (n,) arrays of the entries (a batch of rows): the same expression, an (n,) array.

    Raises
    ------
    ValueError
        On an unknown ``form`` or some d11 <= 0 (naming the rows).
    """
    if form not in ("spec", "printed"):
        raise ValueError(f"form must be 'spec' or 'printed', got {form!r}")
    d11 = np.asarray(d11, dtype=np.float64)
    bad = np.flatnonzero(~(d11 > 0))
    if bad.size:
        raise ValueError(f"d11 must be > 0 (a mass-matrix diagonal), got {d11[bad[:4]].tolist()} in rows "
                         f"{bad[:4].tolist()}")
    return _dbar(d11, np.asarray(d12, np.float64), np.asarray(d22, np.float64), form)


def _dbar(d11, d12, d22, form):
    """The two readings of d̄ (eqs. 12, 13), on floats or arrays (the square as libm ``pow`` for both, which
    is what a float's ``** 2`` is; numpy's array ``** 2`` multiplies and differs by an ulp at times)."""
    if form == "spec":
        return d22 - d12 * d12 / d11
    return np.float_power(d22 - d12 / d11, 2)
