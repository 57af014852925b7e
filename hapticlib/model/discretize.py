"""The chain's responses, continuous and discrete: eq. (2) and the sampled model.

The :class:`~hapticlib.model.device.Device` kind of :mod:`hapticlib.model.kinds`: what
``Device.twoport``, ``Device.poles`` and ``Device.actuator_realization`` compute, from the
chain's matrices (:mod:`hapticlib.model.chain`). Everything is evaluated on a frequency grid
and returned frequency first: a two-port is a complex array of shape ``(nw, 2, 2)``, a scalar
response ``(nw,)``.

The continuous model (eqs. 25–27) is used through its compliance
``H(s) = (M s^2 + B s + K)^{-1}`` (positions per force), so the velocity admittance is
``s H(s)`` and no state-space realization is needed. Only two columns of ``H`` are ever
needed (force on the handle, force on the actuator mass), and ``M s^2 + B s + K`` is
tridiagonal, so they come from one O(n) recursion per frequency (:func:`_columns`), vectorized
over the grid, which keeps of the chain only what the outputs need: the handle, the actuator
and the masses above the load cell.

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

**Two discrete models** (``model=`` wherever a discrete response is computed):

* ``"eq2"`` -- the paper's eq. (2), as above (the default of the reproduction chapters);
* ``"sampled"`` -- the sampled-data loop as a controller sees it:

  - the actuator column (``F_d``, held by the zero-order hold) is the **exact** step-invariant
    (ZOH) equivalent of the continuous chain, ``C (zI - e^{AT})^{-1} \\int_0^T e^{At} dt\\, B``,
    for the sampled handle velocity ``v_h``, the sampled actuator position ``x_d`` and the
    load cell;
  - the human column (``F_h``, a continuous force) is mapped by Tustin's rule, as in eq. (2);
  - the device velocity is the one the controller computes, **in both columns**: the first
    difference of the sampled actuator position, ``v_d = (1 - z^{-1})/T \\, x_d(z)``;
  - ``F_meas`` is the load-cell force, sampled: exact ZOH in the actuator column, Tustin in
    the human column.

  So ``Y11`` is eq. (2)'s, ``Y21 = -(1 - z^{-1})/T\\, x_d/F_h`` (Tustin), ``Y12 = v_h/F_d`` and
  ``Y22 = -(1 - z^{-1})/T\\, x_d/F_d`` (exact ZOH). The two models differ in the phase of
  ``Y21`` and ``Y22`` by about ``ωT/2``: the half-sample lag of a first difference against a
  velocity, and the exact hold against the approximate one.

  The exact hold is a sum over the chain's modes. A chain of fewer than 16 masses
  (:data:`~hapticlib.model.chain_modes.MODES_MIN_MASSES`; the book's have 1 to 8) takes them
  from a dense eigendecomposition of its state matrix (:func:`~hapticlib.model.zdomain.
  zoh_columns`); a longer one from its tridiagonal structure (:mod:`hapticlib.model.
  chain_modes`), in O(n²) once, then O(n) a frequency over blocks of frequencies, as eq. (2)'s
  recursion.

References
----------
N. J. Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed., SIAM 2002, sec. 9.5
(elimination without pivoting on a complex symmetric matrix with a positive definite
imaginary part).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .. import _checks
from ..errors import InputError
from .chain import (
    check_chain,
    damping_matrix,
    input_matrix,
    mass_matrix,
    measured_force_row,
    state_matrix,
    stiffness_matrix,
)
from .chain_modes import MODES_MIN_MASSES, chain_zoh_columns
from .zdomain import MODELS, actuator_realization, backward_difference, mapped_poles, zoh_columns

if TYPE_CHECKING:
    from .device import Device

__all__ = [
    "compliance",
    "chain_positions",
    "continuous_admittance",
    "continuous_measured_force",
    "chain_twoport",
    "discrete_admittance",
    "discrete_measured_force",
    "chain_poles",
    "chain_actuator_realization",
    "MAX_RESPONSE_WORK",
]

#: Largest frequency points x masses a response may take (about 16 bytes a complex number, a
#: few arrays of that size at once): beyond it a call is refused with the knobs to turn.
MAX_RESPONSE_WORK = 50_000_000


def _points(s) -> np.ndarray:
    s = _checks.array("s", np.atleast_1d(s), dtype=complex)
    if s.ndim != 1:
        raise InputError(f"s must be a 1-D array of complex frequencies, got shape {s.shape}")
    return s


def _check_work(device: Device, ns: int) -> None:
    if ns * device.n > MAX_RESPONSE_WORK:
        raise InputError(
            f"{ns} frequency points x {device.n} masses = {ns * device.n} exceeds the limit of "
            f"{MAX_RESPONSE_WORK}: use fewer grid points (n) or a shorter chain"
        )


def compliance(device: Device, s) -> np.ndarray:
    """``H(s) = (M s^2 + B s + K)^{-1}`` for each complex ``s``, shape ``(ns, n, n)``.

    The full matrix, by a dense inverse: a reference for the tests, and the fallback of the
    recursion where a pivot is unsafe.
    """
    s = _points(s)
    if s.size * device.n * device.n > MAX_RESPONSE_WORK:
        raise InputError(
            f"{s.size} frequency points x {device.n}^2 matrix entries exceeds the limit of "
            f"{MAX_RESPONSE_WORK}: use fewer points"
        )
    M, B, K = mass_matrix(device), damping_matrix(device), stiffness_matrix(device)
    dyn = s[:, None, None] ** 2 * M + s[:, None, None] * B + K
    return np.linalg.inv(dyn)


#: A pivot of the chain recursion smaller than this fraction of its terms is treated as unsafe
#: (the recursion does not pivot), and that frequency is solved densely instead.
_PIVOT_FLOOR = 1e-8


def _columns(
    device: Device, s: np.ndarray, rows: int, imaginary: bool = False, actuator: bool = True
):
    """Positions per input from the columns ``H e_1`` and ``-H e_n`` of the compliance.

    Returns ``(x, y, x_last, y_last)``: ``x`` and ``y`` ``(rows, ns)``, the positions of masses
    ``0 .. rows - 1`` per ``F_h`` and per ``F_d``; ``x_last`` and ``y_last`` ``(ns,)``, the
    actuator mass's (``rows = n`` keeps every mass). Without ``actuator``, ``y`` and ``y_last``
    are None and their recursion is not run (the sampled model of a long chain replaces them).

    The chain's equations, solved by the recursion of its dynamic stiffnesses (a continued
    fraction, O(n) per frequency, vectorized over ``s``). With ``c_i = k_i + b_i s`` the
    element between masses ``i`` and ``i+1``:

    * from the actuator end, ``Z_{n-1} = m_{n-1} s^2 + b_g s`` and
      ``Z_i = m_i s^2 + r_i Z_{i+1}``, ``r_i = c_i / (c_i + Z_{i+1})``: the stiffness of the
      sub-chain below mass ``i``; then a unit force on the handle moves it by ``x_0 = 1/Z_0``
      and ``x_{i+1} = r_i x_i``;
    * from the handle end, ``W_0 = m_0 s^2``, ``W_i = m_i s^2 + t_{i-1} W_{i-1}`` (plus
      ``b_g s`` at the last mass), ``t_i = c_i / (c_i + W_i)``; a force ``-1`` on the actuator
      mass moves it by ``y_{n-1} = -1/W_{n-1}`` and ``y_{i-1} = t_{i-1} y_i``.

    Only the ratios of the kept masses are stored; those beyond them enter as one running
    product (the actuator's position is the last kept one's times it), so the memory per
    frequency does not grow with the chain.

    These are the pivots of the tridiagonal elimination of ``M s^2 + B s + K``, written so that
    nothing cancels: at low frequency ``Z_0`` is the small ``M s^2 + b_g s`` of the whole body,
    not a difference of spring constants. The recursion does not pivot. On the imaginary axis
    ``s = j w`` (``imaginary=True``: the caller vouches for it) of a chain whose every damper
    is positive (including the ground damper), ``Im c_i > 0`` and ``Im Z_i >= 0``, so no
    ``c_i + Z_{i+1}`` can vanish (it is a pivot of a complex symmetric matrix with a positive
    definite imaginary part, for which elimination without pivoting is stable: Higham 2002).
    Anywhere else every pivot is checked, and a frequency whose pivot falls below ``1e-8`` of
    its terms is solved densely instead.
    """
    n = device.n
    ns = s.size
    s2 = s * s
    m, k, b = device.masses, device.stiffness, device.damping
    ground = device.ground_damping * s
    stable = imaginary and all(v > 0 for v in b) and device.ground_damping > 0
    bad = np.zeros(ns, dtype=bool)
    keep = min(max(int(rows), 1), n)

    def ratio(i, Zi):
        ci = k[i] + b[i] * s
        den = ci + Zi
        if not stable:
            bad[...] |= ~(np.abs(den) > _PIVOT_FLOOR * (np.abs(ci) + np.abs(Zi)))
        return np.divide(ci, den, out=den)

    with np.errstate(all="ignore"):
        r = [None] * (keep - 1)  # r_i for i < keep - 1; the rest as a running product
        tail_r = np.ones(ns, dtype=complex)
        Z = m[n - 1] * s2 + ground
        for i in range(n - 2, -1, -1):
            ri = ratio(i, Z)
            Z *= ri
            Z += m[i] * s2
            if i < keep - 1:
                r[i] = ri
            else:
                tail_r *= ri
        x = np.empty((keep, ns), dtype=complex)
        np.divide(1.0, Z, out=x[0])
        for i in range(keep - 1):
            np.multiply(r[i], x[i], out=x[i + 1])
        x_last = x[keep - 1] * tail_r if keep < n else x[n - 1]
    if not actuator:
        bad |= ~np.isfinite(x.sum(axis=0) + x_last)
        if np.any(bad):
            H = compliance(device, s[bad])
            x[:, bad] = H[:, :keep, 0].T
            x_last[bad] = H[:, -1, 0]
        return x, None, x_last, None
    with np.errstate(all="ignore"):
        t = [None] * (keep - 1)  # t_i for i < keep - 1
        tail_t = np.ones(ns, dtype=complex)
        W = m[0] * s2
        if n == 1:
            W = W + ground
        for i in range(1, n):
            ti = ratio(i - 1, W)
            W *= ti
            W += m[i] * s2
            if i == n - 1:
                W += ground
            if i - 1 < keep - 1:
                t[i - 1] = ti
            else:
                tail_t *= ti
        y_last = -1.0 / W
        y = np.empty((keep, ns), dtype=complex)
        y[keep - 1] = y_last * tail_t if keep < n else y_last
        for i in range(keep - 1, 0, -1):
            np.multiply(t[i - 1], y[i], out=y[i - 1])
    bad |= ~np.isfinite(x.sum(axis=0) + y.sum(axis=0) + x_last + y_last)
    if np.any(bad):
        H = compliance(device, s[bad])
        x[:, bad] = H[:, :keep, 0].T
        y[:, bad] = -H[:, :keep, -1].T
        x_last[bad] = H[:, -1, 0]
        y_last[bad] = -H[:, -1, -1]
    return x, y, x_last, y_last


def _imaginary(s: np.ndarray) -> bool:
    return bool(np.all(s.real == 0) and np.all(s.imag > 0))


def chain_positions(device: Device, s) -> np.ndarray:
    """Positions of every mass per input at ``s``: ``(ns, n, 2)`` for inputs ``(F_h, F_d)``.

    ``F_h`` acts on the first mass, ``-F_d`` on the last (eq. 25): the columns are ``H e_1``
    and ``-H e_n`` of the compliance ``H(s) = (M s^2 + B s + K)^{-1}``, from the O(n)
    recursion of :func:`_columns` (near an anti-resonance of a sub-chain, where a pivot of it
    falls below ``1e-8`` of its row, the frequency is solved densely instead, so the result is
    always that of a pivoting solver).
    """
    s = _points(s)
    _check_work(device, s.size)
    x, y, _, _ = _columns(device, s, device.n, _imaginary(s))
    return np.stack([x.T, y.T], axis=-1)


def continuous_admittance(device: Device, s) -> np.ndarray:
    """Continuous two-port admittance ``Y(s)`` of the device, shape ``(ns, 2, 2)``.

    ``[v_h, -v_d] = Y(s) [F_h, F_d]`` (eqs. 25, 26).
    """
    s = _points(s)
    _check_work(device, s.size)
    x, y, x_last, y_last = _columns(device, s, 1, _imaginary(s))
    return s[:, None, None] * np.stack(
        [np.stack([x[0], y[0]], -1), np.stack([-x_last, -y_last], -1)], axis=1
    )


def continuous_measured_force(
    device: Device, s, element: int | None = None, sign: float = +1.0
) -> np.ndarray:
    """Continuous response of ``F_meas`` to ``(F_h, F_d)``, shape ``(ns, 2)`` (eq. 27); the load
    cell of ``device.load_cell`` unless ``element`` (0-based) says otherwise."""
    s = _points(s)
    X = chain_positions(device, s)
    cx, cv = measured_force_row(device, element, sign)
    return np.einsum("i,kij->kj", cx, X) + s[:, None] * np.einsum("i,kij->kj", cv, X)


def chain_twoport(
    device: Device,
    w,
    *,
    measured_force: bool = True,
    model: str = "eq2",
    element: int | None = None,
    sign: float = +1.0,
):
    """The discrete two-port admittance of a chain and its measured force, eq. (2).

    Parameters
    ----------
    device : Device
        The chain; its ``sample_time`` is ``T``.
    w : array_like, shape ``(nw,)``
        Angular frequencies in rad/s, ``0 < w < pi / T``.
    measured_force : bool
        Also return the response of ``F_meas`` (needs at least two masses).
    element, sign : int, float
        The reading of eq. (27) (:func:`hapticlib.model.chain.measured_force_row`): by default
        the device's ``load_cell``, in compression.
    model : {"eq2", "sampled"}
        The paper's eq. (2), or the exact sampled-data model (see the module docstring).

    Returns
    -------
    Y : ndarray, complex, shape ``(nw, 2, 2)``
        ``Y[:, 0, 0]`` is ``Y11 = v_h / F_h``, ``Y[:, 1, 1]`` is ``Y22 = -v_d / F_d``.
    Fm : ndarray, complex, shape ``(nw, 2)``, or None
        ``F_meas`` per ``F_h`` and per ``F_d``. With eq. (2), by the same rule: the ``F_h``
        column by Tustin, the ``F_d`` column divided by ``s``, Tustin-mapped and multiplied
        by ``(z - 1)/(T z)``; with the sampled model, Tustin and exact ZOH.
    """
    check_chain("device", device)
    model = _checks.choice("model", model, MODELS)
    T = device.sample_time
    w = _checks.frequencies("w", w, T)
    _check_work(device, w.size)
    e = device.load_cell - 1 if element is None else element
    if measured_force:
        measured_force_row(device, e, sign)  # checks element and sign
    Y = np.empty((w.size, 2, 2), dtype=complex)
    Fm = np.empty((w.size, 2), dtype=complex) if measured_force else None
    # the sampled model replaces the actuator column: a long chain's (which the modes give, see
    # _sampled_columns) is not computed by eq. (2)'s rule first
    actuator = model != "sampled" or device.n < MODES_MIN_MASSES
    for k in range(0, w.size, _BLOCK):  # blocks of frequencies stay in the cache
        _twoport_block(
            device,
            w[k : k + _BLOCK],
            Y[k : k + _BLOCK],
            None if Fm is None else Fm[k : k + _BLOCK],
            int(e),
            float(sign),
            model == "sampled",
            actuator,
        )
    if model == "sampled":
        _sampled_columns(device, w, Y, Fm, int(e), float(sign))
    return Y, Fm


def _sampled_columns(device: Device, w, Y, Fm, e: int, sign: float) -> None:
    """Overwrite eq. (2)'s ``Y12``, ``Y22`` and ``F_meas/F_d`` with the sampled model's (exact
    ZOH).

    A chain of :data:`~hapticlib.model.chain_modes.MODES_MIN_MASSES` masses or more takes its
    modes from the tridiagonal structure (:func:`~hapticlib.model.chain_modes.chain_zoh_columns`:
    O(n²) for the modes, the sum over blocks of frequencies), a shorter one, or one whose modes
    fail that route's checks, the dense eigendecomposition of the state matrix
    (:func:`~hapticlib.model.zdomain.zoh_columns`), whose results the book's data hold."""
    T = device.sample_time
    bd = backward_difference(w, T)
    G = None
    if device.n >= MODES_MIN_MASSES:  # a long chain: its modes in O(n^2), the sum in blocks
        G = chain_zoh_columns(device, w, e if Fm is not None else None, sign)
    if G is None:  # the dense eigendecomposition of the state matrix
        cx, cv = measured_force_row(device, e, sign) if Fm is not None else (None, None)
        G = zoh_columns(
            state_matrix(device), input_matrix(device)[:, 1], _output_rows(device, cx, cv), T, w
        )
    Y[:, 0, 1] = G[0]  # v_h per F_d, exact ZOH
    Y[:, 1, 1] = -bd * G[1]  # -v_d per F_d with v_d the first difference of the sampled x_d
    if Fm is not None:
        Fm[:, 1] = G[2]


