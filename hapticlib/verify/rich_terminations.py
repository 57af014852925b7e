"""Richer passive terminations than a grasp: mechanical networks at the handle, in the exact loop.

The verification (:mod:`hapticlib.verify.search`) searches a grasp of mass, damper and spring at
the handle. Llewellyn's guarantee (:mod:`hapticlib.verify.guarantee`) covers every passive
termination. Between the two on the HBFD (50.0 and 92.7 kN/m at ``b_c`` = 100 N·s/m) lies the
question this module asks: is there a passive human, any continuous passive mechanical network,
that makes the exact sampled loop unstable where the grasps do not?

A :class:`Network` is such a termination: the grasp's mass at the handle, internal masses,
springs and dampers in parallel (a *link*) between any two nodes or a node and ground, and
Maxwell elements (a spring in series with a damper, with the spring's deflection as its state).
Every element is passive, so the network is; its impedance at the handle
(:func:`network_impedance`) is positive real. Networks include the grasp itself (a link from
the handle to ground), tuned masses (a mass linked to the handle), ladders (masses linked in a
chain from the handle, the last one to ground: a Cauer form) and resonators in parallel (a
Foster form).

**The loop.** The chain and the network form one continuous linear system (:func:`plant`),
discretized exactly over the sample (or over the two parts of a fractional latency's sample),
and closed by the coupling's step rule and the environment exactly as the exact loop does: the
loop maps come from :func:`hapticlib.verify.loop.loop_matrices` itself, given this plant and a
"carrier" chain of the right size whose last position is the actuator's (its own masses are
never used). So the controller side is the verification's, state for state; the tests check
that a one-element network (a grasp) gives the grasp's radius and that a ladder gives the radius
of the chain extended by its masses. The impedance display only (the admittance display's load
cell reads the chain's first element, which a network at the handle would change).

:func:`radii` evaluates a batch of networks of one structure; :func:`critical_stiffness`
gives the coupling stiffness at which each goes unstable; :func:`search` minimizes it over a
family of networks (:data:`FAMILIES`) and an environment by random starts and a pattern search
in log space, as the verification's refinement does. The objective is the stiffness, not the
radius at one stiffness: a termination's own lightly damped modes (a heavy mass on a soft
spring) hold the radius at ``1 - 1e-7`` whatever the coupling, which would hide how near an
oscillation of the loop is to growing.

**The modules.** This module keeps the names together and holds the checks against the
two-port: :func:`phase_matched` (the termination Llewellyn's failure points to) and
:func:`step_simulation` (the loop stepped sample by sample, independently of the loop's maps).
The rest is in three parts, by idea: the networks and their plant
(:mod:`hapticlib.verify.rich_networks`), the loop closed on them, its radii and critical
stiffnesses (:mod:`hapticlib.verify.rich_loop`), and the families and the search over them
(:mod:`hapticlib.verify.rich_search`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..design.couplings import SpringDamperCoupling
from ..model.chain import damping_matrix, mass_matrix, stiffness_matrix
from ..model.device import Device
from .rich_loop import (
    DISCRETE_ENVIRONMENTS,
    UNSTABLE_TOL,
    DiscreteEnvironment,
    critical_stiffness,
    radii,
)
from .rich_networks import Network, network_impedance, plant
from .rich_search import ENVIRONMENTS, FAMILIES, SearchResult, Structure, search

__all__ = [
    "ENVIRONMENTS",
    "DISCRETE_ENVIRONMENTS",
    "DiscreteEnvironment",
    "Network",
    "network_impedance",
    "plant",
    "radii",
    "critical_stiffness",
    "UNSTABLE_TOL",
    "Structure",
    "FAMILIES",
    "search",
    "SearchResult",
]


# --- terminations from the two-port's worst phase ---------------------------------------------


@dataclass(frozen=True)
class Matched:
    """A termination built from where Llewellyn's condition fails (:func:`phase_matched`).

    Attributes
    ----------
    w0 : float
        The frequency (rad/s) where the input admittance's real part is most negative.
    Z_e, Z_h : complex
        The lossless environment impedance that makes it so and the human impedance that closes
        the loop on the unit circle there (``Z_h = -1/Y_in``), N·s/m.
    network : Network
        ``Z_h`` at ``w0`` realized as a damper and a mass or a spring at the handle, its damper
        scaled by ``loss`` (below 1: past the margin, inside the disk of passive impedances).
    env_params : dict
        ``Z_e`` realized as a lossless trapezoidal object (``"tustin_object"``): a mass for a
        positive reactance, a spring (on a 0.1 g mass) for a negative one.
    """

    w0: float
    Z_e: complex
    Z_h: complex
    network: Network
    env_params: dict


def phase_matched(
    device: Device,
    coupling: SpringDamperCoupling,
    *,
    loss: float = 0.5,
    wmin: float = 1.0,
    n: int = 20_000,
) -> Matched:
    """The termination Llewellyn's failure points to, realized (class :class:`Matched`).

    On the sampled two-port of the interface (eq. 7: ``P22 = Y22 + 1/Z_c``) the input
    admittance at the handle with an environment ``Z_e`` is eq. (10)'s
    ``Y_in = P11 - P12 P21 Z_e/(1 + P22 Z_e)``; where eq. (9) fails, some passive ``Z_e`` makes
    ``Re Y_in < 0``, most negatively on the lossless boundary ``Z_e = jX``. A human with
    ``Z_h = -1/Y_in`` (positive real part: passive) then puts a pole of the loop on the unit
    circle at that frequency. Both are realized at that one frequency: the environment as a
    lossless discrete object (the trapezoidal rule maps ``jw`` to ``j (2/T) tan(wT/2)``), the
    human as a damper and a reactive element.
    """
    from ..model.zdomain import half_cot  # noqa: F401 (the coupling's impedance uses it)

    T = device.sample_time
    w = device.grid(wmin, n)
    Y = device.twoport(w, measured_force=False, model="sampled")[0]
    P22 = Y[:, 1, 1] + 1.0 / coupling.impedance(w, T)
    X = np.concatenate([-np.geomspace(1e-2, 1e7, 800), np.geomspace(1e-2, 1e7, 800)])
    Ze = 1j * X
    with np.errstate(all="ignore"):
        Yin = Y[:, 0, 0, None] - (Y[:, 0, 1] * Y[:, 1, 0])[:, None] * Ze[None, :] / (
            1.0 + P22[:, None] * Ze[None, :]
        )
    i, j = np.unravel_index(int(np.nanargmin(Yin.real)), Yin.shape)
    w0, Z_e, Z_h = float(w[i]), complex(Ze[j]), complex(-1.0 / Yin[i, j])
    R, Xh = Z_h.real, Z_h.imag
    mH = Xh / w0 if Xh > 0 else 0.0
    kH = -Xh * w0 if Xh < 0 else 0.0
    Om = (2.0 / T) * math.tan(w0 * T / 2.0)
    Xe = Z_e.imag
    env = (
        {"m_o": Xe / Om, "b_o": 0.0, "k_o": 0.0}
        if Xe > 0
        else {"m_o": 1e-4, "b_o": 0.0, "k_o": -Xe * Om + 1e-4 * Om * Om}
    )
    return Matched(w0, Z_e, Z_h, Network.grasp(mH, max(R, 0.0) * loss, kH), env)


# --- an independent check: the loop stepped sample by sample ----------------------------------


def step_simulation(
    device: Device,
    coupling: SpringDamperCoupling,
    grasp: tuple,
    tustin: tuple,
    *,
    duration: float = 60.0,
    x0: float = 1e-4,
):
    """The impedance display's loop stepped sample by sample, with nothing shared with
    :func:`radii` but the chain's matrices (:mod:`hapticlib.model.chain`, eq. 25): the chain with
    a grasp ``(m_H, b_H, k_H)`` at the handle, discretized by SciPy's matrix exponential; the
    encoder's first difference; the coupling of eq. (6) and an object ``(m_o, b_o, k_o)``
    integrated by the trapezoidal rule, solved together each sample (a 3 x 3 linear system); the
    actuator's force held. Starts with the object displaced by ``x0`` (m). Returns
    ``(t, x_d, growth)``: the time (s), the actuator's position (m) and the growth rate (1/s) of
    its oscillation, the slope of the log of its RMS per 1 s window over the second half of the
    run."""
    from scipy.linalg import expm

    T = device.sample_time
    n = device.n
    mH, bH, kH = grasp
    m_o, b_o, k_o = tustin
    M, B, K = mass_matrix(device), damping_matrix(device), stiffness_matrix(device)
    M[0, 0] += mH
    K[0, 0] += kH
    B[0, 0] += bH
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ K, -Mi @ B]])
    bF = np.zeros(2 * n)
    bF[2 * n - 1] = -1.0 / M[n - 1, n - 1]  # the actuator's force acts as -F_d
    big = np.zeros((2 * n + 1, 2 * n + 1))
    big[: 2 * n, : 2 * n] = A * T
    big[: 2 * n, 2 * n] = bF * T
    E = expm(big)
    Phi, Gam = E[: 2 * n, : 2 * n], E[: 2 * n, 2 * n]
    k_c, b_c = coupling.k_c, coupling.b_c
    steps = int(round(duration / T))
    z = np.zeros(2 * n)
    x_prev, dx = 0.0, 0.0
    xo, vo, Fo = x0, 0.0, 0.0  # the object's state and the force of the last sample
    xd = np.empty(steps)
    for k in range(steps):
        x_d = z[n - 1]
        v_d = (x_d - x_prev) / T
        # unknowns (F, v, x) of this sample:
        #   F = b_c (v_d - v) + k_c (dx + T (v_d - v))               (eq. 6)
        #   m_o (v - vo)/T = (F + Fo)/2 - b_o (v + vo)/2 - k_o (x + xo)/2   (trapezoid)
        #   x = xo + T (v + vo)/2
        Mx = np.array(
            [
                [1.0, b_c + k_c * T, 0.0],
                [-0.5, m_o / T + 0.5 * b_o, 0.5 * k_o],
                [0.0, -0.5 * T, 1.0],
            ]
        )
        rhs = np.array(
            [
                (b_c + k_c * T) * v_d + k_c * dx,
                0.5 * Fo + m_o * vo / T - 0.5 * b_o * vo - 0.5 * k_o * xo,
                xo + 0.5 * T * vo,
            ]
        )
        F, v, x = np.linalg.solve(Mx, rhs)
        dx = dx + T * (v_d - v)
        xo, vo, Fo = x, v, F
        x_prev = x_d
        z = Phi @ z + Gam * F
        xd[k] = x_d
    t = T * np.arange(steps)
    per = int(round(1.0 / T))
    w = steps // per
    rms = np.sqrt(np.mean(xd[: w * per].reshape(w, per) ** 2, axis=1))
    half = w // 2
    tt = np.arange(half, w) + 0.5
    growth = float(np.polyfit(tt, np.log(rms[half:]), 1)[0])
    return t, xd, growth
