"""A design's guarantee: stable for EVERY passive termination, and on what it rests.

Two claims are easily confused (STYLE.md, "an energy, a verdict, a margin"):

* **guaranteed** -- stable for every passive human and every passive environment. On a chain
  this is the bound of eq. (9) (impedance display) or eq. (21) (admittance display) applied
  by Llewellyn's conditions to the **sampled** two-port (exact zero-order hold, the encoder's
  first difference as the device velocity; :mod:`hapticlib.model.discretize`), with the
  actuator's latency in its actuator column (:mod:`hapticlib.design.delayed`). For a
  one-mass device without latency it is Colgate and Schenkel's condition for the passivity of
  the sampled-data one-port, ``b > k_c T/2 + b_c``: ``k_c < 2 (b - b_c)/T``, a closed form
  (the sampled two-port gives the same number, the tests check);
* **searched** -- stable against the family of terminations a falsification search tried
  (:mod:`hapticlib.verify.search`): a larger number, and a weaker claim.

A guarantee is ``None`` where none exists, with the reason: a latency between the coupling
and the environment (the environment then answers late, and a delayed passive environment is
not passive: no two-port bound covers it), a fraction of a sample on a device without a
continuous model, a position loop that the latency makes unstable (Llewellyn's precondition),
or a grid on which the bound is not resolved. Where the bound binds at the grid's lowest
frequency (``converged`` False) the number is the bound at that edge, which a lower ``wmin``
would change: it is reported, with ``digits`` None, as not an answer.

The Tustin-mapped human column is the sampled model's one approximation: the human's force is
continuous, and between samples the device moves as the exact hold says. The book's chapter
"Beyond eq. (2)" searches richer terminations between the guarantee and the search.

**As devices close the loop** (the velocity filter and the actuator lag of
:mod:`hapticlib.verify.loop`): a damper on a filtered velocity ``H(z) v_d`` makes the coupling act
on the device as ``Z_d = k_c T z/(z - 1) + b_c H(z)`` and on the environment as eq. (4)'s
``Z_c``: the interface two-port is :func:`hapticlib.design.impedance.impedance_interface` with
``Zd``, and eq. (9) becomes Llewellyn's conditions on it, solved for ``k_c`` frequency by
frequency; on the admittance display the PD loop's damper ``k_d`` acts on ``H v_d`` and the
display's ``G`` of eq. (14) changes (:func:`hapticlib.design.admittance.admittance_display`),
eq. (21) itself not. An electrical lag multiplies nothing: it is one more state of the chain
between the hold and the actuator, so the actuator column is the exact hold of the two
together (:mod:`hapticlib.design.delayed`). For a one-mass device with a filter, Colgate and
Schenkel's condition with the filter in the controller ``D(z) = k_c + b_c H(z)(1 - z^{-1})/T``,

.. math::

    b > \\frac{k_c T}{2} + b_c \\max_{0 \\le \\theta \\le \\pi}
    \\left(-\\mathrm{Re}\\, e^{-j\\theta} H(e^{j\\theta})\\right)

(:func:`colgate_schenkel`; ``b > k_c T/2 + b_c`` for ``H = 1``, the maximum at Nyquist), is
the passivity of the device against the pinned object for every passive human; the two-port's
bound also covers every passive environment, and with a filter it can bind a little lower
(an environment then matters at the frequency where it binds): the guarantee is the smaller
of the two, and says which.

References
----------
J. E. Colgate, G. Schenkel, "Passivity of a class of sampled-data systems: application to
haptic interfaces", J. Robotic Systems 14(1), 1997.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .._numerics import certified_digits, round_down, round_up
from ..design.admittance import display_poles, mc_bound
from ..design.impedance import kc_bound
from ..errors import InputError, PrecisionError
from ..units import number

__all__ = ["Guarantee", "impedance_guarantee", "admittance_guarantee", "colgate_schenkel"]

#: A pole this far outside the unit circle breaks Llewellyn's precondition (as
#: :class:`hapticlib.verify.checked_results.Precondition`).
POLE_TOL = 1e-9


@dataclass(frozen=True)
class Guarantee:
    """A value stable for every passive termination, or why there is none.

    Attributes
    ----------
    value : float or None
        ``k_c`` in N/m (the largest) or ``m_c`` in kg (the smallest, ``b_c = ratio m_c``),
        rounded to the safe side to the digits its rounding uncertainty certifies; ``None``
        where no guarantee exists (``reason`` says why) or none is feasible.
    method : str or None
        ``"llewellyn"`` (eq. 9 or 21 on the sampled two-port, or on a measured response as it
        was measured) or ``"colgate-schenkel"`` (a one-mass device).
    converged : bool or None
        ``False`` where the bound binds at the grid's lowest frequency: ``value`` is then the
        bound at the grid's edge, not an answer.
    digits : int or None
        Significant digits ``value`` is known to; ``None`` where not converged.
    reason : str
        Why there is no guarantee, or what it rests on beyond the method (empty otherwise).
    bound : KcBound, McBound or None
        The bound's design, with its grid.
    latency : float
        The actuator latency (samples) the two-port was delayed by.
    equation : str
        ``"eq. (9)"`` (impedance display) or ``"eq. (21)"`` (admittance display).
    velocity : str
        The velocity the damper used (``VelocityFilter.describe``).
    actuator_lag : float
        The actuator's lag in the two-port's actuator column, s.
    """

    value: float | None
    method: str | None
    converged: bool | None
    digits: int | None
    reason: str = ""
    bound: object = None
    latency: float = 0.0
    equation: str = "eq. (9)"
    velocity: str = "the first difference"
    actuator_lag: float = 0.0

    @property
    def exists(self) -> bool:
        return self.value is not None

    def to_dict(self) -> dict:
        """The JSON the command line prints (:data:`~hapticlib.io.json_fields.JSON_FIELDS`)."""
        return {
            "guaranteed": self.value,
            "guarantee_method": self.method,
            "guarantee_converged": self.converged,
            "guarantee_digits": self.digits,
            "guarantee_reason": self.reason,
        }

    def claim(self) -> str:
        """What the number claims, in one phrase."""
        filtered = self.velocity != "the first difference"
        if self.method == "colgate-schenkel":
            return (
                "Colgate-Schenkel's passivity condition for the one-mass sampled-data one-port, "
                + (
                    f"b > k_c T/2 + b_c max(-Re e^{{-j wT}} H), the damper on {self.velocity}"
                    if filtered
                    else "b > k_c T/2 + b_c"
                )
            )
        if self.method == "llewellyn":
            return (
                f"Llewellyn's conditions, {self.equation}, on the sampled two-port (exact hold, "
                + (f"the damper on {self.velocity}" if filtered else "first-difference velocity")
                + (
                    f", {number(self.latency)} sample{'s' * (self.latency != 1)} of latency in the "
                    "actuator column"
                    if self.latency
                    else ""
                )
                + (
                    f", an actuator lag of {number(self.actuator_lag)} s"
                    if self.actuator_lag
                    else ""
                )
                + ")"
            )
        return "no guarantee"


def _none(reason: str) -> Guarantee:
    return Guarantee(None, None, None, None, reason)


def _environment_latency(lat) -> str:
    if getattr(lat, "environment", 0):
        return (
            f"no guarantee with {lat.environment} sample{'s' * (lat.environment != 1)} between the "
            "coupling and the environment: the environment then answers late, and a delayed "
            "passive environment is not passive, so no two-port bound covers it"
        )
    return ""


def _worst_phase(velocity, T: float) -> float:
    """``max over [0, pi] of -Re(e^{-j theta} H(e^{j theta}))`` of a velocity filter: a fine
    grid, then golden sections around its largest point (1 for the first difference, at
    ``theta = pi``)."""
    from ..design.velocity import velocity_filter

    vf = velocity_filter(velocity)
    if vf.is_difference:
        return 1.0

    def g(th):
        th = np.atleast_1d(np.asarray(th, dtype=float))
        return -np.real(np.exp(-1j * th) * vf.response(th / T, T))

    th = np.linspace(0.0, np.pi, 20001)
    v = g(th)
    i = int(np.argmax(v))
    a, b = th[max(i - 1, 0)], th[min(i + 1, th.size - 1)]
    r = (np.sqrt(5.0) - 1.0) / 2.0
    for _ in range(100):  # golden sections: the bracket shrinks below a ulp of pi
        c, d = b - r * (b - a), a + r * (b - a)
        if g(c)[0] >= g(d)[0]:
            b = d
        else:
            a = c
    return float(max(v[i], g(0.5 * (a + b))[0], g(np.pi)[0]))


def colgate_schenkel(ground_damping: float, b_c: float, sample_time: float, velocity=None) -> float:
    """The largest ``k_c`` of Colgate and Schenkel's ``b > k_c T/2 + b_c`` (N/m; the supremum,
    the condition is strict): ``2 (b - b_c)/T``, or ``nan`` where ``b <= b_c``. With a filtered
    damper (``velocity``, module docstring) ``2 (b - b_c g)/T`` with ``g`` the largest
    ``-Re(e^{-j theta} H(e^{j theta}))``."""
    g = _worst_phase(velocity, sample_time) if b_c > 0 else 1.0
    lost = b_c * g
    return 2.0 * (ground_damping - lost) / sample_time if ground_damping > lost else float("nan")


def _model(device) -> str:
    return "eq2" if device.kind == "measured" else "sampled"


_MEASURED = (
    "on the response as it was measured: Llewellyn's precondition (no pole outside the unit "
    "circle) is assumed, not checked, without a model"
)


def _measured(g: Guarantee, device) -> Guarantee:
    """A measured response's guarantee says what it rests on."""
    if device.kind != "measured" or g.value is None:
        return g
    return dataclasses.replace(g, reason="; ".join(x for x in (g.reason, _MEASURED) if x))


