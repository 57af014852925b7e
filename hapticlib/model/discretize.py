"""Continuous and discrete responses of the device, eq. (2).

Everything here is evaluated on a frequency grid and returned frequency first: a two-port is
a complex array of shape ``(nw, 2, 2)``, a scalar response ``(nw,)``.

The continuous model (eqs. 25–27) is used through its compliance
``H(s) = (M s^2 + B s + K)^{-1}`` (positions per force), so the velocity admittance is
``s H(s)`` and no state-space realization is needed. Only two columns of ``H`` are ever
needed (force on the handle, force on the actuator mass), and ``M s^2 + B s + K`` is
tridiagonal, so they come from one O(n) tridiagonal solve per frequency, vectorized over the
grid (:func:`chain_positions`), shared by the admittance and the measured force.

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

from .. import _checks
from .device import Device, damping_matrix, mass_matrix, measured_force_row, stiffness_matrix

__all__ = [
    "frequency_grid",
    "tustin_s",
    "z_of",
    "compliance",
    "chain_positions",
    "continuous_admittance",
    "continuous_measured_force",
    "discrete_twoport",
    "discrete_admittance",
    "discrete_measured_force",
    "backward_difference",
    "MAX_WORK",
]

#: Largest frequency points x masses a response may take (about 16 bytes a complex number, a
#: few arrays of that size at once): beyond it a call is refused with the knobs to turn.
MAX_WORK = 50_000_000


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
    T = _checks.number("sample_time", sample_time, "s", positive=True)
    wn = np.pi / T
    wmin = _checks.number("wmin", wmin, "rad/s", positive=True)
    if not wmin < wn:
        raise ValueError(f"wmin must be a positive frequency below the Nyquist frequency {wn:.6g} rad/s, got {wmin!r}")
    n = _checks.integer("n", n, "an integer >= 2 (grid points)", low=2)
    if n > MAX_WORK:
        raise ValueError(f"n must be at most {MAX_WORK} grid points, got {n}")
    return np.geomspace(wmin, wn, n + 1)[:-1]


def z_of(w, sample_time: float) -> np.ndarray:
    """``z = exp(j w T)`` on the unit circle, shape ``(nw,)``."""
    return np.exp(1j * _checks.frequencies("w", w) * sample_time)


def tustin_s(w, sample_time: float) -> np.ndarray:
    """Tustin's ``s = (2/T)(z - 1)/(z + 1)`` at ``z = exp(j w T)``: ``j (2/T) tan(w T / 2)``."""
    T = _checks.number("sample_time", sample_time, "s", positive=True)
    w = _checks.frequencies("w", w, T)
    return 1j * (2.0 / T) * np.tan(w * T / 2.0)


def backward_difference(w, sample_time: float) -> np.ndarray:
    """The backward difference ``(z - 1)/(T z)`` at ``z = exp(j w T)`` (eqs. 2, 16, 30)."""
    z = z_of(w, sample_time)
    return (z - 1.0) / (sample_time * z)


def _points(s) -> np.ndarray:
    s = _checks.array("s", np.atleast_1d(s), dtype=complex)
    if s.ndim != 1:
        raise ValueError(f"s must be a 1-D array of complex frequencies, got shape {s.shape}")
    return s


def _check_work(device: Device, ns: int) -> None:
    if ns * device.n > MAX_WORK:
        raise ValueError(f"{ns} frequency points x {device.n} masses = {ns * device.n} exceeds the limit of "
                         f"{MAX_WORK}: use fewer grid points (n) or a shorter chain")


