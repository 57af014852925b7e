"""The coupling networks' step rules: one sample of each, as plain functions of floats (or
arrays, elementwise), and the contact solves of a coupling with its environment.

Written once and called by everything that steps a coupling: the step-by-step classes and the
loop blocks of :mod:`hapticlib.design.couplings` (which re-exports them), the compiled
simulator (:mod:`hapticlib.sim.kernel` compiles these very functions) and the exact sampled
loop (:mod:`hapticlib.verify.loop`). Each takes the one state variable of its network and
returns the new one (module docstring of :mod:`hapticlib.design.couplings`).
"""

from __future__ import annotations

__all__ = [
    "impedance_form_step",
    "hybrid_form_step",
    "admittance_form_step",
    "alternate_hybrid_form_step",
    "pd_step",
    "hybrid_wall_affine",
    "admittance_wall_affine",
    "god_object_velocity_impedance",
    "god_object_velocity_admittance",
    "object_velocity",
]


# ----------------------------------------------------------------------------------------------
# Step rules: one sample of each network (floats, or arrays elementwise)
# ----------------------------------------------------------------------------------------------


def impedance_form_step(dx, dv, k_c, b_c, T, fb=0.0):
    """Eq. (6), one sample: deflection ``dx`` (m) and relative velocity ``dv = v_d - v_e``
    (m/s) to ``(dx_new, F)``, with ``F = F_d = F_e = b_c dv + k_c dx_new + fb`` (N).

    ``fb = b_c (v_f - v_d)``: where the damper sees a filtered velocity ``v_f``
    (:mod:`hapticlib.design.velocity`) and the spring the encoder's position; 0 for the first
    difference (then every step rule here is the paper's, to the bit)."""
    dx_new = dx + T * dv
    return dx_new, b_c * dv + k_c * dx_new + fb


def hybrid_form_step(dx, F_e, k_c, b_c, T, fb=0.0):
    """Eq. (5), one sample: deflection ``dx`` (m) and environment force ``F_e`` (N) to
    ``(dx_new, dv)``; the coupling passes the force (``F_d = F_e``) and the environment moves
    at ``v_e = v_d - dv``. Eq. (4) inverted for the sample:
    ``F_e = (b_c + k_c T) dv + k_c dx + fb`` (``fb``: :func:`impedance_form_step`)."""
    dv = (F_e - fb - k_c * dx) / (b_c + k_c * T)
    return dx + T * dv, dv


def admittance_form_step(p, dF, m_c, b_c, T):
    """Eq. (17), one sample: momentum ``p`` (N·s) and ``dF = F_meas - F_e`` (N) to
    ``(p_new, v)`` with ``v = v_com = v_e = dF / b_c + p_new / m_c`` (m/s)."""
    p_new = p + T * dF
    return p_new, dF / b_c + p_new / m_c


def alternate_hybrid_form_step(p, v_e, m_c, b_c, T):
    """Eq. (18), one sample: momentum ``p`` (N·s) and environment velocity ``v_e`` (m/s) to
    ``(p_new, dF)``: ``v_com = v_e`` and ``F_e = F_meas - dF``. Eq. (16) inverted for the sample:
    ``v_e = dF (1/b_c + T/m_c) + p / m_c``."""
    dF = (v_e - p / m_c) / (1.0 / b_c + T / m_c)
    return p + T * dF, dF


def pd_step(e, err, k_p, k_d, T, fb=0.0):
    """Eq. (30), one sample: position error ``e`` (m) and velocity error ``err = v_d - v_com``
    (m/s) to ``(e_new, F_d)`` with ``F_d = k_p e_new + k_d err + fb`` (N); ``fb = k_d (v_f -
    v_d)`` where the loop's damper sees a filtered velocity (:func:`impedance_form_step`)."""
    e_new = e + T * err
    return e_new, k_p * e_new + k_d * err + fb


# ----------------------------------------------------------------------------------------------
# Contact solves: the coupling and the environment in one sample (the simulator's kernel and the
# exact sampled loop both use these)
# ----------------------------------------------------------------------------------------------


def hybrid_wall_affine(x_e, v_d, dx, k_c, b_c, T, fb=0.0):
    """Eq. (5) against penalty walls, solved with them: ``O_e``'s new position is affine in the
    walls' force ``f_w`` on it, ``x = a + c f_w``; returns ``(a, c)`` (m, m/N).

    From ``x = x_e + T v_e``, ``v_e = v_d - dv`` and ``dv = (F_e - fb - k_c dx)/(b_c + k_c T)``
    with ``F_e = -f_w``: ``c = T/(b_c + k_c T)``, ``a = x_e + T v_d + c (k_c dx + fb)``."""
    c = T / (b_c + k_c * T)
    return x_e + T * v_d + c * k_c * dx + c * fb, c


def admittance_wall_affine(x_e, F_meas, p, m_c, b_c, T):
    """Eq. (17) against penalty walls, solved with them: ``x = a + c f_w`` with
    ``v_e = (F_meas + f_w)(1/b_c + T/m_c) + p/m_c``; returns ``(a, c)``."""
    cY = 1.0 / b_c + T / m_c
    return x_e + T * (F_meas * cY + p / m_c), T * cY


def god_object_velocity_impedance(v_e, v_d, dx, k_c, b_c, m_o, T, k_o=0.0, x_e=0.0, fb=0.0):
    """Eq. (6) with the god-object of mass ``m_o`` (on a spring ``k_o`` to ground, 0 for the
    free god-object), backward Euler, solved with the coupling: ``O_e``'s new velocity.

    ``m_o (v - v_e)/T = F - k_o (x_e + T v)`` with
    ``F = b_c (v_d - v) + k_c (dx + T (v_d - v)) + fb``."""
    return (m_o * v_e / T + (b_c + k_c * T) * v_d + k_c * dx + fb - k_o * x_e) / (
        m_o / T + b_c + k_c * T + k_o * T
    )


def god_object_velocity_admittance(v_e, F_meas, p, m_c, b_c, m_o, T, k_o=0.0, x_e=0.0):
    """Eq. (18) with the god-object of mass ``m_o`` (on a spring ``k_o``), backward Euler, solved
    with the coupling: ``m_o (v - v_e)/T = F_meas - dF - k_o (x_e + T v)`` with
    ``dF = (v - p/m_c)/(1/b_c + T/m_c)``."""
    cY = 1.0 / b_c + T / m_c
    return (m_o * v_e / T + F_meas + p / (m_c * cY) - k_o * x_e) / (m_o / T + 1.0 / cY + k_o * T)


def object_velocity(v_e, F, m_o, T, k_o=0.0, x_e=0.0):
    """The god-object (mass ``m_o``, spring ``k_o``) pushed by a known force ``F`` for one sample,
    backward Euler in its own spring: the environment's step of a sequential (explicit)
    implementation, which reads the coupling's force instead of solving with it."""
    return (m_o * v_e / T + F - k_o * x_e) / (m_o / T + k_o * T)
