"""The work at a port of the haptic loop under a zero-order hold: the pairings of a force with a
sample's displacement, the work of a logged force, its encoder bound, and a simulated trial's
energy at both ports.

The passivity observer built on them, and why the work pairs each force with the displacement
of the sample it was held over, is :mod:`hapticlib.sim.passivity` (which re-exports these).
"""

from __future__ import annotations

import numpy as np

from .. import _checks
from ..errors import InputError

__all__ = ["PORTS", "PAIRINGS", "port_work", "quantization_bound", "run_energy"]

#: The ports a log can be observed at: the force channels (in order of preference), the
#: position channels (the encoder's velocity or a position), the pairing and the simulator's
#: ground truth.
PORTS = {
    "actuator": {
        "forces": ("F_act", "F_cmd", "F_d"),
        "positions": ("v_d", "x_d"),
        "pairing": "held",
        "truth": "W_act",
    },
    "human": {
        "forces": ("F_meas",),
        "positions": ("x_h",),
        "pairing": "trapezoid",
        "truth": "W_hum",
    },
}
#: How a force is paired with the displacement of a sample.
PAIRINGS = {
    "held": "f(j) (x(j+1) - x(j)): the force held over sample j times its displacement",
    "trapezoid": "(f(j) + f(j+1))/2 (x(j+1) - x(j)): a sampled force, by the trapezoid",
}


def _pair(f, x, pairing: str):
    f, x = np.asarray(f, dtype=float), np.asarray(x, dtype=float)
    if f.shape != x.shape or f.ndim not in (1, 2) or f.shape[0] < 2:
        raise InputError(
            f"f and x must have the same shape (n,) or (n, axes), n >= 2; got {f.shape} and "
            f"{x.shape}"
        )
    if not (np.isfinite(f).all() and np.isfinite(x).all()):
        raise InputError("f and x must be finite (a run that diverged has no energy balance)")
    _checks.choice("pairing", pairing, tuple(PAIRINGS))
    dx = np.diff(x, axis=0)
    fj = f[:-1] if pairing == "held" else 0.5 * (f[:-1] + f[1:])
    p = fj * dx
    return p if p.ndim == 1 else np.sum(p, axis=1)


def port_work(f, x, pairing: str = "held") -> np.ndarray:
    """``E(k) = sum_{j<k} f(j) . (x(j+1) - x(j))`` (module doc), J; ``E(0) = 0``.

    Parameters
    ----------
    f : array_like, shape (n,) or (n, axes)
        The force that acted over each sample, N (``"trapezoid"``: the force sampled at each).
    x : array_like, same shape
        The port's position at each sample, m.
    pairing : {"held", "trapezoid"}
        :data:`PAIRINGS`.

    Returns
    -------
    ndarray, shape (n,)
    """
    return np.concatenate([[0.0], np.cumsum(_pair(f, x, pairing))])


def quantization_bound(f, step: float) -> np.ndarray:
    """The bound on ``|E(k) - W(k)|`` of a held force observed on positions rounded to ``step``
    (m): ``step/2 (|f(0)| + |f(k-1)| + sum_{0<j<k} |f(j) - f(j-1)|)`` (summation by parts of
    ``sum f(j) (e(j+1) - e(j))`` with ``|e| <= step/2``), J; shape ``(n,)`` (one axis) and 0 at
    ``k = 0``."""
    f = np.asarray(f, dtype=float)
    step = _checks.number("step", step, "m", nonnegative=True)
    if f.ndim != 1 or f.size < 2:
        raise InputError(f"f must have shape (n,), n >= 2, got {f.shape}")
    var = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(f)))])  # sum_{0<j<=k} |df|
    out = 0.5 * step * (abs(f[0]) + np.abs(f) + var)
    return np.concatenate([[0.0], out[:-1]])


def run_energy(result, trial: int = 0) -> dict:
    """The energy at both ports of one simulated trial, observer and truth side by side (J, both
    axes summed): ``{port: {observed_J, true_J, min_observed_J, min_true_J}}``, the ends of the
    run and the lowest values. The run must have logged ``F_act``, ``v_d``, ``F_meas``, ``x_h``,
    ``W_act`` and ``W_hum`` (:data:`hapticlib.sim.simulator.ENERGY_CHANNELS`)."""
    out = {}
    for port, spec in PORTS.items():
        force = spec["forces"][0]
        pos = spec["positions"][0]
        f = np.stack([result.channel(force, a)[trial] for a in "xy"], axis=1)
        x = np.stack([result.channel(pos, a)[trial] for a in "xy"], axis=1)
        if pos == "v_d":
            T = float(result.t[1] - result.t[0])
            x = np.vstack([np.zeros((1, 2)), np.cumsum(x[1:] * T, axis=0)])
        E = port_work(f, x, spec["pairing"])
        W = sum(result.channel(spec["truth"], a)[trial] for a in "xy")
        out[port] = {
            "observed_J": float(E[-1]),
            "true_J": float(W[-1]),
            "min_observed_J": float(min(E.min(), 0.0)),
            "min_true_J": float(min(W.min(), 0.0)),
        }
    return out
