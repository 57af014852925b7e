"""What every bound of the paper on a frequency grid reports, besides its answer: the result
of eq. (9) (:class:`~hapticlib.design.impedance.KcBound`) and of eq. (21)
(:class:`~hapticlib.design.admittance.McBound`) share these fields."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["GridBound", "GRID_FIELDS"]

#: A bound's fields in a design's JSON (:meth:`GridBound.to_dict`).
GRID_FIELDS = ("w_bind", "uncertainty", "converged", "certified_from", "wmin", "n")


@dataclass(frozen=True, kw_only=True)
class GridBound:
    """The grid a bound was computed on and how far its answer is known.

    Attributes
    ----------
    w_bind : float
        Grid frequency where the bound binds (rad/s).
    feasible : bool
        Whether any coupling meets the bound.
    wmin, n : float, int
        The grid: ``n`` log-spaced points from ``wmin`` up to Nyquist.
    model : str
        The discrete model the bound was computed with.
    uncertainty : float
        Relative uncertainty of the answer from rounding (the bound cancels at low frequency;
        see :mod:`hapticlib.design._precision`); designs above 1 % are refused.
    converged : bool
        ``False`` where the bound binds at the grid's lowest frequency: the answer then depends
        on ``wmin`` (a lower one would ask for more) and holds only from there up.
    certified_from : float
        The lowest frequency (rad/s) at which the bound was checked: the design meets it from
        there to the grid's top.
    """

    w_bind: float
    feasible: bool
    wmin: float
    n: int
    model: str = "eq2"
    uncertainty: float = 0.0
    converged: bool = True
    certified_from: float = 0.0

    def to_dict(self) -> dict:
        """The grid and how far the answer is known, the fields a design's JSON takes from its
        bound (:data:`~hapticlib.io.json_fields.JSON_FIELDS`)."""
        return {k: getattr(self, k) for k in GRID_FIELDS}
