"""Designs and reports the library stands behind: every one verified in the exact sampled loop.

A coupling designed by a bound (eq. 9 or eq. 21) on a discrete model is a guarantee of that
model only; the book shows eq. (2)'s can fail in the loop a controller really closes. The
functions here return a design or a report *with its checks*, as one frozen result:

* the design itself, on one of three models (:data:`DESIGN_MODELS`): ``"exact"`` (the
  default), the largest ``k_c`` (impedance display) or smallest ``m_c`` (admittance display)
  that :func:`~hapticlib.verify.search.verify` finds stable in the exact sampled loop with the
  configured latency, by bisection from the sampled model's design; ``"sampled"`` and
  ``"eq2"``, the bound of eq. (9) or (21) on that discrete model (for the paper, and to
  compare);
* the two claims side by side, whatever the model: the **guarantee**
  (:mod:`hapticlib.verify.guarantee`: stable for every passive termination, eq. (9) or (21)
  on the sampled two-port with the latency, Colgate and Schenkel for one mass) and the
  **searched** limit (:class:`Searched`: the exact loop's own, against the family searched);
* Llewellyn's precondition (no pole of the display's two-port outside the unit circle);
* the verification in the exact sampled loop (a search, not a proof: see
  :mod:`hapticlib.verify.search`), with the printed coupling's gain and delay margins
  (:mod:`hapticlib.verify.margins`: the factor on the gain and the samples of latency it takes
  before a termination of the family goes unstable);
* passivity beside stability: whether the haptic interface two-port is passive on the sampled
  model, and for a one-mass device the closed form of Colgate and Schenkel; stable against
  every termination searched is not the same as passive;
* the digits the design is known to (its rounding uncertainty, or the bisection's step).

**As devices close the loop**: every function takes the damper's velocity filter
(``velocity``, :mod:`hapticlib.design.velocity`) and the actuator's electrical lag
(``actuator_lag``, s). The exact loop, the search, the margins and the guarantee include both;
the bound models (``"sampled"``, ``"eq2"``) include the filter (a discrete element of the
coupling as implemented), the sampled model also the actuator's latency (the two-port's
actuator column times ``z^-N``, or the exact hold shifted within the sample, as the
guarantee), neither the lag; eq. (2)'s model and the Z-width include the filter, not the
latency nor the lag (the model's bound, for the paper; the verification says when the loop
with them breaks it).

The results are the frozen dataclasses of :mod:`hapticlib.verify.checked_results` (importable from
here); :func:`verify_with_margins` is the command line's ``verify``. Exit statuses of the
command line follow :meth:`CheckedDesign.holds`: every check that could run held.

References
----------
J. E. Colgate, G. Schenkel, "Passivity of a class of sampled-data systems: application to
haptic interfaces", J. Robotic Systems 14(1), 1997 (``b > K T/2 + |B|``).
"""

from __future__ import annotations

import numpy as np

from .. import _checks
from .._numerics import certified_digits
from ..design.admittance import (
    RATIO_RANGE,
)
from ..design.couplings import MassDamperCoupling, PDController, SpringDamperCoupling
from ..design.velocity import velocity_filter
from ..errors import InputError
from ..model.kinds import check_device
from ..model.twoport import is_passive_twoport
from ..model.zdomain import frequency_grid
from ..units import number
from .bisection import EXACT_DIGITS, EXACT_RTOL, _bisect, _Stability
from .checked_results import (
    CheckedDesign,
    CheckedReport,
    CheckedVerification,
    Passivity,
    Precondition,
    Searched,
)
from .loop import lag_seconds, latency
from .margins import Oracle, margins
from .problems import AdmittanceProblem, ImpedanceProblem
from .search import (
    DEFAULT_FAMILY,
    MAX_EXACT_MASSES,
    Family,
    check_exact_size,
    verify,
)

__all__ = [
    "DESIGN_MODELS",
    "Precondition",
    "Passivity",
    "CheckedDesign",
    "CheckedReport",
    "impedance_design",
    "admittance_design",
    "impedance_check",
    "admittance_check",
    "verify_with_margins",
    "Searched",
    "CheckedVerification",
    "EXACT_RTOL",
    "EXACT_DIGITS",
]