def compliance(device: Device, s) -> np.ndarray:
    """``H(s) = (M s^2 + B s + K)^{-1}`` for each complex ``s``, shape ``(ns, n, n)``.

    The full matrix, by a dense inverse: a reference for the tests. The responses of this
    module use :func:`chain_positions`, which needs two columns only.
    """
    s = _points(s)
    if s.size * device.n * device.n > MAX_WORK:
        raise ValueError(f"{s.size} frequency points x {device.n}^2 matrix entries exceeds the limit of {MAX_WORK}: "
                         "use fewer points")
    M, B, K = mass_matrix(device), damping_matrix(device), stiffness_matrix(device)
    dyn = s[:, None, None] ** 2 * M + s[:, None, None] * B + K
    return np.linalg.inv(dyn)


#: A pivot of the tridiagonal elimination smaller than this fraction of its row is treated as
#: unsafe (the elimination has no pivoting), and that frequency is solved densely instead.
_PIVOT_FLOOR = 1e-8


def chain_positions(device: Device, s) -> np.ndarray:
    """Positions of every mass per input at ``s``: ``(ns, n, 2)`` for inputs ``(F_h, F_d)``.

    ``F_h`` acts on the first mass, ``-F_d`` on the last (eq. 25): the columns are ``H e_1``
    and ``-H e_n`` of the compliance ``H(s) = (M s^2 + B s + K)^{-1}``. ``M s^2 + B s + K`` is
    symmetric tridiagonal, so both columns come from one elimination (Thomas' algorithm),
    O(n) per frequency and vectorized over ``s``. It does not pivot: where a pivot falls below
    ``1e-8`` of its row (near an anti-resonance of a sub-chain) the frequency is solved
    densely instead, so the result is always that of a pivoting solver.
    """
    s = _points(s)
    _check_work(device, s.size)
    n = device.n
    m = np.asarray(device.masses)
    k = np.asarray(device.stiffness)
    b = np.asarray(device.damping)
    bg = np.zeros(n)
    bg[-1] = device.ground_damping
    kk = np.zeros(n)
    bb = np.zeros(n)
    kk[:-1] += k
    kk[1:] += k
    bb[:-1] += b
    bb[1:] += b
    ss = s[:, None]
    diag = ss * ss * m + ss * (bb + bg) + kk  # (ns, n)
    off = -(ss * b + k)  # (ns, n - 1): the sub- and super-diagonal
    rhs = np.zeros((s.size, n, 2), dtype=complex)
    rhs[:, 0, 0] = 1.0
    rhs[:, -1, 1] -= 1.0
    X = np.empty_like(rhs)
    cp = np.empty((s.size, max(n - 1, 0)), dtype=complex)
    rp = np.empty_like(rhs)
    bad = np.zeros(s.size, dtype=bool)
    with np.errstate(all="ignore"):
        piv = diag[:, 0]
        scale = np.abs(diag[:, 0]) + (np.abs(off[:, 0]) if n > 1 else 0.0)
        bad |= ~(np.abs(piv) > _PIVOT_FLOOR * scale)
        if n > 1:
            cp[:, 0] = off[:, 0] / piv
        rp[:, 0] = rhs[:, 0] / piv[:, None]
        for i in range(1, n):
            piv = diag[:, i] - off[:, i - 1] * cp[:, i - 1]
            scale = np.abs(diag[:, i]) + np.abs(off[:, i - 1]) + (np.abs(off[:, i]) if i < n - 1 else 0.0)
            bad |= ~(np.abs(piv) > _PIVOT_FLOOR * scale)
            if i < n - 1:
                cp[:, i] = off[:, i] / piv
            rp[:, i] = (rhs[:, i] - off[:, i - 1, None] * rp[:, i - 1]) / piv[:, None]
        X[:, -1] = rp[:, -1]
        for i in range(n - 2, -1, -1):
            X[:, i] = rp[:, i] - cp[:, i, None] * X[:, i + 1]
    bad |= ~np.all(np.isfinite(X), axis=(1, 2))
    if np.any(bad):
        H = compliance(device, s[bad])
        X[bad] = np.stack([H[:, :, 0], -H[:, :, -1]], axis=-1)
    return X