def _from_bound(bound, safe_round, a: float) -> Guarantee:
    none = "no coupling meets the bound"
    eq = bound.equation
    if not bound.feasible:
        return Guarantee(None, "llewellyn", True, None, none, bound, a, eq)
    digits = certified_digits(bound.uncertainty)
    value = bound.value
    if not np.isfinite(value) or value <= 0:
        return Guarantee(None, "llewellyn", True, None, none, bound, a, eq)
    shown = safe_round(value, digits)
    if not bound.converged:
        return Guarantee(
            shown,
            "llewellyn",
            False,
            None,
            f"not converged: the bound at the grid's lower edge w = {number(bound.certified_from)} "
            "rad/s, not an answer (a lower --wmin asks for more)",
            bound,
            a,
            eq,
        )
    return Guarantee(shown, "llewellyn", True, digits, "", bound, a, eq)


def _loop_options(velocity, actuator_lag):
    from ..design.velocity import velocity_filter
    from .loop import lag_seconds

    return velocity_filter(velocity), lag_seconds(actuator_lag)


def _stamped(g: Guarantee, vf, lag) -> Guarantee:
    """The guarantee with the loop it was made for (for :meth:`Guarantee.claim`)."""
    return dataclasses.replace(g, velocity=vf.describe(), actuator_lag=lag)