#: The models a design can be made on: the exact sampled loop (default), and the bounds of
#: eqs. (9) and (21) on the two discrete models.
DESIGN_MODELS = ("exact", "sampled", "eq2")
#: The exact design's search range: a factor each way from its starting point.
_SPAN = 1e4
#: The exact design's bisection runs again (with what it learnt) at most this often when the
#: margins' searches find a termination that breaks the coupling it printed.
_RETRIES = 3


def _search_again(model: str, margins) -> bool:
    """The exact loop's design is searched again where a termination found by its margins'
    searches breaks it (:attr:`hapticlib.verify.margins.Margins.broken_by`): the bisection then
    tries that termination first at every step."""
    return model == "exact" and margins is not None and margins.broken_by is not None


def _loop(velocity, actuator_lag) -> dict:
    """The loop's velocity filter and actuator lag, checked, as keyword arguments."""
    return {"velocity": velocity_filter(velocity), "actuator_lag": lag_seconds(actuator_lag)}


def _bound_latency(lat, model: str) -> dict:
    """The latency the sampled model's design includes: the actuator's, in the two-port's
    actuator column (:func:`~hapticlib.design.delayed.delayed_twoport`: ``z^-N`` times the
    column, or the exact hold shifted within the sample), as the guarantee does, so that its
    design is the guarantee with the latency; eq. (2)'s (the paper's, for reproducing it) and a
    design without latency take none. A latency between the coupling and the environment is in
    no two-port bound (the guarantee then says there is none)."""
    return {"delay": lat} if model == "sampled" and lat.actuator else {}


def _verification(device, display, coupling, controller, delay, family, loop):
    chain = device.chain
    if chain is None or coupling is None or chain.n > MAX_EXACT_MASSES:
        return None  # the text says why: no chain, or one too long for the exact loop
    return verify(
        chain, display, coupling, controller=controller, delay=delay, family=family, **loop
    )


def _passivity(problem, coupling, model, wmin, n, velocity=None):
    """Two-port passivity of the interface on the sampled model's grid (a measured response's
    own), with the damper's velocity filter, and the one-mass closed form (Colgate and
    Schenkel's, the filter in its controller)."""
    if coupling is None:
        return Passivity(None)
    device = problem.device
    m = (
        "eq2" if device.kind == "measured" else "sampled"
    )  # the model of the loop really closed (measured: as is)
    vf = velocity_filter(velocity)
    P = problem.interface(coupling, device.grid(wmin, n), m, vf)
    return Passivity(bool(np.all(is_passive_twoport(P))), problem.closed_form(coupling, vf))


def _exact_chain(device):
    """The chain of the exact loop, or the reason there is none (``(chain, reason)``)."""
    chain = device.chain
    if chain is None:
        return None, (
            f"not searched: a {device.kind} device has no lumped-mass chain for the exact loop"
        )
    if chain.n > MAX_EXACT_MASSES:
        return None, (
            f"not searched: the exact loop handles chains of at most {MAX_EXACT_MASSES} masses, "
            f"this one has {chain.n}"
        )
    return chain, ""


def _need_chain(device, wmin, n, velocity=None):
    """``--model exact`` needs a chain (of at most :data:`MAX_EXACT_MASSES` masses, and a velocity
    filter of a bounded order)."""
    chain = device.chain
    if chain is not None:
        check_exact_size(chain, velocity)
    if chain is None:
        raise InputError(
            f"--model exact needs a lumped-mass chain for the exact sampled loop; this is a "
            f"{device.kind} device: use --model sampled (or eq2), whose design is not verified"
        )
    frequency_grid(device.sample_time, wmin, n)  # a grid the caller gave is checked first


