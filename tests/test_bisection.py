"""The exact design's bisection (hapticlib.verify.bisection): most of its verdicts known from a
bracket verified at its two ends (``_Known``), the rest verified. Its docstring's claim, checked
here: the design and its bracket are the plain bisection's, every step verified, at the cost of
fewer verifications. First on a synthetic family of terminations (each breaks the loop above a
threshold of the gain, as a wall breaks a spring), against the bisection of the true verdict;
then on the HBFD's exact loop, against the plain bisection with the same verifications."""

import math

import numpy as np
import pytest

from hapticlib.design.velocity import velocity_filter
from hapticlib.model.device import hbfd
from hapticlib.verify import bisection, search
from hapticlib.verify.bisection import _bisect, _bisect_plain, _Stability
from hapticlib.verify.latencies import latency
from hapticlib.verify.problems import ImpedanceProblem
from hapticlib.verify.search import DEFAULT_FAMILY


class _Threshold:
    """A synthetic termination: the loop's radius grows as the gain over ``limit``, and the
    termination breaks it (radius >= 1) from ``limit`` up."""

    def __init__(self, limit: float):
        self.limit = limit

    def __repr__(self):
        return f"_Threshold({self.limit:g})"


_HARMLESS = _Threshold(math.inf)


class _Family:
    """Terminations with thresholds ``limits``; a verification finds one that breaks the gain
    ``x`` (the one with the largest threshold below ``x``, as a falsification search finds some
    counterexample, not always the worst), or reports as its worst a harmless one (a slow pole:
    the HBFD's stable verifications report a grasp's damper at a radius of 1 - 1e-6 that no
    stiffness moves), which tells nothing of where the loop breaks."""

    def __init__(self, limits):
        self.terms = [_Threshold(t) for t in limits]
        self.calls = 0

    def verify(self, chain, display, x, **_):
        self.calls += 1
        broken = [t for t in self.terms if x >= t.limit]
        if broken:
            worst = max(broken, key=lambda t: t.limit)
            return _Verdict(False, worst)
        return _Verdict(True, _HARMLESS)

    def truth(self, x) -> bool:
        return x < min(t.limit for t in self.terms)


class _Verdict:
    def __init__(self, stable, worst):
        self.stable, self.worst = stable, worst


class _SyntheticStability(_Stability):
    """:class:`_Stability` of the synthetic family: the gain is the coupling, a termination's
    radius is the gain over its threshold."""

    def __init__(self):
        super().__init__(None, "impedance", lambda x: x, None, None, None)

    def _radii(self, coupling, terms):
        return np.array([coupling / t.limit for t in terms])


def _synthetic_limits(rng, boundary):
    """A few thresholds above the boundary, the lowest at it: what a bisection from far below
    meets on its way up."""
    return [boundary] + list(boundary * np.exp(rng.uniform(0.0, 0.7, size=rng.integers(0, 6))))


@pytest.mark.parametrize("seed", range(12))
def test_the_aided_bisection_is_the_bisection_of_the_true_verdict(monkeypatch, seed):
    """Whatever the thresholds and the start, the aided bisection ends where the plain bisection
    of the true verdict does, to the bit, bracket included, and verifies fewer points than the
    plain bisection has steps."""
    rng = np.random.default_rng(seed)
    start = 5e4
    boundary = start * math.exp(rng.uniform(-1.5, 1.5))
    family = _Family(_synthetic_limits(rng, boundary))
    monkeypatch.setattr(search, "verify", family.verify)
    steps = []

    def truth(x):
        steps.append(x)
        return family.truth(x)

    expected = _bisect_plain(truth, start, False, start / 1e4, start * 1e4)
    got = _bisect(_SyntheticStability(), start, False, start / 1e4, start * 1e4)
    assert got == expected
    lo, hi = got[1]
    assert lo < boundary <= hi and hi / lo <= 1 + bisection.EXACT_RTOL
    assert family.calls < len(steps)