def impedance_guarantee(
    device,
    b_c: float,
    delay=None,
    wmin: float = 1.0,
    n: int = 10_000,
    *,
    velocity=None,
    actuator_lag=0.0,
):
    """The largest ``k_c`` stable for every passive termination with damping ``b_c`` (module
    docstring), as a :class:`Guarantee`; with the damper's velocity filter and the actuator's
    lag (s) of the loop."""
    vf, lag = _loop_options(velocity, actuator_lag)
    return _stamped(_impedance_guarantee(device, b_c, delay, wmin, n, vf, lag), vf, lag)


def _impedance_guarantee(device, b_c, delay, wmin, n, vf, lag) -> Guarantee:
    from .loop import latency

    lat = latency(0.0 if delay is None else delay)
    why = _environment_latency(lat)
    if why:
        return _none(why)
    chain = device.chain
    one_mass = chain is not None and chain.n == 1 and lat.actuator == 0 and lag == 0
    if one_mass:
        k = colgate_schenkel(chain.ground_damping, b_c, chain.sample_time, vf)
        if not np.isfinite(k):
            return Guarantee(
                None,
                "colgate-schenkel",
                True,
                None,
                f"b_c = {number(b_c)} N·s/m is not below the device's damping b = "
                f"{number(chain.ground_damping)} N·s/m"
                + ("" if vf.is_difference else f" (with the damper on {vf.describe()})")
                + ": no k_c makes the one-port passive",
            )
        if vf.is_difference or b_c == 0:
            return Guarantee(k, "colgate-schenkel", True, 6)
    try:
        bound = kc_bound(
            device, b_c, wmin, n, model=_model(device), delay=lat, velocity=vf, lag=lag or None
        )
    except PrecisionError as exc:
        return _none(f"the bound is not resolved on this grid: {exc}")
    except InputError as exc:  # a fraction of a sample, or a lag, without a continuous model
        return _none(str(exc))
    g = _measured(_from_bound(bound, round_down, lat.actuator), device)
    if one_mass:  # with a filter: the smaller of Colgate-Schenkel's and the two-port's
        if g.value is None or not g.converged or k <= g.value:
            return Guarantee(
                k,
                "colgate-schenkel",
                True,
                6,
                f"with the damper on {vf.describe()}: the controller b_c H(z) (1 - 1/z)/T + k_c",
            )
        return dataclasses.replace(
            g,
            reason=f"Colgate-Schenkel's condition with the damper on {vf.describe()} gives "
            f"{number(k, 6)} N/m (the pinned object, every passive human); the two-port's bound, "
            "which covers every passive environment too, binds lower",
        )
    return g