def _output_rows(device: Device, cx=None, cv=None) -> np.ndarray:
    """Output rows over the states ``(x, dx/dt)``: ``v_h``, ``x_d`` and, given the load-cell row
    ``(cx, cv)`` of :func:`~hapticlib.model.chain.measured_force_row`, ``F_meas``."""
    n = device.n
    rows = [np.zeros(2 * n), np.zeros(2 * n)]
    rows[0][n] = 1.0
    rows[1][n - 1] = 1.0
    if cx is not None:
        rows.append(np.concatenate([cx, cv]))
    return np.array(rows)


#: Frequencies per block: small blocks stay in the cache and reuse memory.
_BLOCK = 1024


def _twoport_block(
    device: Device,
    w,
    Y,
    Fm,
    e: int,
    sign: float,
    measured_velocity: bool = False,
    actuator: bool = True,
) -> None:
    """Eq. (2) (and the measured force) on one block of frequencies, into ``Y`` and ``Fm``; with
    ``measured_velocity``, ``Y21`` of the sampled model (the first difference of ``x_d``);
    without ``actuator``, the human column only (``Y[:, :, 1]`` and ``Fm[:, 1]`` left as they
    are, for the sampled model to fill)."""
    T = device.sample_time
    half = 0.5 * w * T
    s = 1j * (2.0 / T) * np.tan(half)  # Tustin's s on the unit circle
    bd = np.empty(
        w.shape, dtype=complex
    )  # (z - 1)/(T z) = (1 - cos wT + j sin wT)/T, without cancellation
    bd.real = 2.0 * np.sin(half) ** 2 / T
    bd.imag = np.sin(2.0 * half) / T
    # positions per F_h and per F_d: the handle's, the masses above the load cell, the actuator's
    x, y, x_last, y_last = _columns(
        device, s, e + 1 if Fm is not None else 1, imaginary=True, actuator=actuator
    )
    np.multiply(s, x[0], out=Y[:, 0, 0])  # Tustin of Y(s), human column
    np.multiply(-bd if measured_velocity else -s, x_last, out=Y[:, 1, 0])
    if actuator:
        np.multiply(y[0], bd, out=Y[:, 0, 1])  # Tustin of Y(s)/s, times (z-1)/(Tz)
        np.multiply(-y_last, bd, out=Y[:, 1, 1])
    if Fm is None:
        return
    # The force in element e is what accelerates the masses above it (no ground damper there):
    # f_e = F_h - s^2 sum_{i <= e} m_i x_i. Computed so, it does not cancel at low frequency, as
    # the deflection k_e (x_e - x_{e+1}) would.
    m_above = np.asarray(device.masses[: e + 1])[:, None]
    s2 = s * s
    Fm[:, 0] = sign * (1.0 - s2 * (m_above * x[: e + 1]).sum(axis=0))
    if actuator:
        Fm[:, 1] = sign * (-s * (m_above * y[: e + 1]).sum(axis=0)) * bd