def _port_outputs(X: np.ndarray) -> np.ndarray:
    """From positions per input ``(ns, n, 2)`` to ``(x_h, -x_d)`` per input, ``(ns, 2, 2)``."""
    return np.stack([X[:, 0, :], -X[:, -1, :]], axis=1)


def continuous_admittance(device: Device, s) -> np.ndarray:
    """Continuous two-port admittance ``Y(s)`` of the device, shape ``(ns, 2, 2)``.

    ``[v_h, -v_d] = Y(s) [F_h, F_d]`` (eqs. 25, 26).
    """
    s = _points(s)
    return s[:, None, None] * _port_outputs(chain_positions(device, s))


def _force_of_positions(device: Device, X: np.ndarray, s, element: int, sign: float) -> np.ndarray:
    cx, cv = measured_force_row(device, element, sign)
    return np.einsum("i,kij->kj", cx, X) + s[:, None] * np.einsum("i,kij->kj", cv, X)


def continuous_measured_force(device: Device, s, element: int = 0, sign: float = +1.0) -> np.ndarray:
    """Continuous response of ``F_meas`` to ``(F_h, F_d)``, shape ``(ns, 2)`` (eq. 27)."""
    s = _points(s)
    return _force_of_positions(device, chain_positions(device, s), s, element, sign)


def discrete_twoport(device: Device, w, *, measured_force: bool = True, element: int = 0, sign: float = +1.0):
    """The discrete admittance of eq. (2) and the measured force, from one chain solve.

    Parameters
    ----------
    device : Device
        The device model; its ``sample_time`` is ``T``.
    w : array_like, shape ``(nw,)``
        Angular frequencies in rad/s, ``0 < w < pi / T``.
    measured_force : bool
        Also return the response of ``F_meas`` (needs at least two masses).
    element, sign : int, float
        The reading of eq. (27), see :func:`hapticlib.model.device.measured_force_row`.

    Returns
    -------
    Y : ndarray, complex, shape ``(nw, 2, 2)``
        ``Y[:, 0, 0]`` is ``Y11 = v_h / F_h``, ``Y[:, 1, 1]`` is ``Y22 = -v_d / F_d``.
    Fm : ndarray, complex, shape ``(nw, 2)``, or None
        ``F_meas`` per ``F_h`` and per ``F_d``, by the same rule as eq. (2): the ``F_h``
        column by Tustin, the ``F_d`` column divided by ``s``, Tustin-mapped and multiplied
        by ``(z - 1)/(T z)``.
    """
    T = device.sample_time
    s = tustin_s(w, T)
    bd = backward_difference(w, T)
    X = chain_positions(device, s)
    P = _port_outputs(X)  # positions per force = Y(s)/s
    Y = np.empty_like(P)
    Y[:, :, 0] = s[:, None] * P[:, :, 0]  # Tustin of Y(s), human column
    Y[:, :, 1] = P[:, :, 1] * bd[:, None]  # Tustin of Y(s)/s, times (z-1)/(Tz)
    if not measured_force:
        return Y, None
    F = _force_of_positions(device, X, s, element, sign)
    Fm = np.empty_like(F)
    Fm[:, 0] = F[:, 0]
    Fm[:, 1] = F[:, 1] / s * bd
    return Y, Fm


def discrete_admittance(device: Device, w) -> np.ndarray:
    """Discrete two-port admittance ``Y(z)`` of the impedance display, eq. (2), ``(nw, 2, 2)``.

    See :func:`discrete_twoport`.
    """
    return discrete_twoport(device, w, measured_force=False)[0]


def discrete_measured_force(device: Device, w, element: int = 0, sign: float = +1.0) -> np.ndarray:
    """Discrete response of ``F_meas`` to ``(F_h, F_d)``, shape ``(nw, 2)``; see :func:`discrete_twoport`.

    ``element`` and ``sign`` choose the reading of eq. (27), see
    :func:`hapticlib.model.device.measured_force_row`.
    """
    return discrete_twoport(device, w, element=element, sign=sign)[1]
