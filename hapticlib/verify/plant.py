"""The device with the hand on its handle, discretized exactly (zero-order hold).

Shared by the simulator (:mod:`hapticlib.sim.simulator`) and the exact sampled loops
(:mod:`hapticlib.verify.exact`). State ``z = (x_1..x_n, v_1..v_n)``; inputs
``u = (F_d, F_f, x_sp, v_sp)``: actuator force (acting as ``-F_d`` on the last mass), friction
force on the last mass, hand set-point position and velocity (through ``k_H`` and ``b_H`` on
the handle; the hand's mass ``m_H`` moves with the handle).

**Energy.** The device's stored energy is ``E = v^T M v / 2 + x^T K x / 2`` (its masses and
springs, the hand's mass not included); it changes as

    dE/dt = F_h v_1 - F_d v_n + F_f v_n - v^T B v,

with ``F_h = k_H (x_sp - x_1) + b_H (v_sp - v_1) - m_H a_1`` the hand's force on the handle (its
spring, damper and its own mass's inertia) and ``B`` the device's dampers (the ground's too). Over
a step with the inputs held, the actuator's and the friction's work are exact products of the
held force and the actuator mass's displacement; the hand's work and the dampers' dissipation
are integrals of quadratic forms of ``zeta = (z, u)``, ``zeta' = [[A, B_u], [0, 0]] zeta``,
computed exactly by Van Loan's block exponential (:func:`energy_forms`).

References
----------
C. F. Van Loan, "Computing integrals involving the matrix exponential", IEEE Trans. Automatic
Control 23(3), 1978.
"""

from __future__ import annotations

import numpy as np

from .. import _checks
from ..errors import InputError
from ..model.chain import damping_matrix, mass_matrix, stiffness_matrix
from ..model.device import Device
from ..model.expm import expm
from ..model.human import Grasp
from ..model.zdomain import zoh

__all__ = [
    "continuous_plant",
    "discrete_plant",
    "discrete_plants",
    "lagged_plant",
    "mechanical_energy",
    "energy_forms",
    "lag_step",
    "lag_seconds",
    "MAX_LAG",
]

#: s: the longest actuator lag the loop takes (and the simulator's :class:`Setup`).
MAX_LAG = 1.0


def lag_seconds(value) -> float:
    """An actuator lag in s, checked (``None`` is none): from 0 to :data:`MAX_LAG`."""
    if value is None:
        return 0.0
    lag = _checks.number("actuator_lag", value, "s", nonnegative=True)
    if lag > MAX_LAG:
        raise InputError(
            f"actuator_lag must be from 0 to {MAX_LAG:g} s (an amplifier's and motor's electrical "
            f"time constant), got {value!r}"
        )
    return lag


def continuous_plant(device: Device, mass=0.0, damping=0.0, stiffness=0.0):
    """``(A, Bu)`` of the chain with a grasp ``(m_H, b_H, k_H)`` at the handle.

    The grasp values may be arrays of one shape ``S``; then ``A`` is ``S + (2n, 2n)`` and ``Bu``
    ``S + (2n, 4)``.
    """
    _checks.instance("device", device, Device)
    mH, bH, kH = np.broadcast_arrays(
        *(np.asarray(v, dtype=float) for v in (mass, damping, stiffness))
    )
    shape = mH.shape
    n = device.n
    M = np.broadcast_to(mass_matrix(device), shape + (n, n)).copy()
    B = np.broadcast_to(damping_matrix(device), shape + (n, n)).copy()
    K = np.broadcast_to(stiffness_matrix(device), shape + (n, n)).copy()
    M[..., 0, 0] += mH
    B[..., 0, 0] += bH
    K[..., 0, 0] += kH
    minv = 1.0 / np.diagonal(M, axis1=-2, axis2=-1)  # M is diagonal
    A = np.zeros(shape + (2 * n, 2 * n))
    A[..., :n, n:] = np.eye(n)
    A[..., n:, :n] = -minv[..., :, None] * K
    A[..., n:, n:] = -minv[..., :, None] * B
    F = np.zeros(shape + (n, 4))
    F[..., -1, 0] = -1.0
    F[..., -1, 1] = 1.0
    F[..., 0, 2] = kH
    F[..., 0, 3] = bH
    Bu = np.zeros(shape + (2 * n, 4))
    Bu[..., n:, :] = minv[..., :, None] * F
    return A, Bu


