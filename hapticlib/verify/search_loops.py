"""The batched loops of one coupling, with the discretized grasps kept between verifications.

Part of the verification (:mod:`hapticlib.verify.search`): a :class:`_Loops` gives the exact
loop's radii for batches of terminations of one coupling (the arguments checked once, the maps
assembled by :func:`~hapticlib.verify.loop._assemble` without checking them again). Each grasp
is discretized once: the exact hold of a grasp does not depend on the coupling, so the plants
are kept between verifications (:data:`_PLANTS`, and the family's grid in :data:`_GRIDS`,
:func:`_grid_plant`), and a refinement move of the environment alone costs only its
eigenvalues.
"""

from __future__ import annotations

import itertools

import numpy as np

from .. import _checks, paper
from ..design.couplings import PDController
from ..design.network import network
from ..design.velocity import velocity_filter
from ..errors import InputError
from ..model.device import Device
from .loop import _assemble, _batch_gains, _coupling, _radii, lag_seconds, latency, translations
from .plant import discrete_plants
from .terminations import Family

__all__: list = []  # the verification's own machinery (hapticlib.verify.search uses it)


#: Discretized grasps kept between verifications, ``{(device, h, lag): {grasp: (Ad, Bd)}}``: a
#: design's bisection, its margins and its final verification meet the same grasps again (the
#: grid's, and the refinement's near the last worst), and their exact hold does not depend on
#: the coupling. At most :data:`_PLANTS_MAX` grasps in all (about 30 MB at 12 states); then it
#: starts again.
_PLANTS: dict = {}
_PLANTS_MAX = 20_000
_GRIDS: dict = {}  # (device, steps, lag, grid) -> the grid's plant, the few a session uses


def _plant_store(device, h: float, lag: float) -> dict:
    """The discretized grasps of ``(device, h, lag)``, from :data:`_PLANTS`."""
    if sum(len(v) for v in _PLANTS.values()) > _PLANTS_MAX:
        _PLANTS.clear()
    return _PLANTS.setdefault((device, h, lag), {})


class _Loops:
    """Batched radii of one coupling's loops; each grasp is discretized once (a cache keyed by
    the grasp, kept between verifications: :data:`_PLANTS`), so a refinement move of the
    environment alone costs only its eigenvalues. The arguments are checked here, once; the
    maps are assembled without checking them again (:func:`~hapticlib.verify.loop._assemble`)."""

    def __init__(
        self, device, display, coupling, controller, delay, velocity=None, lag=0.0, cache=None
    ):
        _checks.instance("device", device, Device)
        coupling = _coupling(display, coupling)  # the display's name checked with it
        if network(display).needs_controller:
            _checks.instance("controller", controller, PDController)
            if device.n < 2:
                raise InputError(
                    "device: an admittance display needs a load cell, a device of at least 2 masses"
                )
        self.device, self.display, self.coupling, self.controller = (
            device,
            display,
            coupling,
            controller,
        )
        self.lat = latency(delay)
        self.velocity = velocity_filter(velocity)
        self.lag = lag_seconds(lag)
        T = device.sample_time
        f = self.lat.fraction
        self.steps = (T,) if f == 0 else ((1.0 - f) * T, f * T)
        self.checked = 0
        if cache is None:
            self._stores = {h: _plant_store(device, h, self.lag) for h in self.steps}
        else:  # shared by the loops of one map
            self._stores = {h: cache.setdefault((h, self.lag), {}) for h in self.steps}
        self._translations = {}

    def plant(self, mH, bH, kH):
        """``{h: (Ad, Bd)}`` for the batch of grasps, from the cache where it can."""
        keys = list(zip(mH.tolist(), bH.tolist(), kH.tolist(), strict=True))
        stores = self._stores
        missing = [i for i, k in enumerate(keys) if any(k not in stores[h] for h in self.steps)]
        if missing:
            for h in self.steps:
                Ad, Bd = discrete_plants(
                    self.device, mH[missing], bH[missing], kH[missing], h, self.lag
                )
                for j, i in enumerate(missing):
                    stores[h][keys[i]] = (Ad[j], Bd[j])
        return {
            h: (
                np.array([stores[h][k][0] for k in keys]),
                np.array([stores[h][k][1] for k in keys]),
            )
            for h in self.steps
        }

    def translation(self, env: str):
        """The translations of :func:`~hapticlib.verify.loop.translations`, in every environment:
        :func:`~hapticlib.verify.loop.loop_radius` removes those the map keeps (the device's, where
        no grasp spring anchors it: the coupling anchors it only through its deflection)."""
        t = self._translations.get(env)
        if t is None:
            t = translations(self.device, self.display, env, self.lat, self.velocity, self.lag)
            t = self._translations[env] = None if t is None else np.atleast_2d(t)
        return t

    def matrices(self, env: str, values: dict, plant=None, gains=None) -> np.ndarray:
        """The loop maps of a batch of terminations (``values``: the grasps' and the
        environment's parameters, non-negative floats the search made)."""
        mH, bH, kH = (
            np.asarray(values[k], dtype=float).ravel() for k in ("mass", "damping", "stiffness")
        )
        k_wall = values["k_wall"] if env == "wall" else paper.K_OBJ.value
        m_e, k_o = (values["m_o"], values["k_o"]) if env == "object" else (paper.M_E.value, 0.0)
        return _assemble(
            self.device,
            self.display,
            env,
            self.controller,
            (mH, bH, kH),
            self.lat,
            self.velocity,
            self.lag,
            _batch_gains(self.display, self.coupling, gains, mH.size),
            (k_wall, m_e, k_o),
            plant or self.plant(mH, bH, kH),
        )

    def radii_many(self, cases) -> list:
        """The radii of several batches, ``cases`` a list of ``(env, values, plant, gains)``:
        their eigenvalues one call for each group of maps that keep the same translations
        (:func:`~hapticlib.verify.radius._radii`)."""
        out = [
            r
            for r, _ in _radii(
                [(self.matrices(e, v, p, g), self.translation(e)) for e, v, p, g in cases]
            )
        ]
        self.checked += sum(r.size for r in out)
        return out

    def radii(self, env: str, values: dict, plant=None, gains=None) -> np.ndarray:
        return self.radii_many([(env, values, plant, gains)])[0]


def _grid_plant(loops: _Loops, family: Family):
    """The family's grid of grasps and its discretization (``(mH, bH, kH), plant``), kept
    between verifications (:data:`_GRIDS`)."""
    key = (loops.device, loops.steps, loops.lag, family.mass, family.damping, family.stiffness)
    got = _GRIDS.get(key)
    if got is None:
        grid = np.array(list(itertools.product(family.mass, family.damping, family.stiffness)))
        mH, bH, kH = grid.T
        plant = {h: discrete_plants(loops.device, mH, bH, kH, h, loops.lag) for h in loops.steps}
        if len(_GRIDS) >= 16:
            _GRIDS.clear()
        got = _GRIDS[key] = ((mH, bH, kH), plant)
    return got
