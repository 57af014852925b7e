"""What :mod:`hapticlib.verify.checked` returns: a design or a Z-width report with its checks,
frozen (the precondition, the exact-loop verification, passivity), and what holds of it.

Each serializes itself: ``to_dict()`` is the JSON object the command line prints (its fields
are documented in one place, :data:`hapticlib.io.json_fields.JSON_FIELDS`; the command line
writes ``inf`` and ``nan`` as null and adds the device's name), and ``summary(device)`` says it
in words with its reasons (:mod:`hapticlib.verify.summaries`).

:class:`CheckedDesign` and :class:`CheckedReport` (and the :class:`Precondition` and
:class:`Passivity` they carry) are importable from :mod:`hapticlib.verify.checked`, which makes
them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..design.bounds import GRID_FIELDS
from ..design.couplings import PDController
from ..design.network import network
from ..design.velocity import DIFFERENCE
from . import summaries

__all__ = [
    "Precondition",
    "Passivity",
    "Searched",
    "CheckedDesign",
    "CheckedReport",
    "CheckedVerification",
]


#: The fields of what a result may lack, null where it does (:func:`_fields`).
_EMPTY = {
    "margins": ("counterexample", "gain_margin", "gain_margin_beyond", "gain_margin_termination",
                "delay_margin_samples", "delay_margin_beyond", "delay_margin_termination"),
    "bound": GRID_FIELDS,  # the exact loop's design has no grid
    "guarantee": ("guaranteed", "guarantee_method", "guarantee_converged", "guarantee_digits",
                  "guarantee_reason"),
    "searched": ("searched", "searched_family", "searched_reason"),
}  # fmt: skip


def _fields(result, what: str) -> dict:
    """``result.to_dict()``, or the fields of ``what`` all null where there is no result."""
    return dict.fromkeys(_EMPTY[what]) if result is None else result.to_dict()


def _checks(res) -> dict:
    """The fields every design and report carries: the precondition, passivity, the loop, the
    exact-loop verification (null without one) and the margins (null where not verified)."""
    v = res.verification
    return {
        **res.precondition.to_dict(),
        **res.passivity.to_dict(),
        "delay": res.delay.as_dict(),
        "velocity": res.velocity.as_dict(),
        "actuator_lag_s": float(res.actuator_lag),
        "verified": res.verified,
        "worst_radius": None if v is None else v.worst_radius,
        "worst_termination": None if v is None else v.worst.as_dict(),
        "checked": None if v is None else v.checked,
        **_fields(res.margins, "margins"),
    }


def _verified(verification, margins) -> bool | None:
    if verification is None:
        return None
    broken = margins is not None and getattr(margins, "broken_by", None) is not None
    return bool(verification.stable and not broken)


@dataclass(frozen=True)
class Precondition:
    """Llewellyn's precondition: the display's two-port has no pole outside the unit circle.

    ``max_pole`` is the largest ``|p|`` (``None`` for a measured response: no model)."""

    max_pole: float | None

    @property
    def holds(self) -> bool | None:
        return None if self.max_pole is None else bool(self.max_pole <= 1.0 + 1e-9)

    @classmethod
    def of(cls, poles) -> Precondition:
        return cls(None if poles is None else float(np.max(np.abs(poles))))

    def to_dict(self) -> dict:
        return {"max_pole": self.max_pole, "precondition": self.holds}


@dataclass(frozen=True)
class Passivity:
    """Passivity of the haptic interface (eq. 7 or 19) on the sampled model, at every grid
    frequency, and for a one-mass device the closed form ``b > k_c T/2 + b_c`` (Colgate and
    Schenkel 1997, the coupling against a pinned object). ``None`` where not computed."""

    passive: bool | None
    closed_form: bool | None = None

    def to_dict(self) -> dict:
        return {"passive": self.passive, "passive_closed_form": self.closed_form}


@dataclass(frozen=True)
class Searched:
    """The exact loop's own limit: the largest ``k_c`` (smallest ``m_c``) stable against every
    termination of the family searched, by bisection (a falsification search, not a proof).

    Attributes
    ----------
    value : float or None
        N/m or kg, rounded to the safe side to ``digits``; ``None`` where not searched
        (``reason``) or where no coupling of the range is stable.
    digits : int
    family : str
        The family of terminations searched (:meth:`~hapticlib.verify.search.Family.describe`).
    reason : str
        Why there is no value (no chain, a chain too long for the exact loop, none stable).
    bracket : tuple or None
        ``(lo, hi)``: the bisection's last stable and first unstable values (unrounded).
    """

    value: float | None
    digits: int | None
    family: str
    reason: str = ""
    bracket: tuple | None = None

    def to_dict(self) -> dict:
        return {
            "searched": self.value,
            "searched_family": self.family,
            "searched_reason": self.reason,
        }


@dataclass(frozen=True)
class CheckedDesign:
    """A design and its checks (:mod:`hapticlib.verify.checked`).

    Attributes
    ----------
    display : str
    model : str
        :data:`hapticlib.verify.checked.DESIGN_MODELS`.
    coupling : SpringDamperCoupling, MassDamperCoupling or None
        The coupling printed (rounded to ``digits``), ``None`` if no coupling exists.
    controller : PDController or None
    value : float
        ``k_c`` in N/m or ``m_c`` in kg (0 / inf where none exists).
    digits : int
        Significant digits the value is rounded to (its rounding uncertainty's); where the
        bound has not converged (``bound.converged`` False) the value is the bound at the grid's
        edge, not an answer, and the command line prints no digits (JSON ``digits`` null).
    bound : KcBound, McBound or None
        The bound's design (models ``"eq2"``, ``"sampled"``), with its grid and convergence.
    precondition : Precondition
    verification : Verification or None
        In the exact sampled loop; ``None`` where the device has no chain (a measured
        response, a state-space model) or no coupling exists.
    passivity : Passivity
    delay : Latency
    hint : str
        What to change when no coupling exists (an empty string otherwise).
    parameters : dict
        What the design was asked for: ``b_c`` (impedance display) or ``ratio`` (admittance).
    guarantee : Guarantee or None
        The value stable for every passive termination (:mod:`hapticlib.verify.guarantee`).
    searched : Searched or None
        The exact loop's own limit against the family searched.
    margins : Margins or None
        The printed coupling's gain and delay margins in the exact loop
        (:mod:`hapticlib.verify.margins`); ``None`` where it is not verified.
    velocity : VelocityFilter
        The velocity the damper (the PD loop's on the admittance display) uses.
    actuator_lag : float
        The actuator's electrical lag, s (in the exact loop and the guarantee; the bound models
        leave it out, as they do the latency).
    """

    display: str
    model: str
    coupling: object
    controller: PDController | None
    value: float
    digits: int
    bound: object
    precondition: Precondition
    verification: object
    passivity: Passivity
    delay: object
    hint: str = ""
    parameters: dict = None
    guarantee: object = None
    searched: Searched | None = None
    margins: object = None
    velocity: object = DIFFERENCE
    actuator_lag: float = 0.0

    @property
    def claim(self) -> str:
        """Which claim the printed value makes: ``"guaranteed"`` (the sampled model's bound,
        converged, with the actuator's latency in its two-port and no lag: stable for every
        passive termination), ``"searched"`` (the exact loop's design: stable against the family
        searched), ``"bound"`` (eq. (2)'s bound, a bound that has not converged, or one made
        without a latency at the environment or the lag: none of the two)."""
        if self.model == "exact":
            return "searched"
        b = self.bound
        if (
            self.model == "sampled"
            and self.delay.environment == 0
            and self.actuator_lag == 0
            and b is not None
            and b.feasible
            and b.converged
        ):
            return "guaranteed"
        return "bound"

    @property
    def feasible(self) -> bool:
        return self.coupling is not None

    @property
    def verified(self) -> bool | None:
        """The exact-loop verification held, and no termination the margins' searches found
        breaks the coupling (:attr:`hapticlib.verify.margins.Margins.broken_by`)."""
        return _verified(self.verification, self.margins)

    def holds(self) -> bool:
        """Every check that could run held: a coupling exists, the precondition (where there is
        a model) and the exact-loop verification (where there is a chain)."""
        return self.feasible and self.precondition.holds is not False and self.verified is not False

    def to_dict(self) -> dict:
        """The design's JSON: what was asked, the value printed (``kc_max``, or ``mc_min`` and
        ``bc_min``, by the coupling network's gains), the two claims, the bound's grid, the
        checks."""
        net = network(self.display)
        first, second = (n.replace("_", "") for n in net.gain_names)
        end = "_max" if net.designs_largest else "_min"
        asked, c = dict(self.parameters or {}), self.coupling
        gains = {first + end: self.value}
        if net.gain_names[1] in asked:  # the second gain was given: it is printed as given
            gains[second] = asked.pop(net.gain_names[1])
        else:
            gains[second + end] = None if c is None else c.gains[1]
        gains.update(asked)
        if self.controller is not None:
            gains.update(kp=self.controller.k_p, kd=self.controller.k_d)
        claims = {**_fields(self.guarantee, "guarantee"), **_fields(self.searched, "searched")}
        claims = {  # kc_guaranteed, mc_searched, ...
            (f"{first}_{k}" if k in ("guaranteed", "searched") else k): x for k, x in claims.items()
        }
        converged = self.bound is None or self.bound.converged
        return {
            "display": self.display,
            "model": self.model,
            "claim": self.claim if self.feasible else None,
            "digits": self.digits if converged else None,
            "feasible": self.feasible,
            "hint": self.hint,
            **gains,
            **claims,
            **_fields(self.bound if self.feasible else None, "bound"),
            **_checks(self),
        }

    def summary(self, device) -> str:
        """The design in words: what was asked, the two claims, the value, its checks."""
        return summaries.design(self, device)


@dataclass(frozen=True)
class CheckedReport:
    """The Z-width report of a given coupling with its checks (``zwidth``)."""

    display: str
    report: object
    precondition: Precondition
    verification: object
    passivity: Passivity
    delay: object
    margins: object = None
    velocity: object = DIFFERENCE
    actuator_lag: float = 0.0

    @property
    def verified(self) -> bool | None:
        """The exact-loop verification held, and no termination the margins' searches found
        breaks the coupling (:attr:`hapticlib.verify.margins.Margins.broken_by`)."""
        return _verified(self.verification, self.margins)

    def holds(self) -> bool:
        return (
            self.report.unconditionally_stable
            and self.precondition.holds is not False
            and self.verified is not False
        )

    def to_dict(self) -> dict:
        """The report's JSON: the verdict, the figures, the gains, the checks."""
        return {"display": self.display, **self.report.to_dict(), **_checks(self)}

    def summary(self, device) -> str:
        """The report in words: the verdict, the figures, the checks."""
        return summaries.report(self, device)


@dataclass(frozen=True)
class CheckedVerification:
    """A coupling's verification in the exact loop (``verify``) with its margins."""

    verification: object
    margins: object

    @property
    def stable(self) -> bool:
        """Stable against every termination searched, the margins' searches included."""
        return bool(_verified(self.verification, self.margins))

    def to_dict(self) -> dict:
        """The verification's JSON and the margins'; the command line adds the gains."""
        return {
            **self.verification.to_dict(),
            **self.margins.to_dict(),
            "stable": self.stable,
            "display": self.margins.display,
        }

    def summary(self, device, gains: dict) -> str:
        """The verification in words, the margins first (``gains``: the coupling's, shown)."""
        return summaries.verification(self, device, gains)
