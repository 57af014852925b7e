"""Continuous and discrete responses of the device, eq. (2).

Everything here is evaluated on a frequency grid and returned frequency first: a two-port is
a complex array of shape ``(nw, 2, 2)``, a scalar response ``(nw,)``.

The continuous model (eqs. 25–27) is used through its compliance
``H(s) = (M s^2 + B s + K)^{-1}`` (positions per force), so the velocity admittance is
``s H(s)`` and no state-space realization is needed.

Eq. (2) of the paper discretizes the admittance of the impedance display,

.. math::

    \\begin{bmatrix} v_h \\\\ -v_d \\end{bmatrix}(z)
    = \\Big(Y(s) \\,\\mathrm{diag}(1, 1/s)\\Big)\\Big|_{s = \\frac{2}{T}\\frac{z-1}{z+1}}
      \\mathrm{diag}\\Big(1, \\frac{z-1}{Tz}\\Big)
      \\begin{bmatrix} F_h \\\\ F_d \\end{bmatrix}(z):

the human column (``F_h``) is mapped by Tustin's rule; the actuator column (``F_d``, applied
through a zero-order hold) is divided by ``s``, mapped by Tustin, and multiplied by the
backward difference ``(z - 1)/(T z)``. That is an approximation of the zero-order hold (a
half-sample lag ``(z + 1)/(2 z)`` for a pure gain). The same rule is applied to the measured
force ``F_meas`` (eq. 27), which the admittance display needs.
"""

from __future__ import annotations

import numpy as np

from .device import Device, damping_matrix, mass_matrix, measured_force_row, stiffness_matrix

__all__ = [
    "frequency_grid",
    "tustin_s",
    "z_of",
    "compliance",
    "continuous_admittance",
    "continuous_measured_force",
    "discrete_admittance",
    "discrete_measured_force",
    "backward_difference",
]


def frequency_grid(sample_time: float, wmin: float = 1.0, n: int = 2000) -> np.ndarray:
    """A logarithmic grid of angular frequencies from ``wmin`` up to the Nyquist frequency.

    The grid runs from ``wmin`` (rad/s) towards ``pi / T`` and stops one grid step short of
    it: at ``w = pi / T`` Tustin's map sends ``s`` to infinity and the discrete responses of a
    strictly proper plant vanish, so the bounds of eqs. (9) and (21) are 0/0 there.

    Parameters
    ----------
    sample_time : float
        ``T`` in s.
    wmin : float
        Lowest frequency in rad/s, ``0 < wmin < pi / T``.
    n : int
        Number of points, at least 2.
    """
    T = float(sample_time)
    if not np.isfinite(T) or T <= 0:
        raise ValueError(f"sample_time must be positive and finite, got {sample_time!r}")
    wn = np.pi / T
    if not np.isfinite(wmin) or not (0 < wmin < wn):
        raise ValueError(
            f"wmin must be a positive frequency below the Nyquist frequency {wn:.6g} rad/s, got {wmin!r}"
        )
    if int(n) != n or n < 2:
        raise ValueError(f"n must be an integer >= 2, got {n!r}")
    return np.geomspace(wmin, wn, int(n) + 1)[:-1]


def _check_w(w) -> np.ndarray:
    w = np.asarray(w, dtype=float)
    if w.ndim != 1:
        raise ValueError(f"w must be a 1-D array of angular frequencies, got shape {w.shape}")
    if not np.all(np.isfinite(w)) or np.any(w <= 0):
        raise ValueError("w must hold positive finite angular frequencies in rad/s")
    return w


def z_of(w, sample_time: float) -> np.ndarray:
    """``z = exp(j w T)`` on the unit circle, shape ``(nw,)``."""
    return np.exp(1j * _check_w(w) * sample_time)


def tustin_s(w, sample_time: float) -> np.ndarray:
    """Tustin's ``s = (2/T)(z - 1)/(z + 1)`` at ``z = exp(j w T)``: ``j (2/T) tan(w T / 2)``."""
    w = _check_w(w)
    T = float(sample_time)
    if np.any(w >= np.pi / T):
        raise ValueError(f"w must stay below the Nyquist frequency {np.pi / T:.6g} rad/s")
    return 1j * (2.0 / T) * np.tan(w * T / 2.0)


def backward_difference(w, sample_time: float) -> np.ndarray:
    """The backward difference ``(z - 1)/(T z)`` at ``z = exp(j w T)`` (eqs. 2, 16, 30)."""
    z = z_of(w, sample_time)
    return (z - 1.0) / (sample_time * z)


