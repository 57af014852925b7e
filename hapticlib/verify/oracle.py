"""The margins' stability oracle: ``stable(coupling, latency)`` in the exact loop against a
family, the terminations found unstable so far tried first (:class:`Oracle`, used by
:mod:`hapticlib.verify.margins` and the verified designs of :mod:`hapticlib.verify.checked`)."""

from __future__ import annotations

import numpy as np

from .search import DEFAULT_FAMILY, _first_worst, _Loops, _refine, termination_radii, verify
from .terminations import Termination, _coords, _values

__all__ = ["Oracle", "LOCAL_STARTS", "LOCAL_BUDGET"]

#: How many seeds a local refinement starts from, and its budget of batches per start.
LOCAL_STARTS = 2
LOCAL_BUDGET = 20


def _point(t: Termination) -> dict:
    out = {"mass": t.mass, "damping": t.damping, "stiffness": t.stiffness}
    for k in ("k_wall", "m_o", "k_o"):
        if getattr(t, k) is not None:
            out[k] = getattr(t, k)
    return out


def _termination(env: str, values: dict) -> Termination:
    v = {k: float(x[0]) for k, x in values.items()}
    return Termination(
        v["mass"], v["damping"], v["stiffness"], env, v.get("k_wall"), v.get("m_o"), v.get("k_o")
    )


class Oracle:
    """``stable(coupling, latency)`` in the exact loop against a family, by :func:`verify`; the
    worst terminations found unstable so far (``seeds``) are tried first, so a coupling they
    already break costs one batch of eigenvalues, not a search. Returns ``(stable, termination)``:
    the worst termination found (a seed that breaks it, or the verification's worst)."""

    def __init__(
        self,
        chain,
        display,
        controller=None,
        family=DEFAULT_FAMILY,
        seeds=(),
        velocity=None,
        actuator_lag=0.0,
    ):
        self.chain, self.display, self.controller, self.family = chain, display, controller, family
        #: The loop's velocity filter and actuator lag (fixed: the margins move the gain and the
        #: latency only).
        self.loop = {"velocity": velocity, "actuator_lag": actuator_lag}
        self.seeds = []
        for s in seeds:
            self.add(s)
        self.verifications = 0

    def _local(self, coupling, lat, r):
        """The refinement of :func:`~hapticlib.verify.search.verify` started from the
        :data:`LOCAL_STARTS` seeds nearest to instability here, without the grid: the worst
        termination moves little from one coupling to the next, so this usually finds the
        instability a full verification would, at a fraction of its cost. It moves within the
        ranges the verification's own refinement moves in (so only for a family that refines,
        ``starts > 0``). A termination with radius >= 1 (a real counterexample), or ``None``."""
        loops = _Loops(
            self.chain,
            self.display,
            coupling,
            self.controller,
            lat,
            self.loop["velocity"],
            self.loop["actuator_lag"],
        )
        order = np.argsort(-np.nan_to_num(r, nan=0.0), kind="stable")[:LOCAL_STARTS]
        for i in order:
            seed = self.seeds[int(i)]
            env = seed.environment
            u, rr = _refine(loops, env, _coords(env, _point(seed)), float(r[i]), LOCAL_BUDGET)
            if rr >= 1.0:
                return _termination(env, _values(env, u[None]))
        return None

    def add(self, term: Termination) -> None:
        if term not in self.seeds:
            self.seeds.append(term)

    def seed_radii(self, coupling, lat) -> tuple:
        """The seeds' radii at ``coupling`` and the worst seed if one breaks it: ``(r, term)``
        or ``(r, None)``; one batch of eigenvalues, no search (``r`` empty without seeds)."""
        if not self.seeds:
            return np.empty(0), None
        r = termination_radii(
            self.chain,
            self.display,
            coupling,
            self.seeds,
            controller=self.controller,
            delay=lat,
            **self.loop,
        )
        return r, (self.seeds[_first_worst(r)] if np.max(r) >= 1.0 else None)

    def __call__(self, coupling, lat) -> tuple:
        if self.seeds:
            r, broken = self.seed_radii(coupling, lat)
            if broken is not None:
                return False, broken
            t = self._local(coupling, lat, r) if self.family.starts else None
            if t is not None:
                self.add(t)
                return False, t
        self.verifications += 1
        v = verify(
            self.chain,
            self.display,
            coupling,
            controller=self.controller,
            delay=lat,
            family=self.family,
            **self.loop,
        )
        if not v.stable:
            self.add(v.worst)
        return v.stable, v.worst