def _search(problem, lat, family, loop=None, seeds=()):
    """The exact loop's limit of the problem's first gain (:class:`Searched`) and the stability
    oracle of its bisection (its seeds serve the margins), or ``(Searched without a value,
    None)``: the largest ``k_c`` or the smallest ``m_c``, from the sampled model's design."""
    loop = loop or _loop(None, 0.0)
    chain, why = _exact_chain(problem.device)
    if chain is None:
        return Searched(None, None, family.describe(), why), None
    check_exact_size(chain, loop["velocity"])
    x0 = problem.start(chain, loop["velocity"])  # the exact loop has no grid: the default one
    net = problem.net
    stable = _Stability(chain, net.display, problem.make, problem.controller, lat, family, loop)
    stable.seeds.extend(seeds)
    x, bracket = _bisect(stable, x0, problem.increasing, x0 / _SPAN, x0 * _SPAN)
    x = problem.at_edge(x, stable)
    if problem.none(x):
        return Searched(None, EXACT_DIGITS, family.describe(), problem.nothing), stable
    value = problem.rounded(x, EXACT_DIGITS)
    return Searched(value, EXACT_DIGITS, family.describe(), "", bracket), stable


def _search_impedance(device, b_c, lat, family, loop=None, seeds=()):
    """:func:`_search` of the impedance display's ``k_c`` for the damping ``b_c``."""
    return _search(ImpedanceProblem(device, b_c), lat, family, loop, seeds)


def _gain_bracket(stability, value, bracket, verification, increasing=False):
    """The gain margin's bracket ``(lo, hi, termination)`` (factors of the printed coupling's
    gain) from the design's bisection, where it is consistent with the coupling's own verdict
    (``None`` otherwise). Along ``k_c`` only: the admittance design's bisection moves ``b_c``
    with ``m_c``, its margin does not."""
    if stability is None or bracket is None or increasing or not value:
        return None
    lo, hi = bracket
    term = stability.broken.get(hi)
    if term is None:
        return None
    if verification.stable and value <= lo:
        return lo / value, hi / value, term
    if not verification.stable and value >= hi:
        return lo / value, hi / value, term
    return None


def _design_margins(
    device, display, coupling, controller, lat, family, v, stability, bracket, loop
):
    """The margins of the printed coupling, with the design's oracle (``None`` unverified), and
    every termination found unstable on the way (the bisection's and the margins')."""
    if v is None or coupling is None:
        return None, list(stability.seeds) if stability is not None else []
    oracle = Oracle(
        device.chain,
        display,
        controller,
        family,
        () if stability is None else stability.seeds,
        **loop,
    )
    value = coupling.gains[0]
    m = margins(
        device.chain,
        display,
        coupling,
        controller=controller,
        delay=lat,
        family=family,
        verification=v,
        oracle=oracle,
        gain_bracket=_gain_bracket(stability, value, bracket, v, not coupling.designs_largest),
        **loop,
    )
    return m, list(oracle.seeds)


def _design(problem, model, delay, wmin, n, family, velocity, actuator_lag) -> CheckedDesign:
    """The verified design of a problem (:mod:`hapticlib.verify.problems`), with its checks:
    the bound on a discrete model or the exact loop's bisection, the verification, the
    margins, the passivity and the guarantee; searched again (with what it learnt) where the
    margins find a termination that breaks the printed coupling."""
    device = problem.device
    model = _checks.choice("model", model, DESIGN_MODELS)
    lat = latency(delay)
    loop = _loop(velocity, actuator_lag)
    vf = loop["velocity"]
    vf.coefficients(device.sample_time)  # a cut-off the sample time allows
    if model == "exact":  # the size first: a chain too long is refused before any work
        _need_chain(device, wmin, n, vf)
    pre = problem.precondition(
        "sampled" if model == "exact" else model, vf, _bound_latency(lat, model)
    )
    if model != "exact":
        bound = problem.bound(wmin, n, model, vf, _bound_latency(lat, model))
        digits = certified_digits(bound.uncertainty)
    seeds, display, controller = [], problem.net.display, problem.controller
    for _ in range(_RETRIES):
        searched, stability = _search(problem, lat, family, loop, seeds)
        if model == "exact":
            x, bound, digits = searched.value, None, EXACT_DIGITS
        else:
            x = problem.bound_value(bound, digits)
        coupling = None if problem.none(x) else problem.make(x)
        hint = "" if coupling else problem.hint(wmin, n, model, lat, family, loop, pre)
        v = _verification(device, display, coupling, controller, lat, family, loop)
        m, found = _design_margins(
            device, display, coupling, controller, lat, family, v, stability,
            searched.bracket, loop,
        )  # fmt: skip
        if not _search_again(model, m):
            break
        seeds = found  # every termination found unstable, the margins' too
    return CheckedDesign(
        display, model, coupling, controller, problem.unset if coupling is None else x, digits,
        bound, pre, v, _passivity(problem, coupling, model, wmin, n, vf), lat, hint,
        problem.params, problem.guarantee(lat, wmin, n, loop), searched, m, vf,
        loop["actuator_lag"],
    )  # fmt: skip


