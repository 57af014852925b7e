"""Verification: a search of the passive terminations for the worst exact sampled loop.

Llewellyn's criteria (eq. 1) guarantee stability against *every* passive termination of a
two-port, but only for the model they are applied to. :func:`verify` checks a coupling where it
matters, in the exact sampled loop (:mod:`hapticlib.verify.loop`), by **searching** a family of
passive terminations for the one whose loop has the largest spectral radius:

* the human: a grasp of mass ``m_H`` (0 to 10 kg), damping ``b_H`` (0 to 10^3 N·s/m) and
  stiffness ``k_H`` (0 to 10^7 N/m) at the handle, every one of them passive;
* the environment: a pinned object, free motion (penalty and constraint), a spring wall
  ``k_wall`` (10^2 to 10^7 N/m), and a resonant object, a mass ``m_o`` (10^-3 to 10 kg) on a
  spring ``k_o`` (1 to 10^7 N/m).

The search starts from a grid over all of them (:class:`Family`; the family and its
:class:`Termination` are :mod:`hapticlib.verify.terminations`), then refines continuously
from the ``starts`` worst grid points of different environments: a pattern search in log space
over every parameter of the termination (the grasp's three, the wall's stiffness, the object's
mass and spring), each move evaluated for all directions in one batch, the step halved when no
move helps, down to :data:`STEP_MIN` (a fiftieth of a decade); a move counts only if it
raises the radius by more than :data:`RISE_MIN`, so that rounding never chooses the path and
every machine ends at the same termination. It returns the worst radius and the termination
that attains it. How far a coupling is from instability is not ``1 - r`` (a slow passive pole
sits at ``1 - 1e-6`` in a design that takes 85 % more stiffness): it is the gain and delay
margins of :mod:`hapticlib.verify.margins`, bisections over this search.
The batched loops it evaluates, each grasp discretized once and kept between verifications,
are :mod:`hapticlib.verify.search_loops`'s.

**It is a search, not a proof.** A coupling it passes has survived every termination it tried
(:attr:`Verification.checked` of them, the grid and the refinement), not every passive one:
between grid points and away from the refinement's starts an unstable termination may remain.
The tests cross-check it against an independent random search of the same family.

References
----------
F. B. Llewellyn, "Some fundamental properties of transmission systems", Proc. IRE 40, 1952
(the paper's [7]). R. Hooke, T. A. Jeeves, "'Direct search' solution of numerical and
statistical problems", J. ACM 8(2), 1961 (the pattern search).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from .. import _checks
from ..design.couplings import PDController
from ..design.velocity import DIFFERENCE, VelocityFilter, velocity_filter
from ..errors import InputError
from ..model.device import Device, require_chain
from .loop import LOOP_ENVIRONMENTS
from .plant import discrete_plants
from .search_loops import _grid_plant, _Loops
from .terminations import _ENV_PARAMS, DEFAULT_FAMILY, RANGES, Family, Termination, _coords, _values

__all__ = [
    "MAX_EXACT_MASSES",
    "check_exact_size",
    "Termination",
    "Family",
    "DEFAULT_FAMILY",
    "Verification",
    "verify",
    "worst_radii",
    "termination_radii",
    "RANGES",
    "STEP_MIN",
    "RISE_MIN",
]

#: The longest chain the search takes: its cost grows as the cube of the chain's states (about
#: 6 s for a verification at 32 masses here, 2 minutes at 64), so longer chains are refused up
#: front rather than left running.
MAX_EXACT_MASSES = 32
#: The most states a velocity filter may add to the exact loop (an average of 65 samples): its
#: states join the loop's, whose cost grows as their cube.
MAX_FILTER_ORDER = 64


def check_exact_size(device, velocity=None) -> None:
    """Refuse a chain longer than :data:`MAX_EXACT_MASSES`, or a velocity filter of more than
    :data:`MAX_FILTER_ORDER` states, for the exact sampled loop."""
    n = getattr(device, "n", None)
    if n is not None and n > MAX_EXACT_MASSES:
        raise InputError(
            f"the exact sampled loop handles chains of at most {MAX_EXACT_MASSES} masses in "
            f"bounded time (its cost grows as the cube of the states), this device has {n}: design "
            "it with --model sampled, whose design is then printed unverified"
        )
    vf = velocity_filter(velocity)
    T = getattr(device, "sample_time", None)
    if T is not None and vf.order(T) > MAX_FILTER_ORDER:
        raise InputError(
            f"velocity {vf.text()!r} adds {vf.order(T)} states to the exact sampled loop, which "
            f"takes filters of at most {MAX_FILTER_ORDER} (its cost grows as the cube of the "
            "states): use a shorter average or a low-pass filter"
        )


#: The refinement stops when its step falls below this, decades.
STEP_MIN = 0.02
#: A move of the refinement is taken only if it raises the radius by more than this. Along a
#: direction the radius does not depend on (a grasp's mass in free motion, say) two candidates
#: differ by the eigen-solver's rounding alone (about 1e-15 here, other digits on another CPU);
#: taking such a move would let rounding choose the search's path and so its final termination,
#: which then differs between machines. 1e-10 is far above that rounding and far below any margin
#: a verdict rests on.
RISE_MIN = 1e-10


@dataclass(frozen=True)
class Verification:
    """Outcome of :func:`verify`.

    Attributes
    ----------
    stable : bool
        Every termination tried gives a stable loop (worst radius below 1).
    worst_radius : float
        The largest spectral radius found (structural modes at ``z = 1`` removed).
    margin : float
        ``1 - worst_radius``: positive when stable; ``-log(r)/T`` is the slowest decay rate (1/s).
        Not a distance to instability (:mod:`hapticlib.verify.margins` gives those); kept for the
        stored logs of :mod:`hapticlib.report.exact_analysis`, left out of :meth:`to_dict`.
    worst : Termination
        The termination that gives it.
    checked : int
        How many loops were evaluated.
    delay : Latency
        The latency of the loop.
    velocity : VelocityFilter
        The velocity the damper used (:mod:`hapticlib.design.velocity`).
    actuator_lag : float
        The actuator's lag, s.
    """

    stable: bool
    worst_radius: float
    margin: float
    worst: Termination
    checked: int
    delay: object
    velocity: VelocityFilter = DIFFERENCE
    actuator_lag: float = 0.0

    @property
    def worst_grasp(self):
        """The worst termination's grasp (:class:`~hapticlib.model.human.Grasp`)."""
        from ..model.human import Grasp

        w = self.worst
        return Grasp(w.mass, w.damping, w.stiffness, "worst found")

    @property
    def environment(self) -> str:
        return self.worst.environment

    def to_dict(self) -> dict:
        """The JSON the command line prints (:data:`~hapticlib.io.json_fields.JSON_FIELDS`)."""
        return {
            "stable": self.stable,
            "worst_radius": self.worst_radius,
            "worst_termination": self.worst.as_dict(),
            "checked": self.checked,
            "delay": self.delay.as_dict(),
            "velocity": self.velocity.as_dict(),
            "actuator_lag_s": self.actuator_lag,
        }

    as_dict = to_dict  # the older name


