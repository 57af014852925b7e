"""The human operator: a passive grasp impedance and a scripted intent.

The hand is modelled per axis as a mass ``m_H`` that moves with the handle, and a damper
``b_H`` and spring ``k_H`` from the handle to a *hand set-point* that follows the operator's
intent (push, hold, release). This is the usual linear second-order model of a grasp at a
handle; it is passive, as the paper's analysis assumes of the human (section III, [10]).

Presets (per axis; representative orders of magnitude, not fitted to any subject):

* ``hands_off``: no contact at all (``m_H = b_H = k_H = 0``), the impedance display's worst
  case (section VI: "the human operator releases the handle").
* ``loose``: ``m_H = 0.2 kg, b_H = 2 N·s/m, k_H = 50 N/m``, a light fingertip grasp of the
  handle, of the order identified for fingertip and wrist grasps (Hajian & Howe 1997;
  Kuchenbecker, Park & Niemeyer 2003).
* ``rigid``: ``m_H = 2.0 kg, b_H = 60 N·s/m, k_H = 3000 N/m``, a firm whole-arm grip, the
  admittance display's worst case ("rigid grasp"), of the order of hand/arm endpoint
  impedance with co-contraction (Tsuji et al. 1995; Hogan 1986, the paper's [10]). Even this
  is finite and band-limited, which the paper names as the reason its admittance-display
  bound is conservative.

These values are assumptions of this book, stated with their order-of-magnitude sources; the
experiments chapter shows how its results move with them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Grasp", "GRASPS", "Intent"]


def _nonneg(name, value, unit):
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number ({unit}), got {value!r}") from None
    if not math.isfinite(x) or x < 0:
        raise ValueError(f"{name} must be a finite non-negative number ({unit}), got {value!r}")
    return x


@dataclass(frozen=True)
class Grasp:
    """Grasp impedance per axis: hand mass (kg), damping (N·s/m), stiffness (N/m)."""

    mass: float = 0.0
    damping: float = 0.0
    stiffness: float = 0.0
    name: str = "custom"

    def __post_init__(self):
        object.__setattr__(self, "mass", _nonneg("grasp mass", self.mass, "kg"))
        object.__setattr__(self, "damping", _nonneg("grasp damping", self.damping, "N·s/m"))
        object.__setattr__(self, "stiffness", _nonneg("grasp stiffness", self.stiffness, "N/m"))


GRASPS = {
    "hands_off": Grasp(0.0, 0.0, 0.0, "hands_off"),
    "loose": Grasp(0.2, 2.0, 50.0, "loose"),
    "rigid": Grasp(2.0, 60.0, 3000.0, "rigid"),
}


@dataclass(frozen=True)
class Intent:
    """The operator's scripted intent: a piecewise-linear hand set-point path and a release.

    Parameters
    ----------
    waypoints : sequence of ``(t, x, y)``
        Times (s, strictly increasing, the first at 0) and set-point positions (m). Before the
        first and after the last waypoint the set-point holds still.
    release_time : float or None
        When the operator lets go (s); from then on the grasp is ``after_release`` of the
        simulation (hands-off by default). ``None``: never.
    """

    waypoints: tuple = ((0.0, 0.0, 0.0),)
    release_time: float | None = None

    def __post_init__(self):
        try:
            w = np.asarray(self.waypoints, dtype=float).reshape(-1, 3)
        except (TypeError, ValueError):
            raise ValueError(f"waypoints must be a list of [t, x, y] triples, got {self.waypoints!r}") from None
        if w.shape[0] < 1 or not np.all(np.isfinite(w)):
            raise ValueError("waypoints must be a non-empty list of finite [t, x, y] triples")
        if w[0, 0] != 0.0 or np.any(np.diff(w[:, 0]) <= 0):
            raise ValueError(f"waypoint times must start at 0 and increase strictly, got {w[:, 0].tolist()}")
        object.__setattr__(self, "waypoints", tuple(map(tuple, w.tolist())))
        if self.release_time is not None:
            object.__setattr__(self, "release_time", _nonneg("release_time", self.release_time, "s"))

    def arrays(self):
        """``(times, positions (nwp, 2))`` for the compiled kernel."""
        w = np.asarray(self.waypoints, dtype=float)
        return w[:, 0].copy(), w[:, 1:].copy()

    def setpoint(self, t):
        """Set-point position ``(len(t), 2)`` at times ``t`` (s)."""
        times, pos = self.arrays()
        t = np.atleast_1d(np.asarray(t, dtype=float))
        return np.stack([np.interp(t, times, pos[:, 0]), np.interp(t, times, pos[:, 1])], axis=-1)