def admittance_guarantee(
    device,
    controller,
    ratio: float,
    delay=None,
    wmin: float = 1.0,
    n: int = 10_000,
    *,
    velocity=None,
    actuator_lag=0.0,
):
    """The smallest ``m_c`` (``b_c = ratio m_c``) stable for every passive termination (module
    docstring), as a :class:`Guarantee`; with the PD loop's velocity filter and the actuator's
    lag (s)."""
    vf, lag = _loop_options(velocity, actuator_lag)
    return _stamped(
        _admittance_guarantee(device, controller, ratio, delay, wmin, n, vf, lag), vf, lag
    )


def _admittance_guarantee(device, controller, ratio, delay, wmin, n, vf, lag) -> Guarantee:
    from .loop import latency

    lat = latency(0.0 if delay is None else delay)
    why = _environment_latency(lat)
    if why:
        return _none(why)
    model = _model(device)
    loop = {"velocity": vf, "lag": lag or None}
    try:
        poles = display_poles(
            device, controller, model, delay=lat if lat.actuator else None, **loop
        )
        if poles is not None and float(np.max(np.abs(poles))) > 1.0 + POLE_TOL:
            return _none(
                "the position loop is unstable with this latency (a pole of the display at |z| = "
                f"{number(float(np.max(np.abs(poles))), 6)}): Llewellyn's precondition fails"
            )
        bound = mc_bound(
            device,
            controller,
            ratio,
            wmin,
            n,
            model=model,
            delay=lat if lat.actuator else None,
            **loop,
        )
    except PrecisionError as exc:
        return _none(f"the bound is not resolved on this grid: {exc}")
    except InputError as exc:
        return _none(str(exc))
    return _measured(_from_bound(bound, round_up, lat.actuator), device)