def _first_worst(r: np.ndarray) -> int:
    """The index of the first radius within :data:`RISE_MIN` of the largest: near-ties go to
    the earlier candidate, never to the rounding (NaN counts as 0)."""
    r = np.asarray(r, dtype=float)
    r = np.where(np.isnan(r), 0.0, r)  # an infinite radius (a drift) stays the largest
    return int(np.flatnonzero(r >= r.max() - RISE_MIN)[0])


def _by_radius(found: list) -> list:
    """``found`` (``(radius, ...)`` tuples) worst first, near-ties (within :data:`RISE_MIN`) in
    their given order."""
    rest, out = list(found), []
    while rest:
        out.append(rest.pop(_first_worst([f[0] for f in rest])))
    return out


def _refine(loops: _Loops, env: str, u0: np.ndarray, r0: float, budget: int):
    """Pattern search in log space from ``u0``: every axis move in one batch, the best taken,
    the step halved when none helps."""
    names = ("mass", "damping", "stiffness") + _ENV_PARAMS[env]
    lo = np.array([math.log10(RANGES[n][0]) for n in names])
    hi = np.array([math.log10(RANGES[n][1]) for n in names])
    d = len(names)
    moves = np.repeat(np.eye(d), 2, axis=0) * np.tile([1.0, -1.0], d)[:, None]
    u, r, step = u0.copy(), r0, 0.5
    for _ in range(budget):
        if step < STEP_MIN:
            break
        trials = np.clip(u + step * moves, lo, hi)  # u[j] + step and u[j] - step, axis by axis
        keep = np.any(trials != u, axis=1)
        if not keep.any():
            step /= 2
            continue
        trials = trials[keep]
        rt = loops.radii(env, _values(env, trials))
        i = _first_worst(rt)
        if rt[i] > r + RISE_MIN:
            u, r = trials[i], float(rt[i])
            step = min(step * 1.5, 1.0)
        else:
            step /= 2
    return u, r


def verify(
    device: Device,
    display: str,
    coupling,
    *,
    controller: PDController | None = None,
    delay=0.0,
    family: Family = DEFAULT_FAMILY,
    velocity=None,
    actuator_lag=0.0,
) -> Verification:
    """Search the family of passive terminations for the worst exact sampled loop (module doc).

    Parameters
    ----------
    device, display, coupling, controller
        As :func:`hapticlib.verify.loop.loop_matrices`.
    delay : Latency, bool or float
        The loop's latency (:func:`hapticlib.verify.loop.latency`).
    family : Family
        Where the search starts and how far it refines.
    velocity, actuator_lag
        The damper's velocity filter and the actuator's lag (s), as
        :func:`hapticlib.verify.loop.loop_matrices`.

    Returns
    -------
    Verification
        ``stable`` if the worst radius found is below 1. A falsification search, not a proof.
    """
    require_chain("device", device)
    _checks.instance("family", family, Family)
    check_exact_size(device, velocity)
    loops = _Loops(device, display, coupling, controller, delay, velocity, actuator_lag)
    return _search(loops, family)