def lagged_plant(A, Bu, lag: float):
    """The chain ``(A, Bu)`` of :func:`continuous_plant` with a first-order electrical lag
    ``lag`` (s) between the command and the actuator's force, as one continuous system: the
    force ``f`` joins the state, ``zeta = (z, f)``, with ``f' = (u - f)/lag`` and ``f`` acting
    where ``F_d`` did; the first input is now the command ``u`` (the others unchanged).

    Returns ``(A_lag, B_lag)``, ``S + (2n + 1, 2n + 1)`` and ``S + (2n + 1, 4)``. Its exact
    hold is the exact discretization of the lag and the chain together (the simulator's
    :func:`lag_step` splits the same exponential into the chain's step and the excess's)."""
    lag = _checks.number("lag", lag, "s", positive=True)
    A, Bu = np.asarray(A, dtype=float), np.asarray(Bu, dtype=float)
    n2 = A.shape[-1]
    shape = A.shape[:-2]
    A_lag = np.zeros(shape + (n2 + 1, n2 + 1))
    A_lag[..., :n2, :n2] = A
    A_lag[..., :n2, n2] = Bu[..., :, 0]  # the force acts as F_d did
    A_lag[..., n2, n2] = -1.0 / lag
    B_lag = np.zeros(shape + (n2 + 1, Bu.shape[-1]))
    B_lag[..., :n2, 1:] = Bu[..., :, 1:]
    B_lag[..., n2, 0] = 1.0 / lag  # the command drives the force
    return A_lag, B_lag


def discrete_plants(device: Device, mass, damping, stiffness, h: float, lag: float = 0.0):
    """Exact zero-order-hold discretization over ``h`` of the chain with a batch of grasps.

    Returns ``(Ad, Bd)`` with ``z_{k+1} = Ad z_k + Bd u_k`` for ``u`` held over ``h``;
    shapes ``S + (2n, 2n)`` and ``S + (2n, 4)`` for grasp arrays of shape ``S``. With an
    actuator ``lag`` (s, > 0) the state is ``(z, f)``, ``f`` the actuator's force, and the first
    input the held command (:func:`lagged_plant`): ``S + (2n + 1, 2n + 1)`` and
    ``S + (2n + 1, 4)``.
    """
    h = _checks.number("h", h, "s", positive=True)
    lag = _checks.number("lag", lag, "s", nonnegative=True)
    A, Bu = continuous_plant(device, mass, damping, stiffness)
    if lag > 0:
        A, Bu = lagged_plant(A, Bu, lag)
    return zoh(A, Bu, h)


def discrete_plant(device: Device, grasp: Grasp, h: float):
    """Exact discretization over ``h`` of the chain with the hand ``grasp`` attached.

    Returns ``(Ad, Bd)``, ``(2n, 2n)`` and ``(2n, 4)``; see :func:`discrete_plants`.
    """
    _checks.instance("grasp", grasp, Grasp)
    return discrete_plants(device, grasp.mass, grasp.damping, grasp.stiffness, h)


def mechanical_energy(device: Device, z) -> np.ndarray:
    """Kinetic plus spring energy of the device chain for states ``z (..., 2n)``, J."""
    n = device.n
    z = _checks.array("z", z, shape=(2 * n,), dtype=float)
    x, v = z[..., :n], z[..., n:]
    M, K = mass_matrix(device), stiffness_matrix(device)
    return 0.5 * np.einsum("...i,ij,...j->...", v, M, v) + 0.5 * np.einsum(
        "...i,ij,...j->...", x, K, x
    )