def compliance(device: Device, s) -> np.ndarray:
    """``H(s) = (M s^2 + B s + K)^{-1}`` for each complex ``s``, shape ``(ns, n, n)``."""
    s = np.atleast_1d(np.asarray(s, dtype=complex))
    M, B, K = mass_matrix(device), damping_matrix(device), stiffness_matrix(device)
    dyn = s[:, None, None] ** 2 * M + s[:, None, None] * B + K
    return np.linalg.inv(dyn)


def _ports(device: Device, s) -> np.ndarray:
    """Positions per input at ``s``: ``(ns, n, 2)`` for inputs ``(F_h, F_d)``.

    ``F_h`` acts on the first mass, ``-F_d`` on the last (eq. 25).
    """
    H = compliance(device, s)
    return np.stack([H[:, :, 0], -H[:, :, -1]], axis=-1)


def _port_outputs(device: Device, X: np.ndarray) -> np.ndarray:
    """From positions per input ``(ns, n, 2)`` to ``(x_h, -x_d)`` per input, ``(ns, 2, 2)``."""
    return np.stack([X[:, 0, :], -X[:, -1, :]], axis=1)


def continuous_admittance(device: Device, s) -> np.ndarray:
    """Continuous two-port admittance ``Y(s)`` of the device, shape ``(ns, 2, 2)``.

    ``[v_h, -v_d] = Y(s) [F_h, F_d]`` (eqs. 25, 26).
    """
    s = np.atleast_1d(np.asarray(s, dtype=complex))
    return s[:, None, None] * _port_outputs(device, _ports(device, s))


def _force_of_positions(device: Device, X: np.ndarray, s, element: int, sign: float) -> np.ndarray:
    cx, cv = measured_force_row(device, element, sign)
    return np.einsum("i,kij->kj", cx, X) + s[:, None] * np.einsum("i,kij->kj", cv, X)


def continuous_measured_force(device: Device, s, element: int = 0, sign: float = +1.0) -> np.ndarray:
    """Continuous response of ``F_meas`` to ``(F_h, F_d)``, shape ``(ns, 2)`` (eq. 27)."""
    s = np.atleast_1d(np.asarray(s, dtype=complex))
    return _force_of_positions(device, _ports(device, s), s, element, sign)


def _discrete_columns(w, sample_time):
    s = tustin_s(w, sample_time)
    return s, backward_difference(w, sample_time)


def discrete_admittance(device: Device, w) -> np.ndarray:
    """Discrete two-port admittance ``Y(z)`` of the impedance display, eq. (2).

    Parameters
    ----------
    device : Device
        The device model; its ``sample_time`` is ``T``.
    w : array_like, shape ``(nw,)``
        Angular frequencies in rad/s, ``0 < w < pi / T``.

    Returns
    -------
    ndarray, complex, shape ``(nw, 2, 2)``
        ``Y[:, 0, 0]`` is ``Y11 = v_h / F_h``, ``Y[:, 1, 1]`` is ``Y22 = -v_d / F_d``.
    """
    s, bd = _discrete_columns(w, device.sample_time)
    P = _port_outputs(device, _ports(device, s))  # positions per force = Y(s)/s
    Y = np.empty_like(P)
    Y[:, :, 0] = s[:, None] * P[:, :, 0]  # Tustin of Y(s), human column
    Y[:, :, 1] = P[:, :, 1] * bd[:, None]  # Tustin of Y(s)/s, times (z-1)/(Tz)
    return Y


def discrete_measured_force(device: Device, w, element: int = 0, sign: float = +1.0) -> np.ndarray:
    """Discrete response of ``F_meas`` to ``(F_h, F_d)``, shape ``(nw, 2)``.

    Same rule as eq. (2): the ``F_h`` column by Tustin, the ``F_d`` column divided by ``s``,
    Tustin-mapped and multiplied by ``(z - 1)/(T z)``. ``element`` and ``sign`` choose the
    reading of eq. (27), see :func:`hapticlib.device.measured_force_row`.
    """
    s, bd = _discrete_columns(w, device.sample_time)
    F = _force_of_positions(device, _ports(device, s), s, element, sign)
    out = np.empty_like(F)
    out[:, 0] = F[:, 0]
    out[:, 1] = F[:, 1] / s * bd
    return out
