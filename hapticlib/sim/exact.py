"""Exact linear sampled loops: the simulator's worst cases without friction or quantization.

Each builds the one-sample state transition of a linear configuration of the sampled haptic
loop (the device and hand discretized exactly with the zero-order hold, the encoder's
first-difference velocity, the load cell, the coupling as implemented) and returns its
spectral radius: the loop is stable iff it is below 1.
"""

from __future__ import annotations

import numpy as np

from ..design.couplings import PDController
from ..model.device import Device
from .human import GRASPS, Grasp
from .plant import discrete_plant

__all__ = ["pinned_loop_radius", "free_motion_loop_radius"]


def pinned_loop_radius(device: Device, k_c: float, b_c: float, delay: bool = False) -> float:
    """Spectral radius of the sampled impedance-display loop against a pinned object.

    An exact, linear counterpart of the simulator's worst case (hands-off, ``O_e`` held by a
    rigid constraint, no friction, no quantization): the chain is discretized with the exact
    zero-order hold (:func:`discrete_plant`), the coupling force is
    ``F_k = b_c (x_k - x_{k-1}) / T + k_c x_k`` from the actuator position ``x`` (eq. 6 with
    ``v_e = 0`` and first-difference velocity), applied during the next sample, or one sample
    later with ``delay``. The loop is stable iff the radius is below 1.
    """
    n = device.n
    T = device.sample_time
    Ad, Bd = discrete_plant(device, GRASPS["hands_off"], T)
    bF = Bd[:, 0]
    m = 2 * n + 2  # state: z, x_{k-1}, F_{k-1}
    A = np.zeros((m, m))
    gain = np.zeros(m)  # F_k as a row over the state
    gain[n - 1] = b_c / T + k_c
    gain[2 * n] = -b_c / T
    if delay:
        A[: 2 * n, : 2 * n] = Ad
        A[: 2 * n, 2 * n + 1] = bF
    else:
        A[: 2 * n, :] = np.hstack([Ad, np.zeros((2 * n, 2))]) + np.outer(bF, gain)
    A[2 * n, n - 1] = 1.0
    A[2 * n + 1, :] = gain
    return float(np.max(np.abs(np.linalg.eigvals(A))))


def free_motion_loop_radius(device: Device, grasp: Grasp, controller: PDController, m_c: float, b_c: float,
                            delay: bool = False) -> float:
    """Spectral radius of the sampled admittance-display loop in free motion.

    The exact, linear counterpart of the admittance display's worst case: the chain with the
    hand attached (its set-point still), the exact zero-order hold (:func:`discrete_plant`), the
    load cell ``F_meas = k_1(x_1 - x_2) + b_1(v_1 - v_2)``, the admittance-form coupling (17)
    with no environment force (``p_k = p_{k-1} + T F_meas``, ``v_com = F_meas/b_c + p_k/m_c``),
    the PD loop of eq. (30) on the first-difference velocity, and optionally the one-sample
    output delay of ``v_com``. No friction, no quantization. Stable iff the radius is below 1.

    The matrix is assembled column by column from one sample of the (linear) update, so it
    uses the same step rule as the simulator but none of its code.
    """
    n = device.n
    T = device.sample_time
    Ad, Bd = discrete_plant(device, grasp, T)
    bF = Bd[:, 0]
    k1, b1 = device.stiffness[0], device.damping[0]
    kp, kd = controller.k_p, controller.k_d
    m = 2 * n + 4  # state: z, x_{k-1}, p, e_x, v_com,{k-1}

    def step(s):
        z, x_prev, p, e, vprev = s[: 2 * n], s[2 * n], s[2 * n + 1], s[2 * n + 2], s[2 * n + 3]
        x = z[n - 1]
        vd = (x - x_prev) / T
        fm = k1 * (z[0] - z[1]) + b1 * (z[n] - z[n + 1])
        p = p + T * fm
        v = fm / b_c + p / m_c
        vc = vprev if delay else v
        e = e + T * (vd - vc)
        F = kp * e + kd * (vd - vc)
        return np.concatenate([Ad @ z + bF * F, [x, p, e, v]])

    A = np.column_stack([step(col) for col in np.eye(m)])
    return float(np.max(np.abs(np.linalg.eigvals(A))))
