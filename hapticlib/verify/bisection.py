"""The exact design's bisection: a one-parameter family of couplings judged stable or not by
the exact loop's verification (:func:`~hapticlib.verify.search.verify`), the terminations
found so far tried first, and the boundary bracketed cheaply before the bisection runs
(:class:`_Known`). Used by :mod:`hapticlib.verify.checked`."""

from __future__ import annotations

import math

import numpy as np

from .._numerics import log_bracket
from . import search
from .search import _first_worst, termination_radii

#: The exact design's bisection stops when its bracket is this narrow (relative); the design is
#: printed to :data:`EXACT_DIGITS` significant digits, rounded to the safe side.
EXACT_RTOL = 5e-3
EXACT_DIGITS = 3


class _Stability:
    """``stable(x)`` of a one-parameter family of couplings, by :func:`verify`; the worst
    terminations found so far are tried first, so a coupling they already break costs one batch
    of eigenvalues, not a search."""

    def __init__(self, chain, display, make, controller, lat, family, loop=None):
        self.chain, self.display, self.make, self.controller, self.lat, self.family = (
            chain,
            display,
            make,
            controller,
            lat,
            family,
        )
        self.loop = loop or {}
        self.seeds = []
        self.near = []  # the worst termination of each stable verification
        self.broken = {}  # x -> the termination found unstable there

    def _radii(self, coupling, terms):
        """The radii of ``terms`` at ``coupling``: one batch of eigenvalues, no search."""
        return termination_radii(
            self.chain,
            self.display,
            coupling,
            terms,
            controller=self.controller,
            delay=self.lat,
            **self.loop,
        )

    def radius(self, x) -> float:
        """The largest radius at ``x`` of the terminations found so far (the seeds and the
        stable verifications' worst): one batch of eigenvalues, no search (``-inf``: none)."""
        terms = self.seeds + [t for t in self.near if t not in self.seeds]
        if not terms:
            return -math.inf
        return float(np.max(np.nan_to_num(self._radii(self.make(x), terms), nan=0.0)))

    def __call__(self, x) -> bool:
        c = self.make(x)
        if self.seeds:
            r = self._radii(c, self.seeds)
            if np.max(r) >= 1.0:
                self.broken[x] = self.seeds[_first_worst(r)]
                return False
        v = search.verify(  # looked up at the call, so a test can count or share verifications
            self.chain,
            self.display,
            c,
            controller=self.controller,
            delay=self.lat,
            family=self.family,
            **self.loop,
        )
        if not v.stable:
            self.seeds.append(v.worst)
            self.broken[x] = v.worst
        elif v.worst not in self.near:
            self.near.append(v.worst)
        return v.stable


class _Inconsistent(Exception):
    """A verdict the bracket of :class:`_Known` does not allow: the bisection runs unaided."""


#: Where :class:`_Known` places its stable point, relative to where the terminations found so
#: far first break the loop: far narrower than the bisection's last step (1 + 5e-3 split 8
#: times in log space, 2.7e-3), so the bracket seldom holds one of its points.
_BELOW = 1e-4