def _augmented(device: Device, grasp: Grasp, lag: float):
    """``Abar`` of ``zeta = (z, F_d, F_f, x_sp, v_sp, w)``, ``(2n + 5, 2n + 5)``: the inputs held,
    ``w`` the lagging actuator's force less the command (``w' = -w / lag``; constant without a
    lag, and then 0 in every use)."""
    A, Bu = continuous_plant(device, grasp.mass, grasp.damping, grasp.stiffness)
    n2 = 2 * device.n
    m = n2 + 5
    Abar = np.zeros((m, m))
    Abar[:n2, :n2] = A
    Abar[:n2, n2 : n2 + 4] = Bu
    Abar[:n2, n2 + 4] = Bu[:, 0]  # the actuator applies the command plus w
    if lag > 0:
        Abar[n2 + 4, n2 + 4] = -1.0 / lag
    return Abar


def lag_step(device: Device, grasp: Grasp, h: float, lag: float):
    """A first-order electrical lag ``lag`` (s) between the held command ``u`` and the actuator's
    force ``f``: over a step of ``h`` the force is ``u + w e^{-t/lag}`` (``w`` its excess at the
    step's start). Returns ``(G, decay, mean)``: the state's response to ``w`` (``(2n,)``, the
    column added to :func:`discrete_plant`'s inputs), ``e^{-h/lag}`` and ``lag (1 - e^{-h/lag})``
    (the excess's integral over the step, per unit ``w``)."""
    lag = _checks.number("lag", lag, "s", positive=True)
    h = _checks.number("h", h, "s", positive=True)
    Abar = _augmented(device, grasp, lag)
    n2 = 2 * device.n
    idx = list(range(n2)) + [n2 + 4]
    E = expm(Abar[np.ix_(idx, idx)] * h)
    decay = float(np.exp(-h / lag))
    return E[:n2, n2].copy(), decay, float(lag * -np.expm1(-h / lag))


def energy_forms(device: Device, grasp: Grasp, h: float, lag: float = 0.0):
    """The hand's work, the dampers' dissipation and the actuator lag's part of the actuator's
    work over a step of ``h`` with the inputs held, as quadratic forms of
    ``zeta = (z, F_d, F_f, x_sp, v_sp, w)`` at the step's start (module doc; ``w`` and ``lag``:
    :func:`lag_step`).

    Returns ``(W_h, W_d, W_a)``, each ``(2n + 5, 2n + 5)`` and symmetric: over the step the hand
    does the work ``zeta^T W_h zeta`` on the handle, the device's dampers dissipate
    ``zeta^T W_d zeta`` and the lagging force's excess ``w`` does ``zeta^T W_a zeta`` through the
    actuator port (into the virtual side; the held command's part is the command times the
    displacement) (J), where ``W = int_0^h e^{Abar^T s} M e^{Abar s} ds`` for the power's form
    ``M`` (Van Loan 1978: the blocks of ``exp([[-Abar^T, M], [0, Abar]] h)``).
    """
    _checks.instance("grasp", grasp, Grasp)
    h = _checks.number("h", h, "s", positive=True)
    lag = _checks.number("lag", lag, "s", nonnegative=True)
    Abar = _augmented(device, grasp, lag)
    n = device.n
    m = 2 * n + 5
    x1, v1, vn, xsp, vsp, w = 0, n, 2 * n - 1, 2 * n + 2, 2 * n + 3, 2 * n + 4
    c = -grasp.mass * Abar[n]  # the hand's force on the handle: -m_H a_1 ...
    c[xsp] += grasp.stiffness  # ... + k_H (x_sp - x_1) + b_H (v_sp - v_1)
    c[x1] -= grasp.stiffness
    c[vsp] += grasp.damping
    c[v1] -= grasp.damping

    def sym(a, b):
        return 0.5 * (np.outer(a, b) + np.outer(b, a))

    e1, en, ew = np.eye(m)[v1], np.eye(m)[vn], np.eye(m)[w]
    Md = np.zeros((m, m))
    Md[n : 2 * n, n : 2 * n] = damping_matrix(device)  # v^T B v
    out = []
    for M in (sym(c, e1), Md, sym(ew, en)):  # F_h v_1, v^T B v, w v_n
        big = np.zeros((2 * m, 2 * m))
        big[:m, :m] = -Abar.T * h
        big[:m, m:] = M * h
        big[m:, m:] = Abar * h
        C = expm(big)
        W = C[m:, m:].T @ C[:m, m:]
        out.append(0.5 * (W + W.T))
    return tuple(out)