def discrete_admittance(device: Device, w, model: str = "eq2") -> np.ndarray:
    """Discrete two-port admittance ``Y(z)`` of a chain, eq. (2), ``(nw, 2, 2)``
    (:func:`chain_twoport`)."""
    return chain_twoport(device, w, measured_force=False, model=model)[0]


def discrete_measured_force(
    device: Device, w, element: int | None = None, sign: float = +1.0, model: str = "eq2"
) -> np.ndarray:
    """Discrete response of ``F_meas`` to ``(F_h, F_d)``, shape ``(nw, 2)``; see
    :func:`chain_twoport`.

    ``element`` and ``sign`` choose the reading of eq. (27), see
    :func:`hapticlib.model.chain.measured_force_row`.
    """
    return chain_twoport(device, w, element=element, sign=sign, model=model)[1]


def chain_actuator_realization(device: Device, model: str = "eq2"):
    """:func:`actuator_realization` of a chain (``x_d`` the last mass's position)."""
    A = state_matrix(device)
    c = np.zeros(A.shape[0])
    c[device.n - 1] = 1.0
    return actuator_realization(A, input_matrix(device)[:, 1], c, device.sample_time, model)


def chain_poles(device: Device, model: str = "eq2") -> np.ndarray:
    """The poles of a chain's discrete two-port ``Y(z)`` under a model (Llewellyn's precondition).

    Eq. (2) maps the chain's eigenvalues ``μ`` by Tustin's rule, the sampled model by the exact
    ``e^{μT}`` (:func:`mapped_poles`). The rigid-body position mode (``μ = 0``) is no pole: the
    velocity outputs do not see it, and the actuator column's first (or backward) difference
    cancels it; the difference adds a pole at ``z = 0``. Llewellyn's criteria hold only if no
    pole lies outside the unit circle (simple poles on it allowed).
    """
    mu = np.linalg.eigvals(state_matrix(device))
    mu = np.delete(mu, int(np.argmin(np.abs(mu))))  # the rigid-body position
    return mapped_poles(mu, device.sample_time, model)