class _Known:
    """The verdicts of a :class:`_Stability` for its bisection, most of them known without a
    verification.

    The boundary is first bracketed tightly and cheaply: the terminations found so far (the
    seeds and the stable verifications' worst) give their largest radius at any ``x`` in one
    batch of eigenvalues; where it reaches 1 (found by bisection on that radius) the loop is
    broken for certain, and a verification just on the stable side of it (:data:`_BELOW`)
    either holds (the boundary is bracketed) or finds a new termination, and the bracket is
    sought again. Then the bisection (:func:`_bisect_plain`) runs as it always did, its steps
    the same points, asking this object: a point on the stable side of the verified stable end
    is stable, one beyond the unstable end unstable, the few between are verified. So the design
    and its bracket are the bisection's, at the cost of about two verifications, wherever
    stability is monotone in the gain on either side of the verified ends; a window of
    instability below the verified stable end is not seen (the plain bisection may end at it,
    this one ends at the higher transition, both brackets verified at their two ends:
    ``tests/test_bisection.py``)."""

    def __init__(self, stable: _Stability, increasing: bool):
        self.stable, self.increasing = stable, increasing
        self.good = None  # the verified stable point nearest the boundary
        self.bad = None  # the verified unstable point nearest the boundary
        self.real = set()  # the points verified

    def _stable_side(self, x, y) -> bool:
        """``x`` lies on the stable side of ``y`` (or at it)."""
        return x >= y if self.increasing else x <= y

    def __call__(self, x) -> bool:
        if self.good is not None and self._stable_side(x, self.good):
            return True
        if self.bad is not None and self._stable_side(self.bad, x):
            return False
        return self.check(x)

    def check(self, x) -> bool:
        """The verdict of a verification at ``x``, which moves the bracket's ends."""
        ok = self.stable(x)
        self.real.add(x)
        if ok:
            if self.bad is not None and self._stable_side(self.bad, x):
                raise _Inconsistent
            if self.good is None or self._stable_side(self.good, x):
                self.good = x
        else:
            if self.good is not None and self._stable_side(x, self.good):
                raise _Inconsistent
            if self.bad is None or self._stable_side(x, self.bad):
                self.bad = x
        return ok

    def guess(self, x) -> bool:
        """The verdict at ``x`` as far as it is known: a verified end's, else unstable where a
        termination found so far breaks the loop, else stable once some point is known
        unstable (the boundary lies below it); before that, a verification (:meth:`check`)."""
        if self.good is not None and self._stable_side(x, self.good):
            return True
        if self.bad is not None and self._stable_side(self.bad, x):
            return False
        if self.stable.radius(x) >= 1.0:
            return False
        if self.bad is None:
            return self.check(x)
        return True

    def locate(self, start, lo_cap, hi_cap) -> None:
        """Bracket the boundary where the bisection will (class docstring): the bisection run on
        :meth:`guess` ends in a bracket whose two ends are then verified; a stable end found
        unstable adds a termination, and the bisection is guessed again. Leaves the rest to the
        bisection itself where that does not settle within a few rounds, or at a cap."""
        for _ in range(6):
            _, bracket = _bisect_plain(self.guess, start, self.increasing, lo_cap, hi_cap)
            if bracket is None:
                return
            lo, hi = bracket
            good, bad = (hi, lo) if self.increasing else (lo, hi)
            if good not in self.real and not self.check(good):
                continue  # a new termination: guess again
            if bad not in self.real and self.check(bad):
                continue
            return

    def confirm(self, x) -> None:
        """A point whose verdict the result carries is verified (its breaking termination)."""
        if x is not None and x not in self.real:
            self.check(x)


def _bisect(stable, start: float, increasing: bool, lo_cap: float, hi_cap: float):
    """:func:`_bisect_plain`, its verdicts from :class:`_Known` (the same result, with about
    two verifications instead of one a step); unaided where a verdict contradicts the bracket."""
    if increasing or not isinstance(stable, _Stability):
        # the admittance design's bisection stays unaided: the margins of the mass it prints
        # start from the terminations its verifications found, and with fewer of them they
        # missed one that breaks the HBFD's design with a sample of latency (which the
        # margins' searches found, so that the design was searched again: 92.2 kg, not 91.9)
        return _bisect_plain(stable, start, increasing, lo_cap, hi_cap)
    known = _Known(stable, increasing)
    try:
        known.locate(start, lo_cap, hi_cap)
        value, bracket = _bisect_plain(known, start, increasing, lo_cap, hi_cap)
        if bracket is not None and not increasing:
            known.confirm(bracket[1])  # the margins start from its breaking termination
        return value, bracket
    except _Inconsistent:
        return _bisect_plain(stable, start, increasing, lo_cap, hi_cap)


def _bisect_plain(stable, start: float, increasing: bool, lo_cap: float, hi_cap: float):
    """The boundary of a stable range near ``start``: the largest stable value (``increasing``
    False: stable below it) or the smallest (True: stable above it); ``None`` if none in
    ``[lo_cap, hi_cap]``. Returns ``(value, bracket)``: the bisection's last ``(lo, hi)``
    (``None`` at a cap)."""
    x = min(max(start, lo_cap), hi_cap)
    good = stable(x)
    step = 2.0
    if good != increasing:  # x is stable for a stiffness (move up), unstable for a mass (move up)
        while True:
            y = x * step
            if y > hi_cap:
                return (hi_cap if good else None), None
            if stable(y) != good:
                lo, hi = (x, y)
                break
            x = y
    else:  # move down
        while True:
            y = x / step
            if y < lo_cap:
                return (lo_cap if good else None), None
            if stable(y) != good:
                lo, hi = (y, x)
                break
            x = y
    lo, hi = log_bracket(stable, lo, hi, rtol=EXACT_RTOL, increasing=increasing)
    return (hi if increasing else lo), (lo, hi)