def _search(loops: _Loops, family: Family, grid=None) -> Verification:
    """:func:`verify`'s search with ``loops`` (``grid``: :func:`_grid_plant`'s, if made)."""
    (mH, bH, kH), plant = grid or _grid_plant(loops, family)  # the grid's, not cached
    found = []  # (radius, env, point)
    cases = [
        (
            env,
            {
                "mass": mH,
                "damping": bH,
                "stiffness": kH,
                **{k: np.full(mH.size, v) for k, v in params.items()},
            },
        )
        for env, params in family.cases()
    ]
    radii = loops.radii_many([(env, values, plant, None) for env, values in cases])
    for (env, values), r in zip(cases, radii, strict=True):
        i = _first_worst(r)
        found.append((float(r[i]), env, {k: float(v[i]) for k, v in values.items()}))
    found = _by_radius(found)
    best = found[0]
    if math.isfinite(best[0]):
        seen = []
        for (
            r0,
            env,
            point,
        ) in found:  # the worst of different environments (a wall or object counts once)
            if len(seen) >= family.starts:
                break
            if env in seen:
                continue
            seen.append(env)
            u, r = _refine(loops, env, _coords(env, point), r0, family.budget)
            if r > best[0] + RISE_MIN:
                best = (r, env, {k: float(v[0]) for k, v in _values(env, u[None]).items()})
    radius, env, point = best
    term = Termination(
        point["mass"],
        point["damping"],
        point["stiffness"],
        env,
        k_wall=point.get("k_wall"),
        m_o=point.get("m_o"),
        k_o=point.get("k_o"),
    )
    return Verification(
        stable=bool(radius < 1.0),
        worst_radius=float(radius),
        margin=float(1.0 - radius),
        worst=term,
        checked=loops.checked,
        delay=loops.lat,
        velocity=loops.velocity,
        actuator_lag=loops.lag,
    )


def worst_radii(
    device: Device,
    display: str,
    couplings,
    *,
    controller: PDController | None = None,
    delay=0.0,
    family: Family = DEFAULT_FAMILY,
    velocity=None,
    actuator_lag=0.0,
) -> np.ndarray:
    """The worst spectral radius over a family's grid (no refinement) for each of many couplings.

    The grid part of :func:`verify`, for maps of the design plane: the grasps are discretized
    once and reused for every coupling and environment. Returns ``(len(couplings),)``.
    :mod:`hapticlib.verify.maps` verifies a whole plane, refinement included.
    """
    _checks.instance("family", family, Family)
    check_exact_size(device, velocity)
    grid = np.array(list(itertools.product(family.mass, family.damping, family.stiffness)))
    mH, bH, kH = grid.T
    out = np.empty(len(couplings))
    plant = None
    for i, c in enumerate(couplings):
        loops = _Loops(device, display, c, controller, delay, velocity, actuator_lag)
        plant = plant or {h: discrete_plants(device, mH, bH, kH, h, loops.lag) for h in loops.steps}
        worst = -1.0
        for env, params in family.cases():
            values = {
                "mass": mH,
                "damping": bH,
                "stiffness": kH,
                **{k: np.full(mH.size, v) for k, v in params.items()},
            }
            worst = max(worst, float(loops.radii(env, values, plant).max()))
        out[i] = worst
    return out


def termination_radii(
    device: Device,
    display: str,
    coupling,
    terminations,
    *,
    controller: PDController | None = None,
    delay=0.0,
    velocity=None,
    actuator_lag=0.0,
) -> np.ndarray:
    """The exact loop's spectral radius for each of some terminations (:class:`Termination`),
    ``(len(terminations),)``: a quick look, before a full :func:`verify`, at the terminations that
    were the worst for a nearby coupling (a design's bisection)."""
    loops = _Loops(device, display, coupling, controller, delay, velocity, actuator_lag)
    out = np.empty(len(terminations))
    cases, where = [], []
    for env in LOOP_ENVIRONMENTS:
        idx = [i for i, t in enumerate(terminations) if t.environment == env]
        if not idx:
            continue
        ts = [terminations[i] for i in idx]
        values = {
            "mass": np.array([t.mass for t in ts]),
            "damping": np.array([t.damping for t in ts]),
            "stiffness": np.array([t.stiffness for t in ts]),
        }
        if env == "wall":
            values["k_wall"] = np.array([t.k_wall for t in ts])
        elif env == "object":
            values["m_o"], values["k_o"] = (
                np.array([t.m_o for t in ts]),
                np.array([t.k_o for t in ts]),
            )
        cases.append((env, values, None, None))
        where.append(idx)
    for idx, r in zip(where, loops.radii_many(cases), strict=True):
        out[idx] = r
    return out