def test_terminations_found_one_at_a_time_leave_the_rest_to_the_bisection(monkeypatch):
    """Ten terminations a percent apart, each verification finding only the highest that breaks
    its point: the bracket is sought again after each, gives up after its rounds, and the
    bisection verifies the points it then does not know; the answer is still the true
    verdict's bisection."""
    start, boundary = 5e4, 7.3e4
    family = _Family([boundary * (1 + 0.01 * k) for k in range(10)])
    monkeypatch.setattr(search, "verify", family.verify)
    expected = _bisect_plain(family.truth, start, False, start / 1e4, start * 1e4)
    assert _bisect(_SyntheticStability(), start, False, start / 1e4, start * 1e4) == expected


def test_a_window_of_instability_below_the_bracket_is_not_seen(monkeypatch):
    """The bracket's verdicts stand for the points on either side of its verified ends, which
    holds where stability is monotone in the gain. A window of instability below the verified
    stable end (7.0 to 7.1e4 here, where the plain bisection's first midpoint falls) is not
    seen: the plain bisection ends at the window, the aided one above it, at the higher of the
    two transitions. Both brackets are real: stable at the lower end, unstable at the upper,
    each verified; and the design printed is verified again on its own."""

    def verdict(x):
        return x < 9e4 and not (7.0e4 <= x < 7.1e4)

    class Window(_Family):
        def verify(self, chain, display, x, **_):
            self.calls += 1
            return _Verdict(verdict(x), _HARMLESS if verdict(x) else self.terms[0])

    monkeypatch.setattr(search, "verify", Window([9e4]).verify)
    plain = _bisect_plain(verdict, 5e4, False, 5.0, 5e8)
    aided = _bisect(_SyntheticStability(), 5e4, False, 5.0, 5e8)
    for _, (lo, hi) in (plain, aided):
        assert verdict(lo) and not verdict(hi)
    assert plain[1][1] <= 7.1e4 < aided[1][0] < 9e4 <= aided[1][1]


def test_a_verdict_the_bracket_does_not_allow_falls_back_to_the_plain_bisection(monkeypatch):
    """A verification that contradicts the bracket (``_Inconsistent``) sends the bisection back
    to its plain form, every step verified: the answer is the plain bisection's."""
    family = _Family([7.3e4])
    monkeypatch.setattr(search, "verify", family.verify)

    def contradicted(self, *args):
        self.check(5e4)
        raise bisection._Inconsistent

    monkeypatch.setattr(bisection._Known, "locate", contradicted)
    expected = _bisect_plain(family.truth, 5e4, False, 5.0, 5e8)
    assert _bisect(_SyntheticStability(), 5e4, False, 5.0, 5e8) == expected


@pytest.mark.parametrize(
    "b_c, delay, velocity",
    [(100.0, 0.0, None), (100.0, 1.0, None), (300.0, 0.0, None), (100.0, 0.0, "lowpass:100")],
    ids=["section VI's damping", "a sample of latency", "more damping", "a filtered velocity"],
)
def test_the_hbfd_design_is_the_plain_bisections(monkeypatch, b_c, delay, velocity):
    """On the HBFD's exact loop (the default family), the aided bisection gives the plain
    bisection's design and bracket to the bit, from the same start, with fewer full
    verifications (each about 60 ms here)."""
    device = hbfd()
    problem = ImpedanceProblem(device, b_c)
    loop = {"velocity": velocity_filter(velocity), "actuator_lag": 0.0}
    start = problem.start(device.chain, loop["velocity"])
    lat = latency(delay)
    real, count = search.verify, [0]

    def counted(*args, **kwargs):
        count[0] += 1
        return real(*args, **kwargs)

    monkeypatch.setattr(search, "verify", counted)
    results = []
    for run in (_bisect, _bisect_plain):
        stability = _Stability(
            device.chain, "impedance", problem.make, None, lat, DEFAULT_FAMILY, loop
        )
        count[0] = 0
        results.append((run(stability, start, False, start / 1e4, start * 1e4), count[0]))
    (aided, n_aided), (plain, n_plain) = results
    assert aided == plain
    assert n_aided < n_plain