def impedance_design(
    device,
    b_c: float,
    *,
    model: str = "exact",
    delay=0.0,
    wmin: float = 1.0,
    n: int = 10_000,
    family: Family = DEFAULT_FAMILY,
    velocity=None,
    actuator_lag=0.0,
) -> CheckedDesign:
    """The stiffest coupling ``k_c`` (N/m) for damping ``b_c`` (N·s/m) on an impedance display,
    with its checks.

    ``model="exact"`` (a chain only): the largest ``k_c`` the exact sampled loop verifies with
    the latency ``delay``, by bisection (to :data:`EXACT_RTOL`) from the sampled model's design;
    the printed value is rounded down to its digits and verified again. ``"sampled"``,
    ``"eq2"``: the largest ``k_c`` of eq. (9) on that discrete model (:func:`kc_bound`),
    the sampled one with the actuator's latency in its two-port (so that it is the guarantee),
    verified with the latency.

    Whatever the model, the result also carries the two claims side by side: the
    ``guarantee`` (:func:`~hapticlib.verify.guarantee.impedance_guarantee`: stable for every
    passive termination, with the latency) and the ``searched`` limit (the exact loop's own,
    against the family searched; not searched without a chain of at most
    :data:`~hapticlib.verify.search.MAX_EXACT_MASSES` masses), and the printed coupling's
    ``margins`` (:mod:`hapticlib.verify.margins`). ``velocity`` and ``actuator_lag``: the
    damper's velocity filter and the actuator's lag (s) (module docstring).
    """
    device = check_device(device)
    b_c = _checks.number("b_c", b_c, "N·s/m", nonnegative=True)
    problem = ImpedanceProblem(device, b_c)
    return _design(problem, model, delay, wmin, n, family, velocity, actuator_lag)


def admittance_design(
    device,
    controller: PDController,
    ratio: float,
    *,
    model: str = "exact",
    delay=0.0,
    wmin: float = 1.0,
    n: int = 10_000,
    family: Family = DEFAULT_FAMILY,
    velocity=None,
    actuator_lag=0.0,
) -> CheckedDesign:
    """The lightest coupling ``m_c`` (kg), ``b_c = ratio m_c``, on an admittance display with the
    PD loop ``controller``, with its checks (as :func:`impedance_design`; ``"exact"`` bisects
    upward from the sampled model's design and rounds up; the guarantee is
    :func:`~hapticlib.verify.guarantee.admittance_guarantee`; ``velocity``: the PD loop's damper
    on a filtered velocity)."""
    device = check_device(device)
    _checks.instance("controller", controller, PDController)
    ratio = _checks.number("ratio", ratio, "1/s", positive=True)
    if not RATIO_RANGE[0] <= ratio <= RATIO_RANGE[1]:
        raise InputError(
            f"ratio must be from {number(RATIO_RANGE[0])} to {number(RATIO_RANGE[1])} 1/s "
            f"(b_c/m_c: the coupling's time constant from 1000 s to a microsecond), got {ratio!r}"
        )
    problem = AdmittanceProblem(device, controller, ratio)
    return _design(problem, model, delay, wmin, n, family, velocity, actuator_lag)


