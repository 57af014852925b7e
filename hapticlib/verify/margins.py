"""Margins of a verdict in the exact sampled loop: how far a coupling is from instability.

A spectral radius close to 1 says little: a slow, harmless pole (a grasp damper dragging a
free device) sits at ``1 - 1e-6`` in a design that takes 85 % more stiffness. A margin answers
in the engineer's units, each by bisection over the verification of
:func:`hapticlib.verify.search.verify` (the same family of terminations):

* **gain margin** -- the factor by which the coupling's gain can grow, its damping ``b_c``
  fixed, before some termination of the family makes the loop unstable: the stiffness ``k_c``
  of the impedance display's spring--damper (``k_c`` times the margin), the inverse of the
  virtual mass ``m_c`` of the admittance display's mass--damper (``m_c`` divided by the
  margin: the factor by which ``m_c`` can shrink). Above 1: stable with room; below 1: the
  coupling is unstable, and the margin is the factor to apply (``k_c`` times it, ``m_c``
  divided by it) to reach the largest stable gain. The search runs from ``1/GAIN_CAP`` to
  :data:`GAIN_CAP`; beyond (stable at the cap, or unstable at its inverse) it says so
  (``gain_margin_beyond``) and the margin is the end of the range;
* **delay margin** -- the extra actuator latency (samples, fractional: the modified
  z-transform of :mod:`hapticlib.verify.loop`) beyond the configured one that the loop tolerates,
  up to :data:`~hapticlib.verify.loop.MAX_LATENCY` in all. Negative for an unstable coupling with
  a latency at the actuator: the latency that must go; ``None`` where removing it all does not
  help.

Each comes with the termination that goes unstable first, at the margin: the worst one found
just past it. Both are found to :data:`MARGIN_RTOL` (three significant digits, a delay to
:data:`DELAY_RESOLUTION` samples at least) and rounded to the safe side: a margin printed is a
margin verified. They are margins against the *searched* family, not a guarantee (a
falsification search, :mod:`hapticlib.verify.search`).

**Cost.** Every step is a stability question answered first by the worst terminations found so
far (:class:`Oracle`: one batch of eigenvalues, a millisecond), then by a full verification
(about 0.2 s on the HBFD) only where they all stay stable.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from .. import _checks
from .._numerics import round_down, sig
from ..design import couplings as _couplings  # noqa: F401 -- its networks register
from ..design.network import NETWORKS, network
from .latencies import MAX_LATENCY, Latency, latency
from .oracle import LOCAL_BUDGET, LOCAL_STARTS, Oracle  # noqa: F401 -- re-exported
from .search import (
    DEFAULT_FAMILY,
    Family,
    verify,
)
from .terminations import Termination

__all__ = [
    "GAIN_CAP",
    "MARGIN_RTOL",
    "MARGIN_DIGITS",
    "DELAY_RESOLUTION",
    "Margins",
    "Oracle",
    "margins",
    "scaled",
    "GAIN_CONVENTION",
]

#: The gain margin's search range: from ``1/GAIN_CAP`` to ``GAIN_CAP``.
GAIN_CAP = 1e4
#: The bisections stop when their bracket is this narrow (relative).
MARGIN_RTOL = 1e-3
#: Significant digits a margin is printed with (rounded to the safe side).
MARGIN_DIGITS = 3
#: The finest delay margin resolved, samples (a delay margin below it is printed as 0).
DELAY_RESOLUTION = 1e-4
#: The first extra latency tried, samples (then doubled).
_FIRST_DELAY = 0.125


def _verbs(net) -> tuple:
    """How the first gain moves toward instability, and back: ``("grow", "shrink")`` for a
    stiffness, ``("shrink", "grow")`` for a mass."""
    return ("grow", "shrink") if net.designs_largest else ("shrink", "grow")


#: What a gain margin scales, by display (the convention, stated in the docs and --help).
GAIN_CONVENTION = {
    d: f"the factor by which {net.gain_names[0]} can {_verbs(net)[0]}, {net.gain_names[1]} fixed"
    for d, net in NETWORKS.items()
}


def scaled(display: str, coupling, g: float):
    """The coupling with its gain times ``g``: ``k_c g`` (impedance display) or ``m_c / g``
    (admittance display), ``b_c`` fixed (:meth:`Coupling.scaled`)."""
    return _checks.instance("coupling", coupling, network(display)).scaled(g)


@dataclass(frozen=True)
class Margins:
    """The gain and delay margins of a coupling in the exact loop (module docstring).

    Attributes
    ----------
    display : str
    gain_margin : float or None
        The factor (:data:`GAIN_CONVENTION`); ``None`` where it has no meaning (``k_c = 0``).
    gain_margin_beyond : bool
        The margin lies beyond the search's range: at least :data:`GAIN_CAP` (a stable
        coupling) or below ``1/GAIN_CAP`` (an unstable one); ``gain_margin`` is the range's end.
    gain_margin_termination : Termination or None
        The termination that goes unstable first, just past the margin.
    delay_margin_samples : float or None
        Extra actuator latency tolerated (negative: latency that must go), samples.
    delay_margin_beyond : bool
        Stable up to :data:`~hapticlib.verify.loop.MAX_LATENCY` samples at the actuator in all.
    delay_margin_termination : Termination or None
    note : str
        Why a margin is ``None`` (empty otherwise).
    broken_by : Termination or None
        A termination the margins' searches found that makes the coupling itself unstable,
        though its own verification passed it (a falsification search can miss one the
        neighbouring couplings' searches find); the margins are then those of an unstable
        coupling. ``None`` otherwise.
    """

    display: str
    gain_margin: float | None
    gain_margin_beyond: bool
    gain_margin_termination: Termination | None
    delay_margin_samples: float | None
    delay_margin_beyond: bool
    delay_margin_termination: Termination | None
    note: str = ""
    broken_by: Termination | None = None

    def to_dict(self) -> dict:
        """The JSON the command line prints (:data:`~hapticlib.io.json_fields.JSON_FIELDS`)."""

        def term(t):
            return None if t is None else t.as_dict()

        return {
            "counterexample": term(self.broken_by),
            "gain_margin": self.gain_margin,
            "gain_margin_beyond": self.gain_margin_beyond,
            "gain_margin_termination": term(self.gain_margin_termination),
            "delay_margin_samples": self.delay_margin_samples,
            "delay_margin_beyond": self.delay_margin_beyond,
            "delay_margin_termination": term(self.delay_margin_termination),
        }

    def describe_gain(self) -> str:
        net = network(self.display)
        what = net.gain_names[0]
        if self.gain_margin is None:
            return f"gain margin: none ({self.note})"
        g = self.gain_margin
        if self.gain_margin_beyond:
            return (
                f"gain margin beyond {g:.3g}: stable from {what} x 1 to x {GAIN_CAP:g} "
                "(the search's range)"
                if g >= 1
                else f"gain margin below {g:.3g}: no {what} of the range is stable with this b_c"
            )
        verb, back = _verbs(net)
        if g >= 1:
            head = f"gain margin {g:#.3g}: {what} can {verb} by a factor {g:#.3g} (b_c fixed)"
        else:
            act = f"{back} by"
            head = (
                f"gain margin {g:#.3g} (below 1: unstable; {what} must {act} a factor "
                f"{1 / g:#.3g}, b_c fixed)"
            )
        t = self.gain_margin_termination
        return head + (f"; first unstable: {t.describe()}" if t is not None else "")

    def describe_delay(self) -> str:
        d = self.delay_margin_samples
        if d is None:
            return f"delay margin: none ({self.note or 'unstable at the configured latency'})"
        if self.delay_margin_beyond:
            return f"delay margin beyond {d:g} samples (stable up to {MAX_LATENCY} in all)"
        if d < 0:
            head = f"delay margin {d:#.3g} samples: {-d:#.3g} samples less latency at the actuator"
        elif d == 0:
            head = f"delay margin below {DELAY_RESOLUTION:g} samples: none to speak of"
        else:
            head = f"delay margin {d:#.3g} samples of extra latency at the actuator"
        t = self.delay_margin_termination
        return head + (f"; first unstable: {t.describe()}" if t is not None else "")


def _shifted(lat: Latency, actuator: float) -> Latency:
    return Latency(actuator=max(0.0, actuator), environment=lat.environment)


def _round_delay(d: float, up: bool = False) -> float:
    """A delay margin rounded to the safe side to 3 significant digits, and to
    :data:`DELAY_RESOLUTION` at least: down for the latency tolerated, ``up`` for the latency
    that must go."""
    if d <= 0:
        return 0.0
    step = max(DELAY_RESOLUTION, 10.0 ** (math.floor(math.log10(d)) - MARGIN_DIGITS + 1))
    q = d / step
    q = math.ceil(q * (1 - 1e-12)) if up else math.floor(q * (1 + 1e-12))
    return sig(q * step, MARGIN_DIGITS + 2)


class _Contradiction(Exception):
    """A termination found later breaks a point taken as stable (a search missed it)."""

    def __init__(self, term):
        super().__init__("a seed breaks a point verified stable")
        self.term = term


class _Scale:
    """A margin's parameter ``p`` (a gain factor, or a total actuator latency): how a point is
    made, how a bracket is split, when it is narrow enough."""

    def __init__(self, at, geometric: bool):
        self.at, self.geometric = at, geometric

    def mid(self, lo, hi):
        return math.sqrt(lo * hi) if self.geometric else 0.5 * (lo + hi)

    def close(self, lo, hi):
        if self.geometric:
            return hi / lo <= 1.0 + MARGIN_RTOL
        return hi - lo <= max(MARGIN_RTOL * hi, DELAY_RESOLUTION)


def _seeds_break(oracle, scale, p):
    """The seed (a termination found unstable before) that breaks point ``p``, or ``None``: one
    batch of eigenvalues, no search."""
    if not oracle.seeds:
        return None
    return oracle.seed_radii(*scale.at(p))[1]


def _doubling(first: float, last: float, factor: float) -> list:
    """``first, first * factor, ...`` up to ``last`` (included)."""
    out, x = [], first
    while x < last:
        out.append(x)
        x *= factor
    return out + [last]


def _first_seed_break(oracle, scale, points):
    """The first of ``points`` that a seed breaks, and the seed: ``(p, termination)`` or
    ``None``; eigenvalues only."""
    for p in points:
        t = _seeds_break(oracle, scale, p)
        if t is not None:
            return p, t
    return None


def _boundary(oracle, scale, lo, hi, hi_term, floor):
    """The boundary between ``lo`` (verified stable) and ``hi`` (unstable, broken by
    ``hi_term``), to the scale's tolerance: ``(lo, hi, hi_term)``.

    Each round first finds, cheaply, where the seeds (every termination found unstable so far)
    first break (a bisection on their eigenvalues alone); that point is unstable for certain.
    Just below it a full verification either holds (the bracket is closed) or finds a new
    termination, which joins the seeds. A point once verified that a later seed breaks is given
    up, back to ``floor`` (the coupling itself), and a seed that breaks ``floor`` is a
    :class:`_Contradiction`."""
    while not scale.close(lo, hi):
        t = _seeds_break(oracle, scale, lo)
        if t is not None:
            if lo == floor:
                raise _Contradiction(t)
            lo, hi, hi_term = floor, lo, t
            continue
        a, b = lo, hi
        if _seeds_break(oracle, scale, b) is not None:
            while not scale.close(a, b):  # where the seeds break: a holds for them, b does not
                m = scale.mid(a, b)
                t = _seeds_break(oracle, scale, m)
                if t is None:
                    a = m
                else:
                    b, hi_term = m, t
            hi = b
            if a == lo:
                break
        else:
            a = scale.mid(lo, hi)
        ok, t = oracle(*scale.at(a))
        if ok:
            lo = a
        else:
            hi, hi_term = a, t
    return lo, hi, hi_term


def _gain(oracle, display, coupling, lat, stable_now, worst, bracket=None):
    """``(margin, beyond, termination)`` of the gain (module docstring)."""
    scale = _Scale(lambda g: (scaled(display, coupling, g), lat), geometric=True)

    def check(g):
        t = _seeds_break(oracle, scale, g)
        return (False, t) if t is not None else oracle(*scale.at(g))

    hi_term = None if stable_now else worst
    if bracket is not None:
        lo, hi, hi_term = bracket
    elif stable_now:
        lo, hi, g = 1.0, None, 2.0
        found = _first_seed_break(oracle, scale, _doubling(2.0, GAIN_CAP, 2.0))
        if found is not None:
            hi, hi_term = found
        while hi is None:
            ok, t = check(min(g, GAIN_CAP))
            if ok:
                if g >= GAIN_CAP:
                    return GAIN_CAP, True, None
                lo, g = g, g * 2.0
            else:
                hi, hi_term = min(g, GAIN_CAP), t
    else:
        lo, hi, g = None, 1.0, 0.5
        while lo is None:
            ok, t = check(max(g, 1.0 / GAIN_CAP))
            if ok:
                lo = max(g, 1.0 / GAIN_CAP)
            elif g <= 1.0 / GAIN_CAP:
                return 1.0 / GAIN_CAP, True, t
            else:
                hi, hi_term, g = g, t, g / 2.0
    lo, hi, hi_term = _boundary(oracle, scale, lo, hi, hi_term, 1.0 if stable_now else lo)
    return round_down(lo, MARGIN_DIGITS), False, hi_term


def _delay(oracle, coupling, lat, stable_now, worst):
    """``(margin, beyond, termination, note)`` of the actuator latency (module docstring)."""
    a = lat.actuator
    scale = _Scale(lambda total: (coupling, _shifted(lat, total)), geometric=False)

    def check(total):
        t = _seeds_break(oracle, scale, total)
        return (False, t) if t is not None else oracle(*scale.at(total))

    if not stable_now:
        if a == 0:
            return None, False, None, "unstable without latency at the actuator"
        ok, t = check(0.0)
        if not ok:
            return None, False, t, "unstable even without its latency at the actuator"
        lo, _, t = _boundary(oracle, scale, 0.0, a, worst, 0.0)
        return -_round_delay(a - lo, up=True), False, t, ""
    cap = float(MAX_LATENCY)
    if a >= cap:
        return 0.0, True, None, ""
    lo, hi, d, hi_term = a, None, a + _FIRST_DELAY, None
    found = _first_seed_break(oracle, scale, [a + x for x in _doubling(_FIRST_DELAY, cap - a, 2.0)])
    if found is not None:
        hi, hi_term = found
    while hi is None:
        d = min(d, cap)
        ok, t = check(d)
        if ok:
            if d >= cap:
                return _round_delay(cap - a), True, None, ""
            lo, d = d, a + 2.0 * (d - a)
        else:
            hi, hi_term = d, t
    lo, _, hi_term = _boundary(oracle, scale, lo, hi, hi_term, a)
    return _round_delay(lo - a), False, hi_term, ""


def margins(
    chain,
    display: str,
    coupling,
    *,
    controller=None,
    delay=0.0,
    family: Family = DEFAULT_FAMILY,
    verification=None,
    oracle: Oracle | None = None,
    gain_bracket=None,
    velocity=None,
    actuator_lag=0.0,
) -> Margins:
    """The gain and delay margins of ``coupling`` in the exact loop (module docstring).

    Parameters
    ----------
    chain, display, coupling, controller, delay, family, velocity, actuator_lag
        As :func:`hapticlib.verify.search.verify` (the velocity filter and the actuator lag stay as
        they are; the delay margin adds latency at the actuator on top of the lag).
    verification : Verification, optional
        The coupling's own verification (with this latency and family), if already made.
    oracle : Oracle, optional
        One that has seen nearby couplings (its seeds are tried first), e.g. a design's.
    gain_bracket : tuple, optional
        ``(lo, hi, termination)``: factors of the gain known stable (``lo``) and unstable
        (``hi``, broken by ``termination``) around the margin, e.g. from a design's bisection.
    """
    lat = latency(delay)
    oracle = oracle or Oracle(
        chain, display, controller, family, velocity=velocity, actuator_lag=actuator_lag
    )
    if verification is None:
        verification = verify(
            chain,
            display,
            coupling,
            controller=controller,
            delay=lat,
            family=family,
            velocity=velocity,
            actuator_lag=actuator_lag,
        )
    stable, worst = verification.stable, verification.worst
    if not stable:
        oracle.add(worst)
    try:
        return _margins(oracle, display, coupling, lat, stable, worst, gain_bracket)
    except _Contradiction as exc:  # a termination found later breaks the coupling itself
        oracle.add(exc.term)
        m = _margins(oracle, display, coupling, lat, False, exc.term, None)
        return dataclasses.replace(m, broken_by=exc.term)


def _margins(oracle, display, coupling, lat, stable, worst, gain_bracket) -> Margins:
    note = ""
    if coupling.gains[0] == 0:  # a spring of none (a coupling mass is never 0)
        gm, gb, gt = None, False, None
        note = f"{coupling.gain_names[0]} = 0: no stiffness to scale"
    else:
        gm, gb, gt = _gain(oracle, display, coupling, lat, stable, worst, gain_bracket)
    dm, db, dt, dnote = _delay(oracle, coupling, lat, stable, worst)
    return Margins(display, gm, gb, gt, dm, db, dt, "; ".join(x for x in (note, dnote) if x))