def _report_margins(device, display, coupling, controller, lat, family, v, loop):
    if v is None:
        return None
    return margins(
        device.chain,
        display,
        coupling,
        controller=controller,
        delay=lat,
        family=family,
        verification=v,
        **loop,
    )


def _check(problem, coupling, model, delay, wmin, n, family, velocity, actuator_lag):
    """The Z-width report of a coupling on a discrete model with its checks in the exact
    sampled loop and its margins there."""
    device, controller, display = problem.device, problem.controller, problem.net.display
    model = _checks.choice("model", model, DESIGN_MODELS[1:])
    lat = latency(delay)
    loop = _loop(velocity, actuator_lag)
    vf = loop["velocity"]
    vf.coefficients(device.sample_time)
    rep = problem.report(coupling, wmin, n, model, vf)
    v = _verification(device, display, coupling, controller, lat, family, loop)
    return CheckedReport(
        display, rep, problem.precondition(model, vf, {}), v,
        _passivity(problem, coupling, model, wmin, n, vf), lat,
        _report_margins(device, display, coupling, controller, lat, family, v, loop), vf,
        loop["actuator_lag"],
    )  # fmt: skip


def impedance_check(
    device,
    coupling: SpringDamperCoupling,
    *,
    model: str = "sampled",
    delay=0.0,
    wmin: float = 1.0,
    n: int = 10_000,
    family: Family = DEFAULT_FAMILY,
    velocity=None,
    actuator_lag=0.0,
) -> CheckedReport:
    """The Z-width report of a spring–damper coupling (eqs. 7, 11, 12) on a discrete model, with
    its checks in the exact sampled loop and its margins there (:mod:`hapticlib.verify.margins`);
    ``velocity`` and ``actuator_lag`` as :func:`impedance_design`."""
    device = check_device(device)
    _checks.instance("coupling", coupling, SpringDamperCoupling)
    problem = ImpedanceProblem(device, coupling.b_c)
    return _check(problem, coupling, model, delay, wmin, n, family, velocity, actuator_lag)


def admittance_check(
    device,
    controller: PDController,
    coupling: MassDamperCoupling,
    *,
    model: str = "sampled",
    delay=0.0,
    wmin: float = 1.0,
    n: int = 10_000,
    family: Family = DEFAULT_FAMILY,
    velocity=None,
    actuator_lag=0.0,
) -> CheckedReport:
    """The Z-width report of a mass–damper coupling (eqs. 19, 23, 24), with its checks and its
    margins in the exact loop; ``velocity`` and ``actuator_lag`` as :func:`admittance_design`."""
    device = check_device(device)
    _checks.instance("controller", controller, PDController)
    _checks.instance("coupling", coupling, MassDamperCoupling)
    problem = AdmittanceProblem(device, controller, coupling.b_c / coupling.m_c)
    return _check(problem, coupling, model, delay, wmin, n, family, velocity, actuator_lag)


def verify_with_margins(
    device,
    display: str,
    coupling,
    *,
    controller: PDController | None = None,
    delay=0.0,
    family: Family = DEFAULT_FAMILY,
    velocity=None,
    actuator_lag=0.0,
) -> CheckedVerification:
    """A coupling's verification in the exact loop (:func:`~hapticlib.verify.search.verify`) and
    its gain and delay margins (:func:`~hapticlib.verify.margins.margins`), for ``verify``; with
    the damper's velocity filter and the actuator's lag (s)."""
    device = check_device(device)
    chain = device.chain
    if chain is None:
        raise InputError(
            f"verify needs a model of the device (a lumped-mass chain) to build the exact sampled "
            f"loop; this is a {device.kind} device"
        )
    lat = latency(delay)
    loop = _loop(velocity, actuator_lag)
    loop["velocity"].coefficients(chain.sample_time)
    v = verify(chain, display, coupling, controller=controller, delay=lat, family=family, **loop)
    return CheckedVerification(
        v, _report_margins(device, display, coupling, controller, lat, family, v, loop)
    )
